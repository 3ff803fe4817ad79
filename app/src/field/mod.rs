//! The Earth's field where the user is: the World Magnetic Model (`imulab_core::geomag`,
//! WMM2025) at a typed (or, in the browser, a located) place and a date that defaults to today.
//!
//! [`FieldSettings`] is what persists (the place as typed, the heading reference); the field is
//! computed from it when asked ([`FieldSettings::local_field`], microseconds), so the panel,
//! the Calibrate mode and the Learn lesson always agree. There is no default place: with none
//! the expected field is unknown and every user says so, never a silent 50 µT.
//!
//! The panel is in [`panel`]; the Calibrate mode's checks against it are in
//! `crate::calibrate::local_field`.

pub mod panel;

use imulab_core::geomag::{self, Location, ModelField};
use nalgebra::UnitQuaternion;

pub use panel::{
    ALTITUDE_LABEL, DATE_LABEL, DECLINATION_LABEL, LATITUDE_LABEL, LONGITUDE_LABEL,
    NO_LOCATION_MESSAGE, NORTH_LABEL, SECTION_HEADING, USE_MY_LOCATION_LABEL,
};

/// Which north the displayed heading is measured from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum North {
    /// Magnetic north: the fused orientation as the filters give it.
    #[default]
    Magnetic,
    /// True north from the local field's declination (WMM2025 at the location and date).
    LocalDeclination,
    /// True north from a declination the user typed.
    TypedDeclination,
}

impl North {
    /// Every choice, in menu order.
    pub const ALL: [Self; 3] = [
        Self::Magnetic,
        Self::LocalDeclination,
        Self::TypedDeclination,
    ];

    /// Its name in the picker.
    pub fn label(self) -> &'static str {
        match self {
            Self::Magnetic => "magnetic north",
            Self::LocalDeclination => "true north (local declination)",
            Self::TypedDeclination => "true north (typed declination)",
        }
    }
}

/// The Local field's persisted form: the place as the user typed it, and the heading reference.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct FieldSettings {
    /// Latitude as typed, degrees, north positive (empty: no location).
    pub latitude_deg: String,
    /// Longitude as typed, degrees, east positive (empty: no location).
    pub longitude_deg: String,
    /// Height above the WGS-84 ellipsoid as typed, metres (empty: 0).
    pub altitude_m: String,
    /// The date as typed, `YYYY-MM-DD` (empty: today). Not persisted: the field is for today
    /// unless the user pins another date in this run.
    #[serde(skip)]
    pub date: String,
    /// The heading reference of the orientation readouts.
    pub north: North,
    /// The typed declination, degrees east (for [`North::TypedDeclination`]).
    pub typed_declination_deg: String,
}

/// The model's field at the user's place and date.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalField {
    /// The place.
    pub location: Location,
    /// The date, `YYYY-MM-DD`.
    pub date: String,
    /// The model's field there and then, with its stated uncertainty.
    pub field: ModelField,
}

impl LocalField {
    /// Where the numbers come from, one line: `"WMM2025 at 52.5200° N, 13.4050° E, 34 m,
    /// 2026-12-24"`.
    pub fn source_text(&self) -> String {
        let (lat, lon) = (
            self.location.latitude_rad.to_degrees(),
            self.location.longitude_rad.to_degrees(),
        );
        format!(
            "{} at {:.4}° {}, {:.4}° {}, {:.0} m, {}",
            geomag::MODEL_NAME,
            lat.abs(),
            if lat >= 0.0 { 'N' } else { 'S' },
            lon.abs(),
            if lon >= 0.0 { 'E' } else { 'W' },
            self.location.altitude_m,
            self.date
        )
    }

    /// A warning for a date outside the model's years (the field is extrapolated).
    pub fn date_warning(&self) -> Option<String> {
        self.field.date_warning()
    }
}

