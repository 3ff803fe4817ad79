//! UI tests of the whole app with `egui_kittest` (no GPU): find widgets by label, click, assert.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::panels::playback_bar::{PAUSE_LABEL, PLAY_LABEL, POSITION_LABEL};
use imulab_app::panels::readouts::{euler_zyx_deg, format_angle_deg, format_component};

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut ImulabApp| app.ui_contents(ui), app);
    harness.run_steps(2);
    harness
}

/// The app with a generated 10 s, 100 Hz recording loaded through the bridge.
fn loaded() -> Harness<'static, ImulabApp> {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "spin.csv".to_owned(),
        bytes: common::xio_csv(1001, 100.0, 30.0).into_bytes(),
    });
    let mut h = harness(app);
    h.run_steps(4);
    h
}

#[test]
fn loading_bytes_through_the_bridge_is_reflected_in_the_status() {
    let h = loaded();
    let status = h.state().bridge().status();
    assert_eq!(status.samples, 1001);
    assert_eq!(status.file_name.as_deref(), Some("spin.csv"));
    assert!((status.duration_secs - 10.0).abs() < 1e-9);
    let rate = status.rate_hz.expect("rate");
    assert!((rate - 100.0).abs() < 0.01, "{rate}");
    assert!(status.last_error.is_none());
    assert!(status.frame_count >= 4);
    // The info panel shows it too.
    h.get_by_label("1001");
}

#[test]
fn play_pause_button_toggles_playback() {
    let mut h = loaded();
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    assert!(!h.state().playback().playing);
    h.get_by_label(PLAY_LABEL).click();
    h.run_steps(2);
    assert!(h.state().playback().playing);
    assert!(h.state().bridge().status().playing);
    let t_before = h.state().playback().time_secs;
    h.run_steps(10);
    assert!(h.state().playback().time_secs > t_before, "time advances");
    h.get_by_label(PAUSE_LABEL).click();
    h.run_steps(2);
    assert!(!h.state().playback().playing);
    let t_paused = h.state().playback().time_secs;
    h.run_steps(10);
    assert!(
        (h.state().playback().time_secs - t_paused).abs() < 1e-12,
        "paused"
    );
}

#[test]
fn scrubbing_moves_the_playback_position() {
    let mut h = loaded();
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.run_steps(2);
    h.get_by_label(POSITION_LABEL).set_value_accesskit(7.5);
    h.run_steps(2);
    let t = h.state().playback().time_secs;
    assert!((t - 7.5).abs() < 1e-6, "{t}");
    assert!((h.state().bridge().status().playback_time_secs - 7.5).abs() < 1e-6);
    h.get_by_label("Start").click();
    h.run_steps(2);
    assert!(h.state().playback().time_secs.abs() < 1e-12);
}

#[test]
fn readouts_show_the_current_orientation() {
    let mut h = loaded();
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.state().bridge().send(Command::Seek { time_secs: 2.0 });
    h.run_steps(3);
    let q = h.state().current_earth_from_body();
    let status = h.state().bridge().status();
    let wxyz = status.quaternion_wxyz;
    assert!((wxyz[0] - q.w).abs() < 1e-12 && (wxyz[3] - q.k).abs() < 1e-12);
    // Spinning about z at 30 deg/s for 2 s: the yaw moved by ~60 degrees.
    let (yaw, pitch, roll) = euler_zyx_deg(&q);
    assert!(yaw.abs() > 20.0, "yaw {yaw}");
    h.get_by_label(&format_angle_deg(yaw));
    h.get_by_label(&format_angle_deg(pitch));
    h.get_by_label(&format_angle_deg(roll));
    for c in [q.w, q.i, q.j, q.k] {
        assert!(h.query_all_by_label(&format_component(c)).count() >= 1);
    }
}

#[test]
fn garbage_shows_an_error_and_the_app_keeps_running() {
    let mut h = loaded();
    h.state().bridge().send(Command::LoadBytes {
        name: "noise.bin".to_owned(),
        bytes: common::garbage(),
    });
    h.run_steps(4);
    let status = h.state().bridge().status();
    let error = status.last_error.expect("an error is published");
    assert!(error.contains("noise.bin"), "{error}");
    // The previous recording stays loaded.
    assert_eq!(status.samples, 1001);
    let banner = h.state().error().expect("banner").to_owned();
    h.get_by_label(&banner);
    h.get_by_label("Dismiss").click();
    h.run_steps(2);
    assert!(h.state().error().is_none());
    assert!(h.query_by_label(&banner).is_none());
    let frames = h.state().bridge().status().frame_count;
    h.run_steps(3);
    assert!(h.state().bridge().status().frame_count > frames);
}

#[test]
fn empty_recording_is_an_error_not_a_panic() {
    let app = ImulabApp::new_for_tests();
    app.bridge().send(Command::LoadBytes {
        name: "empty.csv".to_owned(),
        bytes: Vec::new(),
    });
    let mut h = harness(app);
    h.run_steps(3);
    assert!(h.state().bridge().status().last_error.is_some());
}

#[test]
fn panels_can_be_hidden_from_the_view_menu() {
    let mut h = loaded();
    assert!(h.query_by_label("Euler ZYX (degrees)").is_some());
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("Orientation readouts").click();
    h.run_steps(2);
    assert!(!h.state().settings().show_readouts);
    assert!(h.query_by_label("Euler ZYX (degrees)").is_none());
}

#[test]
fn speed_commands_are_clamped_and_published() {
    let mut h = loaded();
    h.state().bridge().send(Command::SetSpeed { speed: 50.0 });
    h.run_steps(2);
    assert!((h.state().bridge().status().playback_speed - 10.0).abs() < 1e-12);
    h.state().bridge().send(Command::SetSpeed { speed: 0.5 });
    h.run_steps(2);
    assert!((h.state().playback().speed - 0.5).abs() < 1e-12);
}
