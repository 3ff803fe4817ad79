//! The simulator's samples agree with its own truth (independent checks of physics and maths).

use imulab_core::sim::{MAX_SAMPLES, RestPeriod, SimConfig, SimError, demo_config, simulate};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

fn biased_ideal() -> SimConfig {
    SimConfig {
        gyro_bias_rad_per_s: Vector3::new(0.01, -0.02, 0.015),
        hard_iron_ut: Vector3::new(12.0, -8.0, 25.0),
        soft_iron: Matrix3::new(1.06, 0.04, -0.03, 0.04, 0.95, 0.05, -0.03, 0.05, 1.02),
        ..SimConfig::ideal()
    }
}

#[test]
fn integrating_the_true_gyro_reproduces_the_truth() {
    for config in [biased_ideal(), demo_config().without_noise()] {
        let out = simulate(&config).expect("valid config");
        let bias = out.truth.gyro_bias_rad_per_s;
        let mut q = out.truth.earth_from_body[0];
        let mut worst = 0.0_f64;
        for k in 1..out.samples.len() {
            let dt = out.samples[k].time_secs - out.samples[k - 1].time_secs;
            let gyro = out.samples[k].gyro_rad_per_s.expect("gyro present") - bias;
            q *= UnitQuaternion::from_scaled_axis(gyro * dt);
            worst = worst.max(q.angle_to(&out.truth.earth_from_body[k]));
        }
        println!(
            "integrated gyro vs truth over {} samples: max {worst:e} rad",
            out.samples.len()
        );
        assert!(
            worst < 1e-9,
            "integrated gyro drifts from truth by {worst} rad"
        );
    }
}

#[test]
fn accelerometer_is_body_from_earth_times_specific_force() {
    let out = simulate(&biased_ideal()).expect("valid config");
    let f_ned = out.truth.specific_force_ned_m_per_s2;
    assert_eq!(
        f_ned,
        Vector3::new(0.0, 0.0, -imulab_core::STANDARD_GRAVITY_M_PER_S2)
    );
    for (s, q) in out.samples.iter().zip(&out.truth.earth_from_body) {
        let a = s.accel_m_per_s2.expect("accel present");
        assert!((a - q.inverse() * f_ned).norm() < 1e-12);
        // Equivalently: the accelerometer rotated to the earth frame points up with |g|.
        assert!((q * a - f_ned).norm() < 1e-12);
    }
}

#[test]
fn calibrated_noise_free_mag_has_the_field_strength_and_truth_direction() {
    let config = demo_config().without_noise();
    let out = simulate(&config).expect("valid config");
    let t = &out.truth;
    let mut worst_norm = 0.0_f64;
    for (s, q) in out.samples.iter().zip(&t.earth_from_body) {
        let raw = s.mag_ut.expect("mag present");
        let cal = t.soft_iron * (raw - t.hard_iron_ut);
        worst_norm = worst_norm.max((cal.norm() - config.field_strength_ut).abs());
        assert!((q * cal - t.field_ned_ut).norm() < 1e-9);
        // The raw reading is NOT on the sphere (the distortion is real).
    }
    assert!(worst_norm < 1e-10, "|m_cal| − F up to {worst_norm} µT");
    let raw_norms: Vec<f64> = out
        .samples
        .iter()
        .map(|s| s.mag_ut.expect("mag").norm())
        .collect();
    let spread = raw_norms.iter().copied().fold(f64::MIN, f64::max)
        - raw_norms.iter().copied().fold(f64::MAX, f64::min);
    assert!(
        spread > 20.0,
        "raw |m| spread {spread} µT: hard iron should show"
    );
}

