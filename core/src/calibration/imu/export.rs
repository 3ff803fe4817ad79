//! The IMU calibration's files: imulab's JSON (read back by `imulab fuse --imu-cal`), a C
//! header, and Kalibr's `imu.yaml`. Every writer is a pure function of the calibration, so the
//! same calibration gives the same bytes.

use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{ImuCalibMethod, ImuCalibration, ImuCorrection};
use crate::STANDARD_GRAVITY_M_PER_S2;

/// The gyroscope's model, as the files state it.
pub const GYRO_MODEL: &str =
    "omega_cal = gyro_matrix * (omega_raw - gyro_bias), gyro_matrix = T_g * K_g (rad/s)";
/// The accelerometer's model, as the files state it.
pub const ACCEL_MODEL: &str =
    "a_cal = accel_matrix * (a_raw - accel_bias), accel_matrix = T_a * K_a (g)";

/// An export format of `imulab calibrate-imu --export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImuExportFormat {
    /// imulab's JSON object.
    Json,
    /// `static const float` arrays.
    CHeader,
    /// Kalibr's IMU configuration `imu.yaml` (noise densities, random walks, rate), with the
    /// intrinsics under imulab's own keys.
    Kalibr,
}

impl ImuExportFormat {
    /// Every format.
    pub const ALL: [Self; 3] = [Self::Json, Self::CHeader, Self::Kalibr];

    /// The CLI name: `json`, `c-header`, `kalibr`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::CHeader => "c-header",
            Self::Kalibr => "kalibr",
        }
    }

    /// The format called `name` (case-insensitive).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name.trim()))
    }
}

/// The calibration in `format`, ending with a line end.
#[must_use]
pub fn export(cal: &ImuCalibration, format: ImuExportFormat) -> String {
    match format {
        ImuExportFormat::Json => json(cal),
        ImuExportFormat::CHeader => c_header(cal),
        ImuExportFormat::Kalibr => kalibr_yaml(cal),
    }
}

/// The JSON object, in the order its keys are written.
#[derive(Serialize)]
struct Document<'a> {
    model: &'a str,
    /// `"recording"` for the recording method; absent for a guided session.
    #[serde(skip_serializing_if = "Option::is_none")]
    method: Option<&'a str>,
    /// `false` when the accelerometer part is the identity, not estimated; absent when it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    accel_estimated: Option<bool>,
    /// The recording method's windows (passed the norm checks) and those its robust fit kept.
    #[serde(skip_serializing_if = "Option::is_none")]
    windows: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    windows_used: Option<usize>,
    /// The recording method: whether the cross-axis terms were fitted, each axis's scale
    /// fitted or held at 1 with the reason, and the χ²/dof of the recordings' own estimates.
    #[serde(skip_serializing_if = "Option::is_none")]
    gyro_cross_axis_fitted: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gyro_axes: Option<[String; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gyro_scale_recordings_chi2_per_dof: Option<[f64; 3]>,
    gyro_model: &'a str,
    accel_model: &'a str,
    gyro_bias_rad_per_s: [f64; 3],
    gyro_bias_sigma_rad_per_s: [f64; 3],
    /// Row-major.
    gyro_matrix: [[f64; 3]; 3],
    gyro_scale_sigma: [f64; 3],
    /// `γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx`.
    gyro_misalignment_sigma_rad: [f64; 6],
    accel_bias_g: [f64; 3],
    accel_bias_sigma_g: [f64; 3],
    accel_matrix: [[f64; 3]; 3],
    accel_scale_sigma: [f64; 3],
    /// `α_yz, α_zy, α_zx`.
    accel_misalignment_sigma_rad: [f64; 3],
    turned_deg: [f64; 3],
    still_poses: usize,
    recordings: usize,
    accel_rms_residual: f64,
    gyro_rms_residual_deg: f64,
    gyro_noise_density_rad_per_s_sqrt_hz: f64,
    accel_noise_density_g_sqrt_hz: f64,
    gyro_bias_walk_rad_per_s_sqrt_s: f64,
    rate_hz: f64,
}

/// What `imulab fuse --imu-cal` reads of the JSON: the correction, nothing else.
#[derive(Deserialize)]
struct Correction {
    gyro_bias_rad_per_s: [f64; 3],
    gyro_matrix: [[f64; 3]; 3],
    accel_bias_g: [f64; 3],
    accel_matrix: [[f64; 3]; 3],
}

