//! The filter picker, at the top of the side panel: up to
//! [`crate::orientation::MAX_FILTERS`] filters from core's registry, each 6D or 9D with its
//! parameters edited live; the internal state of each (gyro bias, rest, disturbance flags and
//! the filter's own scalars); a plot of each ghost's angle to the primary and a plot of the
//! chosen filter's internal state over time.
//!
//! Everything is built from the registry and from each filter's `parameters()` and
//! `internals()`: filters registered later appear here with their parameters and state, with
//! no change to this file. The panel edits the [`FilterChoice`] it is given (the app persists
//! it and applies it to playback and live).

use egui_plot::{HLine, LineStyle, Plot, VLine};
use imulab_core::filter::{FilterInternals, ParamInfo, filter_spec};

use super::plots;
use crate::orientation::{
    FILTER_COLOURS, FilterChoice, FilterSlot, InternalsPoint, MAX_FILTERS, TracePoint,
    registered_filters,
};

/// Heading of the section.
pub const FILTERS_HEADING: &str = "Filters";
/// Label of the button that adds a ghost filter.
pub const ADD_FILTER_LABEL: &str = "+ Compare";
/// Label (accessible name) of the primary filter's picker.
pub const PRIMARY_LABEL: &str = "Primary";
/// Label (accessible name) of a ghost filter's picker.
pub const GHOST_LABEL: &str = "Ghost";
/// Label of a ghost's remove button.
pub const REMOVE_FILTER_LABEL: &str = "Remove";
/// Label of the button that puts a filter's parameters back to their defaults.
pub const DEFAULTS_LABEL: &str = "Defaults";
/// Label of the 9D checkbox.
pub const USE_MAG_LABEL: &str = "9D (magnetometer)";
/// Title of the difference plot.
pub const DIFF_PLOT_TITLE: &str = "Angle to the primary (°)";
/// Title of the internal-state plot (a collapsed section).
pub const INTERNALS_PLOT_TITLE: &str = "Internal state";
/// Names of the true-bias lines of the internal-state plot (x, y, z), dashed.
pub const TRUE_BIAS_NAMES: [&str; 3] = ["true bias x", "true bias y", "true bias z"];
/// Caption of the internal-state plot's bias lines when the true bias is drawn too.
pub const TRUE_BIAS_CAPTION: &str = "gyro bias (°/s) · dashed: true bias";
/// Label of each filter's collapsed section: summary, parameters, internal state.
pub const DETAILS_LABEL: &str = "Details";

/// Most points drawn per line.
const MAX_PLOT_POINTS: usize = 400;

/// What the panel shows besides the choice it edits.
pub struct FiltersInput {
    /// Each running filter's parameters (current values), primary first.
    pub parameters: Vec<Vec<ParamInfo>>,
    /// Each running filter's internal state now (live) or at the end of what is computed.
    pub internals: Vec<FilterInternals>,
    /// The plot point at the playback position (or the latest live one).
    pub current: Option<TracePoint>,
    /// Plot points in the window, time in seconds on the x axis of the plots (playback time,
    /// or seconds relative to the latest live sample), oldest first.
    pub trace: Vec<TracePoint>,
    /// The time of the playback position on the plots' axis.
    pub now_secs: f64,
    /// The plots' x range.
    pub window: (f64, f64),
    /// Problems met building the filters.
    pub notes: Vec<String>,
    /// Fraction of the recording computed (1 live).
    pub progress: f64,
    /// Whether the shown orientation is the device's own (not fused).
    pub device_orientation: bool,
    /// The true gyro bias, body frame x, y, z, rad/s, where it is known (the embedded demo and
    /// the simulated device are simulated); `None` for real sensors. Drawn in the
    /// internal-state plot as a dashed line per axis, so the estimate can be seen converging.
    pub true_gyro_bias_rad_per_s: Option<[f64; 3]>,
}

