//! Where in time a filter's error lies on one cell of the sensor-grade sweep, for diagnosis:
//! per time bin, the RMS of the error rotation's north, east and down components (degrees; a
//! tilt error about north moves a 9D heading that puts the field to north by `tan(dip)` times
//! it) and of the gyro-bias estimate's error (°/s), for each filter named. With `--bias-up`
//! the bias column is the error's vertical part in the earth frame (`(R·(b̂ − b))_down`, signed
//! mean per bin: the part that drifts the heading and that no accelerometer sees). With
//! `--clean-accel` the cell is simulated with the accelerometer's bias, scale and cross-axis
//! errors set to zero (a counterfactual: how much of the error they make; `--clean-accel-matrix`
//! zeroes only the scale and cross-axis errors, `--clean-accel-cross` only the cross-axis
//! ones). The last line is
//! each filter's total RMS error over the whole run.
//!
//! ```text
//! cargo run --release -p imulab_core --example sim_trace -- GRADE CELL [--seed-set N] [--6d]
//!     [--bias-up] [--clean-accel | --clean-accel-matrix | --clean-accel-cross] [--filter NAME[:PARAM=VALUE;PARAM=VALUE...]]...
//! ```
//! e.g. `-- industrial shaky-norest --filter imulab --filter eskf`. The error is
//! `q_est ⊗ q_true⁻¹` as a rotation vector in the NED earth frame (9D against the truth
//! directly; in 6D the heading part `D` carries the unobservable offset).

use imulab_core::filter::{build_filter, feed_sample, metrics};
use imulab_core::sim::grades::{GRADES, cell_config_in_set};
use imulab_core::sim::simulate;
use nalgebra::{Matrix3, Vector3};

/// The time bins' edges, seconds.
const BINS: [f64; 13] = [
    0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0,
];

/// Which of the accelerometer's errors the counterfactual sets to zero.
#[derive(Default)]
struct CleanAccel {
    bias: bool,
    scale: bool,
    cross: bool,
}

struct Args {
    grade: String,
    cell: String,
    seed_set: u64,
    use_mag: bool,
    bias_up: bool,
    clean: CleanAccel,
    filters: Vec<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let usage = "usage: sim_trace GRADE CELL [--seed-set N] [--6d] [--bias-up] [--clean-accel | --clean-accel-matrix | --clean-accel-cross] [--filter NAME[:P=V;...]]...";
    let grade = it.next().ok_or(usage)?;
    let cell = it.next().ok_or(usage)?;
    let mut a = Args {
        grade,
        cell,
        seed_set: 0,
        use_mag: true,
        bias_up: false,
        clean: CleanAccel::default(),
        filters: Vec::new(),
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--seed-set" => {
                a.seed_set = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--seed-set needs a number")?;
            }
            "--6d" => a.use_mag = false,
            "--bias-up" => a.bias_up = true,
            "--clean-accel" => {
                a.clean = CleanAccel {
                    bias: true,
                    scale: true,
                    cross: true,
                }
            }
            "--clean-accel-matrix" => (a.clean.scale, a.clean.cross) = (true, true),
            "--clean-accel-cross" => a.clean.cross = true,
            "--filter" => a.filters.push(it.next().ok_or("--filter needs a name")?),
            _ => return Err(format!("unknown argument {arg}\n{usage}")),
        }
    }
    if a.filters.is_empty() {
        a.filters.push("imulab".to_owned());
    }
    Ok(a)
}

/// Per sample: time (s), error rotation vector N, E, D (deg), bias error (°/s; its norm, or its
/// earth-frame down component with `--bias-up`; NaN without an estimate).
type Row = (f64, [f64; 3], f64);

