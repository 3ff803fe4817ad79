//! The quaternion and matrix equations of NXP's Sensor Fusion Library user guide (sections
//! 10.1–10.2), each computed and checked against nalgebra or an independent construction.

use imulab_core::rotation::frame::{
    c_rpy, c_ypr, frame_rotation_x, frame_rotation_y, frame_rotation_z, transpose,
};
use imulab_core::rotation::ops::{
    self, matrix_product, matrix_vector, rotate_vector_qvq_pure, table26_counts,
};
use imulab_core::rotation::{
    RotationError, angular_distance_rad, axis_angle_between, axis_angle_from_quat, canonical,
    checked_quat_from_matrix, conjugate, continuous_with, hamilton_product, inverse,
    matrix_from_quat, quat_exp, quat_from_axis_angle, quat_from_matrix, quat_from_rotation_vector,
    quat_from_wxyz, quat_from_ypr, quat_log, quat_to_wxyz, rotate_vector_qvq,
    rotation_vector_from_quat, slerp, unwrap_signs,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Deterministic pseudo-random numbers in [−1, 1) (LCG; independent of the simulator).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn quat(&mut self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(Quaternion::new(
            self.next(),
            self.next(),
            self.next(),
            self.next(),
        ))
    }
    fn vec(&mut self) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next())
    }
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn hamilton_product_conjugate_inverse() {
    let mut r = Lcg(1);
    for _ in 0..1000 {
        let (p, q) = (r.quat(), r.quat());
        let (pw, qw) = (quat_to_wxyz(&p), quat_to_wxyz(&q));
        // Eqn. 11 vs nalgebra's product.
        assert!(max_abs(&hamilton_product(pw, qw), &quat_to_wxyz(&(p * q))) < 1e-15);
        // Not commutative (for generic p, q).
        assert!(max_abs(&hamilton_product(pw, qw), &hamilton_product(qw, pw)) > 1e-6);
        // Eqn. 13: (pq)* = q* p*.
        assert!(
            max_abs(
                &conjugate(hamilton_product(pw, qw)),
                &hamilton_product(conjugate(qw), conjugate(pw))
            ) < 1e-15
        );
        // Eqn. 14: q + q* = 2 q0.
        let c = conjugate(qw);
        let sum: Vec<f64> = qw.iter().zip(&c).map(|(a, b)| a + b).collect();
        assert!(max_abs(&sum, &[2.0 * qw[0], 0.0, 0.0, 0.0]) < 1e-15);
        // Eqn. 15: q⁻¹ = q* for unit q, and q q⁻¹ = 1.
        let inv = inverse(qw).expect("non-zero");
        assert!(max_abs(&inv, &c) < 1e-15);
        assert!(max_abs(&hamilton_product(qw, inv), &[1.0, 0.0, 0.0, 0.0]) < 1e-15);
        // Eqn. 16: q and −q rotate alike.
        let v = r.vec();
        let neg = quat_from_wxyz(qw.map(|x| -x));
        assert!((neg * v - q * v).norm() < 1e-14);
    }
    // Non-unit inverse, and no inverse of zero.
    let q = [2.0, 0.0, 0.0, 0.0];
    assert!(max_abs(&inverse(q).expect("non-zero"), &[0.5, 0.0, 0.0, 0.0]) < 1e-16);
    assert!(inverse([0.0; 4]).is_none());
    assert!(inverse([f64::NAN, 0.0, 0.0, 0.0]).is_none());
}

#[test]
fn vector_rotation_three_ways() {
    let mut r = Lcg(2);
    for _ in 0..1000 {
        let q = r.quat();
        let v = r.vec();
        let qw = quat_to_wxyz(&q);
        let w_qvq = rotate_vector_qvq(qw, [v.x, v.y, v.z]);
        let w_pure = rotate_vector_qvq_pure(qw, [v.x, v.y, v.z]);
        let w_mat = matrix_vector(&matrix_from_quat(&q), [v.x, v.y, v.z]);
        let w_na = q * v;
        for w in [w_qvq, w_pure, w_mat] {
            assert!(max_abs(&w, w_na.as_slice()) < 1e-14);
        }
    }
}

