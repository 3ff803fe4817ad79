//! Sensor grades from datasheets, and the benchmark cells (motion × condition) built on them.
//!
//! A [`SensorGrade`] holds a part's error figures in the datasheet's own units (the unit is in
//! every field name, so each figure can be checked against its source); [`SensorGrade::draw`]
//! turns them into the simulator's SI parameters, drawing per-axis values with a seed.
//! [`sweep_cells`] is the sensor-grade sweep: every grade × a set of motion/condition cells,
//! each a [`SimConfig`], used by the `sim_sweep` example and by tests.
//!
//! Choices that are not datasheet figures, and why:
//! - **Turn-on gyro bias** is the *residual* after the start-up offset subtraction that
//!   firmware does (averaging the gyro while still): the raw zero-rate tolerance (±5–30 °/s)
//!   is far beyond any filter's bias range. The residual taken is the datasheet's zero-rate
//!   change with temperature over a 5 K warm-up after that subtraction, capped at 1.5 °/s.
//! - **Accelerometer bias** is likewise a residual after a one-time calibration: the zero-g
//!   change with temperature over 10 K (the ambient change since calibration).
//! - **Bias instability** `B` (the flat floor of the Allan deviation) is simulated as a random
//!   walk of the bias with `walk = B / √(100 s)`: the bias drifts by `B` (1σ) in 100 s, about
//!   one run. Consumer datasheets give no bias instability; their values are the typical
//!   Allan floors reported for the part class, marked as such.
//! - Per-axis values: each magnitude is uniform in `[0.5, 1]` × the figure with a random sign
//!   (so each grade's errors are actually present); each cross-axis entry is uniform in
//!   `[−1, 1]` × the figure.
//! - The magnetometer is taken as calibrated (no hard or soft iron): this sweep is about the
//!   fusion, not the calibration.

use super::{LinearAccelEpisode, MagDisturbance, MotionConfig, Prng, RestPeriod, SimConfig};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// One sensor grade: the error figures of a part (or of a part class), in datasheet units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorGrade {
    /// Short name for the command line (`"mpu9250"`).
    pub name: &'static str,
    /// The parts, as shown in tables (`"MPU-9250 (AK8963)"`).
    pub label: &'static str,
    /// Gyro white-noise density, °/s/√Hz.
    pub gyro_noise_deg_per_s_sqrt_hz: f64,
    /// Gyro bias instability (Allan floor), °/h.
    pub gyro_bias_instability_deg_per_h: f64,
    /// Residual turn-on gyro bias per axis (largest magnitude), °/s.
    pub gyro_turn_on_bias_deg_per_s: f64,
    /// Gyro sensitivity (scale) error per axis (largest magnitude), relative.
    pub gyro_scale_error: f64,
    /// Gyro cross-axis sensitivity (largest magnitude of each off-diagonal entry), relative.
    pub gyro_cross_axis: f64,
    /// Accelerometer white-noise density, µg/√Hz.
    pub accel_noise_ug_per_sqrt_hz: f64,
    /// Residual accelerometer bias per axis (largest magnitude), mg.
    pub accel_bias_mg: f64,
    /// Accelerometer sensitivity error per axis (largest magnitude), relative.
    pub accel_scale_error: f64,
    /// Accelerometer cross-axis sensitivity (largest off-diagonal magnitude), relative.
    pub accel_cross_axis: f64,
    /// Magnetometer noise, standard deviation per axis and reading, µT.
    pub mag_noise_ut: f64,
    /// Magnetometer output rate, Hz (for the sample-and-hold cell).
    pub mag_rate_hz: f64,
    /// Magnetometer quantisation step, µT/LSB.
    pub mag_quantisation_ut: f64,
}

