//! Sensor-to-body axis remaps: the 24 right-handed ways a sensor's axes can be aligned with
//! the body's (axis permutations with signs, determinant +1), one per sensor, and a runner that
//! applies them and expresses the result in a chosen earth frame.
//!
//! A remap is named by what each body axis is in sensor axes, body x first: `"+x+y+z"` is the
//! identity, `"-y+x+z"` means `body_x = −sensor_y`, `body_y = +sensor_x`, `body_z =
//! +sensor_z` (a 90° turn about z), as x-io Fusion's `FusionAxesAlignment` (`NYPXPZ`, which
//! [`AxisRemap::parse`] also accepts). As a matrix, `v_body = body_from_sensor · v_sensor`.
//!
//! Boards often mount the magnetometer with axes different from the accelerometer's and
//! gyro's (e.g. the MPU-9250's AK8963: `body = (+y, +x, −z)` of the magnetometer), hence a
//! [`SensorRemap`] with one remap per sensor.

use super::{EarthFrame, OrientationFilter, feed_sample};
use crate::formats::ImuSample;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use thiserror::Error;

/// Why a remap name was not accepted.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RemapError {
    /// Not three signed axes.
    #[error(
        "axis remap `{text}` is not three signed axes such as +x+y+z or -y+x+z (or Fusion's NYPXPZ)"
    )]
    Syntax {
        /// The text given.
        text: String,
    },
    /// An axis appears twice.
    #[error("axis remap `{text}` uses a sensor axis twice")]
    RepeatedAxis {
        /// The text given.
        text: String,
    },
    /// A reflection, not a rotation (determinant −1).
    #[error("axis remap `{text}` is left-handed (a mirror image); flip one sign")]
    LeftHanded {
        /// The text given.
        text: String,
    },
}

/// One of the 24 right-handed axis remaps: `body[i] = sign[i] · sensor[axis[i]]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AxisRemap {
    /// Which sensor axis (0 = x, 1 = y, 2 = z) each body axis is.
    axis: [u8; 3],
    /// Whether each body axis is the negated sensor axis.
    negate: [bool; 3],
}

impl Default for AxisRemap {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// The sign of a permutation of (0, 1, 2): +1 even, −1 odd.
fn permutation_sign(axis: [u8; 3]) -> i32 {
    let mut inversions = 0;
    for i in 0..3 {
        for j in i + 1..3 {
            if axis[i] > axis[j] {
                inversions += 1;
            }
        }
    }
    if inversions % 2 == 0 { 1 } else { -1 }
}

impl AxisRemap {
    /// `"+x+y+z"`: body axes are the sensor axes.
    pub const IDENTITY: Self = Self {
        axis: [0, 1, 2],
        negate: [false; 3],
    };

    fn is_right_handed(self) -> bool {
        let flips = self.negate.iter().filter(|n| **n).count() as i32;
        let sign = if flips % 2 == 0 { 1 } else { -1 };
        permutation_sign(self.axis) * sign == 1
    }

