//! The "Local field" section of the orientation side panel: the place typed (or located), the
//! date, the model's field there with its stated uncertainty, and the heading reference.

use imulab_core::geomag;

use super::{FieldSettings, LocalField, LocalFieldCache, North};

/// Heading of the section.
pub const SECTION_HEADING: &str = "Local field";
/// Label of the latitude field.
pub const LATITUDE_LABEL: &str = "latitude °N";
/// Label of the longitude field.
pub const LONGITUDE_LABEL: &str = "longitude °E";
/// Label of the altitude field.
pub const ALTITUDE_LABEL: &str = "altitude m";
/// Label of the date field.
pub const DATE_LABEL: &str = "date";
/// Label of the declination field of [`North::TypedDeclination`].
pub const DECLINATION_LABEL: &str = "declination °E";
/// Label of the heading-reference picker.
pub const NORTH_LABEL: &str = "heading from";
/// The browser's button that asks the Geolocation API (only when pressed).
pub const USE_MY_LOCATION_LABEL: &str = "Use my location";
/// Shown when no place is typed.
pub const NO_LOCATION_MESSAGE: &str = "No location: the expected field is unknown (imulab \
     assumes none, not even 50 µT). Type a latitude and longitude.";

/// The section's state between frames (the place itself is in [`FieldSettings`]).
#[derive(Debug, Default)]
pub struct FieldPanel {
    /// A Geolocation request is on its way.
    locating: bool,
    /// What became of the last Geolocation request, if it failed.
    locate_error: Option<String>,
}

/// Text of a value with its uncertainty: `"49.87 µT ± 0.15"`.
pub fn ut_text(value: f64, sigma: f64) -> String {
    format!("{value:.2} µT ± {sigma:.2}")
}

/// Text of a field angle with its uncertainty: `"67.2° ± 0.2°"` (one rule for the field's
/// angles, [`crate::format::field_angle_text`]).
pub fn deg_text(value_rad: f64, sigma_rad: f64) -> String {
    crate::format::field_angle_pm_text(value_rad, sigma_rad)
}

/// Text of a declination with its side: `"5.1° east ± 0.4°"`.
pub fn declination_text(value_rad: f64, sigma_rad: f64) -> String {
    use crate::format::field_angle_text;
    format!(
        "{} {} ± {}",
        field_angle_text(value_rad.abs()),
        if value_rad >= 0.0 { "east" } else { "west" },
        field_angle_text(sigma_rad)
    )
}

fn error_colour(ui: &egui::Ui) -> egui::Color32 {
    ui.visuals().error_fg_color
}

/// A labelled one-line text field.
fn text_row(ui: &mut egui::Ui, label: &str, text: &mut String, hint: &str) {
    let label_id = ui.label(label).id;
    ui.add(
        egui::TextEdit::singleline(text)
            .hint_text(hint)
            .desired_width(110.0),
    )
    .labelled_by(label_id);
    ui.end_row();
}

