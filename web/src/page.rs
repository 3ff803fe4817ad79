//! The page around the canvas: the loading text, the fatal-error overlay, non-fatal notices.
//!
//! Everything here is fallible DOM access that must never panic: it also runs inside the panic
//! hook.

use wasm_bindgen::{JsCast, JsValue};

/// Id of the canvas eframe draws on.
pub const CANVAS_ID: &str = "imulab-canvas";
/// Id of the "Loading imulab…" element, removed once the app has started.
const LOADING_ID: &str = "imulab-loading";
/// Id of the fatal-error overlay (a panic, or the app could not start).
const ERROR_ID: &str = "imulab-error";
/// Id of the non-fatal notice bar (e.g. `?data=` could not be fetched).
const NOTICE_ID: &str = "imulab-notice";

pub fn document() -> Option<web_sys::Document> {
    web_sys::window()?.document()
}

pub fn canvas() -> Option<web_sys::HtmlCanvasElement> {
    document()?
        .get_element_by_id(CANVAS_ID)?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .ok()
}

/// A readable string from a JS exception or value.
pub fn js_to_string(value: &JsValue) -> String {
    if let Some(err) = value.dyn_ref::<js_sys::Error>() {
        return String::from(err.to_string());
    }
    value.as_string().unwrap_or_else(|| format!("{value:?}"))
}

pub fn hide_loading() {
    if let Some(el) = document().and_then(|d| d.get_element_by_id(LOADING_ID)) {
        el.remove();
    }
}

/// Show the fatal-error overlay over the canvas: a title, the message and a hint to reload.
/// Also marks `<body data-imulab-state="crashed">` so tests and embedders can see it.
pub fn show_fatal(title: &str, detail: &str) {
    web_sys::console::error_1(&JsValue::from_str(&format!("{title}: {detail}")));
    let Some(doc) = document() else { return };
    hide_loading();
    if let Some(body) = doc.body() {
        let _ = body.set_attribute("data-imulab-state", "crashed");
    }
    let Some(overlay) = doc.get_element_by_id(ERROR_ID).or_else(|| {
        let el = doc.create_element("div").ok()?;
        el.set_id(ERROR_ID);
        doc.body()?.append_child(&el).ok()?;
        Some(el)
    }) else {
        return;
    };
    let _ = overlay.set_attribute("role", "alert");
    overlay.set_text_content(None);
    let _ = append(&doc, &overlay, "h1", title);
    let _ = append(&doc, &overlay, "pre", detail);
    let _ = append(
        &doc,
        &overlay,
        "p",
        "Reload the page to start again. If this happens again, please report the message above \
         (the browser console has the details).",
    );
    if let Ok(link) = doc.create_element("a") {
        let href = web_sys::window()
            .and_then(|w| w.location().href().ok())
            .unwrap_or_default();
        let _ = link.set_attribute("href", &href);
        link.set_text_content(Some("Reload"));
        let _ = overlay.append_child(&link);
    }
    let _ = overlay.remove_attribute("hidden");
}

/// Show a non-fatal message above the canvas; a click dismisses it.
pub fn show_notice(message: &str) {
    let Some(doc) = document() else { return };
    let Some(el) = doc.get_element_by_id(NOTICE_ID) else {
        return;
    };
    el.set_text_content(Some(message));
    let _ = el.set_attribute("title", "Click to dismiss");
    let _ = el.remove_attribute("hidden");
}

fn append(
    doc: &web_sys::Document,
    parent: &web_sys::Element,
    tag: &str,
    text: &str,
) -> Result<(), JsValue> {
    let el = doc.create_element(tag)?;
    el.set_text_content(Some(text));
    parent.append_child(&el)?;
    Ok(())
}

/// Show panics on the page instead of leaving a frozen canvas. eframe's own hook (installed by
/// `WebRunner::new`, after this one) logs the message with its stack and then calls this one.
pub fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        show_fatal(
            "imulab stopped because of an internal error",
            &format!("{info}"),
        );
        offer_journal_download();
        previous(info);
    }));
}

/// Ask the page's journal shim (`window.imulabJournal.offerDownload`, plain JS in index.html)
/// to add download links for the journaled live recording and the last calibration to the
/// error overlay: it reads `IndexedDB` itself, since the app's state may be unusable after a
/// panic. Fallible, never panics.
fn offer_journal_download() {
    let Some(window) = web_sys::window() else {
        return;
    };
    let Ok(shim) = js_sys::Reflect::get(&window, &"imulabJournal".into()) else {
        return;
    };
    let Some(offer) = js_sys::Reflect::get(&shim, &"offerDownload".into())
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok())
    else {
        return;
    };
    let _ = offer.call1(&shim, &JsValue::from_str(ERROR_ID));
}

