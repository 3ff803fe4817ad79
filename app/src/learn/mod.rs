//! Learn mode: orientation maths for students and teachers, following NXP's Sensor Fusion
//! Library user guide (section 10.1, Euler angles and rotation matrices; 10.2, quaternions; 11,
//! hard and soft iron magnetic compensation): section and equation numbers in the texts are the
//! guide's, and [`SOURCE_TEXT`] says so on screen. Every number shown comes from `imulab_core::rotation` / `calibration`; this module
//! only lays them out and draws them.
//!
//! Sub-tabs, one file each: [`euler`] (angles in any of the 12 sequences and every readout),
//! [`gimbal`] (proximity meter and a guided demonstration), [`order`] (`q2⊗q1` vs `q1⊗q2`),
//! [`slerp`] (slerp against naive Euler interpolation), [`vector`] (`W = qVq*` both ways with the
//! operation counts of Table 26) and [`iron`] (hard and soft iron, fitted live).
//!
//! Angles are radians inside; degrees appear only in the widgets and the readouts. The 3D
//! views' world frame is NED; overlays are rebuilt only when what they show changes
//! ([`KeyedOverlay`]).

pub mod euler;
pub mod field;
pub mod gimbal;
pub mod iron;
pub mod order;
pub mod slerp;
pub mod vector;

use std::hash::{Hash as _, Hasher as _};
use std::sync::Arc;

use eframe::glow;
use nalgebra::{UnitQuaternion, Vector3};

use crate::panels::Action;
use crate::render::{DeviceView, Overlay};
use crate::screen::{MIN_TOUCH_TARGET, ScreenClass};

pub use crate::panels::readouts::{format_angle_deg, format_component};

/// What Learn mode gets from the app each frame.
pub struct LearnContext<'a> {
    /// The recorded (or live) orientation `earth_from_body` (NED) at the playback position, if a
    /// recording is loaded.
    pub recorded_earth_from_body: Option<UnitQuaternion<f64>>,
    /// Requests to the app.
    pub actions: &'a mut Vec<Action>,
}

/// The source the tabs' section and equation numbers refer to, shown beside the tabs.
pub const SOURCE_TEXT: &str = "Section and equation numbers: NXP's Sensor Fusion Library user guide \
     (10.1 Euler angles and rotation matrices, 10.2 quaternions, 11 hard and soft iron)";

/// The sub-tabs of Learn mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LearnTab {
    /// Euler angles in any sequence, and every representation of the result.
    #[default]
    Euler,
    /// Gimbal lock: proximity meter and guided demonstration.
    Gimbal,
    /// Composition order: `q2⊗q1` vs `q1⊗q2`.
    Order,
    /// Slerp vs naive Euler-angle interpolation.
    Interpolation,
    /// `W = qVq*` by quaternion and by matrix.
    Vector,
    /// Hard and soft iron (NXP's guide, section 11).
    Iron,
    /// The Earth's field where the user is (the World Magnetic Model).
    Field,
}

impl LearnTab {
    /// Every tab, in tab-bar order.
    pub const ALL: [Self; 7] = [
        Self::Euler,
        Self::Gimbal,
        Self::Order,
        Self::Interpolation,
        Self::Vector,
        Self::Iron,
        Self::Field,
    ];

    /// The text on its tab button.
    pub fn label(self) -> &'static str {
        match self {
            Self::Euler => "Euler angles",
            Self::Gimbal => "Gimbal lock",
            Self::Order => "Order matters",
            Self::Interpolation => "Interpolation",
            Self::Vector => "Vector rotation",
            Self::Iron => "Hard & soft iron",
            Self::Field => "Earth's field",
        }
    }
}

/// Learn mode's state.
pub struct LearnMode {
    tab: LearnTab,
    /// Euler angles, sequence and kind (shared by the Euler, gimbal-lock and vector tabs).
    pub(crate) euler: euler::EulerTab,
    gimbal: gimbal::GimbalTab,
    order: order::OrderTab,
    slerp: slerp::SlerpTab,
    vector: vector::VectorTab,
    iron: iron::IronTab,
    field: field::FieldTab,
    /// The model's field at the user's place, if one is set.
    local: Option<crate::field::LocalField>,
    /// The device view of the Euler, gimbal-lock and vector tabs.
    device: DeviceView,
}

