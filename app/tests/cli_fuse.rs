//! `imulab fuse`: the CSV it writes against the simulator's truth, frames, the filter list,
//! and the errors for missing sensors, unknown names and the offline mode.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use imulab_core::filter::{EarthFrame, FILTERS};
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::rotation::{quat_from_wxyz, quat_from_ypr};
use imulab_core::sim::{SimConfig, SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-fuse-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// 20 s of the default (calibrated, mildly noisy) simulation, written as x-io CSV.
fn recording(name: &str, keep: impl Fn(&mut ImuSample)) -> (PathBuf, SimOutput) {
    let out = simulate(&SimConfig {
        duration_secs: 20.0,
        seed: 11,
        initial_earth_from_body: quat_from_ypr(0.6, 0.2, -0.4),
        ..SimConfig::default()
    })
    .expect("valid");
    let mut samples = out.samples.clone();
    for s in &mut samples {
        keep(s);
    }
    let path = temp_path(name);
    std::fs::write(&path, xio_csv_string(&samples, &CsvWriteOptions::default())).expect("write");
    (path, out)
}

fn fuse(file: &Path, args: &[&str]) -> Output {
    imulab()
        .arg("fuse")
        .arg(file)
        .args(args)
        .output()
        .expect("runs")
}

/// Parse `Time (s),W,X,Y,Z`.
fn parse_csv(text: &str) -> Vec<(f64, UnitQuaternion<f64>)> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("Time (s),W,X,Y,Z"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            assert_eq!(v.len(), 5, "{l}");
            let norm = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3] + v[4] * v[4]).sqrt();
            assert!((norm - 1.0).abs() < 1e-8, "not unit: {l}");
            (v[0], quat_from_wxyz([v[1], v[2], v[3], v[4]]))
        })
        .collect()
}