/// The method's one-line description, as the files state it.
fn model_text(method: ImuCalibMethod) -> &'static str {
    match method {
        ImuCalibMethod::Guided => {
            "imulab multi-position IMU calibration (Tedaldi, Pretto and Menegatti, ICRA 2014)"
        }
        ImuCalibMethod::Recording { .. } => {
            "imulab gyroscope calibration from a 9D recording (gravity and magnetic-field \
             directions); accelerometer not estimated (identity)"
        }
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

/// imulab's JSON: the correction, its standard deviations, what the turns observed and the
/// noise, keys with their units; accelerations in g (standard gravity).
#[must_use]
pub fn json(cal: &ImuCalibration) -> String {
    let g = STANDARD_GRAVITY_M_PER_S2;
    let recordings = cal
        .still_intervals
        .iter()
        .map(|iv| iv.recording + 1)
        .max()
        .unwrap_or(0);
    let (windows, windows_used, recording) = match cal.method {
        ImuCalibMethod::Recording {
            windows,
            windows_used,
            cross_axis,
            axes,
            recordings_chi2_per_dof,
        } => (
            Some(windows),
            Some(windows_used),
            Some((
                cross_axis,
                axes.map(|a| a.to_string()),
                recordings_chi2_per_dof,
            )),
        ),
        ImuCalibMethod::Guided => (None, None, None),
    };
    let (gyro_cross_axis_fitted, gyro_axes, gyro_scale_recordings_chi2_per_dof) = match recording {
        Some((c, a, x)) => (Some(c), Some(a), Some(x)),
        None => (None, None, None),
    };
    let doc = Document {
        model: model_text(cal.method),
        method: windows.map(|_| cal.method.name()),
        accel_estimated: (!cal.method.accel_estimated()).then_some(false),
        windows,
        windows_used,
        gyro_cross_axis_fitted,
        gyro_axes,
        gyro_scale_recordings_chi2_per_dof,
        gyro_model: GYRO_MODEL,
        accel_model: ACCEL_MODEL,
        gyro_bias_rad_per_s: arr(&cal.gyro_bias_rad_per_s),
        gyro_bias_sigma_rad_per_s: arr(&cal.gyro_bias_sigma_rad_per_s),
        gyro_matrix: rows(&cal.gyro_matrix),
        gyro_scale_sigma: arr(&cal.gyro_scale_sigma),
        gyro_misalignment_sigma_rad: cal.gyro_misalignment_sigma_rad,
        accel_bias_g: arr(&(cal.accel_bias_m_per_s2 / g)),
        accel_bias_sigma_g: arr(&(cal.accel_bias_sigma_m_per_s2 / g)),
        accel_matrix: rows(&cal.accel_matrix),
        accel_scale_sigma: arr(&cal.accel_scale_sigma),
        accel_misalignment_sigma_rad: cal.accel_misalignment_sigma_rad,
        turned_deg: arr(&cal.turned_rad.map(f64::to_degrees)),
        still_poses: cal.still_intervals.len(),
        recordings,
        accel_rms_residual: cal.accel_rms_residual,
        gyro_rms_residual_deg: cal.gyro_rms_residual_rad.to_degrees(),
        gyro_noise_density_rad_per_s_sqrt_hz: cal.noise.gyro_noise_density_rad_per_s_sqrt_hz,
        accel_noise_density_g_sqrt_hz: cal.noise.accel_noise_density_m_per_s2_sqrt_hz / g,
        gyro_bias_walk_rad_per_s_sqrt_s: cal.noise.gyro_bias_walk_rad_per_s_sqrt_s,
        rate_hz: cal.noise.rate_hz,
    };
    // Serialising plain numbers and strings cannot fail.
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// Why a calibration file could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImuCalFileError {
    /// Not the JSON `imulab calibrate-imu --json` writes.
    #[error(
        "not an imulab IMU calibration (JSON with gyro_bias_rad_per_s, gyro_matrix, accel_bias_g, accel_matrix): {reason}"
    )]
    Malformed {
        /// The parser's message.
        reason: String,
    },
    /// A value is not finite, or a matrix is singular.
    #[error("{key} is not usable: {reason}")]
    Unusable {
        /// The key.
        key: &'static str,
        /// Why.
        reason: &'static str,
    },
}

