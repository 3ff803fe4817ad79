//! The guided IMU calibration, the Calibrate mode's "Gyro & accel" page: the multi-position
//! method of core's [`imulab_core::calibration::imu`] (Tedaldi, Pretto and Menegatti, ICRA
//! 2014) step by step, on the samples as they come (a live source, or a loaded recording as it
//! plays). Models: `ω_cal = T_g·K_g·(ω_raw − b_g)`, `a_cal = T_a·K_a·(a_raw − b_a)`.
//!
//! The steps: hold the board still to start (core learns "still" from it), then turn it to
//! the attitude the 3D view outlines and hold it there, again and again. Core's still
//! detection drives the "hold still" / "now turn" prompt and a bar per pose; the angle turned
//! about each gyro axis, counted as the fit counts it (core's `observed_turns`), shows which
//! turn is missing, and the fit refuses an axis on those very angles. An axis turned enough
//! that the fit still finds undetermined (core's `GyroAxisUndetermined`: one turn about it fixes
//! two of its three unknowns) has its bar, the "Missing" line and the prompt ask for the turn
//! the refusal asks for ([`Missing`]). With enough poses the fit runs (again at each new pose,
//! as soon as a missing turn is in, and once held after the turn a refusal asked for); its
//! result is applied to the fused orientation, exported, and its biases go with Send Cal
//! (`result.rs`). The simulated device cannot be turned by hand: it plays a guided session by
//! itself, and the page says so.
//!
//! Layout, by [`ScreenClass`]: on a desktop or tablet the steps in a side column and the 3D view
//! in the centre; on a phone one scrolling column with the 3D view under the prompt.

pub mod progress;
mod result;

use imulab_core::calibration::imu::{
    ImuCalibError, ImuCalibOptions, ImuCalibration, ImuCorrection, calibrate_imu, check_turns,
};
use imulab_core::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

use self::progress::{GuidedProgress, HOLD_SECS, POSES_GOAL, Prompt};
use crate::calibrate::CalibrateSource;
use crate::live::{LiveAction, LivePipeline, SimDevice, SimDeviceConfig};
use crate::panels::Action;
use crate::render::DeviceView;
use crate::screen::ScreenClass;

pub use result::{APPLY_IMU_LABEL, IMU_RAW_LABEL};

/// The Calibrate mode's page switch: the magnetometer page.
pub const MAG_PAGE_LABEL: &str = "Magnetometer";
/// The Calibrate mode's page switch: this page.
pub const GUIDED_PAGE_LABEL: &str = "Gyro & accel";
/// Starts the simulated device playing a guided session.
pub const PLAY_SIM_LABEL: &str = "Play a guided session on the simulated device";
/// Starts the session anew from the samples that come next.
pub const RESTART_LABEL: &str = "Start over";
/// Said while the simulated device plays its session.
pub const SIM_NOTE: &str = "The simulated device cannot be turned by hand: it moves through the \
    poses by itself, holding each one still.";

/// Tint of the outline of the next pose.
const TARGET_TINT: [u8; 3] = [90, 200, 255];

/// Where the page's samples come from this frame.
pub enum GuidedInput<'a> {
    /// A live source: its samples since the session started are taken as they arrive.
    Live(&'a LivePipeline),
    /// A loaded recording up to the playback position.
    Recording(&'a [ImuSample]),
    /// Nothing to calibrate.
    Nothing,
}

/// What the page gets from the app each frame.
pub struct GuidedContext<'a> {
    /// The samples.
    pub input: GuidedInput<'a>,
    /// The fused orientation now, `earth_from_body` (NED).
    pub earth_from_body: UnitQuaternion<f64>,
    /// The app's 3D view (the next pose is drawn in it as an outline).
    pub device_view: &'a mut DeviceView,
    /// The IMU calibration the orientation uses now.
    pub in_force: Option<&'a ImuCorrection>,
    /// Where the readings come from.
    pub source: CalibrateSource,
    /// The simulated device, when it is the source.
    pub sim: Option<&'a SimDevice>,
    /// Requests to the app.
    pub actions: &'a mut Vec<Action>,
}

