//! A small demo of the 3D views: the device rotating slowly and a 50,000-point synthetic
//! magnetometer ellipsoid (hard-iron offset, soft-iron distortion, noise).
//!
//! Native: `cargo run -p imulab_app --example render_demo` (needs a display; under Xvfb set
//! `LIBGL_ALWAYS_SOFTWARE=1`). `RENDER_DEMO_STATIC=1` shows the identity orientation (body
//! axes = North, East, Down). The mean frame time is logged every 3 s (stdout natively, the
//! browser console on the web, where it runs on a canvas with id `the_canvas_id`).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        // The 3D views need a depth buffer.
        depth_buffer: 24,
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    let still = std::env::var_os("RENDER_DEMO_STATIC").is_some();
    eframe::run_native(
        "imulab render demo",
        options,
        Box::new(move |cc| Ok(Box::new(Demo::new(cc, still)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use eframe::wasm_bindgen::JsCast as _;
    eframe::WebLogger::init(log::LevelFilter::Info).ok();
    let options = eframe::WebOptions {
        depth_buffer: 24,
        ..Default::default()
    };
    wasm_bindgen_futures::spawn_local(async move {
        let canvas = eframe::web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.get_element_by_id("the_canvas_id"))
            .and_then(|e| e.dyn_into::<eframe::web_sys::HtmlCanvasElement>().ok())
            .expect("a canvas with id the_canvas_id");
        eframe::WebRunner::new()
            .start(
                canvas,
                options,
                Box::new(|cc| Ok(Box::new(Demo::new(cc, false)))),
            )
            .await
            .expect("eframe starts");
    });
}

use imulab_app::render::{DeviceView, PointCloud, PointCloudView};

/// Which views the demo shows (for measuring): native env `RENDER_DEMO_VIEWS`, web query
/// `?views=`; `both` (default), `device`, `cloud` or `none`; `points=N` (web) /
/// `RENDER_DEMO_POINTS` (native) sets the cloud size (default 50,000).
#[derive(Clone, Copy)]
struct Views {
    device: bool,
    cloud: bool,
    points: usize,
    /// `square` in the query / `RENDER_DEMO_SQUARE`: square points (no discard).
    square: bool,
}

fn parse_views(views: &str, points: Option<&str>, square: bool) -> Views {
    let points = points.and_then(|p| p.parse().ok()).unwrap_or(50_000);
    let (device, cloud) = match views {
        "device" => (true, false),
        "cloud" => (false, true),
        "none" => (false, false),
        _ => (true, true),
    };
    Views {
        device,
        cloud,
        points,
        square,
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn views_option() -> Views {
    let views = std::env::var("RENDER_DEMO_VIEWS").unwrap_or_default();
    let points = std::env::var("RENDER_DEMO_POINTS").ok();
    parse_views(
        &views,
        points.as_deref(),
        std::env::var_os("RENDER_DEMO_SQUARE").is_some(),
    )
}

#[cfg(target_arch = "wasm32")]
fn views_option() -> Views {
    let search = eframe::web_sys::window()
        .and_then(|w| w.location().search().ok())
        .unwrap_or_default();
    let get = |key: &str| {
        search
            .trim_start_matches('?')
            .split('&')
            .find_map(|kv| kv.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
            .map(str::to_owned)
    };
    parse_views(
        &get("views").unwrap_or_default(),
        get("points").as_deref(),
        search.contains("square"),
    )
}

/// `RENDER_DEMO_OBJ=model.obj` shows a user model instead of the circuit board.
#[cfg(not(target_arch = "wasm32"))]
fn user_model() -> Option<imulab_app::render::mesh::Mesh> {
    let path = std::env::var_os("RENDER_DEMO_OBJ")?;
    match std::fs::read(&path).map(|b| imulab_app::render::mesh::Mesh::from_obj_bytes(&b)) {
        Ok(Ok(mesh)) => Some(mesh),
        Ok(Err(e)) => {
            eprintln!("{}: {e}", path.to_string_lossy());
            None
        }
        Err(e) => {
            eprintln!("{}: {e}", path.to_string_lossy());
            None
        }
    }
}

#[cfg(target_arch = "wasm32")]
fn user_model() -> Option<imulab_app::render::mesh::Mesh> {
    None
}

struct Demo {
    views: Views,
    device: DeviceView,
    cloud_view: PointCloudView,
    cloud: PointCloud,
    still: bool,
    frames: u32,
    window_start_secs: f64,
}

impl Demo {
    fn new(cc: &eframe::CreationContext<'_>, still: bool) -> Self {
        let mut cloud = PointCloud::default();
        let mut device = DeviceView::new(cc.gl.clone());
        if let Some(mesh) = user_model() {
            device.set_model(mesh);
        }
        let views = views_option();
        cloud.set_points(synthetic_ellipsoid(views.points));
        let mut cloud_view = PointCloudView::new(cc.gl.clone());
        cloud_view.settings.round_points = !views.square;
        Self {
            views,
            device,
            cloud_view,
            cloud,
            still,
            frames: 0,
            window_start_secs: 0.0,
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
            // A spherical spiral from pole to pole with a wobble, like a user turning the
            // sensor around while calibrating.
            let theta = std::f32::consts::PI * (0.04 + 0.92 * t) + 0.12 * (t * 97.0).sin();
            let phi = t * 90.0 + 0.5 * (t * 31.0).sin();
            let dir = glam::Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            soft * (dir * 48.0) + hard + glam::Vec3::new(noise(), noise(), noise()) * 1.2
        })
        .collect()
}

impl eframe::App for Demo {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let now = ui.input(|i| i.time);
        let t = if self.still { 0.0 } else { now as f32 };
        let q = if self.still {
            glam::Quat::IDENTITY
        } else {
            Self::earth_from_body(t)
        };
        let n = self.cloud.points_ut.len().max(1);
        let highlight = self.cloud.points_ut.get((t * 400.0) as usize % n).copied();
        self.frames += 1;
        let window = now - self.window_start_secs;
        if window > 3.0 {
            let msg = format!(
                "mean frame time {:.2} ms ({} frames)",
                1000.0 * window / f64::from(self.frames),
                self.frames
            );
            #[cfg(not(target_arch = "wasm32"))]
            println!("{msg}");
            #[cfg(target_arch = "wasm32")]
            log::info!("{msg}");
            self.frames = 0;
            self.window_start_secs = now;
        }
        if self.views.cloud {
            egui::Panel::right("cloud")
                .default_size(560.0)
                .show(ui, |ui| {
                    ui.heading("Magnetometer");
                    self.cloud_view.ui(ui, &self.cloud, highlight);
                });
        }
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading("Device");
            if self.views.device {
                self.device.ui(ui, q);
            }
        });
        ui.ctx().request_repaint();
    }

    fn on_exit(&mut self, _gl: Option<&eframe::glow::Context>) {
        self.device.destroy();
        self.cloud_view.destroy();
    }
}
