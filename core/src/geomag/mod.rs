//! The Earth's main magnetic field where the user is: the World Magnetic Model 2025 (WMM2025).
//!
//! The field a magnetometer should see at a place and date, so that a calibration can check its
//! field strength and inclination against the real local values, count data can be put in µT,
//! and a heading can be turned from magnetic to true north with the declination.
//!
//! The model is a spherical-harmonic expansion of the geomagnetic potential to degree and order
//! 12 with a linear secular variation, evaluated as "The US/UK World Magnetic Model for
//! 2025–2030: Technical Report" (Chulliat et al., NOAA NCEI and BGS, 2025) describes it, in its
//! section "Equations for computing the magnetic field":
//! 1. geodetic latitude, longitude and height above the WGS-84 ellipsoid to geocentric
//!    spherical coordinates (latitude `φ'`, longitude `λ`, radius `r`);
//! 2. the Gauss coefficients at the date, `g(t) = g(t₀) + (t − t₀) ġ` (likewise `h`);
//! 3. the field's spherical components from the Schmidt semi-normalised associated Legendre
//!    functions of `sin φ'` and their derivatives;
//! 4. those components turned by `φ' − φ` into the local north, east and down of the
//!    ellipsoid (NED).
//!
//! Checked against the four test values NOAA publishes with the model and against `pygeomag`
//! (`core/tests/geomag_wmm.rs`). Uncertainty is the model's global average error at the
//! Earth's surface over its five years, from the same report; local anomalies (crustal
//! fields, buildings, vehicles) can be larger.

mod coefficients;

use nalgebra::Vector3;
use thiserror::Error;

use coefficients::{MAX_DEGREE, WMM2025};

/// The model's name, as it appears in outputs.
pub const MODEL_NAME: &str = "WMM2025";

/// The epoch of the coefficients, decimal year.
pub const EPOCH_YEAR: f64 = 2025.0;

/// First decimal year the model is meant for.
pub const VALID_FROM_YEAR: f64 = 2025.0;

/// End of the years the model is meant for (exclusive), decimal year.
pub const VALID_UNTIL_YEAR: f64 = 2030.0;

/// Dates this far (years) outside the model's years are refused: the linear secular variation
/// is a forecast over five years, not a model of decades.
pub const MAX_EXTRAPOLATION_YEARS: f64 = 5.0;

/// Lowest height above the WGS-84 ellipsoid the model is meant for, metres.
pub const MIN_ALTITUDE_M: f64 = -1_000.0;

/// Highest height above the WGS-84 ellipsoid the model is meant for, metres (low Earth orbit).
pub const MAX_ALTITUDE_M: f64 = 850_000.0;

/// WGS-84 semi-major axis, km.
const WGS84_A_KM: f64 = 6378.137;
/// WGS-84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// The geomagnetic reference radius of the expansion, km.
const REFERENCE_RADIUS_KM: f64 = 6371.2;

/// Why a field could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeomagError {
    /// The latitude is not between −90° and 90°.
    #[error("latitude {latitude_deg}° is off the globe (−90° to 90°)")]
    Latitude {
        /// The latitude given, degrees.
        latitude_deg: f64,
    },
    /// The longitude is not between −180° and 360°.
    #[error("longitude {longitude_deg}° is off the globe (−180° to 360°)")]
    Longitude {
        /// The longitude given, degrees.
        longitude_deg: f64,
    },
    /// The height is outside the model's range.
    #[error(
        "altitude {altitude_m} m is outside the model's range ({MIN_ALTITUDE_M} m to \
         {MAX_ALTITUDE_M} m above the WGS-84 ellipsoid)"
    )]
    Altitude {
        /// The height given, metres above the WGS-84 ellipsoid.
        altitude_m: f64,
    },
    /// The date is too far outside the model's years to extrapolate.
    #[error(
        "{decimal_year:.2} is too far outside {MODEL_NAME}'s years ({VALID_FROM_YEAR} to \
         {VALID_UNTIL_YEAR}) to use it"
    )]
    Date {
        /// The date given, decimal year.
        decimal_year: f64,
    },
    /// A calendar date that does not exist.
    #[error("{year:04}-{month:02}-{day:02} is not a date")]
    Calendar {
        /// Year.
        year: i32,
        /// Month, 1–12.
        month: u32,
        /// Day of the month.
        day: u32,
    },
}

