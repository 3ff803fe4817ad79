//! The malformed-file corpus through the real `imulab` binary: `info`, `fuse` and
//! `calibrate` on empty, binary, UTF-16 (with a byte-order mark: read, also gzipped, tab-delimited
//! as Excel's "Unicode text", with an unpaired surrogate; without one: refused), UTF-8 BOM, CRLF,
//! mixed delimiters, header-only, over-long lines, truncated gzip and a 2 GiB sparse file.
//!
//! Every case is generated here into a temporary directory (nothing big is committed; the 2 GiB
//! file is sparse, made with `File::set_len`). Each run must: not panic (exit code 101 or
//! "panicked" on stderr), fail with a non-zero exit code and exactly one line
//! `imulab: error: FILE: CAUSE` naming the cause where the file cannot be used, succeed where it
//! can (saying what was skipped), and keep the child's peak memory bounded (measured with
//! `getrusage(RUSAGE_CHILDREN)`, the largest resident set of any child waited for).
//!
//! The same table, with the messages, is in RELIABILITY.md ("Malformed inputs").

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Rows of the valid recording: a full-sphere magnetometer tumble (so `calibrate` can fit it).
const ROWS: usize = 400;
/// The parser's default line limit (core's `DEFAULT_MAX_LINE_BYTES`).
const MAX_LINE: usize = 64 * 1024;
/// Peak resident set allowed for any child, bytes.
const MAX_RSS_BYTES: u64 = 300 << 20;

const HEADER: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
                      Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),\
                      Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)";

/// One data row per Fibonacci-sphere direction: field of 45 µT, hard iron (10, −20, 30) µT.
fn rows(delimiter_of: impl Fn(usize) -> char) -> Vec<String> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..ROWS)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / ROWS as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let m = [
                10.0 + 45.0 * r * phi.cos(),
                -20.0 + 45.0 * r * phi.sin(),
                30.0 + 45.0 * z,
            ];
            let t = i as f64 / 100.0;
            let fields = [
                format!("{t:.2}"),
                "0.5".into(),
                "-0.25".into(),
                "1".into(),
                "0".into(),
                "0".into(),
                "1".into(),
                format!("{:.3}", m[0]),
                format!("{:.3}", m[1]),
                format!("{:.3}", m[2]),
            ];
            fields.join(&delimiter_of(i).to_string())
        })
        .collect()
}

fn csv(newline: &str) -> String {
    let mut s = String::from(HEADER);
    s.push_str(newline);
    for row in rows(|_| ',') {
        s.push_str(&row);
        s.push_str(newline);
    }
    s
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).expect("gzip into memory");
    enc.finish().expect("gzip into memory")
}

fn utf16(text: &str, big_endian: bool, bom: bool) -> Vec<u8> {
    let mut out = Vec::new();
    if bom {
        out.extend_from_slice(if big_endian {
            &[0xFE, 0xFF]
        } else {
            &[0xFF, 0xFE]
        });
    }
    for unit in text.encode_utf16() {
        out.extend_from_slice(&if big_endian {
            unit.to_be_bytes()
        } else {
            unit.to_le_bytes()
        });
    }
    out
}

fn dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-malformed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir().join(name);
    std::fs::write(&path, bytes).expect("write temp file");
    path
}

fn run(command: &str, path: &Path) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imulab"));
    cmd.arg(command).arg(path);
    if command == "fuse" {
        cmd.arg("--out")
            .arg(dir().join(format!("fused-{}.csv", std::process::id())));
    }
    cmd.output().expect("imulab runs")
}

/// What a command must do with a file.
enum Expect {
    /// Fails: non-zero exit, nothing on stdout, one line on stderr with every fragment.
    Fails(&'static [&'static str]),
    /// Succeeds; if `note` is given, the read warnings are reported (`info` in its JSON,
    /// `fuse`/`calibrate` in one stderr line) and contain it.
    Works { note: Option<&'static str> },
}