/// A place or date the model cannot use, or no place at all: one line for the user.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FieldProblem {
    /// No latitude and longitude typed.
    #[error("{NO_LOCATION_MESSAGE}")]
    NoLocation,
    /// A value that is not a number, or missing.
    #[error("{what}: {text:?} is not a number")]
    NotANumber {
        /// Which value.
        what: &'static str,
        /// What was typed.
        text: String,
    },
    /// One of latitude and longitude typed, not the other.
    #[error("{what}: missing (type both latitude and longitude)")]
    Missing {
        /// Which value.
        what: &'static str,
    },
    /// A date that is not `YYYY-MM-DD`.
    #[error("date: {text:?} is not a date (YYYY-MM-DD)")]
    Date {
        /// What was typed.
        text: String,
    },
    /// The model refused the place or the date (off the globe, outside its years).
    #[error("{message}")]
    Model {
        /// The model's reason.
        message: String,
    },
}

/// A typed number (`None` when empty), finite.
fn number(what: &'static str, text: &str) -> Result<Option<f64>, FieldProblem> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(None);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(FieldProblem::NotANumber {
            what,
            text: t.to_owned(),
        }),
    }
}

impl FieldSettings {
    /// The typed place, checked (altitude empty: 0 m).
    pub fn location(&self) -> Result<Location, FieldProblem> {
        let lat = number("latitude", &self.latitude_deg)?;
        let lon = number("longitude", &self.longitude_deg)?;
        let alt = number("altitude", &self.altitude_m)?.unwrap_or(0.0);
        match (lat, lon) {
            (None, None) => Err(FieldProblem::NoLocation),
            (None, Some(_)) => Err(FieldProblem::Missing { what: "latitude" }),
            (Some(_), None) => Err(FieldProblem::Missing { what: "longitude" }),
            (Some(lat), Some(lon)) => {
                Location::from_degrees(lat, lon, alt).map_err(|e| FieldProblem::Model {
                    message: e.to_string(),
                })
            }
        }
    }

    /// The date the field is for: the typed one, else `today` (`YYYY-MM-DD`), with its decimal
    /// year.
    pub fn date_or(&self, today: &str) -> Result<(String, f64), FieldProblem> {
        let text = if self.date.trim().is_empty() {
            today
        } else {
            self.date.trim()
        };
        match geomag::parse_date(text) {
            Ok(year) => Ok((text.to_owned(), year)),
            Err(_) => Err(FieldProblem::Date {
                text: text.to_owned(),
            }),
        }
    }

    /// The model's field at the typed place on the typed date (else today, from the platform's
    /// clock).
    pub fn local_field(&self) -> Result<LocalField, FieldProblem> {
        self.local_field_on(&today_text())
    }

    /// [`Self::local_field`] with `today` given (`YYYY-MM-DD`).
    pub fn local_field_on(&self, today: &str) -> Result<LocalField, FieldProblem> {
        let location = self.location()?;
        let (date, year) = self.date_or(today)?;
        let field = geomag::wmm2025(&location, year).map_err(|e| FieldProblem::Model {
            message: e.to_string(),
        })?;
        Ok(LocalField {
            location,
            date,
            field,
        })
    }

    /// The heading reference the readouts use now.
    pub fn heading(&self) -> Heading {
        self.heading_with(&self.local_field())
    }

    /// [`Self::heading`] with the local field given (as [`Self::local_field`] gives it).
    pub fn heading_with(&self, local: &Result<LocalField, FieldProblem>) -> Heading {
        match self.north {
            North::Magnetic => Heading::magnetic(),
            North::LocalDeclination => match local {
                Ok(local) => Heading {
                    declination_rad: Some(local.field.declination_rad()),
                    note: Some(format!(
                        "declination {} from {}",
                        crate::format::signed_field_angle_text(local.field.declination_rad()),
                        local.source_text()
                    )),
                },
                Err(e) => Heading {
                    declination_rad: None,
                    note: Some(format!("true north needs the local field: {e}")),
                },
            },
            North::TypedDeclination => match number("declination", &self.typed_declination_deg) {
                Ok(Some(d)) if d.abs() <= 180.0 => Heading {
                    declination_rad: Some(d.to_radians()),
                    note: Some(format!("declination {d:+.2}° as typed")),
                },
                Ok(Some(d)) => Heading {
                    declination_rad: None,
                    note: Some(format!("declination {d}° is not between −180° and 180°")),
                },
                Ok(None) => Heading {
                    declination_rad: None,
                    note: Some("true north needs a declination: type one".to_owned()),
                },
                Err(e) => Heading {
                    declination_rad: None,
                    note: Some(e.to_string()),
                },
            },
        }
    }
}