/// A place on the Earth: geodetic (WGS-84) latitude and longitude, height above the ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    /// Geodetic latitude, radians, north positive.
    pub latitude_rad: f64,
    /// Longitude, radians, east positive.
    pub longitude_rad: f64,
    /// Height above the WGS-84 ellipsoid, metres (GPS heights are these; sea level is within
    /// about 100 m of it).
    pub altitude_m: f64,
}

impl Location {
    /// A location from degrees and metres, checked: latitude in −90°…90°, longitude in
    /// −180°…360°, height within the model's range.
    pub fn from_degrees(
        latitude_deg: f64,
        longitude_deg: f64,
        altitude_m: f64,
    ) -> Result<Self, GeomagError> {
        if !(-90.0..=90.0).contains(&latitude_deg) {
            return Err(GeomagError::Latitude { latitude_deg });
        }
        if !(-180.0..=360.0).contains(&longitude_deg) {
            return Err(GeomagError::Longitude { longitude_deg });
        }
        if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&altitude_m) {
            return Err(GeomagError::Altitude { altitude_m });
        }
        Ok(Self {
            latitude_rad: latitude_deg.to_radians(),
            longitude_rad: longitude_deg.to_radians(),
            altitude_m,
        })
    }
}

/// The model's field at a place and date.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelField {
    /// The field in the local NED frame (north, east, down), µT.
    pub field_ned_ut: Vector3<f64>,
    /// The date it is for, decimal year.
    pub decimal_year: f64,
    /// The model's stated uncertainty (one standard deviation).
    pub uncertainty: FieldUncertainty,
}

/// The model's global average error (one standard deviation) at the Earth's surface, from its
/// technical report; the declination's grows near the magnetic poles, where the horizontal
/// field is weak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldUncertainty {
    /// North component, µT.
    pub north_ut: f64,
    /// East component, µT.
    pub east_ut: f64,
    /// Down component, µT.
    pub down_ut: f64,
    /// Horizontal intensity, µT.
    pub horizontal_ut: f64,
    /// Total intensity, µT.
    pub total_ut: f64,
    /// Inclination, radians.
    pub inclination_rad: f64,
    /// Declination, radians.
    pub declination_rad: f64,
}

impl ModelField {
    /// North component, µT.
    pub fn north_ut(&self) -> f64 {
        self.field_ned_ut.x
    }

    /// East component, µT.
    pub fn east_ut(&self) -> f64 {
        self.field_ned_ut.y
    }

    /// Down component, µT (positive where the field dips into the ground: the northern
    /// hemisphere).
    pub fn down_ut(&self) -> f64 {
        self.field_ned_ut.z
    }

    /// Horizontal intensity, µT.
    pub fn horizontal_ut(&self) -> f64 {
        self.north_ut().hypot(self.east_ut())
    }

    /// Total intensity, µT.
    pub fn total_ut(&self) -> f64 {
        self.field_ned_ut.norm()
    }

    /// Inclination (dip), radians: the angle of the field below the horizontal, positive
    /// downwards.
    pub fn inclination_rad(&self) -> f64 {
        self.down_ut().atan2(self.horizontal_ut())
    }

    /// Declination, radians: the angle from true north to magnetic north, positive east. A
    /// magnetic heading plus the declination is the true heading.
    pub fn declination_rad(&self) -> f64 {
        self.east_ut().atan2(self.north_ut())
    }

    /// Whether the date lies within the model's years.
    pub fn within_model_years(&self) -> bool {
        (VALID_FROM_YEAR..VALID_UNTIL_YEAR).contains(&self.decimal_year)
    }

