//! The magnetometer point-cloud view: tens of thousands of samples as `GL_POINTS`, coloured on
//! the GPU, with the sensor axes at the origin and a reference sphere (three great circles at
//! the cloud's mean radius) for scale.
//!
//! World frame: the sensor (body) frame in µT, drawn with -z up like the device view. The
//! vertex buffer is rebuilt only when [`PointCloud::generation`] (or the point count) changes;
//! per frame the CPU work is O(1).

use std::sync::Arc;

use eframe::egui_glow::ShaderVersion;
use eframe::glow;
use glam::{Mat4, Quat, Vec3};

use super::camera::{OrbitCamera, UP_Z_DOWN, camera_light_direction};
use super::gl::{self, Geometry, SceneCache};
use super::mesh::Mesh;
use super::programs::{self, Lighting, MeshProgram, PointProgram, PointStyle, srgb, srgb_encoded};
use super::{
    Gpu, GpuResources, Overlay, OverlayCache, OverlayGpu, OverlayLines, PointCloud, camera_input,
    hint, label, paint_overlay_2d, to_screen,
};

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
    /// The reference sphere (three great circles) at the mean radius.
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
}

/// Everything the paint callback needs for one frame.
struct PointFrame {
    lighting: Lighting,
    style: PointStyle,
    upload: Option<Arc<PointUpload>>,
    stats: CloudStats,
    axis_length: f32,
    highlight: Option<Vec3>,
    settings: PointCloudSettings,
    overlay: Option<Arc<OverlayLines>>,
}

const PREVIEW_MAX: usize = 2000;

/// How many points are drawn before a cloud is thinned, and how finely (see
/// [`thin_for_drawing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct DrawBudget {
    /// Clouds with more points than this are thinned for drawing.
    max_points: usize,
    /// The thinning grid's cell, as a fraction of the cloud's radius: on a sphere of radius r
    /// that is about `4π / fraction²` cells.
    cell_fraction: f32,
}

/// On a GPU: thin above 8,000 points, cells of 0.04 r (≈ 7,900 on a sphere, a few pixels apart
/// at any usual view size).
const DRAW_BUDGET_GPU: DrawBudget = DrawBudget {
    max_points: 8000,
    cell_fraction: 0.04,
};

/// On a software rasteriser (`SwiftShader`, llvmpipe), where every drawn point costs about
/// 1.7 µs: thin above 3,000 points, cells of 0.065 r (≈ 3,000 on a sphere, still touching at
/// the cloud view's usual 300 px). Measured: the cloud view's cost per frame in headless
/// Chromium drops from ~8 ms to ~3 ms on the demo (BENCHMARKS.md).
const DRAW_BUDGET_SOFTWARE: DrawBudget = DrawBudget {
    max_points: 3000,
    cell_fraction: 0.065,
};

