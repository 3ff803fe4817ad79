//! Calibrate mode: calibrating the magnetometer of a recording. Every number shown comes
//! from `imulab_core::calibration`; the model everywhere is
//! `m_cal = soft_iron · (m_raw − hard_iron)`.
//!
//! Layout, by [`ScreenClass`]: on a desktop, Apply, the exports, the options and the numbers
//! on the left; the coverage map, the Send Cal metrics and where to turn the device next on the
//! right; the raw and corrected clouds in the centre with the side-by-side fits below them. On
//! a tablet the two side columns become one; on a phone one column with tabs (Fit, Clouds,
//! Coverage, Export).
//!
//! Work per frame is bounded: the fit runs once per recording / option / exclusion change
//! ([`state::FitKey`]) on at most [`state::MAX_FIT_POINTS`] readings, and the comparison fits
//! run one per frame after it.

pub mod cloud;
mod controls;
pub mod coverage;
pub mod exports;
pub mod fits;
pub mod local_field;
pub mod numbers;
pub mod state;

use std::sync::Arc;

use eframe::glow;
use imulab_core::calibration::{CalibrationReport, FitModel};
use nalgebra::{UnitQuaternion, Vector3};

use self::controls::{apply_ui, outliers_ui};
use self::coverage::Turning;
pub use self::exports::{COPIED_TEXT, COPY_C_HEADER_LABEL, export_label, save_report_text};
use self::exports::{ExportNote, exports_ui};
use self::numbers::Figures;
use self::state::{Comparison, FitInput, FitKey, FitOptions, MainFit, ModelSel};
use crate::convert::{quat_to_glam, vec_to_glam};
use crate::loaded_recording::LoadedRecording;
use crate::panels::Action;
use crate::render::{DeviceView, Overlay, PointCloudView};
use crate::screen::{MIN_TOUCH_TARGET, ScreenClass};

/// Text of the button that applies the fit to the fused orientation.
pub const APPLY_LABEL: &str = "Apply to orientation";
/// Text of the button that goes back to raw magnetometer readings.
pub const USE_RAW_LABEL: &str = "Use raw";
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

/// Heading of the comparison table.
pub const FITS_HEADING: &str = "The fits side by side";
/// Caption of the raw cloud.
const RAW_CLOUD_CAPTION: &str = "raw, with the fitted ellipsoid";
/// Caption of the corrected cloud.
const CORRECTED_CLOUD_CAPTION: &str = "corrected, with the ideal sphere";
/// The least height (points) of the phone's Clouds tab: two clouds stacked, each high enough
/// for the labels anchored in 3D (180 points), under the layout buttons, with their captions.
const CLOUDS_MIN_PAGE_HEIGHT: f32 = 460.0;
/// Below this width (points) the fits are listed one under another instead of in a grid.
const COMPACT_TABLE_WIDTH: f32 = 600.0;

/// The reading and pose at the playback position, and what the guidance may ask.
struct Now {
    raw: Option<Vector3<f64>>,
    cal: Option<Vector3<f64>>,
    earth_from_body: UnitQuaternion<f64>,
    turning: Turning,
}

/// What Calibrate mode gets from the app each frame.
pub struct CalibrateContext<'a> {
    /// The loaded recording (its magnetometer and accelerometer samples, its current
    /// calibration in `mag_calibration`).
    pub recording: Option<&'a LoadedRecording>,
    /// Playback position, seconds from the start.
    pub playback_time_secs: f64,
    /// The fused orientation `earth_from_body` (NED) at the playback position.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Where the readings come from: the guidance asks only what the source can do (the
    /// simulator turns by itself).
    pub source: CalibrateSource,
    /// Requests to the app: [`Action::SetMagCalibration`] applies a calibration to the fused
    /// orientation, [`Action::SaveFile`] downloads / saves an export.
    pub actions: &'a mut Vec<Action>,
}

/// Where the Calibrate mode's readings come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CalibrateSource {
    /// A loaded recording.
    #[default]
    Recording,
    /// A snapshot of a live device's samples (a board the user turns by hand).
    LiveDevice,
    /// A snapshot of the simulated device's samples (it turns by itself).
    Simulator,
}

impl CalibrateSource {
    /// The source while `live` is connected (a recording when it is `None`).
    pub fn of_live(live: Option<&crate::live::LiveSession>) -> Self {
        match live {
            None => Self::Recording,
            Some(l) if l.source().as_sim().is_some() => Self::Simulator,
            Some(_) => Self::LiveDevice,
        }
    }
}

/// The phone layout's tabs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
enum PhoneTab {
    #[default]
    Fit,
    Clouds,
    Coverage,
    Export,
}

impl PhoneTab {
    const ALL: [Self; 4] = [Self::Fit, Self::Clouds, Self::Coverage, Self::Export];

