//! Calibration benchmarks: the NXP 10-element fit on 100,000 readings (target ≤ 5 ms natively),
//! the robust refinement, the joint fit and a live-buffer push + refit on a typical 650-reading
//! buffer.
//!
//! Run: `cargo bench -p imulab_core --bench calibration`.

use criterion::{Criterion, criterion_group, criterion_main};
use imulab_core::calibration::{
    LiveBuffer, LiveOptions, RobustOptions, fit_ellipsoid, fit_joint, fit_ten, refine,
};
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

fn cloud(n: usize) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let soft_inv = Matrix3::new(1.1, 0.06, -0.04, 0.06, 0.92, 0.05, -0.04, 0.05, 1.02)
        .try_inverse()
        .expect("invertible");
    let hard = Vector3::new(12.0, -25.0, 31.0);
    let mut mag = Vec::with_capacity(n);
    let mut acc = Vec::with_capacity(n);
    for k in 0..n {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = k as f64 * 2.399_963_229_728_653;
        let t = Vector3::new(r * phi.cos(), r * phi.sin(), z);
        let wobble = 0.2 * ((k as f64) * 0.37).sin();
        mag.push(soft_inv * t * 49.0 + hard + Vector3::repeat(wobble));
        acc.push(-t * 9.8);
    }
    (mag, acc)
}

fn benches(c: &mut Criterion) {
    let (big, _) = cloud(100_000);
    c.bench_function("fit_ten 100k", |b| b.iter(|| fit_ten(black_box(&big))));
    c.bench_function("fit_ellipsoid 100k", |b| {
        b.iter(|| fit_ellipsoid(black_box(&big)));
    });
    let (buf, acc) = cloud(650);
    c.bench_function("fit_ten 650", |b| b.iter(|| fit_ten(black_box(&buf))));
    let init = fit_ten(&buf).expect("fit");
    c.bench_function("refine (Huber) 650", |b| {
        b.iter(|| refine(black_box(&buf), &init, &RobustOptions::default()));
    });
    let mut live = LiveBuffer::new(LiveOptions::default());
    let (stream, _) = cloud(20_000);
    for m in &stream {
        live.push(*m);
    }
    println!("live buffer holds {} readings", live.points().len());
    let mut k = 0;
    c.bench_function("live push + refit (full buffer)", |b| {
        b.iter(|| {
            k = (k + 7919) % stream.len();
            live.push(stream[k]);
            live.refit()
        });
    });
    c.bench_function("fit_joint 650", |b| {
        b.iter(|| fit_joint(black_box(&buf), &acc, &RobustOptions::default()));
    });
}

criterion_group!(calibration, benches);
criterion_main!(calibration);
