//! Browser platform code: the page's file input, file pickers, no threads.
//!
//! Same function signatures as `native.rs`.

use std::path::Path;

use crate::loader::{Background, Outcome};

/// The web build's font: egui's Ubuntu-Light without its polytonic Greek (U+1F00–1FFF) and
/// private-use glyphs, hinting and layout tables kept (`assets/fonts/README.md`), every
/// character of the UI and of Latin, Greek and Cyrillic file names still in it. Stored gzipped
/// (149 KB instead of 304 KB of `.wasm`) and inflated once at start-up, in a few milliseconds:
/// the gzip decoder is in the `.wasm` anyway, for `.csv.gz` recordings.
const UBUNTU_LIGHT_SUBSET_GZ: &[u8] =
    include_bytes!("../../../assets/fonts/Ubuntu-Light-subset.ttf.gz");

/// The font above, inflated. `None` only if the bytes built in were not gzip (a test checks
/// that they are).
pub(crate) fn ubuntu_light_subset() -> Option<Vec<u8>> {
    use std::io::Read;
    let mut ttf = Vec::new();
    flate2::read::GzDecoder::new(UBUNTU_LIGHT_SUBSET_GZ)
        .read_to_end(&mut ttf)
        .ok()?;
    Some(ttf)
}

/// Install the fonts: Ubuntu-Light (the subset above) for both families (its digits are
/// tabular, so numbers still line up) and egui's icon font as the fallback. The native build
/// uses egui's default fonts, which add Hack for monospace; leaving Hack out keeps 309 KB out of
/// the `.wasm`.
pub fn install_fonts(ctx: &egui::Context) {
    use std::sync::Arc;

    use egui::{FontData, FontDefinitions, FontFamily, FontTweak};

    let mut fonts = FontDefinitions::empty();
    let mut family_fonts = Vec::new();
    if let Some(ubuntu_light) = ubuntu_light_subset() {
        fonts.font_data.insert(
            "Ubuntu-Light".to_owned(),
            Arc::new(FontData::from_owned(ubuntu_light)),
        );
        family_fonts.push("Ubuntu-Light".to_owned());
    } else {
        log::error!("the built-in font did not inflate; only the icon font is installed");
    }
    family_fonts.push("egui-icons".to_owned());
    fonts.font_data.insert(
        "egui-icons".to_owned(),
        Arc::new(
            FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(FontTweak {
                scale: 0.90,
                ..FontTweak::default()
            }),
        ),
    );
    for family in [FontFamily::Proportional, FontFamily::Monospace] {
        fonts.families.insert(family, family_fonts.clone());
    }
    ctx.set_fonts(fonts);
}

/// Id of the page's hidden `<input type="file">` for recordings; the web crate listens to its
/// `change` event and sends [`crate::bridge::Command::LoadBytes`].
pub const FILE_INPUT_ID: &str = "imulab-file-input";

/// "Open…": click the page's file input (the recording then arrives through the bridge). If the
/// page has no such input, fall back to a picker whose bytes arrive through the returned handle.
pub fn open_recording(ctx: &egui::Context) -> Option<Background> {
    let input = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id(FILE_INPUT_ID))
        .and_then(|e| wasm_bindgen::JsCast::dyn_into::<web_sys::HtmlElement>(e).ok());
    if let Some(input) = input {
        input.click();
        None
    } else {
        log::warn!("no #{FILE_INPUT_ID} on the page; using a generic file picker");
        Some(pick_bytes(
            ctx,
            "Open a recording",
            &["csv", "gz", "txt", "log", "tsv"],
        ))
    }
}

/// A file dropped on the page: read its bytes asynchronously; they arrive as
/// [`Outcome::Bytes`] and are parsed a chunk per frame.
pub fn load_dropped(file: egui::DroppedFileHandle, ctx: &egui::Context) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let name = file_name(file.path());
        worker.report_progress(&name, 0.0);
        let outcome = match file.bytes_async().await {
            Ok(bytes) => Outcome::Bytes { name, bytes },
            Err(message) => Outcome::Failed {
                name: Some(name),
                message,
            },
        };
        worker.finish(outcome);
        ctx.request_repaint();
    });
    Some(background)
}

/// Paths do not exist in the browser: nothing to load.
pub fn load_path(_path: std::path::PathBuf, _ctx: &egui::Context) -> Option<Background> {
    None
}

/// "Open model…": pick an OBJ file; its bytes arrive as [`Outcome::Bytes`].
pub fn pick_model_file(ctx: &egui::Context) -> Option<Background> {
    Some(pick_bytes(ctx, "Open a device model", &["obj"]))
}

