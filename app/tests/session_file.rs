//! Session files: save what is shown (samples, calibration in force, playback position,
//! settings), reopen it in a fresh app, and find it as it was.

mod common;

use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::saved_session::{
    SAVED_SESSION_LINE_PREFIX, SAVED_SESSION_SUFFIX, SIDECAR_KIND_SESSION, SavedSessionSniffer,
    Sidecar, parse_saved_session_line, sidecar_name,
};
use imulab_app::settings::Mode;
use imulab_core::calibration::{CalibrateOptions, calibrate};

fn harness(app: ImulabApp) -> egui_kittest::Harness<'static, ImulabApp> {
    common::harness(app, egui::vec2(1280.0, 800.0))
}

/// Run frames until the loaded recording's orientation is computed.
fn settle(h: &mut egui_kittest::Harness<'static, ImulabApp>) {
    for _ in 0..400 {
        h.run_steps(1);
        if h.state()
            .recording()
            .is_some_and(|s| s.orientation.is_done())
            && h.state().bridge().status().loading_progress.is_none()
        {
            return;
        }
    }
    panic!("the recording did not finish loading");
}

#[test]
fn a_saved_session_reopens_with_its_calibration_position_and_settings() {
    let mut app = ImulabApp::new_for_tests();
    app.load_demo();
    // The calibration core fits on the demo (known sim truth is checked elsewhere; here only
    // that the same calibration comes back).
    let samples = app.recording().expect("demo").samples().to_vec();
    let mag: Vec<_> = samples.iter().filter_map(|s| s.mag_ut).collect();
    let report = calibrate(&mag, None, &CalibrateOptions::default()).expect("fit");
    app.set_mag_calibration(Some(report.calibration.clone()));
    let mut h = harness(app);
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: false });
    h.state().bridge().send(Command::Seek { time_secs: 7.25 });
    h.state().bridge().send(Command::SetSpeed { speed: 2.5 });
    h.state().bridge().send(Command::SetMode {
        name: "Calibrate".to_owned(),
    });
    h.run_steps(3);
    settle(&mut h);
    let saved_time = h.state().playback().time_secs;
    assert!((saved_time - 7.25).abs() < 1e-9, "{saved_time}");
    // The top bar offers it.
    h.get_by_label(imulab_app::panels::top_bar::SAVE_SESSION_LABEL);
    let files = h.state().saved_session_file().expect("a session to save");
    let file_name = files.file_name.clone();
    assert!(file_name.ends_with(SAVED_SESSION_SUFFIX), "{file_name}");
    // A plain CSV, the header on line 1; the session is in the sidecar.
    assert!(files.csv.starts_with(b"Time (s),"));
    let sidecar_json = files.sidecar_json(&file_name);
    let sidecar = Sidecar::from_json(sidecar_json.as_bytes()).expect("sidecar");
    assert_eq!(sidecar.kind, SIDECAR_KIND_SESSION);
    assert_eq!(sidecar.samples, samples.len());
    let saved_settings = h.state().settings().clone();
    assert_eq!(saved_settings.mode, Mode::Calibrate);

    // A fresh app opens the two files as if they were dropped on the window together (the
    // sidecar first here: it waits for its recording). Then the same session in the older
    // form, the JSON on a first `# imulab session` line, which still opens.
    let meta = sidecar.session.clone().expect("the session");
    let old_form = format!(
        "{SAVED_SESSION_LINE_PREFIX}{}\n{}",
        serde_json::to_string(&meta).expect("json"),
        String::from_utf8_lossy(&files.csv)
    );
    for old in [false, true] {
        let mut fresh = ImulabApp::new_for_tests();
        if old {
            fresh.load_bytes(file_name.clone(), old_form.clone().into_bytes());
        } else {
            fresh.load_bytes(sidecar_name(&file_name), sidecar_json.clone().into_bytes());
            fresh.load_bytes(file_name.clone(), files.csv.clone());
        }
        let mut h2 = harness(fresh);
        settle(&mut h2);
        let app2 = h2.state();
        let loaded = app2.recording().expect("the saved session's recording");
        assert_eq!(loaded.samples().len(), samples.len());
        assert_eq!(
            loaded.name,
            imulab_app::demo::DEMO_NAME,
            "the recording's own name"
        );
        for (a, b) in loaded.samples().iter().zip(&samples) {
            assert!((a.time_secs - b.time_secs).abs() < 1e-12);
            let (ma, mb) = (a.mag_ut.expect("mag"), b.mag_ut.expect("mag"));
            assert!((ma - mb).norm() < 1e-9, "raw magnetometer columns kept");
        }
        let cal = loaded
            .mag_calibration
            .as_ref()
            .expect("the calibration in force");
        let want = &report.calibration;
        assert_eq!(cal.model, want.model);
        assert!((cal.hard_iron - want.hard_iron).norm() < 1e-12);
        assert!((cal.soft_iron - want.soft_iron).norm() < 1e-12);
        assert!((cal.field_strength - want.field_strength).abs() < 1e-12);
        assert!(
            (app2.playback().time_secs - saved_time).abs() < 1e-9,
            "{} {}",
            app2.playback().time_secs,
            app2.playback().playing
        );
        assert!((app2.playback().speed - 2.5).abs() < 1e-12);
        assert_eq!(app2.settings().mode, Mode::Calibrate);
        // The same settings (panel widths follow the layout's content, the speed is checked above).
        let comparable = |s: &imulab_app::settings::Settings| imulab_app::settings::Settings {
            readouts_width: 0.0,
            right_width: 0.0,
            plots_height: 0.0,
            playback_speed: 0.0,
            ..s.clone()
        };
        assert_eq!(comparable(app2.settings()), comparable(&saved_settings));
        assert!(app2.error().is_none(), "{:?}", app2.error());
        // The orientation was recomputed with the calibration: the same as the saving app's.
        let q1 = h.state().current_earth_from_body();
        let q2 = app2.current_earth_from_body();
        assert!(q1.angle_to(&q2) < 1e-9, "{}", q1.angle_to(&q2));
    }
}

