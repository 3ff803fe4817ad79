//! The start function: panic hook, `window.imulab`, file input, `?data=`, then the eframe runner.

use imulab_app::bridge::Bridge;
use wasm_bindgen::prelude::*;

use crate::{api, loading, page};

/// Runs once when the module is instantiated (`init()` in index.html).
#[wasm_bindgen(start)]
pub fn start() {
    page::install_panic_hook();
    // Fails only if a logger is already set (a second start), which is harmless.
    let _ = eframe::WebLogger::init(log::LevelFilter::Info);

    let bridge = Bridge::default();
    if let Err(err) = api::install(&bridge) {
        log::error!(
            "could not install window.imulab: {}",
            page::js_to_string(&err)
        );
    }
    loading::listen_file_input(&bridge);
    if let Some(url) = loading::data_param() {
        // Fetch while the app starts; the command waits in the bridge until the first frame.
        let bridge = bridge.clone();
        wasm_bindgen_futures::spawn_local(
            async move { loading::fetch_and_load(&url, &bridge).await },
        );
    }
    wasm_bindgen_futures::spawn_local(run(bridge));
}

async fn run(bridge: Bridge) {
    let Some(canvas) = page::canvas() else {
        page::show_fatal(
            "imulab could not start",
            "The page has no <canvas id=\"imulab-canvas\">.",
        );
        return;
    };
    let options = eframe::WebOptions {
        renderer: eframe::Renderer::Glow,
        // The 3D views use depth testing. (eframe's WebGL path ignores this field; the context
        // is created with `depth: true` by `page::prepare_webgl_context`.)
        depth_buffer: 24,
        // egui's dithering step costs a few operations per shaded pixel, which on a software
        // rasteriser (every pixel shaded on the CPU) adds up over a 1280×800 frame; banding
        // matters little next to that.
        dithering: !page::software_webgl(),
        ..Default::default()
    };
    page::prepare_webgl_context(&canvas);
    let runner = eframe::WebRunner::new();
    let result = runner
        .start(
            canvas,
            options,
            Box::new(move |cc| {
                api::set_egui_ctx(&cc.egui_ctx);
                let mut app = imulab_app::ImulabApp::with_bridge(cc, bridge);
                // WebGL masks GL_RENDERER; the page asked the debug extension.
                app.set_software_renderer(page::software_webgl());
                Ok(Box::new(app))
            }),
        )
        .await;
    match result {
        Ok(()) => page::hide_loading(),
        Err(err) => page::show_fatal(
            "imulab could not start",
            &format!(
                "{}\n\nThe app needs WebGL (or WebGL2). Check that hardware acceleration or \
                 WebGL is enabled in the browser.",
                page::js_to_string(&err)
            ),
        ),
    }
}
