//! The guided IMU calibration's session layouts compared on the simulator: the figures of the
//! pose plan's docs ([`imulab_core::calibration::imu::plan`]) and of the accuracy the guided
//! fit reaches (`core/tests/calibration_imu.rs`, `docs/imu_calibration.md`).
//!
//! ```text
//! cargo run --release -p imulab_core --example imu_cal_plan -- [--seeds A-B] [--per-seed]
//! ```
//! Every layout is simulated with the MPU-6050 grade (`sim::grades`) at 100 Hz on PRNG seeds
//! `A`–`B` (1–16 by default, the seeds the plan's hold was chosen on; the tests' held-out
//! seeds are 101–124), calibrated with `calibration::imu::calibrate_imu` and its default
//! options, and scored against the simulator's truth (`core/tests/imu_cal_truth/`; the gyro
//! bias's truth is its mean over the still samples, which is what a constant bias can be).
//! The layouts: the pose plan (`GuidedSession::planned()`, a hand's misses and yaw added) with
//! 12, 16, 20 and 24 poses held for two-minute sessions (the plan repeated past twelve), the
//! plan as the app asks for it (12 held `plan::HOLD_SECS`), 12 held 3 s, and the random
//! session (`GuidedSession::default()`: 16 random attitudes of 4.5 s).
//!
//! Per layout it prints the largest and median accelerometer and gyro scale errors over the
//! seeds (each session's largest axis), the RMS scale error over the seeds and the three axes
//! against the fit's mean σ, the largest accelerometer bias, gyro bias and misalignment errors,
//! on how many sessions every target is met (accelerometer bias 1 mg and scale 0.05 %, gyro
//! bias 0.01 °/s, scale 0.05 % and misalignment 0.05°), the range of each session's largest
//! gyro scale σ and of the fit's `turned_rad` over the seeds and axes, and the range of each
//! session's largest σ of a parameter the fit writes, as a share of the reading it corrects
//! (`ImuCalibration::largest_sigma`, what `ImuCalibOptions::max_sigma` bounds: the scales, the
//! angles in rad, the accelerometer bias over g; sessions it refuses are printed as not
//! calibrated). Then the turn about
//! each body axis over one pass of the plan without a hand's errors, as the fit counts it
//! (`calibration::imu::observed_turns` on `plan::ideal_pass`). `--per-seed` also prints
//! each session's largest accelerometer / gyro scale errors and largest scale σ. The RMS σ
//! printed is the root mean square of the fit's per-axis σ.

#[path = "../tests/imu_cal_truth/mod.rs"]
mod truth;

use imulab_core::calibration::imu::{
    ImuCalibOptions, ImuCalibration, calibrate_imu, observed_turns, plan,
};
use imulab_core::sim::grades::grade;
use imulab_core::sim::{GuidedSession, SimConfig, SimOutput};
use nalgebra::Vector3;

/// The targets: accelerometer bias (mg), accelerometer scale, gyro bias (°/s), gyro scale
/// (relative), gyro misalignment (degrees).
const TARGETS: (f64, f64, f64, f64, f64) = (1.0, 5e-4, 0.01, 5e-4, 0.05);

/// A session layout under comparison.
struct Layout {
    name: String,
    session: GuidedSession,
}

/// The planned session with `poses` attitudes (the first rest included) held `hold_secs`.
fn planned(poses: usize, hold_secs: f64) -> Layout {
    let session = GuidedSession {
        poses: poses - 1,
        hold_secs,
        ..GuidedSession::planned()
    };
    Layout {
        name: format!(
            "plan, {poses} poses (a rest of {} s, then {} held {hold_secs} s): {:.1} s",
            session.initial_rest_secs,
            poses - 1,
            session.duration_secs()
        ),
        session,
    }
}

fn layouts() -> Vec<Layout> {
    let app = GuidedSession::planned();
    let random = GuidedSession::default();
    vec![
        planned(12, 7.8),
        planned(16, 5.0),
        planned(20, 3.5),
        planned(24, 2.5),
        planned(12, 3.0),
        Layout {
            name: format!(
                "plan as the app asks, {} poses (a rest of {} s, then {} held {} s): {:.1} s",
                app.poses + 1,
                app.initial_rest_secs,
                app.poses,
                app.hold_secs,
                app.duration_secs()
            ),
            session: app,
        },
        Layout {
            name: format!(
                "random, a rest of {} s, then {} random attitudes held {} s: {:.1} s",
                random.initial_rest_secs,
                random.poses,
                random.hold_secs,
                random.duration_secs()
            ),
            session: random,
        },
    ]
}

