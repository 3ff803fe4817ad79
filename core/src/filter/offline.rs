//! Offline (acausal) orientation for whole recordings: a forward–backward smoothing pass.
//!
//! An online filter at sample `k` has seen only samples `0..=k`: it starts unconverged (bias
//! unknown, heading from one reading) and lags disturbances. A recording can be filtered twice,
//! forward and time-reversed, and the two estimates fused per sample (the two-filter smoother,
//! Fraser & Potter 1969, in its simplest, orientation-only form):
//!
//! - **imulab**: the forward pass runs as online. The backward pass starts from the forward
//!   pass's final state (orientation, bias, heading offset, with small uncertainties) and runs
//!   over the samples in reverse order with the gyro reversed: a body that turned at `ω`
//!   forward turns at `−ω` backward, and the measured `ω + b` becomes `−ω − b`, so the backward
//!   filter's bias is `−b`. The estimates are fused by their tilt variances
//!   (`w = 1/σ²` from each pass's covariance): a spherical interpolation from the forward to
//!   the backward estimate at `w_b/(w_f + w_b)`. Near the start the converged backward pass
//!   dominates, near the end the two agree. That fusion gives the **tilt**; the result is then
//!   turned about the vertical to the smoothed **heading**:
//!   - 9D: the forward pass's 6D orientation turned by a smoothed heading offset `δ`. The
//!     9D filter's heading is `rot_z(δ)·q6` with `δ` a two-state Kalman filter (`[δ, s]`,
//!     `δ̇ = −s·ω_up`, see [`Imulab`]); the same filter runs a second time, backwards over the
//!     forward pass's 6D track and the readings the forward pass used, and its prediction at
//!     `k` (readings after `k` only) is fused with the forward pass's `δ` (readings up to `k`)
//!     by their variances. The backward pass's own heading is not fused instead: a time-reversed
//!     run of imulab, or of VQF, holds a heading offset of several degrees through the movement
//!     (on BROAD every online filter is worse on the trials played backwards: BENCHMARKS.md,
//!     "What cannot be had on BROAD", and the time-reversed table of "BROAD, cross-validated"),
//!     which the heading filter's backward run over the forward 6D track does not. The
//!     variances fused are those of the estimates' errors given the gains applied
//!     (`MagState::heading_error_var_rad2`, which keeps growing while the magnetometer is
//!     disturbed), and the forward pass runs with the heading test on
//!     ([`OFFLINE_MAG_HEADING_TH_RAD`]). On BROAD's 18 trials the smoothed 9D error is below
//!     the online one (BENCHMARKS.md, "Orientation accuracy on BROAD, tuned", `imulab-offline`
//!     against `imulab`); on the simulator's drifting turns, where the heading offset lags the
//!     drift, 0.28–0.43× the online error (seeds 1 and 2; measured by, and below 0.8× in,
//!     `core/tests/filter_imulab_heading_scale.rs`).
//!   - 6D: the backward pass's heading only by as much as the forward pass is the less certain
//!     one (`max(0, (σ_f² − σ_b²)/(σ_f² + σ_b²))` of the tilt variances: while its bias is
//!     still unknown near the start), else the forward pass's. The backward pass's heading is no
//!     better on its own (on BROAD the time-reversed 6D error is larger than the forward one:
//!     BENCHMARKS.md, "What cannot be had on BROAD"), and where it is the worse one, as with
//!     the gyro scale states on (their heading corrections depend on the time direction, see
//!     `ImulabParams::gyro_scale_sigma_init`), averaging the headings would make the result
//!     worse than the forward pass's. On BROAD's 18 trials the smoothed 6D error is just below
//!     the online one (BENCHMARKS.md, "Orientation accuracy on BROAD, tuned").
//! - **other filters**: a fresh filter runs forward and another backward (they expose no
//!   state to hand over); a 6D backward estimate is first turned about the vertical onto the
//!   forward one (circular mean of the heading difference over the second half), then the two are
//!   blended with the backward weight falling linearly from 1 at the start to 0 at the end.
//!
//! Time steps of the backward pass are the forward ones in reverse order.

