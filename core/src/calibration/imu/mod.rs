//! Calibration of the whole IMU without equipment: the multi-position method of D. Tedaldi,
//! A. Pretto and E. Menegatti, "A Robust and Easy to Implement Method for IMU Calibration
//! without External Equipments" (ICRA 2014).
//!
//! The user holds the board still in nine or more attitudes and turns it by hand between them.
//! Still intervals are found from the accelerometer's variance (and the gyro's, which a slow
//! turn cannot pass); the accelerometer is calibrated so that every still reading has the norm
//! of gravity; the gyroscope so that integrating it between two still intervals turns the first
//! interval's gravity direction into the second's. Each is fitted alone first, as Tedaldi et
//! al. do, then both together with each still attitude's gravity direction estimated
//! alongside: a still mean's norm is what the accelerometer's parameters see, its direction
//! what the turns are compared with, and both carry its noise.
//!
//! **Models** (raw readings in, calibrated out, both in SI units):
//! - accelerometer `a_cal = T_a · K_a · (a_raw − b_a)`, `K_a = diag(s_x, s_y, s_z)` the scale,
//!   `T_a = [[1, −α_yz, α_zy], [0, 1, −α_zx], [0, 0, 1]]` the non-orthogonality of its axes.
//!   Norms see no rotation, so the calibrated frame is fixed by convention: its z is the
//!   accelerometer's z axis, its y lies in the plane of the accelerometer's y and z axes. Nine
//!   parameters, observed when the still attitudes point gravity in enough directions.
//! - gyroscope `ω_cal = T_g · K_g · (ω_raw − b_g)`, `K_g` the scale, `T_g = [[1, −γ_yz, γ_zy],
//!   [γ_xz, 1, −γ_zx], [−γ_xy, γ_yx, 1]]` its axes' misalignment with the calibrated
//!   accelerometer frame (six angles, small). The bias `b_g` is the mean rate over the still
//!   intervals; the nine others are observed by the turns, each axis's scale only as far as the
//!   board turns about it with gravity off it ([`observed_turns`], reported per axis in
//!   [`ImuCalibration::turned_rad`]; an axis turned less than
//!   [`ImuCalibOptions::min_turn_rad`] is refused before the fit).
//!
//! The matrices are reported as their products `accel_matrix = T_a·K_a` and
//! `gyro_matrix = T_g·K_g`, with standard deviations from the fits' covariance. A fit that
//! leaves a parameter it writes less sure than [`ImuCalibOptions::max_sigma`] is refused,
//! naming the axis and what to do ([`ImuCalibError::GyroAxisUndetermined`],
//! [`ImuCalibError::AccelAxisUndetermined`]): turned enough, an axis can still be undetermined
//! (one turn about it, or turns that retrace one another, fix only two of its three unknowns).

mod determined;
pub mod export;
mod guided;
mod joint;
mod lm;
pub mod plan;
pub mod recording;
mod still;
mod turns;

pub use still::{StillRun, still_intervals, still_runs};
pub use turns::{ObservedTurns, check_turns, observed_turns};

use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::formats::ImuSample;
use guided::noise_estimate;

