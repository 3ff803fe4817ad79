//! `imulab calibrate-imu`: the gyroscope and accelerometer calibration of one or several
//! guided sessions of the same IMU (the multi-position method of
//! [`imulab_core::calibration::imu`]), printed as a summary, as imulab's JSON, or exported
//! (JSON, C header, Kalibr's `imu.yaml`).
//!
//! Models: `ω_cal = T_g·K_g·(ω_raw − b_g)`, `a_cal = T_a·K_a·(a_raw − b_a)`; docs in
//! `docs/imu_calibration.md`. A session with too few still attitudes, or not turned about an
//! axis, is refused with the reason.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use imulab_core::calibration::imu::export::{self, ImuExportFormat};
use imulab_core::calibration::imu::recording::{
    RecordingCalibOptions, calibrate_gyro_from_recordings,
};
use imulab_core::calibration::imu::{
    ImuCalibError, ImuCalibMethod, ImuCalibOptions, ImuCalibration, calibrate_imu_recordings,
    still_intervals,
};
use imulab_core::formats::{ImuSample, Recording};
use nalgebra::Matrix3;

use super::common::{export_choice, note_read_warnings, write_stdout};

/// What `imulab calibrate-imu` was asked to do.
#[expect(
    clippy::doc_markdown,
    reason = "the field docs are clap's --help text: plain words, not Markdown"
)]
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct CalibrateImuArgs {
    /// The recordings (any supported format, optionally gzip-compressed).
    #[arg(required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// Print one JSON object (gyro_bias_rad_per_s, gyro_matrix, accel_bias_g,
    /// accel_matrix, their standard deviations, the model) instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Export format: json, c-header or kalibr (Kalibr's imu.yaml). Written to --out, or to
    /// stdout.
    #[arg(long, value_name = "FORMAT")]
    pub export: Option<String>,
    /// The export's output file (`-` for stdout).
    #[arg(long, value_name = "FILE", requires = "export")]
    pub out: Option<PathBuf>,
    /// guided (a multi-position session: gyroscope and accelerometer) or recording (any 9D
    /// recording: the gyroscope from how gravity and the magnetic field turn, the
    /// accelerometer not estimated). Default: guided when the data is a guided session,
    /// else recording; the summary says which.
    #[arg(long, value_name = "METHOD")]
    pub method: Option<String>,
    /// Recording method: fit the gyro's cross-axis terms too. By default only each axis's
    /// scale (and the bias) is fitted, an axis not turned enough or too uncertain held at 1.
    #[arg(long)]
    pub cross_axis: bool,
}

/// The method `--method` names, `None` for the default choice.
fn parse_method(name: Option<&str>) -> Result<Option<&'static str>, String> {
    match name.map(|n| n.trim().to_ascii_lowercase()) {
        None => Ok(None),
        Some(n) if n == "guided" => Ok(Some("guided")),
        Some(n) if n == "recording" => Ok(Some("recording")),
        Some(n) => Err(format!("unknown --method `{n}`: use guided or recording")),
    }
}

/// The calibration by `method`, or by what the data is: a guided session when its still
/// attitudes are found, else any 9D recording. Returns it with the line that says which method
/// made it and why.
fn calibrate(
    slices: &[&[ImuSample]],
    method: Option<&str>,
    options: &ImuCalibOptions,
    cross_axis: bool,
) -> Result<(ImuCalibration, String), String> {
    let recording_options = RecordingCalibOptions {
        cross_axis,
        ..RecordingCalibOptions::default()
    };
    let recording =
        || calibrate_gyro_from_recordings(slices, &recording_options).map_err(|e| e.to_string());
    match method {
        Some("guided") => calibrate_imu_recordings(slices, options)
            .map(|c| (c, "method: guided (asked for)".to_owned()))
            .map_err(|e| e.to_string()),
        Some(_) => recording().map(|c| (c, "method: recording (asked for)".to_owned())),
        None => match calibrate_imu_recordings(slices, options) {
            Ok(c) => Ok((
                c,
                "method: guided (the data is a guided session)".to_owned(),
            )),
            // A guided session with too few attitudes is still mostly held still: its error
            // is the one to give, not the other method's.
            Err(guided @ ImuCalibError::TooFewPoses { .. })
                if still_fraction(slices, options) > GUIDED_STILL_FRACTION =>
            {
                Err(guided.to_string())
            }
            // Not a guided session: no initial rest or too few still attitudes.
            Err(
                guided @ (ImuCalibError::NoInitialRest { .. } | ImuCalibError::TooFewPoses { .. }),
            ) => recording()
                .map(|c| {
                    (
                        c,
                        format!(
                            "method: recording (not a guided session: {guided}); the \
                             accelerometer is not estimated"
                        ),
                    )
                })
                .map_err(|e| format!("{e} (and not a guided session: {guided})")),
            Err(e) => Err(e.to_string()),
        },
    }
}

/// A guided session holds the board still most of the time (4.5 s of every 7 in the
/// simulator's); hand-held motion seldom a third of it.
const GUIDED_STILL_FRACTION: f64 = 0.4;

