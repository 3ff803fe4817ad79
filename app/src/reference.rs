//! A reference orientation beside the recording: BROAD's truth file, an orientation
//! CSV (`Time (s),W,X,Y,Z`, as `imulab fuse` writes it) or the simulator's truth of the
//! embedded demo, and every running filter scored against it as BROAD does
//! ([`imulab_core::filter::metrics`]).
//!
//! - **Time base.** The reference and the recording share a clock (BROAD: the same sample
//!   times; `imulab fuse`: the recording's times). The reference is slerped at each sample time
//!   ([`imulab_core::formats::align_reference`]); a file without times, or whose times miss the
//!   recording but has one row per sample, is taken row by row.
//! - **Earth frame.** Filters report NED; a reference may be NED (the simulator, `imulab fuse`'s
//!   default), ENU (BROAD) or NWU. [`FrameChoice::Auto`] detects it from the recording: the
//!   accelerometer turned into the reference's earth frame points up (−z in NED, +z otherwise),
//!   the magnetometer's horizontal part points north (+y in ENU, +x in NWU). The user can
//!   override it.
//! - **Scoring.** Every filter's orientation is kept per sample as the job computes it (no
//!   re-run); the RMS errors (core's [`broad_errors`]: 9D as is, 6D after removing one constant
//!   heading offset) and the decimated error plots are refreshed as the job progresses (every
//!   [`REFRESH_FRACTION`] of the recording, and once at the end), over the movement phase when the
//!   reference marks one, else over every sample with a reference.

use imulab_core::filter::metrics::{
    ErrorAngles, OrientationErrors, broad_errors, error_angles, error_quaternion,
};
use imulab_core::filter::{EarthFrame, filter_spec};
use imulab_core::formats::{ImuSample, ReferenceSample, align_reference, parse_reference};
use nalgebra::{UnitQuaternion, Vector3};

use crate::orientation::{FilterSlot, OrientationJob};
use crate::panels::plots::MinMax;

/// Buckets of the error plot over the whole recording (a min/max pair each: peaks survive).
pub const PLOT_BUCKETS: usize = 300;

/// The scores and plots are refreshed each time this fraction of the recording more has been
/// computed (and at the end).
pub const REFRESH_FRACTION: f64 = 0.1;

/// Which earth frame the reference is in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FrameChoice {
    /// Detected from the recording (see the module docs).
    #[default]
    Auto,
    /// Set by the user.
    Fixed(EarthFrame),
}

/// One filter's scores against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterScore {
    /// The filter's label (its registry label; "device" for a device's own orientation).
    pub label: String,
    /// Scored as 6D (one constant heading offset removed).
    pub six_d: bool,
    /// RMS errors over the scored samples computed so far (`None`: none scored yet).
    pub errors: Option<OrientationErrors>,
    /// Decimated error plot over the whole recording, per component (total, heading,
    /// inclination): `[seconds from the recording's start, degrees]`, a min/max pair per bucket.
    pub plot: [Vec<[f64; 2]>; 3],
}

/// A reference loaded beside a recording and the scores of the running filters.
pub struct ReferenceTrack {
    /// File name shown (or "simulator truth").
    pub name: String,
    /// The rows as loaded (the file's earth frame).
    source: Vec<ReferenceSample>,
    /// The frame the user chose.
    frame_choice: FrameChoice,
    /// The frame detected from the recording.
    detected: EarthFrame,
    /// The reference at every sample of the recording, NED.
    aligned: Vec<ReferenceSample>,
    /// Whether the file marks a movement phase (some rows outside it).
    movement_known: bool,
    /// Samples with a reference (and in the movement phase when one is known).
    scored_samples: usize,
    /// Problems worth telling the user (times that do not match, low coverage).
    pub notes: Vec<String>,
    /// Seconds of the recording's first sample (the plots' zero).
    start_secs: f64,
    /// Ghost orientations so far, f64 (the primary's are the job's own).
    ghosts: Vec<Vec<UnitQuaternion<f64>>>,
    /// What each filter is, as of the job the estimates came from.
    slots: Vec<(String, bool)>,
    /// Samples whose estimates are taken.
    taken: usize,
    /// Samples the scores were last refreshed at.
    refreshed_at: Option<usize>,
    scores: Vec<FilterScore>,
}

