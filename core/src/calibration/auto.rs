//! The calibration pipeline with automatic model choice.

use super::quality::{
    Coverage, FieldCheck, Inclination, check_field_strength_ut, coverage_of, inclination,
};
use super::refine::{RobustOptions, Uncertainty, fit_joint, refine};
use super::{
    CalibError, FitModel, MagCalibration, check_paired, fit_ellipsoid, fit_four, fit_seven, fit_ten,
};
use nalgebra::Vector3;
use std::borrow::Cow;
use std::fmt::Write as _;

/// Which model [`calibrate`] fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModelChoice {
    /// Choose from the number of readings, the coverage and the fit errors (see [`calibrate`]).
    #[default]
    Auto,
    /// This model.
    Fixed(FitModel),
}

/// Options of [`calibrate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrateOptions {
    /// The model. Default [`ModelChoice::Auto`].
    pub model: ModelChoice,
    /// Known field strength in raw units (Magneto's `Hm`, the CLI's `--field`): the soft iron
    /// is scaled so that `|m_cal| = field`. Default `None` (determinant-1 soft iron, `B`
    /// reported).
    pub field_strength: Option<f64>,
    /// Robust refinement after the algebraic fit; `None` keeps the algebraic fit (as NXP and
    /// Magneto do) and only computes its uncertainty. Default `Some(RobustOptions::default())`.
    pub robust: Option<RobustOptions>,
    /// Readings farther than this many times the median distance from the coordinate-wise
    /// median are dropped before fitting (gross outliers such as 1e30 or a magnet). Default 5.
    pub gross_outlier_factor: f64,
    /// The readings are in µT: check the field strength against 22–67 µT. Default `true`.
    pub units_are_ut: bool,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        Self {
            model: ModelChoice::Auto,
            field_strength: None,
            robust: Some(RobustOptions::default()),
            gross_outlier_factor: 5.0,
            units_are_ut: true,
        }
    }
}

/// What [`calibrate`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationReport {
    /// The calibration `m_cal = soft_iron · (m_raw − hard_iron)` (raw units).
    pub calibration: MagCalibration,
    /// Why this model was chosen (one sentence per decision).
    pub reason: String,
    /// Every algebraic fit tried, with its NXP fit error (percent) or why it failed.
    pub candidates: Vec<(FitModel, Result<f64, CalibError>)>,
    /// `MotionCal`'s coverage metrics of the calibrated readings used.
    pub coverage: Coverage,
    /// Parameter uncertainty (`None` if it could not be computed).
    pub uncertainty: Option<Uncertainty>,
    /// Inclination against the accelerometer (`None` without accelerometer).
    pub inclination: Option<Inclination>,
    /// Field strength plausibility (`None` unless the units are µT).
    pub field_check: Option<FieldCheck>,
    /// Indices (into the input) of the readings not used: non-finite, gross outliers, and those
    /// the robust refinement weighted below 0.5.
    pub rejected: Vec<usize>,
    /// Warnings for the user.
    pub warnings: Vec<String>,
}

/// NXP's minimum buffer counts for the 4-, 7- and 10-element fits (`MINMEASUREMENTS4CAL` …).
pub const NXP_MIN_COUNTS: [usize; 3] = [40, 100, 150];

/// Fewest readings for which [`calibrate`] chooses the joint fit automatically.
pub const JOINT_MIN_COUNT: usize = 40;

/// The automatic joint fit is rejected (magnetometer-only fallback) when its radial fit error
/// exceeds this multiple of the best algebraic fit error plus [`JOINT_FIT_ERROR_SLACK`].
pub const JOINT_FIT_ERROR_RATIO: f64 = 1.5;

/// Percentage points added to the allowance of [`JOINT_FIT_ERROR_RATIO`].
pub const JOINT_FIT_ERROR_SLACK: f64 = 0.5;

