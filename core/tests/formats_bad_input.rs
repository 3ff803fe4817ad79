//! Bad input: a clear error or warning naming line and column, what can be read is kept, memory
//! stays bounded, and never a panic.
#![expect(
    clippy::format_push_string,
    reason = "test inputs are built with `push_str(&format!(..))` for readability"
)]

use std::io::Write;

use imulab_core::formats::{FormatKind, ParseError, ParseOptions, StreamParser, parse_bytes};

fn parse(bytes: &[u8]) -> Result<imulab_core::formats::Recording, ParseError> {
    parse_bytes(bytes, &ParseOptions::default())
}

const HEADER: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),\
Magnetometer Y (uT),Magnetometer Z (uT)\n";

fn rows(n: usize) -> String {
    let mut s = String::from(HEADER);
    for i in 0..n {
        s.push_str(&format!("{},1,2,3,0,0,1,20,0,-40\n", i as f64 * 0.01));
    }
    s
}

#[test]
fn empty_and_blank_input() {
    assert_eq!(parse(b"").err(), Some(ParseError::Empty));
    assert_eq!(parse(b"\n\n  \r\n\t\n").err(), Some(ParseError::Empty));
    assert_eq!(
        parse(b"\x1f").err().map(|e| matches!(
            e,
            ParseError::UnknownFormat { .. } | ParseError::Binary { .. }
        )),
        Some(true)
    );
}

#[test]
fn binary_garbage_is_an_error_not_a_panic() {
    let mut state: u64 = 7;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let garbage: Vec<u8> = (0..100_000).map(|_| (next() >> 24) as u8).collect();
    let err = parse(&garbage).expect_err("garbage");
    assert!(
        matches!(
            err,
            ParseError::Binary { .. } | ParseError::UnknownFormat { .. }
        ),
        "{err}"
    );
    assert!(!err.to_string().is_empty());
    // Many random buffers, random chunking, some with a gzip magic: never a panic.
    for round in 0..300 {
        let len = (next() % 3000) as usize;
        let mut buf: Vec<u8> = (0..len).map(|_| (next() >> 16) as u8).collect();
        if round % 3 == 0 && buf.len() > 2 {
            buf[0] = 0x1f;
            buf[1] = 0x8b;
        }
        if round % 5 == 0 {
            // Text-like garbage built from the formats' own pieces.
            let pieces: [&[u8]; 9] = [
                b"Raw:",
                b",",
                b"1",
                b"-",
                b".",
                b"\n",
                b"Time (s)",
                b"nan",
                b"e9",
            ];
            buf = (0..len)
                .flat_map(|_| pieces[(next() % 9) as usize].iter().copied())
                .collect();
        }
        let mut p = StreamParser::new(ParseOptions::default());
        let mut rest = &buf[..];
        while !rest.is_empty() {
            let n = ((next() % 97) as usize + 1).min(rest.len());
            p.feed(&rest[..n]);
            let _ = p.take_samples();
            rest = &rest[n..];
        }
        let _ = p.into_recording();
    }
}

#[test]
fn truncated_last_line_is_reported_and_the_rest_kept() {
    let mut text = rows(10);
    text.push_str("0.1,1,2,3,0,0,1,2"); // cut inside the magnetometer
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 11);
    let last = rec.samples[10];
    assert!(
        last.gyro_rad_per_s.is_some() && last.accel_m_per_s2.is_some() && last.mag_ut.is_none()
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 12") && w.contains("truncated")),
        "{:?}",
        rec.warnings
    );
    let mut text = rows(3);
    text.push_str("0.1,1,");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 3);
}