/// The fraction of the samples in still intervals, over all recordings (0 where none is found).
fn still_fraction(slices: &[&[ImuSample]], options: &ImuCalibOptions) -> f64 {
    let total: usize = slices.iter().map(|s| s.len()).sum();
    let still: usize = slices
        .iter()
        .filter_map(|s| still_intervals(s, options).ok())
        .flatten()
        .map(|iv| iv.end - iv.start)
        .sum();
    still as f64 / total.max(1) as f64
}

/// The plain-text summary of a recording-method calibration: the gyro's bias, scales and
/// cross-axis terms with their standard deviations, the windows and the angle turned.
fn recording_summary(cal: &ImuCalibration, recordings: usize) -> String {
    let mut s = String::new();
    let ImuCalibMethod::Recording {
        windows,
        windows_used,
        cross_axis,
        axes,
        recordings_chi2_per_dof,
    } = cal.method
    else {
        return summary(cal, recordings, &ImuCalibOptions::default());
    };
    let _ = writeln!(
        s,
        "gyroscope calibration from {recordings} recording(s): {windows_used} of {windows} \
         windows kept"
    );
    let _ = writeln!(
        s,
        "model: gyro w_cal = T_g*K_g*(w_raw - b_g), from the gravity and magnetic-field directions"
    );
    gyro_axis_lines(&mut s, cal);
    for ((axis, fit), chi2) in AXES.iter().zip(axes).zip(recordings_chi2_per_dof) {
        let agreement = if chi2.is_finite() {
            format!("; recordings' own estimates χ²/dof {chi2:.1}")
        } else {
            String::new()
        };
        let _ = writeln!(s, "  {axis} scale: {fit}{agreement}");
    }
    if cross_axis {
        let _ = writeln!(
            s,
            "  cross-axis (off-diagonal / column's scale, °):{}",
            gyro_angle_text(cal)
        );
    } else {
        let _ = writeln!(
            s,
            "  cross-axis: not fitted (identity; --cross-axis fits them)"
        );
    }
    let _ = writeln!(
        s,
        "accelerometer: not estimated (identity) by the recording method"
    );
    let t = cal.turned_rad.map(f64::to_degrees);
    let _ = writeln!(
        s,
        "turned about x {:.0}°, y {:.0}°, z {:.0}° in the kept windows",
        t.x, t.y, t.z
    );
    let _ = writeln!(
        s,
        "residual: gravity direction {:.3}° RMS",
        cal.gyro_rms_residual_rad.to_degrees()
    );
    s
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The plain-text summary: biases, scales and misalignments with their standard deviations,
/// the angle turned about each axis and the least-turned one.
pub fn summary(cal: &ImuCalibration, recordings: usize, options: &ImuCalibOptions) -> String {
    let mut s = String::new();
    let g = imulab_core::STANDARD_GRAVITY_M_PER_S2;
    let _ = writeln!(
        s,
        "IMU calibration from {recordings} recording(s), {} still poses",
        cal.still_intervals.len()
    );
    let _ = writeln!(
        s,
        "model: gyro w_cal = T_g*K_g*(w_raw - b_g); accel a_cal = T_a*K_a*(a_raw - b_a)"
    );
    let _ = writeln!(s, "gyroscope");
    gyro_axis_lines(&mut s, cal);
    angles(
        &mut s,
        "misalignment (T_g off-diagonal, °)",
        &cal.gyro_matrix,
        &gyro_angles(cal),
    );
    let _ = writeln!(s, "accelerometer");
    for (i, axis) in AXES.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {axis} bias {:+.3} mg (σ {:.3}), scale {:.5} (σ {:.3} %)",
            cal.accel_bias_m_per_s2[i] / g * 1e3,
            cal.accel_bias_sigma_m_per_s2[i] / g * 1e3,
            cal.accel_matrix[(i, i)],
            cal.accel_scale_sigma[i] * 100.0
        );
    }
    let a = &cal.accel_misalignment_sigma_rad;
    angles(
        &mut s,
        "non-orthogonality (T_a above the diagonal, °)",
        &cal.accel_matrix,
        &[((0, 1), a[0]), ((0, 2), a[1]), ((1, 2), a[2])],
    );
    let turned = cal.turned_rad.map(f64::to_degrees);
    let least = (0..3)
        .min_by(|&i, &j| turned[i].total_cmp(&turned[j]))
        .unwrap_or(0);
    let needed = options.min_turn_rad.to_degrees();
    let _ = writeln!(
        s,
        "turned about x {:.0}°, y {:.0}°, z {:.0}° (each needs at least {needed:.0}°)",
        turned.x, turned.y, turned.z
    );
    // Below three times the minimum the axis's scale is the least certain.
    let verdict = if turned[least] < 3.0 * needed {
        "under-excited: turn about it more for a surer scale"
    } else {
        "every axis well turned"
    };
    let _ = writeln!(
        s,
        "least turned: {} ({:.0}°), {verdict}",
        AXES[least], turned[least]
    );
    let _ = writeln!(
        s,
        "residuals: accel |a|/g {:.4} % RMS, gyro gravity direction {:.3}° RMS",
        cal.accel_rms_residual * 100.0,
        cal.gyro_rms_residual_rad.to_degrees()
    );
    let n = &cal.noise;
    let _ = writeln!(
        s,
        "noise: gyro {:.4} °/s/√Hz, accel {:.0} µg/√Hz, gyro bias walk {:.2e} rad/s/√s",
        n.gyro_noise_density_rad_per_s_sqrt_hz.to_degrees(),
        n.accel_noise_density_m_per_s2_sqrt_hz / g * 1e6,
        n.gyro_bias_walk_rad_per_s_sqrt_s
    );
    s
}

