//! Time-series plots of the raw signals (gyro, accel, mag) and the time axis every stacked plot
//! shares.
//!
//! The signal plots and the error-vs-reference plot above them share one time axis
//! ([`TimeAxis`], `egui_plot`'s linked x axis): by default a window of the plot-window setting
//! around the playback position, which follows playback; dragging pans it, Ctrl + wheel (or a
//! pinch) zooms it, Shift + wheel scrolls it, and a double click makes it follow playback
//! again. A click seeks there. Each plot has its unit on its y axis (the magnetometer's is µT
//! only when the recording's readings are µT, else counts) and a hover readout.
//!
//! Only the visible window is drawn, decimated to at most one point per five pixel columns
//! (a min/max pair per ten columns, so peaks survive), in 1-point lines (egui's cheapest
//! stroke): each line segment is several triangles, and on a software rasteriser the triangle
//! count of three plots of three lines is a large part of a frame. `egui_plot` would merge points
//! less than a pixel apart into a filled band, drawn as trapezoids between columns: with a
//! min/max pair that falls within one pixel that band replaced the whole line and drew wedges,
//! so bands are off.

use egui_plot::{HoverPosition, Line, Plot, PlotPoints, PlotResponse, PlotUi, VLine};
use imulab_core::formats::ImuSample;
use nalgebra::Vector3;

use super::Action;
use crate::loaded_recording::LoadedRecording;

/// Axis colours x, y, z (red, green, blue as on the device model).
const AXIS_COLORS: [egui::Color32; 3] = [
    egui::Color32::from_rgb(235, 90, 80),
    egui::Color32::from_rgb(90, 200, 100),
    egui::Color32::from_rgb(90, 150, 245),
];

/// Colour of the playback-position line in every time plot.
pub const NOW_COLOUR: egui::Color32 = egui::Color32::from_rgb(250, 200, 60);

/// Label of the time axis (under the lowest plot).
pub const TIME_AXIS_LABEL: &str = "time (s)";

/// How the stacked plots' time axis is moved, for their hover texts.
pub const TIME_AXIS_HINT: &str = "Click: seek there · drag: pan · Ctrl + wheel or pinch: zoom · \
                                  Shift + wheel: scroll · double click: follow playback again";

/// One plotted sensor: title, unit and how to read it from a sample in display units.
struct Channel {
    title: &'static str,
    read: fn(&ImuSample) -> Option<Vector3<f64>>,
}

/// Gyroscope, accelerometer, magnetometer, in the order of [`channel_units`].
const CHANNELS: [Channel; 3] = [
    Channel {
        title: "Gyroscope",
        read: |s| s.gyro_rad_per_s.map(|v| v.map(f64::to_degrees)),
    },
    Channel {
        title: "Accelerometer",
        read: |s| {
            s.accel_m_per_s2
                .map(|v| v / imulab_core::STANDARD_GRAVITY_M_PER_S2)
        },
    },
    Channel {
        title: "Magnetometer",
        read: |s| s.mag_ut,
    },
];

/// The unit each plotted sensor is drawn in: gyroscope, accelerometer, magnetometer. The
/// magnetometer's readings are µT only when the recording's unit is known; otherwise they are
/// the file's own numbers (counts).
pub fn channel_units(recording: &LoadedRecording) -> [&'static str; 3] {
    let mag = if recording.recording.mag_is_scaled() {
        "µT"
    } else {
        "counts"
    };
    ["deg/s", "g", mag]
}

/// The time window of the stacked plots, shared by all of them through egui's memory: follows
/// the playback position until the user zooms or pans, and again after a double click.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TimeView {
    /// Whether the window follows the playback position.
    follow: bool,
    /// The x range shown, seconds from the recording's start.
    range: (f64, f64),
    /// The window length while following, seconds.
    window_secs: f64,
    /// The duration of the recording the view was made for (another one: follow again).
    duration_secs: f64,
    /// The frame the signal plots last drew in (the error plot joins their axis while they are
    /// shown, and shows the whole recording on its own otherwise).
    signals_frame: u64,
}

