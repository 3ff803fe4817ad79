//! The device view: the model rotating with `earth_from_body_ned` over an earth-frame grid and
//! compass rose, with the body axes as coloured arrows.
//!
//! World frame NED (x North, y East, z Down). The model is unit-sized in the body frame; the
//! grid and rose lie on a horizontal "floor" below it.

use std::sync::Arc;

use eframe::egui_glow::ShaderVersion;
use eframe::glow;
use glam::{Mat4, Quat, Vec3};

use super::camera::{OrbitCamera, UP_Z_DOWN, camera_light_direction};
use super::gl::{self, Geometry, ShadowStage};
use super::mesh::Mesh;
use super::painted::Placer;
use super::programs::{self, Lighting, MeshProgram, srgb, srgb_encoded};
use super::{
    Gpu, GpuResources, Overlay, OverlayCache, OverlayGpu, OverlayLines, camera_input, hint,
    paint_overlay_2d, to_screen,
};

/// Height of the floor (grid and rose) below the model centre, in model units (z down).
const FLOOR_Z: f32 = 0.8;
const GRID_HALF: f32 = 1.5;
const GRID_STEP: f32 = 0.25;
const ROSE_RADIUS: f32 = 0.95;
const LABEL_RADIUS: f32 = 1.14;
const AXIS_LENGTH: f32 = 0.75;
/// The flattened model (shadow) lies this high, just above the rose (z down).
const SHADOW_Z: f32 = FLOOR_Z - 0.012;
/// Bounds everything drawn (for the near/far planes).
const SCENE_RADIUS: f32 = 2.2;

/// What the device view shows (persist it with the app's settings).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[expect(clippy::struct_excessive_bools, reason = "independent on/off switches")]
pub struct DeviceViewSettings {
    /// The earth-frame grid on the floor.
    pub show_grid: bool,
    /// The compass rose and N/E/S/W labels.
    pub show_compass: bool,
    /// The body axes arrows.
    pub show_axes: bool,
    /// Text labels (x/y/z, N/E/S/W).
    pub show_labels: bool,
    /// The model's shadow on the floor (two extra passes over the floor area).
    pub shadow: bool,
    /// A vertical gradient behind the scene (one extra pass over the whole view) instead of a
    /// flat clear colour.
    pub gradient_background: bool,
}

impl Default for DeviceViewSettings {
    fn default() -> Self {
        Self {
            show_grid: true,
            show_compass: true,
            show_axes: true,
            show_labels: true,
            shadow: true,
            gradient_background: false,
        }
    }
}

/// The central 3D view: the device model rotating with `earth_from_body`, an earth-frame grid
/// and a compass rose.
pub struct DeviceView {
    gl: Option<Arc<glow::Context>>,
    gpu: Gpu<DeviceGpu>,
    model: Arc<Mesh>,
    model_generation: u64,
    /// Whether `model` is closed and consistently wound ([`Mesh::is_closed`]: its back faces
    /// are then culled), found once when the model is set, not in the paint callback.
    model_closed: bool,
    overlay_cache: OverlayCache,
    /// What is shown.
    pub settings: DeviceViewSettings,
    /// The orbit camera (drag, scroll, double-click to reset).
    pub camera: OrbitCamera,
    /// Ghost models (other filters' orientations): `earth_from_body` NED and an RGB colour.
    ghosts: Vec<(Quat, [u8; 3])>,
}

/// Opacity of a ghost model.
const GHOST_ALPHA: f32 = 0.35;

/// Everything the paint callback needs for one frame (cheap to clone: matrices and Arcs).
struct DeviceFrame {
    lighting: Lighting,
    world_from_body: Mat4,
    settings: DeviceViewSettings,
    model: Arc<Mesh>,
    model_generation: u64,
    model_closed: bool,
    overlay: Option<Arc<OverlayLines>>,
    /// Ghost models: `world_from_body` and a premultiplied RGBA tint.
    ghosts: Vec<(Mat4, glam::Vec4)>,
}

