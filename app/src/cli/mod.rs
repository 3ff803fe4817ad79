//! The command line of the native `imulab` binary: no arguments opens the GUI, subcommands
//! inspect or generate recordings. Errors are one line on stderr with a non-zero exit code.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

// One module per subcommand; they share `common` (standard output, read warnings, the serial
// pipeline) and `stream` (a recording read a chunk at a time), never each other's code
// (tests/tests/architecture.rs checks it).
pub mod calibrate;
pub mod calibrate_imu;
mod common;
pub mod convert;
pub mod field;
pub mod fuse;
pub mod info;
pub mod journal_record;
pub mod open;
pub mod ports;
pub mod record;
pub mod send_cal;
pub mod simulate;
pub mod soak;
pub mod stream;

pub use open::run_gui;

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
#[expect(
    clippy::doc_markdown,
    reason = "the doc comments below are clap's --help text: plain words, not Markdown"
)]
#[derive(Debug, Subcommand)]
pub enum CliCommand {
    /// Print a JSON summary of a recording: format, samples, duration, rate, sensors, units,
    /// per-sensor min/max/mean and warnings.
    Info {
        /// The recording (any supported format, optionally gzip-compressed).
        file: PathBuf,
    },
    /// Open the desktop app with this recording loaded.
    Open {
        /// The recording.
        file: PathBuf,
    },
    /// Convert one orientation to every representation, printed as one JSON object: the
    /// quaternion (scalar first), earth_from_body and body_from_earth, axis-angle, rotation
    /// vector, and the Euler angles of all 12 sequences, intrinsic and extrinsic, with their
    /// gimbal-lock flags. Give exactly one input. Intrinsic ZYX (a,b,c) means
    /// earth_from_body = Rz(a)·Ry(b)·Rx(c); extrinsic ZYX (a,b,c) means Rx(c)·Ry(b)·Rz(a).
    #[command(group(
        clap::ArgGroup::new("input")
            .required(true)
            .multiple(false)
            .args(["quat", "matrix", "euler", "axis_angle", "rotvec"])
    ))]
    Convert {
        /// Quaternion earth_from_body, Hamilton, scalar first (normalised, with a warning if it
        /// was not unit).
        #[arg(long, value_name = "W,X,Y,Z", allow_hyphen_values = true)]
        quat: Option<String>,
        /// Rotation matrix earth_from_body, row-major (must be a rotation within 1e-6).
        #[arg(long, value_name = "M11,M12,...,M33", allow_hyphen_values = true)]
        matrix: Option<String>,
        /// Euler angles in degrees, SEQ one of XYZ XZY YXZ YZX ZXY ZYX XYX XZX YXY YZY ZXZ ZYZ
        /// (intrinsic unless --extrinsic), e.g. ZYX:30,-10,5.
        #[arg(long, value_name = "SEQ:A1,A2,A3", allow_hyphen_values = true)]
        euler: Option<String>,
        /// With --euler: rotations about the fixed (earth) axes.
        #[arg(long, requires = "euler")]
        extrinsic: bool,
        /// Rotation axis (any length but zero) and angle in degrees.
        #[arg(long, value_name = "X,Y,Z,DEG", allow_hyphen_values = true)]
        axis_angle: Option<String>,
        /// Rotation vector (axis × angle), radians.
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        rotvec: Option<String>,
    },
    /// Calibrate the magnetometer of a recording or a headerless x,y,z dump:
    /// m_cal = soft_iron · (m_raw − hard_iron). Prints a summary (model and why, hard and soft
    /// iron, field strength, fit error, MotionCal coverage and Send Cal thresholds, inclination,
    /// uncertainty, warnings), the JSON object with --json, or an export with --export.
    /// Units are the file's: µT, or raw counts for a headerless dump.
    #[command(allow_negative_numbers = true)]
    Calibrate(calibrate::CalibrateArgs),
    /// Calibrate the gyroscope and accelerometer from one or several guided sessions of the
    /// same IMU (start 2 s still, then hold it still in 9 or more attitudes, turning it by hand
    /// about every axis between them): w_cal = T_g·K_g·(w_raw − b_g),
    /// a_cal = T_a·K_a·(a_raw − b_a). Prints a summary (bias, scale, misalignment with their
    /// standard deviations, the angle turned about each axis), the JSON object with --json, or
    /// an export with --export. Too few still attitudes or an axis not turned is an error
    /// with the reason.
    CalibrateImu {
        /// The recordings (any supported format, optionally gzip-compressed).
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
        /// Print one JSON object (gyro_bias_rad_per_s, gyro_matrix, accel_bias_g,
        /// accel_matrix, their standard deviations, the model) instead of the summary.
        #[arg(long)]
        json: bool,
        /// Export format: json, c-header or kalibr (Kalibr's imu.yaml). Written to --out, or to
        /// stdout.
        #[arg(long, value_name = "FORMAT")]
        export: Option<String>,
        /// The export's output file (`-` for stdout).
        #[arg(long, value_name = "FILE", requires = "export")]
        out: Option<PathBuf>,
    },
    /// List the serial ports (path and, for USB, VID:PID, product and manufacturer).
    Ports {
        /// Print a JSON array of {"path", "description"} instead.
        #[arg(long)]
        json: bool,
    },
    /// Record a serial device (MotionCal Raw:/Uni:, CSV, x-IMU3 … lines, auto-detected) to
    /// an x-io CSV file (header on line 1; seconds, deg/s, g, µT; magnetometer raw) and its
    /// sidecar OUT.json (source, format, rate). Lines that cannot be parsed are counted and
    /// quoted on stderr. Exits 1 (after writing what arrived) when the device goes away or stays
    /// silent for 10 s before the requested length.
    #[command(group(
        clap::ArgGroup::new("length").required(true).multiple(false).args(["seconds", "samples"])
    ))]
    Record(record::RecordArgs),
    /// Send a calibration to a device as MotionCal's 68-byte packet (Adafruit_Sensor_Calibration
    /// and PJRC sketches) and wait for its Cal1:/Cal2: echo. Values are rounded to the echo's
    /// decimals (3, soft iron 4); the packet is resent every 1 s until the echo confirms it or
    /// the timeout passes (at most 3 sends to a device that echoes other values). Exits 0 only
    /// when the echo matches within MotionCal's tolerance, 1 with the cause otherwise.
    SendCal(send_cal::SendCalArgs),
    /// Fuse a recording's gyroscope, accelerometer and magnetometer into orientations: writes
    /// CSV `Time (s),W,X,Y,Z`, one row per input sample, the quaternion earth_from_body
    /// (Hamilton, scalar first) in the chosen earth frame. A filter that needs a sensor the
    /// recording lacks is an error. --list describes every filter and its parameters.
    #[command(group(
        clap::ArgGroup::new("fuse_input").required(true).multiple(false).args(["file", "list"])
    ))]
    Fuse(fuse::FuseArgs),
    /// The Earth's magnetic field at a place and date from the World Magnetic Model
    /// (WMM2025): total, horizontal, north, east and down components (µT), inclination and
    /// declination (°), each with the model's uncertainty.
    #[command(allow_negative_numbers = true)]
    Field(field::FieldArgs),
    /// Generate a simulated recording with known truth (x-io CSV; gzip if OUT ends in .gz).
    #[command(allow_negative_numbers = true)]
    Simulate(simulate::SimulateArgs),
    /// Soak test: the simulated device through a live session for MINUTES of
    /// simulated time, sped up; memory and buffer lengths every simulated minute, exit 1 when a
    /// check fails. Figures in RELIABILITY.md.
    #[command(hide = true)]
    Soak(soak::SoakArgs),
    /// Journal test: record the simulated device in real time through a live
    /// session with the app's write-through journal on ($IMULAB_JOURNAL_DIR, else the app's
    /// data directory), a frame every 1/60 s, printing one line per frame (`frame N wall_secs
    /// T recorded N last_secs T journaled N`) so that a test can kill it (SIGKILL) and compare
    /// what the journal kept. After SECONDS it flushes and exits, leaving the journal behind
    /// as a crash would.
    #[command(hide = true)]
    JournalRecord {
        /// Wall-clock seconds to record.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// The simulated device's rate, Hz (10-1000).
        #[arg(long, default_value_t = 200.0)]
        rate_hz: f64,
    },
}