/// The time axis the stacked plots share this frame. Make one with [`TimeAxis::signals`] (the
/// signal plots) or [`TimeAxis::joining`] (a plot drawn above them), configure each plot with
/// [`TimeAxis::plot`], call [`TimeAxis::bounds`] inside it and [`TimeAxis::after`] after it.
pub struct TimeAxis {
    view: TimeView,
    time_secs: f64,
    /// Whether this plot is linked with the signal plots (else: the whole recording, fixed).
    linked: bool,
}

fn time_view_id() -> egui::Id {
    egui::Id::unique("imulab_time_axis")
}

/// The window of `window_secs` around `time_secs` (starting at 0 near the start).
fn following(time_secs: f64, window_secs: f64) -> (f64, f64) {
    let t0 = (time_secs - 0.5 * window_secs).max(0.0);
    (t0, t0 + window_secs)
}

impl TimeAxis {
    /// The signal plots' axis: a window of `window_secs` around `time_secs` in a recording of
    /// `duration_secs`, or where the user zoomed or panned it.
    pub fn signals(
        ctx: &egui::Context,
        time_secs: f64,
        window_secs: f64,
        duration_secs: f64,
    ) -> Self {
        let window_secs = window_secs.clamp(0.1, duration_secs.max(0.1));
        let mut view = ctx
            .data(|d| d.get_temp::<TimeView>(time_view_id()))
            .unwrap_or(TimeView {
                follow: true,
                range: (0.0, window_secs),
                window_secs,
                duration_secs,
                signals_frame: 0,
            });
        if view.duration_secs.to_bits() != duration_secs.to_bits()
            || view.window_secs.to_bits() != window_secs.to_bits()
        {
            view.follow = true;
        }
        view.window_secs = window_secs;
        view.duration_secs = duration_secs;
        view.signals_frame = ctx.cumulative_frame_nr();
        if view.follow {
            view.range = following(time_secs, window_secs);
        }
        Self {
            view,
            time_secs,
            linked: true,
        }
    }

    /// The axis of a plot drawn above the signal plots (the error vs reference): theirs while
    /// they are shown, else the whole recording (`duration_secs`), fixed.
    pub fn joining(ctx: &egui::Context, time_secs: f64, duration_secs: f64) -> Self {
        let frame = ctx.cumulative_frame_nr();
        match ctx.data(|d| d.get_temp::<TimeView>(time_view_id())) {
            Some(mut view)
                if frame.saturating_sub(view.signals_frame) <= 1
                    && view.duration_secs.to_bits() == duration_secs.to_bits() =>
            {
                if view.follow {
                    view.range = following(time_secs, view.window_secs);
                }
                Self {
                    view,
                    time_secs,
                    linked: true,
                }
            }
            _ => Self {
                view: TimeView {
                    follow: true,
                    range: (0.0, duration_secs.max(1e-3)),
                    window_secs: duration_secs,
                    duration_secs,
                    signals_frame: 0,
                },
                time_secs,
                linked: false,
            },
        }
    }

    /// Whether this plot shares the signal plots' axis (else it shows the whole recording).
    pub fn linked(&self) -> bool {
        self.linked
    }

    /// The x range to draw this frame, seconds from the recording's start.
    pub fn range(&self) -> (f64, f64) {
        self.view.range
    }

    /// A plot on this axis: linked x axis and cursor, pan and zoom on x only (the app sets each
    /// plot's y range from its data), a hover readout in `unit`, no background.
    pub fn plot<'a>(&self, id: &'a str, unit: &'a str) -> Plot<'a> {
        let link = egui::Id::unique("imulab_time_link");
        let plot = time_axis(value_axis(Plot::new(id), unit))
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .show_background(false)
            .label_formatter(move |pos| Some(hover_text(pos, unit)));
        if self.linked {
            plot.link_axis(link, [true, false])
                .link_cursor(link, [true, false])
                .allow_drag([true, false])
                .allow_zoom([true, false])
                .allow_scroll([true, false])
        } else {
            plot.allow_drag(false).allow_zoom(false).allow_scroll(false)
        }
    }

    /// Inside the plot: its x range while following (a zoomed or panned range comes from the
    /// link group), and the playback position's line.
    pub fn bounds(&self, plot_ui: &mut PlotUi<'_>) {
        if self.view.follow {
            let (t0, t1) = self.view.range;
            plot_ui.set_plot_bounds_x(t0..=t1);
        }
        plot_ui.vline(
            VLine::new("now", self.time_secs)
                .color(NOW_COLOUR)
                .width(1.5),
        );
    }