    /// A warning for a date outside the model's years, `None` within them.
    pub fn date_warning(&self) -> Option<String> {
        (!self.within_model_years()).then(|| {
            format!(
                "{:.2} is outside {MODEL_NAME}'s years ({VALID_FROM_YEAR} to \
                 {VALID_UNTIL_YEAR}): the field is extrapolated and less certain",
                self.decimal_year
            )
        })
    }
}

/// The decimal year of a calendar date (its start, 00:00 UTC): `year + (day of year − 1) /
/// days in the year`, as NOAA's software counts it.
pub fn decimal_year(year: i32, month: u32, day: u32) -> Result<f64, GeomagError> {
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let days_in = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    let bad = GeomagError::Calendar { year, month, day };
    let Some(&month_days) = month.checked_sub(1).and_then(|m| days_in.get(m as usize)) else {
        return Err(bad);
    };
    if day == 0 || day > month_days {
        return Err(bad);
    }
    let before: u32 = days_in[..(month - 1) as usize].iter().sum();
    let year_days = if leap { 366.0 } else { 365.0 };
    Ok(f64::from(year) + f64::from(before + day - 1) / year_days)
}

/// Parse `YYYY-MM-DD` into a decimal year.
pub fn parse_date(text: &str) -> Result<f64, GeomagError> {
    let bad = GeomagError::Calendar {
        year: 0,
        month: 0,
        day: 0,
    };
    let mut parts = text.trim().splitn(3, '-');
    let (Some(y), Some(m), Some(d)) = (parts.next(), parts.next(), parts.next()) else {
        return Err(bad);
    };
    let (Ok(year), Ok(month), Ok(day)) = (y.parse::<i32>(), m.parse::<u32>(), d.parse::<u32>())
    else {
        return Err(bad);
    };
    decimal_year(year, month, day)
}

/// The rotation from a magnetic NED frame (x towards magnetic north) to the true NED frame
/// (x towards geographic north): a turn of `declination_rad` about down. So
/// `true_from_magnetic(d) * magnetic_ned_from_body` is `true_ned_from_body`, whose heading is
/// the magnetic heading plus the declination.
pub fn true_from_magnetic(declination_rad: f64) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), declination_rad)
}

/// The calendar date (proleptic Gregorian, UTC) `days` days after 1970-01-01, by the
/// era-based conversion of Howard Hinnant's "chrono-Compatible Low-Level Date Algorithms":
/// `(year, month, day)`.
pub fn civil_from_unix_days(days: i64) -> (i32, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (
        i32::try_from(year).unwrap_or(i32::MAX),
        u32::try_from(month).unwrap_or(1),
        u32::try_from(day).unwrap_or(1),
    )
}

/// Parse a location `LAT,LON[,ALT_M]`: degrees north and east, metres above the WGS-84
/// ellipsoid (0 if left out), checked as [`Location::from_degrees`] checks it.
pub fn parse_location(text: &str) -> Result<Location, LocationParseError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if !(2..=3).contains(&parts.len()) {
        return Err(LocationParseError::Shape {
            text: text.to_owned(),
        });
    }
    let mut values = [0.0_f64; 3];
    for (value, part) in values.iter_mut().zip(&parts) {
        *value = part
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| LocationParseError::Number {
                text: (*part).to_owned(),
            })?;
    }
    Ok(Location::from_degrees(values[0], values[1], values[2])?)
}

/// Why a location text was not understood.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LocationParseError {
    /// Not two or three comma-separated numbers.
    #[error("a location is LAT,LON or LAT,LON,ALT_M (degrees, metres), not {text:?}")]
    Shape {
        /// The text given.
        text: String,
    },
    /// A part is not a finite number.
    #[error("{text:?} is not a number")]
    Number {
        /// The part that is not a number.
        text: String,
    },
    /// The numbers are not a place the model covers.
    #[error(transparent)]
    Place(#[from] GeomagError),
}

