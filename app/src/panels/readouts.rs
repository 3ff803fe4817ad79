//! The orientation readouts: Euler ZYX angles, the rotation matrix and the quaternion of
//! `earth_from_body` (NED) at the playback position.

use imulab_core::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

/// Euler ZYX angles of `earth_from_body` in degrees: `(yaw, pitch, roll)` with
/// `earth_from_body = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn euler_zyx_deg(earth_from_body: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    // nalgebra's `euler_angles` is exactly this sequence; it returns (roll, pitch, yaw).
    let (roll, pitch, yaw) = earth_from_body.euler_angles();
    (yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees())
}

/// Text of an angle readout.
pub fn format_angle_deg(deg: f64) -> String {
    // Avoid "-0.00°" flicker.
    let deg = if deg.abs() < 5e-3 { 0.0 } else { deg };
    format!("{deg:+.2}°")
}

/// Text of a quaternion or matrix component readout.
pub fn format_component(value: f64) -> String {
    // Avoid "-0.0000" flicker.
    let value = if value.abs() < 5e-5 { 0.0 } else { value };
    format!("{value:+.4}")
}

/// What the readouts show.
pub struct ReadoutInput {
    /// Orientation at the playback position.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Sample index at the playback position, if a recording is loaded.
    pub sample_index: Option<usize>,
    /// Whether the recording has a gyroscope (otherwise the orientation is not estimated).
    pub has_gyro: bool,
    /// Fraction of the recording the filter has processed.
    pub filter_fraction: f64,
    /// The sample at the playback position (for the raw readings).
    pub sample: Option<ImuSample>,
    /// The latest magnetometer reading at or before the playback position, µT (or counts, as
    /// [`Self::mag_unit`] says).
    pub mag_ut: Option<Vector3<f64>>,
    /// The unit of the magnetometer reading: `"µT"`, or `"counts"` for a recording of unscaled
    /// counts (as its plots and point cloud say).
    pub mag_unit: &'static str,
    /// Whether the shown estimate's heading comes from a magnetometer. Without one (a 6D
    /// filter, or no magnetometer readings) the yaw is relative to where the estimate began,
    /// neither magnetic nor true north, and no declination is applied to it.
    pub heading_from_mag: bool,
}

/// Draw the readouts (the contents of the left side panel), heading from magnetic north.
pub fn ui(ui: &mut egui::Ui, input: &ReadoutInput) {
    ui_with_heading(ui, input, &crate::field::Heading::magnetic());
}

/// Label of the yaw readout: `"Yaw (magnetic)"` or `"Yaw (true)"`.
pub fn yaw_label(heading: &crate::field::Heading) -> String {
    format!("Yaw ({})", heading.label())
}

/// Label of the yaw readout of an estimate without a magnetometer.
pub const RELATIVE_YAW_LABEL: &str = "Yaw (relative: no magnetometer)";

/// Draw the readouts with the heading from `heading`'s north: the orientation shown (Euler
/// angles, matrix, quaternion) is `true_ned_from_body` when a declination applies.
pub fn ui_with_heading(ui: &mut egui::Ui, input: &ReadoutInput, heading: &crate::field::Heading) {
    let heading = &heading.for_estimate(input.heading_from_mag);
    ui.heading("Orientation");
    ui.weak(if input.heading_from_mag {
        format!(
            "earth_from_body · earth frame NED, x to {} north",
            heading.label()
        )
    } else {
        "earth_from_body · earth frame NED, x to the starting heading (no magnetometer)".to_owned()
    });
    if !input.has_gyro && input.sample_index.is_some() {
        ui.colored_label(
            ui.visuals().warn_fg_color,
            "No gyroscope in this recording: orientation is not estimated.",
        );
    }
    if input.filter_fraction < 1.0 {
        ui.add(
            egui::ProgressBar::new(input.filter_fraction as f32)
                .text("Estimating orientation…")
                .show_percentage(),
        );
    }
    ui.add_space(8.0);

    // q and −q are the same rotation (NXP Sensor Fusion user guide, section 10.2, Eqn. 16): show the canonical one, w ≥ 0.
    let q = &imulab_core::rotation::canonical(&heading.apply(&input.earth_from_body));
    let (yaw, pitch, roll) = euler_zyx_deg(q);
    section(ui, "Euler ZYX (degrees)");
    egui::Grid::new("euler_grid")
        .num_columns(2)
        .spacing([16.0, 4.0])
        .show(ui, |ui| {
            let yaw_name = if input.heading_from_mag {
                yaw_label(heading)
            } else {
                RELATIVE_YAW_LABEL.to_owned()
            };
            for (name, value) in [(yaw_name.as_str(), yaw), ("Pitch", pitch), ("Roll", roll)] {
                ui.label(name);
                value_label(ui, &format_angle_deg(value));
                ui.end_row();
            }
        });

    ui.add_space(8.0);
    section(ui, "Rotation matrix");
    let m = q.to_rotation_matrix();
    egui::Grid::new("matrix_grid")
        .num_columns(3)
        .spacing([10.0, 4.0])
        .striped(true)
        .show(ui, |ui| {
            for row in 0..3 {
                for col in 0..3 {
                    value_label(ui, &format_component(m[(row, col)]));
                }
                ui.end_row();
            }
        });

    ui.add_space(8.0);
    section(ui, "Quaternion (w, x, y, z)").on_hover_text(
        "Hamilton, scalar first; the canonical sign w ≥ 0 (−q is the same rotation)",
    );
    egui::Grid::new("quaternion_grid")
        .num_columns(2)
        .spacing([16.0, 4.0])
        .show(ui, |ui| {
            for (name, value) in [("w", q.w), ("x", q.i), ("y", q.j), ("z", q.k)] {
                ui.label(name);
                value_label(ui, &format_component(value));
                ui.end_row();
            }
        });

    if let Some(sample) = &input.sample {
        ui.add_space(8.0);
        section(ui, "Sensors now");
        let gyro = sample.gyro_rad_per_s.map(|g| g.map(f64::to_degrees));
        let accel = sample
            .accel_m_per_s2
            .map(|a| a / imulab_core::STANDARD_GRAVITY_M_PER_S2);
        egui::Grid::new("sensor_grid")
            .num_columns(4)
            .spacing([6.0, 2.0])
            .show(ui, |ui| {
                for (name, value, unit) in [
                    ("gyro", gyro, "°/s"),
                    ("accel", accel, "g"),
                    ("mag", input.mag_ut, input.mag_unit),
                ] {
                    let Some(v) = value else { continue };
                    ui.weak(name);
                    for c in v.iter() {
                        ui.label(egui::RichText::new(format!("{c:+.2}")).monospace());
                    }
                    ui.weak(unit);
                    ui.end_row();
                }
            });
    }
    if let Some(index) = input.sample_index {
        ui.add_space(4.0);
        ui.weak(format!("sample #{index}"));
    }
}