impl LearnMode {
    /// Create the mode (`gl` is `None` in UI tests: views draw placeholders).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self {
            tab: LearnTab::default(),
            euler: euler::EulerTab::default(),
            gimbal: gimbal::GimbalTab::default(),
            order: order::OrderTab::new(gl.clone()),
            slerp: slerp::SlerpTab::new(gl.clone()),
            vector: vector::VectorTab::default(),
            iron: iron::IronTab::new(gl.clone()),
            field: field::FieldTab::default(),
            local: None,
            device: DeviceView::new(gl),
        }
    }

    /// The model's field at the user's place (`None`: no place set), for the Earth's-field
    /// lesson.
    pub fn set_local_field(&mut self, local: Option<crate::field::LocalField>) {
        self.local = local;
    }

    /// The tab shown.
    pub fn tab(&self) -> LearnTab {
        self.tab
    }

    /// Draw the mode into `ui` (everything below the top bar and above the playback bar).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut LearnContext<'_>) {
        let phone = ScreenClass::of(ui.ctx()).is_phone();
        egui::Panel::top("learn_tabs").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                for tab in LearnTab::ALL {
                    let mut button = egui::Button::selectable(self.tab == tab, tab.label());
                    if phone {
                        button = button.min_size(egui::vec2(0.0, MIN_TOUCH_TARGET));
                    }
                    if ui.add(button).clicked() {
                        self.tab = tab;
                    }
                }
            });
            // On its own line, wrapped: beside the tabs it ran off a narrow screen.
            ui.add(egui::Label::new(egui::RichText::new(SOURCE_TEXT).weak()).wrap());
        });
        self.euler.follow(ctx.recorded_earth_from_body);

        let width = ui.available_width();
        if phone {
            ui.spacing_mut().interact_size.y = MIN_TOUCH_TARGET;
        }
        if phone {
            // A phone: the views on top, the readouts below them at full width.
            let height = (ui.available_height() * 0.45).clamp(160.0, 420.0);
            egui::Panel::top("learn_views_narrow")
                .exact_size(height)
                .show(ui, |ui| self.central_ui(ui));
            egui::CentralPanel::default().show(ui, |ui| {
                crate::panels::page_scroll(ui, ("learn_scroll_narrow", self.tab))
                    .auto_shrink(false)
                    .show(ui, |ui| self.side_ui(ui, ctx));
            });
            return;
        }
        let side_max = (width * 0.5).clamp(220.0, 520.0);
        egui::Panel::left("learn_side")
            .resizable(true)
            .default_size(400.0_f32.min(side_max))
            .size_range(220.0..=side_max)
            .show(ui, |ui| {
                crate::panels::page_scroll(ui, ("learn_scroll", self.tab))
                    .auto_shrink(false)
                    .show(ui, |ui| self.side_ui(ui, ctx));
            });
        egui::CentralPanel::default().show(ui, |ui| self.central_ui(ui));
    }

    fn side_ui(&mut self, ui: &mut egui::Ui, ctx: &LearnContext<'_>) {
        let recorded = ctx.recorded_earth_from_body.is_some();
        match self.tab {
            LearnTab::Euler => self.euler.side_ui(ui, recorded),
            LearnTab::Gimbal => self.gimbal.side_ui(ui, &mut self.euler, recorded),
            LearnTab::Order => self.order.side_ui(ui),
            LearnTab::Interpolation => self.slerp.side_ui(ui),
            LearnTab::Vector => self.vector.side_ui(ui, &mut self.euler, recorded),
            LearnTab::Iron => self.iron.side_ui(ui),
            LearnTab::Field => {
                if self.field.side_ui(ui, self.local.as_ref()) {
                    self.tab = LearnTab::Iron;
                }
            }
        }
    }

    fn central_ui(&mut self, ui: &mut egui::Ui) {
        match self.tab {
            LearnTab::Euler | LearnTab::Gimbal => self.euler.central_ui(ui, &mut self.device),
            LearnTab::Order => self.order.central_ui(ui),
            LearnTab::Interpolation => self.slerp.central_ui(ui),
            LearnTab::Vector => {
                let q = self.euler.earth_from_body();
                self.vector.central_ui(ui, &mut self.device, &q);
            }
            LearnTab::Iron => self.iron.central_ui(ui),
            LearnTab::Field => self.field.central_ui(ui, self.local.as_ref()),
        }
    }

    /// Free GL resources (from `eframe::App::on_exit`).
    pub fn destroy(&mut self) {
        self.device.destroy();
        self.order.destroy();
        self.slerp.destroy();
        self.iron.destroy();
    }
}

