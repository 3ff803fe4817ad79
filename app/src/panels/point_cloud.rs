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
            "{} samples · µT · body frame",
            cloud.points_ut.len()
        ));
    });
    if let Some(m) = highlight_ut {
        ui.label(
            egui::RichText::new(format!(
                "now  x {:+7.1}  y {:+7.1}  z {:+7.1}  |m| {:.1}",
                m.x,
                m.y,
                m.z,
                m.length()
            ))
            .monospace()
            .small(),
        );
    }
    view.ui(ui, cloud, highlight_ut);
}
