//! Browser live sources: Web Serial, a WebSocket client and the device's own motion sensors.
//! Browser callbacks and async read loops push bytes into a bounded shared queue that
//! [`super::LiveSource::poll`] drains once a frame.
//!
//! The optional browser APIs (Web Serial, `DeviceMotionEvent`, the Generic Sensor
//! `Magnetometer`) are reached through `js_sys::Reflect`: they may be missing, and this keeps
//! the generated bindings (and the `.wasm`) small.

mod sensors;
mod serial;
mod websocket;

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;

use js_sys::{Function, Reflect};
use wasm_bindgen::{JsCast as _, JsValue};

use super::{Availability, LiveSource, MAX_BYTES_PER_POLL, SourceRequest, SourceState};

/// Most bytes waiting in a source's queue, 4 MiB (about 15 s of a 1 kHz `Raw:` stream); what
/// arrives beyond it is dropped (and logged once).
pub const QUEUE_MAX_BYTES: usize = 4 * 1024 * 1024;

pub(super) fn availability() -> Availability {
    let window = web_sys::window().map(JsValue::from);
    let navigator = window.as_ref().map(|w| get(w, "navigator"));
    let has = |target: Option<&JsValue>, key: &str| target.is_some_and(|t| truthy(&get(t, key)));
    Availability {
        serial: false,
        web_serial: has(navigator.as_ref(), "serial"),
        websocket: has(window.as_ref(), "WebSocket"),
        udp: false,
        device_sensors: has(window.as_ref(), "DeviceMotionEvent"),
    }
}

pub(super) fn list_serial_ports() -> Vec<(String, String)> {
    Vec::new()
}

pub(super) fn open(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    match request {
        SourceRequest::WebSocket { url } => Ok(Box::new(websocket::WebSocketSource::open(url)?)),
        SourceRequest::WebSerial { baud } => Ok(Box::new(serial::WebSerialSource::open(*baud)?)),
        SourceRequest::DeviceSensors => Ok(Box::new(sensors::DeviceSensorsSource::open()?)),
        other => Err(format!(
            "{} is not available in the browser: use the desktop app",
            other.describe()
        )),
    }
}

/// Reopen `request` for a reconnect: Web Serial takes the port granted before (no prompt); the
/// rest open as new.
pub(super) fn reopen(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    match request {
        SourceRequest::WebSerial { baud } => Ok(Box::new(serial::WebSerialSource::reopen(*baud)?)),
        other => open(other),
    }
}

/// The bytes and state a browser source shares with its callbacks and tasks.
#[derive(Debug)]
struct Queue {
    bytes: VecDeque<u8>,
    dropped_bytes: u64,
    state: SourceState,
}

/// A cheap handle on a [`Queue`] (single-threaded: the browser's event loop).
#[derive(Clone, Debug)]
struct SharedQueue(Rc<RefCell<Queue>>);

impl SharedQueue {
    fn new(state: SourceState) -> Self {
        Self(Rc::new(RefCell::new(Queue {
            bytes: VecDeque::new(),
            dropped_bytes: 0,
            state,
        })))
    }

    /// Append what arrived, dropping what does not fit; ignored once disconnected.
    fn push(&self, data: &[u8]) {
        let mut q = self.0.borrow_mut();
        if matches!(q.state, SourceState::Disconnected(_)) {
            return;
        }
        let room = QUEUE_MAX_BYTES.saturating_sub(q.bytes.len());
        let (kept, dropped) = data.split_at(data.len().min(room));
        q.bytes.extend(kept);
        if !dropped.is_empty() {
            if q.dropped_bytes == 0 {
                log::warn!("live source queue full: dropping bytes until the app catches up");
            }
            q.dropped_bytes += dropped.len() as u64;
        }
    }

    /// At most [`MAX_BYTES_PER_POLL`] bytes, oldest first.
    fn drain(&self) -> Vec<u8> {
        let mut q = self.0.borrow_mut();
        let n = q.bytes.len().min(MAX_BYTES_PER_POLL);
        q.bytes.drain(..n).collect()
    }

    fn state(&self) -> SourceState {
        self.0.borrow().state.clone()
    }

    fn is_disconnected(&self) -> bool {
        matches!(self.0.borrow().state, SourceState::Disconnected(_))
    }

    /// Connecting → streaming (a disconnected source stays disconnected).
    fn set_streaming(&self) {
        let mut q = self.0.borrow_mut();
        if matches!(q.state, SourceState::Connecting) {
            q.state = SourceState::Streaming;
        }
    }

    /// The source ended for `reason` (the first reason wins). Bytes already queued are still
    /// handed over.
    fn set_disconnected(&self, reason: &str) {
        let mut q = self.0.borrow_mut();
        if !matches!(q.state, SourceState::Disconnected(_)) {
            q.state = SourceState::Disconnected(reason.to_owned());
        }
    }

    /// The user (or the app) closed the source: forget queued bytes too.
    fn close(&self, reason: &str) {
        self.set_disconnected(reason);
        self.0.borrow_mut().bytes.clear();
    }
}

/// `target[key]`, `undefined` when absent or on a getter that throws.
fn get(target: &JsValue, key: &str) -> JsValue {
    Reflect::get(target, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

/// `target[key] = value`, ignoring a failure (a frozen object).
fn set(target: &JsValue, key: &str, value: &JsValue) {
    let _ = Reflect::set(target, &JsValue::from_str(key), value);
}

fn truthy(value: &JsValue) -> bool {
    value.is_truthy()
}

/// `target[method](...args)`.
fn call(target: &JsValue, method: &str, args: &[&JsValue]) -> Result<JsValue, JsValue> {
    let f: Function = get(target, method)
        .dyn_into()
        .map_err(|_| JsValue::from_str(&format!("{method} is not a function")))?;
    let array = js_sys::Array::new();
    for a in args {
        array.push(a);
    }
    f.apply(target, &array)
}

/// Await `target[method](...args)` when it returns a promise (or take its value).
async fn call_async(target: &JsValue, method: &str, args: &[&JsValue]) -> Result<JsValue, JsValue> {
    let value = call(target, method, args)?;
    match value.dyn_into::<js_sys::Promise>() {
        Ok(promise) => wasm_bindgen_futures::JsFuture::from(promise).await,
        Err(value) => Ok(value),
    }
}

/// A JS error as text a user can read: `Error.message` (with its name when that says more),
/// a thrown string, or a fallback.
fn js_error_text(error: &JsValue) -> String {
    if let Some(s) = error.as_string() {
        return s;
    }
    let message = get(error, "message").as_string().unwrap_or_default();
    let name = get(error, "name").as_string().unwrap_or_default();
    if message.is_empty() {
        if name.is_empty() {
            "unknown error".to_owned()
        } else {
            name
        }
    } else if name.is_empty() || name == "Error" {
        message
    } else {
        format!("{message} ({name})")
    }
}

/// The error's `name` (`"NotFoundError"`, `"NetworkError"`, …), empty if none.
fn js_error_name(error: &JsValue) -> String {
    get(error, "name").as_string().unwrap_or_default()
}
