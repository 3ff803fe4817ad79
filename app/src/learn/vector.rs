//! The vector-rotation tab: a vector `V` with body-frame coordinates, rotated by the Euler tab's
//! orientation `q = earth_from_body` into its earth-frame coordinates `W = q·V·q*` (NXP's Sensor
//! Fusion Library user guide, section 10.2: two Eqn. 11 products with `V = (0, v)`), and the same
//! by the matrix (`W = R·V`), with the guide's operation counts (its Table 26) beside those of
//! imulab's own code ([`ops::table26_counts`]).

use imulab_core::rotation::{
    axis_angle_between, axis_angle_from_quat, matrix_from_quat, ops, quat_to_wxyz,
    rotate_vector_qvq,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::euler::EulerTab;
use super::{
    KeyedOverlay, format_angle_deg, glam_quat, hash_key, section, value_label, vec_text,
    vector_input,
};
use crate::render::DeviceView;

/// Prefix of the `V` inputs' labels (`V x`, `V y`, `V z`).
pub const V_PREFIX: &str = "V";
/// Prefix of the quaternion result's readout.
pub const W_QUAT_PREFIX: &str = "W = qVq* = ";
/// Prefix of the matrix result's readout.
pub const W_MATRIX_PREFIX: &str = "W = R·V = ";
/// Text shown when both ways agree (to 1e-12).
pub const AGREE_TEXT: &str = "Both ways agree.";

/// `W` by quaternion (`qVq*`) and by matrix (`R·V`) for `q = earth_from_body`.
pub fn rotate_both_ways(q: &UnitQuaternion<f64>, v: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let by_quat = rotate_vector_qvq(quat_to_wxyz(q), v);
    let by_matrix = ops::matrix_vector(&matrix_from_quat(q), v);
    (by_quat, by_matrix)
}

/// `V` and the operation counts.
pub struct VectorTab {
    /// The vector, body-frame coordinates.
    pub v: [f64; 3],
    counts: [ops::OpCount; 5],
    overlay: KeyedOverlay,
}

impl Default for VectorTab {
    fn default() -> Self {
        Self {
            v: [1.0, 0.5, -0.5],
            counts: ops::table26_counts(),
            overlay: KeyedOverlay::default(),
        }
    }
}

impl VectorTab {
    /// The orientation (the Euler tab's), `V`, both results and the counts.
    pub fn side_ui(&mut self, ui: &mut egui::Ui, euler: &mut EulerTab, recorded: bool) {
        euler.controls_ui(ui, recorded);
        section(ui, "V (body-frame coordinates)");
        vector_input(ui, V_PREFIX, &mut self.v, 0.02);
        let q = euler.earth_from_body();
        let (wq, wm) = rotate_both_ways(&q, self.v);
        section(ui, "W (earth-frame coordinates)");
        value_label(ui, &format!("{W_QUAT_PREFIX}{}", vec_text(wq)));
        value_label(ui, &format!("{W_MATRIX_PREFIX}{}", vec_text(wm)));
        let diff = (0..3)
            .map(|i| (wq[i] - wm[i]).abs())
            .fold(0.0_f64, f64::max);
        if diff <= 1e-12 * (1.0 + self.v.iter().map(|x| x.abs()).fold(0.0, f64::max)) {
            ui.label(AGREE_TEXT);
        } else {
            ui.colored_label(ui.visuals().warn_fg_color, "The two ways differ!");
        }
        ui.weak(format!(
            "largest difference {diff:.1e} (rounding). qVq* uses V = (0, v) and q* = (q0, −q1, −q2, −q3) \
             (10.2 Eqns. 11, 12); R is 10.2 Eqn. 18."
        ));

        section(ui, "From V to W (10.2 Eqns. 19-22)");
        let (vv, ww) = (Vector3::from(self.v), Vector3::from(wq));
        if let Some(between) = axis_angle_between(vv, ww) {
            egui::Grid::new("learn_between_grid")
                .num_columns(2)
                .spacing([10.0, 4.0])
                .show(ui, |ui| {
                    ui.label("α from V·W, V×W");
                    value_label(ui, &format_angle_deg(between.angle_rad.to_degrees()));
                    ui.end_row();
                    ui.label("axis n");
                    value_label(
                        ui,
                        &vec_text([between.axis.x, between.axis.y, between.axis.z]),
                    );
                    ui.end_row();
                    let aa = axis_angle_from_quat(&q);
                    ui.label("q's own angle");
                    value_label(ui, &format_angle_deg(aa.angle_rad.to_degrees()));
                    ui.end_row();
                });
            ui.weak(
                "u·v = |u||v| cos α and u×v = |u||v| sin α n give the smallest rotation taking \
                 V's direction to W's. It is q itself only when V is perpendicular to q's axis: \
                 many rotations take V to W.",
            );
        } else {
            ui.weak("V is zero: no direction to rotate.");
        }

        section(ui, "Operation counts (the guide's section 10.2, Table 26)");
        ui.weak(
            "Counted by running this app's rotation code on numbers that count every operation, \
             beside the counts the guide gives.",
        );
        let [qp, mp, mv, full, pure] = self.counts;
        let text = |c: ops::OpCount| format!("{} mul + {} add = {}", c.mul, c.add, c.total());
        egui::Grid::new("learn_ops_grid")
            .num_columns(3)
            .striped(true)
            .spacing([10.0, 4.0])
            .show(ui, |ui| {
                ui.label(egui::RichText::new("operation").strong());
                ui.label(egui::RichText::new("counted").strong());
                ui.label(egui::RichText::new("NXP guide").strong());
                ui.end_row();
                for (name, c, guide) in [
                    ("quaternion × quaternion", qp, "28"),
                    ("matrix × matrix", mp, "45"),
                    ("matrix × vector (W = R·V)", mv, "15"),
                    ("qVq*, two full products", full, "52"),
                    ("qVq*, using V0 = W0 = 0", pure, "—"),
                ] {
                    ui.label(name);
                    value_label(ui, &text(c));
                    ui.label(guide);
                    ui.end_row();
                }
            });
        ui.weak(
            "The guide's 52 is the full 56 less the 4 multiplications by V0 = 0. To rotate many \
             vectors, build R once (from q, 10.2 Eqn. 18) and pay 15 per vector; to compose \
             rotations, quaternions are cheaper (28 vs 45) and need 4 numbers instead of 9.",
        );
    }

    /// The device with `V` (grey, as if the body were not rotated) and `W` (yellow, fixed to
    /// the body: `V`'s body coordinates seen in the earth frame).
    pub fn central_ui(
        &mut self,
        ui: &mut egui::Ui,
        device: &mut DeviceView,
        earth_from_body: &UnitQuaternion<f64>,
    ) {
        let v = self.v;
        let (wq, _) = rotate_both_ways(earth_from_body, v);
        let key = hash_key(11, &[v[0], v[1], v[2], wq[0], wq[1], wq[2]]);
        self.overlay.update(key, |o| {
            let vv = Vector3::new(v[0], v[1], v[2]);
            let n = vv.norm();
            if !(n.is_finite() && n > 1e-12) {
                return;
            }
            // Drawn 0.95 long whatever |V| is (the direction is what rotates).
            let s = 0.95 / n;
            let vg = glam::Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32) * s as f32;
            let wg = glam::Vec3::new(wq[0] as f32, wq[1] as f32, wq[2] as f32) * s as f32;
            let grey = egui::Color32::from_gray(200);
            let yellow = egui::Color32::from_rgb(250, 230, 80);
            o.push_arrow(glam::Vec3::ZERO, vg, grey);
            o.push_label(vg * 1.1, "V", grey);
            o.push_arrow(glam::Vec3::ZERO, wg, yellow);
            o.push_label(wg * 1.1, "W = qVq*", yellow);
        });
        device.ui_with_overlay(ui, glam_quat(earth_from_body), &self.overlay.overlay);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_ways_match_nalgebra() {
        let q = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.5);
        let v = [0.7, -2.0, 4.5];
        let (a, b) = rotate_both_ways(&q, v);
        let w = q * Vector3::from(v);
        for i in 0..3 {
            assert!((a[i] - w[i]).abs() < 1e-12 && (b[i] - w[i]).abs() < 1e-12);
        }
    }
}
