//! The coverage map of `MotionCal`'s 100 equal-area regions, progress toward its Send Cal
//! thresholds, and which way to turn the device next.
//!
//! The map is a cylindrical equal-area projection of the calibrated field direction in the body
//! frame: longitude `atan2(y, x) + π` across (as `MotionCal`'s `sphere_region` counts it),
//! `sin(latitude)` (`z` up) down, with the two polar caps stretched a little so they can be
//! seen.

use imulab_core::calibration::{Coverage, SEND_CAL_ENABLE, SendCalThresholds, sphere_region};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::PI;
use std::fmt::Write as _;

use super::numbers::{Figures, fit_error_text, fmt_percent};
use crate::render::Overlay;

/// Latitudes (radians) of `MotionCal`'s region band edges.
const CAP_LATITUDE_RAD: f64 = 1.370_46;
const TEMPERATE_LATITUDE_RAD: f64 = 0.747_76;

/// A region's band: latitude range (radians, south to north) and number of sectors.
fn band(region: usize) -> (f64, f64, usize, usize) {
    // (lat_lo, lat_hi, sectors, first region)
    match region {
        0 => (CAP_LATITUDE_RAD, PI / 2.0, 1, 0),
        1..=15 => (TEMPERATE_LATITUDE_RAD, CAP_LATITUDE_RAD, 15, 1),
        16..=49 => (0.0, TEMPERATE_LATITUDE_RAD, 34, 16),
        50..=83 => (-TEMPERATE_LATITUDE_RAD, 0.0, 34, 50),
        84..=98 => (-CAP_LATITUDE_RAD, -TEMPERATE_LATITUDE_RAD, 15, 84),
        _ => (-PI / 2.0, -CAP_LATITUDE_RAD, 1, 99),
    }
}

/// Centre direction (unit vector) of region `region` in the body frame (the inverse of
/// `sphere_region`: longitude `atan2(y, x) + π`).
pub fn region_centre(region: usize) -> Vector3<f64> {
    let (lo, hi, sectors, first) = band(region);
    let lat = if sectors == 1 {
        if hi > 0.0 { PI / 2.0 } else { -PI / 2.0 }
    } else {
        f64::midpoint(lo, hi)
    };
    let k = region.saturating_sub(first) as f64;
    let lon = (k + 0.5) * 2.0 * PI / sectors as f64;
    let az = lon - PI;
    Vector3::new(lat.cos() * az.cos(), lat.cos() * az.sin(), lat.sin())
}

/// Vertical map position (0 top … 1 bottom) of `sin(latitude)`: equal-area inside each band,
/// the caps stretched from 2 % to 5 % of the height.
fn map_y(s: f64) -> f64 {
    let s_cap = CAP_LATITUDE_RAD.sin();
    let s_temp = TEMPERATE_LATITUDE_RAD.sin();
    // Knots on the northern half: (sin lat, distance from the top as a fraction of half).
    let knots = [(1.0, 0.0), (s_cap, 0.1), (s_temp, 0.38), (0.0, 1.0)];
    let a = s.abs().min(1.0);
    let mut half = 1.0;
    for w in knots.windows(2) {
        if let [(s0, y0), (s1, y1)] = *w
            && a <= s0
            && a >= s1
        {
            half = y0 + (s0 - a) / (s0 - s1) * (y1 - y0);
            break;
        }
    }
    if s >= 0.0 {
        half / 2.0
    } else {
        1.0 - half / 2.0
    }
}

/// The inverse of [`map_y`].
fn map_y_inverse(y: f64) -> f64 {
    let s_cap = CAP_LATITUDE_RAD.sin();
    let s_temp = TEMPERATE_LATITUDE_RAD.sin();
    let knots = [(1.0, 0.0), (s_cap, 0.1), (s_temp, 0.38), (0.0, 1.0)];
    let (half, sign) = if y <= 0.5 {
        (y * 2.0, 1.0)
    } else {
        ((1.0 - y) * 2.0, -1.0)
    };
    let half = half.clamp(0.0, 1.0);
    for w in knots.windows(2) {
        if let [(s0, y0), (s1, y1)] = *w
            && half >= y0
            && half <= y1
        {
            return sign * (s0 + (half - y0) / (y1 - y0) * (s1 - s0));
        }
    }
    0.0
}

