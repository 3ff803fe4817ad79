//! 3D rendering on the GPU through egui paint callbacks (glow on both targets).
//!
//! The public surface the rest of the app relies on:
//! [`DeviceView`], [`PointCloudView`], [`PointCloud`] and [`mesh::Mesh`].
//! glam (f32) is used here only; inputs are converted from core's f64 at this boundary.
//!
//! # How it draws
//! Geometry is real GL: each view adds an `egui::PaintCallback` holding an
//! `egui_glow::CallbackFn`; the callback locks the view's GL resources (an
//! `Arc<Mutex<…>>`, created lazily in the first callback from `painter.gl()` and
//! `painter.shader_version()`, so the same shaders run on desktop GL 3.x/GLES and WebGL2),
//! clears colour and depth inside the view (scissored), draws with the depth test on, and
//! restores the state egui expects. Per frame the CPU work is O(1): a handful of uniforms; point
//! and mesh buffers are uploaded only when their generation changes. Text labels are drawn by
//! egui's painter at the projected 3D points, on top of the GL image.
//!
//! # What the app must set
//! A depth buffer: `eframe::NativeOptions { depth_buffer: 24, renderer: eframe::Renderer::Glow,
//! .. }` natively and `eframe::WebOptions { depth_buffer: 24, .. }` on the web (WebGL contexts
//! have a depth buffer by default, but say so anyway). Without one, the views still draw but
//! hidden surfaces are not removed. Call [`DeviceView::destroy`] / [`PointCloudView::destroy`]
//! from `eframe::App::on_exit` to free the GL objects.
//!
//! # Use
//! ```ignore
//! // In the app's constructor (cc: &eframe::CreationContext):
//! let mut device = DeviceView::new(cc.gl.clone());
//! let mut cloud_view = PointCloudView::new(cc.gl.clone());
//! let mut cloud = PointCloud::default();
//! cloud.set_points(mag_samples_ut); // bumps `generation`: uploaded once
//! // Each frame, inside some panel:
//! device.ui(ui, glam::Quat::from_xyzw(x, y, z, w)); // earth_from_body, NED
//! cloud_view.ui(ui, &cloud, Some(current_mag_ut));
//! // Settings persist with serde: `device.settings`, `cloud_view.settings`, and both expose
//! // `settings_ui(ui)` (also in their right-click menus) and `reset_camera()`.
//! ```
//!
//! # Frames
//! The device view's world is NED (x North, y East, z Down); the model is in the body frame
//! (x forward, y right, z down) and is placed with `earth_from_body_ned`. The point-cloud view's
//! world is the sensor frame in µT, drawn with -z up as well. See [`camera`].

pub mod camera;
mod device_view;
mod gl;
pub mod mesh;
pub mod painted;
mod pixels;
mod point_cloud_view;
mod programs;

use std::sync::Arc;

use eframe::glow;

pub use camera::OrbitCamera;
pub use device_view::{DeviceView, DeviceViewSettings};
pub use point_cloud_view::{CloudStats, PointCloudSettings, PointCloudView, PointColorMode};

/// A magnetometer point cloud (µT, body frame), with a generation counter so the GPU buffer is
/// re-uploaded only when the points change.
#[derive(Clone, Debug, Default)]
pub struct PointCloud {
    /// The points, µT.
    pub points_ut: Vec<glam::Vec3>,
    /// Optional value per point (empty, or one per point): `0..=1` is coloured through the
    /// turbo colour map (blue low, red high) whatever the view's colour mode; a negative value
    /// draws the point grey (e.g. excluded from a fit).
    pub scalars: Vec<f32>,
    /// What [`Self::scalars`] mean, for the legend (`None`: no legend), e.g.
    /// `("|residual| 0", "≥ 2 µT")` for the low and high ends.
    pub scalar_legend: Option<(String, String)>,
    /// Increment whenever `points_ut` or `scalars` change.
    pub generation: u64,
    /// The points are raw counts of unknown scale, not µT (a headerless dump): the view's
    /// labels say "counts" then.
    pub counts: bool,
    /// The sphere a calibration puts the points on, when one is known (a fit, or the
    /// calibration in force): the view's reference sphere is drawn there and labelled with its
    /// text. Without one the sphere is the points' mean distance from their bounding box's
    /// centre, and its label says so (it is not a field strength).
    pub guide: Option<GuideSphere>,
}