    /// After the plot: a zoom or pan stops following, a double click follows again; a click
    /// is a seek to the time under the pointer (returned, clamped to the recording).
    pub fn after<R>(&mut self, ctx: &egui::Context, response: &PlotResponse<R>) -> Option<f64> {
        let seek = response
            .response
            .clicked()
            .then(|| response.response.interact_pointer_pos())
            .flatten()
            .map(|p| {
                response
                    .transform
                    .value_from_position(p)
                    .x
                    .clamp(0.0, self.view.duration_secs.max(0.0))
            });
        if !self.linked {
            return seek;
        }
        let bounds = response.transform.bounds();
        let shown = (bounds.min()[0], bounds.max()[0]);
        if response.response.double_clicked() {
            self.view.follow = true;
            self.view.range = following(self.time_secs, self.view.window_secs);
        } else {
            let (t0, t1) = self.view.range;
            let tolerance = 1e-9 * (t1 - t0).abs().max(1e-9);
            let moved = (shown.0 - t0).abs() > tolerance || (shown.1 - t1).abs() > tolerance;
            if moved && shown.0.is_finite() && shown.1.is_finite() && shown.1 > shown.0 {
                self.view.follow = false;
                self.view.range = shown;
            }
        }
        ctx.data_mut(|d| d.insert_temp(time_view_id(), self.view));
        seek
    }
}

/// Smallest distance between two labelled ticks of a value axis, points.
const TICK_SPACING: f32 = 18.0;

/// `plot`'s value (y) axis: `unit` as its label, a labelled tick every `TICK_SPACING` points
/// or more at 1, 2 or 5 × 10ⁿ (`egui_plot`'s own ticks are powers of ten only, which left a plot
/// of a few dozen points with one labelled tick).
pub fn value_axis<'a>(plot: Plot<'a>, unit: &'a str) -> Plot<'a> {
    plot.custom_y_axes(vec![
        egui_plot::AxisHints::new_y()
            .label(unit)
            .formatter(|mark, _| tick_text(mark.value, mark.step_size))
            .label_spacing(TICK_SPACING - 1.0..=TICK_SPACING + 6.0),
    ])
    .y_grid_spacer(ticks_1_2_5)
    .y_axis_min_width(40.0)
    .grid_spacing(TICK_SPACING..=300.0)
}

/// Smallest distance between two labelled ticks of the time axis, points: the widest time
/// label ("1250.5") and as much again between two.
const TIME_LABEL_SPACING: f32 = 48.0;

/// The most labelled ticks the time axis is given room for across the plot (fewer, wider
/// apart, than `TIME_LABEL_SPACING` allows on a wide plot: whole seconds on a laptop).
const TIME_LABELS_ACROSS: f64 = 10.0;

/// Labelled ticks closer than this to the plot's side (points) are left unlabelled: half the
/// widest label, which would hang out of the plot (and out of the window at its right).
const TIME_LABEL_HALF_WIDTH: f64 = 20.0;

