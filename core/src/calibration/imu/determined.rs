//! What a guided session determines: each parameter's standard deviation as a share of the
//! reading it corrects, per sensor axis ([`ImuCalibration::accel_axis_sigma`],
//! [`ImuCalibration::gyro_axis_sigma`], their largest [`ImuCalibration::largest_sigma`]), and
//! the fit's refusal of an axis above [`ImuCalibOptions::max_sigma`]
//! ([`ImuCalibError::AccelAxisUndetermined`], [`ImuCalibError::GyroAxisUndetermined`]).

use nalgebra::Vector3;

use super::{ImuCalibError, ImuCalibOptions, ImuCalibration};

/// The largest of `sigma`, a NaN counted as infinite (a σ the fit could not bound is not a
/// determined parameter); 0 for none.
fn largest(sigma: impl IntoIterator<Item = f64>) -> f64 {
    sigma.into_iter().fold(
        0.0,
        |m: f64, x| if x.is_nan() { f64::INFINITY } else { m.max(x) },
    )
}

impl ImuCalibration {
    /// Per accelerometer axis (x, y, z): the largest standard deviation of the parameters that
    /// act on that axis's reading, each as a share of the reading it corrects: the axis's scale
    /// factor `s_i` (dimensionless), its bias `b_i` over `gravity_m_per_s2` (m/s², so a share
    /// of 1 g), and the non-orthogonality angles (rad) in its column of `T_a` (x: none; y:
    /// `α_yz`; z: `α_zy`, `α_zx`). A NaN σ counts as infinite; the recording method
    /// ([`ImuCalibMethod::Recording`](super::ImuCalibMethod::Recording)) does not estimate the
    /// accelerometer, so there every axis is infinite.
    #[must_use]
    pub fn accel_axis_sigma(&self, gravity_m_per_s2: f64) -> Vector3<f64> {
        let [a_yz, a_zy, a_zx] = self.accel_misalignment_sigma_rad;
        let column: [&[f64]; 3] = [&[], &[a_yz], &[a_zy, a_zx]];
        Vector3::from_fn(|i, _| {
            largest(
                [
                    self.accel_scale_sigma[i],
                    self.accel_bias_sigma_m_per_s2[i] / gravity_m_per_s2,
                ]
                .into_iter()
                .chain(column[i].iter().copied()),
            )
        })
    }

    /// Per gyro axis (x, y, z): the standard deviation of its direction, rad: the larger σ of
    /// the two misalignment angles in its column of `T_g` (x: `γ_xz`, `γ_xy`; y: `γ_yz`,
    /// `γ_yx`; z: `γ_zy`, `γ_zx`), each the share of the axis's reading that `T_g` mixes into
    /// another axis. A NaN σ counts as infinite.
    #[must_use]
    pub fn gyro_axis_direction_sigma_rad(&self) -> Vector3<f64> {
        let [g_yz, g_zy, g_xz, g_zx, g_xy, g_yx] = self.gyro_misalignment_sigma_rad;
        let column = [[g_xz, g_xy], [g_yz, g_yx], [g_zy, g_zx]];
        Vector3::from_fn(|i, _| largest(column[i]))
    }

    /// Per gyro axis (x, y, z): the larger of its scale factor's standard deviation
    /// (dimensionless) and its direction's ([`Self::gyro_axis_direction_sigma_rad`], rad): the
    /// largest σ of the parameters that act on that axis's reading, as a share of it. The bias
    /// is not counted (see [`Self::largest_sigma`]). A NaN σ counts as infinite.
    #[must_use]
    pub fn gyro_axis_sigma(&self) -> Vector3<f64> {
        let direction = self.gyro_axis_direction_sigma_rad();
        Vector3::from_fn(|i, _| largest([self.gyro_scale_sigma[i], direction[i]]))
    }

    /// The largest standard deviation of a parameter the guided fit writes, as a share of the
    /// reading it corrects: the largest of [`Self::accel_axis_sigma`] and
    /// [`Self::gyro_axis_sigma`], that is of the six scale factors' σ, the nine
    /// non-orthogonality and misalignment angles' σ (rad) and the accelerometer bias's σ over
    /// `gravity_m_per_s2` (m/s²). The gyro bias is not counted: it is the mean of the still
    /// readings, whose σ is their scatter over `√n` whatever the attitudes. A NaN σ counts as
    /// infinite.
    ///
    /// This is what [`ImuCalibOptions::max_sigma`] bounds: [`calibrate_imu`](super::calibrate_imu)
    /// refuses a session whose value (with [`ImuCalibOptions::gravity_m_per_s2`]) is above it,
    /// so every guided calibration it returns is within it.
    #[must_use]
    pub fn largest_sigma(&self, gravity_m_per_s2: f64) -> f64 {
        largest(
            self.accel_axis_sigma(gravity_m_per_s2)
                .iter()
                .chain(self.gyro_axis_sigma().iter())
                .copied(),
        )
    }
}

