//! Property tests (proptest) of the orientation conversions and the invariants of NXP's Sensor
//! Fusion Library user guide (sections 10.1–10.2): random rotations, random Euler triplets in all
//! 12 sequences × intrinsic/extrinsic with middle angles drawn log-uniformly close to gimbal
//! lock, axis-angle and rotation vectors.
//!
//! The deterministic sweeps in `rotation_euler.rs`, `rotation_algebra.rs` and `conventions.rs`
//! check fixed grids; these check the same statements on random inputs that proptest shrinks to
//! a minimal counterexample on failure. The PRNG seed is fixed (reproducible in CI); a failure is
//! also recorded in `prop_rotation.proptest-regressions` next to this file, which proptest
//! replays first on every later run.
//!
//! # Tolerances
//! In units of `EPS = f64::EPSILON` (2.2e-16), from the length of each computation:
//! - A matrix entry of a unit quaternion is `1 − 2(y² + z²)` or `2(xy ± wz)`: two products and
//!   two sums of numbers ≤ 1, so ≤ 4 EPS off, plus the quaternion's own rounding (≤ 2 EPS per
//!   component after normalisation, doubled by the products): ≤ 8 EPS. Entries of `RᵀR − I`
//!   are sums of three products of such entries: ≤ 3·2·8 + 3 ≈ 51 EPS → **`64 EPS`**; the
//!   determinant (six triple products) likewise ≤ 6·3·8 + 6 ≈ 150 EPS → **`256 EPS`**.
//! - A rotation recomputed through a conversion and back differs from the original by the
//!   rounding of both ends: each quaternion component ≤ ~8 EPS off, and the angle between two
//!   unit quaternions at distance `δ` is `2δ`, so **`ROT_TOL = 64 EPS`** (≈ 1.4e-14) for every
//!   chain of one or two conversions, `4 × ROT_TOL` for the chain through all representations.
//! - Euler angles near gimbal lock (middle angle `d` from ±π/2 or from 0/π): the first and third
//!   angles come from `atan2` of components of size ~`d/2` that carry an absolute rounding error
//!   of ~2 EPS, so each is off by up to ~`4 EPS/d`, and their sum and difference combine two
//!   such terms: **`16 EPS/d + 16 EPS`**. The middle angle is well-conditioned: **`16 EPS`**. The
//!   rotation itself is not ill-conditioned: `ROT_TOL` at every `d` above the lock threshold.
//! - At lock (`d ≤ GIMBAL_LOCK_THRESHOLD_RAD` = 1e-7) the third angle is set to 0 and the first
//!   solved from the rest, dropping its components off the first axis, which are
//!   `sin(c/2)·sin(d) ≤ d`: the rotation comes back within **`2d + ROT_TOL`**.

use imulab_core::rotation::{
    EulerKind, EulerSequence, GIMBAL_LOCK_THRESHOLD_RAD, angular_distance_rad,
    axis_angle_from_quat, canonical, euler_from_quat, hamilton_product, matrix_from_quat, quat_exp,
    quat_from_axis_angle, quat_from_euler, quat_from_matrix, quat_from_rotation_vector,
    quat_from_wxyz, quat_log, quat_to_wxyz, rotate_vector_qvq, rotation_vector_from_quat,
};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::f64::consts::{FRAC_PI_2, PI};

const EPS: f64 = f64::EPSILON;
const ROT_TOL: f64 = 64.0 * EPS;

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x1AB_5EED),
        ..Config::default()
    }
}

/// A unit quaternion from four components in [−1, 1) (rejecting near-zero ones): uniform
/// over the directions of the 4-D ball, so every rotation is reachable.
fn unit_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("norm ≥ 0.1", |c| {
            c.iter().map(|x| x * x).sum::<f64>() >= 0.01
        })
        .prop_map(|c| UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3])))
}

fn vector() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-100.0f64..100.0).prop_map(Vector3::from)
}

fn to_matrix3(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

fn max_abs_diff(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).amax()
}

/// Wrap into (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

const KINDS: [EulerKind; 2] = [EulerKind::Intrinsic, EulerKind::Extrinsic];