/// `plot`'s time (x) axis: a grid line at 1, 2 or 5 × 10ⁿ seconds every `TICK_SPACING` points
/// or more, and a label every `TIME_LABEL_SPACING` points or more (`egui_plot`'s own ticks
/// are powers of ten, labelled 60 points apart at least: a phone's ten-second window, 290
/// points wide, had one label).
pub fn time_axis(plot: Plot<'_>) -> Plot<'_> {
    plot.custom_x_axes(vec![
        egui_plot::AxisHints::new_x()
            .formatter(|mark, _| tick_text(mark.value, mark.step_size))
            // Every labelled tick at full strength: egui_plot fades a label in over this range,
            // and the labelled step is never shorter than its top.
            .label_spacing(TIME_LABEL_SPACING - 0.5..=TIME_LABEL_SPACING),
    ])
    .x_grid_spacer(time_ticks)
}

/// The time axis's marks: grid lines at the steps of [`ticks_1_2_5`], and among them (or
/// between them) the labelled ticks, at the smallest 1, 2 or 5 × 10ⁿ step at least
/// `TIME_LABEL_SPACING` points long, each mark with the larger step it is on.
pub fn time_ticks(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let (lo, hi) = (
        input.bounds.0.min(input.bounds.1),
        input.bounds.0.max(input.bounds.1),
    );
    let secs_per_point = input.base_step_size / f64::from(TICK_SPACING);
    let labelled_step =
        (secs_per_point * f64::from(TIME_LABEL_SPACING)).max((hi - lo) / TIME_LABELS_ACROSS);
    let labelled = ticks_1_2_5(egui_plot::GridInput {
        bounds: input.bounds,
        base_step_size: labelled_step,
    });
    let mut marks = ticks_1_2_5(input);
    let Some(step) = labelled.first().map(|m| m.step_size) else {
        return marks;
    };
    let fine = marks.first().map_or(step, |m| m.step_size);
    marks.retain(|m| {
        let on_labelled = (m.value / step - (m.value / step).round()).abs() < 1e-6;
        !on_labelled
    });
    let edge = TIME_LABEL_HALF_WIDTH * secs_per_point;
    marks.extend(labelled.into_iter().map(|m| {
        if m.value - lo < edge || hi - m.value < edge {
            // A grid line there, unlabelled.
            egui_plot::GridMark {
                step_size: fine,
                ..m
            }
        } else {
            m
        }
    }));
    marks.sort_by(|a, b| a.value.total_cmp(&b.value));
    marks
}

/// A tick's value with as many decimals as its step needs (0.5 shows as 0.5, 20 as 20).
pub fn tick_text(value: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        0
    };
    // Avoid "-0".
    let value = if value.abs() < 0.5 * step { 0.0 } else { value };
    format!("{value:.decimals$}")
}

/// Ticks at the smallest step of 1, 2 or 5 × 10ⁿ that is at least the grid's minimum spacing.
#[expect(
    clippy::needless_pass_by_value,
    reason = "the signature egui_plot's grid spacers have"
)]
pub fn ticks_1_2_5(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let (lo, hi) = input.bounds;
    let base = input.base_step_size.abs();
    if !(base.is_finite() && base > 0.0 && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let decade = 10_f64.powf(base.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s >= base)
        .unwrap_or(10.0 * decade);
    let first = (lo.min(hi) / step).ceil();
    let last = (lo.max(hi) / step).floor();
    if !(last - first).is_finite() || last - first > 200.0 {
        return Vec::new();
    }
    (first as i64..=last as i64)
        .map(|i| egui_plot::GridMark {
            value: i as f64 * step,
            step_size: step,
        })
        .collect()
}

/// The hover readout: the nearest line's value and time; away from every line the time alone
/// (the pointer's height is no reading, and written like one it would disagree with the line
/// under it).
pub fn hover_text(pos: &HoverPosition<'_>, unit: &str) -> String {
    match pos {
        HoverPosition::NearDataPoint {
            plot_name,
            position,
            ..
        } => format!(
            "{plot_name}: {:.3} {unit}\nt = {:.2} s",
            position.y, position.x
        ),
        HoverPosition::Elsewhere { position } => format!("t = {:.2} s", position.x),
    }
}

/// A 1-point line of `points` (bands off, see the module's docs).
pub fn line(
    name: impl Into<String>,
    points: Vec<[f64; 2]>,
    colour: egui::Color32,
) -> Line<'static> {
    Line::new(name, PlotPoints::new(points))
        .color(colour)
        .width(1.0)
        .allow_band(false)
}

/// The title of a plot over its top-left corner, with coloured names after it (the lines'):
/// painted, it takes no height from the plot.
pub fn paint_title(
    ui: &egui::Ui,
    plot_rect: egui::Rect,
    title: &str,
    names: &[(&str, egui::Color32)],
) {
    let font = egui::TextStyle::Small.resolve(ui.style());
    let painter = ui.painter().with_clip_rect(plot_rect);
    let mut job = egui::text::LayoutJob::default();
    let strong = ui.visuals().strong_text_color();
    job.append(title, 0.0, egui::TextFormat::simple(font.clone(), strong));
    for (name, colour) in names {
        job.append(name, 8.0, egui::TextFormat::simple(font.clone(), *colour));
    }
    let galley = painter.layout_job(job);
    let at = plot_rect.left_top() + egui::vec2(4.0, 2.0);
    let backdrop = egui::Rect::from_min_size(at, galley.size()).expand(2.0);
    painter.rect_filled(backdrop, 2.0, ui.visuals().panel_fill.gamma_multiply(0.85));
    painter.galley(at, galley, strong);
}