/// "Load reference…": pick a reference orientation file; its bytes arrive as
/// [`Outcome::Bytes`].
pub fn pick_reference_file(ctx: &egui::Context) -> Option<Background> {
    Some(pick_bytes(
        ctx,
        "Load a reference orientation",
        &["csv", "gz", "txt"],
    ))
}

/// The last path component, for display.
pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// "Save…": download `bytes` as `file_name` (a Blob URL clicked through a temporary link).
/// The handle is finished already: [`Outcome::Saved`] (no path: the browser decides where
/// downloads go) or [`Outcome::Failed`].
#[expect(
    clippy::needless_pass_by_value,
    reason = "same signature as the native version, which moves the bytes to a thread"
)]
pub fn save_file(_ctx: &egui::Context, file_name: &str, bytes: Vec<u8>) -> Option<Background> {
    let outcome = match download(file_name, &bytes) {
        Ok(()) => {
            super::report_save(super::SaveReport::Downloaded {
                name: file_name.to_owned(),
            });
            Outcome::Saved {
                name: file_name.to_owned(),
                message: format!("downloaded as {file_name}"),
            }
        }
        Err(e) => {
            log::error!("cannot download {file_name}: {e:?}");
            let message = format!("the browser refused the download ({e:?})");
            super::report_save(super::SaveReport::Failed {
                name: file_name.to_owned(),
                message: message.clone(),
            });
            Outcome::Failed {
                name: Some(file_name.to_owned()),
                message,
            }
        }
    };
    let background = Background::default();
    background.finish(outcome);
    Some(background)
}

/// "Save…" of a CSV file imulab wrote (a live recording, a saved session): two downloads, the
/// CSV and its sidecar ([`sidecar_name`](crate::saved_session::sidecar_name)); a browser saves
/// one file per download. The handle reports [`Outcome::Saved`] or [`Outcome::Failed`] at once.
#[expect(
    clippy::needless_pass_by_value,
    reason = "same signature as the native version, which moves the files to a thread"
)]
pub fn save_with_sidecar(
    _ctx: &egui::Context,
    files: crate::saved_session::CsvWithSidecar,
) -> Option<Background> {
    let name = files.file_name.clone();
    let sidecar = crate::saved_session::sidecar_name(&name);
    let background = Background::default();
    background.finish(
        match download(&name, &files.csv)
            .and_then(|()| download(&sidecar, files.sidecar_json(&name).as_bytes()))
        {
            Ok(()) => Outcome::Saved {
                message: format!("downloaded {name} and its sidecar {sidecar}"),
                name,
            },
            Err(e) => Outcome::Failed {
                name: Some(name),
                message: format!("the download failed: {e:?}"),
            },
        },
    );
    Some(background)
}

fn download(file_name: &str, bytes: &[u8]) -> Result<(), wasm_bindgen::JsValue> {
    use wasm_bindgen::JsCast as _;
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let blob = web_sys::Blob::new_with_u8_array_sequence(&parts)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob)?;
    let link: web_sys::HtmlAnchorElement = document.create_element("a")?.dyn_into()?;
    link.set_href(&url);
    link.set_download(file_name);
    link.click();
    web_sys::Url::revoke_object_url(&url)?;
    Ok(())
}

fn pick_bytes(ctx: &egui::Context, title: &str, extensions: &[&str]) -> Background {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    let dialog = rfd::AsyncFileDialog::new()
        .set_title(title)
        .add_filter("Files", extensions);
    wasm_bindgen_futures::spawn_local(async move {
        let outcome = match dialog.pick_file().await {
            Some(file) => Outcome::Bytes {
                name: file.file_name(),
                bytes: file.read().await,
            },
            None => Outcome::Cancelled,
        };
        worker.finish(outcome);
        ctx.request_repaint();
    });
    background
}

/// Milliseconds since the Unix epoch (UTC), for the journal's times.
pub fn unix_time_ms() -> f64 {
    js_sys::Date::now()
}

/// Today's date (UTC) from the browser's clock (`js_sys::Date`), `(year, month, day)`.
pub fn today_utc() -> (i32, u32, u32) {
    let now = js_sys::Date::new_0();
    (
        i32::try_from(now.get_utc_full_year()).unwrap_or(1970),
        now.get_utc_month() + 1,
        now.get_utc_date(),
    )
}

thread_local! {
    /// The Geolocation API's answer, until the panel takes it.
    static GEOLOCATION: std::cell::RefCell<Option<Result<crate::field::GeoFix, String>>> =
        const { std::cell::RefCell::new(None) };
}