/// The WMM2025 field at `location` on `decimal_year`. Dates outside the model's years are
/// extrapolated (see [`ModelField::date_warning`]) up to [`MAX_EXTRAPOLATION_YEARS`] beyond
/// them, and refused further out.
pub fn wmm2025(location: &Location, decimal_year: f64) -> Result<ModelField, GeomagError> {
    if !(VALID_FROM_YEAR - MAX_EXTRAPOLATION_YEARS..=VALID_UNTIL_YEAR + MAX_EXTRAPOLATION_YEARS)
        .contains(&decimal_year)
    {
        return Err(GeomagError::Date { decimal_year });
    }
    let checked = Location::from_degrees(
        location.latitude_rad.to_degrees(),
        location.longitude_rad.to_degrees(),
        location.altitude_m,
    )?;
    let field_ned_nt = field_ned_nt(&checked, decimal_year - EPOCH_YEAR);
    let field_ned_ut = field_ned_nt * 1e-3;
    let horizontal_ut = field_ned_ut.x.hypot(field_ned_ut.y);
    Ok(ModelField {
        field_ned_ut,
        decimal_year,
        uncertainty: FieldUncertainty {
            north_ut: 0.137,
            east_ut: 0.089,
            down_ut: 0.141,
            horizontal_ut: 0.133,
            total_ut: 0.138,
            inclination_rad: 0.20_f64.to_radians(),
            // 0.26° and 5417 nT / H degrees, in quadrature (at most a half turn).
            declination_rad: 0.26_f64
                .hypot(5.417 / horizontal_ut.max(1e-9))
                .min(180.0)
                .to_radians(),
        },
    })
}

