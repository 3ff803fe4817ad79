//! Live devices: the simulated device through the live pipeline against the simulator's truth,
//! bounded memory at 1 kHz, garbage between good lines, recording round trip, and the UI
//! (Connect → Simulated device, status, Disconnect). Time is driven through the API (frames
//! of 1/60 s), never slept.

mod common;
#[path = "common/strict_csv.rs"]
mod strict_csv;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::live::ui::{
    CLOSE_LABEL, CONNECT_MENU_LABEL, CONSOLE_LABEL, DISCONNECT_LABEL, RECORD_LABEL,
    SIM_DEVICE_LABEL, SIM_SETTINGS_LABEL, WEBSOCKET_LABEL,
};
use imulab_app::live::{
    LiveAction, LivePipeline, LiveSession, LiveSource, MAX_BYTES_PER_POLL, PipelineOptions,
    SimDevice, SimDeviceConfig, SimProtocol, SourceState,
};
use imulab_core::formats::{ParseOptions, parse_bytes};

const FRAME_SECS: f64 = 1.0 / 60.0;

/// Run `session` for `secs` of app time at 60 frames a second, from `start_secs`.
fn run(session: &mut LiveSession, start_secs: f64, secs: f64) -> f64 {
    let frames = (secs / FRAME_SECS).round() as u64;
    let mut now = start_secs;
    for k in 1..=frames {
        now = start_secs + k as f64 * FRAME_SECS;
        session.step(now);
    }
    now
}

fn sim(session: &LiveSession) -> &SimDevice {
    session.source().as_sim().expect("a simulated source")
}

/// Orientation error of the pipeline's latest sample against the simulator's truth, degrees.
fn orientation_error_deg(session: &LiveSession) -> f64 {
    let latest = session.pipeline().latest().expect("a sample");
    let truth = sim(session)
        .truth_at(latest.sample.time_secs)
        .expect("truth at the latest sample's time");
    latest.earth_from_body.angle_to(&truth).to_degrees()
}

fn check_against_truth(protocol: SimProtocol) {
    let config = SimDeviceConfig {
        rate_hz: 100.0,
        protocol,
        ..SimDeviceConfig::default()
    };
    let mut session = LiveSession::connect_sim(&config);
    let secs = 40.0;
    let mut now = 0.0;
    let mut worst_late = 0.0_f64;
    for second in 0..40 {
        now = run(&mut session, now, 1.0);
        let q = session.earth_from_body();
        assert!((q.quaternion().norm() - 1.0).abs() < 1e-9);
        assert!(q.coords.iter().all(|c| c.is_finite()));
        let err = orientation_error_deg(&session);
        if second >= 20 {
            worst_late = worst_late.max(err);
        }
        println!("{protocol:?} t={:>2} s error {err:.2}°", second + 1);
    }
    let n = session.pipeline().samples_total() as f64;
    let expected = 100.0 * secs;
    assert!(
        (n - expected).abs() <= 3.0,
        "{n} samples, expected ≈ {expected}"
    );
    let rate = session.pipeline().measured_rate_hz().expect("rate");
    assert!((rate - 100.0).abs() < 5.0, "measured {rate} Hz");
    assert!(
        worst_late < 3.0,
        "orientation error after 20 s up to {worst_late:.2}°"
    );
    let cal = session
        .pipeline()
        .live_calibration()
        .expect("a live calibration");
    let hard_iron_error = (cal.hard_iron - config.hard_iron_ut).norm();
    println!(
        "{protocol:?}: hard iron {:?} vs {:?}, error {hard_iron_error:.3} µT, fit error {:.2} %, \
         model {}",
        cal.hard_iron,
        config.hard_iron_ut,
        cal.fit_error_percent,
        cal.model.as_str()
    );
    assert!(
        hard_iron_error < 1.0,
        "hard iron off by {hard_iron_error} µT"
    );
    assert_eq!(session.pipeline().unknown_lines(), 0);
}

#[test]
fn simulated_device_raw_lines_match_the_truth() {
    check_against_truth(SimProtocol::MotionCalRaw);
}

