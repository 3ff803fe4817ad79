//! The Earth's field where you are: the World Magnetic Model's field vector (WMM2025, from
//! `imulab_core::geomag`) at the user's place (the Local field section) or at a few cities,
//! drawn from above (north, east: the declination) and from the side (horizontal, down: the
//! inclination), tied to the hard- and soft-iron lesson: the calibrated readings lie on a
//! sphere of radius |B|, and the joint fit's inclination is this one.

use imulab_core::geomag::{self, Location};

use crate::field::LocalField;
use crate::field::panel::{declination_text, deg_text, ut_text, values_grid};
use crate::format::signed_field_angle_text;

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

    /// The pictures: from above (declination) and from the side (inclination), side by side
    /// or one above the other, drawn to one scale so that H has the same length in both.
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
        let (declination_rad, inclination_rad) = (f.declination_rad(), f.inclination_rad());
        let above_caption = format!(
            "declination D = {} (magnetic north is {} of true north)",
            signed_field_angle_text(declination_rad),
            if declination_rad >= 0.0 {
                "east"
            } else {
                "west"
            }
        );
        let side_caption = format!(
            "inclination I = {} ({} the horizontal)",
            signed_field_angle_text(inclination_rad),
            if inclination_rad >= 0.0 {
                "below"
            } else {
                "above"
            }
        );
        ui.with_layout(layout, |ui| {
            let (top, _) = ui.allocate_exact_size(each, egui::Sense::hover());
            let (side, _) = ui.allocate_exact_size(each, egui::Sense::hover());
            let above = framed(ui, top, &format!("{name}, from above"), &above_caption);
            let beside = framed(ui, side, "from the side, looking west", &side_caption);
            // One scale for both, so that H has the same length in both: the largest at which
            // each picture fits its room.
            let (h_ut, down_ut) = (f.horizontal_ut(), f.down_ut());
            let s = scale_above(above, h_ut).min(scale_beside(beside, h_ut, down_ut));
            from_above(ui, above, s, f.north_ut(), f.east_ut());
            from_the_side(ui, beside, s, h_ut, down_ut);
        });
    }
}

/// Room (points) an arrow's label takes beyond the arrow's tip: its offset and half a line.
const LABEL_ROOM: f32 = 24.0;

/// Room (points) the side view keeps left of the field's foot (the horizon drawn past it) and
/// right of its tip (the down part's label beside its arrow, H's beyond its tip).
const SIDE_ROOM: (f32, f32) = (24.0, 60.0);

/// The radius (points) of the compass ring from above: the room's, less the labels'.
fn ring_radius(area: egui::Rect) -> f32 {
    (0.5 * area.width().min(area.height()) - LABEL_ROOM).max(10.0)
}

/// Points per µT at which the horizontal field `h_ut` reaches a label's room short of the
/// compass ring from above (H's label then stays off "true N" and "E" at the ring).
fn scale_above(area: egui::Rect, h_ut: f64) -> f32 {
    (ring_radius(area) - LABEL_ROOM).max(10.0) / (h_ut.abs() as f32).max(1.0)
}

/// Points per µT at which the field (`h_ut` across, `down_ut` down) and its labels fill the
/// side view's `area`.
fn scale_beside(area: egui::Rect, h_ut: f64, down_ut: f64) -> f32 {
    let across =
        (area.width() - SIDE_ROOM.0 - SIDE_ROOM.1).max(10.0) / (h_ut.abs() as f32).max(1.0);
    let down = (area.height() - 2.0 * LABEL_ROOM).max(10.0) / (down_ut.abs() as f32).max(1.0);
    across.min(down).max(0.05)
}

/// Paint a picture's `title` at the top of `rect` and its `caption` at the bottom, each
/// wrapped to the width, and return the room between them for the drawing.
fn framed(ui: &egui::Ui, rect: egui::Rect, title: &str, caption: &str) -> egui::Rect {
    let colour = ui.visuals().text_color();
    let painter = ui.painter();
    let wrap = (rect.width() - 16.0).max(40.0);
    let title = painter.layout(
        title.to_owned(),
        egui::FontId::proportional(14.0),
        colour,
        wrap,
    );
    let caption = painter.layout(
        caption.to_owned(),
        egui::FontId::proportional(13.0),
        colour,
        wrap,
    );
    let title_at = rect.left_top() + egui::vec2(8.0, 8.0);
    let caption_at = egui::pos2(
        rect.center().x - caption.size().x / 2.0,
        rect.bottom() - 10.0 - caption.size().y,
    );
    let room = egui::Rect::from_min_max(
        egui::pos2(rect.left(), title_at.y + title.size().y + 4.0),
        egui::pos2(rect.right(), caption_at.y - 4.0),
    );
    painter.galley(title_at, title, colour);
    painter.galley(caption_at, caption, colour);
    room
}