/// Options of [`calibrate_imu`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuCalibOptions {
    /// Gravity's magnitude where the recording was made, m/s².
    pub gravity_m_per_s2: f64,
    /// Length of the initial rest whose accelerometer variance sets the still threshold, s.
    pub initial_rest_secs: f64,
    /// Window of the running variance, s.
    pub window_secs: f64,
    /// A window is still when its accelerometer variance is below this multiple of the
    /// initial rest's (Tedaldi et al. find the fit best for multiples of a few).
    pub threshold_factor: f64,
    /// Shortest still interval used, s.
    pub min_still_secs: f64,
    /// Fewest still attitudes accepted (nine parameters a sensor: nine at least).
    pub min_poses: usize,
    /// Least angle turned about each axis over the whole session, as [`observed_turns`] counts
    /// it (between still attitudes, with gravity off the axis), rad: below it that axis's gyro
    /// scale is refused as unobserved.
    pub min_turn_rad: f64,
    /// The largest standard deviation accepted for a parameter the fit writes, as a share of
    /// the reading it corrects (dimensionless): a scale factor's σ; an angle's, rad (the share
    /// of another axis's reading it mixes in); the accelerometer bias's over
    /// [`Self::gravity_m_per_s2`] (per axis [`ImuCalibration::accel_axis_sigma`] and
    /// [`ImuCalibration::gyro_axis_sigma`], all of them [`ImuCalibration::largest_sigma`]).
    /// Above it the session has not determined that axis and the fit is refused
    /// ([`ImuCalibError::GyroAxisUndetermined`],
    /// [`ImuCalibError::AccelAxisUndetermined`]). 1 %: a third of a consumer part's ±3 % scale
    /// tolerance (the MPU-6050's datasheet), as the recording method's
    /// [`recording::RecordingCalibOptions::max_scale_sigma`]. On the simulator (MPU-6050
    /// grade, PRNG seeds 1–16 and 101–124, `core/examples/imu_cal_plan.rs`) the largest σ of
    /// any such parameter is 0.038 % on the planned session the app asks for, 0.059 % on the
    /// random one and 0.064 % on any layout the plan was chosen among: fifteen times below the
    /// bound at least.
    /// The gyro bias is not checked: it is the mean of the still readings, whose σ is their
    /// scatter over `√n` whatever the attitudes.
    pub max_sigma: f64,
}

impl Default for ImuCalibOptions {
    fn default() -> Self {
        Self {
            gravity_m_per_s2: crate::STANDARD_GRAVITY_M_PER_S2,
            initial_rest_secs: 2.0,
            window_secs: 0.5,
            threshold_factor: 6.0,
            min_still_secs: 1.0,
            min_poses: 9,
            min_turn_rad: std::f64::consts::PI,
            max_sigma: 0.01,
        }
    }
}

