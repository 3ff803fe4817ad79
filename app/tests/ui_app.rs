//! UI tests of the whole app with `egui_kittest` (no GPU): find widgets by label, click, assert.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::panels::playback_bar::{PAUSE_LABEL, PLAY_LABEL, POSITION_LABEL};
use imulab_app::panels::readouts::{euler_zyx_deg, format_angle_deg, format_component};

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    common::harness(app, egui::vec2(1280.0, 800.0))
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
    // status() and the readouts give the canonical sign (w ≥ 0) of the same rotation.
    let q = imulab_core::rotation::canonical(&q);
    assert!(wxyz[0] >= 0.0);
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

#[test]
fn a_large_recording_loads_over_several_frames_with_progress() {
    // The harness settles (runs while repaints are requested) when built, so send afterwards
    // and step frame by frame.
    let mut h = harness(ImulabApp::new_for_tests());
    let bytes = common::xio_csv(200_000, 1000.0, 5.0).into_bytes();
    assert!(
        bytes.len() > 3 * imulab_app::loader::BYTES_PER_FRAME,
        "{}",
        bytes.len()
    );
    h.state().bridge().send(Command::LoadBytes {
        name: "big.csv".to_owned(),
        bytes,
    });
    let mut progress = Vec::new();
    for _ in 0..40 {
        let status = h.state().bridge().status();
        if status.samples == 200_000 && status.loading_progress.is_none() {
            break;
        }
        if let Some(p) = status.loading_progress {
            progress.push(p);
        }
        h.run_steps(1);
    }
    let status = h.state().bridge().status();
    assert_eq!(status.samples, 200_000);
    assert!(status.loading_progress.is_none());
    assert!(
        progress.len() >= 2,
        "progress seen over frames: {progress:?}"
    );
    assert!(progress.windows(2).all(|w| w[0] <= w[1]), "{progress:?}");
    // The filter runs progressively too, and finishes.
    for _ in 0..10 {
        h.run_steps(1);
    }
    let loaded = h.state().recording().expect("loaded");
    assert!(loaded.orientation.is_done());
}

#[test]
fn the_app_opens_playing_the_embedded_demo() {
    let mut h = harness(ImulabApp::new_for_tests());
    h.run_steps(3);
    let status = h.state().bridge().status();
    assert_eq!(
        status.file_name.as_deref(),
        Some(imulab_app::demo::DEMO_NAME)
    );
    assert_eq!(status.samples, 3000);
    assert!(status.playing);
    assert!(status.last_error.is_none(), "{:?}", status.last_error);
    assert!(h.state().recording().expect("demo").orientation.is_done());
    h.get_by_label(PAUSE_LABEL);
}

#[test]
fn space_toggles_playback() {
    let mut h = loaded();
    let before = h.state().playback().playing;
    h.key_press(egui::Key::Space);
    h.run_steps(2);
    assert_ne!(h.state().playback().playing, before);
}

#[test]
fn a_magnetometer_only_dump_loads_and_says_orientation_is_unavailable() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let bytes = std::fs::read(data.join("magcal/jremington_icm_20948_cal_mag.csv")).expect("read");
    let mut h = harness(ImulabApp::new_for_tests());
    h.state().bridge().send(Command::LoadBytes {
        name: "cal_mag.csv".to_owned(),
        bytes,
    });
    h.run_steps(4);
    let status = h.state().bridge().status();
    assert_eq!(status.samples, 300, "{status:?}");
    assert!(status.last_error.is_none(), "{:?}", status.last_error);
    let loaded = h.state().recording().expect("loaded");
    assert_eq!(loaded.cloud.points_ut.len(), 300);
    h.get_by_label("No gyroscope in this recording: orientation is not estimated.");
}

#[test]
fn modes_switch_from_the_bridge_and_an_unknown_one_is_an_error() {
    let mut h = loaded();
    h.state().bridge().send(Command::SetMode {
        name: "calibrate".to_owned(),
    });
    h.run_steps(3);
    assert_eq!(h.state().bridge().status().mode, "Calibrate");
    h.state().bridge().send(Command::SetMode {
        name: "Learn".to_owned(),
    });
    h.run_steps(3);
    assert_eq!(h.state().bridge().status().mode, "Learn");
    h.state().bridge().send(Command::SetMode {
        name: "nonsense".to_owned(),
    });
    h.run_steps(2);
    let status = h.state().bridge().status();
    assert_eq!(status.mode, "Learn");
    assert!(status.last_error.is_some_and(|e| e.contains("nonsense")));
    h.get_by_label("Orientation").click();
    h.run_steps(2);
    assert_eq!(h.state().bridge().status().mode, "Orientation");
}

#[test]
fn feathering_is_off_by_default_on_a_software_renderer_and_follows_the_setting() {
    let mut app = ImulabApp::new_for_tests();
    app.set_software_renderer(true);
    let mut h = harness(app);
    h.run_steps(2);
    assert!(
        !h.ctx.tessellation_options(|o| o.feathering),
        "Auto on software GL: off"
    );
    h.state_mut().set_software_renderer(false);
    h.run_steps(2);
    assert!(
        h.ctx.tessellation_options(|o| o.feathering),
        "Auto on a GPU: on"
    );
    h.state_mut().set_software_renderer(true);
    h.get_by_label("Settings").click();
    h.run_steps(2);
    h.get_by_label("On").click();
    h.run_steps(2);
    assert!(
        h.ctx.tessellation_options(|o| o.feathering),
        "On wins on software GL"
    );
}
