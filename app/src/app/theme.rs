//! The look: dark or light, egui's feathering (off by default on a software rasteriser), panels
//! without a fill of their own, text sizes, and spacing that a finger can tap on a phone.

use crate::screen::{MIN_TOUCH_TARGET, ScreenClass};

use super::ImulabApp;

/// Text sizes (points). No text is smaller than 12 px at 100 % zoom: egui's own Small (9) is
/// unreadable in tables, so Small is 12 and the others a step above it.
const TEXT_SIZES: [(egui::TextStyle, f32); 5] = [
    (egui::TextStyle::Small, 12.0),
    (egui::TextStyle::Body, 13.0),
    (egui::TextStyle::Button, 13.0),
    (egui::TextStyle::Monospace, 12.5),
    (egui::TextStyle::Heading, 19.0),
];

impl ImulabApp {
    pub(super) fn apply_theme(&mut self, ctx: &egui::Context) {
        if !self.transparent_panels {
            // Panels draw no fill of their own: the frame is cleared with the panel colour
            // instead (`clear_color`). A clear is nearly free on a software rasteriser, a
            // blended fill over most of the window is not (several ms a frame on SwiftShader).
            ctx.all_styles_mut(|style| {
                style.visuals.panel_fill = egui::Color32::TRANSPARENT;
                for (text_style, size) in TEXT_SIZES {
                    if let Some(font) = style.text_styles.get_mut(&text_style) {
                        font.size = size;
                    }
                }
            });
            self.transparent_panels = true;
        }
        let screen = ScreenClass::of(ctx);
        if self.applied_screen != Some(screen) {
            ctx.all_styles_mut(|style| touch_spacing(&mut style.spacing, screen));
            self.applied_screen = Some(screen);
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

/// egui's spacing, with every tap target at least [`MIN_TOUCH_TARGET`] tall on a phone and a
/// tablet (buttons, checkboxes, sliders and menu entries take their height from
/// `interact_size`). A tablet keeps the desktop's padding and spacing across: its wider layouts
/// have the room they need sideways, and only the height is a finger's.
fn touch_spacing(spacing: &mut egui::style::Spacing, screen: ScreenClass) {
    let default = egui::style::Spacing::default();
    spacing.interact_size = default.interact_size;
    spacing.button_padding = default.button_padding;
    spacing.item_spacing = default.item_spacing;
    spacing.icon_width = default.icon_width;
    spacing.icon_width_inner = default.icon_width_inner;
    spacing.scroll = default.scroll;
    if screen.is_touch() {
        spacing.interact_size.y = MIN_TOUCH_TARGET;
        spacing.icon_width = 20.0;
        spacing.icon_width_inner = 12.0;
    }
    if screen.is_phone() {
        spacing.interact_size = egui::vec2(MIN_TOUCH_TARGET, MIN_TOUCH_TARGET);
        spacing.button_padding = egui::vec2(10.0, 8.0);
        spacing.item_spacing = egui::vec2(8.0, 6.0);
        spacing.scroll = egui::style::ScrollStyle::solid();
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn no_text_style_is_below_12_points() {
        for (_, size) in super::TEXT_SIZES {
            assert!(size >= 12.0);
        }
    }
}