/// `navigator.geolocation`, if the browser has it.
fn geolocation() -> Option<wasm_bindgen::JsValue> {
    let window = web_sys::window()?;
    let navigator = js_sys::Reflect::get(&window, &"navigator".into()).ok()?;
    js_sys::Reflect::get(&navigator, &"geolocation".into())
        .ok()
        .filter(wasm_bindgen::JsValue::is_object)
}

/// Whether the browser has the Geolocation API (the page must be served over HTTPS or from
/// localhost for it to answer).
pub fn geolocation_supported() -> bool {
    geolocation().is_some()
}

/// Ask `navigator.geolocation.getCurrentPosition` once (the browser asks the user's
/// permission); the answer arrives through [`take_geolocation`]. Only ever called when the
/// user presses the panel's button.
pub fn request_geolocation(ctx: &egui::Context) -> Result<(), String> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::JsValue;
    use wasm_bindgen::closure::Closure;
    let geo = geolocation().ok_or_else(|| "this browser has no Geolocation API".to_owned())?;
    let get_position = js_sys::Reflect::get(&geo, &"getCurrentPosition".into())
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok())
        .ok_or_else(|| "this browser has no getCurrentPosition()".to_owned())?;
    let number = |obj: &JsValue, key: &str| {
        js_sys::Reflect::get(obj, &key.into())
            .ok()
            .and_then(|v| v.as_f64())
            .filter(|v| v.is_finite())
    };
    let (ctx_ok, ctx_err) = (ctx.clone(), ctx.clone());
    let on_position = Closure::once_into_js(move |position: JsValue| {
        let coords = js_sys::Reflect::get(&position, &"coords".into()).unwrap_or_default();
        let result = match (number(&coords, "latitude"), number(&coords, "longitude")) {
            (Some(latitude_deg), Some(longitude_deg)) => Ok(crate::field::GeoFix {
                latitude_deg,
                longitude_deg,
                // The W3C API's altitude is above the WGS-84 ellipsoid, as the model wants.
                altitude_m: number(&coords, "altitude"),
            }),
            _ => Err("the browser gave no coordinates".to_owned()),
        };
        GEOLOCATION.with(|g| *g.borrow_mut() = Some(result));
        ctx_ok.request_repaint();
    });
    let on_error = Closure::once_into_js(move |error: JsValue| {
        let message = js_sys::Reflect::get(&error, &"message".into())
            .ok()
            .and_then(|m| m.as_string())
            .filter(|m| !m.is_empty())
            .unwrap_or_else(|| "the browser refused".to_owned());
        GEOLOCATION.with(|g| *g.borrow_mut() = Some(Err(message)));
        ctx_err.request_repaint();
    });
    let options = js_sys::Object::new();
    let _ = js_sys::Reflect::set(&options, &"timeout".into(), &JsValue::from_f64(30_000.0));
    let _ = js_sys::Reflect::set(
        &options,
        &"maximumAge".into(),
        &JsValue::from_f64(600_000.0),
    );
    get_position
        .call3(&geo, &on_position, &on_error, &options)
        .map(|_| ())
        .map_err(|_| "getCurrentPosition() failed".to_owned())
}

/// The answer to the last [`request_geolocation`], once.
pub fn take_geolocation() -> Option<Result<crate::field::GeoFix, String>> {
    GEOLOCATION.with(|g| g.borrow_mut().take())
}

/// The page's journal shim, `window.imulabJournal` (see `web/index.html`), if the page has it.
fn journal_shim() -> Option<wasm_bindgen::JsValue> {
    let window = web_sys::window()?;
    js_sys::Reflect::get(&window, &"imulabJournal".into())
        .ok()
        .filter(wasm_bindgen::JsValue::is_object)
}

/// Call `shim[method](args…)`; its result, or the exception as text.
fn shim_call(
    shim: &wasm_bindgen::JsValue,
    method: &str,
    args: &[&wasm_bindgen::JsValue],
) -> Result<wasm_bindgen::JsValue, String> {
    use wasm_bindgen::JsCast as _;
    let f = js_sys::Reflect::get(shim, &method.into())
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok())
        .ok_or_else(|| format!("the page's journal has no {method}()"))?;
    let array = js_sys::Array::new();
    for a in args {
        array.push(a);
    }
    f.apply(shim, &array).map_err(|e| {
        e.as_string()
            .or_else(|| {
                e.dyn_ref::<js_sys::Error>()
                    .map(|e| String::from(e.to_string()))
            })
            .unwrap_or_else(|| format!("{method}() failed"))
    })
}

