//! `imulab calibrate`: Magneto's published answer on jremington's ICM-20948 set, the truth of a
//! simulated recording, every export read back through core's `import`, and one-line errors.

mod common;
#[path = "../../core/tests/shared_data/magneto.rs"]
mod magneto;

use imulab_core::calibration::export::{ExportFormat, import};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn imulab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
        .args(args)
        .output()
        .expect("runs")
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-cal-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn json_of(args: &[&str]) -> serde_json::Value {
    let out = imulab(args);
    assert!(
        out.status.success(),
        "imulab {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn vec3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].as_f64().expect("number"))
}

fn mat3(v: &serde_json::Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().expect("number"))
}

/// Magneto 1.4's `B` and `Ainv` from its `.lis` output.
fn magneto_answer(lis: &Path) -> (Vector3<f64>, Matrix3<f64>) {
    let text = std::fs::read_to_string(lis).expect("readable .lis");
    magneto::parse_lis(&text).expect("B and Ainv in the .lis")
}

#[test]
fn ellipsoid_model_reproduces_magneto_on_jremington_icm20948() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let dir = data.join("magcal");
    let csv = dir.join("jremington_icm_20948_cal_mag.csv");
    let (b, ainv) = magneto_answer(&dir.join("jremington_cal_mag_1.lis"));
    let csv = csv.to_str().expect("utf-8 path");
    let json = json_of(&[
        "calibrate",
        csv,
        "--field",
        "369.4",
        "--model",
        "ellipsoid",
        "--json",
    ]);
    let db = (vec3(&json["hard_iron"]) - b).amax();
    let da = (mat3(&json["soft_iron"]) - ainv).amax();
    println!("Magneto B {b:?}, Ainv {ainv:?}; imulab differs by {db:.4} counts and {da:.5}");
    assert!(
        db <= 0.5,
        "hard iron differs from Magneto's B by {db} counts"
    );
    assert!(da <= 0.005, "soft iron differs from Magneto's Ainv by {da}");
    assert_eq!(json["model"], "ellipsoid");
    assert_eq!(json["units"], "counts", "a headerless dump is raw counts");
    assert_eq!(json["field_strength"], 369.4);
    assert!(json["inclination_deg"].is_null());
    for key in ["gaps_percent", "variance_percent", "wobble_percent"] {
        assert!(json["coverage"][key].is_f64(), "{key}");
    }
    assert!(json["uncertainty"]["field_strength_sigma"].is_f64());
    assert_eq!(
        json["uncertainty"]["hard_iron_sigma"]
            .as_array()
            .map(Vec::len),
        Some(3)
    );
    assert!(json["warnings"].is_array());

    // Magneto's own output reads back through the Magneto importer.
    let lis = std::fs::read(dir.join("jremington_cal_mag_1.lis")).expect("lis");
    let imported = import(ExportFormat::Magneto, &lis).expect("Magneto's .lis imports");
    assert!((imported.hard_iron - b).amax() < 1e-9);
    assert!((imported.soft_iron - ainv).amax() < 1e-9);
    assert_eq!(imported.field_strength, Some(369.4));
}

