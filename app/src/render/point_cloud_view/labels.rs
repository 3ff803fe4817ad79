//! The point-cloud view's 2D layer: axis and radius labels, the title and the colour legend,
//! and the placeholder drawing when there is no GL.

use glam::{Mat4, Vec3};

use super::outline::Outline;
use super::{PointCloudView, PointColorMode, axis_length};
use crate::render::camera::UP_Z_DOWN;
use crate::render::painted::{LABEL_MARGIN, Placer, note_fixed};
use crate::render::{LABEL_HALO_REACH, to_screen};

/// A view lower or narrower than this (points) has no room for the labels anchored in 3D: the
/// sphere fills it, and they would cover the cloud and the header.
const MIN_LABELLED_SIZE: egui::Vec2 = egui::vec2(200.0, 180.0);

/// Clear space seen between a label kept outside the sphere's outline and the lines drawn
/// along that outline (points).
const OUTLINE_CLEARANCE: f32 = 3.0;

/// How far a label kept outside the outline is put from the outline's geometric line
/// (points): the clearance, the label's halo (drawn [`LABEL_HALO_REACH`] beyond its glyphs) and
/// the reach of the lines drawn on the surface (a GL line a pixel wide lights pixels up to a
/// pixel beyond the line it is drawn along).
fn outline_gap(pixels_per_point: f32) -> f32 {
    let line_reach = if pixels_per_point.is_finite() && pixels_per_point > 0.0 {
        1.0 / pixels_per_point
    } else {
        1.0
    };
    OUTLINE_CLEARANCE + LABEL_HALO_REACH + line_reach
}

/// The least space (points) between the sphere's and the reading's labels side by side on a
/// line: more than twice the space between the words in either.
const SIDE_BY_SIDE_GAP: f32 = 8.0;

/// Where the sphere's label goes, in order, from the outline's centre: above, below, then the
/// corners and the sides.
const SPHERE_LABEL_DIRECTIONS: [egui::Vec2; 8] = [
    egui::vec2(0.0, -1.0),
    egui::vec2(0.0, 1.0),
    egui::vec2(-1.0, -1.0),
    egui::vec2(1.0, -1.0),
    egui::vec2(-1.0, 1.0),
    egui::vec2(1.0, 1.0),
    egui::vec2(-1.0, 0.0),
    egui::vec2(1.0, 0.0),
];

/// The step (degrees) by which the reading's label turns round the outline's centre, either
/// way, from the direction of the reading until it finds room: the first place found is
/// about the nearest to the reading.
const READING_LABEL_STEP_DEG: f32 = 10.0;

/// Whether the segment `a`–`b` meets the rectangle `r` (Liang–Barsky: the part of the segment
/// inside each of the rectangle's four half-planes, intersected).
fn segment_meets_rect(a: egui::Pos2, b: egui::Pos2, r: egui::Rect) -> bool {
    let d = b - a;
    let (mut enter, mut leave) = (0.0_f32, 1.0_f32);
    for (p, q) in [
        (-d.x, a.x - r.left()),
        (d.x, r.right() - a.x),
        (-d.y, a.y - r.top()),
        (d.y, r.bottom() - a.y),
    ] {
        if p.abs() < 1e-9 {
            // Parallel to this side: inside its half-plane throughout, or never.
            if q < 0.0 {
                return false;
            }
        } else if p < 0.0 {
            enter = enter.max(q / p);
        } else {
            leave = leave.min(q / p);
        }
        if enter > leave {
            return false;
        }
    }
    true
}

/// Below this distance (points) a label is beside its point and needs no line to it.
const LEADER_MIN_LENGTH: f32 = 8.0;