/// One session's scores.
struct Scored {
    seed: u64,
    errors: truth::CalErrors,
    axes: truth::AxisScaleErrors,
    accel_scale_sigma: Vector3<f64>,
    gyro_scale_sigma: Vector3<f64>,
    turned_rad: Vector3<f64>,
    /// The largest σ of a parameter the fit writes, as a share of the reading it corrects.
    largest_sigma: f64,
}

/// The gyro bias's truth: its mean over the still samples the fit used.
fn still_mean_bias(cal: &ImuCalibration, out: &SimOutput) -> Vector3<f64> {
    let (sum, n) = cal
        .still_intervals
        .iter()
        .flat_map(|iv| iv.start..iv.end)
        .fold((Vector3::zeros(), 0usize), |(s, n), k| {
            (s + out.truth.gyro_bias_series_rad_per_s[k], n + 1)
        });
    sum / n.max(1) as f64
}

fn run(session: &GuidedSession, seed: u64) -> Result<Scored, String> {
    let base = session.config(SimConfig {
        seed,
        ..SimConfig::default()
    });
    let config = grade("mpu6050")
        .ok_or("the MPU-6050 grade is missing")?
        .apply(base);
    let out = session.simulate(&config).map_err(|e| e.to_string())?;
    let options = ImuCalibOptions::default();
    let cal = calibrate_imu(&out.samples, &options).map_err(|e| format!("seed {seed}: {e}"))?;
    let correction = cal.correction();
    Ok(Scored {
        seed,
        errors: truth::errors(&correction, &config, &still_mean_bias(&cal, &out)),
        axes: truth::scale_errors(&correction, &config),
        accel_scale_sigma: cal.accel_scale_sigma,
        gyro_scale_sigma: cal.gyro_scale_sigma,
        turned_rad: cal.turned_rad,
        largest_sigma: cal.largest_sigma(options.gravity_m_per_s2),
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    0.5 * (v[(n - 1) / 2] + v[n / 2])
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    })
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n.max(1) as f64
}

fn meets_targets(e: &truth::CalErrors) -> bool {
    let (bias_mg, scale, gyro_bias, gyro_scale, misalignment) = TARGETS;
    e.accel_bias_mg < bias_mg
        && e.accel_scale < scale
        && e.gyro_bias_deg_per_s < gyro_bias
        && e.gyro_scale < gyro_scale
        && e.misalignment_deg < misalignment
}

