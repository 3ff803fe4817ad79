//! The gimbal-lock tab: how close the middle angle is to its singularity in the chosen sequence
//! (a meter), and a guided demonstration that at the singularity the first and third angles do
//! the same thing (a degree of freedom is lost), while the quaternion passes smoothly through.
//! Uses the Euler tab's angles, sequence and device view.

use std::f64::consts::FRAC_PI_2;

use imulab_core::rotation::{
    angular_distance_rad, canonical, euler_from_quat, quat_from_euler, quat_to_wxyz,
};

use super::euler::{EulerTab, axis_name};
use super::{angles_text, quat_text, section, value_label};
use crate::panels::readouts::format_angle_deg;

/// The status text at gimbal lock (what the UI test looks for).
pub const LOCKED_TEXT: &str = "Gimbal lock: LOCKED";
/// Within this distance of the singularity (radians, 0.05°) the meter says [`LOCKED_TEXT`].
pub const LOCKED_WITHIN_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;
/// Below this distance (radians, 10°) the meter warns that the lock is close.
pub const CLOSE_WITHIN_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// The turn used in the demonstration, radians (20°).
pub const DEMO_TURN_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// The step across the singularity in the demonstration, radians (0.1°).
pub const DEMO_STEP_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

/// The meter's status line for a distance from the singularity (radians) and core's flag.
pub fn status_text(distance_rad: f64, core_flag: bool) -> String {
    if core_flag || distance_rad < LOCKED_WITHIN_RAD {
        LOCKED_TEXT.to_owned()
    } else if distance_rad < CLOSE_WITHIN_RAD {
        format!(
            "Gimbal lock: close ({:.2}° away)",
            distance_rad.to_degrees()
        )
    } else {
        format!("Gimbal lock: free ({:.1}° away)", distance_rad.to_degrees())
    }
}

/// The gimbal-lock tab (its state is the Euler tab's; nothing of its own yet).
#[derive(Default)]
pub struct GimbalTab {}

impl GimbalTab {
    /// The meter, the explanation and the guided steps.
    pub fn side_ui(&mut self, ui: &mut egui::Ui, euler: &mut EulerTab, recorded: bool) {
        euler.controls_ui(ui, recorded);
        let (sequence, kind) = (euler.sequence, euler.kind);
        let q = euler.earth_from_body();
        let e = euler_from_quat(&q, sequence, kind);
        let distance = e.gimbal_lock_distance_rad();
        let proximity = (1.0 - distance / FRAC_PI_2).clamp(0.0, 1.0);
        let [i, j, k] = sequence.axes().map(axis_name);
        let (singular, singular_rad) = if sequence.is_proper() {
            ("0° or 180°", 0.0)
        } else {
            ("±90°", FRAC_PI_2)
        };

        section(ui, "Proximity meter");
        ui.add(egui::ProgressBar::new(proximity as f32).text(format!(
            "{:.0} % of the way to the singularity",
            proximity * 100.0
        )));
        let status = status_text(distance, e.gimbal_lock);
        if status == LOCKED_TEXT {
            ui.colored_label(ui.visuals().error_fg_color, status);
        } else if distance < CLOSE_WITHIN_RAD {
            ui.colored_label(ui.visuals().warn_fg_color, status);
        } else {
            ui.label(status);
        }
        ui.weak(format!(
            "{}: singular when the middle angle b (about {j}) is {singular}. Then the first axis \
             ({i}) and the third ({k}) line up: rings 1 and 3 coincide in the view, and the two \
             angles turn the body about the same axis.",
            sequence.name()
        ));
        value_label(
            ui,
            &format!(
                "middle angle now: {}",
                format_angle_deg(e.angles_rad[1].to_degrees())
            ),
        );

        section(ui, "Guided demonstration");
        ui.label("Step 1: put the middle angle at the singularity.");
        if ui.button("Go to the singularity").clicked() {
            euler.follow_recording = false;
            euler.angles_rad[1] = singular_rad;
        }

        ui.label("Step 2: turn the first angle, or the third — the same motion?");
        let [a, b, c] = euler.angles_rad;
        let d = DEMO_TURN_RAD;
        let q_first = quat_from_euler(sequence, kind, [a + d, b, c]);
        let q_third_plus = quat_from_euler(sequence, kind, [a, b, c + d]);
        let q_third_minus = quat_from_euler(sequence, kind, [a, b, c - d]);
        let (sign, q_third) = if angular_distance_rad(&q_first, &q_third_plus)
            <= angular_distance_rad(&q_first, &q_third_minus)
        {
            ("+", q_third_plus)
        } else {
            ("−", q_third_minus)
        };
        let apart = angular_distance_rad(&q_first, &q_third);
        egui::Grid::new("learn_gimbal_demo")
            .num_columns(2)
            .spacing([10.0, 4.0])
            .show(ui, |ui| {
                ui.label("angle 1 + 20°");
                value_label(ui, &quat_text(quat_to_wxyz(&canonical(&q_first))));
                ui.end_row();
                ui.label(format!("angle 3 {sign} 20°"));
                value_label(ui, &quat_text(quat_to_wxyz(&canonical(&q_third))));
                ui.end_row();
                ui.label("apart by");
                value_label(ui, &format!("{:.4}°", apart.to_degrees()));
                ui.end_row();
            });
        if apart < 1e-6 {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!(
                    "Identical: (a + 20°, b, c) and (a, b, c {sign} 20°) are the same orientation. \
                     Only a {sign} c matters — one degree of freedom is lost."
                ),
            );
        } else {
            ui.weak("Different orientations: away from the singularity the first and third angles are independent.");
        }
        ui.horizontal_wrapped(|ui| {
            if ui.button("Turn angle 1 by +20°").clicked() {
                euler.follow_recording = false;
                euler.angles_rad[0] += d;
            }
            if ui.button(format!("Turn angle 3 by {sign}20°")).clicked() {
                euler.follow_recording = false;
                euler.angles_rad[2] += if sign == "+" { d } else { -d };
            }
        });