#[test]
fn non_numeric_field_names_line_and_column() {
    let mut text = rows(3);
    text.push_str("0.03,1,abc,3,0,0,1,20,0,-40\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 4);
    let s = rec.samples[3];
    assert!(s.gyro_rad_per_s.is_none() && s.accel_m_per_s2.is_some() && s.mag_ut.is_some());
    let w = rec
        .warnings
        .iter()
        .find(|w| w.contains("abc"))
        .expect("warning");
    assert!(
        w.contains("line 5") && w.contains("column 3") && w.contains("Gyroscope Y"),
        "{w}"
    );
}

#[test]
fn nan_and_inf_are_missing_values_with_a_warning() {
    let mut text = rows(2);
    text.push_str("0.02,NaN,2,3,inf,0,1,20,0,-40\n0.03,1,2,3,0,0,1,-inf,0,-40\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 4);
    assert!(rec.samples[2].gyro_rad_per_s.is_none() && rec.samples[2].accel_m_per_s2.is_none());
    assert!(rec.samples[2].mag_ut.is_some());
    assert!(rec.samples[3].mag_ut.is_none());
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 4") && w.contains("column 2") && w.contains("NaN")),
        "{:?}",
        rec.warnings
    );
    assert!(rec.samples.iter().all(|s| {
        s.gyro_rad_per_s
            .is_none_or(|v| v.iter().all(|x| x.is_finite()))
    }));
}

#[test]
fn mismatched_column_counts() {
    let mut text = rows(2);
    text.push_str("0.02,1,2,3,0,0,1,20,0,-40,99\n0.03,1,2,3\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 4);
    assert!(rec.samples[3].accel_m_per_s2.is_none());
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 4") && w.contains("11 fields")),
        "{:?}",
        rec.warnings
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 5") && w.contains("4 fields")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn non_monotonic_time() {
    let text = format!(
        "{HEADER}0,1,2,3,0,0,1,20,0,-40\n0.01,1,2,3,0,0,1,20,0,-40\n0.005,1,2,3,0,0,1,20,0,-40\n0.005,1,2,3,0,0,1,20,0,-40\n0.02,1,2,3,0,0,1,20,0,-40\n"
    );
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 5);
    assert_eq!(rec.timing.backwards_steps, 1);
    assert_eq!(rec.timing.repeated_times, 1);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 4") && w.contains("backwards")),
        "{:?}",
        rec.warnings
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 5") && w.contains("repeats")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn text_lines_inside_data_and_headers_only() {
    let mut text = rows(2);
    text.push_str(HEADER);
    text.push_str("0.5,1,2,3,0,0,1,20,0,-40\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 3);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 4") && w.contains("not a data row"))
    );
    match parse(HEADER.as_bytes()) {
        Err(ParseError::NoSamples { format, .. }) => assert_eq!(format, FormatKind::XioCsv),
        other => panic!("{other:?}"),
    }
}

#[test]
fn headerless_wide_rows_and_unknown_text_are_errors() {
    let err = parse(b"1,2,3,4,5,6,7\n1,2,3,4,5,6,7\n").expect_err("no header");
    assert!(
        matches!(err, ParseError::UnknownFormat { line: 1, .. }),
        "{err}"
    );
    let err = parse(b"hello world\nthis is a letter\n").expect_err("text");
    assert!(matches!(err, ParseError::UnknownFormat { .. }), "{err}");
}

