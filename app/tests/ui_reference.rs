//! A reference orientation beside the recording: the demo's simulator truth with no
//! file, a reference file through `window.imulab`'s command (another earth frame, detected),
//! the RMSE table and the status against core's metrics computed here independently (core's
//! filter run directly, core's `broad_errors`), the error plot, and the checkbox of a yes/no
//! filter parameter.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::orientation::{APP_DEFAULT_FILTER, FilterChoice, FilterSlot};
use imulab_app::panels::filters::DETAILS_LABEL;
use imulab_app::panels::reference::{ERROR_PLOT_TITLE, LOAD_REFERENCE_LABEL, format_deg};
use imulab_core::calibration::{CalibrateOptions, calibrate};
use imulab_core::filter::metrics::broad_errors;
use imulab_core::filter::{EarthFrame, build_filter, run_filter};
use imulab_core::formats::reference::{reference_csv_string, reference_from_truth};
use imulab_core::formats::{ImuSample, ParseOptions, parse_bytes};
use nalgebra::UnitQuaternion;

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    common::harness(app, egui::vec2(1280.0, 1000.0))
}

/// Frames until the orientation job has finished.
fn settle(h: &mut Harness<'static, ImulabApp>) {
    common::settle_orientation(h, 2);
}

fn core_run(name: &str, use_mag: bool, samples: &[ImuSample]) -> Vec<UnitQuaternion<f64>> {
    let mut f = build_filter(name, use_mag).expect("build");
    run_filter(f.as_mut(), samples)
}

#[test]
fn the_demo_has_its_truth_and_the_table_agrees_with_core() {
    let mut h = harness(ImulabApp::new_for_tests());
    settle(&mut h);
    // Independent truth: the demo's samples as core parses them, the simulator run again with
    // the configuration the asset was made with, core's filter and core's metrics.
    let samples = parse_bytes(imulab_app::demo::DEMO_BYTES, &ParseOptions::default())
        .expect("demo")
        .samples;
    let sim = imulab_core::sim::simulate(&imulab_app::demo::demo_sim_config()).expect("sim");
    assert_eq!(sim.samples.len(), samples.len());
    let times: Vec<f64> = samples.iter().map(|s| s.time_secs).collect();
    let truth = reference_from_truth(&times, &sim.truth.earth_from_body, f64::NEG_INFINITY);
    // The demo plays calibrated by its own fit (core's, default options).
    let mag: Vec<_> = samples.iter().filter_map(|s| s.mag_ut).collect();
    let accel: Option<Vec<_>> = samples.iter().map(|s| s.accel_m_per_s2).collect();
    let opts = CalibrateOptions {
        units_are_ut: true,
        ..CalibrateOptions::default()
    };
    let cal = calibrate(&mag, accel.as_deref(), &opts)
        .expect("the demo calibrates")
        .calibration;
    let calibrated: Vec<ImuSample> = samples
        .iter()
        .map(|s| ImuSample {
            mag_ut: s.mag_ut.map(|m| cal.apply(&m)),
            ..*s
        })
        .collect();
    let est = core_run(APP_DEFAULT_FILTER, true, &calibrated);
    let want = broad_errors(&est, &truth, false).expect("scored");
    assert_eq!(want.samples, samples.len());
    // Calibrated, the default filter follows the demo's truth closely (raw: 15° of heading).
    assert!(
        want.total_rms_rad.to_degrees() < 2.0,
        "{}°",
        want.total_rms_rad.to_degrees()
    );

    let status = h.state().status();
    let reference = status.reference.expect("the demo's truth is loaded");
    assert_eq!(reference.frame, "ned");
    let rmse = reference.rmse.first().expect("the primary is scored");
    assert_eq!(rmse.samples, want.samples);
    assert!((rmse.total_deg - want.total_rms_rad.to_degrees()).abs() < 1e-9);
    assert!((rmse.heading_deg - want.heading_rms_rad.to_degrees()).abs() < 1e-9);
    assert!((rmse.inclination_deg - want.inclination_rms_rad.to_degrees()).abs() < 1e-9);
    // The table shows the same numbers.
    for v in [
        want.total_rms_rad,
        want.heading_rms_rad,
        want.inclination_rms_rad,
    ] {
        // Two columns may show the same figure (a filter near the truth: 0.05° and 0.05°).
        assert!(
            h.get_all_by_label(&format_deg(v)).next().is_some(),
            "{} not in the table",
            format_deg(v)
        );
    }
    h.get_by_label(ERROR_PLOT_TITLE);
    h.get_by_label(LOAD_REFERENCE_LABEL);
}