/// The body-frame unit direction under map position (`fx`, `fy` in 0..1).
fn direction_at(fx: f64, fy: f64) -> Vector3<f64> {
    let s = map_y_inverse(fy);
    let c = (1.0 - s * s).max(0.0).sqrt();
    let az = fx.clamp(0.0, 1.0) * 2.0 * PI - PI;
    Vector3::new(c * az.cos(), c * az.sin(), s)
}

/// Map position (0..1, 0..1) of a direction.
fn map_pos(v: &Vector3<f64>) -> Option<(f64, f64)> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let u = v / n;
    let lon = u.y.atan2(u.x) + PI;
    Some((lon / (2.0 * PI), map_y(u.z)))
}

/// A region's cell colour by its count (`MotionCal` counts 0, 1 and 2 readings as gaps of
/// 1, 0.2 and 0.01).
fn cell_color(count: u32) -> egui::Color32 {
    match count {
        0 => egui::Color32::from_rgb(110, 35, 40),
        1 => egui::Color32::from_rgb(200, 110, 40),
        2 => egui::Color32::from_rgb(210, 190, 60),
        c => {
            let t = (f64::from(c.min(30)) / 30.0) as f32;
            let lerp = |a: f32, b: f32| (a + (b - a) * t) as u8;
            egui::Color32::from_rgb(lerp(60.0, 40.0), lerp(150.0, 220.0), lerp(70.0, 110.0))
        }
    }
}

/// Draw the map of `coverage`'s region counts, with `now` (the current calibrated field
/// direction, body frame) as a white dot and `target` (the region to reach next) ringed.
pub fn map_ui(
    ui: &mut egui::Ui,
    coverage: &Coverage,
    now: Option<Vector3<f64>>,
    target: Option<usize>,
) {
    let width = ui.available_width().clamp(160.0, 420.0);
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(width, width * 0.45), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(25));
    let to_screen = |fx: f64, fy: f64| {
        egui::pos2(
            rect.left() + (fx as f32) * rect.width(),
            rect.top() + (fy as f32) * rect.height(),
        )
    };
    for region in 0..100 {
        let (lo, hi, sectors, first) = band(region);
        let k = region.saturating_sub(first) as f64;
        let (x0, x1) = (k / sectors as f64, (k + 1.0) / sectors as f64);
        let (y0, y1) = (map_y(hi.sin()), map_y(lo.sin()));
        let cell = egui::Rect::from_min_max(to_screen(x0, y0), to_screen(x1, y1)).shrink(0.5);
        let count = coverage.region_counts.get(region).copied().unwrap_or(0);
        painter.rect_filled(cell, 0.0, cell_color(count));
        if target == Some(region) {
            painter.rect_stroke(
                cell.expand(1.5),
                1.0,
                egui::Stroke::new(2.0, egui::Color32::WHITE),
                egui::StrokeKind::Outside,
            );
        }
    }
    if let Some((fx, fy)) = now.as_ref().and_then(map_pos) {
        let p = to_screen(fx, fy);
        painter.circle_filled(p, 4.0, egui::Color32::WHITE);
        painter.circle_stroke(p, 4.0, egui::Stroke::new(1.0, egui::Color32::BLACK));
    }
    let font = egui::FontId::proportional(10.0);
    let weak = egui::Color32::from_gray(200);
    for (fx, text) in [
        (0.0, "−x"),
        (0.25, "−y"),
        (0.5, "+x"),
        (0.75, "+y"),
        (1.0, "−x"),
    ] {
        let align = if fx <= 0.0 {
            egui::Align2::LEFT_BOTTOM
        } else if fx >= 1.0 {
            egui::Align2::RIGHT_BOTTOM
        } else {
            egui::Align2::CENTER_BOTTOM
        };
        painter.text(to_screen(fx, 0.5), align, text, font.clone(), weak);
    }
    painter.text(
        rect.center_top() + egui::vec2(0.0, 1.0),
        egui::Align2::CENTER_TOP,
        "+z",
        font.clone(),
        egui::Color32::BLACK,
    );
    painter.text(
        rect.center_bottom() - egui::vec2(0.0, 1.0),
        egui::Align2::CENTER_BOTTOM,
        "−z",
        font,
        egui::Color32::BLACK,
    );
    if let Some(pos) = response.hover_pos() {
        let fx = f64::from((pos.x - rect.left()) / rect.width());
        let fy = f64::from((pos.y - rect.top()) / rect.height());
        let region = sphere_region(&direction_at(fx, fy));
        let count = coverage.region_counts.get(region).copied().unwrap_or(0);
        response.on_hover_text(format!(
            "region {region}: {count} reading{}",
            if count == 1 { "" } else { "s" }
        ));
    }
}

