//! Small pieces the filters of the family share: the start of every gyro-integrating filter's
//! update ([`begin_update`]), input screening (non-finite and zero vectors, stale
//! sample-and-hold magnetometer readings), the first-order low-pass of the filters without a
//! gyro, and a few constants of the earth frame and the magnetometer (the elementary functions
//! of the hot loops are in [`super::fast_math`]).
//!
//! Each filter keeps its own parameters and state; these helpers only avoid writing the same
//! rules five times, so that every filter treats bad input alike: a non-finite gyro skips the
//! sample (its time is carried to the next good one), a non-finite or zero accelerometer or
//! magnetometer reading is ignored and counted, a `dt_secs` that is not finite, ≤ 0 or above
//! the filter's maximum skips the sample.

use super::FilterStats;
use nalgebra::{UnitQuaternion, Vector3};

/// The unit vector of `v`, or `None` (counted in `rejected`) when `v` is non-finite or zero.
/// `None` input is no reading and is not counted.
#[inline]
pub(crate) fn unit(v: Option<Vector3<f64>>, rejected: &mut u64) -> Option<Vector3<f64>> {
    let v = v?;
    let n = v.norm();
    if n.is_finite() && n > 1e-12 {
        // One division and three products instead of three divisions (equal to rounding).
        Some(v * n.recip())
    } else {
        *rejected += 1;
        None
    }
}

/// A finite, non-zero reading as it is, with its squared length (for callers whose use of the
/// direction is scale-invariant and so skip [`unit()`]'s normalisation); otherwise `None`,
/// counted in `rejected`.
pub(crate) fn usable(v: Option<Vector3<f64>>, rejected: &mut u64) -> Option<(Vector3<f64>, f64)> {
    let v = v?;
    let norm_sq = v.norm_squared();
    if norm_sq.is_finite() && norm_sq > 1e-24 {
        Some((v, norm_sq))
    } else {
        *rejected += 1;
        None
    }
}

/// A finite reading longer than 1e-12 as it is, or `None` (counted in `rejected`) when it is
/// not; `None` input is no reading and is not counted. The screening of the filters without a
/// gyro, which use the readings' directions only after filtering them.
#[inline]
pub(crate) fn nonzero(v: Option<Vector3<f64>>, rejected: &mut u64) -> Option<Vector3<f64>> {
    let v = v?;
    if finite(&v) && v.norm() > 1e-12 {
        Some(v)
    } else {
        *rejected += 1;
        None
    }
}

/// The first-order low-pass of the filters without a gyro: `prev + α (v − prev)` with
/// `α = dt/(τ + dt)`, or `v` when there is no previous value or no smoothing (`τ` = 0);
/// `bad_dt` is set when smoothing was asked for but `dt_secs` is unusable (the low-pass then
/// starts again at `v`).
#[inline]
pub(crate) fn low_pass(
    prev: Option<Vector3<f64>>,
    v: Vector3<f64>,
    tau_secs: f64,
    dt_secs: f64,
    bad_dt: &mut bool,
) -> Vector3<f64> {
    match prev {
        Some(prev) if tau_secs > 0.0 => {
            if dt_secs.is_finite() && dt_secs > 0.0 {
                prev + dt_secs / (tau_secs + dt_secs) * (v - prev)
            } else {
                *bad_dt = true;
                v
            }
        }
        _ => v,
    }
}

/// Whether every component of `v` is finite.
#[inline]
pub(crate) fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// What the shared start of the update ([`begin_update`]) keeps in a gyro-integrating filter:
/// whether it has its first orientation, the time carried from skipped samples and its
/// counters, and its largest time step. [`gyro_bookkeeping!`] implements it for a filter
/// whose state has `initialised`, `pending_dt_secs` and `stats` and whose parameters have
/// `max_dt_secs`, as every one has.
pub(crate) trait GyroBookkeeping {
    /// Whether the first usable sample has set the orientation.
    fn initialised(&self) -> bool;
    /// The time of skipped samples carried to the next good one, seconds, and the counters.
    fn carried_and_stats(&mut self) -> (&mut f64, &mut FilterStats);
    /// The largest time step accepted, seconds.
    fn max_dt_secs(&self) -> f64;
}