/// The correction from imulab's JSON (the keys [`json`] writes; others are ignored).
pub fn parse_json(text: &str) -> Result<ImuCorrection, ImuCalFileError> {
    let c: Correction = serde_json::from_str(text).map_err(|e| ImuCalFileError::Malformed {
        reason: e.to_string(),
    })?;
    let vector = |v: [f64; 3]| Vector3::new(v[0], v[1], v[2]);
    let matrix = |m: [[f64; 3]; 3]| Matrix3::from_fn(|i, j| m[i][j]);
    let correction = ImuCorrection {
        gyro_bias_rad_per_s: vector(c.gyro_bias_rad_per_s),
        gyro_matrix: matrix(c.gyro_matrix),
        accel_bias_m_per_s2: vector(c.accel_bias_g) * STANDARD_GRAVITY_M_PER_S2,
        accel_matrix: matrix(c.accel_matrix),
    };
    let finite = |x: &f64| x.is_finite();
    for (key, ok) in [
        (
            "gyro_bias_rad_per_s",
            correction.gyro_bias_rad_per_s.iter().all(finite),
        ),
        ("gyro_matrix", correction.gyro_matrix.iter().all(finite)),
        (
            "accel_bias_g",
            correction.accel_bias_m_per_s2.iter().all(finite),
        ),
        ("accel_matrix", correction.accel_matrix.iter().all(finite)),
    ] {
        if !ok {
            return Err(ImuCalFileError::Unusable {
                key,
                reason: "not finite",
            });
        }
    }
    // A calibration is close to the identity; a singular matrix would erase a direction.
    for (key, m) in [
        ("gyro_matrix", &correction.gyro_matrix),
        ("accel_matrix", &correction.accel_matrix),
    ] {
        if m.determinant().abs() < 0.5 {
            return Err(ImuCalFileError::Unusable {
                key,
                reason: "far from a calibration (determinant below 0.5)",
            });
        }
    }
    Ok(correction)
}

/// A C `float` literal: the shortest decimal that reads back to the same `f32`.
fn c_float(x: f64) -> String {
    // The arrays are `float`, as a microcontroller stores them.
    let f = x as f32;
    if f.is_finite() {
        format!("{f:?}f")
    } else {
        "0.0f /* not finite */".to_owned()
    }
}

fn c_vector(s: &mut String, name: &str, v: &Vector3<f64>) {
    let _ = writeln!(
        s,
        "static const float {name}[3] = {{ {}, {}, {} }};\n",
        c_float(v.x),
        c_float(v.y),
        c_float(v.z)
    );
}

fn c_matrix(s: &mut String, name: &str, m: &Matrix3<f64>) {
    let _ = writeln!(s, "static const float {name}[3][3] = {{");
    for i in 0..3 {
        let _ = writeln!(
            s,
            "    {{ {}, {}, {} }},",
            c_float(m[(i, 0)]),
            c_float(m[(i, 1)]),
            c_float(m[(i, 2)])
        );
    }
    let _ = writeln!(s, "}};\n");
}

/// The C header: the biases and matrices as `static const float` arrays, units in the names,
/// the model in a comment.
#[must_use]
pub fn c_header(cal: &ImuCalibration) -> String {
    let mut s = String::new();
    match cal.method {
        ImuCalibMethod::Guided => {
            let _ = writeln!(s, "/* imulab IMU calibration (multi-position method).");
        }
        ImuCalibMethod::Recording { .. } => {
            let _ = writeln!(
                s,
                "/* imulab IMU calibration (recording method: gyroscope only; the accelerometer\n \
                 * part is the identity, not estimated)."
            );
        }
    }
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " *   w_cal[i] = sum_j imulab_gyro_matrix[i][j] * (w_raw[j] - imulab_gyro_bias_rad_per_s[j])"
    );
    let _ = writeln!(
        s,
        " *   a_cal[i] = sum_j imulab_accel_matrix[i][j] * (a_raw[j] - imulab_accel_bias_g[j])"
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " * Rates in rad/s, accelerations in g (9.80665 m/s^2); matrices dimensionless, row-major."
    );
    let _ = writeln!(
        s,
        " * {} still poses; turned {:.0}/{:.0}/{:.0} deg about x/y/z.",
        cal.still_intervals.len(),
        cal.turned_rad.x.to_degrees(),
        cal.turned_rad.y.to_degrees(),
        cal.turned_rad.z.to_degrees()
    );
    let _ = writeln!(s, " */");
    let _ = writeln!(s, "#ifndef IMULAB_IMU_CAL_H\n#define IMULAB_IMU_CAL_H\n");
    let _ = writeln!(s, "/* Gyroscope bias, rad/s. */");
    c_vector(
        &mut s,
        "imulab_gyro_bias_rad_per_s",
        &cal.gyro_bias_rad_per_s,
    );
    let _ = writeln!(s, "/* Gyroscope T_g*K_g, dimensionless. */");
    c_matrix(&mut s, "imulab_gyro_matrix", &cal.gyro_matrix);
    let _ = writeln!(s, "/* Accelerometer bias, g. */");
    c_vector(
        &mut s,
        "imulab_accel_bias_g",
        &(cal.accel_bias_m_per_s2 / STANDARD_GRAVITY_M_PER_S2),
    );
    let _ = writeln!(s, "/* Accelerometer T_a*K_a, dimensionless. */");
    c_matrix(&mut s, "imulab_accel_matrix", &cal.accel_matrix);
    let _ = writeln!(s, "#endif /* IMULAB_IMU_CAL_H */");
    s
}