/// Where a calibration puts a cloud's points (see [`PointCloud::guide`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GuideSphere {
    /// The centre in the points' frame and unit (the hard iron for raw readings, the origin for
    /// calibrated ones).
    pub centre: glam::Vec3,
    /// The radius, the points' unit (the field strength).
    pub radius: f32,
    /// Its label, written as the panel that states the figure writes it (`"B = 48.66 µT"`).
    pub label: String,
}

impl PointCloud {
    /// The unit of the points for labels: `"µT"` or `"counts"`.
    pub fn unit(&self) -> &'static str {
        if self.counts { "counts" } else { "µT" }
    }

    /// Replace the points (dropping any scalars) and bump the generation.
    pub fn set_points(&mut self, points_ut: Vec<glam::Vec3>) {
        self.points_ut = points_ut;
        self.scalars.clear();
        self.generation = self.generation.wrapping_add(1);
    }

    /// Replace the points and their scalars (see [`Self::scalars`]) and bump the generation.
    pub fn set_points_with_scalars(&mut self, points_ut: Vec<glam::Vec3>, scalars: Vec<f32>) {
        self.points_ut = points_ut;
        self.scalars = scalars;
        self.generation = self.generation.wrapping_add(1);
    }
}

/// A coloured line segment in a view's world frame (device view: NED, model units, the board
/// is about 1 long; point-cloud view: sensor frame, µT).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line3 {
    /// Start.
    pub a: glam::Vec3,
    /// End.
    pub b: glam::Vec3,
    /// Colour (alpha ignored).
    pub color: egui::Color32,
}

/// Text drawn at a 3D point of a view's world frame (by egui, on top of the 3D image).
#[derive(Clone, Debug, PartialEq)]
pub struct Label3 {
    /// Where, world frame.
    pub at: glam::Vec3,
    /// What.
    pub text: String,
    /// Colour.
    pub color: egui::Color32,
}

/// Extra geometry drawn in a view: depth-tested line segments (uploaded to the GPU when
/// [`Self::generation`] changes) and text labels (drawn every frame).
///
/// Set `generation` from a counter or hash of what the lines depend on, so an unchanged overlay
/// costs nothing per frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    /// Line segments, world frame.
    pub lines: Vec<Line3>,
    /// Labels, world frame.
    pub labels: Vec<Label3>,
    /// Ellipsoids `{centre + axes · u : |u| = 1}` (centre, axes) whose outline on screen the
    /// point-cloud view's own labels (the sphere's and the current reading's) keep clear of:
    /// the solids that [`Self::push_ellipsoid_wireframe`] draws, and any other the points lie
    /// on.
    pub keep_clear: Vec<(glam::Vec3, glam::Mat3)>,
    /// Change it whenever `lines` change.
    pub generation: u64,
}

impl Overlay {
    /// Remove everything (the generation is kept; bump it yourself).
    pub fn clear(&mut self) {
        self.lines.clear();
        self.labels.clear();
        self.keep_clear.clear();
    }

    /// One segment.
    pub fn push_line(&mut self, a: glam::Vec3, b: glam::Vec3, color: egui::Color32) {
        self.lines.push(Line3 { a, b, color });
    }

    /// A label.
    pub fn push_label(&mut self, at: glam::Vec3, text: impl Into<String>, color: egui::Color32) {
        self.labels.push(Label3 {
            at,
            text: text.into(),
            color,
        });
    }

    /// A circle of `radius` around `centre` in the plane normal to `normal`, as `segments`
    /// segments (at least 3).
    pub fn push_circle(
        &mut self,
        centre: glam::Vec3,
        normal: glam::Vec3,
        radius: f32,
        color: egui::Color32,
        segments: usize,
    ) {
        let n = normal.normalize_or(glam::Vec3::Z);
        let (u, v) = n.any_orthonormal_pair();
        self.push_ellipse(centre, u * radius, v * radius, color, segments);
    }

