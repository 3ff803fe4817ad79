//! Helpers shared by the app's integration tests.
// Each test binary uses a different subset, so in some of them a helper is unused and in others
// none is: an `expect` would be unfulfilled there, so this one opt-out is an `allow`.
#![allow(
    clippy::allow_attributes,
    dead_code,
    reason = "each test binary uses a different subset of the helpers"
)]

use std::fmt::Write as _;

/// An x-io CSV recording of `n` samples at `rate_hz`: a constant rotation of `yaw_rate_deg_s`
/// about body z, the board flat (accelerometer +1 g on z), a constant magnetic field.
pub fn xio_csv(n: usize, rate_hz: f64, yaw_rate_deg_s: f64) -> String {
    let mut s = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),\
         Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n",
    );
    for i in 0..n {
        let t = i as f64 / rate_hz;
        let yaw = (yaw_rate_deg_s * t).to_radians();
        // Horizontal field of 20 µT seen from a body rotating about z.
        let (mx, my) = (20.0 * yaw.cos(), -20.0 * yaw.sin());
        writeln!(s, "{t:.6},0,0,{yaw_rate_deg_s},0,0,1,{mx:.4},{my:.4},40").expect("write");
    }
    s
}

/// Bytes no parser should accept.
pub fn garbage() -> Vec<u8> {
    (0..4096_u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 | 0x80)
        .collect()
}

/// `../shared/data` relative to the workspace root (the nearest ancestor of this crate with a
/// `shared/data`, so git worktrees nested deeper find it too), if present; tests skip with a
/// notice when it is absent.
pub fn shared_data() -> Option<std::path::PathBuf> {
    shared_data::data_dir()
}

/// A file or directory under `../shared/data`, `None` when absent (a failure when
/// `IMULAB_REQUIRE_DATA=1`, else a skip noted for `scripts/test.sh`'s summary).
pub fn shared_data_path(rel: &str) -> Option<std::path::PathBuf> {
    shared_data::data_path(rel)
}

/// The bytes of a file under `../shared/data`, `None` when absent or unreadable (a failure when
/// `IMULAB_REQUIRE_DATA=1`, else a skip noted for `scripts/test.sh`'s summary).
pub fn shared_data_read(rel: &str) -> Option<Vec<u8>> {
    shared_data::read(rel)
}

/// The one implementation of the data-test rules, shared with core's tests.
#[path = "../../../core/tests/shared_data/mod.rs"]
mod shared_data;

/// The app in a kittest harness of `size` points (logical), its first two frames run (the
/// first lays out, the second draws with the layout known).
pub fn harness(
    app: imulab_app::ImulabApp,
    size: egui::Vec2,
) -> egui_kittest::Harness<'static, imulab_app::ImulabApp> {
    let mut harness = egui_kittest::Harness::builder()
        .with_size(size)
        .build_ui_state(
            |ui, app: &mut imulab_app::ImulabApp| app.ui_contents(ui),
            app,
        );
    harness.run_steps(2);
    harness
}

/// Type `text` into the field labelled `label` as a user would, replacing what was there (select
/// all, type, Enter).
pub fn replace_text(
    h: &mut egui_kittest::Harness<'static, imulab_app::ImulabApp>,
    label: &str,
    text: &str,
) {
    use egui_kittest::kittest::Queryable as _;
    h.get_by_label(label).focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run_steps(1);
    h.get_by_label(label).type_text(text);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
}

/// Run frames until the loaded recording's orientation job is done, then `extra` frames more;
/// panics (failing the test) after 200 frames.
pub fn settle_orientation(
    h: &mut egui_kittest::Harness<'static, imulab_app::ImulabApp>,
    extra: usize,
) {
    for _ in 0..200 {
        h.run_steps(1);
        if h.state()
            .recording()
            .is_some_and(|s| s.orientation.is_done())
        {
            h.run_steps(extra);
            return;
        }
    }
    panic!("the orientation job did not finish");
}