    fn label(self) -> &'static str {
        match self {
            Self::Fit => "Fit",
            Self::Clouds => "Clouds",
            Self::Coverage => "Coverage",
            Self::Export => "Export",
        }
    }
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
    note: Option<ExportNote>,
    phone_tab: PhoneTab,
    /// The model's field at the user's place, if one is set (see [`local_field`]).
    local: Option<crate::field::LocalField>,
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
            phone_tab: PhoneTab::default(),
            local: None,
        }
    }

    /// The model's field at the user's place (`None`: no place set): the known field's
    /// default and the check of the fit against it.
    pub fn set_local_field(&mut self, local: Option<crate::field::LocalField>) {
        self.local = local;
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

    /// The current fit's figures (tests and embedders; `None` before a fit or if it failed).
    pub fn figures(&self) -> Option<&Figures> {
        self.fit.as_ref().and_then(|f| f.figures.as_ref())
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
        let turning = match ctx.source {
            CalibrateSource::Simulator => Turning::Simulator,
            _ if input.accel.is_none() => Turning::MagOnly,
            _ => Turning::WithPose,
        };
        let unit = input.unit();
        let now_raw = recording.mag_at(ctx.playback_time_secs);
        let cal = self.fit.as_ref().and_then(MainFit::calibration).cloned();
        let now_cal = match (&cal, &now_raw) {
            (Some(c), Some(m)) => Some(c.apply(m)),
            _ => None,
        };
        let now = Now {
            raw: now_raw,
            cal: now_cal,
            earth_from_body: ctx.earth_from_body,
            turning,
        };
        match ScreenClass::of(ui.ctx()) {
            ScreenClass::Phone => self.phone_ui(ui, recording, ctx.actions, unit, &now),
            ScreenClass::Tablet => {
                egui::Panel::left("calibrate_side")
                    .resizable(true)
                    .default_size(320.0)
                    .size_range(260.0..=(ui.available_width() * 0.5).max(260.0))
                    .show(ui, |ui| {
                        crate::panels::page_scroll(ui, "calibrate_side").show(ui, |ui| {
                            self.left_ui(ui, recording, ctx.actions, unit);
                            ui.separator();
                            self.right_ui(ui, &now);
                        });
                    });
                egui::CentralPanel::default().show(ui, |ui| self.centre_ui(ui, unit, &now));
            }
            ScreenClass::Desktop => {
                egui::Panel::left("calibrate_left")
                    .resizable(true)
                    .default_size(320.0)
                    .min_size(260.0)
                    .show(ui, |ui| {
                        crate::panels::page_scroll(ui, "calibrate_left").show(ui, |ui| {
                            self.left_ui(ui, recording, ctx.actions, unit);
                        });
                    });
                egui::Panel::right("calibrate_right")
                    .resizable(true)
                    .default_size(320.0)
                    .min_size(240.0)
                    .show(ui, |ui| {
                        crate::panels::page_scroll(ui, "calibrate_right").show(ui, |ui| {
                            self.right_ui(ui, &now);
                        });
                    });
                egui::CentralPanel::default().show(ui, |ui| self.centre_ui(ui, unit, &now));
            }
        }
    }

    /// The clouds filling the top of the central area, the fits side by side below them.
    fn centre_ui(&mut self, ui: &mut egui::Ui, unit: &str, now: &Now) {
        let table_height = if self.comparison.is_some() {
            (ui.available_height() * 0.38).clamp(150.0, 260.0)
        } else {
            0.0
        };
        let cloud_height = (ui.available_height() - table_height).max(120.0);
        ui.allocate_ui(egui::vec2(ui.available_width(), cloud_height), |ui| {
            self.clouds_ui(ui, now, unit, false);
        });
        ui.separator();
        egui::ScrollArea::both()
            .id_salt("calibrate_fits_scroll")
            .show(ui, |ui| {
                let compact = ui.available_width() < COMPACT_TABLE_WIDTH;
                self.fits_ui(ui, unit, compact);
            });
    }

    /// "The fits side by side": the chosen fit's reason and the table.
    fn fits_ui(&self, ui: &mut egui::Ui, unit: &str, compact: bool) {
        let Some(comparison) = &self.comparison else {
            return;
        };
        ui.strong(FITS_HEADING);
        if let Some(r) = self.report() {
            ui.add(egui::Label::new(format!("Chosen: {}", r.reason)).wrap());
        }
        let chosen = self
            .fit
            .as_ref()
            .and_then(MainFit::calibration)
            .map(|c| c.model);
        fits::table_ui(ui, comparison, chosen, unit, compact);
    }

    /// One column with a row of tabs (a phone).
    fn phone_ui(
        &mut self,
        ui: &mut egui::Ui,
        recording: &LoadedRecording,
        actions: &mut Vec<Action>,
        unit: &str,
        now: &Now,
    ) {
        egui::Panel::top("calibrate_phone_tabs").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                for tab in PhoneTab::ALL {
                    let selected = self.phone_tab == tab;
                    if ui
                        .add(
                            egui::Button::selectable(selected, tab.label())
                                .min_size(egui::vec2(MIN_TOUCH_TARGET * 1.5, MIN_TOUCH_TARGET)),
                        )
                        .clicked()
                    {
                        self.phone_tab = tab;
                    }
                }
            });
        });
        egui::CentralPanel::default().show(ui, |ui| {
            // The page's height on screen (inside the scroll area the height is unbounded).
            let page_height = ui.available_height();
            crate::panels::page_scroll(ui, ("calibrate_phone", self.phone_tab))
                .auto_shrink(false)
                .show(ui, |ui| {
                    ui.spacing_mut().interact_size.y = MIN_TOUCH_TARGET;
                    match self.phone_tab {
                        PhoneTab::Fit => {
                            self.summary_ui(ui);
                            self.fit_ui(ui, unit);
                            ui.separator();
                            self.fits_ui(ui, unit, true);
                        }
                        PhoneTab::Clouds => {
                            // The clouds fill the page (two stacked share it), with room for
                            // their labels; on a page lower than that they scroll.
                            let height = page_height.max(CLOUDS_MIN_PAGE_HEIGHT);
                            ui.allocate_ui(egui::vec2(ui.available_width(), height), |ui| {
                                self.clouds_ui(ui, now, unit, true);
                            });
                        }
                        PhoneTab::Coverage => self.right_ui(ui, now),
                        PhoneTab::Export => {
                            self.summary_ui(ui);
                            self.actions_ui(ui, recording, actions);
                        }
                    }
                });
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
            // A new fit is a new action: an export note about the old one is stale.
            self.note = None;
            self.comparison = Some(Comparison::new(input, &fit));
            self.fit = Some(fit);
        }
    }

    /// The desktop's left column: what is fitted, Apply and the exports (at the top, where
    /// they are seen), then the options and the numbers.
    fn left_ui(
        &mut self,
        ui: &mut egui::Ui,
        recording: &LoadedRecording,
        actions: &mut Vec<Action>,
        unit: &str,
    ) {
        self.summary_ui(ui);
        self.actions_ui(ui, recording, actions);
        ui.separator();
        self.fit_ui(ui, unit);
    }

    /// The heading and how many readings are fitted.
    fn summary_ui(&self, ui: &mut egui::Ui) {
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
    }

    /// Apply / Use raw and the exports, with what became of the last export.
    fn actions_ui(
        &mut self,
        ui: &mut egui::Ui,
        recording: &LoadedRecording,
        actions: &mut Vec<Action>,
    ) {
        let Some(fit) = &self.fit else {
            return;
        };
        let Ok(report) = &fit.result else {
            return;
        };
        if apply_ui(ui, recording, report, actions) {
            self.note = None;
        }
        ui.separator();
        exports_ui(ui, fit, actions, &mut self.note);
    }

    /// The options, the numbers and the outlier controls.
    fn fit_ui(&mut self, ui: &mut egui::Ui, unit: &str) {
        let Some(input) = &self.input else {
            return;
        };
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
        let fitted_b = self.figures().map(|f| f.field_b);
        ui.horizontal_wrapped(|ui| {
            let was_known = self.options.known_field;
            ui.checkbox(&mut self.options.known_field, "known field strength")
                .on_hover_text(format!(
                    "Scale the soft iron so that |m_cal| equals this value, in {unit}; it starts \
                     at the expected field where a location is set (readings in µT), else at \
                     the fitted B"
                ));
            if self.options.known_field && !was_known && self.options.field_strength.is_none() {
                // The fitted B, in the readings' own unit, is a value that makes sense for
                // µT and counts alike (a fixed 50 would not for counts).
                self.options.field_strength =
                    local_field::default_field_strength(self.local.as_ref(), unit).or_else(|| {
                        fitted_b
                            .filter(|b| b.is_finite() && *b > 0.0)
                            .map(|b| (b * 100.0).round() / 100.0)
                    });
            }
            let mut field = self
                .field_being_dragged
                .or(self.options.field_strength)
                .or_else(|| local_field::default_field_strength(self.local.as_ref(), unit))
                .or(fitted_b)
                .filter(|b| b.is_finite())
                .unwrap_or(1.0);
            let speed = (field.abs() * 0.002).max(0.01);
            let response = ui.add_enabled(
                self.options.known_field,
                egui::DragValue::new(&mut field)
                    .range(0.001..=1e6)
                    .speed(speed)
                    .max_decimals(2)
                    .suffix(format!(" {unit}")),
            );
            // Refit when the drag ends, not on every step of it (a fit takes ~0.1 s).
            if response.dragged() {
                self.field_being_dragged = Some(field);
            } else if self.field_being_dragged.take().is_some() || response.changed() {
                self.options.field_strength = Some(field);
            }
        });
        local_field::known_field_source_ui(
            ui,
            self.local.as_ref(),
            unit,
            self.options.field_strength,
        );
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
        if let Some(figures) = &fit.figures {
            numbers::numbers_ui(ui, report, figures, unit);
            local_field::check_ui(ui, self.local.as_ref(), report, figures, unit);
        }
        ui.collapsing("why this model", |ui| {
            ui.label(&report.reason);
        });
        ui.separator();
        outliers_ui(ui, fit, &mut self.exclusions);
    }

    /// The coverage map, the Send Cal thresholds and what to do next.
    fn right_ui(&mut self, ui: &mut egui::Ui, now: &Now) {
        ui.strong("Coverage (MotionCal's 100 regions)");
        let Some(figures) = self.figures().cloned() else {
            ui.weak("No fit yet.");
            return;
        };
        let g = coverage::guidance(&figures.coverage, now.cal);
        let target = (now.turning == Turning::WithPose)
            .then_some(g.target_region)
            .flatten();
        coverage::map_ui(ui, &figures.coverage, now.cal, target);
        ui.add(
            egui::Label::new(
                egui::RichText::new(
                    "Calibrated field direction in the sensor's frame. Dark red: no reading, \
                     orange: 1, yellow: 2, green: 3 or more. White dot: now; ringed: next \
                     target.",
                )
                .weak(),
            )
            .wrap(),
        );
        ui.add_space(4.0);
        ui.strong("Send Cal thresholds");
        coverage::thresholds_ui(ui, &figures);
        ui.add_space(4.0);
        ui.strong(match now.turning {
            Turning::WithPose => "Where to turn next",
            Turning::MagOnly | Turning::Simulator => "What is missing",
        });
        ui.add(egui::Label::new(coverage::guidance_text(&g, &figures, now.turning)).wrap());
        if now.turning != Turning::WithPose {
            // No device pose: magnetometer-only data have no orientation, and the simulator
            // is not turned by hand.
            return;
        }
        let overlay = coverage::device_overlay(&now.earth_from_body, now.cal, g.target_body);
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
                quat_to_glam(&now.earth_from_body),
                &self.device_overlay,
            );
        });
        ui.weak("Orientation at the playback position; blue: the field, orange: turn it onto the field.");
    }

    /// The clouds (`stacked`: one above the other instead of side by side, for a phone).
    fn clouds_ui(&mut self, ui: &mut egui::Ui, now: &Now, unit: &str, stacked: bool) {
        ui.horizontal_wrapped(|ui| {
            ui.selectable_value(&mut self.layout, CloudLayout::SideBySide, "both");
            ui.selectable_value(&mut self.layout, CloudLayout::Raw, "raw");
            ui.selectable_value(&mut self.layout, CloudLayout::Corrected, "corrected");
            ui.weak(format!(
                "colour: |residual| (0 … {}\u{a0}{unit}), grey: not used",
                numbers::fmt_num(self.clouds.scale, 2)
            ));
        });
        let raw_highlight = now.raw.as_ref().map(vec_to_glam);
        let cal_highlight = now.cal.as_ref().map(vec_to_glam);
        match self.layout {
            CloudLayout::SideBySide if stacked => {
                let h = ((ui.available_height() - 40.0) / 2.0).max(100.0);
                let w = ui.available_width();
                ui.label(RAW_CLOUD_CAPTION);
                ui.allocate_ui(egui::vec2(w, h), |ui| {
                    self.raw_view.ui_with_overlay(
                        ui,
                        &self.clouds.raw,
                        raw_highlight,
                        &self.clouds.raw_overlay,
                    );
                });
                ui.label(CORRECTED_CLOUD_CAPTION);
                ui.allocate_ui(egui::vec2(w, h), |ui| {
                    self.corrected_view.ui_with_overlay(
                        ui,
                        &self.clouds.corrected,
                        cal_highlight,
                        &self.clouds.corrected_overlay,
                    );
                });
            }
            CloudLayout::SideBySide => {
                ui.columns(2, |cols| {
                    if let [left, right] = cols {
                        crate::panels::plain_label(left, RAW_CLOUD_CAPTION);
                        self.raw_view.ui_with_overlay(
                            left,
                            &self.clouds.raw,
                            raw_highlight,
                            &self.clouds.raw_overlay,
                        );
                        crate::panels::plain_label(right, CORRECTED_CLOUD_CAPTION);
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
