//! The recording parser: arbitrary bytes in arbitrary chunks (`stream_chunks`) and structured
//! serial-protocol lines fed a line at a time (`line_protocol`).

use std::borrow::Cow;

use imulab_core::calibration::packet::{EchoLine, parse_echo_line};
use imulab_core::formats::{
    DeviceOrientation, ImuSample, ParseError, ParseOptions, Recording, StreamParser, diagnose_baud,
    parse_bytes, write::gzip,
};

use crate::Input;

/// Length of the fixed header of a `stream_chunks` input, before the file's bytes.
pub const STREAM_HEADER_LEN: usize = 14;

/// Flag bits of the header's first byte.
pub mod flags {
    /// Gzip the body first.
    pub const GZIP: u8 = 1;
    /// Cut the gzip stream short (at the fraction the header gives).
    pub const TRUNCATE: u8 = 2;
    /// Take samples and orientations after every chunk, as a live caller does.
    pub const TAKE: u8 = 4;
    /// A small line cap (64–319 bytes), so that over-long lines cross chunk boundaries.
    pub const SMALL_LINES: u8 = 8;
    /// Keep only 0–3 warnings of each kind.
    pub const FEW_WARNINGS: u8 = 16;
    /// Flip one byte of the gzip stream (at the fraction the header gives).
    pub const CORRUPT: u8 = 32;
}

/// The bytes of a `stream_chunks` input: header (flags, 8 chunk sizes cycled, line cap,
/// warning cap, a 16-bit cut/corruption position as a fraction of the gzip length), then the
/// file. For seeds and regression tests.
pub fn stream_input(flag_bits: u8, chunk_sizes: [u8; 8], file: &[u8]) -> Vec<u8> {
    let mut out = vec![flag_bits, 8];
    out.extend_from_slice(&chunk_sizes);
    out.extend_from_slice(&[0, 0, 0x80, 0]);
    out.extend_from_slice(file);
    out
}

/// Samples as comparable text (bit-exact for finite values; NaN equal to NaN).
fn samples_key(samples: &[ImuSample]) -> String {
    format!("{samples:?}")
}

fn orientations_key(orientations: &[DeviceOrientation]) -> String {
    format!("{orientations:?}")
}

/// What the parser gave, as comparable text, with the flag `compressed` set aside.
fn recording_key(r: &Result<Recording, ParseError>) -> String {
    match r {
        Ok(rec) => {
            let mut rec = rec.clone();
            rec.compressed = false;
            format!("{rec:?}")
        }
        Err(e) => format!("{e:?}"),
    }
}

/// The warnings of the line parser, without those of the analysis of the samples left in
/// the recording (timing gaps, order, constant and sample-and-hold sensors): samples taken
/// live are not analysed again, by design ([`StreamParser::take_samples`]).
fn parser_warnings(warnings: &[String]) -> Vec<&String> {
    const ANALYSIS: [&str; 5] = [
        "gap(s) in the timestamps",
        "time is not strictly increasing",
        "reading never changes",
        "is sample-and-hold",
        "more timing warnings",
    ];
    warnings
        .iter()
        .filter(|w| !ANALYSIS.iter().any(|a| w.contains(a)))
        .collect()
}

/// Promises checked on every recording: what `imulab info` prints can be computed, the
/// and the device orientations are unit quaternions.
/// What came out piece by piece (`samples`, `orientations` taken along the way, then what the
/// final `rest` recording kept) must equal the `whole` parse: the samples always, the
/// orientations where the whole parse kept them (an orientation-only stream is no recording —
/// `NoSamples` — but its orientations do come out live). `how` names the piecewise parse in
/// the message.
fn assert_pieces_match_whole(
    mut samples: Vec<ImuSample>,
    mut orientations: Vec<DeviceOrientation>,
    rest: Option<&Recording>,
    whole: &Result<Recording, ParseError>,
    how: &str,
) {
    if let Some(rec) = rest {
        check_recording(rec);
        samples.extend_from_slice(&rec.samples);
        orientations.extend_from_slice(&rec.orientations);
    }
    let (want_samples, want_orientations) = match whole {
        Ok(rec) => (rec.samples.as_slice(), rec.orientations.as_slice()),
        Err(_) => (&[][..], &[][..]),
    };
    assert_eq!(
        samples_key(&samples),
        samples_key(want_samples),
        "{how} samples differ from the whole parse"
    );
    if whole.is_ok() {
        assert_eq!(
            orientations_key(&orientations),
            orientations_key(want_orientations),
            "{how} orientations differ from the whole parse"
        );
    }
}

fn check_recording(rec: &Recording) {
    let _summary = rec.summary();
    let _ = rec.rate_hz();
    let _ = rec.duration_secs();
    let _ = rec.mag_is_scaled();
    check_orientations(&rec.orientations);
}

