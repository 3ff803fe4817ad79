//! Filter throughput: ns per sample (and samples per second) of every filter in the registry,
//! 9D and 6D, on 100,000 simulated samples (100 Hz, noisy, with gyro bias and an earth field),
//! fed one sample at a time through `&mut dyn OrientationFilter` as the app does, plus
//! Mahony, Madgwick and imulab called without dynamic dispatch.
//!
//! Run: `cargo bench -p imulab_core --bench filters`. Results are CPU time of the benchmarking
//! thread (robust on a shared machine); criterion's "thrpt" is samples per second.

mod common;

use std::hint::black_box;
use std::time::Duration;

use common::ThreadCpuTime;
use criterion::measurement::{Measurement, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imulab_core::filter::{
    Imulab, ImulabParams, Madgwick, Mahony, OrientationFilter, build_filter,
};
use imulab_core::sim::workload::{FilterInput, speed_workload, timed_variants};
use nalgebra::UnitQuaternion;

const SAMPLES: usize = 100_000;

fn run<F: OrientationFilter + ?Sized>(f: &mut F, inputs: &[FilterInput]) -> UnitQuaternion<f64> {
    f.reset();
    for i in inputs {
        f.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
    }
    f.earth_from_body()
}

fn bench<M: Measurement>(c: &mut Criterion<M>) {
    let inputs = speed_workload(SAMPLES)
        .expect("the benchmark's simulator config is valid")
        .inputs;
    let mut group = c.benchmark_group("filters");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    group.throughput(Throughput::Elements(inputs.len() as u64));
    for v in timed_variants() {
        let mut f = build_filter(v.name, v.use_mag).expect("builds");
        group.bench_function(v.label, |b| b.iter(|| run(&mut *f, black_box(&inputs))));
    }
    let mut mahony = Mahony::default();
    group.bench_function("mahony_9d_static_dispatch", |b| {
        b.iter(|| run(&mut mahony, black_box(&inputs)));
    });
    let mut madgwick = Madgwick::default();
    group.bench_function("madgwick_9d_static_dispatch", |b| {
        b.iter(|| run(&mut madgwick, black_box(&inputs)));
    });
    let mut imulab = Imulab::default();
    group.bench_function("imulab_9d_static_dispatch", |b| {
        b.iter(|| run(&mut imulab, black_box(&inputs)));
    });
    let mut imulab_6d = Imulab::new(ImulabParams {
        use_mag: false,
        ..ImulabParams::default()
    })
    .expect("the defaults are valid");
    group.bench_function("imulab_6d_static_dispatch", |b| {
        b.iter(|| run(&mut imulab_6d, black_box(&inputs)));
    });
    group.finish();
}

criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime { wall: WallTime });
    targets = bench
}
criterion_main!(cpu_time);