/// `UNMASKED_RENDERER_WEBGL` of the `WEBGL_debug_renderer_info` extension.
const UNMASKED_RENDERER_WEBGL: u32 = 0x9246;

/// Whether WebGL runs on a software rasteriser (`SwiftShader`, llvmpipe), judged once from a
/// throwaway context.
pub fn software_webgl() -> bool {
    static SOFTWARE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *SOFTWARE.get_or_init(probe_software_webgl)
}

fn probe_software_webgl() -> bool {
    let renderer = (|| {
        let canvas = document()?
            .create_element("canvas")
            .ok()?
            .dyn_into::<web_sys::HtmlCanvasElement>()
            .ok()?;
        let gl = canvas.get_context("webgl2").ok()??;
        let get_extension = js_sys::Reflect::get(&gl, &"getExtension".into()).ok()?;
        let get_extension = get_extension.dyn_ref::<js_sys::Function>()?;
        get_extension
            .call1(&gl, &"WEBGL_debug_renderer_info".into())
            .ok()
            .filter(|e| !e.is_null() && !e.is_undefined())?;
        let get_parameter = js_sys::Reflect::get(&gl, &"getParameter".into()).ok()?;
        get_parameter
            .dyn_ref::<js_sys::Function>()?
            .call1(&gl, &JsValue::from(UNMASKED_RENDERER_WEBGL))
            .ok()?
            .as_string()
    })()
    .unwrap_or_default();
    log::info!("WebGL renderer: {renderer}");
    let r = renderer.to_ascii_lowercase();
    r.contains("swiftshader") || r.contains("llvmpipe") || r.contains("software")
}

/// Create the canvas's WebGL2 context before eframe does (eframe's `getContext("webgl2")` then
/// returns this one), to choose its attributes: a depth buffer for the 3D views, and MSAA only
/// on a GPU — on a software rasteriser 4× MSAA costs much of the frame rate. `?antialias=0|1`
/// overrides the choice.
///
/// The canvas is opaque (`alpha: false`: the app paints every pixel, and the compositor then
/// need not blend the canvas over the page) and, on a GPU, `desynchronized` (a low-latency
/// canvas that skips a compositor copy where the browser supports it). On a software rasteriser
/// it is not: there the page is composited in software too, and a desynchronized canvas cost the
/// renderer ~7 ms more a frame (demo at 1280×800, 27.0 fps against 35.2;
/// `tests/e2e/fps_probe.mjs`, BENCHMARKS.md "Where a frame goes on software WebGL"). `?alpha=1`
/// and `?desync=0|1` override.
pub fn prepare_webgl_context(canvas: &web_sys::HtmlCanvasElement) {
    let params = web_sys::window()
        .and_then(|w| w.location().search().ok())
        .and_then(|s| web_sys::UrlSearchParams::new_with_str(&s).ok());
    let param = |name: &str| params.as_ref().and_then(|p| p.get(name));
    let flag = |name: &str, default: bool| match param(name).as_deref() {
        Some("0" | "false" | "off") => false,
        Some(_) => true,
        None => default,
    };
    let antialias = match param("antialias") {
        Some(_) => flag("antialias", true),
        None => !software_webgl(),
    };
    let alpha = flag("alpha", false);
    let desynchronized = flag("desync", !software_webgl());
    let options = js_sys::Object::new();
    for (key, value) in [
        ("antialias", antialias),
        ("depth", true),
        ("alpha", alpha),
        ("desynchronized", desynchronized),
    ] {
        let _ = js_sys::Reflect::set(&options, &key.into(), &JsValue::from_bool(value));
    }
    match canvas.get_context_with_context_options("webgl2", &options) {
        Ok(Some(_)) => log::info!(
            "WebGL2 context: antialias {antialias}, depth on, alpha {alpha}, desynchronized \
             {desynchronized}"
        ),
        // No WebGL2: leave the canvas alone so eframe can fall back to WebGL1.
        Ok(None) | Err(_) => log::warn!("no WebGL2 context; eframe will try WebGL1"),
    }
}
