//! Magnetometer (and accelerometer) calibration: ellipsoid fits, robust refinement, quality
//! metrics and a joint magnetometer + accelerometer fit for partial coverage.
//!
//! ## The model
//!
//! Every calibration in this module uses one equation:
//!
//! ```text
//! m_cal = soft_iron · (m_raw − hard_iron)
//! ```
//!
//! `m_raw` is the sensor's reading, `hard_iron` an offset in the same units as `m_raw` (µT, or
//! raw counts if the input is counts), `soft_iron` a dimensionless symmetric positive-definite
//! 3×3 matrix, and `m_cal` the calibrated field, whose length is `field_strength` for every
//! orientation. Inputs are never converted: the numbers come out in the units that went in.
//!
//! ## Fits
//!
//! - [`fit_four`], [`fit_seven`], [`fit_ten`]: NXP's 4-, 7- and 10-element fits (NXP sensor
//!   fusion `magnetic.c`, application notes AN4246/AN5019; also in PJRC `MotionCal` `magcal.c`):
//!   hard iron + field strength `B`; hard iron + diagonal soft iron; hard iron + full symmetric
//!   soft iron. The soft iron is normalised to determinant 1 and `B` is reported, as NXP does.
//! - [`fit_ellipsoid`]: the ellipsoid-specific least-squares fit of Li & Griffiths (2004), as
//!   Magneto (sailboatinstruments.blogspot.com) uses it, with Magneto's conventions.
//! - [`refine()`]: iteratively reweighted Levenberg–Marquardt on the radial residual
//!   `|m_cal|/B − 1` with Huber or Tukey weights (disturbed samples are down-weighted), and the
//!   parameter covariance from the Jacobian.
//! - [`fit_joint`]: magnetometer + accelerometer fit that also asks the angle between gravity and
//!   the calibrated field to be constant (the inclination); it stays accurate when the board was
//!   only tilted a little.
//! - [`calibrate`]: the whole pipeline with automatic model choice and the reason for it.
//!
//! ## Live
//!
//! [`LiveBuffer`]: a spatially diverse buffer fed reading by reading, refitting cheaply with
//! NXP-style acceptance and ageing.
//!
//! ## Quality
//!
//! [`Coverage`] (PJRC `MotionCal`'s gaps, variance and wobble over 100 equal-area regions and its
//! Send Cal thresholds), the NXP fit error (stored in [`MagCalibration::fit_error_percent`]),
//! [`Uncertainty`], [`inclination`] and [`check_field_strength_ut`].
//!
//! ## Exports
//!
//! [`export`]: JSON, C header, `MotionCal` packet, x-io Fusion, MATLAB `magcal`, Magneto, each
//! with its equation, and [`export::import`] to read them back; [`packet`]: `MotionCal`'s
//! 68-byte calibration packet and the device's `Cal1:`/`Cal2:` echo.
//!
//! Measured accuracy (against Magneto and synthetic truth) and speed: `RESULTS.md` next to
//! this file.
//!
//! No function here panics on any input: NaN, infinities, huge values, duplicates, coplanar,
//! collinear or too few points give a [`CalibError`].

mod algebraic;
mod auto;
pub mod export;
pub mod imu;
mod inertial;
mod live;
pub mod packet;
mod quality;
mod refine;

pub use algebraic::{fit_ellipsoid, fit_four, fit_seven, fit_ten, reject_raw_norm_outliers};
pub use auto::{
    CalibrateOptions, CalibrationReport, JOINT_FIT_ERROR_RATIO, JOINT_FIT_ERROR_SLACK,
    JOINT_MIN_COUNT, ModelChoice, NXP_MIN_COUNTS, calibrate,
};
pub use inertial::{AccelCalibration, GyroBias, calibrate_accel, gyro_bias_at_rest};
pub use live::{LiveBuffer, LiveOptions};
pub use quality::{
    Coverage, EARTH_FIELD_MAX_UT, EARTH_FIELD_MIN_UT, FieldCheck, Inclination, SEND_CAL_DISABLE,
    SEND_CAL_ENABLE, SendCalThresholds, check_field_strength_ut, coverage, inclination,
    sphere_region,
};
pub use refine::{JointFit, RobustFit, RobustLoss, RobustOptions, Uncertainty, fit_joint, refine};

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// Which fit produced a [`MagCalibration`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FitModel {
    /// NXP 4-element: hard iron and field strength; `soft_iron` is the identity.
    Four,
    /// NXP 7-element: hard iron and a diagonal soft iron (determinant 1).
    Seven,
    /// NXP 10-element: hard iron and a full symmetric soft iron (determinant 1).
    Ten,
    /// Li & Griffiths (2004) ellipsoid-specific fit, as in Magneto.
    Ellipsoid,
    /// Full symmetric soft iron fitted jointly with the accelerometer (constant inclination).
    Joint,
}