/// Hand the calibration in force (JSON, `None`: none) to the page's journal shim, which offers
/// it for download in the panic overlay.
pub fn note_calibration(json: Option<&str>) {
    if let Some(shim) = journal_shim() {
        let value = json.map_or(wasm_bindgen::JsValue::NULL, wasm_bindgen::JsValue::from_str);
        let _ = shim_call(&shim, "setCalibration", &[&value]);
    }
}

/// The browser's journal store: `IndexedDB` through the page's shim. `None` when the page has
/// no shim.
pub fn journal_store() -> Option<Box<dyn crate::live::journal::JournalStore>> {
    journal_shim().map(|shim| Box::new(ShimJournal { shim }) as Box<_>)
}

/// A [`crate::live::journal::JournalStore`] on `window.imulabJournal`: `begin(metaJson, bytes)`
/// and `append(metaJson, bytes)` queue `IndexedDB` transactions (each chunk and its meta in one
/// transaction), `clear()`, `state()` (`"checking"`, `"none"`, `"found"`, `"unavailable"`) and
/// `pendingMeta()` for the journal of an earlier page, `load()`, `loadState()` and
/// `takeLoaded()` to read its bytes.
struct ShimJournal {
    shim: wasm_bindgen::JsValue,
}

impl ShimJournal {
    /// The shim's `begin` or `append`: the meta as JSON and the bytes, in one transaction.
    fn write(
        &self,
        method: &str,
        meta: &crate::live::journal::JournalMeta,
        bytes: &[u8],
    ) -> Result<(), String> {
        let meta = wasm_bindgen::JsValue::from_str(&meta.to_json());
        let bytes = js_sys::Uint8Array::from(bytes);
        shim_call(&self.shim, method, &[&meta, &bytes]).map(|_| ())
    }
}

impl crate::live::journal::JournalStore for ShimJournal {
    fn begin(
        &mut self,
        meta: &crate::live::journal::JournalMeta,
        bytes: &[u8],
    ) -> Result<(), String> {
        self.write("begin", meta, bytes)
    }

    fn append(
        &mut self,
        meta: &crate::live::journal::JournalMeta,
        bytes: &[u8],
    ) -> Result<(), String> {
        self.write("append", meta, bytes)
    }

    fn clear(&mut self) {
        let _ = shim_call(&self.shim, "clear", &[]);
    }

    fn pending(&mut self) -> crate::live::journal::Pending {
        use crate::live::journal::{JournalMeta, Pending};
        let state = shim_call(&self.shim, "state", &[])
            .ok()
            .and_then(|s| s.as_string())
            .unwrap_or_default();
        match state.as_str() {
            "checking" => Pending::Checking,
            "found" => {
                let json = shim_call(&self.shim, "pendingMeta", &[])
                    .ok()
                    .and_then(|s| s.as_string())
                    .unwrap_or_default();
                match JournalMeta::from_json(&json) {
                    Ok(meta) => Pending::Found(Box::new(meta)),
                    Err(e) => {
                        log::warn!("live recording journal: {e}");
                        let meta = JournalMeta::new("unknown source", f64::NAN);
                        Pending::Found(Box::new(meta))
                    }
                }
            }
            _ => Pending::None,
        }
    }

    fn start_load(&mut self) {
        if let Err(e) = shim_call(&self.shim, "load", &[]) {
            log::warn!("live recording journal: {e}");
        }
    }

    fn poll_load(&mut self) -> Option<Result<Vec<u8>, String>> {
        let state = shim_call(&self.shim, "loadState", &[])
            .ok()
            .and_then(|s| s.as_string())
            .unwrap_or_else(|| "failed".to_owned());
        match state.as_str() {
            "loading" => None,
            "ready" => Some(
                shim_call(&self.shim, "takeLoaded", &[])
                    .ok()
                    .and_then(|v| {
                        wasm_bindgen::JsCast::dyn_ref::<js_sys::Uint8Array>(&v)
                            .map(js_sys::Uint8Array::to_vec)
                    })
                    .ok_or_else(|| "the journal's bytes could not be read".to_owned()),
            ),
            _ => Some(Err(shim_call(&self.shim, "loadError", &[])
                .ok()
                .and_then(|s| s.as_string())
                .unwrap_or_else(|| {
                    "the browser's storage could not be read".to_owned()
                }))),
        }
    }
}

/// The demo recording's bytes (see [`crate::demo::bytes`]).
pub fn demo_bytes() -> Vec<u8> {
    crate::demo::simulated_csv()
}
