//! The phone's (or tablet's) own motion sensors as a live source: `devicemotion` events
//! (accelerometer including gravity, gyroscope) and, where the browser exposes it, the Generic
//! Sensor API's `Magnetometer`. Each motion event becomes one row of a CSV stream whose header
//! names the units, so core's parser reads it like any CSV recording:
//!
//! ```text
//! Time (s),Gyroscope X (deg/s),…,Accelerometer X (m/s^2),…,Magnetometer X (uT),…
//! ```
//!
//! Frames and signs. Both APIs report in the W3C device coordinate frame: x towards the right
//! of the screen, y towards its top, z out of the screen towards the viewer (right-handed, in
//! the device's natural orientation, not rotated with the screen). That frame is taken as the
//! body frame unchanged:
//! - `accelerationIncludingGravity` (m/s²) is what an accelerometer measures (specific force):
//!   lying flat, screen up, it reads about (0, 0, +9.81), as a board's accelerometer does;
//! - `rotationRate` (deg/s, right-handed) gives `beta` about x, `gamma` about y, `alpha` about
//!   z: the row's gyroscope is `(beta, gamma, alpha)`;
//! - `Magnetometer` x, y, z (µT) are in the same device frame (its default `referenceFrame`).
//!
//! Time is the event's `timeStamp` (ms since the page loaded), in seconds. The magnetometer
//! runs at its own rate: each row carries its latest reading (empty cells until the first).
//! iOS asks for permission (`DeviceMotionEvent.requestPermission()`, which must follow a tap).

use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;

use js_sys::{Function, Object, Reflect};
use wasm_bindgen::closure::Closure;
use wasm_bindgen::{JsCast as _, JsValue};

use super::{SharedQueue, call, call_async, get, js_error_text, set, truthy};
use crate::live::{LiveSource, SourceState};

/// Seconds to wait for the first reading before saying that there is no sensor.
const FIRST_READING_TIMEOUT_SECS: f64 = 5.0;

/// Rate asked of the magnetometer, Hz.
const MAGNETOMETER_HZ: f64 = 50.0;

const HEADER_MOTION: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),\
    Gyroscope Z (deg/s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2)";
const HEADER_MAG: &str = ",Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)";

/// What the event handlers share.
#[derive(Default)]
struct Inner {
    /// The latest magnetometer reading, µT.
    mag_ut: Option<[f64; 3]>,
    with_mag: bool,
    /// Rows with a reading so far.
    rows: u64,
    stopped: bool,
    on_motion: Option<Closure<dyn FnMut(JsValue)>>,
    magnetometer: Option<JsValue>,
    on_reading: Option<Closure<dyn FnMut(JsValue)>>,
    on_mag_error: Option<Closure<dyn FnMut(JsValue)>>,
}

/// The device's motion sensors.
pub struct DeviceSensorsSource {
    queue: SharedQueue,
    inner: Rc<RefCell<Inner>>,
    first_poll_secs: Option<f64>,
}

impl DeviceSensorsSource {
    /// Start listening (after the permission prompt where the browser has one).
    ///
    /// # Errors
    /// The browser has no `DeviceMotionEvent`.
    pub fn open() -> Result<Self, String> {
        let window = web_sys::window().ok_or_else(|| "no window".to_owned())?;
        let motion_event = get(&window, "DeviceMotionEvent");
        if !truthy(&motion_event) {
            return Err("this browser exposes no motion sensors (no DeviceMotionEvent)".to_owned());
        }
        let queue = SharedQueue::new(SourceState::Connecting);
        let inner = Rc::new(RefCell::new(Inner::default()));
        let with_mag = truthy(&get(&window, "Magnetometer"));
        inner.borrow_mut().with_mag = with_mag;
        let header = if with_mag {
            format!("{HEADER_MOTION}{HEADER_MAG}\n")
        } else {
            format!("{HEADER_MOTION}\n")
        };
        // The header waits in the queue until the first reading (set_streaming) is polled.
        queue.push(header.as_bytes());
        let (q, i) = (queue.clone(), inner.clone());
        let window = JsValue::from(window);
        if get(&motion_event, "requestPermission").is_function() {
            wasm_bindgen_futures::spawn_local(async move {
                match call_async(&motion_event, "requestPermission", &[]).await {
                    Ok(answer) if answer.as_string().as_deref() == Some("granted") => {
                        start(&window, &q, &i);
                    }
                    Ok(_) => q.set_disconnected("permission to use the motion sensors was denied"),
                    Err(e) => q.set_disconnected(&format!(
                        "motion sensors: {} (tap Connect again)",
                        js_error_text(&e)
                    )),
                }
            });
        } else {
            start(&window, &q, &i);
        }
        Ok(Self {
            queue,
            inner,
            first_poll_secs: None,
        })
    }
}

/// Listen to `devicemotion` and start the magnetometer.
fn start(window: &JsValue, queue: &SharedQueue, inner: &Rc<RefCell<Inner>>) {
    if inner.borrow().stopped {
        return;
    }
    let (q, i) = (queue.clone(), inner.clone());
    let on_motion = Closure::<dyn FnMut(JsValue)>::new(move |event: JsValue| {
        let mut inner = i.borrow_mut();
        if let Some(row) = motion_row(&event, inner.with_mag, inner.mag_ut) {
            inner.rows += 1;
            q.push(row.as_bytes());
            q.set_streaming();
        }
    });
    let _ = call(
        window,
        "addEventListener",
        &[&JsValue::from_str("devicemotion"), on_motion.as_ref()],
    );
    inner.borrow_mut().on_motion = Some(on_motion);
    if inner.borrow().with_mag {
        start_magnetometer(window, inner);
    }
}

