//! The `imulab` binary: the GUI with no arguments, CLI subcommands otherwise.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    env_logger::init();
    let options = eframe::NativeOptions::default();
    eframe::run_native(
        "imulab",
        options,
        Box::new(|cc| Ok(Box::new(imulab_app::ImulabApp::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {}
