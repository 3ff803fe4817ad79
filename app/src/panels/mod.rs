//! The app's panels, one per file. Each draws into a `Ui` it is given, mutates the plain state
//! it is handed and asks the app for anything with side effects through an [`Action`].

pub mod banner;
pub mod filters;
pub mod info;
pub mod playback_bar;
pub mod plots;
pub mod point_cloud;
pub mod readouts;
pub mod reference;
pub mod scene;
pub mod top_bar;

/// A request from a panel to the app, handled after the panels are drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Show the platform's "open a recording" dialog.
    OpenRecording,
    /// Show the platform's "open a device model" dialog.
    OpenModel,
    /// Go back to the built-in circuit-board model.
    ResetModel,
    /// Load the embedded demo recording.
    LoadDemo,
    /// Hide the error banner.
    DismissError,
    /// Jump playback to this time, seconds from the start.
    Seek(f64),
    /// Use this magnetometer calibration (`None`: raw readings) for the fused orientation of
    /// the loaded recording.
    SetMagCalibration(Option<imulab_core::calibration::MagCalibration>),
    /// Use this gyro and accelerometer calibration (`None`: raw readings) for the fused
    /// orientation, of the loaded recording or of the live stream.
    SetImuCorrection(Option<imulab_core::calibration::imu::ImuCorrection>),
    /// Save `bytes` as a file the user chooses (native: a save dialog; browser: a download
    /// named `file_name`).
    SaveFile {
        /// Suggested file name.
        file_name: String,
        /// The contents.
        bytes: Vec<u8>,
    },
    /// Take the live samples as the Calibrate mode's input (while live).
    TakeLiveSnapshot,
    /// Save the session (recording or live samples, calibration in force, playback position,
    /// settings) as one file that opens like a recording.
    SaveSession,
    /// A live-device request (connect, disconnect, record, console), see [`crate::live`].
    Live(crate::live::LiveAction),
    /// Show the platform's file picker for a reference orientation file.
    LoadReference,
    /// Remove the reference orientation.
    ClearReference,
    /// Take the reference's quaternions in this earth frame.
    SetReferenceFrame(crate::reference::FrameChoice),
}

/// A menu button that shows `add` when open (a submenu inside a menu). Through `dyn` on
/// purpose: egui's menu and popup code is generic over the contents, so each call site with its
/// own closure would build its own copy of it (about 3 KB of .wasm each); this way they share
/// one.
pub fn menu(ui: &mut egui::Ui, label: &str, add: &mut dyn FnMut(&mut egui::Ui)) -> egui::Response {
    ui.menu_button(label, |ui| add(ui)).response
}

/// A label whose wrapped lines keep plain spaces between words, in any layout: in a justified
/// one (`ui.columns`' columns) egui stretches a wrapped label's lines to the full width, which
/// in a narrow column leaves gaps of several spaces between the words.
pub fn plain_label(ui: &mut egui::Ui, text: impl Into<egui::WidgetText>) -> egui::Response {
    ui.with_layout(egui::Layout::top_down(egui::Align::Min), |ui| {
        ui.label(text)
    })
    .inner
}

/// `response`'s right-click menu showing `add`; through `dyn` like [`menu`].
pub fn context_menu(response: &egui::Response, add: &mut dyn FnMut(&mut egui::Ui)) {
    response.context_menu(|ui| add(ui));
}

/// A vertical scroll area for a page's content (`salt`: which page) that opens at its top.
///
/// egui keeps a scroll area's offset by its id for as long as the app runs, so a page opened
/// again (a phone's Gyro & accel page, a Learn tab) would open where it was left, and a page
/// whose scroll area got another page's id (two phone tabs in the same central panel) where
/// that one was left. Every page scroll area has its own id here, and is put back at its top
/// whenever it was not shown in the pass before.
pub fn page_scroll(
    ui: &egui::Ui,
    salt: impl std::hash::Hash + std::fmt::Debug,
) -> egui::ScrollArea {
    let key = ui.make_persistent_id(("page_scroll_shown", &salt));
    let pass = ui.ctx().cumulative_pass_nr();
    let shown_before = ui.ctx().data_mut(|d| {
        let last = d.get_temp::<u64>(key);
        d.insert_temp(key, pass);
        last.is_some_and(|last| last + 1 >= pass)
    });
    let area = egui::ScrollArea::vertical().id_salt(("page_scroll", salt));
    if shown_before {
        area
    } else {
        area.vertical_scroll_offset(0.0)
    }
}

#[cfg(test)]
mod tests {
    /// The text shapes painted by `add` in one of two columns 150 points wide: whether each
    /// wrapped, and whether its lines were stretched to the column's width.
    fn in_a_column(add: impl Fn(&mut egui::Ui)) -> Vec<(usize, bool)> {
        let ctx = egui::Context::default();
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(310.0, 400.0),
            )),
            ..Default::default()
        };
        let mut out = ctx.run_ui(input, |ui| {
            ui.columns(2, |cols| {
                if let [left, _] = cols {
                    add(left);
                }
            });
        });
        out.textures_delta.clear();
        out.shapes
            .iter()
            .filter_map(|c| match &c.shape {
                egui::Shape::Text(t) => Some((t.galley.rows.len(), t.galley.job.justify)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_plain_label_wraps_in_a_column_without_stretching_its_lines() {
        let text = "q2·q1: q1 first, then q2 (+0.5000, +0.5000, +0.5000, +0.5000)";
        // What egui does with a label there, which the plain label avoids.
        assert!(
            in_a_column(|ui| {
                ui.label(text);
            })
            .iter()
            .any(|&(rows, justified)| rows > 1 && justified)
        );
        let drawn = in_a_column(|ui| {
            super::plain_label(ui, text);
        });
        assert!(
            drawn.iter().any(|&(rows, _)| rows > 1) && drawn.iter().all(|&(_, j)| !j),
            "{drawn:?}"
        );
    }
}
