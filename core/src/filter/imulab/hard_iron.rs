//! A hard-iron offset that appears while the filter runs: a magnet or a magnetised part
//! fastened to the device (a phone case's clasp, a motor, a steel screw) adds a field fixed in
//! the *body* frame, so every reading is `m = Rᵀ·m_earth + h`. The norm and dip tests then judge
//! every reading disturbed for as long as the part stays, and the heading is the gyro's alone
//! (on BROAD's attached-magnet trials for 50 s). But as the body turns, the readings lie on a
//! sphere of the earth field's norm about `h`: a fit of that sphere to the readings judged
//! disturbed finds `h`, and readings corrected by it are the earth field again. It is a
//! hard-iron calibration (NXP's 4-element fit, as `calibration::algebraic::fit_four`, its
//! normal equations summed as the readings come and forgotten in time) run only on readings
//! judged disturbed, so that readings the tests accept are never changed by it. When the part
//! is taken off, the fit of the readings in motion finds no offset; at rest no fit can, so the
//! raw readings are tested too while an offset is in force, and passing for
//! `TAKEN_OFF_SECS` while the corrected ones fail drops it.

use nalgebra::{Matrix4, Vector3, Vector4};

/// The least squares fit `|m|² = 2·m·h + c` (`c = r² − |h|²`) over the readings judged
/// disturbed since the disturbance began, forgotten with a time constant: its normal equations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HardIron {
    /// The offset in force, µT (body frame): readings are corrected by it before every test.
    pub offset_ut: Vector3<f64>,
    /// The standard deviation of the fit that gave the offset in force (per axis, rms), µT.
    offset_sigma_ut: f64,
    /// `Σ w·aᵀa`, `a = [2m, 1]` (upper triangle used).
    ata: [[f64; 4]; 4],
    /// `Σ w·a·|m|²`.
    aty: [f64; 4],
    /// `Σ w·|m|⁴`.
    yty: f64,
    /// `Σ w` (readings, forgotten).
    weight: f64,
    /// `Σ w²` (for the fit's degrees of freedom).
    weight_sq: f64,
    /// `Σ w` over every reading, disturbed or not.
    weight_all: f64,
    /// Time since the last disturbed reading, seconds.
    idle_secs: f64,
    /// Undisturbed readings since the last disturbed one.
    idle_readings: f64,
    /// Time since the last fit was tried, seconds.
    since_fit_secs: f64,
    /// Time over which readings were gathered since the last reset, seconds.
    gathered_secs: f64,
    /// How long the raw readings (the offset not subtracted) have passed the disturbance tests
    /// while the corrected ones failed them, seconds.
    raw_agrees_secs: f64,
}

/// How long the raw readings must pass the disturbance tests, while the corrected ones fail
/// them, before the offset is dropped (the part was taken off), seconds: the readings of a part
/// still fastened pass them only in passing, on the circle of attitudes where the sphere about
/// the offset crosses the field's.
const TAKEN_OFF_SECS: f64 = 2.0;

/// How often a fit is tried while disturbed, seconds.
const FIT_EVERY_SECS: f64 = 0.25;

/// The shortest time readings must have been gathered before a fit is tried, seconds.
const MIN_GATHER_SECS: f64 = 2.0;

/// The smallest share of the recent readings (forgotten as the fit's) that must have been
/// judged disturbed before an offset is first fitted: a part fastened to the device disturbs
/// most readings, while the field read in fast motion, a few percent off the field at rest,
/// fails the tests only at times (on BROAD's undisturbed trials a fit of those readings alone
/// finds offsets that are not there: `docs/filter_rejected.md`, the hard-iron variants). A
/// small part (BROAD 36's magnet, 5 µT of a 44 µT field) leaves the readings of many attitudes
/// within the tests, so the share is not near 1. Chosen with the refinement by every reading
/// (`HardIron::has_offset`) on BROAD's half A: 9D × VQF forward plus reversed 1.472 at 0.9
/// without it, 1.468 at 0.7 without it, 1.464 with it; held out, half B 1.413 → 1.328
/// (reversed 0.860 → 0.780, forward 0.553 → 0.548).
const MIN_DISTURBED_SHARE: f64 = 0.7;

/// What a fit must satisfy to replace the offset.
#[derive(Clone, Copy, Debug)]
pub struct FitGates {
    /// The reference field norm, µT (the sphere's radius must match it).
    pub ref_norm_ut: f64,
    /// Relative norm tolerance (`mag_norm_th`): of the radius, and half of it the readings'
    /// rms distance from the sphere.
    pub norm_th: f64,
    /// Largest standard deviation of the fitted centre (per axis, rms), µT.
    pub max_sigma_ut: f64,
}

impl HardIron {
    /// Forget the gathered readings (a disturbance began, or the offset changed).
    pub fn restart(&mut self) {
        *self = Self {
            offset_ut: self.offset_ut,
            offset_sigma_ut: self.offset_sigma_ut,
            ..Self::default()
        };
    }

    /// Add a raw reading (µT) taken `dt` seconds after the previous one, forgetting the older
    /// ones with the time constant `tau_secs`.
    pub fn add(&mut self, m: &Vector3<f64>, dt: f64, tau_secs: f64) {
        self.forget(dt, tau_secs);
        let a = [2.0 * m.x, 2.0 * m.y, 2.0 * m.z, 1.0];
        let y = m.norm_squared();
        for i in 0..4 {
            for j in i..4 {
                self.ata[i][j] += a[i] * a[j];
            }
            self.aty[i] += a[i] * y;
        }
        self.yty += y * y;
        self.weight += 1.0;
        self.weight_sq += 1.0;
        self.since_fit_secs += dt;
        self.gathered_secs += dt;
    }