#[test]
fn composition_order() {
    // q = q2 ⊗ q1: q1 first. Matrices compose the same way.
    let q1 = quat_from_ypr(0.5, 0.0, 0.0);
    let q2 = quat_from_ypr(0.0, 0.0, 0.7);
    let v = Vector3::new(1.0, 2.0, 3.0);
    assert!(((q2 * q1) * v - q2 * (q1 * v)).norm() < 1e-14);
    let m = matrix_product(&matrix_from_quat(&q2), &matrix_from_quat(&q1));
    assert!(
        max_abs(
            m.as_flattened(),
            matrix_from_quat(&(q2 * q1)).as_flattened()
        ) < 1e-15
    );
    assert!(
        angular_distance_rad(&(q2 * q1), &(q1 * q2)) > 0.1,
        "order matters"
    );
}

#[test]
fn matrix_quaternion_round_trips_at_all_angles() {
    let mut r = Lcg(3);
    let mut worst = 0.0_f64;
    let axes: Vec<Vector3<f64>> = (0..200)
        .map(|_| r.vec())
        .chain([Vector3::x(), Vector3::y(), Vector3::z()])
        .collect();
    let angles = [
        0.0,
        1e-12,
        1e-6,
        0.5,
        1.0,
        2.0,
        3.0,
        PI - 1e-6,
        PI - 1e-9,
        PI - 1e-12,
        PI,
    ];
    for axis in &axes {
        for &angle in &angles {
            let q = quat_from_axis_angle(*axis, angle).expect("valid axis");
            let m = matrix_from_quat(&q);
            let back = quat_from_matrix(&m);
            worst = worst.max(angular_distance_rad(&q, &back));
            assert!(back.w >= 0.0);
            // Eqn. 18 written out (correctly) equals nalgebra's matrix.
            let na = q.to_rotation_matrix();
            for (i, row) in m.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    assert!((x - na[(i, j)]).abs() < 1e-15);
                }
            }
        }
    }
    println!("matrix → quaternion round trip ≤ {worst:e} rad (Shepperd)");
    assert!(worst < 1e-12);

    // Section 10.2's Eqn. 17 (divide by 4·q0) fails near 180°: show it, so the choice is justified.
    let q = quat_from_axis_angle(Vector3::new(1.0, 2.0, 3.0), PI - 1e-9).expect("valid");
    let m = matrix_from_quat(&q);
    let q0 = 0.5 * (m[0][0] + m[1][1] + m[2][2] + 1.0).max(0.0).sqrt();
    let eqn17 = UnitQuaternion::from_quaternion(Quaternion::new(
        q0,
        (m[2][1] - m[1][2]) / (4.0 * q0),
        (m[0][2] - m[2][0]) / (4.0 * q0),
        (m[1][0] - m[0][1]) / (4.0 * q0),
    ));
    let naive_err = angular_distance_rad(&eqn17, &q);
    let robust_err = angular_distance_rad(&quat_from_matrix(&m), &q);
    println!("at 180° − 1e-9 rad: Eqn. 17 error {naive_err:e} rad, Shepperd {robust_err:e} rad");
    // Eqn. 17 divides by ~0 here (NaN) or loses most digits; Shepperd's choice does not.
    assert!(
        naive_err.is_nan() || naive_err > 1e-6,
        "Eqn. 17 unexpectedly fine: {naive_err}"
    );
    assert!(robust_err < 1e-12);
}

#[test]
fn checked_matrix_rejects_non_rotations() {
    let good = matrix_from_quat(&quat_from_ypr(0.3, 0.2, 0.1));
    assert!(checked_quat_from_matrix(&good, 1e-6).is_ok());
    let mut noisy = good;
    noisy[0][1] += 1e-9;
    assert!(checked_quat_from_matrix(&noisy, 1e-6).is_ok());
    // The bound is inclusive: an exact rotation passes even a zero tolerance.
    let quarter_turn_z = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(checked_quat_from_matrix(&quarter_turn_z, 0.0).is_ok());
    let scaled = good.map(|row| row.map(|x| 1.01 * x));
    assert!(matches!(
        checked_quat_from_matrix(&scaled, 1e-6),
        Err(RotationError::NotARotation { .. })
    ));
    let mut reflected = good;
    reflected[2] = reflected[2].map(|x| -x);
    assert!(matches!(
        checked_quat_from_matrix(&reflected, 1e-6),
        Err(RotationError::NotARotation { determinant, .. }) if determinant < 0.0
    ));
    let mut nan = good;
    nan[1][1] = f64::NAN;
    assert!(matches!(
        checked_quat_from_matrix(&nan, 1e-6),
        Err(RotationError::NotFinite { .. })
    ));
}