/// [`ImuCalibError::AccelAxisUndetermined`] or [`ImuCalibError::GyroAxisUndetermined`] for
/// the axis whose [`ImuCalibration::accel_axis_sigma`] or [`ImuCalibration::gyro_axis_sigma`]
/// is above [`ImuCalibOptions::max_sigma`], the accelerometer first (its attitudes are the
/// gravity directions the turns are compared with), then the least determined gyro axis.
pub(super) fn check(cal: &ImuCalibration, options: &ImuCalibOptions) -> Result<(), ImuCalibError> {
    let max = options.max_sigma;
    let axes = ["x", "y", "z"];
    let accel = cal.accel_axis_sigma(options.gravity_m_per_s2);
    if let Some(i) = worst(&accel, max) {
        return Err(ImuCalibError::AccelAxisUndetermined {
            axis: axes[i],
            sigma_pct: accel[i] * 100.0,
            max_sigma_pct: max * 100.0,
        });
    }
    if let Some(i) = worst(&cal.gyro_axis_sigma(), max) {
        return Err(ImuCalibError::GyroAxisUndetermined {
            axis: axes[i],
            scale_sigma_pct: cal.gyro_scale_sigma[i] * 100.0,
            axis_sigma_deg: cal.gyro_axis_direction_sigma_rad()[i].to_degrees(),
            max_sigma_pct: max * 100.0,
        });
    }
    Ok(())
}

/// The index of the largest of `sigma` when it is above `max` (a NaN is above it).
fn worst(sigma: &Vector3<f64>, max: f64) -> Option<usize> {
    (0..3)
        .filter(|&i| sigma[i].is_nan() || sigma[i] > max)
        .max_by(|&i, &j| sigma[i].total_cmp(&sigma[j]))
}

#[cfg(test)]
mod tests {
    use nalgebra::{DVector, Matrix3, Vector3};

    use super::super::{ImuCalibMethod, ImuCalibration, NoiseEstimate, accel_model, gyro_model};

    const G: f64 = crate::STANDARD_GRAVITY_M_PER_S2;

    /// A calibration carrying these σ, in the fit's parameter orders
    /// (`[α_yz, α_zy, α_zx, s_x, s_y, s_z, b_x, b_y, b_z]`, `[γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx,
    /// s_x, s_y, s_z]`), as the field docs name them; a gyro bias σ far above every other.
    fn with_sigma(accel: &[f64; 9], gyro: &[f64; 9]) -> ImuCalibration {
        ImuCalibration {
            method: ImuCalibMethod::Guided,
            gyro_bias_rad_per_s: Vector3::zeros(),
            gyro_bias_sigma_rad_per_s: Vector3::repeat(1.0),
            gyro_matrix: Matrix3::identity(),
            gyro_scale_sigma: Vector3::new(gyro[6], gyro[7], gyro[8]),
            gyro_misalignment_sigma_rad: [gyro[0], gyro[1], gyro[2], gyro[3], gyro[4], gyro[5]],
            accel_bias_m_per_s2: Vector3::zeros(),
            accel_bias_sigma_m_per_s2: Vector3::new(accel[6], accel[7], accel[8]),
            accel_matrix: Matrix3::identity(),
            accel_scale_sigma: Vector3::new(accel[3], accel[4], accel[5]),
            accel_misalignment_sigma_rad: [accel[0], accel[1], accel[2]],
            still_intervals: Vec::new(),
            turned_rad: Vector3::zeros(),
            accel_rms_residual: 0.0,
            gyro_rms_residual_rad: 0.0,
            noise: NoiseEstimate {
                gyro_noise_density_rad_per_s_sqrt_hz: 0.0,
                accel_noise_density_m_per_s2_sqrt_hz: 0.0,
                gyro_bias_walk_rad_per_s_sqrt_s: f64::NAN,
                rate_hz: 100.0,
            },
        }
    }

    /// A sensor's model as the fit evaluates it: its matrix and bias from its parameters.
    type Model<'a> = &'a dyn Fn(&DVector<f64>) -> (Matrix3<f64>, Vector3<f64>);

