//! Euler angles in all 12 sequences, intrinsic and extrinsic: round trips, ranges, gimbal lock,
//! and glam's `EulerRot` as an independent oracle.

use imulab_core::rotation::{
    EulerKind, EulerSequence, angular_distance_rad, axis_rotation, euler_from_quat,
    quat_from_euler, quat_from_ypr, ypr_from_quat,
};
use nalgebra::{Quaternion, UnitQuaternion};
use std::f64::consts::{FRAC_PI_2, PI};

const KINDS: [EulerKind; 2] = [EulerKind::Intrinsic, EulerKind::Extrinsic];

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Middle angles: a 15° sweep over the principal range plus 0.001°, 0.01°, 0.1° and 1° on both
/// sides of each singularity (the outside ones leave the principal range: only the rotation can
/// round-trip there, the triplet comes back in its equivalent principal form).
fn middles(seq: EulerSequence) -> Vec<f64> {
    let step = 15f64.to_radians();
    let offsets: Vec<f64> = [0.001f64, 0.01, 0.1, 1.0]
        .iter()
        .flat_map(|d| [d.to_radians(), -d.to_radians()])
        .collect();
    let (sweep, locks): (Vec<f64>, [f64; 2]) = if seq.is_proper() {
        ((0..=12).map(|i| f64::from(i) * step).collect(), [0.0, PI])
    } else {
        (
            (-6..=6).map(|i| f64::from(i) * step).collect(),
            [FRAC_PI_2, -FRAC_PI_2],
        )
    };
    sweep
        .into_iter()
        .chain(
            locks
                .iter()
                .flat_map(|l| offsets.iter().map(move |o| l + o)),
        )
        .collect()
}

/// Whether a middle angle is inside the principal range.
fn in_range(seq: EulerSequence, b: f64) -> bool {
    if seq.is_proper() {
        (0.0..=PI).contains(&b)
    } else {
        (-FRAC_PI_2..=FRAC_PI_2).contains(&b)
    }
}

/// Distance of a middle angle from gimbal lock.
fn lock_distance(seq: EulerSequence, b: f64) -> f64 {
    if seq.is_proper() {
        b.abs().min((PI - b).abs())
    } else {
        (FRAC_PI_2 - b.abs()).abs()
    }
}

#[test]
fn round_trips_in_every_sequence_and_kind() {
    let step = 15f64.to_radians();
    let outer: Vec<f64> = (-11..=12).map(|i| f64::from(i) * step).collect();
    let (mut worst_rot, mut worst_far, mut worst_near) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut cases = 0usize;
    for seq in EulerSequence::ALL {
        for kind in KINDS {
            for &b in &middles(seq) {
                for &a in &outer {
                    for &c in &outer {
                        let q = quat_from_euler(seq, kind, [a, b, c]);
                        let e = euler_from_quat(&q, seq, kind);
                        cases += 1;
                        let [ea, eb, ec] = e.angles_rad;
                        assert!(ea.is_finite() && eb.is_finite() && ec.is_finite());
                        // Principal ranges.
                        assert!(ea > -PI && ea <= PI && ec > -PI && ec <= PI);
                        if seq.is_proper() {
                            assert!((0.0..=PI).contains(&eb));
                        } else {
                            assert!((-FRAC_PI_2..=FRAC_PI_2).contains(&eb));
                        }
                        let back = quat_from_euler(seq, kind, e.angles_rad);
                        worst_rot = worst_rot.max(angular_distance_rad(&q, &back));
                        let d = lock_distance(seq, b);
                        let lock = d < 1e-9;
                        assert_eq!(e.gimbal_lock, lock, "{seq} {kind:?} b = {b}");
                        if lock {
                            assert_eq!(ec.to_bits(), 0.0_f64.to_bits(), "third angle 0 at lock");
                            continue;
                        }
                        if !in_range(seq, b) {
                            continue;
                        }
                        let err = [wrap(ea - a), eb - b, wrap(ec - c)]
                            .iter()
                            .fold(0.0_f64, |m, x| m.max(x.abs()));
                        if d >= 1f64.to_radians() {
                            worst_far = worst_far.max(err);
                        } else {
                            worst_near = worst_near.max(err);
                        }
                    }
                }
            }
        }
    }
    println!(
        "{cases} cases: rotation round trip ≤ {worst_rot:e} rad; angles ≤ {worst_far:e} rad (≥ 1° from lock), ≤ {worst_near:e} rad (0.001°–0.1° from lock)"
    );
    assert!(worst_rot <= 1e-12, "rotation round trip {worst_rot}");
    assert!(worst_far <= 1e-12, "angle round trip {worst_far}");
    // 0.001° from the lock the separate first/third angles are ill-conditioned by
    // 1/sin(distance) ≈ 5.7e4 (the rotation itself is not): 1e-16 · 5.7e4 ≈ 6e-12 per rounding.
    assert!(
        worst_near <= 1e-10,
        "angle round trip near lock {worst_near}"
    );
}