/// The page's state.
#[derive(Default)]
pub struct GuidedMode {
    /// The page is shown instead of the magnetometer's.
    pub active: bool,
    options: ImuCalibOptions,
    progress: GuidedProgress,
    /// A live session's samples since the session started.
    live_samples: Vec<ImuSample>,
    /// The pipeline's sample count when they were last taken.
    live_seen: u64,
    /// The latest fit, with the completed poses and the still intervals it was made from.
    fit: Option<(Result<ImuCalibration, ImuCalibError>, usize, usize)>,
    /// The export handed to the app: its file name and the platform's save count then.
    saving: Option<(String, u64)>,
    /// The last frame's samples were live ones (a change of source starts a new session).
    was_live: bool,
}

impl GuidedMode {
    /// The session's progress (tests and embedders).
    pub fn progress(&self) -> &GuidedProgress {
        &self.progress
    }

    /// The latest fit, if one succeeded.
    pub fn calibration(&self) -> Option<&ImuCalibration> {
        self.fit.as_ref().and_then(|(r, _, _)| r.as_ref().ok())
    }

    /// Why the latest fit failed (core's words), if it did.
    pub fn fit_error(&self) -> Option<String> {
        self.fit
            .as_ref()
            .and_then(|(r, _, _)| r.as_ref().err().map(ToString::to_string))
    }

    /// The fit's options.
    pub fn options(&self) -> &ImuCalibOptions {
        &self.options
    }

    /// Forget the session: it starts again from the samples that come next.
    pub fn restart(&mut self, live_seen: u64) {
        *self = Self {
            active: self.active,
            live_seen,
            ..Self::default()
        };
    }

    /// Take the new samples and update the progress and the fit.
    fn sync(&mut self, input: &GuidedInput<'_>) {
        let live = matches!(input, GuidedInput::Live(_));
        if live != self.was_live {
            self.restart(0);
            self.was_live = live;
        }
        let samples: &[ImuSample] = match input {
            GuidedInput::Live(pipeline) => {
                let total = pipeline.samples_total();
                if total < self.live_seen {
                    // A new connection: a new session.
                    self.restart(0);
                }
                let new = usize::try_from(total - self.live_seen).unwrap_or(usize::MAX);
                self.live_samples
                    .extend(pipeline.newest(new).map(|s| s.sample));
                self.live_seen = total;
                &self.live_samples
            }
            GuidedInput::Recording(samples) => samples,
            GuidedInput::Nothing => &[],
        };
        if !self.progress.update(samples, &self.options) {
            return;
        }
        let completed = self.progress.completed();
        let intervals = self.progress.fit_intervals();
        let fitted = self.fit.as_ref().map_or(0, |(_, n, _)| *n);
        if completed < fitted {
            // The playback went back before the poses of the fit.
            self.fit = None;
        }
        if completed < self.options.min_poses {
            return;
        }
        // The fit refuses an axis turned too little on the angles the bars show (the same
        // still intervals of the same samples, the same core function): checked here at every
        // update, the refusal and its figures follow the bars, and the fit runs again as soon
        // as the missing turn is in instead of at the next pose.
        if let Err(e) = check_turns(&self.progress.turned_rad(), &self.options) {
            self.fit = Some((Err(e), completed, intervals));
            return;
        }
        // A fit refused for what the turns or poses left undetermined runs again as soon as
        // the board is held still after a new turn (one more still interval for it), not at
        // the next pose's full hold: the turn it asked for is in by then.
        let again = match &self.fit {
            None | Some((Err(ImuCalibError::Unobserved { .. }), _, _)) => true,
            Some((Err(_), n, k)) => *n != completed || *k != intervals,
            Some((Ok(_), n, _)) => *n != completed,
        };
        if again {
            self.fit = Some((calibrate_imu(samples, &self.options), completed, intervals));
        }
    }

    /// What the session lacks, as every panel of the page says it (the turn bars, the
    /// "Missing" line, the prompt) in the words of the fit's refusal: an axis turned too
    /// little by the bars' count, or else what the fit found undetermined.
    pub fn missing(&self) -> Option<Missing> {
        if let Some(i) = self.missing_axis() {
            return Some(Missing::Turn(i));
        }
        let index = |axis: &str| AXES.iter().position(|a| *a == axis);
        match self.fit.as_ref().map(|(r, _, _)| r) {
            Some(Err(ImuCalibError::GyroAxisUndetermined { axis, .. })) => {
                index(axis).map(Missing::TurnAgain)
            }
            Some(Err(ImuCalibError::AccelAxisUndetermined { axis, .. })) => {
                index(axis).map(Missing::Attitudes)
            }
            _ => None,
        }
    }

