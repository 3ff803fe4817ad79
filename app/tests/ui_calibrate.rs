//! UI tests of Calibrate mode with `egui_kittest` (no GPU: the 3D views draw placeholders).
//! The numbers shown are checked against `imulab_core::calibration::calibrate` run here on the
//! same samples, and against the simulator's truth for the demo recording.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::calibrate::numbers::{
    field_text, fit_error_text, hard_iron_text, samples_used_text, soft_iron_row_text,
};
use imulab_app::calibrate::state::ModelSel;
use imulab_app::calibrate::{
    APPLY_LABEL, COPY_C_HEADER_LABEL, CalibrateContext, CalibrateMode, CalibrateSource,
    EXCLUDE_LABEL, LOAD_DEMO_LABEL, NO_MAG_MESSAGE, OUTLIER_SLIDER_LABEL, RESTORE_LABEL,
    USE_RAW_LABEL,
};
use imulab_app::loaded_recording::LoadedRecording;
use imulab_app::panels::Action;
use imulab_core::calibration::{CalibrateOptions, CalibrationReport, FitModel, calibrate};
use imulab_core::formats::{ParseOptions, parse_bytes};
use nalgebra::{UnitQuaternion, Vector3};
use std::fmt::Write as _;

fn app_harness() -> Harness<'static, ImulabApp> {
    common::harness(ImulabApp::new_for_tests(), egui::vec2(1400.0, 900.0))
}

/// The app with the demo, paused, switched to Calibrate through the top bar.
fn app_in_calibrate() -> Harness<'static, ImulabApp> {
    let mut h = app_harness();
    assert!(h.state().recording().is_some(), "the demo is embedded");
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.get_by_label("Calibrate").click();
    h.run_steps(10);
    h
}

/// The magnetometer readings of a loaded recording and the accelerometer of the same samples (if every
/// one has one), as the mode pairs them.
fn readings(loaded: &LoadedRecording) -> (Vec<Vector3<f64>>, Option<Vec<Vector3<f64>>>) {
    let with_mag: Vec<_> = loaded
        .samples()
        .iter()
        .filter(|s| s.mag_ut.is_some())
        .collect();
    let mag = with_mag.iter().filter_map(|s| s.mag_ut).collect();
    let accel: Option<Vec<_>> = with_mag.iter().map(|s| s.accel_m_per_s2).collect();
    (mag, accel)
}

/// The core's fit of the recording with default options.
fn core_report(loaded: &LoadedRecording) -> CalibrationReport {
    let (mag, accel) = readings(loaded);
    let opts = CalibrateOptions {
        units_are_ut: loaded.recording.mag_is_scaled(),
        ..CalibrateOptions::default()
    };
    calibrate(&mag, accel.as_deref(), &opts).expect("the demo calibrates")
}

#[test]
fn calibrate_mode_shows_the_cores_numbers_near_the_simulators_truth() {
    let h = app_in_calibrate();
    let loaded = h.state().recording().expect("loaded");
    let report = core_report(loaded);
    let cal = &report.calibration;
    let n = readings(loaded).0.len();
    // What is shown is the core's result on the same samples.
    h.get_by_label(&hard_iron_text(cal, "µT"));
    for row in 0..3 {
        h.get_by_label(&soft_iron_row_text(cal, row));
    }
    h.get_by_label(&field_text(cal, "µT"));
    h.get_by_label(&fit_error_text(cal.fit_error_percent));
    h.get_by_label(&samples_used_text(cal.samples_used, n));
    h.get_by_label("m_cal = soft_iron · (m_raw − hard_iron)");
    // And it is near the simulator's truth.
    let truth = imulab_core::sim::demo_config();
    let err = (cal.hard_iron - truth.hard_iron_ut).norm();
    assert!(
        err < 0.5,
        "hard iron {} vs {}",
        cal.hard_iron,
        truth.hard_iron_ut
    );
    let det = truth.soft_iron.determinant();
    let soft_truth = truth.soft_iron / det.cbrt();
    let soft_err = (cal.soft_iron - soft_truth).abs().max();
    assert!(
        soft_err < 0.02,
        "soft iron {} vs {soft_truth}",
        cal.soft_iron
    );
    let b_truth = truth.field_strength_ut / det.cbrt();
    assert!(
        (cal.raw_field_strength - b_truth).abs() < 0.5,
        "B {} vs {b_truth}",
        cal.raw_field_strength
    );
    // The inclination (67° in the simulator) is shown.
    let incl = report.inclination.expect("accelerometer present");
    assert!((incl.mean_rad.to_degrees() - 67.0).abs() < 1.5, "{incl:?}");
    h.get_by_label(&imulab_app::calibrate::numbers::inclination_text(&report).expect("incl"));
}

