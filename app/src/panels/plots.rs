//! Time-series plots of the raw signals (gyro, accel, mag) around the playback position.
//!
//! Only the visible window is drawn, decimated to at most one point per five pixel columns
//! (a min/max pair per ten columns, so peaks survive), in 1-point lines (egui's cheapest
//! stroke): each line segment is several triangles,
//! and on a software rasteriser the triangle count of three plots of three lines is a large
//! part of a frame; a vertical line marks the playback position and a click
//! seeks there.

use egui_plot::{Line, Plot, PlotPoints, VLine};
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

/// One plotted sensor: title, unit and how to read it from a sample in display units.
struct Channel {
    title: &'static str,
    unit: &'static str,
    read: fn(&ImuSample) -> Option<Vector3<f64>>,
}

const CHANNELS: [Channel; 3] = [
    Channel {
        title: "Gyroscope",
        unit: "deg/s",
        read: |s| s.gyro_rad_per_s.map(|v| v.map(f64::to_degrees)),
    },
    Channel {
        title: "Accelerometer",
        unit: "g",
        read: |s| {
            s.accel_m_per_s2
                .map(|v| v / imulab_core::STANDARD_GRAVITY_M_PER_S2)
        },
    },
    Channel {
        title: "Magnetometer",
        unit: "µT",
        read: |s| s.mag_ut,
    },
];

/// Draw the three plots for the window of `window_secs` around `time_secs`.
pub fn ui(
    ui: &mut egui::Ui,
    recording: &LoadedRecording,
    time_secs: f64,
    window_secs: f64,
    grid: bool,
    actions: &mut Vec<Action>,
) {
    let window_secs = window_secs.clamp(0.1, recording.duration_secs.max(0.1));
    let mut t0 = time_secs - 0.5 * window_secs;
    if t0 < 0.0 {
        t0 = 0.0;
    }
    let t1 = t0 + window_secs;
    let present: Vec<&Channel> = CHANNELS
        .iter()
        .filter(|c| {
            recording
                .samples()
                .iter()
                .take(10_000)
                .any(|s| (c.read)(s).is_some())
        })
        .collect();
    if present.is_empty() {
        ui.weak("This recording has no signals to plot.");
        return;
    }
    let spacing = ui.spacing().item_spacing.y;
    // Each row: a header line, then the plot; the last plot also has the time axis. The sum
    // must stay below the panel's height, or a resizable panel grows frame after frame.
    let header_height = ui.spacing().interact_size.y + spacing;
    let count = present.len();
    let height =
        ((ui.available_height() - 12.0 - 4.0) / count as f32 - header_height - spacing).max(30.0);
    // A min/max pair per 10 pixel columns (per 20 on a software rasteriser, where each line
    // segment's triangles have a fixed cost: the nine lines are then ~2,300 triangles instead of
    // ~4,600, ~3 ms of a SwiftShader frame at 1280×800).
    let columns = if crate::render::software_rasteriser() {
        20
    } else {
        10
    };
    let buckets = (ui.available_width() as usize / columns).clamp(40, 1000);
    let link = egui::Id::unique("signal_plots");
    for (row, channel) in present.into_iter().enumerate() {
        let last = row + 1 == count;
        ui.horizontal(|ui| {
            ui.set_height(ui.spacing().interact_size.y);
            ui.label(egui::RichText::new(channel.title).small().strong());
            ui.label(egui::RichText::new(channel.unit).small().weak());
            for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
                ui.label(
                    egui::RichText::new(name)
                        .small()
                        .strong()
                        .color(AXIS_COLORS[axis]),
                );
            }
        });
        let series: [Vec<[f64; 2]>; 3] = std::array::from_fn(|axis| {
            decimate(
                recording.samples(),
                recording.start_secs,
                (t0, t1),
                buckets,
                |s| (channel.read)(s).map(|v| v[axis]),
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
        let margin = ((hi - lo) * 0.08).max(1e-3);
        let response = Plot::new(channel.title)
            .height(if last { height + 12.0 } else { height })
            .show_axes([last, true])
            .link_cursor(link, [true, false])
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .y_axis_min_width(44.0)
            // The panel is filled already: a second fill under each plot only costs fill rate.
            .show_background(false)
            .show_grid(grid)
            // Grid lines at least 16 points apart (egui_plot's default is 8).
            .grid_spacing(16.0..=300.0)
            .show(ui, |plot_ui| {
                plot_ui.set_plot_bounds_x(t0..=t1);
                plot_ui.set_plot_bounds_y((lo - margin)..=(hi + margin));
                for (axis, points) in series.into_iter().enumerate() {
                    let name = ["x", "y", "z"][axis];
                    plot_ui.line(
                        Line::new(name, PlotPoints::new(points))
                            .color(AXIS_COLORS[axis])
                            .width(1.0),
                    );
                }
                plot_ui.vline(
                    VLine::new("now", time_secs)
                        .color(egui::Color32::from_rgb(250, 200, 60))
                        .width(1.5),
                );
                let clicked = plot_ui.response().clicked();
                clicked
                    .then(|| plot_ui.pointer_coordinate())
                    .flatten()
                    .map(|p| p.x)
            });
        if let Some(x) = response.inner {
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
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in slice.chunks(per_bucket) {
        let mut bucket = MinMax::default();
        chunk.iter().filter_map(point).for_each(|p| bucket.add(p));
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
    fn missing_values_are_skipped() {
        let s = samples(100, 100.0);
        let pts = decimate(&s, 100.0, (0.0, 1.0), 10, |s| s.mag_ut.map(|m| m.x));
        assert!(pts.is_empty());
    }
}