/// The simulated device with its bytes changed on the way (garbage added, lines re-chunked):
/// `tamper` gets each poll's bytes and the poll time and returns what the session receives;
/// everything else is the device's own (its name too, unless `name` is given).
pub struct TamperedSim<F> {
    pub inner: imulab_app::live::SimDevice,
    pub name: Option<&'static str>,
    pub tamper: F,
}

impl<F: FnMut(Vec<u8>, f64) -> Vec<u8>> imulab_app::live::LiveSource for TamperedSim<F> {
    fn name(&self) -> String {
        self.name.map_or_else(|| self.inner.name(), str::to_owned)
    }
    fn poll(&mut self, now_secs: f64) -> Vec<u8> {
        let bytes = self.inner.poll(now_secs);
        (self.tamper)(bytes, now_secs)
    }
    fn state(&self) -> imulab_app::live::SourceState {
        self.inner.state()
    }
    fn disconnect(&mut self, reason: &str) {
        self.inner.disconnect(reason);
    }
    fn nominal_rate_hz(&self) -> Option<f64> {
        self.inner.nominal_rate_hz()
    }
    fn as_sim(&self) -> Option<&imulab_app::live::SimDevice> {
        Some(&self.inner)
    }
}

/// Whether two samples are the same to rounding (times within 1e-12 s, each reading within a
/// relative 1e-12, the same sensors present): a sample after a write and read back.
pub fn same_sample(
    a: &imulab_core::formats::ImuSample,
    b: &imulab_core::formats::ImuSample,
) -> bool {
    let v = |x: Option<nalgebra::Vector3<f64>>, y: Option<nalgebra::Vector3<f64>>| match (x, y) {
        (Some(x), Some(y)) => (x - y).norm() <= 1e-12 * (1.0 + y.norm()),
        (None, None) => true,
        _ => false,
    };
    (a.time_secs - b.time_secs).abs() < 1e-12
        && v(a.gyro_rad_per_s, b.gyro_rad_per_s)
        && v(a.accel_m_per_s2, b.accel_m_per_s2)
        && v(a.mag_ut, b.mag_ut)
}

/// eframe storage in memory, as the app's settings see it natively and in the browser.
#[derive(Default)]
pub struct MemoryStorage(pub std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// `config` simulated as the x-io CSV recording the app's Record writes, and its samples as
/// the app parses them back.
pub fn sim_recording(
    config: &imulab_core::sim::SimConfig,
) -> (
    Vec<u8>,
    Vec<imulab_core::formats::ImuSample>,
    imulab_core::sim::SimOutput,
) {
    let out = imulab_core::sim::simulate(config).expect("sim");
    let bytes = imulab_app::live::recording_bytes(&out.samples);
    let samples =
        imulab_core::formats::parse_bytes(&bytes, &imulab_core::formats::ParseOptions::default())
            .expect("parse")
            .samples;
    (bytes, samples, out)
}

/// A live source that hands out prepared chunks, one a poll, and streams for ever.
pub struct ScriptedSource {
    /// What [`imulab_app::live::LiveSource::name`] says.
    pub name: &'static str,
    /// The chunks still to hand out, first first.
    pub chunks: std::collections::VecDeque<Vec<u8>>,
}

impl ScriptedSource {
    /// A source named `name` that will hand out `chunks` in order.
    pub fn new(name: &'static str, chunks: Vec<Vec<u8>>) -> Self {
        Self {
            name,
            chunks: chunks.into(),
        }
    }
}

impl imulab_app::live::LiveSource for ScriptedSource {
    fn name(&self) -> String {
        self.name.to_owned()
    }
    fn poll(&mut self, _now_secs: f64) -> Vec<u8> {
        self.chunks.pop_front().unwrap_or_default()
    }
    fn state(&self) -> imulab_app::live::SourceState {
        imulab_app::live::SourceState::Streaming
    }
    fn disconnect(&mut self, _reason: &str) {}
}