/// The sensor error terms of one simulated part, drawn from a grade (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawnErrors {
    /// Turn-on gyro bias, rad/s.
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// Gyro bias random walk, rad/s/√s.
    pub gyro_bias_walk_rad_per_s_sqrt_s: f64,
    /// Gyro white-noise density, rad/s/√Hz.
    pub gyro_noise_density_rad_per_s_sqrt_hz: f64,
    /// Gyro scale error per axis, relative.
    pub gyro_scale_error: Vector3<f64>,
    /// Gyro cross-axis matrix (zero diagonal), relative.
    pub gyro_cross_axis: Matrix3<f64>,
    /// Accelerometer white-noise density, m/s²/√Hz.
    pub accel_noise_density_m_per_s2_sqrt_hz: f64,
    /// Accelerometer bias, m/s².
    pub accel_bias_m_per_s2: Vector3<f64>,
    /// Accelerometer scale error per axis, relative.
    pub accel_scale_error: Vector3<f64>,
    /// Accelerometer cross-axis matrix (zero diagonal), relative.
    pub accel_cross_axis: Matrix3<f64>,
    /// Magnetometer noise per axis, µT.
    pub mag_noise_ut: f64,
    /// Magnetometer quantisation step, µT.
    pub mag_quantisation_ut: f64,
}

/// One micro-g in m/s².
const UG_M_PER_S2: f64 = 1e-6 * crate::STANDARD_GRAVITY_M_PER_S2;

/// The random walk that drifts by the bias instability (1σ) over this time, seconds.
pub const BIAS_INSTABILITY_TIME_SECS: f64 = 100.0;