/// One metric against its Send Cal limit.
pub struct Metric {
    /// Name.
    pub name: &'static str,
    /// Value, percent.
    pub value_percent: f64,
    /// Limit, percent (below is good).
    pub limit_percent: f64,
}

/// The four Send Cal metrics of a fit's figures.
pub fn metrics(figures: &Figures) -> [Metric; 4] {
    let t: SendCalThresholds = SEND_CAL_ENABLE;
    let c = &figures.coverage;
    [
        Metric {
            name: "gaps",
            value_percent: c.gaps_percent,
            limit_percent: t.gaps_percent,
        },
        Metric {
            name: "variance",
            value_percent: c.variance_percent,
            limit_percent: t.variance_percent,
        },
        Metric {
            name: "wobble",
            value_percent: c.wobble_percent,
            limit_percent: t.wobble_percent,
        },
        Metric {
            name: "fit error",
            value_percent: figures.fit_error_percent,
            limit_percent: t.fit_error_percent,
        },
    ]
}

/// Green below the limit, amber within twice it, red beyond.
pub fn metric_color(value: f64, limit: f64) -> egui::Color32 {
    if value.is_finite() && value < limit {
        egui::Color32::from_rgb(90, 200, 110)
    } else if value.is_finite() && value < 2.0 * limit {
        egui::Color32::from_rgb(230, 170, 60)
    } else {
        egui::Color32::from_rgb(230, 80, 70)
    }
}

/// Text of a metric row, e.g. `"gaps 12.3 % (< 15 %)"`: each metric through the one formatter
/// of its figure (the same text as everywhere else).
pub fn metric_text(m: &Metric) -> String {
    let value = if m.name == "fit error" {
        fit_error_text(m.value_percent)
    } else {
        format!("{} {}", m.name, fmt_percent(m.value_percent))
    };
    format!("{value} (< {} %)", m.limit_percent)
}

/// The Send Cal verdict, from the same figures as the bars above it.
pub fn send_cal_verdict(figures: &Figures) -> &'static str {
    if figures.send_cal_ready {
        SEND_CAL_READY_TEXT
    } else {
        SEND_CAL_NOT_READY_TEXT
    }
}

/// The verdict when all four metrics are below their limits.
pub const SEND_CAL_READY_TEXT: &str =
    "MotionCal would enable Send Cal: all four below their limits.";
/// The verdict otherwise.
pub const SEND_CAL_NOT_READY_TEXT: &str =
    "Not yet at MotionCal's Send Cal thresholds (every bar must be green).";

/// Progress bars of the four metrics and whether Send Cal would be enabled.
pub fn thresholds_ui(ui: &mut egui::Ui, figures: &Figures) {
    for m in metrics(figures) {
        let fill = if m.value_percent.is_finite() && m.value_percent > 0.0 {
            (m.limit_percent / m.value_percent).min(1.0)
        } else if m.value_percent == 0.0 {
            1.0
        } else {
            0.0
        };
        let bar = egui::ProgressBar::new(fill as f32)
            .fill(metric_color(m.value_percent, m.limit_percent))
            .text(metric_text(&m));
        ui.add(bar);
    }
    let color = if figures.send_cal_ready {
        metric_color(0.0, 1.0)
    } else {
        metric_color(f64::NAN, 1.0)
    };
    ui.colored_label(color, send_cal_verdict(figures));
}

/// What the user should do next.
pub struct Guidance {
    /// Regions with fewer than 3 readings (what `MotionCal` counts as gaps).
    pub sparse_regions: Vec<usize>,
    /// The sparse region nearest to the current field direction.
    pub target_region: Option<usize>,
    /// Rotation from the current field direction to the target's, radians.
    pub angle_rad: f64,
    /// The target direction in the body frame (unit).
    pub target_body: Option<Vector3<f64>>,
    /// Mean direction of the sparse regions, weighted by their gap weight (unit; `None` when
    /// they surround the sphere evenly or there are none).
    pub missing_mostly: Option<Vector3<f64>>,
}

