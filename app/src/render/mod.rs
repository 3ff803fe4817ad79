//! 3D rendering on the GPU through egui paint callbacks (glow on both targets).
//!
//! Owned by the render work of issue 2. Public surface the rest of the app relies on:
//! [`DeviceView`], [`PointCloudView`], [`PointCloud`] and [`mesh::Mesh`].
//! glam (f32) is used here only; inputs are converted from core's f64 at this boundary.

pub mod mesh;

use std::sync::Arc;

use eframe::glow;

/// The central 3D view: the device model rotating with `earth_from_body`, an earth-frame grid
/// and a compass rose.
pub struct DeviceView {
    _gl: Option<Arc<glow::Context>>,
}

impl DeviceView {
    /// Create the view. `gl` is `None` where no OpenGL context exists (UI tests): the view then
    /// draws a placeholder.
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self { _gl: gl }
    }

    /// Replace the device model (the default is a procedural circuit board).
    pub fn set_model(&mut self, _mesh: mesh::Mesh) {}

    /// Draw the view filling `ui`'s available rectangle. `earth_from_body_ned` maps body-frame
    /// vectors to NED earth-frame vectors.
    pub fn ui(&mut self, ui: &mut egui::Ui, _earth_from_body_ned: glam::Quat) {
        ui.label("3D view");
    }
}

/// A magnetometer point cloud (µT, body frame), with a generation counter so the GPU buffer is
/// re-uploaded only when the points change.
#[derive(Clone, Debug, Default)]
pub struct PointCloud {
    /// The points, µT.
    pub points_ut: Vec<glam::Vec3>,
    /// Increment whenever `points_ut` changes.
    pub generation: u64,
}

/// The point-cloud view: orbit with the mouse, zoom with the wheel.
pub struct PointCloudView {
    _gl: Option<Arc<glow::Context>>,
}

impl PointCloudView {
    /// Create the view (`gl` as for [`DeviceView::new`]).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self { _gl: gl }
    }

    /// Draw the cloud filling `ui`'s available rectangle; `highlight` (if any) is drawn larger
    /// (the current sample).
    pub fn ui(&mut self, ui: &mut egui::Ui, cloud: &PointCloud, _highlight: Option<glam::Vec3>) {
        ui.label(format!("{} points", cloud.points_ut.len()));
    }
}
