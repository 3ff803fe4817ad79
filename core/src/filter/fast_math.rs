//! The elementary functions of the filters' hot loops, in forms that avoid `sin`, `cos`, `exp`,
//! `atan2`, square roots and divisions where the argument allows: those are software routines in
//! WebAssembly and dominated the filters' cost there, and divisions and square roots are the
//! longest latencies in a filter's sample-to-sample dependency chain natively. Each is equal to
//! the library routine to rounding where it matters (the tests compare them), or, for
//! [`TrackedInvSqrt`] and [`atan2`], within a stated bound.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Largest `(θ/2)²` for which [`exp_map`] uses its Taylor series (`|θ| ≤ 0.2` rad: 20 rad/s at
/// 100 Hz); the first omitted terms are below `(θ/2)¹²/12! < 3e-21`, far under rounding.
const EXP_MAP_SERIES_MAX_HALF_ANGLE_SQ: f64 = 0.01;

/// The rotation by the rotation vector `v` (angle `|v|` rad about `v`): the unit quaternion
/// `(cos(|v|/2), sin(|v|/2)·v/|v|)`, the exponential map, equal to nalgebra's
/// `UnitQuaternion::from_scaled_axis` to rounding (identity for `v = 0`).
///
/// For the small angles of one filter step it is a Taylor series in `(|v|/2)²` (no square root,
/// no `sin`/`cos`; evaluated in Estrin's scheme, which has a shorter dependency chain than
/// Horner's), larger angles use `sin_cos`.
pub(crate) fn exp_map(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    // cos h = Σ (−x)ⁿ/(2n)!, sin h/h = Σ (−x)ⁿ/(2n+1)! with h = |v|/2, x = h²; the vector part
    // is sin h/|v| = ½·sin h/h.
    let x = 0.25 * v.norm_squared();
    let x2 = x * x;
    // One series for every small angle: a tier boundary inside the usual range of step sizes
    // costs branch mispredictions that outweigh the shorter series.
    let (c, s) = if x <= EXP_MAP_SERIES_MAX_HALF_ANGLE_SQ {
        let x4 = x2 * x2;
        let c = (1.0 - 0.5 * x)
            + x2 * (1.0 / 24.0 - x * (1.0 / 720.0))
            + x4 * (1.0 / 40_320.0 - x * (1.0 / 3_628_800.0));
        let s = (0.5 - x * (0.5 / 6.0))
            + x2 * (0.5 / 120.0 - x * (0.5 / 5040.0))
            + x4 * (0.5 / 362_880.0 - x * (0.5 / 39_916_800.0));
        (c, s)
    } else if x.is_finite() {
        let h = x.sqrt();
        let (sin, cos) = h.sin_cos();
        (cos, 0.5 * sin / h)
    } else {
        return exp_map_huge(v);
    };
    UnitQuaternion::new_unchecked(Quaternion::new(c, s * v.x, s * v.y, s * v.z))
}

/// nalgebra's `UnitQuaternion::from_scaled_axis(v)` (bit for bit), except that a `v` whose
/// `|v|²` overflows gives the finite unit quaternion of [`exp_map_huge`] instead of NaN.
pub(crate) fn scaled_axis(v: Vector3<f64>) -> UnitQuaternion<f64> {
    if v.norm_squared().is_finite() {
        UnitQuaternion::from_scaled_axis(v)
    } else {
        exp_map_huge(&v)
    }
}

/// [`exp_map`] where `|v|²` overflows (a gyro reading beyond 1e154 rad/s, found by fuzzing):
/// the rotation about `v` by `|v|` computed without squaring `v`; no rotation if `v` itself is
/// not finite. Always a finite unit quaternion.
#[cold]
fn exp_map_huge(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    if v.iter().all(|x| x.is_finite()) {
        crate::rotation::quat_exp(v * 0.5)
    } else {
        UnitQuaternion::identity()
    }
}