fn trace(a: &Args, spec: &str, out: &imulab_core::sim::SimOutput) -> Result<Vec<Row>, String> {
    let (name, params) = spec.split_once(':').unwrap_or((spec, ""));
    let mut f = build_filter(name, a.use_mag).map_err(|e| e.to_string())?;
    for kv in params.split(';').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').ok_or(format!("{kv}: not NAME=VALUE"))?;
        let v: f64 = v.parse().map_err(|e| format!("{kv}: {e}"))?;
        f.set_parameter(k, v).map_err(|e| e.to_string())?;
    }
    let mut prev = None;
    let mut rows = Vec::with_capacity(out.samples.len());
    let truth = out
        .truth
        .earth_from_body
        .iter()
        .zip(&out.truth.gyro_bias_series_rad_per_s);
    for (s, (q, true_bias)) in out.samples.iter().zip(truth) {
        feed_sample(&mut *f, s, &mut prev);
        let e = metrics::error_quaternion(&f.earth_from_body(), q).scaled_axis();
        let bias_error = f.internals().gyro_bias_rad_per_s.map_or(f64::NAN, |b| {
            let e = b - true_bias;
            if a.bias_up { (q * e).z } else { e.norm() }.to_degrees()
        });
        rows.push((
            s.time_secs,
            [e.x.to_degrees(), e.y.to_degrees(), e.z.to_degrees()],
            bias_error,
        ));
    }
    Ok(rows)
}

fn main() {
    let a = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let Some(grade) = GRADES.iter().find(|g| g.name == a.grade) else {
        let names: Vec<_> = GRADES.iter().map(|g| g.name).collect();
        eprintln!("unknown grade {} (known: {})", a.grade, names.join(", "));
        std::process::exit(2);
    };
    let Some(mut config) = cell_config_in_set(grade, &a.cell, a.seed_set) else {
        eprintln!("unknown cell {}", a.cell);
        std::process::exit(2);
    };
    if a.clean.bias {
        config.accel_bias_m_per_s2 = Vector3::zeros();
    }
    if a.clean.scale {
        config.accel_scale_error = Vector3::zeros();
    }
    if a.clean.cross {
        config.accel_cross_axis = Matrix3::zeros();
    }
    let out = match simulate(&config) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut traces = Vec::new();
    for spec in &a.filters {
        match trace(&a, spec, &out) {
            Ok(t) => traces.push(t),
            Err(e) => {
                eprintln!("{spec}: {e}");
                std::process::exit(2);
            }
        }
    }
    println!(
        "{}.{} (seed set {}, {}): RMS per bin of the error's north / east / down components (°) \
         and of the bias estimate's error (°/s{})",
        a.grade,
        a.cell,
        a.seed_set,
        if a.use_mag { "9D" } else { "6D" },
        if a.bias_up {
            ": mean of its earth-frame down component"
        } else {
            ""
        }
    );
    print!("{:>11}", "t (s)");
    for spec in &a.filters {
        print!(" | {spec:>32}");
    }
    println!();
    for w in BINS.windows(2) {
        print!("{:>5}–{:<5}", w[0], w[1]);
        for t in &traces {
            let bin: Vec<&Row> = t.iter().filter(|r| r.0 >= w[0] && r.0 < w[1]).collect();
            let n = bin.len().max(1) as f64;
            let rms = |f: &dyn Fn(&Row) -> f64| {
                (bin.iter().map(|r| f(r).powi(2)).sum::<f64>() / n).sqrt()
            };
            let b = if a.bias_up {
                bin.iter().map(|r| r.2).sum::<f64>() / n
            } else {
                rms(&|r| r.2)
            };
            print!(
                " | N {:5.2} E {:5.2} D {:5.2} b {:6.3}",
                rms(&|r| r.1[0]),
                rms(&|r| r.1[1]),
                rms(&|r| r.1[2]),
                b
            );
        }
        println!();
    }
    print!("{:>11}", "whole run");
    for t in &traces {
        let n = t.len().max(1) as f64;
        let sq: f64 = t
            .iter()
            .map(|r| r.1.iter().map(|v| v * v).sum::<f64>())
            .sum();
        print!(" | total {:6.2}°{:18}", (sq / n).sqrt(), "");
    }
    println!();
}
