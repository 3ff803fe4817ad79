//! The live UI: the top bar's Connect menu, the live status bar and the serial console.

use super::{
    BAUD_RATES, LiveAction, LiveSession, SendCalState, ShownOrientation, SimDeviceConfig,
    SimProtocol, SourceRequest,
};
use crate::panels::Action;
use crate::settings::ConnectSettings;

/// Label of the Connect menu in the top bar.
pub const CONNECT_MENU_LABEL: &str = "Connect";
/// Label of the menu entry that connects the simulated device.
pub const SIM_DEVICE_LABEL: &str = "Simulated device";
/// Label of the status bar's Disconnect button.
pub const DISCONNECT_LABEL: &str = "Disconnect";
/// Label of the status bar's button that leaves live mode.
pub const CLOSE_LABEL: &str = "Close live";
/// Label of the Record button.
pub const RECORD_LABEL: &str = "Record";
/// Label of the button that stops recording and saves the file.
pub const STOP_SAVE_LABEL: &str = "Stop and save";
/// Label of the toggle of the simulated device's settings window.
pub const SIM_SETTINGS_LABEL: &str = "Device settings";
/// Label of the simulated device's gyro-bias row (three values in °/s).
pub const SIM_GYRO_BIAS_LABEL: &str = "Gyro bias (°/s)";
/// Label of the console toggle.
pub const CONSOLE_LABEL: &str = "Console";

/// Label of the menu entry that opens Web Serial (the browser's port picker).
pub const WEB_SERIAL_LABEL: &str = "Web Serial…";
/// Label of the menu entry that opens a native serial port.
pub const SERIAL_LABEL: &str = "Open serial port";
/// Label of the menu entry that connects the WebSocket client.
pub const WEBSOCKET_LABEL: &str = "Connect WebSocket";
/// Label of the menu entry that listens for UDP.
pub const UDP_LABEL: &str = "Listen on UDP";
/// Label of the menu entry that streams this device's own motion sensors.
pub const DEVICE_SENSORS_LABEL: &str = "This device's sensors";
/// Label of the status bar's Send Cal button.
pub const SEND_CAL_LABEL: &str = "Send Cal";
/// Label of the Connect menu's x-IMU3 earth-frame choice.
pub const XIMU3_FRAME_LABEL: &str = "x-IMU3 earth frame";

/// Label of the Connect menu entry that opens the "Connect your board" window.
pub const CONNECT_HELP_LABEL: &str = "Connect your board…";

/// Start of the status bar's Send Cal result (`Send Cal: confirmed by the device's echo`).
pub const SEND_CAL_RESULT_PREFIX: &str = "Send Cal: ";

