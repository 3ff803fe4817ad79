//! The screen classes every layout adapts to, decided from the window's width in points (egui's
//! logical pixels, so a phone at 3× device pixels is still a phone).
//!
//! One place decides, so the top bar, the Orientation panels and the Calibrate and Learn
//! layouts all switch at the same widths: a phone in portrait (390 points wide) gets one
//! column with the side panels behind buttons, a tablet in portrait (768) two columns, a laptop
//! (1366) and a desktop (1920) everything side by side.

/// How much room the window has across.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum ScreenClass {
    /// Narrower than [`PHONE_MAX_WIDTH`]: one column, side panels collapsed.
    Phone,
    /// From [`PHONE_MAX_WIDTH`] to [`TABLET_MAX_WIDTH`]: the main view and one side column.
    Tablet,
    /// [`TABLET_MAX_WIDTH`] and wider: every panel side by side.
    Desktop,
}

/// Widths below this (points) are laid out as a phone.
pub const PHONE_MAX_WIDTH: f32 = 600.0;

/// Widths below this (points) and at least [`PHONE_MAX_WIDTH`] are laid out as a tablet.
pub const TABLET_MAX_WIDTH: f32 = 1100.0;

/// The smallest size of anything a finger taps (points), from the platform guidelines' 40–48:
/// Apple's Human Interface Guidelines ask for 44 pt, Material Design for 48 dp.
pub const MIN_TOUCH_TARGET: f32 = 40.0;

impl ScreenClass {
    /// The class of a window `width` points wide.
    #[must_use]
    pub fn from_width(width: f32) -> Self {
        if width < PHONE_MAX_WIDTH {
            Self::Phone
        } else if width < TABLET_MAX_WIDTH {
            Self::Tablet
        } else {
            Self::Desktop
        }
    }

    /// The class of the window `ctx` draws into.
    #[must_use]
    pub fn of(ctx: &egui::Context) -> Self {
        Self::from_width(ctx.content_rect().width())
    }

    /// Whether side panels give way to one column.
    #[must_use]
    pub fn is_phone(self) -> bool {
        self == Self::Phone
    }

    /// Whether the screen is tapped with a finger (a phone or a tablet), so that every tap
    /// target is at least [`MIN_TOUCH_TARGET`] high.
    #[must_use]
    pub fn is_touch(self) -> bool {
        self != Self::Desktop
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_four_reference_viewports_fall_in_the_expected_classes() {
        assert_eq!(ScreenClass::from_width(390.0), ScreenClass::Phone);
        assert_eq!(ScreenClass::from_width(768.0), ScreenClass::Tablet);
        assert_eq!(ScreenClass::from_width(1366.0), ScreenClass::Desktop);
        assert_eq!(ScreenClass::from_width(1920.0), ScreenClass::Desktop);
    }

    #[test]
    fn the_boundaries_belong_to_the_wider_class() {
        assert_eq!(
            ScreenClass::from_width(PHONE_MAX_WIDTH),
            ScreenClass::Tablet
        );
        assert_eq!(
            ScreenClass::from_width(TABLET_MAX_WIDTH),
            ScreenClass::Desktop
        );
        assert_eq!(ScreenClass::from_width(f32::NAN), ScreenClass::Desktop);
    }

    #[test]
    fn phones_and_tablets_are_tapped() {
        assert!(ScreenClass::Phone.is_touch());
        assert!(ScreenClass::Tablet.is_touch());
        assert!(!ScreenClass::Desktop.is_touch());
    }
}