#[test]
fn random_quaternions_round_trip() {
    // Deterministic pseudo-random unit quaternions (a simple LCG: the test must not depend on
    // the simulator's generator).
    let mut state = 0x1234_5678_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut worst = 0.0_f64;
    for _ in 0..2000 {
        let q = UnitQuaternion::from_quaternion(Quaternion::new(next(), next(), next(), next()));
        for seq in EulerSequence::ALL {
            for kind in KINDS {
                let e = euler_from_quat(&q, seq, kind);
                worst = worst.max(angular_distance_rad(&q, &e.to_quat()));
            }
        }
    }
    println!("random quaternions: rotation round trip ≤ {worst:e} rad");
    assert!(worst < 1e-12);
}

#[test]
fn definitions_intrinsic_and_extrinsic() {
    let (a, b, c) = (0.3, -0.8, 1.9);
    for seq in EulerSequence::ALL {
        let [i, j, k] = seq.axes();
        let intrinsic = axis_rotation(i, a) * axis_rotation(j, b) * axis_rotation(k, c);
        let extrinsic = axis_rotation(k, c) * axis_rotation(j, b) * axis_rotation(i, a);
        assert!(
            angular_distance_rad(
                &quat_from_euler(seq, EulerKind::Intrinsic, [a, b, c]),
                &intrinsic
            ) < 1e-15
        );
        assert!(
            angular_distance_rad(
                &quat_from_euler(seq, EulerKind::Extrinsic, [a, b, c]),
                &extrinsic
            ) < 1e-15
        );
        // Extrinsic (i, j, k) with (a, b, c) = intrinsic (k, j, i) with (c, b, a).
        let rev = quat_from_euler(seq.reversed(), EulerKind::Intrinsic, [c, b, a]);
        assert!(angular_distance_rad(&rev, &extrinsic) < 1e-15);
    }
    // Intrinsic ZYX is yaw, pitch, roll.
    let q = quat_from_euler(EulerSequence::ZYX, EulerKind::Intrinsic, [a, b, c]);
    assert!(angular_distance_rad(&q, &quat_from_ypr(a, b, c)) < 1e-15);
    let ypr = ypr_from_quat(&q);
    assert!(
        (ypr.yaw_rad - a).abs() < 1e-14
            && (ypr.pitch_rad - b).abs() < 1e-14
            && (ypr.roll_rad - c).abs() < 1e-14
    );
}

#[test]
fn gimbal_lock_is_flagged_with_third_angle_zero() {
    for seq in EulerSequence::ALL {
        let locks: Vec<f64> = if seq.is_proper() {
            vec![0.0, PI]
        } else {
            vec![FRAC_PI_2, -FRAC_PI_2]
        };
        for kind in KINDS {
            for &b in &locks {
                for (a, c) in [(0.4, 0.0), (0.4, 1.1), (-2.9, 2.5), (PI, PI)] {
                    let q = quat_from_euler(seq, kind, [a, b, c]);
                    let e = euler_from_quat(&q, seq, kind);
                    assert!(e.gimbal_lock, "{seq} {kind:?} ({a}, {b}, {c})");
                    assert_eq!(e.angles_rad[2].to_bits(), 0.0_f64.to_bits());
                    assert!(e.gimbal_lock_distance_rad() < 1e-7);
                    let back = e.to_quat();
                    let err = angular_distance_rad(&q, &back);
                    assert!(err < 1e-12, "{seq} {kind:?} ({a}, {b}, {c}): {err}");
                }
            }
        }
    }
}

