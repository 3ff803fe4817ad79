//! Calibrate mode: calibrating the magnetometer of a recording. Every number shown comes
//! from `imulab_core::calibration`; the model everywhere is
//! `m_cal = soft_iron · (m_raw − hard_iron)`.
//!
//! Layout: options, the numbers, Apply and the exports on the left; the coverage map, the Send
//! Cal metrics and where to turn the device next on the right; the raw and corrected clouds in
//! the centre with the side-by-side fits below them.
//!
//! Work per frame is bounded: the fit runs once per recording / option / exclusion change
//! ([`state::FitKey`]) on at most [`state::MAX_FIT_POINTS`] readings, and the comparison fits
//! run one per frame after it.

pub mod cloud;
pub mod coverage;
pub mod exports;
pub mod fits;
pub mod numbers;
pub mod state;

use std::sync::Arc;

use eframe::glow;
use imulab_core::calibration::{CalibrationReport, FitModel};
use nalgebra::{UnitQuaternion, Vector3};

use self::exports::ExportFormat;
use self::state::{Comparison, FitInput, FitKey, FitOptions, MainFit, ModelSel, PointStatus};
use crate::convert::{quat_to_glam, vec_to_glam};
use crate::loaded_recording::LoadedRecording;
use crate::panels::Action;
use crate::render::{DeviceView, Overlay, PointCloudView};

/// Text of the button that applies the fit to the fused orientation.
pub const APPLY_LABEL: &str = "Apply to orientation";
/// Text of the button that goes back to raw magnetometer readings.
pub const USE_RAW_LABEL: &str = "Use raw";
/// Text of the button that copies the C header.
pub const COPY_C_HEADER_LABEL: &str = "Copy C header";
/// Text of the button that excludes points with large residuals.
pub const EXCLUDE_LABEL: &str = "Exclude outliers";
/// Label of the slider of the exclusion threshold (times the residual RMS).
pub const OUTLIER_SLIDER_LABEL: &str = "× RMS";
/// Text of the button that restores every excluded point.
pub const RESTORE_LABEL: &str = "Restore all";
/// Text of the button that loads the demo when there is nothing to calibrate.
pub const LOAD_DEMO_LABEL: &str = "Load the demo recording";
/// Shown when the recording has no magnetometer readings.
pub const NO_MAG_MESSAGE: &str = "This recording has no magnetometer data: there is nothing to calibrate. Open a recording with magnetometer columns, or try the demo.";
/// Shown when nothing is loaded.
pub const NO_RECORDING_MESSAGE: &str =
    "No recording loaded. Open one with magnetometer data, or try the demo.";

/// What Calibrate mode gets from the app each frame.
pub struct CalibrateContext<'a> {
    /// The loaded recording (its magnetometer and accelerometer samples, its current
    /// calibration in `mag_calibration`).
    pub recording: Option<&'a LoadedRecording>,
    /// Playback position, seconds from the start.
    pub playback_time_secs: f64,
    /// The fused orientation `earth_from_body` (NED) at the playback position.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Requests to the app: [`Action::SetMagCalibration`] applies a calibration to the fused
    /// orientation, [`Action::SaveFile`] downloads / saves an export.
    pub actions: &'a mut Vec<Action>,
}

/// The user's exclusions.
struct Exclusions {
    /// Per input point: excluded by the user.
    excluded: Vec<bool>,
    /// Bumped whenever `excluded` changes.
    generation: u64,
    /// The "exclude |residual| > k·σ" factor.
    k_sigma: f64,
}

impl Exclusions {
    fn count(&self) -> usize {
        self.excluded.iter().filter(|e| **e).count()
    }
}

/// How the two clouds are shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum CloudLayout {
    SideBySide,
    Raw,
    Corrected,
}

/// Calibrate mode's state.
pub struct CalibrateMode {
    raw_view: PointCloudView,
    corrected_view: PointCloudView,
    device_view: DeviceView,
    options: FitOptions,
    /// The known-field value while its drag value is being dragged (committed on release).
    field_being_dragged: Option<f64>,
    input: Option<FitInput>,
    exclusions: Exclusions,
    fit: Option<MainFit>,
    comparison: Option<Comparison>,
    clouds: cloud::Clouds,
    layout: CloudLayout,
    device_overlay: Overlay,
    note: Option<String>,
}

