//! During the start-up after a cold start imulab's heading offset takes over the accelerometer's
//! and the rest's corrections of the 6D estimate about the vertical (`heading_turn_transfer`):
//! without it those corrections (through the heading's correlations with the tilt and the bias,
//! wide after a cold start) turned the 9D heading, which the magnetometer brought back only
//! over `tau_mag_secs`. Checked
//! on the simulator sweep's cells (seed set 0) against the simulator's truth, BROAD's metrics.

use imulab_core::filter::{Imulab, ImulabParams, OrientationFilter, feed_sample, metrics};
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::sim::grades::{cell_config, grade};
use imulab_core::sim::{SimOutput, simulate};
use nalgebra::UnitQuaternion;

fn cell(grade_name: &str, cell: &str) -> SimOutput {
    let g = grade(grade_name).expect("a grade of the sweep");
    simulate(&cell_config(g, cell).expect("a cell of the sweep")).expect("valid config")
}

/// The 9D and 6D estimates at every sample with the given share.
fn run(out: &SimOutput, share: f64) -> (Vec<UnitQuaternion<f64>>, Vec<UnitQuaternion<f64>>) {
    let params = ImulabParams {
        heading_turn_transfer: share,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid parameters");
    let mut prev: Option<f64> = None;
    out.samples
        .iter()
        .map(|s| {
            feed_sample(&mut f, s, &mut prev);
            (f.earth_from_body(), f.earth_from_body_6d())
        })
        .unzip()
}

/// 9D heading RMS error (degrees) over `[from_secs, to_secs)`.
fn heading_deg(est: &[UnitQuaternion<f64>], out: &SimOutput, from_secs: f64, to_secs: f64) -> f64 {
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let end = times.partition_point(|&t| t < to_secs);
    let reference = reference_from_truth(&times[..end], &out.truth.earth_from_body, from_secs);
    metrics::broad_errors(&est[..end], &reference, false)
        .expect("samples scored")
        .heading_rms_rad
        .to_degrees()
}

/// Hand-held motion without rests and with a sample-and-hold magnetometer, industrial grade:
/// between the end of the low-pass's running-mean start (2 s) and 10 s the accelerometer's
/// heading corrections are the 9D heading's largest error; with the default share taken over
/// that window's heading error is below the bound and 0.7 of the one without (the test prints
/// both, and the whole run's), and the whole run's is no larger. The 6D estimate is the same to
/// the bit.
#[test]
fn accelerometer_turns_of_the_6d_heading_reach_the_9d_heading_less() {
    let default_share = ImulabParams::default().heading_turn_transfer;
    assert!(default_share > 0.0);
    for (cell_name, bound_deg) in [("shaky-norest", 0.45), ("maghold", 0.8)] {
        let out = cell("industrial", cell_name);
        let (on9, on6) = run(&out, default_share);
        let (off9, off6) = run(&out, 0.0);
        assert_eq!(on6, off6, "{cell_name}: the 6D estimate changed");
        let (on_early, off_early) = (
            heading_deg(&on9, &out, 2.0, 10.0),
            heading_deg(&off9, &out, 2.0, 10.0),
        );
        let (on_all, off_all) = (
            heading_deg(&on9, &out, 0.0, f64::INFINITY),
            heading_deg(&off9, &out, 0.0, f64::INFINITY),
        );
        println!(
            "industrial.{cell_name}: 9D heading 2–10 s {on_early:.3}° (share 0: {off_early:.3}°), \
             whole run {on_all:.3}° ({off_all:.3}°)"
        );
        assert!(
            on_early < bound_deg,
            "{cell_name}: {on_early:.3}° from 2 to 10 s"
        );
        assert!(
            on_early < 0.7 * off_early,
            "{cell_name}: {on_early:.3}° against {off_early:.3}° without the transfer"
        );
        assert!(
            on_all <= off_all,
            "{cell_name}: whole run {on_all:.3}° against {off_all:.3}°"
        );
    }
}

/// After the start-up the corrections about the vertical are left to turn the 9D heading: a
/// filter whose state was handed over (no cold start, as in the offline smoother's backward
/// pass) gives the same estimates whatever the share.
#[test]
fn no_transfer_after_the_start_up() {
    let out = cell("industrial", "shaky-norest");
    let handed_over = |share: f64| {
        let params = ImulabParams {
            heading_turn_transfer: share,
            ..ImulabParams::default()
        };
        let mut f = Imulab::new(params).expect("valid parameters");
        f.set_state(
            out.truth.earth_from_body[0],
            nalgebra::Vector3::zeros(),
            0.01,
            0.01,
        );
        let mut prev: Option<f64> = None;
        out.samples
            .iter()
            .map(|s| {
                feed_sample(&mut f, s, &mut prev);
                f.earth_from_body()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(handed_over(1.0), handed_over(0.0));
}