/// The lowest a plot is drawn in a tall window (points): room for several labelled ticks of
/// 12-point text.
pub const MIN_PLOT_HEIGHT: f32 = 90.0;

/// The lowest a plot is drawn in a short window (points): three labelled ticks of 12-point
/// text. Four plots at [`MIN_PLOT_HEIGHT`] would take over half of a 768-point laptop screen
/// and leave the 3D view and the point cloud a strip.
pub const COMPACT_PLOT_HEIGHT: f32 = 60.0;

/// The lowest a plot is drawn in this window: a tenth of the window's height, between
/// [`COMPACT_PLOT_HEIGHT`] and [`MIN_PLOT_HEIGHT`].
pub fn min_plot_height(ctx: &egui::Context) -> f32 {
    (0.1 * ctx.content_rect().height()).clamp(COMPACT_PLOT_HEIGHT, MIN_PLOT_HEIGHT)
}

/// The sensors the recording has, each with its unit.
fn present_channels(recording: &LoadedRecording) -> Vec<(&'static Channel, &'static str)> {
    CHANNELS
        .iter()
        .zip(channel_units(recording))
        .filter(|(c, _)| {
            recording
                .samples()
                .iter()
                .take(10_000)
                .any(|s| (c.read)(s).is_some())
        })
        .collect()
}

/// How many signal plots [`ui`] draws for the recording (one per sensor it has).
pub fn plot_count(recording: &LoadedRecording) -> usize {
    present_channels(recording).len()
}

/// Draw the three plots for the window of `window_secs` around `time_secs`.
pub fn ui(
    ui: &mut egui::Ui,
    recording: &LoadedRecording,
    time_secs: f64,
    window_secs: f64,
    grid: bool,
    actions: &mut Vec<Action>,
) {
    let present = present_channels(recording);
    if present.is_empty() {
        ui.weak("This recording has no signals to plot.");
        return;
    }
    let mut axis = TimeAxis::signals(ui.ctx(), time_secs, window_secs, recording.duration_secs);
    let (t0, t1) = axis.range();
    let spacing = ui.spacing().item_spacing.y;
    // The plots share the height; the last also has the time axis and its label. The sum must
    // stay below the panel's height, or a resizable panel grows frame after frame.
    let axis_height = 2.0 * ui.text_style_height(&egui::TextStyle::Small) + 6.0;
    let count = present.len();
    let height = ((ui.available_height() - axis_height - 4.0) / count as f32 - spacing)
        .max(min_plot_height(ui.ctx()));
    // A min/max pair per 10 pixel columns (per 20 on a software rasteriser, where each line
    // segment's triangles have a fixed cost: the nine lines are then ~2,300 triangles instead of
    // ~4,600; BENCHMARKS.md "Where a frame goes on software WebGL").
    let columns = if crate::render::software_rasteriser() {
        20
    } else {
        10
    };
    let buckets = (ui.available_width() as usize / columns).clamp(40, 1000);
    for (row, (channel, unit)) in present.into_iter().enumerate() {
        let last = row + 1 == count;
        let series: [Vec<[f64; 2]>; 3] = std::array::from_fn(|k| {
            decimate(
                recording.samples(),
                recording.start_secs,
                (t0, t1),
                buckets,
                |s| (channel.read)(s).map(|v| v[k]),
            )
        });
        let (mut lo, mut hi) = series
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        // Room above the data for the painted title.
        let margin = ((hi - lo) * 0.08).max(1e-3);
        let top = hi + (hi - lo).max(1e-3) * 0.25;
        let mut plot = axis
            .plot(channel.title, unit)
            .height(if last { height + axis_height } else { height })
            .show_axes([last, true])
            .show_grid(grid);
        if last {
            plot = plot.x_axis_label(TIME_AXIS_LABEL);
        }
        let response = plot.show(ui, |plot_ui| {
            plot_ui.set_plot_bounds_y((lo - margin)..=top);
            for (k, points) in series.into_iter().enumerate() {
                plot_ui.line(line(["x", "y", "z"][k], points, AXIS_COLORS[k]));
            }
            axis.bounds(plot_ui);
        });
        let names = [
            ("x", AXIS_COLORS[0]),
            ("y", AXIS_COLORS[1]),
            ("z", AXIS_COLORS[2]),
        ];
        let title = format!("{} ({unit})", channel.title);
        paint_title(ui, response.response.rect, &title, &names);
        if let Some(x) = axis.after(ui.ctx(), &response) {
            actions.push(Action::Seek(x));
        }
    }
}

