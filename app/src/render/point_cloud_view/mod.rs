//! The magnetometer point-cloud view: tens of thousands of samples as `GL_POINTS`, coloured on
//! the GPU, with the sensor axes at the origin and a reference sphere (three great circles) for
//! scale: where a calibration is known ([`PointCloud::guide`]) the sphere it puts the points
//! on, labelled as the panel that states its field strength writes it; else the points' mean
//! distance from their bounding box's centre, labelled as that.
//!
//! World frame: the sensor (body) frame in µT, drawn with -z up like the device view. The
//! vertex buffer is rebuilt only when [`PointCloud::generation`] (or the point count) changes;
//! per frame the CPU work is O(1).

mod gpu;
mod labels;
mod outline;
mod thin;

use std::sync::Arc;

use eframe::glow;
use glam::Vec3;

use super::camera::{OrbitCamera, UP_Z_DOWN, camera_light_direction};
use super::painted::Placer;
use super::programs::{Lighting, PointStyle};
use super::{
    Gpu, Overlay, OverlayCache, OverlayLines, PointCloud, camera_input, hint, paint_overlay_2d,
};
use gpu::PointGpu;
use thin::{DRAW_BUDGET_GPU, DRAW_BUDGET_SOFTWARE, thin_for_drawing};

/// How points are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PointColorMode {
    /// By sample index: oldest blue, newest red (the order the user moved the sensor in).
    SampleIndex,
    /// By distance from the reference sphere: inside blue, on it green, outside red (shows
    /// how far from a sphere the raw cloud is).
    RadiusError,
    /// One colour.
    Uniform,
}

impl PointColorMode {
    fn shader_value(self) -> f32 {
        match self {
            Self::SampleIndex => 0.0,
            Self::RadiusError => 1.0,
            Self::Uniform => 2.0,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::SampleIndex => "Sample index",
            Self::RadiusError => "Distance from sphere",
            Self::Uniform => "Single colour",
        }
    }
}

/// What the point-cloud view shows (persist it with the app's settings).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[expect(clippy::struct_excessive_bools, reason = "independent on/off switches")]
pub struct PointCloudSettings {
    /// Point diameter in egui points (scaled by the display's pixels per point).
    pub point_size: f32,
    /// How points are coloured.
    pub color_mode: PointColorMode,
    /// Round points (discard outside a disc) instead of squares.
    pub round_points: bool,
    /// The reference sphere (three great circles): the calibration's, else at the points' mean
    /// distance from their box centre.
    pub show_sphere: bool,
    /// Sensor axes at the origin.
    pub show_axes: bool,
    /// Text labels and the legend.
    pub show_labels: bool,
    /// A gradient behind the cloud (one extra pass over the whole view) instead of a flat
    /// clear colour.
    pub gradient_background: bool,
}

impl Default for PointCloudSettings {
    fn default() -> Self {
        Self {
            point_size: 3.0,
            color_mode: PointColorMode::SampleIndex,
            round_points: true,
            show_sphere: true,
            show_axes: true,
            show_labels: true,
            gradient_background: false,
        }
    }
}

/// Summary of the uploaded cloud, computed once per change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudStats {
    /// Finite points drawn.
    pub count: usize,
    /// Centre of the bounding box, µT.
    pub centre: Vec3,
    /// Mean distance of the points from `centre`, µT (50 when there are no points).
    pub radius: f32,
}

impl CloudStats {
    /// Compute from the points, ignoring non-finite ones.
    pub fn of(points: &[Vec3]) -> Self {
        let mut it = points.iter().copied().filter(|p| p.is_finite());
        let Some(first) = it.next() else {
            return Self {
                count: 0,
                centre: Vec3::ZERO,
                radius: 50.0,
            };
        };
        let (lo, hi) = it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)));
        let centre = (lo + hi) * 0.5;
        let (count, sum) = points
            .iter()
            .filter(|p| p.is_finite())
            .fold((0_usize, 0.0_f64), |(n, s), p| {
                (n + 1, s + f64::from((*p - centre).length()))
            });
        let radius = (sum / count as f64) as f32;
        let radius = if radius.is_finite() && radius > 1e-6 {
            radius
        } else {
            1.0
        };
        Self {
            count,
            centre,
            radius,
        }
    }
}