    /// Which axis's reading parameter `k` acts on, found by moving it from `p0` in the model
    /// the fit uses: the column of the matrix it changes (reading `i` is multiplied by column
    /// `i`) or the bias component; and whether it is a bias (m/s², so its share is over g).
    fn axis_of(model: Model, p0: &DVector<f64>, k: usize) -> (usize, bool) {
        let mut p1 = p0.clone();
        p1[k] += 1e-3;
        let ((m0, b0), (m1, b1)) = (model(p0), model(&p1));
        let moved: Vec<(usize, bool)> = (0..3)
            .filter(|&i| m1.column(i) != m0.column(i))
            .map(|i| (i, false))
            .chain(
                (0..3)
                    .filter(|&i| (b1[i] - b0[i]).abs() > 0.0)
                    .map(|i| (i, true)),
            )
            .collect();
        assert_eq!(moved.len(), 1, "parameter {k} moves {moved:?}");
        moved[0]
    }

    /// Per axis, the largest share over the parameters `axis_of` puts on it (moved from the
    /// model's identity, `p0`).
    fn expected(model: Model, p0: &[f64; 9], sigma: &[f64; 9]) -> Vector3<f64> {
        let p0 = DVector::from_column_slice(p0);
        let mut per_axis = Vector3::zeros();
        for (k, s) in sigma.iter().enumerate() {
            let (i, bias) = axis_of(model, &p0, k);
            let share = if bias { s / G } else { *s };
            per_axis[i] = f64::max(per_axis[i], share);
        }
        per_axis
    }

    #[test]
    fn each_axis_takes_the_sigma_of_the_parameters_that_act_on_its_reading() {
        // Distinct σ, each the largest of its axis in one of the cases, biases in m/s².
        let cases: [([f64; 9], [f64; 9]); 3] = [
            (
                [1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4, 0.07, 0.08, 0.09],
                [1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 9e-4],
            ),
            (
                [9e-4, 8e-4, 7e-4, 1e-4, 2e-4, 3e-4, 0.001, 0.002, 0.003],
                [9e-4, 8e-4, 7e-4, 6e-4, 5e-4, 4e-4, 1e-4, 2e-4, 3e-4],
            ),
            (
                [3e-4, 1e-4, 2e-4, 6e-4, 4e-4, 5e-4, 0.0098, 0.049, 0.0196],
                [4e-4, 6e-4, 5e-4, 1e-4, 3e-4, 2e-4, 8e-4, 9e-4, 7e-4],
            ),
        ];
        let gyro = |p: &DVector<f64>| (gyro_model(p), Vector3::zeros());
        for (accel_sigma, gyro_sigma) in &cases {
            let cal = with_sigma(accel_sigma, gyro_sigma);
            let accel = expected(
                &accel_model,
                &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
                accel_sigma,
            );
            let gyro = expected(
                &gyro,
                &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                gyro_sigma,
            );
            assert!(
                (cal.accel_axis_sigma(G) - accel).norm() < 1e-15,
                "{accel_sigma:?}"
            );
            assert!(
                (cal.gyro_axis_sigma() - gyro).norm() < 1e-15,
                "{gyro_sigma:?}"
            );
            // The largest of all eighteen, the accelerometer bias over g, the gyro bias never.
            let all = accel_sigma[..6]
                .iter()
                .chain(gyro_sigma)
                .copied()
                .chain(accel_sigma[6..].iter().map(|b| b / G))
                .fold(0.0, f64::max);
            assert!((cal.largest_sigma(G) - all).abs() < 1e-15, "{all}");
            assert!(cal.largest_sigma(G) < 1.0);
        }
        // The gyro's direction alone: its two angles, not its scale.
        let (accel_sigma, gyro_sigma) = &cases[0];
        let cal = with_sigma(accel_sigma, gyro_sigma);
        let direction = cal.gyro_axis_direction_sigma_rad();
        assert_eq!(direction, Vector3::new(5e-4, 6e-4, 4e-4));
    }

    #[test]
    fn a_nan_sigma_counts_as_infinite() {
        let mut accel = [1e-4; 9];
        let gyro = [1e-4; 9];
        accel[2] = f64::NAN; // α_zx: the accelerometer's z axis
        let cal = with_sigma(&accel, &gyro);
        let per_axis = cal.accel_axis_sigma(G);
        assert!(per_axis.z.is_infinite() && per_axis.x.is_finite() && per_axis.y.is_finite());
        assert!(cal.largest_sigma(G).is_infinite());
        let mut gyro = [1e-4; 9];
        gyro[7] = f64::NAN; // the y scale
        let cal = with_sigma(&[1e-4; 9], &gyro);
        assert!(cal.gyro_axis_sigma().y.is_infinite());
        assert!(cal.gyro_axis_direction_sigma_rad().y.is_finite());
        assert!(cal.largest_sigma(G).is_infinite());
    }
}
