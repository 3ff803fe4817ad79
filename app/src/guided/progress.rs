//! Where a guided IMU session stands, from core's still detection
//! ([`imulab_core::calibration::imu::still_runs`]) on the samples so far: the poses held
//! (with how long), whether the board is still now, the angle turned about each gyro axis
//! between the poses as core's fit counts it ([`imulab_core::calibration::imu::observed_turns`],
//! the measure that decides whether the fit refuses an axis) and in the turn going on now, and
//! the next attitude to take. No UI here.

pub use imulab_core::calibration::imu::plan::{target_attitude, target_up};
use imulab_core::calibration::imu::{self, ImuCalibOptions, ObservedTurns, plan};
use imulab_core::formats::ImuSample;
use nalgebra::Vector3;

/// Poses the session asks for, the first rest included: core's pose plan.
pub const POSES_GOAL: usize = plan::POSES;

/// How long each pose is asked to be held, s: core's pose plan (its docs say why).
pub const HOLD_SECS: f64 = plan::HOLD_SECS;

/// A target attitude is taken when a pose's up direction is within this of the target's, rad.
const TAKEN_WITHIN_RAD: f64 = 0.5;

/// What the user is asked to do now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prompt {
    /// No samples with both gyroscope and accelerometer yet.
    NoSamples,
    /// The first rest (the still threshold is learnt from it), held this long so far, s.
    FirstRest(f64),
    /// Still in a pose, held this long so far, s.
    Hold(f64),
    /// Moving: turning to the next pose.
    Turn,
}

/// One pose: a still interval of the session.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Held for, s.
    pub held_secs: f64,
    /// The body axis pointing up (the mean accelerometer reading's direction).
    pub up_body: Vector3<f64>,
    /// Still going on (the board is held in it now).
    pub ongoing: bool,
}

/// The session's progress (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct GuidedProgress {
    poses: Vec<Pose>,
    prompt: Option<Prompt>,
    turns: ObservedTurns,
    /// Still intervals the fit uses (the still runs long enough).
    fit_intervals: usize,
    /// Samples analysed at the last update.
    analysed: usize,
    problem: Option<String>,
}

impl GuidedProgress {
    /// Look at `samples` (the session from its start) again, when at least a tenth of a second
    /// of them is new or they were cut back (a new session, playback moved back). Returns
    /// whether anything was recomputed.
    pub fn update(&mut self, samples: &[ImuSample], options: &ImuCalibOptions) -> bool {
        let n = samples.len();
        let rate_hz = rate_hz(samples);
        let step = (rate_hz * 0.1).clamp(1.0, 100.0) as usize;
        if n >= self.analysed && n < self.analysed + step && self.prompt.is_some() {
            return false;
        }
        *self = Self {
            analysed: n,
            ..Self::default()
        };
        let usable = |s: &ImuSample| s.gyro_rad_per_s.is_some() && s.accel_m_per_s2.is_some();
        if !samples.iter().any(usable) {
            self.prompt = Some(Prompt::NoSamples);
            return true;
        }
        let span = samples.last().map_or(0.0, |s| s.time_secs)
            - samples.first().map_or(0.0, |s| s.time_secs);
        if span < options.initial_rest_secs {
            self.prompt = Some(Prompt::FirstRest(span.max(0.0)));
            return true;
        }
        // Every still run however short, so that a pose shows from its first moment; the runs
        // too short for the fit are shown only while they last.
        let runs = match imu::still_runs(samples, options) {
            Ok(runs) => runs,
            Err(e) => {
                self.problem = Some(e.to_string());
                self.prompt = Some(Prompt::Turn);
                return true;
            }
        };
        let half = ((options.window_secs * rate_hz / 2.0).round() as usize).max(1);
        let time = |k: usize| samples.get(k).map_or(0.0, |s| s.time_secs);
        for (i, run) in runs.iter().enumerate() {
            let iv = run.interval;
            let ongoing = i + 1 == runs.len() && iv.end + half + 2 >= n;
            if !run.long_enough && !ongoing {
                continue;
            }
            let mean = samples
                .get(iv.start..iv.end)
                .unwrap_or_default()
                .iter()
                .filter_map(|s| s.accel_m_per_s2)
                .sum::<Vector3<f64>>();
            self.poses.push(Pose {
                held_secs: time(iv.end.saturating_sub(1)) - time(iv.start),
                up_body: mean.try_normalize(1e-9).unwrap_or_else(Vector3::z),
                ongoing,
            });
        }
        self.prompt = Some(match self.poses.last() {
            Some(p) if p.ongoing && self.poses.len() == 1 => Prompt::FirstRest(p.held_secs),
            Some(p) if p.ongoing => Prompt::Hold(p.held_secs),
            _ => Prompt::Turn,
        });
        // The turns as the fit counts them: between the still intervals it uses.
        let used: Vec<_> = runs
            .iter()
            .filter(|r| r.long_enough)
            .map(|r| r.interval)
            .collect();
        self.turns = imu::observed_turns(samples, &used);
        self.fit_intervals = used.len();
        true
    }