/// Why an IMU calibration could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImuCalibError {
    /// The recording lacks a sensor the method needs.
    #[error("the recording has no {sensor} readings")]
    MissingSensor {
        /// `"gyroscope"` or `"accelerometer"`.
        sensor: &'static str,
    },
    /// The recording does not start with the rest the still threshold is learnt from.
    #[error(
        "the recording must start with {needed_secs} s held still (the threshold for \"still\" is \
         learnt from it)"
    )]
    NoInitialRest {
        /// The rest needed, s.
        needed_secs: f64,
    },
    /// Too few still attitudes.
    #[error(
        "{found} still attitudes found, at least {needed} are needed: hold the board still in more attitudes"
    )]
    TooFewPoses {
        /// Still intervals found.
        found: usize,
        /// Still intervals needed.
        needed: usize,
    },
    /// The board was not turned enough about an axis to observe its gyro scale
    /// ([`observed_turns`]: between still attitudes, with gravity off the axis).
    #[error(
        "the board turned only {turned_deg:.0}° about its {axis} axis between still attitudes \
         (at least {needed_deg:.0}° needed): turn it about {axis} too, with {axis} level"
    )]
    Unobserved {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// Angle turned about it as [`observed_turns`] counts it, degrees.
        turned_deg: f64,
        /// Angle needed, degrees.
        needed_deg: f64,
    },
    /// The turns did not determine a gyro axis: its scale or its direction (its column of
    /// `T_g·K_g`) has a σ above [`ImuCalibOptions::max_sigma`]. A turn from one still attitude
    /// to the next is seen only as it carries the first's gravity direction into the second's,
    /// and a whole family of turns does that (about any axis in the plane midway between the
    /// two directions): turns about an axis fix two of its three unknowns, and only a turn about
    /// it between another pair of attitudes fixes the third. A turn back the way it came, or a
    /// half turn after a half turn (between opposite sides), repeats the first turn's pair.
    #[error(
        "the {axis} gyro's scale and axis are not determined (scale ±{scale_sigma_pct:.1} %, axis \
         ±{axis_sigma_deg:.1}°; at most ±{max_sigma_pct:.0} % and ±{:.1}° accepted): turn the \
         board about {axis} again from another attitude, a quarter turn from where it is with \
         {axis} level, then hold it still",
        (.max_sigma_pct / 100.0).to_degrees()
    )]
    GyroAxisUndetermined {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// The scale's σ, %.
        scale_sigma_pct: f64,
        /// The larger σ of the two angles of the axis's direction (its column of `T_g·K_g`),
        /// degrees.
        axis_sigma_deg: f64,
        /// [`ImuCalibOptions::max_sigma`], %.
        max_sigma_pct: f64,
    },
    /// The still attitudes did not determine an accelerometer axis: its scale, its bias (over
    /// g) or an angle of its non-orthogonality has a σ above [`ImuCalibOptions::max_sigma`].
    /// The norms tell an axis's scale from its bias only where gravity points along it both
    /// ways, and see an angle between two axes only where gravity has a part along both at
    /// once: a session on the six faces alone leaves the angles free.
    #[error(
        "the accelerometer's {axis} axis is not determined (±{sigma_pct:.1} % of a reading; at \
         most ±{max_sigma_pct:.0} % accepted): hold the board still in more attitudes, {axis} up \
         and {axis} down, and tilted halfway between {axis} and the other axes"
    )]
    AccelAxisUndetermined {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// The largest σ of its scale, its bias over g and its angles, % of a reading.
        sigma_pct: f64,
        /// [`ImuCalibOptions::max_sigma`], %.
        max_sigma_pct: f64,
    },
    /// An option is out of range.
    #[error("option {name} = {value} is out of range")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The least-squares fit did not produce finite parameters.
    #[error("the {sensor} fit did not converge")]
    NotConverged {
        /// `"accelerometer"` or `"gyroscope"`.
        sensor: &'static str,
    },
}

/// A still interval: sample indices `start..end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StillInterval {
    /// The recording it is in (0 for a single recording).
    pub recording: usize,
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
}

/// Which method made an [`ImuCalibration`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImuCalibMethod {
    /// The guided multi-position session ([`calibrate_imu`]): gyroscope and accelerometer.
    Guided,
    /// Any 9D recording ([`recording::calibrate_gyro_from_recordings`]): the gyroscope only;
    /// the accelerometer part is the identity, not estimated.
    Recording {
        /// Windows that passed the norm checks.
        windows: usize,
        /// Of those, the windows the robust fit kept (weight above one half).
        windows_used: usize,
        /// Whether the cross-axis terms were fitted (else `gyro_matrix` is diagonal).
        cross_axis: bool,
        /// Per gyro axis: its scale fitted, or held at 1 and why.
        axes: [recording::GyroAxisFit; 3],
        /// Per gyro axis, with several recordings: χ²/dof of the recordings' own scale
        /// estimates about their weighted mean (≈ 1 when they agree within their σ; NaN with
        /// fewer than two recordings that observe the axis).
        recordings_chi2_per_dof: [f64; 3],
    },
}

impl ImuCalibMethod {
    /// `"guided"` or `"recording"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Guided => "guided",
            Self::Recording { .. } => "recording",
        }
    }

    /// Whether the accelerometer part was estimated.
    #[must_use]
    pub fn accel_estimated(self) -> bool {
        matches!(self, Self::Guided)
    }
}