/// The length (points) of an arrow's head: fixed, so that a long arrow's head does not cover
/// the arrows beside it (egui's grows with the arrow, a quarter of it).
const ARROW_HEAD: f32 = 10.0;

/// An arrow from `from` along `vec`, its head at most [`ARROW_HEAD`] long.
fn arrow_line(painter: &egui::Painter, from: egui::Pos2, vec: egui::Vec2, colour: egui::Color32) {
    let stroke = egui::Stroke::new(2.5, colour);
    let tip = from + vec;
    painter.line_segment([from, tip], stroke);
    let head = ARROW_HEAD.min(0.4 * vec.length());
    if head > 0.5 {
        let back = -vec.normalized() * head;
        let turn = egui::emath::Rot2::from_angle(25_f32.to_radians());
        painter.line_segment([tip, tip + turn * back], stroke);
        painter.line_segment([tip, tip + turn.inverse() * back], stroke);
    }
}

/// An arrow from `from` along `vec`, labelled `text` just beyond its tip.
fn arrow(ui: &egui::Ui, from: egui::Pos2, vec: egui::Vec2, colour: egui::Color32, text: &str) {
    arrow_line(ui.painter(), from, vec, colour);
    label(ui, from + vec + vec.normalized() * 14.0, text, colour);
}

fn label(ui: &egui::Ui, at: egui::Pos2, text: &str, colour: egui::Color32) {
    ui.painter().text(
        at,
        egui::Align2::CENTER_CENTER,
        text,
        egui::FontId::proportional(13.0),
        colour,
    );
}

/// North up, east right, `s` points per µT: true north, the horizontal field and the
/// declination between them, in a compass ring that fills `area`.
fn from_above(ui: &egui::Ui, area: egui::Rect, s: f32, north_ut: f64, east_ut: f64) {
    let c = area.center();
    let r = ring_radius(area);
    let weak = ui.visuals().weak_text_color();
    ui.painter()
        .circle_stroke(c, r, egui::Stroke::new(1.0, weak));
    arrow(ui, c, egui::vec2(0.0, -r), weak, "true N");
    arrow(ui, c, egui::vec2(r, 0.0), weak, "E");
    let h = egui::vec2(east_ut as f32, -(north_ut as f32)) * s;
    arrow(ui, c, h, egui::Color32::from_rgb(80, 160, 255), "H");
}

/// Horizontal to the right (towards magnetic north), down downwards, `s` points per µT: the
/// field vector and its components, centred in `area`.
fn from_the_side(ui: &egui::Ui, area: egui::Rect, s: f32, horizontal_ut: f64, down_ut: f64) {
    let h = egui::vec2(horizontal_ut as f32 * s, 0.0);
    let d = egui::vec2(0.0, down_ut as f32 * s);
    let width = SIDE_ROOM.0 + h.x.abs() + SIDE_ROOM.1;
    let c = egui::pos2(
        area.center().x - 0.5 * width + SIDE_ROOM.0,
        area.center().y - 0.5 * d.y,
    );
    let weak = ui.visuals().weak_text_color();
    ui.painter().line_segment(
        [
            c - egui::vec2(20.0, 0.0),
            c + egui::vec2(h.x.abs() + 20.0, 0.0),
        ],
        egui::Stroke::new(1.0, weak),
    );
    let down = egui::Color32::from_rgb(90, 200, 110);
    arrow(ui, c, h, egui::Color32::from_rgb(80, 160, 255), "H");
    // B and its down part end at the same point: B's label goes beyond the tip, the down
    // part's beside the middle of its arrow, on the side away from B.
    arrow_line(ui.painter(), c + h, d, down);
    ui.painter().text(
        c + h + d * 0.5 + egui::vec2(8.0, 0.0),
        egui::Align2::LEFT_CENTER,
        "down",
        egui::FontId::proportional(13.0),
        down,
    );
    arrow(ui, c, h + d, egui::Color32::from_rgb(230, 80, 70), "B");
}
