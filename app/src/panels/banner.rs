//! The dismissable error banner under the top bar.

use super::Action;

/// Draw `message` in a red strip with a dismiss button; returns the strip's rectangle.
pub fn ui(ui: &mut egui::Ui, message: &str, actions: &mut Vec<Action>) -> egui::Rect {
    let fill = if ui.visuals().dark_mode {
        egui::Color32::from_rgb(110, 30, 30)
    } else {
        egui::Color32::from_rgb(255, 215, 210)
    };
    let frame = egui::Frame::new()
        .fill(fill)
        .inner_margin(egui::Margin::symmetric(10, 6));
    egui::Panel::top("error_banner")
        .frame(frame)
        .show(ui, |ui| {
            // The button first, at the right, so that a long message wraps beside it instead of
            // pushing it out of a narrow window.
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Min), |ui| {
                if ui.button("Dismiss").clicked() {
                    actions.push(Action::DismissError);
                }
                ui.with_layout(egui::Layout::left_to_right(egui::Align::Min), |ui| {
                    ui.add(egui::Label::new(egui::RichText::new(message).strong()).wrap());
                });
            });
        })
        .response
        .rect
}