use super::compact::{OrientationStore, SampleSource};
use super::fast_math::{atan2, wrap_angle};
use super::imulab::heading::{
    heading_cov_initial, heading_cov_measured, heading_cov_predicted, heading_error_var_measured,
    heading_error_var_predicted, heading_gain, heading_reading_var, vertical_rate_rad_per_s,
};
use super::metrics::signed_heading_error;
use super::{
    FilterError, Imulab, ImulabParams, OrientationFilter, build_filter, feed_sample, filter_spec,
};
use crate::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

/// The heading test the offline imulab runs with ([`ImulabParams::mag_heading_th_rad`] and
/// [`ImulabParams::mag_recovery_secs`]; the online filter's default is off). A reading whose
/// heading disagrees with the estimate by more than 20° is not used until the disagreement has
/// lasted 10 s. Online that made BROAD's disturbed group worse (9D 0.565 → 0.811× `vqf`,
/// `docs/filter_rejected.md`: when the heading test rejects good readings after a
/// disturbance, only the recovery time gets the filter back); offline the other pass covers
/// that time, and (with the fusion by error variances) the smoothed 9D error over
/// `offlinevqf`'s on BROAD's disturbed trials is, with the test, 0.699× on half A (where the
/// values were chosen) and 0.616× on half B, without it 0.902× and 0.818× (BENCHMARKS.md "How
/// the filter defaults were chosen").
pub const OFFLINE_MAG_HEADING_TH_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// See [`OFFLINE_MAG_HEADING_TH_RAD`], seconds.
pub const OFFLINE_MAG_RECOVERY_SECS: f64 = 10.0;

/// Uncertainties the backward imulab pass starts with (it continues a converged filter).
const HANDOVER_TILT_SIGMA_RAD: f64 = 0.01;
const HANDOVER_BIAS_SIGMA_RAD_PER_S: f64 = 0.002;

/// The samples in reverse order with reversed gyro and times mirrored (`t' = t_end − t`), so
/// that consecutive differences stay positive.
///
/// A filter integrates sample `k`'s gyro over the interval *before* it, `(t_{k−1}, t_k]`. Run
/// backwards, the step that arrives at original sample `k` covers `(t_k, t_{k+1}]`, whose rate
/// is sample `k + 1`'s: so the reversed sample for `k` carries `−ω_{k+1}` (the last keeps its
/// own). Without this shift the backward pass lags by one sample (≈ 1° at 300 °/s and
/// 285 Hz). Repeated (sample-and-hold) magnetometer readings are dropped, see below.
///
/// An online filter run on these samples, its output reversed, estimates the same orientations
/// from the future instead of the past (the backward pass here; also a check of a filter's
/// tuning on data it was not tuned on: `cargo run --release -p imulab_core --example broad --
/// --reversed`).
pub fn time_reversed(samples: &[ImuSample]) -> Vec<ImuSample> {
    let t_end = samples.last().map_or(0.0, |s| s.time_secs);
    (0..samples.len())
        .rev()
        .filter_map(|k| reversed_at(samples, k, t_end))
        .collect()
}

/// Sample `k` of [`time_reversed`] (`t_end`: the last sample's time), computed where it is
/// needed so that the smoother does not hold a reversed copy of the recording.
fn reversed_at<S: SampleSource + ?Sized>(samples: &S, k: usize, t_end: f64) -> Option<ImuSample> {
    let s = samples.sample(k)?;
    let next = samples.sample(k + 1).unwrap_or(s);
    // A sample-and-hold magnetometer repeats each reading after it was taken; backwards
    // the first sample of such a run would be its *last* one, a stale reading. Show
    // each reading only where it first appeared.
    let repeat = k > 0
        && samples
            .sample(k - 1)
            .and_then(|p| p.mag_ut)
            .map(|m| m.map(f64::to_bits))
            == s.mag_ut.map(|m| m.map(f64::to_bits));
    Some(ImuSample {
        time_secs: t_end - s.time_secs,
        gyro_rad_per_s: next.gyro_rad_per_s.map(|w| -w),
        mag_ut: if repeat { None } else { s.mag_ut },
        ..s
    })
}