/// An Euler triplet in the principal range of its sequence; `lock_distance` is how far the
/// middle angle is from gimbal lock. Half the cases draw that distance log-uniformly in
/// [1e-12, 1] rad (both sides of the 1e-7 lock threshold), half uniformly over the whole range.
#[derive(Clone, Copy, Debug)]
struct Triplet {
    sequence: EulerSequence,
    kind: EulerKind,
    angles: [f64; 3],
    lock_distance: f64,
}

fn triplet() -> impl Strategy<Value = Triplet> {
    (
        0..12usize,
        0..2usize,
        -PI..PI,
        -PI..PI,
        prop_oneof![(-12.0f64..0.0).prop_map(|e| 10f64.powf(e)), 0.0..FRAC_PI_2],
        any::<bool>(),
    )
        .prop_map(|(s, k, a, c, d, other_side)| {
            let sequence = EulerSequence::ALL[s];
            let b = if sequence.is_proper() {
                if other_side { PI - d } else { d }
            } else if other_side {
                -(FRAC_PI_2 - d)
            } else {
                FRAC_PI_2 - d
            };
            // The distance of the b actually represented.
            let lock_distance = if sequence.is_proper() {
                b.min(PI - b)
            } else {
                FRAC_PI_2 - b.abs()
            };
            Triplet {
                sequence,
                kind: KINDS[k],
                angles: [wrap(a), b, wrap(c)],
                lock_distance,
            }
        })
}