/// Implement [`GyroBookkeeping`] for a filter with `state.initialised`,
/// `state.pending_dt_secs`, `state.stats` and `params.max_dt_secs`.
macro_rules! gyro_bookkeeping {
    ($filter:ty) => {
        impl $crate::filter::common::GyroBookkeeping for $filter {
            fn initialised(&self) -> bool {
                self.state.initialised
            }
            fn carried_and_stats(&mut self) -> (&mut f64, &mut $crate::filter::FilterStats) {
                (&mut self.state.pending_dt_secs, &mut self.state.stats)
            }
            fn max_dt_secs(&self) -> f64 {
                self.params.max_dt_secs
            }
        }
    };
}
pub(crate) use gyro_bookkeeping;

/// The two `OrientationFilter` readouts of a filter whose state keeps its orientation as
/// `state.earth_from_body` (NED) and its counters as `state.stats`; invoked inside the trait's
/// `impl` block.
macro_rules! state_readout {
    () => {
        fn earth_from_body(&self) -> nalgebra::UnitQuaternion<f64> {
            self.state.earth_from_body
        }

        fn stats(&self) -> $crate::filter::FilterStats {
            self.state.stats
        }
    };
}
pub(crate) use state_readout;

/// The start of every gyro-integrating filter's `update`, the same for each of them; the time
/// step to integrate over and the readings to use, or `None` when the sample ends here:
///
/// 1. A gyro reading with a non-finite component skips the sample, counted as
///    `skipped_non_finite`; its `dt_secs`, when usable and once the filter runs, is carried to
///    the next good sample (which integrates over both intervals).
/// 2. `screen` takes the accelerometer and magnetometer readings the filter will use, counting
///    those it rejects (after the gyro's check: a skipped sample is counted once). What counts
///    as usable is each filter's own choice.
/// 3. Before the first orientation `start` may set it from those readings: `true` ends the
///    sample there, counted as an update; `false` goes on with this sample.
/// 4. The step is `dt_secs` plus the carried time, unless `dt_secs` is not finite or ≤ 0, or
///    the step is longer than `max_dt_secs`: then the sample is skipped, counted as
///    `skipped_bad_dt` (the carried time is dropped with a long step).
#[inline]
pub(crate) fn begin_update<F: GyroBookkeeping, R>(
    filter: &mut F,
    dt_secs: f64,
    gyro_rad_per_s: &Vector3<f64>,
    screen: impl FnOnce(&mut F) -> R,
    start: impl FnOnce(&mut F, &R) -> bool,
) -> Option<(f64, R)> {
    if !finite(gyro_rad_per_s) {
        let initialised = filter.initialised();
        let (pending_dt_secs, stats) = filter.carried_and_stats();
        stats.skipped_non_finite += 1;
        if dt_secs.is_finite() && dt_secs > 0.0 && initialised {
            *pending_dt_secs += dt_secs;
        }
        return None;
    }
    let readings = screen(filter);
    if !filter.initialised() && start(filter, &readings) {
        filter.carried_and_stats().1.updates += 1;
        return None;
    }
    let max_dt_secs = filter.max_dt_secs();
    let (pending_dt_secs, stats) = filter.carried_and_stats();
    if !(dt_secs.is_finite() && dt_secs > 0.0) {
        stats.skipped_bad_dt += 1;
        return None;
    }
    let dt_secs = dt_secs + std::mem::take(pending_dt_secs);
    if dt_secs > max_dt_secs {
        stats.skipped_bad_dt += 1;
        return None;
    }
    Some((dt_secs, readings))
}

