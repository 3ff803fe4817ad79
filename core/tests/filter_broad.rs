//! imulab's filter on real recordings with optical ground truth (BROAD, `../shared/data/broad/`,
//! see its README): the BROAD metrics of the online filter (6D and 9D) and of the offline
//! smoother on a shortened section of two trials (the first 60 s of movement, to stay fast in
//! debug builds), against bounds recorded from the release benchmark (`benches/fusion/run.sh`)
//! with a margin. Skips with a notice when the data is absent.

use imulab_core::filter::{EarthFrame, build_filter, metrics, offline, run_filter};
use imulab_core::formats::{
    ImuSample, ParseOptions, ReferenceSample, parse_bytes, parse_reference,
};
use std::path::PathBuf;

mod shared_data;

/// `../shared/data/broad` (see `shared_data` for what happens when it is absent).
fn broad_dir() -> Option<PathBuf> {
    shared_data::data_path("broad")
}

/// Samples and truth of a trial, cut to the rest before the movement plus `movement_secs`.
fn load(
    dir: &std::path::Path,
    trial: &str,
    movement_secs: f64,
) -> (Vec<ImuSample>, Vec<ReferenceSample>) {
    let imu = std::fs::read(dir.join(format!("{trial}.csv.gz"))).expect("IMU file readable");
    let truth = std::fs::read(dir.join(format!("{trial}.truth.csv.gz"))).expect("truth readable");
    let mut samples = parse_bytes(&imu, &ParseOptions::default())
        .expect("IMU file parses")
        .samples;
    let mut reference = parse_reference(&truth).expect("truth parses");
    assert_eq!(samples.len(), reference.len());
    let start = reference
        .iter()
        .position(|r| r.movement)
        .expect("a movement phase");
    let t_end = samples[start].time_secs + movement_secs;
    let n = samples
        .iter()
        .position(|s| s.time_secs > t_end)
        .unwrap_or(samples.len());
    samples.truncate(n);
    reference.truncate(n);
    (samples, reference)
}

fn score(est_ned: &[nalgebra::UnitQuaternion<f64>], truth: &[ReferenceSample], six_d: bool) -> f64 {
    let enu: Vec<_> = est_ned
        .iter()
        .map(|q| EarthFrame::Enu.from_ned(*q))
        .collect();
    metrics::broad_errors(&enu, truth, six_d)
        .expect("movement samples scored")
        .total_rms_rad
        .to_degrees()
}

#[test]
fn imulab_on_two_broad_trials_stays_under_recorded_bounds() {
    let Some(dir) = broad_dir() else {
        return;
    };
    // (trial, bound 9D, bound 6D, bound offline 9D), degrees: the values measured on these
    // shortened sections (printed below: 0.79, 0.59, 0.66 and 1.54, 1.66, 2.24) plus ≈ 30 %
    // margin.
    for (trial, b9, b6, b_off) in [
        (
            "14_undisturbed_slow_translation_with_breaks_B",
            1.05,
            0.75,
            0.85,
        ),
        ("32_disturbed_attached_magnet_1cm", 2.0, 2.2, 2.9),
    ] {
        let (samples, truth) = load(&dir, trial, 60.0);
        let est9 = run_filter(
            build_filter("imulab", true).expect("builds").as_mut(),
            &samples,
        );
        let est6 = run_filter(
            build_filter("imulab", false).expect("builds").as_mut(),
            &samples,
        );
        let off = offline::smooth("imulab", true, &samples).expect("smooths");
        let (e9, e6, e_off) = (
            score(&est9, &truth, false),
            score(&est6, &truth, true),
            score(&off, &truth, false),
        );
        println!(
            "{trial} (first 60 s of movement): 9D {e9:.3}°, 6D {e6:.3}°, offline 9D {e_off:.3}°"
        );
        assert!(e9 < b9, "{trial}: 9D total RMSE {e9}° ≥ {b9}°");
        assert!(e6 < b6, "{trial}: 6D total RMSE {e6}° ≥ {b6}°");
        assert!(
            e_off < b_off,
            "{trial}: offline 9D total RMSE {e_off}° ≥ {b_off}°"
        );
    }
}