#[test]
fn a_plain_recording_is_not_a_session_and_a_broken_session_line_still_loads_the_samples() {
    let mut sniffer = SavedSessionSniffer::default();
    sniffer.feed(b"Time (s),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n");
    assert!(sniffer.finish().is_none());

    // Fed a byte at a time, the line is still found (and its error named).
    let text = format!("{SAVED_SESSION_LINE_PREFIX}{{\"imulab_session\": 1, \"oops\"\n1,2,3\n");
    let mut sniffer = SavedSessionSniffer::default();
    for b in text.as_bytes() {
        sniffer.feed(std::slice::from_ref(b));
    }
    let err = sniffer
        .finish()
        .expect("a session line")
        .expect_err("malformed");
    assert!(err.contains("malformed"), "{err}");

    let newer = format!(
        "{SAVED_SESSION_LINE_PREFIX}{{\"imulab_session\": 99, \"recording_name\": \"x\", \
         \"playback_time_secs\": 0, \"calibration\": null, \"settings\": {{}}}}"
    );
    let err = parse_saved_session_line(newer.as_bytes()).expect_err("too new");
    assert!(err.contains("newer"), "{err}");

    // The app loads the samples of a file whose session line is broken, and says why the
    // rest did not load.
    let csv = format!(
        "{SAVED_SESSION_LINE_PREFIX}{{not json Raw: 1,2,3\n{}",
        "Time (s),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n\
         0.00,10,20,30\n0.01,11,21,31\n0.02,12,22,32\n"
    );
    let mut app = ImulabApp::new_for_tests();
    app.load_bytes("broken.imulab.csv".to_owned(), csv.into_bytes());
    let mut h = harness(app);
    settle(&mut h);
    let loaded = h.state().recording().expect("samples loaded");
    assert_eq!(loaded.samples().len(), 3);
    let error = h.state().error().expect("a message about the session line");
    assert!(error.contains("session"), "{error}");
}