/// Interleaved vertices for the GPU, built once per cloud change.
struct PointUpload {
    id: u64,
    vertices: Vec<f32>,
}

/// The point-cloud view: orbit with the mouse, zoom with the wheel.
pub struct PointCloudView {
    gl: Option<Arc<glow::Context>>,
    gpu: Gpu<PointGpu>,
    upload: Option<Arc<PointUpload>>,
    seen: Option<(u64, usize)>,
    stats: CloudStats,
    /// Placeholder preview points (a subsample, only kept when there is no GL).
    preview: Vec<Vec3>,
    /// Follow the cloud with the camera until the user moves it.
    auto_fit: bool,
    /// The cloud carries its own per-point values (coloured by them, see [`PointCloud`]).
    has_scalars: bool,
    scalar_legend: Option<(String, String)>,
    /// Points sent to the GPU (fewer than `stats.count` when a large cloud is thinned).
    drawn: usize,
    overlay_cache: OverlayCache,
    /// What is shown.
    pub settings: PointCloudSettings,
    /// The orbit camera (drag, scroll, double-click to reset).
    pub camera: OrbitCamera,
    /// The last frame's scene rectangle and projection, for tests of what lies under the labels.
    #[cfg(test)]
    pub(crate) last_scene: Option<(glam::Mat4, egui::Rect)>,
}

/// Everything the paint callback needs for one frame.
struct PointFrame {
    lighting: Lighting,
    style: PointStyle,
    upload: Option<Arc<PointUpload>>,
    stats: CloudStats,
    /// The reference sphere, centre and radius.
    sphere: (Vec3, f32),
    axis_length: f32,
    highlight: Option<Vec3>,
    settings: PointCloudSettings,
    overlay: Option<Arc<OverlayLines>>,
}

const PREVIEW_MAX: usize = 2000;