/// Parse the process arguments. `--help` and `--version` print and return `Err(success)`; a
/// usage error prints one line to stderr and returns `Err(failure)` (exit code 2, as clap).
pub fn parse_args() -> Result<Cli, ExitCode> {
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp
            | clap::error::ErrorKind::DisplayVersion
            | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                // Printing help can only fail on a closed stdout; nothing to report then.
                let _ = e.print();
                Err(ExitCode::SUCCESS)
            }
            _ => {
                // clap's message without its usage block, on one line.
                let text = e.to_string();
                let cause: Vec<&str> = text
                    .lines()
                    .take_while(|l| !l.starts_with("Usage:"))
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
                    .collect();
                let cause = cause.join(" ");
                let cause = cause.strip_prefix("error: ").unwrap_or(&cause);
                eprintln!("imulab: error: {cause} (see imulab --help)");
                Err(ExitCode::from(2))
            }
        },
    }
}

/// Run a subcommand; returns the process exit code.
pub fn run(command: CliCommand) -> ExitCode {
    let result = match command {
        CliCommand::Info { file } => info::run(&file),
        CliCommand::Open { file } => open::run(file),
        CliCommand::Convert {
            quat,
            matrix,
            euler,
            extrinsic,
            axis_angle,
            rotvec,
        } => {
            use convert::ConvertInput;
            let input = quat
                .map(ConvertInput::Quat)
                .or(matrix.map(ConvertInput::Matrix))
                .or(euler.map(|text| ConvertInput::Euler { text, extrinsic }))
                .or(axis_angle.map(ConvertInput::AxisAngle))
                .or(rotvec.map(ConvertInput::RotationVector));
            input
                .ok_or_else(|| {
                    "give one of --quat, --matrix, --euler, --axis-angle, --rotvec".to_owned()
                })
                .and_then(|input| convert::run(&input))
        }
        CliCommand::Calibrate(args) => calibrate::run(&args),
        CliCommand::CalibrateImu {
            files,
            json,
            export,
            out,
        } => calibrate_imu::run(&calibrate_imu::CalibrateImuArgs {
            files,
            json,
            export,
            out,
        }),
        CliCommand::Field(args) => field::run(&args),
        CliCommand::Simulate(args) => simulate::run(&args),
        CliCommand::Fuse(args) => fuse::run(&args),
        CliCommand::Soak(args) => soak::run(args),
        CliCommand::JournalRecord { seconds, rate_hz } => journal_record::run(seconds, rate_hz),
        CliCommand::Ports { json } => ports::run(json),
        CliCommand::Record(args) => record::run(&args),
        CliCommand::SendCal(args) => send_cal::run(&args),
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