impl DeviceView {
    /// Create the view. `gl` is `None` where no OpenGL context exists (UI tests): the view then
    /// draws a placeholder.
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        let model = Mesh::circuit_board();
        Self {
            gl,
            gpu: Gpu::new(),
            model_closed: model.is_closed(),
            model: Arc::new(model),
            model_generation: 0,
            overlay_cache: OverlayCache::default(),
            settings: DeviceViewSettings::default(),
            camera: Self::default_camera(),
            ghosts: Vec::new(),
        }
    }

    /// Ghost models to draw beside the device from the next frame on: each an
    /// `earth_from_body_ned` (non-finite ones are skipped) and an RGB colour; translucent, the
    /// same model.
    pub fn set_ghosts(&mut self, ghosts: Vec<(Quat, [u8; 3])>) {
        self.ghosts = ghosts;
    }

    /// Replace the device model (the default is a procedural circuit board). The mesh is drawn
    /// as given (body frame; [`Mesh::from_obj_bytes`] already centres and unit-scales); any
    /// inconsistency in its arrays is repaired, never a panic.
    pub fn set_model(&mut self, mesh: Mesh) {
        let mesh = mesh.repaired();
        self.model_closed = mesh.is_closed();
        self.model = Arc::new(mesh);
        self.model_generation += 1;
    }

    /// Go back to the procedural circuit board.
    pub fn reset_model(&mut self) {
        self.set_model(Mesh::circuit_board());
    }

    /// The model currently shown.
    pub fn model(&self) -> &Mesh {
        &self.model
    }

    /// Put the camera back to the default view.
    pub fn reset_camera(&mut self) {
        self.camera = Self::default_camera();
    }

    /// From south-west above, aimed between the model and the floor so both fill the view.
    pub fn default_camera() -> OrbitCamera {
        OrbitCamera {
            target: Vec3::new(0.0, 0.0, FLOOR_Z * 0.35),
            ..OrbitCamera::default()
        }
    }

    /// Free the GL resources (call from `eframe::App::on_exit`). Drawing again later recreates
    /// them.
    pub fn destroy(&mut self) {
        self.gpu.destroy(self.gl.as_ref());
    }

    /// Check boxes for [`DeviceViewSettings`] and a camera reset (also in the view's
    /// right-click menu).
    pub fn settings_ui(&mut self, ui: &mut egui::Ui) {
        ui.checkbox(&mut self.settings.show_grid, "Grid");
        ui.checkbox(&mut self.settings.show_compass, "Compass rose");
        ui.checkbox(&mut self.settings.show_axes, "Body axes");
        ui.checkbox(&mut self.settings.show_labels, "Labels");
        ui.checkbox(&mut self.settings.shadow, "Shadow");
        ui.checkbox(
            &mut self.settings.gradient_background,
            "Gradient background",
        );
        if ui.button("Reset camera").clicked() {
            self.reset_camera();
        }
    }

    /// Draw the view filling `ui`'s available rectangle. `earth_from_body_ned` maps body-frame
    /// vectors to NED earth-frame vectors (a non-finite or zero quaternion shows identity).
    pub fn ui(&mut self, ui: &mut egui::Ui, earth_from_body_ned: Quat) -> egui::Response {
        self.ui_with_overlay(ui, earth_from_body_ned, &Overlay::default())
    }

    /// [`Self::ui`] with extra lines and labels in the world frame (NED, model units: the
    /// board is about 1 long, the floor is 0.8 below its centre).
    pub fn ui_with_overlay(
        &mut self,
        ui: &mut egui::Ui,
        earth_from_body_ned: Quat,
        overlay: &Overlay,
    ) -> egui::Response {
        let overlay_lines = self.overlay_cache.sync(overlay);
        let size = ui.available_size();
        let size = if size.is_finite() {
            size.max(egui::vec2(32.0, 32.0))
        } else {
            egui::vec2(400.0, 300.0)
        };
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        if camera_input(ui, &response, &mut self.camera, 1.2, 12.0) {
            self.reset_camera();
        }
        let q = if earth_from_body_ned.is_finite() && earth_from_body_ned.length_squared() > 1e-12 {
            earth_from_body_ned.normalize()
        } else {
            Quat::IDENTITY
        };
        let world_from_body = Mat4::from_quat(q);
        let clip_from_world = self.clip_from_world(rect);

        if ui.is_rect_visible(rect) {
            let painter = ui.painter_at(rect);
            if self.gl.is_some() {
                let frame = DeviceFrame {
                    lighting: Lighting {
                        clip_from_world,
                        eye: self.camera.eye(),
                        light_dir: camera_light_direction(&self.camera),
                        up: UP_Z_DOWN,
                    },
                    world_from_body,
                    settings: self.settings,
                    model: Arc::clone(&self.model),
                    model_generation: self.model_generation,
                    model_closed: self.model_closed,
                    overlay: overlay_lines,
                    ghosts: self
                        .ghosts
                        .iter()
                        .filter(|(g, _)| g.is_finite() && g.length_squared() > 1e-12)
                        .map(|(g, [r, gr, b])| {
                            let c = glam::Vec3::new(f32::from(*r), f32::from(*gr), f32::from(*b))
                                / 255.0
                                * GHOST_ALPHA;
                            (Mat4::from_quat(g.normalize()), c.extend(GHOST_ALPHA))
                        })
                        .collect(),
                };
                painter.add(self.gpu.paint_callback(rect, frame));
            } else {
                self.placeholder(&painter, rect, &clip_from_world, q);
                for (g, [r, gr, b]) in &self.ghosts {
                    if g.is_finite() && g.length_squared() > 1e-12 {
                        outline(
                            &painter,
                            rect,
                            &clip_from_world,
                            g.normalize(),
                            egui::Color32::from_rgb(*r, *gr, *b),
                        );
                    }
                }
            }
            // The hint first, so that the labels keep off it.
            let hint_rect = hint(&painter, rect, crate::render::view_hint(ui.ctx()));
            let mut placer = Placer::new(&painter, rect, hint_rect.into_iter().collect());
            self.labels(&mut placer, rect, &clip_from_world, q);
            paint_overlay_2d(
                &mut placer,
                &clip_from_world,
                rect,
                overlay,
                self.gl.is_none(),
            );
        }
        crate::panels::context_menu(&response, &mut |ui| self.settings_ui(ui));
        response
    }

    /// The projection of the scene drawn into `rect`. A view narrower than it is high (a
    /// tablet's column, the Learn mode's two views side by side) sees as far across as a
    /// square one: the camera is framed for the height, and would cut the model and the
    /// compass at the sides.
    fn clip_from_world(&self, rect: egui::Rect) -> Mat4 {
        let aspect = rect.width() / rect.height();
        self.camera
            .fitting_width(aspect)
            .clip_from_world(aspect, SCENE_RADIUS)
    }

    fn labels(&self, placer: &mut Placer<'_>, rect: egui::Rect, clip_from_world: &Mat4, q: Quat) {
        if !self.settings.show_labels {
            return;
        }
        if self.settings.show_compass {
            for (text, dir, color) in [
                ("N", Vec3::X, egui::Color32::from_rgb(255, 90, 80)),
                ("E", Vec3::Y, egui::Color32::from_gray(225)),
                ("S", Vec3::NEG_X, egui::Color32::from_gray(225)),
                ("W", Vec3::NEG_Y, egui::Color32::from_gray(225)),
            ] {
                let p = dir * LABEL_RADIUS + Vec3::Z * FLOOR_Z;
                if let Some(s) = to_screen(clip_from_world, p, rect) {
                    placer.place_near(s, text, 17.0, color);
                }
            }
        }
        if self.settings.show_axes {
            for (text, dir, color) in [
                ("x", Vec3::X, egui::Color32::from_rgb(255, 110, 100)),
                ("y", Vec3::Y, egui::Color32::from_rgb(110, 230, 120)),
                ("z", Vec3::Z, egui::Color32::from_rgb(120, 170, 255)),
            ] {
                let p = q * (dir * (AXIS_LENGTH + 0.1));
                if let Some(s) = to_screen(clip_from_world, p, rect) {
                    placer.place_near(s, text, 18.0, color);
                }
            }
        }
    }

    /// Without GL: a 2D wireframe of the same scene, so UI tests and broken drivers still
    /// show something meaningful.
    fn placeholder(
        &self,
        painter: &egui::Painter,
        rect: egui::Rect,
        clip_from_world: &Mat4,
        q: Quat,
    ) {
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(24, 27, 32));
        let line = |a: Vec3, b: Vec3, color: egui::Color32, width: f32| {
            if let (Some(sa), Some(sb)) = (
                to_screen(clip_from_world, a, rect),
                to_screen(clip_from_world, b, rect),
            ) {
                painter.line_segment([sa, sb], egui::Stroke::new(width, color));
            }
        };
        if self.settings.show_grid {
            let g = GRID_HALF;
            let mut t = -g;
            while t <= g + 1e-3 {
                let c = egui::Color32::from_gray(60);
                line(Vec3::new(t, -g, FLOOR_Z), Vec3::new(t, g, FLOOR_Z), c, 1.0);
                line(Vec3::new(-g, t, FLOOR_Z), Vec3::new(g, t, FLOOR_Z), c, 1.0);
                t += GRID_STEP * 2.0;
            }
        }
        // Board outline.
        let (hx, hy) = (0.5, 0.31);
        let corners =
            [(hx, hy), (hx, -hy), (-hx, -hy), (-hx, hy)].map(|(x, y)| q * Vec3::new(x, y, 0.0));
        for k in 0..4 {
            line(
                corners[k],
                corners[(k + 1) % 4],
                egui::Color32::from_rgb(60, 170, 90),
                2.0,
            );
        }
        if self.settings.show_axes {
            for (dir, color) in [
                (Vec3::X, egui::Color32::from_rgb(230, 70, 60)),
                (Vec3::Y, egui::Color32::from_rgb(70, 190, 90)),
                (Vec3::Z, egui::Color32::from_rgb(70, 120, 230)),
            ] {
                line(Vec3::ZERO, q * (dir * AXIS_LENGTH), color, 3.0);
            }
        }
        painter.text(
            rect.center_top() + egui::vec2(0.0, 8.0),
            egui::Align2::CENTER_TOP,
            "3D view (no OpenGL: wireframe preview)",
            egui::FontId::proportional(12.0),
            egui::Color32::from_gray(150),
        );
    }
}