#[test]
fn apply_sets_the_recordings_calibration_and_use_raw_clears_it() {
    let mut h = app_in_calibrate();
    // The demo plays calibrated with its own default fit (what Apply gives).
    let loaded = h.state().recording().expect("loaded");
    let start = loaded
        .mag_calibration
        .clone()
        .expect("the demo starts calibrated");
    assert_eq!(start, core_report(loaded).calibration);
    h.get_by_label("In force: this calibration.");
    h.get_by_label(USE_RAW_LABEL).click();
    h.run_steps(3);
    assert!(h.state().recording().expect("s").mag_calibration.is_none());
    h.get_by_label("In force: raw readings (no calibration).");
    h.get_by_label(APPLY_LABEL).click();
    h.run_steps(3);
    let loaded = h.state().recording().expect("loaded");
    let applied = loaded.mag_calibration.clone().expect("applied");
    let report = core_report(loaded);
    assert_eq!(applied, report.calibration);
    h.get_by_label("In force: this calibration.");
    h.get_by_label(USE_RAW_LABEL).click();
    h.run_steps(3);
    assert!(h.state().recording().expect("s").mag_calibration.is_none());
}

/// Calibrate mode on its own, with a loaded recording and an actions list the test can read.
struct Direct {
    mode: CalibrateMode,
    loaded: Option<LoadedRecording>,
    actions: Vec<Action>,
}

fn demo_recording() -> LoadedRecording {
    let recording = parse_bytes(imulab_app::demo::DEMO_BYTES, &ParseOptions::default())
        .expect("the demo parses");
    LoadedRecording::new("demo".to_owned(), recording, 1)
}

fn direct(loaded: Option<LoadedRecording>) -> Harness<'static, Direct> {
    direct_sized(loaded, egui::vec2(1400.0, 900.0), 10.0)
}

/// The Calibrate mode alone in a window of `size`, playing at `playback_time_secs`.
fn direct_sized(
    loaded: Option<LoadedRecording>,
    size: egui::Vec2,
    playback_time_secs: f64,
) -> Harness<'static, Direct> {
    let mut h = Harness::builder().with_size(size).build_ui_state(
        move |ui, d: &mut Direct| {
            let mut ctx = CalibrateContext {
                recording: d.loaded.as_ref(),
                playback_time_secs,
                earth_from_body: UnitQuaternion::identity(),
                source: CalibrateSource::Recording,
                actions: &mut d.actions,
            };
            d.mode.ui(ui, &mut ctx);
        },
        Direct {
            mode: CalibrateMode::new(None),
            loaded,
            actions: Vec::new(),
        },
    );
    h.run_steps(8);
    h
}