#[test]
fn simulated_device_xio_csv_matches_the_truth() {
    check_against_truth(SimProtocol::XioCsv);
}

#[test]
fn one_kilohertz_stream_stays_bounded() {
    let mut device = SimDevice::new(&SimDeviceConfig {
        rate_hz: 1000.0,
        ..SimDeviceConfig::default()
    });
    let mut pipeline = LivePipeline::new(PipelineOptions {
        assumed_rate_hz: Some(1000.0),
        history_secs: 5.0,
        ..PipelineOptions::default()
    });
    let mut now = 0.0;
    let mut max_new = 0;
    let mut max_bytes = 0;
    for _ in 0..(30 * 60) {
        now += FRAME_SECS;
        let bytes = device.poll(now);
        max_bytes = max_bytes.max(bytes.len());
        let new = pipeline.feed(&bytes, now);
        max_new = max_new.max(new);
        assert!(pipeline.history().len() <= pipeline.history_cap());
    }
    // A stall of 20 s (a background tab): the next frame does not catch up in a burst.
    now += 20.0;
    let bytes = device.poll(now);
    max_bytes = max_bytes.max(bytes.len());
    max_new = max_new.max(pipeline.feed(&bytes, now));
    let n = pipeline.samples_total();
    println!(
        "1 kHz: {n} samples in 30 s, history {} (cap {}), at most {max_new} samples and \
         {max_bytes} bytes per frame",
        pipeline.history().len(),
        pipeline.history_cap()
    );
    assert!((29_990..=31_010).contains(&n), "{n}");
    let cap = pipeline.history_cap();
    assert!((4_500..=5_500).contains(&cap), "cap {cap}");
    assert_eq!(pipeline.history().len(), cap);
    assert!(max_new <= 1000, "{max_new} samples in one frame");
    assert!(max_bytes <= MAX_BYTES_PER_POLL);
    assert!(pipeline.buffer().points().len() <= 650);
    // Even an absurd history length is capped.
    let huge = LivePipeline::new(PipelineOptions {
        history_secs: 1e12,
        assumed_rate_hz: Some(1e9),
        ..PipelineOptions::default()
    });
    assert_eq!(huge.history_cap(), imulab_app::live::HISTORY_MAX_SAMPLES);
}

/// The simulated device's bytes with garbage between lines, and re-chunked so that lines are
/// split across polls.
fn noisy_lines() -> impl FnMut(Vec<u8>, f64) -> Vec<u8> {
    let mut held = Vec::new();
    let mut polls = 0_u64;
    move |bytes, _now_secs| {
        polls += 1;
        let mut out = std::mem::take(&mut held);
        for (i, line) in bytes.split_inclusive(|b| *b == b'\n').enumerate() {
            out.extend_from_slice(line);
            if i == 0 && polls.is_multiple_of(7) {
                out.extend_from_slice(b"\xff\xfe\x00garbage\x07\n");
            }
            if i == 0 && polls.is_multiple_of(11) {
                out.extend_from_slice(b"Raw:1,2,3,oops\n");
            }
        }
        // Hold back a ragged tail: the next poll completes the line.
        let keep = (polls as usize * 13) % 29;
        let cut = out.len().saturating_sub(keep);
        held = out.split_off(cut);
        out
    }
}

#[test]
fn garbage_and_partial_lines_go_to_the_console_samples_still_parse() {
    let mut session = LiveSession::new(Box::new(common::TamperedSim {
        inner: SimDevice::new(&SimDeviceConfig::default()),
        name: Some("noisy"),
        tamper: noisy_lines(),
    }));
    run(&mut session, 0.0, 10.0);
    let p = session.pipeline();
    let n = p.samples_total();
    assert!((995..=1001).contains(&n), "{n} samples");
    // 600 polls: 85 garbage lines and 54 short Raw: lines.
    assert_eq!(p.unknown_lines(), 600 / 7 + 600 / 11, "{:?}", p.console());
    let texts: Vec<&str> = p.console().iter().map(|l| l.text.as_str()).collect();
    assert!(texts.iter().any(|t| t.contains("garbage")), "{texts:?}");
    assert!(texts.contains(&"Raw:1,2,3,oops"), "{texts:?}");
    assert!(p.console().len() <= 500);
    let q = session.earth_from_body();
    assert!((q.quaternion().norm() - 1.0).abs() < 1e-9);
    assert!(orientation_error_deg(&session) < 10.0);
}