/// The screening of [`begin_update`] that Madgwick's filter and the ESKF share: the
/// accelerometer and magnetometer readings as unit vectors ([`unit()`]), the magnetometer's only
/// when it is used and not a stale repeat ([`stale_mag`]).
#[inline]
pub(crate) fn unit_readings(
    accel_m_per_s2: Option<Vector3<f64>>,
    mag_ut: Option<Vector3<f64>>,
    gyro_rad_per_s: &Vector3<f64>,
    (use_mag, ignore_repeated_mag): (bool, bool),
    last_mag_ut: &mut Option<Vector3<f64>>,
    stats: &mut FilterStats,
) -> (Option<Vector3<f64>>, Option<Vector3<f64>>) {
    let a = unit(accel_m_per_s2, &mut stats.rejected_accel);
    let stale = stale_mag(ignore_repeated_mag, gyro_rad_per_s, mag_ut, last_mag_ut);
    let m = if use_mag && !stale {
        unit(mag_ut, &mut stats.rejected_mag)
    } else {
        None
    };
    (a, m)
}

/// Angular rate above which a repeated magnetometer reading counts as stale, rad/s (≈ 3 °/s),
/// as in [`super::Mahony`].
pub(crate) const REPEATED_MAG_MIN_RATE_RAD_PER_S: f64 = 0.05;

/// Whether `mag_ut` repeats `last_mag_ut` bit for bit while the body turns (a stale
/// sample-and-hold reading); updates `last_mag_ut`.
#[inline]
pub(crate) fn stale_mag(
    enabled: bool,
    gyro_rad_per_s: &Vector3<f64>,
    mag_ut: Option<Vector3<f64>>,
    last_mag_ut: &mut Option<Vector3<f64>>,
) -> bool {
    let Some(m) = mag_ut else {
        return false;
    };
    let repeated = enabled
        && gyro_rad_per_s.norm_squared() > REPEATED_MAG_MIN_RATE_RAD_PER_S.powi(2)
        && last_mag_ut.is_some_and(|last| last.map(f64::to_bits) == m.map(f64::to_bits));
    *last_mag_ut = Some(m);
    repeated
}

