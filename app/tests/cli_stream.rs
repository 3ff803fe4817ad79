//! `imulab fuse` and `imulab info` stream the file: their output must be byte for byte what
//! the whole-buffer path gives (the recording parsed at once, the filter run over all its
//! samples, the summary of the recording in memory), on files with bad rows, NaN and infinite
//! values, huge values, time going backwards, repeats and gaps, plain and gzip-compressed, and
//! whatever the chunking (rows and the gzip stream cut at the read size).

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use imulab_core::filter::{self, EarthFrame, SensorRemap};
use imulab_core::formats::{ParseOptions, parse_bytes, write};

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-stream-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write temp file");
    path
}

/// An x-io CSV of `n` rows (about 90 bytes each: several read chunks for n ≥ 30,000) with
/// every kind of damage the parser skips, counts or keeps: non-numeric fields, NaN and inf,
/// huge values, short rows, text lines, time going backwards, repeated times and gaps.
fn damaged_csv(n: usize) -> String {
    let mut s = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),\
         Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n",
    );
    let mut t = 0.0_f64;
    for i in 0..n {
        // 100 Hz with a little jitter; a gap every 7,001 rows.
        t += if i % 7001 == 7000 { 0.35 } else { 0.01 } + 1e-5 * ((i * 37 % 11) as f64 - 5.0);
        let yaw = 0.3 * t;
        let (mx, my) = (20.0 * yaw.cos(), -20.0 * yaw.sin());
        let time = match i % 5003 {
            17 => t - 0.5, // backwards
            18 => t - 0.01,
            _ => t,
        };
        let row = match i % 997 {
            10 => format!("{time},abc,0,17,0,0,1,{mx},{my},40"),
            20 => format!("{time},NaN,0,17,0,0,1,{mx},{my},40"),
            30 => format!("{time},0,inf,17,0,0,1,{mx},{my},40"),
            40 => format!("{time},0,0,1e300,0,0,1,{mx},{my},40"),
            50 => format!("{time},0,0,17,0,0,-inf,{mx},{my},40"),
            60 => format!("{time},0,0,17,0,0,1,NaN,{my},40"),
            70 => format!("{time},0,0,17"),
            80 => "# a comment in the middle".to_owned(),
            90 => format!("{time},0,0,17,0,0,1e200,{mx},{my},40"),
            100 => format!("NaN,0,0,17,0,0,1,{mx},{my},40"),
            _ if i % 4001 == 3 => format!("{},0,0,17,0,0,1,{mx},{my},40", t - 0.01),
            _ => format!("{time},0.1,-0.2,17,0.01,-0.02,0.999,{mx:.4},{my:.4},40"),
        };
        writeln!(s, "{row}").expect("write");
    }
    s
}

/// What `imulab fuse` wrote before it streamed: the whole recording parsed, filtered at once.
fn fuse_whole(bytes: &[u8], filter_name: &str, frame: EarthFrame, offline: bool) -> Vec<u8> {
    let rec = parse_bytes(bytes, &ParseOptions::default()).expect("parses");
    let use_mag = rec.sensors.mag;
    let orientations: Vec<_> = if offline {
        // The whole recording held compactly, as `--offline` holds it.
        let mut compact = filter::CompactRecording::new();
        for s in &rec.samples {
            compact.push(s);
        }
        let mut ned = filter::CompactOrientations::new(rec.samples.len());
        filter::offline::smooth_into(filter_name, use_mag, &compact, &[], &mut ned)
            .expect("smooths");
        (0..rec.samples.len())
            .map(|k| frame.from_ned(filter::OrientationStore::orientation(&ned, k)))
            .collect()
    } else {
        let mut f = filter::build_filter(filter_name, use_mag).expect("filter");
        filter::run_filter_remapped(&mut *f, &rec.samples, &SensorRemap::IDENTITY, frame)
    };
    let mut out = Vec::new();
    imulab_app::cli::fuse::write_csv(&mut out, &rec.samples, &orientations).expect("into a Vec");
    out
}