/// The Connect menu (in the top bar). `form`: the persisted choices (baud, port, URL);
/// `live_connected`: a live source is connected.
pub fn connect_menu(
    ui: &mut egui::Ui,
    form: &mut ConnectSettings,
    live_connected: bool,
    actions: &mut Vec<Action>,
) {
    crate::panels::menu(ui, CONNECT_MENU_LABEL, &mut |ui| {
        let available = super::availability();
        let mut connect = |ui: &mut egui::Ui, request: SourceRequest| {
            actions.push(Action::Live(LiveAction::Connect(request)));
            ui.close();
        };
        if ui
            .button(SIM_DEVICE_LABEL)
            .on_hover_text(
                "Stream the simulator in real time as a board would (MotionCal Raw: lines at \
                 100 Hz, with hard and soft iron): try a live calibration with no hardware",
            )
            .clicked()
        {
            connect(ui, SourceRequest::Sim(SimDeviceConfig::default()));
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("Baud");
            // The value once: typed or dragged here, or picked from the list beside it.
            ui.add(
                egui::DragValue::new(&mut form.baud)
                    .range(300..=4_000_000)
                    .speed(100.0),
            );
            egui::ComboBox::from_id_salt("connect_baud")
                .selected_text("")
                .width(24.0)
                .show_ui(ui, |ui| {
                    for baud in BAUD_RATES {
                        ui.selectable_value(&mut form.baud, baud, baud.to_string());
                    }
                })
                .response
                .on_hover_text("Common baud rates");
        });
        if available.web_serial || !available.serial {
            let button = ui.add_enabled(available.web_serial, egui::Button::new(WEB_SERIAL_LABEL));
            let button = button
                .on_hover_text("Pick a USB serial port in the browser's prompt, then stream it")
                .on_disabled_hover_text(
                    "This browser has no Web Serial (navigator.serial): use Chrome or Edge on \
                     a desktop, or the desktop app",
                );
            if button.clicked() {
                connect(ui, SourceRequest::WebSerial { baud: form.baud });
            }
        }
        if available.serial {
            let ports = super::list_serial_ports();
            ui.horizontal(|ui| {
                ui.label("Port");
                egui::ComboBox::from_id_salt("connect_port")
                    .selected_text(if form.serial_port.is_empty() {
                        "choose…".to_owned()
                    } else {
                        form.serial_port.clone()
                    })
                    .show_ui(ui, |ui| {
                        if ports.is_empty() {
                            ui.weak("no serial ports found");
                        }
                        for (path, description) in &ports {
                            ui.selectable_value(
                                &mut form.serial_port,
                                path.clone(),
                                format!("{path}  {description}"),
                            );
                        }
                    });
            });
            ui.horizontal(|ui| {
                ui.add(
                    egui::TextEdit::singleline(&mut form.serial_port)
                        .hint_text("/dev/ttyACM0 or COM3")
                        .desired_width(150.0),
                );
                if ui
                    .add_enabled(
                        !form.serial_port.trim().is_empty(),
                        egui::Button::new(SERIAL_LABEL),
                    )
                    .clicked()
                {
                    connect(
                        ui,
                        SourceRequest::Serial {
                            port: form.serial_port.trim().to_owned(),
                            baud: form.baud,
                        },
                    );
                }
            });
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut form.websocket_url)
                    .hint_text("ws://host:port")
                    .desired_width(170.0),
            );
            if ui
                .add_enabled(available.websocket, egui::Button::new(WEBSOCKET_LABEL))
                .on_hover_text("Stream lines from a WebSocket server (a bridge, a phone app)")
                .on_disabled_hover_text("not available in this build")
                .clicked()
            {
                connect(
                    ui,
                    SourceRequest::WebSocket {
                        url: form.websocket_url.trim().to_owned(),
                    },
                );
            }
        });
        if available.udp {
            ui.horizontal(|ui| {
                ui.add(egui::DragValue::new(&mut form.udp_port).range(1..=65_535));
                if ui
                    .button(UDP_LABEL)
                    .on_hover_text("Receive datagrams of lines on this port, all interfaces")
                    .clicked()
                {
                    connect(
                        ui,
                        SourceRequest::Udp {
                            port: form.udp_port,
                        },
                    );
                }
            });
        }
        if (available.device_sensors || !available.serial)
            && ui
                .add_enabled(
                    available.device_sensors,
                    egui::Button::new(DEVICE_SENSORS_LABEL),
                )
                .on_hover_text(
                    "Stream this phone's or tablet's accelerometer, gyroscope and (where the \
                     browser exposes it) magnetometer",
                )
                .on_disabled_hover_text("This browser exposes no motion sensors")
                .clicked()
        {
            connect(ui, SourceRequest::DeviceSensors);
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.label(XIMU3_FRAME_LABEL).on_hover_text(
                "The earth frame an x-IMU3 reports its orientation in: its \"AHRS axes \
                 convention\" setting (NWU by default). It is not in the data stream; set it \
                 here to match the device. Applies at once, also while connected.",
            );
            for frame in imulab_core::filter::EarthFrame::ALL {
                ui.selectable_value(
                    &mut form.ximu3_earth_frame,
                    frame,
                    frame.name().to_uppercase(),
                );
            }
        });
        if live_connected {
            ui.separator();
            if ui.button(DISCONNECT_LABEL).clicked() {
                actions.push(Action::Live(LiveAction::Disconnect));
                ui.close();
            }
        }
        ui.separator();
        if ui
            .button(CONNECT_HELP_LABEL)
            .on_hover_text("The line formats a board must print, and what works unchanged")
            .clicked()
        {
            ui.ctx()
                .data_mut(|d| d.insert_temp(connect_help_id(), true));
            ui.close();
        }
    });
    connect_help_window(ui.ctx());
}

fn connect_help_id() -> egui::Id {
    egui::Id::unique("connect_your_board_window")
}