#[test]
fn axis_angle_and_rotation_vector() {
    let mut r = Lcg(4);
    for _ in 0..1000 {
        let q = r.quat();
        let aa = axis_angle_from_quat(&q);
        assert!((0.0..=PI).contains(&aa.angle_rad));
        assert!((aa.axis.norm() - 1.0).abs() < 1e-15);
        let back = quat_from_axis_angle(aa.axis, aa.angle_rad).expect("valid");
        assert!(angular_distance_rad(&q, &back) < 1e-15);
        // Eqn. 3: q = cos(α/2) + u sin(α/2) (canonical sign).
        let c = canonical(&q);
        assert!((c.w - (aa.angle_rad / 2.0).cos()).abs() < 1e-15);
        let rv = rotation_vector_from_quat(&q);
        assert!(angular_distance_rad(&q, &quat_from_rotation_vector(rv).expect("finite")) < 1e-15);
        // nalgebra agrees.
        assert!((rv - q.scaled_axis()).norm() < 1e-12);
    }
    let id = axis_angle_from_quat(&UnitQuaternion::identity());
    assert_eq!(id.angle_rad.to_bits(), 0.0_f64.to_bits());
    assert!(matches!(
        quat_from_axis_angle(Vector3::zeros(), 1.0),
        Err(RotationError::ZeroAxis { .. })
    ));
    assert!(matches!(
        quat_from_axis_angle(Vector3::x(), f64::NAN),
        Err(RotationError::NotFinite { .. })
    ));
    assert!(quat_from_rotation_vector(Vector3::new(f64::INFINITY, 0.0, 0.0)).is_err());
    // Rotation vectors longer than π wrap around: 2π about z is the identity.
    let full = quat_from_rotation_vector(Vector3::new(0.0, 0.0, 2.0 * PI)).expect("finite");
    assert!(angular_distance_rad(&full, &UnitQuaternion::identity()) < 1e-15);
}

#[test]
fn exp_and_log_are_inverse() {
    let mut r = Lcg(5);
    for _ in 0..1000 {
        let q = r.quat();
        let l = quat_log(&q);
        assert!(l.norm() <= PI / 2.0 + 1e-15);
        assert!(angular_distance_rad(&quat_exp(l), &q) < 1e-15);
        assert!((2.0 * l - rotation_vector_from_quat(&q)).norm() < 1e-14);
    }
    // Tiny arguments stay accurate.
    let tiny = Vector3::new(1e-10, -2e-10, 3e-10);
    assert!((quat_log(&quat_exp(tiny)) - tiny).norm() < 1e-24);
    assert!(quat_log(&UnitQuaternion::identity()).norm() < 1e-300);
}

#[test]
fn exp_of_a_vector_too_long_to_square_keeps_its_axis() {
    // |v| ≈ 1.3e201: v·v overflows, so the length is taken after scaling; the angle (|v| modulo
    // 2π) depends on the last bits of |v|, the axis must not.
    for v in [
        Vector3::new(3e200, -4e200, 12e200),
        Vector3::new(-1e300, 2e300, 2e300),
        Vector3::new(0.0, 5e160, -1e155),
    ] {
        let q = quat_exp(v);
        assert!((q.coords.norm() - 1.0).abs() < 1e-15, "{v:?}: {q:?}");
        let imag = q.imag();
        if imag.norm() > 1e-6 {
            let axis = v / v.amax();
            let cross = imag.normalize().cross(&axis.normalize()).norm();
            assert!(cross < 1e-14, "{v:?}: the axis turned by {cross}");
        }
    }
}

