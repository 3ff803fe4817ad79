//! The look: dark or light, egui's feathering (off by default on a software rasteriser), and
//! panels without a fill of their own.

use super::ImulabApp;

impl ImulabApp {
    pub(super) fn apply_theme(&mut self, ctx: &egui::Context) {
        if !self.transparent_panels {
            // Panels draw no fill of their own: the frame is cleared with the panel colour
            // instead (`clear_color`). A clear is nearly free on a software rasteriser, a
            // blended fill over most of the window is not (several ms a frame on SwiftShader).
            ctx.all_styles_mut(|style| style.visuals.panel_fill = egui::Color32::TRANSPARENT);
            self.transparent_panels = true;
        }
        let on = self
            .settings
            .ui_anti_aliasing
            .enabled(self.software_renderer);
        if self.applied_anti_aliasing != Some(on) {
            ctx.tessellation_options_mut(|o| o.feathering = on);
            self.applied_anti_aliasing = Some(on);
        }
        if self.applied_dark_mode != Some(self.settings.dark_mode) {
            ctx.set_theme(if self.settings.dark_mode {
                egui::Theme::Dark
            } else {
                egui::Theme::Light
            });
            self.applied_dark_mode = Some(self.settings.dark_mode);
        }
    }
}
