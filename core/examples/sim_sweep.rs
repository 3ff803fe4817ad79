//! Sensor-grade sweep on the simulator: every grade × cell of [`imulab_core::sim::grades`]
//! simulated, every gyro+accel filter of the family run in 6D and 9D and scored against the
//! simulator's truth with BROAD's metrics ([`imulab_core::filter::metrics`]).
//!
//! ```text
//! cargo run --release -p imulab_core --example sim_sweep -- [--out FILE.json] [--dump DIR]
//!     [--dump-estimates] [--grades a,b] [--cells x,y] [--param NAME=VALUE]... [--seed-set N]
//!     [--filter NAME]...
//! ```
//! 9D estimates are scored directly against the NED truth (the simulated field has no
//! declination, so magnetic north is true north); 6D ones with one constant heading offset
//! removed. Each score is given over the whole run (`all`) and after the first 10 s
//! (`after10`, the heading offset of 6D re-estimated on those samples). For imulab also the
//! gyro-bias estimate's error (norm, °/s) at 60 s and at the end.
//!
//! `--dump DIR` writes each cell's samples and truth as `DIR/<grade>.<cell>.bin`: rows of 17
//! little-endian f64, `t` (s), gyro xyz (rad/s), accel xyz (m/s²), mag xyz (µT), truth
//! quaternion wxyz (`earth_from_body`, NED), true gyro bias xyz (rad/s). `--dump-estimates` also writes imulab's estimates
//! as `DIR/<grade>.<cell>.imulab.<6d|9d>.bin` (rows of 4 f64, wxyz NED) for the Python
//! cross-check of the metrics. `--param` sets a parameter of every filter that has it. JSON
//! goes to `--out` (or stdout), one line per cell to stderr. `--seed-set N` draws the cells from
//! seed set N ([`imulab_core::sim::grades::cell_config_in_set`]; 0, the default, is the table;
//! parameters are chosen on set 1).

#[path = "common/mod.rs"]
mod common;
use imulab_core::filter::{FILTERS, OrientationFilter, build_filter, feed_sample, metrics};
use imulab_core::formats::{ImuSample, ReferenceSample};
use imulab_core::sim::grades::{CELLS, CLEAN, GRADES, SensorGrade, cell_config_in_set};
use imulab_core::sim::{SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Scores after this time skip the start-up transient, seconds.
const SETTLED_AFTER_SECS: f64 = 10.0;
/// The bias estimate is also checked at this time, seconds.
const BIAS_CHECK_SECS: f64 = 60.0;

struct Args {
    out: Option<PathBuf>,
    dump: Option<PathBuf>,
    dump_estimates: bool,
    grades: Vec<String>,
    cells: Vec<String>,
    params: Vec<(String, f64)>,
    seed_set: u64,
    filters: Vec<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        out: None,
        dump: None,
        dump_estimates: false,
        grades: Vec::new(),
        cells: Vec::new(),
        params: Vec::new(),
        seed_set: 0,
        filters: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut val = || it.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--out" => a.out = Some(val()?.into()),
            "--dump" => a.dump = Some(val()?.into()),
            "--dump-estimates" => a.dump_estimates = true,
            "--filter" => a.filters.push(val()?),
            "--seed-set" => a.seed_set = val()?.parse().map_err(|e| format!("--seed-set: {e}"))?,
            "--grades" => a.grades = val()?.split(',').map(str::to_owned).collect(),
            "--cells" => a.cells = val()?.split(',').map(str::to_owned).collect(),
            "--param" => a.params.push(common::parse_param(&val()?)?),
            _ => return Err(format!("unknown argument {arg}")),
        }
    }
    if a.dump_estimates && a.dump.is_none() {
        return Err("--dump-estimates needs --dump DIR".into());
    }
    Ok(a)
}

fn reference(out: &SimOutput, from_secs: f64) -> Vec<ReferenceSample> {
    out.samples
        .iter()
        .zip(&out.truth.earth_from_body)
        .map(|(s, q)| ReferenceSample {
            time_secs: s.time_secs,
            earth_from_body: Some(*q),
            movement: s.time_secs >= from_secs,
        })
        .collect()
}

