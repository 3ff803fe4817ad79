//! Orientation of a whole recording, computed progressively so a large file never blocks a frame,
//! and the filters behind it: up to [`MAX_FILTERS`] filters of core's registry
//! ([`imulab_core::filter::FILTERS`], built by name with
//! [`imulab_core::filter::build_filter`]) run side by side on the same samples.
//!
//! - The first filter (the *primary*) gives the orientation shown: the device model, readouts,
//!   the status. The others are *ghosts*: drawn as translucent models and compared with the
//!   primary in the difference plot.
//! - A [`FilterChoice`] says which filters, 6D or 9D, and the parameters changed from their
//!   defaults; it persists in the settings. Nothing here knows a filter by name: new entries of
//!   the registry appear in the picker as they are registered.
//! - A recording with device orientations (an orientation-only device's recording, x-IMU3
//!   quaternion messages) shows the device's orientation where it has one, as live does.
//!
//! Every job keeps, per sample, `earth_from_body` (NED) of the shown orientation and a
//! [`TracePoint`] (differences and internal state) for the plots.

use imulab_core::calibration::MagCalibration;
use imulab_core::calibration::imu::ImuCorrection;
use imulab_core::filter::{
    FILTERS, FilterInternals, OrientationFilter, ParamInfo, build_filter, filter_spec,
};
use imulab_core::formats::{DeviceOrientation, ImuSample};
use nalgebra::{UnitQuaternion, Vector3};

/// Most filters run at once: the primary and two ghosts.
pub const MAX_FILTERS: usize = 3;

/// A device orientation stays shown this long after its time before the fusion takes over
/// again, seconds (as live, [`crate::live::DEVICE_ORIENTATION_HOLD_SECS`]).
pub const DEVICE_HOLD_SECS: f64 = crate::live::DEVICE_ORIENTATION_HOLD_SECS;

/// One filter of a [`FilterChoice`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct FilterSlot {
    /// Registry name (`"mahony"`).
    pub name: String,
    /// Use the magnetometer (9D) where the filter can.
    pub use_mag: bool,
    /// Parameters changed from their defaults, `(name, value)` in the filter's own units.
    pub params: Vec<(String, f64)>,
}

/// The app's default filter: core's [`imulab_core::filter::DEFAULT_FILTER`] (`imulab`, the most
/// accurate on BROAD and `imulab fuse`'s default). A live session starts with an uncalibrated
/// magnetometer; when its first fit (or a refit that moves the correction) comes in, the bank
/// tells the filters ([`calibration_moved`]) and imulab re-acquires the field at once instead of
/// treating the corrected readings as a magnetic disturbance.
pub const APP_DEFAULT_FILTER: &str = imulab_core::filter::DEFAULT_FILTER;

impl FilterSlot {
    /// Whether this filter reads the magnetometer (in 9D, or always, as the eCompass does), so
    /// that its heading is referenced to magnetic north.
    pub fn reads_mag(&self) -> bool {
        imulab_core::filter::filter_spec(&self.name)
            .is_ok_and(|spec| spec.needs.mag_required || (spec.needs.mag_optional && self.use_mag))
    }
}

impl Default for FilterSlot {
    fn default() -> Self {
        Self {
            name: APP_DEFAULT_FILTER.to_owned(),
            use_mag: true,
            params: Vec::new(),
        }
    }
}

impl FilterSlot {
    /// A slot for the filter `name` with its defaults.
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            ..Self::default()
        }
    }

    /// The value set for parameter `name`, if it differs from the default.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// Set parameter `name` to `value` (`None`: back to the default).
    pub fn set_param(&mut self, name: &str, value: Option<f64>) {
        self.params.retain(|(n, _)| n != name);
        if let Some(v) = value {
            self.params.push((name.to_owned(), v));
        }
    }

    /// The label shown to people (the registry's, else the name).
    pub fn label(&self) -> &str {
        filter_spec(&self.name).map_or(self.name.as_str(), |s| s.label)
    }
}

