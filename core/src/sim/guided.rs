//! The guided IMU calibration session (the multi-position method of
//! [`crate::calibration::imu`]): the board held still at the start, then alternately turned by
//! hand and held still in a new attitude.

use super::config::{MotionConfig, RestPeriod, SimConfig};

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
    /// Peak rate of each body axis during a turn, rad/s.
    pub amplitude_rad_per_s: f64,
}

impl Default for GuidedSession {
    /// Sixteen attitudes of 4.5 s after 3 s at rest, 2.5 s turns at up to 1.6 rad/s: 115 s.
    fn default() -> Self {
        Self {
            poses: 16,
            initial_rest_secs: 3.0,
            turn_secs: 2.5,
            hold_secs: 4.5,
            amplitude_rad_per_s: 1.6,
        }
    }
}

impl GuidedSession {
    /// The session's length, s.
    #[must_use]
    pub fn duration_secs(&self) -> f64 {
        self.initial_rest_secs + self.poses as f64 * (self.turn_secs + self.hold_secs)
    }

    /// `base` (its sensor errors, rate and seed) moving as this session: the rest periods, the
    /// turns' amplitude and the length; the rest of `base.motion` is kept.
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
        SimConfig {
            duration_secs: t,
            motion: MotionConfig {
                amplitude_rad_per_s: self.amplitude_rad_per_s,
                rest_periods,
                ..base.motion
            },
            ..base
        }
    }
}