/// How often (seconds of the UI's clock) [`LocalFieldCache`] reads the date again: the field
/// of "today" changes at midnight, not between frames.
const TODAY_RECHECK_SECS: f64 = 60.0;

/// The local field and heading of the last [`FieldSettings`] seen, so that the Calibrate and
/// Learn modes and the readouts, which each want them every frame, share one evaluation: the
/// typed text parsed, the date read and the model run again only when an input changes (or
/// the date does, read again every minute).
#[derive(Debug)]
pub struct LocalFieldCache {
    /// The settings and the date (`YYYY-MM-DD`) the values are for.
    key: Option<(FieldSettings, String)>,
    /// Today's date and when it was read (the UI's clock, seconds).
    today: Option<(String, f64)>,
    field: Result<LocalField, FieldProblem>,
    heading: Heading,
    evaluations: u64,
}

impl Default for LocalFieldCache {
    fn default() -> Self {
        Self {
            key: None,
            today: None,
            field: Err(FieldProblem::NoLocation),
            heading: Heading::magnetic(),
            evaluations: 0,
        }
    }
}

impl LocalFieldCache {
    /// Bring the values up to date with `settings` at `now_secs` (the UI's clock), reading the
    /// platform's date when it is due.
    pub fn refresh(&mut self, settings: &FieldSettings, now_secs: f64) {
        let due = self
            .today
            .as_ref()
            .is_none_or(|(_, at)| (now_secs - at).abs() >= TODAY_RECHECK_SECS);
        if due {
            self.today = Some((today_text(), now_secs));
        }
        let today = self
            .today
            .as_ref()
            .map_or("", |(t, _)| t.as_str())
            .to_owned();
        self.refresh_on(settings, &today);
    }

    /// [`Self::refresh`] with today's date given (`YYYY-MM-DD`).
    pub fn refresh_on(&mut self, settings: &FieldSettings, today: &str) {
        let fresh = self
            .key
            .as_ref()
            .is_some_and(|(s, t)| s == settings && t == today);
        if fresh {
            return;
        }
        self.field = settings.local_field_on(today);
        self.heading = settings.heading_with(&self.field);
        self.key = Some((settings.clone(), today.to_owned()));
        self.evaluations += 1;
    }

    /// The model's field at the place and date of the last refresh.
    pub fn local_field(&self) -> Result<&LocalField, &FieldProblem> {
        self.field.as_ref()
    }

    /// The heading reference of the last refresh.
    pub fn heading(&self) -> &Heading {
        &self.heading
    }

    /// The date "today" stood for at the last refresh (`YYYY-MM-DD`).
    pub fn today(&self) -> &str {
        self.key.as_ref().map_or("", |(_, t)| t.as_str())
    }

    /// How many times the field has been evaluated.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }
}

/// Today's date (UTC) from the platform's clock, `YYYY-MM-DD`.
pub fn today_text() -> String {
    let (y, m, d) = crate::platform::today_utc();
    format!("{y:04}-{m:02}-{d:02}")
}

/// The north the displayed heading is measured from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Heading {
    /// The declination applied (magnetic to true), radians east; `None`: magnetic.
    pub declination_rad: Option<f64>,
    /// Where the declination came from, or why true north is not available.
    pub note: Option<String>,
}

impl Heading {
    /// Magnetic north, no note.
    pub fn magnetic() -> Self {
        Self::default()
    }

    /// `"true"` or `"magnetic"`.
    pub fn label(&self) -> &'static str {
        if self.declination_rad.is_some() {
            "true"
        } else {
            "magnetic"
        }
    }

    /// The heading of an estimate: this one when its heading comes from a magnetometer
    /// (`heading_from_mag`), else magnetic (a 6D estimate's yaw is relative to where it
    /// started; no declination turns it into a true heading).
    #[must_use]
    pub fn for_estimate(&self, heading_from_mag: bool) -> Self {
        if heading_from_mag {
            self.clone()
        } else {
            Self::magnetic()
        }
    }

    /// The displayed orientation: `true_ned_from_body` (core's `true_from_magnetic`) when a
    /// declination applies, the filters' magnetic `earth_from_body` otherwise.
    pub fn apply(&self, earth_from_body: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        match self.declination_rad {
            Some(d) => geomag::true_from_magnetic(d) * earth_from_body,
            None => *earth_from_body,
        }
    }
}