/// `1 − e^(−x)`, the gain of a first-order low-pass over a step `x = dt/τ` (≥ 0): a Taylor
/// series for the usual small steps (`x ≤ 0.1`, e.g. τ = 0.5 s at ≥ 20 Hz; the first omitted
/// term is below `x¹¹/11! < 3e-19`), `exp_m1` beyond (more accurate than `1 − exp(−x)` for
/// small `x`).
pub(crate) fn one_minus_exp_neg(x: f64) -> f64 {
    if (0.0..=0.1).contains(&x) {
        // Σ_{n=1}^{10} −(−x)ⁿ/n!, in Estrin's scheme (pairs of terms in x, then powers of x²).
        let x2 = x * x;
        let x4 = x2 * x2;
        let p01 = 1.0 - x * (1.0 / 2.0);
        let p23 = 1.0 / 6.0 - x * (1.0 / 24.0);
        let p45 = 1.0 / 120.0 - x * (1.0 / 720.0);
        let p67 = 1.0 / 5040.0 - x * (1.0 / 40_320.0);
        let p89 = 1.0 / 362_880.0 - x * (1.0 / 3_628_800.0);
        x * ((p01 + x2 * p23) + x4 * (p45 + x2 * p67 + x4 * p89))
    } else {
        -(-x).exp_m1()
    }
}

/// The angle `a` wrapped to `[−π, π]` (as `atan2(sin a, cos a)`, without the three calls).
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a.abs() <= PI {
        a
    } else {
        a - TAU * (a / TAU).round()
    }
}

