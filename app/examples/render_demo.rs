//! A small native demo of the 3D views: the device rotating slowly and a 50,000-point synthetic
//! magnetometer ellipsoid (hard-iron offset, soft-iron distortion, noise).
//!
//! `cargo run -p imulab_app --example render_demo` (needs a display; under Xvfb set
//! `LIBGL_ALWAYS_SOFTWARE=1`). Prints the mean frame time every few seconds.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        // The 3D views need a depth buffer.
        depth_buffer: 24,
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    eframe::run_native(
        "imulab render demo",
        options,
        Box::new(|cc| Ok(Box::new(Demo::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {}

#[cfg(not(target_arch = "wasm32"))]
use imulab_app::render::{DeviceView, PointCloud, PointCloudView};

#[cfg(not(target_arch = "wasm32"))]
struct Demo {
    device: DeviceView,
    cloud_view: PointCloudView,
    cloud: PointCloud,
    start: std::time::Instant,
    frames: u32,
    window_start: std::time::Instant,
}

#[cfg(not(target_arch = "wasm32"))]
impl Demo {
    fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let mut cloud = PointCloud::default();
        cloud.set_points(synthetic_ellipsoid(50_000));
        Self {
            device: DeviceView::new(cc.gl.clone()),
            cloud_view: PointCloudView::new(cc.gl.clone()),
            cloud,
            start: std::time::Instant::now(),
            frames: 0,
            window_start: std::time::Instant::now(),
        }
    }

    /// The demo orientation: a slow tumble (yaw, with some pitch and roll).
    fn earth_from_body(t: f32) -> glam::Quat {
        glam::Quat::from_euler(
            glam::EulerRot::ZYX,
            0.35 * t + 0.6,
            0.35 * (0.5 * t).sin(),
            0.45 * (0.37 * t).sin(),
        )
    }
}

/// Points on an ellipsoid: field 48 µT, hard iron (12, −20, 8) µT, a soft-iron matrix, noise;
/// visited along a wandering path so the sample index colouring shows a trajectory.
#[cfg(not(target_arch = "wasm32"))]
fn synthetic_ellipsoid(n: usize) -> Vec<glam::Vec3> {
    let soft = glam::Mat3::from_cols(
        glam::Vec3::new(1.08, 0.04, -0.02),
        glam::Vec3::new(0.04, 0.93, 0.03),
        glam::Vec3::new(-0.02, 0.03, 1.01),
    );
    let hard = glam::Vec3::new(12.0, -20.0, 8.0);
    let mut state = 0x9e37_79b9_u32;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state as f32 / u32::MAX as f32) - 0.5
    };
    (0..n)
        .map(|i| {
            let t = i as f32 / n as f32;
            let theta = std::f32::consts::PI * (0.5 + 0.48 * (t * 23.0).sin());
            let phi = t * 160.0;
            let dir = glam::Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            soft * (dir * 48.0) + hard + glam::Vec3::new(noise(), noise(), noise()) * 1.2
        })
        .collect()
}

#[cfg(not(target_arch = "wasm32"))]
impl eframe::App for Demo {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let t = self.start.elapsed().as_secs_f32();
        let q = Self::earth_from_body(t);
        let highlight = self
            .cloud
            .points_ut
            .get((t * 400.0) as usize % self.cloud.points_ut.len().max(1))
            .copied();
        self.frames += 1;
        let window = self.window_start.elapsed().as_secs_f32();
        if window > 3.0 {
            println!(
                "mean frame time {:.2} ms ({} frames)",
                1000.0 * window / self.frames as f32,
                self.frames
            );
            self.frames = 0;
            self.window_start = std::time::Instant::now();
        }
        egui::Panel::right("cloud")
            .default_size(560.0)
            .show(ui, |ui| {
                ui.heading("Magnetometer");
                self.cloud_view.ui(ui, &self.cloud, highlight);
            });
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Device");
            self.device.ui(ui, q);
        });
        ui.ctx().request_repaint();
    }

    fn on_exit(&mut self, _gl: Option<&eframe::glow::Context>) {
        self.device.destroy();
        self.cloud_view.destroy();
    }
}
