//! imulab's filter on real recordings with optical ground truth (BROAD, `../shared/data/broad/`,
//! see its README): the BROAD metrics of the online filter (6D and 9D) and of the offline
//! smoother on a shortened section of two trials (the first 60 s of movement, to stay fast in
//! debug builds), against VQF's errors on the same samples (`filter_broad_vqf.json`, written by
//! `benches/fusion/broad_section_vqf.py` with the `vqf` package: an independent filter, not
//! imulab's own earlier output). Skips (or fails with `IMULAB_REQUIRE_DATA=1`) when the data is
//! absent.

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
fn imulab_on_two_broad_sections_against_vqf_on_the_same_samples() {
    let Some(dir) = broad_dir() else {
        return;
    };
    let vqf: serde_json::Value =
        serde_json::from_str(include_str!("filter_broad_vqf.json")).expect("the VQF figures");
    // Allowed ratios to VQF (9D, 6D, offline 9D against offlineVQF). Measured: on trial 14's
    // first minute imulab is 1.14×, 1.18× and 1.50× VQF (an undisturbed section where VQF is
    // better; over all 18 whole trials, BENCHMARKS.md); on trial 32, with a magnet on the
    // board, 0.16×, 1.03× and 0.84× (the magnet's hard-iron offset is fitted while the norm and
    // dip tests call its readings disturbed).
    for (trial, k9, k6, k_off) in [
        (
            "14_undisturbed_slow_translation_with_breaks_B",
            1.25,
            1.3,
            1.65,
        ),
        ("32_disturbed_attached_magnet_1cm", 0.25, 1.15, 1.0),
    ] {
        let (samples, truth) = load(&dir, trial, 60.0);
        let reference = &vqf["trials"][trial];
        let figure = |key: &str| reference[key].as_f64().expect("a VQF figure");
        assert_eq!(
            reference["samples"].as_u64(),
            Some(samples.len() as u64),
            "{trial}: VQF was scored on another section"
        );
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
        let (v9, v6, v_off) = (
            figure("vqf_9d_total_deg"),
            figure("vqf_6d_total_deg"),
            figure("offlinevqf_9d_total_deg"),
        );
        println!(
            "{trial} (first 60 s of movement): 9D {e9:.3}° (VQF {v9:.3}°), 6D {e6:.3}° \
             ({v6:.3}°), offline 9D {e_off:.3}° (offlineVQF {v_off:.3}°)"
        );
        assert!(e9 < k9 * v9, "{trial}: 9D {e9:.3}° ≥ {k9} × VQF {v9:.3}°");
        assert!(e6 < k6 * v6, "{trial}: 6D {e6:.3}° ≥ {k6} × VQF {v6:.3}°");
        assert!(
            e_off < k_off * v_off,
            "{trial}: offline 9D {e_off:.3}° ≥ {k_off} × offlineVQF {v_off:.3}°"
        );
    }
}
