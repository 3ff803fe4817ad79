//! The central 3D view of the device, with the empty-state card when nothing is loaded.

use super::Action;
use crate::render::DeviceView;

/// Draw the device view filling `ui`; when `empty` show how to load a recording on top.
pub fn ui(
    ui: &mut egui::Ui,
    view: &mut DeviceView,
    earth_from_body_ned: glam::Quat,
    empty: bool,
    has_demo: bool,
    actions: &mut Vec<Action>,
) {
    let rect = ui.available_rect_before_wrap();
    view.ui(ui, earth_from_body_ned);
    if empty {
        empty_state(ui, rect, has_demo, actions);
    }
}

fn empty_state(ui: &mut egui::Ui, rect: egui::Rect, has_demo: bool, actions: &mut Vec<Action>) {
    // As wide as the view allows, up to 380 points of text (a phone is narrower than that).
    let width = (rect.width() - 48.0).clamp(160.0, 380.0);
    egui::Area::new(egui::Id::unique("empty_state"))
        .fixed_pos(rect.center() - egui::vec2(width / 2.0 + 16.0, 70.0))
        .order(egui::Order::Middle)
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style())
                .inner_margin(egui::Margin::same(16))
                .show(ui, |ui| {
                    ui.set_width(width);
                    ui.vertical_centered(|ui| {
                        ui.heading("No recording loaded");
                        ui.add_space(4.0);
                        ui.label(
                            "Open a recording or drop a file here: x-io CSV, CSV with a header, \
                             MotionCal logs, x,y,z magnetometer dumps, or any of them gzipped.",
                        );
                        if !has_demo {
                            ui.weak("(This build has no embedded demo recording.)");
                        }
                        ui.add_space(8.0);
                        ui.horizontal_wrapped(|ui| {
                            if ui.button("Open a recording…").clicked() {
                                actions.push(Action::OpenRecording);
                            }
                            if has_demo && ui.button("Play the demo").clicked() {
                                actions.push(Action::LoadDemo);
                            }
                        });
                    });
                });
        });
}
