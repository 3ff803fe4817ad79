//! The evolving state of [`Imulab`](super::Imulab): the attitude filter's, the
//! magnetometer's and the gyro error model's.

use super::hard_iron::HardIron;
use super::{BiasLowPass, DIM, EarthLowPass};
use crate::filter::FilterStats;
use crate::filter::gyro_error::GyroErrorEstimate;
use nalgebra::{SMatrix, UnitQuaternion, Vector3};

/// The magnetometer part of the state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagState {
    /// Heading offset `δ` of the 9D estimate from the 6D one, rad (about NED z).
    pub heading_offset_rad: f64,
    /// Readings used so far for `δ` (for the running-mean start).
    pub readings_used: u64,
    /// Scale error of the 6D heading about the vertical, dimensionless: the 6D heading drifts
    /// by `heading_scale_error` times the angle turned about the vertical.
    pub heading_scale_error: f64,
    /// Covariance `[P_δδ (rad²), P_δs (rad), P_ss]` of `[heading_offset_rad,
    /// heading_scale_error]` (set at the first reading).
    pub heading_cov: [f64; 3],
    /// Variance of the error of `heading_offset_rad`, rad², given the gains actually applied
    /// (Joseph form, `V ← (1 − k)²·V + k²·R` at a reading, `V ← V + σ_g²·dt + (ω_up·dt)²·P_ss`
    /// at every step). `heading_cov[0]` sets the gain and is held while the magnetometer is
    /// judged disturbed (a tuning choice); this one keeps growing then: the honest uncertainty
    /// of the heading, for display and for the offline smoother's fusion of its two passes.
    pub heading_error_var_rad2: f64,
    /// The last reading that reached the heading test failed it (`mag_heading_th_rad`).
    pub heading_rejected: bool,
    /// Time since the heading test last passed, while it fails, seconds.
    pub heading_rejected_secs: f64,
    /// Reference field norm, µT (0 before the first reading).
    pub ref_norm_ut: f64,
    /// Reference dip angle, rad (positive down).
    pub ref_dip_rad: f64,
    /// Fast-tracking candidate norm and dip for a new reference.
    pub candidate_norm_ut: f64,
    /// Candidate dip, rad.
    pub candidate_dip_rad: f64,
    /// How long the candidate has been steady while disturbed, seconds.
    pub candidate_secs: f64,
    /// Whether the last reading was judged disturbed.
    pub disturbed: bool,
    /// Time since the last reading the heading used, while undisturbed, seconds (the span the
    /// reading's tilt evidence, `mag_tilt_drift_tau_secs`, stands for).
    pub since_used_secs: f64,
    /// The last reading given, µT (for `ignore_repeated_mag`).
    pub last_mag_ut: Option<Vector3<f64>>,
    /// A hard-iron offset found while disturbed, and the readings gathered for its fit.
    pub(crate) hard_iron: HardIron,
}

impl MagState {
    /// The hard-iron offset the readings are corrected by, µT (body frame): zero until a fit
    /// of disturbed readings has found one (`mag_hard_iron_tau_secs`).
    pub fn hard_iron_offset_ut(&self) -> Vector3<f64> {
        self.hard_iron.offset_ut
    }

    /// A reading as the heading uses it, µT: corrected by the hard-iron offset.
    pub fn corrected_ut(&self, mag_ut: &Vector3<f64>) -> Vector3<f64> {
        mag_ut - self.hard_iron.offset_ut
    }
}

/// The readings at rest waiting to be used as bias measurements (`rest_commit_delay_secs`): the
/// block being gathered and the last complete one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RestBlocks {
    /// Sum of the gyro readings times their steps over the current block, rad.
    pub sum_rad: Vector3<f64>,
    /// Length of the current block, seconds.
    pub secs: f64,
    /// The last complete block: its mean reading (rad/s) and its length (seconds).
    pub complete: Option<(Vector3<f64>, f64)>,
}

