//! `imulab soak` (hidden): the simulated device through a live session for many minutes of
//! simulated time, sped up, checking memory and buffer lengths every simulated minute (see
//! [`crate::live::soak`]).

use crate::live::soak::{SoakOptions, run_session};

/// `imulab soak`'s arguments.
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct SoakArgs {
    /// Simulated minutes.
    #[arg(long, default_value_t = 60.0)]
    pub minutes: f64,
    /// The simulated device's rate, Hz (10-1000).
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Simulated time per frame, milliseconds (at most 500).
    #[arg(long, default_value_t = 1000.0 / 60.0)]
    pub frame_ms: f64,
    /// Record from the start.
    #[arg(long)]
    pub record: bool,
    /// Filters, primary first, comma-separated (default: the app's default filter).
    #[arg(long, value_delimiter = ',')]
    pub filters: Vec<String>,
    /// The filter plots' window read every frame, seconds (1-600).
    #[arg(long = "window", value_name = "WINDOW", default_value_t = 10.0)]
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