#[test]
fn inclination_between_gravity_and_field_is_constant() {
    let config = demo_config().without_noise();
    let out = simulate(&config).expect("valid config");
    let t = &out.truth;
    // Gravity (down) and the field (67° below the horizontal) are 90° − 67° = 23° apart.
    let expected = std::f64::consts::FRAC_PI_2 - config.field_inclination_rad;
    for s in &out.samples {
        let down = -s.accel_m_per_s2.expect("accel");
        let cal = t.soft_iron * (s.mag_ut.expect("mag") - t.hard_iron_ut);
        let angle = down.angle(&cal);
        assert!(
            (angle - expected).abs() < 1e-12,
            "angle {angle} vs {expected}"
        );
    }
}

#[test]
fn same_seed_same_bits_other_seed_other_bits() {
    let a = simulate(&demo_config()).expect("valid");
    let b = simulate(&demo_config()).expect("valid");
    assert_eq!(a, b);
    let c = simulate(&SimConfig {
        seed: 2027,
        ..demo_config()
    })
    .expect("valid");
    assert_ne!(a.samples[100], c.samples[100]);
    // One sample of seed 2026 is pinned (to 1e-12, as platform maths libraries may differ in the
    // last bit), so a change to the generator (which would silently change the embedded demo)
    // shows up here.
    let g = a.samples[1000].gyro_rad_per_s.expect("gyro");
    let pinned = [
        f64::from_bits(0x3feb_ac25_46e3_cc98),
        f64::from_bits(0x3fd0_026f_80a1_8b73),
        f64::from_bits(0xbfd1_9b6d_78ee_4b85),
    ];
    for (got, want) in g.iter().zip(pinned) {
        assert!(
            (got - want).abs() < 1e-12,
            "the demo changed ({got} vs {want}): regenerate assets/ and update this pin"
        );
    }
}

#[test]
fn rest_periods_are_still() {
    let config = SimConfig {
        motion: imulab_core::sim::MotionConfig {
            rest_periods: vec![
                RestPeriod {
                    start_secs: 0.0,
                    duration_secs: 2.0,
                },
                RestPeriod {
                    start_secs: 10.0,
                    duration_secs: 3.0,
                },
            ],
            ..Default::default()
        },
        duration_secs: 20.0,
        ..biased_ideal()
    };
    let out = simulate(&config).expect("valid");
    for (k, s) in out.samples.iter().enumerate() {
        let t = s.time_secs;
        let inside = (t <= 2.0) || (10.0 + 0.01..=13.0).contains(&t);
        if inside {
            assert_eq!(
                out.truth.angular_velocity_rad_per_s[k],
                Vector3::zeros(),
                "t = {t}"
            );
            assert_eq!(s.gyro_rad_per_s, Some(config.gyro_bias_rad_per_s));
            if k > 0 {
                assert_eq!(
                    out.truth.earth_from_body[k],
                    out.truth.earth_from_body[k - 1]
                );
            }
        }
    }
    // And it does move outside the rests.
    let moving = out.truth.angular_velocity_rad_per_s[500].norm();
    assert!(moving > 0.01, "|ω| at 5 s = {moving}");
}

#[test]
fn angular_rate_stays_within_the_amplitude() {
    let config = demo_config();
    let out = simulate(&config).expect("valid");
    let amp = config.motion.amplitude_rad_per_s;
    for w in &out.truth.angular_velocity_rad_per_s {
        assert!(w.amax() <= amp + 1e-12);
    }
}

/// Fraction of the 6·n·n cube-map cells hit by the directions.
fn sphere_coverage(dirs: &[Vector3<f64>], n: usize) -> f64 {
    let mut hit = vec![false; 6 * n * n];
    for d in dirs {
        let a = d.abs();
        let (face, u, v) = if a.x >= a.y && a.x >= a.z {
            (usize::from(d.x > 0.0), d.y / a.x, d.z / a.x)
        } else if a.y >= a.z {
            (2 + usize::from(d.y > 0.0), d.x / a.y, d.z / a.y)
        } else {
            (4 + usize::from(d.z > 0.0), d.x / a.z, d.y / a.z)
        };
        let cell = |x: f64| (((x + 1.0) * n as f64 / 2.0) as usize).min(n - 1);
        hit[face * n * n + cell(u) * n + cell(v)] = true;
    }
    hit.iter().filter(|&&h| h).count() as f64 / (6 * n * n) as f64
}

