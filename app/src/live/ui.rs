//! The live UI: the top bar's Connect menu, the live status bar and the serial console.

use super::{LiveAction, LiveSession, SimDeviceConfig, SimProtocol};
use crate::panels::Action;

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
/// Label of the console toggle.
pub const CONSOLE_LABEL: &str = "Console";

/// The Connect menu (in the top bar). `live_connected`: a live source is connected.
pub fn connect_menu(ui: &mut egui::Ui, live_connected: bool, actions: &mut Vec<Action>) {
    ui.menu_button(CONNECT_MENU_LABEL, |ui| {
        if ui
            .button(SIM_DEVICE_LABEL)
            .on_hover_text(
                "Stream the simulator in real time as a board would (MotionCal Raw: lines at \
                 100 Hz, with hard and soft iron): try a live calibration with no hardware",
            )
            .clicked()
        {
            actions.push(Action::Live(LiveAction::ConnectSim(
                SimDeviceConfig::default(),
            )));
            ui.close();
        }
        for name in ["Web Serial", "Serial port", "WebSocket"] {
            ui.add_enabled(false, egui::Button::new(name))
                .on_disabled_hover_text("not yet");
        }
        ui.weak("Web Serial, serial ports and WebSocket: not yet");
        if live_connected {
            ui.separator();
            if ui.button(DISCONNECT_LABEL).clicked() {
                actions.push(Action::Live(LiveAction::Disconnect));
                ui.close();
            }
        }
    });
}

impl LiveSession {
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
                if let Some(cal) = self.pipeline().live_calibration() {
                    let h = cal.hard_iron;
                    ui.weak(format!(
                        "· hard iron ({:.1}, {:.1}, {:.1}) µT · fit error {:.1} %",
                        h.x, h.y, h.z, cal.fit_error_percent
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
                } else if ui.button("Reconnect").clicked() {
                    actions.push(Action::Live(LiveAction::ConnectSim(self.sim_edit.clone())));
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
                                "Record the live samples; Stop saves them as x-io CSV with the \
                                 calibration in force noted (open the file to replay it)",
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
                    .on_hover_text("Lines the parser did not understand")
                    .clicked()
                {
                    actions.push(Action::Live(LiveAction::ToggleConsole));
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
                        "lines the parser did not understand · {} in all, the last {} kept",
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
                            ui.label(
                                egui::RichText::new(format!("{:>6}  {}", line.line_no, line.text))
                                    .monospace(),
                            );
                        }
                    });
            });
    }
}
