//! Madgwick's gradient-descent orientation filter, 6D (IMU) and 9D (MARG).
//!
//! S. O. H. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
//! sensor arrays", report, University of Bristol, 2010; S. O. H. Madgwick, A. J. L. Harrison,
//! R. Vaidyanathan, "Estimation of IMU and MARG orientation using a gradient descent
//! algorithm", IEEE ICORR 2011. Equation numbers are the report's.
//!
//! Madgwick works in an earth frame with z up and the field's horizontal part along x, i.e.
//! North-West-Up; the filter runs there exactly as published (so that it can be compared with
//! other implementations term by term) and [`OrientationFilter::earth_from_body`] re-expresses
//! the result in NED (`ned_from_body = ned_from_nwu ⊗ nwu_from_body`, a fixed 180° turn about
//! north; the algorithm is equivariant under it, so nothing else changes). With
//! `q = (w, x, y, z) = nwu_from_body`, unit accelerometer `a` and magnetometer `m` (body):
//!
//! ```text
//! q̇_ω = ½ q ⊗ (0, ω)                                               (12)
//! h = q ⊗ (0, m) ⊗ q*,  b = (√(h_x² + h_y²), 0, h_z)               (45, 46)
//! f_g = [2(xz − wy) − a_x;  2(wx + yz) − a_y;  2(½ − x² − y²) − a_z]   (25)
//! f_b = [2b_x(½ − y² − z²) + 2b_z(xz − wy) − m_x;
//!        2b_x(xy − wz) + 2b_z(wx + yz) − m_y;
//!        2b_x(wy + xz) + 2b_z(½ − x² − y²) − m_z]                  (29)
//! ∇f = Jᵀ f  (J the Jacobian of f = [f_g; f_b], (26), (32); f_g alone in 6D)   (34)
//! q ← q + (q̇_ω − β ∇f / |∇f|) dt,   q ← q / |q|                    (33, 13)
//! ```
//!
//! `β` is the gyro measurement error the gradient step removes, rad/s. Without a usable
//! accelerometer reading (or when `∇f = 0`) the step is the gyro's alone; without a usable
//! magnetometer reading (or in 6D) `f_g` alone is used. There is no gyro-bias estimate (the
//! 2011 paper's bias compensation is not part of the standard filter).
//!
//! Parameters ([`MadgwickParams`]) and state ([`MadgwickState`]) are kept apart; there are no
//! derived coefficients.

use super::common::{begin_update, gyro_bookkeeping, unit_readings};
use super::params::{filter_params, repeated_mag_doc};
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    initial_earth_from_body,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

filter_params! {
    /// Parameters of [`Madgwick`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct MadgwickParams {
        /// Gain `β`: the rate at which the gradient step pulls the orientation towards the
        /// accelerometer (and magnetometer), Madgwick's `√(3/4)·ω̃_β` for a gyro error `ω̃_β`
        /// (the gyro error it removes). Small: smooth, slow to correct drift and the start;
        /// large: follows noise and linear acceleration. Default 0.041 (Madgwick's report's
        /// MARG value; it gives 0.033 for the IMU case).
        #[param(unit = "rad/s", min = 0.0, max = 10.0)]
        pub beta_rad_per_s: f64 = 0.041,
        /// The magnetometer corrects the heading when a reading is given (9D, MARG); off: the
        /// 6D (IMU) filter, whose heading drifts freely. Default on.
        #[param(flag)]
        pub use_mag: bool = true,
        #[param(max_dt)]
        pub max_dt_secs: f64 = 1.0,
        #[doc = repeated_mag_doc!()]
        #[param(flag)]
        pub ignore_repeated_mag: bool = true,
    }
}

