//! Web Serial (Chrome/Edge) as a live source: `navigator.serial.requestPort()` (the browser's
//! port picker), `port.open({baudRate})`, then an async read loop that pushes what the port
//! delivers into the queue. [`LiveSource::write`] (Send Cal) goes through the port's writer.
//!
//! Reconnect ([`WebSerialSource::reopen`]) asks no new permission: the port the user granted
//! last is remembered (with its USB vendor and product id), and `navigator.serial.getPorts()`
//! (the ports this page may already use) gives it back, the same object or, after an unplug and
//! replug, the granted port with the same USB ids. Only when none is there does reconnect say
//! so (plug the device in); it never opens the picker by itself.
//!
//! Unplugging makes the pending read fail with a `NetworkError` (and fires the port's
//! `disconnect` event): the source becomes `Disconnected("device unplugged")`. Disconnecting
//! cancels the reader; the loop then releases the locks and closes the port.

use std::cell::RefCell;
use std::rc::Rc;

use js_sys::{Object, Uint8Array};
use wasm_bindgen::JsValue;
use wasm_bindgen::closure::Closure;

use super::{SharedQueue, call, call_async, get, js_error_name, js_error_text, set, truthy};
use crate::live::{LiveSource, SourceState};

/// What the source shares with its read task.
#[derive(Default)]
struct SerialIo {
    port: Option<JsValue>,
    reader: Option<JsValue>,
    writer: Option<JsValue>,
    /// The user or the app closed the source: the task stops at its next step.
    stopped: bool,
    on_disconnect: Option<Closure<dyn FnMut(JsValue)>>,
}

/// The port the user granted last and its USB ids (`getInfo()`), for reconnect.
struct GrantedPort {
    port: JsValue,
    usb_ids: Option<(f64, f64)>,
}

thread_local! {
    /// The browser's event loop is single-threaded: one remembered port per page.
    static LAST_PORT: RefCell<Option<GrantedPort>> = const { RefCell::new(None) };
}

/// `(usbVendorId, usbProductId)` of a port, when it is a USB one.
fn usb_ids(port: &JsValue) -> Option<(f64, f64)> {
    let info = call(port, "getInfo", &[]).ok()?;
    Some((
        get(&info, "usbVendorId").as_f64()?,
        get(&info, "usbProductId").as_f64()?,
    ))
}

/// How a source finds its port.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pick {
    /// The browser's picker (`requestPort`): a new permission prompt.
    Prompt,
    /// A port already granted (`getPorts`), the one used last: no prompt.
    Granted,
}

/// A Web Serial source.
pub struct WebSerialSource {
    baud: u32,
    queue: SharedQueue,
    port: Rc<RefCell<SerialIo>>,
}

/// The reason for an unplug, as the app shows it.
const UNPLUGGED: &str = "device unplugged";

impl WebSerialSource {
    /// Ask the browser for a port (its picker) and open it at `baud`; never blocks (the source
    /// is `Connecting` until the port is open).
    ///
    /// # Errors
    /// The browser has no Web Serial.
    pub fn open(baud: u32) -> Result<Self, String> {
        Self::start(baud, Pick::Prompt)
    }

    /// Reopen the port used last at `baud` without a permission prompt (see the module docs):
    /// the source is `Connecting` until it is open, and `Disconnected` with a reason when the
    /// granted port is not there (unplugged). Without a port used before, this is
    /// [`Self::open`].
    ///
    /// # Errors
    /// The browser has no Web Serial.
    pub fn reopen(baud: u32) -> Result<Self, String> {
        let known = LAST_PORT.with(|p| p.borrow().is_some());
        Self::start(baud, if known { Pick::Granted } else { Pick::Prompt })
    }