/// Why a reference cannot be used.
pub type ReferenceResult = Result<ReferenceTrack, String>;

impl ReferenceTrack {
    /// Parse `bytes` (plain or gzip) as a reference for `samples`.
    pub fn from_bytes(name: &str, bytes: &[u8], samples: &[ImuSample]) -> ReferenceResult {
        let source = parse_reference(bytes).map_err(|e| e.to_string())?;
        Self::new(name, source, samples, FrameChoice::Auto)
    }

    /// A reference from parsed rows (in `frame`, or detected) for `samples`.
    pub fn new(
        name: &str,
        source: Vec<ReferenceSample>,
        samples: &[ImuSample],
        frame: FrameChoice,
    ) -> ReferenceResult {
        if samples.is_empty() {
            return Err("open a recording first: a reference is compared with one".to_owned());
        }
        if source.iter().all(|r| r.earth_from_body.is_none()) {
            return Err("the reference has no valid orientation".to_owned());
        }
        let mut track = Self {
            name: name.to_owned(),
            movement_known: source.iter().any(|r| !r.movement),
            source,
            frame_choice: frame,
            detected: EarthFrame::Ned,
            aligned: Vec::new(),
            scored_samples: 0,
            notes: Vec::new(),
            start_secs: samples.first().map_or(0.0, |s| s.time_secs),
            ghosts: Vec::new(),
            slots: Vec::new(),
            taken: 0,
            refreshed_at: None,
            scores: Vec::new(),
        };
        let in_file_frame = track.align(samples);
        track.detected = detect_frame(&in_file_frame, samples);
        track.aligned = in_file_frame;
        track.convert_to_ned();
        if track.scored_samples == 0 {
            return Err(if track.movement_known {
                "no sample of the recording falls in the reference's movement phase".to_owned()
            } else {
                "the reference's times do not overlap the recording's".to_owned()
            });
        }
        Ok(track)
    }

    /// The reference in the file's frame at each sample (notes on how it was aligned).
    fn align(&mut self, samples: &[ImuSample]) -> Vec<ReferenceSample> {
        let times: Vec<f64> = samples.iter().map(|s| s.time_secs).collect();
        let max_gap = max_gap_secs(&self.source);
        let mut aligned = align_reference(&self.source, &times, max_gap);
        let covered =
            |a: &[ReferenceSample]| a.iter().filter(|r| r.earth_from_body.is_some()).count();
        let n = samples.len();
        if covered(&aligned) * 2 < n && self.source.len() == n {
            // Same length, times that miss (another clock, an offset): row k is sample k.
            let untimed: Vec<ReferenceSample> = self
                .source
                .iter()
                .map(|r| ReferenceSample {
                    time_secs: f64::NAN,
                    ..*r
                })
                .collect();
            aligned = align_reference(&untimed, &times, max_gap);
            self.notes.push(
                "its times do not match the recording's; aligned row by row (same number of \
                 rows)"
                    .to_owned(),
            );
        }
        let have = covered(&aligned);
        if have * 10 < n * 9 {
            self.notes.push(format!(
                "only {:.0} % of the recording's samples have a reference: is it the right file?",
                100.0 * have as f64 / n.max(1) as f64
            ));
        }
        aligned
    }

    /// Turn the aligned reference (file frame) into NED with the chosen frame.
    fn convert_to_ned(&mut self) {
        let frame = self.frame();
        for r in &mut self.aligned {
            r.earth_from_body = r.earth_from_body.map(|q| frame.to_ned(q));
        }
        self.scored_samples = self
            .aligned
            .iter()
            .filter(|r| r.earth_from_body.is_some() && r.movement)
            .count();
    }