#[test]
fn slerp_is_constant_rate_on_the_short_arc() {
    let mut r = Lcg(6);
    for _ in 0..200 {
        let (a, b) = (r.quat(), r.quat());
        let total = angular_distance_rad(&a, &b);
        assert!(angular_distance_rad(&slerp(&a, &b, 0.0), &a) < 1e-14);
        assert!(angular_distance_rad(&slerp(&a, &b, 1.0), &b) < 1e-14);
        for t in [0.1, 0.25, 0.5, 0.9] {
            let s = slerp(&a, &b, t);
            assert!((angular_distance_rad(&a, &s) - t * total).abs() < 1e-12);
            assert!((angular_distance_rad(&s, &b) - (1.0 - t) * total).abs() < 1e-12);
        }
        // The sign of b does not matter (shortest arc).
        let neg_b = UnitQuaternion::new_unchecked(-b.into_inner());
        assert!(angular_distance_rad(&slerp(&a, &b, 0.3), &slerp(&a, &neg_b, 0.3)) < 1e-14);
        // nalgebra agrees.
        assert!(
            angular_distance_rad(&slerp(&a, &b, 0.3), &a.slerp(&continuous_with(&a, &b), 0.3))
                < 1e-12
        );
    }
    // Ends closer than the linear fallback's threshold: still constant rate (to 1e-15 of the
    // 4e-7 rad between them).
    let a = quat_from_ypr(0.1, 0.2, 0.3);
    let b = a * quat_exp(Vector3::new(1e-7, -1e-7, 1.4e-7));
    let total = angular_distance_rad(&a, &b);
    for t in [0.25, 0.5, 0.75] {
        let s = slerp(&a, &b, t);
        assert!(
            (angular_distance_rad(&a, &s) - t * total).abs() < 1e-15,
            "t = {t}"
        );
    }
    // Nearly identical ends: no NaN.
    let a = quat_from_ypr(0.1, 0.2, 0.3);
    let b = a * quat_exp(Vector3::new(1e-12, 0.0, 0.0));
    let s = slerp(&a, &b, 0.5);
    assert!(s.coords.iter().all(|x| x.is_finite()));
    assert!(angular_distance_rad(&s, &a) < 1e-11);
}

#[test]
fn angular_distance_is_accurate_and_sign_free() {
    let a = quat_from_ypr(0.3, -0.2, 1.0);
    for angle in [1e-10, 1e-5, 0.5, 3.0, PI - 1e-8] {
        let b = a * quat_from_axis_angle(Vector3::new(1.0, 1.0, 0.0), angle).expect("valid");
        let d = angular_distance_rad(&a, &b);
        assert!(
            (d - angle).abs() <= 1e-15_f64.max(angle * 1e-12),
            "{angle}: {d}"
        );
        let neg = UnitQuaternion::new_unchecked(-b.into_inner());
        assert!((angular_distance_rad(&a, &neg) - d).abs() < 1e-15);
        assert!((angular_distance_rad(&b, &a) - d).abs() < 1e-15);
    }
}

#[test]
fn canonical_sign_and_unwrapping() {
    let q = quat_from_wxyz([-0.5, 0.5, 0.5, 0.5]);
    assert_eq!(
        quat_to_wxyz(&canonical(&q)).map(f64::to_bits),
        [0.5, -0.5, -0.5, -0.5].map(f64::to_bits)
    );
    let w0 = quat_from_wxyz([0.0, -1.0, 0.0, 0.0]);
    assert!(
        canonical(&w0).i > 0.0,
        "w = 0: first non-zero component positive"
    );
    // A steady rotation about z through 360°: canonical flips sign at 180°, unwrapping does not.
    let mut series: Vec<UnitQuaternion<f64>> = (0..=72)
        .map(|k| {
            canonical(
                &quat_from_axis_angle(Vector3::z(), f64::from(k) * 5f64.to_radians())
                    .expect("valid"),
            )
        })
        .collect();
    let jumps = |s: &[UnitQuaternion<f64>]| {
        s.windows(2)
            .filter(|w| (w[1].coords - w[0].coords).norm() > 0.1)
            .count()
    };
    assert_eq!(jumps(&series), 1);
    unwrap_signs(&mut series);
    assert_eq!(jumps(&series), 0);
}

