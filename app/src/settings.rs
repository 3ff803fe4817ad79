//! Settings and layout that persist between runs (eframe storage: a file on the desktop,
//! `localStorage` in the browser).

use crate::playback::Playback;

/// Storage key of [`Settings`].
pub const SETTINGS_KEY: &str = "imulab.settings";
/// Storage key of the device view's settings (grid, compass, axes, labels).
pub const DEVICE_VIEW_KEY: &str = "imulab.device_view";
/// Storage key of the point-cloud view's settings.
pub const POINT_CLOUD_KEY: &str = "imulab.point_cloud";
/// Storage key of the user's device model (OBJ text).
pub const MODEL_KEY: &str = "imulab.model";
/// Largest user model kept in storage, bytes (browsers allow ~5 MB of `localStorage` per site).
pub const MAX_STORED_MODEL_BYTES: usize = 2 << 20;

/// Read the JSON value stored under `key` (`None` if absent or unreadable, e.g. written by an
/// older version).
///
/// JSON through `serde_json` rather than eframe's RON helpers: eframe's `persistence` feature
/// (RON, and serialising egui's whole memory) costs about 0.4 MB of `.wasm`, so the web build
/// leaves it out and keeps the layout in [`Settings`] instead (the browser's `localStorage` is
/// there without it).
pub fn get_json<T: serde::de::DeserializeOwned>(
    storage: &dyn eframe::Storage,
    key: &str,
) -> Option<T> {
    let text = storage.get_string(key)?;
    match serde_json::from_str(&text) {
        Ok(v) => Some(v),
        Err(e) => {
            log::debug!("ignoring the stored {key}: {e}");
            None
        }
    }
}

/// Store `value` as JSON under `key`.
pub fn set_json<T: serde::Serialize>(storage: &mut dyn eframe::Storage, key: &str, value: &T) {
    match serde_json::to_string(value) {
        Ok(text) => storage.set_string(key, text),
        Err(e) => log::warn!("cannot store {key}: {e}"),
    }
}

/// Feathered (anti-aliased) edges on egui's shapes and lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum AntiAliasing {
    /// On, except on a software renderer (`SwiftShader`, llvmpipe), where feathering roughly
    /// triples the triangles of every line and costs 6–11 ms a frame at 1280×800.
    #[default]
    Auto,
    /// Always on.
    On,
    /// Always off.
    Off,
}

impl AntiAliasing {
    /// Whether to feather, given whether the renderer is a software one.
    pub fn enabled(self, software_renderer: bool) -> bool {
        match self {
            Self::Auto => !software_renderer,
            Self::On => true,
            Self::Off => false,
        }
    }
}

/// The app's modes, chosen in the top bar.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Play a recording: the device, readouts, point cloud and plots.
    #[default]
    View,
    /// Calibrate the magnetometer: fit hard and soft iron, apply, export, send to the device.
    Calibrate,
    /// Orientation maths for students and teachers.
    Learn,
}

impl Mode {
    /// Every mode, in top-bar order.
    pub const ALL: [Self; 3] = [Self::View, Self::Calibrate, Self::Learn];

    /// The name on its top-bar button.
    pub fn label(self) -> &'static str {
        match self {
            Self::View => "Orientation",
            Self::Calibrate => "Calibrate",
            Self::Learn => "Learn",
        }
    }

    /// The button's tooltip.
    pub fn tooltip(self) -> &'static str {
        match self {
            Self::View => {
                "Play the recording: 3D device, orientation readouts, magnetometer cloud, plots"
            }
            Self::Calibrate => "Calibrate the magnetometer: fits, coverage, exports",
            Self::Learn => {
                "Learn orientation maths: Euler angles, matrices, quaternions, hard and soft iron"
            }
        }
    }
}

/// Which panels are shown and how the views behave.
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent on/off switches of a settings form, not a state machine"
)]
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The mode shown.
    pub mode: Mode,
    /// Orientation readouts (left side panel).
    pub show_readouts: bool,
    /// Magnetometer point cloud (right side panel).
    pub show_point_cloud: bool,
    /// Recording details and warnings (right side panel, below the cloud).
    pub show_info: bool,
    /// Time-series plots (bottom panel).
    pub show_plots: bool,
    /// Height of the plots panel, points.
    pub plots_height: f32,
    /// Width of the readouts panel, points.
    pub readouts_width: f32,
    /// Width of the right panel (point cloud and info), points.
    pub right_width: f32,
    /// Width of the time window shown in the plots, seconds.
    pub plot_window_secs: f64,
    /// Grid lines in the plots.
    pub plot_grid: bool,
    /// Dark theme (otherwise light).
    pub dark_mode: bool,
    /// Anti-aliased (feathered) shapes and lines in the 2D UI.
    pub ui_anti_aliasing: AntiAliasing,
    /// Playback speed and looping (the position is not restored).
    pub playback_speed: f64,
    /// Loop at the end of the recording.
    pub looping: bool,
    /// The Connect menu's last choices (baud, port, URL).
    pub connect: ConnectSettings,
    /// The orientation filters (picker in the side panel): for playback and live.
    pub filters: crate::orientation::FilterChoice,
    /// The Local field: the user's place as typed and the heading reference (magnetic / true).
    pub field: crate::field::FieldSettings,
}