/// The last sample's time (0 for none): the mirror time of [`reversed_at`].
fn end_time<S: SampleSource + ?Sized>(samples: &S) -> f64 {
    samples
        .len()
        .checked_sub(1)
        .and_then(|k| samples.sample(k))
        .map_or(0.0, |s| s.time_secs)
}

/// Smooth a whole recording with the filter called `name` and its default parameters
/// (`use_mag`: 9D where the filter can). One orientation per sample, `earth_from_body` NED.
pub fn smooth(
    name: &str,
    use_mag: bool,
    samples: &[ImuSample],
) -> Result<Vec<UnitQuaternion<f64>>, FilterError> {
    smooth_with_params(name, use_mag, samples, &[])
}

/// [`smooth`] with parameters set by name (as [`OrientationFilter::set_parameter`]); names a
/// filter does not have are ignored, invalid values are an error.
pub fn smooth_with_params(
    name: &str,
    use_mag: bool,
    samples: &[ImuSample],
    params: &[(String, f64)],
) -> Result<Vec<UnitQuaternion<f64>>, FilterError> {
    let mut out = vec![UnitQuaternion::identity(); samples.len()];
    smooth_into(name, use_mag, samples, params, out.as_mut_slice())?;
    Ok(out)
}

/// [`smooth_with_params`] reading the recording from any [`SampleSource`] and writing the
/// orientation of sample `k` to `out`'s slot `k` (it must hold `samples.len()`): with a
/// [`CompactRecording`](super::CompactRecording) and
/// [`CompactOrientations`](super::CompactOrientations) a recording takes 61 bytes a sample. Over
/// a slice and a `Vec` the result is [`smooth_with_params`]'s, bit for bit.
///
/// Beyond the recording and `out`, the smoother holds a copy of the forward filter every
/// [`SEGMENT`] samples and one segment's forward estimates: it runs the forward pass once to
/// its end (the backward pass starts from its final state), then again segment by segment,
/// from the last, just ahead of the backward pass.
pub fn smooth_into<S, O>(
    name: &str,
    use_mag: bool,
    samples: &S,
    params: &[(String, f64)],
    out: &mut O,
) -> Result<(), FilterError>
where
    S: SampleSource + ?Sized,
    O: OrientationStore + ?Sized,
{
    let spec = filter_spec(name)?;
    let configure = |f: &mut dyn OrientationFilter| -> Result<(), FilterError> {
        for (p, v) in params {
            match f.set_parameter(p, *v) {
                Ok(()) | Err(FilterError::UnknownParameter { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    };
    if spec.name == "imulab" {
        let mut fwd = Imulab::new(ImulabParams {
            use_mag,
            mag_heading_th_rad: OFFLINE_MAG_HEADING_TH_RAD,
            mag_recovery_secs: OFFLINE_MAG_RECOVERY_SECS,
            ..ImulabParams::default()
        })?;
        configure(&mut fwd)?;
        smooth_imulab(fwd, samples, out);
        return Ok(());
    }
    let fresh = || -> Result<Box<dyn OrientationFilter>, FilterError> {
        let mut f = build_filter(spec.name, use_mag)?;
        configure(f.as_mut())?;
        Ok(f)
    };
    // The backward estimates first, into `out`; then the forward pass blends into them.
    let mut bwd = fresh()?;
    let n = samples.len();
    let t_end = end_time(samples);
    let mut prev: Option<f64> = None;
    for k in (0..n).rev() {
        if let Some(s) = reversed_at(samples, k, t_end) {
            feed_sample(bwd.as_mut(), &s, &mut prev);
            out.set_orientation(k, bwd.earth_from_body());
        }
    }
    let turn = if !use_mag || spec.needs.mag_required {
        // Align the backward heading to the forward one over the second half.
        let mut f = fresh()?;
        let (mut sin, mut cos) = (0.0, 0.0);
        let mut prev: Option<f64> = None;
        for k in 0..n {
            let Some(s) = samples.sample(k) else { continue };
            feed_sample(f.as_mut(), &s, &mut prev);
            if k >= n / 2 {
                let qb = out.orientation(k);
                let psi = signed_heading_error(&(f.earth_from_body() * qb.inverse()));
                sin += psi.sin();
                cos += psi.cos();
            }
        }
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f64::atan2(sin, cos))
    } else {
        UnitQuaternion::identity()
    };
    let mut f = fresh()?;
    let mut prev: Option<f64> = None;
    for k in 0..n {
        let Some(s) = samples.sample(k) else { continue };
        feed_sample(f.as_mut(), &s, &mut prev);
        let (qf, qb) = (f.earth_from_body(), turn * out.orientation(k));
        let w_b = if n > 1 {
            1.0 - k as f64 / (n - 1) as f64
        } else {
            0.0
        };
        out.set_orientation(k, qf.try_slerp(&qb, w_b, 1e-12).unwrap_or(qf));
    }
    Ok(())
}

/// Samples between two copies of the forward filter kept by [`smooth_into`].
pub const SEGMENT: usize = 4096;

fn tilt_var(f: &Imulab) -> f64 {
    let p = &f.state().covariance;
    (p[(0, 0)] + p[(1, 1)]).max(1e-18)
}

/// The forward imulab pass with its clock: a copy of it restarts the pass anywhere.
#[derive(Clone)]
struct ForwardRun {
    filter: Imulab,
    prev: Option<f64>,
}

/// One forward step's result, as the fusion with the backward pass needs it.
struct ForwardStep {
    earth_from_body: UnitQuaternion<f64>,
    tilt_var: f64,
    heading: Option<HeadingStep>,
}

impl ForwardRun {
    fn step(&mut self, s: &ImuSample) -> ForwardStep {
        let used_before = self.filter.state().mag.readings_used;
        let gyro = s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros);
        let dt = feed_sample(&mut self.filter, s, &mut self.prev);
        let f = &self.filter;
        ForwardStep {
            earth_from_body: f.earth_from_body(),
            tilt_var: tilt_var(f),
            heading: f
                .params()
                .use_mag
                .then(|| HeadingStep::of(f, used_before, gyro, s.mag_ut, dt)),
        }
    }
}

fn smooth_imulab<S, O>(fwd: Imulab, samples: &S, out: &mut O)
where
    S: SampleSource + ?Sized,
    O: OrientationStore + ?Sized,
{
    let mut bwd = fwd.clone();
    let n = samples.len();
    // The forward pass to its end, keeping a copy of it at the start of every segment.
    let mut run = ForwardRun {
        filter: fwd,
        prev: None,
    };
    let mut checkpoints = Vec::with_capacity(n.div_ceil(SEGMENT));
    for k in 0..n {
        if k % SEGMENT == 0 {
            checkpoints.push(run.clone());
        }
        if let Some(s) = samples.sample(k) {
            run.step(&s);
        }
    }
    // Hand the converged state over to the backward pass.
    let st = run.filter.state();
    bwd.set_state(
        st.q6,
        -st.bias_rad_per_s,
        HANDOVER_TILT_SIGMA_RAD,
        HANDOVER_BIAS_SIGMA_RAD_PER_S,
    );
    bwd.set_mag_state(st.mag);
    bwd.set_gyro_error_reversed(&st.gyro_error);
    // The gyro scale error is the same backwards (the reversed gyro reads (1 + k)·(−ω) − b):
    // hand it over with the forward pass's final uncertainty (6D only; a no-op otherwise).
    let scale_sigma = (6..9)
        .map(|i| st.covariance[(i, i)])
        .fold(0.0, f64::max)
        .sqrt();
    bwd.set_gyro_scale_error(st.gyro_scale_error, scale_sigma);
    // 9D: the heading offset smoothed over the forward pass's own 6D track (see the module
    // docs); 6D: none, the heading comes from the passes themselves.
    let mut heading = HeadingSmoother::new(run.filter.params());
    // Segment by segment from the last: the forward pass again from its copy, then the
    // backward pass over the same samples, fused per sample.
    let t_end = end_time(samples);
    let mut prev: Option<f64> = None;
    let mut forward: Vec<ForwardStep> = Vec::with_capacity(SEGMENT.min(n));
    while let Some(mut run) = checkpoints.pop() {
        let start = checkpoints.len() * SEGMENT;
        let end = n.min(start + SEGMENT);
        forward.clear();
        forward.extend((start..end).filter_map(|k| samples.sample(k).map(|s| run.step(&s))));
        for k in (start..end).rev() {
            let Some(s) = reversed_at(samples, k, t_end) else {
                continue;
            };
            feed_sample(&mut bwd, &s, &mut prev);
            let Some(fs) = forward.get(k - start) else {
                continue;
            };
            let (qf, vf) = (fs.earth_from_body, fs.tilt_var);
            let qb = bwd.earth_from_body();
            let vb = tilt_var(&bwd);
            let w_b = vf / (vf + vb);
            let fused = qf.try_slerp(&qb, w_b, 1e-12).unwrap_or(qf);
            let heading_from = if let Some(hs) = &fs.heading {
                // qf = rot_z(δ_f)·q6: turned by δ − δ_f it is rot_z(δ)·q6.
                let delta = heading.step(hs);
                let turn = wrap_angle(delta - hs.delta_rad);
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * qf
            } else {
                // 6D: the backward pass's heading only by as much as the forward pass is the
                // less certain one (its tilt variance the larger: while its bias is still
                // unknown near the start); the forward pass's where the two are alike.
                let w_h = ((vf - vb) / (vf + vb)).max(0.0);
                qf.try_slerp(&qb, w_h, 1e-12).unwrap_or(qf)
            };
            out.set_orientation(k, with_heading_of(&heading_from, &fused));
        }
    }
}

/// One step of the forward pass, as the heading smoother needs it.
#[derive(Clone, Copy)]
struct HeadingStep {
    /// The forward pass's heading offset `δ` after the step and the variance of its error
    /// (rad², `MagState::heading_error_var_rad2`).
    delta_rad: f64,
    delta_var: f64,
    /// `ω_up·dt` of the step's heading prediction, rad.
    turn_up_rad: f64,
    dt_secs: f64,
    /// The magnetometer was judged disturbed (no heading process noise then).
    disturbed: bool,
    /// The `δ` the step's reading called for, when the forward pass used one.
    target_rad: Option<f64>,
}

impl HeadingStep {
    fn of(
        f: &Imulab,
        used_before: u64,
        gyro: Vector3<f64>,
        mag_ut: Option<Vector3<f64>>,
        dt_secs: f64,
    ) -> Self {
        let st = f.state();
        let target_rad = mag_ut
            .filter(|_| st.mag.readings_used > used_before)
            .map(|m| {
                let h = st.q6 * st.mag.corrected_ut(&m);
                -atan2(h.y, h.x)
            });
        Self {
            delta_rad: st.mag.heading_offset_rad,
            delta_var: st.mag.heading_error_var_rad2,
            turn_up_rad: vertical_rate_rad_per_s(&st.q6, &(gyro - st.bias_rad_per_s)) * dt_secs,
            dt_secs,
            disturbed: st.mag.disturbed,
            target_rad,
        }
    }
}

/// The two-filter smoother of the 9D heading offset `δ` over the forward pass's 6D track:
/// the forward pass's filtered `δ` (readings up to `k`) fused by variance with a second run of
/// the same heading filter (`[δ, s]`, `δ̇ = −s·ω_up`, the forward pass's noise, gate and
/// fast start) backwards over the readings after `k`. Fed the forward steps from the last to
/// the first ([`HeadingSmoother::step`]).
struct HeadingSmoother {
    params: ImulabParams,
    /// The backward filter's `δ`, `s`, covariance, readings taken and error variance of `δ`:
    /// None until its first reading.
    state: Option<(f64, f64, [f64; 3], u64, f64)>,
    /// The step after the one to come (`k + 1`): its turn and time step predict back to `k`.
    next: Option<HeadingStep>,
}

impl HeadingSmoother {
    fn new(params: &ImulabParams) -> Self {
        Self {
            params: *params,
            state: None,
            next: None,
        }
    }

    /// Take forward step `k` (after step `k + 1`): the smoothed `δ` at `k`.
    fn step(&mut self, step: &HeadingStep) -> f64 {
        let p = &self.params;
        let clip = p.gyro_scale_clip;
        let mut out = step.delta_rad;
        // Predict from k + 1 back to k (the forward step k → k + 1 turned by next's ω_up·dt).
        if let (Some((delta, scale, cov, _, var)), Some(n)) = (self.state.as_mut(), &self.next) {
            let g = -n.turn_up_rad;
            let predicted = heading_cov_predicted(*cov, g, p, n.dt_secs, n.disturbed);
            let v = heading_error_var_predicted(*var, *cov, g, p, n.dt_secs);
            let d = *delta - *scale * g;
            if d.is_finite() && predicted.iter().all(|v| v.is_finite()) && v.is_finite() {
                *delta = wrap_angle(d);
                *cov = predicted;
                *var = v;
            }
        }
        // Fuse: the backward estimate here has seen the readings after k only.
        if let Some((delta_b, _, _, _, var)) = self.state.as_ref() {
            let (vf, vb) = (step.delta_var.max(1e-18), var.max(1e-18));
            let w = vf / (vf + vb);
            if w.is_finite() {
                out = wrap_angle(out + w * wrap_angle(*delta_b - out));
            }
        }
        // Then take reading k into the backward filter.
        if let Some(z) = step.target_rad {
            match self.state.as_mut() {
                None => {
                    let cov = heading_cov_initial(p);
                    self.state = Some((z, 0.0, cov, 1, cov[0]));
                }
                Some((delta, scale, cov, n, var)) => {
                    *n += 1;
                    let r = heading_reading_var(p, step.dt_secs);
                    let (measured, kd, ks) = heading_cov_measured(*cov, r);
                    if kd.is_finite() && ks.is_finite() {
                        *cov = measured;
                        let innovation = wrap_angle(z - *delta);
                        let gain = heading_gain(kd, *n);
                        *var = heading_error_var_measured(*var, gain, r);
                        *delta = wrap_angle(*delta + gain * innovation);
                        // The gyro reads (1 + s)·ω backwards as forwards.
                        *scale = (*scale + ks * innovation).clamp(-clip, clip);
                    }
                }
            }
        }
        self.next = Some(*step);
        out
    }
}

/// `tilted` turned about the earth's vertical so that its heading is `heading_from`'s: the
/// result differs from `heading_from` by a tilt only. With `e = heading_from · tilted⁻¹`
/// split as `swing · twist` (twist about the vertical, swing about a horizontal axis), the
/// result is `twist · tilted`, so `heading_from · result⁻¹ = swing`: BROAD's heading error
/// between the two is exactly zero.
fn with_heading_of(
    heading_from: &UnitQuaternion<f64>,
    tilted: &UnitQuaternion<f64>,
) -> UnitQuaternion<f64> {
    let e = heading_from * tilted.inverse();
    let twist = nalgebra::Quaternion::new(e.w, 0.0, 0.0, e.k);
    if twist.norm() < 1e-12 {
        // Tilted by 180° from each other about a horizontal axis: no heading to take.
        return *tilted;
    }
    UnitQuaternion::from_quaternion(twist) * tilted
}
