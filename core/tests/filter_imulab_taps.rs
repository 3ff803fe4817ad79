//! imulab's spike clip (`accel_spike_clip_sigmas`) on a simulated board that is tapped while it
//! is carried: every tap is a short spike of tens of m/s² in the accelerometer, which the
//! earth-frame low-pass would otherwise smear over seconds of tilt. Scored with BROAD's metrics
//! against the simulator's truth, on the sweep's cells (seed set 0).

use imulab_core::filter::{Imulab, ImulabParams, OrientationFilter, feed_sample, metrics};
use imulab_core::formats::ImuSample;
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::sim::grades::{cell_config_in_set, grade};
use imulab_core::sim::{SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};

/// A tap every this long, seconds.
const TAP_EVERY_SECS: f64 = 1.3;
/// A tap's spike: this long, seconds, and this large along the body axes, m/s² (one-sided, as
/// BROAD's tapping trial reads them: up to 100 m/s²).
const TAP_SECS: f64 = 0.02;
const TAP_M_PER_S2: Vector3<f64> = Vector3::new(25.0, -15.0, 10.0);

/// The readings with the taps added, from 5 s on.
fn tapped(out: &SimOutput) -> Vec<ImuSample> {
    out.samples
        .iter()
        .map(|s| {
            let mut s = *s;
            let t = s.time_secs - 5.0;
            if t >= 0.0 && t % TAP_EVERY_SECS < TAP_SECS {
                s.accel_m_per_s2 = s.accel_m_per_s2.map(|a| a + TAP_M_PER_S2);
            }
            s
        })
        .collect()
}

/// The 9D inclination RMS error after 10 s, degrees.
fn inclination_deg(clip_sigmas: f64, samples: &[ImuSample], out: &SimOutput) -> f64 {
    let p = ImulabParams {
        accel_spike_clip_sigmas: clip_sigmas,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(p).expect("valid parameters");
    let mut prev: Option<f64> = None;
    let est: Vec<UnitQuaternion<f64>> = samples
        .iter()
        .map(|s| {
            feed_sample(&mut f, s, &mut prev);
            f.earth_from_body()
        })
        .collect();
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let reference = reference_from_truth(&times, &out.truth.earth_from_body, 10.0);
    let e = metrics::broad_errors(&est, &reference, false).expect("samples scored");
    e.inclination_rms_rad.to_degrees()
}

/// Tapped, the defaults stay near the untapped inclination (measured: industrial 0.08° → 0.30°,
/// BMI270 0.56° → 0.54°, MPU-9250 1.69° → 1.83°); without the clip the taps add 1.7–2.4° (2.45°,
/// 2.27°, 3.44°). Untapped, the clip changes nothing in these cells.
#[test]
fn taps_do_not_tilt_the_estimate() {
    for (grade_name, cell, bound_deg) in [
        ("industrial", "slow-rests", 0.4),
        ("bmi270", "shaky-norest", 0.7),
        ("mpu9250", "slow-norest", 2.1),
    ] {
        let g = grade(grade_name).expect("grade exists");
        let out = simulate(&cell_config_in_set(g, cell, 0).expect("cell exists")).expect("valid");
        let taps = tapped(&out);
        let clean = inclination_deg(
            ImulabParams::default().accel_spike_clip_sigmas,
            &out.samples,
            &out,
        );
        let clean_off = inclination_deg(0.0, &out.samples, &out);
        let with = inclination_deg(ImulabParams::default().accel_spike_clip_sigmas, &taps, &out);
        let without = inclination_deg(0.0, &taps, &out);
        eprintln!(
            "{grade_name}.{cell}: untapped {clean:.3}° (off {clean_off:.3}°), tapped {with:.3}° \
             (off {without:.3}°)"
        );
        assert!(
            (clean - clean_off).abs() < 1e-9,
            "{grade_name}.{cell}: the clip moved untapped data"
        );
        assert!(
            with <= bound_deg,
            "{grade_name}.{cell}: tapped {with:.3}° > {bound_deg}°"
        );
        assert!(
            with - clean < 0.25 * (without - clean),
            "{grade_name}.{cell}: the clip removed less than 3/4 of the taps' error \
             ({clean:.3}° untapped, {with:.3}° with it, {without:.3}° without)"
        );
    }
}