/// Which filters run, in order (the first is the primary). Persisted in the settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct FilterChoice {
    /// One to [`MAX_FILTERS`] filters.
    pub slots: Vec<FilterSlot>,
}

impl Default for FilterChoice {
    fn default() -> Self {
        Self {
            slots: vec![FilterSlot::default()],
        }
    }
}

impl FilterChoice {
    /// The slots to run: at most [`MAX_FILTERS`], at least the default one.
    pub fn slots(&self) -> &[FilterSlot] {
        let n = self.slots.len().min(MAX_FILTERS);
        self.slots.get(..n).unwrap_or_default()
    }

    /// One filter by name with its defaults.
    pub fn single(name: &str) -> Self {
        Self {
            slots: vec![FilterSlot::named(name)],
        }
    }
}

/// Colours of the filters' traces and ghost models, primary first (RGB).
pub const FILTER_COLOURS: [[u8; 3]; MAX_FILTERS] =
    [[240, 240, 240], [90, 170, 255], [255, 170, 60]];

/// Build the filter of `slot` with its parameters. An unknown name (a filter no longer
/// registered) falls back to the default filter; a parameter the filter refuses is left at
/// its default. Each problem is a note for the user.
pub fn build_slot(slot: &FilterSlot) -> (Box<dyn OrientationFilter + Send>, Vec<String>) {
    let mut notes = Vec::new();
    let filter = match build_filter(&slot.name, slot.use_mag) {
        Ok(f) => f,
        Err(e) => {
            notes.push(format!("{e}: using {APP_DEFAULT_FILTER}"));
            match build_filter(APP_DEFAULT_FILTER, slot.use_mag) {
                Ok(f) => f,
                // The default filter always builds (core's registry test); Mahony's defaults
                // are valid by construction.
                Err(_) => Box::new(imulab_core::filter::Mahony::default()),
            }
        }
    };
    let mut filter = filter;
    for (name, value) in &slot.params {
        if let Err(e) = filter.set_parameter(name, *value) {
            notes.push(e.to_string());
        }
    }
    (filter, notes)
}

/// Internal state of one filter after one sample, compact for plotting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InternalsPoint {
    /// Gyro-bias estimate, rad/s (zeros when the filter has none: see `flags`).
    pub bias_rad_per_s: [f32; 3],
    /// [`InternalsPoint::HAS_BIAS`] … bits.
    pub flags: u8,
}

impl InternalsPoint {
    /// The filter estimates a gyro bias.
    pub const HAS_BIAS: u8 = 1;
    /// The filter has a rest flag.
    pub const HAS_REST: u8 = 2;
    /// At rest.
    pub const REST: u8 = 4;
    /// The filter judges accelerometer disturbances.
    pub const HAS_ACCEL: u8 = 8;
    /// The accelerometer is disturbed (not used).
    pub const ACCEL_DISTURBED: u8 = 16;
    /// The filter judges magnetic disturbances.
    pub const HAS_MAG: u8 = 32;
    /// The magnetometer is disturbed (not used).
    pub const MAG_DISTURBED: u8 = 64;

    /// From a filter's [`FilterInternals`].
    pub fn from_internals(i: &FilterInternals) -> Self {
        let mut flags = 0;
        let mut bias = [0.0; 3];
        if let Some(b) = i.gyro_bias_rad_per_s
            && b.iter().all(|c| c.is_finite())
        {
            flags |= Self::HAS_BIAS;
            // Plotting precision.
            bias = [b.x as f32, b.y as f32, b.z as f32];
        }
        for (has, on, value) in [
            (Self::HAS_REST, Self::REST, i.rest),
            (Self::HAS_ACCEL, Self::ACCEL_DISTURBED, i.accel_disturbed),
            (Self::HAS_MAG, Self::MAG_DISTURBED, i.mag_disturbed),
        ] {
            if let Some(v) = value {
                flags |= has;
                if v {
                    flags |= on;
                }
            }
        }
        Self {
            bias_rad_per_s: bias,
            flags,
        }
    }

