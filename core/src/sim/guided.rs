//! The guided IMU calibration session (the multi-position method of
//! [`crate::calibration::imu`]): the board held still at the start, then alternately turned by
//! hand and held still in a new attitude; the attitudes random, or those of the app's pose
//! plan ([`crate::calibration::imu::plan`]) as a hand reaches them.

use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{PI, TAU};

use super::config::{MotionConfig, RestPeriod, SimConfig};
use super::prng::Prng;
use super::{SimError, SimOutput, simulate_moving};
use crate::calibration::imu::plan;

/// How far a hand misses a planned attitude's up direction, at most, rad (12°).
const HAND_TILT_RAD: f64 = 0.21;

/// How far a hand turns a planned attitude about the vertical, at most, rad (45°): the plan
/// names only the axis that points up.
const HAND_YAW_RAD: f64 = PI / 4.0;

/// The PRNG stream of the hand's errors (the simulator's own streams are 1–6).
const HAND_STREAM: u64 = 7;

/// The timing of a simulated guided session.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidedSession {
    /// Still attitudes after the initial rest (the rest is one more).
    pub poses: usize,
    /// The initial rest the still threshold is learnt from, s.
    pub initial_rest_secs: f64,
    /// Each hand turn, s.
    pub turn_secs: f64,
    /// Each still attitude, s.
    pub hold_secs: f64,
    /// Peak rate of each body axis during a random turn, rad/s (a planned turn's rate follows
    /// from its angle and `turn_secs`).
    pub amplitude_rad_per_s: f64,
    /// The attitudes follow the pose plan ([`plan::TARGETS_UP`], repeated when there are more
    /// poses), each reached by the smallest turn from the last and missed as a hand misses it
    /// (up to 12° off the planned up direction, up to 45° about the vertical); otherwise they
    /// are wherever the simulator's random motion leaves the board.
    pub planned: bool,
}

impl Default for GuidedSession {
    /// Sixteen random attitudes of 4.5 s after 3 s at rest, 2.5 s turns at up to 1.6 rad/s:
    /// 115 s.
    fn default() -> Self {
        Self {
            poses: 16,
            initial_rest_secs: 3.0,
            turn_secs: 2.5,
            hold_secs: 4.5,
            amplitude_rad_per_s: 1.6,
            planned: false,
        }
    }
}

impl GuidedSession {
    /// The session the app asks for: the pose plan, held [`plan::HOLD_SECS`] each, after 3 s
    /// at rest (the first planned attitude), with 2.5 s turns.
    #[must_use]
    pub fn planned() -> Self {
        Self {
            poses: plan::POSES - 1,
            hold_secs: plan::HOLD_SECS,
            planned: true,
            ..Self::default()
        }
    }

    /// The session's length, s.
    #[must_use]
    pub fn duration_secs(&self) -> f64 {
        self.initial_rest_secs + self.poses as f64 * (self.turn_secs + self.hold_secs)
    }

    /// `base` (its sensor errors, rate and seed) moving as this session: the rest periods, the
    /// turns' amplitude and the length, and for a planned session the first attitude; the rest
    /// of `base.motion` is kept. Simulate it with [`Self::simulate`].
    #[must_use]
    pub fn config(&self, base: SimConfig) -> SimConfig {
        let mut rest_periods = vec![RestPeriod {
            start_secs: 0.0,
            duration_secs: self.initial_rest_secs,
        }];
        let mut t = self.initial_rest_secs;
        for _ in 0..self.poses {
            t += self.turn_secs;
            rest_periods.push(RestPeriod {
                start_secs: t,
                duration_secs: self.hold_secs,
            });
            t += self.hold_secs;
        }
        let initial_earth_from_body = if self.planned {
            self.planned_attitudes(base.seed)[0]
        } else {
            base.initial_earth_from_body
        };
        SimConfig {
            duration_secs: t,
            initial_earth_from_body,
            motion: MotionConfig {
                amplitude_rad_per_s: self.amplitude_rad_per_s,
                rest_periods,
                ..base.motion
            },
            ..base
        }
    }

    /// Simulate `config` (from [`Self::config`], its sensor errors set as wished): a random
    /// session is [`super::simulate`]'s motion; a planned one turns the board from each
    /// planned attitude to the next about a fixed body axis, the rate rising and falling as a
    /// raised cosine over `turn_secs`.
    ///
    /// # Errors
    /// As [`super::simulate`], for a config it refuses.
    pub fn simulate(&self, config: &SimConfig) -> Result<SimOutput, SimError> {
        if !self.planned {
            return simulate_moving(config, None);
        }
        let attitudes = self.planned_attitudes(config.seed);
        // Each turn as a body-frame rotation vector: constant in direction, it is reached
        // exactly by integrating the rate.
        let turns: Vec<Vector3<f64>> = attitudes
            .windows(2)
            .map(|w| (w[0].inverse() * w[1]).scaled_axis())
            .collect();
        let (rest, turn, period) = (
            self.initial_rest_secs,
            self.turn_secs,
            self.turn_secs + self.hold_secs,
        );
        let rate = move |t_secs: f64| {
            let since = t_secs - rest;
            if !(since >= 0.0 && turn > 0.0) {
                return Vector3::zeros();
            }
            let k = (since / period).floor() as usize;
            let s = since - k as f64 * period;
            match turns.get(k) {
                Some(phi) if s < turn => phi * ((1.0 - (TAU * s / turn).cos()) / turn),
                _ => Vector3::zeros(),
            }
        };
        simulate_moving(config, Some(&rate))
    }

    /// The planned session's attitudes (`earth_from_body`, NED), the first rest's first: the
    /// plan's targets in order, each the smallest turn from the last attitude, then missed as
    /// a hand misses it (drawn from `seed`).
    fn planned_attitudes(&self, seed: u64) -> Vec<UnitQuaternion<f64>> {
        let mut rng = Prng::stream(seed, HAND_STREAM);
        let mut hand = |q: UnitQuaternion<f64>| {
            let tilt_dir = rng.uniform_in(0.0, TAU);
            let tilt = rng.uniform_in(0.0, HAND_TILT_RAD);
            let yaw = rng.uniform_in(-HAND_YAW_RAD, HAND_YAW_RAD);
            // About the vertical, then off it about a horizontal axis (earth frame, NED).
            let tilt_axis = Vector3::new(tilt_dir.cos(), tilt_dir.sin(), 0.0);
            UnitQuaternion::from_scaled_axis(tilt_axis * tilt)
                * UnitQuaternion::from_scaled_axis(Vector3::z() * yaw)
                * q
        };
        let mut q = hand(plan::target_attitude(0, &UnitQuaternion::identity()));
        let mut out = vec![q];
        for i in 1..=self.poses {
            q = hand(plan::target_attitude(i, &q));
            out.push(q);
        }
        out
    }
}