/// Thin interleaved point vertices (`x, y, z, t`) for drawing: above the budget's points, one
/// (the latest) per cubic cell of the budget's fraction of the radius. Points in one cell
/// overlap on screen anyway, while each drawn point has a fixed cost on a software rasteriser,
/// so a 50,000-point cloud keeps the frame rate of a small one; an outlier keeps its own cell.
/// Returns the vertices and the number of points kept.
fn thin_for_drawing(
    vertices: Vec<f32>,
    stats: &CloudStats,
    budget: DrawBudget,
) -> (Vec<f32>, usize) {
    let count = vertices.len() / 4;
    if count <= budget.max_points {
        return (vertices, count);
    }
    let cell = (stats.radius * budget.cell_fraction).max(1e-6);
    let mut latest: std::collections::HashMap<(i32, i32, i32), usize> =
        std::collections::HashMap::with_capacity(budget.max_points * 2);
    for (k, v) in vertices.chunks_exact(4).enumerate() {
        // Saturating float-to-int casts: huge coordinates land in the edge cells, never panic.
        let key = (
            ((v[0] - stats.centre.x) / cell).floor() as i32,
            ((v[1] - stats.centre.y) / cell).floor() as i32,
            ((v[2] - stats.centre.z) / cell).floor() as i32,
        );
        latest.insert(key, k);
    }
    let mut kept: Vec<usize> = latest.into_values().collect();
    kept.sort_unstable();
    let mut out = Vec::with_capacity(kept.len() * 4);
    for k in &kept {
        if let Some(v) = vertices.get(k * 4..k * 4 + 4) {
            out.extend_from_slice(v);
        }
    }
    (out, kept.len())
}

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
        let axis_length = r * 1.35;
        let scene_radius = r * 1.8 + self.stats.centre.length();
        let clip_from_world = self
            .camera
            .clip_from_world(rect.width() / rect.height(), scene_radius);

        if ui.is_rect_visible(rect) {
            let painter = ui.painter_at(rect);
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
                        center: self.stats.centre,
                        radius: r,
                        color: Vec3::new(0.35, 0.8, 1.0),
                        depth_range: (eye_to_centre - r, eye_to_centre + r),
                        round: self.settings.round_points,
                    },
                    upload: self.upload.clone(),
                    stats: self.stats,
                    axis_length,
                    highlight,
                    settings: self.settings,
                    overlay: overlay_lines,
                };
                painter.add(self.gpu.paint_callback(rect, frame));
            } else {
                self.placeholder(&painter, rect, &clip_from_world, highlight);
            }
            self.labels(&painter, rect, &clip_from_world, axis_length, highlight);
            paint_overlay_2d(&painter, rect, &clip_from_world, overlay, self.gl.is_none());
            hint(
                &painter,
                rect,
                "drag: orbit · scroll: zoom · double-click: reset · right-click: options",
            );
        }
        response.context_menu(|ui| self.settings_ui(ui));
        response
    }

    fn labels(
        &self,
        painter: &egui::Painter,
        rect: egui::Rect,
        clip_from_world: &Mat4,
        axis_length: f32,
        highlight: Option<Vec3>,
    ) {
        if !self.settings.show_labels {
            return;
        }
        let s = self.stats;
        if self.settings.show_axes {
            for (text, dir, color) in [
                ("x", Vec3::X, egui::Color32::from_rgb(255, 110, 100)),
                ("y", Vec3::Y, egui::Color32::from_rgb(110, 230, 120)),
                ("z", Vec3::Z, egui::Color32::from_rgb(120, 170, 255)),
            ] {
                if let Some(p) = to_screen(clip_from_world, dir * (axis_length * 1.08), rect) {
                    label(painter, p, text, 16.0, color);
                }
            }
        }
        let mut radius_label = None;
        if self.settings.show_sphere && s.count > 0 {
            let top = s.centre + UP_Z_DOWN * s.radius;
            if let Some(p) = to_screen(clip_from_world, top, rect) {
                let at = p + egui::vec2(0.0, -11.0);
                radius_label = Some(at);
                label(
                    painter,
                    at,
                    &format!("r = {:.1} µT", s.radius),
                    13.0,
                    egui::Color32::from_gray(210),
                );
            }
        }
        if let Some(h) = highlight
            && let Some(p) = to_screen(clip_from_world, h, rect)
        {
            // Above the point, or below it where the sphere's radius label is (both are about
            // 80 points wide and 14 high, centred).
            let above = p + egui::vec2(0.0, -16.0);
            let clash = radius_label
                .is_some_and(|r| (r.x - above.x).abs() < 90.0 && (r.y - above.y).abs() < 16.0);
            label(
                painter,
                if clash {
                    p + egui::vec2(0.0, 16.0)
                } else {
                    above
                },
                &format!("|B| = {:.1} µT", h.length()),
                12.0,
                egui::Color32::from_rgb(255, 225, 140),
            );
        }
        let title = if s.count == 0 {
            "no magnetometer samples".to_owned()
        } else {
            let drawn = if self.gl.is_some() && self.drawn < s.count {
                format!(" ({} drawn)", self.drawn)
            } else {
                String::new()
            };
            format!(
                "{} points{drawn} · centre ({:.1}, {:.1}, {:.1}) µT",
                s.count, s.centre.x, s.centre.y, s.centre.z
            )
        };
        painter.text(
            rect.left_top() + egui::vec2(8.0, 6.0),
            egui::Align2::LEFT_TOP,
            title,
            egui::FontId::proportional(12.0),
            egui::Color32::from_gray(200),
        );
        if s.count > 0 {
            if self.has_scalars {
                if let Some((lo, hi)) = &self.scalar_legend {
                    legend(painter, rect, lo, hi, 0.1, 0.95);
                }
            } else {
                let (lo, hi, t0, t1) = match self.settings.color_mode {
                    PointColorMode::SampleIndex => ("first", "last", 0.15, 0.95),
                    PointColorMode::RadiusError => ("inside", "outside", 0.05, 0.95),
                    PointColorMode::Uniform => ("", "", 0.0, 0.0),
                };
                if !lo.is_empty() {
                    legend(painter, rect, lo, hi, t0, t1);
                }
            }
        }
    }

    fn placeholder(
        &self,
        painter: &egui::Painter,
        rect: egui::Rect,
        clip_from_world: &Mat4,
        highlight: Option<Vec3>,
    ) {
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(20, 23, 28));
        let n = self.preview.len().max(2) - 1;
        for (i, p) in self.preview.iter().enumerate() {
            if let Some(s) = to_screen(clip_from_world, *p, rect) {
                painter.circle_filled(s, 1.5, turbo(0.15 + 0.8 * i as f32 / n as f32));
            }
        }
        if let Some(s) = highlight.and_then(|h| to_screen(clip_from_world, h, rect)) {
            painter.circle_filled(s, 4.0, egui::Color32::WHITE);
        }
    }
}