/// A thin line from the point `from` (the current reading's marker) to its label's rectangle,
/// stopping short of both.
fn leader(painter: &egui::Painter, from: egui::Pos2, label: egui::Rect, colour: egui::Color32) {
    let to = label.expand(2.0).clamp(from);
    let d = to - from;
    let length = d.length();
    if !(length.is_finite() && length > LEADER_MIN_LENGTH) {
        return;
    }
    let dir = d / length;
    painter.line_segment(
        [from + dir * 4.0, to],
        egui::Stroke::new(1.0, colour.gamma_multiply(0.6)),
    );
}

impl PointCloudView {
    /// The view's fixed texts, the header line and the colour legend (top left), taken in
    /// `placer` for the labels after them; returns how far down they reach (the view's top when
    /// the labels are off), where the scene is drawn below.
    pub(super) fn fixed_texts(&self, placer: &mut Placer<'_>, unit: &str) -> f32 {
        let (painter, rect) = (placer.painter(), placer.view());
        if !self.settings.show_labels {
            return rect.top();
        }
        let s = self.stats;
        // Wrapped to the view's width: in a narrow view the centre goes to a second line.
        let header = self.header_text(unit);
        let colour = egui::Color32::from_gray(200);
        let galley = painter.layout(
            header.clone(),
            egui::FontId::proportional(12.0),
            colour,
            (rect.width() - 16.0).max(40.0),
        );
        let at = rect.left_top() + egui::vec2(8.0, 6.0);
        let header_rect = egui::Rect::from_min_size(at, galley.size());
        painter.galley(at, galley, colour);
        note_fixed(painter, rect, &header, header_rect);
        placer.take(header_rect);
        let mut bottom = header_rect.bottom();
        if s.count > 0 {
            let legend_rect = if self.has_scalars {
                self.scalar_legend
                    .as_ref()
                    .map(|(lo, hi)| legend(painter, rect, header_rect.bottom(), lo, hi, 0.1, 0.95))
            } else {
                let (lo, hi, t0, t1) = match self.settings.color_mode {
                    PointColorMode::SampleIndex => ("first", "last", 0.15, 0.95),
                    PointColorMode::RadiusError => ("inside", "outside", 0.05, 0.95),
                    PointColorMode::Uniform => ("", "", 0.0, 0.0),
                };
                (!lo.is_empty())
                    .then(|| legend(painter, rect, header_rect.bottom(), lo, hi, t0, t1))
            };
            if let Some(r) = legend_rect {
                placer.take(r);
                bottom = bottom.max(r.bottom());
            }
        }
        bottom
    }

