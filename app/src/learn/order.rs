//! The "order matters" tab: two rotations, each given as axis and angle about the fixed earth
//! axes, applied in both orders side by side. `q2·q1` applies `q1` first (core's composition
//! rule); `q1·q2` applies `q2` first. Products by the seed's Eqn. 11 (core's
//! [`hamilton_product`]).

use std::sync::Arc;

use eframe::glow;
use imulab_core::rotation::{
    angular_distance_rad, canonical, hamilton_product, quat_from_axis_angle, quat_from_wxyz,
    quat_to_wxyz,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::{
    KeyedOverlay, angle_input, glam_mat3, glam_quat, glam_vec3, hash_key, quat_text, section,
    value_label, vector_input,
};
use crate::render::DeviceView;

/// Label of the angular-distance readout's row.
pub const DISTANCE_LABEL: &str = "angle between the results";

/// One rotation as axis (earth frame, any length) and angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisAngleInput {
    /// Rotation axis, earth frame (normalised when used).
    pub axis: [f64; 3],
    /// Angle, radians.
    pub angle_rad: f64,
}

impl AxisAngleInput {
    /// The rotation (identity, and `false`, for a zero axis).
    pub fn quat(&self) -> (UnitQuaternion<f64>, bool) {
        let axis = Vector3::new(self.axis[0], self.axis[1], self.axis[2]);
        match quat_from_axis_angle(axis, self.angle_rad) {
            Ok(q) => (q, true),
            Err(_) => (UnitQuaternion::identity(), false),
        }
    }
}

/// The two rotations and the two views.
pub struct OrderTab {
    /// The first rotation of `q2·q1`.
    pub r1: AxisAngleInput,
    /// The second rotation of `q2·q1`.
    pub r2: AxisAngleInput,
    views: [DeviceView; 2],
    overlays: [KeyedOverlay; 2],
}

impl OrderTab {
    /// Two 90° turns, about north (x) then down (z).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self {
            r1: AxisAngleInput {
                axis: [1.0, 0.0, 0.0],
                angle_rad: std::f64::consts::FRAC_PI_2,
            },
            r2: AxisAngleInput {
                axis: [0.0, 0.0, 1.0],
                angle_rad: std::f64::consts::FRAC_PI_2,
            },
            views: [DeviceView::new(gl.clone()), DeviceView::new(gl)],
            overlays: [KeyedOverlay::default(), KeyedOverlay::default()],
        }
    }

    /// `(q1, q2, q2·q1, q1·q2)`.
    fn products(&self) -> [UnitQuaternion<f64>; 4] {
        let (q1, q2) = (self.r1.quat().0, self.r2.quat().0);
        let (w1, w2) = (quat_to_wxyz(&q1), quat_to_wxyz(&q2));
        let q21 = quat_from_wxyz(hamilton_product(w2, w1));
        let q12 = quat_from_wxyz(hamilton_product(w1, w2));
        [q1, q2, q21, q12]
    }

    /// The two rotations' inputs and the readouts.
    pub fn side_ui(&mut self, ui: &mut egui::Ui) {
        ui.weak(
            "Two rotations about axes fixed in the earth frame (NED: x north, y east, z down).",
        );
        for (n, r) in [&mut self.r1, &mut self.r2].into_iter().enumerate() {
            let name = format!("q{}", n + 1);
            section(ui, &format!("Rotation {name}"));
            ui.push_id(&name, |ui| {
                vector_input(ui, &format!("{name} axis"), &mut r.axis, 0.02);
                ui.horizontal_wrapped(|ui| {
                    for (axis, label) in [
                        ([1.0, 0.0, 0.0], "north x"),
                        ([0.0, 1.0, 0.0], "east y"),
                        ([0.0, 0.0, 1.0], "down z"),
                    ] {
                        if ui.small_button(label).clicked() {
                            r.axis = axis;
                        }
                    }
                });
                angle_input(
                    ui,
                    &format!("{name} angle"),
                    &mut r.angle_rad,
                    -180.0..=180.0,
                );
            });
            if !r.quat().1 {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    "Zero axis: this rotation is the identity.",
                );
            }
        }
        let [q1, q2, q21, q12] = self.products();
        section(ui, "Results (10.2 Eqn. 11 products)");
        egui::Grid::new("learn_order_grid")
            .num_columns(2)
            .spacing([10.0, 4.0])
            .show(ui, |ui| {
                for (name, q) in [
                    ("q1", q1),
                    ("q2", q2),
                    ("q2·q1 (q1 first)", q21),
                    ("q1·q2 (q2 first)", q12),
                ] {
                    ui.label(name);
                    value_label(ui, &quat_text(quat_to_wxyz(&canonical(&q))));
                    ui.end_row();
                }
                ui.label(DISTANCE_LABEL);
                value_label(
                    ui,
                    &format!("{:.3}°", angular_distance_rad(&q21, &q12).to_degrees()),
                );
                ui.end_row();
            });
        ui.weak(
            "Rotations do not commute: the two orders agree only when the axes are parallel or \
             an angle is 0 (try it). In each view the thin axes show the frame after the first \
             rotation, the arrows the two rotation axes.",
        );
    }

    /// The two orders side by side.
    pub fn central_ui(&mut self, ui: &mut egui::Ui) {
        let [q1, q2, q21, q12] = self.products();
        let (r1, r2) = (self.r1, self.r2);
        let (views, overlays) = (&mut self.views, &mut self.overlays);
        ui.columns(2, |cols| {
            let cases = [
                ("q2·q1: q1 first, then q2", q21, q1),
                ("q1·q2: q2 first, then q1", q12, q2),
            ];
            for (n, (col, (title, q, first))) in cols.iter_mut().zip(cases).enumerate() {
                col.label(egui::RichText::new(title).strong());
                col.label(
                    egui::RichText::new(quat_text(quat_to_wxyz(&canonical(&q))))
                        .monospace()
                        .small(),
                );
                let key = hash_key(
                    n as u64,
                    &[
                        r1.axis[0],
                        r1.axis[1],
                        r1.axis[2],
                        r1.angle_rad,
                        r2.axis[0],
                        r2.axis[1],
                        r2.axis[2],
                        r2.angle_rad,
                    ],
                );
                let (Some(view), Some(overlay)) = (views.get_mut(n), overlays.get_mut(n)) else {
                    continue;
                };
                overlay.update(key, |o| {
                    o.push_axes(glam::Vec3::ZERO, glam_mat3(&first), 0.6, "1st ");
                    for (name, r, color) in [
                        ("q1", r1, egui::Color32::from_rgb(255, 170, 60)),
                        ("q2", r2, egui::Color32::from_rgb(230, 90, 230)),
                    ] {
                        let axis = Vector3::new(r.axis[0], r.axis[1], r.axis[2]);
                        let norm = axis.norm();
                        if norm.is_finite() && norm > 1e-12 {
                            let tip = glam_vec3(&(axis / norm * 1.4));
                            o.push_arrow(glam::Vec3::ZERO, tip, color);
                            o.push_label(tip * 1.1, format!("{name} axis"), color);
                        }
                    }
                });
                view.ui_with_overlay(col, glam_quat(&q), &overlay.overlay);
            }
        });
    }

    /// Free the views' GL resources.
    pub fn destroy(&mut self) {
        for v in &mut self.views {
            v.destroy();
        }
    }
}