/// The grades of the sweep, in table order.
pub const GRADES: &[SensorGrade] = &[
    // InvenSense "MPU-6000 and MPU-6050 Product Specification Revision 3.4" with a Honeywell
    // "HMC5883L 3-Axis Digital Compass IC" datasheet magnetometer (the usual GY-86-style board),
    // so 9D is possible.
    SensorGrade {
        name: "mpu6050",
        label: "MPU-6050 + HMC5883L",
        // Gyro "Rate Noise Spectral Density 0.005 °/s/√Hz".
        gyro_noise_deg_per_s_sqrt_hz: 0.005,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 20.0,
        // "ZRO Variation Over Temperature ±20 °/s" over −40…85 °C = 0.16 °/s/K; 5 K: 0.8 °/s.
        gyro_turn_on_bias_deg_per_s: 0.8,
        // "Sensitivity Scale Factor Tolerance ±3 %".
        gyro_scale_error: 0.03,
        // "Cross-Axis Sensitivity ±2 %".
        gyro_cross_axis: 0.02,
        // "Noise Power Spectral Density 400 µg/√Hz".
        accel_noise_ug_per_sqrt_hz: 400.0,
        // "Zero-G Level Change vs. Temperature ±35 mg" (X, Y) over −40…85 °C = 0.28 mg/K; 10 K.
        accel_bias_mg: 2.8,
        // "Initial Calibration Tolerance ±3 %".
        accel_scale_error: 0.03,
        // "Cross-Axis Sensitivity ±2 %".
        accel_cross_axis: 0.02,
        // HMC5883L "Noise Floor 2 milli-gauss" (1σ) = 0.2 µT.
        mag_noise_ut: 0.2,
        // HMC5883L continuous-measurement output rate up to 75 Hz.
        mag_rate_hz: 75.0,
        // HMC5883L default gain 1090 LSB/gauss = 0.092 µT/LSB.
        mag_quantisation_ut: 0.092,
    },
    // InvenSense "MPU-9250 Product Specification Revision 1.1" (AK8963 magnetometer inside).
    SensorGrade {
        name: "mpu9250",
        label: "MPU-9250 (AK8963)",
        // Gyro "Rate Noise Spectral Density 0.01 °/s/√Hz".
        gyro_noise_deg_per_s_sqrt_hz: 0.01,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 20.0,
        // "ZRO Variation Over Temperature ±30 °/s" over −40…85 °C = 0.24 °/s/K; 5 K: 1.2 °/s.
        gyro_turn_on_bias_deg_per_s: 1.2,
        // "Sensitivity Scale Factor Tolerance ±3 %".
        gyro_scale_error: 0.03,
        // "Cross-Axis Sensitivity ±2 %".
        gyro_cross_axis: 0.02,
        // "Noise Power Spectral Density 300 µg/√Hz".
        accel_noise_ug_per_sqrt_hz: 300.0,
        // "Zero-G Level Change vs. Temperature ±1.5 mg/°C" (X, Y); 10 K.
        accel_bias_mg: 15.0,
        // "Initial Tolerance ±3 %".
        accel_scale_error: 0.03,
        // "Cross-Axis Sensitivity ±2 %".
        accel_cross_axis: 0.02,
        // No noise figure in the specification: about 2 LSB, as commonly observed.
        mag_noise_ut: 0.3,
        // AK8963 continuous measurement mode 2: 100 Hz.
        mag_rate_hz: 100.0,
        // "Sensitivity Scale Factor 0.15 µT/LSB" (16-bit output).
        mag_quantisation_ut: 0.15,
    },
    // TDK InvenSense "ICM-20948 Datasheet DS-000189 Revision 1.3" (AK09916 magnetometer inside).
    SensorGrade {
        name: "icm20948",
        label: "ICM-20948 (AK09916)",
        // Gyro "Noise Spectral Density 0.015 dps/√Hz".
        gyro_noise_deg_per_s_sqrt_hz: 0.015,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 10.0,
        // "ZRO Variation vs. Temperature ±0.05 dps/°C"; 5 K: 0.25 °/s.
        gyro_turn_on_bias_deg_per_s: 0.25,
        // "Initial Tolerance ±1.5 %" (sensitivity).
        gyro_scale_error: 0.015,
        // "Cross-Axis Sensitivity ±2 %".
        gyro_cross_axis: 0.02,
        // Accel "Noise Spectral Density 230 µg/√Hz".
        accel_noise_ug_per_sqrt_hz: 230.0,
        // "Zero-G Level Change vs. Temperature ±0.80 mg/°C"; 10 K.
        accel_bias_mg: 8.0,
        // "Initial Tolerance, Component-level ±0.5 %".
        accel_scale_error: 0.005,
        // "Cross-Axis Sensitivity ±2 %".
        accel_cross_axis: 0.02,
        // No noise figure in the datasheet: about 2 LSB.
        mag_noise_ut: 0.3,
        // AK09916 continuous measurement mode 4: 100 Hz.
        mag_rate_hz: 100.0,
        // "Sensitivity Scale Factor 0.15 µT/LSB".
        mag_quantisation_ut: 0.15,
    },
    // STMicroelectronics "LSM9DS1 iNEMO inertial module: 3D accelerometer, 3D gyroscope, 3D
    // magnetometer" datasheet DocID025715 Rev 3. Figures marked "assumed" are well-known values
    // of the part not re-checked against the datasheet here.
    SensorGrade {
        name: "lsm9ds1",
        label: "LSM9DS1",
        // Assumed: no rate-noise density in the checked table; a typical figure of ST's parts of
        // that generation.
        gyro_noise_deg_per_s_sqrt_hz: 0.02,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 20.0,
        // Assumed zero-rate change ±0.05 dps/°C; 5 K: 0.25 °/s.
        gyro_turn_on_bias_deg_per_s: 0.25,
        // Assumed sensitivity tolerance ±3 %.
        gyro_scale_error: 0.03,
        // Assumed cross-axis ±2 % (typical of MEMS gyros of the generation).
        gyro_cross_axis: 0.02,
        // Assumed 200 µg/√Hz.
        accel_noise_ug_per_sqrt_hz: 200.0,
        // Assumed zero-g change ±0.5 mg/°C; 10 K.
        accel_bias_mg: 5.0,
        // Assumed sensitivity tolerance ±2 %.
        accel_scale_error: 0.02,
        // Assumed cross-axis ±2 %.
        accel_cross_axis: 0.02,
        // Assumed 0.3 µT rms at ±4 gauss.
        mag_noise_ut: 0.3,
        // Magnetometer output data rate up to 80 Hz.
        mag_rate_hz: 80.0,
        // "0.14 mgauss/LSB" at ±4 gauss = 0.014 µT/LSB.
        mag_quantisation_ut: 0.014,
    },
    // Bosch Sensortec "BMI270 Data sheet BST-BMI270-DS000" with a Bosch "BMM150 Geomagnetic
    // Sensor Data sheet" magnetometer.
    SensorGrade {
        name: "bmi270",
        label: "BMI270 + BMM150",
        // Performance mode "typ. < 7 mdps/√Hz".
        gyro_noise_deg_per_s_sqrt_hz: 0.007,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 5.0,
        // Assumed zero-rate temperature drift ±0.02 °/s/K; 5 K: 0.1 °/s.
        gyro_turn_on_bias_deg_per_s: 0.1,
        // Sensitivity error after the built-in CRT, assumed ±0.4 %.
        gyro_scale_error: 0.004,
        // Assumed cross-axis ±1 %.
        gyro_cross_axis: 0.01,
        // "0.16 mg/√Hz".
        accel_noise_ug_per_sqrt_hz: 160.0,
        // Assumed zero-g temperature drift ±0.25 mg/K; 10 K.
        accel_bias_mg: 2.5,
        // Assumed sensitivity error ±0.4 %.
        accel_scale_error: 0.004,
        // Assumed cross-axis ±1 %.
        accel_cross_axis: 0.01,
        // BMM150 "high accuracy" preset: 0.3 µT rms at 20 Hz.
        mag_noise_ut: 0.3,
        // BMM150 "high accuracy" preset output rate 20 Hz.
        mag_rate_hz: 20.0,
        // BMM150 resolution 0.3 µT.
        mag_quantisation_ut: 0.3,
    },
    // Bosch Sensortec "BNO055 Intelligent 9-axis absolute orientation sensor" data sheet, raw
    // sensors (BMI055-class accelerometer and gyro, BMM150 magnetometer); the gyro figures are
    // those of the BMG160 gyro inside.
    SensorGrade {
        name: "bno055",
        label: "BNO055 raw (BMI055 + BMM150)",
        // Gyro "Noise density 0.014 °/s/√Hz".
        gyro_noise_deg_per_s_sqrt_hz: 0.014,
        // Not in the datasheet: typical Allan floor of the part class.
        gyro_bias_instability_deg_per_h: 15.0,
        // "Zero-rate offset over temperature 0.015 °/s/K"; 5 K: 0.075 °/s.
        gyro_turn_on_bias_deg_per_s: 0.075,
        // "Sensitivity tolerance ±1 %" (assumed, from the BMG160 class).
        gyro_scale_error: 0.01,
        // "Cross-axis sensitivity ±1 %" (assumed).
        gyro_cross_axis: 0.01,
        // Accel "Noise density 150 µg/√Hz".
        accel_noise_ug_per_sqrt_hz: 150.0,
        // Assumed zero-g temperature drift ±1 mg/K; 10 K.
        accel_bias_mg: 10.0,
        // Assumed sensitivity tolerance ±2 %.
        accel_scale_error: 0.02,
        // Assumed cross-axis ±1 %.
        accel_cross_axis: 0.01,
        // BMM150 "regular" preset: 0.6 µT rms.
        mag_noise_ut: 0.6,
        // BNO055 magnetometer default output rate in non-fusion modes: 20 Hz.
        mag_rate_hz: 20.0,
        // BMM150 resolution 0.3 µT.
        mag_quantisation_ut: 0.3,
    },
    // An industrial-grade MEMS IMU like the one of the BROAD dataset: a class, not one part;
    // the figures are of the Xsens MTi-600 / Analog Devices ADIS16470 class, taken as stated in
    // the benchmark's brief (noise 0.003–0.005 °/s/√Hz, a few °/h, turn-on residual 0.1 °/s),
    // factory-calibrated scale and alignment.
    SensorGrade {
        name: "industrial",
        label: "Industrial MEMS (BROAD-like)",
        gyro_noise_deg_per_s_sqrt_hz: 0.004,
        gyro_bias_instability_deg_per_h: 3.0,
        gyro_turn_on_bias_deg_per_s: 0.1,
        gyro_scale_error: 0.001,
        gyro_cross_axis: 0.0005,
        accel_noise_ug_per_sqrt_hz: 60.0,
        accel_bias_mg: 1.0,
        accel_scale_error: 0.001,
        accel_cross_axis: 0.0005,
        mag_noise_ut: 0.1,
        mag_rate_hz: 100.0,
        mag_quantisation_ut: 0.0,
    },
];

