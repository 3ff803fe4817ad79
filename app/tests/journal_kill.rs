//! Live recordings survive a real `kill -9`: a child `imulab journal-record` (the hidden
//! subcommand: the simulated device through a live session recording with the native journal,
//! a frame every 1/60 s on the wall clock, as the app runs it) is killed with SIGKILL in the
//! middle of a recording; the restore path of the next start (the native store's `pending`,
//! `start_load`/`poll_load`, [`journal_bytes`] dropping a torn line, the app's
//! [`ChunkedLoad`]) must give back the recording up to at most 1 s before the kill.
//!
//! "The kill" is the child's own last printed frame (its recorder's sample count and last
//! sample time, printed and flushed every frame before it sleeps): the loss is that time minus
//! the last restored sample's. The restored samples are checked against an independent run of
//! the same simulated device in this process (a simulated clock), sample for sample.

mod common;

use std::io::{BufRead as _, BufReader};
use std::os::unix::process::ExitStatusExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use imulab_app::live::journal::{FLUSH_INTERVAL_SECS, JournalStore as _, Pending, journal_bytes};
use imulab_app::live::{LiveAction, LiveSession, SimDeviceConfig};
use imulab_app::loader::{ChunkedLoad, Outcome};
use imulab_app::platform::FileJournal;
use imulab_core::formats::ImuSample;

const RATE_HZ: f64 = 200.0;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-kill-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// One printed frame of the child.
#[derive(Clone, Copy, Debug, Default)]
struct Frame {
    recorded: usize,
    last_secs: f64,
    journaled: usize,
}

fn parse_frame(line: &str) -> Option<Frame> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let value = |key: &str| {
        let i = words.iter().position(|w| *w == key)?;
        words.get(i + 1).copied()
    };
    if words.first() != Some(&"frame") {
        return None;
    }
    Some(Frame {
        recorded: value("recorded")?.parse().ok()?,
        last_secs: value("last_secs")?.parse().ok()?,
        journaled: value("journaled")?.parse().ok()?,
    })
}

/// Run the child until its recording reaches `kill_at_secs`, SIGKILL it, read what it printed
/// up to its death; returns its last frame.
fn record_and_kill(dir: &Path, kill_at_secs: f64) -> Frame {
    let mut child = Command::new(env!("CARGO_BIN_EXE_imulab"))
        .args([
            "journal-record",
            "--seconds",
            "30",
            "--rate-hz",
            &RATE_HZ.to_string(),
        ])
        .env("IMULAB_JOURNAL_DIR", dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("imulab journal-record runs");
    let stdout = child.stdout.take().expect("piped");
    let mut last = None;
    let mut killed = false;
    for line in BufReader::new(stdout).lines() {
        let Ok(line) = line else { break };
        let Some(frame) = parse_frame(&line) else {
            continue;
        };
        last = Some(frame);
        if !killed && frame.last_secs >= kill_at_secs {
            // std's kill is SIGKILL on Unix: no handler, no flush, no exit path runs.
            child.kill().expect("SIGKILL");
            killed = true;
        }
        // After the kill, the frames still in the pipe: the child's state at its death.
    }
    let status = child.wait().expect("wait");
    assert_eq!(status.signal(), Some(9), "killed by SIGKILL: {status:?}");
    last.expect("the child printed frames")
}

/// What the next start restores from `dir` (the app's path, without the UI).
fn restore(dir: &Path) -> (imulab_app::live::journal::JournalMeta, Vec<ImuSample>) {
    let mut store = FileJournal::new(dir.to_path_buf());
    let Pending::Found(meta) = store.pending() else {
        panic!("no journal found after the kill");
    };
    store.start_load();
    let bytes = store
        .poll_load()
        .expect("the native store reads at once")
        .expect("journal readable");
    let outcome = ChunkedLoad::new(meta.restored_name(), journal_bytes(bytes)).run_to_end();
    let Outcome::Recording { recording, .. } = outcome else {
        panic!("the journal did not load as a recording");
    };
    (*meta, recording.samples)
}

/// The same simulated device recorded in this process on a simulated clock: the truth.
fn truth(samples: usize) -> Vec<ImuSample> {
    let config = SimDeviceConfig {
        rate_hz: RATE_HZ,
        ..SimDeviceConfig::default()
    };
    let mut session = LiveSession::connect_sim(&config);
    session.handle(&LiveAction::StartRecording);
    let mut now = 0.0;
    while session
        .recorder()
        .map_or(0, imulab_app::live::Recorder::len)
        < samples
        && now < 60.0
    {
        session.step(now);
        now += 1.0 / 60.0;
    }
    session.recorder().expect("recording").samples().to_vec()
}

#[test]
fn a_recording_survives_kill_9_losing_at_most_a_second() {
    // Three kills at different phases of the 0.25-s flush.
    let kills = [0.7, 0.93, 1.16];
    let mut results = Vec::new();
    for (k, kill_at) in kills.into_iter().enumerate() {
        let dir = temp_dir(&k.to_string());
        let at_kill = record_and_kill(&dir, kill_at);
        let (meta, restored) = restore(&dir);
        let last_restored = restored.last().map_or(f64::NAN, |s| s.time_secs);
        let lost_secs = at_kill.last_secs - last_restored;
        println!(
            "kill -9 at {:.3} s of recording ({} samples): restored {} samples to {last_restored:.3} s \
             (meta {} samples); lost {lost_secs:.3} s ({} samples); the child had journaled {}",
            at_kill.last_secs,
            at_kill.recorded,
            restored.len(),
            meta.samples,
            at_kill.recorded.saturating_sub(restored.len()),
            at_kill.journaled,
        );
        // Everything the child had reported journaled is there, and what the meta counts (the
        // bytes are written before the meta: a kill between the two leaves more rows).
        assert!(
            restored.len() >= at_kill.journaled,
            "{} < {}",
            restored.len(),
            at_kill.journaled
        );
        assert!(restored.len() >= meta.samples);
        assert!(restored.len() <= at_kill.recorded);
        assert!(
            lost_secs.is_finite() && (0.0..=1.0).contains(&lost_secs),
            "lost {lost_secs} s"
        );
        // The restored samples are the device's, in order, none changed.
        let want = truth(restored.len());
        assert!(want.len() >= restored.len());
        for (i, (got, want)) in restored.iter().zip(&want).enumerate() {
            assert!(
                common::same_sample(got, want),
                "sample {i}: {got:?} vs {want:?}"
            );
        }
        results.push(lost_secs);
        let _ = std::fs::remove_dir_all(&dir);
    }
    // The bound the journal is built for (a flush every 0.25 s of app time, plus a frame), on
    // a machine that may stall the child: reported, asserted only at the 1-s bound above.
    let worst = results.iter().copied().fold(0.0_f64, f64::max);
    println!("kill -9: worst loss {worst:.3} s (flush interval {FLUSH_INTERVAL_SECS} s)");
}
