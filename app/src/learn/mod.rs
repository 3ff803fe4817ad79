//! Learn mode: orientation maths for students and teachers (issue 3), following the theory text
//! (sections 10.1 and 10.2: rotation matrices, Euler angles, quaternions; section 11: hard and
//! soft iron). Every number shown comes from `imulab_core::rotation` / `calibration`.

use std::sync::Arc;

use eframe::glow;
use nalgebra::UnitQuaternion;

use crate::panels::Action;

/// What Learn mode gets from the app each frame.
pub struct LearnContext<'a> {
    /// The recorded (or live) orientation `earth_from_body` (NED) at the playback position, if a
    /// recording is loaded.
    pub recorded_earth_from_body: Option<UnitQuaternion<f64>>,
    /// Requests to the app.
    pub actions: &'a mut Vec<Action>,
}

/// Learn mode's state.
pub struct LearnMode {
    gl: Option<Arc<glow::Context>>,
}

impl LearnMode {
    /// Create the mode (`gl` is `None` in UI tests: views draw placeholders).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self { gl }
    }

    /// Draw the mode into `ui` (everything below the top bar and above the playback bar).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut LearnContext<'_>) {
        let _ = (&self.gl, &ctx.recorded_earth_from_body, &ctx.actions);
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Learn");
        });
    }

    /// Free GL resources (from `eframe::App::on_exit`).
    pub fn destroy(&mut self) {}
}
