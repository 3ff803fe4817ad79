//! What the Calibrate mode fits and what it found: the input points taken from the
//! recording (thinned to a bounded count), the options, the user's exclusions and the cached
//! results. Everything is recomputed only when its [`FitKey`] changes, never per frame.

use imulab_core::calibration::{
    CalibError, CalibrateOptions, CalibrationReport, FitModel, MagCalibration, ModelChoice,
    RobustOptions, calibrate,
};
use nalgebra::Vector3;

use super::exports::{self, ExportFormat};
use super::numbers::Figures;
use crate::loaded_recording::LoadedRecording;

/// At most this many readings go into a fit; longer recordings are thinned spatially (an even
/// share of every occupied cell of a 24³ grid over the cloud), so dense clusters where the
/// device rested do not outweigh sparse directions.
///
/// The bound is set by the robust refinement and the joint fit, whose cost grows with the
/// readings and which run on the UI thread (650 readings natively in a release build: 5.1 ms
/// and, in the joint fit's worst case of 50 iterations, 54.7 ms; BENCHMARKS.md "Magnetometer
/// calibration: accuracy and fit speed"), more in the browser: 3,000 readings keep one fit
/// within a few tenths of a second natively. `MotionCal` fits 650; more readings than this add
/// little accuracy (the noise averages as 1/√n) but would freeze the page for seconds.
pub const MAX_FIT_POINTS: usize = 3_000;

/// Grid cells per axis used by [`spatially_thin`].
const THIN_GRID_CELLS: usize = 24;

/// Bins of each residual histogram.
pub const HISTOGRAM_BINS: usize = 25;

/// The model the user asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModelSel {
    /// Automatic choice by the core ([`ModelChoice::Auto`]).
    #[default]
    Auto,
    /// A fixed model.
    Fixed(FitModel),
}

impl ModelSel {
    /// Every choice, in menu order.
    pub const ALL: [Self; 6] = [
        Self::Auto,
        Self::Fixed(FitModel::Four),
        Self::Fixed(FitModel::Seven),
        Self::Fixed(FitModel::Ten),
        Self::Fixed(FitModel::Ellipsoid),
        Self::Fixed(FitModel::Joint),
    ];

    /// Menu label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Fixed(m) => model_label(m),
        }
    }

    fn choice(self) -> ModelChoice {
        match self {
            Self::Auto => ModelChoice::Auto,
            Self::Fixed(m) => ModelChoice::Fixed(m),
        }
    }
}

/// A model's name for people.
pub fn model_label(model: FitModel) -> &'static str {
    match model {
        FitModel::Four => "4-element",
        FitModel::Seven => "7-element",
        FitModel::Ten => "10-element",
        FitModel::Ellipsoid => "ellipsoid (Li–Griffiths)",
        FitModel::Joint => "joint (mag + accel)",
    }
}

/// The user's fit options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Which model.
    pub model: ModelSel,
    /// Scale the soft iron so that `|m_cal|` equals [`Self::field_strength`].
    pub known_field: bool,
    /// The known field strength, in the readings' units (µT for scaled recordings, counts for
    /// raw dumps); `None` until the user gives one (the box then offers the fitted `B`, which
    /// makes sense in either unit).
    pub field_strength: Option<f64>,
    /// Robust (Huber) refinement after the algebraic fit.
    pub robust: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            model: ModelSel::Auto,
            known_field: false,
            field_strength: None,
            robust: true,
        }
    }
}

impl FitOptions {
    /// The core's options for these (the core's defaults otherwise).
    pub fn core(&self, units_are_ut: bool, model: ModelChoice) -> CalibrateOptions {
        CalibrateOptions {
            model,
            field_strength: self.field_strength.filter(|_| self.known_field),
            robust: self.robust.then(RobustOptions::default),
            units_are_ut,
            ..CalibrateOptions::default()
        }
    }
}