fn section(ui: &mut egui::Ui, title: &str) -> egui::Response {
    ui.label(egui::RichText::new(title).strong())
}

fn value_label(ui: &mut egui::Ui, text: &str) {
    ui.label(egui::RichText::new(text).monospace());
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::kittest::Queryable as _;

    #[test]
    fn euler_angles_round_trip_zyx() {
        let (yaw, pitch, roll) = (30.0_f64, -20.0_f64, 10.0_f64);
        let q = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw.to_radians())
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), pitch.to_radians())
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), roll.to_radians());
        let (y, p, r) = euler_zyx_deg(&q);
        assert!((y - yaw).abs() < 1e-9 && (p - pitch).abs() < 1e-9 && (r - roll).abs() < 1e-9);
    }

    #[test]
    fn the_quaternion_is_shown_with_its_canonical_sign() {
        // A rotation stored with w < 0: the readouts show −q (w ≥ 0), the same rotation.
        let q = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(-0.5, 0.5, -0.5, 0.5));
        let input = ReadoutInput {
            earth_from_body: q,
            sample_index: None,
            has_gyro: true,
            filter_fraction: 1.0,
            sample: None,
            mag_ut: None,
            mag_unit: "µT",
            heading_from_mag: true,
        };
        let h = egui_kittest::Harness::new_ui(|ui| super::ui(ui, &input));
        assert_eq!(h.query_all_by_label("+0.5000").count(), 2, "w and y of −q");
        assert_eq!(h.query_all_by_label("-0.5000").count(), 2, "x and z of −q");
        // The matrix is the same either way: R(q) = R(−q).
        let m = q.to_rotation_matrix();
        for v in m.matrix().iter() {
            assert!(h.query_all_by_label(&format_component(*v)).count() >= 1);
        }
    }

    #[test]
    fn without_a_magnetometer_the_yaw_is_relative_and_no_declination_turns_it() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7);
        let input = ReadoutInput {
            earth_from_body: q,
            sample_index: None,
            has_gyro: true,
            filter_fraction: 1.0,
            sample: None,
            mag_ut: None,
            mag_unit: "µT",
            heading_from_mag: false,
        };
        // A true-north setting with a 20° declination is ignored: the yaw has no north.
        let heading = crate::field::Heading {
            declination_rad: Some(20_f64.to_radians()),
            note: None,
        };
        let h = egui_kittest::Harness::new_ui(|ui| super::ui_with_heading(ui, &input, &heading));
        h.get_by_label(RELATIVE_YAW_LABEL);
        assert!(h.query_by_label("Yaw (true)").is_none());
        assert!(h.query_by_label("Yaw (magnetic)").is_none());
        let yaw = euler_zyx_deg(&imulab_core::rotation::canonical(&q)).0;
        h.get_by_label(&format_angle_deg(yaw));
    }

    #[test]
    fn components_never_print_negative_zero() {
        assert_eq!(format_component(-0.000_01), "+0.0000");
        assert_eq!(format_component(-0.5), "-0.5000");
        assert_eq!(format_angle_deg(12.346), "+12.35°");
    }

    #[test]
    fn the_magnetometer_reading_is_in_the_recording_s_unit() {
        let mag = Vector3::new(-69.0, 85.0, -129.5);
        let sample = ImuSample {
            time_secs: 0.0,
            gyro_rad_per_s: None,
            accel_m_per_s2: None,
            mag_ut: Some(mag),
        };
        for unit in ["counts", "µT"] {
            let input = ReadoutInput {
                earth_from_body: UnitQuaternion::identity(),
                sample_index: Some(0),
                has_gyro: true,
                filter_fraction: 1.0,
                sample: Some(sample),
                mag_ut: Some(mag),
                mag_unit: unit,
                heading_from_mag: true,
            };
            let h = egui_kittest::Harness::new_ui(|ui| super::ui(ui, &input));
            h.get_by_label(unit);
            let other = if unit == "µT" { "counts" } else { "µT" };
            assert!(
                h.query_by_label(other).is_none(),
                "{unit}: {other} shown too"
            );
        }
    }
}
