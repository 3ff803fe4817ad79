//! The Euler-angles tab: three angles in any of the 12 sequences, intrinsic or extrinsic, the
//! device rotating with them, the intermediate frames and gimbal rings in the view, and every
//! representation of the result, as NXP's Sensor Fusion Library user guide writes them (section
//! 10.1, Euler angles and rotation matrices; section 10.2, quaternions).
//!
//! Meaning (core's [`imulab_core::rotation::quat_from_euler`]): intrinsic `(i, j, k)` with
//! `(a, b, c)` is `earth_from_body = R_i(a)·R_j(b)·R_k(c)` (about the moving axes); extrinsic is
//! `R_k(c)·R_j(b)·R_i(a)` (about the fixed earth axes).

use imulab_core::rotation::convert::Representations;
use imulab_core::rotation::{
    EulerKind, EulerSequence, conjugate, euler_from_quat, frame, hamilton_product,
    intermediate_frames, ops, quat_from_euler, quat_from_wxyz, quat_log, quat_to_wxyz,
    rotation_axes_earth,
};
use nalgebra::UnitQuaternion;

use super::{
    KeyedOverlay, angle_input, angles_text, format_angle_deg, glam_mat3, glam_quat, glam_vec3,
    hash_key, quat_text, row_text, section, value_label, vec_text,
};
use crate::render::DeviceView;

/// Accessible labels of the three angle inputs (first, middle, third rotation).
pub const ANGLE_LABELS: [&str; 3] = ["Angle 1", "Angle 2", "Angle 3"];
/// Accessible label of the "follow the recording" check box.
pub const FOLLOW_LABEL: &str = "Follow the recording";
/// Text of the intrinsic choice.
pub const INTRINSIC_LABEL: &str = "Intrinsic";
/// Text of the extrinsic choice.
pub const EXTRINSIC_LABEL: &str = "Extrinsic";

/// Colours of the three gimbal rings (first, second, third rotation axis).
pub const RING_COLORS: [egui::Color32; 3] = [
    egui::Color32::from_rgb(255, 170, 60),
    egui::Color32::from_rgb(230, 90, 230),
    egui::Color32::from_rgb(60, 220, 230),
];
/// Colour of the axis-angle arrow.
pub const AXIS_ANGLE_COLOR: egui::Color32 = egui::Color32::from_rgb(250, 230, 80);

/// The text of a sequence in the sequence chooser, e.g. `ZYX (Tait–Bryan)`.
pub fn sequence_choice_text(sequence: EulerSequence) -> String {
    let family = if sequence.is_proper() {
        "proper"
    } else {
        "Tait–Bryan"
    };
    format!("{} ({family})", sequence.name())
}

/// The axis name of `0 = x`, `1 = y`, `2 = z`.
pub fn axis_name(axis: usize) -> &'static str {
    ["x", "y", "z"].get(axis).copied().unwrap_or("?")
}

/// The formula of `earth_from_body` for a sequence and kind, e.g. `R_z(a)·R_y(b)·R_x(c)`.
pub fn active_formula(sequence: EulerSequence, kind: EulerKind) -> String {
    let [i, j, k] = sequence.axes().map(axis_name);
    match kind {
        EulerKind::Intrinsic => format!("R_{i}(a)·R_{j}(b)·R_{k}(c)"),
        EulerKind::Extrinsic => format!("R_{k}(c)·R_{j}(b)·R_{i}(a)"),
    }
}

/// The frame-rotation matrix `C(angle)` about one axis (NXP's guide, 10.1 Eqns. 7, 17, 23).
fn frame_rotation(axis: usize, angle_rad: f64) -> [[f64; 3]; 3] {
    match axis {
        0 => frame::frame_rotation_x(angle_rad),
        1 => frame::frame_rotation_y(angle_rad),
        _ => frame::frame_rotation_z(angle_rad),
    }
}

/// The equation number of `C` about one axis in NXP's guide, section 10.1.
fn frame_equation(axis: usize) -> &'static str {
    match axis {
        0 => "Eqn. 23",
        1 => "Eqn. 17",
        _ => "Eqn. 7",
    }
}

