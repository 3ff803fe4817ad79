//! `imulab journal-record` (hidden): a live recording of the simulated device in real time
//! with the app's write-through journal, for the test that kills it mid-recording.

use std::time::{Duration, Instant};

use super::common::write_stdout;
use crate::live;

/// Time between two frames of [`run`], as the app's 60 frames a second.
const JOURNAL_FRAME: Duration = Duration::from_micros(16_667);

/// `imulab journal-record` (hidden, for the journal kill test): the simulated device at
/// `rate_hz` through a [`live::LiveSession`] recording with the native journal
/// ([`crate::platform::FileJournal`] in [`crate::platform::journal_dir`]) as the app runs it,
/// one [`live::LiveSession::step`] a frame on a wall clock. Each frame prints
/// `frame N wall_secs T recorded N last_secs T journaled N` (the recorder's samples and the
/// time of its last, the samples in the journal), flushed, so the parent sees the state up to
/// the moment it kills the process. After `seconds` it flushes the journal and exits without
/// stopping the recording: the journal stays, as after a crash.
///
/// # Errors
/// No data directory, a journal write that failed, `seconds` not finite and ≥ 0, stdout closed.
pub fn run(seconds: f64, rate_hz: f64) -> Result<(), String> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        return Err(format!(
            "--seconds must be a finite value >= 0, got {seconds}"
        ));
    }
    let dir = crate::platform::journal_dir()
        .ok_or_else(|| "no data directory for the journal: set IMULAB_JOURNAL_DIR".to_owned())?;
    let config = live::SimDeviceConfig {
        rate_hz,
        ..live::SimDeviceConfig::default()
    };
    let mut live_session = live::LiveSession::connect_sim(&config);
    live_session.handle(&live::LiveAction::StartRecording);
    live_session.attach_journal(Box::new(crate::platform::FileJournal::new(dir.clone())));
    write_stdout(&format!("journal {}", dir.display()))?;
    let start = Instant::now();
    let mut frame: u64 = 0;
    loop {
        let now = start.elapsed().as_secs_f64();
        live_session.step(now);
        frame += 1;
        let (recorded, last_secs) = live_session.recorder().map_or((0, f64::NAN), |r| {
            (
                r.len(),
                r.samples().last().map_or(f64::NAN, |s| s.time_secs),
            )
        });
        let journaled = live_session
            .journal()
            .map_or(0, live::journal::Journal::written);
        write_stdout(&format!(
            "frame {frame} wall_secs {now:.4} recorded {recorded} last_secs {last_secs:.4} \
             journaled {journaled}"
        ))?;
        if let Some(e) = live_session
            .journal()
            .and_then(live::journal::Journal::error)
        {
            return Err(format!("journal: {e}"));
        }
        if now >= seconds {
            break;
        }
        std::thread::sleep(JOURNAL_FRAME);
    }
    live_session.flush_journal();
    Ok(())
}