/// `y.atan2(x)` in radians to within 5e-12 (the tests compare it with the library routine over
/// every octant): the octant's ratio `t = min/max ∈ (0, 1]` reduced to `|u| ≤ tan(π/8)` (for
/// `t > tan(π/8)`, `atan t = π/4 + atan((t − 1)/(t + 1))`), then `atan u = u·P(u²)` with `P` of
/// degree 6, a weighted least-squares fit made for this function (Chebyshev nodes, weight
/// `|u|`: the absolute error), evaluated in Estrin's scheme. One division, no table; about
/// twice as fast as the library natively and more in WebAssembly, where `atan2` is a software
/// routine. Zero, infinite and NaN arguments go to the library routine (its signed zeros and
/// quadrants).
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const TAN_PI_8: f64 = 0.414_213_562_373_095_1;
    const C: [f64; 7] = [
        0.999_999_999_850_595_1,
        -0.333_333_300_195_534_25,
        0.199_997_873_695_067_5,
        -0.142_796_677_843_803_5,
        0.110_218_870_924_171_51,
        -0.083_696_854_243_834_5,
        0.045_525_580_543_317_79,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    let (n, d, swapped) = if ay > ax {
        (ax, ay, true)
    } else {
        (ay, ax, false)
    };
    // Also for NaN.
    if !(n > 0.0 && d < f64::INFINITY) {
        return y.atan2(x);
    }
    let (u, base) = if n > TAN_PI_8 * d {
        ((n - d) / (n + d), FRAC_PI_4)
    } else {
        (n / d, 0.0)
    };
    let s = u * u;
    let s2 = s * s;
    let p = (C[0] + C[1] * s) + s2 * ((C[2] + C[3] * s) + s2 * ((C[4] + C[5] * s) + s2 * C[6]));
    let mut a = base + u * p;
    if swapped {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// `1/√n` for a squared norm `n` near 1, as filters' quaternions have (within rounding after a
/// step of the exponential map, within ≈ 1e-3 after a first-order step): with `e = n − 1`,
/// `(1 + e)^(−½)` is its binomial series (terms up to `e⁵` for `|e| ≤ 1e-3`; the first omitted,
/// `231/1024·e⁶`, is below `3e-19`), in Estrin's scheme: no square root or division on the
/// filter's dependency chain. For `|e| ≤ 5e-6` (the usual case: a unit quaternion times a
/// first-order step of ≈ 10⁻⁴ rad) two terms suffice (the first omitted, `5/16·e³`, is below
/// `4e-17`) and shorten the chain further. Otherwise `1/√n`.
pub(crate) fn inv_sqrt(n: f64) -> f64 {
    let e = n - 1.0;
    if e.abs() <= 5e-6 {
        (1.0 - 0.5 * e) + e * e * (3.0 / 8.0)
    } else if e.abs() <= 1e-3 {
        let e2 = e * e;
        (1.0 - 0.5 * e)
            + e2 * (3.0 / 8.0 - e * (5.0 / 16.0))
            + e2 * e2 * (35.0 / 128.0 - e * (63.0 / 256.0))
    } else {
        n.sqrt().recip()
    }
}

/// Largest relative mismatch `|v·r² − 1|` of a [`TrackedInvSqrt`]'s previous value for which
/// one Newton step is taken instead of a square root and a division. The step leaves a
/// relative error of about `(3/8)·mismatch²` (≤ 10⁻³ here).
const TRACKED_INV_SQRT_MAX_MISMATCH: f64 = 0.05;

/// `1/√v` of a quantity that changes little from one sample to the next (a field's horizontal
/// strength), as a gain: the value tracked by one Newton step a sample, `r ← r·(3 − v·r²)/2`
/// (four multiplications instead of a square root and a division, the longest latencies in the
/// filters' sample-to-sample dependency chain), and the value *used* is the one before this
/// sample's step, so that the gain does not wait for `v` at all. Exact (√ and ÷) when the
/// tracked value is missing or too far off (`TRACKED_INV_SQRT_MAX_MISMATCH`); otherwise
/// within a relative 2.5 % of `1/√v` (in steady turning, within the relative change of `v`
/// over one sample) — for a feedback gain, an error of that size only changes how fast the
/// correction acts, by as much (Mahony's BROAD totals hardly moved when the used value became
/// the previous one).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackedInvSqrt {
    /// The tracked value, 0 when there is none.
    pub value: f64,
}

impl TrackedInvSqrt {
    /// The gain `≈ 1/√v` for `v > 0` (finite): the tracked value when `v` is within the
    /// mismatch of it (then refined for the next call), else `1/√v` exactly.
    pub(crate) fn next(&mut self, v: f64) -> f64 {
        let r = self.value;
        let t = v * r * r;
        if (t - 1.0).abs() <= TRACKED_INV_SQRT_MAX_MISMATCH {
            self.value = r * (1.5 - 0.5 * t);
            r
        } else {
            self.value = v.sqrt().recip();
            self.value
        }
    }
}

/// `q / |q|` ([`inv_sqrt`] of `|q|²`).
pub(crate) fn normalized(q: &Quaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(q * inv_sqrt(q.norm_squared()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_agrees_with_the_library_in_every_octant_and_at_the_edges() {
        // Angles on a fine grid around the circle (through the octant and reduction
        // boundaries), at radii from tiny to huge.
        let mut worst = 0.0_f64;
        for k in 0..=100_000 {
            let angle = -std::f64::consts::PI + f64::from(k) * (std::f64::consts::TAU / 1e5);
            for r in [1e-300, 1e-8, 1.0, 43.7, 1e12, 1e300] {
                let (y, x) = (r * angle.sin(), r * angle.cos());
                let (ours, lib) = (atan2(y, x), y.atan2(x));
                worst = worst.max((ours - lib).abs());
            }
        }
        assert!(worst < 5e-12, "worst difference {worst:e}");
        // Exactly on the axes and diagonals, and the special values: the library's results.
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &y in &special {
            for &x in &special {
                let (ours, lib) = (atan2(y, x), y.atan2(x));
                assert!(
                    (ours.is_nan() && lib.is_nan())
                        || (ours - lib).abs() < 5e-12
                            && ours.is_sign_negative() == lib.is_sign_negative(),
                    "atan2({y}, {x}) = {ours}, library {lib}"
                );
            }
        }
    }

    #[test]
    fn exp_map_agrees_with_nalgebra_across_the_series_boundary() {
        // Angles from 0 through the series' range (≤ 0.2 rad) into the sin_cos branch.
        for k in 0..=400 {
            let angle = f64::from(k) * 1e-3;
            let axis = Vector3::new(0.3, -0.8, 0.52).normalize();
            let v = axis * angle;
            let ours = exp_map(&v);
            let reference = UnitQuaternion::from_scaled_axis(v);
            let d = (ours.into_inner() - reference.into_inner()).norm();
            assert!(d < 4e-16, "angle {angle}: differs by {d:e}");
            assert!((ours.norm() - 1.0).abs() < 4e-16);
        }
        assert_eq!(exp_map(&Vector3::zeros()), UnitQuaternion::identity());
    }

    #[test]
    fn normalized_agrees_with_division_by_the_norm() {
        // Relative deviations of |q|² from 1 from rounding size to far beyond the series' range.
        for &e in &[
            0.0_f64, 2e-16, -3e-12, 1e-8, -1e-6, 4e-4, -9.9e-4, 1.1e-3, -0.3, 2.5,
        ] {
            let q = Quaternion::new(0.3, -0.5, 0.7, 0.1);
            let q = q * ((1.0 + e) / q.norm_squared()).sqrt();
            let ours = normalized(&q);
            let reference = q / q.norm();
            let d = (ours.into_inner() - reference).norm();
            assert!(d < 3e-16, "e = {e}: differs by {d:e}");
        }
    }

    #[test]
    fn normalized_is_exact_to_rounding_at_the_two_term_boundary() {
        for &e in &[4.9e-6_f64, -4.9e-6, 5.1e-6, -5.1e-6] {
            let q = Quaternion::new(0.3, -0.5, 0.7, 0.1);
            let q = q * ((1.0 + e) / q.norm_squared()).sqrt();
            let d = (normalized(&q).into_inner() - q / q.norm()).norm();
            assert!(d < 3e-16, "e = {e}: differs by {d:e}");
        }
    }

    #[test]
    fn tracked_inv_sqrt_is_exact_at_first_and_within_its_bound_after() {
        let mut r = TrackedInvSqrt::default();
        // No tracked value: exact.
        assert!((r.next(400.0) - 0.05).abs() < 1e-17);
        // A 4 % change (mismatch ≈ 4 %, inside the 5 % window): the gain used is the tracked
        // value, 1/√400 (off by √1.04 − 1 ≈ 2 %, within the documented 2.5 %); the tracked
        // value takes one Newton step, relative error ≤ (3/8)·mismatch² + higher order.
        let v: f64 = 400.0 * 1.04;
        let exact = v.sqrt().recip();
        let used = r.next(v);
        assert!((used - 0.05).abs() < 1e-17, "{used}");
        assert!(((used - exact) / exact).abs() <= 0.025);
        let mismatch: f64 = 0.04;
        assert!(((r.value - exact) / exact).abs() <= 0.375 * mismatch.powi(2) * 1.1);
        assert!((r.value - exact).abs() > 0.0, "took the Newton step");
        // A 30 % jump: exact again.
        let v: f64 = 300.0;
        assert!((r.next(v) - v.sqrt().recip()).abs() < 1e-17);
        // A slowly changing value converges quadratically: repeated calls on a constant (the
        // value used lags the tracked one by a call: 1.5 %, 3e-4, 2e-7, 5e-14, then rounding).
        let v: f64 = 300.0 * 1.03;
        for _ in 0..4 {
            r.next(v);
        }
        assert!(((r.next(v) - v.sqrt().recip()) / v.sqrt().recip()).abs() < 1e-15);
    }

    #[test]
    fn one_minus_exp_neg_agrees_with_exp() {
        // `−expm1(−x)` is the accurate value (`1 − exp(−x)` itself loses digits to
        // cancellation): within a few ulp of it, across the series' range and beyond.
        for k in 0..=1000 {
            let x = f64::from(k) * 1e-4;
            let truth = -(-x).exp_m1();
            let d = (one_minus_exp_neg(x) - truth).abs();
            assert!(d <= 4.0 * f64::EPSILON * truth, "x = {x}: differs by {d:e}");
        }
        assert!((one_minus_exp_neg(5.0) - (1.0 - (-5.0f64).exp())).abs() < 2e-16);
    }

    #[test]
    fn wrap_angle_agrees_with_atan2_of_sin_and_cos() {
        for k in -2000..=2000 {
            let a = f64::from(k) * 0.01;
            let d = (wrap_angle(a) - a.sin().atan2(a.cos())).abs();
            // ±π are the same angle.
            let d = d.min((d - std::f64::consts::TAU).abs());
            assert!(d < 1e-14, "a = {a}: differs by {d:e}");
            assert!(wrap_angle(a).abs() <= std::f64::consts::PI);
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}