/// Draw the section; edits `choice`.
pub fn ui(ui: &mut egui::Ui, choice: &mut FilterChoice, input: &FiltersInput) {
    egui::CollapsingHeader::new(egui::RichText::new(FILTERS_HEADING).strong())
        .id_salt("filters_section")
        .default_open(true)
        .show(ui, |ui| {
            if choice.slots.is_empty() {
                choice.slots.push(FilterSlot::default());
            }
            choice.slots.truncate(MAX_FILTERS);
            if input.device_orientation {
                ui.weak("The device sends its own orientation: it is shown; the filters run on its samples.");
            }
            let mut remove = None;
            for i in 0..choice.slots.len() {
                if let Some(slot) = choice.slots.get_mut(i) {
                    let params = input.parameters.get(i).map_or(&[][..], Vec::as_slice);
                    let internals = input.internals.get(i);
                    let point = input.current.and_then(|p| p.internals.get(i).copied());
                    if slot_ui(ui, i, slot, params, internals, point) {
                        remove = Some(i);
                    }
                }
                ui.separator();
            }
            if let Some(i) = remove
                && i > 0
                && i < choice.slots.len()
            {
                choice.slots.remove(i);
            }
            ui.horizontal(|ui| {
                let can_add = choice.slots.len() < MAX_FILTERS;
                if ui
                    .add_enabled(can_add, egui::Button::new(ADD_FILTER_LABEL))
                    .on_hover_text(
                        "Run another filter beside the primary one: drawn as a translucent \
                         ghost model, compared in the plot below",
                    )
                    .on_disabled_hover_text(format!("At most {MAX_FILTERS} filters at once"))
                    .clicked()
                {
                    // The next registered filter not shown yet, else the primary's.
                    let used: Vec<&str> = choice.slots.iter().map(|s| s.name.as_str()).collect();
                    let next = registered_filters()
                        .map(|(name, ..)| name)
                        .find(|n| !used.contains(n))
                        .or_else(|| choice.slots.first().map(|s| s.name.as_str()))
                        .unwrap_or(crate::orientation::APP_DEFAULT_FILTER)
                        .to_owned();
                    choice.slots.push(FilterSlot::named(&next));
                }
                if input.progress < 1.0 {
                    ui.add(egui::Spinner::new().size(12.0));
                    ui.weak(format!("{:.0} %", input.progress * 100.0));
                }
            });
            for note in &input.notes {
                ui.colored_label(egui::Color32::from_rgb(230, 160, 40), note);
            }
            if choice.slots.len() > 1 {
                diff_plot(ui, choice, input);
            }
            // Collapsed by default (the state persists): the readouts below stay in view.
            egui::CollapsingHeader::new(egui::RichText::new(INTERNALS_PLOT_TITLE).small())
                .id_salt("filters_internals_plot")
                .default_open(false)
                .show(ui, |ui| internals_plot(ui, choice, input));
        });
}

fn colour(i: usize) -> egui::Color32 {
    let [r, g, b] = FILTER_COLOURS.get(i).copied().unwrap_or([200, 200, 200]);
    egui::Color32::from_rgb(r, g, b)
}