/// `new Magnetometer({frequency})`, its `reading` and `error` handlers, `start()`. A
/// magnetometer that fails (no permission, no sensor) only leaves the magnetometer cells empty.
fn start_magnetometer(window: &JsValue, inner: &Rc<RefCell<Inner>>) {
    let Ok(constructor) = get(window, "Magnetometer").dyn_into::<Function>() else {
        return;
    };
    let options = JsValue::from(Object::new());
    set(&options, "frequency", &JsValue::from_f64(MAGNETOMETER_HZ));
    let args = js_sys::Array::of1(&options);
    let sensor = match Reflect::construct(&constructor, &args) {
        Ok(sensor) => sensor,
        Err(e) => {
            log::warn!("Magnetometer: {}", js_error_text(&e));
            return;
        }
    };
    let (i, s) = (inner.clone(), sensor.clone());
    let on_reading = Closure::<dyn FnMut(JsValue)>::new(move |_e: JsValue| {
        let xyz = [get(&s, "x"), get(&s, "y"), get(&s, "z")].map(|v| v.as_f64());
        if let [Some(x), Some(y), Some(z)] = xyz
            && x.is_finite()
            && y.is_finite()
            && z.is_finite()
        {
            i.borrow_mut().mag_ut = Some([x, y, z]);
        }
    });
    let on_mag_error = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| {
        log::warn!("Magnetometer: {}", js_error_text(&get(&e, "error")));
    });
    set(&sensor, "onreading", on_reading.as_ref());
    set(&sensor, "onerror", on_mag_error.as_ref());
    if let Err(e) = call(&sensor, "start", &[]) {
        log::warn!("Magnetometer: {}", js_error_text(&e));
    }
    let mut inner = inner.borrow_mut();
    inner.magnetometer = Some(sensor);
    inner.on_reading = Some(on_reading);
    inner.on_mag_error = Some(on_mag_error);
}

/// `obj[key]` as a finite number.
fn num(obj: &JsValue, key: &str) -> Option<f64> {
    get(obj, key).as_f64().filter(|v| v.is_finite())
}

/// Three cells (empty when missing) after a comma each.
fn cells(out: &mut String, values: [Option<f64>; 3]) {
    for v in values {
        out.push(',');
        if let Some(v) = v {
            // Writing into a String cannot fail.
            let _ = write!(out, "{v:.5}");
        }
    }
}

/// One CSV row for a `devicemotion` event (see the module docs), `None` when it carries no
/// reading at all (desktop browsers send one such event). `with_mag`: the stream has
/// magnetometer columns; `mag_ut` the latest magnetometer reading.
fn motion_row(event: &JsValue, with_mag: bool, mag_ut: Option<[f64; 3]>) -> Option<String> {
    let time_secs = num(event, "timeStamp")? / 1000.0;
    let accel = get(event, "accelerationIncludingGravity");
    let rate = get(event, "rotationRate");
    let accel = [num(&accel, "x"), num(&accel, "y"), num(&accel, "z")];
    // Device x, y, z: beta, gamma, alpha.
    let gyro = [num(&rate, "beta"), num(&rate, "gamma"), num(&rate, "alpha")];
    if accel.iter().chain(&gyro).all(Option::is_none) {
        return None;
    }
    let mut row = String::with_capacity(96);
    let _ = write!(row, "{time_secs:.6}");
    cells(&mut row, gyro);
    cells(&mut row, accel);
    if with_mag {
        cells(&mut row, mag_ut.map_or([None; 3], |m| m.map(Some)));
    }
    row.push('\n');
    Some(row)
}

impl DeviceSensorsSource {
    fn stop(&mut self, reason: &str) {
        self.queue.close(reason);
        let mut inner = self.inner.borrow_mut();
        inner.stopped = true;
        if let Some(on_motion) = inner.on_motion.take()
            && let Some(window) = web_sys::window()
        {
            let _ = call(
                &window,
                "removeEventListener",
                &[&JsValue::from_str("devicemotion"), on_motion.as_ref()],
            );
        }
        if let Some(sensor) = inner.magnetometer.take() {
            let _ = call(&sensor, "stop", &[]);
            set(&sensor, "onreading", &JsValue::NULL);
            set(&sensor, "onerror", &JsValue::NULL);
        }
        inner.on_reading = None;
        inner.on_mag_error = None;
    }
}

impl LiveSource for DeviceSensorsSource {
    fn name(&self) -> String {
        if self.inner.borrow().with_mag {
            "This device's sensors (accelerometer, gyroscope, magnetometer)".to_owned()
        } else {
            "This device's sensors (accelerometer, gyroscope)".to_owned()
        }
    }

    fn poll(&mut self, now_secs: f64) -> Vec<u8> {
        let first = *self.first_poll_secs.get_or_insert(now_secs);
        match self.queue.state() {
            // The header alone is held back until a reading arrives.
            SourceState::Connecting => {
                if now_secs - first > FIRST_READING_TIMEOUT_SECS && self.inner.borrow().rows == 0 {
                    self.stop(
                        "no motion readings arrived: this device has no motion sensors the \
                         browser exposes",
                    );
                }
                Vec::new()
            }
            _ => self.queue.drain(),
        }
    }

    fn state(&self) -> SourceState {
        self.queue.state()
    }

    fn disconnect(&mut self, reason: &str) {
        self.stop(reason);
    }
}

impl Drop for DeviceSensorsSource {
    fn drop(&mut self) {
        self.stop("closed");
    }
}
