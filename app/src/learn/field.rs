//! The Earth's field where you are: the World Magnetic Model's field vector (WMM2025, from
//! `imulab_core::geomag`) at the user's place (the Local field section) or at a few cities,
//! drawn from above (north, east: the declination) and from the side (horizontal, down: the
//! inclination), tied to the hard- and soft-iron lesson: the calibrated readings lie on a
//! sphere of radius |B|, and the joint fit's inclination is this one.

use imulab_core::geomag::{self, Location};

use crate::field::LocalField;
use crate::field::panel::{declination_text, deg_text, ut_text, values_grid};

/// Heading of the lesson.
pub const LESSON_HEADING: &str = "The Earth's field where you are";
/// The place picker's entry for the user's own place.
pub const YOUR_PLACE_LABEL: &str = "your location";
/// The button that goes on to the hard- and soft-iron lesson.
pub const TO_IRON_LABEL: &str = "On to hard & soft iron";

/// A few cities across latitudes and both hemispheres: (name, latitude °N, longitude °E).
pub const CITIES: [(&str, f64, f64); 6] = [
    ("Reykjavík", 64.147, -21.942),
    ("London", 51.507, -0.128),
    ("New York", 40.713, -74.006),
    ("Singapore", 1.352, 103.820),
    ("São Paulo", -23.550, -46.633),
    ("Sydney", -33.869, 151.209),
];

/// Which place the lesson shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Place {
    /// The Local field's place (a city when none is set).
    #[default]
    Yours,
    /// One of [`CITIES`].
    City(usize),
}

/// The lesson's state.
#[derive(Debug, Default)]
pub struct FieldTab {
    place: Place,
}

impl FieldTab {
    /// The field shown: the user's (`local`) or a city's today.
    fn shown(&self, local: Option<&LocalField>) -> Option<(String, LocalField)> {
        let city = |k: usize| {
            let (name, lat, lon) = CITIES[k];
            let location = Location::from_degrees(lat, lon, 0.0).ok()?;
            let date = crate::field::today_text();
            let year = geomag::parse_date(&date).ok()?;
            let field = geomag::wmm2025(&location, year).ok()?;
            Some((
                name.to_owned(),
                LocalField {
                    location,
                    date,
                    field,
                },
            ))
        };
        match (self.place, local) {
            (Place::Yours, Some(l)) => Some((YOUR_PLACE_LABEL.to_owned(), l.clone())),
            (Place::Yours, None) => city(1),
            (Place::City(k), _) => city(k.min(CITIES.len() - 1)),
        }
    }

    /// The side panel; `true` when the user asks for the hard- and soft-iron lesson.
    pub fn side_ui(&mut self, ui: &mut egui::Ui, local: Option<&LocalField>) -> bool {
        ui.heading(LESSON_HEADING);
        ui.horizontal_wrapped(|ui| {
            ui.add_enabled_ui(local.is_some(), |ui| {
                ui.selectable_value(&mut self.place, Place::Yours, YOUR_PLACE_LABEL)
                    .on_disabled_hover_text("Set a location in Orientation mode, Local field");
            });
            for (k, (name, _, _)) in CITIES.iter().enumerate() {
                ui.selectable_value(&mut self.place, Place::City(k), *name);
            }
        });
        if local.is_none() {
            ui.weak("No location set (Orientation mode, Local field): showing a city.");
        }
        let Some((name, shown)) = self.shown(local) else {
            return false;
        };
        let f = &shown.field;
        let u = &f.uncertainty;
        ui.label(egui::RichText::new(format!("{name}: {}", shown.source_text())).weak());
        values_grid(
            ui,
            "learn_field_values",
            &[
                ("north", ut_text(f.north_ut(), u.north_ut)),
                ("east", ut_text(f.east_ut(), u.east_ut)),
                ("down", ut_text(f.down_ut(), u.down_ut)),
                ("horizontal H", ut_text(f.horizontal_ut(), u.horizontal_ut)),
                ("total |B|", ut_text(f.total_ut(), u.total_ut)),
                (
                    "inclination I",
                    deg_text(f.inclination_rad(), u.inclination_rad),
                ),
                (
                    "declination D",
                    declination_text(f.declination_rad(), u.declination_rad),
                ),
            ],
        );
        ui.add_space(6.0);
        for text in [
            "The field is a vector B = (north, east, down) in the local NED frame. Its \
             horizontal part H points to magnetic north, the declination D east of true \
             north: a compass heading is magnetic, and true = magnetic + D.",
            "It dips below the horizontal by the inclination I, tan I = down / H: steep near \
             the poles, flat near the magnetic equator, pointing up in the southern \
             hemisphere. A magnetometer sees mostly the down part at high latitudes, which \
             is why heading there rests on a small horizontal field.",
            "Calibration: turned through every attitude, a clean sensor's readings lie on a \
             sphere of radius |B| about the origin. Hard iron moves the sphere, soft iron \
             squashes it into an ellipsoid; the fit undoes both, its radius should be the |B| \
             above and the angle between the field and gravity the I above.",
        ] {
            ui.add(egui::Label::new(text).wrap());
            ui.add_space(4.0);
        }
        ui.button(TO_IRON_LABEL).clicked()
    }