/// One line per gyro axis: its bias and scale with their standard deviations.
fn gyro_axis_lines(s: &mut String, cal: &ImuCalibration) {
    let b = cal.gyro_bias_rad_per_s.map(f64::to_degrees);
    let bs = cal.gyro_bias_sigma_rad_per_s.map(f64::to_degrees);
    for i in 0..3 {
        let _ = writeln!(
            s,
            "  {} bias {:+.4} °/s (σ {:.4}), scale {:.5} (σ {:.3} %)",
            AXES[i],
            b[i],
            bs[i],
            cal.gyro_matrix[(i, i)],
            cal.gyro_scale_sigma[i] * 100.0
        );
    }
}

/// `T_g`'s entries above the diagonal and below it, with the σ of the angle each is.
fn gyro_angles(cal: &ImuCalibration) -> [((usize, usize), f64); 6] {
    let gs = &cal.gyro_misalignment_sigma_rad;
    [
        ((0, 1), gs[0]),
        ((0, 2), gs[1]),
        ((1, 0), gs[2]),
        ((1, 2), gs[3]),
        ((2, 0), gs[4]),
        ((2, 1), gs[5]),
    ]
}

/// The gyro's angles as [`angles`] writes them, without the label.
fn gyro_angle_text(cal: &ImuCalibration) -> String {
    let mut s = String::new();
    angles(&mut s, "", &cal.gyro_matrix, &gyro_angles(cal));
    s.trim_start_matches("  :").trim_end().to_owned()
}

/// One line of a matrix's angles: `T_ij = (T·K)_ij / (T·K)_jj` for each `(i, j)`, in degrees
/// with the standard deviation of each.
fn angles(s: &mut String, label: &str, matrix: &Matrix3<f64>, at: &[((usize, usize), f64)]) {
    let _ = write!(s, "  {label}:");
    for &((i, j), sigma) in at {
        let angle = (matrix[(i, j)] / matrix[(j, j)]).to_degrees();
        let _ = write!(
            s,
            " {}{} {angle:+.3} (σ {:.3})",
            AXES[i],
            AXES[j],
            sigma.to_degrees()
        );
    }
    let _ = writeln!(s);
}

/// Run `imulab calibrate-imu`.
pub fn run(args: &CalibrateImuArgs) -> Result<(), String> {
    if args.files.is_empty() {
        return Err(
            "give at least one recording (a guided session or any 9D recording)".to_owned(),
        );
    }
    let (format, export_to_stdout) = export_choice(
        args.export.as_deref(),
        args.out.as_deref(),
        args.json,
        ImuExportFormat::from_name,
        &ImuExportFormat::ALL.map(ImuExportFormat::name),
    )?;
    let recordings: Vec<(&Path, Recording)> = args
        .files
        .iter()
        .map(|path| {
            crate::platform::read_and_parse(path, |_| {})
                .map(|r| (path.as_path(), r))
                .map_err(|e| format!("{}: {e}", path.display()))
        })
        .collect::<Result<_, _>>()?;
    let method = parse_method(args.method.as_deref())?;
    let options = ImuCalibOptions::default();
    let slices: Vec<&[ImuSample]> = recordings
        .iter()
        .map(|(_, r)| r.samples.as_slice())
        .collect();
    let names: Vec<String> = args.files.iter().map(|p| p.display().to_string()).collect();
    let (cal, which) = calibrate(&slices, method, &options, args.cross_axis)
        .map_err(|e| format!("{}: {e}", names.join(", ")))?;
    eprintln!("imulab: {which}");
    if let Some(format) = format {
        let text = export::export(&cal, format);
        match args.out.as_deref().filter(|p| *p != "-") {
            None => write_stdout(text.trim_end())?,
            Some(out) => {
                std::fs::write(out, text.as_bytes())
                    .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                eprintln!(
                    "wrote the {} export to {} ({} bytes)",
                    format.name(),
                    out.display(),
                    text.len()
                );
            }
        }
    }
    if args.json {
        write_stdout(export::json(&cal).trim_end())?;
    } else if !export_to_stdout {
        let text = if cal.method.accel_estimated() {
            summary(&cal, recordings.len(), &options)
        } else {
            recording_summary(&cal, recordings.len())
        };
        write_stdout(text.trim_end())?;
    }
    for (path, recording) in &recordings {
        note_read_warnings(path, recording);
    }
    Ok(())
}