/// An error-free sensor with little white noise (0.002 °/s/√Hz, 20 µg/√Hz, 0.05 µT; no bias,
/// scale or cross-axis error, no quantisation), for checks of conventions: every filter
/// should be accurate on it. Not in [`GRADES`].
pub const CLEAN: SensorGrade = SensorGrade {
    name: "clean",
    label: "Clean (no sensor errors)",
    gyro_noise_deg_per_s_sqrt_hz: 0.002,
    gyro_bias_instability_deg_per_h: 0.0,
    gyro_turn_on_bias_deg_per_s: 0.0,
    gyro_scale_error: 0.0,
    gyro_cross_axis: 0.0,
    accel_noise_ug_per_sqrt_hz: 20.0,
    accel_bias_mg: 0.0,
    accel_scale_error: 0.0,
    accel_cross_axis: 0.0,
    mag_noise_ut: 0.05,
    mag_rate_hz: 100.0,
    mag_quantisation_ut: 0.0,
};

/// The grade called `name` (case-insensitive), if any.
pub fn grade(name: &str) -> Option<&'static SensorGrade> {
    GRADES.iter().find(|g| g.name.eq_ignore_ascii_case(name))
}

fn signed(rng: &mut Prng, magnitude: f64) -> f64 {
    let m = magnitude * rng.uniform_in(0.5, 1.0);
    if rng.uniform() < 0.5 { -m } else { m }
}