/// One filter: picker, 9D, parameters, internal state. Returns whether Remove was clicked.
fn slot_ui(
    ui: &mut egui::Ui,
    i: usize,
    slot: &mut FilterSlot,
    params: &[ParamInfo],
    internals: Option<&FilterInternals>,
    point: Option<InternalsPoint>,
) -> bool {
    let mut remove = false;
    ui.horizontal(|ui| {
        let (rect, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
        ui.painter().rect_filled(rect, 2.0, colour(i));
        let before = slot.name.clone();
        let summary = filter_spec(&slot.name).map_or("", |s| s.summary);
        // Labelled: the picker's accessible name is its role.
        egui::ComboBox::new(
            ("filter_pick", i),
            if i == 0 { PRIMARY_LABEL } else { GHOST_LABEL },
        )
        .selected_text(slot.label().to_owned())
        .show_ui(ui, |ui| {
            for (name, label, summary, _) in registered_filters() {
                ui.selectable_value(&mut slot.name, name.to_owned(), label)
                    .on_hover_text(summary);
            }
        })
        .response
        .on_hover_text(summary);
        if slot.name != before {
            // Another filter: its own parameters start at their defaults.
            slot.params.clear();
        }
        if i > 0 && ui.small_button(REMOVE_FILTER_LABEL).clicked() {
            remove = true;
        }
    });
    let spec = filter_spec(&slot.name).ok();
    if let Some(spec) = spec {
        if spec.needs.mag_required {
            ui.add_enabled(false, egui::Checkbox::new(&mut true, USE_MAG_LABEL))
                .on_disabled_hover_text("This filter always uses the magnetometer");
        } else if spec.needs.mag_optional {
            ui.checkbox(&mut slot.use_mag, USE_MAG_LABEL)
                .on_hover_text("Use the magnetometer for heading (off: 6D, heading drifts)");
        }
    }
    // Collapsed by default (egui keeps the state, persisted with the settings): the filter
    // panel stays short enough for the orientation readouts below it to be in view.
    egui::CollapsingHeader::new(DETAILS_LABEL)
        .id_salt(("filter_details", i))
        .default_open(false)
        .show(ui, |ui| {
            if let Some(spec) = spec {
                ui.weak(spec.summary);
            }
            if !params.is_empty() {
                params_ui(ui, i, slot, params);
            }
            internals_ui(ui, internals, point);
        });
    remove
}

/// A parameter's documentation as its tooltip shows it. The docs are written for the source
/// (`0.71× → 0.75×`, `b̂`, `∝ ω²`, `q ⊗ p`); the few signs of them that the web build's font
/// has no glyph for are written out, so a tooltip never shows an empty box
/// (`app/tests/web_font.rs` checks every parameter of every filter).
pub fn doc_on_screen(doc: &str) -> String {
    let mut out = String::with_capacity(doc.len());
    for c in doc.chars() {
        match c {
            '\u{2192}' => out.push_str("to"),
            '\u{2190}' => out.push_str("<-"),
            '\u{2297}' => out.push('*'),
            // Proportional to; the combining tilde (after its letter).
            '\u{221d}' | '\u{303}' => out.push('~'),
            // The combining hat of an estimate (`b̂`), after its letter.
            '\u{302}' => out.push('^'),
            c => out.push(c),
        }
    }
    out
}

fn params_ui(ui: &mut egui::Ui, i: usize, slot: &mut FilterSlot, params: &[ParamInfo]) {
    egui::Grid::new(("filter_param_grid", i))
        .num_columns(2)
        .show(ui, |ui| {
            for p in params {
                let mut value = slot.param(p.name).unwrap_or(p.default);
                if p.is_flag() {
                    // A yes/no parameter: a checkbox named after it (1 = ticked).
                    let mut on = value >= 0.5;
                    let default = if p.default >= 0.5 { "on" } else { "off" };
                    if ui
                        .checkbox(&mut on, p.name)
                        .on_hover_ui(|ui| {
                            ui.label(format!("{}\n\nDefault {default}.", doc_on_screen(p.doc)));
                        })
                        .changed()
                    {
                        let value: f64 = if on { 1.0 } else { 0.0 };
                        let same = value.to_bits() == p.default.to_bits();
                        slot.set_param(p.name, (!same).then_some(value));
                    }
                    ui.label("");
                    ui.end_row();
                    continue;
                }
                let unit = if p.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", p.unit)
                };
                ui.label(p.name).on_hover_ui(|ui| {
                    ui.label(doc_on_screen(p.doc));
                });
                let span = (p.max - p.min).abs();
                let speed = if span.is_finite() && span > 0.0 {
                    (span / 1000.0).max(value.abs() / 200.0).min(span / 50.0)
                } else {
                    value.abs().max(1e-3) / 100.0
                };
                let response = ui
                    .add(
                        egui::DragValue::new(&mut value)
                            .range(p.min..=p.max)
                            .speed(speed)
                            .max_decimals(6)
                            .suffix(unit.clone()),
                    )
                    // Built only while hovered: the tooltip's text is not needed every frame.
                    .on_hover_ui(|ui| {
                        ui.label(format!(
                            "{}\n\nDefault {}{unit}, range {} to {}{unit}.",
                            doc_on_screen(p.doc),
                            p.default,
                            p.min,
                            p.max
                        ));
                    });
                if response.changed() {
                    let same = value.to_bits() == p.default.to_bits();
                    slot.set_param(p.name, (!same).then_some(value));
                }
                ui.end_row();
            }
        });
    if !slot.params.is_empty() && ui.small_button(DEFAULTS_LABEL).clicked() {
        slot.params.clear();
    }
}

