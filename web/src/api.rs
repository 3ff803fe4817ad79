//! `window.imulab`: the page's embedding and test API (see the crate docs).

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::cell::RefCell;
use std::sync::{Arc, OnceLock};

use eframe::egui;
use imulab_app::bridge::{Bridge, Command};
use imulab_app::live::{LiveAction, SimDeviceConfig, SimProtocol, SourceRequest};
use imulab_core::formats::{ParseOptions, parse_bytes};
use js_sys::{ArrayBuffer, Object, Reflect, Uint8Array};
use wasm_bindgen::prelude::*;

thread_local! {
    /// The app's egui context, set when eframe creates the app (to wake it up on commands).
    static EGUI_CTX: RefCell<Option<egui::Context>> = const { RefCell::new(None) };
}

/// `performance.now()` at the end of the first egui pass.
static FIRST_FRAME_MS: OnceLock<f64> = OnceLock::new();

pub fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}

/// Called from eframe's app creator.
pub fn set_egui_ctx(ctx: &egui::Context) {
    ctx.on_end_pass(
        "imulab_web first frame",
        Arc::new(|_ctx| {
            FIRST_FRAME_MS.get_or_init(now_ms);
        }),
    );
    EGUI_CTX.with(|c| *c.borrow_mut() = Some(ctx.clone()));
}

/// Make the app run a frame soon (it may be idle when paused).
pub fn request_repaint() {
    EGUI_CTX.with(|c| {
        if let Some(ctx) = c.borrow().as_ref() {
            ctx.request_repaint();
        }
    });
}

/// Queue a command for the app and wake it up.
fn send(bridge: &Bridge, command: Command) {
    bridge.send(command);
    request_repaint();
}

/// Queue a recording for the app, as if the user had dropped it.
pub fn load_bytes(bridge: &Bridge, name: String, bytes: Vec<u8>) {
    log::info!("loading {name} ({} bytes)", bytes.len());
    send(bridge, Command::LoadBytes { name, bytes });
}

fn type_error(message: &str) -> JsValue {
    js_sys::TypeError::new(message).into()
}

/// The bytes of a `Uint8Array` (any view) or an `ArrayBuffer`.
pub fn bytes_from_js(value: &JsValue) -> Result<Vec<u8>, JsValue> {
    if let Some(array) = value.dyn_ref::<Uint8Array>() {
        Ok(array.to_vec())
    } else if let Some(buffer) = value.dyn_ref::<ArrayBuffer>() {
        Ok(Uint8Array::new(buffer).to_vec())
    } else {
        Err(type_error("expected a Uint8Array or an ArrayBuffer"))
    }
}

fn set(target: &JsValue, key: &str, value: &JsValue) -> Result<(), JsValue> {
    Reflect::set(target, &JsValue::from_str(key), value).map(|_| ())
}

fn status_js(bridge: &Bridge) -> Result<JsValue, JsValue> {
    let json = serde_json::to_string(&bridge.status())
        .map_err(|e| JsValue::from(js_sys::Error::new(&format!("status: {e}"))))?;
    js_sys::JSON::parse(&json)
}