    fn start(baud: u32, pick: Pick) -> Result<Self, String> {
        let serial = web_sys::window()
            .map(|w| get(&get(&w, "navigator"), "serial"))
            .filter(truthy)
            .ok_or_else(|| {
                "this browser has no Web Serial (navigator.serial): use Chrome or Edge on a \
                 desktop, or the desktop app"
                    .to_owned()
            })?;
        let queue = SharedQueue::new(SourceState::Connecting);
        let port = Rc::new(RefCell::new(SerialIo::default()));
        let (q, p) = (queue.clone(), port.clone());
        wasm_bindgen_futures::spawn_local(async move {
            if let Err(reason) = run(&serial, baud, pick, &q, &p).await {
                q.set_disconnected(&reason);
            }
            close_port(&p).await;
        });
        Ok(Self { baud, queue, port })
    }
}

/// Pick, open and read until the end; `Err` with the reason the source ended.
async fn run(
    serial: &JsValue,
    baud: u32,
    pick: Pick,
    queue: &SharedQueue,
    shared: &Rc<RefCell<SerialIo>>,
) -> Result<(), String> {
    let port = match pick {
        Pick::Prompt => request_port(serial).await?,
        Pick::Granted => granted_port(serial).await?,
    };
    LAST_PORT.with(|p| {
        *p.borrow_mut() = Some(GrantedPort {
            usb_ids: usb_ids(&port),
            port: port.clone(),
        });
    });
    if shared.borrow().stopped {
        return Ok(());
    }
    let options = JsValue::from(Object::new());
    set(&options, "baudRate", &JsValue::from_f64(f64::from(baud)));
    call_async(&port, "open", &[&options])
        .await
        .map_err(|e| format!("cannot open the serial port: {}", js_error_text(&e)))?;
    let q = queue.clone();
    let on_disconnect = Closure::<dyn FnMut(JsValue)>::new(move |_e: JsValue| {
        q.set_disconnected(UNPLUGGED);
    });
    set(&port, "ondisconnect", on_disconnect.as_ref());
    {
        let mut s = shared.borrow_mut();
        s.port = Some(port.clone());
        s.on_disconnect = Some(on_disconnect);
        let writable = get(&port, "writable");
        if truthy(&writable) {
            s.writer = call(&writable, "getWriter", &[]).ok();
        }
        if s.stopped {
            return Ok(());
        }
    }
    queue.set_streaming();
    // A framing, parity or break error ends one stream; the port then offers a new one.
    loop {
        let readable = get(&port, "readable");
        if !truthy(&readable) || shared.borrow().stopped {
            return Ok(());
        }
        let reader = call(&readable, "getReader", &[])
            .map_err(|e| format!("cannot read the serial port: {}", js_error_text(&e)))?;
        shared.borrow_mut().reader = Some(reader.clone());
        let ended = read_loop(&reader, queue).await;
        let _ = call(&reader, "releaseLock", &[]);
        shared.borrow_mut().reader = None;
        match ended {
            Ok(()) => return Ok(()),
            Err(e) => match js_error_name(&e).as_str() {
                "BreakError" | "FramingError" | "ParityError" | "BufferOverrunError" => {
                    log::warn!("serial: {} (reading on)", js_error_text(&e));
                }
                "NetworkError" => return Err(UNPLUGGED.to_owned()),
                _ => return Err(format!("serial read failed: {}", js_error_text(&e))),
            },
        }
    }
}

/// The browser's picker: the user grants a port.
async fn request_port(serial: &JsValue) -> Result<JsValue, String> {
    call_async(serial, "requestPort", &[])
        .await
        .map_err(|e| match js_error_name(&e).as_str() {
            "NotFoundError" => "no serial port was chosen".to_owned(),
            "SecurityError" | "NotAllowedError" => format!(
                "the browser did not allow a serial port: {} (click Connect again)",
                js_error_text(&e)
            ),
            _ => format!("cannot choose a serial port: {}", js_error_text(&e)),
        })
}