fn run(args: &[&str], path: &Path) -> std::process::Output {
    let out = imulab().args(args).arg(path).output().expect("runs");
    assert!(
        out.status.success(),
        "imulab {args:?} {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn files() -> Vec<(PathBuf, Vec<u8>)> {
    let csv = damaged_csv(40_000).into_bytes();
    let gz = write::gzip(&csv);
    // A short file, fed in one chunk, and one without a newline at the end.
    let short = damaged_csv(300).into_bytes();
    let unterminated = short.strip_suffix(b"\n").unwrap_or(&short).to_vec();
    vec![
        (temp_file("damaged.csv", &csv), csv),
        (temp_file("damaged.csv.gz", &gz), gz),
        (temp_file("short.csv", &short), short),
        (temp_file("unterminated.csv", &unterminated), unterminated),
    ]
}

#[test]
fn streamed_fuse_writes_the_bytes_of_the_whole_buffer_path() {
    for (path, bytes) in files() {
        for (filter_name, frame_name, frame) in [
            (filter::DEFAULT_FILTER, "ned", EarthFrame::Ned),
            ("madgwick", "enu", EarthFrame::Enu),
            ("mahony", "nwu", EarthFrame::Nwu),
        ] {
            let out = run(
                &["fuse", "--filter", filter_name, "--frame", frame_name],
                &path,
            );
            let whole = fuse_whole(&bytes, filter_name, frame, false);
            assert!(
                out.stdout == whole,
                "{} {filter_name}: streamed output differs ({} vs {} bytes)",
                path.display(),
                out.stdout.len(),
                whole.len()
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
            assert!(
                stderr.contains(&format!("fused {} samples", rec.samples.len())),
                "{stderr}"
            );
            // The first read warning, as before.
            let first = rec.warnings.first().expect("the file has warnings");
            assert!(stderr.contains(first.as_str()), "{stderr}");
        }
        let out = run(&["fuse", "--offline"], &path);
        let whole = fuse_whole(&bytes, filter::DEFAULT_FILTER, EarthFrame::Ned, true);
        assert!(
            out.stdout == whole,
            "{}: offline output differs",
            path.display()
        );
    }
}

#[test]
fn streamed_info_prints_the_summary_of_the_whole_recording() {
    for (path, bytes) in files() {
        let out = run(&["info"], &path);
        let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
        let whole = serde_json::to_string_pretty(&rec.summary()).expect("JSON") + "\n";
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            whole,
            "{}",
            path.display()
        );
        // The damage is visible in the summary.
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert!(json["timing"]["gaps"].as_u64() > Some(0), "{json}");
        assert!(
            json["timing"]["backwards_steps"].as_u64() > Some(0),
            "{json}"
        );
        assert!(json["warnings_total"].as_u64() > Some(5), "{json}");
    }
}

#[test]
fn a_header_sensor_that_never_shows_is_learnt_before_the_first_row() {
    // Magnetometer columns left empty in 300,000 rows (more than the look-ahead): the file is
    // read once for its sensors, then streamed; the filter runs 6D as with the whole file.
    let mut s = String::from(
        "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
         Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),\
         Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n",
    );
    for i in 0..300_000 {
        writeln!(s, "{},0,0,5,0,0,1,,,", f64::from(i) * 0.01).expect("write");
    }
    let bytes = s.into_bytes();
    let path = temp_file("no_mag_values.csv", &bytes);
    let out = run(&["fuse"], &path);
    let whole = fuse_whole(&bytes, filter::DEFAULT_FILTER, EarthFrame::Ned, false);
    assert!(out.stdout == whole, "streamed output differs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no magnetometer"), "{stderr}");
}

#[test]
fn fuse_refuses_to_overwrite_its_input() {
    let path = temp_file("self.csv", common::xio_csv(100, 100.0, 10.0).as_bytes());
    let out = imulab()
        .arg("fuse")
        .arg(&path)
        .arg("--out")
        .arg(&path)
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--out is the recording itself"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(&path).expect("still there"),
        common::xio_csv(100, 100.0, 10.0).into_bytes()
    );
}

#[cfg(target_os = "linux")]
#[test]
fn a_write_error_ends_the_command_while_the_file_is_still_being_read() {
    // Rows go out while the reading thread is still parsing the file (several chunks ahead):
    // a failed write must end the command with its error, the reader stopped, not hang.
    let (path, _) = files().swap_remove(0);
    let out = imulab()
        .args(["fuse", "--out", "/dev/full"])
        .arg(&path)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("cannot write /dev/full"), "{stderr}");
    assert!(!stderr.contains("fused "), "{stderr}");
}