/// A YAML float that YAML 1.1 readers (`PyYAML`, which Kalibr uses) read as a number: a
/// mantissa with a point and a signed exponent; `.nan` when not finite.
fn yaml_float(x: f64) -> String {
    if !x.is_finite() {
        return ".nan".to_owned();
    }
    let text = format!("{x:.6e}");
    match text.split_once('e') {
        Some((mantissa, exp)) if !exp.starts_with('-') => format!("{mantissa}e+{exp}"),
        _ => text,
    }
}

fn yaml_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|&x| yaml_float(x)).collect();
    format!("[{}]", items.join(", "))
}

/// Kalibr's IMU configuration (`imu.yaml`: `accelerometer_noise_density`,
/// `accelerometer_random_walk`, `gyroscope_noise_density`, `gyroscope_random_walk`,
/// `rostopic`, `update_rate`), the noise from the still poses, followed by the intrinsics
/// under `imulab_` keys, which Kalibr does not read.
#[must_use]
pub fn kalibr_yaml(cal: &ImuCalibration) -> String {
    let n = &cal.noise;
    // A guided session does not observe the accelerometer's bias walk: assume it has the
    // gyro's ratio of bias walk to white noise.
    let ratio = n.gyro_bias_walk_rad_per_s_sqrt_s / n.gyro_noise_density_rad_per_s_sqrt_hz;
    let accel_walk = n.accel_noise_density_m_per_s2_sqrt_hz * ratio;
    let mut s = String::new();
    if cal.method.accel_estimated() {
        let _ = writeln!(
            s,
            "# imulab IMU calibration: Kalibr's IMU configuration, noise from {} still poses.",
            cal.still_intervals.len()
        );
    } else {
        let _ = writeln!(
            s,
            "# imulab IMU calibration (recording method): no still poses, so no noise figures \
             (.nan); the accelerometer intrinsics are the identity, not estimated."
        );
    }
    let _ = writeln!(
        s,
        "# Kalibr's documentation advises inflating these figures for real motion."
    );
    let lines = [
        (
            "accelerometer_noise_density",
            yaml_float(n.accel_noise_density_m_per_s2_sqrt_hz),
            "m/s^2/sqrt(Hz)",
        ),
        (
            "accelerometer_random_walk",
            yaml_float(accel_walk),
            "m/s^3/sqrt(Hz), assumed: the gyro's ratio to its white noise",
        ),
        (
            "gyroscope_noise_density",
            yaml_float(n.gyro_noise_density_rad_per_s_sqrt_hz),
            "rad/s/sqrt(Hz)",
        ),
        (
            "gyroscope_random_walk",
            yaml_float(n.gyro_bias_walk_rad_per_s_sqrt_s),
            "rad/s^2/sqrt(Hz), from the drift of the still poses' mean rates",
        ),
        ("rostopic", "/imu0".to_owned(), "the IMU's ROS topic"),
        ("update_rate", yaml_float(n.rate_hz), "Hz"),
    ];
    for (key, value, comment) in lines {
        let _ = writeln!(s, "{key}: {value}  # {comment}");
    }
    let _ = writeln!(
        s,
        "# imulab's intrinsics (not read by Kalibr): {GYRO_MODEL}; {ACCEL_MODEL}"
    );
    let flat = |m: &Matrix3<f64>| -> Vec<f64> { (0..9).map(|k| m[(k / 3, k % 3)]).collect() };
    let g = STANDARD_GRAVITY_M_PER_S2;
    let intrinsics = [
        (
            "imulab_gyro_bias_rad_per_s",
            yaml_list(cal.gyro_bias_rad_per_s.as_slice()),
        ),
        ("imulab_gyro_matrix", yaml_list(&flat(&cal.gyro_matrix))),
        (
            "imulab_accel_bias_g",
            yaml_list((cal.accel_bias_m_per_s2 / g).as_slice()),
        ),
        ("imulab_accel_matrix", yaml_list(&flat(&cal.accel_matrix))),
    ];
    for (key, value) in intrinsics {
        let _ = writeln!(s, "{key}: {value}");
    }
    s
}
