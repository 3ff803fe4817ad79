//! `imulab open FILE`, and the desktop app the binary opens without arguments.

use std::path::PathBuf;

/// `imulab open`: the desktop app with `file` loaded.
pub fn run(file: PathBuf) -> Result<(), String> {
    if file.is_file() {
        run_gui(Some(file)).map_err(|e| e.to_string())
    } else {
        Err(format!("{}: no such file", file.display()))
    }
}

/// Run the desktop app (glow renderer with a depth buffer for the 3D views, window state
/// persisted), optionally loading `file` at start.
pub fn run_gui(file: Option<PathBuf>) -> eframe::Result {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        // The 3D views need a depth buffer.
        depth_buffer: 24,
        persist_window: true,
        viewport: egui::ViewportBuilder::default()
            .with_title("imulab")
            .with_app_id("imulab")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([800.0, 500.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "imulab",
        options,
        Box::new(move |cc| {
            let mut app = crate::ImulabApp::new(cc);
            if let Some(file) = file {
                app.load_path(file, &cc.egui_ctx);
            }
            Ok(Box::new(app))
        }),
    )
}
