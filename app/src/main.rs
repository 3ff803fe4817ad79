//! The `imulab` binary: the GUI with no arguments, CLI subcommands otherwise.

#![forbid(unsafe_code)]

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    use clap::Parser as _;
    let cli = imulab_app::cli::Cli::parse();
    if let Some(command) = cli.command {
        return imulab_app::cli::run(command);
    }
    env_logger::init();
    match run_gui() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("imulab: error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn run_gui() -> eframe::Result {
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
        Box::new(|cc| Ok(Box::new(imulab_app::ImulabApp::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {}