/// `window.imulab.benchRefit()`: time the live calibration's refit in this browser. Fills a
/// [`LiveBuffer`] from the simulator's demo recording (its magnetometer in µT, hard and soft
/// iron known), then times `push` + `refit` of the full buffer; returns
/// `{readings, iterations, median_ms, best_ms, mean_ms, hard_iron_ut, true_hard_iron_ut,
/// field_strength_ut}`.
fn bench_refit() -> Result<JsValue, JsValue> {
    use imulab_core::calibration::{LiveBuffer, LiveOptions};
    const ITERATIONS: usize = 200;

    let js_err = |what: &str| JsValue::from(js_sys::Error::new(what));
    let config = imulab_core::sim::demo_config();
    let sim = imulab_core::sim::simulate(&config)
        .map_err(|e| js_err(&format!("simulate failed: {e}")))?;
    let stream: Vec<_> = sim.samples.iter().filter_map(|s| s.mag_ut).collect();
    if stream.is_empty() {
        return Err(js_err("the simulator gave no magnetometer readings"));
    }
    let mut live = LiveBuffer::new(LiveOptions::default());
    for m in &stream {
        live.push(*m);
    }
    let mut times_ms = Vec::with_capacity(ITERATIONS);
    for m in stream.iter().cycle().take(ITERATIONS) {
        let t0 = now_ms();
        live.push(*m);
        let _ = live.refit();
        times_ms.push(now_ms() - t0);
    }
    // performance.now() is coarsened (0.1 ms or more in some browsers): also time the whole loop.
    let t0 = now_ms();
    for m in stream.iter().cycle().take(ITERATIONS) {
        live.push(*m);
        let _ = live.refit();
    }
    let mean_ms = (now_ms() - t0) / ITERATIONS as f64;
    times_ms.sort_by(f64::total_cmp);
    // ITERATIONS (> 0) times were taken; NaN would only mean none.
    let median_ms = times_ms.get(ITERATIONS / 2).copied().unwrap_or(f64::NAN);
    let best_ms = times_ms.first().copied().unwrap_or(f64::NAN);
    let hard = live
        .calibration()
        .map(|c| c.hard_iron)
        .ok_or_else(|| js_err("the live buffer has no calibration"))?;
    let out = JsValue::from(Object::new());
    set(
        &out,
        "readings",
        &JsValue::from_f64(live.points().len() as f64),
    )?;
    set(&out, "iterations", &JsValue::from_f64(ITERATIONS as f64))?;
    set(&out, "median_ms", &JsValue::from_f64(median_ms))?;
    set(&out, "best_ms", &JsValue::from_f64(best_ms))?;
    set(&out, "mean_ms", &JsValue::from_f64(mean_ms))?;
    let hard_js = js_sys::Array::new();
    for c in hard.iter() {
        hard_js.push(&JsValue::from_f64(*c));
    }
    set(&out, "hard_iron_ut", &hard_js)?;
    let truth_js = js_sys::Array::new();
    for c in config.hard_iron_ut.iter() {
        truth_js.push(&JsValue::from_f64(*c));
    }
    set(&out, "true_hard_iron_ut", &truth_js)?;
    set(
        &out,
        "field_strength_ut",
        &JsValue::from_f64(config.field_strength_ut),
    )?;
    Ok(out)
}

/// `window.imulab.benchFilters()`: time every registered filter (`filter::FILTERS`, 9D where
/// it can use the magnetometer) in this browser on the simulator's demo recording, fed sample
/// by sample as `imulab fuse` does; returns `[{name, samples, ms, samples_per_sec,
/// ns_per_sample, final_error_deg}]` (the last: the angle between the orientation after one
/// pass and the simulator's truth, a check that the filters really track it).
fn bench_filters() -> Result<JsValue, JsValue> {
    use imulab_core::filter::{FILTERS, build_filter};
    /// Repeat the recording until at least this many samples were timed per filter.
    const MIN_SAMPLES: usize = 400_000;

    let js_err = |what: &str| JsValue::from(js_sys::Error::new(what));
    // The demo recording, its magnetometer calibrated by the simulator's true calibration: the
    // workload `filter_speed --demo` times natively.
    let workload = imulab_core::sim::workload::demo_workload()
        .map_err(|e| js_err(&format!("simulate failed: {e}")))?;
    let (inputs, truth_last) = (workload.inputs, workload.truth_last);
    if inputs.is_empty() {
        return Err(js_err("the simulator gave too few samples"));
    }
    let passes = MIN_SAMPLES.div_ceil(inputs.len());
    let out = js_sys::Array::new();
    for spec in FILTERS {
        let Ok(mut filter) = build_filter(spec.name, true) else {
            continue;
        };
        // One untimed pass: initialisation and the final-error check.
        for i in &inputs {
            filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
        }
        let error_deg = filter.earth_from_body().angle_to(&truth_last).to_degrees();
        // Warm up: V8 runs new wasm code in its baseline compiler first and swaps in the
        // optimised code when a background compile finishes (slow when the cores are busy):
        // without this the first filter timed was measured far slower than its steady speed.
        for _ in 0..passes.div_ceil(2) {
            for i in &inputs {
                filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
            }
        }
        let t0 = now_ms();
        for _ in 0..passes {
            for i in &inputs {
                filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
            }
        }
        let ms = (now_ms() - t0).max(0.001);
        let n = passes * inputs.len();
        let row = JsValue::from(Object::new());
        set(&row, "name", &JsValue::from_str(spec.name))?;
        set(&row, "samples", &JsValue::from_f64(n as f64))?;
        set(&row, "ms", &JsValue::from_f64(ms))?;
        set(
            &row,
            "samples_per_sec",
            &JsValue::from_f64(n as f64 / (ms / 1000.0)),
        )?;
        set(
            &row,
            "ns_per_sample",
            &JsValue::from_f64(ms * 1e6 / n as f64),
        )?;
        set(&row, "final_error_deg", &JsValue::from_f64(error_deg))?;
        out.push(&row);
    }
    Ok(out.into())
}