    /// Draw the page into `ui` (below the Calibrate mode's page switch).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut GuidedContext<'_>) {
        self.sync(&ctx.input);
        let simulated = ctx.source == CalibrateSource::Simulator;
        let target = match self.progress.next_target() {
            Some(i) if !simulated && self.progress.prompt() != Some(Prompt::NoSamples) => {
                Some(progress::target_attitude(i, &ctx.earth_from_body))
            }
            _ => None,
        };
        ctx.device_view.set_ghosts(
            target
                .iter()
                .map(|q| (crate::convert::quat_to_glam(q), TARGET_TINT))
                .collect(),
        );
        let q = crate::convert::quat_to_glam(&ctx.earth_from_body);
        if ScreenClass::of(ui.ctx()).is_phone() {
            egui::CentralPanel::default().show(ui, |ui| {
                crate::panels::page_scroll(ui, "guided_phone").show(ui, |ui| {
                    self.prompt_ui(ui, ctx);
                    let height = (ui.available_width() * 0.7).clamp(180.0, 300.0);
                    ui.allocate_ui(egui::vec2(ui.available_width(), height), |ui| {
                        ctx.device_view.ui(ui, q);
                    });
                    self.steps_ui(ui, ctx);
                });
            });
            return;
        }
        let width = (ui.available_width() * 0.42).clamp(280.0, 420.0);
        egui::Panel::left("guided_side")
            .resizable(true)
            .default_size(width)
            .size_range(260.0..=(ui.available_width() * 0.6).max(260.0))
            .show(ui, |ui| {
                crate::panels::page_scroll(ui, "guided_side").show(ui, |ui| {
                    self.prompt_ui(ui, ctx);
                    self.steps_ui(ui, ctx);
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            if target.is_some() {
                ui.label("The outline is the next pose: turn the board onto it, then hold still.");
            }
            ctx.device_view.ui(ui, q);
        });
    }

    /// What to do now, in large text, and the simulator's note or the way to start it.
    fn prompt_ui(&self, ui: &mut egui::Ui, ctx: &mut GuidedContext<'_>) {
        let needed = self.options.initial_rest_secs;
        let n = self.progress.poses().len();
        let missing = self.missing();
        let (text, colour) = match self.progress.prompt() {
            None | Some(Prompt::NoSamples) => (
                "Connect a board with a gyroscope and an accelerometer, play a recording of a \
                 guided session, or try the simulated device."
                    .to_owned(),
                None,
            ),
            Some(Prompt::FirstRest(h)) if h < needed => (
                format!("Hold still: put the board down and leave it ({h:.1} of {needed:.0} s)"),
                Some(HOLD_COLOUR),
            ),
            Some(Prompt::FirstRest(h) | Prompt::Hold(h)) if h < HOLD_SECS => (
                format!("Hold still: pose {n}, {h:.1} of {HOLD_SECS:.0} s"),
                Some(HOLD_COLOUR),
            ),
            Some(_) if n >= POSES_GOAL && missing.is_none() && self.fit_error().is_none() => (
                "All poses in: the fit is below. More poses make it surer.".to_owned(),
                Some(DONE_COLOUR),
            ),
            // Every target taken but something still missing: no outline to turn to, so say
            // what.
            Some(_) if self.progress.next_target().is_none() && missing.is_some() => (
                missing.map(missing_prompt).unwrap_or_default(),
                Some(TURN_COLOUR),
            ),
            // A refusal that asks for nothing the page can name (a fit that did not converge).
            Some(_) if n >= POSES_GOAL && missing.is_none() => (
                "All poses in, but the fit refuses them: why is below.".to_owned(),
                Some(TURN_COLOUR),
            ),
            Some(Prompt::FirstRest(_) | Prompt::Hold(_)) => (
                format!("Pose {n} done: now turn to the next pose"),
                Some(TURN_COLOUR),
            ),
            Some(Prompt::Turn) => (
                "Now turn: to the next pose, then hold still".to_owned(),
                Some(TURN_COLOUR),
            ),
        };
        let mut rich = egui::RichText::new(text).size(18.0).strong();
        if let Some(c) = colour {
            rich = rich.color(c);
        }
        ui.add(egui::Label::new(rich).wrap());
        if let Some(problem) = self.progress.problem() {
            ui.colored_label(ERROR_COLOUR, problem);
        }
        match ctx.sim {
            Some(sim) if sim.config().guided_imu => {
                ui.add(egui::Label::new(SIM_NOTE).wrap());
            }
            _ if ctx.source == CalibrateSource::LiveDevice => {}
            sim => {
                let config = SimDeviceConfig {
                    guided_imu: true,
                    ..sim.map(|s| s.config().clone()).unwrap_or_default()
                };
                if ui.button(PLAY_SIM_LABEL).clicked() {
                    ctx.actions
                        .push(Action::Live(LiveAction::ConnectSim(config)));
                }
            }
        }
    }

    /// The poses, the turns, and the fit with what to do with it.
    fn steps_ui(&mut self, ui: &mut egui::Ui, ctx: &mut GuidedContext<'_>) {
        // Once there is a fit it comes first: it is what the session is for.
        let fitted = self.calibration().is_some();
        if fitted {
            ui.separator();
            result::result_ui(ui, self, ctx);
        }
        ui.separator();
        ui.strong("Poses");
        let poses = self.progress.poses();
        let slots = POSES_GOAL.max(poses.len());
        let columns = if ui.available_width() < 330.0 { 2 } else { 3 };
        egui::Grid::new("guided_poses")
            .num_columns(columns)
            .show(ui, |ui| {
                for i in 0..slots {
                    let (fraction, text) = match poses.get(i) {
                        Some(p) if p.ongoing && p.held_secs < HOLD_SECS => (
                            (p.held_secs / HOLD_SECS) as f32,
                            format!("{} · {:.1} s", i + 1, p.held_secs),
                        ),
                        Some(_) => (1.0, format!("{} · done", i + 1)),
                        None => (0.0, format!("{}", i + 1)),
                    };
                    ui.add(bar(fraction).desired_width(96.0).text(text));
                    if (i + 1) % columns == 0 {
                        ui.end_row();
                    }
                }
            });
        ui.label(format!(
            "Poses done: {} ({} asked for, {} at least for a fit)",
            self.progress.completed(),
            POSES_GOAL,
            self.options.min_poses
        ));
        ui.separator();
        self.turns_ui(ui);
        ui.separator();
        let live_seen = match &ctx.input {
            GuidedInput::Live(p) => p.samples_total(),
            _ => 0,
        };
        if ui.button(RESTART_LABEL).clicked() {
            self.restart(live_seen);
        }
        if !fitted {
            ui.separator();
            result::result_ui(ui, self, ctx);
        }
    }

    /// The angle turned about each gyro axis that the page shows, rad: the session's so far
    /// between its poses, counted as the fit counts it (a fit's own `turned_rad` is the same
    /// measure when it ran).
    pub fn turned_rad(&self) -> Vector3<f64> {
        self.progress.turned_rad()
    }

    /// The least-turned axis (0, 1, 2 for x, y, z) of [`Self::turned_rad`] when it has less
    /// than its scale needs: the bars, the prompt, the "Missing" line and the fit's refusal
    /// judge the same angles.
    pub fn missing_axis(&self) -> Option<usize> {
        progress::missing_axis(&self.turned_rad(), self.options.min_turn_rad)
    }

    /// The angle turned about each gyro axis against what its scale needs, and the turn that
    /// is missing.
    fn turns_ui(&self, ui: &mut egui::Ui) {
        ui.strong("Turns about each axis");
        let needed = self.options.min_turn_rad;
        let (turned, turning) = (self.turned_rad(), self.progress.turning_rad());
        let missing = self.missing();
        for (i, axis) in AXES.iter().enumerate() {
            let t = turned[i];
            let fraction = (t / needed).clamp(0.0, 1.0) as f32;
            // Turned enough but undetermined: not "enough", and not the colour of done.
            if missing == Some(Missing::TurnAgain(i)) {
                let text = progress::undetermined_turn_text(axis, t, turning[i]);
                ui.add(bar(fraction).fill(UNDETERMINED_FILL).text(text));
            } else {
                let text = progress::turn_text(axis, t, turning[i], needed);
                ui.add(bar(fraction).text(text));
            }
        }
        let text = match missing {
            Some(Missing::Turn(i)) => {
                format!("Missing: a turn about {}: {}", AXES[i], TURN_HINTS[i])
            }
            Some(Missing::TurnAgain(i)) => format!(
                "Missing: another turn about {}, from another attitude: {}",
                AXES[i],
                again_hint(i)
            ),
            Some(Missing::Attitudes(i)) => {
                format!("Missing: more still attitudes: {}", attitudes_hint(i))
            }
            None => "Every axis is turned enough for its scale.".to_owned(),
        };
        ui.add(egui::Label::new(text).wrap());
    }
}

/// The axes' names.
const AXES: [&str; 3] = ["x", "y", "z"];

/// What a guided session lacks for a fit ([`GuidedMode::missing`]); each names an axis (0, 1,
/// 2 for x, y, z).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Missing {
    /// A turn about this gyro axis: the bars count less than its scale needs (core's
    /// `ImuCalibError::Unobserved`).
    Turn(usize),
    /// Another turn about this gyro axis, from another attitude: turned enough, but the turns
    /// left its scale and direction undetermined (core's `GyroAxisUndetermined`).
    TurnAgain(usize),
    /// More still attitudes for this accelerometer axis (core's `AccelAxisUndetermined`).
    Attitudes(usize),
}