    /// The labels anchored in 3D (`sphere`'s label: centre, radius and text; the current
    /// reading's norm |m|, the axes) where they are whole inside the view and clear of what
    /// `placer` already holds (the header, the legend, the bottom hint); none in a view too
    /// small to hold them. The sphere's and the reading's labels go outside `outline` (the
    /// sphere's and a fitted ellipsoid's outline on screen), so that they never cover the
    /// sphere the points are read against: the sphere's above it (else below, else at a
    /// corner), the reading's out from the sphere's centre through the reading (else turned
    /// from there a step at a time), joined to its point by a thin line.
    #[expect(
        clippy::too_many_arguments,
        reason = "one frame's projection and its parts"
    )]
    pub(super) fn labels(
        &self,
        placer: &mut Placer<'_>,
        clip_from_world: &Mat4,
        scene: egui::Rect,
        outline: Option<&Outline>,
        highlight: Option<Vec3>,
        sphere: ((Vec3, f32), &str),
        unit: &str,
    ) {
        let rect = placer.view();
        if !self.settings.show_labels {
            return;
        }
        let s = self.stats;
        if rect.width() < MIN_LABELLED_SIZE.x || rect.height() < MIN_LABELLED_SIZE.y {
            return;
        }
        let gap = outline_gap(placer.painter().ctx().pixels_per_point());
        // The axes reach out of the sphere from the sensor's origin (wherever the hard iron
        // puts it): a label goes where it is clear of them if it can, else where it would have.
        let axes: Vec<(egui::Pos2, egui::Pos2)> = if self.settings.show_axes {
            let origin = to_screen(clip_from_world, Vec3::ZERO, scene);
            [Vec3::X, Vec3::Y, Vec3::Z]
                .into_iter()
                .filter_map(|d| {
                    Some((
                        origin?,
                        to_screen(clip_from_world, d * axis_length(s.radius), scene)?,
                    ))
                })
                .collect()
        } else {
            Vec::new()
        };
        let clear_of_axes = |c: &egui::Pos2, extent: egui::Vec2| {
            let r = egui::Rect::from_center_size(*c, extent).expand(gap);
            !axes.iter().any(|(a, b)| segment_meets_rect(*a, *b, r))
        };
        let clear_first = |at: Vec<egui::Pos2>, extent: egui::Vec2| {
            let (clear, crossed): (Vec<_>, Vec<_>) =
                at.into_iter().partition(|c| clear_of_axes(c, extent));
            clear.into_iter().chain(crossed)
        };
        // The sphere's and the reading's labels, which the axes' letters keep as far off as
        // those two keep off each other.
        let mut texts = Vec::new();
        if self.settings.show_sphere && s.count > 0 {
            let ((centre, radius), text) = sphere;
            let (size, colour) = (13.0, egui::Color32::from_gray(210));
            if let Some(outline) = outline {
                let extent = placer.extent(text, size, colour);
                let at = SPHERE_LABEL_DIRECTIONS
                    .iter()
                    .map(|d| outline.outside(*d, extent, gap))
                    .collect();
                if let Some(r) =
                    placer.place_sized(clear_first(at, extent), extent, text, size, colour)
                {
                    // Beside it on the same line, the reading's label keeps further off than
                    // the words in either, so that the two do not read as one.
                    placer.take(r.expand2(egui::vec2(SIDE_BY_SIDE_GAP - LABEL_MARGIN, 0.0)));
                    texts.push(r);
                }
            } else if let Some(p) = to_screen(clip_from_world, centre + UP_Z_DOWN * radius, scene) {
                // No outline to keep clear of (the eye inside the sphere): at its top.
                texts.extend(placer.place(
                    &[p + egui::vec2(0.0, -11.0), p + egui::vec2(0.0, 11.0)],
                    text,
                    size,
                    colour,
                ));
            }
        }
        if let Some(h) = highlight
            && let Some(p) = to_screen(clip_from_world, h, scene)
        {
            let text = format!("|m| = {:.1} {unit}", h.length());
            let (size, colour) = (12.0, egui::Color32::from_rgb(255, 225, 140));
            if let Some(outline) = outline {
                let extent = placer.extent(&text, size, colour);
                let out = p - outline.bounds().center();
                let towards = if out.length() > 1.0 {
                    out.angle()
                } else {
                    std::f32::consts::PI
                };
                // 0, +1, −1, +2, −2, … steps, round to the opposite side.
                let steps = (180.0 / READING_LABEL_STEP_DEG) as i32;
                let at = (0..=2 * steps)
                    .map(|k| if k % 2 == 0 { -k / 2 } else { (k + 1) / 2 })
                    .map(|k| {
                        let turn = (k as f32 * READING_LABEL_STEP_DEG).to_radians();
                        outline.outside(egui::Vec2::angled(towards + turn), extent, gap)
                    })
                    .collect();
                if let Some(r) =
                    placer.place_sized(clear_first(at, extent), extent, &text, size, colour)
                {
                    leader(placer.painter(), p, r, colour);
                    texts.push(r);
                }
            } else {
                // Above the point, else below it (where the sphere's label is above, say).
                texts.extend(placer.place(
                    &[p + egui::vec2(0.0, -16.0), p + egui::vec2(0.0, 16.0)],
                    &text,
                    size,
                    colour,
                ));
            }
        }
        if self.settings.show_axes {
            // Beside those labels an axis's letter keeps the space between them, above or
            // below them the clear space they keep off the sphere, halos apart: placed at the
            // placer's margin, "x" read as part of "|m| = 48.3 µT x".
            for r in texts {
                placer.take(r.expand2(egui::vec2(
                    SIDE_BY_SIDE_GAP - LABEL_MARGIN,
                    OUTLINE_CLEARANCE + 2.0 * LABEL_HALO_REACH - LABEL_MARGIN,
                )));
            }
            let axis_length = axis_length(s.radius);
            for (text, dir, color) in [
                ("x", Vec3::X, egui::Color32::from_rgb(255, 110, 100)),
                ("y", Vec3::Y, egui::Color32::from_rgb(110, 230, 120)),
                ("z", Vec3::Z, egui::Color32::from_rgb(120, 170, 255)),
            ] {
                // At the axis's tip, else a little further out along it, else a line below or
                // above the tip.
                let mut at: Vec<egui::Pos2> = [1.08, 1.2, 1.32]
                    .into_iter()
                    .filter_map(|f| to_screen(clip_from_world, dir * (axis_length * f), scene))
                    .collect();
                if let Some(&tip) = at.first() {
                    at.extend([tip + egui::vec2(0.0, 18.0), tip - egui::vec2(0.0, 18.0)]);
                }
                placer.place(&at, text, 16.0, color);
            }
        }
    }

    /// The header line: how many points (and drawn), and the centre of their bounding box, where
    /// the grey sphere is centred. Said to be the box's: beside a fit (Calibrate) the fitted
    /// centre, the hard iron, differs from it wherever the coverage is uneven.
    fn header_text(&self, unit: &str) -> String {
        let s = self.stats;
        if s.count == 0 {
            return "no magnetometer samples".to_owned();
        }
        let drawn = if self.gl.is_some() && self.drawn < s.count {
            format!(" ({} drawn)", self.drawn)
        } else {
            String::new()
        };
        // The unit after a no-break space: wrapped to a narrow view (Calibrate's two clouds on
        // a tablet), it stays on the line of the number it belongs to.
        format!(
            "{} points{drawn} · box centre ({:.1}, {:.1}, {:.1})\u{a0}{unit}",
            s.count, s.centre.x, s.centre.y, s.centre.z
        )
    }

    /// The cloud drawn without GL (a thinned preview) into `scene`.
    pub(super) fn placeholder(
        &self,
        scene: egui::Rect,
        clip_from_world: &Mat4,
        highlight: Option<Vec3>,
    ) -> Vec<egui::Shape> {
        let n = self.preview.len().max(2) - 1;
        let mut shapes: Vec<egui::Shape> = self
            .preview
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let s = to_screen(clip_from_world, *p, scene)?;
                Some(egui::Shape::circle_filled(
                    s,
                    1.5,
                    turbo(0.15 + 0.8 * i as f32 / n as f32),
                ))
            })
            .collect();
        if let Some(s) = highlight.and_then(|h| to_screen(clip_from_world, h, scene)) {
            shapes.push(egui::Shape::circle_filled(s, 4.0, egui::Color32::WHITE));
        }
        shapes
    }
}