/// A board outline at `q` (the no-GL placeholder of a ghost model).
fn outline(
    painter: &egui::Painter,
    rect: egui::Rect,
    clip_from_world: &Mat4,
    q: Quat,
    color: egui::Color32,
) {
    let (hx, hy) = (0.5, 0.31);
    let corners =
        [(hx, hy), (hx, -hy), (-hx, -hy), (-hx, hy)].map(|(x, y)| q * Vec3::new(x, y, 0.0));
    for k in 0..4 {
        if let (Some(a), Some(b)) = (
            to_screen(clip_from_world, corners[k], rect),
            to_screen(clip_from_world, corners[(k + 1) % 4], rect),
        ) {
            painter.line_segment([a, b], egui::Stroke::new(1.5, color));
        }
    }
}

/// The GL side of the device view.
struct DeviceGpu {
    version: ShaderVersion,
    program: MeshProgram,
    background: Geometry,
    grid: Geometry,
    rose: Geometry,
    axes: Geometry,
    /// The uploaded model: its generation, geometry and whether it is closed (drawn with back
    /// faces culled, about half the triangles a software rasteriser fills).
    model: Option<(u64, Geometry, bool)>,
    /// The model's bounding box, whose flattened image is the shadow (12 triangles instead of
    /// the whole model a second time).
    shadow_box: Option<Geometry>,
    overlay: OverlayGpu,
}