fn check_orientations(orientations: &[DeviceOrientation]) {
    for o in orientations {
        let q = o.earth_from_body.quaternion();
        assert!(
            q.coords.iter().all(|v| v.is_finite()) && (q.norm() - 1.0).abs() < 1e-6,
            "device orientation is not a finite unit quaternion: {o:?}"
        );
    }
}

/// `stream_chunks`: the incremental parser fed the bytes in the chunk sizes the header gives
/// (0-byte feeds included) must give exactly what one whole-file parse of the same bytes
/// gives: the same recording (samples, orientations, warnings, units, timing), or the same
/// error. Optionally the body is gzipped first (and then the result must equal the plain
/// parse), truncated or corrupted, the line cap small, the warning cap small, and samples
/// taken after every chunk as a live caller does.
pub fn stream_chunks(data: &[u8]) {
    let mut input = Input::new(data);
    let flag_bits = input.byte();
    let n_sizes = usize::from(input.byte() % 8) + 1;
    let sizes: Vec<usize> = input
        .take(8)
        .iter()
        .take(n_sizes)
        .map(|&b| usize::from(b))
        .collect();
    let line_cap = input.byte();
    let warning_cap = input.byte();
    let position = usize::from(input.u16());
    let body = input.rest();

    let options = ParseOptions {
        max_line_bytes: if flag_bits & flags::SMALL_LINES != 0 {
            64 + usize::from(line_cap)
        } else {
            ParseOptions::default().max_line_bytes
        },
        max_warnings_per_kind: if flag_bits & flags::FEW_WARNINGS != 0 {
            usize::from(warning_cap % 4)
        } else {
            ParseOptions::default().max_warnings_per_kind
        },
        ..ParseOptions::default()
    };

    let gzipped = flag_bits & flags::GZIP != 0;
    let bytes: Cow<[u8]> = if gzipped {
        let mut gz = gzip(body);
        let at = gz.len() * position / 65536;
        if flag_bits & flags::CORRUPT != 0
            && let Some(b) = gz.get_mut(at)
        {
            *b ^= 0x5a;
        }
        if flag_bits & flags::TRUNCATE != 0 {
            gz.truncate(at);
        }
        Cow::Owned(gz)
    } else {
        Cow::Borrowed(body)
    };

    let whole = parse_bytes(&bytes, &options);
    if let Ok(rec) = &whole {
        check_recording(rec);
    }

    // A gzip of the body that is intact must read exactly as the body itself.
    let intact = flag_bits & (flags::TRUNCATE | flags::CORRUPT) == 0;
    if gzipped && intact && !body.starts_with(&[0x1f, 0x8b]) {
        let plain = parse_bytes(body, &options);
        assert_eq!(
            recording_key(&whole),
            recording_key(&plain),
            "gzip of the body parses differently from the body"
        );
    }

    let take = flag_bits & flags::TAKE != 0;
    let mut parser = StreamParser::new(options);
    let mut taken_samples = Vec::new();
    let mut taken_orientations = Vec::new();
    let mut rest: &[u8] = &bytes;
    let mut k = 0;
    let mut last_seen = 0;
    let mut last_understood = 0;
    let all_zero = sizes.iter().all(|&s| s == 0);
    loop {
        let size = sizes.get(k % sizes.len().max(1)).copied().unwrap_or(1);
        k += 1;
        let size = if all_zero { 1 } else { size };
        let (chunk, tail) = rest.split_at(size.min(rest.len()));
        parser.feed(chunk);
        rest = tail;
        let (seen, understood) = (parser.lines_seen(), parser.lines_understood());
        assert!(
            seen >= last_seen && understood >= last_understood && understood <= seen,
            "line counters went wrong: seen {last_seen} → {seen}, understood \
             {last_understood} → {understood}"
        );
        (last_seen, last_understood) = (seen, understood);
        let _ = parser.format();
        let _ = parser.detection_failed();
        if take {
            taken_samples.extend(parser.take_samples());
            taken_orientations.extend(parser.take_orientations());
        }
        if rest.is_empty() {
            break;
        }
    }
    assert_eq!(parser.bytes_fed(), bytes.len() as u64, "bytes_fed");
    let streamed = parser.into_recording();

    if take {
        // Samples taken along the way plus those left in the recording: the whole parse's.
        assert_pieces_match_whole(
            taken_samples,
            taken_orientations,
            streamed.as_ref().ok(),
            &whole,
            "live (taken)",
        );
        if let (Ok(a), Ok(b)) = (&streamed, &whole) {
            assert_eq!(
                parser_warnings(&a.warnings),
                parser_warnings(&b.warnings),
                "warnings differ (live)"
            );
            assert_eq!(a.format, b.format, "format differs (live)");
        }
    } else {
        if let Ok(rec) = &streamed {
            check_recording(rec);
        }
        assert_eq!(
            recording_key(&streamed),
            recording_key(&whole),
            "chunked parse differs from the whole-file parse"
        );
        if let (Ok(a), Ok(b)) = (&streamed, &whole) {
            assert_eq!(a.compressed, b.compressed, "compressed flag differs");
        }
    }
}

