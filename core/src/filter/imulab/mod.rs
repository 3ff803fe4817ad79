//! imulab's own filter: an error-state Kalman filter for tilt and gyro bias, a model of the
//! gyro's errors (bias, scale and cross-axis) learnt while the body moves, rest detection, and a
//! separate magnetometer heading correction with disturbance detection and rejection.
//!
//! # Design
//! The structure follows ideas from the literature, written afresh for imulab:
//! - **Tilt and bias (6D)**: a 6-state error-state Kalman filter (Solà, "Quaternion kinematics
//!   for the error-state Kalman filter", 2017; NXP's accel+gyro Kalman filter, AN5023) with the
//!   state `x = [φ, δb]`: `φ` the attitude error in the *earth* frame
//!   (`q_est = exp(φ) ⊗ q_true`) and `δb = b_est − b_true` the gyro-bias error (body frame).
//!   The nominal orientation integrates the bias-corrected gyro with the exact exponential map,
//!   `q ← q ⊗ exp((ω − b)·dt)`. The error propagates as `φ̇ = −R·δb + n_g`, `δḃ = n_b`, so with
//!   `R = earth_from_body` the transition is `Φ = [[I, −R·dt], [0, I]]` and the covariance
//!   `P ← Φ P Φᵀ + diag(σ_g²·dt, σ_b²·dt)`.
//! - **Accelerometer**: the specific force rotated to the (6D) earth frame is gravity plus the
//!   linear acceleration, and the linear acceleration averages out over a window (its integral,
//!   the velocity, stays bounded): so the filter low-passes `R·a` *in the earth frame* (time
//!   constant `accel_lp_tau_secs`, a second-order Butterworth filter as in VQF: its central
//!   idea, Laidig & Seel 2023; [`EarthLowPass`]) and uses the
//!   direction of the low-passed vector as its measurement of "up". The low-passed vector is
//!   turned with every correction of the orientation, so it stays in the gyro-consistent frame.
//!   Its unit direction `u` is "up" `(0, 0, −1)` plus `φ × up`, so `(u_y, −u_x) = (φ_x, φ_y)`
//!   plus noise: a linear measurement of two error components. The heading component `φ_z` is
//!   corrected through its correlation in `P`; the bias gets no gain from this update (a
//!   "consider" state): in motion it is learnt by the gyro error model below, which treats the
//!   correction's low-pass delay explicitly. The measurement noise density
//!   `σ_a` (rad·√s; variance per sample `σ_a²/dt`, so behaviour does not depend on the rate)
//!   can be inflated by the instantaneous linear acceleration (deviation of `|a|` from `g`,
//!   angular rate), after Sabatini (2006) and x-io Fusion's acceleration rejection:
//!   `σ² = σ_a²·(1 + (Δ|a|/accel_norm_scale)² + (|ω|/rate_scale)²)`. Measured on BROAD, with the
//!   earth-frame low-pass on, that inflation only made things worse, so its defaults switch it
//!   off (scales of 100 m/s² and 1000 rad/s); the low-pass is what handles linear acceleration
//!   (on BROAD's fast-translation trials imulab's 6D error stays near VQF's, while those of
//!   the filters without such a low-pass, `eskf`, `madgwick` and `mahony`, are many times
//!   larger: `BENCHMARKS.md` "Orientation accuracy on BROAD, tuned", per trial).
//! - **Spikes**: a tap on the board is a spike of tens of m/s² over a few milliseconds, whose
//!   integral the low-pass would spread over seconds of tilt (on BROAD's tapping trial, up to
//!   100 m/s²). So before the low-pass, a reading whose earth-frame specific force deviates
//!   from the low-pass's last output by more than `accel_spike_clip_sigmas` times the running
//!   rms of those deviations (winsorised: a clipped deviation counts at the bound; and the
//!   bound at least that many times 1 m/s²) is pulled in to that distance; sustained linear
//!   acceleration raises the rms within a fraction of a second and passes. Optionally
//!   (`accel_noise_linacc_secs`, off) the tilt measurement's noise density grows with the
//!   measured power of the horizontal linear acceleration, `σ_a² + k·P/g²`: it slows the
//!   correction, which halves the hand motion's leak in the industrial grade's shaky cells but
//!   lets the gyro's errors drift the tilt everywhere else (at 0.3 s the sweep's seed set 0
//!   went from 0.81× to 0.94× the best other filter, BROAD's 9D from 0.68× to 0.83× VQF's).
//! - **Start-up ramp**: after a cold start the bias is unknown, and its drift through a 2 s
//!   delay is the early tilt's largest error; so once the running mean over the first
//!   `accel_lp_ramp_hold_secs` has ended the low-pass's delay is shortened, growing in
//!   proportion to the time since the cold start to all of `accel_lp_tau_secs` at
//!   `accel_lp_ramp_secs` (from 0.4 s at 2 s to 2 s at 10 s with the defaults), and the motion
//!   bias measurement's variance is multiplied by `(τ/τ_now)²` meanwhile (the gyro error model's
//!   low-pass assumes a steady delay, and a short one lets more linear acceleration through).
//!   The first 2 s are those without the ramp, so a body that starts at rest has its bias
//!   measured by the rest detector first. The ramp also follows how settled the bias is: the
//!   delay is never shorter than the one through which the bias's horizontal uncertainty
//!   `σ_h` drifts the tilt by `accel_lp_ramp_bias_lag_rad`, so once a rest (or the motion)
//!   has pinned the bias the full delay is back, whatever the clock says.
//! - **Gyro scale (6D)**: the gyro reads `(1 + k)·ω + b` with a small unknown scale-factor
//!   error `k` per body axis; in 6D three more error states `δk = k_est − k` extend the state
//!   (`gyro_scale_sigma_init > 0`; not in 9D, which has its own heading scale state, below). The
//!   rate is corrected as `(ω_m − b)/(1 + k)` and the error propagates as
//!   `φ̇ = −R·δb − R·diag(ω)·δk`, so `Φ` gains the block `−R·diag(ω)·dt`. The accelerometer
//!   observes `δk` of an axis while the body turns about it with the axis horizontal (the tilt
//!   error grows as `k·ω·t`); about the vertical it is unobservable, like the heading. Above
//!   `gyro_scale_gate_rate_rad_per_s` the accelerometer update leaves the scale states alone (a
//!   Schmidt "consider" update: zero gain for them, their cross-covariance still updated),
//!   because fast rotation brings centripetal acceleration that the low-pass does not remove.
//!   Off by default. Measured on BROAD (`docs/filter_rejected.md`, row "6D gyro
//!   scale states"): the estimates stay small, and what changed the errors was the covariance:
//!   an uncertain scale correlates the heading error with the tilt error, so each
//!   accelerometer update also turns the heading. Forward in time that made the 6D error
//!   0.891× VQF's; on the same recordings played backwards 1.185× (VQF's unchanged), and with
//!   those heading corrections blocked 1.011× and 1.013×: the accelerometer does not observe
//!   the heading, and the turns it gave it were the luck of one time direction, so the states
//!   stay an option for gyros with a known large scale error.
//! - **Gyro error in motion** ([`super::gyro_error`]): the gyro reads `ω + b + M·ω`, with the
//!   bias `b` and a matrix `M` of scale-factor (diagonal) and cross-axis (off-diagonal)
//!   errors; all twelve are the state of their own Kalman filter. The tilt correction that
//!   follows the low-passed direction turns the orientation at the low-passed drift rate, and
//!   the drift is the gyro error seen through the rotation, `R·(e − ê)`: so the corrections
//!   summed over a step, divided by its length, plus the low-passed `R·ê` measure the
//!   low-passed `R·Φ(ω)` times the true parameters (`Φ(ω) = [I, ω_x·I, ω_y·I, ω_z·I]`). This
//!   is VQF's motion bias estimation (Laidig & Seel 2023: low-pass `R` and `R·b̂` with the
//!   filter the correction follows) extended to the error matrix. Each axis's bias is seen
//!   while it is horizontal and its column of `M` while the body turns about it; as the body
//!   moves, all are. The steps are `BIAS_STEP_SECS` (0.4 s) long, the inputs integrated over
//!   them, so fast rotation does not alias. At rest the attitude filter's own rest update
//!   below corrects the bias (and, through its correlation, the attitude); the gyro error
//!   model starts each step from that bias, and its update of the bias reaches the attitude
//!   filter as a consider update of the other states' correlations with it. The matrix prior
//!   (`gyro_matrix_sigma_init`, 0.3 %) and bound (`gyro_matrix_clip`, 1 %) are small: on
//!   BROAD's translation and magnet trials the linear acceleration the low-pass lets through
//!   teaches a wide prior cross-axis errors up to any bound, while on its rotation trials the
//!   scale estimates come out at the sensor's −0.3 … −0.5 %. A 9D variant reads the bias about
//!   the vertical from the magnetometer's heading drift (`heading_bias_noise_rad_per_sqrt_s`,
//!   off by default). The motion measurement's noise is estimated from its innovations
//!   (their power beyond `h·P·hᵀ`, averaged over `motion_bias_adapt_secs`: the
//!   innovation-based adaptive noise of Mehra and of Sage & Husa) and used, times
//!   `motion_bias_adapt_gain`, where it is larger than `motion_bias_noise_rad_per_sqrt_s`:
//!   a recording whose corrections carry linear acceleration teaches the model less of it.
//!   The model also estimates the **accelerometer's bias** `β` (`accel_bias_sigma_init_m_per_s2`):
//!   it moves the low-passed "up" by `(R·β)_h/g`, a tilt error that turns with the body, so
//!   over a step the tilt the correction follows moves by `(ΔR·β)/g` (rows `y` and `−x`), three
//!   more columns of the same measurement; the estimate is subtracted from every reading
//!   before the low-pass. The gyro tells this apart from a drift only through the attitude's
//!   changes (about a fixed "up" it is a matrix error's form), so its prior is small, and
//!   steps faster than `gyro_scale_gate_rate_rad_per_s` leave it alone (a sensor off the
//!   rotation axis feels, while turning steadily, a centripetal force fixed in the body).
//!   Why it matters: with the accelerometer's bias, scale and cross-axis errors taken out of
//!   the simulator (`sim_trace --clean-accel`), the 9D error on seven cells each of the
//!   BNO055, ICM-20948 and MPU-9250 grades falls from 0.88–2.98° to 0.30–1.68° (the ESKF's,
//!   whose magnetometer also corrects the tilt, from 0.86–3.39° to 0.38–2.50°); the estimate
//!   takes a part of that (`BENCHMARKS.md` "How the filter defaults were chosen").
//! - **Rest**: the body is at rest when, for `rest_min_secs`, the gyro and accelerometer stay
//!   within `rest_gyro_th_rad_per_s` and `rest_accel_th_m_per_s2` of their own low-passed values
//!   (time constant `rest_filter_tau_secs`), the rest criterion of VQF, and the low-passed,
//!   bias-corrected rate is below `rest_gyro_th_rad_per_s` too (a slow steady turn is not rest).
//!   At rest the gyro itself is
//!   a measurement of the bias (`ω = b + n`, noise density `rest_bias_noise`), which pins the
//!   bias (including its vertical component, which the accelerometer cannot see) within seconds.
//! - **Heading (9D)**: the 9D orientation is `rot_z(δ) ⊗ q6`, the 6D estimate turned about the
//!   vertical by the heading offset `δ`. Each magnetometer reading, rotated into the 6D earth
//!   frame, gives the offset that puts the field's horizontal part to north; `δ` follows it in
//!   a two-state Kalman filter (below) whose steady-state gain at rest is `dt/tau_mag_secs`
//!   (weights of at least `2/(n+1)` over the first readings: fast initial convergence that
//!   forgets the earliest readings, taken while the tilt still converged). Its variance grows
//!   with time, not with readings, so a magnetometer that repeats readings (sample-and-hold,
//!   skipped) or whose readings are judged disturbed does not slow the correction per second
//!   (while disturbed, the variance is held: the first readings after a disturbance are often
//!   still disturbed, and a catch-up gain made BROAD's disturbed group worse).
//!   The accelerometer's and the rest's updates also turn `q6` about the vertical (through
//!   the heading's correlations with the tilt and the bias in `P`, wide after a cold start),
//!   and `rot_z(δ) ⊗ q6` would turn with them until the magnetometer brought it back over
//!   `tau_mag_secs`; so during the start-up (the clock of the low-pass's ramp) `δ` takes them
//!   over (`heading_turn_transfer`) and the 9D heading is left to the magnetometer. Not after
//!   it: then a bias error the accelerometer sees drifts a tilted body's heading too, part of
//!   those corrections is right, and BROAD's 9D error is lower without the transfer.
//!   What the 9D heading error is made of, measured on the simulator sweep's cells (the
//!   readings replaced by counterfactual ones): the magnetometer's noise almost nothing; the
//!   tilt error `φ` of `q6` along the field's horizontal direction, which moves the heading
//!   that puts the field to north by `φ·tan(dip)` (2.4× at 67°), most of it (on the industrial
//!   grade's shaky cell with rests and its 50 Hz cell nearly all, most in the first 10 s: the
//!   tilt of the low-pass's running-mean start); the rest the lag of `δ` behind the 6D
//!   heading's drift. Carrying the tilt corrections over to `δ` as well (the readings it
//!   averages re-referenced to the corrected tilt) lost on the consumer grades, where the
//!   corrections fix tilt errors newer than the readings.
//! - **Heading scale (9D)**: the 6D heading drifts by a gyro scale-factor error times the
//!   angle turned *about the vertical*, which no accelerometer sees (on BROAD's rotation trials
//!   the 6D heading drift is `s·∫ω_up dt`, with `s` of −0.3 … −0.5 %, within 1.1° rms of trial
//!   08's drift: `BENCHMARKS.md` "How the filter defaults were chosen"). The 9D heading filter
//!   has the state `[δ, s]`:
//!   `δ̇ = −s·ω_up` (`ω_up` the vertical component of the bias-corrected rate in the 6D earth
//!   frame), `ṡ` a random walk (`gyro_scale_walk_per_sqrt_s`), `s` clipped to
//!   `gyro_scale_clip`, prior `heading_scale_sigma_init` (0 switches it off); the magnetometer's
//!   heading observes `δ`, and `s` through their correlation. The process noise of `δ` is the
//!   gyro noise density `σ_g`, the reading's noise density `tau_mag·σ_g`. So after fast
//!   turning the heading follows the learnt drift instead of lagging it by `tau_mag` (the
//!   held-out figure: `BENCHMARKS.md` "How the filter defaults were chosen",
//!   `heading_scale_sigma_init`'s row).
//! - **The magnetometer's tilt evidence (9D, off by default)**: a tilt error `φ_n` of `q6`
//!   about the field's horizontal direction `n` moves the heading that puts the field to north
//!   by `tan(dip)·φ_n`, so the heading innovation `ν` carries it (with the 9D heading's own
//!   error). The smallest rotation that carries the reading's field onto the reference
//!   direction (an equal prior on the tilt and the heading error) has the tilt part
//!   `sin(dip)·cos(dip)·ν` about `n`. With `mag_tilt_drift_tau_secs` > 0 the gyro error model
//!   counts `(Δt/τ)` times it as one more tilt correction of its step; the attitude itself is
//!   not turned (turning it changed the errors only through what the gyro error model then
//!   learnt from the accelerometer's counter-corrections: with the turn counted as a
//!   correction both signs equalled the defaults). Off, because a steady heading drift about
//!   the vertical makes a steady innovation that it reads as a tilt drift, a loop that one
//!   held-out sweep cell runs away on (`docs/filter_rejected.md`).
//!   Keeping the magnetometer out of the tilt/bias filter keeps magnetic disturbances out of the
//!   inclination (the decoupling of Madgwick's and VQF's filters).
//! - **Magnetic disturbances**: the field's norm and dip angle are compared with a reference
//!   (learnt from the first readings, then slowly updated while undisturbed); a reading off by
//!   more than `mag_norm_th` (relative) or `mag_dip_th_rad` is disturbed and not used. A new,
//!   steady field that persists for `mag_new_field_secs` becomes the reference (the sensor moved
//!   to a different environment). A magnet or magnetised part fastened to the device instead
//!   adds a field fixed in the *body* frame, a hard-iron offset `h`: every reading is then
//!   disturbed for as long as it stays, but as the body turns the readings lie on a sphere of
//!   the reference norm about `h`. So the disturbed readings (forgotten with the time constant
//!   `mag_hard_iron_tau_secs`) are fitted with a sphere, and a well-determined fit of that
//!   radius, with the readings close to it and most recent readings disturbed, becomes the
//!   offset every reading is corrected by (a hard-iron calibration that runs only while the
//!   readings are disturbed: readings the tests accept are never changed by it, and a field
//!   fixed in the earth frame, a magnet nearby, is no such sphere). Optionally
//!   (`mag_heading_th_rad`, off by default, on in the offline smoother) a reading whose
//!   heading disagrees with the estimate by more than a threshold is disturbed too, until the
//!   disagreement has lasted `mag_recovery_secs`: it catches a field turned with little change
//!   of norm or dip (x-io Fusion's magnetic rejection is this test).
//!
//! # Tuning and measured limits
//! The defaults are one parameter set for every recording. The gyro error model's (motion
//! noise, matrix prior and bound, bias prior) were chosen on seed set 1 of the simulator's
//! sensor-grade sweep (`sim::grades::cell_config_in_set`) and on BROAD; they are scored on
//! seed set 0, which they were not chosen on, and on BROAD by cross-validation over motion
//! groups and over recordings (`benches/fusion/cv.sh`). The older parameters (gyro noise,
//! accelerometer low-pass, magnetometer thresholds, heading time constant) were tuned on the
//! 18 BROAD trials. Figures: `BENCHMARKS.md`. On BROAD most of the 6D error is heading drift
//! from gyro scale and misalignment errors of 0.3–0.5 %, about the vertical, which no
//! accelerometer sees; the gyro error model learns the part the accelerometer does see (the
//! turning about horizontal axes), and the magnetometer bounds the rest in 9D.
//!
//! Parameters ([`ImulabParams`]), state ([`ImulabState`]) and derived coefficients
//! ([`ImulabCoefficients`], recomputed when a parameter changes) are kept apart.
//!
//! # Cost
//! A sample costs ≈ 150–200 ns natively in 9D (6 error states, and the gyro error model's 12
//! updated 2.5 times a second; the figure depends on the machine) and about the same in
//! WebAssembly (`BENCHMARKS.md`, "Filter speed"). The
//! covariance is updated blockwise and only in its upper triangle (it stays exactly
//! symmetric, so no re-symmetrisation), the Kalman updates are the closed-form 2 × 2
//! (accelerometer) and 3 × 3 (rest) ones on fixed-size arrays, the rest detector compares
//! squared norms with squared thresholds, and the exponential maps, low-pass gains and
//! normalisations are short series where their arguments are small (`sin`, `cos`, `exp` and
//! `atan2` are software routines in WebAssembly); the two `atan2` of the magnetometer update
//! (dip and heading) are a polynomial after octant reduction (`fast_math::atan2`, within 5e-12
//! rad of the library, twice as fast natively).
//!
//! Conventions as in the crate docs: NED, Hamilton quaternions, `earth_from_body`.

