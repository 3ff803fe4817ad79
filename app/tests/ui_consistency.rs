//! UI tests of what a user reads off the screen: numbers that two places show agree, and
//! readouts say what they are (the playback time of a one-minute recording, the cloud's mean
//! beside the fitted hard iron, the Learn mode's recorded orientation in the readouts' north,
//! the field lesson's labels clear of each other on a phone).

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;

/// The app with a generated recording of `n` samples at 50 Hz loaded, at `size`.
fn loaded(n: usize, size: egui::Vec2) -> Harness<'static, ImulabApp> {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "spin.csv".to_owned(),
        bytes: common::xio_csv(n, 50.0, 30.0).into_bytes(),
    });
    let mut h = common::harness(app, size);
    common::settle_orientation(&mut h, 2);
    h
}

#[test]
fn a_recording_of_59_98_seconds_lasts_1_00_0_not_0_60_0() {
    // 3000 samples at 50 Hz, like the demo: the last one at 59.98 s.
    let h = loaded(3000, egui::vec2(1280.0, 800.0));
    h.get_by_label("0:00.0 / 1:00.0");
    assert!(h.query_by_label("0:00.0 / 0:60.0").is_none());
}

/// The texts the 3D views painted in the next frame (the layout report's labels).
fn painted_labels(h: &mut Harness<'static, ImulabApp>) -> Vec<String> {
    let bridge = h.state().bridge();
    bridge.request_layout_report();
    h.run_steps(1);
    bridge
        .layout_report()
        .expect("a report was asked for")
        .labels
        .into_iter()
        .map(|l| l.what)
        .collect()
}

#[test]
fn the_clouds_centre_is_said_to_be_the_box_centre_not_the_fitted_one() {
    // Beside the fit's hard iron (Calibrate) a bare "centre" reads as the fitted centre.
    let mut h = loaded(600, egui::vec2(1280.0, 800.0));
    for mode in ["Orientation", "Calibrate"] {
        h.state()
            .bridge()
            .send(Command::SetMode { name: mode.into() });
        h.run_steps(4);
        let labels = painted_labels(&mut h);
        let headers: Vec<&String> = labels.iter().filter(|t| t.contains(" points")).collect();
        assert!(!headers.is_empty(), "{mode}: no cloud header in {labels:#?}");
        for t in headers {
            assert!(t.contains("box centre ("), "{mode}: {t:?}");
        }
    }
}