fn score(est: &[UnitQuaternion<f64>], truth: &[ReferenceSample], six_d: bool) -> Value {
    metrics::broad_errors(est, truth, six_d).map_or(Value::Null, |e| {
        json!({
            "total_deg": e.total_rms_rad.to_degrees(),
            "heading_deg": e.heading_rms_rad.to_degrees(),
            "inclination_deg": e.inclination_rms_rad.to_degrees(),
            "samples": e.samples,
        })
    })
}

/// Run `filter` as [`imulab_core::filter::run_filter`] does, also noting the gyro-bias
/// estimate when the time first reaches `check_secs`.
fn run(
    filter: &mut dyn OrientationFilter,
    samples: &[ImuSample],
    check_secs: f64,
) -> (Vec<UnitQuaternion<f64>>, Option<Vector3<f64>>, usize) {
    let mut out = Vec::with_capacity(samples.len());
    let mut prev: Option<f64> = None;
    let mut at_check = None;
    let mut check_index = samples.len().saturating_sub(1);
    for (k, s) in samples.iter().enumerate() {
        feed_sample(&mut *filter, s, &mut prev);
        out.push(filter.earth_from_body());
        if at_check.is_none() && s.time_secs >= check_secs {
            at_check = filter.internals().gyro_bias_rad_per_s;
            check_index = k;
        }
    }
    (out, at_check, check_index)
}

fn write_f64s(path: &Path, values: impl Iterator<Item = f64>) {
    let mut bytes = Vec::new();
    for x in values {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    if let Err(e) = std::fs::write(path, bytes) {
        eprintln!("cannot write {}: {e}", path.display());
    }
}

fn dump_cell(dir: &Path, stem: &str, out: &SimOutput) {
    let rows = out
        .samples
        .iter()
        .zip(&out.truth.earth_from_body)
        .zip(&out.truth.gyro_bias_series_rad_per_s)
        .flat_map(|((s, q), b)| {
            let g = s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros);
            let a = s.accel_m_per_s2.unwrap_or_else(Vector3::zeros);
            let m = s.mag_ut.unwrap_or_else(Vector3::zeros);
            [
                s.time_secs,
                g.x,
                g.y,
                g.z,
                a.x,
                a.y,
                a.z,
                m.x,
                m.y,
                m.z,
                q.w,
                q.i,
                q.j,
                q.k,
                b.x,
                b.y,
                b.z,
            ]
        });
    write_f64s(&dir.join(format!("{stem}.bin")), rows);
}