    /// The ellipse `centre + cos t · u + sin t · v`, as `segments` segments (at least 3).
    pub fn push_ellipse(
        &mut self,
        centre: glam::Vec3,
        u: glam::Vec3,
        v: glam::Vec3,
        color: egui::Color32,
        segments: usize,
    ) {
        let n = segments.max(3);
        let point = |k: usize| {
            let t = std::f32::consts::TAU * k as f32 / n as f32;
            centre + u * t.cos() + v * t.sin()
        };
        for k in 0..n {
            self.push_line(point(k), point(k + 1), color);
        }
    }

    /// The wireframe of the ellipsoid `{centre + axes · s : |s| = 1}` (`axes` maps the unit
    /// sphere onto it; for a calibration `m_cal = S·(m − h)` the raw-space ellipsoid of field
    /// `B` is `centre = h`, `axes = B·S⁻¹`): `rings` latitude circles and as many meridians.
    /// The ellipsoid is also kept clear of by the point-cloud view's labels ([`Self::keep_clear`]).
    pub fn push_ellipsoid_wireframe(
        &mut self,
        centre: glam::Vec3,
        axes: glam::Mat3,
        color: egui::Color32,
        rings: usize,
    ) {
        self.keep_clear.push((centre, axes));
        let rings = rings.max(2);
        let segments = 48;
        for k in 1..rings {
            // Latitude circles in the sphere's xy planes.
            let lat = std::f32::consts::PI * (k as f32 / rings as f32 - 0.5);
            let (s, c) = lat.sin_cos();
            self.push_ellipse(
                centre + axes * (glam::Vec3::Z * s),
                axes * (glam::Vec3::X * c),
                axes * (glam::Vec3::Y * c),
                color,
                segments,
            );
        }
        for k in 0..rings {
            // Meridians through the poles.
            let lon = std::f32::consts::PI * k as f32 / rings as f32;
            let (s, c) = lon.sin_cos();
            self.push_ellipse(
                centre,
                axes * glam::Vec3::new(c, s, 0.0),
                axes * glam::Vec3::Z,
                color,
                segments,
            );
        }
    }

    /// Three axes from `origin` along the columns of `rotation` (x red, y green, z blue), each
    /// `length` long, with a small `x`/`y`/`z` label (prefixed by `name`) at the tips.
    pub fn push_axes(&mut self, origin: glam::Vec3, rotation: glam::Mat3, length: f32, name: &str) {
        let colors = [
            egui::Color32::from_rgb(255, 110, 100),
            egui::Color32::from_rgb(110, 230, 120),
            egui::Color32::from_rgb(120, 170, 255),
        ];
        for (i, (axis, color)) in ["x", "y", "z"].into_iter().zip(colors).enumerate() {
            let tip = origin + rotation.col(i) * length;
            self.push_line(origin, tip, color);
            self.push_label(tip * 1.06, format!("{name}{axis}"), color);
        }
    }

    /// An arrow from `from` to `to` with a small four-line head.
    pub fn push_arrow(&mut self, from: glam::Vec3, to: glam::Vec3, color: egui::Color32) {
        self.push_line(from, to, color);
        let d = to - from;
        let len = d.length();
        if !(len.is_finite() && len > 1e-6) {
            return;
        }
        let dir = d / len;
        let (u, v) = dir.any_orthonormal_pair();
        let head = len.min(1.0) * 0.12;
        for side in [u, -u, v, -v] {
            self.push_line(to, to - dir * head + side * head * 0.45, color);
        }
    }
}

/// Whether `gl` renders on a software rasteriser (llvmpipe, `SwiftShader`, …): the app then
/// draws cheaper 2D (no feathering) by default.
pub fn is_software_renderer(gl: &glow::Context) -> bool {
    gl::renderer_is_software(gl)
}

