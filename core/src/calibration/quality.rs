//! Calibration quality: PJRC `MotionCal`'s coverage metrics, field strength plausibility and the
//! inclination.
//!
//! The coverage metrics follow PJRC `MotionCal` `quality.c` (github.com/PaulStoffregen/MotionCal,
//! functions `sphere_region`, `quality_surface_gap_error`, `quality_magnitude_variance_error`,
//! `quality_wobble_error`), computed, as there, on the *calibrated* readings; the Send Cal
//! thresholds are those of its `gui.cpp` (`MyFrame::OnTimer`).

use super::{CalibError, MagCalibration, check_paired};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Which of `MotionCal`'s 100 equal-area regions a direction falls in (0–99): region 0 is the cap
/// above 78.52° latitude (`z` up), 1–15 the northern temperate zone (42.84°–78.52°, 15 sectors
/// of longitude), 16–49 the northern tropic zone (34 sectors), 50–83 the southern tropic zone,
/// 84–98 the southern temperate zone and 99 the southern cap. Longitude is
/// `atan2(y, x) + π`. Units do not matter (only the direction is used); the zero vector goes to
/// region 0 and non-finite input wherever the comparisons send NaN, without panicking.
///
/// `MotionCal` compares the latitude `π/2 − atan2(√(x² + y²), z)` with 1.37046 and 0.74776 rad;
/// the same zones are `z/|v|` against the sines of those latitudes (0.98 and 0.68, the
/// equal-area boundaries), which costs a square root instead of a second `atan2`. The two
/// forms differ only for a direction within rounding of a zone boundary.
pub fn sphere_region(v: &Vector3<f64>) -> usize {
    /// sin(1.37046 rad), the polar caps' boundary.
    const SIN_CAP: f64 = 0.979_999_704_592_766_4;
    /// sin(0.74776 rad), the boundary between the temperate and tropic zones.
    const SIN_TEMPERATE: f64 = 0.679_998_068_233_077_3;
    let mut norm = v.norm();
    let rescaled;
    let v = if norm > 1e-150 && norm < 1e150 {
        v
    } else {
        // Squares that overflow or underflow: the direction of the vector over its largest
        // component.
        let largest = v.amax();
        if largest == 0.0 {
            return 0;
        }
        rescaled = v / largest;
        norm = rescaled.norm();
        &rescaled
    };
    // z/|v| against the sines, multiplied out: z against |v|·sin.
    let (cap, temperate) = (SIN_CAP * norm, SIN_TEMPERATE * norm);
    let sector = |count: f64, max: usize| -> usize {
        let longitude = v.y.atan2(v.x) + PI;
        let r = (longitude * (count / (2.0 * PI))).floor();
        if r.is_nan() || r < 0.0 {
            0
        } else {
            (r as usize).min(max)
        }
    };
    if v.z > cap {
        0
    } else if v.z < -cap {
        99
    } else if !(-temperate..=temperate).contains(&v.z) {
        let r = sector(15.0, 14);
        if v.z > 0.0 { r + 1 } else { r + 84 }
    } else {
        let r = sector(34.0, 33);
        if v.z >= 0.0 { r + 16 } else { r + 50 }
    }
}

/// `MotionCal`'s "ideal" unit vector of each region (`quality_reset`), reproduced including its
/// quirk: regions 84–98 use longitude index `i − 1` instead of `i − 84` (so their ideal points
/// are rotated by 8 of 15 sectors; the wobble of a full sphere is unaffected).
fn sphere_ideal(i: usize) -> Vector3<f64> {
    let ring = |idx: f64, count: f64, lat: f64| {
        let lon = (idx + 0.5) * (2.0 * PI / count);
        Vector3::new(-lon.cos() * lat.cos(), -lon.sin() * lat.cos(), lat.sin())
    };
    match i {
        0 => Vector3::z(),
        1..=15 => ring((i - 1) as f64, 15.0, 1.059_11),
        16..=49 => ring((i - 16) as f64, 34.0, 0.373_88),
        50..=83 => ring((i - 50) as f64, 34.0, -0.373_88),
        84..=98 => ring((i - 1) as f64, 15.0, -1.059_11),
        _ => -Vector3::z(),
    }
}