    /// All 24 right-handed remaps, identity first (permutations in the order xyz, xzy, yxz,
    /// yzx, zxy, zyx, each with its four sign patterns).
    pub fn all() -> Vec<Self> {
        const PERMUTATIONS: [[u8; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut out = Vec::with_capacity(24);
        for axis in PERMUTATIONS {
            for bits in 0..8u8 {
                let r = Self {
                    axis,
                    negate: [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0],
                };
                if r.is_right_handed() {
                    out.push(r);
                }
            }
        }
        out
    }

    /// The name, `"+x+y+z"` style (body x, y, z in sensor axes).
    pub fn name(self) -> String {
        let mut s = String::with_capacity(6);
        for i in 0..3 {
            s.push(if self.negate[i] { '-' } else { '+' });
            s.push(match self.axis[i] {
                0 => 'x',
                1 => 'y',
                _ => 'z',
            });
        }
        s
    }

    /// Parse a name: three signed axes, case-insensitive, spaces and commas ignored: `+x+y+z`,
    /// `-y,+x,+z`, `-Y +X +Z`, a missing sign meaning `+` (`xyz`), or x-io Fusion's `NYPXPZ`
    /// (`P` plus, `N` minus). Left-handed combinations are an error.
    pub fn parse(text: &str) -> Result<Self, RemapError> {
        let syntax = || RemapError::Syntax {
            text: text.to_owned(),
        };
        let mut axis = [0u8; 3];
        let mut negate = [false; 3];
        let mut n = 0;
        let mut sign: Option<bool> = None;
        for c in text.chars().filter(|c| !c.is_whitespace() && *c != ',') {
            let c = c.to_ascii_lowercase();
            match c {
                '+' | 'p' | '-' | 'n' if sign.is_none() => sign = Some(c == '-' || c == 'n'),
                'x' | 'y' | 'z' if n < 3 => {
                    axis[n] = match c {
                        'x' => 0,
                        'y' => 1,
                        _ => 2,
                    };
                    negate[n] = sign.take().unwrap_or(false);
                    n += 1;
                }
                _ => return Err(syntax()),
            }
        }
        if n != 3 || sign.is_some() {
            return Err(syntax());
        }
        if axis[0] == axis[1] || axis[0] == axis[2] || axis[1] == axis[2] {
            return Err(RemapError::RepeatedAxis {
                text: text.to_owned(),
            });
        }
        let r = Self { axis, negate };
        if !r.is_right_handed() {
            return Err(RemapError::LeftHanded {
                text: text.to_owned(),
            });
        }
        Ok(r)
    }

    /// `body_from_sensor · v_sensor`.
    pub fn apply(self, v_sensor: Vector3<f64>) -> Vector3<f64> {
        let c = |i: usize| {
            let v = v_sensor[usize::from(self.axis[i])];
            if self.negate[i] { -v } else { v }
        };
        Vector3::new(c(0), c(1), c(2))
    }

    /// The matrix `body_from_sensor` (a signed permutation matrix, determinant +1).
    pub fn matrix(self) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        for i in 0..3 {
            m[(i, usize::from(self.axis[i]))] = if self.negate[i] { -1.0 } else { 1.0 };
        }
        m
    }

    /// The rotation `body_from_sensor` as a quaternion.
    pub fn body_from_sensor(self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.matrix()))
    }

    /// The inverse remap (`sensor_from_body`).
    #[must_use]
    pub fn inverse(self) -> Self {
        let mut axis = [0u8; 3];
        let mut negate = [false; 3];
        for i in 0..3 {
            let j = usize::from(self.axis[i]);
            axis[j] = i as u8;
            negate[j] = self.negate[i];
        }
        Self { axis, negate }
    }

    /// Whether this is the identity.
    pub fn is_identity(self) -> bool {
        self == Self::IDENTITY
    }
}

impl std::fmt::Display for AxisRemap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// One axis remap per sensor (each `body_from_sensor`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SensorRemap {
    /// The gyroscope's remap.
    pub gyro: AxisRemap,
    /// The accelerometer's remap.
    pub accel: AxisRemap,
    /// The magnetometer's remap.
    pub mag: AxisRemap,
}

impl SensorRemap {
    /// No remap for any sensor.
    pub const IDENTITY: Self = Self {
        gyro: AxisRemap::IDENTITY,
        accel: AxisRemap::IDENTITY,
        mag: AxisRemap::IDENTITY,
    };

    /// The same remap for all three sensors.
    pub fn all_sensors(remap: AxisRemap) -> Self {
        Self {
            gyro: remap,
            accel: remap,
            mag: remap,
        }
    }

    /// Whether no sensor is remapped.
    pub fn is_identity(&self) -> bool {
        self.gyro.is_identity() && self.accel.is_identity() && self.mag.is_identity()
    }

    /// The sample with every sensor's vector in body axes (time unchanged; non-finite values
    /// move with their axis and stay non-finite).
    pub fn apply(&self, sample: &ImuSample) -> ImuSample {
        ImuSample {
            time_secs: sample.time_secs,
            gyro_rad_per_s: sample.gyro_rad_per_s.map(|v| self.gyro.apply(v)),
            accel_m_per_s2: sample.accel_m_per_s2.map(|v| self.accel.apply(v)),
            mag_ut: sample.mag_ut.map(|v| self.mag.apply(v)),
        }
    }
}