fn simulated(seed: &str) -> PathBuf {
    let path = temp_path(&format!("sim-{seed}.csv"));
    let out = imulab(&[
        "simulate",
        "--seconds",
        "60",
        "--seed",
        seed,
        "--out",
        path.to_str().expect("utf-8"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    path
}

#[test]
fn a_simulated_recording_gives_back_the_simulators_hard_and_soft_iron() {
    // The demo configuration (`imulab_core::sim::demo_config`): hard iron (12, −8, 25) µT, soft
    // iron [[1.06, 0.04, −0.03], [0.04, 0.95, 0.05], [−0.03, 0.05, 1.02]], |B| 49 µT,
    // inclination 67°, magnetometer noise 0.3 µT.
    let truth = imulab_core::sim::demo_config();
    let path = simulated("5");
    let file = path.to_str().expect("utf-8");
    for model in ["auto", "10", "joint"] {
        let json = json_of(&[
            "calibrate",
            file,
            "--field",
            "49",
            "--model",
            model,
            "--json",
        ]);
        let dh = (vec3(&json["hard_iron"]) - truth.hard_iron_ut).amax();
        let ds = (mat3(&json["soft_iron"]) - truth.soft_iron).amax();
        let incl = json["inclination_deg"]
            .as_f64()
            .expect("accelerometer present");
        println!(
            "{model}: hard iron error {dh:.4} µT, soft iron error {ds:.5}, inclination {incl:.3}°"
        );
        assert!(dh < 0.1, "{model}: hard iron off by {dh} µT");
        assert!(ds < 0.005, "{model}: soft iron off by {ds}");
        assert!((incl - 67.0).abs() < 0.3, "{model}: inclination {incl}");
        assert_eq!(json["units"], "uT");
    }
    // The text summary names the model, the equation and the Send Cal thresholds.
    let out = imulab(&["calibrate", file]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "model:",
        "reason:",
        "m_cal = soft_iron · (m_raw − hard_iron)",
        "hard iron:",
        "soft iron",
        "fit error:",
        "gaps",
        "wobble",
        "inclination: 6",
        "field check: plausible",
    ] {
        assert!(text.contains(needle), "summary lacks {needle:?}:\n{text}");
    }
}

#[test]
fn every_export_reads_back_through_import() {
    let path = simulated("6");
    let file = path.to_str().expect("utf-8");
    let json = json_of(&["calibrate", file, "--json"]);
    let hard = vec3(&json["hard_iron"]);
    let soft = mat3(&json["soft_iron"]);
    let field = json["field_strength"].as_f64().expect("field");
    // Raw readings to compare the conventions on.
    let raws = [
        Vector3::new(30.0, -20.0, 40.0),
        Vector3::new(-10.0, 5.0, 60.0),
        Vector3::new(12.0, -40.0, -3.0),
    ];
    for format in ExportFormat::ALL {
        let out_path = temp_path(format.file_name());
        let out = imulab(&[
            "calibrate",
            file,
            "--export",
            format.name(),
            "--out",
            out_path.to_str().expect("utf-8"),
        ]);
        assert!(
            out.status.success(),
            "{format}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&out_path).expect("written");
        if format.is_binary() {
            assert_eq!(bytes.len(), 68);
        } else {
            let text = String::from_utf8(bytes.clone()).expect("text export is UTF-8");
            assert!(
                text.contains(format.equation())
                    || text.contains("m_cal = soft_iron * (m_raw - hard_iron)")
                    || text.contains("m_c = S * (m - h)")
                    || text.contains("C = (D - b) * A")
                    || text.contains("Hcalc = Ainv*(H-B)"),
                "{format} states no equation:\n{text}"
            );
        }
        let imported = import(format, &bytes).unwrap_or_else(|e| panic!("{format}: {e}"));
        // Printed precision: f64 round trip (JSON, MATLAB), f32 (C header, Fusion, MotionCal),
        // 4 decimals for B and 6 for Ainv (Magneto's layout).
        let (tol_h, tol_s) = match format {
            ExportFormat::Json | ExportFormat::Matlab => (1e-12, 1e-12),
            ExportFormat::CHeader | ExportFormat::Fusion | ExportFormat::MotionCal => {
                (1e-6 * hard.amax().max(1.0), 1e-6)
            }
            ExportFormat::Magneto => (0.5e-4 + 1e-12, 0.5e-6 + 1e-12),
        };
        let dh = (imported.hard_iron - hard).amax();
        let ds = (imported.soft_iron - soft).amax();
        assert!(dh <= tol_h, "{format}: hard iron differs by {dh}");
        assert!(ds <= tol_s, "{format}: soft iron differs by {ds}");
        let df = (imported.field_strength.expect("every export carries B") - field).abs();
        assert!(
            df <= tol_h.max(1e-6 * field),
            "{format}: field differs by {df}"
        );
        for m in &raws {
            let want = soft * (m - hard);
            let got = if format == ExportFormat::Matlab {
                // magcal: C = (D − b)·A with D a row vector; A is the file's matrix.
                let a = imported.soft_iron.transpose();
                ((m - imported.hard_iron).transpose() * a).transpose()
            } else {
                imported.apply(m)
            };
            assert!((got - want).amax() < 1e-4, "{format}: {got:?} vs {want:?}");
        }
    }
}

#[test]
fn motioncal_export_to_stdout_is_the_68_byte_packet() {
    let path = simulated("7");
    let out = imulab(&[
        "calibrate",
        path.to_str().expect("utf-8"),
        "--export",
        "motioncal",
    ]);
    // The test harness's stdout is a pipe, not a terminal: the packet is written.
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.stdout.len(), 68);
    assert_eq!(&out.stdout[..2], &[117, 84]);
    let p = imulab_core::calibration::packet::decode_motioncal_packet(&out.stdout).expect("valid");
    assert!(
        p.accel_offset_m_s2
            .iter()
            .chain(&p.gyro_offset_rad_s)
            .all(|v| *v == 0.0)
    );
}

#[test]
fn bad_input_is_a_one_line_error_with_a_non_zero_exit() {
    let garbage = temp_path("garbage.bin");
    std::fs::write(&garbage, common::garbage()).expect("write");
    let few = temp_path("few.csv");
    std::fs::write(&few, "1,2,3\n4,5,6\n7,8,10\n").expect("write");
    let plane = temp_path("plane.csv");
    let mut text = String::new();
    for k in 0..200 {
        let a = f64::from(k) * 0.1;
        writeln!(text, "{},{},0", 40.0 * a.cos(), 40.0 * a.sin()).expect("write");
    }
    std::fs::write(&plane, text).expect("write");
    let sim = simulated("8");
    let (garbage, few, plane, sim) = (
        garbage.to_str().expect("utf-8").to_owned(),
        few.to_str().expect("utf-8").to_owned(),
        plane.to_str().expect("utf-8").to_owned(),
        sim.to_str().expect("utf-8").to_owned(),
    );
    let cases: Vec<Vec<&str>> = vec![
        vec!["calibrate", "/nonexistent/imulab/none.csv"],
        vec!["calibrate", &garbage],
        vec!["calibrate", &few],
        vec!["calibrate", &plane],
        vec!["calibrate", &sim, "--model", "11"],
        vec!["calibrate", &sim, "--export", "csv"],
        vec!["calibrate", &sim, "--field", "-3"],
        vec!["calibrate", &sim, "--field", "nan"],
        vec!["calibrate", &sim, "--json", "--export", "matlab"],
        vec!["calibrate", &plane, "--model", "joint"],
    ];
    for args in cases {
        let out = imulab(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("imulab: error:"), "{args:?}: {stderr}");
    }
}