#[test]
fn every_export_button_saves_a_file_and_the_c_header_can_be_copied() {
    let mut h = direct(Some(demo_recording()));
    let report = h.state().mode.report().expect("fitted").clone();
    h.get_by_label("JSON").click();
    h.run_steps(2);
    let Some(Action::SaveFile { file_name, bytes }) = h.state().actions.last().cloned() else {
        panic!("no SaveFile: {:?}", h.state().actions);
    };
    assert!(
        std::path::Path::new(&file_name)
            .extension()
            .is_some_and(|e| e == "json"),
        "{file_name}"
    );
    let text = String::from_utf8(bytes).expect("utf-8");
    assert!(text.contains("\"hard_iron\""), "{text}");
    assert!(
        text.contains(&format!(
            "\"samples_used\":{}",
            report.calibration.samples_used
        )),
        "{text}"
    );
    h.get_by_label("C header").click();
    h.run_steps(2);
    let Some(Action::SaveFile { file_name, bytes }) = h.state().actions.last().cloned() else {
        panic!("no SaveFile");
    };
    assert!(
        std::path::Path::new(&file_name)
            .extension()
            .is_some_and(|e| e == "h"),
        "{file_name}"
    );
    assert!(String::from_utf8_lossy(&bytes).contains("hard_iron"));
    let before = h.state().actions.len();
    h.get_by_label(COPY_C_HEADER_LABEL).click();
    h.run_steps(2);
    assert_eq!(h.state().actions.len(), before, "copying is not an action");
    h.get_by_label("C header copied to the clipboard.");
}

#[test]
fn excluding_outliers_refits_with_fewer_samples_and_restore_brings_them_back() {
    let mut h = direct(Some(demo_recording()));
    let used_before = h
        .state()
        .mode
        .report()
        .expect("fit")
        .calibration
        .samples_used;
    // The robust refinement already drops readings beyond ~2.7σ; exclude beyond 2σ.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, OUTLIER_SLIDER_LABEL)
        .set_value_accesskit(2.0);
    h.run_steps(2);
    h.get_by_label(EXCLUDE_LABEL).click();
    h.run_steps(3);
    let excluded = h.state().mode.excluded_count();
    assert!(
        excluded > 30,
        "2σ outliers exist in 3000 noisy readings: {excluded}"
    );
    let used_after = h
        .state()
        .mode
        .report()
        .expect("refit")
        .calibration
        .samples_used;
    assert!(used_after < used_before, "{used_after} < {used_before}");
    // The refit is the core's fit of the kept readings.
    let input = h.state().mode.input().expect("input");
    assert_eq!(used_after, input.mag.len() - excluded - count_gross(&h));
    h.get_by_label(RESTORE_LABEL).click();
    h.run_steps(3);
    assert_eq!(h.state().mode.excluded_count(), 0);
    let restored = h
        .state()
        .mode
        .report()
        .expect("fit")
        .calibration
        .samples_used;
    assert_eq!(restored, used_before);
}

/// Readings the core dropped before fitting (non-finite or gross outliers: `samples_used`
/// counts the rest).
fn count_gross(h: &Harness<'static, Direct>) -> usize {
    let input = h.state().mode.input().expect("input");
    let kept = input.mag.len() - h.state().mode.excluded_count();
    kept - h
        .state()
        .mode
        .report()
        .expect("fit")
        .calibration
        .samples_used
}

#[test]
fn the_fits_are_compared_side_by_side_and_a_fixed_model_is_honoured() {
    let mut h = direct(Some(demo_recording()));
    h.run_steps(8);
    let models = h.state().mode.compared_models();
    for m in [
        FitModel::Four,
        FitModel::Seven,
        FitModel::Ten,
        FitModel::Ellipsoid,
        FitModel::Joint,
    ] {
        assert!(models.contains(&m), "{m:?} in {models:?}");
    }
    h.get_by_label("The fits side by side");
    h.state_mut().mode.options_mut().model = ModelSel::Fixed(FitModel::Four);
    h.run_steps(3);
    let report = h.state().mode.report().expect("fit");
    assert_eq!(report.calibration.model, FitModel::Four);
    // The 4-element fit cannot model the demo's soft iron: its fit error is higher.
    let loaded = demo_recording();
    let auto = core_report(&loaded);
    assert!(report.calibration.fit_error_percent > auto.calibration.fit_error_percent);
}

