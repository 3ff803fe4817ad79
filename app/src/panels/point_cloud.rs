//! The magnetometer point cloud: every mag sample of the recording, the current one highlighted.

use crate::render::{PointCloud, PointCloudView};

/// Draw the cloud view with a one-line caption.
pub fn ui(
    ui: &mut egui::Ui,
    view: &mut PointCloudView,
    cloud: &PointCloud,
    highlight_ut: Option<glam::Vec3>,
) {
    ui.horizontal(|ui| {
        ui.strong("Magnetometer");
        ui.weak(format!(
            "{} samples · {} · body frame",
            cloud.points_ut.len(),
            cloud.unit()
        ));
    });
    view.ui(ui, cloud, highlight_ut);
}