/// A small colour bar under the title (top left) explaining the colour mode; below the title
/// rather than beside it so that the two never overlap in a narrow view.
fn legend(painter: &egui::Painter, rect: egui::Rect, lo: &str, hi: &str, t0: f32, t1: f32) {
    let bar = egui::Rect::from_min_size(
        rect.left_top() + egui::vec2(44.0, 27.0),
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
    let font = egui::FontId::proportional(11.0);
    let color = egui::Color32::from_gray(190);
    painter.text(
        bar.left_center() + egui::vec2(-4.0, 0.0),
        egui::Align2::RIGHT_CENTER,
        lo,
        font.clone(),
        color,
    );
    painter.text(
        bar.right_center() + egui::vec2(4.0, 0.0),
        egui::Align2::LEFT_CENTER,
        hi,
        font,
        color,
    );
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

/// What the point cloud view's static picture depends on, as bits for [`SceneCache`]: the
/// uploaded cloud, camera, style, settings, overlay and the viewport's size and scale.
fn scene_key(frame: &PointFrame, info: &egui::PaintCallbackInfo) -> Vec<u32> {
    let mut key = Vec::with_capacity(64);
    let mut f = |v: f32| key.push(v.to_bits());
    frame
        .lighting
        .clip_from_world
        .to_cols_array()
        .into_iter()
        .for_each(&mut f);
    for v in [
        frame.lighting.eye,
        frame.lighting.light_dir,
        frame.style.center,
        frame.style.color,
    ] {
        v.to_array().into_iter().for_each(&mut f);
    }
    let st = &frame.style;
    for v in [
        st.point_size_px,
        st.mode,
        st.radius,
        st.depth_range.0,
        st.depth_range.1,
        frame.axis_length,
        frame.stats.radius,
        info.pixels_per_point,
        frame.settings.point_size,
    ] {
        f(v);
    }
    let up = frame.upload.as_ref().map_or(u64::MAX, |u| u.id);
    let (ov_a, ov_b) = frame
        .overlay
        .as_ref()
        .map_or((u64::MAX, usize::MAX), |o| o.key);
    let vp = info.viewport_in_pixels();
    let settings = &frame.settings;
    let flags = u32::from(st.round)
        | u32::from(settings.show_sphere) << 1
        | u32::from(settings.show_axes) << 2
        | u32::from(settings.gradient_background) << 3
        | u32::from(frame.upload.is_some()) << 4;
    #[expect(clippy::cast_possible_truncation, reason = "hash-like key words")]
    key.extend_from_slice(&[
        flags,
        up as u32,
        (up >> 32) as u32,
        ov_a as u32,
        (ov_a >> 32) as u32,
        ov_b as u32,
        frame.stats.count as u32,
        vp.width_px.cast_unsigned(),
        vp.height_px.cast_unsigned(),
    ]);
    key
}

/// The GL side of the point-cloud view.
struct PointGpu {
    version: ShaderVersion,
    mesh_program: MeshProgram,
    point_program: PointProgram,
    background: Geometry,
    points: Geometry,
    uploaded: Option<u64>,
    axes: Geometry,
    circles: Geometry,
    sphere: Geometry,
    shaft: Geometry,
    overlay: OverlayGpu,
    cache: SceneCache,
    /// The scene key of the previous frame: a scene that changed since then is drawn directly.
    last_key: Option<Vec<u32>>,
}

impl PointGpu {
    /// Everything but the current reading: background, reference sphere, axes, the points and
    /// the overlay, with the 3D state of `begin_3d`.
    fn draw_static(
        &mut self,
        gl: &glow::Context,
        info: &egui::PaintCallbackInfo,
        frame: &PointFrame,
    ) {
        let p = &self.mesh_program;
        let lighting = &frame.lighting;
        let s = frame.stats;
        p.bind(gl, lighting);
        if frame.settings.gradient_background {
            p.draw_screen_quad(gl, lighting, &self.background);
        }
        if frame.settings.show_sphere && s.count > 0 {
            let m = Mat4::from_translation(s.centre) * Mat4::from_scale(Vec3::splat(s.radius));
            p.draw(gl, lighting, &m, false, &self.circles);
        }
        if frame.settings.show_axes {
            p.draw(
                gl,
                lighting,
                &Mat4::from_scale(Vec3::splat(frame.axis_length)),
                true,
                &self.axes,
            );
        }
        if self.points.count() > 0 {
            let style = PointStyle {
                point_size_px: frame.style.point_size_px * info.pixels_per_point,
                ..frame.style
            };
            self.point_program.draw(gl, &style, &self.points);
        }
        p.bind(gl, lighting);
        self.overlay.draw(gl, p, lighting, frame.overlay.as_deref());
    }
}

impl GpuResources for PointGpu {
    type Frame = PointFrame;
    const VIEW: &'static str = "point cloud view";

    fn create(gl: &glow::Context) -> Result<Self, String> {
        let version = ShaderVersion::get(gl);
        let mesh_program = MeshProgram::new(gl, version)?;
        let point_program = PointProgram::new(gl, version)?;
        let background =
            programs::upload_background(gl, srgb_encoded(0x26_2c35), srgb_encoded(0x0e_1014))?;
        let points = PointProgram::geometry(gl)?;
        let mut axes = Mesh::arrow_x(1.0, 0.006, srgb(0xe2_3d32));
        axes.append(
            &Mesh::arrow_x(1.0, 0.006, srgb(0x32_b84c))
                .rotated(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
        );
        axes.append(
            &Mesh::arrow_x(1.0, 0.006, srgb(0x2f_73e8))
                .rotated(Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2)),
        );
        axes.append(&Mesh::sphere(0.015, 8, 12, srgb(0xdd_dddd)));
        let axes = programs::upload_mesh(gl, &axes)?;
        let circles = programs::upload_lines(
            gl,
            &unit_circles(srgb_encoded(0x8f_99a6), srgb_encoded(0x5a_626d)),
        )?;
        // The current reading's marker is a few pixels across: 8×12 quads look round at that size
        // and cost a third of a finer sphere's triangles (each has a fixed cost on a software
        // rasteriser, where this is drawn every frame).
        let sphere = programs::upload_mesh(gl, &Mesh::sphere(1.0, 8, 12, srgb(0xff_f2c0)))?;
        let shaft =
            programs::upload_mesh(gl, &Mesh::cylinder_x(0.0, 1.0, 1.0, 12, srgb(0xff_d35a)))?;
        Ok(Self {
            version,
            mesh_program,
            point_program,
            background,
            points,
            uploaded: None,
            axes,
            circles,
            sphere,
            shaft,
            overlay: OverlayGpu::default(),
            cache: SceneCache::new(),
            last_key: None,
        })
    }

    fn paint(&mut self, gl: &glow::Context, info: &egui::PaintCallbackInfo, frame: &PointFrame) {
        if let Some(up) = &frame.upload
            && self.uploaded != Some(up.id)
        {
            self.points.upload(gl, &up.vertices, &[]);
            self.uploaded = Some(up.id);
        }
        let bg = srgb_encoded(0x0e_1014);
        if !gl::begin_3d(gl, info, self.version, bg) {
            return;
        }
        // The static scene (everything but the current reading) is drawn once into the scene
        // cache and copied every frame while it shows the same thing. A scene that changed since
        // the previous frame (a live stream adding readings, an orbit drag) is drawn directly:
        // caching a picture that the next frame replaces costs an offscreen pass and a copy for
        // nothing.
        let key = scene_key(frame, info);
        let steady = self.last_key.as_ref() == Some(&key);
        self.last_key = Some(key.clone());
        let cached = steady && self.cache.usable(gl, self.version) && {
            let mut cache = std::mem::replace(&mut self.cache, SceneCache::new());
            let ok = cache.update(gl, info, key, bg, || self.draw_static(gl, info, frame));
            self.cache = cache;
            ok
        };
        if cached {
            self.cache.blit(gl, info);
        } else {
            self.draw_static(gl, info, frame);
        }
        let p = &self.mesh_program;
        let lighting = &frame.lighting;
        let s = frame.stats;
        p.bind(gl, lighting);
        if let Some(h) = frame.highlight {
            let len = h.length();
            if len > 1e-6 {
                let thickness = s.radius * 0.006;
                let m = Mat4::from_quat(Quat::from_rotation_arc(Vec3::X, h / len))
                    * Mat4::from_scale(Vec3::new(len, thickness, thickness));
                p.draw(gl, lighting, &m, true, &self.shaft);
            }
            let m = Mat4::from_translation(h) * Mat4::from_scale(Vec3::splat(s.radius * 0.045));
            p.draw(gl, lighting, &m, true, &self.sphere);
        }
        gl::end_3d(gl, info, self.version);
    }

    fn destroy(self, gl: &glow::Context) {
        self.mesh_program.destroy(gl);
        self.point_program.destroy(gl);
        self.background.destroy(gl);
        self.points.destroy(gl);
        self.axes.destroy(gl);
        self.circles.destroy(gl);
        self.sphere.destroy(gl);
        self.shaft.destroy(gl);
        self.overlay.destroy(gl);
        self.cache.destroy(gl);
    }
}

/// Three unit great circles (xy bright — the horizontal one —, yz and zx dimmer) and two
/// latitude circles at ±45°, as line segments.
fn unit_circles(main: Vec3, dim: Vec3) -> Vec<(Vec3, Vec3, Vec3)> {
    let segs = 120;
    let mut out = Vec::new();
    let mut circle = |f: &dyn Fn(f32) -> Vec3, color: Vec3| {
        for k in 0..segs {
            let a0 = k as f32 / segs as f32 * std::f32::consts::TAU;
            let a1 = (k + 1) as f32 / segs as f32 * std::f32::consts::TAU;
            out.push((f(a0), f(a1), color));
        }
    };
    circle(&|a| Vec3::new(a.cos(), a.sin(), 0.0), main);
    circle(&|a| Vec3::new(0.0, a.cos(), a.sin()), dim);
    circle(&|a| Vec3::new(a.cos(), 0.0, a.sin()), dim);
    let (s, c) = 45.0_f32.to_radians().sin_cos();
    circle(&|a| Vec3::new(c * a.cos(), c * a.sin(), s), dim * 0.7);
    circle(&|a| Vec3::new(c * a.cos(), c * a.sin(), -s), dim * 0.7);
    out
}

#[cfg(test)]
mod thin_tests {
    use super::{CloudStats, DRAW_BUDGET_GPU, DRAW_BUDGET_SOFTWARE, thin_for_drawing};
    use glam::Vec3;

    fn sphere(n: usize, r: f32) -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
                let s = (1.0 - z * z).sqrt();
                let phi = k as f32 * 2.399_963;
                Vec3::new(s * phi.cos(), s * phi.sin(), z) * r + Vec3::new(10.0, -5.0, 20.0)
            })
            .collect()
    }

    fn vertices(points: &[Vec3]) -> Vec<f32> {
        points
            .iter()
            .enumerate()
            .flat_map(|(i, p)| [p.x, p.y, p.z, i as f32])
            .collect()
    }

    #[test]
    fn a_50k_sphere_is_thinned_to_about_8k_points_that_still_cover_it() {
        check_thinned_sphere(DRAW_BUDGET_GPU, 4_000..=12_000, 8.0);
    }

    #[test]
    fn on_a_software_rasteriser_to_about_3k_points_that_still_cover_it() {
        check_thinned_sphere(DRAW_BUDGET_SOFTWARE, 1_500..=4_500, 10.0);
    }

    #[test]
    fn an_outlier_keeps_its_own_cell() {
        let mut points = sphere(20_000, 48.0);
        let outlier = Vec3::new(10.0, -5.0, 20.0) + Vec3::new(0.3, 0.2, 0.1) * 48.0;
        points.insert(1234, outlier);
        let stats = CloudStats::of(&points);
        let (out, _) = thin_for_drawing(vertices(&points), &stats, DRAW_BUDGET_SOFTWARE);
        assert!(
            out.chunks_exact(4)
                .any(|v| Vec3::new(v[0], v[1], v[2]) == outlier)
        );
    }

    fn check_thinned_sphere(
        budget: super::DrawBudget,
        kept_range: std::ops::RangeInclusive<usize>,
        max_gap_deg: f32,
    ) {
        let points = sphere(50_000, 48.0);
        let stats = CloudStats::of(&points);
        let (out, kept) = thin_for_drawing(vertices(&points), &stats, budget);
        assert_eq!(out.len(), kept * 4);
        assert!(kept_range.contains(&kept), "kept {kept}");
        // Every kept point is an input point, on the sphere, in time order.
        let mut last = -1.0;
        for v in out.chunks_exact(4) {
            let p = Vec3::new(v[0], v[1], v[2]);
            assert!(((p - Vec3::new(10.0, -5.0, 20.0)).length() - 48.0).abs() < 1e-3);
            assert!(v[3] > last);
            last = v[3];
        }
        // No direction lost: every one of 100 probe directions has a kept point nearby.
        for probe in sphere(100, 1.0) {
            let d = (probe - Vec3::new(10.0, -5.0, 20.0)).normalize();
            let near = out.chunks_exact(4).any(|v| {
                let q = (Vec3::new(v[0], v[1], v[2]) - Vec3::new(10.0, -5.0, 20.0)).normalize();
                q.dot(d) > max_gap_deg.to_radians().cos()
            });
            assert!(near, "no point near {d}");
        }
    }

    #[test]
    fn small_clouds_are_drawn_whole() {
        let n = DRAW_BUDGET_GPU.max_points;
        let points = sphere(n, 48.0);
        let stats = CloudStats::of(&points);
        let (out, kept) = thin_for_drawing(vertices(&points), &stats, DRAW_BUDGET_GPU);
        assert_eq!(kept, n);
        assert_eq!(out, vertices(&points));
    }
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
    fn turbo_endpoints() {
        let lo = turbo(0.2);
        let hi = turbo(0.9);
        assert!(lo.b() > lo.r(), "dark blue start");
        assert!(hi.r() > hi.b(), "dark red end");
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