    /// Whether `has` is set and, if so, whether `on` is.
    pub fn flag(self, has: u8, on: u8) -> Option<bool> {
        (self.flags & has != 0).then_some(self.flags & on != 0)
    }
}

/// What the plots need of one sample: its time, each ghost's angle to the primary, every
/// filter's internal state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TracePoint {
    /// Sample time, seconds (the recording's or the stream's clock).
    pub time_secs: f64,
    /// Angle from the primary filter's orientation to each ghost's, degrees (ghost 1, 2).
    pub diff_deg: [f32; MAX_FILTERS - 1],
    /// Internal state of each filter, primary first.
    pub internals: [InternalsPoint; MAX_FILTERS],
}

/// Several filters fed the same samples (see the module docs). Used by the recording job and
/// by the live pipeline.
pub struct FilterBank {
    slots: Vec<FilterSlot>,
    filters: Vec<Box<dyn OrientationFilter + Send>>,
    prev_time_secs: Option<f64>,
    /// The magnetometer calibration the filters were last told about
    /// ([`OrientationFilter::mag_calibration_changed`] when it moves: see [`calibration_moved`]).
    mag_calibration: Option<MagCalibration>,
    /// The gyro and accelerometer calibration applied to every sample before the filters see
    /// it (as `imulab fuse --imu-cal` does).
    imu_correction: Option<ImuCorrection>,
    notes: Vec<String>,
}

/// How far a corrected reading may move, as a fraction of the field strength, before a new
/// calibration counts as a change for the filters (a live session refits every second; its small
/// refinements must not restart what the filters learned about the field).
pub const MAG_CALIBRATION_CHANGE_FRACTION: f64 = 0.02;

/// Whether going from calibration `old` to `new` moves a corrected reading of the field's
/// strength by more than [`MAG_CALIBRATION_CHANGE_FRACTION`] of it (a bound: the soft-iron
/// change's Frobenius norm times the raw reading's length plus the moved hard iron), or one of
/// them is missing and the other is not.
pub fn calibration_moved(old: Option<&MagCalibration>, new: Option<&MagCalibration>) -> bool {
    match (old, new) {
        (None, None) => false,
        (Some(a), Some(b)) => {
            let field = b.field_strength.abs().max(f64::MIN_POSITIVE);
            let raw_len = b.raw_field_strength.abs();
            let bound = (b.soft_iron - a.soft_iron).norm() * raw_len
                + (b.soft_iron * (b.hard_iron - a.hard_iron)).norm();
            // Also a rescaled field (a known field strength asked for or dropped).
            let rescaled = (b.field_strength - a.field_strength).abs();
            let limit = MAG_CALIBRATION_CHANGE_FRACTION * field;
            bound.is_nan() || rescaled.is_nan() || bound.max(rescaled) > limit
        }
        _ => true,
    }
}

impl FilterBank {
    /// The filters of `choice`, freshly built.
    pub fn new(choice: &FilterChoice) -> Self {
        let mut bank = Self {
            slots: Vec::new(),
            filters: Vec::new(),
            prev_time_secs: None,
            mag_calibration: None,
            imu_correction: None,
            notes: Vec::new(),
        };
        bank.apply(choice);
        bank
    }