/// A small colour bar under the title (top left; the title ends at `below`) explaining the
/// colour mode; below the title rather than beside it so that the two never overlap in a
/// narrow view. Returns what it covers.
fn legend(
    painter: &egui::Painter,
    rect: egui::Rect,
    below: f32,
    lo: &str,
    hi: &str,
    t0: f32,
    t1: f32,
) -> egui::Rect {
    let bar = egui::Rect::from_min_size(
        egui::pos2(rect.left() + 44.0, below + 7.0),
        egui::vec2(100.0, 8.0),
    );
    let mut mesh = egui::Mesh::default();
    let steps = 16;
    for k in 0..=steps {
        let f = k as f32 / steps as f32;
        let c = turbo(t0 + (t1 - t0) * f);
        let x = bar.left() + bar.width() * f;
        mesh.colored_vertex(egui::pos2(x, bar.top()), c);
        mesh.colored_vertex(egui::pos2(x, bar.bottom()), c);
        if k > 0 {
            let i = 2 * k;
            mesh.add_triangle(i - 2, i - 1, i);
            mesh.add_triangle(i - 1, i + 1, i);
        }
    }
    painter.add(egui::Shape::mesh(mesh));
    let font = egui::FontId::proportional(12.0);
    let color = egui::Color32::from_gray(190);
    let lo_rect = painter.text(
        bar.left_center() + egui::vec2(-4.0, 0.0),
        egui::Align2::RIGHT_CENTER,
        lo,
        font.clone(),
        color,
    );
    let hi_rect = painter.text(
        bar.right_center() + egui::vec2(4.0, 0.0),
        egui::Align2::LEFT_CENTER,
        hi,
        font,
        color,
    );
    note_fixed(painter, rect, lo, lo_rect);
    note_fixed(painter, rect, hi, hi_rect);
    bar.union(lo_rect).union(hi_rect)
}

