//! Recordings into the app from the page: the hidden file picker and the `?data=URL` parameter.

use imulab_app::bridge::Bridge;
use js_sys::Uint8Array;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

use crate::{api, page};

/// Id of the hidden `<input type="file">` in index.html. The app's "Open…" button on the web
/// calls `click()` on it (or `window.imulab.openFile()`).
pub const FILE_INPUT_ID: &str = "imulab-file-input";

fn file_input() -> Option<web_sys::HtmlInputElement> {
    page::document()?
        .get_element_by_id(FILE_INPUT_ID)?
        .dyn_into::<web_sys::HtmlInputElement>()
        .ok()
}

/// Open the file picker. Browsers allow it only during a user gesture; returns whether the
/// input exists.
pub fn open_file_picker() -> bool {
    file_input().map(|input| input.click()).is_some()
}

/// Load the chosen file whenever the picker's selection changes.
pub fn listen_file_input(bridge: &Bridge) {
    let Some(input) = file_input() else {
        log::warn!("no #{FILE_INPUT_ID} on the page; the file picker is unavailable");
        return;
    };
    let bridge = bridge.clone();
    let target = input.clone();
    let on_change = Closure::<dyn Fn(web_sys::Event)>::new(move |_event: web_sys::Event| {
        let Some(list) = target.files() else {
            return;
        };
        // Every file chosen (a recording and its sidecar `FILE.csv.json` opened together).
        let files: Vec<web_sys::File> = (0..list.length()).filter_map(|i| list.get(i)).collect();
        // Let the same file be chosen again later.
        target.set_value("");
        for file in files {
            let bridge = bridge.clone();
            wasm_bindgen_futures::spawn_local(async move {
                let name = file.name();
                match JsFuture::from(file.array_buffer()).await {
                    Ok(buffer) => {
                        api::load_bytes(&bridge, name, Uint8Array::new(&buffer).to_vec());
                    }
                    Err(err) => page::show_notice(&format!(
                        "Could not read {name}: {}",
                        page::js_to_string(&err)
                    )),
                }
            });
        }
    });
    if let Err(err) =
        input.add_event_listener_with_callback("change", on_change.as_ref().unchecked_ref())
    {
        log::error!("file input listener: {}", page::js_to_string(&err));
    }
    // The listener lives as long as the page.
    on_change.forget();
}

/// The `data` query parameter (`?data=samples/x.csv`), if any.
pub fn data_param() -> Option<String> {
    let search = web_sys::window()?.location().search().ok()?;
    let params = web_sys::UrlSearchParams::new_with_str(&search).ok()?;
    params.get("data").filter(|url| !url.trim().is_empty())
}

/// The file name a URL points at: its last path segment, percent-decoded.
fn name_from_url(url: &str) -> String {
    let base = web_sys::window()
        .and_then(|w| w.location().href().ok())
        .unwrap_or_default();
    let path =
        web_sys::Url::new_with_base(url, &base).map_or_else(|_| url.to_owned(), |u| u.pathname());
    let last = path.rsplit('/').find(|s| !s.is_empty()).unwrap_or(url);
    js_sys::decode_uri_component(last).map_or_else(|_| last.to_owned(), String::from)
}

async fn fetch_bytes(url: &str) -> Result<Vec<u8>, String> {
    let window = web_sys::window().ok_or("no window")?;
    let response: web_sys::Response = JsFuture::from(window.fetch_with_str(url))
        .await
        .map_err(|e| page::js_to_string(&e))?
        .dyn_into()
        .map_err(|_| "fetch did not return a Response")?;
    if !response.ok() {
        return Err(format!(
            "HTTP {} {}",
            response.status(),
            response.status_text()
        ));
    }
    let buffer = JsFuture::from(
        response
            .array_buffer()
            .map_err(|e| page::js_to_string(&e))?,
    )
    .await
    .map_err(|e| page::js_to_string(&e))?;
    Ok(Uint8Array::new(&buffer).to_vec())
}

/// Fetch `?data=URL` and load it; a failure shows a notice (the app keeps its demo).
pub async fn fetch_and_load(url: &str, bridge: &Bridge) {
    log::info!("fetching ?data={url}");
    match fetch_bytes(url).await {
        Ok(bytes) => api::load_bytes(bridge, name_from_url(url), bytes),
        Err(err) => {
            log::warn!("could not load ?data={url}: {err}");
            page::show_notice(&format!("Could not load {url}: {err}"));
        }
    }
}
