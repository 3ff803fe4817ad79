//! `imulab ports`, `record` and `send-cal` against a fake device on a pseudo-terminal pair
//! (unix): the test holds the master side, the program opens the slave's path as a serial
//! port. The fake device streams `Raw:` lines made from simulator truth, reads what the
//! program sends, checks a received packet against the packet's published layout (header
//! `0x75 0x54`, 16 little-endian f32, CRC-16/MODBUS low byte first, computed here
//! independently) and echoes `Cal1:`/`Cal2:` like the Adafruit sketch (3 and 4 decimals),
//! wrongly, or not at all.
#![cfg(unix)]

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use serialport::{SerialPort as _, TTYPort};

#[path = "common/strict_csv.rs"]
mod strict_csv;

/// Held while a pty pair's descriptors are not yet close-on-exec and while a child is
/// spawned: a child that inherited another test's master would keep that pty alive after the
/// fake device closes it (no hang-up, no "device unplugged").
static FD_LOCK: Mutex<()> = Mutex::new(());

fn imulab(args: &[&str]) -> Output {
    let child = {
        let _guard = FD_LOCK.lock().unwrap_or_else(PoisonError::into_inner);
        Command::new(env!("CARGO_BIN_EXE_imulab"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("runs")
    };
    child.wait_with_output().expect("runs")
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-live-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// CRC-16/MODBUS (reflected polynomial 0xA001, init 0xFFFF) computed a byte at a time from a
/// 256-entry table: a different algorithm from core's bit-at-a-time loop, so that the two
/// agreeing is evidence.
fn crc16(bytes: &[u8]) -> u16 {
    let table: Vec<u16> = (0..=255_u16)
        .map(|i| {
            (0..8).fold(i, |c, _| {
                if c & 1 == 1 {
                    (c >> 1) ^ 0xA001
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    bytes.iter().fold(0xFFFF_u16, |crc, &b| {
        (crc >> 8) ^ table[usize::from((crc ^ u16::from(b)) & 0xFF)]
    })
}

/// What the fake device answers to a valid packet.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Echo {
    Correct,
    /// Hard iron x echoed 0.5 µT off.
    Wrong,
    Never,
}

#[derive(Clone, Debug)]
struct DeviceConfig {
    /// Lines to stream (each without its `\n`), then idle.
    lines: Vec<String>,
    /// Insert a line of garbage bytes after every this many lines.
    garbage_every: Option<usize>,
    /// Close the port after the lines (an unplug).
    close_after: bool,
    echo: Echo,
    /// Print an old calibration (all zero, identity) before streaming, as sketches do
    /// periodically.
    stale_echo_first: bool,
}

#[derive(Debug, Default)]
struct DeviceLog {
    /// Valid packets received (CRC over all 68 bytes 0, header 117 84).
    packets: Vec<[u8; 68]>,
    /// Garbage lines sent.
    garbage_lines: usize,
    /// Every byte the program wrote to the port, packet or not.
    received_bytes: usize,
}

struct FakeDevice {
    path: String,
    // Held open so the pty lives while the program opens and closes its side.
    _slave: TTYPort,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<DeviceLog>>,
}

impl FakeDevice {
    fn start(config: DeviceConfig) -> Self {
        let (master, slave) = {
            let _guard = FD_LOCK.lock().unwrap_or_else(PoisonError::into_inner);
            let (mut master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
            master
                .set_timeout(Duration::from_millis(5))
                .expect("timeout");
            // posix_openpt has no O_CLOEXEC: keep close-on-exec duplicates (F_DUPFD_CLOEXEC)
            // and close the originals before any child is spawned.
            let pair = (
                master.try_clone_native().expect("dup master"),
                slave.try_clone_native().expect("dup slave"),
            );
            drop((master, slave));
            pair
        };
        let path = slave.name().expect("slave path");
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || device(master, &config, &stop))
        };
        Self {
            path,
            _slave: slave,
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> DeviceLog {
        self.stop.store(true, Ordering::Relaxed);
        self.thread
            .take()
            .expect("running")
            .join()
            .expect("device thread")
    }
}

fn write_all(port: &mut TTYPort, mut bytes: &[u8], stop: &AtomicBool) {
    while !bytes.is_empty() && !stop.load(Ordering::Relaxed) {
        match port.write(bytes) {
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("device write: {e}"),
        }
    }
}

fn echo_lines(floats: &[f32; 16], echo: Echo) -> String {
    let mut cal1: Vec<f32> = floats[..10].to_vec();
    if echo == Echo::Wrong {
        cal1[6] += 0.5;
    }
    // Adafruit's receiver fills mag_softiron[0..9] from offsets 10, 13, 14, 13, 11, 15, 14, 15, 12.
    let s = [10, 13, 14, 13, 11, 15, 14, 15, 12].map(|i| floats[i]);
    let c1: Vec<String> = cal1.iter().map(|v| format!("{v:.3}")).collect();
    let c2: Vec<String> = s.iter().map(|v| format!("{v:.4}")).collect();
    format!("Cal1:{}\r\nCal2:{}\r\n", c1.join(","), c2.join(","))
}

fn floats_of(packet: &[u8; 68]) -> [f32; 16] {
    std::array::from_fn(|i| {
        let k = 2 + 4 * i;
        f32::from_le_bytes([packet[k], packet[k + 1], packet[k + 2], packet[k + 3]])
    })
}

/// The device: stream the lines (a few per turn), read and answer packets; close or idle.
fn device(mut port: TTYPort, config: &DeviceConfig, stop: &AtomicBool) -> DeviceLog {
    let mut log = DeviceLog::default();
    let mut received = Vec::new();
    let mut buf = [0_u8; 4096];
    let mut next = 0;
    if config.stale_echo_first {
        let mut old = [0.0_f32; 16];
        old[9] = 50.0;
        old[10] = 1.0;
        old[11] = 1.0;
        old[12] = 1.0;
        write_all(&mut port, echo_lines(&old, Echo::Correct).as_bytes(), stop);
    }
    let mut done_at: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let mut chunk = String::new();
        for line in config.lines.iter().skip(next).take(10) {
            chunk.push_str(line);
            chunk.push('\n');
            next += 1;
            if config.garbage_every.is_some_and(|k| next % k == 0) {
                let mut bytes = chunk.into_bytes();
                bytes.extend_from_slice(&[0xff, 0xfe, 0x00, 0x13, b'%', 0x80, b'\n']);
                chunk = String::from_utf8_lossy(&bytes).into_owned();
                log.garbage_lines += 1;
            }
        }
        write_all(&mut port, chunk.as_bytes(), stop);
        match port.read(&mut buf) {
            Ok(n) => {
                received.extend_from_slice(&buf[..n]);
                log.received_bytes += n;
            }
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("device read: {e}"),
        }
        // Packets: a header, 68 bytes, CRC over all of them 0.
        while let Some(at) = received.windows(2).position(|w| w == [117, 84]) {
            if received.len() < at + 68 {
                break;
            }
            let packet: [u8; 68] = received[at..at + 68].try_into().expect("68 bytes");
            if crc16(&packet) == 0 {
                received.drain(..at + 68);
                log.packets.push(packet);
                if config.echo != Echo::Never {
                    let text = echo_lines(&floats_of(&packet), config.echo);
                    write_all(&mut port, text.as_bytes(), stop);
                }
            } else {
                received.drain(..=at);
            }
        }
        if next >= config.lines.len() && config.close_after {
            // Let the program read the last lines before the hang-up discards them.
            let t = *done_at.get_or_insert_with(Instant::now);
            if t.elapsed() > Duration::from_millis(300) {
                drop(port);
                return log;
            }
        }
    }
    log
}

/// `Raw:` lines of a short simulated recording (counts: 8192/g, 16/(°/s), 10/µT) and the
/// counts themselves.
fn raw_lines(n: usize) -> (Vec<String>, Vec<[i32; 9]>) {
    let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
        duration_secs: n as f64 / 100.0 + 0.5,
        rate_hz: 100.0,
        hard_iron_ut: nalgebra::Vector3::new(20.0, -12.0, 35.0),
        ..imulab_core::sim::SimConfig::default()
    })
    .expect("simulate");
    let mut lines = Vec::new();
    let mut counts = Vec::new();
    for s in out.samples.iter().take(n) {
        let a = s.accel_m_per_s2.expect("accel") * (8192.0 / STANDARD_GRAVITY_M_PER_S2);
        let g = s.gyro_rad_per_s.expect("gyro") * (16.0 * 180.0 / std::f64::consts::PI);
        let m = s.mag_ut.expect("mag") * 10.0;
        let c = [a.x, a.y, a.z, g.x, g.y, g.z, m.x, m.y, m.z].map(|v| v.round() as i32);
        let text: Vec<String> = c.iter().map(ToString::to_string).collect();
        lines.push(format!("Raw:{}", text.join(",")));
        counts.push(c);
    }
    (lines, counts)
}

/// The header and rows of a recording, read as a plain CSV by a reader that knows nothing of
/// imulab (line 1 the header, every row the header's columns, numbers); and its sidecar
/// `FILE.csv.json`, which must describe it.
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let bytes = std::fs::read(path).expect("recording");
    let (header, rows) = strict_csv::check_numeric_csv(&bytes);
    let name = path.file_name().expect("name").to_string_lossy();
    let sidecar_path = path.with_file_name(format!("{name}.json"));
    let sidecar: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&sidecar_path).expect("the sidecar beside it"))
            .expect("the sidecar is JSON");
    assert_eq!(sidecar["imulab_sidecar"], 1, "{sidecar}");
    assert_eq!(sidecar["kind"], "live recording", "{sidecar}");
    assert_eq!(sidecar["file"], name.as_ref(), "{sidecar}");
    assert_eq!(sidecar["samples"], rows.len(), "{sidecar}");
    assert_eq!(sidecar["magnetometer_columns"], "raw", "{sidecar}");
    assert_eq!(sidecar["format"], "MotionCal Raw:/Uni:", "{sidecar}");
    assert!(
        sidecar["source"]
            .as_str()
            .is_some_and(|s| s.contains("Serial")),
        "{sidecar}"
    );
    assert!(sidecar["calibration"].is_null(), "{sidecar}");
    (header, rows)
}

fn check_rows_against_counts(header: &[String], rows: &[Vec<f64>], counts: &[[i32; 9]]) {
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let (gx, ax, mx) = (
        col("Gyroscope X (deg/s)"),
        col("Accelerometer X (g)"),
        col("Magnetometer X (uT)"),
    );
    assert_eq!(col("Time (s)"), 0);
    for (i, (row, c)) in rows.iter().zip(counts).enumerate() {
        for k in 0..3 {
            let close = |got: f64, want: f64| (got - want).abs() <= 1e-9 * (1.0 + want.abs());
            assert!(
                close(row[ax + k], f64::from(c[k]) / 8192.0),
                "row {i} accel {k}"
            );
            assert!(
                close(row[gx + k], f64::from(c[3 + k]) / 16.0),
                "row {i} gyro {k}"
            );
            assert!(
                close(row[mx + k], f64::from(c[6 + k]) / 10.0),
                "row {i} mag {k}"
            );
        }
        // Raw: lines carry no time: the 100 Hz of --rate-hz.
        assert!((row[0] - i as f64 / 100.0).abs() < 1e-9, "row {i} time");
    }
}

#[test]
fn ports_lists_and_prints_json() {
    let out = imulab(&["ports", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let list = v.as_array().expect("an array");
    for p in list {
        assert!(p["path"].is_string() && p["description"].is_string(), "{p}");
    }
    assert!(imulab(&["ports"]).status.success());
    for cmd in ["ports", "record", "send-cal"] {
        let out = imulab(&[cmd, "--help"]);
        assert!(out.status.success());
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

#[test]
fn record_converts_units_and_reports_garbage() {
    let (lines, counts) = raw_lines(300);
    let dev = FakeDevice::start(DeviceConfig {
        lines,
        garbage_every: Some(25),
        close_after: false,
        echo: Echo::Never,
        stale_echo_first: false,
    });
    let out_path = temp_path("record.csv");
    let out = imulab(&[
        "record",
        "--port",
        &dev.path,
        "--baud",
        "115200",
        "--samples",
        "200",
        "--rate-hz",
        "100",
        "--out",
        out_path.to_str().expect("utf-8"),
    ]);
    let log = dev.finish();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("recorded 200 samples"), "{stderr}");
    // The garbage lines among the first 200 samples are counted and quoted.
    assert!(log.garbage_lines >= 8, "{}", log.garbage_lines);
    assert!(stderr.contains("lines could not be parsed"), "{stderr}");
    assert!(stderr.contains("line 26:"), "{stderr}");
    let (header, rows) = csv_rows(&out_path);
    assert_eq!(rows.len(), 200);
    check_rows_against_counts(&header, &rows, &counts);
}

#[test]
fn record_stops_cleanly_when_the_device_goes_away() {
    let (lines, counts) = raw_lines(120);
    let dev = FakeDevice::start(DeviceConfig {
        lines,
        garbage_every: None,
        close_after: true,
        echo: Echo::Never,
        stale_echo_first: false,
    });
    let out_path = temp_path("unplug.csv");
    let out = imulab(&[
        "record",
        "--port",
        &dev.path,
        "--seconds",
        "30",
        "--rate-hz",
        "100",
        "--out",
        out_path.to_str().expect("utf-8"),
    ]);
    dev.finish();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Non-zero: the recording is shorter than asked; what arrived is written.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("device unplugged"), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("imulab: error:"), "{stderr}");
    let (header, rows) = csv_rows(&out_path);
    // The parser holds the last Raw: line back (its Uni: twin may follow).
    assert!((119..=120).contains(&rows.len()), "{}", rows.len());
    check_rows_against_counts(&header, &rows, &counts);
}

/// A calibration JSON as `imulab calibrate --json` prints it, from a simulated recording.
fn calibration_json() -> &'static (PathBuf, serde_json::Value) {
    static CAL: OnceLock<(PathBuf, serde_json::Value)> = OnceLock::new();
    CAL.get_or_init(|| {
        let sim = temp_path("sim.csv");
        let out = imulab(&[
            "simulate",
            "--seconds",
            "30",
            "--out",
            sim.to_str().expect("utf-8"),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let out = imulab(&["calibrate", sim.to_str().expect("utf-8"), "--json"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let path = temp_path("cal.json");
        std::fs::write(&path, &out.stdout).expect("write cal.json");
        (path, serde_json::from_slice(&out.stdout).expect("JSON"))
    })
}

fn send_cal(echo: Echo, timeout: &str) -> (Output, DeviceLog, Duration) {
    send_cal_file(calibration_json().0.as_path(), echo, timeout)
}

fn send_cal_file(cal: &Path, echo: Echo, timeout: &str) -> (Output, DeviceLog, Duration) {
    let (lines, _) = raw_lines(400);
    let dev = FakeDevice::start(DeviceConfig {
        lines,
        garbage_every: None,
        close_after: false,
        echo,
        stale_echo_first: true,
    });
    let start = Instant::now();
    let out = imulab(&[
        "send-cal",
        "--port",
        &dev.path,
        "--baud",
        "115200",
        cal.to_str().expect("utf-8"),
        "--timeout",
        timeout,
    ]);
    let took = start.elapsed();
    (out, dev.finish(), took)
}

/// The received packet carries the JSON's calibration (rounded to the echo's decimals).
fn check_packet(packet: &[u8; 68], json: &serde_json::Value) {
    assert_eq!(&packet[..2], &[0x75, 0x54]);
    let stored = u16::from_le_bytes([packet[66], packet[67]]);
    assert_eq!(stored, crc16(&packet[..66]));
    let f = floats_of(packet);
    for (i, v) in f[..6].iter().enumerate() {
        assert_eq!(v.to_bits(), 0, "offset {i}: {v}");
    }
    let num = |v: &serde_json::Value| v.as_f64().expect("number");
    for k in 0..3 {
        let want = num(&json["hard_iron"][k]);
        assert!(
            (f64::from(f[6 + k]) - want).abs() <= 5.1e-4,
            "hard iron {k}"
        );
    }
    assert!((f64::from(f[9]) - num(&json["field_strength"])).abs() <= 5.1e-4);
    // xx, yy, zz, xy, xz, yz.
    for (slot, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
        .into_iter()
        .enumerate()
    {
        let want = num(&json["soft_iron"][i][j]);
        assert!(
            (f64::from(f[10 + slot]) - want).abs() <= 5.1e-5,
            "soft iron {i}{j}: {} vs {want}",
            f[10 + slot]
        );
    }
}

#[test]
fn send_cal_is_confirmed_by_the_echo() {
    let (out, log, took) = send_cal(Echo::Correct, "5");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.starts_with("confirmed:"), "{stdout}");
    // The stale echo before the packet did not confirm it, nor end it; one send was enough.
    assert_eq!(log.packets.len(), 1, "{stdout}");
    assert!(took < Duration::from_secs(3), "{took:?}");
    check_packet(&log.packets[0], &calibration_json().1);
}

#[test]
fn send_cal_with_a_wrong_echo_fails() {
    let (out, log, _) = send_cal(Echo::Wrong, "1.5");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("not confirmed"), "{stderr}");
    assert!(stderr.contains("hard iron x"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    // Sent at 0 and resent after 1 s.
    assert_eq!(log.packets.len(), 2);
    check_packet(&log.packets[1], &calibration_json().1);
}

#[test]
fn send_cal_without_an_echo_times_out() {
    let (out, log, took) = send_cal(Echo::Never, "0.8");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    // The sketch's periodic echo of its old calibration was seen, never one of this packet.
    assert!(
        stderr.contains("no matching Cal1:/Cal2: echo within 0.8 s"),
        "{stderr}"
    );
    assert_eq!(log.packets.len(), 1);
    assert!(took >= Duration::from_millis(800), "{took:?}");
}

/// A calibration whose value the packet's f32 cannot carry (`MotionCal` would store ±inf) is
/// refused with one line naming the field, exit 1, and not one byte reaches the port; the
/// same file with the value in range is sent and confirmed (so the refusal is the value's).
#[test]
fn send_cal_refuses_values_beyond_f32() {
    let json = &calibration_json().1;
    // JSON has no NaN (core's reader refuses `NaN` and `1e999` as not JSON): a soft-iron entry
    // of -1e300 stands for it, finite as f64, -inf as f32.
    for (field, value, want) in [
        (
            "hard_iron",
            1e39,
            "hard_iron[0] is 1e39, beyond the ±3.4028235e38",
        ),
        (
            "soft_iron",
            -1e300,
            "soft_iron[1][2] is -1e300, beyond the ±3.4028235e38",
        ),
    ] {
        let mut bad = json.clone();
        if field == "hard_iron" {
            bad["hard_iron"][0] = serde_json::json!(value);
        } else {
            bad["soft_iron"][1][2] = serde_json::json!(value);
        }
        let path = temp_path(&format!("cal-{field}-huge.json"));
        std::fs::write(&path, serde_json::to_vec(&bad).expect("JSON")).expect("write");
        let (out, log, _) = send_cal_file(&path, Echo::Correct, "2");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.starts_with("imulab: error: "), "{stderr}");
        assert!(stderr.contains(want), "{stderr}");
        assert!(stderr.contains("nothing sent"), "{stderr}");
        assert!(out.stdout.is_empty());
        assert_eq!(log.received_bytes, 0, "bytes written to the port");
        assert!(log.packets.is_empty());
    }
    // The control: the calibration as printed goes through and reaches the port.
    let (out, log, _) = send_cal(Echo::Correct, "5");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(log.received_bytes, 68);
}

#[test]
fn send_cal_and_record_errors_are_one_line() {
    let out = imulab(&[
        "record",
        "--port",
        "/dev/imulab-no-such-port",
        "--samples",
        "10",
        "--out",
        temp_path("none.csv").to_str().expect("utf-8"),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("/dev/imulab-no-such-port"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    let bad = temp_path("bad.json");
    std::fs::write(&bad, b"{\"hard_iron\": 1}").expect("write");
    let out = imulab(&[
        "send-cal",
        "--port",
        "/dev/imulab-no-such-port",
        bad.to_str().expect("utf-8"),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("hard_iron"), "{stderr}");
    // Neither or both of --seconds/--samples is a usage error.
    let out = imulab(&["record", "--port", "x", "--out", "y"]);
    assert_eq!(out.status.code(), Some(2));
}