#[test]
fn warnings_are_capped_but_counted() {
    let mut text = rows(1);
    for i in 0..10_000 {
        text.push_str(&format!(
            "{},x,2,3,0,0,1,20,0,-40\n",
            1.0 + f64::from(i) * 0.01
        ));
    }
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 10_001);
    assert!(rec.warnings.len() <= 25, "{}", rec.warnings.len());
    assert!(rec.warnings_total >= 10_000);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("more non-numeric field warnings")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn an_enormous_line_does_not_blow_memory() {
    // 256 MiB without a newline, fed in 1 MiB chunks: only the line cap is buffered.
    let mut p = StreamParser::new(ParseOptions::default());
    p.feed(HEADER.as_bytes());
    let junk = vec![b'7'; 1 << 20];
    for _ in 0..256 {
        p.feed(&junk);
    }
    p.feed(b"\n0,1,2,3,0,0,1,20,0,-40\n");
    let rec = p.into_recording().expect("parses");
    assert_eq!(rec.samples.len(), 1);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 2") && w.contains("268435456 bytes")),
        "{:?}",
        rec.warnings
    );
    // Unterminated at the end as well.
    let mut p = StreamParser::new(ParseOptions::default());
    p.feed(rows(2).as_bytes());
    for _ in 0..4 {
        p.feed(&junk);
    }
    let rec = p.into_recording().expect("parses");
    assert_eq!(rec.samples.len(), 2);
    assert!(
        rec.warnings.iter().any(|w| w.contains("longer than")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn truncated_and_corrupt_gzip() {
    let text = rows(2000);
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(text.as_bytes()).expect("gzip");
    let gz = enc.finish().expect("gzip");
    let half = &gz[..gz.len() / 2];
    let rec = parse(half).expect("keeps what was decoded");
    assert!(
        !rec.samples.is_empty() && rec.samples.len() < 2000,
        "{}",
        rec.samples.len()
    );
    assert!(
        rec.warnings.iter().any(|w| w.contains("gzip")),
        "{:?}",
        rec.warnings
    );
    let err =
        parse(&[0x1f, 0x8b, 0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0, 1, 2, 3]).expect_err("corrupt");
    assert!(
        matches!(err, ParseError::Gzip { .. } | ParseError::Empty),
        "{err}"
    );
    let mut flipped = gz.clone();
    let mid = flipped.len() / 3;
    for b in &mut flipped[mid..mid + 50] {
        *b ^= 0x5a;
    }
    let _ = parse(&flipped); // error or partial recording, never a panic
}

#[test]
fn crlf_and_bom() {
    let text = format!("\u{feff}{}", rows(3).replace('\n', "\r\n"));
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 3);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
}

#[test]
fn orientation_files_are_refused_clearly() {
    for text in [
        "Time (s),W,X,Y,Z,Movement\n0,1,0,0,0,0\n",
        "Timestamp (us),W,X,Y,Z\n1,1,0,0,0\n",
    ] {
        let err = parse(text.as_bytes()).expect_err("quaternions are not sensor data");
        assert!(err.to_string().contains("orientation"), "{err}");
    }
}

/// Feed `bytes` in chunks of `chunk` bytes; the error, and whether detection gave up before
/// the end (with the number of bytes fed when it did).
fn feed_chunked(bytes: &[u8], chunk: usize) -> (Result<usize, ParseError>, Option<usize>) {
    let mut p = StreamParser::new(ParseOptions::default());
    let mut gave_up_at = None;
    let mut fed = 0;
    for c in bytes.chunks(chunk) {
        p.feed(c);
        fed += c.len();
        if gave_up_at.is_none() && p.detection_error().is_some() {
            gave_up_at = Some(fed);
        }
    }
    (p.into_recording().map(|r| r.samples.len()), gave_up_at)
}

#[test]
fn utf16_and_overlong_first_lines_fail_early_and_clearly_in_any_chunking() {
    // UTF-16 with a byte-order mark is read (tests/formats_utf16.rs); without one it is
    // refused at its first line.
    let text = rows(50);
    let no_bom: Vec<u8> = text.encode_utf16().flat_map(u16::to_le_bytes).collect();
    let mut long = vec![b'5'; 200_000];
    long.push(b'\n');
    long.extend_from_slice(text.as_bytes());
    let zeros = vec![0_u8; 200_000];
    let limit = imulab_core::formats::DEFAULT_MAX_LINE_BYTES;
    for chunk in [1, 7, 4096, usize::MAX] {
        for (bytes, expect) in [
            (&no_bom, "UTF-16 text (no byte-order mark"),
            (&long, "line 1 is longer than the 65536-byte line limit"),
            (&zeros, "binary data (from line 1)"),
        ] {
            let (result, gave_up_at) = feed_chunked(bytes, chunk.min(bytes.len()));
            let err = result.expect_err("not a recording");
            assert!(err.to_string().contains(expect), "chunk {chunk}: {err}");
            // Detection gave up at the first line (or at the line limit), not at the end.
            let at = gave_up_at.expect("gave up");
            assert!(
                at <= limit + chunk.min(bytes.len()),
                "chunk {chunk}: gave up after {at} bytes"
            );
        }
    }
    assert!(matches!(
        parse(&long),
        Err(ParseError::LineTooLong {
            line: 1,
            limit_bytes: 65536
        })
    ));
    // After the data has started, an over-long line is skipped with a warning (not an error).
    let mut inside = rows(5).into_bytes();
    inside.extend(std::iter::repeat_n(b'5', 200_000));
    inside.extend_from_slice(b"\n0.5,1,2,3,0,0,1,20,0,-40\n");
    let rec = parse(&inside).expect("kept");
    assert_eq!(rec.samples.len(), 6);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 7: 200000 bytes")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn a_row_with_another_delimiter_is_named_as_such() {
    let mut text = rows(3);
    text.push_str("0.03;1;2;3;0;0;1;20;0;-40\n0.04\t1\t2\t3\t0\t0\t1\t20\t0\t-40\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 3);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.starts_with("line 5: not a data row, skipped: its fields are separated by ';' where the header's are by ','")),
        "{:?}",
        rec.warnings
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.starts_with("line 6:") && w.contains("separated by tabs")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn detection_gives_up_at_its_line_limit_naming_binary_input_as_such() {
    // Lines of control bytes (no NUL, so not UTF-16 either) never settle a format: after
    // 1000 lines detection stops, and input that is mostly such lines is called binary, at
    // its first line.
    let binary = b"\x01\x02\x03\x04\x05\n".repeat(1200);
    assert_eq!(parse(&binary).err(), Some(ParseError::Binary { line: 1 }));
    // One line in four binary: text in an unknown format, not binary.
    let mut mixed = Vec::new();
    for _ in 0..300 {
        mixed.extend_from_slice(b"hello there\nsome log text\nmore text\n\x01\x02\x03\x04\x05\n");
    }
    assert!(
        matches!(parse(&mixed), Err(ParseError::UnknownFormat { .. })),
        "{:?}",
        parse(&mixed).err()
    );
}

#[test]
fn a_sensor_column_empty_in_every_row_is_not_a_sensor() {
    let mut text = String::from(HEADER);
    for i in 0..20 {
        text.push_str(&format!("{},,,,0,0,1,20,0,-40\n", f64::from(i) * 0.01));
    }
    let rec = parse(text.as_bytes()).expect("accelerometer and magnetometer rows");
    assert_eq!(rec.samples.len(), 20);
    assert!(rec.samples.iter().all(|s| s.gyro_rad_per_s.is_none()));
    assert!(!rec.sensors.gyro && rec.sensors.accel && rec.sensors.mag);
    assert!(rec.units.gyro.is_none());
}

#[test]
fn a_sensor_with_two_of_three_columns_is_dropped_alone() {
    // Two accelerometer axes: the accelerometer is ignored with a warning, and the
    // magnetometer's columns after it are still read (and the time before it).
    let mut text = String::from("t,ax,ay,mx,my,mz\n");
    for i in 0..20 {
        text.push_str(&format!("{},0.1,0.2,21,-5,-40\n", f64::from(i) * 0.01));
    }
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 20);
    assert!(rec.sensors.mag && !rec.sensors.accel && !rec.sensors.gyro);
    assert!(rec.samples.iter().all(|s| s.accel_m_per_s2.is_none()));
    assert_eq!(
        rec.samples[3].mag_ut.map(|m| [m.x, m.y, m.z]),
        Some([21.0, -5.0, -40.0])
    );
    assert!((rec.samples[3].time_secs - 0.03).abs() < 1e-12);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("only 2 of the 3 accelerometer axes")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn a_row_whose_only_number_is_not_finite_is_not_a_data_row() {
    // Line 4's one number is NaN: once it is taken as missing, nothing numeric is left, so the
    // line is reported as not a data row (not as a row without a time).
    let mut text = rows(2);
    text.push_str(",NaN,,,,,,,,\n");
    let rec = parse(text.as_bytes()).expect("parses");
    assert_eq!(rec.samples.len(), 2);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("line 4") && w.contains("not a data row")),
        "{:?}",
        rec.warnings
    );
    assert!(
        !rec.warnings.iter().any(|w| w.contains("no valid time")),
        "{:?}",
        rec.warnings
    );
}