/// `body_from_earth` as the product of the elementary frame rotations `C` (NXP's guide, 10.1), and its
/// formula: intrinsic `C_k(c)·C_j(b)·C_i(a)`, extrinsic `C_i(a)·C_j(b)·C_k(c)` (the transpose
/// of the active product, factor by factor).
pub fn body_from_earth_by_frames(
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
) -> ([[f64; 3]; 3], String) {
    let [i, j, k] = sequence.axes();
    let [a, b, c] = angles_rad;
    let (ci, cj, ck) = (
        frame_rotation(i, a),
        frame_rotation(j, b),
        frame_rotation(k, c),
    );
    let [ni, nj, nk] = [i, j, k].map(axis_name);
    match kind {
        EulerKind::Intrinsic => (
            ops::matrix_product(&ck, &ops::matrix_product(&cj, &ci)),
            format!("C_{nk}(c)·C_{nj}(b)·C_{ni}(a)"),
        ),
        EulerKind::Extrinsic => (
            ops::matrix_product(&ci, &ops::matrix_product(&cj, &ck)),
            format!("C_{ni}(a)·C_{nj}(b)·C_{nk}(c)"),
        ),
    }
}

/// The angles, their sequence and kind, and the view's overlay.
pub struct EulerTab {
    /// The axis order.
    pub sequence: EulerSequence,
    /// Intrinsic or extrinsic.
    pub kind: EulerKind,
    /// The angles in the order of application, radians.
    pub angles_rad: [f64; 3],
    /// Follow the recorded orientation instead of the sliders (when there is one).
    pub follow_recording: bool,
    recorded: Option<UnitQuaternion<f64>>,
    overlay: KeyedOverlay,
}

impl Default for EulerTab {
    fn default() -> Self {
        Self {
            sequence: EulerSequence::ZYX,
            kind: EulerKind::Intrinsic,
            angles_rad: [30.0_f64, 20.0, 10.0].map(f64::to_radians),
            follow_recording: false,
            recorded: None,
            overlay: KeyedOverlay::default(),
        }
    }
}

impl EulerTab {
    /// Take this frame's recorded orientation; when following it, the angles become its angles
    /// in the chosen sequence (so the sliders show them).
    pub fn follow(&mut self, recorded: Option<UnitQuaternion<f64>>) {
        self.recorded = recorded.filter(|q| q.coords.iter().all(|c| c.is_finite()));
        if let Some(q) = self.following() {
            self.angles_rad = euler_from_quat(&q, self.sequence, self.kind).angles_rad;
        }
    }

    /// The recorded orientation if it is followed now.
    fn following(&self) -> Option<UnitQuaternion<f64>> {
        self.recorded.filter(|_| self.follow_recording)
    }

    /// The orientation shown, `earth_from_body` (NED): the recording's when following it, else
    /// the angles'.
    pub fn earth_from_body(&self) -> UnitQuaternion<f64> {
        self.following()
            .unwrap_or_else(|| quat_from_euler(self.sequence, self.kind, self.angles_rad))
    }

    /// The sequence chooser, intrinsic/extrinsic, the follow switch and the three angles.
    pub fn controls_ui(&mut self, ui: &mut egui::Ui, recorded_available: bool) {
        ui.horizontal_wrapped(|ui| {
            let label_id = ui.label("Sequence").id;
            egui::ComboBox::from_id_salt("learn_sequence")
                .selected_text(self.sequence.name())
                .height(400.0)
                .show_ui(ui, |ui| {
                    for s in EulerSequence::ALL {
                        ui.selectable_value(&mut self.sequence, s, sequence_choice_text(s));
                    }
                })
                .response
                .labelled_by(label_id);
            ui.selectable_value(&mut self.kind, EulerKind::Intrinsic, INTRINSIC_LABEL)
                .on_hover_text("About the moving (body) axes");
            ui.selectable_value(&mut self.kind, EulerKind::Extrinsic, EXTRINSIC_LABEL)
                .on_hover_text("About the fixed (earth) axes");
        });
        ui.add_enabled_ui(recorded_available, |ui| {
            ui.checkbox(&mut self.follow_recording, FOLLOW_LABEL)
                .on_hover_text("Show the recorded orientation at the playback position")
                .on_disabled_hover_text("Load or play a recording first");
        });
        let [i, j, k] = self.sequence.axes().map(axis_name);
        let about = match self.kind {
            EulerKind::Intrinsic => "moving",
            EulerKind::Extrinsic => "fixed",
        };
        ui.weak(format!(
            "earth_from_body = {} — a about {i}, then b about {j}, then c about {k}, the {about} axes",
            active_formula(self.sequence, self.kind)
        ));
        let following = self.following().is_some();
        ui.add_enabled_ui(!following, |ui| {
            for (n, (label, axis)) in ANGLE_LABELS.iter().zip([i, j, k]).enumerate() {
                let mut a = self.angles_rad[n];
                ui.horizontal(|ui| {
                    if angle_input(ui, label, &mut a, -180.0..=180.0) {
                        self.angles_rad[n] = a;
                    }
                    ui.weak(format!("{} about {axis}", ["a", "b", "c"][n]));
                });
            }
            if ui.button("Zero angles").clicked() {
                self.angles_rad = [0.0; 3];
            }
        });
        if following {
            ui.weak("Following the recording: the angles are the recorded orientation's.");
        }
    }