/// The "Connect your board" window (opened from the Connect menu): the essentials of
/// `docs/connect.md`, the full page in the repository.
fn connect_help_window(ctx: &egui::Context) {
    let mut open = ctx.data(|d| d.get_temp::<bool>(connect_help_id()).unwrap_or(false));
    if !open {
        return;
    }
    egui::Window::new("Connect your board")
        .open(&mut open)
        .default_width(460.0)
        .vscroll(true)
        .show(ctx, |ui| {
            ui.label(
                "imulab reads lines of text (serial at 115200 baud by default, WebSocket, UDP) \
                 and detects the protocol from them. Simplest for a board of your own: one \
                 MotionCal Raw: line per sample, nine integers (accelerometer 1/8192 g, \
                 gyroscope 1/16 °/s, magnetometer 0.1 µT):",
            );
            for line in [
                "Raw:8192,0,-8192,16,-32,160,100,-250,400",
                "Uni:9.61,0.00,0.00,0.0175,0.0000,0.0000,10.05,0.00,0.00   (m/s², rad/s, µT)",
                "Orientation: 180.00, 0.00, 0.00   (heading, pitch, roll, degrees)",
                "Quaternion: 1.0000, 0.0000, 0.0000, 0.0000",
                "I,1002500,1.0000,2.0000,3.0000,0.1000,0.2000,0.9000   (x-IMU3 ASCII)",
                "Time (s),Gyroscope X (deg/s),…,Magnetometer Z (uT)   (a CSV header)",
            ] {
                ui.label(egui::RichText::new(line).monospace());
            }
            ui.label(
                "Lines without timestamps are timed at the rate they arrive at (measured over \
                 a few seconds). Raw: lines with decimals, as Adafruit_AHRS's \
                 calibrated_orientation prints them, are read as m/s², °/s and µT.",
            );
            ui.label(
                "Work unchanged: Adafruit_AHRS calibration.ino (with \
                 Adafruit_Sensor_Calibration), PJRC NXPMotionSense CalibrateSensors, the \
                 Adafruit_AHRS fusion examples (orientation only), x-io x-IMU3 in ASCII mode. \
                 firmware/arduino/imulab_raw/imulab_raw.ino is a minimal sketch.",
            );
            ui.label(
                "Send Cal writes MotionCal's 68-byte packet; the board confirms it by printing \
                 Cal1: (10 numbers, 3 decimals) and Cal2: (9 numbers, 4 decimals).",
            );
            ui.weak(
                "The full page, with the packet's bytes and troubleshooting: docs/connect.md \
                 in imulab's repository.",
            );
        });
    ctx.data_mut(|d| d.insert_temp(connect_help_id(), open));
}

impl LiveSession {
    /// The baud-rate hint for the status bar: for serial sources (and sources handed in
    /// directly, whose rate is unknown) whose bytes look like a wrong baud rate; `None` for
    /// sources that have no baud rate (simulator, WebSocket, UDP, sensors).
    pub fn baud_hint(&self) -> Option<String> {
        let baud = match self.request() {
            Some(SourceRequest::Serial { baud, .. } | SourceRequest::WebSerial { baud }) => {
                Some(*baud)
            }
            Some(_) => return None,
            None => None,
        };
        self.pipeline()
            .baud_diagnosis(baud)
            .and_then(|d| d.message())
    }

    /// Where the shown orientation comes from, for the status bar, when it is the device's.
    pub fn orientation_note(&self) -> Option<String> {
        let p = self.pipeline();
        match p.shown_orientation() {
            ShownOrientation::Device(source) => {
                let rate = p
                    .device_orientation_rate_hz()
                    .map_or_else(String::new, |r| format!(", {r:.0} Hz"));
                let n = p.device_orientations_total();
                Some(if p.samples_total() == 0 {
                    format!(
                        "· orientation from the device ({}{rate}, {n} updates), shown as sent, \
                         no fusion",
                        source.label()
                    )
                } else {
                    format!(
                        "· orientation from the device ({}{rate}), not fused; its sensor \
                         samples feed the calibration",
                        source.label()
                    )
                })
            }
            ShownOrientation::Fused | ShownOrientation::None => None,
        }
    }