/// The points of one signal in the playback-time window `(t0, t1)` (seconds from
/// `start_secs`), at most about `2 * buckets` of them: all points if few, otherwise the minimum
/// and maximum of each of `buckets` runs of samples, in time order. Samples where `value` is
/// `None` are skipped. One sample either side of the window is included so lines reach the edges.
pub fn decimate(
    samples: &[ImuSample],
    start_secs: f64,
    (t0, t1): (f64, f64),
    buckets: usize,
    value: impl Fn(&ImuSample) -> Option<f64>,
) -> Vec<[f64; 2]> {
    let i0 = samples
        .partition_point(|s| s.time_secs - start_secs < t0)
        .saturating_sub(1);
    let i1 = (samples.partition_point(|s| s.time_secs - start_secs <= t1) + 1).min(samples.len());
    if i0 >= i1 {
        return Vec::new();
    }
    let slice = &samples[i0..i1];
    let point = |s: &ImuSample| value(s).map(|v| [s.time_secs - start_secs, v]);
    let buckets = buckets.max(1);
    if slice.len() <= 2 * buckets {
        return slice.iter().filter_map(point).collect();
    }
    let per_bucket = slice.len().div_ceil(buckets);
    // Zoomed far out on a long recording: every `stride`-th sample, at most 256 a bucket, so a
    // frame's work stays bounded (a spike of a sample or two may then show only zoomed in).
    let stride = (per_bucket / 256).max(1);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in slice.chunks(per_bucket) {
        let mut bucket = MinMax::default();
        chunk
            .iter()
            .step_by(stride)
            .filter_map(point)
            .for_each(|p| bucket.add(p));
        bucket.emit(&mut out);
    }
    out
}

/// The minimum and the maximum of a run of `[time, value]` points (the first of equal values
/// wins), emitted in time order: the decimation step of every plot, which keeps the extremes a
/// line through all the points would show.
#[derive(Clone, Copy, Debug, Default)]
pub struct MinMax {
    min: Option<[f64; 2]>,
    max: Option<[f64; 2]>,
}

impl MinMax {
    /// Take one point into the run (a NaN value is never an extreme).
    pub fn add(&mut self, p: [f64; 2]) {
        if p[1].is_nan() {
            return;
        }
        if self.min.is_none_or(|m| p[1] < m[1]) {
            self.min = Some(p);
        }
        if self.max.is_none_or(|m| p[1] > m[1]) {
            self.max = Some(p);
        }
    }