#[test]
fn a_recording_without_magnetometer_shows_the_message_and_offers_the_demo() {
    let mut h = app_harness();
    h.state().bridge().send(Command::LoadBytes {
        name: "no_mag.csv".to_owned(),
        bytes: no_mag_csv().into_bytes(),
    });
    h.run_steps(4);
    assert_eq!(
        h.state().recording().map(|s| s.name.as_str()),
        Some("no_mag.csv")
    );
    h.get_by_label("Calibrate").click();
    h.run_steps(4);
    h.get_by_label(NO_MAG_MESSAGE);
    h.get_by_label(LOAD_DEMO_LABEL).click();
    h.run_steps(6);
    assert_eq!(
        h.state().recording().map(|s| s.name.as_str()),
        Some(imulab_app::demo::DEMO_NAME)
    );
    h.get_by_label(APPLY_LABEL);
}

#[test]
fn without_a_recording_the_mode_says_so_and_offers_the_demo() {
    let mut h = direct(None);
    h.get_by_label(LOAD_DEMO_LABEL).click();
    h.run_steps(2);
    assert_eq!(h.state().actions.last(), Some(&Action::LoadDemo));
}

#[test]
fn long_recordings_are_thinned_to_a_bounded_spatially_diverse_set() {
    let loaded = demo_recording();
    let input = imulab_app::calibrate::state::FitInput::from_recording_with_limit(&loaded, 500);
    assert!(input.thinned());
    assert!(
        input.mag.len() <= 500 && input.mag.len() > 300,
        "{}",
        input.mag.len()
    );
    assert_eq!(input.accel.as_ref().map(Vec::len), Some(input.mag.len()));
    // Still a usable calibration.
    let report = calibrate(
        &input.mag,
        input.accel.as_deref(),
        &CalibrateOptions::default(),
    )
    .expect("fits");
    let truth = imulab_core::sim::demo_config();
    assert!((report.calibration.hard_iron - truth.hard_iron_ut).norm() < 1.0);
}

/// An x-io CSV with gyroscope and accelerometer only.
fn no_mag_csv() -> String {
    let mut s = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n",
    );
    for i in 0..200 {
        let _ = writeln!(s, "{},0,0,10,0,0,1", f64::from(i) / 100.0);
    }
    s
}

#[test]
fn a_known_field_strength_scales_the_soft_iron() {
    let mut h = direct(Some(demo_recording()));
    {
        let opts = h.state_mut().mode.options_mut();
        opts.known_field = true;
        opts.field_strength = Some(49.0);
    }
    h.run_steps(3);
    let cal = h.state().mode.report().expect("fit").calibration.clone();
    assert!((cal.field_strength - 49.0).abs() < 1e-9);
    assert!((cal.soft_iron.determinant().cbrt() - 49.0 / cal.raw_field_strength).abs() < 1e-9);
    h.get_by_label(&soft_iron_row_text(&cal, 0));
    h.get_by_label("soft_iron (scaled so |m_cal| = 49.00 µT):");
}

#[test]
fn readings_in_a_plane_give_a_message_or_a_flagged_fit_never_a_panic() {
    // The board turned about z only: the readings lie on a circle.
    let mut h = app_harness();
    h.state().bridge().send(Command::LoadBytes {
        name: "disc.csv".to_owned(),
        bytes: common::xio_csv(1001, 100.0, 30.0).into_bytes(),
    });
    h.run_steps(4);
    h.get_by_label("Calibrate").click();
    h.run_steps(10);
    let loaded = h.state().recording().expect("loaded");
    let (mag, accel) = readings(loaded);
    let result = calibrate(&mag, accel.as_deref(), &CalibrateOptions::default());
    println!(
        "{:?}",
        result.as_ref().map(|r| (&r.calibration, &r.warnings))
    );
    match result {
        Err(e) => {
            h.get_by_label(&format!("The fit failed: {e}"));
        }
        Ok(report) => {
            h.get_by_label(&hard_iron_text(&report.calibration, "µT"));
        }
    }
}

