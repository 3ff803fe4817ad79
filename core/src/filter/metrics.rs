//! Orientation-error metrics as in BROAD (Laidig, Caruso, Cereatti, Seel, "BROAD — A Benchmark
//! for Robust Inertial Orientation Estimation", Data 6(7), 2021).
//!
//! Both orientations are `earth_from_body` in the same earth frame, whose z axis is vertical
//! (NED, ENU and NWU all qualify). The error quaternion is taken in the earth frame,
//! `q_e = q_est ⊗ q_ref⁻¹` (the rotation that takes the reference onto the estimate, expressed
//! in the earth frame), and split into
//!
//! ```text
//! total        = 2·acos|w_e|              the whole error angle
//! heading      = 2·atan|z_e / w_e|        the part about the earth's vertical
//! inclination  = 2·acos√(w_e² + z_e²)     the rest: the error of the estimated vertical
//! ```
//!
//! RMS values are taken over the samples in the movement phase that have a reference (gaps
//! skipped). For 6D filters, whose heading is arbitrary, one constant heading offset per
//! recording is removed first: the circular mean `δ = atan2(Σ sin ψ_k, Σ cos ψ_k)` of the signed
//! heading errors `ψ_k = 2·atan2(z_e, w_e)` over the same samples, then
//! `q_e ← rot_z(−δ) ⊗ q_e`.

use crate::formats::ReferenceSample;
use nalgebra::{UnitQuaternion, Vector3};

/// The three BROAD error angles of one sample, radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorAngles {
    /// Total error angle, rad, in `[0, π]`.
    pub total_rad: f64,
    /// Heading error (about the earth's vertical), rad, in `[0, π]`.
    pub heading_rad: f64,
    /// Inclination error (tilt of the estimated vertical), rad, in `[0, π]`.
    pub inclination_rad: f64,
}

/// RMS errors of a recording.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OrientationErrors {
    /// RMS of the total error, rad.
    pub total_rms_rad: f64,
    /// RMS of the heading error, rad.
    pub heading_rms_rad: f64,
    /// RMS of the inclination error, rad.
    pub inclination_rms_rad: f64,
    /// Samples scored (movement phase with a reference and a finite estimate).
    pub samples: usize,
    /// The heading offset removed, rad (0 when none was removed).
    pub heading_offset_rad: f64,
}

/// The error quaternion `q_e = q_est ⊗ q_ref⁻¹` (earth frame).
pub fn error_quaternion(
    estimate: &UnitQuaternion<f64>,
    reference: &UnitQuaternion<f64>,
) -> UnitQuaternion<f64> {
    estimate * reference.inverse()
}

/// Split an error quaternion into BROAD's three angles.
pub fn error_angles(error: &UnitQuaternion<f64>) -> ErrorAngles {
    let (w, z) = (error.w.abs(), error.k.abs());
    ErrorAngles {
        total_rad: 2.0 * w.min(1.0).acos(),
        heading_rad: 2.0 * z.atan2(w),
        inclination_rad: 2.0 * (w * w + z * z).sqrt().min(1.0).acos(),
    }
}

/// The signed heading part of an error quaternion, rad in `(−π, π]`: `2·atan2(z_e, w_e)`
/// wrapped (the same for `q_e` and `−q_e`).
pub fn signed_heading_error(error: &UnitQuaternion<f64>) -> f64 {
    let psi = 2.0 * error.k.atan2(error.w);
    (psi.sin()).atan2(psi.cos())
}

fn scored(
    estimate: &[UnitQuaternion<f64>],
    reference: &[ReferenceSample],
) -> impl Iterator<Item = UnitQuaternion<f64>> {
    estimate.iter().zip(reference).filter_map(|(q, r)| {
        let q_ref = r.earth_from_body?;
        (r.movement && q.coords.iter().all(|x| x.is_finite())).then(|| error_quaternion(q, &q_ref))
    })
}