impl CalibrateMode {
    /// Create the mode (`gl` is `None` in UI tests: views draw placeholders).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self {
            raw_view: PointCloudView::new(gl.clone()),
            corrected_view: PointCloudView::new(gl.clone()),
            device_view: DeviceView::new(gl),
            options: FitOptions::default(),
            field_being_dragged: None,
            input: None,
            exclusions: Exclusions {
                excluded: Vec::new(),
                generation: 0,
                k_sigma: 2.5,
            },
            fit: None,
            comparison: None,
            clouds: cloud::Clouds::default(),
            layout: CloudLayout::SideBySide,
            device_overlay: Overlay::default(),
            note: None,
        }
    }

    /// The current fit's report (tests and embedders; `None` before a fit or if it failed).
    pub fn report(&self) -> Option<&CalibrationReport> {
        self.fit.as_ref().and_then(|f| f.result.as_ref().ok())
    }

    /// The readings the fit uses (after thinning).
    pub fn input(&self) -> Option<&FitInput> {
        self.input.as_ref()
    }

    /// How many input points the user excluded.
    pub fn excluded_count(&self) -> usize {
        self.exclusions.count()
    }

    /// The models of the side-by-side comparison computed so far.
    pub fn compared_models(&self) -> Vec<FitModel> {
        self.comparison
            .as_ref()
            .map(|c| c.done.iter().map(|d| d.model).collect())
            .unwrap_or_default()
    }

    /// The fit options (tests may change them).
    pub fn options_mut(&mut self) -> &mut FitOptions {
        &mut self.options
    }

    /// Draw the mode into `ui` (everything below the top bar and above the playback bar).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut CalibrateContext<'_>) {
        let Some(recording) = ctx.recording else {
            self.input = None;
            self.fit = None;
            self.comparison = None;
            empty_ui(ui, NO_RECORDING_MESSAGE, ctx.actions, true);
            return;
        };
        self.sync(recording);
        let Some(input) = &self.input else {
            return;
        };
        if input.mag.is_empty() {
            empty_ui(ui, NO_MAG_MESSAGE, ctx.actions, false);
            return;
        }
        if let (Some(c), Some(input)) = (&mut self.comparison, &self.input)
            && c.step(input, &self.exclusions.excluded)
        {
            ui.ctx().request_repaint();
        }

        let unit = input.unit();
        let now_raw = recording.mag_at(ctx.playback_time_secs);
        let cal = self.fit.as_ref().and_then(MainFit::calibration).cloned();
        let now_cal = match (&cal, &now_raw) {
            (Some(c), Some(m)) => Some(c.apply(m)),
            _ => None,
        };

        egui::Panel::left("calibrate_left")
            .resizable(true)
            .default_size(340.0)
            .min_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.left_ui(ui, recording, ctx.actions, unit);
                });
            });
        egui::Panel::right("calibrate_right")
            .resizable(true)
            .default_size(360.0)
            .min_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.right_ui(ui, &ctx.earth_from_body, now_cal);
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let table_height = if self.comparison.is_some() {
                (ui.available_height() * 0.38).clamp(150.0, 260.0)
            } else {
                0.0
            };
            let cloud_height = (ui.available_height() - table_height).max(120.0);
            ui.allocate_ui(egui::vec2(ui.available_width(), cloud_height), |ui| {
                self.clouds_ui(ui, now_raw, now_cal, unit);
            });
            if let Some(comparison) = &self.comparison {
                ui.separator();
                ui.strong("The fits side by side");
                if let Some(r) = self.fit.as_ref().and_then(|f| f.result.as_ref().ok()) {
                    ui.label(format!("Chosen: {}", r.reason));
                }
                let chosen = cal.as_ref().map(|c| c.model);
                egui::ScrollArea::both()
                    .id_salt("calibrate_fits_scroll")
                    .show(ui, |ui| {
                        fits::table_ui(ui, comparison, chosen, unit);
                    });
            }
        });
    }

    /// Take the readings of a newly loaded recording; refit when the key changes.
    fn sync(&mut self, recording: &LoadedRecording) {
        if self
            .input
            .as_ref()
            .is_none_or(|i| i.generation != recording.cloud.generation)
        {
            let input = FitInput::from_recording(recording);
            self.exclusions.excluded = vec![false; input.mag.len()];
            self.exclusions.generation = self.exclusions.generation.wrapping_add(1);
            self.input = Some(input);
            self.fit = None;
            self.comparison = None;
            self.note = None;
        }
        let Some(input) = &self.input else {
            return;
        };
        if input.mag.is_empty() {
            return;
        }
        if input.accel.is_none() && self.options.model == ModelSel::Fixed(FitModel::Joint) {
            self.options.model = ModelSel::Auto;
        }
        let key = FitKey::new(input, self.options, self.exclusions.generation);
        if self.fit.as_ref().is_none_or(|f| f.key != key) {
            let fit = MainFit::compute(input, &self.exclusions.excluded, key);
            self.clouds.rebuild(input, Some(&fit), input.unit());
            self.comparison = Some(Comparison::new(input, &fit));
            self.fit = Some(fit);
        }
    }

    fn left_ui(
        &mut self,
        ui: &mut egui::Ui,
        recording: &LoadedRecording,
        actions: &mut Vec<Action>,
        unit: &str,
    ) {
        let Some(input) = &self.input else {
            return;
        };
        ui.heading("Magnetometer calibration");
        if input.thinned() {
            ui.weak(format!(
                "Fitting {} of {} readings (thinned evenly over space to keep the fit fast).",
                input.mag.len(),
                input.total_mag
            ));
        } else {
            ui.weak(format!("Fitting all {} readings.", input.mag.len()));
        }
        if input.accel.is_none() {
            ui.weak("No accelerometer paired with every reading: no joint fit, no inclination.");
        }
        ui.separator();
        let has_accel = input.accel.is_some();
        egui::ComboBox::from_label("model")
            .selected_text(self.options.model.label())
            .show_ui(ui, |ui| {
                for m in ModelSel::ALL {
                    let enabled = has_accel || m != ModelSel::Fixed(FitModel::Joint);
                    ui.add_enabled_ui(enabled, |ui| {
                        ui.selectable_value(&mut self.options.model, m, m.label());
                    });
                }
            });
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.options.known_field, "known field strength");
            let mut field = self
                .field_being_dragged
                .unwrap_or(self.options.field_strength);
            let response = ui.add_enabled(
                self.options.known_field,
                egui::DragValue::new(&mut field)
                    .range(0.001..=1e6)
                    .speed(0.1)
                    .suffix(format!(" {unit}")),
            );
            // Refit when the drag ends, not on every step of it (a fit takes ~0.1 s).
            if response.dragged() {
                self.field_being_dragged = Some(field);
            } else {
                self.options.field_strength = field;
                self.field_being_dragged = None;
            }
        });
        ui.checkbox(&mut self.options.robust, "robust refinement (Huber)")
            .on_hover_text("Down-weights disturbed readings; off keeps the algebraic fit.");
        ui.separator();

        let Some(fit) = &self.fit else {
            return;
        };
        let report = match &fit.result {
            Ok(r) => r,
            Err(e) => {
                ui.colored_label(
                    egui::Color32::from_rgb(230, 80, 70),
                    format!("The fit failed: {e}"),
                );
                outliers_ui(ui, fit, &mut self.exclusions);
                return;
            }
        };
        numbers::numbers_ui(ui, report, unit, input.mag.len(), self.exclusions.count());
        ui.collapsing("why this model", |ui| {
            ui.label(&report.reason);
        });
        ui.separator();
        outliers_ui(ui, fit, &mut self.exclusions);
        ui.separator();
        apply_ui(ui, recording, report, actions);
        ui.separator();
        exports_ui(ui, fit, actions, &mut self.note);
    }

    fn right_ui(
        &mut self,
        ui: &mut egui::Ui,
        earth_from_body: &UnitQuaternion<f64>,
        now_cal: Option<Vector3<f64>>,
    ) {
        ui.strong("Coverage (MotionCal's 100 regions)");
        let Some(report) = self.fit.as_ref().and_then(|f| f.result.as_ref().ok()) else {
            ui.weak("No fit yet.");
            return;
        };
        let g = coverage::guidance(&report.coverage, now_cal);
        coverage::map_ui(ui, &report.coverage, now_cal, g.target_region);
        ui.weak(
            "Calibrated field direction in the body frame. Dark red: empty, orange: 1, \
             yellow: 2, green: 3+ readings. White dot: now; ringed: next target.",
        );
        ui.add_space(4.0);
        ui.strong("Send Cal thresholds");
        coverage::thresholds_ui(ui, report);
        ui.add_space(4.0);
        ui.strong("Where to turn next");
        ui.label(coverage::guidance_text(&g));
        let overlay = coverage::device_overlay(earth_from_body, now_cal, g.target_body);
        if overlay.lines != self.device_overlay.lines
            || overlay.labels != self.device_overlay.labels
        {
            let generation = self.device_overlay.generation.wrapping_add(1);
            self.device_overlay = Overlay {
                generation,
                ..overlay
            };
        }
        let height = 220.0_f32.min(ui.available_height().max(120.0));
        ui.allocate_ui(egui::vec2(ui.available_width(), height), |ui| {
            self.device_view.ui_with_overlay(
                ui,
                quat_to_glam(earth_from_body),
                &self.device_overlay,
            );
        });
        ui.weak("Orientation at the playback position; blue: the field, orange: turn it onto the field.");
    }

    fn clouds_ui(
        &mut self,
        ui: &mut egui::Ui,
        now_raw: Option<Vector3<f64>>,
        now_cal: Option<Vector3<f64>>,
        unit: &str,
    ) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.layout, CloudLayout::SideBySide, "side by side");
            ui.selectable_value(&mut self.layout, CloudLayout::Raw, "raw");
            ui.selectable_value(&mut self.layout, CloudLayout::Corrected, "corrected");
            ui.weak(format!(
                "colour: |residual| (0 … {} {unit}), grey: not used",
                numbers::fmt_num(self.clouds.scale, 2)
            ));
        });
        let raw_highlight = now_raw.as_ref().map(vec_to_glam);
        let cal_highlight = now_cal.as_ref().map(vec_to_glam);
        match self.layout {
            CloudLayout::SideBySide => {
                ui.columns(2, |cols| {
                    if let [left, right] = cols {
                        left.label("raw, with the fitted ellipsoid");
                        self.raw_view.ui_with_overlay(
                            left,
                            &self.clouds.raw,
                            raw_highlight,
                            &self.clouds.raw_overlay,
                        );
                        right.label("corrected, with the ideal sphere");
                        self.corrected_view.ui_with_overlay(
                            right,
                            &self.clouds.corrected,
                            cal_highlight,
                            &self.clouds.corrected_overlay,
                        );
                    }
                });
            }
            CloudLayout::Raw => {
                self.raw_view.ui_with_overlay(
                    ui,
                    &self.clouds.raw,
                    raw_highlight,
                    &self.clouds.raw_overlay,
                );
            }
            CloudLayout::Corrected => {
                self.corrected_view.ui_with_overlay(
                    ui,
                    &self.clouds.corrected,
                    cal_highlight,
                    &self.clouds.corrected_overlay,
                );
            }
        }
    }

    /// Free GL resources (from `eframe::App::on_exit`).
    pub fn destroy(&mut self) {
        self.raw_view.destroy();
        self.corrected_view.destroy();
        self.device_view.destroy();
    }
}

