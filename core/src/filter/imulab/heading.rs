//! The 9D heading of [`Imulab`]: the two-state Kalman filter of the heading offset and the
//! heading scale error (its steps on the covariance are shared with the offline smoother,
//! `filter::offline`), the magnetometer update with its disturbance tests, and the share of the
//! 6D estimate's corrections about the vertical the heading offset takes over.

use super::hard_iron::FitGates;
use super::{Imulab, ImulabParams, MagState};
use crate::filter::common::{MIN_HORIZONTAL_FIELD, earth_z_in_body};
use crate::filter::fast_math::{atan2, wrap_angle};
use nalgebra::{UnitQuaternion, Vector3};

/// The vertical (NED z) component in the earth frame of `earth_from_body` of a body rate:
/// the third row of `R(q)` (only it is needed) dotted with the rate. The heading filter's
/// `ω_up`, here and in the offline smoother's record of the forward pass.
pub(in crate::filter) fn vertical_rate_rad_per_s(
    earth_from_body: &UnitQuaternion<f64>,
    rate_rad_per_s: &Vector3<f64>,
) -> f64 {
    earth_z_in_body(earth_from_body).dot(rate_rad_per_s)
}

// The 9D heading filter's steps on its covariance `[P_δδ, P_δs, P_ss]`, shared by the online
// filter and the offline smoother's backward run of it (`filter::offline`).

/// The prediction over a turn `g = ω_up·dt` (rad) about the vertical:
/// `P ← Φ·P·Φᵀ + Q`, `Φ = [[1, −g], [0, 1]]`, `Q = diag(σ_g²·dt, σ_s²·dt)`, no `δ` noise while
/// the magnetometer is judged disturbed; with a zero scale prior the `s` state is off (no walk).
pub(in crate::filter) fn heading_cov_predicted(
    [pdd, pds, pss]: [f64; 3],
    g: f64,
    p: &ImulabParams,
    dt: f64,
    disturbed: bool,
) -> [f64; 3] {
    let qd = if disturbed {
        0.0
    } else {
        p.gyro_noise_rad_per_s_sqrt_hz.powi(2) * dt
    };
    let qs = if p.heading_scale_sigma_init > 0.0 {
        p.gyro_scale_walk_per_sqrt_s.powi(2) * dt
    } else {
        0.0
    };
    [
        pdd - 2.0 * g * pds + g * g * pss + qd,
        pds - g * pss,
        pss + qs,
    ]
}

/// The reading's variance times `dt` (rad²·s): `σ_δ` = the gyro noise density, `σ_m = τ·σ_δ`,
/// so that the steady-state gain at rest is `dt/τ`.
fn heading_reading_var_secs(p: &ImulabParams) -> f64 {
    (p.tau_mag_secs * p.gyro_noise_rad_per_s_sqrt_hz).powi(2)
}

/// The covariance at the first reading.
pub(in crate::filter) fn heading_cov_initial(p: &ImulabParams) -> [f64; 3] {
    [
        heading_reading_var_secs(p) / p.tau_mag_secs,
        0.0,
        p.heading_scale_sigma_init.powi(2),
    ]
}

/// The variance of a reading taken after a step of `dt` seconds, rad².
pub(in crate::filter) fn heading_reading_var(p: &ImulabParams, dt: f64) -> f64 {
    heading_reading_var_secs(p) / dt.max(1e-12)
}

/// A reading of variance `r` ([`heading_reading_var`]): the updated covariance and the Kalman
/// gains of `δ` and `s`.
pub(in crate::filter) fn heading_cov_measured(
    [pdd, pds, pss]: [f64; 3],
    r: f64,
) -> ([f64; 3], f64, f64) {
    let inv_s = (pdd + r).recip();
    let (kd, ks) = (pdd * inv_s, pds * inv_s);
    ([pdd - kd * pdd, pds - kd * pds, pss - ks * pds], kd, ks)
}

/// The error variance of `δ` (rad²) after a prediction over a turn `g = ω_up·dt` (rad): it
/// grows with the gyro noise at every step, disturbed or not, and with the uncertainty of the
/// scale state `P_ss` over the turn (the cross term with `δ` left out).
pub(in crate::filter) fn heading_error_var_predicted(
    v: f64,
    [_, _, pss]: [f64; 3],
    g: f64,
    p: &ImulabParams,
    dt: f64,
) -> f64 {
    v + p.gyro_noise_rad_per_s_sqrt_hz.powi(2) * dt + g * g * pss
}

/// The error variance of `δ` (rad²) after a reading of variance `r` taken with the gain `k`
/// (Joseph form).
pub(in crate::filter) fn heading_error_var_measured(v: f64, k: f64, r: f64) -> f64 {
    (1.0 - k).powi(2) * v + k * k * r
}