#[test]
fn the_gimbal_lock_meter_reads_the_middle_angles_distance() {
    // Away from lock the meter reads how far the middle angle is from it, in every sequence
    // and kind: 10° from lock reads 10°, 60° from lock reads 60°.
    for seq in EulerSequence::ALL {
        for kind in KINDS {
            for away_deg in [10.0_f64, 60.0] {
                let away = away_deg.to_radians();
                let b = if seq.is_proper() {
                    PI - away
                } else {
                    away - FRAC_PI_2
                };
                let e = euler_from_quat(&quat_from_euler(seq, kind, [0.3, b, -0.2]), seq, kind);
                let d = e.gimbal_lock_distance_rad();
                assert!((d - away).abs() < 1e-9, "{seq} {kind:?} {away_deg}°: {d}");
            }
        }
    }
}

#[test]
fn the_yaw_pitch_roll_meter_reads_the_pitchs_distance_from_lock() {
    for (pitch_deg, want_deg) in [(80.0_f64, 10.0_f64), (-30.0, 60.0), (0.0, 90.0)] {
        let q = quat_from_ypr(0.7, pitch_deg.to_radians(), -0.4);
        let d = ypr_from_quat(&q).gimbal_lock_distance_rad().to_degrees();
        assert!((d - want_deg).abs() < 1e-9, "pitch {pitch_deg}°: {d}°");
    }
}

#[test]
fn yaw_pitch_roll_read_out_in_degrees_in_their_order() {
    // Heading 30° east of north, nose 45° down, right wing 60° down: Rz(30°)·Ry(−45°)·Rx(60°).
    let q = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 30f64.to_radians())
        * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), (-45f64).to_radians())
        * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), 60f64.to_radians());
    let [yaw, pitch, roll] = ypr_from_quat(&q).to_degrees();
    assert!((yaw - 30.0).abs() < 1e-12, "yaw {yaw}°");
    assert!((pitch + 45.0).abs() < 1e-12, "pitch {pitch}°");
    assert!((roll - 60.0).abs() < 1e-12, "roll {roll}°");
}

#[test]
fn names_parse() {
    for seq in EulerSequence::ALL {
        assert_eq!(seq.name().parse::<EulerSequence>(), Ok(seq));
        assert_eq!(seq.name().to_lowercase().parse::<EulerSequence>(), Ok(seq));
        assert_eq!(EulerSequence::from_axes(seq.axes()), Some(seq));
        assert_eq!(seq.reversed().reversed(), seq);
        // `Display` writes the name.
        assert_eq!(seq.to_string(), seq.name());
    }
    assert_eq!(EulerSequence::ZXZ.to_string(), "ZXZ");
    assert!("XXY".parse::<EulerSequence>().is_err());
    assert!("".parse::<EulerSequence>().is_err());
    assert_eq!(
        EulerSequence::ALL.iter().filter(|s| s.is_proper()).count(),
        6
    );
}

