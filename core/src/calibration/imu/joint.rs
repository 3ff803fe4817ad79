//! The guided fit of both sensors at once, with each still attitude's gravity direction as an
//! unknown of its own (errors in variables).
//!
//! A still mean's noise is three-dimensional: its norm is what the accelerometer's nine
//! parameters are fitted to, and its direction is what the turns are compared with. Fitting the
//! norms, and then comparing the turns with the noisy directions, uses the accelerometer's
//! noise twice and the transverse two thirds of each mean only as noise in the turns. Here the
//! true direction `u_k` of every attitude is estimated with the sensors' parameters: each still
//! mean must be `g·u_k` once calibrated (three residuals, weighted by the mean's own standard
//! deviation), and each turn must carry `u_{k−1}` into `u_k` (weighted by the gyro's angle
//! random walk over the turn). With the noise densities measured on the still intervals, that
//! is the maximum-likelihood fit of the model to Gaussian white noise.

use std::cell::RefCell;

use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};

use super::lm;

/// `T_a·K_a` and `b_a` from the accelerometer's nine parameters.
type AccelModel = fn(&DVector<f64>) -> (Matrix3<f64>, Vector3<f64>);

/// The gyro parameters the turns were last integrated with, and those turns.
type TurnCache = Option<(DVector<f64>, Vec<UnitQuaternion<f64>>)>;

/// The data of the joint fit.
pub(super) struct JointProblem<'a> {
    /// Each still interval's mean raw accelerometer reading, m/s².
    pub accel_means: &'a [Vector3<f64>],
    /// The standard deviation of each mean's components, m/s².
    pub accel_mean_sigma: &'a [f64],
    /// Gravity's magnitude, m/s².
    pub gravity_m_per_s2: f64,
    /// Per turn: the index of the still interval before it (the one after is the next) and the
    /// standard deviation of the angle the gyro's white noise adds to it, rad.
    pub turns: &'a [(usize, f64)],
    /// The turns integrated with a gyro matrix, in the order of `turns`.
    pub integrate: &'a dyn Fn(&Matrix3<f64>) -> Vec<UnitQuaternion<f64>>,
    /// `T_a·K_a` and `b_a` from the accelerometer's nine parameters.
    pub accel_model: AccelModel,
    /// `T_g·K_g` from the gyro's nine parameters.
    pub gyro_model: fn(&DVector<f64>) -> Matrix3<f64>,
}

/// Two unit vectors perpendicular to `u` and to each other.
fn tangent_basis(u: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if u.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = u.cross(&helper).normalize();
    (e1, u.cross(&e1))
}

/// Fit the eighteen parameters (accelerometer's nine, then the gyro's) and every attitude's
/// gravity direction, from `accel_start` and `gyro_start` and the directions those give; the
/// solution's parameters are the eighteen followed by two tangent offsets per attitude.
pub(super) fn fit(
    problem: &JointProblem<'_>,
    accel_start: &DVector<f64>,
    gyro_start: &DVector<f64>,
) -> Option<lm::Solution> {
    let (m0, b0) = (problem.accel_model)(accel_start);
    let up0: Vec<Vector3<f64>> = problem
        .accel_means
        .iter()
        .map(|a| (m0 * (a - b0)).normalize())
        .collect();
    let bases: Vec<(Vector3<f64>, Vector3<f64>)> = up0.iter().map(tangent_basis).collect();
    let poses = up0.len();
    let g = problem.gravity_m_per_s2;
    // The turns depend on the gyro's nine parameters only: the Jacobian's other columns, and
    // the steps that leave them unchanged, reuse the last integration.
    let cache: RefCell<TurnCache> = RefCell::new(None);
    let residuals = |p: &DVector<f64>| -> DVector<f64> {
        let (m, b) = (problem.accel_model)(&p.rows(0, 9).into_owned());
        let pg = p.rows(9, 9).into_owned();
        let up: Vec<Vector3<f64>> = (0..poses)
            .map(|k| {
                let (e1, e2) = bases[k];
                (up0[k] + e1 * p[18 + 2 * k] + e2 * p[19 + 2 * k]).normalize()
            })
            .collect();
        let mut r = Vec::with_capacity(3 * poses + 2 * problem.turns.len());
        for (k, a) in problem.accel_means.iter().enumerate() {
            let d = (m * (a - b) - up[k] * g) / problem.accel_mean_sigma[k];
            r.extend_from_slice(&[d.x, d.y, d.z]);
        }
        let mut cached = cache.borrow_mut();
        let fresh = cached.as_ref().is_none_or(|(at, _)| *at != pg);
        if fresh {
            let turns = (problem.integrate)(&(problem.gyro_model)(&pg));
            *cached = Some((pg, turns));
        }
        let turns = cached.as_ref().map_or(&[][..], |(_, t)| t.as_slice());
        // Two residuals a turn: the difference of two unit vectors lies, to first order, in
        // the plane perpendicular to them (a third would add a degree of freedom with no
        // noise in it, and shrink the standard deviations).
        for (turn, &(k, sigma)) in turns.iter().zip(problem.turns) {
            let d = (up[k + 1] - turn.inverse_transform_vector(&up[k])) / sigma;
            let (e1, e2) = bases[k + 1];
            r.extend_from_slice(&[d.dot(&e1), d.dot(&e2)]);
        }
        DVector::from_vec(r)
    };
    let start = DVector::from_iterator(
        18 + 2 * poses,
        accel_start
            .iter()
            .chain(gyro_start.iter())
            .copied()
            .chain(std::iter::repeat_n(0.0, 2 * poses)),
    );
    lm::solve(start, &residuals, 100)
}