        ui.label("Step 3: cross the singularity slowly (middle angle ±0.1°).");
        let crossing = [
            singular_rad - DEMO_STEP_RAD,
            singular_rad,
            singular_rad + DEMO_STEP_RAD,
        ];
        let qs = crossing.map(|m| quat_from_euler(sequence, kind, [a, m, c]));
        egui::Grid::new("learn_gimbal_crossing")
            .num_columns(3)
            .striped(true)
            .spacing([8.0, 3.0])
            .show(ui, |ui| {
                ui.label(egui::RichText::new("b set").strong());
                ui.label(egui::RichText::new("angles read back").strong());
                ui.label(egui::RichText::new("q").strong());
                ui.end_row();
                for (m, q) in crossing.iter().zip(&qs) {
                    let back = euler_from_quat(q, sequence, kind);
                    // As the angles read back beside it are written.
                    ui.label(format_angle_deg(m.to_degrees()));
                    ui.label(
                        egui::RichText::new(angles_text(back.to_degrees()))
                            .monospace()
                            .small(),
                    );
                    ui.label(
                        egui::RichText::new(quat_text(quat_to_wxyz(&canonical(q))))
                            .monospace()
                            .small(),
                    );
                    ui.end_row();
                }
            });
        let step = angular_distance_rad(&qs[0], &qs[2]).to_degrees();
        ui.weak(format!(
            "The quaternions differ by {step:.3}° — they move smoothly, with no special point. \
             The angles read back jump: at the singularity only a combination of a and c is \
             defined, and the extraction has to choose (imulab sets c = 0 there)."
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_locked_close_and_free() {
        assert_eq!(status_text(0.0, false), LOCKED_TEXT);
        assert_eq!(status_text(1.0, true), LOCKED_TEXT);
        assert!(status_text(2.0_f64.to_radians(), false).starts_with("Gimbal lock: close"));
        assert!(status_text(45.0_f64.to_radians(), false).starts_with("Gimbal lock: free"));
    }
}