impl FitModel {
    /// The short name used in the CLI and JSON: `"4"`, `"7"`, `"10"`, `"ellipsoid"`, `"joint"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Four => "4",
            Self::Seven => "7",
            Self::Ten => "10",
            Self::Ellipsoid => "ellipsoid",
            Self::Joint => "joint",
        }
    }

    /// Number of free parameters of the model (hard iron + soft iron + field strength).
    pub fn parameter_count(self) -> usize {
        match self {
            Self::Four => 4,
            Self::Seven => 7,
            Self::Ten | Self::Ellipsoid => 10,
            Self::Joint => 11,
        }
    }
}

/// A magnetometer calibration, `m_cal = soft_iron · (m_raw − hard_iron)`.
///
/// Units: `hard_iron`, `field_strength` and `raw_field_strength` are in the units of the raw
/// readings (µT for [`crate::formats::ImuSample::mag_ut`], counts for a raw dump); `soft_iron`
/// is dimensionless.
#[derive(Clone, Debug, PartialEq)]
pub struct MagCalibration {
    /// The fit that produced it.
    pub model: FitModel,
    /// Hard-iron offset, subtracted from the raw reading (raw units).
    pub hard_iron: Vector3<f64>,
    /// Symmetric positive-definite soft-iron matrix (dimensionless). Determinant 1 (NXP's
    /// normalisation) unless a known field strength was asked for, in which case it is scaled so
    /// that `|m_cal| = field_strength`.
    pub soft_iron: Matrix3<f64>,
    /// The length of `m_cal` for a perfect reading (raw units): the known field if one was
    /// given, else the fitted field strength `B` (then equal to `raw_field_strength`).
    pub field_strength: f64,
    /// The fitted field strength `B` with the determinant-1 soft iron (raw units), whatever
    /// `field_strength` says.
    pub raw_field_strength: f64,
    /// NXP fit error, percent: `100·√(E/M) / (2·B²)` with `E` the algebraic residual sum of
    /// squares of the fit and `M` the number of points (see `algebraic.rs`); for refined fits the
    /// equivalent `100·rms(|m_cal|² − B²)/(2·B²)` over the points used.
    pub fit_error_percent: f64,
    /// Number of points that went into the fit.
    pub samples_used: usize,
}

impl MagCalibration {
    /// The identity calibration (no hard or soft iron) for a field strength in raw units.
    pub fn identity(field_strength: f64) -> Self {
        Self {
            model: FitModel::Four,
            hard_iron: Vector3::zeros(),
            soft_iron: Matrix3::identity(),
            field_strength,
            raw_field_strength: field_strength,
            fit_error_percent: 0.0,
            samples_used: 0,
        }
    }

    /// Applies the calibration: `soft_iron · (m_raw − hard_iron)`, in the units of `m_raw`
    /// scaled as `field_strength` says.
    pub fn apply(&self, m_raw: &Vector3<f64>) -> Vector3<f64> {
        self.soft_iron * (m_raw - self.hard_iron)
    }

    /// Applies the calibration to many readings.
    pub fn apply_all(&self, m_raw: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        m_raw.iter().map(|m| self.apply(m)).collect()
    }

