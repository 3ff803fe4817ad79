//! UTF-16 with a byte-order mark (Excel's "Unicode text" export: UTF-16 LE, tab-delimited) is
//! transcoded to UTF-8 by the byte-level parser: the same recording as the UTF-8 file, in any
//! chunking (code units and surrogate pairs split between chunks), gzipped or not. Unpaired
//! surrogates and a dangling odd byte are warnings naming the line, never a panic. The UTF-16
//! bytes are made here with std's `encode_utf16` (an independent encoder).

use std::io::Write as _;

use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::formats::{ParseOptions, Recording, StreamParser, parse_bytes};

fn utf16(text: &str, big_endian: bool) -> Vec<u8> {
    let bom: [u8; 2] = if big_endian {
        [0xFE, 0xFF]
    } else {
        [0xFF, 0xFE]
    };
    let mut out = bom.to_vec();
    for unit in text.encode_utf16() {
        out.extend(if big_endian {
            unit.to_be_bytes()
        } else {
            unit.to_le_bytes()
        });
    }
    out
}

/// Units as raw code units (to build unpaired surrogates, which a `&str` cannot hold).
fn utf16_units(units: &[u16], big_endian: bool) -> Vec<u8> {
    let mut out = if big_endian {
        vec![0xFE, 0xFF]
    } else {
        vec![0xFF, 0xFE]
    };
    for u in units {
        out.extend(if big_endian {
            u.to_be_bytes()
        } else {
            u.to_le_bytes()
        });
    }
    out
}

fn chunked(bytes: &[u8], sizes: &[usize]) -> Result<Recording, String> {
    let mut p = StreamParser::new(ParseOptions::default());
    let mut rest = bytes;
    let mut k = 0;
    while !rest.is_empty() {
        let n = sizes[k % sizes.len()].min(rest.len());
        let (a, b) = rest.split_at(n);
        p.feed(a);
        p.feed(&[]);
        rest = b;
        k += 1;
    }
    p.into_recording().map_err(|e| e.to_string())
}

fn whole(bytes: &[u8]) -> Result<Recording, String> {
    parse_bytes(bytes, &ParseOptions::default()).map_err(|e| e.to_string())
}

/// Everything a recording holds, for comparison (`Recording` is not `PartialEq`).
fn dump(r: &Result<Recording, String>) -> String {
    format!("{r:?}")
}

const CHUNKINGS: [&[usize]; 6] = [&[1], &[2], &[3], &[1, 2, 5], &[7, 1, 4096], &[usize::MAX]];

/// A simulated x-io CSV (the writer's layout, shortest round-trip decimals), preceded by a note
/// with non-ASCII text (BMP characters and one outside it, a surrogate pair in UTF-16).
fn xio_text(line_end: &str, tabs: bool) -> String {
    let sim = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
        duration_secs: 2.0,
        ..imulab_core::sim::SimConfig::default()
    })
    .expect("simulate");
    let csv = xio_csv_string(&sim.samples, &CsvWriteOptions::default());
    let mut text = String::from("# exported by a test: 25 °C, µT, ≤ 1 % — compass \u{1F9ED}\n");
    text.push_str(&csv);
    let text = if tabs { text.replace(',', "\t") } else { text };
    text.replace('\n', line_end)
}

#[test]
fn utf16_le_and_be_give_the_recording_of_the_utf8_file_in_any_chunking() {
    for (line_end, tabs) in [("\n", false), ("\r\n", true), ("\r\n", false)] {
        let text = xio_text(line_end, tabs);
        let utf8 = whole(text.as_bytes());
        let want = utf8.as_ref().expect("the UTF-8 file parses");
        assert!(want.samples.len() > 100);
        for big_endian in [false, true] {
            let bytes = utf16(&text, big_endian);
            let got = whole(&bytes);
            let r = got.as_ref().expect("UTF-16 parses");
            // Exactly the samples (bit for bit: f64 equality), and everything else too.
            assert_eq!(r.samples, want.samples, "big_endian {big_endian}");
            assert_eq!(dump(&got), dump(&utf8), "big_endian {big_endian}");
            for sizes in CHUNKINGS {
                assert_eq!(
                    dump(&chunked(&bytes, sizes)),
                    dump(&utf8),
                    "big_endian {big_endian}, chunks {sizes:?}"
                );
            }
            // Gzipped: the same once decompressed.
            let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            gz.write_all(&bytes).expect("gzip");
            let gz = gz.finish().expect("gzip");
            let got = whole(&gz).expect("gzipped UTF-16 parses");
            assert!(got.compressed);
            assert_eq!(got.samples, want.samples);
            assert_eq!(got.warnings, want.warnings);
        }
    }
}

