//! Wrong baud rate diagnosis against an exact simulation of a UART reading real `Raw:` lines at
//! another rate (`simulate_wrong_baud`: an ideal 8N1 line re-sampled by an ideal receiver).

use imulab_core::formats::baud::{COMMON_BAUD_RATES, simulate_wrong_baud};
use imulab_core::formats::{BaudVerdict, diagnose_baud};

/// `Raw:` lines as the Adafruit calibration sketch prints them (accel counts of 1/8192 g near
/// 1 g, gyro counts, mag counts of 0.1 uT), varying like a board being turned.
fn raw_lines(n: usize) -> Vec<u8> {
    let mut out = Vec::new();
    for i in 0..n {
        let a = i as f64 * 0.05;
        let line = format!(
            "Raw:{},{},{},{},{},{},{},{},{}\r\n",
            (8192.0 * a.sin() * 0.3) as i32,
            (8192.0 * a.cos() * 0.2) as i32,
            (8192.0 * 0.93) as i32 + (i % 7) as i32,
            (i % 13) as i32 - 6,
            (i % 5) as i32 - 2,
            (i % 9) as i32 - 4,
            (250.0 * a.cos()) as i32 + 120,
            (250.0 * a.sin()) as i32 - 80,
            -430 + (i % 11) as i32,
        );
        out.extend_from_slice(line.as_bytes());
    }
    out
}

/// The bytes a port at `rx` reads from a device at `tx` streaming `Raw:` lines at 100 Hz
/// (idle between lines: the rest of each 10 ms), the last 2048 of them.
fn received(tx: u32, rx: u32, nul: bool) -> Vec<u8> {
    let text = raw_lines(300);
    let line_bits = 45 * 10;
    let idle = (tx / 100).saturating_sub(line_bits);
    let got = simulate_wrong_baud(&text, tx, rx, idle, nul);
    got[got.len().saturating_sub(2048)..].to_vec()
}

#[test]
fn the_right_rate_reads_as_text() {
    for baud in [9_600, 57_600, 115_200, 230_400] {
        let got = received(baud, baud, true);
        let d = diagnose_baud(&got, Some(baud));
        assert_eq!(d.verdict, BaudVerdict::Text, "{baud}: {d:?}");
        assert!(d.message().is_none());
        assert!(d.suggestions.is_empty());
    }
    // Text with a little line noise is still text.
    let mut text = raw_lines(60);
    for i in (0..text.len()).step_by(97) {
        text[i] = 0xff;
    }
    let d = diagnose_baud(&text, Some(115_200));
    assert_eq!(d.verdict, BaudVerdict::Text, "{d:?}");
    // Too few bytes: no verdict.
    assert_eq!(
        diagnose_baud(&[0u8; 10], Some(115_200)).verdict,
        BaudVerdict::TooFewBytes
    );
}

#[test]
fn a_slower_device_is_detected_and_its_rate_ranked_first() {
    for nul in [true, false] {
        for (tx, rx) in [
            (9_600, 115_200),
            (19_200, 115_200),
            (38_400, 115_200),
            (57_600, 115_200),
            (115_200, 230_400),
            (115_200, 921_600),
            (9_600, 57_600),
        ] {
            let got = received(tx, rx, nul);
            let d = diagnose_baud(&got, Some(rx));
            println!(
                "device {tx} on a {rx} port (framing errors as NUL: {nul}): {} bytes, \
                 {:.0} % not text, {:.3} changes/bit, estimate {:?}, try {:?}",
                d.bytes,
                d.non_text_fraction * 100.0,
                d.transitions_per_bit,
                d.estimated_device_baud.map(f64::round),
                d.suggestions
            );
            assert_eq!(d.verdict, BaudVerdict::DeviceSlower, "{tx} on {rx}: {d:?}");
            assert_eq!(d.suggestions.first(), Some(&tx), "{tx} on {rx}: {d:?}");
            let m = d.message().unwrap_or_default();
            assert!(m.contains("slower") && m.contains(&tx.to_string()), "{m}");
        }
    }
}

#[test]
fn a_faster_device_is_detected_and_faster_rates_suggested() {
    for nul in [true, false] {
        for (tx, rx) in [
            (115_200, 9_600),
            (115_200, 19_200),
            (115_200, 38_400),
            (115_200, 57_600),
            (230_400, 115_200),
            (921_600, 115_200),
        ] {
            let got = received(tx, rx, nul);
            let d = diagnose_baud(&got, Some(rx));
            println!(
                "device {tx} on a {rx} port (NUL: {nul}): {:.0} % not text, {:.3} changes/bit, \
                 try {:?}",
                d.non_text_fraction * 100.0,
                d.transitions_per_bit,
                d.suggestions
            );
            assert_eq!(d.verdict, BaudVerdict::DeviceFaster, "{tx} on {rx}: {d:?}");
            assert!(d.suggestions.contains(&tx), "{tx} on {rx}: {d:?}");
            assert!(d.suggestions.iter().all(|s| *s > rx));
            if tx == 115_200 {
                // The usual sketch rate is the first suggestion from any slower port.
                assert_eq!(d.suggestions[0], 115_200);
            }
        }
    }
}

#[test]
fn any_bytes_and_unknown_port_rate_never_panic() {
    let got = received(9_600, 115_200, true);
    let d = diagnose_baud(&got, None);
    assert_eq!(d.verdict, BaudVerdict::DeviceSlower);
    assert!(d.suggestions.is_empty());
    assert!(d.message().is_some_and(|m| m.contains("the port's rate")));
    for len in [0, 1, 63, 64, 5000] {
        let bytes: Vec<u8> = (0..len).map(|i| (i * 37 % 256) as u8).collect();
        let _ = diagnose_baud(&bytes, Some(0));
        let _ = diagnose_baud(&bytes, Some(u32::MAX));
    }
    assert!(simulate_wrong_baud(b"abc", 0, 9_600, 0, true).is_empty());
    assert!(COMMON_BAUD_RATES.windows(2).all(|w| w[0] < w[1]));
}