mod attitude;
mod gyro_error_step;
mod hard_iron;
pub(super) mod heading;
mod lowpass;
mod params;
mod state;

pub use gyro_error_step::BiasLowPass;
pub use lowpass::EarthLowPass;
pub use params::{ImulabCoefficients, ImulabParams};
pub use state::{ImulabState, MagState, RestBlocks};

use super::common::{begin_update, finite, gyro_bookkeeping, stale_mag};
use super::gyro_error::{GYRO_ERROR_PARAMS, GyroErrorEstimate};
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    initial_earth_from_body,
};
use gyro_error_step::BIAS_STEP_SECS;
use nalgebra::{SMatrix, UnitQuaternion, Vector3};

/// Error-state dimension with the gyro-scale states (`[φ, δb, δk]`).
const DIM: usize = 9;

/// imulab's filter (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Imulab {
    params: ImulabParams,
    coefficients: ImulabCoefficients,
    state: ImulabState,
}

impl Default for Imulab {
    fn default() -> Self {
        let params = ImulabParams::default();
        Self {
            params,
            coefficients: ImulabCoefficients::from_params(&params),
            state: ImulabState::default(),
        }
    }
}

impl Imulab {
    /// A filter with validated parameters.
    pub fn new(params: ImulabParams) -> Result<Self, FilterError> {
        // `max_dt_secs` is no parameter by name: any finite positive step bound will do.
        if !(params.max_dt_secs.is_finite() && params.max_dt_secs > 0.0) {
            return Err(FilterError::InvalidParameter {
                name: "max_dt_secs",
                value: params.max_dt_secs,
                reason: "must be finite and > 0",
            });
        }
        params.check()?;
        Ok(Self {
            params,
            coefficients: ImulabCoefficients::from_params(&params),
            state: ImulabState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ImulabParams {
        &self.params
    }

    /// The derived coefficients.
    pub fn coefficients(&self) -> &ImulabCoefficients {
        &self.coefficients
    }

    /// The state.
    pub fn state(&self) -> &ImulabState {
        &self.state
    }

    /// The 6D estimate (heading free), `earth_from_body`, NED up to a rotation about z.
    pub fn earth_from_body_6d(&self) -> UnitQuaternion<f64> {
        self.state.q6
    }

    /// The 9D estimate, `rot_z(δ) ⊗ q6` (equal to the 6D one until a magnetometer reading).
    pub fn earth_from_body_9d(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.state.mag.heading_offset_rad)
            * self.state.q6
    }

    /// Set the 6D orientation and bias (e.g. to start a backward pass from a forward pass's
    /// end) with the given tilt and bias uncertainties; marks the filter initialised.
    pub fn set_state(
        &mut self,
        earth_from_body: UnitQuaternion<f64>,
        bias_rad_per_s: Vector3<f64>,
        tilt_sigma_rad: f64,
        bias_sigma_rad_per_s: f64,
    ) {
        let st = &mut self.state;
        st.q6 = earth_from_body;
        st.bias_rad_per_s = bias_rad_per_s;
        st.covariance = SMatrix::zeros();
        let (t, b) = (tilt_sigma_rad.powi(2), bias_sigma_rad_per_s.powi(2));
        // The scale states are a 6D feature (see `gyro_scale_sigma_init`).
        let k = if self.params.use_mag {
            0.0
        } else {
            self.params.gyro_scale_sigma_init.powi(2)
        };
        st.scale_states = k > 0.0;
        for i in 0..3 {
            st.covariance[(i, i)] = t;
            st.covariance[(i + 3, i + 3)] = b;
            st.covariance[(i + 6, i + 6)] = k;
        }
        st.mag.heading_offset_rad = 0.0;
        st.gyro_error =
            GyroErrorEstimate::new(bias_sigma_rad_per_s, self.params.gyro_matrix_sigma_init)
                .with_accel_bias(
                    self.params.accel_bias_sigma_init_m_per_s2,
                    self.params.accel_bias_clip_m_per_s2,
                );
        st.gyro_error.set_bias(
            [bias_rad_per_s.x, bias_rad_per_s.y, bias_rad_per_s.z],
            bias_sigma_rad_per_s,
        );
        st.bias_lp = BiasLowPass::default();
        st.since_cold_start_secs = f64::INFINITY;
        st.initialised = true;
    }

    /// Start the gyro error model from a forward pass's, for a pass over the same samples
    /// time-reversed (gyro negated): the reversed gyro reads `−ω_m = ω' − b + M·ω'` with
    /// `ω' = −ω`, so the bias changes sign and the matrix stays (their correlations change
    /// sign too).
    pub fn set_gyro_error_reversed(&mut self, forward: &GyroErrorEstimate) {
        if forward.states != self.state.gyro_error.states {
            return;
        }
        let mut g = *forward;
        for i in 0..3 {
            g.theta[i] = -g.theta[i];
            for j in 3..GYRO_ERROR_PARAMS {
                g.covariance[i][j] = -g.covariance[i][j];
                g.covariance[j][i] = -g.covariance[j][i];
            }
        }
        let b = g.bias();
        self.state.bias_rad_per_s = Vector3::new(b[0], b[1], b[2]);
        self.state.gyro_error = g;
    }

    /// Replace the magnetometer state (heading offset, reference field), e.g. to continue a
    /// forward pass's state in a backward pass.
    pub fn set_mag_state(&mut self, mag: MagState) {
        self.state.mag = mag;
        self.state.mag.last_mag_ut = None;
    }

    fn initialise(&mut self, a: &Vector3<f64>, m: Option<Vector3<f64>>) -> bool {
        let Some(q0) = initial_earth_from_body(*a, None) else {
            return false;
        };
        let p = self.params;
        self.set_state(
            q0,
            Vector3::zeros(),
            p.tilt_sigma_init_rad,
            p.bias_sigma_init_rad_per_s,
        );
        // A large heading uncertainty too (the 6D heading is arbitrary anyway).
        self.state.covariance[(2, 2)] = p.tilt_sigma_init_rad.powi(2);
        self.state.accel_lp_m_per_s2 = *a;
        self.state.since_cold_start_secs = 0.0;
        if let Some(m) = m {
            self.mag_update(m, 0.0);
        }
        true
    }

    /// Set the gyro scale-factor error estimate (dimensionless, per body axis) and its
    /// uncertainty (one sigma), e.g. to hand a forward pass's estimate to a backward pass. No
    /// effect unless the scale states are on (`gyro_scale_sigma_init > 0` at initialisation).
    pub fn set_gyro_scale_error(&mut self, scale_error: Vector3<f64>, sigma: f64) {
        let st = &mut self.state;
        if !st.scale_states {
            return;
        }
        let clip = self.params.gyro_scale_clip;
        st.gyro_scale_error = scale_error.map(|k| k.clamp(-clip, clip));
        for i in 6..DIM {
            for j in 0..DIM {
                st.covariance[(i, j)] = 0.0;
                st.covariance[(j, i)] = 0.0;
            }
            st.covariance[(i, i)] = sigma * sigma;
        }
    }
}

impl Imulab {
    /// The earth-frame low-pass's delay for the sample `dt` seconds long: `accel_lp_tau_secs`,
    /// shortened in proportion to the time since a cold start over the first
    /// `accel_lp_ramp_secs` (at least a tenth of it).
    fn accel_lp_tau_now(&mut self, dt: f64) -> f64 {
        let p = &self.params;
        let st = &mut self.state;
        let mut tau = p.accel_lp_tau_secs;
        // The running mean that starts the low-pass keeps the full delay (its own fast start).
        // The clock runs until both the ramp and the hold of the learning have ended.
        if st.since_cold_start_secs < p.accel_lp_ramp_secs.max(p.accel_lp_ramp_hold_secs)
            && (st.accel_lp.running() || p.accel_lp_ramp_after_mean < 0.5)
        {
            st.since_cold_start_secs += dt;
            let held = p.accel_lp_ramp_hold_delay > 0.5
                && st.since_cold_start_secs < p.accel_lp_ramp_hold_secs;
            if p.accel_lp_ramp_secs > 0.0 && !held {
                let mut k = st.since_cold_start_secs / p.accel_lp_ramp_secs;
                if p.accel_lp_ramp_bias_lag_rad > 0.0 {
                    // The bias's horizontal uncertainty, `σ_h² = tr_xy(R·P_bb·Rᵀ)`.
                    let r = st.q6.to_rotation_matrix();
                    let pbb = st.covariance.fixed_view::<3, 3>(3, 3);
                    let pe = r.matrix() * pbb * r.matrix().transpose();
                    let sigma_h = (pe[(0, 0)] + pe[(1, 1)]).max(0.0).sqrt();
                    k = k.max(p.accel_lp_ramp_bias_lag_rad / (sigma_h * p.accel_lp_tau_secs));
                }
                tau *= k.clamp(0.1, 1.0);
            }
        }
        st.accel_lp_tau_now_secs = tau;
        tau
    }
}

gyro_bookkeeping!(Imulab);

impl OrientationFilter for Imulab {
    fn mag_calibration_changed(&mut self) {
        // The reference norm and dip were of the old correction: re-acquire them (and the
        // heading offset's fast start) from the next readings; the heading offset itself is
        // the best guess until then, and the heading scale error is the gyro's.
        self.state.mag = MagState {
            heading_offset_rad: self.state.mag.heading_offset_rad,
            heading_scale_error: self.state.mag.heading_scale_error,
            ..MagState::default()
        };
        self.state.bias_lp.heading_running = false;
    }

    fn reset(&mut self) {
        self.state = ImulabState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let (dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut) = input.parts();
        let Some((dt, (a, m))) = begin_update(
            self,
            dt_secs,
            &gyro_rad_per_s,
            |f| {
                let st = &mut f.state;
                // The readings as measured (the updates normalise them where they need to),
                // with finite squared norms: readings beyond 1e154 would overflow them (fuzzed).
                let a = accel_m_per_s2.filter(|a| {
                    let ok = finite(a) && a.norm_squared() > 1e-12 && a.norm_squared().is_finite();
                    if !ok {
                        st.stats.rejected_accel += 1;
                    }
                    ok
                });
                let repeated = stale_mag(
                    f.params.ignore_repeated_mag,
                    &gyro_rad_per_s,
                    mag_ut,
                    &mut st.mag.last_mag_ut,
                );
                let m = if f.params.use_mag && !repeated {
                    mag_ut.filter(|m| {
                        let ok =
                            finite(m) && m.norm_squared() > 1e-18 && m.norm_squared().is_finite();
                        if !ok {
                            st.stats.rejected_mag += 1;
                        }
                        ok
                    })
                } else {
                    None
                };
                (a, m)
            },
            |f, &(a, m)| {
                if let Some(a) = a
                    && f.initialise(&a, m)
                {
                    return true;
                }
                // No usable accelerometer yet: start at identity and integrate the gyro.
                let p = f.params;
                f.set_state(
                    UnitQuaternion::identity(),
                    Vector3::zeros(),
                    1.0,
                    p.bias_sigma_init_rad_per_s,
                );
                false
            },
        ) else {
            return;
        };
        let gyro_model = self.params.motion_bias_noise_rad_per_sqrt_s > 0.0;
        let (r_dt, w) = self.predict(&gyro_rad_per_s, dt);
        let turned_before_rad = self.state.bias_lp.heading_corrections_rad;
        self.rest_detect(&gyro_rad_per_s, a.as_ref(), dt);
        if self.state.rest {
            if self.params.accel_lp_ramp_pause < -0.5 {
                // At rest the bias is measured directly: the ramp has done its work.
                self.state.since_cold_start_secs = f64::INFINITY;
            }
            self.rest_sample(&gyro_rad_per_s, dt);
        } else {
            self.state.rest_blocks = RestBlocks::default();
        }
        if let Some(a) = a {
            self.accel_update(&a, &gyro_rad_per_s, dt);
        }
        if self.params.use_mag && self.state.mag.readings_used > 0 {
            self.heading_follow_turn(turned_before_rad);
            self.heading_predict(&gyro_rad_per_s, dt);
        }
        if let Some(m) = m {
            self.mag_update(m, dt);
        }
        // During the low-pass's start-up ramp its delay changes from sample to sample, which the
        // gyro error model's matching low-pass does not follow (`accel_lp_ramp_pause`: it learns
        // from the ramp's end); and over the first `accel_lp_ramp_hold_secs` it does not learn
        // at all, so the rest detector has its chance first.
        let ramping = (self.params.accel_lp_ramp_pause > 0.5
            && self.state.since_cold_start_secs < self.params.accel_lp_ramp_secs)
            || self.state.since_cold_start_secs < self.params.accel_lp_ramp_hold_secs;
        if gyro_model && self.state.accel_lp.running() && !ramping {
            self.gyro_error_sample(&r_dt, &w, dt);
            if self.state.bias_lp.pending_secs >= BIAS_STEP_SECS {
                self.gyro_error_step();
            }
        }
        self.state.stats.updates += 1;
    }

    fn earth_from_body(&self) -> UnitQuaternion<f64> {
        if self.params.use_mag {
            self.earth_from_body_9d()
        } else {
            self.state.q6
        }
    }

    fn stats(&self) -> FilterStats {
        self.state.stats
    }

    fn internals(&self) -> FilterInternals {
        let st = &self.state;
        let p = &st.covariance;
        FilterInternals {
            gyro_bias_rad_per_s: Some(st.bias_rad_per_s),
            rest: Some(st.rest),
            accel_disturbed: Some(st.accel_inflation > 4.0),
            mag_disturbed: self.params.use_mag.then_some(st.mag.disturbed),
            scalars: vec![
                ("accel_variance_inflation", st.accel_inflation),
                ("tilt_sigma_rad", (p[(0, 0)] + p[(1, 1)]).max(0.0).sqrt()),
                ("heading_sigma_rad", p[(2, 2)].max(0.0).sqrt()),
                (
                    "bias_sigma_rad_per_s",
                    (p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).max(0.0).sqrt(),
                ),
                ("gyro_scale_error_x", st.gyro_scale_error.x),
                ("gyro_scale_error_y", st.gyro_scale_error.y),
                ("gyro_scale_error_z", st.gyro_scale_error.z),
                ("gyro_matrix_xx", st.gyro_error.theta[3]),
                ("gyro_matrix_yy", st.gyro_error.theta[7]),
                ("gyro_matrix_zz", st.gyro_error.theta[11]),
                (
                    "gyro_cross_axis_max",
                    [4, 5, 6, 8, 9, 10]
                        .iter()
                        .map(|&i| st.gyro_error.theta[i].abs())
                        .fold(0.0, f64::max),
                ),
                ("accel_bias_x_m_per_s2", st.gyro_error.accel_bias()[0]),
                ("accel_bias_y_m_per_s2", st.gyro_error.accel_bias()[1]),
                ("accel_bias_z_m_per_s2", st.gyro_error.accel_bias()[2]),
                ("heading_offset_rad", st.mag.heading_offset_rad),
                ("heading_scale_error", st.mag.heading_scale_error),
                (
                    "heading_offset_sigma_rad",
                    st.mag.heading_error_var_rad2.max(0.0).sqrt(),
                ),
                ("mag_ref_norm_ut", st.mag.ref_norm_ut),
                ("mag_ref_dip_rad", st.mag.ref_dip_rad),
            ],
        }
    }

    fn parameters(&self) -> Vec<ParamInfo> {
        self.params.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), FilterError> {
        self.params.set(name, value)?;
        self.coefficients = ImulabCoefficients::from_params(&self.params);
        Ok(())
    }
}