fn check(case: &str, path: &Path, expect: &Expect) -> Vec<String> {
    let mut report = Vec::new();
    for command in ["info", "fuse", "calibrate"] {
        let out = run(command, path);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let code = out.status.code();
        assert!(
            code.is_some() && code != Some(101) && !stderr.contains("panicked"),
            "{case}: imulab {command} crashed ({code:?}): {stderr}"
        );
        match expect {
            Expect::Fails(fragments) => {
                assert_ne!(code, Some(0), "{case}: imulab {command} should fail");
                assert!(stdout.is_empty(), "{case}: {command}: stdout {stdout:?}");
                let lines: Vec<&str> = stderr.trim_end().lines().collect();
                assert_eq!(lines.len(), 1, "{case}: {command}: one line: {stderr:?}");
                let line = lines[0];
                assert!(line.starts_with("imulab: error: "), "{case}: {line}");
                for f in *fragments {
                    assert!(line.contains(f), "{case}: {command}: {f:?} not in {line:?}");
                }
                report.push(format!("{case} | {command} | {code:?} | {line}"));
            }
            Expect::Works { note } => {
                assert_eq!(code, Some(0), "{case}: imulab {command}: {stderr}");
                if let Some(note) = note {
                    let text = if command == "info" { &stdout } else { &stderr };
                    assert!(
                        text.contains(note),
                        "{case}: {command}: {note:?} not in {text}"
                    );
                }
                let said = stderr
                    .lines()
                    .find(|l| l.starts_with("imulab: warning"))
                    .unwrap_or("ok");
                report.push(format!("{case} | {command} | {code:?} | {said}"));
            }
        }
    }
    report
}

/// Largest peak resident set of any child process waited for so far, bytes.
#[expect(
    unsafe_code,
    reason = "getrusage is a libc call; the block says why it is sound"
)]
fn children_peak_rss_bytes() -> u64 {
    // SAFETY: getrusage only writes into the zero-initialised struct we pass; RUSAGE_CHILDREN
    // is a valid `who`. No other memory is touched.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_CHILDREN, &raw mut usage) != 0 {
            return 0;
        }
        usage
    };
    // Linux reports ru_maxrss in KiB.
    u64::try_from(usage.ru_maxrss).unwrap_or(0) * 1024
}

#[test]
fn unusable_files_fail_with_one_line_naming_the_cause() {
    let text = csv("\n");
    let gz = gzip(text.as_bytes());
    let garbage: Vec<u8> = (0..4096_u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 | 0x80)
        .collect();
    let mut long_first = vec![b'7'; MAX_LINE + 1];
    long_first.push(b'\n');
    long_first.extend_from_slice(text.as_bytes());
    let cases: [(&str, Vec<u8>, &[&str]); 7] = [
        ("empty.csv", Vec::new(), &["empty.csv", "empty input"]),
        ("binary.bin", garbage, &["binary data", "line 1"]),
        (
            "utf16le-nobom.csv",
            utf16(&text, false, false),
            &["UTF-16", "no byte-order mark", "save it as UTF-8"],
        ),
        (
            "header-only.csv",
            format!("{HEADER}\n").into_bytes(),
            &["no samples could be read", "no data rows"],
        ),
        (
            "long-first-line.csv",
            long_first,
            &["line 1 is longer than the 65536-byte line limit"],
        ),
        (
            "truncated-header.csv.gz",
            gz.get(..12).unwrap_or_default().to_vec(),
            &["corrupt gzip data"],
        ),
        (
            "only-a-newline.csv",
            b"\n\r\n  \n".to_vec(),
            &["empty input"],
        ),
    ];
    let mut table = Vec::new();
    for (name, bytes, fragments) in cases {
        let path = write(name, &bytes);
        table.extend(check(name, &path, &Expect::Fails(fragments)));
    }
    println!("{}", table.join("\n"));
}