fn signed_vec(rng: &mut Prng, magnitude: f64) -> Vector3<f64> {
    Vector3::new(
        signed(rng, magnitude),
        signed(rng, magnitude),
        signed(rng, magnitude),
    )
}

fn cross(rng: &mut Prng, magnitude: f64) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            if i != j {
                m[(i, j)] = magnitude * rng.uniform_in(-1.0, 1.0);
            }
        }
    }
    m
}

impl SensorGrade {
    /// Draw one part's errors from this grade, deterministically in `seed` (see the module
    /// docs for the distributions).
    pub fn draw(&self, seed: u64) -> DrawnErrors {
        let mut rng = Prng::stream(seed, 0x6772_6164); // "grad"
        let deg = std::f64::consts::PI / 180.0;
        DrawnErrors {
            gyro_bias_rad_per_s: signed_vec(&mut rng, self.gyro_turn_on_bias_deg_per_s * deg),
            gyro_bias_walk_rad_per_s_sqrt_s: self.gyro_bias_instability_deg_per_h * deg
                / 3600.0
                / BIAS_INSTABILITY_TIME_SECS.sqrt(),
            gyro_noise_density_rad_per_s_sqrt_hz: self.gyro_noise_deg_per_s_sqrt_hz * deg,
            gyro_scale_error: signed_vec(&mut rng, self.gyro_scale_error),
            gyro_cross_axis: cross(&mut rng, self.gyro_cross_axis),
            accel_noise_density_m_per_s2_sqrt_hz: self.accel_noise_ug_per_sqrt_hz * UG_M_PER_S2,
            accel_bias_m_per_s2: signed_vec(&mut rng, self.accel_bias_mg * 1e3 * UG_M_PER_S2),
            accel_scale_error: signed_vec(&mut rng, self.accel_scale_error),
            accel_cross_axis: cross(&mut rng, self.accel_cross_axis),
            mag_noise_ut: self.mag_noise_ut,
            mag_quantisation_ut: self.mag_quantisation_ut,
        }
    }

    /// `base` with this grade's errors (drawn with `base.seed`) applied.
    pub fn apply(&self, base: SimConfig) -> SimConfig {
        let e = self.draw(base.seed);
        SimConfig {
            gyro_bias_rad_per_s: e.gyro_bias_rad_per_s,
            gyro_bias_walk_rad_per_s_sqrt_s: e.gyro_bias_walk_rad_per_s_sqrt_s,
            gyro_noise_density_rad_per_s_sqrt_hz: e.gyro_noise_density_rad_per_s_sqrt_hz,
            gyro_scale_error: e.gyro_scale_error,
            gyro_cross_axis: e.gyro_cross_axis,
            accel_noise_density_m_per_s2_sqrt_hz: e.accel_noise_density_m_per_s2_sqrt_hz,
            accel_bias_m_per_s2: e.accel_bias_m_per_s2,
            accel_scale_error: e.accel_scale_error,
            accel_cross_axis: e.accel_cross_axis,
            mag_noise_ut: e.mag_noise_ut,
            mag_quantisation_ut: e.mag_quantisation_ut,
            ..base
        }
    }
}

/// One cell of the sweep: a grade, a condition and the configuration to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepCell {
    /// The grade's [`SensorGrade::name`].
    pub grade: &'static str,
    /// The cell's name (`"slow-rests"`).
    pub cell: &'static str,
    /// The simulator configuration.
    pub config: SimConfig,
}