/// The app renders on a software rasteriser (set by the app from the GL renderer string, or by
/// the web crate from WebGL's debug extension): the views then draw fewer points.
static SOFTWARE_RASTERISER: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Tell the views whether they draw on a software rasteriser (see [`software_rasteriser`]).
pub fn set_software_rasteriser(software: bool) {
    SOFTWARE_RASTERISER.store(software, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the views draw on a software rasteriser.
pub fn software_rasteriser() -> bool {
    SOFTWARE_RASTERISER.load(std::sync::atomic::Ordering::Relaxed)
}

/// A view's GL resources: created in the first paint callback, drawn in every later one, freed
/// on exit.
trait GpuResources: Sized + Send + 'static {
    /// What one frame needs to draw, captured by that frame's paint callback.
    type Frame: Send + Sync + 'static;
    /// The view's name in log messages.
    const VIEW: &'static str;
    /// Create the resources (shaders, buffers) on `gl`.
    fn create(gl: &glow::Context) -> Result<Self, String>;
    /// Draw one frame.
    fn paint(&mut self, gl: &glow::Context, info: &egui::PaintCallbackInfo, frame: &Self::Frame);
    /// Free the resources.
    fn destroy(self, gl: &glow::Context);
}

/// The state of a view's GL resources.
enum GpuSlot<T> {
    /// Not created yet.
    Uninit,
    /// Created and usable.
    Ready(T),
    /// Creation failed (the reason was logged once); the view draws nothing.
    Failed,
}

/// A view's GL resources, shared with its paint callbacks.
struct Gpu<T>(Arc<std::sync::Mutex<GpuSlot<T>>>);

impl<T: GpuResources> Gpu<T> {
    fn new() -> Self {
        Self(Arc::new(std::sync::Mutex::new(GpuSlot::Uninit)))
    }

    /// The paint callback that draws `frame` in `rect`, creating the resources on first use.
    fn paint_callback(&self, rect: egui::Rect, frame: T::Frame) -> egui::PaintCallback {
        let gpu = Arc::clone(&self.0);
        let callback = eframe::egui_glow::CallbackFn::new(move |info, painter| {
            let gl = painter.gl();
            let mut slot = lock(&gpu);
            if matches!(*slot, GpuSlot::Uninit) {
                *slot = match T::create(gl) {
                    Ok(g) => GpuSlot::Ready(g),
                    Err(e) => {
                        log::error!("{}: cannot create GL resources: {e}", T::VIEW);
                        GpuSlot::Failed
                    }
                };
            }
            if let GpuSlot::Ready(g) = &mut *slot {
                g.paint(gl, &info, &frame);
            }
        });
        egui::PaintCallback {
            rect,
            callback: Arc::new(callback),
        }
    }

    /// Free the resources (drawing again later recreates them).
    fn destroy(&self, gl: Option<&Arc<glow::Context>>) {
        let mut slot = lock(&self.0);
        if let (GpuSlot::Ready(gpu), Some(gl)) =
            (std::mem::replace(&mut *slot, GpuSlot::Uninit), gl)
        {
            gpu.destroy(gl);
        }
    }
}

/// Lock a mutex, recovering the data if a previous holder panicked (a panic inside a paint
/// callback must not take every later frame down with it).
fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Orbit (drag, or one finger), zoom (scroll, a trackpad's pinch, or two fingers) and reset
/// (double-click or double tap) a camera from a view's response. Returns `true` if the user
/// reset the view.
fn camera_input(
    ui: &egui::Ui,
    response: &egui::Response,
    camera: &mut OrbitCamera,
    min_distance: f32,
    max_distance: f32,
) -> bool {
    if response.double_clicked() {
        return true;
    }
    // Two fingers that began on the view pinch-zoom it. egui also moves the pointer with the
    // first finger; that drag must not orbit the view while the user pinches.
    let pinch = ui
        .input(egui::InputState::multi_touch)
        .filter(|touch| response.rect.contains(touch.start_pos));
    if let Some(touch) = pinch {
        camera.zoom(touch.zoom_delta, min_distance, max_distance);
        return false;
    }
    if response.dragged() {
        let d = response.drag_delta();
        camera.orbit(glam::Vec2::new(d.x, d.y));
    }
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll * 0.0025).exp() * zoom;
        if (factor - 1.0).abs() > 1e-6 {
            camera.zoom(factor, min_distance, max_distance);
        }
    }
    false
}

