//! The guided fit's refusal of what a session leaves undetermined: an axis whose parameters'
//! σ is above [`ImuCalibOptions::max_sigma`] ([`ImuCalibError::AccelAxisUndetermined`],
//! [`ImuCalibError::GyroAxisUndetermined`]).

use nalgebra::DVector;

use super::{ImuCalibError, ImuCalibOptions};

/// [`ImuCalibError::AccelAxisUndetermined`] or [`ImuCalibError::GyroAxisUndetermined`] for
/// the axis whose parameters' largest σ is above [`ImuCalibOptions::max_sigma`] (a NaN σ is
/// above it too), the accelerometer first (its attitudes are the gravity directions the turns
/// are compared with), then the least determined gyro axis. `accel_sigma` and `gyro_sigma` are
/// the σ of the accelerometer's and the gyro's parameters in the fit's order
/// (`[α_yz, α_zy, α_zx, s_x, s_y, s_z, b_x, b_y, b_z]`, `[γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx,
/// s_x, s_y, s_z]`).
pub(super) fn check(
    accel_sigma: &DVector<f64>,
    gyro_sigma: &DVector<f64>,
    options: &ImuCalibOptions,
) -> Result<(), ImuCalibError> {
    let max = options.max_sigma;
    let largest = |v: &[f64]| {
        v.iter().copied().fold(
            0.0,
            |m: f64, x| if x.is_nan() { f64::INFINITY } else { m.max(x) },
        )
    };
    let axes = ["x", "y", "z"];
    let g = options.gravity_m_per_s2;
    // Per accelerometer axis: its scale, its bias over g, and the angles of T_a's column.
    let accel_angles: [&[usize]; 3] = [&[], &[0], &[1, 2]];
    let accel: Vec<f64> = (0..3)
        .map(|i| {
            let mut v = vec![accel_sigma[3 + i], accel_sigma[6 + i] / g];
            v.extend(accel_angles[i].iter().map(|&k| accel_sigma[k]));
            largest(&v)
        })
        .collect();
    if let Some(i) = worst(&accel, max) {
        return Err(ImuCalibError::AccelAxisUndetermined {
            axis: axes[i],
            sigma_pct: accel[i] * 100.0,
            max_sigma_pct: max * 100.0,
        });
    }
    // Per gyro axis: its scale and the two angles of T_g's column (its direction).
    let gyro_angles: [[usize; 2]; 3] = [[2, 4], [0, 5], [1, 3]];
    let gyro_axis = |i: usize| largest(&gyro_angles[i].map(|k| gyro_sigma[k]));
    let gyro: Vec<f64> = (0..3)
        .map(|i| largest(&[gyro_sigma[6 + i], gyro_axis(i)]))
        .collect();
    if let Some(i) = worst(&gyro, max) {
        return Err(ImuCalibError::GyroAxisUndetermined {
            axis: axes[i],
            scale_sigma_pct: gyro_sigma[6 + i] * 100.0,
            axis_sigma_deg: gyro_axis(i).to_degrees(),
            max_sigma_pct: max * 100.0,
        });
    }
    Ok(())
}

/// The index of the largest of `sigma` when it is above `max` (a NaN is above it).
fn worst(sigma: &[f64], max: f64) -> Option<usize> {
    (0..sigma.len())
        .filter(|&i| sigma[i].is_nan() || sigma[i] > max)
        .max_by(|&i, &j| sigma[i].total_cmp(&sigma[j]))
}
