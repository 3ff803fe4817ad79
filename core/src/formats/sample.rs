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