    /// Whether an offset is in force. Then every reading goes to the fit: every reading is of
    /// the part, and the ones the tests accept (most, once the offset is right) are the ones
    /// that refine it (a first fit of the disturbed ones alone, from the few attitudes where
    /// the offset moves the norm most, is off by up to 1 µT).
    pub fn has_offset(&self) -> bool {
        self.offset_ut != Vector3::zeros()
    }

    /// A reading judged undisturbed, `dt` seconds after the previous one: it counts among all
    /// readings, and the forgetting it brings is applied at the next disturbed one (so an
    /// undisturbed reading costs two additions).
    pub fn passed(&mut self, dt: f64) {
        self.idle_secs += dt;
        self.idle_readings += 1.0;
    }

    /// Forget the sums by `exp(−t/τ)` over the time `t` since the last disturbed reading, and
    /// count the undisturbed readings of that time among all (each forgotten by the mean factor
    /// over it) and this one.
    fn forget(&mut self, dt: f64, tau_secs: f64) {
        let x = (self.idle_secs + dt) / tau_secs;
        let f = (-x).exp();
        for i in 0..4 {
            for j in i..4 {
                self.ata[i][j] *= f;
            }
            self.aty[i] *= f;
        }
        self.yty *= f;
        self.weight *= f;
        self.weight_sq *= f * f;
        let mean = if x > 1e-9 { (1.0 - f) / x } else { 1.0 };
        self.weight_all = f * self.weight_all + self.idle_readings * mean + 1.0;
        self.idle_secs = 0.0;
        self.idle_readings = 0.0;
    }

    /// A reading with the offset in force (`dt` seconds after the last): whether its raw value
    /// passed the tests while the corrected one failed them. After [`TAKEN_OFF_SECS`] of such
    /// readings the part was taken off: the offset is dropped (at rest no fit can tell, as every
    /// reading is the same point of the sphere), and `true` returned. Called only while
    /// [`Self::has_offset`]; every change of the offset restarts the count.
    pub fn raw_passed(&mut self, passed: bool, dt: f64) -> bool {
        if !passed {
            self.raw_agrees_secs = 0.0;
            return false;
        }
        self.raw_agrees_secs += dt;
        if self.raw_agrees_secs < TAKEN_OFF_SECS {
            return false;
        }
        self.offset_ut = Vector3::zeros();
        self.restart();
        true
    }

    /// Try a fit (at most every [`FIT_EVERY_SECS`]); a centre that passes the gates and differs
    /// from the offset in force by more than the norm tolerance becomes the offset (the
    /// gathered readings are then forgotten). Returns whether the offset changed.
    pub fn try_fit(&mut self, g: &FitGates) -> bool {
        if self.since_fit_secs < FIT_EVERY_SECS || self.gathered_secs < MIN_GATHER_SECS {
            return false;
        }
        self.since_fit_secs = 0.0;
        let Some((mut h, sigma_ut)) = self.fit(g) else {
            return false;
        };
        let tol = g.norm_th * g.ref_norm_ut;
        if h.norm() <= tol {
            // Within the tolerance of none: the part was taken off (the readings' own
            // calibration is the better estimate of no offset than a fit of readings in motion,
            // which read the field a few percent off).
            h = Vector3::zeros();
        }
        if (h - self.offset_ut).norm() <= tol {
            // The same part: a better determined fit refines the offset (the readings gathered
            // go on, as nothing changed beyond the tolerance).
            if h != Vector3::zeros() && self.has_offset() && sigma_ut < self.offset_sigma_ut {
                self.offset_ut = h;
                self.offset_sigma_ut = sigma_ut;
            }
            return false;
        }
        self.offset_ut = h;
        self.offset_sigma_ut = if h == Vector3::zeros() { 0.0 } else { sigma_ut };
        self.restart();
        true
    }

    /// The fitted centre and its standard deviation (µT), if the fit is well determined, its
    /// radius the reference norm's and the readings close to its sphere.
    fn fit(&self, g: &FitGates) -> Option<(Vector3<f64>, f64)> {
        let n = self.weight;
        // The effective number of readings (weights forgotten), less the four parameters.
        let dof = n * n / self.weight_sq.max(1e-300) - 4.0;
        if dof < 10.0 || n < MIN_DISTURBED_SHARE * self.weight_all {
            return None;
        }
        let ata = Matrix4::from_fn(|i, j| self.ata[i.min(j)][i.max(j)]);
        let aty = Vector4::from(self.aty);
        let chol = ata.cholesky()?;
        let x = chol.solve(&aty);
        let h = Vector3::new(x[0], x[1], x[2]);
        let r2 = x[3] + h.norm_squared();
        if !r2.is_finite() || r2 <= 0.0 {
            return None;
        }
        let r = r2.sqrt();
        if (r - g.ref_norm_ut).abs() > g.norm_th * g.ref_norm_ut {
            return None;
        }
        // Residual sum of squares of `|m|²`; `|m|² − fit ≈ 2r·(|m − h| − r)`.
        let ss = (self.yty - 2.0 * x.dot(&aty) + x.dot(&(ata * x))).max(0.0);
        // The readings' variance, and the fit's with forgetting weights `w`:
        // `Cov(x) ≈ σ²·(Σw²/Σw)·(Σ w·aᵀa)⁻¹`.
        let var_y = ss / n * (self.weight_sq / n);
        let rms_ut = (ss / n).sqrt() / (2.0 * r);
        if rms_ut > 0.5 * g.norm_th * g.ref_norm_ut {
            return None;
        }
        let inv = chol.inverse();
        let sigma_ut = ((inv[(0, 0)] + inv[(1, 1)] + inv[(2, 2)]) * var_y / 3.0)
            .max(0.0)
            .sqrt();
        (sigma_ut <= g.max_sigma_ut).then_some((h, sigma_ut))
    }
}