    /// Change to `choice`, keeping the state of every filter whose name and 6D/9D are
    /// unchanged (its parameters are set in place: live editing); others are built anew.
    pub fn apply(&mut self, choice: &FilterChoice) {
        let want = choice.slots();
        let want = if want.is_empty() {
            &[FilterSlot::default()][..]
        } else {
            want
        };
        let mut notes = Vec::new();
        let mut filters = Vec::with_capacity(want.len());
        let mut old: Vec<Option<Box<dyn OrientationFilter + Send>>> =
            std::mem::take(&mut self.filters)
                .into_iter()
                .map(Some)
                .collect();
        for (i, slot) in want.iter().enumerate() {
            let reuse = self
                .slots
                .get(i)
                .filter(|s| s.name == slot.name && s.use_mag == slot.use_mag)
                .and_then(|_| old.get_mut(i).and_then(Option::take));
            let filter = if let Some(mut f) = reuse {
                for p in f.parameters() {
                    let value = slot.param(p.name).unwrap_or(p.default);
                    if value.to_bits() != p.value.to_bits()
                        && let Err(e) = f.set_parameter(p.name, value)
                    {
                        notes.push(e.to_string());
                    }
                }
                f
            } else {
                let (f, n) = build_slot(slot);
                notes.extend(n);
                f
            };
            filters.push(filter);
        }
        self.filters = filters;
        self.slots = want.to_vec();
        self.notes = notes;
    }

    /// Feed one sample (the magnetometer corrected by `mag_calibration` first); `dt_secs` is
    /// the difference of consecutive finite timestamps, as [`imulab_core::filter::run_filter`].
    pub fn update(&mut self, sample: &ImuSample, mag_calibration: Option<&MagCalibration>) {
        let corrected;
        let sample = match &self.imu_correction {
            Some(c) => {
                corrected = c.apply(sample);
                &corrected
            }
            None => sample,
        };
        let dt_secs = self.prev_time_secs.map_or(0.0, |t| sample.time_secs - t);
        if sample.time_secs.is_finite() {
            self.prev_time_secs = Some(sample.time_secs);
        }
        // The equality test first: the calibration in force rarely changes between samples.
        if self.mag_calibration.as_ref() != mag_calibration
            && calibration_moved(self.mag_calibration.as_ref(), mag_calibration)
        {
            self.mag_calibration = mag_calibration.cloned();
            for f in &mut self.filters {
                f.mag_calibration_changed();
            }
        }
        let gyro = sample.gyro_rad_per_s.unwrap_or_else(Vector3::zeros);
        let mag = match mag_calibration {
            Some(cal) => sample.mag_ut.map(|m| cal.apply(&m)),
            None => sample.mag_ut,
        };
        for f in &mut self.filters {
            f.update(dt_secs, gyro, sample.accel_m_per_s2, mag);
        }
    }

    /// Calibrate the gyro and accelerometer of every sample from now on (`None`: raw).
    pub fn set_imu_correction(&mut self, correction: Option<ImuCorrection>) {
        self.imu_correction = correction;
    }

    /// The gyro and accelerometer calibration applied to the samples, if any.
    pub fn imu_correction(&self) -> Option<&ImuCorrection> {
        self.imu_correction.as_ref()
    }

    /// The primary filter's `earth_from_body` (NED).
    pub fn primary(&self) -> UnitQuaternion<f64> {
        self.filters
            .first()
            .map_or_else(UnitQuaternion::identity, |f| f.earth_from_body())
    }

    /// Every filter's `earth_from_body` (NED), primary first.
    pub fn orientations(&self) -> Vec<UnitQuaternion<f64>> {
        self.filters.iter().map(|f| f.earth_from_body()).collect()
    }

    /// The plot point after the latest update, at `time_secs`, the ghosts compared with
    /// `shown` (the orientation shown: the primary's, or the device's).
    pub fn trace_point(&self, time_secs: f64, shown: &UnitQuaternion<f64>) -> TracePoint {
        let mut point = TracePoint {
            time_secs,
            ..TracePoint::default()
        };
        for (i, f) in self.filters.iter().enumerate().take(MAX_FILTERS) {
            if let Some(slot) = point.internals.get_mut(i) {
                *slot = InternalsPoint::from_internals(&f.internals());
            }
            if i > 0
                && let Some(d) = point.diff_deg.get_mut(i - 1)
            {
                // Plotting precision.
                *d = shown.angle_to(&f.earth_from_body()).to_degrees() as f32;
            }
        }
        point
    }