/// The Connect menu's form: what the user last chose, persisted.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ConnectSettings {
    /// Serial baud rate, bits per second (Web Serial and native serial). Default 115200
    /// (the Adafruit/PJRC calibration sketches).
    pub baud: u32,
    /// Native serial port path last used (`/dev/ttyACM0`, `COM3`); empty: none yet.
    pub serial_port: String,
    /// WebSocket URL last used. Default `ws://127.0.0.1:8081`.
    pub websocket_url: String,
    /// UDP port to listen on (native). Default 8082.
    pub udp_port: u16,
    /// The earth frame an x-IMU3 reports its orientation in: the device's "AHRS axes
    /// convention" setting, which is not in its data stream. Default NWU (the device's
    /// default). Stored by name (`"ned"`, `"enu"`, `"nwu"`).
    #[serde(with = "earth_frame_name")]
    pub ximu3_earth_frame: imulab_core::filter::EarthFrame,
}

/// An [`imulab_core::filter::EarthFrame`] stored by its name; an unknown name reads as NWU.
mod earth_frame_name {
    use imulab_core::filter::EarthFrame;

    #[expect(
        clippy::trivially_copy_pass_by_ref,
        reason = "serde's `with` signature takes the field by reference"
    )]
    pub fn serialize<S: serde::Serializer>(frame: &EarthFrame, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(frame.name())
    }

    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<EarthFrame, D::Error> {
        let name = <String as serde::Deserialize>::deserialize(d)?;
        Ok(EarthFrame::parse(&name).unwrap_or(EarthFrame::Nwu))
    }
}

impl Default for ConnectSettings {
    fn default() -> Self {
        Self {
            baud: 115_200,
            serial_port: String::new(),
            websocket_url: "ws://127.0.0.1:8081".to_owned(),
            udp_port: 8082,
            ximu3_earth_frame: imulab_core::filter::EarthFrame::Nwu,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            mode: Mode::View,
            show_readouts: true,
            show_point_cloud: true,
            show_info: true,
            show_plots: true,
            plots_height: 280.0,
            readouts_width: 230.0,
            right_width: 320.0,
            plot_window_secs: 10.0,
            plot_grid: true,
            dark_mode: true,
            ui_anti_aliasing: AntiAliasing::Auto,
            playback_speed: 1.0,
            looping: true,
            connect: ConnectSettings::default(),
            filters: crate::orientation::FilterChoice::default(),
            field: crate::field::FieldSettings::default(),
        }
    }
}

impl Settings {
    /// Restore from storage, defaults for anything missing.
    pub fn load(storage: Option<&dyn eframe::Storage>) -> Self {
        storage
            .and_then(|s| get_json(s, SETTINGS_KEY))
            .unwrap_or_default()
    }

    /// The playback state these settings start with.
    pub fn playback(&self) -> Playback {
        let mut playback = Playback {
            looping: self.looping,
            ..Playback::default()
        };
        playback.set_speed(self.playback_speed);
        playback
    }
}

/// A user-loaded device model as persisted: the file name and its OBJ text.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StoredModel {
    /// File name shown in the menu.
    pub name: String,
    /// The OBJ file's text.
    pub obj_text: String,
}

impl StoredModel {
    /// Restore the user's model from storage, if one was saved.
    pub fn load(storage: Option<&dyn eframe::Storage>) -> Option<Self> {
        storage.and_then(|s| get_json(s, MODEL_KEY))
    }

    /// A model worth storing: UTF-8 text within the size cap, else `None`.
    pub fn from_bytes(name: &str, bytes: &[u8]) -> Option<Self> {
        if bytes.len() > MAX_STORED_MODEL_BYTES {
            return None;
        }
        let obj_text = std::str::from_utf8(bytes).ok()?.to_owned();
        Some(Self {
            name: name.to_owned(),
            obj_text,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_and_tolerate_missing_fields() {
        let s = Settings {
            show_plots: false,
            plot_window_secs: 3.0,
            ..Settings::default()
        };
        let json = serde_json::to_string(&s).expect("serialises");
        let back: Settings = serde_json::from_str(&json).expect("deserialises");
        assert_eq!(back, s);
        let partial: Settings = serde_json::from_str(r#"{"show_info":false}"#).expect("partial");
        assert!(!partial.show_info);
        assert!(partial.show_plots);
    }

    #[test]
    fn oversized_or_binary_models_are_not_stored() {
        assert!(StoredModel::from_bytes("a.obj", b"v 0 0 0\n").is_some());
        assert!(StoredModel::from_bytes("a.obj", &[0xff, 0xfe, 0x00]).is_none());
        let big = vec![b'#'; MAX_STORED_MODEL_BYTES + 1];
        assert!(StoredModel::from_bytes("a.obj", &big).is_none());
    }
}
