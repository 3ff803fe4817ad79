//! The live buffer: fed a simulated tumbling session reading by reading it stays within its
//! capacity, spreads over the sphere, and its refits converge to the known calibration; after
//! the hard iron changes (new mounting) ageing lets the new calibration replace the old one.

use imulab_core::calibration::{LiveBuffer, LiveOptions, coverage};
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