#[test]
fn recording_parses_back_to_the_same_samples() {
    let mut session = LiveSession::connect_sim(&SimDeviceConfig::default());
    let now = run(&mut session, 0.0, 12.0);
    assert!(session.handle(&LiveAction::StartRecording).is_none());
    let now = run(&mut session, now, 5.0);
    let recorded = session.recorder().expect("recording").len();
    let files = session
        .handle(&LiveAction::StopRecording)
        .expect("a file to save");
    let name = files.file_name.clone();
    assert!(
        name.starts_with("imulab-live-") && name.rsplit('.').next() == Some("csv"),
        "{name}"
    );
    assert!((495..=505).contains(&recorded), "{recorded}");
    // What the pipeline saw in those 5 s is its newest `recorded` samples.
    let expected: Vec<_> = session
        .pipeline()
        .newest(recorded)
        .map(|s| s.sample)
        .collect();
    // Line 1 is the header (any CSV reader takes the file as it is); the calibration in
    // force is in the sidecar.
    let bytes = files.csv.clone();
    let text = String::from_utf8_lossy(&bytes);
    let first = text.lines().next().unwrap_or_default();
    assert!(first.starts_with("Time (s),Gyroscope X (deg/s)"), "{first}");
    // A CSV reader that knows nothing of imulab reads it: every row the header's columns, all
    // numbers; the sidecar is JSON with the fields the docs list.
    let (header, rows) = strict_csv::check_numeric_csv(&bytes);
    assert_eq!(header.len(), 10);
    assert_eq!(rows.len(), recorded);
    let json: serde_json::Value =
        serde_json::from_str(&files.sidecar_json(&name)).expect("the sidecar is JSON");
    assert_eq!(json["kind"], "live recording");
    assert_eq!(json["samples"], recorded);
    assert_eq!(json["magnetometer_columns"], "raw");
    assert!(json["calibration"]["hard_iron_ut"].is_array(), "{json}");
    assert!(
        json["source"]
            .as_str()
            .is_some_and(|s| s.starts_with("Simulated device"))
    );
    let calibration = files
        .sidecar
        .calibration
        .clone()
        .expect("the live fit, in force");
    let sidecar_json = files.sidecar_json(&name);
    let back = parse_bytes(&bytes, &ParseOptions::default()).expect("parses back");
    assert_eq!(back.samples.len(), recorded);
    for (a, b) in back.samples.iter().zip(&expected) {
        assert!((a.time_secs - b.time_secs).abs() < 1e-9);
        for (x, y) in [
            (a.gyro_rad_per_s, b.gyro_rad_per_s),
            (a.accel_m_per_s2, b.accel_m_per_s2),
            (a.mag_ut, b.mag_ut),
        ] {
            let (x, y) = (x.expect("x"), y.expect("y"));
            assert!((x - y).norm() <= 1e-12 * (1.0 + y.norm()), "{x} vs {y}");
        }
    }
    // Recording more after stopping does nothing.
    run(&mut session, now, 1.0);
    assert!(session.recorder().is_none());

    // Replay: the file loads through the app's normal loader, its sidecar opened with it
    // (as the browser hands over two files opened together) restores the calibration.
    let app = ImulabApp::new_for_tests();
    app.bridge().send(imulab_app::bridge::Command::LoadBytes {
        name: name.clone(),
        bytes,
    });
    app.bridge().send(imulab_app::bridge::Command::LoadBytes {
        name: imulab_app::saved_session::sidecar_name(&name),
        bytes: sidecar_json.into_bytes(),
    });
    let mut h = harness(app);
    h.run_steps(4);
    let status = h.state().bridge().status();
    assert!(status.last_error.is_none(), "{:?}", status.last_error);
    assert_eq!(status.samples, recorded);
    let rate = status.rate_hz.expect("rate");
    assert!((rate - 100.0).abs() < 0.5, "{rate}");
    let applied = h
        .state()
        .recording()
        .and_then(|r| r.mag_calibration.clone())
        .expect("the sidecar's calibration applied");
    assert!(
        (applied.hard_iron - calibration.to_calibration().expect("cal").hard_iron).norm() < 1e-12
    );
}

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    common::harness(app, egui::vec2(1280.0, 800.0))
}