impl PointCloudView {
    /// Create the view (`gl` as for [`super::DeviceView::new`]).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        let stats = CloudStats::of(&[]);
        let mut view = Self {
            gl,
            gpu: Gpu::new(),
            upload: None,
            seen: None,
            stats,
            preview: Vec::new(),
            auto_fit: true,
            has_scalars: false,
            scalar_legend: None,
            drawn: 0,
            overlay_cache: OverlayCache::default(),
            settings: PointCloudSettings::default(),
            camera: OrbitCamera::default(),
            #[cfg(test)]
            last_scene: None,
        };
        view.fit_camera();
        view
    }

    /// Statistics of the cloud last shown.
    pub fn stats(&self) -> CloudStats {
        self.stats
    }

    /// Frame the cloud (and follow it on later changes until the user orbits or zooms).
    pub fn reset_camera(&mut self) {
        self.auto_fit = true;
        self.fit_camera();
    }

    fn fit_camera(&mut self) {
        let fov = OrbitCamera::default().fov_y_rad;
        self.camera = OrbitCamera {
            target: self.stats.centre,
            distance: self.stats.radius * 1.55 / (fov * 0.5).sin(),
            ..OrbitCamera::default()
        };
    }

    /// Free the GL resources (call from `eframe::App::on_exit`).
    pub fn destroy(&mut self) {
        self.gpu.destroy(self.gl.as_ref());
    }

    /// Controls for [`PointCloudSettings`] and a camera reset (also in the right-click menu).
    pub fn settings_ui(&mut self, ui: &mut egui::Ui) {
        ui.add(egui::Slider::new(&mut self.settings.point_size, 1.0..=12.0).text("Point size"));
        egui::ComboBox::from_label("Colour")
            .selected_text(self.settings.color_mode.name())
            .show_ui(ui, |ui| {
                for mode in [
                    PointColorMode::SampleIndex,
                    PointColorMode::RadiusError,
                    PointColorMode::Uniform,
                ] {
                    ui.selectable_value(&mut self.settings.color_mode, mode, mode.name());
                }
            });
        ui.checkbox(&mut self.settings.round_points, "Round points");
        ui.checkbox(&mut self.settings.show_sphere, "Reference sphere");
        ui.checkbox(&mut self.settings.show_axes, "Axes");
        ui.checkbox(&mut self.settings.show_labels, "Labels");
        ui.checkbox(
            &mut self.settings.gradient_background,
            "Gradient background",
        );
        if ui.button("Reset camera").clicked() {
            self.reset_camera();
        }
    }

    /// Rebuild the upload if the cloud changed (O(n), only then).
    fn sync(&mut self, cloud: &PointCloud) {
        let key = (cloud.generation, cloud.points_ut.len());
        if self.seen == Some(key) {
            return;
        }
        self.seen = Some(key);
        self.stats = CloudStats::of(&cloud.points_ut);
        let n = cloud.points_ut.len().max(2) - 1;
        self.has_scalars =
            cloud.scalars.len() == cloud.points_ut.len() && !cloud.scalars.is_empty();
        self.scalar_legend.clone_from(&cloud.scalar_legend);
        if self.gl.is_some() {
            let mut vertices = Vec::with_capacity(self.stats.count * 4);
            for (i, p) in cloud.points_ut.iter().enumerate() {
                if p.is_finite() {
                    let t = if self.has_scalars {
                        cloud
                            .scalars
                            .get(i)
                            .copied()
                            .filter(|v| !v.is_nan())
                            .unwrap_or(-1.0)
                    } else {
                        i as f32 / n as f32
                    };
                    vertices.extend_from_slice(&[p.x, p.y, p.z, t]);
                }
            }
            let budget = if super::software_rasteriser() {
                DRAW_BUDGET_SOFTWARE
            } else {
                DRAW_BUDGET_GPU
            };
            let (vertices, drawn) = thin_for_drawing(vertices, &self.stats, budget);
            self.drawn = drawn;
            let id = self.upload.as_ref().map_or(0, |u| u.id + 1);
            self.upload = Some(Arc::new(PointUpload { id, vertices }));
        } else {
            let step = cloud.points_ut.len().div_ceil(PREVIEW_MAX).max(1);
            self.preview = cloud
                .points_ut
                .iter()
                .step_by(step)
                .copied()
                .filter(|p| p.is_finite())
                .collect();
        }
        if self.auto_fit {
            self.fit_camera();
        }
    }

    /// Draw the cloud filling `ui`'s available rectangle; `highlight` (if any) is drawn larger
    /// (the current sample), with its field vector from the origin.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        cloud: &PointCloud,
        highlight: Option<Vec3>,
    ) -> egui::Response {
        self.ui_with_overlay(ui, cloud, highlight, &Overlay::default())
    }

    /// [`Self::ui`] with extra lines and labels in the cloud's frame (µT), e.g. a fitted
    /// ellipsoid's wireframe.
    pub fn ui_with_overlay(
        &mut self,
        ui: &mut egui::Ui,
        cloud: &PointCloud,
        highlight: Option<Vec3>,
        overlay: &Overlay,
    ) -> egui::Response {
        self.sync(cloud);
        let overlay_lines = self.overlay_cache.sync(overlay);
        let size = ui.available_size();
        let size = if size.is_finite() {
            size.max(egui::vec2(32.0, 32.0))
        } else {
            egui::vec2(400.0, 300.0)
        };
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let r = self.stats.radius;
        let far = r * 40.0 + self.stats.centre.length() * 4.0;
        let before = self.camera;
        if camera_input(ui, &response, &mut self.camera, r * 0.3, far) {
            self.reset_camera();
        } else if self.camera != before {
            self.auto_fit = false;
        }
        let highlight = highlight.filter(|h| h.is_finite());
        let (sphere, sphere_label) = self.sphere(cloud);
        let axis_length = axis_length(r);

        if ui.is_rect_visible(rect) {
            let painter = ui.painter_at(rect);
            // A place for the scene, which is drawn once the fixed texts above it have said how
            // much room they take: below them, so that the points and the sphere never run over
            // the header or the legend. The background is painted once per pixel: the scene
            // clears its own part, and the strip above it (filled after the scene, so that egui
            // draws it in one batch with the texts) is the rest: egui filling the whole view
            // under the scene as well slowed the Calibrate mode on a software rasteriser
            // (BENCHMARKS.md, "Where a frame goes on software WebGL").
            let scene_slot = painter.add(egui::Shape::Noop);
            let strip_slot = painter.add(egui::Shape::Noop);
            let hint_rect = hint(&painter, rect, crate::render::view_hint(ui.ctx()));
            let mut placer = Placer::new(&painter, rect, hint_rect.into_iter().collect());
            let texts_bottom = self.fixed_texts(&mut placer, cloud.unit());
            let scene = scene_rect(rect, texts_bottom);
            // A point into the scene: no seam where the two meet between pixels.
            let strip =
                egui::Rect::from_min_max(rect.min, egui::pos2(rect.right(), scene.top() + 1.0));
            painter.set(strip_slot, egui::Shape::rect_filled(strip, 0.0, BACKGROUND));
            let clip_from_world = self.clip_from_world(scene);
            #[cfg(test)]
            {
                self.last_scene = Some((clip_from_world, scene));
            }
            let scene_painter = painter.with_clip_rect(scene);
            if self.gl.is_some() {
                let eye_to_centre = (self.camera.eye() - self.stats.centre).length();
                let frame = PointFrame {
                    lighting: Lighting {
                        clip_from_world,
                        eye: self.camera.eye(),
                        light_dir: camera_light_direction(&self.camera),
                        up: UP_Z_DOWN,
                    },
                    style: PointStyle {
                        clip_from_world,
                        point_size_px: self.settings.point_size.clamp(1.0, 64.0),
                        mode: if self.has_scalars {
                            3.0
                        } else {
                            self.settings.color_mode.shader_value()
                        },
                        // "Distance from sphere": from the one drawn.
                        center: sphere.0,
                        radius: sphere.1,
                        color: Vec3::new(0.35, 0.8, 1.0),
                        depth_range: (eye_to_centre - r, eye_to_centre + r),
                        round: self.settings.round_points,
                    },
                    upload: self.upload.clone(),
                    stats: self.stats,
                    sphere,
                    axis_length,
                    highlight,
                    settings: self.settings,
                    overlay: overlay_lines,
                };
                scene_painter.set(scene_slot, self.gpu.paint_callback(scene, frame));
            } else {
                let mut shapes = vec![egui::Shape::rect_filled(scene, 0.0, BACKGROUND)];
                shapes.extend(self.placeholder(scene, &clip_from_world, highlight));
                scene_painter.set(scene_slot, egui::Shape::Vec(shapes));
            }
            crate::render::painted::note_drawing(ui.ctx(), scene);
            let outline = self.outline(sphere, overlay, highlight, &clip_from_world, scene);
            self.labels(
                &mut placer,
                &clip_from_world,
                scene,
                outline.as_ref(),
                highlight,
                (sphere, &sphere_label),
                cloud.unit(),
            );
            paint_overlay_2d(
                &mut placer,
                &clip_from_world,
                scene,
                overlay,
                self.gl.is_none(),
            );
        }
        crate::panels::context_menu(&response, &mut |ui| self.settings_ui(ui));
        response
    }
}