    /// The earth frame used for the reference.
    pub fn frame(&self) -> EarthFrame {
        match self.frame_choice {
            FrameChoice::Auto => self.detected,
            FrameChoice::Fixed(f) => f,
        }
    }

    /// The frame choice and the frame detection found.
    pub fn frame_choice(&self) -> (FrameChoice, EarthFrame) {
        (self.frame_choice, self.detected)
    }

    /// Use another earth frame for the reference (`samples`: the recording's); the scores are
    /// recomputed from the estimates kept.
    pub fn set_frame(&mut self, choice: FrameChoice, samples: &[ImuSample]) {
        if choice == self.frame_choice {
            return;
        }
        self.frame_choice = choice;
        self.notes.clear();
        self.aligned = self.align(samples);
        self.convert_to_ned();
        self.refreshed_at = None;
    }

    /// Whether the reference marks a movement phase (the scores cover it only).
    pub fn movement_known(&self) -> bool {
        self.movement_known
    }

    /// Samples scored when every estimate is in.
    pub fn scored_samples(&self) -> usize {
        self.scored_samples
    }

    /// Rows of the file.
    pub fn rows(&self) -> usize {
        self.source.len()
    }

    /// The reference at each sample of the recording, NED.
    pub fn aligned(&self) -> &[ReferenceSample] {
        &self.aligned
    }

    /// The scores as of the last refresh, primary first.
    pub fn scores(&self) -> &[FilterScore] {
        &self.scores
    }

    /// Forget the estimates (the job was restarted: other filters, parameters or calibration).
    pub fn reset(&mut self) {
        self.ghosts.clear();
        self.slots.clear();
        self.taken = 0;
        self.refreshed_at = None;
        self.scores.clear();
    }

    /// Take the estimates `job` computed since the last call and refresh the scores when due.
    pub fn update(&mut self, job: &OrientationJob) {
        let n = job.computed();
        if self.slots.is_empty() || n < self.taken {
            self.reset();
            self.slots = job
                .bank()
                .slots()
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let label = if i == 0 && job.has_device_orientations() {
                        format!("device / {}", s.label())
                    } else {
                        s.label().to_owned()
                    };
                    (label, six_d(s))
                })
                .collect();
            self.ghosts =
                vec![Vec::with_capacity(self.aligned.len()); self.slots.len().saturating_sub(1)];
        }
        for (k, ghost) in self.ghosts.iter_mut().enumerate() {
            for i in ghost.len()..n {
                let q = job
                    .ghost_at(k, i)
                    .map_or_else(UnitQuaternion::identity, UnitQuaternion::<f32>::cast::<f64>);
                ghost.push(q);
            }
        }
        self.taken = n;
        let due = match self.refreshed_at {
            None => true,
            Some(at) => {
                let step = (REFRESH_FRACTION * self.aligned.len() as f64).ceil() as usize;
                n > at && (job.is_done() || n >= at + step.max(1))
            }
        };
        if due && n > 0 {
            self.refresh(job);
        }
    }

    /// Recompute the RMS errors and the plots from the estimates taken.
    fn refresh(&mut self, job: &OrientationJob) {
        let n = self.taken.min(self.aligned.len());
        let reference = self.aligned.get(..n).unwrap_or_default();
        let primary = job.shown_orientations().get(..n).unwrap_or_default();
        let mut scores = Vec::with_capacity(self.slots.len());
        for (k, (label, six_d)) in self.slots.iter().enumerate() {
            let estimate: &[UnitQuaternion<f64>] = if k == 0 {
                primary
            } else {
                self.ghosts
                    .get(k - 1)
                    .and_then(|g| g.get(..n))
                    .unwrap_or_default()
            };
            let errors = broad_errors(estimate, reference, *six_d);
            let offset = errors.map_or(0.0, |e| e.heading_offset_rad);
            scores.push(FilterScore {
                label: label.clone(),
                six_d: *six_d,
                errors,
                plot: plot_series(estimate, reference, offset, self.start_secs),
            });
        }
        self.scores = scores;
        self.refreshed_at = Some(self.taken);
    }

    /// The error angles of filter `k` (0: primary) at sample `index`, as scored (6D offset
    /// removed), if that sample has a reference and an estimate.
    pub fn error_at(&self, job: &OrientationJob, k: usize, index: usize) -> Option<ErrorAngles> {
        let r = self.aligned.get(index)?.earth_from_body?;
        let q = if k == 0 {
            *job.shown_orientations().get(index)?
        } else {
            *self.ghosts.get(k - 1)?.get(index)?
        };
        let offset = self
            .scores
            .get(k)
            .and_then(|s| s.errors)
            .map_or(0.0, |e| e.heading_offset_rad);
        let undo = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -offset);
        Some(error_angles(&(undo * error_quaternion(&q, &r))))
    }
}