/// egui position of a 3D point, or `None` behind the eye.
fn to_screen(clip_from_world: &glam::Mat4, p: glam::Vec3, rect: egui::Rect) -> Option<egui::Pos2> {
    camera::project_to_screen(
        clip_from_world,
        p,
        glam::Vec2::new(rect.min.x, rect.min.y),
        glam::Vec2::new(rect.width(), rect.height()),
    )
    .map(|v| egui::pos2(v.x, v.y))
}

/// How far a [`label`]'s halo reaches beyond its glyphs (points).
const LABEL_HALO_REACH: f32 = 1.0;

/// A text label with a dark halo, readable over any 3D background. The halo is five offset
/// copies of the text; on a software rasteriser, where every glyph's two triangles have a fixed
/// cost, one (a drop shadow): the labels of the two 3D views are then ~330 triangles instead of
/// ~1,000 a frame.
fn label(painter: &egui::Painter, pos: egui::Pos2, text: &str, size: f32, color: egui::Color32) {
    const R: f32 = LABEL_HALO_REACH;
    const HALO: [(f32, f32); 5] = [(-R, 0.0), (R, 0.0), (0.0, -R), (0.0, R), (R, R)];
    let font = egui::FontId::proportional(size);
    let halo = egui::Color32::from_black_alpha(190);
    let offsets = if software_rasteriser() {
        &HALO[4..]
    } else {
        &HALO[..]
    };
    for &(dx, dy) in offsets {
        painter.text(
            pos + egui::vec2(dx, dy),
            egui::Align2::CENTER_CENTER,
            text,
            font.clone(),
            halo,
        );
    }
    painter.text(pos, egui::Align2::CENTER_CENTER, text, font, color);
}

/// How a 3D view is moved with a mouse (or a trackpad), as `camera_input` and the views'
/// context menus take it.
pub const MOUSE_VIEW_HINT: &str =
    "drag: orbit · scroll: zoom · double-click: reset · right-click: options";

/// How a 3D view is moved on a touch screen, as `camera_input` takes it: one finger orbits,
/// two pinch-zoom, a double tap resets, and egui opens the context menu on a press held still
/// (its long touch).
pub const TOUCH_VIEW_HINT: &str = "drag: orbit · pinch: zoom · double-tap: reset · hold: options";

fn touch_hints_id() -> egui::Id {
    egui::Id::unique("imulab_touch_hints")
}

/// Say whether the views' hints name touch gestures (a layout made for a finger) or mouse
/// actions, from this frame on.
pub fn set_touch_hints(ctx: &egui::Context, touch: bool) {
    ctx.data_mut(|d| d.insert_temp(touch_hints_id(), touch));
}

/// The hint of how a 3D view is moved: [`TOUCH_VIEW_HINT`] after [`set_touch_hints`] with
/// `true`, else [`MOUSE_VIEW_HINT`].
pub fn view_hint(ctx: &egui::Context) -> &'static str {
    if ctx
        .data(|d| d.get_temp::<bool>(touch_hints_id()))
        .unwrap_or(false)
    {
        TOUCH_VIEW_HINT
    } else {
        MOUSE_VIEW_HINT
    }
}