/// The outlier controls: exclude readings with large residuals, restore them.
fn outliers_ui(ui: &mut egui::Ui, fit: &MainFit, ex: &mut Exclusions) {
    ui.strong("Outliers");
    ui.add(
        egui::Slider::new(&mut ex.k_sigma, 1.0..=8.0)
            .text(OUTLIER_SLIDER_LABEL)
            .fixed_decimals(1),
    );
    let threshold = ex.k_sigma * fit.rms;
    let would = fit
        .residuals
        .iter()
        .zip(&fit.status)
        .filter(|(r, s)| **s == PointStatus::Used && r.abs() > threshold)
        .count();
    ui.horizontal(|ui| {
        if ui
            .add_enabled(would > 0, egui::Button::new(EXCLUDE_LABEL))
            .on_hover_text(format!(
                "Exclude the {would} used readings with |residual| > {:.1} × RMS and refit",
                ex.k_sigma
            ))
            .clicked()
        {
            for (i, (r, s)) in fit.residuals.iter().zip(&fit.status).enumerate() {
                if *s == PointStatus::Used
                    && r.abs() > threshold
                    && let Some(e) = ex.excluded.get_mut(i)
                {
                    *e = true;
                }
            }
            ex.generation = ex.generation.wrapping_add(1);
        }
        let excluded = ex.count();
        if ui
            .add_enabled(excluded > 0, egui::Button::new(RESTORE_LABEL))
            .on_hover_text(format!(
                "Put the {excluded} excluded readings back and refit"
            ))
            .clicked()
        {
            ex.excluded.iter_mut().for_each(|e| *e = false);
            ex.generation = ex.generation.wrapping_add(1);
        }
    });
    ui.weak(format!(
        "{would} would be excluded (|residual| > {} ); {} excluded now.",
        numbers::fmt_num(threshold, 2),
        ex.count()
    ));
}

