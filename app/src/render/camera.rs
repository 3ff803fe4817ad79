//! Orbit camera and projection maths, pure and testable (no GL, no egui state).
//!
//! Conventions: the world frame of both 3D views is a "z down" frame — NED (x North, y East,
//! z Down) for the device view, the sensor's body frame for the point cloud. "Up" on screen is
//! therefore world `-z`. Angles are radians. Matrices are named for what they map:
//! `clip_from_world * p_world = p_clip` (OpenGL clip space, NDC in `[-1, 1]³`, y up).

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles as _};

/// World "up" for a z-down frame (NED or a body frame with z down).
pub const UP_Z_DOWN: Vec3 = Vec3::new(0.0, 0.0, -1.0);

/// Limit on the elevation so the camera never reaches the pole (where "up" is undefined).
const MAX_ELEVATION_RAD: f32 = 89.0_f32.to_radians();

/// An orbit camera looking at `target` from `distance` away.
///
/// The eye sits at compass bearing `azimuth_rad` from the target (0 = North of it,
/// π/2 = East of it, measured clockwise seen from above) and `elevation_rad` above the
/// horizontal plane (positive = above, i.e. towards world `-z`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrbitCamera {
    /// The point looked at (world frame). Not persisted: views set it from their content.
    #[serde(skip)]
    pub target: Vec3,
    /// Bearing of the eye as seen from the target, radians clockwise from North (world +x).
    pub azimuth_rad: f32,
    /// Height angle of the eye above the horizontal plane, radians.
    pub elevation_rad: f32,
    /// Eye–target distance, world units.
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y_rad: f32,
}

impl Default for OrbitCamera {
    /// From south-west, 28° above: North (+x) points up-left into the screen, East (+y) up-right,
    /// Down (+z) down — the textbook picture of a right-handed NED frame.
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            azimuth_rad: 225.0_f32.to_radians(),
            elevation_rad: 28.0_f32.to_radians(),
            distance: 4.0,
            fov_y_rad: 35.0_f32.to_radians(),
        }
    }
}

impl OrbitCamera {
    /// Unit vector from the target towards the eye.
    pub fn eye_direction(&self) -> Vec3 {
        let (sin_az, cos_az) = self.azimuth_rad.sin_cos();
        let (sin_el, cos_el) = self.elevation_rad.sin_cos();
        Vec3::new(cos_el * cos_az, cos_el * sin_az, 0.0) + UP_Z_DOWN * sin_el
    }

    /// The eye position (world frame).
    pub fn eye(&self) -> Vec3 {
        self.target + self.eye_direction() * self.distance
    }