    /// The slots running (after fallbacks: the names asked for).
    pub fn slots(&self) -> &[FilterSlot] {
        &self.slots
    }

    /// Each filter's parameters with their current values, primary first.
    pub fn parameters(&self) -> Vec<Vec<ParamInfo>> {
        self.filters.iter().map(|f| f.parameters()).collect()
    }

    /// Each filter's internal state now, primary first.
    pub fn internals(&self) -> Vec<FilterInternals> {
        self.filters.iter().map(|f| f.internals()).collect()
    }

    /// Problems met building the filters (unknown names, refused parameters).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Number of filters running.
    pub fn len(&self) -> usize {
        self.filters.len()
    }

    /// Whether no filter runs (never: the default one is used).
    pub fn is_empty(&self) -> bool {
        self.filters.is_empty()
    }
}

/// Progressive orientation estimate over a recording.
pub struct OrientationJob {
    bank: FilterBank,
    choice: FilterChoice,
    mag_calibration: Option<MagCalibration>,
    /// Shown orientation per sample: the device's where fresh, else the primary filter's.
    earth_from_body: Vec<UnitQuaternion<f64>>,
    /// Ghost orientations per sample (one vector per ghost filter).
    ghosts: Vec<Vec<UnitQuaternion<f32>>>,
    trace: Vec<TracePoint>,
    /// Device orientations of the recording, in file order, and the next one to use.
    device: Vec<DeviceOrientation>,
    device_next: usize,
    total: usize,
    has_gyro: bool,
    has_sensors: bool,
}

impl OrientationJob {
    /// Prepare a job over `samples` with the default filter (nothing is computed until
    /// [`Self::step`]).
    pub fn new(samples: &[ImuSample]) -> Self {
        Self::with_mag_calibration(samples, None)
    }

    /// Like [`Self::new`], with each magnetometer reading corrected by `mag_calibration`
    /// (`m_cal = soft_iron · (m_raw − hard_iron)`, µT) before the filter sees it.
    pub fn with_mag_calibration(
        samples: &[ImuSample],
        mag_calibration: Option<MagCalibration>,
    ) -> Self {
        Self::configured(samples, &[], mag_calibration, &FilterChoice::default())
    }

    /// A job over `samples` running the filters of `choice`, showing the recording's device
    /// orientations (`device`, in file order) where they are fresh.
    pub fn configured(
        samples: &[ImuSample],
        device: &[DeviceOrientation],
        mag_calibration: Option<MagCalibration>,
        choice: &FilterChoice,
    ) -> Self {
        let bank = FilterBank::new(choice);
        let ghosts = (1..bank.len())
            .map(|_| Vec::with_capacity(samples.len()))
            .collect();
        Self {
            bank,
            choice: choice.clone(),
            mag_calibration,
            earth_from_body: Vec::with_capacity(samples.len()),
            ghosts,
            trace: Vec::with_capacity(samples.len()),
            device: device.to_vec(),
            device_next: 0,
            total: samples.len(),
            has_gyro: samples.iter().any(|s| s.gyro_rad_per_s.is_some()),
            has_sensors: samples
                .iter()
                .any(|s| s.gyro_rad_per_s.is_some() || s.accel_m_per_s2.is_some()),
        }
    }

    /// The job with every sample's gyro and accelerometer calibrated by `correction` first.
    #[must_use]
    pub fn with_imu_correction(mut self, correction: Option<ImuCorrection>) -> Self {
        self.bank.set_imu_correction(correction);
        self
    }

    /// The gyro and accelerometer calibration the job applies, if any.
    pub fn imu_correction(&self) -> Option<&ImuCorrection> {
        self.bank.imu_correction()
    }

