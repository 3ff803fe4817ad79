//! The filter-speed workloads: simulated recordings turned into the arguments of
//! [`crate::filter::OrientationFilter::update`], built once and shared by every speed benchmark
//! (criterion's `benches/filters.rs`, the `filter_speed` and `filter_speed_wasm` examples and the
//! browser's `window.imulab.benchFilters`), so that the figures in BENCHMARKS.md time the same
//! input everywhere.

use super::{SimConfig, SimError, SimOutput, demo_config, simulate};
use crate::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

/// One call of `OrientationFilter::feed` (the first sample's `dt_secs` is 0, and a sample
/// without a gyro reading has a zero rate).
pub use crate::filter::FilterInput;

/// A workload: the inputs and the true orientation after the last of them.
#[derive(Clone, Debug)]
pub struct Workload {
    /// The update arguments, in order.
    pub inputs: Vec<FilterInput>,
    /// `earth_from_body` (NED) at the last input, from the simulator's truth.
    pub truth_last: UnitQuaternion<f64>,
}

/// Samples as update arguments: `dt_secs` from consecutive timestamps (0 for the first sample),
/// a missing gyro as zero rate.
pub fn filter_inputs(samples: &[ImuSample]) -> Vec<FilterInput> {
    let mut previous_secs = None;
    samples
        .iter()
        .map(|s| {
            let dt_secs = previous_secs.map_or(0.0, |t| s.time_secs - t);
            previous_secs = Some(s.time_secs);
            FilterInput {
                dt_secs,
                gyro_rad_per_s: s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
                accel_m_per_s2: s.accel_m_per_s2,
                mag_ut: s.mag_ut,
            }
        })
        .collect()
}

fn workload(out: &SimOutput, inputs: Vec<FilterInput>) -> Result<Workload, SimError> {
    let truth_last =
        out.truth
            .earth_from_body
            .last()
            .copied()
            .ok_or(SimError::InvalidParameter {
                name: "duration_secs",
                value: 0.0,
                reason: "gives no samples",
            })?;
    Ok(Workload { inputs, truth_last })
}

/// The native speed benchmark's workload: `samples` samples at 100 Hz of the default simulator
/// (smooth random rotation, noise, earth field, no hard or soft iron) with a gyro bias of
/// (0.01, −0.02, 0.015) rad/s.
pub fn speed_workload(samples: usize) -> Result<Workload, SimError> {
    let config = SimConfig {
        duration_secs: samples as f64 / 100.0,
        gyro_bias_rad_per_s: Vector3::new(0.01, -0.02, 0.015),
        ..SimConfig::default()
    };
    let out = simulate(&config)?;
    let inputs = filter_inputs(&out.samples);
    workload(&out, inputs)
}

/// The browser benchmark's workload (`window.imulab.benchFilters`): the embedded demo
/// recording ([`demo_config`], 60 s at 100 Hz) with its magnetometer calibrated by the
/// simulator's true calibration, `m_cal = soft_iron · (m_raw − hard_iron)`, as the app feeds
/// the filters once a calibration is fitted.
pub fn demo_workload() -> Result<Workload, SimError> {
    let out = simulate(&demo_config())?;
    let (hard_iron_ut, soft_iron) = (out.truth.hard_iron_ut, out.truth.soft_iron);
    let mut inputs = filter_inputs(&out.samples);
    for input in &mut inputs {
        input.mag_ut = input.mag_ut.map(|m| soft_iron * (m - hard_iron_ut));
    }
    workload(&out, inputs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_follow_the_timestamps_and_the_demo_is_calibrated() {
        let speed = speed_workload(1_000).expect("valid config");
        assert_eq!(speed.inputs.len(), 1_000);
        assert!(speed.inputs[0].dt_secs.abs() < f64::EPSILON);
        assert!(
            speed.inputs[1..]
                .iter()
                .all(|i| (i.dt_secs - 0.01).abs() < 1e-9)
        );

        // The demo's calibrated field has the earth field's strength (49 µT) up to noise.
        let demo = demo_workload().expect("valid config");
        let strengths: Vec<f64> = demo
            .inputs
            .iter()
            .filter_map(|i| i.mag_ut.map(|m| m.norm()))
            .collect();
        assert!(!strengths.is_empty());
        assert!(
            strengths.iter().all(|s| (s - 49.0).abs() < 2.5),
            "{strengths:?}"
        );
    }
}

/// One filter configuration the speed benchmarks time: a registered filter, with or without
/// the magnetometer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TimedVariant {
    /// The filter's registry name.
    pub name: &'static str,
    /// Whether it is built to use the magnetometer.
    pub use_mag: bool,
    /// The figure's label: `NAME_9d` and `NAME_6d` for a filter whose magnetometer is
    /// optional, `NAME` for the others.
    pub label: String,
}

/// Every registered filter as the speed benchmarks time it: 9D and 6D where the magnetometer
/// is optional, once otherwise, in registry order.
#[must_use]
pub fn timed_variants() -> Vec<TimedVariant> {
    let mut out = Vec::new();
    for spec in crate::filter::FILTERS {
        if spec.needs.mag_optional {
            for (use_mag, suffix) in [(true, "9d"), (false, "6d")] {
                out.push(TimedVariant {
                    name: spec.name,
                    use_mag,
                    label: format!("{}_{suffix}", spec.name),
                });
            }
        } else {
            out.push(TimedVariant {
                name: spec.name,
                use_mag: true,
                label: spec.name.to_owned(),
            });
        }
    }
    out
}