/// The gain applied to `δ` for the `n`-th reading: the Kalman gain, or weights growing linearly
/// over the first readings (2/(n+1)) where larger: a fast start that forgets the earliest
/// readings, taken while the tilt was still converging.
pub(in crate::filter) fn heading_gain(kd: f64, n: u64) -> f64 {
    let m = (n + 1) as f64;
    // kd ≥ 2/m without the division (past the first readings it always is).
    if kd * m >= 2.0 {
        kd.min(1.0)
    } else {
        (2.0 / m).min(1.0)
    }
}

/// A disturbed reading (`raw`, µT, before any hard-iron correction) for the hard-iron fit
/// (`super::hard_iron`; the older ones forgotten in time, not per reading, so one reading that
/// passes the tests by chance does not lose them); whether it gave a new offset (the reading
/// itself is then left out: it was judged with the old one).
fn hard_iron_found(ms: &mut MagState, p: &ImulabParams, raw: &Vector3<f64>, dt: f64) -> bool {
    ms.hard_iron.add(raw, dt, p.mag_hard_iron_tau_secs);
    ms.hard_iron.try_fit(&FitGates {
        ref_norm_ut: ms.ref_norm_ut,
        norm_th: p.mag_norm_th,
        max_sigma_ut: p.mag_hard_iron_sigma_ut,
    })
}

/// A reading's norm (µT), field rotated into the 6D earth frame, its horizontal part's
/// length and its dip (rad). Always inlined: left out of line for its two calls in
/// [`Imulab::mag_update`], its tuple went back through memory and the call cost more than the
/// arithmetic (imulab 9D 238–245 ns a sample against 203–215 ns inlined, with the same
/// instructions: `BENCHMARKS.md` "Filter speed").
#[expect(
    clippy::inline_always,
    reason = "out of line, its tuple went back through memory (measured in BENCHMARKS.md)"
)]
#[inline(always)]
fn reading_field(q6: &UnitQuaternion<f64>, m: Vector3<f64>) -> (f64, Vector3<f64>, f64, f64) {
    let h = q6 * m;
    // Not hypot (several times slower); a field in µT cannot overflow.
    let horizontal = (h.x * h.x + h.y * h.y).sqrt();
    (m.norm(), h, horizontal, atan2(h.z, horizontal))
}

impl Imulab {
    /// The 9D heading filter's prediction: `δ ← δ − s·ω_up·dt`, `P ← Φ·P·Φᵀ + Q` with
    /// `Φ = [[1, −ω_up·dt], [0, 1]]`, `Q = diag(σ_g²·dt, σ_s²·dt)` (no `δ` noise while the
    /// magnetometer is judged disturbed). `ω_up` is the vertical (NED z) component of the
    /// bias-corrected rate in the 6D earth frame.
    pub(super) fn heading_predict(&mut self, gyro: &Vector3<f64>, dt: f64) {
        let p = &self.params;
        let st = &mut self.state;
        let w_up = vertical_rate_rad_per_s(&st.q6, &(gyro - st.bias_rad_per_s));
        let ms = &mut st.mag;
        let g = w_up * dt;
        let cov = heading_cov_predicted(ms.heading_cov, g, p, dt, ms.disturbed);
        let offset = ms.heading_offset_rad - ms.heading_scale_error * g;
        st.bias_lp.scale_turn_rad += ms.heading_scale_error * g;
        let error_var =
            heading_error_var_predicted(ms.heading_error_var_rad2, ms.heading_cov, g, p, dt);
        // A rate beyond ≈ 1e154 rad/s overflows the covariance (fuzzed): no heading step then.
        if offset.is_finite() && cov.iter().all(|v| v.is_finite()) && error_var.is_finite() {
            ms.heading_offset_rad = wrap_angle(offset);
            ms.heading_cov = cov;
            ms.heading_error_var_rad2 = error_var;
        }
        if ms.heading_rejected {
            ms.heading_rejected_secs += dt;
        }
        if !ms.disturbed {
            ms.since_used_secs += dt;
        }
    }

    /// Over the start-up after a cold start (while its clock runs, the longer of
    /// `accel_lp_ramp_secs` and `accel_lp_ramp_hold_secs`), carry a share
    /// (`heading_turn_transfer`) of the sample's corrections of the 6D estimate about the
    /// vertical over to the heading offset (`turned_before_rad`: the sum of those corrections
    /// before the sample's accelerometer and rest updates). A correction that turns the 6D
    /// estimate by `−x_z` about the vertical turns every field reading rotated into the 6D
    /// frame by `x_z` less, so the offset that puts it to north by `+x_z`; with all of it
    /// carried over the 9D heading `rot_z(δ)·q6` does not move.
    #[inline]
    pub(super) fn heading_follow_turn(&mut self, turned_before_rad: f64) {
        let p = &self.params;
        let st = &mut self.state;
        if st.since_cold_start_secs >= self.coefficients.start_up_secs
            || p.heading_turn_transfer == 0.0
        {
            return;
        }
        let turn = st.bias_lp.heading_corrections_rad - turned_before_rad;
        let ms = &mut st.mag;
        let offset = ms.heading_offset_rad + p.heading_turn_transfer * turn;
        if offset.is_finite() {
            ms.heading_offset_rad = wrap_angle(offset);
        }
    }