/// sRGB colours of the scene.
mod colors {
    pub const BG_TOP: u32 = 0x2e_3540;
    pub const BG_BOTTOM: u32 = 0x11_1419;
    /// Without the gradient: between its two ends.
    pub const BG_FLAT: u32 = 0x1b_2027;
    pub const GRID: u32 = 0x4f_5968;
    pub const GRID_MAIN: u32 = 0x7d_8998;
    pub const GRID_FADE: u32 = 0x1d_2127;
    pub const ROSE_LIGHT: u32 = 0xa9_b1bb;
    pub const ROSE_DARK: u32 = 0x5a_636e;
    pub const ROSE_NORTH_LIGHT: u32 = 0xd8_3a30;
    pub const ROSE_NORTH_DARK: u32 = 0x82_1d17;
    pub const ROSE_MINOR: u32 = 0x4a_525c;
    pub const ROSE_RING: u32 = 0x7d_8792;
    pub const AXIS_X: u32 = 0xe2_3d32;
    pub const AXIS_Y: u32 = 0x32_b84c;
    pub const AXIS_Z: u32 = 0x2f_73e8;
}

impl GpuResources for DeviceGpu {
    type Frame = DeviceFrame;
    const VIEW: &'static str = "device view";

    fn create(gl: &glow::Context) -> Result<Self, String> {
        let version = ShaderVersion::get(gl);
        let program = MeshProgram::new(gl, version)?;
        let background = programs::upload_background(
            gl,
            srgb_encoded(colors::BG_TOP),
            srgb_encoded(colors::BG_BOTTOM),
        )?;
        let grid = programs::upload_graded_lines(gl, &grid_segments())?;
        let rose = programs::upload_mesh(gl, &compass_rose())?;
        let axes = programs::upload_mesh(gl, &body_axes())?;
        Ok(Self {
            version,
            program,
            background,
            grid,
            rose,
            axes,
            model: None,
            shadow_box: None,
            overlay: OverlayGpu::default(),
        })
    }

