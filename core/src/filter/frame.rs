//! Earth frames a filter's output can be expressed in.
//!
//! Filters work in NED internally; [`EarthFrame::from_ned`] re-expresses an `earth_from_body`
//! (NED) in another earth frame: `frame_from_body = frame_from_ned * ned_from_body`.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// A local-level earth frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EarthFrame {
    /// North, East, Down (x north, y east, z down): imulab's internal frame.
    #[default]
    Ned,
    /// East, North, Up (x east, y north, z up): ROS, Android, BROAD's reference.
    Enu,
    /// North, West, Up (x north, y west, z up): x-io Fusion's and x-IMU3's default.
    Nwu,
}

impl EarthFrame {
    /// All frames, NED first.
    pub const ALL: [Self; 3] = [Self::Ned, Self::Enu, Self::Nwu];

    /// Lower-case name as used on the command line (`"ned"`, `"enu"`, `"nwu"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Ned => "ned",
            Self::Enu => "enu",
            Self::Nwu => "nwu",
        }
    }

    /// Parse a name, case-insensitively; `None` if it is none of the three.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name.trim()))
    }

    /// `frame_from_ned`: maps NED coordinates of a vector to this frame's coordinates.
    pub fn frame_from_ned(self) -> UnitQuaternion<f64> {
        let m = match self {
            Self::Ned => Matrix3::identity(),
            // x_enu = east = y_ned, y_enu = north = x_ned, z_enu = up = −z_ned.
            Self::Enu => Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
            // x_nwu = north, y_nwu = west = −y_ned, z_nwu = up = −z_ned.
            Self::Nwu => Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        };
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
    }

    /// Re-express `ned_from_body` in this frame: `frame_from_ned * ned_from_body`.
    pub fn from_ned(self, ned_from_body: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        self.frame_from_ned() * ned_from_body
    }

    /// The inverse of [`EarthFrame::from_ned`]: `ned_from_frame * frame_from_body`.
    pub fn to_ned(self, frame_from_body: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        self.frame_from_ned().inverse() * frame_from_body
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn frames_map_north_east_down_as_named() {
        let north = Vector3::x();
        let east = Vector3::y();
        let down = Vector3::z();
        let enu = EarthFrame::Enu.frame_from_ned();
        assert!((enu * east - Vector3::x()).norm() < 1e-12);
        assert!((enu * north - Vector3::y()).norm() < 1e-12);
        assert!((enu * down + Vector3::z()).norm() < 1e-12);
        let nwu = EarthFrame::Nwu.frame_from_ned();
        assert!((nwu * north - Vector3::x()).norm() < 1e-12);
        assert!((nwu * east + Vector3::y()).norm() < 1e-12);
        assert!((nwu * down + Vector3::z()).norm() < 1e-12);
        for f in EarthFrame::ALL {
            assert_eq!(EarthFrame::parse(&f.name().to_uppercase()), Some(f));
            let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
            assert!(f.to_ned(f.from_ned(q)).angle_to(&q) < 1e-12);
        }
    }
}