fn bench_parse(value: &JsValue) -> Result<JsValue, JsValue> {
    /// At least this many parses, then more until this much time has passed (or 50 parses).
    const MIN_ITERATIONS: usize = 3;
    const MIN_TOTAL_MS: f64 = 1000.0;
    const MAX_ITERATIONS: usize = 50;

    let bytes = bytes_from_js(value)?;
    let options = ParseOptions::default();
    let mut times_ms = Vec::new();
    let mut rows = 0;
    let start = now_ms();
    while times_ms.len() < MIN_ITERATIONS
        || (now_ms() - start < MIN_TOTAL_MS && times_ms.len() < MAX_ITERATIONS)
    {
        let t0 = now_ms();
        let recording = parse_bytes(&bytes, &options)
            .map_err(|e| JsValue::from(js_sys::Error::new(&format!("parse failed: {e}"))))?;
        times_ms.push(now_ms() - t0);
        rows = recording.samples.len();
    }
    times_ms.sort_by(f64::total_cmp);
    // At least MIN_ITERATIONS (> 0) times were taken; NaN would only mean none.
    let median_ms = times_ms
        .get(times_ms.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let best_ms = times_ms.first().copied().unwrap_or(f64::NAN);
    // performance.now() is coarsened (0.1 ms or more); guard against a zero duration.
    let per_sec = |ms: f64| rows as f64 / (ms.max(0.001) / 1000.0);

    let out = JsValue::from(Object::new());
    set(&out, "rows", &JsValue::from_f64(rows as f64))?;
    set(&out, "bytes", &JsValue::from_f64(bytes.len() as f64))?;
    set(
        &out,
        "iterations",
        &JsValue::from_f64(times_ms.len() as f64),
    )?;
    set(&out, "median_ms", &JsValue::from_f64(median_ms))?;
    set(&out, "best_ms", &JsValue::from_f64(best_ms))?;
    set(&out, "rows_per_sec", &JsValue::from_f64(per_sec(median_ms)))?;
    set(
        &out,
        "best_rows_per_sec",
        &JsValue::from_f64(per_sec(best_ms)),
    )?;
    Ok(out)
}

/// `obj[key]` as a number, `None` when absent (`undefined`/`null`), an error when not a number.
fn opt_number(obj: &JsValue, key: &str) -> Result<Option<f64>, JsValue> {
    let v = Reflect::get(obj, &JsValue::from_str(key))?;
    if v.is_undefined() || v.is_null() {
        return Ok(None);
    }
    v.as_f64()
        .filter(|x| x.is_finite())
        .map(Some)
        .ok_or_else(|| type_error(&format!("connect(): {key} must be a finite number")))
}

/// `obj[key]` as three numbers, `None` when absent.
fn opt_vec3(obj: &JsValue, key: &str) -> Result<Option<[f64; 3]>, JsValue> {
    let v = Reflect::get(obj, &JsValue::from_str(key))?;
    if v.is_undefined() || v.is_null() {
        return Ok(None);
    }
    let bad = || type_error(&format!("connect(): {key} must be an array of 3 numbers"));
    let array = v.dyn_into::<js_sys::Array>().map_err(|_| bad())?;
    if array.length() != 3 {
        return Err(bad());
    }
    let mut out = [0.0; 3];
    for (i, o) in (0u32..).zip(out.iter_mut()) {
        *o = array
            .get(i)
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(bad)?;
    }
    Ok(Some(out))
}

/// The [`SourceRequest`] for `window.imulab.connect(options)`:
/// `{kind: 'sim', rate_hz?, protocol?: 'motioncal_raw'|'xio_csv', noise_scale?,
/// hard_iron_ut?: [x,y,z], soft_iron_scale?: [x,y,z], motion_amplitude_rad_per_s?, seed?}`,
/// `{kind: 'websocket', url}`, `{kind: 'web_serial', baud?}` (default 115200),
/// `{kind: 'device_sensors'}`.
fn request_from_js(options: &JsValue) -> Result<SourceRequest, JsValue> {
    let kind = Reflect::get(options, &JsValue::from_str("kind"))
        .ok()
        .and_then(|k| k.as_string())
        .ok_or_else(|| {
            type_error(
                "connect(options): options.kind must be 'sim', 'websocket', 'web_serial' or \
                 'device_sensors'",
            )
        })?;
    match kind.as_str() {
        "sim" => {
            let mut c = SimDeviceConfig::default();
            if let Some(v) = opt_number(options, "rate_hz")? {
                c.rate_hz = v;
            }
            if let Some(v) = opt_number(options, "noise_scale")? {
                c.noise_scale = v;
            }
            if let Some(v) = opt_number(options, "motion_amplitude_rad_per_s")? {
                c.motion_amplitude_rad_per_s = v;
            }
            if let Some(v) = opt_number(options, "seed")? {
                // A seed is any non-negative integer; fractions are cut.
                c.seed = v.max(0.0) as u64;
            }
            if let Some(v) = opt_vec3(options, "hard_iron_ut")? {
                c.hard_iron_ut = v.into();
            }
            if let Some(v) = opt_vec3(options, "soft_iron_scale")? {
                c.soft_iron_scale = v.into();
            }
            let protocol = Reflect::get(options, &JsValue::from_str("protocol"))?;
            c.protocol = match protocol.as_string().as_deref() {
                None if protocol.is_undefined() => SimProtocol::MotionCalRaw,
                Some("motioncal_raw") => SimProtocol::MotionCalRaw,
                Some("xio_csv") => SimProtocol::XioCsv,
                _ => {
                    return Err(type_error(
                        "connect(): protocol must be 'motioncal_raw' or 'xio_csv'",
                    ));
                }
            };
            Ok(SourceRequest::Sim(c.clamped()))
        }
        "websocket" => {
            let url = Reflect::get(options, &JsValue::from_str("url"))?
                .as_string()
                .ok_or_else(|| {
                    type_error("connect({kind: 'websocket', url}): url must be a string")
                })?;
            Ok(SourceRequest::WebSocket { url })
        }
        "web_serial" => {
            let baud = opt_number(options, "baud")?.unwrap_or(115_200.0);
            if !(300.0..=4_000_000.0).contains(&baud) {
                return Err(type_error("connect(): baud must be 300 to 4000000"));
            }
            // In range, so the cast is exact for integers (a fraction is cut).
            Ok(SourceRequest::WebSerial { baud: baud as u32 })
        }
        "device_sensors" => Ok(SourceRequest::DeviceSensors),
        other => Err(type_error(&format!(
            "connect(): unknown kind {other:?}: use 'sim', 'websocket', 'web_serial' or \
             'device_sensors'"
        ))),
    }
}

/// Create `window.imulab`.
pub fn install(bridge: &Bridge) -> Result<(), JsValue> {
    let window = web_sys::window().ok_or_else(|| type_error("no window"))?;
    let api = JsValue::from(Object::new());

    let b = bridge.clone();
    let status = Closure::<dyn Fn() -> Result<JsValue, JsValue>>::new(move || status_js(&b));
    set(&api, "status", &status.into_js_value())?;

    let b = bridge.clone();
    let load = Closure::<dyn Fn(JsValue, JsValue) -> Result<(), JsValue>>::new(
        move |name: JsValue, bytes: JsValue| {
            let name = name
                .as_string()
                .ok_or_else(|| type_error("loadBytes(name, bytes): name must be a string"))?;
            load_bytes(&b, name, bytes_from_js(&bytes)?);
            Ok(())
        },
    );
    set(&api, "loadBytes", &load.into_js_value())?;

    // loadReference(name, bytes): a reference orientation beside the loaded recording;
    // status().reference has its scores.
    let b = bridge.clone();
    let load_reference = Closure::<dyn Fn(JsValue, JsValue) -> Result<(), JsValue>>::new(
        move |name: JsValue, bytes: JsValue| {
            let name = name
                .as_string()
                .ok_or_else(|| type_error("loadReference(name, bytes): name must be a string"))?;
            let bytes = bytes_from_js(&bytes)?;
            send(&b, Command::LoadReference { name, bytes });
            Ok(())
        },
    );
    set(&api, "loadReference", &load_reference.into_js_value())?;

    let b = bridge.clone();
    let play = Closure::<dyn Fn()>::new(move || send(&b, Command::SetPlaying { playing: true }));
    set(&api, "play", &play.into_js_value())?;
    let b = bridge.clone();
    let pause = Closure::<dyn Fn()>::new(move || send(&b, Command::SetPlaying { playing: false }));
    set(&api, "pause", &pause.into_js_value())?;
    let b = bridge.clone();
    let seek =
        Closure::<dyn Fn(f64)>::new(move |time_secs: f64| send(&b, Command::Seek { time_secs }));
    set(&api, "seek", &seek.into_js_value())?;
    let b = bridge.clone();
    let speed =
        Closure::<dyn Fn(f64)>::new(move |speed: f64| send(&b, Command::SetSpeed { speed }));
    set(&api, "setSpeed", &speed.into_js_value())?;
    let b = bridge.clone();
    let mode = Closure::<dyn Fn(String)>::new(move |name: String| {
        send(&b, Command::SetMode { name });
    });
    set(&api, "setMode", &mode.into_js_value())?;

    // Live devices: connect(options) (see `request_from_js`), sendCal(), disconnect(),
    // reconnect() (the last source again; Web Serial without a new permission prompt),
    // closeLive(). Results show in status().live (and status().last_error when opening fails).
    let b = bridge.clone();
    let connect =
        Closure::<dyn Fn(JsValue) -> Result<(), JsValue>>::new(move |options: JsValue| {
            let request = request_from_js(&options)?;
            send(&b, Command::Live(LiveAction::Connect(request)));
            Ok(())
        });
    set(&api, "connect", &connect.into_js_value())?;
    for (name, action) in [
        ("startRecording", LiveAction::StartRecording),
        ("stopRecording", LiveAction::StopRecording),
        ("sendCal", LiveAction::SendCal),
        ("disconnect", LiveAction::Disconnect),
        ("reconnect", LiveAction::Reconnect),
        ("closeLive", LiveAction::Close),
    ] {
        let b = bridge.clone();
        let f = Closure::<dyn Fn()>::new(move || send(&b, Command::Live(action.clone())));
        set(&api, name, &f.into_js_value())?;
    }

    // The restore prompt (status().restore): restore() opens the unfinished live recording of
    // an earlier page as a recording, discardRestore() deletes it.
    for (name, restore) in [("restore", true), ("discardRestore", false)] {
        let b = bridge.clone();
        let f = Closure::<dyn Fn()>::new(move || send(&b, Command::Restore { restore }));
        set(&api, name, &f.into_js_value())?;
    }

    // layoutReport(): the last layout report (null before the first), asking for one of the
    // next frame: call it, wait a frame or two, call it again (its `frame` says which).
    let b = bridge.clone();
    let layout = Closure::<dyn Fn() -> Result<JsValue, JsValue>>::new(move || {
        b.request_layout_report();
        request_repaint();
        match b.layout_report() {
            Some(report) => serde_json::to_string(&report)
                .map_err(|e| JsValue::from(js_sys::Error::new(&format!("layoutReport: {e}"))))
                .and_then(|json| js_sys::JSON::parse(&json)),
            None => Ok(JsValue::NULL),
        }
    });
    set(&api, "layoutReport", &layout.into_js_value())?;

    let open = Closure::<dyn Fn() -> bool>::new(crate::loading::open_file_picker);
    set(&api, "openFile", &open.into_js_value())?;

    let bench = Closure::<dyn Fn(JsValue) -> Result<JsValue, JsValue>>::new(|bytes: JsValue| {
        bench_parse(&bytes)
    });
    set(&api, "benchParse", &bench.into_js_value())?;
    let refit = Closure::<dyn Fn() -> Result<JsValue, JsValue>>::new(bench_refit);
    set(&api, "benchRefit", &refit.into_js_value())?;
    let filters = Closure::<dyn Fn() -> Result<JsValue, JsValue>>::new(bench_filters);
    set(&api, "benchFilters", &filters.into_js_value())?;

    let frames = Closure::<dyn Fn() -> f64>::new(|| {
        EGUI_CTX.with(|c| {
            c.borrow()
                .as_ref()
                .map_or(0.0, |ctx| ctx.cumulative_frame_nr() as f64)
        })
    });
    set(&api, "frames", &frames.into_js_value())?;

    let first = Closure::<dyn Fn() -> JsValue>::new(|| {
        FIRST_FRAME_MS
            .get()
            .map_or(JsValue::NULL, |ms| JsValue::from_f64(*ms))
    });
    set(&api, "firstFrameMs", &first.into_js_value())?;

    // Test hook: a deliberate panic, to check that the error overlay appears. Harmless: it only
    // stops this page's own app.
    let panic = Closure::<dyn Fn()>::new(|| {
        panic!("deliberate test panic from window.imulab._testPanic()");
    });
    set(&api, "_testPanic", &panic.into_js_value())?;

    set(
        &api,
        "version",
        &JsValue::from_str(env!("CARGO_PKG_VERSION")),
    )?;
    set(&window, "imulab", &api)
}
