//! The point-cloud view's 2D layer: axis and radius labels, the title and the colour legend,
//! and the placeholder drawing when there is no GL.

use glam::{Mat4, Vec3};

use super::{PointCloudView, PointColorMode, axis_length};
use crate::render::camera::UP_Z_DOWN;
use crate::render::painted::{Placer, note_fixed};
use crate::render::to_screen;

/// A view lower or narrower than this (points) has no room for the labels anchored in 3D: the
/// sphere fills it, and they would cover the cloud and the header.
const MIN_LABELLED_SIZE: egui::Vec2 = egui::vec2(200.0, 180.0);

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

    /// The labels anchored in 3D (`sphere`'s label at its top: centre, radius and text; the
    /// current reading's norm |m|, the axes) where they are whole inside the view and clear of
    /// what `placer` already holds (the header, the legend, the bottom hint); none in a view too
    /// small to hold them.
    pub(super) fn labels(
        &self,
        placer: &mut Placer<'_>,
        clip_from_world: &Mat4,
        scene: egui::Rect,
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
        if self.settings.show_sphere && s.count > 0 {
            let ((centre, radius), text) = sphere;
            let top = centre + UP_Z_DOWN * radius;
            if let Some(p) = to_screen(clip_from_world, top, scene) {
                placer.place(
                    &[p + egui::vec2(0.0, -11.0), p + egui::vec2(0.0, 11.0)],
                    text,
                    13.0,
                    egui::Color32::from_gray(210),
                );
            }
        }
        if let Some(h) = highlight
            && let Some(p) = to_screen(clip_from_world, h, scene)
        {
            // Above the point, else below it (where the radius label is above, say).
            placer.place(
                &[p + egui::vec2(0.0, -16.0), p + egui::vec2(0.0, 16.0)],
                &format!("|m| = {:.1} {unit}", h.length()),
                12.0,
                egui::Color32::from_rgb(255, 225, 140),
            );
        }
        if self.settings.show_axes {
            let axis_length = axis_length(s.radius);
            for (text, dir, color) in [
                ("x", Vec3::X, egui::Color32::from_rgb(255, 110, 100)),
                ("y", Vec3::Y, egui::Color32::from_rgb(110, 230, 120)),
                ("z", Vec3::Z, egui::Color32::from_rgb(120, 170, 255)),
            ] {
                if let Some(p) = to_screen(clip_from_world, dir * (axis_length * 1.08), scene) {
                    placer.place(&[p], text, 16.0, color);
                }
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
        format!(
            "{} points{drawn} · box centre ({:.1}, {:.1}, {:.1}) {unit}",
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
    use super::turbo;

    #[test]
    fn turbo_endpoints() {
        let lo = turbo(0.2);
        let hi = turbo(0.9);
        assert!(lo.b() > lo.r(), "dark blue start");
        assert!(hi.r() > hi.b(), "dark red end");
    }
}