    /// Returns the calibration rescaled so that `|m_cal| = field` (Magneto's `Hm`, the
    /// CLI's `--field`): `soft_iron ← soft_iron · field / raw_field_strength`.
    pub fn with_field_strength(&self, field: f64) -> Result<Self, CalibError> {
        if !(field.is_finite() && field > 0.0) {
            return Err(CalibError::InvalidOption {
                name: "field_strength",
                value: field,
                expected: "a finite value > 0",
            });
        }
        let det = self.soft_iron.determinant();
        let scale_now = det.cbrt();
        if !(scale_now.is_finite()
            && scale_now > 0.0
            && self.raw_field_strength.is_finite()
            && self.raw_field_strength > 0.0)
        {
            return Err(CalibError::Numerical {
                stage: "soft-iron determinant",
            });
        }
        let mut out = self.clone();
        // Back to determinant 1, then to |m_cal| = field.
        out.soft_iron = self.soft_iron / scale_now * (field / self.raw_field_strength);
        out.field_strength = field;
        // A field so far from the fitted one that the scaled soft iron under- or overflows
        // (found by fuzzing: 5e-324 gave an all-zero soft iron).
        let largest = out.soft_iron.amax();
        if !(largest.is_finite() && largest >= f64::MIN_POSITIVE) {
            return Err(CalibError::InvalidOption {
                name: "field_strength",
                value: field,
                expected: "a value whose ratio to the fitted field strength is within f64's range",
            });
        }
        Ok(out)
    }

    /// Radial residuals `|m_cal| − field_strength` of each reading (raw units scaled as
    /// `field_strength`).
    pub fn residuals(&self, m_raw: &[Vector3<f64>]) -> Vec<f64> {
        m_raw
            .iter()
            .map(|m| self.apply(m).norm() - self.field_strength)
            .collect()
    }
}

/// Why a calibration could not be computed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum CalibError {
    /// Fewer usable points than the fit needs.
    #[error("the {model} fit needs at least {needed} usable points, got {got}")]
    TooFewPoints {
        /// The fit's name.
        model: &'static str,
        /// Points it needs.
        needed: usize,
        /// Points given (after removing unusable ones, where that applies).
        got: usize,
    },
    /// A reading is NaN or infinite (the low-level fits refuse them; [`calibrate`] skips them).
    #[error("reading {index} is not finite")]
    NonFinite {
        /// Index of the first non-finite reading.
        index: usize,
    },
    /// The points do not span three dimensions, or barely move.
    #[error(
        "degenerate readings: {shape} (spread ratios {ratio_mid:.2e}, {ratio_min:.2e}); {hint}"
    )]
    Degenerate {
        /// `"one cluster"`, `"a line"`, `"a plane"` or `"no shell"`.
        shape: &'static str,
        /// Middle / largest standard deviation of the cloud along its principal axes.
        ratio_mid: f64,
        /// Smallest / largest standard deviation along the principal axes.
        ratio_min: f64,
        /// What to do about it.
        hint: &'static str,
    },
    /// The fitted quadric is not an ellipsoid (the readings do not lie on one).
    #[error("the {model} fit is not an ellipsoid: {detail}")]
    NotEllipsoid {
        /// The fit's name.
        model: &'static str,
        /// What went wrong.
        detail: &'static str,
    },
    /// A linear-algebra step failed (singular or non-convergent).
    #[error("numerical failure in {stage}")]
    Numerical {
        /// The step.
        stage: &'static str,
    },
    /// An option is out of range.
    #[error("option `{name}` = {value} is invalid: expected {expected}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// The given value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// Paired sequences have different lengths.
    #[error("{what}: {left} and {right} elements")]
    LengthMismatch {
        /// Which sequences.
        what: &'static str,
        /// Length of the first.
        left: usize,
        /// Length of the second.
        right: usize,
    },
}

/// [`CalibError::LengthMismatch`] unless every magnetometer reading has its accelerometer
/// reading (the fits that use both pair them by index).
fn check_paired(mag: &[Vector3<f64>], accel: &[Vector3<f64>]) -> Result<(), CalibError> {
    if mag.len() == accel.len() {
        Ok(())
    } else {
        Err(CalibError::LengthMismatch {
            what: "magnetometer and accelerometer readings",
            left: mag.len(),
            right: accel.len(),
        })
    }
}