/// The readings a fit uses, taken from a loaded recording once.
pub struct FitInput {
    /// The recording's point-cloud generation they were taken from.
    pub generation: u64,
    /// Magnetometer readings in the recording.
    pub total_mag: usize,
    /// Sample index (into the recording) of each point.
    pub sample_indices: Vec<usize>,
    /// The magnetometer readings (µT, or counts when the recording's unit is unknown).
    pub mag: Vec<Vector3<f64>>,
    /// The accelerometer reading of the same samples (m/s²), when every one has one.
    pub accel: Option<Vec<Vector3<f64>>>,
    /// Whether the magnetometer is in µT (else unscaled counts).
    pub units_are_ut: bool,
}

impl FitInput {
    /// The points not excluded by the user: their indices into `mag`, the magnetometer readings
    /// and, if present, the accelerometer readings.
    #[expect(
        clippy::type_complexity,
        reason = "three parallel lists, named at the call site"
    )]
    pub fn kept(
        &self,
        excluded: &[bool],
    ) -> (Vec<usize>, Vec<Vector3<f64>>, Option<Vec<Vector3<f64>>>) {
        let kept: Vec<usize> = (0..self.mag.len())
            .filter(|&i| !excluded.get(i).copied().unwrap_or(false))
            .collect();
        let mag = kept
            .iter()
            .filter_map(|&i| self.mag.get(i))
            .copied()
            .collect();
        let accel = self
            .accel
            .as_ref()
            .map(|a| kept.iter().filter_map(|&i| a.get(i)).copied().collect());
        (kept, mag, accel)
    }

    /// The magnetometer samples of `recording` (paired with their accelerometer samples when all
    /// have one), thinned to [`MAX_FIT_POINTS`].
    pub fn from_recording(recording: &LoadedRecording) -> Self {
        Self::from_recording_with_limit(recording, MAX_FIT_POINTS)
    }

    /// [`Self::from_recording`] with another point limit (at least 1).
    pub fn from_recording_with_limit(loaded: &LoadedRecording, max_points: usize) -> Self {
        let samples = loaded.samples();
        let mut sample_indices = Vec::new();
        let mut mag = Vec::new();
        for (i, s) in samples.iter().enumerate() {
            if let Some(m) = s.mag_ut {
                sample_indices.push(i);
                mag.push(m);
            }
        }
        let total_mag = mag.len();
        if mag.len() > max_points.max(1) {
            let keep = spatially_thin(&mag, max_points.max(1));
            sample_indices = keep
                .iter()
                .filter_map(|&k| sample_indices.get(k).copied())
                .collect();
            mag = keep.iter().filter_map(|&k| mag.get(k).copied()).collect();
        }
        let accel: Option<Vec<Vector3<f64>>> = sample_indices
            .iter()
            .map(|&i| samples.get(i).and_then(|s| s.accel_m_per_s2))
            .collect();
        Self {
            generation: loaded.cloud.generation,
            total_mag,
            sample_indices,
            mag,
            accel: accel.filter(|a| !a.is_empty()),
            units_are_ut: loaded.recording.mag_is_scaled(),
        }
    }

    /// The unit label of the readings: `"µT"` or `"counts"`.
    pub fn unit(&self) -> &'static str {
        if self.units_are_ut { "µT" } else { "counts" }
    }

    /// Whether the recording was thinned.
    pub fn thinned(&self) -> bool {
        self.mag.len() < self.total_mag
    }
}