/// BROAD's RMS errors of `estimate` against `reference` (same earth frame, row `k` with row
/// `k`; the shorter of the two decides the length). `remove_heading_offset` removes one
/// constant heading offset (for 6D filters). `None` when no sample is scored.
pub fn broad_errors(
    estimate: &[UnitQuaternion<f64>],
    reference: &[ReferenceSample],
    remove_heading_offset: bool,
) -> Option<OrientationErrors> {
    let heading_offset_rad = if remove_heading_offset {
        let (s, c) = scored(estimate, reference).fold((0.0, 0.0), |(s, c), e| {
            let psi = signed_heading_error(&e);
            (s + psi.sin(), c + psi.cos())
        });
        if s == 0.0 && c == 0.0 {
            0.0
        } else {
            f64::atan2(s, c)
        }
    } else {
        0.0
    };
    let undo = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading_offset_rad);
    let (mut tot, mut head, mut inc, mut n) = (0.0, 0.0, 0.0, 0usize);
    for e in scored(estimate, reference) {
        let a = error_angles(&(undo * e));
        tot += a.total_rad * a.total_rad;
        head += a.heading_rad * a.heading_rad;
        inc += a.inclination_rad * a.inclination_rad;
        n += 1;
    }
    (n > 0).then(|| {
        let n_f = n as f64;
        OrientationErrors {
            total_rms_rad: (tot / n_f).sqrt(),
            heading_rms_rad: (head / n_f).sqrt(),
            inclination_rms_rad: (inc / n_f).sqrt(),
            samples: n,
            heading_offset_rad,
        }
    })
}

/// The error angles at every sample (for plots): `None` where the reference has a gap or the
/// estimate is not finite. No offset is removed; pass `heading_offset_rad` from
/// [`broad_errors`] to show a 6D filter's errors as scored.
pub fn error_series(
    estimate: &[UnitQuaternion<f64>],
    reference: &[ReferenceSample],
    heading_offset_rad: f64,
) -> Vec<Option<ErrorAngles>> {
    let undo = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading_offset_rad);
    estimate
        .iter()
        .zip(reference)
        .map(|(q, r)| {
            let q_ref = r.earth_from_body?;
            q.coords
                .iter()
                .all(|x| x.is_finite())
                .then(|| error_angles(&(undo * error_quaternion(q, &q_ref))))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(qs: &[UnitQuaternion<f64>]) -> Vec<ReferenceSample> {
        qs.iter()
            .map(|&q| ReferenceSample {
                time_secs: 0.0,
                earth_from_body: Some(q),
                movement: true,
            })
            .collect()
    }

    #[test]
    fn splits_heading_and_inclination_and_removes_a_constant_heading() {
        let q_ref = UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2);
        // A pure 3° heading error (about earth z, applied on the earth side).
        let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 3f64.to_radians());
        let a = error_angles(&error_quaternion(&(heading * q_ref), &q_ref));
        assert!((a.total_rad.to_degrees() - 3.0).abs() < 1e-9);
        assert!((a.heading_rad.to_degrees() - 3.0).abs() < 1e-9);
        assert!(a.inclination_rad.abs() < 1e-7);
        // A pure 2° tilt error about earth x.
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 2f64.to_radians());
        let a = error_angles(&error_quaternion(&(tilt * q_ref), &q_ref));
        assert!((a.inclination_rad.to_degrees() - 2.0).abs() < 1e-9);
        assert!(a.heading_rad.abs() < 1e-9);
        // 6D: a constant heading offset disappears, the tilt stays.
        let refs = reference(&[q_ref, q_ref, q_ref]);
        let est = vec![heading * tilt * q_ref; 3];
        let e9 = broad_errors(&est, &refs, false).expect("scored");
        let e6 = broad_errors(&est, &refs, true).expect("scored");
        assert!(e9.heading_rms_rad.to_degrees() > 2.9);
        assert!(e6.heading_rms_rad < 1e-9);
        assert!((e6.heading_offset_rad.to_degrees() - 3.0).abs() < 0.1);
        assert!((e6.total_rms_rad.to_degrees() - 2.0).abs() < 0.01);
        assert_eq!(e6.samples, 3);
        // Sign of the quaternion does not matter.
        let neg = vec![UnitQuaternion::new_unchecked(-est[0].into_inner()); 3];
        let n9 = broad_errors(&neg, &refs, true).expect("scored");
        assert!((n9.total_rms_rad - e6.total_rms_rad).abs() < 1e-12);
        // Nothing scored: None.
        let mut none = refs.clone();
        for r in &mut none {
            r.movement = false;
        }
        assert!(broad_errors(&est, &none, false).is_none());
    }
}