/// The evolving state of [`Madgwick`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MadgwickState {
    /// Orientation estimate in Madgwick's own earth frame, `nwu_from_body` (North-West-Up).
    pub nwu_from_body: UnitQuaternion<f64>,
    /// Whether the first usable sample has set the orientation.
    pub initialised: bool,
    /// Time of samples skipped for a non-finite gyro, seconds, added to the next good sample.
    pub pending_dt_secs: f64,
    /// The last magnetometer reading given, µT (for `ignore_repeated_mag`).
    pub last_mag_ut: Option<Vector3<f64>>,
    /// Squared norm of the last normalised gradient step's objective `|f|²` (0 without a
    /// correction), dimensionless: how far the measurements are from the model (the internals
    /// show its square root, `objective_norm`; the square root is taken only then).
    pub objective_norm_sq: f64,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

impl Default for MadgwickState {
    fn default() -> Self {
        Self {
            nwu_from_body: UnitQuaternion::identity(),
            initialised: false,
            pending_dt_secs: 0.0,
            last_mag_ut: None,
            objective_norm_sq: 0.0,
            stats: FilterStats::default(),
        }
    }
}

/// Madgwick's gradient-descent filter (see the module docs).
///
/// The first sample with a usable accelerometer initialises the orientation from
/// accelerometer and magnetometer ([`initial_earth_from_body`]); without one the filter starts
/// at identity (NED) and integrates. Bad input is skipped and counted as in
/// [`super::Mahony`], never a panic.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Madgwick {
    params: MadgwickParams,
    state: MadgwickState,
}