/// Indices (ascending) of at most `max_points` finite points of `points`, spread over space: the
/// bounding box is cut into a 24³ grid and every occupied cell keeps the same number of points
/// (or all it has), picked evenly through the recording.
pub fn spatially_thin(points: &[Vector3<f64>], max_points: usize) -> Vec<usize> {
    let finite: Vec<usize> = (0..points.len())
        .filter(|&i| {
            points
                .get(i)
                .is_some_and(|p| p.iter().all(|c| c.is_finite()))
        })
        .collect();
    if finite.len() <= max_points {
        return finite;
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in finite.iter().filter_map(|&i| points.get(i)) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let g = THIN_GRID_CELLS;
    let cell_of = |p: &Vector3<f64>| -> usize {
        let mut id = 0;
        for k in 0..3 {
            let span = hi[k] - lo[k];
            let f = if span > 0.0 {
                (p[k] - lo[k]) / span
            } else {
                0.0
            };
            let c = ((f * g as f64).floor().max(0.0) as usize).min(g - 1);
            id = id * g + c;
        }
        id
    };
    let mut cells: Vec<(usize, usize)> = finite
        .iter()
        .filter_map(|&i| points.get(i).map(|p| (cell_of(p), i)))
        .collect();
    cells.sort_unstable();
    // Runs of equal cells.
    let mut runs: Vec<(usize, usize)> = Vec::new(); // (start, len) in `cells`
    let mut start = 0;
    for k in 1..=cells.len() {
        let end = k == cells.len() || cells.get(k).map(|c| c.0) != cells.get(start).map(|c| c.0);
        if end {
            runs.push((start, k - start));
            start = k;
        }
    }
    let kept_with = |cap: usize| runs.iter().map(|r| r.1.min(cap)).sum::<usize>();
    let (mut lo_cap, mut hi_cap) = (1, runs.iter().map(|r| r.1).max().unwrap_or(1));
    while lo_cap < hi_cap {
        let mid = (lo_cap + hi_cap).div_ceil(2);
        if kept_with(mid) <= max_points {
            lo_cap = mid;
        } else {
            hi_cap = mid - 1;
        }
    }
    let cap = lo_cap;
    let mut keep = Vec::with_capacity(kept_with(cap));
    for &(start, len) in &runs {
        let take = len.min(cap);
        for j in 0..take {
            if let Some(&(_, i)) = cells.get(start + j * len / take) {
                keep.push(i);
            }
        }
    }
    keep.sort_unstable();
    if keep.len() > max_points {
        // More occupied cells than points allowed: an even stride over them.
        let n = keep.len();
        keep = (0..max_points)
            .filter_map(|j| keep.get(j * n / max_points).copied())
            .collect();
    }
    keep
}

/// What decides a fit's result: recompute when it changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitKey {
    /// The recording's point-cloud generation.
    pub generation: u64,
    /// The options.
    pub options: FitOptions,
    /// Bumped whenever the user's exclusions change.
    pub exclusion_generation: u64,
}

/// How a point took part in the fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointStatus {
    /// Used.
    Used,
    /// Dropped by the core (non-finite, gross outlier, or weighted below 0.5 by the robust
    /// refinement).
    Rejected,
    /// Excluded by the user.
    Excluded,
}

/// The main fit and what is derived from it.
pub struct MainFit {
    /// What it was computed for.
    pub key: FitKey,
    /// The core's report, or why it failed.
    pub result: Result<CalibrationReport, CalibError>,
    /// `|m_cal| − field_strength` of every input point (readings' units; NaN if not finite).
    pub residuals: Vec<f64>,
    /// Every input point's part in the fit.
    pub status: Vec<PointStatus>,
    /// RMS of the residuals of the used points (readings' units).
    pub rms: f64,
    /// Every figure of the fit, computed once here (`None` if it failed).
    pub figures: Option<Figures>,
    /// Every export format's bytes, or why the format cannot carry this calibration.
    pub exports: Vec<(ExportFormat, Result<Vec<u8>, String>)>,
}

impl FitKey {
    /// The key of a fit of `input` with `options`, after the user's exclusions numbered
    /// `exclusion_generation` (0: none yet).
    pub fn new(input: &FitInput, options: FitOptions, exclusion_generation: u64) -> Self {
        Self {
            generation: input.generation,
            options,
            exclusion_generation,
        }
    }
}

impl MainFit {
    /// The fit the Calibrate mode opens with: default options, no point excluded (what the
    /// demo plays calibrated by, so the two always agree).
    pub fn with_defaults(input: &FitInput) -> Self {
        Self::compute(input, &[], FitKey::new(input, FitOptions::default(), 0))
    }

