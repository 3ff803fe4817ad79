//! The body's true angular velocity as a smooth function of time.

use super::config::MotionConfig;
use super::prng::Prng;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};

/// One sinusoid of one axis: `weight · sin(2π·frequency·t + phase)`.
#[derive(Clone, Copy, Debug)]
struct Component {
    weight: f64,
    angular_frequency_rad_per_s: f64,
    phase_rad: f64,
}

/// Smooth random body angular velocity, rad/s, with rest periods.
#[derive(Clone, Debug)]
pub(crate) struct Motion {
    axes: [Vec<Component>; 3],
    steady_rad_per_s: Vector3<f64>,
    amplitude_rad_per_s: f64,
    rest_periods: Vec<(f64, f64)>,
    ramp_secs: f64,
}

impl Motion {
    /// Draw the random sinusoids from `rng` (the config is validated by the caller).
    pub(crate) fn new(config: &MotionConfig, rng: &mut Prng) -> Self {
        let steady = config.steady_fraction;
        let mut draw_axis = || {
            let mut comps: Vec<Component> = (0..config.components_per_axis)
                .map(|_| Component {
                    weight: rng.uniform_in(0.2, 1.0),
                    angular_frequency_rad_per_s: TAU
                        * rng.uniform_in(config.min_frequency_hz, config.max_frequency_hz),
                    phase_rad: rng.uniform_in(0.0, TAU),
                })
                .collect();
            let total: f64 = comps.iter().map(|c| c.weight).sum();
            for c in &mut comps {
                c.weight *= (1.0 - steady) / total;
            }
            let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            (comps, sign * steady)
        };
        let (x, sx) = draw_axis();
        let (y, sy) = draw_axis();
        let (z, sz) = draw_axis();
        let axes = [x, y, z];
        Self {
            axes,
            steady_rad_per_s: Vector3::new(sx, sy, sz) * config.amplitude_rad_per_s,
            amplitude_rad_per_s: config.amplitude_rad_per_s,
            rest_periods: config
                .rest_periods
                .iter()
                .map(|r| (r.start_secs, r.start_secs + r.duration_secs))
                .collect(),
            ramp_secs: config.ramp_secs,
        }
    }

    /// Envelope in `[0, 1]`: 0 inside a rest period, raised-cosine ramps of `ramp_secs` on
    /// either side, 1 elsewhere.
    fn envelope(&self, t_secs: f64) -> f64 {
        let mut e: f64 = 1.0;
        for &(start, end) in &self.rest_periods {
            let d = if t_secs < start {
                start - t_secs
            } else if t_secs > end {
                t_secs - end
            } else {
                0.0
            };
            let f = if d <= 0.0 {
                0.0
            } else if d >= self.ramp_secs {
                1.0
            } else {
                0.5 - 0.5 * (PI * d / self.ramp_secs).cos()
            };
            e = e.min(f);
        }
        e
    }

    /// The body angular velocity at time `t_secs`, rad/s.
    pub(crate) fn angular_velocity(&self, t_secs: f64) -> Vector3<f64> {
        let env = self.envelope(t_secs);
        if env == 0.0 {
            return Vector3::zeros();
        }
        let axis = |comps: &[Component]| {
            comps
                .iter()
                .map(|c| c.weight * (c.angular_frequency_rad_per_s * t_secs + c.phase_rad).sin())
                .sum::<f64>()
        };
        let varying = Vector3::new(
            axis(&self.axes[0]),
            axis(&self.axes[1]),
            axis(&self.axes[2]),
        );
        env * (self.steady_rad_per_s + self.amplitude_rad_per_s * varying)
    }
}