fn deg_per_s(v: Vector3<f64>) -> f64 {
    v.norm().to_degrees()
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Some(d) = &args.dump
        && let Err(e) = std::fs::create_dir_all(d)
    {
        eprintln!("cannot create {}: {e}", d.display());
        std::process::exit(1);
    }
    let filters: Vec<_> = FILTERS
        .iter()
        .filter(|f| f.needs.gyro && f.needs.accel)
        .filter(|f| args.filters.is_empty() || args.filters.iter().any(|n| n == f.name))
        .collect();
    let names: Vec<&str> = filters.iter().map(|f| f.name).collect();
    if let Err(e) = common::check_params(&args.params, &names) {
        eprintln!("{e}");
        std::process::exit(2);
    }
    let started = std::time::Instant::now();
    let mut cells_json = Vec::new();
    // First an error-free cell (the CLEAN grade), to verify conventions such as VQF's earth
    // frame on the Python side; it is not part of the table.
    let mut jobs: Vec<(&SensorGrade, &str)> = vec![(&CLEAN, "slow-rests")];
    for grade in GRADES
        .iter()
        .filter(|g| args.grades.is_empty() || args.grades.iter().any(|n| n == g.name))
    {
        for &cell in CELLS
            .iter()
            .filter(|c| args.cells.is_empty() || args.cells.iter().any(|n| n == *c))
        {
            jobs.push((grade, cell));
        }
    }
    {
        for (grade, cell) in jobs {
            let Some(config) = cell_config_in_set(grade, cell, args.seed_set) else {
                continue;
            };
            let out = match simulate(&config) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("{}.{cell}: {e}", grade.name);
                    continue;
                }
            };
            let stem = format!("{}.{cell}", grade.name);
            if let Some(d) = &args.dump {
                dump_cell(d, &stem, &out);
            }
            let ref_all = reference(&out, f64::NEG_INFINITY);
            let ref_settled = reference(&out, SETTLED_AFTER_SECS);
            let w = &out.truth.angular_velocity_rad_per_s;
            let mean_rate = w.iter().map(Vector3::norm).sum::<f64>() / w.len().max(1) as f64;
            let peak_rate = w.iter().map(Vector3::norm).fold(0.0, f64::max);
            let mut results = serde_json::Map::new();
            let mut line = format!("{stem:<28}");
            for spec in &filters {
                let dims: &[(&str, bool)] = if spec.needs.mag_optional {
                    &[("6d", false), ("9d", true)]
                } else if spec.needs.mag_required {
                    &[("9d", true)]
                } else {
                    &[("6d", false)]
                };
                let mut per = serde_json::Map::new();
                for &(dim, use_mag) in dims {
                    let Ok(mut f) = build_filter(spec.name, use_mag) else {
                        continue;
                    };
                    for (p, v) in &args.params {
                        let _ = f.set_parameter(p, *v); // checked above; not every filter has it
                    }
                    let (est, bias_check, check_index) =
                        run(f.as_mut(), &out.samples, BIAS_CHECK_SECS);
                    let mut v = json!({
                        "all": score(&est, &ref_all, !use_mag),
                        "after10": score(&est, &ref_settled, !use_mag),
                    });
                    let truth_bias = &out.truth.gyro_bias_series_rad_per_s;
                    if let (Some(b_end), Some(t_end)) =
                        (f.internals().gyro_bias_rad_per_s, truth_bias.last())
                    {
                        v["bias_error_end_deg_per_s"] = json!(deg_per_s(b_end - t_end));
                    }
                    if let (Some(b), Some(t)) = (bias_check, truth_bias.get(check_index)) {
                        v["bias_error_60s_deg_per_s"] = json!(deg_per_s(b - t));
                    }
                    if args.dump_estimates
                        && spec.name == "imulab"
                        && let Some(d) = &args.dump
                    {
                        write_f64s(
                            &d.join(format!("{stem}.imulab.{dim}.bin")),
                            est.iter().flat_map(|q| [q.w, q.i, q.j, q.k]),
                        );
                    }
                    let _ = write!(
                        line,
                        " {} {dim} {:.2}",
                        spec.name,
                        v["all"]["total_deg"].as_f64().unwrap_or(f64::NAN)
                    );
                    per.insert(dim.to_owned(), v);
                }
                results.insert(spec.name.to_owned(), Value::Object(per));
            }
            eprintln!("{line}");
            cells_json.push(json!({
                "grade": grade.name,
                "grade_label": grade.label,
                "clean": grade.name == CLEAN.name,
                "cell": cell,
                "rate_hz": config.rate_hz,
                "duration_secs": config.duration_secs,
                "samples": out.samples.len(),
                "mag_rate_hz": config.mag_rate_hz,
                "mean_rate_deg_per_s": mean_rate.to_degrees(),
                "peak_rate_deg_per_s": peak_rate.to_degrees(),
                "gyro_bias_t0_deg_per_s": out.truth.gyro_bias_rad_per_s.map(f64::to_degrees).as_slice(),
                "results": Value::Object(results),
            }));
        }
    }
    let out = json!({
        "cells": cells_json,
        "params": args.params.iter().map(|(n, v)| json!([n, v])).collect::<Vec<_>>(),
        "settled_after_secs": SETTLED_AFTER_SECS,
        "bias_check_secs": BIAS_CHECK_SECS,
        "rust_secs": started.elapsed().as_secs_f64(),
    });
    common::write_json(args.out.as_ref(), &out);
}