/// An [`Overlay`] rebuilt only when a key (a hash of what it shows) changes; its generation is
/// changed exactly then, so the views re-upload nothing on unchanged frames.
///
/// Generations come from one counter shared by every keyed overlay, so two overlays shown in
/// the same view (the Euler and vector tabs share a device view) never carry the same one.
#[derive(Default)]
pub struct KeyedOverlay {
    /// The overlay to draw.
    pub overlay: Overlay,
    key: Option<u64>,
}

/// The next overlay generation (see [`KeyedOverlay`]).
static NEXT_GENERATION: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl KeyedOverlay {
    /// Rebuild with `build` if `key` differs from the last one.
    pub fn update(&mut self, key: u64, build: impl FnOnce(&mut Overlay)) {
        if self.key != Some(key) {
            self.key = Some(key);
            self.overlay.clear();
            build(&mut self.overlay);
            self.overlay.generation =
                NEXT_GENERATION.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

/// A hash of some numbers (by their bits) and a tag, for [`KeyedOverlay::update`].
pub fn hash_key(tag: u64, values: &[f64]) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    tag.hash(&mut h);
    for v in values {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

/// The two views of a tab (`view(0, ui)`, `view(1, ui)`): side by side in columns, or one
/// above the other where the room is higher than wide (a tablet held upright), where side by
/// side each would be a tall strip with the scene small in its middle.
pub fn two_views(ui: &mut egui::Ui, mut view: impl FnMut(usize, &mut egui::Ui)) {
    let size = ui.available_size();
    if size.is_finite() && size.y > size.x {
        let height = ((size.y - ui.spacing().item_spacing.y) / 2.0).max(0.0);
        for n in 0..2 {
            ui.allocate_ui_with_layout(
                egui::vec2(size.x, height),
                egui::Layout::top_down_justified(egui::Align::Min),
                |ui| view(n, ui),
            );
        }
    } else {
        ui.columns(2, |cols| {
            for (n, col) in cols.iter_mut().enumerate() {
                view(n, col);
            }
        });
    }
}

/// A device view for a half-width column (two side by side): the camera a little farther
/// back, so the overlays around the model stay in the narrower view.
pub fn paired_device_view(gl: Option<Arc<glow::Context>>) -> DeviceView {
    let mut view = DeviceView::new(gl);
    view.camera.distance *= 1.3;
    view
}

/// glam's `Quat` of `earth_from_body` (f32, for rendering only).
pub fn glam_quat(q: &UnitQuaternion<f64>) -> glam::Quat {
    glam::Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32)
}

/// glam's rotation matrix of `q` (columns: the rotated x, y, z axes).
pub fn glam_mat3(q: &UnitQuaternion<f64>) -> glam::Mat3 {
    glam::Mat3::from_quat(glam_quat(q))
}

/// glam's `Vec3` of a vector.
pub fn glam_vec3(v: &Vector3<f64>) -> glam::Vec3 {
    glam::Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A scalar-first quaternion as text: `(+0.9239, +0.0000, +0.0000, +0.3827)`.
pub fn quat_text(wxyz: [f64; 4]) -> String {
    format!(
        "({}, {}, {}, {})",
        format_component(wxyz[0]),
        format_component(wxyz[1]),
        format_component(wxyz[2]),
        format_component(wxyz[3])
    )
}

/// A 3-vector as text: `(+1.0000, +0.0000, -0.5000)`.
pub fn vec_text(v: [f64; 3]) -> String {
    format!(
        "({}, {}, {})",
        format_component(v[0]),
        format_component(v[1]),
        format_component(v[2])
    )
}

/// A matrix row as text: `[+1.0000  +0.0000  -0.5000]`.
pub fn row_text(row: [f64; 3]) -> String {
    format!(
        "[{}  {}  {}]",
        format_component(row[0]),
        format_component(row[1]),
        format_component(row[2])
    )
}

/// Three angles in degrees as text: `+30.00°, +20.00°, +10.00°`.
pub fn angles_text(deg: [f64; 3]) -> String {
    format!(
        "{}, {}, {}",
        format_angle_deg(deg[0]),
        format_angle_deg(deg[1]),
        format_angle_deg(deg[2])
    )
}

/// `color` made legible as text on the panel background: darker in the light theme (the 3D
/// overlays keep the bright colours; their background is dark in both themes).
pub fn text_color(ui: &egui::Ui, color: egui::Color32) -> egui::Color32 {
    if ui.visuals().dark_mode {
        color
    } else {
        let dark = |c: u8| (f32::from(c) * 0.55) as u8;
        egui::Color32::from_rgb(dark(color.r()), dark(color.g()), dark(color.b()))
    }
}

/// A three-column comparison table (a row name, then two columns headed `a` and `b` in their
/// colours), with `rows` filling the body.
pub fn comparison_grid(
    ui: &mut egui::Ui,
    id: &str,
    (a, a_color): (&str, egui::Color32),
    (b, b_color): (&str, egui::Color32),
    rows: impl FnOnce(&mut egui::Ui),
) {
    egui::Grid::new(id)
        .num_columns(3)
        .striped(true)
        .spacing([10.0, 4.0])
        .show(ui, |ui| {
            ui.label("");
            for (text, color) in [(a, a_color), (b, b_color)] {
                ui.label(
                    egui::RichText::new(text)
                        .strong()
                        .color(text_color(ui, color)),
                );
            }
            ui.end_row();
            rows(ui);
        });
}

/// A bold section title.
pub fn section(ui: &mut egui::Ui, title: &str) {
    ui.add_space(6.0);
    ui.label(egui::RichText::new(title).strong());
}

/// A monospace value.
pub fn value_label(ui: &mut egui::Ui, text: &str) {
    ui.label(egui::RichText::new(text).monospace());
}

/// A number edited with a slider and a typed value: the label `label` (the accessible name of
/// the typed value, so tests find it), a slider over `range` (values typed outside it are kept)
/// and a `DragValue`. Non-finite input is ignored. Returns `true` if the value changed.
pub fn number_input(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    suffix: &str,
) -> bool {
    number_input_with(ui, label, value, range, suffix, None)
}

/// [`number_input`] with the typed value always at `fixed_decimals` (`None`: as many as the
/// value needs, up to three).
fn number_input_with(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    suffix: &str,
    fixed_decimals: Option<usize>,
) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        let label_id = ui.add_sized([96.0, 18.0], egui::Label::new(label)).id;
        let mut v = if value.is_finite() { *value } else { 0.0 };
        let span = (range.end() - range.start()).abs();
        // Room after the slider for the typed value and a short note.
        let slider_width = (ui.available_width() - 150.0).clamp(40.0, 220.0);
        ui.spacing_mut().slider_width = slider_width;
        let s = ui.add(
            egui::Slider::new(&mut v, range.clone())
                .show_value(false)
                .clamping(egui::SliderClamping::Never),
        );
        let drag = egui::DragValue::new(&mut v)
            .speed(span / 400.0)
            .range(typed_range(&range))
            .suffix(suffix);
        let drag = match fixed_decimals {
            Some(n) => drag.fixed_decimals(n),
            None => drag.max_decimals(3),
        };
        let d = ui.add(drag).labelled_by(label_id);
        if (s.changed() || d.changed()) && v.is_finite() && v.to_bits() != value.to_bits() {
            *value = v;
            changed = true;
        }
    });
    changed
}

/// The range a typed value may take: the slider's range widened four times away from zero
/// (typed values may go past the slider's ends).
fn typed_range(range: &std::ops::RangeInclusive<f64>) -> std::ops::RangeInclusive<f64> {
    let widen = |x: f64| if x.abs() > 0.0 { x * 4.0 } else { x };
    let lo = if *range.start() < 0.0 {
        widen(*range.start())
    } else {
        *range.start()
    };
    let hi = if *range.end() > 0.0 {
        widen(*range.end())
    } else {
        *range.end()
    };
    lo..=hi
}

/// [`number_input`] for an angle stored in radians and shown in degrees (`range_deg`), with the
/// two decimals of the angles read back beside it ([`angles_text`], the readouts' rule).
pub fn angle_input(
    ui: &mut egui::Ui,
    label: &str,
    angle_rad: &mut f64,
    range_deg: std::ops::RangeInclusive<f64>,
) -> bool {
    let mut deg = angle_rad.to_degrees();
    let changed = number_input_with(ui, label, &mut deg, range_deg, "°", Some(2));
    if changed {
        *angle_rad = deg.to_radians();
    }
    changed
}

/// A vector edited as three typed values labelled `{prefix} x`, `{prefix} y`, `{prefix} z`.
/// Non-finite input is ignored. Returns `true` if it changed.
pub fn vector_input(ui: &mut egui::Ui, prefix: &str, v: &mut [f64; 3], speed: f64) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let label_id = ui.label(format!("{prefix} {axis}")).id;
            let mut x = v[i];
            let r = ui
                .add(
                    egui::DragValue::new(&mut x)
                        .speed(speed)
                        .range(-1e6..=1e6)
                        .max_decimals(4),
                )
                .labelled_by(label_id);
            if r.changed() && x.is_finite() {
                v[i] = x;
                changed = true;
            }
        }
    });
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_ranges_widen_away_from_zero() {
        assert_eq!(typed_range(&(-180.0..=180.0)), -720.0..=720.0);
        assert_eq!(typed_range(&(0.3..=2.0)), 0.3..=8.0);
        assert_eq!(typed_range(&(0.0..=5.0)), 0.0..=20.0);
    }

    #[test]
    fn texts_are_scalar_first_and_never_negative_zero() {
        assert_eq!(
            quat_text([1.0, -0.0, 0.5, -0.25]),
            "(+1.0000, +0.0000, +0.5000, -0.2500)"
        );
        assert_eq!(row_text([0.0, 1.0, -1.0]), "[+0.0000  +1.0000  -1.0000]");
        assert_eq!(
            angles_text([30.0, -0.001, 10.0]),
            "+30.00°, +0.00°, +10.00°"
        );
    }

    #[test]
    fn keyed_overlay_rebuilds_only_on_a_new_key() {
        let mut o = KeyedOverlay::default();
        let mut builds = 0;
        let mut generations = Vec::new();
        for key in [1, 1, 2, 2, 1] {
            o.update(key, |ov| {
                builds += 1;
                ov.push_line(glam::Vec3::ZERO, glam::Vec3::X, egui::Color32::WHITE);
            });
            generations.push(o.overlay.generation);
        }
        assert_eq!(builds, 3);
        assert_eq!(generations[0], generations[1]);
        assert_eq!(generations[2], generations[3]);
        assert!(generations[0] != generations[2] && generations[2] != generations[4]);
        assert_eq!(o.overlay.lines.len(), 1);
        // Another overlay never repeats a generation.
        let mut other = KeyedOverlay::default();
        other.update(1, |_| {});
        assert!(!generations.contains(&other.overlay.generation));
    }
}
