//! The top-level application state and layout.

/// The imulab application.
#[derive(Default)]
pub struct ImulabApp {}

impl ImulabApp {
    /// Create the app from eframe's creation context (restores persisted settings).
    pub fn new(_cc: &eframe::CreationContext<'_>) -> Self {
        Self::default()
    }

    /// Draw the whole UI into `ui` (also used by the kittest UI tests, which have no `Frame`).
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        ui.heading("imulab");
    }
}

impl eframe::App for ImulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.ui_contents(ui);
    }
}
