//! Orientations a device reports itself (its own AHRS output), as opposed to sensor samples.
//!
//! # Frame convention
//! Every [`DeviceOrientation`] is `earth_from_body` with the earth frame **NED** (x north,
//! y east, z down), the body frame being the device's own sensor axes, whatever frame the device
//! used on the wire. The conversions, each tested against `crate::rotation`:
//!
//! - **x-IMU3** (`Q`, `R`, `A`, `L`, `E` ASCII messages): x-io's Fusion AHRS reports the
//!   sensor's orientation relative to the earth in the device's "AHRS axes convention", NWU
//!   (x north, y west, z up) by default; that setting is not in the data stream, so NWU is
//!   assumed. The quaternion (`w, x, y, z`) and the row-major rotation matrix are
//!   `earth_from_body` (NWU); the Euler angles `roll, pitch, yaw` (degrees) are the intrinsic
//!   Z-Y-X angles of that same rotation, `Rz(yaw)·Ry(pitch)·Rx(roll)`.
//! - **Adafruit AHRS viewer lines** (`adafruit/Adafruit_AHRS` examples with the
//!   `Adafruit_Mahony` or `Adafruit_Madgwick` filter): the filter quaternion maps sensor
//!   coordinates to an earth frame whose z is along the measured specific force (up) and whose x
//!   is along the horizontal magnetic field (magnetic north), i.e. NWU; `Quaternion: w, x, y, z`
//!   prints it scalar first. `Orientation: heading, pitch, roll` (degrees) prints the intrinsic
//!   Z-Y-X angles of that quaternion, with the library's `getYaw()` adding 180° to the yaw:
//!   `earth_from_body (NWU) = Rz(heading − 180°)·Ry(pitch)·Rx(roll)`. (`Adafruit_NXPSensorFusion`
//!   reports its angles in another convention; only the Mahony/Madgwick one is implemented.)
//!
//! NWU to NED is a half turn about north: `earth_from_body (NED) = Rx(π) ⊗ earth_from_body (NWU)`.

use nalgebra::{UnitQuaternion, Vector3};

/// Which kind of device message an orientation came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationSource {
    /// x-IMU3 quaternion message (`Q`, also the quaternion of `L` and `E` messages).
    XImu3Quaternion,
    /// x-IMU3 rotation matrix message (`R`).
    XImu3RotationMatrix,
    /// x-IMU3 Euler angles message (`A`).
    XImu3Euler,
    /// Adafruit AHRS `Quaternion: w, x, y, z` line.
    AdafruitQuaternion,
    /// Adafruit AHRS `Orientation: heading, pitch, roll` line.
    AdafruitOrientation,
}

impl OrientationSource {
    /// A short label for the status line.
    pub fn label(self) -> &'static str {
        match self {
            Self::XImu3Quaternion => "x-IMU3 quaternion",
            Self::XImu3RotationMatrix => "x-IMU3 rotation matrix",
            Self::XImu3Euler => "x-IMU3 Euler angles",
            Self::AdafruitQuaternion => "Adafruit Quaternion:",
            Self::AdafruitOrientation => "Adafruit Orientation:",
        }
    }
}

/// An orientation the device computed itself (see the module docs for the frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceOrientation {
    /// Time, seconds: the device's timestamp where the protocol has one (x-IMU3), else the
    /// time of the latest sensor sample, else synthesised at the assumed rate.
    pub time_secs: f64,
    /// `earth_from_body`, earth NED.
    pub earth_from_body: UnitQuaternion<f64>,
    /// The message it came from.
    pub source: OrientationSource,
}

/// `ned_from_nwu`: the half turn about north that maps NWU coordinates to NED ones.
pub fn ned_from_nwu() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// `earth_from_body` (NED) from `earth_from_body` in NWU.
pub fn ned_from_nwu_orientation(earth_nwu_from_body: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    ned_from_nwu() * earth_nwu_from_body
}

/// `earth_from_body` (NED) for x-IMU3 Euler angles `roll, pitch, yaw` in degrees (NWU,
/// intrinsic Z-Y-X).
pub fn ximu3_euler_deg_to_ned(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> UnitQuaternion<f64> {
    ned_from_nwu_orientation(&crate::rotation::quat_from_ypr(
        yaw_deg.to_radians(),
        pitch_deg.to_radians(),
        roll_deg.to_radians(),
    ))
}

/// `earth_from_body` (NED) for an Adafruit `Orientation: heading, pitch, roll` line, degrees
/// (Mahony/Madgwick: heading is the NWU yaw + 180°).
pub fn adafruit_orientation_deg_to_ned(
    heading_deg: f64,
    pitch_deg: f64,
    roll_deg: f64,
) -> UnitQuaternion<f64> {
    ned_from_nwu_orientation(&crate::rotation::quat_from_ypr(
        (heading_deg - 180.0).to_radians(),
        pitch_deg.to_radians(),
        roll_deg.to_radians(),
    ))
}
