//! Calibrate mode: the magnetometer calibration session (issue 4). Every number shown comes
//! from `imulab_core::calibration`; the model everywhere is
//! `m_cal = soft_iron · (m_raw − hard_iron)`.

use std::sync::Arc;

use eframe::glow;
use nalgebra::UnitQuaternion;

use crate::panels::Action;
use crate::session::Session;

/// What Calibrate mode gets from the app each frame.
pub struct CalibrateContext<'a> {
    /// The loaded recording (its magnetometer and accelerometer samples, its current
    /// calibration in `mag_calibration`).
    pub session: Option<&'a Session>,
    /// Playback position, seconds from the start.
    pub playback_time_secs: f64,
    /// The fused orientation `earth_from_body` (NED) at the playback position.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Requests to the app: [`Action::SetMagCalibration`] applies a calibration to the fused
    /// orientation, [`Action::SaveFile`] downloads / saves an export.
    pub actions: &'a mut Vec<Action>,
}

/// Calibrate mode's state.
pub struct CalibrateMode {
    gl: Option<Arc<glow::Context>>,
}

impl CalibrateMode {
    /// Create the mode (`gl` is `None` in UI tests: views draw placeholders).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self { gl }
    }

    /// Draw the mode into `ui` (everything below the top bar and above the playback bar).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut CalibrateContext<'_>) {
        let _ = (
            &self.gl,
            ctx.playback_time_secs,
            &ctx.earth_from_body,
            &ctx.actions,
        );
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Calibrate");
            if ctx.session.is_none() {
                ui.label("Open a recording with magnetometer data.");
            }
        });
    }

    /// Free GL resources (from `eframe::App::on_exit`).
    pub fn destroy(&mut self) {}
}
