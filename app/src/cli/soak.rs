//! `imulab soak` (hidden): the simulated device through a live session for many minutes of
//! simulated time, sped up, checking memory and buffer lengths every simulated minute (see
//! [`crate::live::soak`]).

use crate::live::soak::{SoakOptions, run_session};

/// `imulab soak`'s arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakArgs {
    /// Simulated minutes.
    pub minutes: f64,
    /// The simulated device's rate, Hz.
    pub rate_hz: f64,
    /// Simulated time per frame, milliseconds.
    pub frame_ms: f64,
    /// Record from the start.
    pub record: bool,
    /// Filters, primary first (empty: the app's default filter).
    pub filters: Vec<String>,
    /// The filter plots' window read every frame, seconds.
    pub window_secs: f64,
}

/// Run the soak, its report on stdout; an error when a check failed.
pub fn run(args: SoakArgs) -> Result<(), String> {
    let defaults = SoakOptions::default();
    let options = SoakOptions {
        minutes: args.minutes,
        rate_hz: args.rate_hz,
        frame_secs: args.frame_ms / 1000.0,
        record: args.record,
        filters: if args.filters.is_empty() {
            defaults.filters
        } else {
            args.filters
        },
        window_secs: args.window_secs,
    };
    if run_session(&options, &mut std::io::stdout()) {
        Ok(())
    } else {
        Err("soak: a check failed (see above)".to_owned())
    }
}