impl PointCloudView {
    /// The projection of the view's scene drawn into `scene`.
    fn clip_from_world(&self, scene: egui::Rect) -> glam::Mat4 {
        let scene_radius = self.stats.radius * 1.8 + self.stats.centre.length();
        // A narrow view (a tablet's two clouds side by side) sees the whole sphere across.
        let aspect = scene.width() / scene.height();
        self.camera
            .fitting_width(aspect)
            .clip_from_world(aspect, scene_radius)
    }

    /// The outline on screen of the reference sphere (when shown) and of the overlay's solids,
    /// which the sphere's and the reading's labels keep clear of, with the current reading's
    /// marker: a reading on the sphere's rim (or a noisy one just outside it) puts the marker
    /// partly outside the sphere's outline, where a label kept clear of the sphere alone would
    /// touch it.
    fn outline(
        &self,
        sphere: (Vec3, f32),
        overlay: &Overlay,
        highlight: Option<Vec3>,
        clip_from_world: &glam::Mat4,
        scene: egui::Rect,
    ) -> Option<outline::Outline> {
        let ball =
            |centre: Vec3, radius: f32| (centre, glam::Mat3::from_diagonal(Vec3::splat(radius)));
        let mut solids = overlay.keep_clear.clone();
        if self.settings.show_sphere && self.stats.count > 0 {
            solids.push(ball(sphere.0, sphere.1));
        }
        if solids.is_empty() {
            return None;
        }
        if let Some(h) = highlight {
            solids.push(ball(h, self.stats.radius * MARKER_RADIUS_PER_CLOUD_RADIUS));
        }
        outline::Outline::of_ellipsoids(&solids, self.camera.eye(), clip_from_world, scene)
    }