    /// The live status bar (a top panel): status line, Disconnect/Close, Record, Console and
    /// the simulated device's settings.
    pub fn status_bar(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        egui::Panel::top("live_status").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                let connected = self.is_connected();
                let colour = if connected {
                    egui::Color32::from_rgb(220, 60, 60)
                } else {
                    ui.visuals().weak_text_color()
                };
                ui.colored_label(colour, "LIVE");
                ui.label(self.status_line());
                if let Some(note) = self.orientation_note() {
                    ui.weak(note);
                }
                if let Some(hint) = self.baud_hint() {
                    ui.colored_label(egui::Color32::from_rgb(230, 160, 40), hint);
                }
                if let Some(cal) = self.pipeline().live_calibration() {
                    // Through the Calibrate mode's formatters, so the two read alike.
                    use crate::calibrate::numbers::{fmt_fit_error, fmt_vec};
                    ui.weak(format!(
                        "· hard iron {} µT · fit error {}",
                        fmt_vec(&cal.hard_iron, 2),
                        fmt_fit_error(cal.fit_error_percent)
                    ));
                } else {
                    ui.weak(format!(
                        "· calibration: {} readings, fitting from 40",
                        self.pipeline().buffer().points().len()
                    ));
                }
                ui.separator();
                if connected {
                    if ui.button(DISCONNECT_LABEL).clicked() {
                        actions.push(Action::Live(LiveAction::Disconnect));
                    }
                } else if ui
                    .button("Reconnect")
                    .on_hover_text("Reopen the source; samples and a running recording carry on")
                    .clicked()
                {
                    actions.push(Action::Live(LiveAction::Reconnect));
                }
                if ui
                    .button(CLOSE_LABEL)
                    .on_hover_text("Leave live mode: show the loaded recording again")
                    .clicked()
                {
                    actions.push(Action::Live(LiveAction::Close));
                }
                match self.recorder() {
                    Some(rec) => {
                        if ui
                            .button(format!("{STOP_SAVE_LABEL} ({} samples)", rec.len()))
                            .clicked()
                        {
                            actions.push(Action::Live(LiveAction::StopRecording));
                        }
                    }
                    None => {
                        if ui
                            .button(RECORD_LABEL)
                            .on_hover_text(
                                "Record the live samples; Stop saves them as x-io CSV (header on \
                                 line 1) and a sidecar FILE.csv.json with the source and the \
                                 calibration in force (open the CSV to replay it)",
                            )
                            .clicked()
                        {
                            actions.push(Action::Live(LiveAction::StartRecording));
                        }
                    }
                }
                let console = format!("{CONSOLE_LABEL} ({})", self.pipeline().unknown_lines());
                if ui
                    .selectable_label(self.show_console, console)
                    .on_hover_text(
                        "Lines the parser did not understand (and the Send Cal echo, marked used)",
                    )
                    .clicked()
                {
                    actions.push(Action::Live(LiveAction::ToggleConsole));
                }
                if ui
                    .add_enabled(connected, egui::Button::new(SEND_CAL_LABEL))
                    .on_hover_text(
                        "Send the calibration in force (the live fit) to the device as \
                         MotionCal's 68-byte packet, then wait for its Cal1:/Cal2: echo",
                    )
                    .on_disabled_hover_text("Connect a device first")
                    .clicked()
                {
                    actions.push(Action::Live(LiveAction::SendCal));
                }
                if let Some(send_cal) = self.send_cal_result() {
                    let colour = match send_cal.state() {
                        SendCalState::Waiting => ui.visuals().text_color(),
                        SendCalState::Confirmed => egui::Color32::from_rgb(60, 170, 80),
                        SendCalState::NotConfirmed(_) => egui::Color32::from_rgb(220, 60, 60),
                    };
                    ui.colored_label(
                        colour,
                        format!("{SEND_CAL_RESULT_PREFIX}{}", send_cal.state().label()),
                    );
                }
                if self.source().as_sim().is_some() {
                    ui.toggle_value(&mut self.show_sim_settings, SIM_SETTINGS_LABEL);
                }
                if let Some(note) = &self.note {
                    ui.weak(note);
                }
            });
        });
        if self.show_sim_settings {
            let mut open = true;
            egui::Window::new("Simulated device")
                .open(&mut open)
                .default_pos(egui::pos2(260.0, 90.0))
                .resizable(false)
                .show(ui.ctx(), |ui| self.sim_settings(ui, actions));
            self.show_sim_settings &= open;
        }
    }

    fn sim_settings(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        ui.label(
            "The simulated device moves by itself (a scripted tumble through every direction): \
             there is nothing to turn by hand. Motion sets how fast it turns.",
        );
        let c = &mut self.sim_edit;
        egui::Grid::new("sim_settings")
            .num_columns(2)
            .show(ui, |ui| {
                ui.label("Rate");
                ui.horizontal(|ui| {
                    for hz in [10.0, 50.0, 100.0, 200.0, 500.0, 1000.0] {
                        ui.selectable_value(&mut c.rate_hz, hz, format!("{hz:.0}"));
                    }
                    ui.add(
                        egui::DragValue::new(&mut c.rate_hz)
                            .range(10.0..=1000.0)
                            .speed(1.0)
                            .suffix(" Hz"),
                    );
                });
                ui.end_row();
                ui.label("Protocol");
                ui.horizontal(|ui| {
                    for p in SimProtocol::ALL {
                        ui.selectable_value(&mut c.protocol, p, p.label());
                    }
                });
                ui.end_row();
                ui.label("Noise (× default)");
                ui.add(egui::Slider::new(&mut c.noise_scale, 0.0..=10.0));
                ui.end_row();
                ui.label("Hard iron (µT)");
                ui.horizontal(|ui| {
                    for v in c.hard_iron_ut.iter_mut() {
                        ui.add(egui::DragValue::new(v).range(-500.0..=500.0).speed(0.5));
                    }
                });
                ui.end_row();
                ui.label("Soft-iron scale");
                ui.horizontal(|ui| {
                    for v in c.soft_iron_scale.iter_mut() {
                        ui.add(egui::DragValue::new(v).range(0.5..=2.0).speed(0.005));
                    }
                });
                ui.end_row();
                ui.label(SIM_GYRO_BIAS_LABEL).on_hover_text(
                    "A constant gyro bias added to every reading, body frame x, y, z: the \
                     filters learn it (the filter panel's internal-state plot shows their \
                     estimate against this truth)",
                );
                ui.horizontal(|ui| {
                    let max = super::MAX_GYRO_BIAS_DEG_PER_S;
                    for v in c.gyro_bias_rad_per_s.iter_mut() {
                        // Edited in °/s, stored in rad/s.
                        let mut deg_per_s = v.to_degrees();
                        if ui
                            .add(
                                egui::DragValue::new(&mut deg_per_s)
                                    .range(-max..=max)
                                    .speed(0.01)
                                    .max_decimals(3),
                            )
                            .changed()
                        {
                            *v = deg_per_s.to_radians();
                        }
                    }
                });
                ui.end_row();
                ui.label("Motion (rad/s peak)");
                ui.add(egui::Slider::new(
                    &mut c.motion_amplitude_rad_per_s,
                    0.0..=5.0,
                ));
                ui.end_row();
            });
        if ui
            .button("Apply (reconnect)")
            .on_hover_text("Restart the simulated device with these settings")
            .clicked()
        {
            actions.push(Action::Live(LiveAction::ConnectSim(c.clone())));
        }
    }

    /// The serial console (a bottom panel): the latest lines the parser did not understand.
    pub fn console_panel(&self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        egui::Panel::bottom("live_console")
            .resizable(true)
            .default_size(140.0)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.strong("Serial console");
                    ui.weak(format!(
                        "lines not used as data (the Send Cal echo marked used) · {} not \
                         understood in all, the last {} lines kept",
                        self.pipeline().unknown_lines(),
                        self.pipeline().console().len()
                    ));
                    if ui.button("Clear").clicked() {
                        actions.push(Action::Live(LiveAction::ClearConsole));
                    }
                });
                let row_height = ui.text_style_height(&egui::TextStyle::Monospace);
                let console = self.pipeline().console();
                egui::ScrollArea::vertical()
                    .stick_to_bottom(true)
                    .auto_shrink([false, false])
                    .show_rows(ui, row_height, console.len(), |ui, rows| {
                        for line in console.iter().skip(rows.start).take(rows.len()) {
                            let text = match line.used {
                                Some(why) => {
                                    format!("{:>6}  {}   (used: {why})", line.line_no, line.text)
                                }
                                None => format!("{:>6}  {}", line.line_no, line.text),
                            };
                            ui.label(egui::RichText::new(text).monospace());
                        }
                    });
            });
    }
}