    /// The pictures: from above (declination) and from the side (inclination).
    pub fn central_ui(&self, ui: &mut egui::Ui, local: Option<&LocalField>) {
        let Some((name, shown)) = self.shown(local) else {
            return;
        };
        let f = &shown.field;
        let size = ui.available_size();
        let wide = size.x >= size.y;
        let each = if wide {
            egui::vec2(size.x / 2.0, size.y)
        } else {
            egui::vec2(size.x, size.y / 2.0)
        };
        let layout = if wide {
            egui::Layout::left_to_right(egui::Align::Center)
        } else {
            egui::Layout::top_down(egui::Align::Center)
        };
        ui.with_layout(layout, |ui| {
            let (top, _) = ui.allocate_exact_size(each, egui::Sense::hover());
            from_above(
                ui,
                top,
                f.north_ut(),
                f.east_ut(),
                f.declination_rad(),
                &name,
            );
            let (side, _) = ui.allocate_exact_size(each, egui::Sense::hover());
            from_the_side(
                ui,
                side,
                f.horizontal_ut(),
                f.down_ut(),
                f.inclination_rad(),
            );
        });
    }
}

/// Points per µT so that the strongest field on Earth (~67 µT) fills `rect`'s half-size.
fn scale(rect: egui::Rect) -> f32 {
    0.42 * rect.width().min(rect.height()) / 67.0
}

fn arrow(ui: &egui::Ui, from: egui::Pos2, vec: egui::Vec2, colour: egui::Color32, text: &str) {
    let painter = ui.painter();
    painter.arrow(from, vec, egui::Stroke::new(2.5, colour));
    painter.text(
        from + vec + vec.normalized() * 14.0,
        egui::Align2::CENTER_CENTER,
        text,
        egui::FontId::proportional(13.0),
        colour,
    );
}

/// North up, east right: true north, the horizontal field and the declination between them.
fn from_above(
    ui: &egui::Ui,
    rect: egui::Rect,
    north_ut: f64,
    east_ut: f64,
    declination_rad: f64,
    name: &str,
) {
    let s = scale(rect);
    let c = rect.center();
    let text_colour = ui.visuals().text_color();
    let weak = ui.visuals().weak_text_color();
    let painter = ui.painter();
    painter.circle_stroke(c, 67.0 * s, egui::Stroke::new(1.0, weak));
    painter.text(
        rect.left_top() + egui::vec2(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        format!("{name}, from above"),
        egui::FontId::proportional(14.0),
        text_colour,
    );
    arrow(ui, c, egui::vec2(0.0, -67.0 * s), weak, "true N");
    arrow(ui, c, egui::vec2(67.0 * s, 0.0), weak, "E");
    let h = egui::vec2(east_ut as f32, -(north_ut as f32)) * s;
    arrow(ui, c, h, egui::Color32::from_rgb(80, 160, 255), "H");
    painter.text(
        rect.center_bottom() - egui::vec2(0.0, 10.0),
        egui::Align2::CENTER_BOTTOM,
        format!(
            "declination D = {:+.2}° (magnetic north is {} of true north)",
            declination_rad.to_degrees(),
            if declination_rad >= 0.0 {
                "east"
            } else {
                "west"
            }
        ),
        egui::FontId::proportional(13.0),
        text_colour,
    );
}

/// Horizontal to the right (towards magnetic north), down downwards: the field vector, its
/// components and the inclination.
fn from_the_side(ui: &egui::Ui, rect: egui::Rect, horizontal_ut: f64, down_ut: f64, incl: f64) {
    let s = scale(rect);
    let c = rect.center() - egui::vec2(rect.width() * 0.2, 0.0);
    let text_colour = ui.visuals().text_color();
    let weak = ui.visuals().weak_text_color();
    let painter = ui.painter();
    painter.text(
        rect.left_top() + egui::vec2(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        "from the side, looking west",
        egui::FontId::proportional(14.0),
        text_colour,
    );
    painter.line_segment(
        [
            c - egui::vec2(20.0, 0.0),
            c + egui::vec2(80.0 * s + 20.0, 0.0),
        ],
        egui::Stroke::new(1.0, weak),
    );
    let h = egui::vec2(horizontal_ut as f32 * s, 0.0);
    let d = egui::vec2(0.0, down_ut as f32 * s);
    arrow(ui, c, h, egui::Color32::from_rgb(80, 160, 255), "H");
    arrow(ui, c + h, d, egui::Color32::from_rgb(90, 200, 110), "down");
    arrow(ui, c, h + d, egui::Color32::from_rgb(230, 80, 70), "B");
    painter.text(
        rect.center_bottom() - egui::vec2(0.0, 10.0),
        egui::Align2::CENTER_BOTTOM,
        format!(
            "inclination I = {:+.2}° ({} the horizontal)",
            incl.to_degrees(),
            if incl >= 0.0 { "below" } else { "above" }
        ),
        egui::FontId::proportional(13.0),
        text_colour,
    );
}
