//! The top bar: open a recording, the demo, the device model, the View and Settings menus.

use super::Action;
use crate::render::{DeviceView, PointCloudView};
use crate::screen::ScreenClass;
use crate::settings::Settings;

/// Label of the phone's one menu button, which holds everything but the mode selector.
pub const MENU_LABEL: &str = "Menu";

/// Label of the button that saves the session.
pub const SAVE_SESSION_LABEL: &str = "Save session";

/// What the top bar shows on its right side.
pub struct TopBarInfo<'a> {
    /// The loaded recording's name.
    pub file_name: Option<&'a str>,
    /// The user's device model's name (`None`: the built-in board).
    pub model_name: Option<&'a str>,
    /// Whether a demo recording is embedded.
    pub has_demo: bool,
    /// Whether a live source is connected (the Connect menu offers Disconnect).
    pub live_connected: bool,
    /// Whether there is a recording or live samples to save as a session.
    pub can_save_session: bool,
}

/// What the top bar's entries change: the settings, the two 3D views' own settings, the
/// About window, and the actions the app carries out after the frame.
pub struct TopBar<'a> {
    /// The app's settings (mode, panels shown, theme, …).
    pub settings: &'a mut Settings,
    /// The device view (its settings menu).
    pub device_view: &'a mut DeviceView,
    /// The point cloud view (its settings menu).
    pub cloud_view: &'a mut PointCloudView,
    /// Whether the About window is open.
    pub show_about: &'a mut bool,
    /// What the bar shows.
    pub info: TopBarInfo<'a>,
    /// Where the buttons' actions go.
    pub actions: &'a mut Vec<Action>,
}

/// Draw the top bar. On a phone it holds the mode selector and one [`MENU_LABEL`] button with
/// everything else (the same entries, by the same labels, as the wider bar).
pub fn ui(ui: &mut egui::Ui, mut bar: TopBar<'_>) -> egui::Rect {
    let screen = ScreenClass::of(ui.ctx());
    egui::Panel::top("top_bar")
        .show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                if screen == ScreenClass::Desktop {
                    ui.label(egui::RichText::new("imulab").strong().size(16.0));
                    ui.separator();
                }
                for mode in crate::settings::Mode::ALL {
                    ui.selectable_value(&mut bar.settings.mode, mode, mode.label())
                        .on_hover_text(mode.tooltip());
                }
                ui.separator();
                if screen.is_phone() {
                    ui.menu_button(MENU_LABEL, |ui| menu_entries(ui, &mut bar));
                } else {
                    menu_entries(ui, &mut bar);
                    file_name(ui, bar.info.file_name);
                }
            });
        })
        .response
        .rect
}

/// The name of the recording at the right end of the bar, shortened to the room left.
fn file_name(ui: &mut egui::Ui, name: Option<&str>) {
    let room = ui.available_width();
    if room < 140.0 {
        return;
    }
    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
        if let Some(name) = name {
            let height = ui.available_height();
            ui.allocate_ui_with_layout(
                egui::vec2(room - 90.0, height),
                egui::Layout::right_to_left(egui::Align::Center),
                |ui| ui.add(egui::Label::new(egui::RichText::new(name).monospace()).truncate()),
            );
            ui.weak("Recording:");
        } else {
            ui.weak("No recording");
        }
    });
}

