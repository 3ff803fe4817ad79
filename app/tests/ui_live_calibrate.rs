//! The Calibrate mode while live: it fits a snapshot of the live samples, finds the simulated
//! device's hard iron, and "Apply to orientation" puts that calibration in force on the live
//! stream (what Send Cal sends).

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::app::LIVE_SNAPSHOT_LABEL;
use imulab_app::bridge::Command;
use imulab_app::calibrate::APPLY_LABEL;
use imulab_app::live::ui::{CONNECT_MENU_LABEL, SIM_DEVICE_LABEL};

fn harness() -> Harness<'static, ImulabApp> {
    common::harness(ImulabApp::new_for_tests(), egui::vec2(1400.0, 900.0))
}

#[test]
fn calibrate_mode_fits_the_live_samples_and_applies_to_the_live_stream() {
    let mut h = harness();
    h.get_by_label(CONNECT_MENU_LABEL).click();
    h.run_steps(2);
    h.get_by_label(SIM_DEVICE_LABEL).click();
    // 20 s of the simulated device (frames of 1/60 s of app time).
    h.run_steps(1200);
    let samples = h.state().live().expect("live").pipeline().samples_total();
    assert!(samples > 1000, "{samples} samples");
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".to_owned(),
    });
    h.run_steps(10);
    h.get_by_label_contains("Calibrating a snapshot of");
    // The simulator is not turned by hand: the guidance says it moves by itself, with no
    // "turn the device" pose, and the Send Cal verdict follows the figures shown.
    assert!(h.query_by_label("Where to turn next").is_none());
    h.get_by_label("What is missing");
    assert!(h.query_by_label_contains("side points along").is_none());
    let figures = h
        .state()
        .calibrate_mode()
        .figures()
        .expect("figures")
        .clone();
    if figures.coverage.region_counts.iter().any(|c| *c < 3) {
        h.get_by_label_contains("turns by itself");
    }
    h.get_by_label_contains(&imulab_app::calibrate::numbers::gaps_text(
        figures.coverage.gaps_percent,
    ));
    h.get_by_label(imulab_app::calibrate::coverage::send_cal_verdict(&figures));
    let truth = h
        .state()
        .live()
        .expect("live")
        .source()
        .as_sim()
        .expect("sim")
        .hard_iron_ut();
    let report = h
        .state()
        .calibrate_mode()
        .report()
        .expect("a fit of the snapshot")
        .clone();
    let error = (report.calibration.hard_iron - truth).norm();
    assert!(
        error < 1.5,
        "hard iron {:?} vs truth {truth:?}",
        report.calibration.hard_iron
    );

    // Apply: the live stream now uses it.
    h.get_by_label(APPLY_LABEL).click();
    h.run_steps(3);
    let live = h.state().live().expect("live");
    let in_force = live.pipeline().calibration_in_force().expect("in force");
    assert_eq!(in_force, &report.calibration);

    // A new snapshot holds the samples that arrived since.
    let before = h.state().live_snapshot_samples().expect("snapshot");
    h.run_steps(120);
    h.get_by_label(LIVE_SNAPSHOT_LABEL).click();
    h.run_steps(3);
    let after = h.state().live_snapshot_samples().expect("snapshot");
    assert!(after > before + 100, "{before} → {after}");
}