/// Run `filter` over `samples` (each remapped to body axes with `remap`) and return
/// `earth_from_body` after each sample in `frame` (one per sample, in order).
///
/// As [`super::run_filter`]: `dt_secs` is the difference of consecutive finite `time_secs` (0
/// for the first sample, which then only initialises), a sample without gyro is fed with zero
/// rate.
pub fn run_filter_remapped<F: OrientationFilter + ?Sized>(
    filter: &mut F,
    samples: &[ImuSample],
    remap: &SensorRemap,
    frame: EarthFrame,
) -> Vec<UnitQuaternion<f64>> {
    let mut run = StreamingRun::new(remap, frame);
    samples.iter().map(|s| run.update(filter, s)).collect()
}

/// [`run_filter_remapped`] one sample at a time, for samples that arrive in pieces (a file
/// streamed in chunks): the same `dt_secs` rule and the same orientations, bit for bit, in
/// constant memory.
#[derive(Clone, Debug)]
pub struct StreamingRun {
    remap: SensorRemap,
    identity: bool,
    frame_from_ned: UnitQuaternion<f64>,
    prev_time: Option<f64>,
}

impl StreamingRun {
    /// Before the first sample.
    pub fn new(remap: &SensorRemap, frame: EarthFrame) -> Self {
        Self {
            remap: *remap,
            identity: remap.is_identity(),
            frame_from_ned: frame.frame_from_ned(),
            prev_time: None,
        }
    }

    /// Feed the next sample to `filter` (always the same one); `earth_from_body` after it, in
    /// the run's frame.
    #[inline]
    pub fn update<F: OrientationFilter + ?Sized>(
        &mut self,
        filter: &mut F,
        sample: &ImuSample,
    ) -> UnitQuaternion<f64> {
        let s = if self.identity {
            *sample
        } else {
            self.remap.apply(sample)
        };
        feed_sample(filter, &s, &mut self.prev_time);
        self.frame_from_ned * filter.earth_from_body()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_24_distinct_rotations_and_names_round_trip() {
        let all = AxisRemap::all();
        assert_eq!(all.len(), 24);
        assert_eq!(all[0], AxisRemap::IDENTITY);
        for (i, r) in all.iter().enumerate() {
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12, "{r}");
            assert_eq!(AxisRemap::parse(&r.name()), Ok(*r));
            assert!(all[..i].iter().all(|s| s != r));
            let inv = r.inverse();
            assert!((r.matrix() * inv.matrix() - Matrix3::identity()).norm() < 1e-12);
            let v = Vector3::new(0.3, -1.2, 2.5);
            assert!((r.apply(v) - r.matrix() * v).norm() < 1e-12);
            assert!((r.body_from_sensor() * v - r.apply(v)).norm() < 1e-12);
        }
    }

    #[test]
    fn parse_accepts_fusion_names_and_rejects_mirrors() {
        let r = AxisRemap::parse("NYPXPZ").expect("Fusion style");
        assert_eq!(r.name(), "-y+x+z");
        assert_eq!(AxisRemap::parse(" -Y, +X, +Z "), Ok(r));
        assert_eq!(AxisRemap::parse("xyz"), Ok(AxisRemap::IDENTITY));
        // body x = −sensor y, sensor x → body y: (1, 0, 0) sensor is body y.
        assert!((r.apply(Vector3::x()) - Vector3::y()).norm() < 1e-12);
        assert!(matches!(
            AxisRemap::parse("+y+x+z"),
            Err(RemapError::LeftHanded { .. })
        ));
        assert!(matches!(
            AxisRemap::parse("+x+x+z"),
            Err(RemapError::RepeatedAxis { .. })
        ));
        for bad in ["", "+x+y", "+x+y+z+", "+a+b+c", "--x+y+z", "+x+y+z+x"] {
            assert!(
                matches!(AxisRemap::parse(bad), Err(RemapError::Syntax { .. })),
                "{bad}"
            );
        }
    }
}