    fn paint(&mut self, gl: &glow::Context, info: &egui::PaintCallbackInfo, frame: &DeviceFrame) {
        if self
            .model
            .as_ref()
            .is_none_or(|(g, _, _)| *g != frame.model_generation)
        {
            if let Some((_, old, _)) = self.model.take() {
                old.destroy(gl);
            }
            if let Some(old) = self.shadow_box.take() {
                old.destroy(gl);
            }
            match programs::upload_mesh(gl, &frame.model) {
                Ok(g) => {
                    self.model = Some((frame.model_generation, g, frame.model_closed));
                }
                Err(e) => log::error!("device view: cannot upload the model: {e}"),
            }
            let finite = frame.model.positions.iter().filter(|p| p.is_finite());
            let (min, max) = finite.fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            );
            if min.cmple(max).all() {
                match programs::upload_mesh(gl, &Mesh::cuboid(min, max, Vec3::ZERO)) {
                    Ok(g) => self.shadow_box = Some(g),
                    Err(e) => log::error!("device view: cannot upload the shadow: {e}"),
                }
            }
        }
        let bg = srgb_encoded(if frame.settings.gradient_background {
            colors::BG_BOTTOM
        } else {
            colors::BG_FLAT
        });
        if !gl::begin_3d(gl, info, self.version, Some(bg)) {
            return;
        }
        let p = &self.program;
        let lighting = &frame.lighting;
        p.bind(gl, lighting);

        if frame.settings.gradient_background {
            p.draw_screen_quad(gl, lighting, &self.background);
        }