    /// The controls and every readout (the side panel).
    pub fn side_ui(&mut self, ui: &mut egui::Ui, recorded_available: bool) {
        self.controls_ui(ui, recorded_available);
        ui.weak(
            "In the view: axes 1x, 1y, 1z are the frame after the first rotation, 2x, 2y, 2z \
             after the second, x, y, z the body; ring n turns about the axis of rotation n; the \
             yellow arrow is the axis-angle axis u with its angle.",
        );
        let q = self.earth_from_body();
        let rep = Representations::from_quat(&q);
        readouts_ui(ui, &rep, self.sequence, self.kind, self.angles_rad);
    }

    /// The device view with the intermediate frames, the gimbal rings and the axis-angle arrow.
    pub fn central_ui(&mut self, ui: &mut egui::Ui, device: &mut DeviceView) {
        let q = self.earth_from_body();
        let (sequence, kind, angles) = (self.sequence, self.kind, self.angles_rad);
        let wxyz = quat_to_wxyz(&q);
        let key = hash_key(
            EulerSequence::ALL
                .iter()
                .position(|s| *s == sequence)
                .unwrap_or(0) as u64
                * 2
                + u64::from(kind == EulerKind::Extrinsic),
            &[
                angles[0], angles[1], angles[2], wxyz[0], wxyz[1], wxyz[2], wxyz[3],
            ],
        );
        self.overlay
            .update(key, |o| build_overlay(o, sequence, kind, angles, &q));
        device.ui_with_overlay(ui, glam_quat(&q), &self.overlay.overlay);
    }
}

/// The intermediate frames (after the first and second rotation), the three gimbal rings
/// (each around its rotation axis, in the frame where that rotation happens) and the axis-angle
/// arrow with its angle.
fn build_overlay(
    o: &mut crate::render::Overlay,
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
    earth_from_body: &UnitQuaternion<f64>,
) {
    let origin = glam::Vec3::ZERO;
    let frames = intermediate_frames(sequence, kind, angles_rad);
    o.push_axes(origin, glam_mat3(&frames[0]), 0.5, "1");
    o.push_axes(origin, glam_mat3(&frames[1]), 0.7, "2");
    let axes = rotation_axes_earth(sequence, kind, angles_rad);
    let names = sequence.axes().map(axis_name);
    for (n, axis) in axes.iter().enumerate() {
        let radius = [1.15, 1.0, 0.85][n];
        let color = RING_COLORS[n];
        let normal = glam_vec3(axis);
        o.push_circle(origin, normal, radius, color, 72);
        let (u, _) = normal.normalize_or(glam::Vec3::Z).any_orthonormal_pair();
        o.push_label(u * radius, format!("ring {}: {}", n + 1, names[n]), color);
    }
    let aa = imulab_core::rotation::axis_angle_from_quat(earth_from_body);
    if aa.angle_rad > 1e-6 {
        let tip = glam_vec3(&(aa.axis * 1.6));
        o.push_arrow(origin, tip, AXIS_ANGLE_COLOR);
        o.push_label(
            tip * 1.1,
            // As the Axis-angle grid beside the view writes it.
            format!("α = {}", format_angle_deg(aa.angle_rad.to_degrees())),
            AXIS_ANGLE_COLOR,
        );
    }
}

