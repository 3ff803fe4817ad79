//! Units of the source files and how they were determined.
//!
//! Every sensor column is converted to SI on the way in (rad/s, m/s² of specific force, µT,
//! seconds). The unit a file used, and *how* imulab knows it (the header said so, the caller
//! said so, a fixed protocol, or an inference from the magnitudes), is kept in a
//! [`UnitsReport`] so that an inference is never silent.

use crate::STANDARD_GRAVITY_M_PER_S2;

/// Angular-rate unit of a source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroUnit {
    /// Radians per second.
    RadPerS,
    /// Degrees per second.
    DegPerS,
}

/// Accelerometer unit of a source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelUnit {
    /// Metres per second squared.
    MPerS2,
    /// Standard gravities (1 g = 9.80665 m/s²).
    G,
    /// Thousandths of a standard gravity.
    MilliG,
}

/// Magnetometer unit of a source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MagUnit {
    /// Micro-tesla.
    MicroTesla,
    /// Nano-tesla.
    NanoTesla,
    /// Gauss (1 G = 100 µT).
    Gauss,
    /// Milli-gauss (1 mG = 0.1 µT).
    MilliGauss,
    /// Raw counts or arbitrary units of unknown scale: values are kept as they are (scale 1) and
    /// are *not* µT. Calibration (an ellipsoid fit) works on them all the same.
    Unscaled,
}

/// Time unit of a timestamp column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeUnit {
    /// Seconds.
    Secs,
    /// Milliseconds.
    Millis,
    /// Microseconds.
    Micros,
    /// Nanoseconds.
    Nanos,
}

impl GyroUnit {
    /// Factor that turns a value in this unit into rad/s.
    pub fn to_rad_per_s(self) -> f64 {
        match self {
            Self::RadPerS => 1.0,
            Self::DegPerS => std::f64::consts::PI / 180.0,
        }
    }
    /// Short label, as written in file headers.
    pub fn label(self) -> &'static str {
        match self {
            Self::RadPerS => "rad/s",
            Self::DegPerS => "deg/s",
        }
    }
}

impl AccelUnit {
    /// Factor that turns a value in this unit into m/s².
    pub fn to_m_per_s2(self) -> f64 {
        match self {
            Self::MPerS2 => 1.0,
            Self::G => STANDARD_GRAVITY_M_PER_S2,
            Self::MilliG => STANDARD_GRAVITY_M_PER_S2 / 1000.0,
        }
    }
    /// Short label, as written in file headers.
    pub fn label(self) -> &'static str {
        match self {
            Self::MPerS2 => "m/s^2",
            Self::G => "g",
            Self::MilliG => "mg",
        }
    }
}

impl MagUnit {
    /// Factor that turns a value in this unit into µT (1 for [`MagUnit::Unscaled`]).
    pub fn to_ut(self) -> f64 {
        match self {
            Self::MicroTesla | Self::Unscaled => 1.0,
            Self::NanoTesla => 1e-3,
            Self::Gauss => 100.0,
            Self::MilliGauss => 0.1,
        }
    }
    /// Short label, as written in file headers.
    pub fn label(self) -> &'static str {
        match self {
            Self::MicroTesla => "uT",
            Self::NanoTesla => "nT",
            Self::Gauss => "gauss",
            Self::MilliGauss => "mG",
            Self::Unscaled => "unscaled counts",
        }
    }
}

impl TimeUnit {
    /// Factor that turns a value in this unit into seconds.
    pub fn to_secs(self) -> f64 {
        match self {
            Self::Secs => 1.0,
            Self::Millis => 1e-3,
            Self::Micros => 1e-6,
            Self::Nanos => 1e-9,
        }
    }
    /// Short label, as written in file headers.
    pub fn label(self) -> &'static str {
        match self {
            Self::Secs => "s",
            Self::Millis => "ms",
            Self::Micros => "us",
            Self::Nanos => "ns",
        }
    }
}

/// How a unit was determined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UnitSource {
    /// Stated in the file's header.
    Header,
    /// Given by the caller in [`super::ParseOptions`].
    Options,
    /// Fixed by the format's protocol (e.g. `MotionCal` `Raw:` counts).
    Protocol,
    /// Inferred from the magnitudes of the data: a guess, reported as a warning.
    Inferred,
    /// Not known at all (e.g. a headerless magnetometer dump): values kept unscaled.
    Unknown,
    /// There are no timestamps; times were synthesised from an assumed rate.
    Synthesised,
}

/// One sensor's (or the time column's) source unit and how it was determined.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UnitNote {
    /// The source unit as a short label (`deg/s`, `g`, `uT`, `us`, `unscaled counts`, …).
    pub source_unit: String,
    /// Factor applied to reach the SI unit of the sample field (rad/s, m/s², µT, s).
    pub scale_to_si: f64,
    /// How the unit was determined.
    pub determined_by: UnitSource,
    /// A human-readable note on the decision (the evidence for an inference).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl UnitNote {
    pub(crate) fn new(label: &str, scale_to_si: f64, determined_by: UnitSource) -> Self {
        Self {
            source_unit: label.to_owned(),
            scale_to_si,
            determined_by,
            note: None,
        }
    }
    pub(crate) fn with_note(mut self, note: String) -> Self {
        self.note = Some(note);
        self
    }
}

