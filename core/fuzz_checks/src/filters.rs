//! Every filter of core's registry on arbitrary sample streams.

use imulab_core::filter::{FILTERS, build_filter, offline};
use imulab_core::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

use crate::Input;

/// One step of the stream.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// An update.
    Sample {
        dt_secs: f64,
        gyro: Vector3<f64>,
        accel: Option<Vector3<f64>>,
        mag: Option<Vector3<f64>>,
    },
    /// A parameter set by index into the filter's list, to a value in its range (by fraction)
    /// or an arbitrary one.
    Parameter { index: usize, value: f64, raw: bool },
    /// `mag_calibration_changed`.
    MagCalibrationChanged,
    /// `reset`.
    Reset,
}

/// A plausible reading (rest, upright, with earth field) most of the time, so the filters get
/// past initialisation, spoilt by arbitrary values where the input says.
fn steps(input: &mut Input<'_>) -> Vec<Step> {
    let mut out = Vec::new();
    while !input.is_empty() && out.len() < 256 {
        let tag = input.byte();
        let step = match tag % 32 {
            0 => Step::Parameter {
                index: usize::from(input.byte()),
                value: input.f64(),
                raw: input.byte().is_multiple_of(4),
            },
            1 => Step::MagCalibrationChanged,
            2 if tag == 2 => Step::Reset,
            _ => {
                let spoil = input.byte();
                let dt_secs = match spoil % 8 {
                    0 => input.f64(),
                    1 => 0.0,
                    _ => 0.01,
                };
                let mut gyro = Vector3::new(0.01, -0.02, 0.3);
                let mut accel = Some(Vector3::new(0.1, 0.2, -9.8));
                let mut mag = Some(Vector3::new(20.0, 1.0, 40.0));
                if spoil & 8 != 0 {
                    gyro = input.vec3();
                }
                if spoil & 16 != 0 {
                    accel = (!input.byte().is_multiple_of(4)).then(|| input.vec3());
                }
                if spoil & 32 != 0 {
                    mag = (!input.byte().is_multiple_of(4)).then(|| input.vec3());
                }
                if spoil & 64 != 0 {
                    // A fast spin or a big step.
                    gyro *= 1e3;
                }
                Step::Sample {
                    dt_secs,
                    gyro,
                    accel,
                    mag,
                }
            }
        };
        out.push(step);
    }
    out
}

fn check_quaternion(filter: &str, what: impl Fn() -> String, q: &UnitQuaternion<f64>) {
    let c = q.quaternion().coords;
    assert!(
        c.iter().all(|v| v.is_finite()) && (c.norm() - 1.0).abs() < 1e-6,
        "filter {filter}: quaternion {c:?} not finite and unit after {}",
        what()
    );
}

fn run(name: &str, use_mag: bool, steps: &[Step]) {
    let Ok(mut filter) = build_filter(name, use_mag) else {
        panic!("filter {name} does not build");
    };
    check_quaternion(name, || "construction".into(), &filter.earth_from_body());
    for (i, step) in steps.iter().enumerate() {
        match *step {
            Step::Sample {
                dt_secs,
                gyro,
                accel,
                mag,
            } => filter.update(dt_secs, gyro, accel, mag),
            Step::Parameter { index, value, raw } => {
                let params = filter.parameters();
                if let Some(p) = params.get(index % params.len().max(1)) {
                    let v = if raw {
                        value
                    } else {
                        // A value inside the range: min + frac·(max − min).
                        let frac = (value.abs() % 1.0).clamp(0.0, 1.0);
                        if p.min.is_finite() && p.max.is_finite() {
                            p.min + frac * (p.max - p.min)
                        } else {
                            p.default
                        }
                    };
                    let before = filter.parameters();
                    if filter.set_parameter(p.name, v).is_err() {
                        assert_eq!(
                            format!("{before:?}"),
                            format!("{:?}", filter.parameters()),
                            "filter {name}: a refused parameter changed the filter"
                        );
                    }
                }
            }
            Step::MagCalibrationChanged => filter.mag_calibration_changed(),
            Step::Reset => filter.reset(),
        }
        check_quaternion(
            name,
            || format!("step {i} {step:?}"),
            &filter.earth_from_body(),
        );
        let internals = filter.internals();
        assert!(
            internals.scalars.iter().all(|(_, v)| !v.is_nan())
                && !internals
                    .gyro_bias_rad_per_s
                    .is_some_and(|b| b.iter().any(|x| x.is_nan())),
            "filter {name}: NaN internals after step {i}: {internals:?}"
        );
    }
    let _ = filter.stats();
}

/// `filters`: each filter of the registry (6D and 9D) on a stream of samples with `dt`
/// 0, negative, NaN or huge and gyro/accel/mag NaN, inf, huge or missing, with parameters
/// changed (in range and out of range), `mag_calibration_changed` and `reset` in between:
/// after every step the quaternion is finite and unit (`||q| − 1| < 1e-6`), the internals
/// have no NaN, and a refused parameter leaves the filter as it was. The offline smoother
/// (forward–backward) on the same samples gives finite unit quaternions too.
pub fn filters(data: &[u8]) {
    let mut input = Input::new(data);
    let steps = steps(&mut input);
    for spec in FILTERS {
        for use_mag in [false, true] {
            run(spec.name, use_mag, &steps);
        }
    }
    // The offline smoother on the samples as a recording (time from the dts).
    let mut time = 0.0;
    let samples: Vec<ImuSample> = steps
        .iter()
        .filter_map(|s| match *s {
            Step::Sample {
                dt_secs,
                gyro,
                accel,
                mag,
            } => {
                time += dt_secs;
                Some(ImuSample {
                    time_secs: time,
                    gyro_rad_per_s: Some(gyro),
                    accel_m_per_s2: accel,
                    mag_ut: mag,
                })
            }
            _ => None,
        })
        .collect();
    for spec in FILTERS {
        if let Ok(qs) = offline::smooth(spec.name, true, &samples) {
            assert_eq!(qs.len(), samples.len(), "smooth({}) length", spec.name);
            for q in &qs {
                check_quaternion(spec.name, || "offline smoothing".into(), q);
            }
        }
    }
}