/// Every representation of the orientation: q and −q, both matrices with their equation numbers
/// in NXP's guide, axis-angle and rotation vector, and all 24 Euler triplets with gimbal-lock flags.
pub fn readouts_ui(
    ui: &mut egui::Ui,
    rep: &Representations,
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
) {
    section(ui, "Quaternion q = (q0, q1, q2, q3), scalar first");
    let q = rep.quaternion_wxyz;
    egui::Grid::new("learn_quat_grid")
        .num_columns(2)
        .spacing([12.0, 4.0])
        .show(ui, |ui| {
            ui.label("q");
            value_label(ui, &quat_text(q));
            ui.end_row();
            ui.label("−q");
            value_label(ui, &quat_text(q.map(|c| -c)));
            ui.end_row();
            let q_conj = conjugate(q);
            ui.label("q* = q^-1");
            value_label(ui, &quat_text(q_conj));
            ui.end_row();
            ui.label("q·q*");
            value_label(ui, &quat_text(hamilton_product(q, q_conj)));
            ui.end_row();
            let log = quat_log(&quat_from_wxyz(q));
            ui.label("log q");
            value_label(ui, &format!("{} rad", vec_text([log.x, log.y, log.z])));
            ui.end_row();
        });
    ui.weak(
        "q and −q are the same rotation (10.2 Eqn. 16); the canonical one has q0 ≥ 0. The \
         conjugate undoes q (Eqns. 12, 15); log q is half the rotation vector.",
    );

    section(ui, "earth_from_body (active rotation matrix)");
    ui.weak(format!(
        "= {} · from q by 10.2 Eqn. 18 (the guide's printed table garbles some entries; this is the \
         matrix it means)",
        active_formula(sequence, kind)
    ));
    if sequence == EulerSequence::ZYX && kind == EulerKind::Intrinsic {
        ui.weak("= C_YPR = C_RPY^T (10.1 Eqn. 25), yaw ψ, pitch θ, roll Φ");
    }
    matrix_ui(ui, "learn_earth_from_body", &rep.earth_from_body);

    section(ui, "body_from_earth = C (frame rotation)");
    ui.weak("A_body = C·A_earth (10.1 Eqn. 4); C is the transpose of earth_from_body.");
    let (c_frames, formula) = body_from_earth_by_frames(sequence, kind, angles_rad);
    let [i, j, k] = sequence.axes();
    let mut eqns: Vec<&str> = Vec::with_capacity(3);
    for e in [frame_equation(i), frame_equation(j), frame_equation(k)] {
        if !eqns.contains(&e) {
            eqns.push(e);
        }
    }
    ui.weak(format!(
        "= {formula} with the frame rotations C of 10.1 ({})",
        eqns.join(", ")
    ));
    if sequence == EulerSequence::ZYX && kind == EulerKind::Intrinsic {
        ui.weak("= C_RPY = C_Φ·C_θ·C_ψ (10.1 Eqn. 24)");
    }
    matrix_ui(ui, "learn_body_from_earth", &rep.body_from_earth);
    let diff = c_frames
        .iter()
        .flatten()
        .zip(rep.body_from_earth.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0_f64, f64::max);
    ui.weak(format!(
        "The product of these C matrices agrees with the matrix above to {diff:.1e} (angles as set)."
    ));

    section(ui, "Axis-angle (10.2 Eqn. 3)");
    let aa = rep.axis_angle;
    egui::Grid::new("learn_axis_angle_grid")
        .num_columns(2)
        .spacing([12.0, 4.0])
        .show(ui, |ui| {
            ui.label("axis u");
            value_label(ui, &vec_text(aa.axis));
            ui.end_row();
            ui.label("angle α");
            value_label(ui, &format_angle_deg(aa.angle_deg));
            ui.end_row();
            ui.label("rotation vector");
            value_label(ui, &format!("{} rad", vec_text(rep.rotation_vector_rad)));
            ui.end_row();
        });
    ui.weak("q = cos(α/2) + u·sin(α/2); drawn in the view as the yellow arrow.");

    section(ui, "All 12 sequences (degrees, principal ranges)");
    ui.weak("Tait–Bryan middle angle in [−90°, 90°], proper in [0°, 180°]; at gimbal lock the third angle is 0.");
    egui::Grid::new("learn_all_euler_grid")
        .num_columns(5)
        .striped(true)
        .spacing([8.0, 3.0])
        .show(ui, |ui| {
            ui.label(egui::RichText::new("seq").strong());
            ui.label(egui::RichText::new("intrinsic angles").strong());
            ui.label("");
            ui.label(egui::RichText::new("extrinsic angles").strong());
            ui.label("");
            ui.end_row();
            for (n, s) in EulerSequence::ALL.iter().enumerate() {
                let mut name = egui::RichText::new(s.name()).monospace();
                if *s == sequence {
                    name = name.strong().underline();
                }
                ui.label(name);
                let cells = [
                    (
                        rep.euler_deg.intrinsic.0[n],
                        rep.gimbal_lock.intrinsic.0[n],
                        kind == EulerKind::Intrinsic,
                    ),
                    (
                        rep.euler_deg.extrinsic.0[n],
                        rep.gimbal_lock.extrinsic.0[n],
                        kind == EulerKind::Extrinsic,
                    ),
                ];
                for (deg, locked, current_kind) in cells {
                    let mut text = egui::RichText::new(angles_text(deg)).monospace().small();
                    if *s == sequence && current_kind {
                        text = text.strong();
                    }
                    ui.label(text);
                    if locked {
                        ui.colored_label(ui.visuals().warn_fg_color, "lock");
                    } else {
                        ui.label("");
                    }
                }
                ui.end_row();
            }
        });
}

