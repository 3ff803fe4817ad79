//! How far an IMU calibration is from the simulator's truth, for the tests of the core fit and
//! of `imulab calibrate-imu` (included with `#[path]`).

use imulab_core::calibration::imu::ImuCorrection;
use imulab_core::sim::SimConfig;
use nalgebra::{Matrix3, Vector3};

/// The errors of a calibration against the truth.
#[derive(Clone, Copy, Debug)]
pub struct CalErrors {
    /// Largest accelerometer bias error, mg.
    pub accel_bias_mg: f64,
    /// Largest accelerometer scale error (relative).
    pub accel_scale: f64,
    /// Largest gyro scale error (relative).
    pub gyro_scale: f64,
    /// Largest gyro misalignment error, degrees.
    pub misalignment_deg: f64,
    /// Largest gyro bias error, °/s.
    pub gyro_bias_deg_per_s: f64,
}

/// The sensitivity matrix the simulator applies: `I + diag(scale) + cross`.
pub fn sensitivity(scale: &Vector3<f64>, cross: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::identity() + Matrix3::from_diagonal(scale) + cross
}

/// Each axis's relative scale error, the accelerometer's and the gyro's (what [`errors`] takes
/// the largest of).
#[derive(Clone, Copy, Debug)]
pub struct AxisScaleErrors {
    /// The accelerometer's, per axis (relative).
    pub accel: Vector3<f64>,
    /// The gyro's, per axis (relative).
    pub gyro: Vector3<f64>,
}

/// The gyro's truth in the calibrated accelerometer frame: `R·S_g⁻¹` with `R` the rotation
/// between the body's axes and that frame, the rotation part of `M_a·S_a` (`U·Vᵀ` of its
/// singular value decomposition; the rest is the accelerometer's own scale error, which the
/// gyro does not share).
fn gyro_truth(cal: &ImuCorrection, config: &SimConfig) -> Matrix3<f64> {
    let s_a = sensitivity(&config.accel_scale_error, &config.accel_cross_axis);
    let svd = (cal.accel_matrix * s_a).svd(true, true);
    let rotation = svd.u.expect("U") * svd.v_t.expect("Vᵀ");
    let s_g = sensitivity(&config.gyro_scale_error, &config.gyro_cross_axis);
    rotation * s_g.try_inverse().expect("invertible")
}

/// `cal`'s scale errors per axis against the errors `config` simulated. The accelerometer's
/// matrix is known only up to a rotation (norms do not see one), so it is compared through
/// `MᵀM`; the gyro's diagonal against [`gyro_truth`].
pub fn scale_errors(cal: &ImuCorrection, config: &SimConfig) -> AxisScaleErrors {
    let s_a = sensitivity(&config.accel_scale_error, &config.accel_cross_axis);
    let inv_a = s_a.try_inverse().expect("invertible");
    let gram_est = cal.accel_matrix.transpose() * cal.accel_matrix;
    let gram_true = inv_a.transpose() * inv_a;
    let truth_g = gyro_truth(cal, config);
    AxisScaleErrors {
        accel: Vector3::from_fn(|i, _| {
            (gram_est[(i, i)].sqrt() / gram_true[(i, i)].sqrt() - 1.0).abs()
        }),
        gyro: Vector3::from_fn(|i, _| (cal.gyro_matrix[(i, i)] / truth_g[(i, i)] - 1.0).abs()),
    }
}

/// `cal` against the errors `config` simulated, the gyro bias against `true_gyro_bias`.
pub fn errors(cal: &ImuCorrection, config: &SimConfig, true_gyro_bias: &Vector3<f64>) -> CalErrors {
    let g = config.gravity_m_per_s2;
    // The accelerometer: bias in the raw frame; the matrix as `scale_errors` compares it.
    let accel_bias_mg = (cal.accel_bias_m_per_s2 - config.accel_bias_m_per_s2).amax() / g * 1e3;
    let scales = scale_errors(cal, config);
    // The gyro, in the calibrated accelerometer frame.
    let truth_g = gyro_truth(cal, config);
    let misalignment_deg = (0..3)
        .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| {
            (cal.gyro_matrix[(i, j)] / cal.gyro_matrix[(j, j)] - truth_g[(i, j)] / truth_g[(j, j)])
                .abs()
                .to_degrees()
        })
        .fold(0.0, f64::max);
    CalErrors {
        accel_bias_mg,
        accel_scale: scales.accel.max(),
        gyro_scale: scales.gyro.max(),
        misalignment_deg,
        gyro_bias_deg_per_s: (cal.gyro_bias_rad_per_s - true_gyro_bias)
            .amax()
            .to_degrees(),
    }
}