/// `MotionCal`'s coverage metrics of calibrated readings (all percentages; 0 is perfect).
#[derive(Clone, Debug, PartialEq)]
pub struct Coverage {
    /// Gaps: sum over the 100 regions of 1 (empty), 0.2 (one reading), 0.01 (two readings);
    /// percent of the sphere missing.
    pub gaps_percent: f64,
    /// Variance: standard deviation of `|m_cal|` over its mean, percent.
    pub variance_percent: f64,
    /// Wobble: length of the mean offset between each non-empty region's centroid and its ideal
    /// point on the sphere of the mean radius, over that radius, percent (100 if no readings).
    pub wobble_percent: f64,
    /// Readings in each of the 100 regions (see [`sphere_region`]).
    pub region_counts: [u32; 100],
    /// Number of readings used.
    pub count: usize,
}

/// `MotionCal`'s Send Cal thresholds (`gui.cpp`): all four metrics must be below these (percent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SendCalThresholds {
    /// Gaps, percent.
    pub gaps_percent: f64,
    /// Variance, percent.
    pub variance_percent: f64,
    /// Wobble, percent.
    pub wobble_percent: f64,
    /// NXP fit error, percent.
    pub fit_error_percent: f64,
}

/// Send Cal becomes available when gaps < 15, variance < 4.5, wobble < 4 and fit error < 5 %.
pub const SEND_CAL_ENABLE: SendCalThresholds = SendCalThresholds {
    gaps_percent: 15.0,
    variance_percent: 4.5,
    wobble_percent: 4.0,
    fit_error_percent: 5.0,
};

/// Send Cal is withdrawn again only when gaps > 20, variance > 5, wobble > 5 *and* fit error >
/// 6 % (`MotionCal`'s hysteresis).
pub const SEND_CAL_DISABLE: SendCalThresholds = SendCalThresholds {
    gaps_percent: 20.0,
    variance_percent: 5.0,
    wobble_percent: 5.0,
    fit_error_percent: 6.0,
};

impl Coverage {
    /// Whether `MotionCal` would enable Send Cal for these metrics and an NXP fit error (percent).
    pub fn send_cal_ready(&self, fit_error_percent: f64) -> bool {
        self.gaps_percent < SEND_CAL_ENABLE.gaps_percent
            && self.variance_percent < SEND_CAL_ENABLE.variance_percent
            && self.wobble_percent < SEND_CAL_ENABLE.wobble_percent
            && fit_error_percent < SEND_CAL_ENABLE.fit_error_percent
    }

    /// `MotionCal`'s hysteresis: the new Send Cal state given the previous one.
    pub fn send_cal_state(&self, fit_error_percent: f64, previously_enabled: bool) -> bool {
        if self.send_cal_ready(fit_error_percent) {
            true
        } else if self.gaps_percent > SEND_CAL_DISABLE.gaps_percent
            && self.variance_percent > SEND_CAL_DISABLE.variance_percent
            && self.wobble_percent > SEND_CAL_DISABLE.wobble_percent
            && fit_error_percent > SEND_CAL_DISABLE.fit_error_percent
        {
            false
        } else {
            previously_enabled
        }
    }
}

/// Coverage metrics of *calibrated* readings `m_cal` (any units; non-finite readings skipped).
pub fn coverage(calibrated: &[Vector3<f64>]) -> Coverage {
    coverage_of(calibrated.iter().copied(), calibrated.len())
}