/// Length of every cell, seconds.
pub const CELL_DURATION_SECS: f64 = 90.0;

/// Motion speeds of the cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Speed {
    /// Per-axis peak 0.75 rad/s (mean |ω| ≈ 30 °/s), 0.02–0.2 Hz.
    Slow,
    /// Per-axis peak 3.0 rad/s (peaks of |ω| ≈ 200 °/s), 0.05–0.6 Hz.
    Fast,
    /// Hand-held: per-axis peak 1.6 rad/s (mean |ω| ≈ 65 °/s), 0.05–4 Hz (tremor), plus
    /// gentle linear acceleration.
    Shaky,
}

fn rests(with: bool) -> Vec<RestPeriod> {
    if !with {
        return Vec::new();
    }
    // 2.5 s at the start and every 30 s.
    (0..3)
        .map(|i| RestPeriod {
            start_secs: 30.0 * f64::from(i),
            duration_secs: 2.5,
        })
        .collect()
}

fn motion(speed: Speed, with_rests: bool) -> MotionConfig {
    let (amplitude_rad_per_s, components_per_axis, min_frequency_hz, max_frequency_hz) = match speed
    {
        Speed::Slow => (0.75, 4, 0.02, 0.2),
        Speed::Fast => (3.0, 5, 0.05, 0.6),
        Speed::Shaky => (1.6, 8, 0.05, 4.0),
    };
    MotionConfig {
        amplitude_rad_per_s,
        steady_fraction: 0.4,
        components_per_axis,
        min_frequency_hz,
        max_frequency_hz,
        rest_periods: rests(with_rests),
        ramp_secs: 0.5,
    }
}

/// Gentle hand-held linear acceleration over the whole run: three sinusoids along different
/// directions (0.3–1.7 Hz), ±0.8 m/s² together at most.
fn gentle_linear_accel(duration_secs: f64) -> Vec<LinearAccelEpisode> {
    [
        (0.35, 0.31, Vector3::new(1.0, 0.2, 0.0)),
        (0.25, 0.93, Vector3::new(-0.3, 1.0, 0.4)),
        (0.2, 1.7, Vector3::new(0.2, -0.1, 1.0)),
    ]
    .into_iter()
    .map(
        |(amplitude_m_per_s2, frequency_hz, direction_ned)| LinearAccelEpisode {
            start_secs: 0.0,
            duration_secs,
            amplitude_m_per_s2,
            frequency_hz,
            direction_ned,
        },
    )
    .collect()
}

/// Strong linear-acceleration disturbances: four episodes of 2–5 m/s², 4 s each, 1–2.5 Hz.
fn strong_linear_accel() -> Vec<LinearAccelEpisode> {
    [
        (12.0, 2.0, 1.0, Vector3::new(1.0, 0.0, 0.0)),
        (32.0, 3.0, 1.5, Vector3::new(0.0, 1.0, 0.3)),
        (52.0, 4.0, 2.0, Vector3::new(0.3, -0.4, 1.0)),
        (72.0, 5.0, 2.5, Vector3::new(-1.0, 1.0, 0.0)),
    ]
    .into_iter()
    .map(
        |(start_secs, amplitude_m_per_s2, frequency_hz, direction_ned)| LinearAccelEpisode {
            start_secs,
            duration_secs: 4.0,
            amplitude_m_per_s2,
            frequency_hz,
            direction_ned,
        },
    )
    .collect()
}

/// Two 8-second earth-fixed extra fields of 30 and 35 µT (a magnet, a steel desk).
fn mag_disturbances() -> Vec<MagDisturbance> {
    vec![
        MagDisturbance {
            start_secs: 20.0,
            duration_secs: 8.0,
            field_ned_ut: Vector3::new(20.0, -15.0, 16.0),
        },
        MagDisturbance {
            start_secs: 55.0,
            duration_secs: 8.0,
            // Its norm change (−36 %) and dip change (−27°) are both detectable: a disturbance
            // that keeps norm and dip within a few percent and degrees is invisible to every
            // filter of the comparison, and would only measure the disturbance itself.
            field_ned_ut: Vector3::new(-10.0, 22.0, -25.0),
        },
    ]
}