        if frame.settings.show_grid {
            p.draw(gl, lighting, &Mat4::IDENTITY, false, &self.grid);
        }
        if frame.settings.show_compass {
            p.draw(gl, lighting, &Mat4::IDENTITY, false, &self.rose);
        }
        if let Some((_, model, closed)) = &self.model {
            if frame.settings.shadow
                && let Some(shadow_box) = &self.shadow_box
            {
                // A soft planar shadow straight down onto the floor: the model's bounding box
                // flattened onto one plane, darkening each covered pixel once (its triangles
                // all lie at the same depth, so with `LESS` only the first one per pixel
                // passes).
                let flatten = Mat4::from_cols(
                    glam::Vec4::X,
                    glam::Vec4::Y,
                    glam::Vec4::ZERO,
                    glam::Vec4::new(0.0, 0.0, SHADOW_Z, 1.0),
                );
                gl::set_shadow_stage(gl, ShadowStage::Darken);
                p.set_tint(gl, glam::Vec4::new(0.0, 0.0, 0.0, 0.38));
                p.draw(
                    gl,
                    lighting,
                    &(flatten * frame.world_from_body),
                    false,
                    shadow_box,
                );
                p.set_tint(gl, glam::Vec4::ONE);
                gl::set_shadow_stage(gl, ShadowStage::Off);
            }
            let reflected = frame.world_from_body.determinant() < 0.0;
            gl::set_back_face_culling(gl, *closed, reflected);
            p.draw(gl, lighting, &frame.world_from_body, true, model);
            if !frame.ghosts.is_empty() {
                // Ghosts after the opaque scene: blended, depth tested, not written.
                gl::set_ghost_stage(gl, true);
                for (world_from_body, tint) in &frame.ghosts {
                    p.set_tint(gl, *tint);
                    p.draw(gl, lighting, world_from_body, true, model);
                }
                p.set_tint(gl, glam::Vec4::ONE);
                gl::set_ghost_stage(gl, false);
            }
            gl::set_back_face_culling(gl, false, false);
        }
        if frame.settings.show_axes {
            p.draw(gl, lighting, &frame.world_from_body, true, &self.axes);
        }
        self.overlay.draw(gl, p, lighting, frame.overlay.as_deref());
        gl::end_3d(gl, info, self.version);
    }

    fn destroy(self, gl: &glow::Context) {
        self.program.destroy(gl);
        self.background.destroy(gl);
        self.grid.destroy(gl);
        self.rose.destroy(gl);
        self.axes.destroy(gl);
        self.overlay.destroy(gl);
        if let Some(b) = self.shadow_box {
            b.destroy(gl);
        }
        if let Some((_, m, _)) = self.model {
            m.destroy(gl);
        }
    }
}

/// The floor grid as line segments, fading out towards its edge; the N–S and E–W lines
/// through the centre are brighter. Each line is four segments with a colour per end (the
/// fade interpolated along them): on a software rasteriser every line segment has a fixed
/// cost, so 104 segments cost a quarter of the 416 that a colour per segment needed.
fn grid_segments() -> Vec<(Vec3, Vec3, Vec3, Vec3)> {
    let (grid, main, fade) = (
        srgb_encoded(colors::GRID),
        srgb_encoded(colors::GRID_MAIN),
        srgb_encoded(colors::GRID_FADE),
    );
    let n = (GRID_HALF / GRID_STEP).round() as i32;
    let pieces = 4;
    let mut out = Vec::new();
    for k in -n..=n {
        let t = k as f32 * GRID_STEP;
        let base = if k == 0 { main } else { grid };
        let color_at = |p: Vec3| {
            let r = (p.x * p.x + p.y * p.y).sqrt() / (GRID_HALF * 1.3);
            base.lerp(fade, r.clamp(0.0, 1.0).powf(1.6))
        };
        for along_x in [true, false] {
            for s in 0..pieces {
                let a = -GRID_HALF + 2.0 * GRID_HALF * s as f32 / pieces as f32;
                let b = -GRID_HALF + 2.0 * GRID_HALF * (s + 1) as f32 / pieces as f32;
                let (pa, pb) = if along_x {
                    (Vec3::new(a, t, FLOOR_Z), Vec3::new(b, t, FLOOR_Z))
                } else {
                    (Vec3::new(t, a, FLOOR_Z), Vec3::new(t, b, FLOOR_Z))
                };
                out.push((pa, color_at(pa), pb, color_at(pb)));
            }
        }
    }
    out
}

