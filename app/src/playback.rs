//! Playback state: the position in the recording, play/pause, speed and looping.
//!
//! Times are seconds from the first sample of the recording (`time_secs` of the recording minus
//! its start), so a recording whose clock starts at 1234.5 s still plays from 0.
//!
//! While a live source is shown it replaces the recording in the playback bar and the
//! Recording panel ([`LiveShown`]); the recording holds still meanwhile and comes back where it
//! was when live mode is left.

/// Where playback is and how it advances.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Playback {
    /// Position, seconds from the start of the recording.
    pub time_secs: f64,
    /// Whether playback advances with the wall clock.
    pub playing: bool,
    /// Speed factor (1.0 = real time), within [`Playback::MIN_SPEED`]..=[`Playback::MAX_SPEED`].
    pub speed: f64,
    /// Jump back to the start at the end instead of stopping.
    pub looping: bool,
    /// The live source shown instead of the recording (not persisted): while set, playback
    /// holds still and the bar shows the source.
    #[serde(skip)]
    pub live: Option<LiveShown>,
    /// The latest notice for the user, shown above the bar for [`Notice::SHOWN_SECS`] (not
    /// persisted): where a saved file went, or why it was not saved.
    #[serde(skip)]
    pub notice: Option<Notice>,
}

/// A short message above the playback bar: where a saved file went, or why it failed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Notice {
    /// The message (`Saved to /home/me/imulab-live-1.csv`, `Downloaded as imulab-live-1.csv`).
    pub text: String,
    /// Whether it reports a failure (drawn in the error colour).
    pub failed: bool,
    /// The app's clock (egui's input time, seconds) when it was posted.
    pub posted_at_secs: f64,
}

impl Notice {
    /// Seconds a notice stays on screen.
    pub const SHOWN_SECS: f64 = 8.0;
}

/// A live source as the panels that show it instead of the recording see it: the playback
/// bar and the Recording panel. The app refreshes it every frame while live.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveShown {
    /// The source's name (`Simulated device (100 Hz, MotionCal Raw:)`).
    pub source: String,
    /// Whether bytes are flowing (connecting or streaming); `false` once disconnected.
    pub connected: bool,
    /// Where the source is (`streaming`, `disconnected: device unplugged`).
    pub state: String,
    /// Samples received since connecting.
    pub samples: u64,
    /// Measured arrival rate, Hz.
    pub rate_hz: Option<f64>,
    /// The detected line format (`None` while detecting).
    pub format: Option<imulab_core::formats::FormatKind>,
    /// Samples of the running recording (`None`: not recording).
    pub recording_samples: Option<usize>,
    /// Orientations the device reported itself since connecting.
    pub device_orientations: u64,
}

impl LiveShown {
    /// The id under which the app leaves it in egui's memory for the Recording panel.
    pub fn id() -> egui::Id {
        egui::Id::unique("imulab_live_shown")
    }

    /// The live source shown this frame, if any (what the app left in `ctx`'s memory).
    pub fn load(ctx: &egui::Context) -> Option<Self> {
        ctx.data(|d| d.get_temp::<Self>(Self::id()))
    }

    /// Leave `shown` (or nothing) in `ctx`'s memory for this and the next frames.
    pub fn store(ctx: &egui::Context, shown: Option<&Self>) {
        ctx.data_mut(|d| match shown {
            Some(s) => {
                d.insert_temp(Self::id(), s.clone());
            }
            None => d.remove::<Self>(Self::id()),
        });
    }
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            time_secs: 0.0,
            playing: true,
            speed: 1.0,
            looping: true,
            live: None,
            notice: None,
        }
    }
}

impl Playback {
    /// Slowest speed the UI offers.
    pub const MIN_SPEED: f64 = 0.1;
    /// Fastest speed the UI offers.
    pub const MAX_SPEED: f64 = 10.0;

    /// Advance by `dt_secs` of wall-clock time in a recording lasting `duration_secs`; holds still while a live source is shown.
    pub fn advance(&mut self, dt_secs: f64, duration_secs: f64) {
        if !self.playing || self.live.is_some() || !dt_secs.is_finite() || dt_secs <= 0.0 {
            return;
        }
        if duration_secs <= 0.0 {
            self.time_secs = 0.0;
            return;
        }
        self.time_secs += dt_secs * self.speed;
        if self.time_secs >= duration_secs {
            if self.looping {
                self.time_secs %= duration_secs;
            } else {
                self.time_secs = duration_secs;
                self.playing = false;
            }
        }
    }

    /// Jump to `time_secs`, clamped to the recording.
    pub fn seek(&mut self, time_secs: f64, duration_secs: f64) {
        self.time_secs = if time_secs.is_finite() {
            time_secs.clamp(0.0, duration_secs.max(0.0))
        } else {
            0.0
        };
    }

    /// Toggle play/pause; playing from the very end restarts at the beginning.
    pub fn toggle(&mut self, duration_secs: f64) {
        if !self.playing && self.time_secs >= duration_secs {
            self.time_secs = 0.0;
        }
        self.playing = !self.playing;
    }

    /// Set the speed, clamped to the supported range (non-finite values are ignored).
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(Self::MIN_SPEED, Self::MAX_SPEED);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Playback;

    #[test]
    fn advances_scaled_by_speed_and_loops() {
        let mut p = Playback {
            speed: 2.0,
            ..Playback::default()
        };
        p.advance(1.0, 10.0);
        assert!((p.time_secs - 2.0).abs() < 1e-12);
        p.advance(4.5, 10.0);
        assert!((p.time_secs - 1.0).abs() < 1e-9, "{}", p.time_secs);
        assert!(p.playing);
    }

    #[test]
    fn stops_at_the_end_without_loop_and_restarts_on_play() {
        let mut p = Playback {
            looping: false,
            ..Playback::default()
        };
        p.advance(20.0, 10.0);
        assert!(!p.playing);
        assert!((p.time_secs - 10.0).abs() < 1e-12);
        p.toggle(10.0);
        assert!(p.playing);
        assert!(p.time_secs.abs() < 1e-12);
    }

    #[test]
    fn seek_and_speed_are_clamped() {
        let mut p = Playback::default();
        p.seek(-3.0, 10.0);
        assert!(p.time_secs.abs() < 1e-12);
        p.seek(f64::NAN, 10.0);
        assert!(p.time_secs.abs() < 1e-12);
        p.seek(30.0, 10.0);
        assert!((p.time_secs - 10.0).abs() < 1e-12);
        p.set_speed(100.0);
        assert!((p.speed - Playback::MAX_SPEED).abs() < 1e-12);
        p.set_speed(0.0);
        assert!((p.speed - Playback::MIN_SPEED).abs() < 1e-12);
    }
}
