//! A live, spatially diverse sample buffer with cheap continuous refits.
//!
//! Design (after NXP's magnetic buffer and PJRC `MotionCal`'s 650-point buffer, not a copy of
//! either): a new reading closer than `min_spacing_fraction · B` to a stored one refreshes that
//! one's age and is otherwise ignored; otherwise it is added, and when the buffer is full the oldest reading
//! of the most crowded of `MotionCal`'s 100 direction regions (around the current hard iron) is
//! evicted, so the buffer keeps spreading over the sphere. Readings older than `max_age` pushes
//! are dropped. [`LiveBuffer::refit`] runs the NXP fit the buffer size allows (4/7/10 elements
//! at 40/100/150 readings) and accepts it NXP-style: if its fit error is below the current
//! calibration's, whose fit error is aged (doubled every `fit_error_half_life` pushes) so that a
//! stale calibration is eventually replaced.
//! The calibration is `m_cal = soft_iron · (m_raw − hard_iron)` (raw units).

use super::auto::NXP_MIN_COUNTS;
use super::quality::sphere_region;
use super::{CalibError, MagCalibration, fit_four, fit_seven, fit_ten};
use nalgebra::Vector3;

/// Options of a [`LiveBuffer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveOptions {
    /// Most readings kept (`MotionCal`: 650). Default 650.
    pub capacity: usize,
    /// Readings closer than this fraction of the field strength to a stored one only refresh its
    /// age. Default 0.05.
    pub min_spacing_fraction: f64,
    /// Readings older than this many pushes are dropped (0: never). Default 0.
    pub max_age: u64,
    /// The current calibration's fit error doubles every this many pushes when judging a new
    /// fit (0: no ageing). Default 6000 (a minute at 100 Hz).
    pub fit_error_half_life: u64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            capacity: 650,
            min_spacing_fraction: 0.05,
            max_age: 0,
            fit_error_half_life: 6000,
        }
    }
}

/// The live buffer (see the module docs).
#[derive(Clone, Debug)]
pub struct LiveBuffer {
    options: LiveOptions,
    points: Vec<Vector3<f64>>,
    stamps: Vec<u64>,
    tick: u64,
    current: Option<(MagCalibration, u64)>,
}

impl LiveBuffer {
    /// An empty buffer.
    pub fn new(options: LiveOptions) -> Self {
        Self {
            options,
            points: Vec::with_capacity(options.capacity),
            stamps: Vec::with_capacity(options.capacity),
            tick: 0,
            current: None,
        }
    }

    /// The readings kept (raw units).
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// The accepted calibration, if any.
    pub fn calibration(&self) -> Option<&MagCalibration> {
        self.current.as_ref().map(|(c, _)| c)
    }

    /// Clears readings and calibration.
    pub fn clear(&mut self) {
        self.points.clear();
        self.stamps.clear();
        self.current = None;
    }

    /// Adds one raw reading; returns `false` if it was ignored (not finite).
    pub fn push(&mut self, m_raw: Vector3<f64>) -> bool {
        if !m_raw.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.tick += 1;
        if self.options.max_age > 0 {
            let limit = self.tick.saturating_sub(self.options.max_age);
            let mut k = 0;
            while k < self.points.len() {
                if self.stamps[k] < limit {
                    self.points.swap_remove(k);
                    self.stamps.swap_remove(k);
                } else {
                    k += 1;
                }
            }
        }
        let (center, field) = self.reference();
        let spacing = self.options.min_spacing_fraction.max(0.0) * field;
        let spacing2 = spacing * spacing;
        let mut nearest = None;
        let mut best = f64::INFINITY;
        for (k, p) in self.points.iter().enumerate() {
            let d2 = (p - m_raw).norm_squared();
            if d2 < best {
                best = d2;
                nearest = Some(k);
            }
        }
        if let Some(k) = nearest
            && best < spacing2
        {
            // Seen again: refresh its age but keep its position (replacing it would let
            // stored readings walk along the trajectory of a slowly turning sensor).
            self.stamps[k] = self.tick;
            return true;
        }
        if self.points.len() < self.options.capacity.max(1) {
            self.points.push(m_raw);
            self.stamps.push(self.tick);
            return true;
        }
        // Evict the oldest reading of the most crowded region.
        let mut counts = [0_u32; 100];
        let regions: Vec<usize> = self
            .points
            .iter()
            .map(|p| sphere_region(&(p - center)))
            .collect();
        for &r in &regions {
            counts[r] += 1;
        }
        let crowded = (0..100).max_by_key(|&r| counts[r]).unwrap_or(0);
        let victim = (0..self.points.len())
            .filter(|&k| regions[k] == crowded)
            .min_by_key(|&k| self.stamps[k])
            .unwrap_or(0);
        self.points[victim] = m_raw;
        self.stamps[victim] = self.tick;
        true
    }

    /// Current centre and field strength estimate (from the calibration, else the cloud).
    fn reference(&self) -> (Vector3<f64>, f64) {
        if let Some((c, _)) = &self.current {
            return (c.hard_iron, c.raw_field_strength);
        }
        if self.points.is_empty() {
            return (Vector3::zeros(), 0.0);
        }
        let n = self.points.len() as f64;
        let mean: Vector3<f64> = self.points.iter().sum::<Vector3<f64>>() / n;
        let rms = (self
            .points
            .iter()
            .map(|p| (p - mean).norm_squared())
            .sum::<f64>()
            / n)
            .sqrt();
        (mean, rms)
    }

    /// Refits from the buffer and accepts the new fit NXP-style. Returns whether the
    /// calibration changed, or the fit's error (too few or degenerate readings).
    pub fn refit(&mut self) -> Result<bool, CalibError> {
        let n = self.points.len();
        let fit = if n >= NXP_MIN_COUNTS[2] {
            fit_ten(&self.points).or_else(|_| fit_seven(&self.points))
        } else if n >= NXP_MIN_COUNTS[1] {
            fit_seven(&self.points)
        } else if n >= NXP_MIN_COUNTS[0] {
            fit_four(&self.points)
        } else {
            return Err(CalibError::TooFewPoints {
                model: "live buffer",
                needed: NXP_MIN_COUNTS[0],
                got: n,
            });
        }?;
        let accept = match &self.current {
            None => true,
            Some((c, at)) => {
                let aged = if self.options.fit_error_half_life > 0 {
                    let age = self.tick.saturating_sub(*at) as f64;
                    c.fit_error_percent * (age / self.options.fit_error_half_life as f64).exp2()
                } else {
                    c.fit_error_percent
                };
                fit.fit_error_percent < aged
                    || fit.model.parameter_count() > c.model.parameter_count()
            }
        };
        if accept {
            self.current = Some((fit, self.tick));
        }
        Ok(accept)
    }
}
