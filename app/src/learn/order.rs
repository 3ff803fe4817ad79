//! The "order matters" tab: two rotations, each given as axis and angle about the fixed earth
//! axes or as yaw, pitch, roll, applied in both orders side by side. `q2·q1` (the Hamilton
//! product `q2 ⊗ q1`) applies `q1` first (core's composition rule); `q1·q2` applies `q2` first.
//! Products by Eqn. 11 of NXP's Sensor Fusion Library user guide, section 10.2 (core's
//! [`hamilton_product`]).

use std::sync::Arc;

use eframe::glow;
use imulab_core::rotation::{
    EulerKind, EulerSequence, angular_distance_rad, axis_angle_from_quat, canonical,
    hamilton_product, quat_from_axis_angle, quat_from_euler, quat_from_wxyz, quat_to_wxyz,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::{
    KeyedOverlay, angle_input, glam_mat3, glam_quat, glam_vec3, hash_key, paired_device_view,
    quat_text, section, value_label, vector_input,
};
use crate::render::DeviceView;

/// Label of the angular-distance readout's row.
pub const DISTANCE_LABEL: &str = "angle between the results";

/// How a rotation is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RotationForm {
    /// Axis (earth frame) and angle.
    AxisAngle,
    /// Yaw, pitch, roll (intrinsic ZYX).
    Euler,
}

/// One rotation, as axis (earth frame, any length) and angle, or as yaw, pitch, roll.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisAngleInput {
    /// Which of the two forms is used.
    pub form: RotationForm,
    /// Rotation axis, earth frame (normalised when used).
    pub axis: [f64; 3],
    /// Angle, radians.
    pub angle_rad: f64,
    /// Yaw, pitch, roll (intrinsic ZYX), radians.
    pub ypr_rad: [f64; 3],
}

impl AxisAngleInput {
    /// A rotation by `angle_rad` about `axis`.
    pub fn axis_angle(axis: [f64; 3], angle_rad: f64) -> Self {
        Self {
            form: RotationForm::AxisAngle,
            axis,
            angle_rad,
            ypr_rad: [0.0; 3],
        }
    }

    /// The rotation (identity, and `false`, for a zero axis).
    pub fn quat(&self) -> (UnitQuaternion<f64>, bool) {
        match self.form {
            RotationForm::Euler => (
                quat_from_euler(EulerSequence::ZYX, EulerKind::Intrinsic, self.ypr_rad),
                true,
            ),
            RotationForm::AxisAngle => {
                let axis = Vector3::new(self.axis[0], self.axis[1], self.axis[2]);
                match quat_from_axis_angle(axis, self.angle_rad) {
                    Ok(q) => (q, true),
                    Err(_) => (UnitQuaternion::identity(), false),
                }
            }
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
            r1: AxisAngleInput::axis_angle([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2),
            r2: AxisAngleInput::axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2),
            views: [paired_device_view(gl.clone()), paired_device_view(gl)],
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
        let (views, overlays) = (&mut self.views, &mut self.overlays);
        let cases = [
            ("q2·q1: q1 first, then q2", q21, q1),
            ("q1·q2: q2 first, then q1", q12, q2),
        ];
        super::two_views(ui, |n, col| {
            if let Some(&(title, q, first)) = cases.get(n) {
                crate::panels::plain_label(col, egui::RichText::new(title).strong());
                crate::panels::plain_label(
                    col,
                    egui::RichText::new(quat_text(quat_to_wxyz(&canonical(&q))))
                        .monospace()
                        .small(),
                );
                let key = hash_key(n as u64, &[q1.w, q1.i, q1.j, q1.k, q2.w, q2.i, q2.j, q2.k]);
                let (Some(view), Some(overlay)) = (views.get_mut(n), overlays.get_mut(n)) else {
                    return;
                };
                overlay.update(key, |o| {
                    o.push_axes(glam::Vec3::ZERO, glam_mat3(&first), 0.6, "1st ");
                    for (name, q, color) in [
                        ("q1", q1, egui::Color32::from_rgb(255, 170, 60)),
                        ("q2", q2, egui::Color32::from_rgb(230, 90, 230)),
                    ] {
                        let aa = axis_angle_from_quat(&q);
                        if aa.angle_rad > 1e-9 {
                            let tip = glam_vec3(&(aa.axis * 1.2));
                            o.push_arrow(glam::Vec3::ZERO, tip, color);
                            o.push_label(
                                tip * 1.1,
                                format!("{name} axis ({:.0}°)", aa.angle_rad.to_degrees()),
                                color,
                            );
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
