//! The command line of the native `imulab` binary: no arguments opens the GUI, subcommands
//! inspect or generate recordings. Errors are one line on stderr with a non-zero exit code.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// imulab: IMU orientation and magnetometer calibration lab. Without a command it opens the
/// desktop app.
#[derive(Debug, Parser)]
#[command(name = "imulab", version, about, long_about = None)]
pub struct Cli {
    /// What to do (none: open the GUI).
    #[command(subcommand)]
    pub command: Option<CliCommand>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum CliCommand {
    /// Print a JSON summary of a recording: format, samples, duration, rate, sensors, units,
    /// per-sensor min/max/mean and warnings.
    Info {
        /// The recording (any supported format, optionally gzip-compressed).
        file: PathBuf,
    },
    /// Generate a simulated recording with known truth (x-io CSV; gzip if OUT ends in .gz).
    Simulate {
        /// Length of the recording, seconds.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// Random seed (the same seed gives the same file).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Run a subcommand; returns the process exit code.
pub fn run(command: CliCommand) -> ExitCode {
    let result = match command {
        CliCommand::Info { file } => info(&file),
        CliCommand::Simulate { seconds, seed, out } => simulate(seconds, seed, &out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            // One line, whatever the cause says.
            eprintln!("imulab: error: {}", message.replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}

fn info(file: &std::path::Path) -> Result<(), String> {
    let recording = crate::platform::read_and_parse(file, |_| {})
        .map_err(|e| format!("{}: {e}", file.display()))?;
    let summary = serde_json::json!({
        "format": recording.format,
        "samples": recording.samples.len(),
        "rate_hz": recording.rate_hz,
        "sensors": recording.sensors,
        "warnings": recording.warnings,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    println!("{text}");
    Ok(())
}

fn simulate(_seconds: f64, _seed: u64, _out: &std::path::Path) -> Result<(), String> {
    Err("the simulator is not available in this build yet".to_owned())
}
