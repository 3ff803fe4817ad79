//! The render boundary: core's f64 nalgebra types to glam f32, and nothing else.

use nalgebra::{UnitQuaternion, Vector3};

/// A core quaternion as a glam one (same rotation; glam stores `[x, y, z, w]`).
pub fn quat_to_glam(q: &UnitQuaternion<f64>) -> glam::Quat {
    glam::Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32)
}

/// A core vector as a glam one.
pub fn vec_to_glam(v: &Vector3<f64>) -> glam::Vec3 {
    glam::Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glam_quaternion_rotates_like_the_core_one() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.9);
        let v = Vector3::new(1.0, 2.0, -0.5);
        let expected = vec_to_glam(&(q * v));
        let got = quat_to_glam(&q) * vec_to_glam(&v);
        assert!((expected - got).length() < 1e-5, "{expected} vs {got}");
    }
}