/// The names of the cells, in order: `slow-rests`, `slow-norest`, `fast-rests`,
/// `fast-norest`, `shaky-rests`, `shaky-norest`, `linacc`, `magdist`, `maghold`, `rate50`,
/// `rate1000`.
pub const CELLS: &[&str] = &[
    "slow-rests",
    "slow-norest",
    "fast-rests",
    "fast-norest",
    "shaky-rests",
    "shaky-norest",
    "linacc",
    "magdist",
    "maghold",
    "rate50",
    "rate1000",
];

/// The configuration of cell `cell` for `grade` (`None` for an unknown cell name).
///
/// Every cell lasts [`CELL_DURATION_SECS`] and starts from a random orientation; its random seed is
/// fixed per grade and cell, so per-axis errors differ between cells (and grades). Cells:
/// - `slow-*`, `fast-*`, `shaky-*`: the three motions, with rests (2.5 s at 0, 30 and 60 s)
///   or none at all; slow and shaky at 100 Hz, fast at 200 Hz; shaky adds gentle linear
///   acceleration (±0.8 m/s²) over the whole run;
/// - `linacc`: slow motion with rests and four 2–5 m/s² episodes, 100 Hz;
/// - `magdist`: slow motion with rests and two 8 s earth-fixed extra fields, 100 Hz;
/// - `maghold`: shaky without rests, magnetometer sample-and-hold at the part's rate, 100 Hz;
/// - `rate50`: shaky with rests at 50 Hz; `rate1000`: fast without rests at 1000 Hz.
pub fn cell_config(grade: &SensorGrade, cell: &str) -> Option<SimConfig> {
    cell_config_in_set(grade, cell, 0)
}

/// [`cell_config`] with the PRNG seeds of seed set `set`: set 0 is the benchmark's table; other
/// sets draw other motions, noise and parts for the same grade and cell (a filter's parameters
/// are chosen on set 1 and scored on set 0, so the table is never the data they were tuned on).
pub fn cell_config_in_set(grade: &SensorGrade, cell: &str, set: u64) -> Option<SimConfig> {
    let index = CELLS.iter().position(|c| *c == cell)?;
    let grade_index = GRADES
        .iter()
        .position(|g| g.name == grade.name)
        .unwrap_or(99);
    let seed = 1000 + 100 * grade_index as u64 + index as u64 + 10_000 * set;
    let d = CELL_DURATION_SECS;
    let (speed, with_rests, rate_hz) = match cell {
        "slow-rests" | "linacc" | "magdist" => (Speed::Slow, true, 100.0),
        "slow-norest" => (Speed::Slow, false, 100.0),
        "fast-rests" => (Speed::Fast, true, 200.0),
        "fast-norest" => (Speed::Fast, false, 200.0),
        "shaky-rests" => (Speed::Shaky, true, 100.0),
        "shaky-norest" | "maghold" => (Speed::Shaky, false, 100.0),
        "rate50" => (Speed::Shaky, true, 50.0),
        _ => (Speed::Fast, false, 1000.0),
    };
    let mut rng = Prng::stream(seed, 0x6365_6c6c); // "cell"
    let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal());
    let angle = rng.uniform_in(0.0, std::f64::consts::PI);
    let initial_earth_from_body = if axis.norm() > 1e-9 {
        UnitQuaternion::from_scaled_axis(axis.normalize() * angle)
    } else {
        UnitQuaternion::identity()
    };
    let base = SimConfig {
        duration_secs: d,
        rate_hz,
        seed,
        motion: motion(speed, with_rests),
        initial_earth_from_body,
        mag_rate_hz: (cell == "maghold").then_some(grade.mag_rate_hz),
        mag_disturbances: if cell == "magdist" {
            mag_disturbances()
        } else {
            Vec::new()
        },
        linear_accel_episodes: match (cell, speed) {
            ("linacc", _) => strong_linear_accel(),
            (_, Speed::Shaky) => gentle_linear_accel(d),
            _ => Vec::new(),
        },
        ..SimConfig::default()
    };
    Some(grade.apply(base))
}

/// Every grade × every cell, in table order (grades outer).
pub fn sweep_cells() -> Vec<SweepCell> {
    GRADES
        .iter()
        .flat_map(|g| {
            CELLS.iter().filter_map(move |&c| {
                cell_config(g, c).map(|config| SweepCell {
                    grade: g.name,
                    cell: c,
                    config,
                })
            })
        })
        .collect()
}
