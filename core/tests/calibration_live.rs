//! The live buffer: fed a simulated tumbling session reading by reading it stays within its
//! capacity, spreads over the sphere, and its refits converge to the known calibration; after
//! the hard iron changes (new mounting) ageing lets the new calibration replace the old one.

use imulab_core::calibration::{LiveBuffer, LiveOptions, coverage, fit_ten};
use imulab_core::sim::Prng;
use imulab_core::sim::{SimConfig, simulate};
use nalgebra::{Matrix3, Vector3};

fn session(hard: Vector3<f64>, seed: u64) -> Vec<Vector3<f64>> {
    let cfg = SimConfig {
        duration_secs: 120.0,
        rate_hz: 50.0,
        seed,
        hard_iron_ut: hard,
        soft_iron: Matrix3::new(1.1, 0.06, -0.04, 0.06, 0.92, 0.05, -0.04, 0.05, 1.02),
        mag_noise_ut: 0.25,
        ..SimConfig::default()
    };
    simulate(&cfg)
        .expect("valid config")
        .samples
        .iter()
        .filter_map(|s| s.mag_ut)
        .collect()
}

#[test]
fn live_buffer_converges_and_follows_a_change() {
    let hard = Vector3::new(12.0, -25.0, 31.0);
    let mut buf = LiveBuffer::new(LiveOptions {
        max_age: 3000,
        fit_error_half_life: 500,
        ..LiveOptions::default()
    });
    assert!(buf.refit().is_err());
    assert!(!buf.push(Vector3::new(f64::NAN, 0.0, 0.0)));
    for (k, m) in session(hard, 3).into_iter().enumerate() {
        buf.push(m);
        if k % 10 == 0 {
            let _ = buf.refit();
        }
        assert!(buf.points().len() <= 650);
    }
    let cal = buf.calibration().expect("calibrated").clone();
    let err = (cal.hard_iron - hard).norm();
    println!(
        "live: {} points, model {}, hard-iron error {err:.3} µT, B {:.2}",
        buf.points().len(),
        cal.model.as_str(),
        cal.raw_field_strength
    );
    assert!(err < 0.3, "hard iron error {err}");
    let cov = coverage(&cal.apply_all(buf.points()));
    println!(
        "live coverage: gaps {:.1} %, variance {:.2} %, wobble {:.2} %",
        cov.gaps_percent, cov.variance_percent, cov.wobble_percent
    );
    let all = coverage(&cal.apply_all(&session(hard, 3)));
    println!("whole session: gaps {:.1} %", all.gaps_percent);
    // Ageing (60 s) drops what was not seen again in the last minute, so a bit more is missing.
    assert!(
        all.gaps_percent < 15.0 && cov.gaps_percent < 25.0,
        "gaps {}",
        cov.gaps_percent
    );
    // New mounting: hard iron moves by 20 µT; the aged old fit gives way.
    let hard2 = hard + Vector3::new(20.0, 0.0, -5.0);
    for (k, m) in session(hard2, 4).into_iter().enumerate() {
        buf.push(m);
        if k % 10 == 0 {
            let _ = buf.refit();
        }
    }
    let cal2 = buf.calibration().expect("calibrated");
    let err2 = (cal2.hard_iron - hard2).norm();
    println!("after the change: hard-iron error {err2:.3} µT");
    assert!(err2 < 0.3, "hard iron error after change {err2}");
}

/// `n` readings on a sphere of radius 50 around (10, −20, 30) with isotropic noise `noise`.
fn sphere(seed: u64, n: usize, noise: f64) -> Vec<Vector3<f64>> {
    let mut rng = Prng::new(seed);
    (0..n)
        .map(|_| {
            let d = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            let e = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * noise;
            d * 50.0 + Vector3::new(10.0, -20.0, 30.0) + e
        })
        .collect()
}

/// A buffer holding a clean fit (accepted) and then worse readings: returns it with the
/// accepted fit error `e0`, the worse fit's `e1` and the pushes since the clean fit.
fn buffer_with_a_worse_fit_pending(half_life: u64) -> (LiveBuffer, f64, f64, u64) {
    let mut buf = LiveBuffer::new(LiveOptions {
        min_spacing_fraction: 0.001,
        fit_error_half_life: half_life,
        ..LiveOptions::default()
    });
    for m in sphere(21, 200, 0.05) {
        buf.push(m);
    }
    assert_eq!(buf.refit().ok(), Some(true), "the first fit is accepted");
    let e0 = buf.calibration().expect("calibrated").fit_error_percent;
    let noisy = sphere(22, 100, 1.5);
    for m in &noisy {
        buf.push(*m);
    }
    // Both fits are 10-element (≥ 150 readings), so only the fit errors decide.
    let e1 = fit_ten(buf.points()).expect("fit").fit_error_percent;
    assert!(
        e1 > 4.0 * e0,
        "the noisy readings make a worse fit: {e1} vs {e0}"
    );
    (buf, e0, e1, noisy.len() as u64)
}

/// The accepted calibration's fit error is `expected`, bit for bit (the same fit).
fn assert_fit_error(buf: &LiveBuffer, expected: f64) {
    let got = buf.calibration().expect("calibrated").fit_error_percent;
    assert_eq!(got.to_bits(), expected.to_bits(), "{got} vs {expected}");
}

/// Pushes `m` until `age` reaches `until`; returns the new age.
fn push_until(buf: &mut LiveBuffer, m: Vector3<f64>, mut age: u64, until: f64) -> u64 {
    while (age as f64) < until {
        buf.push(m);
        age += 1;
    }
    age
}

#[test]
fn a_worse_fit_replaces_the_current_one_once_the_aged_error_exceeds_it() {
    // NXP-style ageing: the current fit error e0 doubles every `half_life` pushes, so a worse
    // fit e1 is accepted once e0·2^(age/half_life) > e1, i.e. after half_life·log2(e1/e0) pushes.
    let half_life = 100;
    let (mut buf, e0, e1, age) = buffer_with_a_worse_fit_pending(half_life);
    let threshold = half_life as f64 * (e1 / e0).log2();
    println!("e0 {e0:.4} %, e1 {e1:.4} %, accepted after {threshold:.1} pushes");
    // Pushing a stored reading again only refreshes it: the readings, hence e1, stay.
    let again = buf.points()[0];
    let age = push_until(&mut buf, again, age, threshold - 1.0);
    assert_eq!(buf.refit().ok(), Some(false), "kept at age {age}");
    assert_fit_error(&buf, e0);
    let age = push_until(&mut buf, again, age, threshold + 1.0);
    assert_eq!(buf.refit().ok(), Some(true), "replaced at age {age}");
    assert_fit_error(&buf, e1);
}

#[test]
fn without_ageing_a_worse_fit_never_replaces_the_current_one() {
    // `fit_error_half_life: 0` means no ageing: however long ago the current fit was made, a
    // worse one is refused.
    let (mut buf, e0, _, _) = buffer_with_a_worse_fit_pending(0);
    let again = buf.points()[0];
    for _ in 0..100_000 {
        buf.push(again);
    }
    assert_eq!(buf.refit().ok(), Some(false));
    assert_fit_error(&buf, e0);
}