/// The upper median, by selection (linear time; the same value a sort would give).
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The whole calibration: clean the readings, fit, choose, refine, rescale, assess.
///
/// `accel`, if given, pairs one accelerometer reading (any units, specific force) with each
/// magnetometer reading. Automatic choice, in order:
/// 1. fewer than NXP's 40/100/150 readings rule out the 4/7/10-element fits (below 40, the
///    4-element fit is used with a warning);
/// 2. with an accelerometer and at least [`JOINT_MIN_COUNT`] readings, the joint fit (it is as
///    accurate as the magnetometer-only fits on full coverage and far more accurate on partial
///    coverage, see `RESULTS.md`), unless it fails or its radial fit error exceeds
///    [`JOINT_FIT_ERROR_RATIO`]× the best algebraic fit's + [`JOINT_FIT_ERROR_SLACK`] (disturbed
///    or misaligned accelerometer): then, with a warning, the magnetometer-only choice below;
/// 3. else the richest allowed model whose fit error is at least 10 % lower than the next
///    simpler one's, capped at 7 elements if the gaps exceed 35 % and at 4 if they exceed 60 %
///    (ellipsoid fits are unreliable on partial coverage); if the 10-element quadric is not an
///    ellipsoid, the ellipsoid-specific fit replaces it.
pub fn calibrate(
    mag: &[Vector3<f64>],
    accel: Option<&[Vector3<f64>]>,
    opts: &CalibrateOptions,
) -> Result<CalibrationReport, CalibError> {
    if let Some(a) = accel {
        check_paired(mag, a)?;
    }
    if let Some(f) = opts.field_strength
        && !(f.is_finite() && f > 0.0)
    {
        return Err(CalibError::InvalidOption {
            name: "field_strength",
            value: f,
            expected: "a finite value > 0",
        });
    }
    let mut warnings = Vec::new();
    let mut rejected = Vec::new();
    let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
    let mut idx: Vec<usize> = Vec::with_capacity(mag.len());
    for (i, m) in mag.iter().enumerate() {
        let ok = finite(m) && accel.is_none_or(|a| finite(&a[i]) && a[i].norm() > 0.0);
        if ok {
            idx.push(i);
        } else {
            rejected.push(i);
        }
    }
    if !rejected.is_empty() {
        warnings.push(format!(
            "{} readings with NaN or infinite values skipped",
            rejected.len()
        ));
    }
    // Gross outliers.
    if idx.len() >= 4 && opts.gross_outlier_factor.is_finite() && opts.gross_outlier_factor > 0.0 {
        // One scratch buffer for the four medians: on 100,000 readings every fresh buffer is
        // 800 kB of pages to fault in.
        let mut scratch: Vec<f64> = Vec::with_capacity(idx.len());
        let mut median_of = |values: &mut dyn Iterator<Item = f64>| {
            scratch.clear();
            scratch.extend(values);
            median(&mut scratch)
        };
        let med = Vector3::from_fn(|k, _| median_of(&mut idx.iter().map(|&i| mag[i][k])));
        let dist: Vec<f64> = idx.iter().map(|&i| (mag[i] - med).norm()).collect();
        let md = median_of(&mut dist.iter().copied());
        if md > 0.0 {
            let before = idx.len();
            let mut kept = Vec::with_capacity(before);
            for (k, &i) in idx.iter().enumerate() {
                if dist[k] > opts.gross_outlier_factor * md {
                    rejected.push(i);
                } else {
                    kept.push(i);
                }
            }
            idx = kept;
            if idx.len() < before {
                warnings.push(format!(
                    "{} gross outliers (more than {} times the median distance from the median) dropped",
                    before - idx.len(),
                    opts.gross_outlier_factor
                ));
            }
        }
    }
    // The readings kept; borrowed when every reading is (no copy of a long recording).
    let all_kept = idx.len() == mag.len();
    let pts: Cow<'_, [Vector3<f64>]> = if all_kept {
        Cow::Borrowed(mag)
    } else {
        Cow::Owned(idx.iter().map(|&i| mag[i]).collect())
    };
    let acc: Option<Cow<'_, [Vector3<f64>]>> = accel.map(|a| {
        if all_kept {
            Cow::Borrowed(a)
        } else {
            Cow::Owned(idx.iter().map(|&i| a[i]).collect())
        }
    });
    let n = pts.len();

    let four = fit_four(&pts);
    // A sphere fit failing means the readings are degenerate: report that error.
    let four_cal = match &four {
        Ok(c) => c.clone(),
        Err(e) => return Err(e.clone()),
    };
    let gaps = coverage_of(pts.iter().map(|p| four_cal.apply(p)), pts.len()).gaps_percent;
    let seven = fit_seven(&pts);
    let ten = fit_ten(&pts);
    let ellipsoid = fit_ellipsoid(&pts);
    let fe = |r: &Result<MagCalibration, CalibError>| {
        r.as_ref()
            .map(|c| c.fit_error_percent)
            .map_err(Clone::clone)
    };
    let candidates = vec![
        (FitModel::Four, fe(&four)),
        (FitModel::Seven, fe(&seven)),
        (FitModel::Ten, fe(&ten)),
        (FitModel::Ellipsoid, fe(&ellipsoid)),
    ];
    let mut reason = String::new();
    // The magnetometer-only automatic choice (also the fallback when the joint fit fails).
    let mag_only_choice = |reason: &mut String| -> FitModel {
        let mut cap = if n >= NXP_MIN_COUNTS[2] {
            FitModel::Ten
        } else if n >= NXP_MIN_COUNTS[1] {
            FitModel::Seven
        } else {
            FitModel::Four
        };
        if gaps > 60.0 {
            cap = FitModel::Four;
            let _ = write!(
                reason,
                " Sphere-fit gaps above 60 %: only the 4-element fit is trustworthy."
            );
        } else if gaps > 35.0 && cap == FitModel::Ten {
            cap = FitModel::Seven;
            let _ = write!(reason, " Sphere-fit gaps above 35 %: at most 7 elements.");
        }
        let e4 = four_cal.fit_error_percent;
        let mut choice = FitModel::Four;
        let mut best_e = e4;
        if cap != FitModel::Four
            && let Ok(c7) = &seven
            && c7.fit_error_percent < 0.9 * best_e
        {
            choice = FitModel::Seven;
            best_e = c7.fit_error_percent;
        }
        if cap == FitModel::Ten {
            let ten_like = match &ten {
                Ok(c) => Some((FitModel::Ten, c.fit_error_percent)),
                Err(_) => ellipsoid
                    .as_ref()
                    .ok()
                    .map(|c| (FitModel::Ellipsoid, c.fit_error_percent)),
            };
            if let Some((m, e)) = ten_like
                && e < 0.9 * best_e
            {
                if m == FitModel::Ellipsoid {
                    let _ = write!(
                        reason,
                        " The 10-element quadric is not an ellipsoid; the ellipsoid-specific fit replaces it."
                    );
                }
                choice = m;
                best_e = e;
            }
        }
        let _ = write!(
            reason,
            " Chose {} elements/model '{}' (algebraic fit error {best_e:.2} % before refinement; simpler models are kept unless a richer one lowers it by 10 % or more).",
            choice.parameter_count(),
            choice.as_str()
        );
        choice
    };
    let mut chosen: FitModel = match opts.model {
        ModelChoice::Fixed(m) => {
            let _ = write!(reason, "model {} requested.", m.as_str());
            m
        }
        ModelChoice::Auto => {
            let _ = write!(
                reason,
                "{n} readings (NXP needs 40/100/150 for 4/7/10 elements); before choosing, the 4-element sphere fit leaves {gaps:.1} % of the sphere as gaps (the chosen fit's own gaps are reported with it)."
            );
            if n < NXP_MIN_COUNTS[0] {
                warnings.push(format!(
                    "only {n} readings: NXP asks for at least 40 even for the 4-element fit"
                ));
            }
            if acc.is_some() && n >= JOINT_MIN_COUNT {
                let _ = write!(
                    reason,
                    " An accelerometer is present: the joint fit also uses the constant angle between gravity and the field (the inclination), which pins the calibration down where coverage is partial and is at least as accurate on full coverage."
                );
                FitModel::Joint
            } else {
                mag_only_choice(&mut reason)
            }
        }
    };
    let robust_opts = opts.robust.unwrap_or(RobustOptions {
        loss: super::RobustLoss::None,
        max_iterations: 0,
        inclination_weight: 1.0,
    });
    let mut joint_result = None;
    if chosen == FitModel::Joint {
        let Some(a) = acc.as_deref() else {
            return Err(CalibError::InvalidOption {
                name: "model",
                value: f64::NAN,
                expected: "the joint model needs accelerometer readings",
            });
        };
        let mut o = opts.robust.unwrap_or(RobustOptions {
            loss: super::RobustLoss::None,
            ..RobustOptions::default()
        });
        o.max_iterations = o.max_iterations.max(20);
        let best_algebraic = candidates
            .iter()
            .filter_map(|(_, r)| r.as_ref().ok().copied())
            .fold(f64::INFINITY, f64::min);
        match fit_joint(&pts, a, &o) {
            // The accelerometer must agree with the magnetometer: a joint fit whose radial fit
            // error is far above the magnetometer-only fits' means disturbed or misaligned
            // accelerometer readings.
            Ok(j)
                if opts.model != ModelChoice::Auto
                    || j.calibration.fit_error_percent
                        <= JOINT_FIT_ERROR_RATIO * best_algebraic + JOINT_FIT_ERROR_SLACK =>
            {
                joint_result = Some((j.calibration, Some(j.uncertainty), j.weights));
            }
            Ok(j) => {
                warnings.push(format!(
                    "the joint fit disagrees with the magnetometer (fit error {:.2} % vs {best_algebraic:.2} %): accelerometer disturbed or misaligned? magnetometer-only fit used",
                    j.calibration.fit_error_percent
                ));
                let _ = write!(
                    reason,
                    " The joint fit's radial error was too high; falling back to the magnetometer alone."
                );
                chosen = mag_only_choice(&mut reason);
            }
            Err(e) if opts.model == ModelChoice::Auto => {
                warnings.push(format!(
                    "the joint fit failed ({e}); magnetometer-only fit used"
                ));
                let _ = write!(
                    reason,
                    " The joint fit failed; falling back to the magnetometer alone."
                );
                chosen = mag_only_choice(&mut reason);
            }
            Err(e) => return Err(e),
        }
    }
    let (mut cal, uncertainty, weights) = if let Some(j) = joint_result {
        j
    } else {
        let initial = match chosen {
            FitModel::Four => four.clone(),
            FitModel::Seven => seven.clone(),
            FitModel::Ten => ten.clone(),
            _ => ellipsoid.clone(),
        }?;
        match refine(&pts, &initial, &robust_opts) {
            Ok(r) => {
                let mut c = r.calibration;
                if opts.robust.is_none() {
                    c = initial;
                } else {
                    c.model = chosen;
                }
                (c, Some(r.uncertainty), r.weights)
            }
            Err(e) => {
                warnings.push(format!(
                    "refinement failed ({e}); the algebraic fit is kept"
                ));
                (initial, None, vec![1.0; n])
            }
        }
    };
    for (k, w) in weights.iter().enumerate() {
        if *w < 0.5 {
            rejected.push(idx[k]);
        }
    }
    rejected.sort_unstable();
    rejected.dedup();
    if let Some(f) = opts.field_strength {
        cal = cal.with_field_strength(f)?;
    }
    let used = pts
        .iter()
        .zip(&weights)
        .filter(|(_, w)| **w >= 0.5)
        .map(|(p, _)| cal.apply(p));
    let cov = coverage_of(used, pts.len());
    let incl = acc.as_deref().and_then(|a| inclination(&cal, &pts, a).ok());
    let field_check = opts
        .units_are_ut
        .then(|| check_field_strength_ut(cal.raw_field_strength));
    match field_check {
        Some(FieldCheck::TooWeak) => warnings.push(format!(
            "field strength {:.1} µT is below the 22 µT found anywhere on Earth: wrong units or shielding?",
            cal.raw_field_strength
        )),
        Some(FieldCheck::TooStrong) => warnings.push(format!(
            "field strength {:.1} µT is above the 67 µT found anywhere on Earth: wrong units or nearby iron/magnets?",
            cal.raw_field_strength
        )),
        _ => {}
    }
    if cov.gaps_percent > 15.0 {
        warnings.push(format!(
            "coverage gaps {:.1} % (MotionCal wants < 15 %): rotate through the missing orientations",
            cov.gaps_percent
        ));
    }
    Ok(CalibrationReport {
        calibration: cal,
        reason,
        candidates,
        coverage: cov,
        uncertainty,
        inclination: incl,
        field_check,
        rejected,
        warnings,
    })
}
