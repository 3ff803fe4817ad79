//! The guided session's fit: the biases, scales and misalignments with their standard
//! deviations, "Apply" (the fused orientation then uses the calibrated gyro and accelerometer,
//! as `imulab fuse --imu-cal` does), the exports (imulab's JSON, a C header, Kalibr's
//! `imu.yaml`) through the platform's save with where the file went, and what Send Cal carries.

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::calibration::imu::ImuCalibration;
use imulab_core::calibration::imu::export::{self, ImuExportFormat};

use super::{AXES, ERROR_COLOUR, GuidedContext, GuidedMode};
use crate::calibrate::CalibrateSource;
use crate::panels::Action;

/// Applies the fit to the fused orientation.
pub const APPLY_IMU_LABEL: &str = "Apply gyro & accel";
/// Goes back to the raw gyro and accelerometer.
pub const IMU_RAW_LABEL: &str = "Raw gyro & accel";

/// The file name and button label of each export.
fn export_names(format: ImuExportFormat) -> (&'static str, &'static str) {
    match format {
        ImuExportFormat::Json => ("imu_calibration.json", "JSON"),
        ImuExportFormat::CHeader => ("imu_calibration.h", "C header"),
        ImuExportFormat::Kalibr => ("imu.yaml", "Kalibr yaml"),
    }
}

/// The fit (or why there is none yet) and what to do with it.
pub(super) fn result_ui(ui: &mut egui::Ui, mode: &mut GuidedMode, ctx: &mut GuidedContext<'_>) {
    ui.strong("Calibration (each value ± its 1σ)");
    let error = mode.fit_error();
    if let Some(e) = &error {
        ui.colored_label(ERROR_COLOUR, e);
    }
    let Some(cal) = mode.calibration().cloned() else {
        // A refusal says what is missing; "runs once 9 poses are in" beside it would not be so.
        if error.is_none() {
            ui.label(format!(
                "The fit runs once {} poses are in.",
                mode.options.min_poses
            ));
        }
        return;
    };
    figures_ui(ui, &cal);
    let correction = cal.correction();
    ui.horizontal_wrapped(|ui| {
        if ui.button(APPLY_IMU_LABEL).clicked() {
            ctx.actions.push(Action::SetImuCorrection(Some(correction)));
        }
        if ui
            .add_enabled(ctx.in_force.is_some(), egui::Button::new(IMU_RAW_LABEL))
            .clicked()
        {
            ctx.actions.push(Action::SetImuCorrection(None));
        }
    });
    ui.label(match ctx.in_force {
        Some(c) if *c == correction => "The orientation uses this calibration.",
        Some(_) => "The orientation uses an earlier calibration.",
        None => "The orientation uses the raw gyro and accelerometer.",
    });
    if ctx.source != CalibrateSource::Recording {
        ui.add(
            egui::Label::new(
                "Send Cal sends the applied biases with the magnetometer calibration \
                 (MotionCal's packet has no room for the scales and misalignments).",
            )
            .wrap(),
        );
    }
    ui.strong("Export");
    ui.horizontal_wrapped(|ui| {
        for format in ImuExportFormat::ALL {
            let (file_name, label) = export_names(format);
            if ui.button(label).clicked() {
                mode.saving = Some((file_name.to_owned(), crate::platform::last_save().0));
                ctx.actions.push(Action::SaveFile {
                    file_name: file_name.to_owned(),
                    bytes: export::export(&cal, format).into_bytes(),
                });
            }
        }
    });
    if let Some((name, after)) = &mode.saving {
        let text = match crate::platform::last_save() {
            (n, Some(report)) if n > *after => crate::calibrate::save_report_text(&report),
            _ => {
                // The native dialog is open (or the save has not run yet): keep asking.
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(200));
                format!("Saving {name}…")
            }
        };
        ui.add(egui::Label::new(text).wrap());
    }
}

/// The fitted values with their standard deviations.
fn figures_ui(ui: &mut egui::Ui, cal: &ImuCalibration) {
    let g = STANDARD_GRAVITY_M_PER_S2;
    let mut lines = Vec::new();
    for (i, axis) in AXES.iter().enumerate() {
        lines.push(format!(
            "gyro {axis}  bias {:+.3}±{:.3} °/s  scale {:.4}±{:.4}",
            cal.gyro_bias_rad_per_s[i].to_degrees(),
            cal.gyro_bias_sigma_rad_per_s[i].to_degrees(),
            cal.gyro_matrix[(i, i)],
            cal.gyro_scale_sigma[i],
        ));
    }
    // T_g's off-diagonal angles in core's parameter order (γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx).
    let at = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
    let gyro_angles = angles(&cal.gyro_matrix, &at, &cal.gyro_misalignment_sigma_rad);
    let mut accel_lines = Vec::new();
    for (i, axis) in AXES.iter().enumerate() {
        accel_lines.push(format!(
            "accel {axis} bias {:+.2}±{:.2} mg  scale {:.4}±{:.4}",
            cal.accel_bias_m_per_s2[i] / g * 1e3,
            cal.accel_bias_sigma_m_per_s2[i] / g * 1e3,
            cal.accel_matrix[(i, i)],
            cal.accel_scale_sigma[i],
        ));
    }
    let at = [(0, 1), (0, 2), (1, 2)];
    let accel_angles = angles(&cal.accel_matrix, &at, &cal.accel_misalignment_sigma_rad);
    let residuals = format!(
        "residuals: |a|/g {:.3} %, gravity direction {:.3}°",
        cal.accel_rms_residual * 100.0,
        cal.gyro_rms_residual_rad.to_degrees()
    );
    let line = |ui: &mut egui::Ui, text: &str| {
        ui.add(egui::Label::new(egui::RichText::new(text).monospace()).wrap());
    };
    for l in &lines {
        line(ui, l);
    }
    angles_ui(ui, "gyro misalignment (°):", &gyro_angles);
    for l in &accel_lines {
        line(ui, l);
    }
    angles_ui(ui, "accel non-orthogonality (°):", &accel_angles);
    line(ui, &residuals);
}

/// `label` and its angles on as many rows as the width needs, each angle whole on its row
/// (a single wrapped string would break inside a figure and its σ).
fn angles_ui(ui: &mut egui::Ui, label: &str, angles: &[String]) {
    ui.horizontal_wrapped(|ui| {
        let mono = |text: &str| {
            egui::Label::new(egui::RichText::new(text).monospace())
                .wrap_mode(egui::TextWrapMode::Extend)
        };
        ui.add(mono(label));
        for angle in angles {
            ui.add(mono(angle));
        }
    });
}

/// `xy +0.012±0.004`, …: each angle `M_ij / M_jj` in degrees with its σ.
fn angles(m: &nalgebra::Matrix3<f64>, at: &[(usize, usize)], sigma_rad: &[f64]) -> Vec<String> {
    at.iter()
        .zip(sigma_rad)
        .map(|(&(i, j), sigma)| {
            format!(
                "{}{} {:+.3}±{:.3}",
                AXES[i],
                AXES[j],
                (m[(i, j)] / m[(j, j)]).to_degrees(),
                sigma.to_degrees()
            )
        })
        .collect()
}