/// The earth's z axis (NED: down) in the body frame of `earth_from_body`, `q⁻¹·(0, 0, 1)`: the
/// third row of q's rotation matrix, from the quaternion's components directly.
#[inline]
pub(crate) fn earth_z_in_body(earth_from_body: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = earth_from_body.quaternion();
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vector3::new(
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Smallest horizontal fraction of the unit field (`cos(dip)`, dip ≤ ≈ 84°) for which a filter
/// takes a heading from the magnetometer: nearer a magnetic pole the horizontal part is mostly
/// noise and the heading is left to the gyro.
pub(crate) const MIN_HORIZONTAL_FIELD: f64 = 0.1;

/// "Up" in NED: the direction the accelerometer reads at rest, `(0, 0, −1)`.
pub(crate) const UP_NED: Vector3<f64> = Vector3::new(0.0, 0.0, -1.0);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_pass_steps_by_dt_over_tau_plus_dt() {
        // α = dt/(τ + dt): from 0 towards 1 with τ = 0.49 s and dt = 0.01 s, a fiftieth of the
        // way; with τ = 0 the new value at once; with an unusable dt the new value, flagged.
        let mut bad = false;
        let step = low_pass(
            Some(Vector3::zeros()),
            Vector3::repeat(1.0),
            0.49,
            0.01,
            &mut bad,
        );
        assert!((step - Vector3::repeat(0.02)).amax() < 1e-15, "{step:?}");
        assert!(!bad);
        let v = Vector3::new(1.0, -2.0, 3.0);
        assert_eq!(low_pass(Some(Vector3::zeros()), v, 0.0, 0.01, &mut bad), v);
        assert_eq!(low_pass(None, v, 0.49, 0.01, &mut bad), v);
        assert!(!bad);
        assert_eq!(
            low_pass(Some(Vector3::zeros()), v, 0.49, f64::NAN, &mut bad),
            v
        );
        assert!(bad);
    }

    /// The least a filter needs for [`begin_update`].
    #[derive(Default)]
    struct Book {
        state: BookState,
        params: BookParams,
    }
    #[derive(Default)]
    struct BookState {
        initialised: bool,
        pending_dt_secs: f64,
        stats: FilterStats,
    }
    struct BookParams {
        max_dt_secs: f64,
    }
    impl Default for BookParams {
        fn default() -> Self {
            Self { max_dt_secs: 1.0 }
        }
    }
    gyro_bookkeeping!(Book);

    /// One sample through [`begin_update`], the start taking it when `take_start`; the screen
    /// counts the samples it saw.
    fn step(f: &mut Book, dt: f64, gyro: Vector3<f64>, take_start: bool) -> Option<f64> {
        begin_update(
            f,
            dt,
            &gyro,
            |f| f.state.stats.rejected_accel += 1,
            |f, ()| {
                f.state.initialised = true;
                take_start
            },
        )
        .map(|(dt, ())| dt)
    }

    #[test]
    fn begin_update_skips_counts_and_carries_in_order() {
        let (ok, nan) = (
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(f64::NAN, 0.0, 0.0),
        );
        let mut f = Book::default();
        // Before the start a skipped sample's time is not carried; no screening for it.
        assert_eq!(step(&mut f, 0.01, nan, true), None);
        assert_eq!(f.state.pending_dt_secs.to_bits(), 0.0_f64.to_bits());
        assert_eq!(f.state.stats.rejected_accel, 0);
        // The first good sample is the start's (an update).
        assert_eq!(step(&mut f, 0.0, ok, true), None);
        assert_eq!(f.state.stats.updates, 1);
        // Running: a skipped sample's time goes to the next good one.
        assert_eq!(step(&mut f, 0.01, nan, true), None);
        assert_eq!(step(&mut f, 0.02, ok, true), Some(0.01 + 0.02));
        // Unusable time steps, and a step over the maximum (which drops the carried time).
        assert_eq!(step(&mut f, 0.0, ok, true), None);
        assert_eq!(step(&mut f, f64::NAN, ok, true), None);
        assert_eq!(step(&mut f, 0.5, nan, true), None);
        assert_eq!(step(&mut f, 0.6, ok, true), None);
        assert_eq!(step(&mut f, 0.01, ok, true), Some(0.01));
        let s = f.state.stats;
        assert_eq!((s.skipped_non_finite, s.skipped_bad_dt), (3, 3));
        assert_eq!(
            s.rejected_accel, 6,
            "screened: every sample with a finite gyro"
        );
        assert_eq!(s.updates, 1, "begin_update counts only the start's sample");
    }

    #[test]
    fn a_start_that_declines_goes_on_with_the_sample() {
        let mut f = Book::default();
        assert_eq!(step(&mut f, 0.01, Vector3::zeros(), false), Some(0.01));
        assert!(f.state.initialised);
        assert_eq!(f.state.stats.updates, 0);
    }

    #[test]
    fn a_repeated_field_is_stale_only_while_turning() {
        let m = Some(Vector3::new(20.0, 0.0, 40.0));
        let (turning, still) = (Vector3::new(0.0, 0.0, 1.0), Vector3::zeros());
        let mut last = None;
        assert!(!stale_mag(true, &turning, m, &mut last), "first reading");
        assert!(stale_mag(true, &turning, m, &mut last));
        assert!(
            !stale_mag(true, &still, m, &mut last),
            "a still device repeats legitimately"
        );
        assert!(!stale_mag(false, &turning, m, &mut last), "switched off");
        assert!(!stale_mag(true, &turning, None, &mut last), "no reading");
        assert_eq!(last, m, "no reading keeps the last one");
    }
}