/// Line heads of the protocols the parser reads live (and some it must leave alone).
const HEADS: [&str; 24] = [
    "Raw:",
    "Uni:",
    "Orientation: ",
    "Quaternion: ",
    "I,",
    "M,",
    "Q,",
    "R,",
    "A,",
    "L,",
    "E,",
    "T,",
    "U,",
    "H,",
    "B,",
    "W,",
    "N,",
    "F,",
    "Cal1:",
    "Cal2:",
    "",
    "# ",
    "Raw: ",
    "x,y,z",
];

/// Number texts that parsers trip over.
const NUMBER_TEXTS: [&str; 20] = [
    "nan", "inf", "-inf", "1e30", "-1e308", "1e400", "0", "-0", "32767", "-32768", "65535", "",
    " ", "x", "0x10", "1,5", "+", "-", ".", "1e",
];

/// Build one protocol line from the input (without its line ending).
fn protocol_line(input: &mut Input<'_>, out: &mut Vec<u8>) {
    out.extend_from_slice(HEADS[input.choice(HEADS.len())].as_bytes());
    let head_byte = input.byte();
    // x-IMU3 messages carry a µs timestamp first.
    if head_byte & 1 == 1 {
        out.extend_from_slice(input.u64().to_string().as_bytes());
        out.push(b',');
    }
    let separator: &[u8] = match head_byte >> 1 & 3 {
        0 => b",",
        1 => b", ",
        2 => b" ",
        _ => b";",
    };
    let fields = input.choice(12);
    for i in 0..fields {
        if i > 0 {
            out.extend_from_slice(separator);
        }
        let kind = input.byte();
        match kind % 8 {
            0 => out.extend_from_slice(NUMBER_TEXTS[input.choice(NUMBER_TEXTS.len())].as_bytes()),
            1 => out.extend_from_slice(format!("{:e}", input.f64()).as_bytes()),
            2 => out.extend_from_slice(format!("{}", input.u16() as i16).as_bytes()),
            3 => {
                let n = input.choice(6);
                out.extend_from_slice(input.take(n));
            }
            _ => out.extend_from_slice(format!("{:.3}", input.f64()).as_bytes()),
        }
    }
}

/// `line_protocol`: lines of the serial protocols (`MotionCal` `Raw:`/`Uni:`, x-IMU3 ASCII,
/// Adafruit `Orientation:`/`Quaternion:`, the `Cal1:`/`Cal2:` echo) built from the input with
/// odd numbers and separators, fed one line at a time as the live pipeline does. The line
/// counters stay consistent, device orientations are unit quaternions, samples taken live
/// equal the whole-text parse's, echo lines give finite values, and the wrong-baud diagnosis
/// takes any of it.
pub fn line_protocol(data: &[u8]) {
    let mut input = Input::new(data);
    let mut text = Vec::new();
    let mut line_ends = Vec::new();
    while !input.is_empty() {
        let start = text.len();
        protocol_line(&mut input, &mut text);
        if let Ok(line) = std::str::from_utf8(&text[start..]) {
            match parse_echo_line(line) {
                Ok(Some(EchoLine::Cal1(v))) => {
                    assert!(v.iter().all(|x| x.is_finite()), "Cal1 echo {v:?}");
                }
                Ok(Some(EchoLine::Cal2(v))) => {
                    assert!(v.iter().all(|x| x.is_finite()), "Cal2 echo {v:?}");
                }
                Ok(None) | Err(_) => {}
            }
        }
        let end: &[u8] = match input.byte() % 4 {
            0 | 1 => b"\n",
            2 => b"\r\n",
            _ => b"\r",
        };
        text.extend_from_slice(end);
        line_ends.push(text.len());
    }
    let _ = diagnose_baud(&text, Some(115_200));
    let _ = diagnose_baud(&text, None);

    let options = ParseOptions::default();
    let whole = parse_bytes(&text, &options);
    if let Ok(rec) = &whole {
        check_recording(rec);
    }

    let mut parser = StreamParser::new(options);
    let mut samples = Vec::new();
    let mut orientations = Vec::new();
    let mut start = 0;
    let mut last_understood = 0;
    for end in line_ends {
        parser.feed(&text[start..end]);
        start = end;
        let understood = parser.lines_understood();
        assert!(
            understood >= last_understood && understood <= parser.lines_seen(),
            "lines_understood {understood} (was {last_understood}), lines_seen {}",
            parser.lines_seen()
        );
        last_understood = understood;
        let new = parser.take_orientations();
        check_orientations(&new);
        orientations.extend(new);
        samples.extend(parser.take_samples());
    }
    assert_pieces_match_whole(
        samples,
        orientations,
        parser.into_recording().ok().as_ref(),
        &whole,
        "line-by-line",
    );
}