    /// Process up to `budget` more filter updates (shared by the filters running: with three,
    /// a third of the samples). `samples` must be the slice given to [`Self::new`].
    pub fn step(&mut self, samples: &[ImuSample], budget: usize) {
        let start = self.earth_from_body.len();
        let per_sample = self.bank.len().max(1);
        let n = (budget / per_sample).max(1);
        let end = (start + n).min(self.total).min(samples.len());
        for sample in samples.get(start..end).unwrap_or_default() {
            self.bank.update(sample, self.mag_calibration.as_ref());
            let fused = self.bank.primary();
            let shown = self.device_at(sample.time_secs).unwrap_or(fused);
            self.earth_from_body.push(shown);
            for (ghost, q) in self
                .ghosts
                .iter_mut()
                .zip(self.bank.orientations().iter().skip(1))
            {
                ghost.push(q.cast::<f32>());
            }
            self.trace
                .push(self.bank.trace_point(sample.time_secs, &shown));
        }
    }

    /// The latest device orientation at or before `time_secs` within [`DEVICE_HOLD_SECS`]
    /// (the cursor only moves forward: samples come in time order).
    fn device_at(&mut self, time_secs: f64) -> Option<UnitQuaternion<f64>> {
        if self.device.is_empty() || !time_secs.is_finite() {
            return None;
        }
        while self
            .device
            .get(self.device_next)
            .is_some_and(|o| o.time_secs <= time_secs + 1e-9)
        {
            self.device_next += 1;
        }
        let o = self.device.get(self.device_next.checked_sub(1)?)?;
        (time_secs - o.time_secs <= DEVICE_HOLD_SECS).then_some(o.earth_from_body)
    }

    /// Whether every sample has an orientation.
    pub fn is_done(&self) -> bool {
        self.earth_from_body.len() >= self.total
    }

    /// Fraction of samples processed, 0..=1.
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.earth_from_body.len() as f64 / self.total as f64
        }
    }

    /// Whether the recording has a gyroscope (without one the orientation stays identity).
    pub fn has_gyro(&self) -> bool {
        self.has_gyro
    }

    /// Whether the recording has device orientations (shown where fresh, not fused).
    pub fn has_device_orientations(&self) -> bool {
        !self.device.is_empty()
    }

    /// `earth_from_body` at sample `index`, or at the last computed sample if the job has not
    /// reached it yet; identity for an empty recording.
    pub fn earth_from_body(&self, index: usize) -> UnitQuaternion<f64> {
        self.earth_from_body
            .get(index)
            .or_else(|| self.earth_from_body.last())
            .copied()
            .unwrap_or_else(UnitQuaternion::identity)
    }

    /// The ghost filters' `earth_from_body` at sample `index` (as [`Self::earth_from_body`]);
    /// none for a recording without gyro or accelerometer (nothing to fuse).
    pub fn ghosts_at(&self, index: usize) -> Vec<UnitQuaternion<f32>> {
        if !self.has_sensors {
            return Vec::new();
        }
        self.ghosts
            .iter()
            .filter_map(|g| g.get(index).or_else(|| g.last()).copied())
            .collect()
    }

    /// Samples computed so far.
    pub fn computed(&self) -> usize {
        self.earth_from_body.len()
    }

    /// The shown orientation of every sample computed so far (NED, primary filter or device).
    pub fn shown_orientations(&self) -> &[UnitQuaternion<f64>] {
        &self.earth_from_body
    }

    /// Ghost `ghost`'s (0: the first ghost) `earth_from_body` at sample `index`, if computed.
    pub fn ghost_at(&self, ghost: usize, index: usize) -> Option<UnitQuaternion<f32>> {
        self.ghosts.get(ghost)?.get(index).copied()
    }

    /// The plot points computed so far, one per sample.
    pub fn trace(&self) -> &[TracePoint] {
        &self.trace
    }

    /// The filters (parameters, internals, notes).
    pub fn bank(&self) -> &FilterBank {
        &self.bank
    }

    /// The choice this job runs.
    pub fn choice(&self) -> &FilterChoice {
        &self.choice
    }

    /// The magnetometer calibration this job applies.
    pub fn mag_calibration(&self) -> Option<&MagCalibration> {
        self.mag_calibration.as_ref()
    }
}

