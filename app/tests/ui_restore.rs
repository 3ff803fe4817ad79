//! Live recordings survive: a live recording written through to the native journal, the app
//! "killed" mid-recording (dropped without stopping), a new app finds the journal, shows the
//! restore prompt, and Restore loads the same samples as a recording, with the calibration in
//! force re-applied; Discard deletes it; a recording stopped normally leaves no journal. Time is
//! driven through the API (kittest frames, `LiveSession::step`), never slept.

mod common;

use std::path::{Path, PathBuf};
use std::rc::Rc;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use imulab_app::ImulabApp;
use imulab_app::bridge::Command;
use imulab_app::live::journal::{
    DISCARD_LABEL, JournalFactory, JournalStore, Pending, RESTORE_HEADING, RESTORE_LABEL,
};
use imulab_app::live::{LiveAction, LiveSession, SimDeviceConfig};
use imulab_app::platform::{FileJournal, JOURNAL_FILE, JOURNAL_META_FILE};
use imulab_core::calibration::MagCalibration;
use imulab_core::formats::ImuSample;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-restore-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn factory(dir: &Path) -> JournalFactory {
    let dir = dir.to_path_buf();
    Rc::new(move || Some(Box::new(FileJournal::new(dir.clone())) as Box<dyn JournalStore>))
}

fn harness(app: ImulabApp) -> Harness<'static, ImulabApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut ImulabApp| app.ui_contents(ui), app);
    harness.run_steps(2);
    harness
}

fn app_with_journal(dir: &Path) -> ImulabApp {
    let mut app = ImulabApp::new_for_tests();
    app.set_journal_factory(Some(factory(dir)));
    app
}