    /// The reference sphere of `cloud` (centre and radius) and its label: its calibration's
    /// where one is known (and finite), else the points' mean distance from their box centre,
    /// said to be that so that it is not read as the field strength a fit finds.
    fn sphere(&self, cloud: &PointCloud) -> ((Vec3, f32), String) {
        match cloud
            .guide
            .as_ref()
            .filter(|g| g.centre.is_finite() && g.radius.is_finite() && g.radius > 0.0)
        {
            Some(g) => ((g.centre, g.radius), g.label.clone()),
            None => (
                (self.stats.centre, self.stats.radius),
                mean_distance_text(self.stats.radius, cloud.unit()),
            ),
        }
    }
}

/// `"mean distance from box centre 48.5 µT"`.
fn mean_distance_text(radius: f32, unit: &str) -> String {
    format!("mean distance from box centre {radius:.1} {unit}")
}

/// The view's background (the colour the GL scene clears to, `0x0e1014`).
const BACKGROUND: egui::Color32 = egui::Color32::from_rgb(0x0e, 0x10, 0x14);

/// Room between the fixed texts and the scene below them (points).
const SCENE_GAP: f32 = 4.0;

/// The current reading's marker: a ball of this fraction of the cloud's mean radius
/// ([`CloudStats::radius`]) about the reading.
const MARKER_RADIUS_PER_CLOUD_RADIUS: f32 = 0.045;

/// Where the scene is drawn in the view `rect` whose fixed texts reach down to `texts_bottom`:
/// below them, at any size (at least a point high, for the camera's aspect ratio).
fn scene_rect(rect: egui::Rect, texts_bottom: f32) -> egui::Rect {
    let top = (texts_bottom + SCENE_GAP)
        .min(rect.bottom() - 1.0)
        .max(rect.top());
    egui::Rect::from_min_max(egui::pos2(rect.left(), top), rect.max)
}

/// How long the drawn axes are for a sphere of radius `r`.
fn axis_length(r: f32) -> f32 {
    r * 1.35
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_sphere_with_offset() {
        let c = Vec3::new(10.0, -20.0, 5.0);
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let th = (i as f32 + 0.5) / 40.0 * std::f32::consts::PI;
                let ph = j as f32 / 40.0 * std::f32::consts::TAU;
                pts.push(c + 48.0 * Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
            }
        }
        pts.push(Vec3::NAN);
        let s = CloudStats::of(&pts);
        assert_eq!(s.count, 1600);
        assert!((s.centre - c).length() < 0.5, "{}", s.centre);
        assert!((s.radius - 48.0).abs() < 0.5, "{}", s.radius);
        let empty = CloudStats::of(&[Vec3::NAN]);
        assert_eq!(empty.count, 0);
        let one = CloudStats::of(&[Vec3::ONE]);
        assert!(one.radius > 0.0);
    }

    #[test]
    fn upload_only_when_generation_changes() {
        let mut view = PointCloudView::new(None);
        let mut cloud = PointCloud::default();
        cloud.set_points(vec![Vec3::ONE; 10]);
        view.sync(&cloud);
        let seen = view.seen;
        view.sync(&cloud);
        assert_eq!(view.seen, seen);
        cloud.set_points(vec![Vec3::X; 5]);
        view.sync(&cloud);
        assert_eq!(view.seen, Some((cloud.generation, 5)));
        assert_eq!(view.preview.len(), 5);
    }

    #[test]
    fn placeholder_view_without_gl_does_not_panic() {
        let mut view = PointCloudView::new(None);
        let ctx = egui::Context::default();
        let mut cloud = PointCloud::default();
        cloud.set_points((0..5000).map(|i| Vec3::new(i as f32, 0.0, 1.0)).collect());
        for h in [None, Some(Vec3::ONE), Some(Vec3::NAN)] {
            let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
                let _ = view.ui(ui, &cloud, h);
            });
            out.textures_delta.clear();
        }
        assert!(view.preview.len() <= PREVIEW_MAX);
        view.destroy();
    }
}