#[test]
fn the_note_s_non_ascii_text_survives_transcoding() {
    // The skipped note is quoted in a warning: the same characters as from the UTF-8 file.
    let text = format!(
        "Time (s)\tnot a header ° µ \u{1F9ED}\n{}",
        xio_text("\n", true)
    );
    let utf8 = whole(text.as_bytes()).expect("parses");
    let le = whole(&utf16(&text, false)).expect("parses");
    assert_eq!(le.warnings, utf8.warnings);
    // Quoted escaped: `\u{b0} \u{b5} \u{1f9ed}`.
    assert!(
        utf8.warnings
            .iter()
            .any(|w| w.contains(r"\u{b0} \u{b5} \u{1f9ed}")),
        "{:?}",
        utf8.warnings
    );
}

#[test]
fn unpaired_surrogates_and_an_odd_byte_are_warnings_naming_the_line() {
    let text = xio_text("\n", false);
    let units: Vec<u16> = text.encode_utf16().collect();
    let lf = u16::from(b'\n');
    // Line numbers of the UTF-8 file: 1 note, 2 header, 3.. rows.
    let line_starts: Vec<usize> = std::iter::once(0)
        .chain(
            units
                .iter()
                .enumerate()
                .filter(|(_, u)| **u == lf)
                .map(|(i, _)| i + 1),
        )
        .collect();
    // A lone high surrogate at the end of line 1 (the note), a lone low surrogate in the
    // middle of row 5 (line 7), a high surrogate followed by a high one on line 9.
    let mut bad = units.clone();
    let at = |line: usize, offset: usize| line_starts[line - 1] + offset;
    bad.insert(at(9, 3), 0xD83E);
    bad.insert(at(9, 3), 0xD83E);
    bad.insert(at(7, 4), 0xDC00);
    bad.insert(at(2, 0) - 1, 0xD800);
    for big_endian in [false, true] {
        let mut bytes = utf16_units(&bad, big_endian);
        // A dangling high surrogate, then half a code unit, at the very end.
        bytes.extend(if big_endian {
            [0xD8, 0x00]
        } else {
            [0x00, 0xD8]
        });
        bytes.push(b'x');
        let got = whole(&bytes);
        let r = got.as_ref().expect("the rest still parses");
        let has = |s: &str| r.warnings.iter().any(|w| w.contains(s));
        assert!(
            has("line 1: an unpaired UTF-16 surrogate (D800), read as U+FFFD"),
            "{:?}",
            r.warnings
        );
        assert!(
            has("line 7: an unpaired UTF-16 surrogate (DC00)"),
            "{:?}",
            r.warnings
        );
        assert!(
            has("line 9: an unpaired UTF-16 surrogate (D83E)"),
            "{:?}",
            r.warnings
        );
        assert!(
            has("the UTF-16 text ends with half a character"),
            "{:?}",
            r.warnings
        );
        // Rows 7 and 9 hold a U+FFFD and are skipped (with their own warnings); the others are
        // the UTF-8 file's samples.
        let want = whole(text.as_bytes()).expect("parses");
        assert!(r.samples.len() >= want.samples.len() - 2);
        assert!(r.samples.iter().all(|s| want.samples.contains(s)));
        for sizes in CHUNKINGS {
            assert_eq!(
                dump(&chunked(&bytes, sizes)),
                dump(&got),
                "big_endian {big_endian}, chunks {sizes:?}"
            );
        }
    }
}

#[test]
fn short_and_odd_utf16_inputs_do_not_panic_and_agree_in_any_chunking() {
    for bytes in [
        &[0xFF, 0xFE][..],
        &[0xFF, 0xFE, 0x41],
        &[0xFE, 0xFF, 0xD8],
        &[0xFF, 0xFE, 0x00, 0xD8],
        &[0xFF, 0xFE, 0x00, 0xDC, 0x0A, 0x00],
        &[0xFE, 0xFF, 0x00, 0x0A, 0x00, 0x0A],
        &[0xFF],
        &[0xFE],
    ] {
        let w = whole(bytes);
        for sizes in CHUNKINGS {
            assert_eq!(dump(&chunked(bytes, sizes)), dump(&w), "{bytes:02X?}");
        }
    }
    // A BOM alone, or a BOM and line ends, is an empty recording.
    assert_eq!(
        whole(&[0xFF, 0xFE]).err().as_deref(),
        Some("empty input: no data")
    );
}