    /// Append the run's extremes to `out`, earlier first; one point when they coincide in time,
    /// none for an empty run.
    pub fn emit(self, out: &mut Vec<[f64; 2]>) {
        match (self.min, self.max) {
            (Some(a), Some(b)) if b[0] > a[0] => out.extend([a, b]),
            (Some(a), Some(b)) if a[0] > b[0] => out.extend([b, a]),
            (Some(a), _) | (None, Some(a)) => out.push(a),
            (None, None) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn hover_away_from_the_lines_gives_the_time_alone() {
        use egui_plot::PlotPoint;
        let away = super::hover_text(
            &super::HoverPosition::Elsewhere {
                position: PlotPoint::new(11.456, 0.671),
            },
            "°",
        );
        assert_eq!(away, "t = 11.46 s");
        let near = super::hover_text(
            &super::HoverPosition::NearDataPoint {
                plot_name: "imulab",
                position: PlotPoint::new(11.456, 0.35),
                index: 0,
            },
            "°",
        );
        assert_eq!(near, "imulab: 0.350 °\nt = 11.46 s");
    }

    use super::decimate;
    use imulab_core::formats::ImuSample;
    use nalgebra::Vector3;

    fn samples(n: usize, rate_hz: f64) -> Vec<ImuSample> {
        (0..n)
            .map(|i| {
                let t = i as f64 / rate_hz;
                ImuSample {
                    time_secs: 100.0 + t,
                    gyro_rad_per_s: Some(Vector3::new((t * 7.0).sin(), 0.0, 0.0)),
                    accel_m_per_s2: None,
                    mag_ut: None,
                }
            })
            .collect()
    }

    #[test]
    fn few_points_are_kept_and_window_is_respected() {
        let s = samples(1000, 100.0);
        let pts = decimate(&s, 100.0, (2.0, 3.0), 500, |s| {
            s.gyro_rad_per_s.map(|g| g.x)
        });
        // 101 samples inside [2, 3] plus one either side.
        assert_eq!(pts.len(), 103);
        assert!((pts[0][0] - 1.99).abs() < 1e-9);
        assert!((pts[102][0] - 3.01).abs() < 1e-9);
    }

    #[test]
    fn many_points_keep_extremes_and_are_bounded() {
        let mut s = samples(100_000, 1000.0);
        s[54_321].gyro_rad_per_s = Some(Vector3::new(50.0, 0.0, 0.0));
        let pts = decimate(&s, 100.0, (0.0, 100.0), 300, |s| {
            s.gyro_rad_per_s.map(|g| g.x)
        });
        assert!(pts.len() <= 600, "{}", pts.len());
        let peak = pts.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        assert!((peak - 50.0).abs() < 1e-12);
        assert!(pts.windows(2).all(|w| w[0][0] <= w[1][0]), "time order");
    }

    #[test]
    fn the_time_axis_labels_ticks_a_labels_width_apart_and_none_at_the_sides() {
        // The labelled ticks of a window `secs` long on a plot `points` wide: those at the
        // largest step (egui_plot labels those far enough apart).
        let labelled = |bounds: (f64, f64), points: f64| -> Vec<f64> {
            let marks = super::time_ticks(egui_plot::GridInput {
                bounds,
                base_step_size: (bounds.1 - bounds.0) / points * f64::from(super::TICK_SPACING),
            });
            let step = marks.iter().map(|m| m.step_size).fold(0.0, f64::max);
            let px = step * points / (bounds.1 - bounds.0);
            assert!(
                px >= f64::from(super::TIME_LABEL_SPACING) - 1e-6,
                "{step} s is {px} points"
            );
            marks
                .iter()
                .filter(|m| (m.step_size - step).abs() < 1e-12 * step)
                .map(|m| m.value)
                .collect()
        };
        // A phone's ten seconds, 290 points: every two seconds, not at the sides.
        assert_eq!(labelled((0.0, 10.0), 290.0), [2.0, 4.0, 6.0, 8.0]);
        // A laptop's, 1,300 points: whole seconds (not every half second at 48 points).
        assert_eq!(
            labelled((15.0, 25.0), 1300.0),
            [16.0, 17.0, 18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0]
        );
        // Grid lines between them.
        let all = super::time_ticks(egui_plot::GridInput {
            bounds: (0.0, 10.0),
            base_step_size: 10.0 / 290.0 * 18.0,
        });
        assert!(all.len() > 6, "{all:?}");
    }

    #[test]
    fn value_ticks_are_1_2_5_steps_with_the_decimals_they_need() {
        let ticks = super::ticks_1_2_5(egui_plot::GridInput {
            bounds: (-0.07, 1.2),
            base_step_size: 0.3,
        });
        let values: Vec<String> = ticks
            .iter()
            .map(|m| super::tick_text(m.value, m.step_size))
            .collect();
        assert_eq!(values, ["0.0", "0.5", "1.0"]);
        assert_eq!(super::tick_text(-1e-17, 20.0), "0");
        assert_eq!(super::tick_text(40.0, 20.0), "40");
    }

    #[test]
    fn missing_values_are_skipped() {
        let s = samples(100, 100.0);
        let pts = decimate(&s, 100.0, (0.0, 1.0), 10, |s| s.mag_ut.map(|m| m.x));
        assert!(pts.is_empty());
    }
}