    /// What the user is asked to do now (`None` before the first update).
    pub fn prompt(&self) -> Option<Prompt> {
        self.prompt
    }

    /// The poses so far, the first rest first.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Poses whose hold is over or long enough.
    pub fn completed(&self) -> usize {
        self.poses
            .iter()
            .filter(|p| !p.ongoing || p.held_secs >= HOLD_SECS)
            .count()
    }

    /// Angle turned about each gyro axis between the poses so far as core's fit counts it
    /// ([`ObservedTurns::between_still_rad`]), rad: what the fit's refusal of an axis
    /// ([`imu::check_turns`]) is decided on.
    pub fn turned_rad(&self) -> Vector3<f64> {
        self.turns.between_still_rad
    }

    /// Angle turned about each gyro axis since the last pose the fit uses, as it will count
    /// once the board is held still ([`ObservedTurns::since_last_still_rad`]), rad.
    pub fn turning_rad(&self) -> Vector3<f64> {
        self.turns.since_last_still_rad
    }

    /// How many still intervals the fit uses: the poses so far held at least core's
    /// [`ImuCalibOptions::min_still_secs`], the one going on included once it is.
    pub fn fit_intervals(&self) -> usize {
        self.fit_intervals
    }

    /// Why the still detection could not run (core's words), if it could not.
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// Index into the target list of the first attitude no pose has taken yet.
    pub fn next_target(&self) -> Option<usize> {
        (0..POSES_GOAL).find(|&i| {
            let up = target_up(i);
            !self
                .poses
                .iter()
                .any(|p| p.up_body.angle(&up) < TAKEN_WITHIN_RAD)
        })
    }
}

/// The least-turned axis of `turned_rad` (0, 1, 2 for x, y, z) when it is below `needed_rad`.
pub fn missing_axis(turned_rad: &Vector3<f64>, needed_rad: f64) -> Option<usize> {
    (0..3)
        .filter(|&i| turned_rad[i] < needed_rad)
        .min_by(|&i, &j| turned_rad[i].total_cmp(&turned_rad[j]))
}

/// How one axis's turn reads beside its bar: the angle so far of the angle its scale needs
/// (`"x: 120° of 180°"`), with what the turn going on now adds once the board is held still
/// (`"x: 120° of 180°, +75° when held still"`), until it has that; then that it has enough and
/// how much it turned (`"x: enough, 391° turned (180° needed)"`), not a count past its end.
/// `turned_rad` and `turning_rad` are [`GuidedProgress::turned_rad`] and
/// [`GuidedProgress::turning_rad`].
pub fn turn_text(axis: &str, turned_rad: f64, turning_rad: f64, needed_rad: f64) -> String {
    let (turned, needed) = (turned_rad.to_degrees(), needed_rad.to_degrees());
    let turning = turning_rad.to_degrees();
    if turned_rad >= needed_rad {
        format!("{axis}: enough, {turned:.0}° turned ({needed:.0}° needed)")
    } else if turning >= 1.0 {
        format!("{axis}: {turned:.0}° of {needed:.0}°, +{turning:.0}° when held still")
    } else {
        format!("{axis}: {turned:.0}° of {needed:.0}°")
    }
}

/// How the bar of an axis reads when it is turned enough but the fit found it undetermined
/// (core's [`imu::ImuCalibError::GyroAxisUndetermined`]), in the words of the fit's refusal:
/// `"z: 206°, turn again from another attitude"`; once that turn is going on, what it adds
/// when the board is held still (`"z: 206°, turning again: +90° when held still"`), after
/// which the fit runs again.
pub fn undetermined_turn_text(axis: &str, turned_rad: f64, turning_rad: f64) -> String {
    let (turned, turning) = (turned_rad.to_degrees(), turning_rad.to_degrees());
    if turning >= 1.0 {
        format!("{axis}: {turned:.0}°, turning again: +{turning:.0}° when held still")
    } else {
        format!("{axis}: {turned:.0}°, turn again from another attitude")
    }
}

/// The samples' rate from their first and last times, Hz (100 when it cannot be told).
fn rate_hz(samples: &[ImuSample]) -> f64 {
    let (Some(a), Some(b)) = (samples.first(), samples.last()) else {
        return 100.0;
    };
    let r = (samples.len() - 1) as f64 / (b.time_secs - a.time_secs);
    if r.is_finite() && r > 0.0 { r } else { 100.0 }
}