/// The registry's entries, for the picker: `(name, label, summary, can use the magnetometer)`.
pub fn registered_filters() -> impl Iterator<Item = (&'static str, &'static str, &'static str, bool)>
{
    FILTERS.iter().map(|f| {
        (
            f.name,
            f.label,
            f.summary,
            f.needs.mag_optional || f.needs.mag_required,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use imulab_core::filter::{build_filter, run_filter};

    #[test]
    fn progressive_steps_match_one_pass_of_the_core_filter() {
        let output = imulab_core::sim::simulate(&imulab_core::sim::demo_config()).expect("sim");
        let samples: Vec<ImuSample> = output.samples.iter().take(3000).copied().collect();
        // The job runs the app's default filter (9D) with its default parameters.
        let mut filter = build_filter(APP_DEFAULT_FILTER, true).expect("the default filter builds");
        let expected = run_filter(&mut *filter, &samples);
        let mut job = OrientationJob::new(&samples);
        while !job.is_done() {
            job.step(&samples, 700);
        }
        for (i, q) in expected.iter().enumerate() {
            assert!(job.earth_from_body(i).angle_to(q) < 1e-12, "sample {i}");
        }
    }

    #[test]
    fn a_calibration_change_counts_when_it_moves_a_reading_by_more_than_two_percent() {
        let a = MagCalibration {
            hard_iron: Vector3::new(20.0, -12.0, 35.0),
            ..MagCalibration::identity(50.0)
        };
        assert!(!calibration_moved(None, None));
        assert!(calibration_moved(None, Some(&a)), "the first fit");
        assert!(calibration_moved(Some(&a), None), "calibration dropped");
        assert!(!calibration_moved(Some(&a), Some(&a)));
        // A refit's refinement: the hard iron 0.5 µT away (1 % of 50 µT).
        let mut b = a.clone();
        b.hard_iron.x += 0.5;
        assert!(!calibration_moved(Some(&a), Some(&b)));
        // 1.5 µT away: 3 %.
        b.hard_iron.x += 1.0;
        assert!(calibration_moved(Some(&a), Some(&b)));
        // A soft-iron change of 3 % on one axis.
        let mut c = a.clone();
        c.soft_iron[(0, 0)] = 1.03;
        assert!(calibration_moved(Some(&a), Some(&c)));
        // Not a number: counted as moved (the filters start over rather than trust it).
        let mut d = a.clone();
        d.hard_iron.y = f64::NAN;
        assert!(calibration_moved(Some(&a), Some(&d)));
    }

    #[test]
    fn bank_keeps_state_on_a_parameter_change_and_rebuilds_on_a_filter_change() {
        let output = imulab_core::sim::simulate(&imulab_core::sim::demo_config()).expect("sim");
        let mut bank = FilterBank::new(&FilterChoice::default());
        for s in output.samples.iter().take(500) {
            bank.update(s, None);
        }
        let before = bank.primary();
        let params = bank.parameters();
        let first = params
            .first()
            .and_then(|p| p.first())
            .expect("the default filter has parameters")
            .clone();
        let mut choice = FilterChoice::default();
        let value = (first.default * 2.0).clamp(first.min, first.max);
        choice.slots[0].set_param(first.name, Some(value));
        bank.apply(&choice);
        // State kept: the orientation is unchanged by the edit itself.
        assert!(bank.primary().angle_to(&before) < 1e-12);
        assert!((bank.parameters()[0][0].value - value).abs() < 1e-12);
        assert!(bank.notes().is_empty(), "{:?}", bank.notes());
        // An unknown filter falls back to the default, with a note.
        bank.apply(&FilterChoice::single("no-such-filter"));
        assert_eq!(bank.len(), 1);
        assert!(!bank.notes().is_empty());
        assert!(bank.primary().angle_to(&UnitQuaternion::identity()) < 1e-12);
    }
}