/// 20 s of the simulator as an x-io CSV recording, its samples as parsed, and the truth.
fn sim_recording() -> (Vec<u8>, Vec<ImuSample>, Vec<UnitQuaternion<f64>>) {
    let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
        duration_secs: 20.0,
        // No hard iron: 9D filters then find north and the heading is meaningful.
        hard_iron_ut: nalgebra::Vector3::zeros(),
        soft_iron: nalgebra::Matrix3::identity(),
        ..imulab_core::sim::demo_config()
    })
    .expect("sim");
    let bytes = imulab_app::live::recording_bytes(&out.samples);
    let samples = parse_bytes(&bytes, &ParseOptions::default())
        .expect("parse")
        .samples;
    (bytes, samples, out.truth.earth_from_body)
}

#[test]
fn a_reference_file_in_enu_is_detected_and_a_6d_ghost_is_scored_with_its_offset() {
    let (bytes, samples, truth_ned) = sim_recording();
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "sim.csv".to_owned(),
        bytes,
    });
    let mut h = harness(app);
    settle(&mut h);
    // The primary 9D, a 6D ghost of the same filter.
    let mut six = FilterSlot::named(APP_DEFAULT_FILTER);
    six.use_mag = false;
    h.state_mut().set_filters(FilterChoice {
        slots: vec![FilterSlot::named(APP_DEFAULT_FILTER), six],
    });
    settle(&mut h);
    // The truth written as a file in ENU (BROAD's frame), times as the simulator has them.
    let times: Vec<f64> = samples.iter().map(|s| s.time_secs).collect();
    let truth_enu: Vec<_> = truth_ned
        .iter()
        .map(|q| EarthFrame::Enu.from_ned(*q))
        .collect();
    let rows = reference_from_truth(&times, &truth_enu, 2.0);
    let csv = reference_csv_string(&rows);
    h.state().bridge().send(Command::LoadReference {
        name: "truth.csv".to_owned(),
        bytes: csv.into_bytes(),
    });
    h.run_steps(3);
    let status = h.state().status();
    assert_eq!(status.last_error, None);
    let reference = status.reference.expect("loaded");
    assert_eq!(reference.frame, "enu", "detected");
    assert_eq!(reference.rows, samples.len());
    // Core's scores in ENU: the estimates re-expressed, the movement phase from 2 s.
    let score = |use_mag: bool| {
        let est: Vec<_> = core_run(APP_DEFAULT_FILTER, use_mag, &samples)
            .into_iter()
            .map(|q| EarthFrame::Enu.from_ned(q))
            .collect();
        broad_errors(&est, &rows, !use_mag).expect("scored")
    };
    let (nine, six) = (score(true), score(false));
    assert_eq!(reference.samples, nine.samples);
    assert!(nine.samples < samples.len(), "the movement phase only");
    let [p, g] = &reference.rmse[..] else {
        panic!("two filters scored: {:?}", reference.rmse);
    };
    assert!(!p.six_d && g.six_d);
    // The primary in f64 (same numbers up to the file's 9 decimals); the ghost is kept in f32
    // for drawing.
    assert!((p.total_deg - nine.total_rms_rad.to_degrees()).abs() < 1e-4);
    assert!((p.heading_deg - nine.heading_rms_rad.to_degrees()).abs() < 1e-4);
    assert!((p.inclination_deg - nine.inclination_rms_rad.to_degrees()).abs() < 1e-4);
    assert!((g.total_deg - six.total_rms_rad.to_degrees()).abs() < 2e-3);
    assert!((g.heading_deg - six.heading_rms_rad.to_degrees()).abs() < 2e-3);
    assert!((g.inclination_deg - six.inclination_rms_rad.to_degrees()).abs() < 2e-3);
    // 6D without its heading offset: its heading error is far below the raw one.
    h.get_by_label(&format_deg(nine.total_rms_rad));
    h.get_by_label(ERROR_PLOT_TITLE);

    // A filter change re-runs the filters; the reference stays and is scored again.
    h.state_mut().set_filters(FilterChoice {
        slots: vec![FilterSlot::named(APP_DEFAULT_FILTER)],
    });
    settle(&mut h);
    let r = h
        .state()
        .status()
        .reference
        .expect("kept across a filter change");
    assert!((r.rmse[0].total_deg - nine.total_rms_rad.to_degrees()).abs() < 1e-4);
}