/// Open…, Save session, Demo, and the Connect, Model, View and Settings menus.
fn menu_entries(ui: &mut egui::Ui, bar: &mut TopBar<'_>) {
    let TopBar {
        settings,
        device_view,
        cloud_view,
        show_about,
        info,
        actions,
    } = bar;
    if ui
        .button("Open…")
        .on_hover_text("Open a recording (x-io CSV, CSV with a header, MotionCal log, x,y,z magnetometer dump, or any of them .gz). You can also drop a file on the window.")
        .clicked()
    {
        actions.push(Action::OpenRecording);
    }
    if ui
        .add_enabled(info.can_save_session, egui::Button::new(SAVE_SESSION_LABEL))
        .on_hover_text(
            "Save the samples with the calibration in force, the playback position and \
             the settings in one file (x-io CSV with a session line); open it to carry on",
        )
        .clicked()
    {
        actions.push(Action::SaveSession);
    }
    if ui
        .add_enabled(info.has_demo, egui::Button::new("Demo"))
        .on_hover_text("Play the embedded simulated recording")
        .clicked()
    {
        actions.push(Action::LoadDemo);
    }
    crate::live::ui::connect_menu(ui, &mut settings.connect, info.live_connected, actions);
    ui.menu_button("Model", |ui| {
        if ui.button("Open model… (OBJ)").clicked() {
            actions.push(Action::OpenModel);
            ui.close();
        }
        if ui
            .add_enabled(
                info.model_name.is_some(),
                egui::Button::new("Use the circuit board"),
            )
            .clicked()
        {
            actions.push(Action::ResetModel);
            ui.close();
        }
        ui.separator();
        ui.weak(format!(
            "Current: {}",
            info.model_name.unwrap_or("circuit board (built in)")
        ));
    });
    ui.menu_button("View", |ui| {
        ui.checkbox(&mut settings.show_readouts, "Orientation readouts");
        ui.checkbox(&mut settings.show_point_cloud, "Magnetometer cloud");
        ui.checkbox(&mut settings.show_info, "Recording info");
        ui.checkbox(&mut settings.show_plots, "Signal plots");
        ui.separator();
        ui.menu_button("3D device view", |ui| device_view.settings_ui(ui));
        ui.menu_button("Point cloud view", |ui| cloud_view.settings_ui(ui));
    });
    ui.menu_button("Settings", |ui| {
        ui.horizontal(|ui| {
            ui.label("Theme");
            ui.selectable_value(&mut settings.dark_mode, true, "Dark");
            ui.selectable_value(&mut settings.dark_mode, false, "Light");
        });
        ui.checkbox(&mut settings.plot_grid, "Plot grid lines");
        ui.horizontal(|ui| {
            use crate::settings::AntiAliasing;
            ui.label("Anti-aliasing")
                .on_hover_text("Smooth edges on lines and shapes. Auto: on, except on software rendering (no GPU), where it costs a third of the frame rate");
            for (value, name) in [
                (AntiAliasing::Auto, "Auto"),
                (AntiAliasing::On, "On"),
                (AntiAliasing::Off, "Off"),
            ] {
                ui.selectable_value(&mut settings.ui_anti_aliasing, value, name);
            }
        });
        ui.horizontal(|ui| {
            ui.label("Plot window");
            ui.add(
                egui::DragValue::new(&mut settings.plot_window_secs)
                    .range(0.5..=600.0)
                    .speed(0.5)
                    .suffix(" s"),
            );
        });
        ui.separator();
        if ui.button("Reset layout and settings").clicked() {
            **settings = Settings::default();
            ui.ctx().memory_mut(|m| *m = egui::Memory::default());
            ui.close();
        }
        ui.separator();
        if ui.button("About imulab").clicked() {
            **show_about = true;
            ui.close();
        }
    });
}

/// The About window.
pub fn about_window(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("About imulab")
        .open(open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.label(egui::RichText::new("imulab").heading());
            ui.label(format!("version {}", env!("CARGO_PKG_VERSION")));
            ui.label("An IMU orientation and magnetometer calibration lab.");
            ui.add_space(6.0);
            ui.label("Conventions: Hamilton quaternions, scalar first [w, x, y, z];");
            ui.label("earth_from_body maps body-frame vectors to the NED earth frame;");
            ui.label("Euler angles are ZYX (yaw, pitch, roll) in degrees.");
            ui.add_space(6.0);
            ui.weak("Keys: Space play/pause · Left/Right step · Home/End jump");
        });
}