/// The message card when there is nothing to calibrate.
fn empty_ui(ui: &mut egui::Ui, message: &str, actions: &mut Vec<Action>, offer_open: bool) {
    egui::CentralPanel::default().show(ui, |ui| {
        ui.vertical_centered(|ui| {
            ui.add_space(60.0);
            ui.heading("Magnetometer calibration");
            ui.add_space(8.0);
            ui.label(message);
            ui.add_space(8.0);
            ui.horizontal(|ui| {
                if offer_open && ui.button("Open a recording…").clicked() {
                    actions.push(Action::OpenRecording);
                }
                if crate::demo::has_demo() && ui.button(LOAD_DEMO_LABEL).clicked() {
                    actions.push(Action::LoadDemo);
                }
            });
        });
    });
}

/// "Apply to orientation" / "Use raw", and which calibration is in force.
fn apply_ui(
    ui: &mut egui::Ui,
    recording: &LoadedRecording,
    report: &CalibrationReport,
    actions: &mut Vec<Action>,
) {
    ui.strong("Orientation");
    ui.horizontal(|ui| {
        if ui
            .button(APPLY_LABEL)
            .on_hover_text("Recompute the fused orientation with these corrected readings")
            .clicked()
        {
            actions.push(Action::SetMagCalibration(Some(report.calibration.clone())));
        }
        if ui
            .add_enabled(
                recording.mag_calibration.is_some(),
                egui::Button::new(USE_RAW_LABEL),
            )
            .on_hover_text("Recompute the fused orientation with the raw readings")
            .clicked()
        {
            actions.push(Action::SetMagCalibration(None));
        }
    });
    let green = egui::Color32::from_rgb(90, 200, 110);
    match &recording.mag_calibration {
        Some(c) if *c == report.calibration => {
            ui.colored_label(green, "In force: this calibration.");
        }
        Some(c) => {
            ui.colored_label(
                egui::Color32::from_rgb(230, 170, 60),
                format!(
                    "In force: an earlier calibration ({}, B = {}).",
                    state::model_label(c.model),
                    numbers::fmt_num(c.raw_field_strength, 2)
                ),
            );
        }
        None => {
            ui.label("In force: raw readings (no calibration).");
        }
    }
}