#[test]
fn each_available_export_format_is_saved_with_the_exported_bytes() {
    use imulab_app::calibrate::export_label;
    use imulab_app::calibrate::exports::{ExportFormat, export};
    let mut h = direct(Some(demo_recording()));
    let report = h.state().mode.report().expect("fit").clone();
    let mut saved = 0;
    for format in ExportFormat::ALL {
        let expected = export(&report, format).expect("the demo's calibration exports");
        assert!(!expected.is_empty(), "{format:?}");
        if format == ExportFormat::MotionCal {
            assert_eq!(expected.len(), 68, "MotionCal's packet");
        }
        h.get_by_label(export_label(format)).click();
        h.run_steps(2);
        assert_eq!(
            h.state().actions.last(),
            Some(&Action::SaveFile {
                file_name: format.file_name().to_owned(),
                bytes: expected,
            }),
            "{format:?}"
        );
        saved += 1;
    }
    assert_eq!(saved, ExportFormat::ALL.len());
}

#[test]
fn a_real_headerless_dump_in_counts_is_fitted_in_counts() {
    let Some(bytes) = common::shared_data_read("magcal/jremington_icm_20948_cal_mag.csv") else {
        return;
    };
    let recording = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    let loaded = LoadedRecording::new("icm.csv".to_owned(), recording, 7);
    let scaled = loaded.recording.mag_is_scaled();
    let (mag, accel) = readings(&loaded);
    let opts = CalibrateOptions {
        units_are_ut: scaled,
        ..CalibrateOptions::default()
    };
    let expected = calibrate(&mag, accel.as_deref(), &opts).expect("fits");
    let h = direct(Some(loaded));
    let unit = if scaled { "µT" } else { "counts" };
    h.get_by_label(&hard_iron_text(&expected.calibration, unit));
    h.get_by_label(&field_text(&expected.calibration, unit));
    if !scaled {
        h.get_by_label("units unknown (counts): no plausibility check");
    }
}

#[test]
fn too_few_or_absurd_readings_never_panic() {
    let mut tried = 0;
    for text in [
        "1,2,3\n4,5,6\n7,8,9\n",
        "10,0,0\n0,10,0\n0,0,10\n-10,0,0\n0,-10,0\n0,0,-10\n1e30,1e30,1e30\n7,7,0\n",
        "0,0,0\n0,0,0\n0,0,0\n0,0,0\n0,0,0\n0,0,0\n0,0,0\n0,0,0\n0,0,0\n",
    ] {
        let Ok(recording) = parse_bytes(text.as_bytes(), &ParseOptions::default()) else {
            continue;
        };
        tried += 1;
        let loaded = LoadedRecording::new("tiny.csv".to_owned(), recording, 3);
        let (mag, accel) = readings(&loaded);
        let opts = CalibrateOptions {
            units_are_ut: loaded.recording.mag_is_scaled(),
            ..CalibrateOptions::default()
        };
        let expected = calibrate(&mag, accel.as_deref(), &opts);
        let mut h = direct(Some(loaded));
        h.run_steps(8);
        match expected {
            Err(e) => {
                h.get_by_label(&format!("The fit failed: {e}"));
            }
            Ok(r) => {
                let scaled = h
                    .state()
                    .loaded
                    .as_ref()
                    .is_some_and(|s| s.recording.mag_is_scaled());
                let unit = if scaled { "µT" } else { "counts" };
                h.get_by_label(&hard_iron_text(&r.calibration, unit));
            }
        }
    }
    assert!(tried >= 2, "the dumps parse: {tried}");
}

#[test]
fn a_small_window_still_lays_out_without_panicking() {
    for size in [egui::vec2(640.0, 400.0), egui::vec2(320.0, 240.0)] {
        let h = direct_sized(Some(demo_recording()), size, 1e9);
        assert!(h.state().mode.report().is_some());
    }
}