#[test]
fn dot_and_cross_product_identities() {
    // Eqns. 19–22: the rotation of u into v is about u × v by acos(u·v).
    let mut r = Lcg(7);
    for _ in 0..1000 {
        let (u, v) = (r.vec(), r.vec());
        let aa = axis_angle_between(u, v).expect("non-zero");
        let cos = u.dot(&v) / (u.norm() * v.norm());
        assert!((aa.angle_rad.cos() - cos).abs() < 1e-14);
        let q = quat_from_axis_angle(aa.axis, aa.angle_rad).expect("valid");
        assert!((q * u.normalize() - v.normalize()).norm() < 1e-14);
    }
    let opposite = axis_angle_between(Vector3::x(), -Vector3::x()).expect("non-zero");
    assert!((opposite.angle_rad - PI).abs() < 1e-15 && opposite.axis.x.abs() < 1e-15);
    assert!(axis_angle_between(Vector3::zeros(), Vector3::x()).is_none());
}

#[test]
fn directions_of_any_length_give_the_same_rotation() {
    // The rotation between two directions depends on their directions only, whatever the
    // lengths (a field in tesla or in µT, a vector of 1e-7 or of 1e7), and an axis too long to
    // square (beyond 1.3e154) is still an axis.
    // x to y is a quarter turn about z, y to z one about x.
    for (from, to, axis) in [
        (Vector3::x(), Vector3::y(), Vector3::z()),
        (Vector3::y(), Vector3::z(), Vector3::x()),
    ] {
        for (u, v) in [
            (1e-7, 1e-7),
            (1e-7, 1.0),
            (1.0, 1e-7),
            (1.0, 1.0),
            (1e7, 1e-7),
        ] {
            let aa = axis_angle_between(from * u, to * v).expect("non-zero");
            assert!(
                (aa.axis - axis).norm() < 1e-15 && (aa.angle_rad - PI / 2.0).abs() < 1e-15,
                "|u| = {u}, |v| = {v}: {aa:?}"
            );
        }
    }
    // The axis is a unit vector at every angle: x turned 60° and 150° towards y.
    for deg in [60.0_f64, 150.0] {
        let (sin, cos) = deg.to_radians().sin_cos();
        let aa = axis_angle_between(Vector3::x(), Vector3::new(cos, sin, 0.0)).expect("non-zero");
        assert!((aa.axis - Vector3::z()).norm() < 1e-15, "{deg}°: {aa:?}");
        assert!(
            (aa.angle_rad.to_degrees() - deg).abs() < 1e-12,
            "{deg}°: {aa:?}"
        );
    }
    // Opposite directions along each axis: a half turn about an axis perpendicular to them.
    for u in [
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(0.6, 0.0, 0.8),
    ] {
        let aa = axis_angle_between(u, -u).expect("non-zero");
        assert!((aa.angle_rad - PI).abs() < 1e-15, "{u:?}: {aa:?}");
        assert!(
            (aa.axis.norm() - 1.0).abs() < 1e-15 && aa.axis.dot(&u).abs() < 1e-15,
            "{u:?}: {aa:?}"
        );
    }
    // Either direction zero: no rotation.
    assert!(axis_angle_between(Vector3::x(), Vector3::zeros()).is_none());
    assert!(axis_angle_between(Vector3::zeros(), Vector3::zeros()).is_none());
    // 90° about the direction (3, 4, 0) given with components of 1e200: q = cos 45° + sin 45°·(0.6, 0.8, 0).
    let q = quat_from_axis_angle(Vector3::new(3e200, 4e200, 0.0), PI / 2.0).expect("finite");
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let want = [s, 0.6 * s, 0.8 * s, 0.0];
    for (got, want) in quat_to_wxyz(&q).iter().zip(want) {
        assert!((got - want).abs() < 1e-15, "{:?}", quat_to_wxyz(&q));
    }
}