#[test]
fn demo_field_cloud_covers_the_sphere() {
    let out = simulate(&demo_config().without_noise()).expect("valid");
    let t = &out.truth;
    let dirs: Vec<Vector3<f64>> = out
        .samples
        .iter()
        .map(|s| t.soft_iron * (s.mag_ut.expect("mag") - t.hard_iron_ut))
        .collect();
    // 60 s at ~0.6 rad/s is a path of ~35 rad on the sphere: enough for 45° and 22° cells, not
    // for fine ones (the path length limits the coverage, as for a person waving a board).
    let coarse = sphere_coverage(&dirs, 2);
    let medium = sphere_coverage(&dirs, 4);
    println!(
        "demo: mag directions cover {:.0} % of 24 cells (45°), {:.0} % of 96 cells (22°)",
        coarse * 100.0,
        medium * 100.0
    );
    assert!(coarse >= 0.9, "coarse coverage {coarse}");
    assert!(medium >= 0.65, "medium coverage {medium}");
}

#[test]
fn demo_config_is_as_documented() {
    let c = demo_config();
    let out = simulate(&c).expect("valid");
    assert_eq!(out.samples.len(), 6000);
    assert_eq!(out.samples[0].time_secs.to_bits(), 0.0_f64.to_bits());
    assert!((out.samples[5999].time_secs - 59.99).abs() < 1e-12);
    assert_eq!(c.hard_iron_ut, Vector3::new(12.0, -8.0, 25.0));
    let s = c.soft_iron;
    assert_eq!(s, s.transpose(), "soft iron symmetric");
    assert!(
        s.symmetric_eigenvalues().iter().all(|&e| e > 0.0),
        "soft iron positive definite"
    );
    assert!(s[(0, 1)] != 0.0, "soft iron not diagonal");
    // Starts flat with z up: the accelerometer reads ≈ +1 g on z.
    let a0 = out.samples[0].accel_m_per_s2.expect("accel");
    assert!(
        (a0.z - imulab_core::STANDARD_GRAVITY_M_PER_S2).abs() < 0.1,
        "{a0}"
    );
}