proptest! {
    #![proptest_config(config(512))]

    /// R orthonormal with det +1; q and −q the same rotation (section 10.2, Eqn. 16), bit for bit
    /// in the matrix (each entry is a product of two components); matrix → quaternion (Shepperd)
    /// recovers q up to sign at every angle, 180° included.
    #[test]
    fn matrix_is_a_rotation_and_round_trips(q in unit_quat()) {
        let m = to_matrix3(&matrix_from_quat(&q));
        prop_assert!(max_abs_diff(&(m.transpose() * m), &Matrix3::identity()) <= 64.0 * EPS);
        prop_assert!((m.determinant() - 1.0).abs() <= 256.0 * EPS);
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        prop_assert_eq!(matrix_from_quat(&q), matrix_from_quat(&neg));
        let back = quat_from_matrix(&matrix_from_quat(&q));
        prop_assert!(angular_distance_rad(&q, &back) <= ROT_TOL);
        prop_assert!(back.w >= 0.0, "canonical sign w ≥ 0");
        // Also as quaternions: the component-wise distance to q or to −q.
        let d = (back.coords - q.coords).amax().min((back.coords + q.coords).amax());
        prop_assert!(d <= 32.0 * EPS, "{d:e}");
        // The scalar-first external order crosses nalgebra's storage (renormalised: ≤ 2 EPS).
        prop_assert!((quat_from_wxyz(quat_to_wxyz(&q)).coords - q.coords).amax() <= 2.0 * EPS);
    }

    /// Rotating a vector three ways agrees (section 10.2, point 4: `W = qVq*`, nalgebra, the
    /// matrix), and `−q` rotates it the same way.
    #[test]
    fn vector_rotation_three_ways(q in unit_quat(), v in vector()) {
        let m = to_matrix3(&matrix_from_quat(&q));
        let by_q = q * v;
        let by_m = m * v;
        let by_qvq = Vector3::from(rotate_vector_qvq(quat_to_wxyz(&q), [v.x, v.y, v.z]));
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        // |v| ≤ 173: each way ≤ ~16 EPS·|v| off.
        let tol = 32.0 * EPS * v.norm().max(1.0);
        prop_assert!((by_q - by_m).amax() <= tol);
        prop_assert!((by_q - by_qvq).amax() <= tol);
        prop_assert!((by_q - neg * v).amax() <= tol);
        // A rotation keeps lengths.
        prop_assert!((by_q.norm() - v.norm()).abs() <= tol);
    }

    /// Composition: `a_from_c = a_from_b ⊗ b_from_c` maps c-coordinates to a-coordinates, its
    /// matrix is the matrix product (section 10.2, point 5: `q = q2·q1` applies q1 first), the
    /// user guide's Hamilton product (Eqn. 11) is nalgebra's, and `(pq)* = q*p*` (Eqn. 13).
    #[test]
    fn composition_matches_the_matrix_product(
        a_from_b in unit_quat(), b_from_c in unit_quat(), v_c in vector()
    ) {
        let a_from_c = a_from_b * b_from_c;
        let tol_v = 32.0 * EPS * v_c.norm().max(1.0);
        prop_assert!((a_from_c * v_c - a_from_b * (b_from_c * v_c)).amax() <= tol_v);
        let product = to_matrix3(&matrix_from_quat(&a_from_b))
            * to_matrix3(&matrix_from_quat(&b_from_c));
        prop_assert!(max_abs_diff(&to_matrix3(&matrix_from_quat(&a_from_c)), &product) <= 64.0 * EPS);
        let by_formula = hamilton_product(quat_to_wxyz(&a_from_b), quat_to_wxyz(&b_from_c));
        let ours = quat_to_wxyz(&a_from_c);
        for (s, o) in by_formula.iter().zip(ours) {
            prop_assert!((s - o).abs() <= 8.0 * EPS);
        }
        // (pq)⁻¹ = q⁻¹p⁻¹: c_from_a.
        let c_from_a = b_from_c.inverse() * a_from_b.inverse();
        prop_assert!(angular_distance_rad(&c_from_a, &a_from_c.inverse()) <= ROT_TOL);
        // Inverse is the transpose.
        let mt = to_matrix3(&matrix_from_quat(&a_from_c.inverse()));
        prop_assert!(max_abs_diff(&mt, &to_matrix3(&matrix_from_quat(&a_from_c)).transpose()) <= 32.0 * EPS);
    }

    /// Euler → quaternion → Euler in every sequence and kind, close to gimbal lock included:
    /// ranges, the rotation, the angles with the conditioning bound, the lock flag and rule.
    #[test]
    fn euler_round_trips_near_gimbal_lock(t in triplet()) {
        let Triplet { sequence, kind, angles, lock_distance: d } = t;
        let q = quat_from_euler(sequence, kind, angles);
        let e = euler_from_quat(&q, sequence, kind);
        let [ea, eb, ec] = e.angles_rad;
        prop_assert!(ea > -PI && ea <= PI && ec > -PI && ec <= PI, "{:?}", e);
        if sequence.is_proper() {
            prop_assert!((0.0..=PI).contains(&eb));
        } else {
            prop_assert!((-FRAC_PI_2..=FRAC_PI_2).contains(&eb));
        }
        let back = quat_from_euler(sequence, kind, e.angles_rad);
        let err = angular_distance_rad(&q, &back);
        // The flag, away from a 1e-12 band around the threshold where the middle angle's own
        // rounding (≤ 16 EPS ≈ 4e-15) could tip it either way.
        if (d - GIMBAL_LOCK_THRESHOLD_RAD).abs() > 1e-12 {
            prop_assert_eq!(e.gimbal_lock, d <= GIMBAL_LOCK_THRESHOLD_RAD, "d = {:e}", d);
        }
        if e.gimbal_lock {
            prop_assert_eq!(ec.to_bits(), 0.0f64.to_bits(), "third angle 0 at lock");
            prop_assert!(err <= 2.0 * d + ROT_TOL, "locked: {err:e} at d = {d:e}");
        } else {
            prop_assert!(err <= ROT_TOL, "rotation {err:e} at d = {d:e}");
            prop_assert!((eb - angles[1]).abs() <= 16.0 * EPS, "middle {:e}", eb - angles[1]);
            let tol = 16.0 * EPS / d + 16.0 * EPS;
            let (da, dc) = (wrap(ea - angles[0]).abs(), wrap(ec - angles[2]).abs());
            prop_assert!(da <= tol && dc <= tol, "first {da:e}, third {dc:e}, bound {tol:e} at d = {d:e}");
        }
        // Extrinsic (i, j, k) with (a, b, c) is intrinsic (k, j, i) with (c, b, a).
        let other = match kind {
            EulerKind::Intrinsic => EulerKind::Extrinsic,
            EulerKind::Extrinsic => EulerKind::Intrinsic,
        };
        let swapped = quat_from_euler(sequence.reversed(), other, [angles[2], angles[1], angles[0]]);
        prop_assert!(angular_distance_rad(&q, &swapped) <= ROT_TOL);
    }

    /// Any rotation → Euler angles (any sequence and kind) → the same rotation.
    #[test]
    fn random_rotations_through_every_sequence(q in unit_quat(), s in 0..12usize, k in 0..2usize) {
        let e = euler_from_quat(&q, EulerSequence::ALL[s], KINDS[k]);
        let err = angular_distance_rad(&q, &e.to_quat());
        // Random rotations land within 1e-7 of lock with probability ~1e-7: the locked bound
        // is the worst case.
        prop_assert!(err <= 2.0 * GIMBAL_LOCK_THRESHOLD_RAD + ROT_TOL, "{err:e}");
        if !e.gimbal_lock {
            prop_assert!(err <= ROT_TOL, "{err:e}");
        }
    }

    /// Axis-angle and rotation vector round trips (section 10.2, Eqn. 3:
    /// `q = cos(α/2) + u·sin(α/2)`), exp/log.
    #[test]
    fn axis_angle_and_rotation_vector_round_trip(
        axis in prop::array::uniform3(-1.0f64..1.0).prop_filter("axis not tiny", |a| {
            a.iter().map(|x| x * x).sum::<f64>() > 1e-4
        }),
        angle in 0.0..PI,
        turns in -2i32..=2,
    ) {
        let axis = Vector3::from(axis).normalize();
        let q = quat_from_axis_angle(axis, angle).map_err(|e| TestCaseError::fail(e.to_string()))?;
        // The scalar part is cos(α/2).
        prop_assert!((q.w.abs() - (angle / 2.0).cos()).abs() <= 4.0 * EPS);
        let aa = axis_angle_from_quat(&q);
        prop_assert!((aa.angle_rad - angle).abs() <= 8.0 * EPS);
        // The axis is ill-conditioned near 0 (its components are sin(α/2)·u, each ~EPS off):
        // ≤ 4 EPS / sin(α/2); near π it is well defined (w → 0 does not matter).
        if angle > 1e-6 {
            let tol = 4.0 * EPS / (angle / 2.0).sin() + 4.0 * EPS;
            prop_assert!((aa.axis - axis).amax() <= tol, "axis {:e} > {:e}", (aa.axis - axis).amax(), tol);
        }
        // Rotation vector: any length, wrapped by whole turns, is the same rotation.
        let v = axis * (angle + 2.0 * PI * f64::from(turns));
        let qv = quat_from_rotation_vector(v).map_err(|e| TestCaseError::fail(e.to_string()))?;
        // The extra turns scale the argument's rounding: |v| ≤ 5π.
        prop_assert!(angular_distance_rad(&q, &qv) <= ROT_TOL * (1.0 + f64::from(turns.abs())));
        let rv = rotation_vector_from_quat(&q);
        prop_assert!((rv - axis * angle).amax() <= 16.0 * EPS + 8.0 * EPS * angle);
        // exp(log q) = q up to sign; 2·log q is the rotation vector.
        let back = quat_exp(quat_log(&q));
        prop_assert!(angular_distance_rad(&q, &back) <= ROT_TOL);
        prop_assert!((quat_log(&q) * 2.0 - rv).amax() <= 16.0 * EPS);
    }

    /// One rotation through every representation in turn: quaternion → matrix → quaternion →
    /// Euler (random sequence and kind) → quaternion → axis-angle → quaternion → rotation
    /// vector → quaternion; the same rotation at the end, and canonical() picks w ≥ 0.
    #[test]
    fn through_all_representations(q in unit_quat(), s in 0..12usize, k in 0..2usize) {
        let q1 = quat_from_matrix(&matrix_from_quat(&q));
        let e = euler_from_quat(&q1, EulerSequence::ALL[s], KINDS[k]);
        let q2 = e.to_quat();
        let aa = axis_angle_from_quat(&q2);
        let q3 = quat_from_axis_angle(aa.axis, aa.angle_rad)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let q4 = quat_from_rotation_vector(rotation_vector_from_quat(&q3))
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let lock = if e.gimbal_lock { 2.0 * GIMBAL_LOCK_THRESHOLD_RAD } else { 0.0 };
        let err = angular_distance_rad(&q, &q4);
        prop_assert!(err <= 4.0 * ROT_TOL + lock, "{err:e}");
        let c = canonical(&q4);
        prop_assert!(c.w >= 0.0);
        prop_assert!(angular_distance_rad(&c, &q4) <= ROT_TOL);
    }
}