/// The field in nT, local geodetic NED, `years` after the epoch.
fn field_ned_nt(location: &Location, years: f64) -> Vector3<f64> {
    // 1. Geodetic to geocentric spherical coordinates.
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let (sin_lat, cos_lat) = location.latitude_rad.sin_cos();
    let h_km = location.altitude_m * 1e-3;
    let prime_vertical_km = WGS84_A_KM / (1.0 - e2 * sin_lat * sin_lat).sqrt();
    let p = (prime_vertical_km + h_km) * cos_lat;
    let z = (prime_vertical_km * (1.0 - e2) + h_km) * sin_lat;
    let r_km = p.hypot(z);
    let geocentric_lat = z.atan2(p);
    let (sin_gc, cos_gc) = geocentric_lat.sin_cos();
    // At the poles the east component's 1/cos φ' is 0/0; a step of 1e-9 rad (6 mm) away
    // gives its limit.
    let cos_gc = cos_gc.max(1e-9);

    // 3. Schmidt semi-normalised associated Legendre functions of x = sin φ' (the cosine of
    // the colatitude θ) and their θ-derivatives, by the standard recursions in n.
    let n_max = MAX_DEGREE;
    let mut p_nm = [[0.0_f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
    let mut dp_nm = [[0.0_f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
    let (x, s) = (sin_gc, cos_gc);
    p_nm[0][0] = 1.0;
    for n in 1..=n_max {
        let nf = n as f64;
        // The sectoral term m = n.
        let k = if n == 1 {
            1.0
        } else {
            ((2.0 * nf - 1.0) / (2.0 * nf)).sqrt()
        };
        p_nm[n][n] = k * s * p_nm[n - 1][n - 1];
        dp_nm[n][n] = k * (s * dp_nm[n - 1][n - 1] + x * p_nm[n - 1][n - 1]);
        for m in 0..n {
            let mf = m as f64;
            let norm = (nf * nf - mf * mf).sqrt();
            let back = if n >= 2 {
                ((nf - 1.0 + mf) * (nf - 1.0 - mf)).max(0.0).sqrt()
            } else {
                0.0
            };
            let (p2, dp2) = if n >= 2 {
                (p_nm[n - 2][m], dp_nm[n - 2][m])
            } else {
                (0.0, 0.0)
            };
            p_nm[n][m] = ((2.0 * nf - 1.0) * x * p_nm[n - 1][m] - back * p2) / norm;
            dp_nm[n][m] =
                ((2.0 * nf - 1.0) * (x * dp_nm[n - 1][m] - s * p_nm[n - 1][m]) - back * dp2) / norm;
        }
    }

    // 2 and 3. Sum the expansion: north (−B_θ), east (B_λ), down (−B_r), geocentric.
    let ratio = REFERENCE_RADIUS_KM / r_km;
    let mut north = 0.0;
    let mut east = 0.0;
    let mut down = 0.0;
    for &(n, m, g0, h0, g_dot, h_dot) in &WMM2025 {
        let (n, m) = (usize::from(n), usize::from(m));
        let g = g0 + years * g_dot;
        let h = h0 + years * h_dot;
        let (sin_ml, cos_ml) = (m as f64 * location.longitude_rad).sin_cos();
        let scale = ratio.powi(n as i32 + 2);
        let cos_part = g * cos_ml + h * sin_ml;
        north += scale * cos_part * dp_nm[n][m];
        east += scale * m as f64 * (g * sin_ml - h * cos_ml) * p_nm[n][m];
        down -= scale * (n as f64 + 1.0) * cos_part * p_nm[n][m];
    }
    east /= s;

    // 4. Turn from the geocentric to the geodetic vertical.
    let psi = geocentric_lat - location.latitude_rad;
    let (sin_psi, cos_psi) = psi.sin_cos();
    Vector3::new(
        north * cos_psi - down * sin_psi,
        east,
        north * sin_psi + down * cos_psi,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_years_count_days_from_the_start_of_the_year() {
        assert!((decimal_year(2025, 1, 1).unwrap() - 2025.0).abs() < 1e-12);
        assert!((decimal_year(2020, 7, 2).unwrap() - 2020.5).abs() < 1e-12);
        assert!(decimal_year(2025, 2, 29).is_err());
        assert!(decimal_year(2024, 2, 29).is_ok());
        assert!(decimal_year(2025, 13, 1).is_err());
        assert!(decimal_year(2025, 0, 1).is_err());
        assert!(parse_date("2026-12-24").is_ok());
        assert!(parse_date("2026-12").is_err());
        assert!(parse_date("yesterday").is_err());
    }

    #[test]
    fn true_north_is_magnetic_north_turned_by_the_declination() {
        // Magnetic north lies 10° east of true north: a body pointing to magnetic north heads
        // 10° true.
        let q = true_from_magnetic(10_f64.to_radians());
        let nose = q * Vector3::x();
        assert!((nose.y.atan2(nose.x).to_degrees() - 10.0).abs() < 1e-12);
        assert!(nose.z.abs() < 1e-15);
    }

    #[test]
    fn unix_days_give_the_civil_date() {
        assert_eq!(civil_from_unix_days(0), (1970, 1, 1));
        assert_eq!(civil_from_unix_days(-1), (1969, 12, 31));
        // 2000-03-01 (after a century leap day) and 2026-12-24.
        assert_eq!(civil_from_unix_days(11_017), (2000, 3, 1));
        assert_eq!(civil_from_unix_days(20_811), (2026, 12, 24));
    }

    #[test]
    fn locations_parse_with_or_without_a_height() {
        let l = parse_location("52.52, 13.405").unwrap();
        assert!((l.latitude_rad.to_degrees() - 52.52).abs() < 1e-12);
        assert!(l.altitude_m.abs() < 1e-12);
        assert!((parse_location("-33.9,18.4,120").unwrap().altitude_m - 120.0).abs() < 1e-12);
        assert!(matches!(
            parse_location("52.5"),
            Err(LocationParseError::Shape { .. })
        ));
        assert!(matches!(
            parse_location("north,13"),
            Err(LocationParseError::Number { .. })
        ));
        assert!(matches!(
            parse_location("95,13"),
            Err(LocationParseError::Place(GeomagError::Latitude { .. }))
        ));
        assert!(parse_location("inf,0").is_err());
    }

    #[test]
    fn places_off_the_globe_are_refused_with_their_value() {
        assert_eq!(
            Location::from_degrees(91.0, 0.0, 0.0),
            Err(GeomagError::Latitude { latitude_deg: 91.0 })
        );
        assert!(Location::from_degrees(0.0, 400.0, 0.0).is_err());
        assert!(Location::from_degrees(0.0, 0.0, 1e7).is_err());
        assert!(Location::from_degrees(f64::NAN, 0.0, 0.0).is_err());
        let ok = Location::from_degrees(45.0, 7.0, 200.0).unwrap();
        assert!(wmm2025(&ok, 2050.0).is_err());
        assert!(wmm2025(&ok, f64::NAN).is_err());
        let late = wmm2025(&ok, 2031.0).unwrap();
        assert!(late.date_warning().is_some());
    }

    #[test]
    fn leap_years_follow_the_gregorian_rule() {
        // Every fourth year is a leap year, except the centuries, except every fourth century.
        for (year, leap) in [
            (2024, true),
            (2025, false),
            (1900, false),
            (2000, true),
            (2100, false),
            (1600, true),
            (100, false),
            (400, true),
        ] {
            assert_eq!(decimal_year(year, 2, 29).is_ok(), leap, "{year}-02-29");
            // The year's last day starts (days − 1)/days into it.
            let days = if leap { 366.0 } else { 365.0 };
            let last = decimal_year(year, 12, 31).unwrap();
            assert!(
                (last - (f64::from(year) + (days - 1.0) / days)).abs() < 1e-9,
                "{year}"
            );
        }
        assert!(decimal_year(2025, 1, 0).is_err());
        assert!(decimal_year(2025, 1, 31).is_ok());
        assert!(decimal_year(2025, 4, 31).is_err());
    }

    #[test]
    fn unix_days_walk_the_calendar_one_day_at_a_time() {
        // Dates counted by Python's `datetime` (`(date(y, m, d) − date(1970, 1, 1)).days`).
        for (days, date) in [
            (11_016, (2000, 2, 29)),
            (-25_509, (1900, 2, 28)),
            (-25_508, (1900, 3, 1)),
            (47_540, (2100, 2, 28)),
            (47_541, (2100, 3, 1)),
            (-135_081, (1600, 2, 29)),
            (157_113, (2400, 2, 29)),
            (20_088, (2024, 12, 31)),
        ] {
            assert_eq!(civil_from_unix_days(days), date, "{days}");
        }
        // One whole Gregorian cycle (146 097 days) from 1900-01-01: every day is the one after
        // the day before, with the month lengths and leap years the decimal year counts.
        let start = -25_567;
        let mut previous = civil_from_unix_days(start);
        assert_eq!(previous, (1900, 1, 1));
        for days in start + 1..=start + 146_097 {
            let (y, m, d) = previous;
            let expected = if decimal_year(y, m, d + 1).is_ok() {
                (y, m, d + 1)
            } else if m < 12 {
                (y, m + 1, 1)
            } else {
                (y + 1, 1, 1)
            };
            previous = civil_from_unix_days(days);
            assert_eq!(previous, expected, "{days}");
        }
        assert_eq!(previous, (2300, 1, 1));
    }

    #[test]
    fn the_model_years_are_2025_to_2030_and_it_extrapolates_five_years_either_side() {
        let place = Location::from_degrees(45.0, 7.0, 200.0).unwrap();
        for (year, within) in [
            (2025.0, true),
            (2029.99, true),
            (2030.0, false),
            (2024.99, false),
        ] {
            let m = wmm2025(&place, year).unwrap();
            assert_eq!(m.within_model_years(), within, "{year}");
            assert_eq!(m.date_warning().is_none(), within, "{year}");
        }
        let warning = wmm2025(&place, 2031.0).unwrap().date_warning().unwrap();
        assert_eq!(
            warning,
            "2031.00 is outside WMM2025's years (2025 to 2030): the field is extrapolated and \
             less certain"
        );
        for year in [2020.0, 2035.0] {
            assert!(wmm2025(&place, year).is_ok(), "{year}");
        }
        for year in [2019.99, 2035.01] {
            assert_eq!(
                wmm2025(&place, year),
                Err(GeomagError::Date { decimal_year: year })
            );
        }
    }
}
