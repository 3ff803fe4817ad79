//! Sources and modes: connecting keeps the mode the user is in, and a live source replaces the
//! recording in every panel (the title, the Recording panel, the playback bar) until live mode
//! is left, when the recording is back where it was.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::app::LIVE_SNAPSHOT_LABEL;
use imulab_app::bridge::Command;
use imulab_app::demo::DEMO_NAME;
use imulab_app::live::ui::{CLOSE_LABEL, CONNECT_MENU_LABEL, DISCONNECT_LABEL, SIM_DEVICE_LABEL};
use imulab_app::panels::info::LIVE_SOURCE_HEADING;
use imulab_app::panels::playback_bar::{LIVE_STOPPED, LIVE_STREAMING, PAUSE_LABEL, PLAY_LABEL};

fn harness() -> Harness<'static, ImulabApp> {
    common::harness(ImulabApp::new_for_tests(), egui::vec2(1366.0, 768.0))
}

fn set_mode(h: &mut Harness<'static, ImulabApp>, name: &str) {
    h.state().bridge().send(Command::SetMode {
        name: name.to_owned(),
    });
    h.run_steps(3);
    assert_eq!(h.state().bridge().status().mode, name);
}

fn connect_sim(h: &mut Harness<'static, ImulabApp>) {
    h.get_by_label(CONNECT_MENU_LABEL).click();
    h.run_steps(2);
    h.get_by_label(SIM_DEVICE_LABEL).click();
    h.run_steps(60);
    assert!(
        h.state()
            .live()
            .is_some_and(imulab_app::live::LiveSession::is_connected)
    );
}

/// Whether any widget's label contains `text`.
fn shows(h: &Harness<'static, ImulabApp>, text: &str) -> bool {
    h.query_all_by_label_contains(text).next().is_some()
}

/// Whether the playback controls are there (a Play or a Pause button).
fn playback_controls(h: &Harness<'static, ImulabApp>) -> bool {
    h.query_all_by_label(PLAY_LABEL)
        .chain(h.query_all_by_label(PAUSE_LABEL))
        .next()
        .is_some()
}

#[test]
fn connecting_from_calibrate_stays_in_calibrate_and_fits_the_live_snapshot() {
    let mut h = harness();
    set_mode(&mut h, "Calibrate");
    connect_sim(&mut h);
    assert_eq!(h.state().bridge().status().mode, "Calibrate");
    // The Calibrate mode works on the live samples now.
    h.get_by_label(LIVE_SNAPSHOT_LABEL);
    assert!(h.state().live_snapshot_samples().is_some_and(|n| n > 0));
}

#[test]
fn connecting_from_learn_stays_in_learn() {
    let mut h = harness();
    set_mode(&mut h, "Learn");
    connect_sim(&mut h);
    assert_eq!(h.state().bridge().status().mode, "Learn");
    assert!(h.state().bridge().status().live.is_some());
}

#[test]
fn a_live_source_replaces_the_recording_in_every_panel_until_live_mode_is_left() {
    let mut h = harness();
    common::settle_orientation(&mut h, 2);
    // Before: the demo, in the title and the Recording panel; the playback controls.
    assert!(shows(&h, DEMO_NAME));
    assert!(playback_controls(&h));
    let position_before = h.state().playback().time_secs;

    connect_sim(&mut h);
    let source = h.state().live().expect("live").source().name();
    // The title and the Recording panel name the live source, nothing names the demo.
    h.get_by_label(&format!("live: {source}"));
    h.get_by_label(LIVE_SOURCE_HEADING);
    assert!(
        h.query_all_by_label(&source).next().is_some(),
        "the Recording panel names {source}"
    );
    assert!(
        !shows(&h, DEMO_NAME),
        "{DEMO_NAME} is still named while live"
    );
    // The playback bar says live, with no playback controls; the recording holds still.
    h.get_by_label(LIVE_STREAMING);
    assert!(!playback_controls(&h));
    let held = h.state().playback().time_secs;
    h.run_steps(30);
    assert!(
        (h.state().playback().time_secs - held).abs() < 1e-12,
        "the recording played on behind the live source"
    );
    assert!(held >= position_before);

    // Disconnected: still live mode (its samples shown), the bar says it stopped.
    h.get_by_label(DISCONNECT_LABEL).click();
    h.run_steps(3);
    h.get_by_label(LIVE_STOPPED);
    assert!(!shows(&h, DEMO_NAME));

    // Live mode left: the recording is back everywhere, where it was.
    h.get_by_label(CLOSE_LABEL).click();
    h.run_steps(3);
    assert!(h.state().live().is_none());
    assert!(shows(&h, DEMO_NAME), "the demo is named again");
    assert!(!shows(&h, LIVE_SOURCE_HEADING));
    assert!(!shows(&h, LIVE_STREAMING) && !shows(&h, LIVE_STOPPED));
    assert!(playback_controls(&h));
    assert!(h.state().playback().time_secs >= held);
    assert!(h.state().bridge().status().file_name.as_deref() == Some(DEMO_NAME));
}