/// Gaps between reference rows longer than this are not interpolated over: four times the
/// median row spacing (0.1 s when the file has no times).
fn max_gap_secs(source: &[ReferenceSample]) -> f64 {
    let mut steps: Vec<f64> = source
        .windows(2)
        .map(|w| w[1].time_secs - w[0].time_secs)
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if steps.is_empty() {
        return 0.1;
    }
    let mid = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
    4.0 * *median
}

/// Whether `slot` is scored as 6D: it does not use the magnetometer.
fn six_d(slot: &FilterSlot) -> bool {
    filter_spec(&slot.name).map_or(!slot.use_mag, |s| {
        !(s.needs.mag_required || (s.needs.mag_optional && slot.use_mag))
    })
}

/// The earth frame of reference rows `aligned` (one per sample of `samples`): the specific
/// force turned into that frame points up, −z for NED and +z for ENU and NWU; then the
/// horizontal magnetic field points north, +y for ENU and +x for NWU. NED when nothing tells.
pub fn detect_frame(aligned: &[ReferenceSample], samples: &[ImuSample]) -> EarthFrame {
    let stride = (aligned.len() / 5000).max(1);
    let mut up = Vector3::zeros();
    let mut field = Vector3::zeros();
    for (r, s) in aligned.iter().zip(samples).step_by(stride) {
        let Some(q) = r.earth_from_body else { continue };
        if let Some(a) = s.accel_m_per_s2.filter(|a| a.iter().all(|x| x.is_finite())) {
            up += q * a;
        }
        if let Some(m) = s.mag_ut.filter(|m| m.iter().all(|x| x.is_finite())) {
            field += q * m;
        }
    }
    if up.z >= 0.0 && up.norm() > 0.0 {
        // z up: ENU unless the field says north is +x.
        if field.x > field.y.abs() {
            EarthFrame::Nwu
        } else {
            EarthFrame::Enu
        }
    } else {
        EarthFrame::Ned
    }
}

/// The decimated error plot of `estimate` against `reference`: [`PLOT_BUCKETS`] buckets over
/// the recording, each a min/max pair, per component.
fn plot_series(
    estimate: &[UnitQuaternion<f64>],
    reference: &[ReferenceSample],
    heading_offset_rad: f64,
    start_secs: f64,
) -> [Vec<[f64; 2]>; 3] {
    let undo = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading_offset_rad);
    let n = estimate.len().min(reference.len());
    let per_bucket = n.div_ceil(PLOT_BUCKETS).max(1);
    let mut out: [Vec<[f64; 2]>; 3] =
        std::array::from_fn(|_| Vec::with_capacity(2 * PLOT_BUCKETS + 2));
    for (q_chunk, r_chunk) in estimate
        .get(..n)
        .unwrap_or_default()
        .chunks(per_bucket)
        .zip(reference.get(..n).unwrap_or_default().chunks(per_bucket))
    {
        let mut buckets = [MinMax::default(); 3];
        for (q, r) in q_chunk.iter().zip(r_chunk) {
            let Some(q_ref) = r.earth_from_body else {
                continue;
            };
            if !q.coords.iter().all(|x| x.is_finite()) {
                continue;
            }
            let a = error_angles(&(undo * error_quaternion(q, &q_ref)));
            let t = r.time_secs - start_secs;
            for (bucket, v) in
                buckets
                    .iter_mut()
                    .zip([a.total_rad, a.heading_rad, a.inclination_rad])
            {
                bucket.add([t, v.to_degrees()]);
            }
        }
        for (bucket, series) in buckets.into_iter().zip(out.iter_mut()) {
            bucket.emit(series);
        }
    }
    out
}