/// The calibration of both inertial sensors.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuCalibration {
    /// The method that made it.
    pub method: ImuCalibMethod,
    /// Gyroscope bias `b_g`, rad/s.
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// Its standard deviation, rad/s.
    pub gyro_bias_sigma_rad_per_s: Vector3<f64>,
    /// `T_g·K_g`.
    pub gyro_matrix: Matrix3<f64>,
    /// Standard deviations of the gyro scale factors `s_x, s_y, s_z` (dimensionless).
    pub gyro_scale_sigma: Vector3<f64>,
    /// Standard deviations of the gyro misalignments `γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx`, rad.
    pub gyro_misalignment_sigma_rad: [f64; 6],
    /// Accelerometer bias `b_a`, m/s².
    pub accel_bias_m_per_s2: Vector3<f64>,
    /// Its standard deviation, m/s².
    pub accel_bias_sigma_m_per_s2: Vector3<f64>,
    /// `T_a·K_a`.
    pub accel_matrix: Matrix3<f64>,
    /// Standard deviations of the accelerometer scale factors (dimensionless).
    pub accel_scale_sigma: Vector3<f64>,
    /// Standard deviations of the accelerometer's non-orthogonality angles `α_yz, α_zy, α_zx`,
    /// rad.
    pub accel_misalignment_sigma_rad: [f64; 3],
    /// The still intervals used.
    pub still_intervals: Vec<StillInterval>,
    /// Angle turned about each gyro axis over the session as [`observed_turns`] counts it
    /// (between still attitudes, with gravity off the axis: what observes the gyro scales), rad.
    pub turned_rad: Vector3<f64>,
    /// RMS of `1 − |a_cal|/g` over the still intervals (dimensionless).
    pub accel_rms_residual: f64,
    /// RMS angle between each still interval's measured gravity direction and the one the
    /// calibrated gyro predicts from the interval before, rad.
    pub gyro_rms_residual_rad: f64,
    /// The sensors' noise, from the still intervals.
    pub noise: NoiseEstimate,
}

/// The sensors' noise as the still intervals show it (what Kalibr's `imu.yaml` asks for).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseEstimate {
    /// Gyro white-noise density, rad/s/√Hz.
    pub gyro_noise_density_rad_per_s_sqrt_hz: f64,
    /// Accelerometer white-noise density, m/s²/√Hz.
    pub accel_noise_density_m_per_s2_sqrt_hz: f64,
    /// Gyro bias random walk, rad/s/√s (rad/s²/√Hz), from the drift of the still intervals'
    /// mean rates; NaN with fewer than two still intervals in a recording.
    pub gyro_bias_walk_rad_per_s_sqrt_s: f64,
    /// The first recording's median sample rate, Hz.
    pub rate_hz: f64,
}

impl ImuCalibration {
    /// What is applied to the readings: the biases and matrices.
    #[must_use]
    pub fn correction(&self) -> ImuCorrection {
        ImuCorrection {
            gyro_bias_rad_per_s: self.gyro_bias_rad_per_s,
            gyro_matrix: self.gyro_matrix,
            accel_bias_m_per_s2: self.accel_bias_m_per_s2,
            accel_matrix: self.accel_matrix,
        }
    }

    /// A sample with both inertial readings calibrated (the magnetometer as it was).
    #[must_use]
    pub fn apply(&self, s: &ImuSample) -> ImuSample {
        self.correction().apply(s)
    }
}

/// The part of an [`ImuCalibration`] applied to readings, as an exported calibration file
/// carries it ([`export::parse_json`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuCorrection {
    /// Gyroscope bias `b_g`, rad/s.
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// `T_g·K_g`.
    pub gyro_matrix: Matrix3<f64>,
    /// Accelerometer bias `b_a`, m/s².
    pub accel_bias_m_per_s2: Vector3<f64>,
    /// `T_a·K_a`.
    pub accel_matrix: Matrix3<f64>,
}

impl ImuCorrection {
    /// A sample with both inertial readings calibrated (the magnetometer as it was):
    /// `ω_cal = T_g·K_g·(ω_raw − b_g)`, `a_cal = T_a·K_a·(a_raw − b_a)`.
    #[must_use]
    pub fn apply(&self, s: &ImuSample) -> ImuSample {
        ImuSample {
            gyro_rad_per_s: s
                .gyro_rad_per_s
                .map(|w| self.gyro_matrix * (w - self.gyro_bias_rad_per_s)),
            accel_m_per_s2: s
                .accel_m_per_s2
                .map(|a| self.accel_matrix * (a - self.accel_bias_m_per_s2)),
            ..*s
        }
    }
}