/// Draw the section, with the values from `cache` (refreshed after the inputs).
pub fn ui(
    ui: &mut egui::Ui,
    settings: &mut FieldSettings,
    state: &mut FieldPanel,
    cache: &mut LocalFieldCache,
) {
    if let Some(result) = crate::platform::take_geolocation() {
        state.locating = false;
        match result {
            Ok(fix) => {
                settings.latitude_deg = format!("{:.5}", fix.latitude_deg);
                settings.longitude_deg = format!("{:.5}", fix.longitude_deg);
                settings.altitude_m = fix
                    .altitude_m
                    .map_or_else(String::new, |a| format!("{a:.0}"));
                state.locate_error = None;
            }
            Err(message) => state.locate_error = Some(message),
        }
    }
    // Closed at first: open, its inputs would push the orientation readouts below a laptop
    // screen's fold.
    egui::CollapsingHeader::new(egui::RichText::new(SECTION_HEADING).strong())
        .default_open(false)
        .show(ui, |ui| {
            let today = cache.today().to_owned();
            egui::Grid::new("local_field_inputs")
                .num_columns(2)
                .spacing([8.0, 4.0])
                .show(ui, |ui| {
                    text_row(ui, LATITUDE_LABEL, &mut settings.latitude_deg, "e.g. 52.52");
                    text_row(
                        ui,
                        LONGITUDE_LABEL,
                        &mut settings.longitude_deg,
                        "e.g. 13.405",
                    );
                    text_row(ui, ALTITUDE_LABEL, &mut settings.altitude_m, "0");
                    text_row(
                        ui,
                        DATE_LABEL,
                        &mut settings.date,
                        &format!("today, {today}"),
                    );
                });
            if crate::platform::geolocation_supported() {
                let button = ui
                    .add_enabled(!state.locating, egui::Button::new(USE_MY_LOCATION_LABEL))
                    .on_hover_text(
                        "Ask the browser for this device's position (it asks your permission); \
                         nothing is sent anywhere",
                    );
                if button.clicked() {
                    match crate::platform::request_geolocation(ui.ctx()) {
                        Ok(()) => {
                            state.locating = true;
                            state.locate_error = None;
                        }
                        Err(e) => state.locate_error = Some(e),
                    }
                }
                if state.locating {
                    ui.weak("Waiting for the browser's position…");
                }
                if let Some(e) = &state.locate_error {
                    ui.colored_label(error_colour(ui), format!("Location not available: {e}"));
                }
            }
            cache.refresh(settings, ui.input(|i| i.time));
            match cache.local_field() {
                Ok(local) => field_ui(ui, local),
                Err(problem) => {
                    ui.colored_label(error_colour(ui), problem.to_string());
                }
            }
            ui.add_space(4.0);
            north_ui(ui, settings, cache);
        });
}

/// A two-column grid of names and monospace values.
pub fn values_grid(ui: &mut egui::Ui, id: &str, rows: &[(&str, String)]) {
    egui::Grid::new(id)
        .num_columns(2)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            for (name, value) in rows {
                ui.label(*name);
                ui.label(egui::RichText::new(value).monospace());
                ui.end_row();
            }
        });
}

/// The model's values at the place, with the model's stated uncertainty (1σ).
fn field_ui(ui: &mut egui::Ui, local: &LocalField) {
    let f = &local.field;
    let u = &f.uncertainty;
    values_grid(
        ui,
        "local_field_values",
        &[
            ("total field", ut_text(f.total_ut(), u.total_ut)),
            ("horizontal", ut_text(f.horizontal_ut(), u.horizontal_ut)),
            (
                "inclination",
                deg_text(f.inclination_rad(), u.inclination_rad),
            ),
            (
                "declination",
                declination_text(f.declination_rad(), u.declination_rad),
            ),
        ],
    );
    ui.add(egui::Label::new(egui::RichText::new(local.source_text()).weak()).wrap())
        .on_hover_text(format!(
            "{}: ± is the model's stated uncertainty (one standard deviation, its technical \
             report); local anomalies and buildings add to it. Model years {} to {}.",
            geomag::MODEL_NAME,
            geomag::VALID_FROM_YEAR,
            geomag::VALID_UNTIL_YEAR
        ));
    if let Some(w) = local.date_warning() {
        ui.colored_label(ui.visuals().warn_fg_color, w);
    }
}

/// The heading reference: magnetic, true from the local declination, true from a typed one.
fn north_ui(ui: &mut egui::Ui, settings: &mut FieldSettings, cache: &mut LocalFieldCache) {
    egui::ComboBox::from_label(NORTH_LABEL)
        .selected_text(settings.north.label())
        .show_ui(ui, |ui| {
            for n in North::ALL {
                ui.selectable_value(&mut settings.north, n, n.label());
            }
        });
    if settings.north == North::TypedDeclination {
        egui::Grid::new("local_field_declination")
            .num_columns(2)
            .show(ui, |ui| {
                text_row(
                    ui,
                    DECLINATION_LABEL,
                    &mut settings.typed_declination_deg,
                    "e.g. 4.5",
                );
            });
    }
    cache.refresh(settings, ui.input(|i| i.time));
    let heading = cache.heading();
    if let Some(note) = &heading.note {
        let text = egui::RichText::new(note);
        if heading.declination_rad.is_some() {
            ui.add(egui::Label::new(text.weak()).wrap());
        } else {
            ui.colored_label(ui.visuals().warn_fg_color, text);
        }
    }
}