fn stdout_rows(out: &Output) -> Vec<(f64, UnitQuaternion<f64>)> {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    parse_csv(std::str::from_utf8(&out.stdout).expect("utf-8"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn every_filter_writes_one_row_per_sample_close_to_the_truth() {
    let (path, sim) = recording("all.csv", |_| {});
    let truth = &sim.truth.earth_from_body;
    for spec in FILTERS {
        let rows = stdout_rows(&fuse(&path, &["--filter", spec.name]));
        assert_eq!(rows.len(), sim.samples.len(), "{}", spec.name);
        for (k, (t, _)) in rows.iter().enumerate() {
            assert!((t - sim.samples[k].time_secs).abs() < 1e-9);
        }
        // Tilt error over the last 10 s (every filter that reads the accelerometer).
        let down = Vector3::z();
        let half = rows.len() / 2;
        let tilt = rows[half..]
            .iter()
            .zip(&truth[half..])
            .map(|((_, q), t)| {
                (q.inverse() * down)
                    .angle(&(t.inverse() * down))
                    .to_degrees()
            })
            .fold(0.0, f64::max);
        println!("{}: max tilt error {tilt:.3}°", spec.name);
        if spec.needs.accel {
            assert!(tilt < 1.0, "{}: {tilt}°", spec.name);
        }
    }
    // 9D filters: the whole orientation, NED by default.
    for name in ["imulab", "mahony", "madgwick", "eskf", "ecompass"] {
        let rows = stdout_rows(&fuse(&path, &["--filter", name]));
        let err = rows[1000..]
            .iter()
            .zip(&truth[1000..])
            .map(|((_, q), t)| q.angle_to(t).to_degrees())
            .fold(0.0, f64::max);
        // The eCompass has no gyro: each reading's noise shows (max over 10 s).
        let bound = if name == "ecompass" { 3.5 } else { 2.0 };
        assert!(err < bound, "{name}: {err}°");
    }
}

#[test]
fn frames_are_the_ned_result_re_expressed() {
    let (path, _) = recording("frames.csv", |_| {});
    let ned = stdout_rows(&fuse(&path, &["--filter", "madgwick"]));
    let default = stdout_rows(&fuse(&path, &["--filter", "madgwick", "--frame", "NED"]));
    assert_eq!(ned, default);
    for frame in [EarthFrame::Enu, EarthFrame::Nwu] {
        let rows = stdout_rows(&fuse(
            &path,
            &["--filter", "madgwick", "--frame", frame.name()],
        ));
        for ((_, q), (_, n)) in rows.iter().zip(&ned).step_by(50) {
            assert!(q.angle_to(&frame.from_ned(*n)) < 1e-7, "{frame:?}");
        }
    }
    let out = fuse(&path, &["--frame", "xyz"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("use ned, enu or nwu"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_declination_turns_every_heading_from_magnetic_to_true_north() {
    let (path, _) = recording("declination.csv", |_| {});
    let magnetic = stdout_rows(&fuse(&path, &["--filter", "mahony"]));
    // Magnetic north 10° east of true north: true = R_down(10°) · magnetic, in every frame.
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 10_f64.to_radians());
    for frame in [EarthFrame::Ned, EarthFrame::Enu] {
        let out = fuse(
            &path,
            &[
                "--filter",
                "mahony",
                "--declination",
                "10",
                "--frame",
                frame.name(),
            ],
        );
        assert!(stderr(&out).contains("true north"), "{}", stderr(&out));
        let rows = stdout_rows(&out);
        assert_eq!(rows.len(), magnetic.len());
        for ((_, q), (_, m)) in rows.iter().zip(&magnetic).step_by(40) {
            assert!(q.angle_to(&frame.from_ned(turn * m)) < 1e-7, "{frame:?}");
        }
    }
    // `auto`: the World Magnetic Model's declination there (Berlin, 2026-06-01: about +5°).
    let field = imulab()
        .args([
            "field",
            "--location",
            "52.52,13.405",
            "--date",
            "2026-06-01",
            "--json",
        ])
        .output()
        .expect("runs");
    let field: serde_json::Value = serde_json::from_slice(&field.stdout).expect("JSON");
    let d = field["declination_deg"].as_f64().expect("declination");
    let out = fuse(
        &path,
        &[
            "--filter",
            "mahony",
            "--declination",
            "auto",
            "--location",
            "52.52,13.405",
            "--date",
            "2026-06-01",
        ],
    );
    assert!(stderr(&out).contains("WMM2025"), "{}", stderr(&out));
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.to_radians());
    for ((_, q), (_, m)) in stdout_rows(&out).iter().zip(&magnetic).step_by(40) {
        assert!(q.angle_to(&(turn * m)) < 1e-7);
    }
    assert!(stderr(&fuse(&path, &["--filter", "mahony"])).contains("magnetic north"));
}

#[test]
fn a_declination_without_what_it_needs_is_refused() {
    let (path, _) = recording("declination-bad.csv", |_| {});
    for (args, needle) in [
        (
            &["--no-mag", "--declination", "5"][..],
            "without the magnetometer",
        ),
        (&["--declination", "auto"][..], "needs --location"),
        (&["--location", "52,13"][..], "are for --declination auto"),
        (&["--declination", "east"][..], "give degrees"),
        (
            &["--declination", "auto", "--location", "99,0"][..],
            "off the globe",
        ),
    ] {
        let out = fuse(&path, args);
        assert!(!out.status.success(), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?} wrote rows");
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn no_mag_gives_six_d_and_out_writes_a_file() {
    let (path, sim) = recording("nomag.csv", |_| {});
    let out_path = temp_path("nomag-out.csv");
    let out = imulab()
        .arg("fuse")
        .arg(&path)
        .args(["--filter", "eskf", "--no-mag", "--out"])
        .arg(&out_path)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    assert!(stderr(&out).contains("no magnetometer"), "{}", stderr(&out));
    let text = std::fs::read_to_string(&out_path).expect("written");
    let gz_path = temp_path("nomag-out.csv.gz");
    let out = imulab()
        .arg("fuse")
        .arg(&path)
        .arg("--out")
        .arg(&gz_path)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&gz_path).expect("written");
    assert_eq!(&bytes[..2], &[0x1f, 0x8b], "gzip");
    let six = parse_csv(&text);
    let nine = stdout_rows(&fuse(&path, &["--filter", "eskf"]));
    assert_eq!(six.len(), sim.samples.len());
    // Same tilt, different heading handling: the runs differ.
    assert!(
        six.iter()
            .zip(&nine)
            .any(|((_, a), (_, b))| a.angle_to(b) > 1e-4)
    );
}

#[test]
fn missing_sensors_are_clear_errors() {
    let (accel_only, _) = recording("accel-only.csv", |s| {
        s.gyro_rad_per_s = None;
        s.mag_ut = None;
    });
    let out = fuse(&accel_only, &["--filter", "mahony"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("filter `mahony` needs the gyroscope"),
        "{}",
        stderr(&out)
    );
    let out = fuse(&accel_only, &["--filter", "ecompass"]);
    assert!(
        stderr(&out).contains("needs the gyroscope")
            || stderr(&out).contains("needs the magnetometer")
    );
    assert!(!out.status.success());
    // Tilt needs the accelerometer only.
    assert_eq!(
        stdout_rows(&fuse(&accel_only, &["--filter", "tilt"])).len(),
        2000
    );

    let (no_mag, _) = recording("no-mag.csv", |s| s.mag_ut = None);
    let out = fuse(&no_mag, &["--filter", "ecompass"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("filter `ecompass` needs the magnetometer"),
        "{}",
        stderr(&out)
    );
    // A 9D-capable filter runs 6D, with a warning.
    let out = fuse(&no_mag, &["--filter", "madgwick"]);
    assert!(stderr(&out).contains("runs 6D"), "{}", stderr(&out));
    assert_eq!(stdout_rows(&out).len(), 2000);

    let (full, _) = recording("full.csv", |_| {});
    let out = fuse(&full, &["--filter", "ecompass", "--no-mag"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("--no-mag"), "{}", stderr(&out));
}

#[test]
fn unknown_filters_offline_and_list() {
    let (path, _) = recording("misc.csv", |_| {});
    let out = fuse(&path, &["--filter", "kalman-of-doom"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    for spec in FILTERS {
        assert!(err.contains(spec.name), "{err}");
    }
    // The offline (forward-backward) mode: one row per sample, on the truth from the very
    // first sample (no convergence at the start), in the chosen frame.
    let (_, sim) = recording("misc.csv", |_| {});
    let out = fuse(&path, &["--offline"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("offline"), "{}", stderr(&out));
    let rows = stdout_rows(&out);
    assert_eq!(rows.len(), sim.samples.len());
    let errs: Vec<f64> = rows
        .iter()
        .zip(&sim.truth.earth_from_body)
        .map(|((_, q), t)| q.angle_to(t).to_degrees())
        .collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let first = errs.iter().take(100).fold(0.0, |a: f64, b| a.max(*b));
    println!(
        "offline imulab: RMS error {rms:.3}° over the whole recording, max {first:.3}° in the first second"
    );
    // A sanity bound (the smoother's accuracy is measured in core's filter_imulab tests and
    // on BROAD): no start-up transient of tens of degrees, the whole run on the truth.
    assert!(
        rms < 3.0 && first < 10.0,
        "offline: RMS {rms}°, first second {first}°"
    );
    let enu = stdout_rows(&fuse(&path, &["--offline", "--frame", "enu"]));
    for ((_, a), (_, b)) in rows.iter().zip(&enu) {
        assert!(EarthFrame::Enu.from_ned(*a).angle_to(b) < 1e-6);
    }

    let out = imulab().args(["fuse", "--list"]).output().expect("runs");
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for spec in FILTERS {
        assert!(
            text.contains(&format!("{} — {}", spec.name, spec.label)),
            "{text}"
        );
        let f = imulab_core::filter::build_filter(spec.name, true).expect("builds");
        for p in f.parameters() {
            assert!(
                text.contains(&format!("{} = {}", p.name, p.default)),
                "{}",
                p.name
            );
        }
    }
    assert!(text.contains("rad/s"));
    // Neither a file nor --list: a usage error.
    let out = imulab().arg("fuse").output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
}