/// The button label of an export format (core's menu label).
pub fn export_label(format: ExportFormat) -> &'static str {
    format.label()
}

/// A button per export format and "Copy C header".
fn exports_ui(
    ui: &mut egui::Ui,
    fit: &MainFit,
    actions: &mut Vec<Action>,
    note: &mut Option<String>,
) {
    ui.strong("Export");
    ui.horizontal_wrapped(|ui| {
        for format in ExportFormat::ALL {
            let bytes = fit.export_bytes(format);
            let problem = fit
                .export_problem(format)
                .unwrap_or("this export produced no bytes");
            let hover = if bytes.is_empty() {
                problem.to_owned()
            } else {
                format!(
                    "Save {} ({} bytes): {}",
                    format.file_name(),
                    bytes.len(),
                    format.equation()
                )
            };
            if ui
                .add_enabled(!bytes.is_empty(), egui::Button::new(export_label(format)))
                .on_hover_text(hover)
                .on_disabled_hover_text(problem)
                .clicked()
            {
                actions.push(Action::SaveFile {
                    file_name: format.file_name().to_owned(),
                    bytes: bytes.to_vec(),
                });
            }
        }
    });
    let header = fit.export_bytes(ExportFormat::CHeader);
    if ui
        .add_enabled(!header.is_empty(), egui::Button::new(COPY_C_HEADER_LABEL))
        .clicked()
    {
        ui.ctx()
            .copy_text(String::from_utf8_lossy(header).into_owned());
        *note = Some("C header copied to the clipboard.".to_owned());
    }
    if let Some(n) = note {
        ui.weak(n.as_str());
    }
}
