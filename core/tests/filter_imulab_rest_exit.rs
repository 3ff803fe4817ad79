//! imulab's gyro-bias estimate across the end of a rest (`rest_commit_delay_secs`): the rest
//! detector sees a rest end only once the gyro has moved away from its low-pass by its
//! threshold (2 °/s), so the readings it still calls rest carry the start of the motion. Used
//! as bias measurements at once, they moved the estimate by far more than the gyro's noise
//! allows; held back by the delay and dropped when the rest ends, they do not. The truth is the
//! simulator's bias, on the sweep's slow cells with rests (2.5 s at 0, 30 and 60 s; seed sets 0 and 1).

use imulab_core::filter::{Imulab, ImulabParams, OrientationFilter, feed_sample};
use imulab_core::sim::grades::{CLEAN, SensorGrade, cell_config_in_set, grade};
use imulab_core::sim::simulate;

/// For each rest the filter detects: the bias estimate's error (°/s, norm) at its last sample
/// with the body still and at the first sample it no longer calls rest, and the true rate then
/// (°/s).
fn rest_exits(g: &SensorGrade, set: u64, delay_secs: f64) -> Vec<(f64, f64, f64)> {
    let config = cell_config_in_set(g, "slow-rests", set).expect("a sweep cell");
    let out = simulate(&config).expect("simulated");
    let p = ImulabParams {
        rest_commit_delay_secs: delay_secs,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(p).expect("valid parameters");
    let mut prev = None;
    let mut last_at_rest = None;
    let mut exits = Vec::new();
    let truth = out
        .truth
        .gyro_bias_series_rad_per_s
        .iter()
        .zip(&out.truth.angular_velocity_rad_per_s);
    for (s, (bias, rate)) in out.samples.iter().zip(truth) {
        feed_sample(&mut f, s, &mut prev);
        let internals = f.internals();
        let error = internals
            .gyro_bias_rad_per_s
            .map_or(f64::NAN, |b| (b - bias).norm().to_degrees());
        if internals.rest == Some(true) {
            // The body still: the motion that ends the rest has not begun.
            if rate.norm() < 1e-6 {
                last_at_rest = Some(error);
            }
        } else if let Some(before) = last_at_rest.take() {
            exits.push((before, error, rate.norm().to_degrees()));
        }
    }
    exits
}

/// Measured (seed sets 0 and 1): with the delay each exit moves the estimate's error by at most
/// 0.0023 °/s on both grades; without it, from 0.0003–0.008 to 0.032–0.067 °/s at the starting
/// rests (0.0115 → 0.0131 at the industrial grade's later one): ten times the error the rest had
/// left.
#[test]
fn a_rest_ending_does_not_move_the_bias_estimate() {
    let industrial = grade("industrial").expect("a sweep grade");
    for g in [&CLEAN, industrial] {
        let delay = ImulabParams::default().rest_commit_delay_secs;
        let exits: Vec<_> = (0..2).flat_map(|set| rest_exits(g, set, delay)).collect();
        // At least the starting rest of each seed set (the detector misses many later ones:
        // its low-pass takes over a second to settle after motion).
        assert!(exits.len() >= 2, "{}: {} rests ended", g.name, exits.len());
        for &(before, after, rate) in &exits {
            // The rest was found by the motion, which has begun.
            assert!(rate > 1.0, "{}: exit at {rate:.2} °/s", g.name);
            assert!(
                (after - before).abs() < 0.005,
                "{}: bias error {before:.4} → {after:.4} °/s across a rest's end",
                g.name
            );
        }
        // The effect the delay removes: used at once, the readings of the motion's start move
        // the estimate across at least one exit.
        let jumps: Vec<f64> = (0..2)
            .flat_map(|set| rest_exits(g, set, 0.0))
            .map(|(before, after, _)| after - before)
            .collect();
        assert!(
            jumps.iter().any(|&j| j > 0.02),
            "{}: without the delay {jumps:?}",
            g.name
        );
    }
}