    /// Right-handed view matrix with world `-z` as up.
    pub fn view_from_world(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, UP_Z_DOWN)
    }

    /// Perspective projection (OpenGL clip space) for a viewport `aspect = width / height`;
    /// `scene_radius` bounds what is drawn around the target (sets the near and far planes).
    pub fn clip_from_view(&self, aspect: f32, scene_radius: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 1e-3 {
            aspect
        } else {
            1.0
        };
        let r = scene_radius.abs().max(1e-6);
        let near = (self.distance - 2.0 * r)
            .max(self.distance * 0.02)
            .max(1e-6);
        let far = (self.distance + 2.0 * r).max(near * 2.0);
        let fov = if self.fov_y_rad.is_finite() {
            self.fov_y_rad.clamp(0.05, 3.0)
        } else {
            0.6
        };
        glam::camera::rh::proj::opengl::perspective(fov, aspect, near, far)
    }

    /// This camera with its vertical field of view widened for a viewport narrower than it is
    /// high (`aspect < 1`), so that it sees as far across as a square viewport would up and
    /// down: a scene fitted to the height then fits the width too.
    #[must_use]
    pub fn fitting_width(self, aspect: f32) -> Self {
        if !(aspect.is_finite() && aspect > 1e-3 && aspect < 1.0) {
            return self;
        }
        let half = (self.fov_y_rad * 0.5).tan() / aspect;
        Self {
            fov_y_rad: 2.0 * half.atan(),
            ..self
        }
    }

    /// `clip_from_view * view_from_world`.
    pub fn clip_from_world(&self, aspect: f32, scene_radius: f32) -> Mat4 {
        self.clip_from_view(aspect, scene_radius) * self.view_from_world()
    }

    /// Screen-space basis of the camera in world coordinates: (right, up, back towards eye).
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let back = self.eye_direction();
        let right = UP_Z_DOWN.cross(back).normalize_or(Vec3::Y);
        let up = back.cross(right);
        (right, up, back)
    }

    /// Orbit by a mouse drag of `drag_points` (egui points, y down): the scene follows the mouse.
    pub fn orbit(&mut self, drag_points: Vec2) {
        const RAD_PER_POINT: f32 = 0.008;
        if !drag_points.is_finite() {
            return;
        }
        self.azimuth_rad =
            (self.azimuth_rad + drag_points.x * RAD_PER_POINT).rem_euclid(std::f32::consts::TAU);
        self.elevation_rad = (self.elevation_rad + drag_points.y * RAD_PER_POINT)
            .clamp(-MAX_ELEVATION_RAD, MAX_ELEVATION_RAD);
    }

    /// Zoom: `factor > 1` moves closer. The distance stays within `[min, max]`.
    pub fn zoom(&mut self, factor: f32, min_distance: f32, max_distance: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(min_distance, max_distance);
        }
    }
}

/// A light direction (unit, world frame, pointing *towards* the light) fixed relative to the
/// camera: above, slightly left and in front of the scene, so that whatever the user orbits to,
/// the visible faces are lit.
pub fn camera_light_direction(camera: &OrbitCamera) -> Vec3 {
    let (right, up, back) = camera.basis();
    (-0.35 * right + 0.75 * up + 0.55 * back).normalize_or(UP_Z_DOWN)
}