    /// Run the fit on the input points not excluded by the user.
    pub fn compute(input: &FitInput, excluded: &[bool], key: FitKey) -> Self {
        let (kept, mag, accel) = input.kept(excluded);
        let opts = key
            .options
            .core(input.units_are_ut, key.options.model.choice());
        let result = calibrate(&mag, accel.as_deref(), &opts);
        let mut status: Vec<PointStatus> = (0..input.mag.len())
            .map(|i| {
                if excluded.get(i).copied().unwrap_or(false) {
                    PointStatus::Excluded
                } else {
                    PointStatus::Used
                }
            })
            .collect();
        let (residuals, rms) = match &result {
            Ok(report) => {
                for &r in &report.rejected {
                    if let Some(s) = kept.get(r).and_then(|&i| status.get_mut(i)) {
                        *s = PointStatus::Rejected;
                    }
                }
                let residuals = residuals_of(&report.calibration, &input.mag);
                let rms = rms_where(&residuals, |i| status.get(i) == Some(&PointStatus::Used));
                (residuals, rms)
            }
            Err(_) => (vec![f64::NAN; input.mag.len()], f64::NAN),
        };
        let exports = match &result {
            Ok(report) => ExportFormat::ALL
                .into_iter()
                .map(|f| (f, exports::export(report, f).map_err(|e| e.to_string())))
                .collect(),
            Err(_) => Vec::new(),
        };
        let excluded = excluded.iter().filter(|e| **e).count();
        let figures = result
            .as_ref()
            .ok()
            .map(|r| Figures::of(r, rms, input.mag.len(), excluded));
        Self {
            key,
            result,
            residuals,
            status,
            rms,
            figures,
            exports,
        }
    }

    /// The calibration, if the fit succeeded.
    pub fn calibration(&self) -> Option<&MagCalibration> {
        self.result.as_ref().ok().map(|r| &r.calibration)
    }

    /// The bytes of one export (empty if unavailable).
    pub fn export_bytes(&self, format: ExportFormat) -> &[u8] {
        self.exports
            .iter()
            .find(|(f, _)| *f == format)
            .and_then(|(_, b)| b.as_ref().ok())
            .map_or(&[][..], Vec::as_slice)
    }

    /// Why one export is unavailable (a value its format cannot carry), if it is.
    pub fn export_problem(&self, format: ExportFormat) -> Option<&str> {
        self.exports
            .iter()
            .find(|(f, _)| *f == format)
            .and_then(|(_, b)| b.as_ref().err())
            .map(String::as_str)
    }
}

/// `|m_cal| − field_strength` of each reading (NaN where not finite).
pub fn residuals_of(cal: &MagCalibration, mag: &[Vector3<f64>]) -> Vec<f64> {
    cal.residuals(mag)
}

