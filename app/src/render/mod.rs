//! 3D rendering on the GPU through egui paint callbacks (glow on both targets).
//!
//! Owned by the render work of issue 2. Public surface the rest of the app relies on:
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
    /// Increment whenever `points_ut` changes.
    pub generation: u64,
}

impl PointCloud {
    /// Replace the points and bump the generation.
    pub fn set_points(&mut self, points_ut: Vec<glam::Vec3>) {
        self.points_ut = points_ut;
        self.generation = self.generation.wrapping_add(1);
    }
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

/// Orbit (drag), zoom (scroll or pinch) and reset (double-click) a camera from a view's
/// response. Returns `true` if the user reset the view.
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
    if response.dragged() {
        let d = response.drag_delta();
        camera.orbit(glam::Vec2::new(d.x, d.y));
    }
    if response.hovered() {
        let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll * 0.0025).exp() * pinch;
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

/// A text label with a dark halo, readable over any 3D background.
fn label(painter: &egui::Painter, pos: egui::Pos2, text: &str, size: f32, color: egui::Color32) {
    let font = egui::FontId::proportional(size);
    let halo = egui::Color32::from_black_alpha(190);
    for (dx, dy) in [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (1.0, 1.0)] {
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

/// A short hint in the bottom-left corner of a view.
fn hint(painter: &egui::Painter, rect: egui::Rect, text: &str) {
    painter.text(
        rect.left_bottom() + egui::vec2(8.0, -6.0),
        egui::Align2::LEFT_BOTTOM,
        text,
        egui::FontId::proportional(11.0),
        egui::Color32::from_white_alpha(90),
    );
}