/// Where to go next, from the region counts and the current calibrated field direction
/// (body frame).
pub fn guidance(coverage: &Coverage, now: Option<Vector3<f64>>) -> Guidance {
    let sparse_regions: Vec<usize> = (0..100)
        .filter(|&r| coverage.region_counts.get(r).copied().unwrap_or(0) < 3)
        .collect();
    let now_unit = now.and_then(|v| v.try_normalize(1e-12));
    let target_region = match now_unit {
        Some(u) => sparse_regions.iter().copied().max_by(|&a, &b| {
            region_centre(a)
                .dot(&u)
                .total_cmp(&region_centre(b).dot(&u))
        }),
        None => sparse_regions.first().copied(),
    };
    let target_body = target_region.map(region_centre);
    let angle_rad = match (now_unit, target_body) {
        (Some(u), Some(t)) => u.dot(&t).clamp(-1.0, 1.0).acos(),
        _ => f64::NAN,
    };
    let mut sum = Vector3::zeros();
    let mut weight = 0.0;
    for &r in &sparse_regions {
        let w = match coverage.region_counts.get(r).copied().unwrap_or(0) {
            0 => 1.0,
            1 => 0.2,
            _ => 0.01,
        };
        sum += region_centre(r) * w;
        weight += w;
    }
    let missing_mostly = if weight > 0.0 && (sum / weight).norm() > 0.3 {
        sum.try_normalize(1e-12)
    } else {
        None
    };
    Guidance {
        sparse_regions,
        target_region,
        angle_rad,
        target_body,
        missing_mostly,
    }
}

/// A body-frame direction in words, e.g. `"+x, slightly −z"`.
pub fn direction_words(v: &Vector3<f64>) -> String {
    let names = [("x", v.x), ("y", v.y), ("z", v.z)];
    let mut parts: Vec<(f64, String)> = names
        .iter()
        .filter(|(_, c)| c.abs() > 0.25)
        .map(|(n, c)| {
            let sign = if *c >= 0.0 { "+" } else { "−" };
            (c.abs(), format!("{sign}{n}"))
        })
        .collect();
    parts.sort_by(|a, b| b.0.total_cmp(&a.0));
    if parts.is_empty() {
        return "?".to_owned();
    }
    parts
        .into_iter()
        .map(|(_, s)| s)
        .collect::<Vec<_>>()
        .join(" / ")
}

/// What the guidance may ask of the user, from what the data and the source can do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Turning {
    /// The device's orientation is known (an accelerometer): say how to turn it, with the
    /// device view.
    WithPose,
    /// Magnetometer only: no orientation, so the regions in words and on the map only.
    MagOnly,
    /// The simulated device: it turns by itself.
    Simulator,
}

/// The guidance in words (`figures`: the fit's figures, for the gap verdict).
pub fn guidance_text(g: &Guidance, figures: &Figures, turning: Turning) -> String {
    if g.sparse_regions.is_empty() {
        return "Every region has at least 3 readings: coverage is complete.".to_owned();
    }
    let empty = figures.empty_regions();
    let thin = figures.thin_regions();
    let where_ = match g.missing_mostly {
        Some(d) => format!("mostly toward {}", direction_words(&d)),
        None => "spread over several directions (see the map)".to_owned(),
    };
    let limit = SEND_CAL_ENABLE.gaps_percent;
    let mut text = if figures.coverage.gaps_percent < limit {
        format!(
            "The gaps are below MotionCal's {limit} % limit. Still {empty} of the 100 regions \
             have no reading and {thin} only one or two ({where_}); filling them steadies the \
             fit but is not needed for Send Cal."
        )
    } else {
        format!("{empty} of the 100 regions have no reading and {thin} only one or two, {where_}.")
    };
    match turning {
        Turning::Simulator => text.push_str(
            " The simulated device turns by itself: the map fills as it moves; take a new \
             snapshot to fit the newer samples.",
        ),
        Turning::MagOnly => text.push_str(
            " The field must still be seen from the dark cells' directions in the sensor's own \
             frame: turn the sensor slowly through the orientations it has not been in (this \
             recording has no accelerometer, so no device pose is shown).",
        ),
        Turning::WithPose => {
            if let Some(t) = g.target_body {
                let _ = write!(
                    text,
                    " Next: turn the device so that its {} side points along the earth's field \
                     (north and down){}.",
                    direction_words(&t),
                    if g.angle_rad.is_finite() {
                        format!(", about {:.0}° from now", g.angle_rad.to_degrees())
                    } else {
                        String::new()
                    }
                );
            }
        }
    }
    text
}