/// Project `p_world` to a position in a screen rectangle (`rect_min`, `rect_size`, y down), or
/// `None` if the point is behind the eye.
pub fn project_to_screen(
    clip_from_world: &Mat4,
    p_world: Vec3,
    rect_min: Vec2,
    rect_size: Vec2,
) -> Option<Vec2> {
    let clip = *clip_from_world * p_world.extend(1.0);
    if clip.w.is_nan() || clip.w <= 1e-6 {
        return None;
    }
    let ndc = clip.xy() / clip.w;
    if !ndc.is_finite() {
        return None;
    }
    Some(Vec2::new(
        rect_min.x + (ndc.x + 1.0) * 0.5 * rect_size.x,
        rect_min.y + (1.0 - ndc.y) * 0.5 * rect_size.y,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: Vec2 = Vec2::new(10.0, 20.0);
    const SIZE: Vec2 = Vec2::new(400.0, 300.0);

    #[test]
    fn a_narrow_viewport_sees_across_what_a_square_one_sees_up_and_down() {
        let camera = OrbitCamera::default();
        assert_eq!(camera.fitting_width(1.5), camera);
        assert_eq!(camera.fitting_width(f32::NAN), camera);
        let narrow = camera.fitting_width(0.5);
        let half_tan = |c: OrbitCamera| (c.fov_y_rad * 0.5).tan();
        assert!((half_tan(narrow) * 0.5 - half_tan(camera)).abs() < 1e-6);
    }

    fn project(cam: &OrbitCamera, p: Vec3) -> Vec2 {
        let m = cam.clip_from_world(SIZE.x / SIZE.y, 2.0);
        project_to_screen(&m, p, MIN, SIZE).expect("in front of the camera")
    }

    #[test]
    fn target_projects_to_viewport_centre() {
        for target in [Vec3::ZERO, Vec3::new(30.0, -12.0, 45.0)] {
            let cam = OrbitCamera {
                target,
                ..OrbitCamera::default()
            };
            let s = project(&cam, target);
            let centre = MIN + SIZE * 0.5;
            assert!((s - centre).length() < 1e-3, "{s} vs {centre}");
        }
    }

    #[test]
    fn ned_down_is_screen_down_for_all_orbits() {
        let mut cam = OrbitCamera::default();
        for az_deg in (0..360).step_by(30) {
            for el_deg in [-60.0_f32, -20.0, 0.0, 28.0, 80.0] {
                cam.azimuth_rad = (az_deg as f32).to_radians();
                cam.elevation_rad = el_deg.to_radians();
                let centre = project(&cam, Vec3::ZERO);
                let down = project(&cam, Vec3::new(0.0, 0.0, 0.5));
                assert!(down.y > centre.y + 1.0, "az {az_deg} el {el_deg}");
                assert!((down.x - centre.x).abs() < 1e-2);
            }
        }
    }

    #[test]
    fn default_view_north_up_left_east_up_right() {
        let cam = OrbitCamera::default();
        let c = project(&cam, Vec3::ZERO);
        let north = project(&cam, Vec3::X);
        let east = project(&cam, Vec3::Y);
        assert!(north.x < c.x && north.y < c.y, "north {north} centre {c}");
        assert!(east.x > c.x && east.y < c.y, "east {east} centre {c}");
    }

    #[test]
    fn eye_bearing_and_elevation() {
        let cam = OrbitCamera {
            azimuth_rad: 90.0_f32.to_radians(),
            elevation_rad: 0.0,
            distance: 2.0,
            ..OrbitCamera::default()
        };
        assert!((cam.eye() - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-5); // East of target
        let above = OrbitCamera {
            elevation_rad: 45.0_f32.to_radians(),
            ..cam
        };
        assert!(above.eye().z < 0.0, "above means negative z in NED");
    }

    #[test]
    fn basis_is_right_handed_and_orthonormal() {
        let (r, u, b) = OrbitCamera::default().basis();
        assert!((r.cross(u) - b).length() < 1e-5);
        assert!(r.dot(u).abs() < 1e-5 && r.dot(b).abs() < 1e-5);
        assert!(u.dot(UP_Z_DOWN) > 0.0);
        let l = camera_light_direction(&OrbitCamera::default());
        assert!((l.length() - 1.0).abs() < 1e-5 && l.dot(UP_Z_DOWN) > 0.0);
    }

    #[test]
    fn orbit_follows_mouse_and_clamps() {
        let mut cam = OrbitCamera::default();
        let front = cam.eye_direction() * 0.5; // a point on the side facing the camera
        let before = project(&cam, front);
        cam.orbit(Vec2::new(20.0, 0.0));
        let after = project(&cam, front);
        assert!(
            after.x > before.x,
            "dragging right moves the near side right"
        );
        cam.orbit(Vec2::new(0.0, 1e6));
        assert!(cam.elevation_rad <= MAX_ELEVATION_RAD);
        cam.orbit(Vec2::new(f32::NAN, 0.0));
        assert!(cam.azimuth_rad.is_finite());
    }

    #[test]
    fn zoom_clamps_and_ignores_garbage() {
        let mut cam = OrbitCamera::default();
        cam.zoom(2.0, 1.0, 10.0);
        assert!((cam.distance - 2.0).abs() < 1e-5);
        cam.zoom(100.0, 1.0, 10.0);
        assert!((cam.distance - 1.0).abs() < 1e-6);
        cam.zoom(f32::NAN, 1.0, 10.0);
        cam.zoom(-1.0, 1.0, 10.0);
        assert!((cam.distance - 1.0).abs() < 1e-6);
    }

    #[test]
    fn behind_the_eye_is_none() {
        let cam = OrbitCamera::default();
        let m = cam.clip_from_world(1.0, 1.0);
        let behind = cam.eye() + cam.eye_direction();
        assert!(project_to_screen(&m, behind, MIN, SIZE).is_none());
    }
}