#[test]
fn connect_the_simulated_device_from_the_menu_then_disconnect() {
    let mut h = harness(ImulabApp::new_for_tests());
    assert!(h.state().bridge().status().live.is_none());
    h.get_by_label(CONNECT_MENU_LABEL).click();
    h.run_steps(2);
    // The other transports are offered (enabled where this build has them).
    h.get_by_label(WEBSOCKET_LABEL);
    h.get_by_label(SIM_DEVICE_LABEL).click();
    h.run_steps(90);
    let status = h.state().bridge().status();
    let live = status.live.expect("live status");
    assert_eq!(live.state, SourceState::Streaming);
    assert!(live.samples > 50, "{} samples", live.samples);
    let line = h.state().live().expect("live").status_line();
    assert!(line.contains("streaming"), "{line}");
    h.get_by_label(&line);
    // The readouts show the live orientation (the status too).
    let q = h.state().live().expect("live").earth_from_body();
    let wxyz = live.quaternion_wxyz;
    let q = imulab_core::rotation::canonical(&q);
    assert!((wxyz[0] - q.w).abs() < 1e-12);

    h.get_by_label(RECORD_LABEL).click();
    h.run_steps(30);
    let recording = h
        .state()
        .bridge()
        .status()
        .live
        .expect("live")
        .recording_samples;
    assert!(recording.is_some_and(|n| n > 20), "{recording:?}");

    h.get_by_label_contains(CONSOLE_LABEL).click();
    h.run_steps(2);
    h.get_by_label("Serial console");

    // The simulated device's settings: 1 kHz, applied by reconnecting.
    h.get_by_label(SIM_SETTINGS_LABEL).click();
    h.run_steps(3);
    h.get_by_label("Apply (reconnect)");
    h.state_mut()
        .live_mut_for_tests()
        .expect("live")
        .sim_edit
        .rate_hz = 1000.0;
    h.get_by_label("Apply (reconnect)").click();
    h.run_steps(60);
    let live = h.state().bridge().status().live.expect("live");
    assert!(live.source.contains("1000 Hz"), "{}", live.source);
    assert!(live.samples > 500, "{}", live.samples);

    h.get_by_label(DISCONNECT_LABEL).click();
    h.run_steps(3);
    let live = h.state().bridge().status().live.expect("live status");
    assert_eq!(
        live.state,
        SourceState::Disconnected("disconnected by the user".to_owned())
    );
    let samples = live.samples;
    h.run_steps(30);
    assert_eq!(
        h.state().bridge().status().live.expect("live").samples,
        samples
    );
    h.get_by_label(CLOSE_LABEL).click();
    h.run_steps(2);
    assert!(h.state().bridge().status().live.is_none());
}

/// Connect the simulated device from the menu (with `echo`), run until the live fit is
/// accepted.
fn connect_sim_with_a_fit(echo: imulab_app::live::SimEcho) -> Harness<'static, ImulabApp> {
    let mut h = harness(ImulabApp::new_for_tests());
    h.get_by_label(CONNECT_MENU_LABEL).click();
    h.run_steps(2);
    h.get_by_label(SIM_DEVICE_LABEL).click();
    h.run_steps(2);
    if echo != imulab_app::live::SimEcho::Correct {
        h.get_by_label(SIM_SETTINGS_LABEL).click();
        h.run_steps(2);
        h.state_mut()
            .live_mut_for_tests()
            .expect("live")
            .sim_edit
            .echo = echo;
        h.get_by_label("Apply (reconnect)").click();
        h.run_steps(2);
    }
    for _ in 0..200 {
        if h.state()
            .bridge()
            .status()
            .live
            .is_some_and(|l| l.hard_iron_ut.is_some())
        {
            break;
        }
        h.run_steps(1);
    }
    assert!(
        h.state()
            .bridge()
            .status()
            .live
            .and_then(|l| l.hard_iron_ut)
            .is_some(),
        "no live fit"
    );
    h
}