fn report(layout: &Layout, scored: &[Scored], failed: &[String], per_seed: bool) {
    println!("{}:", layout.name);
    for f in failed {
        println!("  not calibrated: {f}");
    }
    if scored.is_empty() {
        return;
    }
    let pct = |x: f64| x * 100.0;
    let accel: Vec<f64> = scored.iter().map(|s| s.errors.accel_scale).collect();
    let gyro: Vec<f64> = scored.iter().map(|s| s.errors.gyro_scale).collect();
    let largest = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    println!(
        "  largest scale error: accelerometer {:.3} % (median {:.3} %, RMS {:.3} %), gyro {:.3} % \
         (median {:.3} %, mean {:.3} %, RMS {:.3} %)",
        pct(largest(&accel)),
        pct(median(accel.clone())),
        pct(rms(accel.iter().copied())),
        pct(largest(&gyro)),
        pct(median(gyro.clone())),
        pct(mean(gyro.iter().copied())),
        pct(rms(gyro.iter().copied())),
    );
    let axes = |f: &dyn Fn(&Scored) -> Vector3<f64>| {
        scored
            .iter()
            .flat_map(|s| f(s).iter().copied().collect::<Vec<_>>())
            .collect::<Vec<f64>>()
    };
    println!(
        "  RMS scale error over the seeds and axes: accelerometer {:.3} % (σ mean {:.3} %, RMS \
         {:.3} %), gyro {:.3} % (σ mean {:.3} %, RMS {:.3} %)",
        pct(rms(axes(&|s| s.axes.accel).into_iter())),
        pct(mean(axes(&|s| s.accel_scale_sigma).into_iter())),
        pct(rms(axes(&|s| s.accel_scale_sigma).into_iter())),
        pct(rms(axes(&|s| s.axes.gyro).into_iter())),
        pct(mean(axes(&|s| s.gyro_scale_sigma).into_iter())),
        pct(rms(axes(&|s| s.gyro_scale_sigma).into_iter())),
    );
    let (bias_lo, bias_hi) = range(scored.iter().map(|s| s.errors.accel_bias_mg));
    let (gb_lo, gb_hi) = range(scored.iter().map(|s| s.errors.gyro_bias_deg_per_s));
    let (mis_lo, mis_hi) = range(scored.iter().map(|s| s.errors.misalignment_deg));
    println!(
        "  accelerometer bias {bias_lo:.2}–{bias_hi:.2} mg, gyro bias {gb_lo:.4}–{gb_hi:.4} °/s, \
         misalignment {mis_lo:.3}–{mis_hi:.3}°"
    );
    let (as_lo, as_hi) = range(accel.iter().copied());
    let (gs_lo, gs_hi) = range(gyro.iter().copied());
    let within = |v: &[f64], t: f64| v.iter().filter(|&&x| x < t).count();
    println!(
        "  scale errors: accelerometer {:.3}–{:.3} %, within 0.05 % on {} of {}; gyro \
         {:.3}–{:.3} %, within 0.05 % on {} of {}; every target met on {} of {}",
        pct(as_lo),
        pct(as_hi),
        within(&accel, TARGETS.1),
        scored.len(),
        pct(gs_lo),
        pct(gs_hi),
        within(&gyro, TARGETS.3),
        scored.len(),
        scored.iter().filter(|s| meets_targets(&s.errors)).count(),
        scored.len(),
    );
    let (sig_lo, sig_hi) = range(scored.iter().map(|s| s.gyro_scale_sigma.max()));
    let (turn_lo, turn_hi) = range(
        scored
            .iter()
            .flat_map(|s| s.turned_rad.iter().copied().collect::<Vec<_>>()),
    );
    println!(
        "  largest gyro scale σ {:.3}–{:.3} %; turned {:.0}°–{:.0}° per axis",
        pct(sig_lo),
        pct(sig_hi),
        turn_lo.to_degrees(),
        turn_hi.to_degrees(),
    );
    let (ps_lo, ps_hi) = range(scored.iter().map(|s| s.largest_sigma));
    println!(
        "  largest σ of a parameter the fit writes {:.3}–{:.3} % of a reading",
        pct(ps_lo),
        pct(ps_hi)
    );
    if per_seed {
        let line: Vec<String> = scored
            .iter()
            .map(|s| {
                format!(
                    "{}: {:.3}/{:.3} (σ {:.3}/{:.3})",
                    s.seed,
                    pct(s.errors.accel_scale),
                    pct(s.errors.gyro_scale),
                    pct(s.accel_scale_sigma.max()),
                    pct(s.gyro_scale_sigma.max()),
                )
            })
            .collect();
        println!(
            "  per seed, largest scale error accelerometer/gyro (largest σ), %: {}",
            line.join(", ")
        );
    }
}

/// The angle turned about each body axis over one pass of the plan as the fit counts it
/// (`calibration::imu::observed_turns`), each target reached by the smallest turn from the
/// last, without a hand's errors or sensor errors, rad.
fn one_pass_turn_rad() -> Vector3<f64> {
    let (samples, intervals) = plan::ideal_pass();
    observed_turns(&samples, &intervals).between_still_rad
}

/// `--seeds A-B` and `--per-seed`.
fn parse_args() -> Result<(std::ops::RangeInclusive<u64>, bool), String> {
    let mut seeds = 1..=16;
    let mut per_seed = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => {
                let v = args.next().ok_or("--seeds A-B")?;
                let (a, b) = v.split_once(['-', '–']).ok_or("--seeds A-B")?;
                let parse = |x: &str| x.trim().parse::<u64>().map_err(|e| format!("{v}: {e}"));
                let (a, b) = (parse(a)?, parse(b)?);
                if a > b {
                    return Err(format!("--seeds {v}: an empty range"));
                }
                seeds = a..=b;
            }
            "--per-seed" => per_seed = true,
            other => {
                return Err(format!(
                    "unknown argument {other}; usage: imu_cal_plan [--seeds A-B] [--per-seed]"
                ));
            }
        }
    }
    Ok((seeds, per_seed))
}

fn main() {
    let (seeds, per_seed) = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let started = std::time::Instant::now();
    println!(
        "MPU-6050 grade, 100 Hz, PRNG seeds {}–{}; each session's largest axis unless stated",
        seeds.start(),
        seeds.end()
    );
    for layout in layouts() {
        let (mut scored, mut failed) = (Vec::new(), Vec::new());
        for seed in seeds.clone() {
            match run(&layout.session, seed) {
                Ok(s) => scored.push(s),
                Err(e) => failed.push(e),
            }
        }
        report(&layout, &scored, &failed, per_seed);
    }
    let turned = one_pass_turn_rad().map(f64::to_degrees);
    println!(
        "one pass of the plan without a hand's errors: x, y and z turn {:.0}°, {:.0}° and {:.0}°",
        turned.x, turned.y, turned.z
    );
    eprintln!("{:.1} s", started.elapsed().as_secs_f64());
}