#[test]
fn a_reference_without_a_recording_or_of_garbage_is_an_error_not_a_panic() {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadReference {
        name: "junk.csv".to_owned(),
        bytes: b"Time (s),A,B\n1,2,3\n".to_vec(),
    });
    let mut h = harness(app);
    h.run_steps(2);
    let status = h.state().status();
    assert!(
        status
            .last_error
            .as_deref()
            .is_some_and(|e| e.contains("junk.csv")),
        "{status:?}"
    );
    // The demo's truth stays.
    assert!(status.reference.is_some());
}

#[test]
fn the_reference_form_checkbox_toggles_the_parameter() {
    let mut h = harness(ImulabApp::new_for_tests());
    // Mahony has the flag; the app's default may be another filter.
    h.state_mut().set_filters(FilterChoice {
        slots: vec![FilterSlot::named("mahony")],
    });
    settle(&mut h);
    // Parameters are behind the collapsed details.
    assert!(h.query_by_label("reference_form").is_none());
    h.get_all_by_label(DETAILS_LABEL)
        .next()
        .expect("details")
        .click();
    h.run_steps(2);
    h.get_by_label("reference_form").click();
    h.run_steps(2);
    let slot = &h.state().settings().filters.slots[0];
    assert_eq!(slot.param("reference_form"), Some(1.0));
    settle(&mut h);
    let params = &h
        .state()
        .recording()
        .expect("loaded")
        .orientation
        .bank()
        .parameters()[0];
    let p = params
        .iter()
        .find(|p| p.name == "reference_form")
        .expect("listed");
    assert!((p.value - 1.0).abs() < 1e-12);
    // Untick: back to the default (no override stored).
    h.get_by_label("reference_form").click();
    h.run_steps(2);
    assert_eq!(
        h.state().settings().filters.slots[0].param("reference_form"),
        None
    );
}

#[test]
fn a_broad_trial_and_its_truth_file_score_as_core_scores_them() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let trial = data.join("broad/01_undisturbed_slow_rotation_A.csv.gz");
    let truth_path = data.join("broad/01_undisturbed_slow_rotation_A.truth.csv.gz");
    let (Ok(imu), Ok(truth_bytes)) = (std::fs::read(&trial), std::fs::read(&truth_path)) else {
        println!("notice: BROAD trial 01 not found, skipping");
        return;
    };
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "01.csv.gz".to_owned(),
        bytes: imu.clone(),
    });
    let mut h = harness(app);
    settle(&mut h);
    h.state().bridge().send(Command::LoadReference {
        name: "01.truth.csv.gz".to_owned(),
        bytes: truth_bytes.clone(),
    });
    h.run_steps(3);
    let status = h.state().status();
    assert_eq!(status.last_error, None);
    let reference = status.reference.expect("loaded");
    // BROAD's truth is ENU: detected from gravity and the field.
    assert_eq!(reference.frame, "enu");
    // Core: the filter over the samples, re-expressed in ENU, scored row k with row k.
    let samples = parse_bytes(&imu, &ParseOptions::default())
        .expect("parse")
        .samples;
    let rows = imulab_core::formats::parse_reference(&truth_bytes).expect("truth");
    assert_eq!(rows.len(), samples.len());
    let est: Vec<_> = core_run(APP_DEFAULT_FILTER, true, &samples)
        .into_iter()
        .map(|q| EarthFrame::Enu.from_ned(q))
        .collect();
    let want = broad_errors(&est, &rows, false).expect("scored");
    let got = reference.rmse.first().expect("scored");
    assert_eq!(got.samples, want.samples);
    assert!((got.total_deg - want.total_rms_rad.to_degrees()).abs() < 1e-6);
    assert!((got.heading_deg - want.heading_rms_rad.to_degrees()).abs() < 1e-6);
    assert!((got.inclination_deg - want.inclination_rms_rad.to_degrees()).abs() < 1e-6);
    println!(
        "BROAD 01, {APP_DEFAULT_FILTER} 9D: total {:.2}°, heading {:.2}°, inclination {:.2}° over {} samples",
        got.total_deg, got.heading_deg, got.inclination_deg, got.samples
    );
}