/// A 3×3 matrix, one label per row.
pub fn matrix_ui(ui: &mut egui::Ui, id: &str, m: &[[f64; 3]; 3]) {
    ui.push_id(id, |ui| {
        for row in m {
            value_label(ui, &row_text(*row));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use imulab_core::rotation::matrix_from_quat;

    /// The product of the guide's frame rotations `C` (10.1 Eqns. 7, 17, 23) is the transpose of the
    /// active `earth_from_body` for every sequence and kind, over a grid of angles.
    #[test]
    fn frame_rotation_products_are_the_transposed_active_rotation() {
        let grid = [-170.0_f64, -90.0, -33.0, 0.0, 45.0, 90.0, 120.0];
        for sequence in EulerSequence::ALL {
            for kind in [EulerKind::Intrinsic, EulerKind::Extrinsic] {
                for a in grid {
                    for b in grid {
                        for c in [-60.0_f64, 0.0, 100.0] {
                            let angles = [a, b, c].map(f64::to_radians);
                            let (c_frames, _) = body_from_earth_by_frames(sequence, kind, angles);
                            let active = matrix_from_quat(&quat_from_euler(sequence, kind, angles));
                            let expected = frame::transpose(&active);
                            for (x, y) in c_frames.iter().flatten().zip(expected.iter().flatten()) {
                                assert!((x - y).abs() < 1e-12, "{sequence} {kind:?} {angles:?}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// For intrinsic ZYX the product is the guide's `C_RPY` (10.1 Eqn. 24), and the formula says
    /// so.
    #[test]
    fn intrinsic_zyx_is_c_rpy() {
        let (psi, theta, phi) = (0.3, -0.7, 2.1);
        let (c, formula) =
            body_from_earth_by_frames(EulerSequence::ZYX, EulerKind::Intrinsic, [psi, theta, phi]);
        assert_eq!(formula, "C_x(c)·C_y(b)·C_z(a)");
        let c_rpy = frame::c_rpy(psi, theta, phi);
        for (x, y) in c.iter().flatten().zip(c_rpy.iter().flatten()) {
            assert!((x - y).abs() < 1e-15);
        }
        assert_eq!(
            active_formula(EulerSequence::ZYX, EulerKind::Extrinsic),
            "R_x(c)·R_y(b)·R_z(a)"
        );
    }

    #[test]
    fn following_the_recording_sets_the_angles_and_ignores_a_broken_quaternion() {
        let mut tab = EulerTab::default();
        let q = quat_from_euler(EulerSequence::ZYX, EulerKind::Intrinsic, [0.5, 0.2, -1.0]);
        tab.follow(Some(q));
        assert_eq!(
            tab.earth_from_body(),
            quat_from_euler(tab.sequence, tab.kind, tab.angles_rad)
        );
        tab.follow_recording = true;
        tab.follow(Some(q));
        for (a, b) in tab.angles_rad.iter().zip([0.5, 0.2, -1.0]) {
            assert!((a - b).abs() < 1e-12);
        }
        let broken =
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        tab.follow(Some(broken));
        assert!(tab.earth_from_body().coords.iter().all(|c| c.is_finite()));
    }
}