/// The turbo colour map on the CPU (the same polynomial as the point shader), for the legend
/// and the placeholder.
fn turbo(x: f32) -> egui::Color32 {
    let x = x.clamp(0.0, 1.0);
    let v4 = [1.0, x, x * x, x * x * x];
    let v2 = [x * x * x * x, x * x * x * x * x];
    let dot4 = |k: [f32; 4]| v4.iter().zip(k).map(|(a, b)| a * b).sum::<f32>();
    let dot2 = |k: [f32; 2]| v2[0] * k[0] + v2[1] * k[1];
    let r =
        dot4([0.135_721_38, 4.615_392_6, -42.660_32, 132.131_08]) + dot2([-152.942_39, 59.286_38]);
    let g = dot4([0.091_402_61, 2.194_188_4, 4.842_966_6, -14.185_033])
        + dot2([4.277_298_6, 2.829_566]);
    let b = dot4([0.106_673_3, 12.641_946, -60.582_05, 110.362_77]) + dot2([-89.903_11, 27.348_25]);
    let to8 = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
    egui::Color32::from_rgb(to8(r), to8(g), to8(b))
}

#[cfg(test)]
mod tests {
    use glam::{Mat3, Mat4, Vec3};

    use super::super::{MARKER_RADIUS_PER_CLOUD_RADIUS, axis_length};
    use super::{segment_meets_rect, turbo};
    use crate::render::painted::{PaintedText, drawings_this_pass, this_pass};
    use crate::render::to_screen;
    use crate::render::{GuideSphere, Overlay, PointCloud, PointCloudView};

