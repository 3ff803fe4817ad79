//! The second-order Butterworth low-pass of [`Imulab`](super::Imulab)'s earth-frame accelerometer
//! ([`EarthLowPass`]) and its coefficients.

use nalgebra::{UnitQuaternion, Vector3};

/// Coefficients `(b0, a1, a2)` of the second-order Butterworth low-pass
/// `H(z) = b0·(1 + 2z⁻¹ + z⁻²)/(1 + a1·z⁻¹ + a2·z⁻²)` with delay `tau_secs` at 0 Hz (cut-off
/// `√2/τ`), discretised by the bilinear transform with prewarping at a step of `dt_secs`.
pub(super) fn butterworth_coefficients(tau_secs: f64, dt_secs: f64) -> (f64, f64, f64) {
    // The prewarped cut-off: K = tan(ω_c·dt/2), for a cut-off below the Nyquist frequency
    // (ω_c·dt/2 < π/2; capped at 1.5, where the filter all but passes its input, for a `τ`
    // shorter than the time step).
    let x = (0.5 * std::f64::consts::SQRT_2 / tau_secs * dt_secs).min(1.5);
    let k = if x.abs() < 0.01 {
        // tan's series to x⁷ (the next term, 62x⁹/2835, is below 2.2e-20 here).
        let x2 = x * x;
        x * (1.0 + x2 * (1.0 / 3.0 + x2 * (2.0 / 15.0 + x2 * (17.0 / 315.0))))
    } else {
        x.tan()
    };
    let k2 = k * k;
    let norm = (1.0 + std::f64::consts::SQRT_2 * k + k2).recip();
    (
        k2 * norm,
        2.0 * (k2 - 1.0) * norm,
        (1.0 - std::f64::consts::SQRT_2 * k + k2) * norm,
    )
}

/// The earth-frame low-pass of the specific force: a second-order Butterworth low-pass of
/// each component (the filter VQF uses for this, Laidig & Seel 2023), discretised by the
/// bilinear transform, after a running mean over the first `τ` seconds.
///
/// `τ` is the filter's delay at low frequencies (its group delay at 0 Hz): the cut-off is
/// `ω_c = √2/τ` rad/s. Against the first-order low-pass of the same delay it attenuates a
/// linear acceleration at `ω ≫ ω_c` by `(ω_c/ω)²` instead of `1/(ω·τ)` (on BROAD, with a
/// tilt correction that follows it, a mean inclination error of 0.78° against 0.82°; see
/// `BENCHMARKS.md`). The running mean gives a usable "up" from the first
/// readings (fast initial convergence); after `τ` seconds the filter starts in its steady
/// state for that mean. Every correction of the orientation turns the state too (`rotate`),
/// so it stays in the gyro-consistent earth frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EarthLowPass {
    /// `τ` and `dt` (seconds) the coefficients below are for (0 before the first reading).
    tau_secs: f64,
    dt_secs: f64,
    /// `H(z) = b0·(1 + 2z⁻¹ + z⁻²)/(1 + a1·z⁻¹ + a2·z⁻²)`.
    b0: f64,
    a1: f64,
    a2: f64,
    /// State of the transposed direct form II, m/s² (earth frame).
    s1: Vector3<f64>,
    s2: Vector3<f64>,
    /// Running mean of the readings before the filter starts, m/s², and its count and span.
    mean: Vector3<f64>,
    readings: u64,
    mean_secs: f64,
    running: bool,
}

impl EarthLowPass {
    /// Whether the running mean has ended and the Butterworth filter runs.
    pub fn running(&self) -> bool {
        self.running
    }

    /// Filter one earth-frame reading `x` taken `dt_secs` after the previous one, with delay
    /// `tau_secs` (> 0): the low-passed value.
    #[inline]
    pub fn update(&mut self, x: &Vector3<f64>, tau_secs: f64, dt_secs: f64) -> Vector3<f64> {
        // Time steps from timestamps differ in their last bits: recompute only for a change
        // that matters (a relative 1e-9 moves the coefficients by about as much).
        // (`τ` is a parameter: any change of it counts.)
        if (dt_secs - self.dt_secs).abs() > 1e-9 * dt_secs
            || tau_secs.to_bits() != self.tau_secs.to_bits()
        {
            self.set_coefficients(tau_secs, dt_secs);
        }
        if !self.running {
            self.readings += 1;
            self.mean_secs += dt_secs;
            self.mean += (x - self.mean) / self.readings as f64;
            if self.mean_secs >= tau_secs {
                // Steady state for a constant input c: y = c, s1 = c·(1 − b0), s2 = c·(b0 − a2).
                self.s1 = self.mean * (1.0 - self.b0);
                self.s2 = self.mean * (self.b0 - self.a2);
                self.running = true;
            }
            return self.mean;
        }
        let y = x * self.b0 + self.s1;
        self.s1 = x * (2.0 * self.b0) - y * self.a1 + self.s2;
        self.s2 = x * self.b0 - y * self.a2;
        y
    }

    /// Turn the filter's state (and its running mean) by `r`, as the frame it is in turns.
    #[inline]
    pub fn rotate(&mut self, r: &UnitQuaternion<f64>) {
        if self.running {
            let m = r.to_rotation_matrix();
            self.s1 = m * self.s1;
            self.s2 = m * self.s2;
        } else {
            self.mean = r * self.mean;
        }
    }

    #[cold]
    fn set_coefficients(&mut self, tau_secs: f64, dt_secs: f64) {
        (self.b0, self.a1, self.a2) = butterworth_coefficients(tau_secs, dt_secs);
        self.tau_secs = tau_secs;
        self.dt_secs = dt_secs;
    }
}