/// The compass rose on the floor: four main points (North red), four minor ones, a ring.
/// Drawn unlit (gamma-encoded colours): it lies flat, and per-pixel lighting over its whole
/// disc is the costliest part of the floor on a software rasteriser.
fn compass_rose() -> Mesh {
    let z = FLOOR_Z - 0.004; // just above the grid (z down)
    let up = Vec3::NEG_Z;
    let mut m = Mesh::default();
    let mut tri = |a: Vec3, b: Vec3, c: Vec3, color: Vec3| {
        let base = m.positions.len() as u32;
        for p in [a, b, c] {
            m.positions.push(Vec3::new(p.x, p.y, z));
            m.normals.push(up);
            m.colors.push(color);
        }
        m.indices.extend_from_slice(&[base, base + 1, base + 2]);
    };
    let centre = Vec3::ZERO;
    for (k, dir) in [Vec3::X, Vec3::Y, Vec3::NEG_X, Vec3::NEG_Y]
        .into_iter()
        .enumerate()
    {
        let side = Vec3::new(-dir.y, dir.x, 0.0); // 90° clockwise seen from above
        let (light, dark) = if k == 0 {
            (
                srgb_encoded(colors::ROSE_NORTH_LIGHT),
                srgb_encoded(colors::ROSE_NORTH_DARK),
            )
        } else {
            (
                srgb_encoded(colors::ROSE_LIGHT),
                srgb_encoded(colors::ROSE_DARK),
            )
        };
        let tip = dir * ROSE_RADIUS;
        let w = 0.11;
        tri(centre, tip, (dir + side) * w, light);
        tri(centre, tip, (dir - side) * w, dark);
    }
    let minor = srgb_encoded(colors::ROSE_MINOR);
    for k in 0..4 {
        let a = (45.0 + 90.0 * k as f32).to_radians();
        let dir = Vec3::new(a.cos(), a.sin(), 0.0);
        let side = Vec3::new(-dir.y, dir.x, 0.0);
        let tip = dir * ROSE_RADIUS * 0.5;
        tri(centre, tip, (dir + side) * 0.07, minor * 1.25);
        tri(centre, tip, (dir - side) * 0.07, minor);
    }
    let ring = srgb_encoded(colors::ROSE_RING);
    let (r0, r1) = (ROSE_RADIUS * 0.86, ROSE_RADIUS * 0.885);
    let segs = 96;
    for k in 0..segs {
        let a0 = k as f32 / segs as f32 * std::f32::consts::TAU;
        let a1 = (k + 1) as f32 / segs as f32 * std::f32::consts::TAU;
        let p = |r: f32, a: f32| Vec3::new(r * a.cos(), r * a.sin(), 0.0);
        tri(p(r0, a0), p(r1, a0), p(r1, a1), ring);
        tri(p(r0, a0), p(r1, a1), p(r0, a1), ring);
    }
    // Ticks every 30°, outside the ring.
    for k in 0..12 {
        if k % 3 == 0 {
            continue;
        }
        let a = (k as f32 * 30.0).to_radians();
        let dir = Vec3::new(a.cos(), a.sin(), 0.0);
        let side = Vec3::new(-dir.y, dir.x, 0.0) * 0.008;
        let (p0, p1) = (dir * r1, dir * (r1 + 0.06));
        tri(p0 - side, p1 - side, p1 + side, ring);
        tri(p0 - side, p1 + side, p0 + side, ring);
    }
    m
}