/// [`coverage`] of readings calibrated as they are read, so that no buffer of them is made
/// (`capacity`: how many there are at most).
pub(crate) fn coverage_of(
    calibrated: impl Iterator<Item = Vector3<f64>>,
    capacity: usize,
) -> Coverage {
    let mut counts = [0_u32; 100];
    let mut sums = [Vector3::<f64>::zeros(); 100];
    let mut mags = Vec::with_capacity(capacity);
    for v in calibrated.filter(|v| v.iter().all(|c| c.is_finite())) {
        let r = sphere_region(&v);
        counts[r] += 1;
        sums[r] += v;
        mags.push(v.norm());
    }
    let gaps: f64 = counts
        .iter()
        .map(|&c| match c {
            0 => 1.0,
            1 => 0.2,
            2 => 0.01,
            _ => 0.0,
        })
        .sum();
    let n = mags.len();
    let (variance, wobble) = if n == 0 {
        (100.0, 100.0)
    } else {
        let mean = mags.iter().sum::<f64>() / n as f64;
        let var = mags.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / n as f64;
        let variance = if mean > 0.0 {
            var.sqrt() / mean * 100.0
        } else {
            100.0
        };
        let mut off = Vector3::zeros();
        let mut used = 0;
        for i in 0..100 {
            if counts[i] > 0 {
                off += sums[i] / f64::from(counts[i]) - sphere_ideal(i) * mean;
                used += 1;
            }
        }
        let wobble = if used == 0 || mean.is_nan() || mean <= 0.0 {
            100.0
        } else {
            (off / f64::from(used)).norm() / mean * 100.0
        };
        (variance, wobble)
    };
    Coverage {
        gaps_percent: gaps,
        variance_percent: variance,
        wobble_percent: wobble,
        region_counts: counts,
        count: n,
    }
}

/// Plausibility of a field strength in µT against the range found on Earth's surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldCheck {
    /// Within 22–67 µT.
    Plausible,
    /// Below 22 µT: wrong units (gauss? counts with a small scale?) or a shielded place.
    TooWeak,
    /// Above 67 µT: wrong units (counts, milligauss) or nearby magnets/iron.
    TooStrong,
    /// NaN or infinite.
    Invalid,
}

/// The weakest field on Earth's surface, µT (South Atlantic anomaly, about 22 µT).
pub const EARTH_FIELD_MIN_UT: f64 = 22.0;
/// The strongest field on Earth's surface, µT (near the south magnetic pole, about 67 µT).
pub const EARTH_FIELD_MAX_UT: f64 = 67.0;

/// Checks a field strength in µT against the 22–67 µT range of Earth's surface field.
pub fn check_field_strength_ut(field_ut: f64) -> FieldCheck {
    if !field_ut.is_finite() {
        FieldCheck::Invalid
    } else if field_ut < EARTH_FIELD_MIN_UT {
        FieldCheck::TooWeak
    } else if field_ut > EARTH_FIELD_MAX_UT {
        FieldCheck::TooStrong
    } else {
        FieldCheck::Plausible
    }
}

/// The field's inclination seen through a calibration and the accelerometer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inclination {
    /// Mean inclination (dip below the horizontal, positive down), radians.
    pub mean_rad: f64,
    /// Standard deviation over the readings, radians (small when the calibration is right: the
    /// angle between gravity and the earth field does not depend on the orientation).
    pub std_rad: f64,
    /// Readings used.
    pub count: usize,
}

/// Inclination of the calibrated field against gravity: for each pair,
/// `asin(d̂ · m̂_cal)` with `d̂ = −accel/|accel|` (the accelerometer reads +1 g up at rest) and
/// `m_cal = soft_iron · (m_raw − hard_iron)`. Pairs with non-finite or zero vectors are skipped.
pub fn inclination(
    cal: &MagCalibration,
    mag: &[Vector3<f64>],
    accel: &[Vector3<f64>],
) -> Result<Inclination, CalibError> {
    check_paired(mag, accel)?;
    let mut angles = Vec::with_capacity(mag.len());
    for (m, a) in mag.iter().zip(accel) {
        let u = cal.apply(m);
        let (nu, na) = (u.norm(), a.norm());
        if nu > 0.0 && na > 0.0 && nu.is_finite() && na.is_finite() {
            angles.push((-a.dot(&u) / (na * nu)).clamp(-1.0, 1.0).asin());
        }
    }
    if angles.is_empty() {
        return Err(CalibError::TooFewPoints {
            model: "inclination",
            needed: 1,
            got: 0,
        });
    }
    let n = angles.len() as f64;
    let mean = angles.iter().sum::<f64>() / n;
    let std = (angles.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    Ok(Inclination {
        mean_rad: mean,
        std_rad: std,
        count: angles.len(),
    })
}