/// The source units of a recording, per sensor; `None` where the sensor is absent.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct UnitsReport {
    /// Time column (or synthesised times).
    pub time: Option<UnitNote>,
    /// Gyroscope.
    pub gyro: Option<UnitNote>,
    /// Accelerometer.
    pub accel: Option<UnitNote>,
    /// Magnetometer.
    pub mag: Option<UnitNote>,
}

/// Parse a unit written in a header (`deg/s`, `rad s^-1`, `m/s^2`, `g`, `uT`, `us`, …).
pub(crate) fn parse_unit(raw: &str) -> Option<AnyUnit> {
    let u: String = raw
        .trim()
        .to_ascii_lowercase()
        .chars()
        .filter(|c| !c.is_whitespace() && *c != '*' && *c != '·')
        .collect();
    let u = u.replace('²', "^2").replace(['µ', 'μ'], "u");
    Some(match u.as_str() {
        "rad/s" | "rads^-1" | "rad/sec" | "radps" | "rps" | "rad_s" => {
            AnyUnit::Gyro(GyroUnit::RadPerS)
        }
        "deg/s" | "°/s" | "dps" | "degs^-1" | "deg/sec" | "degps" | "degree/s" | "degrees/s"
        | "deg_s" => AnyUnit::Gyro(GyroUnit::DegPerS),
        "m/s^2" | "m/s2" | "ms^-2" | "m/s/s" | "mps2" | "m_s2" | "m/sec^2" => {
            AnyUnit::Accel(AccelUnit::MPerS2)
        }
        "g" | "gee" => AnyUnit::Accel(AccelUnit::G),
        "mg" | "millig" => AnyUnit::Accel(AccelUnit::MilliG),
        "ut" | "microtesla" => AnyUnit::Mag(MagUnit::MicroTesla),
        "nt" | "nanotesla" => AnyUnit::Mag(MagUnit::NanoTesla),
        "gauss" | "ga" => AnyUnit::Mag(MagUnit::Gauss),
        "mgauss" | "milligauss" | "mga" => AnyUnit::Mag(MagUnit::MilliGauss),
        "a.u." | "au" | "counts" | "count" | "lsb" | "raw" | "adc" => {
            AnyUnit::Mag(MagUnit::Unscaled)
        }
        "s" | "sec" | "secs" | "seconds" | "second" => AnyUnit::Time(TimeUnit::Secs),
        "ms" | "msec" | "millis" | "milliseconds" => AnyUnit::Time(TimeUnit::Millis),
        "us" | "usec" | "micros" | "microseconds" => AnyUnit::Time(TimeUnit::Micros),
        "ns" | "nsec" | "nanos" | "nanoseconds" => AnyUnit::Time(TimeUnit::Nanos),
        _ => return None,
    })
}

/// A unit of any kind, as parsed from a header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum AnyUnit {
    Gyro(GyroUnit),
    Accel(AccelUnit),
    Mag(MagUnit),
    Time(TimeUnit),
}

