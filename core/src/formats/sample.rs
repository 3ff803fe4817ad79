use nalgebra::Vector3;

/// One time step of IMU data in SI units, body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Time since the start of the recording (or the device's clock), seconds.
    pub time_secs: f64,
    /// Angular rate, rad/s.
    pub gyro_rad_per_s: Option<Vector3<f64>>,
    /// Specific force (reads +1 g up at rest), m/s².
    pub accel_m_per_s2: Option<Vector3<f64>>,
    /// Magnetic flux density, µT.
    pub mag_ut: Option<Vector3<f64>>,
}

impl ImuSample {
    /// A sample with a magnetometer reading only (a magnetometer dump, or a magnetometer
    /// message that arrives on its own).
    #[must_use]
    pub const fn mag_only(time_secs: f64, mag_ut: Vector3<f64>) -> Self {
        Self {
            time_secs,
            gyro_rad_per_s: None,
            accel_m_per_s2: None,
            mag_ut: Some(mag_ut),
        }
    }
}

/// Which sensors a recording or stream carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Sensors {
    /// Gyroscope present.
    pub gyro: bool,
    /// Accelerometer present.
    pub accel: bool,
    /// Magnetometer present.
    pub mag: bool,
}