/// Calibrate gyroscope and accelerometer from a guided session (see the module docs): the
/// recording starts with [`ImuCalibOptions::initial_rest_secs`] held still, then alternates
/// still attitudes and hand turns.
pub fn calibrate_imu(
    samples: &[ImuSample],
    options: &ImuCalibOptions,
) -> Result<ImuCalibration, ImuCalibError> {
    calibrate_imu_recordings(&[samples], options)
}

/// Calibrate gyroscope and accelerometer from one or several guided sessions of the same IMU,
/// each as [`calibrate_imu`] takes it. One fit over all of them: the accelerometer over every
/// still attitude, the gyro over every turn between two still attitudes of the same recording
/// (nothing is known of the turn between two recordings). Still intervals are numbered by
/// recording ([`StillInterval::recording`]).
pub fn calibrate_imu_recordings(
    recordings: &[&[ImuSample]],
    options: &ImuCalibOptions,
) -> Result<ImuCalibration, ImuCalibError> {
    if !recordings
        .iter()
        .flat_map(|r| r.iter())
        .any(|s| s.gyro_rad_per_s.is_some())
    {
        return Err(ImuCalibError::MissingSensor {
            sensor: "gyroscope",
        });
    }
    let mut intervals = Vec::new();
    for (index, samples) in recordings.iter().enumerate() {
        intervals.extend(
            still_intervals(samples, options)?
                .into_iter()
                .map(|iv| StillInterval {
                    recording: index,
                    ..iv
                }),
        );
    }
    if intervals.len() < options.min_poses {
        return Err(ImuCalibError::TooFewPoses {
            found: intervals.len(),
            needed: options.min_poses,
        });
    }
    let part = |iv: &StillInterval| &recordings[iv.recording][iv.start..iv.end];
    let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    let mean = |iv: &StillInterval, read: &dyn Fn(&ImuSample) -> Option<Vector3<f64>>| {
        let v: Vec<Vector3<f64>> = part(iv).iter().filter_map(read).filter(finite).collect();
        (!v.is_empty()).then(|| v.iter().sum::<Vector3<f64>>() / v.len() as f64)
    };
    let accel_means: Vec<Vector3<f64>> = intervals
        .iter()
        .map(|iv| mean(iv, &|s| s.accel_m_per_s2))
        .collect::<Option<_>>()
        .ok_or(ImuCalibError::MissingSensor {
            sensor: "accelerometer",
        })?;

    // What the turns observe of each gyro scale, known before any fit: an axis turned too
    // little is refused here, as a guided page that shows the same measure says it will be.
    let turned: Vector3<f64> = recordings
        .iter()
        .enumerate()
        .map(|(index, samples)| {
            let own: Vec<StillInterval> = intervals
                .iter()
                .filter(|iv| iv.recording == index)
                .map(|iv| StillInterval {
                    recording: 0,
                    ..*iv
                })
                .collect();
            observed_turns(samples, &own).between_still_rad
        })
        .sum();
    check_turns(&turned, options)?;

    // The accelerometer: every still mean has the norm of gravity.
    let g = options.gravity_m_per_s2;
    let typical = {
        let mut norms: Vec<f64> = accel_means.iter().map(Vector3::norm).collect();
        norms.sort_by(f64::total_cmp);
        norms[norms.len() / 2]
    };
    let p0 = DVector::from_vec(vec![
        0.0,
        0.0,
        0.0,
        g / typical,
        g / typical,
        g / typical,
        0.0,
        0.0,
        0.0,
    ]);
    let accel_residuals = |p: &DVector<f64>| {
        let (m, b) = accel_model(p);
        DVector::from_iterator(
            accel_means.len(),
            accel_means
                .iter()
                .map(|a| 1.0 - (m * (a - b)).norm_squared() / (g * g)),
        )
    };
    let accel_fit = lm::solve(p0, &accel_residuals, 200).ok_or(ImuCalibError::NotConverged {
        sensor: "accelerometer",
    })?;
    let up_of = |p: &DVector<f64>| -> Vec<Vector3<f64>> {
        let (m, b) = accel_model(p);
        accel_means
            .iter()
            .map(|a| (m * (a - b)).normalize())
            .collect()
    };

    // The gyro bias: the mean rate while still.
    let rest: Vec<Vector3<f64>> = intervals
        .iter()
        .flat_map(|iv| part(iv).iter())
        .filter_map(|s| s.gyro_rad_per_s)
        .filter(finite)
        .collect();
    if rest.len() < 2 {
        return Err(ImuCalibError::MissingSensor {
            sensor: "gyroscope",
        });
    }
    let n = rest.len() as f64;
    let gyro_bias = rest.iter().sum::<Vector3<f64>>() / n;
    let gyro_std = (rest
        .iter()
        .map(|w| (w - gyro_bias).component_mul(&(w - gyro_bias)))
        .sum::<Vector3<f64>>()
        / (n - 1.0))
        .map(f64::sqrt);
    // The samples are not independent over a still interval only if the noise is coloured;
    // for white noise the mean's deviation is σ/√n.
    let gyro_bias_sigma = gyro_std / n.sqrt();

    // The gyro: integrated from one still interval to the next it turns the gravity direction
    // of the first into that of the second (`u_k = Rᵀ·u_{k−1}`, R the turn of the body).
    // The bias wanders over a session (bias instability, a consumer gyro's warm-up): each turn
    // is integrated with the bias interpolated in time between the mean rates of the still
    // intervals either side. A straight line fitted to all the intervals' means has less white
    // noise but cannot follow the walk, and on the simulator that error is the larger one; the
    // means' own noise is part of each turn's weight in the joint fit.
    let interval_mean: Vec<Vector3<f64>> = intervals
        .iter()
        .map(|iv| mean(iv, &|s| s.gyro_rad_per_s).unwrap_or(gyro_bias))
        .collect();
    let noise = noise_estimate(recordings, &intervals, &interval_mean);
    // (recording, from sample, to sample, index of the interval before the turn)
    let segments: Vec<(usize, usize, usize, usize)> = (1..intervals.len())
        .filter(|&k| intervals[k].recording == intervals[k - 1].recording)
        .map(|k| {
            let (a, b) = (&intervals[k - 1], &intervals[k]);
            (a.recording, a.end.saturating_sub(1), b.start, k - 1)
        })
        .collect();
    let segment_steps = |m: &Matrix3<f64>, &(rec, from, to, k): &(usize, usize, usize, usize)| {
        let samples: &[ImuSample] = recordings[rec];
        let bias = (interval_mean[k], interval_mean[k + 1]);
        steps(samples, from, to, m, bias).collect::<Vec<_>>()
    };
    let integrate = |m: &Matrix3<f64>| -> Vec<UnitQuaternion<f64>> {
        segments
            .iter()
            .map(|seg| {
                segment_steps(m, seg)
                    .into_iter()
                    .fold(UnitQuaternion::identity(), |q, (w, dt)| {
                        q * UnitQuaternion::from_scaled_axis(w * dt)
                    })
            })
            .collect()
    };
    let turn_residuals = |m: &Matrix3<f64>, up: &[Vector3<f64>]| {
        let mut r = Vec::with_capacity(3 * segments.len());
        for (turn, seg) in integrate(m).iter().zip(&segments) {
            let k = seg.3;
            let d = up[k + 1] - turn.inverse_transform_vector(&up[k]);
            r.extend_from_slice(&[d.x, d.y, d.z]);
        }
        DVector::from_vec(r)
    };
    let up = up_of(&accel_fit.params);
    let gyro_residuals = |p: &DVector<f64>| turn_residuals(&gyro_model(p), &up);
    let q0 = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let gyro_fit = lm::solve(q0, &gyro_residuals, 100).ok_or(ImuCalibError::NotConverged {
        sensor: "gyroscope",
    })?;

    // Both sensors at once, each still attitude's gravity direction an unknown of its own
    // (`joint`): every still mean is weighted by its own noise (the white-noise density over
    // its length), every turn by the gyro's angle random walk over it and by the noise of the
    // two mean rates its bias is interpolated between.
    let accel_mean_sigma: Vec<f64> = intervals
        .iter()
        .map(|iv| {
            let n = part(iv)
                .iter()
                .filter_map(|s| s.accel_m_per_s2)
                .filter(finite)
                .count() as f64;
            let rate = rate_hz(recordings[iv.recording]).unwrap_or(f64::NAN);
            (noise.accel_noise_density_m_per_s2_sqrt_hz * (rate / n).sqrt()).max(1e-9 * g)
        })
        .collect();
    let turn_sigma: Vec<(usize, f64)> = segments
        .iter()
        .map(|&(rec, from, to, k)| {
            let s = recordings[rec];
            let time = |i: usize| s[i.min(s.len() - 1)].time_secs;
            let length = |iv: &StillInterval| (time(iv.end - 1) - time(iv.start)).max(1e-3);
            let span = (time(to) - time(from)).max(0.0);
            let density = noise.gyro_noise_density_rad_per_s_sqrt_hz;
            // The bias error at either end, `N/√T_end`, integrates to half the span each.
            let ends = 1.0 / length(&intervals[k]) + 1.0 / length(&intervals[k + 1]);
            let variance = density * density * (span + 0.25 * span * span * ends);
            (k, variance.sqrt().max(1e-9))
        })
        .collect();
    let problem = joint::JointProblem {
        accel_means: &accel_means,
        accel_mean_sigma: &accel_mean_sigma,
        gravity_m_per_s2: g,
        turns: &turn_sigma,
        integrate: &integrate,
        accel_model,
        gyro_model,
    };
    let joint = joint::fit(&problem, &accel_fit.params, &gyro_fit.params).ok_or(
        ImuCalibError::NotConverged {
            sensor: "gyroscope",
        },
    )?;
    let split = |p: &DVector<f64>| (p.rows(0, 9).into_owned(), p.rows(9, 9).into_owned());
    let sigma = lm::sigmas(&joint);
    let (accel_params, gyro_params) = split(&joint.params);
    let (accel_matrix, accel_bias) = accel_model(&accel_params);
    let gyro_matrix = gyro_model(&gyro_params);
    let accel_sigma = sigma.rows(0, 9).into_owned();
    let gyro_sigma = sigma.rows(9, 9).into_owned();
    let accel_residual = accel_residuals(&accel_params);
    let gyro_residual = turn_residuals(&gyro_matrix, &up_of(&accel_params));

    let rms =
        |v: &DVector<f64>, per: usize| (v.norm_squared() / (v.len() / per).max(1) as f64).sqrt();
    let cal = ImuCalibration {
        method: ImuCalibMethod::Guided,
        gyro_bias_rad_per_s: gyro_bias,
        gyro_bias_sigma_rad_per_s: gyro_bias_sigma,
        gyro_matrix,
        gyro_scale_sigma: Vector3::new(gyro_sigma[6], gyro_sigma[7], gyro_sigma[8]),
        gyro_misalignment_sigma_rad: [
            gyro_sigma[0],
            gyro_sigma[1],
            gyro_sigma[2],
            gyro_sigma[3],
            gyro_sigma[4],
            gyro_sigma[5],
        ],
        accel_bias_m_per_s2: accel_bias,
        accel_bias_sigma_m_per_s2: Vector3::new(accel_sigma[6], accel_sigma[7], accel_sigma[8]),
        accel_matrix,
        accel_scale_sigma: Vector3::new(accel_sigma[3], accel_sigma[4], accel_sigma[5]),
        accel_misalignment_sigma_rad: [accel_sigma[0], accel_sigma[1], accel_sigma[2]],
        still_intervals: intervals,
        turned_rad: turned,
        // |a_cal|²/g² = 1 − r, so 1 − |a_cal|/g ≈ r/2.
        accel_rms_residual: 0.5 * rms(&accel_residual, 1),
        gyro_rms_residual_rad: rms(&gyro_residual, 3),
        noise,
    };
    determined::check(&cal, options)?;
    Ok(cal)
}