/// The internal state: the flags and bias at the playback position (or now), and the filter's
/// own scalars now.
fn internals_ui(
    ui: &mut egui::Ui,
    internals: Option<&FilterInternals>,
    point: Option<InternalsPoint>,
) {
    let Some(point) = point.or_else(|| internals.map(InternalsPoint::from_internals)) else {
        return;
    };
    ui.horizontal_wrapped(|ui| {
        if point.flags & InternalsPoint::HAS_BIAS != 0 {
            let b = point.bias_rad_per_s.map(|v| f64::from(v).to_degrees());
            ui.label(
                egui::RichText::new(format!(
                    "bias ({:+.3}, {:+.3}, {:+.3}) °/s",
                    b[0], b[1], b[2]
                ))
                .monospace(),
            )
            .on_hover_text("The filter's gyro-bias estimate, body frame");
        }
        for (name, has, on, hint) in [
            (
                "rest",
                InternalsPoint::HAS_REST,
                InternalsPoint::REST,
                "The filter believes the body is still",
            ),
            (
                "accel disturbed",
                InternalsPoint::HAS_ACCEL,
                InternalsPoint::ACCEL_DISTURBED,
                "Linear acceleration: the accelerometer is not used",
            ),
            (
                "mag disturbed",
                InternalsPoint::HAS_MAG,
                InternalsPoint::MAG_DISTURBED,
                "Not the earth's field: the magnetometer is not used",
            ),
        ] {
            if let Some(v) = point.flag(has, on) {
                let c = if v {
                    egui::Color32::from_rgb(240, 180, 60)
                } else {
                    ui.visuals().weak_text_color()
                };
                // A painted dot (the web build's only text font, Ubuntu-Light, has no U+25CF).
                let size = ui.text_style_height(&egui::TextStyle::Body);
                let (dot, _) = ui.allocate_exact_size(egui::vec2(size, size), egui::Sense::hover());
                ui.painter().circle_filled(dot.center(), size * 0.3, c);
                ui.colored_label(c, name).on_hover_text(hint);
            }
        }
    });
    if let Some(i) = internals
        && !i.scalars.is_empty()
    {
        ui.horizontal_wrapped(|ui| {
            for (name, value) in &i.scalars {
                ui.label(egui::RichText::new(format!("{name} {value:.4}")).weak());
            }
        });
    }
}

/// Every `stride`-th point so that at most [`MAX_PLOT_POINTS`] are drawn.
fn thin(trace: &[TracePoint]) -> impl Iterator<Item = &TracePoint> {
    let stride = trace.len().div_ceil(MAX_PLOT_POINTS).max(1);
    trace.iter().step_by(stride)
}

/// A plot of the panel: `unit` on its y axis and in the hover readout, time in seconds on its
/// x axis, fixed to the window the caller sets (the panel scrolls under the wheel).
fn small_plot<'a>(title: &'a str, unit: &'a str, height: f32) -> Plot<'a> {
    plots::value_axis(Plot::new(title), unit)
        .height(height)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .show_background(false)
        .label_formatter(move |pos| Some(plots::hover_text(pos, unit)))
}

fn diff_plot(ui: &mut egui::Ui, choice: &FilterChoice, input: &FiltersInput) {
    ui.label(egui::RichText::new(DIFF_PLOT_TITLE).small().strong());
    let (t0, t1) = input.window;
    let lines: Vec<(usize, Vec<[f64; 2]>)> = (1..choice.slots.len().min(MAX_FILTERS))
        .map(|k| {
            let points = thin(&input.trace)
                .filter_map(|p| {
                    let d = f64::from(*p.diff_deg.get(k - 1)?);
                    d.is_finite().then_some([p.time_secs, d])
                })
                .collect();
            (k, points)
        })
        .collect();
    let hi = lines
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q[1]))
        .fold(1.0_f64, f64::max);
    small_plot(DIFF_PLOT_TITLE, "°", 90.0).show(ui, |plot_ui| {
        plot_ui.set_plot_bounds_x(t0..=t1);
        plot_ui.set_plot_bounds_y(0.0..=hi * 1.1);
        for (k, points) in lines {
            let name = choice.slots.get(k).map_or("", FilterSlot::label).to_owned();
            plot_ui.line(plots::line(name, points, colour(k)));
        }
        plot_ui.vline(
            VLine::new("now", input.now_secs)
                .color(egui::Color32::from_rgb(250, 200, 60))
                .width(1.0),
        );
    });
}