#[test]
fn noise_has_the_configured_standard_deviation() {
    let config = SimConfig {
        duration_secs: 200.0,
        motion: imulab_core::sim::MotionConfig {
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 1e9,
            }],
            ..Default::default()
        },
        ..SimConfig::default()
    };
    let out = simulate(&config).expect("valid");
    let n = out.samples.len() as f64;
    let std = |f: &dyn Fn(&imulab_core::formats::ImuSample) -> f64| {
        let mean = out.samples.iter().map(f).sum::<f64>() / n;
        (out.samples
            .iter()
            .map(|s| (f(s) - mean).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    };
    let gyro = std(&|s| s.gyro_rad_per_s.expect("g").x);
    let accel = std(&|s| s.accel_m_per_s2.expect("a").y);
    let mag = std(&|s| s.mag_ut.expect("m").z);
    let rate_sqrt = config.rate_hz.sqrt();
    let rel = |got: f64, want: f64| (got / want - 1.0).abs();
    assert!(
        rel(
            gyro,
            config.gyro_noise_density_rad_per_s_sqrt_hz * rate_sqrt
        ) < 0.03,
        "{gyro}"
    );
    assert!(
        rel(
            accel,
            config.accel_noise_density_m_per_s2_sqrt_hz * rate_sqrt
        ) < 0.03,
        "{accel}"
    );
    assert!(rel(mag, config.mag_noise_ut) < 0.03, "{mag}");
}

#[test]
fn mag_sample_and_hold_repeats_values() {
    let config = SimConfig {
        mag_rate_hz: Some(20.0),
        duration_secs: 10.0,
        ..SimConfig::default()
    };
    let out = simulate(&config).expect("valid");
    let mags: Vec<Vector3<f64>> = out.samples.iter().map(|s| s.mag_ut.expect("mag")).collect();
    let changes = mags.windows(2).filter(|w| w[0] != w[1]).count();
    // 1000 samples at 100 Hz, a new reading every 5 samples: 199 changes after the first.
    assert_eq!(changes, 199);
    // Gyro and accel are fresh every sample.
    let gyro_changes = out
        .samples
        .windows(2)
        .filter(|w| w[0].gyro_rad_per_s != w[1].gyro_rad_per_s)
        .count();
    assert_eq!(gyro_changes, 999);
}

#[test]
fn jittered_timestamps_stay_increasing_and_consistent() {
    let config = SimConfig {
        timestamp_jitter_secs: 0.003,
        duration_secs: 20.0,
        ..biased_ideal()
    };
    let out = simulate(&config).expect("valid");
    let dts: Vec<f64> = out
        .samples
        .windows(2)
        .map(|w| w[1].time_secs - w[0].time_secs)
        .collect();
    assert!(dts.iter().all(|&dt| dt > 0.0039 && dt < 0.0161), "dt range");
    assert!(
        dts.iter().any(|&dt| (dt - 0.01).abs() > 0.001),
        "jitter visible"
    );
    let mut q = out.truth.earth_from_body[0];
    for k in 1..out.samples.len() {
        let g = out.samples[k].gyro_rad_per_s.expect("gyro") - config.gyro_bias_rad_per_s;
        q *= UnitQuaternion::from_scaled_axis(g * dts[k - 1]);
    }
    assert!(q.angle_to(out.truth.earth_from_body.last().expect("samples")) < 1e-10);
}

#[test]
fn bad_configs_are_errors_not_panics() {
    let bad = |c: SimConfig| simulate(&c).expect_err("must be rejected");
    assert!(matches!(
        bad(SimConfig {
            rate_hz: 0.0,
            ..SimConfig::default()
        }),
        SimError::InvalidParameter {
            name: "rate_hz",
            ..
        }
    ));
    assert!(matches!(
        bad(SimConfig {
            duration_secs: f64::NAN,
            ..SimConfig::default()
        }),
        SimError::InvalidParameter {
            name: "duration_secs",
            ..
        }
    ));
    assert!(matches!(
        bad(SimConfig {
            soft_iron: Matrix3::zeros(),
            ..SimConfig::default()
        }),
        SimError::SingularSoftIron { .. }
    ));
    assert!(matches!(
        bad(SimConfig {
            duration_secs: 1e12,
            ..SimConfig::default()
        }),
        SimError::TooManySamples {
            max: MAX_SAMPLES,
            ..
        }
    ));
    assert!(matches!(
        bad(SimConfig {
            gyro_bias_rad_per_s: Vector3::new(0.0, f64::INFINITY, 0.0),
            ..SimConfig::default()
        }),
        SimError::InvalidParameter {
            name: "gyro_bias_rad_per_s",
            ..
        }
    ));
    let mut c = SimConfig::default();
    c.motion.components_per_axis = 0;
    assert!(matches!(
        bad(c),
        SimError::InvalidParameter {
            name: "motion.components_per_axis",
            ..
        }
    ));
    let mut c = SimConfig::default();
    c.motion.max_frequency_hz = 0.001;
    assert!(matches!(
        bad(c),
        SimError::InvalidParameter {
            name: "motion.max_frequency_hz",
            ..
        }
    ));
    // Zero duration is fine: no samples.
    let empty = simulate(&SimConfig {
        duration_secs: 0.0,
        ..SimConfig::default()
    })
    .expect("valid");
    assert!(empty.samples.is_empty());
}
