//! The magnetometer point cloud: every mag sample of the recording, the current one highlighted.

use crate::render::{Overlay, PointCloud, PointCloudView};

/// Draw the cloud view with a one-line caption; its labels keep clear of `keep_clear` (the
/// ellipsoid `(centre, axes)` the raw readings lie on, not drawn) as of its sphere.
pub fn ui(
    ui: &mut egui::Ui,
    view: &mut PointCloudView,
    cloud: &PointCloud,
    highlight_ut: Option<glam::Vec3>,
    keep_clear: Option<(glam::Vec3, glam::Mat3)>,
) {
    ui.horizontal(|ui| {
        ui.strong("Magnetometer");
        ui.weak(format!(
            "{} samples · {} · body frame",
            cloud.points_ut.len(),
            cloud.unit()
        ));
    });
    let overlay = Overlay {
        keep_clear: keep_clear.into_iter().collect(),
        ..Overlay::default()
    };
    view.ui_with_overlay(ui, cloud, highlight_ut, &overlay);
}