/// What the prompt asks for once every target is taken and `missing` is still missing.
fn missing_prompt(missing: Missing) -> String {
    match missing {
        Missing::Turn(i) => format!(
            "Now turn about {}: {}, then hold still",
            AXES[i], TURN_HINTS[i]
        ),
        Missing::TurnAgain(i) => format!(
            "Now turn about {} again, from another attitude: {}, then hold still",
            AXES[i],
            again_hint(i)
        ),
        Missing::Attitudes(i) => {
            format!("Now hold it still in more attitudes: {}", attitudes_hint(i))
        }
    }
}

/// The turn core's refusal of an undetermined gyro axis asks for (`GyroAxisUndetermined`).
fn again_hint(i: usize) -> String {
    format!("a quarter turn from where it is, {} level", AXES[i])
}

/// The attitudes core's refusal of an undetermined accelerometer axis asks for
/// (`AccelAxisUndetermined`).
fn attitudes_hint(i: usize) -> String {
    let a = AXES[i];
    format!("{a} up and {a} down, and tilted halfway between {a} and the other axes")
}

/// A progress bar whose empty state is the bare track: egui fills at least a circle of the
/// bar's height, which on an empty bar reads as a dot.
fn bar(fraction: f32) -> egui::ProgressBar {
    let bar = egui::ProgressBar::new(fraction);
    if fraction > 0.0 {
        bar
    } else {
        bar.fill(egui::Color32::TRANSPARENT)
    }
}