/// The remembered port among the granted ones (`getPorts`): the same object, else one with
/// the same USB ids (a replugged device is a new object); never a prompt.
async fn granted_port(serial: &JsValue) -> Result<JsValue, String> {
    let ports = call_async(serial, "getPorts", &[]).await.map_err(|e| {
        format!(
            "cannot list the granted serial ports: {}",
            js_error_text(&e)
        )
    })?;
    let ports: Vec<JsValue> = js_sys::Array::from(&ports).iter().collect();
    let found = LAST_PORT.with(|last| {
        let last = last.borrow();
        let last = last.as_ref()?;
        ports
            .iter()
            .find(|p| js_sys::Object::is(p, &last.port))
            .or_else(|| {
                last.usb_ids
                    .and_then(|ids| ports.iter().find(|p| usb_ids(p) == Some(ids)))
            })
            .cloned()
    });
    found.ok_or_else(|| {
        "the serial port used before is not there: plug the device in and click Reconnect \
         (or Connect, Web Serial… to choose another port)"
            .to_owned()
    })
}

/// Read chunks until the stream ends (`Ok`, also after a cancel) or fails (`Err`).
async fn read_loop(reader: &JsValue, queue: &SharedQueue) -> Result<(), JsValue> {
    loop {
        let chunk = call_async(reader, "read", &[]).await?;
        if truthy(&get(&chunk, "done")) {
            return Ok(());
        }
        let value = get(&chunk, "value");
        if let Some(bytes) = wasm_bindgen::JsCast::dyn_ref::<Uint8Array>(&value) {
            queue.push(&bytes.to_vec());
        }
    }
}

/// Release the writer and close the port (ignoring errors: it may be gone).
async fn close_port(shared: &Rc<RefCell<SerialIo>>) {
    let (port, writer) = {
        let mut s = shared.borrow_mut();
        (s.port.take(), s.writer.take())
    };
    if let Some(writer) = writer {
        let _ = call(&writer, "releaseLock", &[]);
    }
    if let Some(port) = port {
        set(&port, "ondisconnect", &JsValue::NULL);
        let _ = call_async(&port, "close", &[]).await;
    }
    shared.borrow_mut().on_disconnect = None;
}

impl LiveSource for WebSerialSource {
    fn name(&self) -> String {
        format!("Web Serial ({} baud)", self.baud)
    }

    crate::live::queued_poll_and_state!();

    fn disconnect(&mut self, reason: &str) {
        self.queue.close(reason);
        let reader = {
            let mut s = self.port.borrow_mut();
            s.stopped = true;
            s.reader.clone()
        };
        // The pending read then resolves with done: the task releases and closes the port.
        if let Some(reader) = reader
            && let Ok(promise) = call(&reader, "cancel", &[])
        {
            wasm_bindgen_futures::spawn_local(async move {
                if let Ok(p) = wasm_bindgen::JsCast::dyn_into::<js_sys::Promise>(promise) {
                    let _ = wasm_bindgen_futures::JsFuture::from(p).await;
                }
            });
        }
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        if let SourceState::Disconnected(reason) = self.queue.state() {
            return Err(format!("not connected ({reason})"));
        }
        let writer = self
            .port
            .borrow()
            .writer
            .clone()
            .ok_or_else(|| "the serial port is not open yet".to_owned())?;
        let data = Uint8Array::from(bytes);
        let promise = call(&writer, "write", &[&data])
            .map_err(|e| format!("cannot write to the serial port: {}", js_error_text(&e)))?;
        // Writes queue in the stream; a failure shows in the log (and as no echo for Send Cal).
        wasm_bindgen_futures::spawn_local(async move {
            if let Ok(p) = wasm_bindgen::JsCast::dyn_into::<js_sys::Promise>(promise)
                && let Err(e) = wasm_bindgen_futures::JsFuture::from(p).await
            {
                log::warn!("serial write failed: {}", js_error_text(&e));
            }
        });
        Ok(())
    }
}

impl Drop for WebSerialSource {
    fn drop(&mut self) {
        self.disconnect("closed");
    }
}