    pub(super) fn mag_update(&mut self, raw: Vector3<f64>, dt: f64) {
        let p = &self.params;
        let q6 = self.state.q6;
        let (mut norm, mut h, mut horizontal, mut dip) =
            reading_field(&q6, self.state.mag.corrected_ut(&raw));
        let ms = &mut self.state.mag;
        if ms.ref_norm_ut <= 0.0 {
            ms.ref_norm_ut = norm;
            ms.ref_dip_rad = dip;
            ms.candidate_norm_ut = norm;
            ms.candidate_dip_rad = dip;
        }
        // |n/rn − 1| > th without the division (rn > 0).
        let off = |n: f64, d: f64, rn: f64, rd: f64| {
            (n - rn).abs() > p.mag_norm_th * rn || (d - rd).abs() > p.mag_dip_th_rad
        };
        let mut disturbed = off(norm, dip, ms.ref_norm_ut, ms.ref_dip_rad);
        if ms.hard_iron.has_offset() {
            // With an offset in force the raw reading is tested too: if it passes while the
            // corrected one fails for long enough, the part was taken off; if both pass (the
            // two differ by the offset, so one passes by chance), the reading is not used.
            let r = reading_field(&q6, raw);
            let raw_passes = !off(r.0, r.3, ms.ref_norm_ut, ms.ref_dip_rad);
            if !disturbed && raw_passes {
                ms.disturbed = true;
                return;
            }
            if ms.hard_iron.raw_passed(disturbed && raw_passes, dt) {
                (norm, h, horizontal, dip) = r;
                disturbed = false;
            }
        }
        ms.disturbed = disturbed;
        if disturbed && p.mag_hard_iron_tau_secs > 0.0 && hard_iron_found(ms, p, &raw, dt) {
            return;
        }
        if disturbed {
            // Track a candidate new field; adopt it when it stays steady long enough.
            if off(norm, dip, ms.candidate_norm_ut, ms.candidate_dip_rad) {
                ms.candidate_norm_ut = norm;
                ms.candidate_dip_rad = dip;
                ms.candidate_secs = 0.0;
            } else {
                let k = (dt / 1.0).min(1.0);
                ms.candidate_norm_ut += k * (norm - ms.candidate_norm_ut);
                ms.candidate_dip_rad += k * (dip - ms.candidate_dip_rad);
                ms.candidate_secs += dt;
            }
            if ms.candidate_secs >= p.mag_new_field_secs {
                ms.ref_norm_ut = ms.candidate_norm_ut;
                ms.ref_dip_rad = ms.candidate_dip_rad;
                ms.candidate_secs = 0.0;
                ms.disturbed = false;
            } else {
                return;
            }
        } else {
            if p.mag_hard_iron_tau_secs > 0.0 {
                if !ms.hard_iron.has_offset() {
                    ms.hard_iron.passed(dt);
                } else if hard_iron_found(ms, p, &raw, dt) {
                    return;
                }
            }
            let k = (dt / p.mag_ref_tau_secs).min(1.0);
            ms.ref_norm_ut += k * (norm - ms.ref_norm_ut);
            ms.ref_dip_rad += k * (dip - ms.ref_dip_rad);
            ms.candidate_norm_ut = ms.ref_norm_ut;
            ms.candidate_dip_rad = ms.ref_dip_rad;
            ms.candidate_secs = 0.0;
        }
        if horizontal < MIN_HORIZONTAL_FIELD * norm {
            return;
        }
        // δ that puts the field's horizontal part to north: rot_z(δ)·h has y = 0, x > 0.
        let target = -atan2(h.y, h.x);
        if ms.readings_used > 0 {
            // The heading test: a reading that disagrees with the estimate by more than the
            // threshold (or 3σ of the estimate's error, when that is larger) is disturbed,
            // unless the disagreement has lasted `mag_recovery_secs` (then the estimate is
            // the suspect: the test is suspended until a reading passes it).
            let disagreement = wrap_angle(target - ms.heading_offset_rad);
            if disagreement.abs() > p.mag_heading_th_rad
                && disagreement * disagreement > 9.0 * ms.heading_error_var_rad2
            {
                ms.heading_rejected = true;
                if ms.heading_rejected_secs < p.mag_recovery_secs {
                    ms.disturbed = true;
                    return;
                }
            } else {
                ms.heading_rejected = false;
                ms.heading_rejected_secs = 0.0;
            }
        }
        ms.readings_used += 1;
        let hb = &mut self.state.bias_lp;
        hb.target_rad = wrap_angle(target - hb.heading_corrections_rad);
        hb.target_fresh = true;
        if ms.readings_used == 1 {
            ms.heading_cov = heading_cov_initial(p);
            ms.heading_error_var_rad2 = ms.heading_cov[0];
        }
        let r = heading_reading_var(p, dt);
        let (cov, kd, ks) = heading_cov_measured(ms.heading_cov, r);
        ms.heading_cov = cov;
        let k = heading_gain(kd, ms.readings_used);
        ms.heading_error_var_rad2 = heading_error_var_measured(ms.heading_error_var_rad2, k, r);
        let innovation = wrap_angle(target - ms.heading_offset_rad);
        ms.heading_offset_rad = wrap_angle(ms.heading_offset_rad + k * innovation);
        let span_secs = std::mem::take(&mut ms.since_used_secs);
        if p.mag_tilt_drift_tau_secs > 0.0 {
            // The tilt evidence for the gyro error model (`mag_tilt_drift_tau_secs`):
            // `(Δt/τ)·sin(dip)·cos(dip)·ν` about the field's horizontal direction `n`, here
            // `(Δt/τ)·ν·h_z·(h_x, h_y)/|h|²` (earth x, y of the 6D frame), as a correction
            // the accelerometer's update would have made.
            let w =
                (span_secs / p.mag_tilt_drift_tau_secs).min(1.0) * innovation * h.z / (norm * norm);
            let lp = &mut self.state.bias_lp;
            lp.pending_x[0] += w * h.x;
            lp.pending_x[1] += w * h.y;
        }
        let clip = p.gyro_scale_clip;
        ms.heading_scale_error = (ms.heading_scale_error + ks * innovation).clamp(-clip, clip);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A board level and facing north (truth: identity) whose 6D estimate is tilted by `phi`
    /// about `axis` (earth frame), the heading offset right, a reading of the field
    /// `(cos dip, 0, sin dip)·B` 1 s after the last one used: the tilt evidence it leaves for
    /// the gyro error model (earth x, y, rad).
    fn evidence(params: &ImulabParams, axis: Vector3<f64>, phi: f64, dip: f64) -> [f64; 2] {
        let mut f = Imulab::new(*params).unwrap();
        let tilt = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), phi);
        f.set_state(tilt, Vector3::zeros(), 0.01, 0.01);
        let field = Vector3::new(dip.cos(), 0.0, dip.sin()) * 50.0;
        let ms = &mut f.state.mag;
        ms.ref_norm_ut = 50.0;
        ms.ref_dip_rad = dip;
        ms.readings_used = 1;
        ms.heading_cov = heading_cov_initial(&f.params);
        ms.since_used_secs = 1.0;
        f.mag_update(field, 0.01);
        f.state.bias_lp.pending_x
    }

    #[test]
    fn tilt_evidence_is_the_correction_of_the_tilt_about_the_fields_horizontal_direction() {
        let tau = 5.0;
        let p = ImulabParams {
            mag_tilt_drift_tau_secs: tau,
            ..ImulabParams::default()
        };
        for dip in [
            30_f64.to_radians(),
            60_f64.to_radians(),
            -50_f64.to_radians(),
        ] {
            for phi in [0.01, -0.02] {
                // About north (the field's horizontal direction): the heading innovation is
                // tan(dip)·φ and the evidence (1/τ)·sin·cos·tan(dip)·φ = sin²(dip)·φ/τ along
                // north, the sign of the correction that removes the error (`apply` subtracts).
                let x = evidence(&p, Vector3::x(), phi, dip);
                let expected = dip.sin().powi(2) * phi / tau;
                assert!(
                    (x[0] - expected).abs() < 0.03 * expected.abs(),
                    "{x:?} {expected}"
                );
                // The field's horizontal direction in the tilted frame is off north by
                // −φ·tan(dip): the evidence is along it.
                let along = -phi * dip.tan() * x[0];
                assert!((x[1] - along).abs() < 0.05 * along.abs(), "{x:?} {along}");
                // About east the field's heading does not move: no evidence.
                let x = evidence(&p, Vector3::y(), phi, dip);
                assert!(x[0].abs() < 1e-3 * expected.abs() && x[1].abs() < 1e-3 * expected.abs());
                // Off at τ = 0.
                let off = ImulabParams {
                    mag_tilt_drift_tau_secs: 0.0,
                    ..p
                };
                let x = evidence(&off, Vector3::x(), phi, dip);
                assert!(x.iter().all(|v| v.to_bits() == 0), "{x:?}");
            }
        }
    }
}