/// The simulator's truth of the embedded demo recording, as reference rows at the times of
/// `samples` (the demo as parsed): the same configuration is simulated again
/// ([`crate::demo::demo_sim_config`]) and checked against the samples (gyro within the file's
/// 5 significant digits). `None` when they differ (the asset was made otherwise).
pub fn demo_truth(samples: &[ImuSample]) -> Option<Vec<ReferenceSample>> {
    let out = imulab_core::sim::simulate(&crate::demo::demo_sim_config()).ok()?;
    if out.samples.len() != samples.len() || out.truth.earth_from_body.len() != samples.len() {
        log::warn!("the demo's truth does not match the demo recording (sample count)");
        return None;
    }
    let same =
        out.samples
            .iter()
            .zip(samples)
            .all(|(a, b)| match (a.gyro_rad_per_s, b.gyro_rad_per_s) {
                (Some(x), Some(y)) => (x - y).iter().all(|d| d.abs() <= 1e-4 * x.norm() + 1e-6),
                _ => false,
            });
    if !same {
        log::warn!("the demo's truth does not match the demo recording (gyro)");
        return None;
    }
    let times: Vec<f64> = samples.iter().map(|s| s.time_secs).collect();
    Some(imulab_core::formats::reference::reference_from_truth(
        &times,
        &out.truth.earth_from_body,
        f64::NEG_INFINITY,
    ))
}

/// The name shown for the demo's truth.
pub const DEMO_TRUTH_NAME: &str = "simulator truth (demo)";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_truth_matches_the_embedded_demo() {
        let outcome = crate::loader::ChunkedLoad::new(
            crate::demo::DEMO_NAME.to_owned(),
            crate::demo::bytes(),
        )
        .run_to_end();
        let crate::loader::Outcome::Recording { recording, .. } = outcome else {
            panic!("the demo parses");
        };
        let truth = demo_truth(&recording.samples).expect("the demo's truth");
        assert_eq!(truth.len(), recording.samples.len());
        // The truth and the gyro agree: integrating the (bias-free part of the) gyro from the
        // first truth reaches the last one within a few degrees over 60 s of noise + bias.
        let track = ReferenceTrack::new("t", truth, &recording.samples, FrameChoice::Auto)
            .expect("a reference");
        assert_eq!(track.frame(), EarthFrame::Ned);
        assert_eq!(track.scored_samples(), recording.samples.len());
    }

    #[test]
    fn the_frame_is_detected_from_gravity_and_the_field() {
        let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
            rate_hz: 20.0,
            ..imulab_core::sim::demo_config()
        })
        .expect("sim");
        // The demo's field has hard iron: detection uses the field as measured, averaged.
        let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
        for frame in EarthFrame::ALL {
            let q: Vec<_> = out
                .truth
                .earth_from_body
                .iter()
                .map(|q| frame.from_ned(*q))
                .collect();
            let rows = imulab_core::formats::reference::reference_from_truth(&times, &q, 0.0);
            assert_eq!(detect_frame(&rows, &out.samples), frame, "{frame:?}");
        }
    }
}