    /// Whether the line of sight through the screen point `q` of `scene` meets the ellipsoid
    /// `{centre + axes · u : |u| = 1}`: the ray from the near to the far plane, unprojected
    /// through `clip_from_world`, solved against the unit sphere in the ellipsoid's frame.
    fn covers(
        clip_from_world: &Mat4,
        scene: egui::Rect,
        (centre, axes): (Vec3, Mat3),
        q: egui::Pos2,
    ) -> bool {
        let ndc_x = (q.x - scene.left()) / scene.width() * 2.0 - 1.0;
        let ndc_y = 1.0 - (q.y - scene.top()) / scene.height() * 2.0;
        let world_from_clip = clip_from_world.inverse();
        let at = |z: f32| world_from_clip.project_point3(Vec3::new(ndc_x, ndc_y, z));
        let to_unit = axes.inverse();
        let a = to_unit * (at(-1.0) - centre);
        let d = to_unit * (at(1.0) - centre) - a;
        // |a + t·d|² = 1 for some t in [0, 1].
        let (qa, qb, qc) = (d.dot(d), 2.0 * a.dot(d), a.dot(a) - 1.0);
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return false;
        }
        let (t0, t1) = (
            (-qb - disc.sqrt()) / (2.0 * qa),
            (-qb + disc.sqrt()) / (2.0 * qa),
        );
        t1 >= 0.0 && t0 <= 1.0
    }

    /// Points of `rect` one point apart, its edges included.
    fn grid(rect: egui::Rect) -> impl Iterator<Item = egui::Pos2> {
        let nx = rect.width().ceil() as usize;
        let ny = rect.height().ceil() as usize;
        (0..=nx).flat_map(move |i| {
            (0..=ny).map(move |j| {
                egui::pos2(
                    rect.left() + rect.width() * i as f32 / nx.max(1) as f32,
                    rect.top() + rect.height() * j as f32 / ny.max(1) as f32,
                )
            })
        })
    }

    /// A cloud of points on the sphere of `radius` about `centre`.
    fn sphere_cloud(centre: Vec3, radius: f32) -> PointCloud {
        let mut points = Vec::new();
        for i in 0..30 {
            for j in 0..60 {
                let th = (i as f32 + 0.5) / 30.0 * std::f32::consts::PI;
                let ph = j as f32 / 60.0 * std::f32::consts::TAU;
                points.push(
                    centre + radius * Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()),
                );
            }
        }
        let mut cloud = PointCloud::default();
        cloud.set_points(points);
        cloud
    }

    /// The sphere's and the current reading's labels, at every size a cloud view takes (the
    /// Orientation mode's, a phone's Cloud tab, Calibrate's two clouds on a laptop, a tablet
    /// and a desktop), at one and two pixels per point, from several directions, with the
    /// reading anywhere on the sphere or a little off it (as a noisy reading is): each label,
    /// with the halo drawn round its glyphs, stays 3 points clear of the sphere, the fitted
    /// ellipsoid drawn with it and the current reading's marker as they are drawn (a line a
    /// pixel wide lights pixels up to a pixel beyond the surface it is drawn on); it is off the
    /// other label and off the header and legend; and where there is room both are shown.
    #[test]
    fn the_sphere_and_reading_labels_keep_clear_of_the_drawn_sphere_each_other_and_the_header() {
        // The clear space a user sees between a label and the sphere's lines, and how far the
        // label's halo reaches beyond its glyphs (`render::label` draws it a point off them).
        const CLEAR: f32 = 3.0;
        const HALO: f32 = 1.0;
        let centre = Vec3::new(12.0, -8.0, 25.0);
        let radius = 48.66;
        let ellipsoid = (
            centre,
            Mat3::from_cols(
                Vec3::new(51.2, -2.0, 1.5),
                Vec3::new(-2.0, 45.8, -2.4),
                Vec3::new(1.5, -2.4, 49.1),
            ),
        );
        let sizes = [
            (200.0, 180.0),
            (230.0, 420.0),
            (308.0, 386.0),
            (350.0, 370.0),
            (370.0, 280.0),
            (390.0, 430.0),
            (565.0, 267.0),
            (640.0, 480.0),
            (900.0, 700.0),
        ];
        let directions: Vec<Vec3> = (-1..=1)
            .flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| (x, y, z))))
            .filter(|&(x, y, z)| (x, y, z) != (0, 0, 0))
            .map(|(x, y, z)| Vec3::new(x as f32, y as f32, z as f32).normalize())
            .collect();
        let cameras = [
            (225.0_f32, 28.0_f32),
            (0.0, 60.0),
            (100.0, -35.0),
            (300.0, 5.0),
        ];
        let (mut cases, mut both_shown, mut crossed_by_an_axis) = (0, 0, 0);
        for (pixels_per_point, guide) in [(1.0, true), (1.0, false), (2.0, true), (2.0, false)] {
            let ctx = egui::Context::default();
            ctx.set_pixels_per_point(pixels_per_point);
            // A pixel beyond the drawn surface, in points.
            let line_reach = 1.0 / pixels_per_point;
            let mut cloud = sphere_cloud(centre, radius);
            cloud.guide = guide.then(|| GuideSphere {
                centre,
                radius,
                label: "B = 48.66 µT".to_owned(),
            });
            let mut overlay = Overlay::default();
            if guide {
                overlay.push_ellipsoid_wireframe(
                    ellipsoid.0,
                    ellipsoid.1,
                    egui::Color32::YELLOW,
                    8,
                );
            }
            let mut view = PointCloudView::new(None);
            for (w, h) in sizes {
                let size = egui::vec2(w, h);
                let input = || egui::RawInput {
                    screen_rect: Some(egui::Rect::from_min_size(
                        egui::Pos2::ZERO,
                        size + egui::vec2(40.0, 40.0),
                    )),
                    ..Default::default()
                };
                for (azimuth_deg, elevation_deg) in cameras {
                    for (dir, off) in directions
                        .iter()
                        .flat_map(|d| [(d, 1.0), (d, 1.04), (d, 0.97)])
                    {
                        let highlight = centre + *dir * radius * off;
                        // The labels noted and the scene drawn, read in the pass that painted
                        // them.
                        let frame = |view: &mut PointCloudView| {
                            let mut noted = (Vec::new(), Vec::new());
                            let mut out = ctx.run_ui(input(), |ui| {
                                ui.allocate_ui(size, |ui| {
                                    let _ =
                                        view.ui_with_overlay(ui, &cloud, Some(highlight), &overlay);
                                });
                                noted = (this_pass(ui.ctx()), drawings_this_pass(ui.ctx()));
                            });
                            out.textures_delta.clear();
                            noted
                        };
                        frame(&mut view);
                        view.camera.azimuth_rad = azimuth_deg.to_radians();
                        view.camera.elevation_rad = elevation_deg.to_radians();
                        let (texts, drawings) = frame(&mut view);
                        assert!((ctx.pixels_per_point() - pixels_per_point).abs() < 1e-6);
                        let scene = *drawings.first().expect("a scene");
                        let clip_from_world = view.clip_from_world(scene);
                        let context = format!(
                            "{w}×{h} at {pixels_per_point} px/pt, camera {azimuth_deg}°/{elevation_deg}°, reading {dir} × {off}, guide {guide}"
                        );
                        let is_ours = |t: &PaintedText| {
                            t.says.starts_with("B = ")
                                || t.says.starts_with("mean distance")
                                || t.says.starts_with("|m| = ")
                        };
                        let ours: Vec<&PaintedText> = texts.iter().filter(|t| is_ours(t)).collect();
                        // An axis's letter keeps off them as they keep off each other: the
                        // space between them beside them, the clear space round the sphere
                        // (halos apart) above or below.
                        for letter in texts.iter().filter(|t| ["x", "y", "z"].contains(&&*t.says)) {
                            for a in &ours {
                                let (l, r) = (letter.rect, a.rect);
                                let beside = (l.left() - r.right()).max(r.left() - l.right());
                                let above = (l.top() - r.bottom()).max(r.top() - l.bottom());
                                assert!(
                                    beside >= 8.0 || above >= CLEAR + 2.0 * HALO,
                                    "{context}: {:?} at {l:?} {beside} points beside and {above} above or below {:?} at {r:?}",
                                    letter.says,
                                    a.says
                                );
                            }
                        }
                        let marker = view.stats().radius * MARKER_RADIUS_PER_CLOUD_RADIUS;
                        // The axes as drawn: from the sensor's origin, out of the sphere.
                        let to = |p: Vec3| to_screen(&clip_from_world, p, scene);
                        let axes: Vec<(egui::Pos2, egui::Pos2)> = [Vec3::X, Vec3::Y, Vec3::Z]
                            .into_iter()
                            .filter_map(|d| {
                                Some((to(Vec3::ZERO)?, to(d * axis_length(view.stats().radius))?))
                            })
                            .collect();
                        let mut solids = vec![
                            (centre, Mat3::from_diagonal(Vec3::splat(radius))),
                            (highlight, Mat3::from_diagonal(Vec3::splat(marker))),
                        ];
                        if guide {
                            solids.push(ellipsoid);
                        }
                        for (k, a) in ours.iter().enumerate() {
                            for b in texts
                                .iter()
                                .filter(|b| b.fixed)
                                .chain(ours[k + 1..].iter().copied())
                            {
                                assert!(
                                    !a.rect.intersects(b.rect),
                                    "{context}: {:?} at {:?} over {:?} at {:?}",
                                    a.says,
                                    a.rect,
                                    b.says,
                                    b.rect
                                );
                            }
                            // Side by side on the same line, the two labels are further apart
                            // than the words in them: two spaces at least, else they read as
                            // one ("|m| = 34.7 µT B = 48.66 µT").
                            for b in &ours[k + 1..] {
                                let side_by_side = a.rect.y_range().intersects(b.rect.y_range());
                                let apart = (b.rect.left() - a.rect.right())
                                    .max(a.rect.left() - b.rect.right());
                                assert!(
                                    !side_by_side || apart >= 8.0,
                                    "{context}: {:?} at {:?} {apart} points beside {:?} at {:?}",
                                    a.says,
                                    a.rect,
                                    b.says,
                                    b.rect
                                );
                            }
                            let crossed = axes.iter().any(|(p, q)| {
                                segment_meets_rect(*p, *q, a.rect.expand(HALO + CLEAR))
                            });
                            crossed_by_an_axis += usize::from(crossed);
                            // Everywhere within the clear space round the drawn label, no
                            // line of sight meets a solid grown by a line's reach.
                            // (Less a hundredth of a point: a grid point on the edge of that
                            // space where the sphere touches it.)
                            let kept = a.rect.expand(HALO + CLEAR + line_reach - 0.01);
                            for (k, solid) in solids.iter().enumerate() {
                                let over = grid(kept)
                                    .find(|q| covers(&clip_from_world, scene, *solid, *q));
                                assert!(
                                    over.is_none(),
                                    "{context}: {:?} at {:?} is less than {CLEAR} points clear of {} at {over:?}",
                                    a.says,
                                    a.rect,
                                    ["the sphere", "the reading's marker", "the ellipsoid"][k]
                                );
                            }
                        }
                        cases += 1;
                        if ours.len() == 2 {
                            both_shown += 1;
                        }
                    }
                }
            }
        }
        // An axis crosses a label only where no place outside the sphere is clear of them.
        assert!(
            crossed_by_an_axis * 100 <= cases,
            "an axis crosses {crossed_by_an_axis} labels in {cases} views"
        );
        // Left out only where there is no room: the smallest views, the reading's label
        // where the sphere's took its place.
        assert!(
            both_shown * 10 >= cases * 8,
            "both labels shown in only {both_shown} of {cases} views"
        );
    }

    #[test]
    fn a_segment_meets_a_rectangle_it_crosses_or_enters_and_not_one_beside_it() {
        let r = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(10.0, 4.0));
        let p = egui::pos2;
        assert!(segment_meets_rect(p(-5.0, 2.0), p(15.0, 2.0), r), "across");
        assert!(
            segment_meets_rect(p(5.0, 2.0), p(5.0, 20.0), r),
            "out of it"
        );
        assert!(segment_meets_rect(p(1.0, 1.0), p(2.0, 2.0), r), "inside");
        assert!(
            segment_meets_rect(p(-2.0, -1.0), p(3.0, 9.0), r),
            "a corner cut"
        );
        assert!(!segment_meets_rect(p(-5.0, 5.0), p(15.0, 5.0), r), "below");
        assert!(
            !segment_meets_rect(p(8.0, -6.0), p(16.0, 2.0), r),
            "past a corner"
        );
        assert!(
            !segment_meets_rect(p(11.0, 0.0), p(11.0, 4.0), r),
            "beside, parallel"
        );
    }

    #[test]
    fn turbo_endpoints() {
        let lo = turbo(0.2);
        let hi = turbo(0.9);
        assert!(lo.b() > lo.r(), "dark blue start");
        assert!(hi.r() > hi.b(), "dark red end");
    }
}