/// The evolving state of [`Imulab`](super::Imulab).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImulabState {
    /// 6D orientation `earth_from_body` (NED up to a heading).
    pub q6: UnitQuaternion<f64>,
    /// Gyro-bias estimate, rad/s, body frame.
    pub bias_rad_per_s: Vector3<f64>,
    /// Gyro scale-factor error estimate per body axis, dimensionless (the gyro reads
    /// `(1 + k)·ω + b`; zero unless `gyro_scale_sigma_init > 0`).
    pub gyro_scale_error: Vector3<f64>,
    /// Whether the scale states are estimated (set at (re)initialisation from
    /// `gyro_scale_sigma_init > 0`).
    pub scale_states: bool,
    /// Error covariance of `[φ (earth, rad), δb (body, rad/s), δk (body, 1)]`; the last three
    /// rows and columns are used only with `scale_states`.
    pub covariance: SMatrix<f64, DIM, DIM>,
    /// Whether the first usable sample has set the orientation.
    pub initialised: bool,
    /// Low-passed gyro, rad/s (rest detector).
    pub gyro_lp_rad_per_s: Vector3<f64>,
    /// Low-passed accelerometer, m/s² (rest detector).
    pub accel_lp_m_per_s2: Vector3<f64>,
    /// Earth-frame (6D) low-pass of the specific force (its running-mean start and filter
    /// state, m/s²).
    pub accel_lp: EarthLowPass,
    /// The inputs of the gyro error measurements over the current step, and their low-passes.
    pub bias_lp: BiasLowPass,
    /// The gyro's error model learnt in motion and at rest (bias and, with
    /// `gyro_matrix_sigma_init > 0`, scale and cross-axis errors); its bias is
    /// `bias_rad_per_s`.
    pub gyro_error: GyroErrorEstimate,
    /// How long the rest criterion has held, seconds.
    pub rest_secs: f64,
    /// Whether the body is judged at rest.
    pub rest: bool,
    /// The accelerometer's last variance inflation factor (1 = undisturbed).
    pub accel_inflation: f64,
    /// Time of skipped samples carried to the next good one, seconds.
    pub pending_dt_secs: f64,
    /// Time since the cold start (initialisation from an accelerometer reading), seconds;
    /// infinite after a state handed over (`set_state`): the low-pass's start-up ramp.
    pub since_cold_start_secs: f64,
    /// The earth-frame low-pass's delay in force, seconds (`accel_lp_tau_secs`, shorter
    /// during the start-up ramp).
    pub accel_lp_tau_now_secs: f64,
    /// The earth-frame low-pass's last output, m/s² (the reference of the spike clip).
    pub accel_lp_out_m_per_s2: Vector3<f64>,
    /// Winsorised mean square of the earth-frame specific force's deviation from that
    /// output, m²/s⁴ (the spike clip's scale).
    pub accel_deviation_sq_m2_per_s4: f64,
    /// The step (seconds) the mean square's gain is for.
    pub accel_deviation_dt_secs: f64,
    /// The mean square's gain at that step, `1 − exp(−dt/τ)`.
    pub accel_deviation_gain: f64,
    /// Low-passed power of the horizontal earth-frame specific force's deviation from the
    /// low-passed one (the linear acceleration the low-pass is removing), m²/s⁴.
    pub accel_linacc_power_m2_per_s4: f64,
    /// The readings at rest not yet used as bias measurements.
    pub rest_blocks: RestBlocks,
    /// Magnetometer part.
    pub mag: MagState,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

impl Default for ImulabState {
    fn default() -> Self {
        Self {
            q6: UnitQuaternion::identity(),
            bias_rad_per_s: Vector3::zeros(),
            gyro_scale_error: Vector3::zeros(),
            scale_states: false,
            covariance: SMatrix::zeros(),
            initialised: false,
            gyro_lp_rad_per_s: Vector3::zeros(),
            accel_lp_m_per_s2: Vector3::zeros(),
            accel_lp: EarthLowPass::default(),
            bias_lp: BiasLowPass::default(),
            gyro_error: GyroErrorEstimate::default(),
            rest_secs: 0.0,
            rest: false,
            accel_inflation: 1.0,
            pending_dt_secs: 0.0,
            since_cold_start_secs: f64::INFINITY,
            accel_lp_tau_now_secs: 0.0,
            accel_lp_out_m_per_s2: Vector3::zeros(),
            accel_deviation_sq_m2_per_s4: f64::INFINITY,
            accel_deviation_dt_secs: 0.0,
            accel_deviation_gain: 0.0,
            accel_linacc_power_m2_per_s4: 0.0,
            rest_blocks: RestBlocks::default(),
            mag: MagState::default(),
            stats: FilterStats::default(),
        }
    }
}