/// Median of a slice (reorders it). `None` when empty.
pub(crate) fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Quantile `q` in 0..=1 of a slice (reorders it). `None` when empty.
pub(crate) fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let k = ((values.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, m, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    Some(*m)
}

/// Infer the accelerometer unit from the median norm of the readings (at rest |a| = 1 g).
pub(crate) fn infer_accel(norms: &mut [f64]) -> (AccelUnit, String) {
    let Some(m) = median(norms) else {
        return (AccelUnit::MPerS2, "no readings; assumed m/s^2".to_owned());
    };
    let unit = if (0.3..3.0).contains(&m) {
        AccelUnit::G
    } else if (3.0..30.0).contains(&m) {
        AccelUnit::MPerS2
    } else if (300.0..3000.0).contains(&m) {
        AccelUnit::MilliG
    } else {
        AccelUnit::MPerS2
    };
    let note = match unit {
        AccelUnit::G => format!("median |a| = {m:.3}: close to 1, so g"),
        AccelUnit::MPerS2 if (3.0..30.0).contains(&m) => {
            format!("median |a| = {m:.3}: close to 9.81, so m/s^2")
        }
        AccelUnit::MilliG => {
            format!("median |a| = {m:.1}: close to 1000, so milli-g (could be raw counts)")
        }
        AccelUnit::MPerS2 => format!(
            "median |a| = {m:.3} fits neither g nor m/s^2 (raw counts?); assumed m/s^2, \
             pass explicit units"
        ),
    };
    (unit, note)
}

/// Infer the gyroscope unit from |ω|: hand-held motion rarely exceeds 10 rad/s (≈ 570 °/s),
/// so a 95th percentile above 10 means deg/s. Below that, readings of 0.05–1.5 while the
/// accelerometer shows the device at rest (`at_rest`: its direction stays within 3°) are the
/// bias and noise of a gyroscope in deg/s; a still device in rad/s reads below ~0.02.
pub(crate) fn infer_gyro(norms: &mut [f64], at_rest: Option<bool>) -> (GyroUnit, String) {
    let (Some(p95), Some(p50)) = (quantile(norms, 0.95), quantile(norms, 0.5)) else {
        return (GyroUnit::RadPerS, "no readings; assumed rad/s".to_owned());
    };
    if p95 > 10.0 {
        return (
            GyroUnit::DegPerS,
            format!("95th percentile |w| = {p95:.3}: too fast for rad/s, so deg/s"),
        );
    }
    match at_rest {
        Some(true) if p50 > 0.05 && p95 < 1.5 => (
            GyroUnit::DegPerS,
            format!(
                "median |w| = {p50:.4} while the accelerometer shows the device at rest: \
                 bias/noise of deg/s (ambiguous; pass explicit units)"
            ),
        ),
        Some(_) => (
            GyroUnit::RadPerS,
            format!("median |w| = {p50:.4}, 95th percentile {p95:.3}: rad/s"),
        ),
        None => (
            GyroUnit::RadPerS,
            format!(
                "median |w| = {p50:.4}, 95th percentile {p95:.3}: assumed rad/s (ambiguous \
                 without an accelerometer; pass explicit units)"
            ),
        ),
    }
}

/// Whether accelerometer readings keep one direction (within 3°): the device is at rest.
pub(crate) fn accel_at_rest(readings: &[nalgebra::Vector3<f64>]) -> Option<bool> {
    let units: Vec<nalgebra::Vector3<f64>> = readings
        .iter()
        .filter(|v| v.norm() > 0.0)
        .map(nalgebra::Matrix::normalize)
        .collect();
    if units.len() < 10 {
        return None;
    }
    let mean = units.iter().sum::<nalgebra::Vector3<f64>>() / units.len() as f64;
    if mean.norm() == 0.0 {
        return Some(false);
    }
    let mean = mean.normalize();
    let cos_limit = 3.0f64.to_radians().cos();
    Some(units.iter().all(|u| u.dot(&mean) >= cos_limit))
}

/// Infer the magnetometer unit from the median norm (the earth's field is 25–65 µT).
pub(crate) fn infer_mag(norms: &mut [f64]) -> (MagUnit, String) {
    let Some(m) = median(norms) else {
        return (MagUnit::Unscaled, "no readings".to_owned());
    };
    if (10.0..200.0).contains(&m) {
        (
            MagUnit::MicroTesla,
            format!("median |m| = {m:.2}: earth-field size in uT"),
        )
    } else if (0.1..2.0).contains(&m) {
        (
            MagUnit::Gauss,
            format!("median |m| = {m:.3}: earth-field size in gauss"),
        )
    } else if (10_000.0..200_000.0).contains(&m) {
        (
            MagUnit::NanoTesla,
            format!("median |m| = {m:.0}: earth-field size in nT"),
        )
    } else {
        (
            MagUnit::Unscaled,
            format!("median |m| = {m:.3} fits no field unit: kept unscaled (counts)"),
        )
    }
}

/// Infer a time column's unit from the median step of its raw values: below 0.5 seconds,
/// then milliseconds from 0.5, microseconds from 200, nanoseconds from 200 000.
pub(crate) fn infer_time(steps: &mut [f64]) -> (TimeUnit, String) {
    let Some(dt) = median(steps) else {
        return (
            TimeUnit::Secs,
            "fewer than two timestamps; assumed seconds".to_owned(),
        );
    };
    let unit = if dt < 0.5 {
        TimeUnit::Secs
    } else if dt < 200.0 {
        TimeUnit::Millis
    } else if dt < 200_000.0 {
        TimeUnit::Micros
    } else {
        TimeUnit::Nanos
    };
    (
        unit,
        format!(
            "median step {dt} gives {:.3} Hz in {}",
            1.0 / (dt * unit.to_secs()),
            unit.label()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_unit_follows_the_median_step_each_range_holding_its_lower_bound() {
        // A step of exactly 0.5 is half a millisecond (2 kHz), not half a second.
        for (step, unit) in [
            (0.01, TimeUnit::Secs),
            (0.499, TimeUnit::Secs),
            (0.5, TimeUnit::Millis),
            (10.0, TimeUnit::Millis),
            (200.0, TimeUnit::Micros),
            (5_000.0, TimeUnit::Micros),
            (200_000.0, TimeUnit::Nanos),
        ] {
            let mut steps = vec![step; 5];
            assert_eq!(infer_time(&mut steps).0, unit, "step {step}");
        }
        assert_eq!(infer_time(&mut []).0, TimeUnit::Secs);
    }
}