fn internals_plot(ui: &mut egui::Ui, choice: &FilterChoice, input: &FiltersInput) {
    let id = ui.scope_id().with("internals_of");
    let mut which: usize = ui.data(|d| d.get_temp(id)).unwrap_or(0);
    if which >= choice.slots.len() {
        which = 0;
    }
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new(INTERNALS_PLOT_TITLE).small().strong());
        if choice.slots.len() > 1 {
            egui::ComboBox::new("internals_of", "filter")
                .selected_text(format!(
                    "{}: {}",
                    which + 1,
                    choice.slots.get(which).map_or("", FilterSlot::label)
                ))
                .show_ui(ui, |ui| {
                    for (k, s) in choice.slots.iter().enumerate() {
                        ui.selectable_value(&mut which, k, format!("{}: {}", k + 1, s.label()));
                    }
                });
        }
    });
    ui.data_mut(|d| d.insert_temp(id, which));
    let has = |bit: u8| {
        input
            .trace
            .iter()
            .any(|p| p.internals.get(which).is_some_and(|i| i.flags & bit != 0))
    };
    let has_bias = has(InternalsPoint::HAS_BIAS);
    let flags: Vec<(&str, u8, u8, egui::Color32)> = [
        (
            "rest",
            InternalsPoint::HAS_REST,
            InternalsPoint::REST,
            egui::Color32::from_rgb(120, 220, 140),
        ),
        (
            "accel disturbed",
            InternalsPoint::HAS_ACCEL,
            InternalsPoint::ACCEL_DISTURBED,
            egui::Color32::from_rgb(240, 180, 60),
        ),
        (
            "mag disturbed",
            InternalsPoint::HAS_MAG,
            InternalsPoint::MAG_DISTURBED,
            egui::Color32::from_rgb(220, 110, 220),
        ),
    ]
    .into_iter()
    .filter(|(_, has_bit, ..)| has(*has_bit))
    .collect();
    if !has_bias && flags.is_empty() {
        ui.weak("This filter exposes no bias or flags.");
        return;
    }
    let (t0, t1) = input.window;
    if has_bias {
        let axes = [
            ("bias x", egui::Color32::from_rgb(235, 90, 80)),
            ("bias y", egui::Color32::from_rgb(90, 200, 100)),
            ("bias z", egui::Color32::from_rgb(90, 150, 245)),
        ];
        let series: Vec<Vec<[f64; 2]>> = (0..3)
            .map(|axis| {
                thin(&input.trace)
                    .filter_map(|p| {
                        let i = p.internals.get(which)?;
                        let v = f64::from(*i.bias_rad_per_s.get(axis)?).to_degrees();
                        (i.flags & InternalsPoint::HAS_BIAS != 0).then_some([p.time_secs, v])
                    })
                    .collect()
            })
            .collect();
        // The truth, °/s, where known and finite (it is drawn in the estimate's scale).
        let truth: Option<[f64; 3]> = input
            .true_gyro_bias_rad_per_s
            .map(|b| b.map(f64::to_degrees))
            .filter(|b| b.iter().all(|v| v.is_finite()));
        let (lo, hi) = series
            .iter()
            .flatten()
            .map(|p| p[1])
            .chain(truth.into_iter().flatten())
            .fold((-0.1_f64, 0.1_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let caption = if truth.is_some() {
            TRUE_BIAS_CAPTION
        } else {
            "gyro bias (°/s)"
        };
        ui.label(egui::RichText::new(caption).small().weak());
        small_plot("internals_bias", "°/s", 80.0).show(ui, |plot_ui| {
            plot_ui.set_plot_bounds_x(t0..=t1);
            plot_ui.set_plot_bounds_y(lo * 1.1..=hi * 1.1);
            if let Some(truth) = truth {
                for ((name, (_, c)), v) in TRUE_BIAS_NAMES.into_iter().zip(axes).zip(truth) {
                    plot_ui.hline(
                        HLine::new(name, v)
                            .color(c.gamma_multiply(0.8))
                            .width(1.0)
                            .style(LineStyle::dashed_dense()),
                    );
                }
            }
            for ((name, c), points) in axes.into_iter().zip(series) {
                plot_ui.line(plots::line(name, points, c));
            }
            plot_ui.vline(VLine::new("now", input.now_secs).width(1.0));
        });
    }
    if !flags.is_empty() {
        ui.label(
            egui::RichText::new(
                flags
                    .iter()
                    .map(|(n, ..)| *n)
                    .collect::<Vec<_>>()
                    .join(" · "),
            )
            .small()
            .weak(),
        );
        let n = flags.len();
        small_plot("internals_flags", "", 20.0 + 14.0 * n as f32)
            .show_axes([true, false])
            .label_formatter(|pos| match pos {
                egui_plot::HoverPosition::NearDataPoint {
                    plot_name,
                    position,
                    ..
                } => Some(format!("{plot_name}\nt = {:.2} s", position.x)),
                egui_plot::HoverPosition::Elsewhere { .. } => None,
            })
            .show(ui, |plot_ui| {
                plot_ui.set_plot_bounds_x(t0..=t1);
                plot_ui.set_plot_bounds_y(-0.2..=n as f64);
                for (row, (name, has_bit, on_bit, c)) in flags.into_iter().enumerate() {
                    let base = (n - 1 - row) as f64;
                    let points: Vec<[f64; 2]> = thin(&input.trace)
                        .filter_map(|p| {
                            let i = p.internals.get(which)?;
                            let v = i.flag(has_bit, on_bit)?;
                            Some([p.time_secs, base + if v { 0.7 } else { 0.0 }])
                        })
                        .collect();
                    plot_ui.line(plots::line(name, points, c));
                }
                plot_ui.vline(VLine::new("now", input.now_secs).width(1.0));
            });
    }
}