impl Madgwick {
    /// A filter with validated parameters.
    pub fn new(params: MadgwickParams) -> Result<Self, FilterError> {
        params.check()?;
        Ok(Self {
            params,
            state: MadgwickState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MadgwickParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &MadgwickState {
        &self.state
    }

    /// Set the orientation, `earth_from_body` in NED; marks the filter initialised.
    pub fn set_earth_from_body(&mut self, earth_from_body: UnitQuaternion<f64>) {
        self.state.nwu_from_body = turn_about_north(&earth_from_body);
        self.state.initialised = true;
    }
}

/// `ned_from_nwu ⊗ q` (and, the turn being its own inverse up to sign, `nwu_from_ned ⊗ q`):
/// `ned_from_nwu` is 180° about north, the quaternion (0, 1, 0, 0).
fn turn_about_north(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    UnitQuaternion::new_unchecked(Quaternion::new(-x, w, -z, y))
}

/// Largest `|ε|` of the final normalisation's series ([`normalise_step`]): the first term
/// left out, `231/1024·ε⁶`, is below `3e-19` there (exact to rounding). `|ε| ≤ 2β·dt`
/// (8.2·10⁻⁴ at the defaults and 100 Hz).
const NORMALISATION_SERIES_MAX: f64 = 1e-3;

/// One step of Madgwick's filter on `q = nwu_from_body` (w, x, y, z): the new orientation,
/// normalised, and the squared objective `|f|²` (0 without a correction); `None` when the step
/// is not finite. `a` and `m` are unit vectors (body frame).
///
/// The gradient is not summed from the Jacobian's 24 entries: for a unit `q`, `∇f = Jᵀ f` is
/// `2q ⊗ (σ, τ)` with
///
/// ```text
/// τ = v × a + w × m,    σ = f_g·v + f_b·w − (f_3 + b_x·f_4 + b_z·f_6)
/// ```
///
/// (`v = q*⊗(0,0,1)⊗q`, `w = q*⊗b⊗q` the modelled directions in the body frame). Why: along a
/// tangent direction `q ⊗ (0, e)` the model `v(q)` moves by `2 v × e`, and along `q` itself
/// by `2v` (it is quadratic in `q`), so `Jᵀ f` has the components `2 f·v` on `q` and
/// `2 (f_g × v + f_b × w)` on the tangents, `f_g × v = v × a`, `f_b × w = w × m`; the
/// published Jacobians (26), (32) differ from those of the homogeneous quadratic forms by
/// `−2q` in each row that has a constant ½ (rows 3, 4 and 6, weighted 1, `b_x`, `b_z`),
/// hence the last term of `σ`. With unit vectors `f_g·v = ½|f_g|²` and `f_b·w = 1 − w·m`;
/// with `w = b_x·r + b_z·v` (`r` the first row of q's rotation matrix) `σ` is linear in
/// `b_x = √(1 − b_z²)`, so all of it but a last multiply-add is formed while the square root
/// is taken. Equal to the component sums to rounding (a test compares them with the report's
/// Jacobians). The dependency chain from one sample's `q` to the next is then
/// `q → b_z → √ → σ → |(σ, τ)| → √, ÷ → q'`.
///
/// The step (33) is then `q' = u − λ·q ⊗ (σ, τ)` with the gyro step `u = q ⊗ (1, ω·dt/2)`
/// (12, 13) and `λ = β·dt/|(σ, τ)|`; its normalisation is [`normalise_step`].
#[inline]
fn madgwick_step(
    q: &Quaternion<f64>,
    g: &Vector3<f64>,
    a: Option<Vector3<f64>>,
    m: Option<Vector3<f64>>,
    beta: f64,
    dt: f64,
) -> Option<(Quaternion<f64>, f64)> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    // (12), (13): u = q + ½ q ⊗ (0, ω)·dt = q ⊗ (1, h), h = ω·dt/2.
    let h = g * (0.5 * dt);
    let u = Quaternion::new(
        w - (x * h.x + y * h.y + z * h.z),
        x + (w * h.x + y * h.z - z * h.y),
        y + (w * h.y - x * h.z + z * h.x),
        z + (w * h.z + x * h.y - y * h.x),
    );
    let Some(a) = a else {
        return normalise_step(&u, &u, 0.0, 0.0, u.norm_squared()).map(|q| (q, 0.0));
    };
    // (25): v = 2(xz − wy), 2(wx + yz), 2(½ − x² − y²), the earth's "up" in the body frame
    // (the third row of q's rotation matrix); f_g = v − a.
    let v = Vector3::new(
        2.0 * (x * z - w * y),
        2.0 * (w * x + y * z),
        2.0 * (0.5 - x * x - y * y),
    );
    let f_g = v - a;
    let ff_g = f_g.norm_squared();
    let half_ff_g = 0.5 * ff_g;
    let va = v.cross(&a);
    let (sigma, tau, ff) = if let Some(m) = m {
        // (45), (46): the field in the earth frame, its horizontal part put on x: b_z = h_z = v·m,
        // and as h is a unit vector (q and m are), b_x = √(1 − b_z²) (clamped: rounding may
        // take b_z² past 1).
        let bz = v.dot(&m);
        let bx_sq = (1.0 - bz * bz).max(0.0);
        // The first row of q's rotation matrix, r: h_x = r·m, and w = b_x·r + b_z·v.
        let r = Vector3::new(
            2.0 * (0.5 - y * y - z * z),
            2.0 * (x * y - w * z),
            2.0 * (w * y + x * z),
        );
        let hx_m = r.dot(&m);
        // σ = σ0 + b_x·σ1 (b_x² = 1 − b_z²): f_b·w = b_x² − b_x·h_x, and
        // f_3 + b_x·f_4 + b_z·f_6 with f_4 = b_x·r_x + b_z·v_x − m_x, f_6 = b_x·r_z + b_z·v_z − m_z.
        // τ from w itself (its form linear in b_x takes more operations and measured slower).
        let sigma0 = (half_ff_g - f_g.z) + bx_sq * (1.0 - r.x) - bz * (bz * v.z - m.z);
        let sigma1 = (m.x - hx_m) - bz * (v.x + r.z);
        let bx = bx_sq.sqrt();
        // |f_b|² = 2(1 − w·m) = 2(b_x² − b_x·h_x) (≥ 0 but for rounding).
        let ff_b = 2.0 * (bx_sq - bx * hx_m).max(0.0);
        let w_body = r * bx + v * bz;
        (sigma0 + bx * sigma1, va + w_body.cross(&m), ff_g + ff_b)
    } else {
        // 6D: f_g·v = ½|f_g|², and only row 3 has a constant.
        (half_ff_g - f_g.z, va, ff_g)
    };
    let norm_sq = sigma * sigma + tau.norm_squared();
    // (33): the normalised gradient step; none when the gradient vanishes.
    if norm_sq > 0.0 && norm_sq.is_finite() {
        let step = beta * dt;
        let lambda = step / norm_sq.sqrt();
        // q ⊗ (σ, τ), whose norm is |(σ, τ)| (q a unit quaternion).
        let d = q * Quaternion::from_parts(sigma, tau);
        // u·d = (1, h)·(σ, τ) for a unit q.
        let p = sigma + h.dot(&tau);
        normalise_step(&u, &d, lambda, p, u.norm_squared() + step * step).map(|q| (q, ff))
    } else {
        normalise_step(&u, &u, 0.0, 0.0, u.norm_squared()).map(|q| (q, 0.0))
    }
}

/// `(u − κ·s)/|u − κ·s|` given `p = u·s` and `n0 = |u|² + κ²|s|²` (known before `κ`, as the
/// step `κ·|s| = β·dt` is): `|u − κ·s|² = n0·(1 + ε)` with `ε = −2κ·p/n0`, so the result is
/// `(u − κ·s)·c0·(1 + ε)^(−½)` with `c0 = 1/√n0`, computed while the gradient still is, and the
/// binomial series of `(1 + ε)^(−½)` to `ε⁵`, a polynomial in `κ` ([`NORMALISATION_SERIES_MAX`];
/// beyond the series' range, `1/|u − κ·s|` directly). `None` when the result is not finite.
#[inline]
fn normalise_step(
    u: &Quaternion<f64>,
    s: &Quaternion<f64>,
    kappa: f64,
    p: f64,
    n0: f64,
) -> Option<Quaternion<f64>> {
    let c0 = n0.sqrt().recip();
    let t = -2.0 * p * c0 * c0;
    let eps = kappa * t;
    let q = u - s * kappa;
    let c = if eps.abs() <= NORMALISATION_SERIES_MAX {
        // c0·(1 + ε)^(−½) = c0·Σ b_k·ε^k as c0 + Σ d_k·κ^k, d_k = c0·b_k·t^k, in Estrin's
        // scheme in κ: the coefficients do not wait for κ.
        let t2 = t * t;
        let (d1, d2) = (c0 * t * -0.5, c0 * t2 * (3.0 / 8.0));
        let (d3, d4) = (d1 * t2 * (5.0 / 8.0), d2 * t2 * (35.0 / 48.0));
        let d5 = d3 * t2 * (63.0 / 80.0);
        let k2 = kappa * kappa;
        (c0 + kappa * d1) + k2 * (d2 + kappa * d3) + (k2 * k2) * (d4 + kappa * d5)
    } else {
        q.norm_squared().sqrt().recip()
    };
    (c.is_finite() && c > 0.0).then(|| q * c)
}

gyro_bookkeeping!(Madgwick);

impl OrientationFilter for Madgwick {
    fn reset(&mut self) {
        self.state = MadgwickState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let (dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut) = input.parts();
        let Some((dt_secs, (a, m))) = begin_update(
            self,
            dt_secs,
            &gyro_rad_per_s,
            |f| {
                let st = &mut f.state;
                unit_readings(
                    accel_m_per_s2,
                    mag_ut,
                    &gyro_rad_per_s,
                    (f.params.use_mag, f.params.ignore_repeated_mag),
                    &mut st.last_mag_ut,
                    &mut st.stats,
                )
            },
            |f, &(a, m)| {
                f.state.initialised = true;
                a.and_then(|a| initial_earth_from_body(a, m))
                    .map(|q0| f.state.nwu_from_body = turn_about_north(&q0))
                    .is_some()
            },
        ) else {
            return;
        };
        let st = &mut self.state;
        // The magnetometer term needs the accelerometer's (as in Madgwick's MARG update).
        let m = if a.is_some() { m } else { None };
        if let Some((q, objective_sq)) = madgwick_step(
            st.nwu_from_body.quaternion(),
            &gyro_rad_per_s,
            a,
            m,
            self.params.beta_rad_per_s,
            dt_secs,
        ) {
            st.nwu_from_body = UnitQuaternion::new_unchecked(q);
            st.objective_norm_sq = objective_sq;
            st.stats.updates += 1;
        } else {
            st.stats.skipped_non_finite += 1;
        }
    }

    fn earth_from_body(&self) -> UnitQuaternion<f64> {
        turn_about_north(&self.state.nwu_from_body)
    }

    fn stats(&self) -> FilterStats {
        self.state.stats
    }

    fn internals(&self) -> FilterInternals {
        FilterInternals {
            scalars: vec![
                ("beta_rad_per_s", self.params.beta_rad_per_s),
                ("objective_norm", self.state.objective_norm_sq.sqrt()),
            ],
            ..FilterInternals::default()
        }
    }

    fn parameters(&self) -> Vec<ParamInfo> {
        self.params.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), FilterError> {
        self.params.set(name, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::EarthFrame;

    #[test]
    fn the_turn_about_north_is_the_nwu_frame_change() {
        let q = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.2);
        assert!(turn_about_north(&q).angle_to(&EarthFrame::Nwu.to_ned(q)) < 1e-12);
        assert!(turn_about_north(&q).angle_to(&EarthFrame::Nwu.from_ned(q)) < 1e-12);
    }

    /// Madgwick's step as the report writes it: f (25), (29), the Jacobians (26), (32) entry by
    /// entry, `∇f = Jᵀ f`, `q + (q̇_ω − β·∇f/|∇f|)·dt` divided by its norm.
    fn textbook_step(
        q: &Quaternion<f64>,
        g: &Vector3<f64>,
        a: &Vector3<f64>,
        m: Option<&Vector3<f64>>,
        beta: f64,
        dt: f64,
    ) -> Quaternion<f64> {
        let (q1, q2, q3, q4) = (q.w, q.i, q.j, q.k);
        let mut f = vec![
            2.0 * (q2 * q4 - q1 * q3) - a.x,
            2.0 * (q1 * q2 + q3 * q4) - a.y,
            2.0 * (0.5 - q2 * q2 - q3 * q3) - a.z,
        ];
        let mut j = vec![
            [-2.0 * q3, 2.0 * q4, -2.0 * q1, 2.0 * q2],
            [2.0 * q2, 2.0 * q1, 2.0 * q4, 2.0 * q3],
            [0.0, -4.0 * q2, -4.0 * q3, 0.0],
        ];
        if let Some(m) = m {
            let h = q * Quaternion::from_imag(*m) * q.conjugate();
            let (bx, bz) = ((h.i * h.i + h.j * h.j).sqrt(), h.k);
            f.extend([
                2.0 * bx * (0.5 - q3 * q3 - q4 * q4) + 2.0 * bz * (q2 * q4 - q1 * q3) - m.x,
                2.0 * bx * (q2 * q3 - q1 * q4) + 2.0 * bz * (q1 * q2 + q3 * q4) - m.y,
                2.0 * bx * (q1 * q3 + q2 * q4) + 2.0 * bz * (0.5 - q2 * q2 - q3 * q3) - m.z,
            ]);
            j.extend([
                [
                    -2.0 * bz * q3,
                    2.0 * bz * q4,
                    -4.0 * bx * q3 - 2.0 * bz * q1,
                    -4.0 * bx * q4 + 2.0 * bz * q2,
                ],
                [
                    -2.0 * bx * q4 + 2.0 * bz * q2,
                    2.0 * bx * q3 + 2.0 * bz * q1,
                    2.0 * bx * q2 + 2.0 * bz * q4,
                    -2.0 * bx * q1 + 2.0 * bz * q3,
                ],
                [
                    2.0 * bx * q3,
                    2.0 * bx * q4 - 4.0 * bz * q2,
                    2.0 * bx * q1 - 4.0 * bz * q3,
                    2.0 * bx * q2,
                ],
            ]);
        }
        let mut s = [0.0; 4];
        for (row, fi) in j.iter().zip(&f) {
            for (sk, jk) in s.iter_mut().zip(row) {
                *sk += jk * fi;
            }
        }
        let s = Quaternion::new(s[0], s[1], s[2], s[3]);
        let q_dot = q * Quaternion::from_imag(*g) * 0.5 - s * (beta / s.norm());
        let next = q + q_dot * dt;
        next / next.norm()
    }

    /// A small deterministic generator of values in [−1, 1) (xorshift64).
    struct Values(u64);
    impl Values {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn vector(&mut self) -> Vector3<f64> {
            Vector3::new(self.next(), self.next(), self.next())
        }
    }

    #[test]
    fn the_step_agrees_with_the_textbook_gradient_and_normalisation() {
        let mut r = Values(0x9e37_79b9_7f4a_7c15);
        // Measurements from far off the model down to 10⁻⁴ from it; β·dt inside the
        // normalisation series' range (2β·dt < 10⁻³) and beyond it (2β·dt = 10⁻²).
        let mut worst = 0.0_f64;
        for &noise in &[1.0, 0.1, 1e-2, 1e-3, 1e-4] {
            for &(beta, dt) in &[(0.041, 0.01), (0.5, 0.01), (0.041, 0.002)] {
                for _ in 0..200 {
                    let q = Quaternion::new(r.next(), r.next(), r.next(), r.next()).normalize();
                    let gyro = r.vector() * 3.0;
                    let rot = UnitQuaternion::new_unchecked(q);
                    let up = rot.inverse_transform_vector(&Vector3::z());
                    let field = rot.inverse_transform_vector(&Vector3::new(0.45, 0.0, 0.89));
                    let a = (up + r.vector() * noise).normalize();
                    let m = (field + r.vector() * noise).normalize();
                    for m in [None, Some(m)] {
                        let (ours, _) =
                            madgwick_step(&q, &gyro, Some(a), m, beta, dt).expect("a finite step");
                        let reference = textbook_step(&q, &gyro, &a, m.as_ref(), beta, dt);
                        // Both form f from differences of unit vectors, so the gradient's
                        // direction carries a rounding error ≈ 10⁻¹⁶/|f| in either; the step
                        // β·dt turns it into a difference of the results.
                        let d = (ours - reference).norm();
                        worst = worst.max(d / (2e-15 + 1e-14 * beta * dt / noise));
                        assert!((ours.norm() - 1.0).abs() < 1e-15, "|q| = {}", ours.norm());
                    }
                }
            }
        }
        println!("largest difference from the textbook step, in units of its bound: {worst:.3}");
        assert!(
            worst < 1.0,
            "differs by {worst:.3} times the rounding bound"
        );
    }

    #[test]
    fn the_normalisation_is_exact_to_rounding_at_its_series_boundary() {
        let u = Quaternion::new(0.9, -0.3, 0.2, 0.25);
        let s = Quaternion::new(0.1, 0.4, -0.7, 0.3);
        let p = u.dot(&s);
        // ε = −2κ·p/n0 just inside and just outside the series' range, both signs, with
        // n0 = |u|² + κ²|s|² (κ found by fixed-point iteration).
        for &eps in &[0.99e-3, -0.99e-3, 1.01e-3, -1.01e-3, 1e-6, 0.0] {
            let mut kappa = 0.0;
            for _ in 0..60 {
                kappa = -eps * (u.norm_squared() + kappa * kappa * s.norm_squared()) / (2.0 * p);
            }
            let n0 = u.norm_squared() + kappa * kappa * s.norm_squared();
            let ours = normalise_step(&u, &s, kappa, p, n0).expect("finite");
            let q = u - s * kappa;
            let reference = q / q.norm();
            let d = (ours - reference).norm();
            assert!(d < 3e-16, "ε = {eps}: differs by {d:e}");
        }
    }
}