#[test]
fn damaged_but_readable_files_work_and_say_what_was_skipped() {
    let text = csv("\n");
    let gz = gzip(text.as_bytes());
    let mut mixed = format!("{HEADER}\n");
    for row in rows(|i| if i % 5 == 2 { ';' } else { ',' }) {
        writeln!(mixed, "{row}").expect("write to string");
    }
    let mut long_inside = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 10 {
            long_inside.push_str(&"9".repeat(MAX_LINE + 1));
            long_inside.push('\n');
        }
        long_inside.push_str(line);
        long_inside.push('\n');
    }
    // Excel's "Unicode text": UTF-16 LE with its byte-order mark, tab-delimited, CRLF.
    let excel = csv("\r\n").replace(',', "\t");
    // A lone high surrogate in the middle of row 3 (line 4): that row is lost, and said so.
    let mut lone: Vec<u16> = text.encode_utf16().collect();
    let line4 = lone
        .iter()
        .enumerate()
        .filter(|(_, u)| **u == u16::from(b'\n'))
        .nth(2)
        .map(|(i, _)| i + 3)
        .expect("line 4");
    lone.insert(line4, 0xD800);
    let lone: Vec<u8> = [0xFF, 0xFE]
        .into_iter()
        .chain(lone.iter().flat_map(|u| u.to_le_bytes()))
        .collect();
    let cases: [(&str, Vec<u8>, Option<&str>); 11] = [
        ("utf16le.csv", utf16(&text, false, true), None),
        ("utf16be.csv", utf16(&text, true, true), None),
        ("utf16le-excel.txt", utf16(&excel, false, true), None),
        ("utf16be.csv.gz", gzip(&utf16(&text, true, true)), None),
        (
            "utf16le-unpaired-surrogate.csv",
            lone,
            Some("line 4: an unpaired UTF-16 surrogate (D800), read as U+FFFD"),
        ),
        (
            "utf8-bom.csv",
            [&b"\xEF\xBB\xBF"[..], text.as_bytes()].concat(),
            None,
        ),
        ("crlf.csv", csv("\r\n").into_bytes(), None),
        (
            "mixed-delimiters.csv",
            mixed.into_bytes(),
            Some("line 4: not a data row, skipped: its fields are separated by ';'"),
        ),
        (
            "long-line-inside.csv",
            long_inside.into_bytes(),
            Some("line 11: 65537 bytes, longer than the 65536-byte line limit; skipped"),
        ),
        (
            "truncated.csv.gz",
            gz.get(..gz.len() * 2 / 3).unwrap_or_default().to_vec(),
            Some("gzip stream is truncated or corrupt"),
        ),
        ("whole.csv.gz", gz.clone(), None),
    ];
    let mut table = Vec::new();
    for (name, bytes, note) in cases {
        let path = write(name, &bytes);
        table.extend(check(name, &path, &Expect::Works { note }));
        // The readable rows are all there (a BOM, CRLF or UTF-16 loses none).
        if note.is_none() {
            let out = run("info", &path);
            let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
            assert_eq!(json["samples"], ROWS, "{name}: {json}");
        }
    }
    println!("{}", table.join("\n"));
}

#[test]
fn a_2_gib_sparse_file_fails_fast_and_memory_stays_bounded() {
    let path = dir().join("sparse-2gib.bin");
    let file = std::fs::File::create(&path).expect("create sparse file");
    file.set_len(2 << 30).expect("sparse 2 GiB");
    drop(file);
    let table = check(
        "sparse-2gib.bin",
        &path,
        &Expect::Fails(&["binary data", "line 1"]),
    );
    let _ = std::fs::remove_file(&path);
    // A line of digits far over the limit (4 MiB, no newline): gives up at the limit.
    let mut long = vec![b'1'; 4 << 20];
    long.extend_from_slice(b"\n0,0,0,0\n");
    let long_path = write("long-4mib.csv", &long);
    let mut table2 = check(
        "long-4mib.csv",
        &long_path,
        &Expect::Fails(&["line 1 is longer than the 65536-byte line limit"]),
    );
    let _ = std::fs::remove_file(&long_path);
    let peak = children_peak_rss_bytes();
    table2.extend(table);
    println!("{}", table2.join("\n"));
    println!(
        "peak RSS of any child: {:.1} MiB",
        peak as f64 / f64::from(1 << 20)
    );
    assert!(peak > 0, "getrusage reported nothing");
    assert!(peak < MAX_RSS_BYTES, "peak RSS {peak} bytes");
}