fn glam_rot(seq: EulerSequence, kind: EulerKind) -> glam::EulerRot {
    use EulerSequence as S;
    use glam::EulerRot as G;
    match (seq, kind) {
        (S::XYZ, EulerKind::Intrinsic) => G::XYZ,
        (S::XZY, EulerKind::Intrinsic) => G::XZY,
        (S::YXZ, EulerKind::Intrinsic) => G::YXZ,
        (S::YZX, EulerKind::Intrinsic) => G::YZX,
        (S::ZXY, EulerKind::Intrinsic) => G::ZXY,
        (S::ZYX, EulerKind::Intrinsic) => G::ZYX,
        (S::XYX, EulerKind::Intrinsic) => G::XYX,
        (S::XZX, EulerKind::Intrinsic) => G::XZX,
        (S::YXY, EulerKind::Intrinsic) => G::YXY,
        (S::YZY, EulerKind::Intrinsic) => G::YZY,
        (S::ZXZ, EulerKind::Intrinsic) => G::ZXZ,
        (S::ZYZ, EulerKind::Intrinsic) => G::ZYZ,
        (S::XYZ, EulerKind::Extrinsic) => G::XYZEx,
        (S::XZY, EulerKind::Extrinsic) => G::XZYEx,
        (S::YXZ, EulerKind::Extrinsic) => G::YXZEx,
        (S::YZX, EulerKind::Extrinsic) => G::YZXEx,
        (S::ZXY, EulerKind::Extrinsic) => G::ZXYEx,
        (S::ZYX, EulerKind::Extrinsic) => G::ZYXEx,
        (S::XYX, EulerKind::Extrinsic) => G::XYXEx,
        (S::XZX, EulerKind::Extrinsic) => G::XZXEx,
        (S::YXY, EulerKind::Extrinsic) => G::YXYEx,
        (S::YZY, EulerKind::Extrinsic) => G::YZYEx,
        (S::ZXZ, EulerKind::Extrinsic) => G::ZXZEx,
        (S::ZYZ, EulerKind::Extrinsic) => G::ZYZEx,
    }
}

#[test]
fn glam_agrees_in_all_24_variants() {
    let step = 15f64.to_radians();
    let (mut worst_build, mut worst_extract) = (0.0_f64, 0.0_f64);
    for seq in EulerSequence::ALL {
        for kind in KINDS {
            let g = glam_rot(seq, kind);
            for &b in &middles(seq) {
                for ia in -11..=12 {
                    for ic in -11..=12 {
                        let (a, c) = (f64::from(ia) * step, f64::from(ic) * step);
                        // Building: glam's f32 quaternion vs ours.
                        let gq = glam::Quat::from_euler(g, a as f32, b as f32, c as f32);
                        let ours = quat_from_euler(seq, kind, [a, b, c]);
                        let gq = UnitQuaternion::from_quaternion(Quaternion::new(
                            f64::from(gq.w),
                            f64::from(gq.x),
                            f64::from(gq.y),
                            f64::from(gq.z),
                        ));
                        worst_build = worst_build.max(angular_distance_rad(&gq, &ours));
                        // Extracting: away from lock, glam's angles (f32) equal ours.
                        if lock_distance(seq, b) < 1f64.to_radians() {
                            continue;
                        }
                        let (x, y, z) =
                            glam::Quat::from_euler(g, a as f32, b as f32, c as f32).to_euler(g);
                        let e = euler_from_quat(&ours, seq, kind).angles_rad;
                        // glam may return the other equivalent triplet (for proper sequences
                        // a negative middle angle): map it into the principal range first.
                        let (x, y, z) = (f64::from(x), f64::from(y), f64::from(z));
                        let glam_principal = if seq.is_proper() && y < 0.0 {
                            [x + PI, -y, z + PI]
                        } else if !seq.is_proper() && y.abs() > FRAC_PI_2 {
                            [x + PI, PI.copysign(y) - y, z + PI]
                        } else {
                            [x, y, z]
                        };
                        let d = [
                            wrap(e[0] - glam_principal[0]),
                            e[1] - glam_principal[1],
                            wrap(e[2] - glam_principal[2]),
                        ];
                        let err = d.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
                        if err > 5e-5 && worst_extract <= 5e-5 {
                            println!(
                                "{seq} {kind:?} ({a}, {b}, {c}): ours {e:?} glam ({x}, {y}, {z})"
                            );
                        }
                        worst_extract = worst_extract.max(err);
                    }
                }
            }
        }
    }
    println!("glam (f32) vs imulab: build ≤ {worst_build:e} rad, extract ≤ {worst_extract:e} rad");
    assert!(worst_build < 1e-6);
    // f32 input, 1° from the lock: conditioning 1/sin(1°) ≈ 57 on f32 rounding.
    assert!(worst_extract < 5e-5);
}