/// A short hint in the bottom-left corner of a view: as many of its ` · `-separated parts as
/// fit in the view's width (a hint cut at the view's edge reads as a fault), noted for the
/// layout report. Returns where it went, so that labels can keep clear of it.
fn hint(painter: &egui::Painter, rect: egui::Rect, text: &str) -> Option<egui::Rect> {
    let colour = egui::Color32::from_white_alpha(90);
    let room = rect.width() - 16.0;
    let mut shown = text;
    loop {
        let galley =
            painter.layout_no_wrap(shown.to_owned(), egui::FontId::proportional(12.0), colour);
        if galley.size().x <= room {
            let at = rect.left_bottom() + egui::vec2(8.0, -6.0 - galley.size().y);
            let placed = egui::Rect::from_min_size(at, galley.size());
            painter.galley(at, galley, colour);
            painted::note(painter, rect, shown, placed);
            return Some(placed);
        }
        shown = &shown[..shown.rfind(" · ")?];
    }
}

/// An overlay's line segments as the GPU takes them, shared with the paint callbacks.
struct OverlayLines {
    key: (u64, usize),
    segments: Vec<(glam::Vec3, glam::Vec3, glam::Vec3)>,
}

/// A view's copy of its overlay's lines, rebuilt only when the overlay's generation or size
/// changes.
#[derive(Default)]
struct OverlayCache {
    lines: Option<Arc<OverlayLines>>,
}

impl OverlayCache {
    fn sync(&mut self, overlay: &Overlay) -> Option<Arc<OverlayLines>> {
        if overlay.lines.is_empty() {
            self.lines = None;
            return None;
        }
        let key = (overlay.generation, overlay.lines.len());
        if self.lines.as_ref().is_none_or(|l| l.key != key) {
            let rgb = |c: egui::Color32| {
                glam::Vec3::new(
                    f32::from(c.r()) / 255.0,
                    f32::from(c.g()) / 255.0,
                    f32::from(c.b()) / 255.0,
                )
            };
            let segments = overlay
                .lines
                .iter()
                .filter(|l| l.a.is_finite() && l.b.is_finite())
                .map(|l| (l.a, l.b, rgb(l.color)))
                .collect();
            self.lines = Some(Arc::new(OverlayLines { key, segments }));
        }
        self.lines.clone()
    }
}

/// The GPU side of an overlay: one `GL_LINES` geometry, re-uploaded when the lines change.
#[derive(Default)]
struct OverlayGpu {
    uploaded: Option<((u64, usize), gl::Geometry)>,
}

impl OverlayGpu {
    fn draw(
        &mut self,
        gl: &glow::Context,
        program: &programs::MeshProgram,
        lighting: &programs::Lighting,
        lines: Option<&OverlayLines>,
    ) {
        let Some(lines) = lines else {
            return;
        };
        if self.uploaded.as_ref().is_none_or(|(k, _)| *k != lines.key) {
            if let Some((_, old)) = self.uploaded.take() {
                old.destroy(gl);
            }
            match programs::upload_lines(gl, &lines.segments) {
                Ok(g) => self.uploaded = Some((lines.key, g)),
                Err(e) => log::error!("cannot upload overlay lines: {e}"),
            }
        }
        if let Some((_, g)) = &self.uploaded {
            program.draw(gl, lighting, &glam::Mat4::IDENTITY, false, g);
        }
    }

    fn destroy(self, gl: &glow::Context) {
        if let Some((_, g)) = self.uploaded {
            g.destroy(gl);
        }
    }
}

/// Draw an overlay's labels (and, without GL, its lines) with egui's painter.
fn paint_overlay_2d(
    placer: &mut painted::Placer<'_>,
    clip_from_world: &glam::Mat4,
    scene: egui::Rect,
    overlay: &Overlay,
    with_lines: bool,
) {
    if with_lines {
        // Clipped to the scene like the GL drawing they stand in for.
        let painter = placer.painter().with_clip_rect(scene);
        for l in &overlay.lines {
            if let (Some(a), Some(b)) = (
                to_screen(clip_from_world, l.a, scene),
                to_screen(clip_from_world, l.b, scene),
            ) {
                painter.line_segment([a, b], egui::Stroke::new(1.0, l.color));
            }
        }
    }
    for l in &overlay.labels {
        if let Some(p) = to_screen(clip_from_world, l.at, scene) {
            placer.place_near(p, &l.text, 13.0, l.color);
        }
    }
}