/// `T_a·K_a` and `b_a` from `[α_yz, α_zy, α_zx, s_x, s_y, s_z, b_x, b_y, b_z]`.
fn accel_model(p: &DVector<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let t = Matrix3::new(1.0, -p[0], p[1], 0.0, 1.0, -p[2], 0.0, 0.0, 1.0);
    let k = Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5]));
    (t * k, Vector3::new(p[6], p[7], p[8]))
}

/// `T_g·K_g` from `[γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx, s_x, s_y, s_z]`.
fn gyro_model(p: &DVector<f64>) -> Matrix3<f64> {
    let t = Matrix3::new(1.0, -p[0], p[1], p[2], 1.0, -p[3], -p[4], p[5], 1.0);
    t * Matrix3::from_diagonal(&Vector3::new(p[6], p[7], p[8]))
}

/// The calibrated rate and time step of each step from sample `from` to sample `to`: the mean
/// of consecutive readings, less the bias interpolated in time from `bias_from` to `bias_to`;
/// steps without both readings or with an unusable time step are left out.
fn steps<'a>(
    samples: &'a [ImuSample],
    from: usize,
    to: usize,
    matrix: &'a Matrix3<f64>,
    (bias_from, bias_to): (Vector3<f64>, Vector3<f64>),
) -> impl Iterator<Item = (Vector3<f64>, f64)> + 'a {
    let end = to.min(samples.len().saturating_sub(1));
    let t0 = samples.get(from).map_or(0.0, |s| s.time_secs);
    let span = samples.get(end).map_or(0.0, |s| s.time_secs) - t0;
    (from..end).filter_map(move |k| {
        let (w0, w1) = (samples[k].gyro_rad_per_s?, samples[k + 1].gyro_rad_per_s?);
        let dt = samples[k + 1].time_secs - samples[k].time_secs;
        if !(dt.is_finite() && dt > 0.0) {
            return None;
        }
        let f = if span > 0.0 {
            ((samples[k].time_secs - t0) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let bias = bias_from + (bias_to - bias_from) * f;
        Some((matrix * (0.5 * (w0 + w1) - bias), dt))
    })
}

/// The median sample rate, Hz.
fn rate_hz(samples: &[ImuSample]) -> Option<f64> {
    let mut dts: Vec<f64> = samples
        .windows(2)
        .map(|w| w[1].time_secs - w[0].time_secs)
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if dts.is_empty() {
        return None;
    }
    dts.sort_by(f64::total_cmp);
    let dt = dts[dts.len() / 2];
    (dt > 0.0).then(|| 1.0 / dt)
}

fn check_options(o: &ImuCalibOptions) -> Result<(), ImuCalibError> {
    let checks = [
        ("gravity_m_per_s2", o.gravity_m_per_s2, 0.0),
        ("initial_rest_secs", o.initial_rest_secs, 0.0),
        ("window_secs", o.window_secs, 0.0),
        ("threshold_factor", o.threshold_factor, 1.0),
        ("min_still_secs", o.min_still_secs, 0.0),
        ("max_sigma", o.max_sigma, 0.0),
    ];
    for (name, value, above) in checks {
        if !(value.is_finite() && value > above) {
            return Err(ImuCalibError::InvalidOption { name, value });
        }
    }
    Ok(())
}