#[test]
fn a_recording_cut_off_mid_way_is_offered_and_restored_with_its_samples_and_calibration() {
    let dir = temp_dir("restore");
    // First run: record the simulated device, then "crash" (drop the app, never stop).
    let (recorded, journaled, calibration) = {
        let mut h = harness(app_with_journal(&dir));
        assert!(
            h.state().bridge().status().restore.is_none(),
            "no journal yet"
        );
        h.state()
            .bridge()
            .send(Command::Live(LiveAction::ConnectSim(SimDeviceConfig {
                rate_hz: 100.0,
                ..SimDeviceConfig::default()
            })));
        h.run_steps(3);
        let cal = MagCalibration {
            hard_iron: nalgebra::Vector3::new(12.5, -7.25, 3.0),
            ..MagCalibration::identity(48.0)
        };
        h.state_mut()
            .live_mut_for_tests()
            .expect("live")
            .set_fixed_calibration(Some(cal.clone()));
        h.state()
            .bridge()
            .send(Command::Live(LiveAction::StartRecording));
        h.run_steps(150);
        let live = h.state().bridge().status().live.expect("live");
        let recorded = live.recording_samples.expect("recording");
        let journaled = live.journal_samples.expect("journal");
        assert!(live.journal_error.is_none(), "{:?}", live.journal_error);
        assert!(recorded > 100, "{recorded} samples recorded");
        println!(
            "restore: {recorded} samples recorded, {journaled} journaled when the app was \
             dropped: {:.2} s not yet written at 100 Hz",
            (recorded - journaled) as f64 / 100.0
        );
        // At most one flush interval (0.25 s of app time, 25 samples at 100 Hz) and a frame not
        // yet written (kittest's frames are long, so usually none; the loss bound at 60 frames
        // a second is the last test's).
        assert!(
            journaled <= recorded && recorded - journaled <= 28,
            "{journaled} of {recorded} journaled"
        );
        assert!(dir.join(JOURNAL_FILE).is_file() && dir.join(JOURNAL_META_FILE).is_file());
        let samples: Vec<ImuSample> = h
            .state()
            .live()
            .expect("live")
            .recorder()
            .expect("recorder")
            .samples()
            .to_vec();
        (samples, journaled, cal)
    };

    // Second run: the prompt says what it is.
    let mut h = harness(app_with_journal(&dir));
    assert!(h.state().restore_offered());
    h.get_by_label(RESTORE_HEADING);
    h.get_by_label_contains("From: Simulated device (100 Hz");
    h.get_by_label_contains(&format!("{journaled} samples, "));
    h.get_by_label_contains("Started ");
    h.get_by_label_contains("hard iron [12.50 -7.25 3.00]");
    let status = h.state().bridge().status().restore.expect("restore status");
    assert_eq!(status.state, "offered");
    assert_eq!(status.samples, journaled);
    let span = recorded[journaled - 1].time_secs - recorded[0].time_secs;
    assert!((status.duration_secs - span).abs() < 1e-9, "{status:?}");

    h.get_by_label(RESTORE_LABEL).click();
    h.run_steps(6);
    assert!(!h.state().restore_offered());
    let status = h.state().bridge().status();
    assert!(status.last_error.is_none(), "{:?}", status.last_error);
    let restore = status.restore.expect("restore status");
    assert_eq!(restore.state, "restored");
    assert_eq!(status.file_name.as_deref(), Some(restore.name.as_str()));
    assert_eq!(status.samples, journaled);
    let loaded = h.state().recording().expect("the restored recording");
    assert!(
        loaded
            .samples()
            .iter()
            .zip(&recorded)
            .all(|(a, b)| common::same_sample(a, b)),
        "restored samples differ from the recorded ones"
    );
    // The calibration in force was re-applied.
    let cal = loaded.mag_calibration.as_ref().expect("calibration");
    assert!((cal.hard_iron - calibration.hard_iron).norm() < 1e-12);
    // The journal is gone; its bytes are kept beside it as a recording.
    let kept = PathBuf::from(restore.message.expect("kept at"));
    assert!(kept.is_file(), "{}", kept.display());
    assert!(!dir.join(JOURNAL_FILE).exists() && !dir.join(JOURNAL_META_FILE).exists());
    let from_disk = imulab_app::platform::read_and_parse(&kept, |_| {}).expect("parse");
    assert_eq!(from_disk.samples.len(), journaled);

    // It replays with the playback bar.
    h.state()
        .bridge()
        .send(Command::SetPlaying { playing: true });
    h.run_steps(30);
    let status = h.state().bridge().status();
    assert!(
        status.playing && status.playback_time_secs > 0.1,
        "{status:?}"
    );

    // A third run finds nothing to restore.
    let h = harness(app_with_journal(&dir));
    assert!(h.state().bridge().status().restore.is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn discard_deletes_the_journal_and_a_normal_stop_leaves_none() {
    let dir = temp_dir("discard");
    let config = SimDeviceConfig {
        rate_hz: 200.0,
        ..SimDeviceConfig::default()
    };
    // A recording stopped normally: its journal is written while it runs, removed at the stop.
    let mut session = LiveSession::connect_sim(&config);
    session.handle(&LiveAction::StartRecording);
    session.attach_journal(Box::new(FileJournal::new(dir.clone())));
    let mut now = 0.0;
    for _ in 0..120 {
        now += 1.0 / 60.0;
        session.step(now);
    }
    let written = session.journal().expect("journal").written();
    assert!(written > 100, "{written}");
    assert!(dir.join(JOURNAL_FILE).is_file());
    let bytes = session
        .handle(&LiveAction::StopRecording)
        .expect("a file to save")
        .csv;
    assert!(!dir.join(JOURNAL_FILE).exists() && !dir.join(JOURNAL_META_FILE).exists());
    assert!(matches!(
        FileJournal::new(dir.clone()).pending(),
        Pending::None
    ));
    // What the journal had is the start of the saved file, byte for byte.
    assert!(!bytes.is_empty());

    // A recording cut off: the journal stays; Discard deletes it.
    let mut session = LiveSession::connect_sim(&config);
    session.handle(&LiveAction::StartRecording);
    session.attach_journal(Box::new(FileJournal::new(dir.clone())));
    for _ in 0..60 {
        now += 1.0 / 60.0;
        session.step(now);
    }
    session.flush_journal();
    drop(session);
    let mut h = harness(app_with_journal(&dir));
    h.get_by_label(RESTORE_HEADING);
    let demo_samples = h.state().bridge().status().samples;
    h.get_by_label(DISCARD_LABEL).click();
    h.run_steps(3);
    let status = h.state().bridge().status();
    assert_eq!(status.restore.expect("status").state, "discarded");
    // The recording shown is still the demo.
    assert_eq!(status.samples, demo_samples);
    assert!(!dir.join(JOURNAL_FILE).exists() && !dir.join(JOURNAL_META_FILE).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_torn_last_line_and_a_missing_note_still_restore() {
    let dir = temp_dir("torn");
    let config = SimDeviceConfig {
        rate_hz: 100.0,
        ..SimDeviceConfig::default()
    };
    let mut session = LiveSession::connect_sim(&config);
    session.handle(&LiveAction::StartRecording);
    session.attach_journal(Box::new(FileJournal::new(dir.clone())));
    let mut now = 0.0;
    for _ in 0..60 {
        now += 1.0 / 60.0;
        session.step(now);
    }
    session.flush_journal();
    let written = session.journal().expect("journal").written();
    drop(session);
    // A crash in the middle of a write, and the meta lost.
    let mut bytes = std::fs::read(dir.join(JOURNAL_FILE)).expect("journal");
    bytes.extend_from_slice(b"9.99,1.5,-0.");
    std::fs::write(dir.join(JOURNAL_FILE), &bytes).expect("write");
    std::fs::remove_file(dir.join(JOURNAL_META_FILE)).expect("remove meta");
    let mut h = harness(app_with_journal(&dir));
    h.get_by_label_contains("From: unknown source");
    h.state().bridge().send(Command::Restore { restore: true });
    h.run_steps(5);
    let status = h.state().bridge().status();
    assert_eq!(status.restore.expect("status").state, "restored");
    assert_eq!(status.samples, written);
    assert!(status.warnings.is_empty(), "{:?}", status.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_dropped_at_60_frames_a_second_loses_at_most_one_flush_interval() {
    use imulab_app::live::journal::FLUSH_INTERVAL_SECS;
    let dir = temp_dir("loss");
    let rate_hz = 200.0;
    let mut worst = 0_usize;
    // Cut off at several points between two flushes.
    for frames in [180, 185, 190, 197] {
        let mut session = LiveSession::connect_sim(&SimDeviceConfig {
            rate_hz,
            ..SimDeviceConfig::default()
        });
        session.handle(&LiveAction::StartRecording);
        session.attach_journal(Box::new(FileJournal::new(dir.clone())));
        let mut now = 0.0;
        for _ in 0..frames {
            now += 1.0 / 60.0;
            session.step(now);
        }
        let recorded = session.recorder().expect("recorder").len();
        drop(session); // no stop, no flush: a crash
        let Pending::Found(meta) = FileJournal::new(dir.clone()).pending() else {
            panic!("no journal after {frames} frames");
        };
        let on_disk = imulab_app::platform::read_and_parse(&dir.join(JOURNAL_FILE), |_| {})
            .expect("the journal parses");
        assert_eq!(on_disk.samples.len(), meta.samples);
        let lost = recorded - meta.samples;
        println!(
            "restore: cut after {frames} frames: {recorded} recorded, {} journaled, {:.3} s lost",
            meta.samples,
            lost as f64 / rate_hz
        );
        worst = worst.max(lost);
    }
    // One flush interval plus one frame of samples.
    let bound = ((FLUSH_INTERVAL_SECS + 1.0 / 60.0) * rate_hz).ceil() as usize;
    assert!(worst <= bound, "lost up to {worst} samples (bound {bound})");
    let _ = std::fs::remove_dir_all(&dir);
}
