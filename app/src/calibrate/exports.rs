//! The export formats: core's `imulab_core::calibration::export` (JSON, C header, the
//! `MotionCal` packet, x-io Fusion, MATLAB `magcal`, Magneto), each stating its own form of
//! `m_cal = soft_iron · (m_raw − hard_iron)`.

pub use imulab_core::calibration::export::{ExportFormat, export};

use super::state::MainFit;
use crate::panels::Action;
use crate::platform::SaveReport;

/// Text of the button that copies the C header.
pub const COPY_C_HEADER_LABEL: &str = "Copy C header";

/// What the Export section says until the next action.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum ExportNote {
    /// The C header went to the clipboard.
    Copied,
    /// `name` was handed to the app to save; the platform's report numbered above `after`
    /// says where it went.
    Saving { name: String, after: u64 },
}

/// The words for what became of a save (shown beside the Export buttons).
pub fn save_report_text(report: &SaveReport) -> String {
    match report {
        SaveReport::Written { name, path } => format!("Saved {name} to {path}"),
        SaveReport::Downloaded { name } => {
            format!("Downloaded as {name} (see the browser's downloads)")
        }
        SaveReport::Cancelled { name } => format!("{name} not saved: the dialog was closed"),
        SaveReport::Failed { name, message } => format!("Could not save {name}: {message}"),
    }
}

/// The button label of an export format (core's menu label).
pub fn export_label(format: ExportFormat) -> &'static str {
    format.label()
}

/// A button per export format and "Copy C header", and beside them what became of the last
/// one.
pub(super) fn exports_ui(
    ui: &mut egui::Ui,
    fit: &MainFit,
    actions: &mut Vec<Action>,
    note: &mut Option<ExportNote>,
) {
    ui.strong("Export");
    ui.horizontal_wrapped(|ui| {
        for format in ExportFormat::ALL {
            let bytes = fit.export_bytes(format);
            let problem = fit
                .export_problem(format)
                .unwrap_or("this export produced no bytes");
            let hover = if bytes.is_empty() {
                problem.to_owned()
            } else {
                format!(
                    "Save {} ({} bytes): {}",
                    format.file_name(),
                    bytes.len(),
                    format.equation()
                )
            };
            if ui
                .add_enabled(!bytes.is_empty(), egui::Button::new(export_label(format)))
                .on_hover_text(hover)
                .on_disabled_hover_text(problem)
                .clicked()
            {
                *note = Some(ExportNote::Saving {
                    name: format.file_name().to_owned(),
                    after: crate::platform::last_save().0,
                });
                actions.push(Action::SaveFile {
                    file_name: format.file_name().to_owned(),
                    bytes: bytes.to_vec(),
                });
            }
        }
        let header = fit.export_bytes(ExportFormat::CHeader);
        if ui
            .add_enabled(!header.is_empty(), egui::Button::new(COPY_C_HEADER_LABEL))
            .clicked()
        {
            ui.ctx()
                .copy_text(String::from_utf8_lossy(header).into_owned());
            *note = Some(ExportNote::Copied);
        }
    });
    let text = match note {
        None => return,
        Some(ExportNote::Copied) => COPIED_TEXT.to_owned(),
        Some(ExportNote::Saving { name, after }) => match crate::platform::last_save() {
            (n, Some(report)) if n > *after => save_report_text(&report),
            _ => {
                // The native dialog is open (or the save has not run yet): keep asking.
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(200));
                format!("Saving {name}…")
            }
        },
    };
    let failed = text.starts_with("Could not");
    let color = if failed {
        egui::Color32::from_rgb(230, 80, 70)
    } else {
        ui.visuals().text_color()
    };
    ui.add(egui::Label::new(egui::RichText::new(text).color(color)).wrap());
}

/// Shown after "Copy C header".
pub const COPIED_TEXT: &str = "C header copied to the clipboard.";