#[test]
fn send_cal_to_the_simulated_device_is_confirmed_by_its_echo() {
    use imulab_app::live::ui::{SEND_CAL_LABEL, SEND_CAL_RESULT_PREFIX};
    use imulab_app::live::{SendCalState, SimEcho};
    let mut h = connect_sim_with_a_fit(SimEcho::Correct);
    h.get_by_label(SEND_CAL_LABEL).click();
    h.run_steps(3);
    let live = h.state().bridge().status().live.expect("live");
    let send_cal = live.send_cal.expect("a Send Cal status");
    assert_eq!(send_cal.state, SendCalState::Confirmed);
    assert_eq!(send_cal.sends, 1);
    let json = serde_json::to_value(&send_cal).expect("serialisable");
    assert_eq!(json["state"], "confirmed");
    let session = h.state().live().expect("live");
    let sent = *session.send_cal_result().expect("sent").packet();
    // The device stored exactly what was sent (CRC checked by its receiver).
    let device = session.source().as_sim().expect("sim");
    assert_eq!(device.stored_calibration(), Some(&sent));
    assert_eq!(device.packets_received(), 1);
    // It carries the live fit (an early one: within 10 µT of the simulator's hard iron
    // (20, −12, 35) µT), not zeros.
    let truth = [20.0_f32, -12.0, 35.0];
    for (got, want) in sent.mag_hard_iron_ut.iter().zip(truth) {
        assert!((got - want).abs() < 10.0, "{:?}", sent.mag_hard_iron_ut);
    }
    h.get_by_label(&format!(
        "{SEND_CAL_RESULT_PREFIX}{}",
        SendCalState::Confirmed.label()
    ));
}

#[test]
fn send_cal_with_a_corrupted_echo_is_not_confirmed() {
    use imulab_app::live::ui::{SEND_CAL_LABEL, SEND_CAL_RESULT_PREFIX};
    use imulab_app::live::{SEND_CAL_MAX_SENDS, SendCalState, SimEcho};
    let mut h = connect_sim_with_a_fit(SimEcho::Corrupt);
    h.get_by_label(SEND_CAL_LABEL).click();
    h.run_steps(1);
    let waiting = h.state().bridge().status().live.expect("live").send_cal;
    assert_eq!(waiting.map(|s| s.state), Some(SendCalState::Waiting));
    // Resent every second (4 steps of 0.25 s), decided after the last send's echo.
    h.run_steps(12);
    let send_cal = h
        .state()
        .bridge()
        .status()
        .live
        .expect("live")
        .send_cal
        .expect("status");
    let SendCalState::NotConfirmed(reason) = &send_cal.state else {
        panic!("{:?}", send_cal.state);
    };
    assert!(reason.contains("hard iron x"), "{reason}");
    assert_eq!(send_cal.sends, SEND_CAL_MAX_SENDS);
    h.get_by_label(&format!(
        "{SEND_CAL_RESULT_PREFIX}{}",
        send_cal.state.label()
    ));
}

#[test]
fn the_connect_menu_opens_the_connect_your_board_window() {
    use imulab_app::live::ui::CONNECT_HELP_LABEL;
    let mut h = harness(ImulabApp::new_for_tests());
    h.get_by_label(CONNECT_MENU_LABEL).click();
    h.run_steps(2);
    // The baud rate is in its value box alone: the list of common rates beside it has no
    // text of its own.
    assert_eq!(h.query_all_by_label("115200").count(), 0);
    h.get_by_label(CONNECT_HELP_LABEL).click();
    h.run_steps(3);
    h.get_by_label("Connect your board");
    h.get_by_label_contains("Raw:8192,0,-8192,16,-32,160,100,-250,400");
    h.get_by_label_contains("docs/connect.md");
}
