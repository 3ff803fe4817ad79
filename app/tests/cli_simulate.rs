//! `imulab simulate`: sample counts, determinism, gzip, and the embedded demo is reproducible.

mod common;

use std::process::Command;

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn simulate(args: &[&str], out: &std::path::Path) -> Vec<u8> {
    let status = imulab()
        .arg("simulate")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    std::fs::read(out).expect("written")
}

fn info(path: &std::path::Path) -> serde_json::Value {
    let out = imulab().arg("info").arg(path).output().expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn simulated_files_have_the_requested_length_and_read_back() {
    let plain = temp_path("sim.csv");
    simulate(&["--seconds", "5", "--seed", "3"], &plain);
    let json = info(&plain);
    assert_eq!(json["samples"], 500);
    assert_eq!(json["format"], "xio_csv");
    let rate = json["rate_hz"].as_f64().expect("rate");
    assert!((rate - 100.0).abs() < 1e-6, "{rate}");

    let gz = temp_path("sim.csv.gz");
    let bytes = simulate(&["--seconds", "5", "--seed", "3", "--rate-hz", "200"], &gz);
    assert_eq!(&bytes[..2], &[0x1f, 0x8b], "gzip magic");
    let json = info(&gz);
    assert_eq!(json["samples"], 1000);
    assert_eq!(json["compressed"], true);
}

#[test]
fn the_same_seed_gives_the_same_file_and_another_seed_does_not() {
    let a = simulate(&["--seconds", "2", "--seed", "11"], &temp_path("a.csv"));
    let b = simulate(&["--seconds", "2", "--seed", "11"], &temp_path("b.csv"));
    let c = simulate(&["--seconds", "2", "--seed", "12"], &temp_path("c.csv"));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn the_embedded_demo_is_reproducible_from_its_documented_command() {
    // The command in app/src/demo.rs.
    let out = temp_path("demo.csv.gz");
    let bytes = simulate(
        &[
            "--seconds",
            "60",
            "--seed",
            "2026",
            "--rate-hz",
            "50",
            "--digits",
            "5",
        ],
        &out,
    );
    assert_eq!(
        bytes,
        imulab_app::demo::DEMO_BYTES,
        "assets/demo.csv.gz is stale: regenerate it with the command in app/src/demo.rs"
    );
    assert!(bytes.len() <= 500 * 1024, "demo is {} bytes", bytes.len());
}

#[test]
fn bad_parameters_are_one_line_errors() {
    for args in [
        &["simulate", "--seconds", "-1", "--out"][..],
        &["simulate", "--digits", "40", "--out"],
    ] {
        let out = imulab()
            .args(args)
            .arg(temp_path("bad.csv"))
            .output()
            .expect("runs");
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    }
}