/// How to turn about each body axis: with the axis level, as the fit counts a turn (a spin
/// about the vertical, flat on a table, moves gravity nowhere and counts nothing).
const TURN_HINTS: [&str; 3] = [
    "roll it over its long side",
    "tip it nose up or down",
    "stand it on an edge and turn it like a wheel",
];

const HOLD_COLOUR: egui::Color32 = egui::Color32::from_rgb(90, 200, 110);
const TURN_COLOUR: egui::Color32 = egui::Color32::from_rgb(230, 170, 60);
const DONE_COLOUR: egui::Color32 = egui::Color32::from_rgb(90, 170, 255);
const ERROR_COLOUR: egui::Color32 = egui::Color32::from_rgb(230, 80, 70);
/// The fill of a turn bar whose axis is turned enough but undetermined: the turn prompt's amber,
/// dark enough for the bar's light text.
const UNDETERMINED_FILL: egui::Color32 = egui::Color32::from_rgb(165, 105, 25);

/// The Calibrate mode's page switch (magnetometer / gyro and accelerometer).
pub fn page_switch_ui(ui: &mut egui::Ui, guided: &mut bool) {
    ui.horizontal(|ui| {
        ui.selectable_value(guided, false, MAG_PAGE_LABEL);
        ui.selectable_value(guided, true, GUIDED_PAGE_LABEL);
    });
}