/// A position from the browser's Geolocation API.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoFix {
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Height above the WGS-84 ellipsoid, metres, when the device knows it.
    pub altitude_m: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(lat: &str, lon: &str) -> FieldSettings {
        FieldSettings {
            latitude_deg: lat.to_owned(),
            longitude_deg: lon.to_owned(),
            ..FieldSettings::default()
        }
    }

    #[test]
    fn no_place_is_no_field_never_a_default() {
        assert_eq!(
            FieldSettings::default().local_field_on("2026-06-01"),
            Err(FieldProblem::NoLocation)
        );
        assert!(matches!(
            at("52", "").local_field_on("2026-06-01"),
            Err(FieldProblem::Missing { what: "longitude" })
        ));
    }

    #[test]
    fn the_field_is_cores_model_at_the_place_and_date() {
        let local = at("52.52", "13.405")
            .local_field_on("2026-06-01")
            .expect("valid");
        let core = geomag::wmm2025(
            &Location::from_degrees(52.52, 13.405, 0.0).expect("valid"),
            geomag::parse_date("2026-06-01").expect("date"),
        )
        .expect("field");
        assert_eq!(local.field, core);
        assert_eq!(local.date, "2026-06-01");
    }

    #[test]
    fn bad_places_and_dates_say_why() {
        let off = at("95", "0").local_field_on("2026-06-01").unwrap_err();
        assert!(off.to_string().contains("off the globe"), "{off}");
        let nan = at("north", "0").local_field_on("2026-06-01").unwrap_err();
        assert!(nan.to_string().contains("latitude"), "{nan}");
        let mut s = at("0", "0");
        s.date = "2026-02-30".to_owned();
        assert!(matches!(
            s.local_field_on("x"),
            Err(FieldProblem::Date { .. })
        ));
        s.date = "2040-01-01".to_owned();
        let far = s.local_field_on("x").unwrap_err().to_string();
        assert!(far.contains("2025") && far.contains("2030"), "{far}");
    }

    #[test]
    fn true_heading_is_magnetic_plus_declination() {
        let h = Heading {
            declination_rad: Some(10_f64.to_radians()),
            note: None,
        };
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 30_f64.to_radians());
        let (_, _, yaw) = h.apply(&q).euler_angles();
        assert!((yaw.to_degrees() - 40.0).abs() < 1e-9);
        assert_eq!(h.label(), "true");
        assert_eq!(Heading::magnetic().label(), "magnetic");
    }

    #[test]
    fn the_cache_evaluates_only_when_an_input_changes() {
        let mut cache = LocalFieldCache::default();
        let mut s = at("52.52", "13.405");
        s.north = North::LocalDeclination;
        for _ in 0..10 {
            cache.refresh_on(&s, "2026-06-01");
        }
        assert_eq!(cache.evaluations(), 1);
        assert_eq!(
            cache.local_field().cloned(),
            s.local_field_on("2026-06-01").as_ref().cloned()
        );
        assert_eq!(
            cache.heading(),
            &s.heading_with(&s.local_field_on("2026-06-01"))
        );
        assert!(cache.heading().declination_rad.is_some());
        // A changed place, date, heading reference or day: evaluated again, once.
        s.latitude_deg = "48.1".to_owned();
        cache.refresh_on(&s, "2026-06-01");
        cache.refresh_on(&s, "2026-06-01");
        assert_eq!(cache.evaluations(), 2);
        assert!(
            (cache
                .local_field()
                .expect("field")
                .location
                .latitude_rad
                .to_degrees()
                - 48.1)
                .abs()
                < 1e-9
        );
        s.north = North::Magnetic;
        cache.refresh_on(&s, "2026-06-01");
        assert_eq!(cache.evaluations(), 3);
        assert_eq!(cache.heading(), &Heading::magnetic());
        cache.refresh_on(&s, "2026-06-02");
        assert_eq!(cache.evaluations(), 4);
        assert_eq!(cache.today(), "2026-06-02");
        // The clock's date is read once, not each frame.
        let mut clocked = LocalFieldCache::default();
        for frame in 0..100 {
            clocked.refresh(&s, f64::from(frame) / 60.0);
        }
        assert_eq!(clocked.evaluations(), 1);
    }
}