/// RMS of the finite `values[i]` for which `take(i)` holds (NaN if none).
fn rms_where(values: &[f64], take: impl Fn(usize) -> bool) -> f64 {
    let (mut sum, mut n) = (0.0, 0_usize);
    for (i, v) in values.iter().enumerate() {
        if take(i) && v.is_finite() {
            sum += v * v;
            n += 1;
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

/// One model of the side-by-side comparison.
pub struct Candidate {
    /// The model.
    pub model: FitModel,
    /// Its summary or why it failed.
    pub result: Result<CandidateSummary, String>,
}

/// A model's fit in numbers.
pub struct CandidateSummary {
    /// The calibration.
    pub calibration: MagCalibration,
    /// Its figures (the main fit's own, for the main fit's model).
    pub figures: Figures,
    /// Counts of the used points' residuals in [`HISTOGRAM_BINS`] equal bins over
    /// `±range` (values beyond go to the end bins).
    pub histogram: [u32; HISTOGRAM_BINS],
    /// Half-width of the histogram, readings' units.
    pub range: f64,
}

/// The fits compared side by side, computed one per frame after the main fit.
pub struct Comparison {
    /// What they were computed for.
    pub key: FitKey,
    /// Done so far.
    pub done: Vec<Candidate>,
    /// Still to do.
    pub pending: Vec<FitModel>,
    /// Half-width of every histogram (4× the main fit's RMS), readings' units.
    pub range: f64,
    /// The main fit's own model, summarised from it.
    reused: Option<Candidate>,
}

impl Comparison {
    /// The models to compare for `input` (joint only with an accelerometer); the main fit's
    /// own model is taken from `main` instead of being fitted again.
    pub fn new(input: &FitInput, main: &MainFit) -> Self {
        let mut pending = vec![
            FitModel::Four,
            FitModel::Seven,
            FitModel::Ten,
            FitModel::Ellipsoid,
        ];
        if input.accel.is_some() {
            pending.push(FitModel::Joint);
        }
        pending.reverse(); // popped from the back
        let range = if main.rms.is_finite() && main.rms > 0.0 {
            4.0 * main.rms
        } else {
            1.0
        };
        let reused = main.figures.as_ref().and_then(|figures| {
            let report = main.result.as_ref().ok()?;
            let used = main
                .residuals
                .iter()
                .zip(&main.status)
                .filter(|(_, s)| **s == PointStatus::Used)
                .map(|(r, _)| *r);
            Some(Candidate {
                model: report.calibration.model,
                result: Ok(summarise(
                    report.calibration.clone(),
                    figures.clone(),
                    used,
                    range,
                )),
            })
        });
        Self {
            key: main.key,
            done: Vec::new(),
            pending,
            range,
            reused,
        }
    }

    /// Compute the next pending model; `false` when all are done.
    pub fn step(&mut self, input: &FitInput, excluded: &[bool]) -> bool {
        let Some(model) = self.pending.pop() else {
            return false;
        };
        if self.reused.as_ref().is_some_and(|c| c.model == model)
            && let Some(c) = self.reused.take()
        {
            self.done.push(c);
            return true;
        }
        let (_, mag, accel) = input.kept(excluded);
        let opts = self
            .key
            .options
            .core(input.units_are_ut, ModelChoice::Fixed(model));
        let range = self.range;
        let excluded_count = input.mag.len() - mag.len();
        let result = calibrate(&mag, accel.as_deref(), &opts)
            .map(|report| {
                let residuals = residuals_of(&report.calibration, &mag);
                let mut used = vec![true; mag.len()];
                for &r in &report.rejected {
                    if let Some(u) = used.get_mut(r) {
                        *u = false;
                    }
                }
                let rms = rms_where(&residuals, |i| used.get(i) == Some(&true));
                let figures = Figures::of(&report, rms, input.mag.len(), excluded_count);
                let used = residuals
                    .iter()
                    .zip(&used)
                    .filter(|(_, u)| **u)
                    .map(|(r, _)| *r);
                summarise(report.calibration, figures, used, range)
            })
            .map_err(|e| e.to_string());
        self.done.push(Candidate { model, result });
        true
    }
}

/// The histogram over `±range` of the residuals of the used points, with the fit's figures.
fn summarise(
    calibration: MagCalibration,
    figures: Figures,
    used_residuals: impl Iterator<Item = f64>,
    range: f64,
) -> CandidateSummary {
    let mut histogram = [0_u32; HISTOGRAM_BINS];
    for r in used_residuals.filter(|r| r.is_finite()) {
        let f = f64::midpoint(r / range, 1.0) * HISTOGRAM_BINS as f64;
        let bin = (f.floor().max(0.0) as usize).min(HISTOGRAM_BINS - 1);
        if let Some(h) = histogram.get_mut(bin) {
            *h += 1;
        }
    }
    CandidateSummary {
        calibration,
        figures,
        histogram,
        range,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_sparse_points_and_bounds_the_count() {
        // 10,000 points in one tight cluster, 200 spread on a sphere.
        let mut pts: Vec<Vector3<f64>> = (0..10_000)
            .map(|i| Vector3::new(50.0 + f64::from(i % 7) * 0.01, 0.0, 0.0))
            .collect();
        for i in 0..200 {
            let t = f64::from(i) * 0.7;
            let z = f64::from(i) / 100.0 - 1.0;
            let r = (1.0 - z * z).max(0.0).sqrt();
            pts.push(Vector3::new(r * t.cos(), r * t.sin(), z) * 50.0);
        }
        pts.push(Vector3::new(f64::NAN, 0.0, 0.0));
        let keep = spatially_thin(&pts, 1000);
        assert!(keep.len() <= 1000 && keep.len() > 150, "{}", keep.len());
        let sparse = keep
            .iter()
            .filter(|&&i| (10_000..10_200).contains(&i))
            .count();
        assert!(sparse > 150, "sparse points kept: {sparse}");
        assert!(!keep.contains(&10_200), "non-finite dropped");
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        assert!(spatially_thin(&pts, 1).len() <= 1);
        assert!(spatially_thin(&[], 5).is_empty());
    }
}