/// Arrows for the device view (NED world, board about 1 long): the field direction (blue),
/// the body direction that should be turned onto it (orange), and an arc between them.
pub fn device_overlay(
    earth_from_body: &UnitQuaternion<f64>,
    now_body: Option<Vector3<f64>>,
    target_body: Option<Vector3<f64>>,
) -> Overlay {
    let mut overlay = Overlay::default();
    let (Some(now), Some(target)) = (
        now_body.and_then(|v| v.try_normalize(1e-12)),
        target_body.and_then(|v| v.try_normalize(1e-12)),
    ) else {
        return overlay;
    };
    let field = earth_from_body * now;
    let turn = earth_from_body * target;
    let g = |v: Vector3<f64>| crate::convert::vec_to_glam(&v);
    let blue = egui::Color32::from_rgb(100, 170, 255);
    let orange = egui::Color32::from_rgb(255, 160, 50);
    overlay.push_arrow(glam::Vec3::ZERO, g(field * 1.4), blue);
    overlay.push_label(g(field * 1.55), "field", blue);
    overlay.push_arrow(glam::Vec3::ZERO, g(turn * 1.2), orange);
    overlay.push_label(g(turn * 1.35), "turn onto field", orange);
    // Arc from the orange direction to the blue one at radius 1.2.
    let axis = turn.cross(&field);
    if let Some(axis) = nalgebra::Unit::try_new(axis, 1e-9) {
        let angle = turn.dot(&field).clamp(-1.0, 1.0).acos();
        let steps = 16;
        let mut prev = turn * 1.2;
        for k in 1..=steps {
            let r = UnitQuaternion::from_axis_angle(&axis, angle * f64::from(k) / f64::from(steps));
            let p = r * turn * 1.2;
            if k == steps {
                overlay.push_arrow(g(prev), g(p), orange);
            } else {
                overlay.push_line(g(prev), g(p), orange);
            }
            prev = p;
        }
    }
    overlay
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_centres_fall_in_their_regions() {
        for r in 0..100 {
            assert_eq!(sphere_region(&region_centre(r)), r, "region {r}");
        }
    }

    #[test]
    fn guidance_points_at_the_missing_hemisphere() {
        // Every region above the equator well covered, the south empty.
        let mut counts = [0_u32; 100];
        for (r, c) in counts.iter_mut().enumerate() {
            if region_centre(r).z > 0.0 {
                *c = 10;
            }
        }
        let coverage = Coverage {
            gaps_percent: 50.0,
            variance_percent: 0.0,
            wobble_percent: 0.0,
            region_counts: counts,
            count: 500,
        };
        let g = guidance(&coverage, Some(Vector3::new(1.0, 0.0, 0.1)));
        assert_eq!(g.sparse_regions.len(), 50);
        let m = g.missing_mostly.expect("one-sided");
        assert!(m.z < -0.9, "{m}");
        let t = g.target_body.expect("target");
        assert!(t.z < 0.0 && t.x > 0.5, "nearest empty region to +x: {t}");
        assert!(g.angle_rad < 0.6, "{}", g.angle_rad);
        let figures = Figures {
            model: imulab_core::calibration::FitModel::Ten,
            given: 500,
            excluded: 0,
            samples_used: 500,
            in_colour: 500,
            fit_error_percent: 1.0,
            coverage: coverage.clone(),
            residual_rms: 0.1,
            field_b: 50.0,
            inclination: None,
            send_cal_ready: false,
        };
        let text = guidance_text(&g, &figures, Turning::WithPose);
        assert!(text.contains("mostly toward −z"), "{text}");
        assert!(
            text.contains("50 of the 100 regions have no reading"),
            "{text}"
        );
        assert!(text.contains("turn the device"), "{text}");
        let text = guidance_text(&g, &figures, Turning::MagOnly);
        assert!(
            !text.contains("side points"),
            "no pose without orientation: {text}"
        );
        let text = guidance_text(&g, &figures, Turning::Simulator);
        assert!(text.contains("turns by itself"), "{text}");
        let full = Coverage {
            region_counts: [5; 100],
            ..coverage
        };
        assert!(guidance(&full, None).target_region.is_none());
    }

    #[test]
    fn map_position_round_trips() {
        for r in 0..100 {
            let c = region_centre(r);
            let (fx, fy) = map_pos(&c).expect("finite");
            let back = direction_at(fx, fy);
            assert_eq!(sphere_region(&back), r, "region {r}");
        }
        assert!(map_pos(&Vector3::zeros()).is_none());
    }
}