/// The body axes as arrows from the model centre: x red, y green, z blue.
fn body_axes() -> Mesh {
    let mut m = Mesh::default();
    let r = 0.013;
    m.append(&Mesh::arrow_x(AXIS_LENGTH, r, srgb(colors::AXIS_X)));
    m.append(
        &Mesh::arrow_x(AXIS_LENGTH, r, srgb(colors::AXIS_Y))
            .rotated(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
    );
    m.append(
        &Mesh::arrow_x(AXIS_LENGTH, r, srgb(colors::AXIS_Z))
            .rotated(Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2)),
    );
    m.append(&Mesh::sphere(r * 2.2, 8, 12, srgb(0xe0_e0e0)));
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_point_along_body_axes() {
        let m = body_axes();
        let tip = |color: u32| {
            let c = srgb(color);
            m.positions
                .iter()
                .zip(&m.colors)
                .filter(|(_, k)| **k == c)
                .map(|(p, _)| *p)
                .max_by(|a, b| a.length().total_cmp(&b.length()))
                .expect("arrow present")
        };
        assert!((tip(colors::AXIS_X).normalize() - Vec3::X).length() < 1e-3);
        assert!((tip(colors::AXIS_Y).normalize() - Vec3::Y).length() < 1e-3);
        assert!((tip(colors::AXIS_Z).normalize() - Vec3::Z).length() < 1e-3);
    }

    #[test]
    fn rose_north_is_red_and_on_the_floor() {
        let m = compass_rose();
        let north_tip = m
            .positions
            .iter()
            .zip(&m.colors)
            .max_by(|a, b| a.0.x.total_cmp(&b.0.x))
            .expect("vertices");
        assert!(north_tip.1.x > north_tip.1.y * 3.0, "red");
        assert!(m.positions.iter().all(|p| (p.z - FLOOR_Z).abs() < 0.01));
    }

    /// The compass rose and its N/E/S/W labels, seen from the default camera, lie inside the
    /// view at the shapes the views take: a laptop's, a phone's, a tablet's column (the
    /// Gyro & accel page) and one of the Learn mode's two views side by side on a tablet.
    #[test]
    fn the_compass_and_its_labels_are_inside_the_view_at_every_shape() {
        let view = DeviceView::new(None);
        let ring = (0..48).map(|k| {
            let a = std::f32::consts::TAU * k as f32 / 48.0;
            Vec3::new(a.cos(), a.sin(), 0.0)
        });
        let points: Vec<Vec3> = ring
            .map(|d| d * ROSE_RADIUS + Vec3::Z * FLOOR_Z)
            .chain(
                [Vec3::X, Vec3::Y, Vec3::NEG_X, Vec3::NEG_Y]
                    .map(|d| d * LABEL_RADIUS + Vec3::Z * FLOOR_Z),
            )
            .collect();
        for (w, h) in [
            (930.0, 650.0),
            (390.0, 590.0),
            (470.0, 1000.0),
            (190.0, 930.0),
        ] {
            let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(w, h));
            let clip_from_world = view.clip_from_world(rect);
            for p in &points {
                let s = to_screen(&clip_from_world, *p, rect).expect("in front of the camera");
                assert!(
                    rect.contains(s),
                    "{w}×{h}: the floor point {p} at {s:?}, outside {rect:?}"
                );
            }
        }
    }

    #[test]
    fn placeholder_view_without_gl_does_not_panic() {
        let mut view = DeviceView::new(None);
        let ctx = egui::Context::default();
        for q in [
            Quat::IDENTITY,
            Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
            Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        ] {
            let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
                let _ = view.ui(ui, q);
            });
            out.textures_delta.clear();
        }
        view.destroy();
        view.set_model(Mesh::default());
        assert!(view.model().is_empty());
    }
}