#[test]
fn nxp_frame_matrices_are_transposes_of_the_active_ones() {
    let (psi, theta, phi) = (0.7, -0.4, 2.1);
    // Eqn. 24 (C_RPY) is body_from_earth, Eqn. 25 its transpose, earth_from_body.
    let earth_from_body = matrix_from_quat(&quat_from_ypr(psi, theta, phi));
    let rpy = c_rpy(psi, theta, phi);
    assert!(
        max_abs(
            c_ypr(psi, theta, phi).as_flattened(),
            earth_from_body.as_flattened()
        ) < 1e-15
    );
    assert!(
        max_abs(
            transpose(&rpy).as_flattened(),
            earth_from_body.as_flattened()
        ) < 1e-15
    );
    // Eqn. 24 entry by entry, as printed in section 10.1.
    let (sps, cps) = psi.sin_cos();
    let (sth, cth) = theta.sin_cos();
    let (sph, cph) = phi.sin_cos();
    let eqn24 = [
        [cps * cth, cth * sps, -sth],
        [
            sph * sth * cps - cph * sps,
            sph * sth * sps + cph * cps,
            sph * cth,
        ],
        [
            cph * sth * cps + sph * sps,
            cph * sth * sps - sph * cps,
            cph * cth,
        ],
    ];
    assert!(max_abs(rpy.as_flattened(), eqn24.as_flattened()) < 1e-15);
    // A_body = C·A_earth (Eqn. 4) equals body_from_earth applied to earth coordinates.
    let a_earth = [1.0, -2.0, 0.5];
    let q = quat_from_ypr(psi, theta, phi);
    let a_body = q.inverse() * Vector3::from(a_earth);
    assert!(max_abs(&matrix_vector(&rpy, a_earth), a_body.as_slice()) < 1e-14);
    // C(ψ)·C(−ψ) = I and C(ψ)ᵀ = C(−ψ), for each elementary frame rotation.
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for f in [frame_rotation_x, frame_rotation_y, frame_rotation_z] {
        assert!(
            max_abs(
                matrix_product(&f(0.9), &f(-0.9)).as_flattened(),
                id.as_flattened()
            ) < 1e-15
        );
        assert!(max_abs(transpose(&f(0.9)).as_flattened(), f(-0.9).as_flattened()) < 1e-15);
    }
    // Eqns. 1–2: x_e = x_b cos ψ − y_b sin ψ, y_e = x_b sin ψ + y_b cos ψ (C(−ψ) = active Rz(ψ)).
    let (xb, yb) = (0.3, 0.8);
    let e = matrix_vector(&frame_rotation_z(-psi), [xb, yb, 0.0]);
    assert!(
        (e[0] - (xb * cps - yb * sps)).abs() < 1e-15
            && (e[1] - (xb * sps + yb * cps)).abs() < 1e-15
    );
}

#[test]
fn table_26_operation_counts_are_counted() {
    let [quat_product, matrix_prod, matrix_vec, qvq_full, qvq_pure] = table26_counts();
    println!(
        "counted: quaternion product {} ({}×, {}+), matrix product {}, matrix·vector {}, qVq* {} (full) / {} (pure V)",
        quat_product.total(),
        quat_product.mul,
        quat_product.add,
        matrix_prod.total(),
        matrix_vec.total(),
        qvq_full.total(),
        qvq_pure.total()
    );
    assert_eq!((quat_product.mul, quat_product.add), (16, 12)); // Table 26: 28
    assert_eq!((matrix_prod.mul, matrix_prod.add), (27, 18)); // Table 26: 45
    assert_eq!((matrix_vec.mul, matrix_vec.add), (9, 6)); // Table 26: 15
    assert_eq!((qvq_full.mul, qvq_full.add), (32, 24)); // Table 26 says 52
    assert_eq!((qvq_pure.mul, qvq_pure.add), (24, 17));
    // What is counted computes the right thing: on counted values the operations give
    // nalgebra's product and rotation to rounding.
    let (qa, qb) = (quat_from_ypr(0.2, 0.3, 0.4), quat_from_ypr(-1.1, 0.5, 2.0));
    let v = nalgebra::Vector3::new(0.3, -1.2, 2.5);
    let cell = std::cell::Cell::new(ops::OpCount::default());
    let c = |x: f64| ops::Counted::new(x, &cell);
    let product = ops::hamilton_product(quat_to_wxyz(&qa).map(c), quat_to_wxyz(&qb).map(c));
    for (got, want) in product.iter().zip(quat_to_wxyz(&(qa * qb))) {
        assert!((got.value - want).abs() < 1e-15);
    }
    let rotated = qb * v;
    for turn in [ops::rotate_vector_qvq, ops::rotate_vector_qvq_pure] {
        let got = turn(quat_to_wxyz(&qb).map(c), [v.x, v.y, v.z].map(c));
        for (g, w) in got.iter().zip(rotated.iter()) {
            assert!((g.value - w).abs() < 1e-14);
        }
    }
}
