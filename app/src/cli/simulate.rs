//! `imulab simulate`: a simulated recording with known truth, written as x-io CSV.

use std::path::PathBuf;

use super::common::write_stdout;

/// `imulab simulate`'s arguments (`None`: the demo configuration's value).
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct SimulateArgs {
    /// Length of the recording, seconds (default: the demo configuration's 60 s).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Random seed; the same seed gives the same file (default: the demo configuration's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Sample rate, Hz (default: the demo configuration's 100 Hz).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Significant digits of the sensor values (1-17; smaller files). Default: the shortest
    /// decimal that round-trips exactly.
    #[arg(long)]
    pub digits: Option<usize>,
    /// A guided IMU calibration session instead of the demo's motion: 3 s still, then
    /// POSES times a 2.5 s hand turn to a random attitude and 4.5 s still there (for
    /// calibrate-imu).
    #[arg(long, value_name = "POSES")]
    pub guided_imu: Option<usize>,
    /// A sensor grade's errors drawn from the random seed instead of the demo's (mpu6050,
    /// mpu9250, icm20948, lsm9ds1, bmi270, bno055, industrial).
    #[arg(long, value_name = "NAME")]
    pub grade: Option<String>,
    /// Output file (`-` for standard output, uncompressed).
    #[arg(long)]
    pub out: PathBuf,
}

/// The configuration `imulab simulate` runs: the demo's (with `guided_imu`, the simulator's
/// default sensor moving as a guided session), with the length, seed and rate asked for, then
/// the grade's errors (drawn from the random seed).
pub fn config(args: &SimulateArgs) -> Result<imulab_core::sim::SimConfig, String> {
    use imulab_core::sim::{GuidedSession, grades};
    let mut config = imulab_core::sim::demo_config();
    if let Some(seconds) = args.seconds {
        config.duration_secs = seconds;
    }
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    if let Some(rate_hz) = args.rate_hz {
        config.rate_hz = rate_hz;
    }
    if let Some(poses) = args.guided_imu {
        if args.seconds.is_some() {
            return Err("--guided-imu sets the length itself: leave out --seconds".to_owned());
        }
        if poses == 0 {
            return Err("--guided-imu needs at least one attitude".to_owned());
        }
        // The session on the simulator's default (error-free, mildly noisy) sensor rather than
        // the demo's, so that --grade alone decides the errors; the random seed and rate as asked.
        config = GuidedSession {
            poses,
            ..GuidedSession::default()
        }
        .config(imulab_core::sim::SimConfig {
            seed: config.seed,
            rate_hz: config.rate_hz,
            ..imulab_core::sim::SimConfig::default()
        });
    }
    if let Some(name) = &args.grade {
        let grade = grades::grade(name).ok_or_else(|| {
            let names: Vec<&str> = grades::GRADES.iter().map(|g| g.name).collect();
            format!("unknown --grade {name:?}: use one of {}", names.join(", "))
        })?;
        config = grade.apply(config);
    }
    Ok(config)
}

/// The demo configuration (smooth random rotation with rests, gyro bias and noise, gravity, an
/// earth field with the known hard-iron offset and soft-iron matrix) with the given length,
/// seed and rate, written as x-io CSV.
pub fn run(args: &SimulateArgs) -> Result<(), String> {
    use imulab_core::formats::write;
    let out = args.out.as_path();
    let config = config(args)?;
    let digits = args.digits;
    if digits.is_some_and(|d| !(1..=17).contains(&d)) {
        return Err(format!(
            "--digits must be 1-17, got {}",
            digits.unwrap_or(0)
        ));
    }
    let output = imulab_core::sim::simulate(&config).map_err(|e| e.to_string())?;
    let options = write::CsvWriteOptions {
        significant_digits: digits,
    };
    let csv = write::xio_csv_string(&output.samples, &options);
    if out.as_os_str() == "-" {
        return write_stdout(csv.trim_end());
    }
    let gz = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    let bytes = if gz {
        write::gzip(csv.as_bytes())
    } else {
        csv.into_bytes()
    };
    std::fs::write(out, &bytes).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!(
        "wrote {} samples ({:.1} s at {} Hz, seed {}) to {} ({} bytes)",
        output.samples.len(),
        config.duration_secs,
        config.rate_hz,
        config.seed,
        out.display(),
        bytes.len()
    );
    Ok(())
}
