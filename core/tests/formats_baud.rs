//! Wrong baud rate diagnosis against an exact simulation of a UART reading real `Raw:` lines at
//! another rate (`simulate_wrong_baud`: an ideal 8N1 line re-sampled by an ideal receiver).

use imulab_core::formats::baud::{
    ASCII_TRANSITION_PROBABILITY, COMMON_BAUD_RATES, simulate_wrong_baud,
};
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

#[test]
fn a_framing_error_reads_as_nul_only_when_asked() {
    // 0x01 sent at 9600, read at 19200: a device bit is two port bits. The receiver samples
    // at 0.5, 1.5, …, 9.5 port bits after the falling edge, i.e. device bits start, start,
    // d0, d0, d1, d1, d2, d2, d3 and (the stop sample) d3. Data bits 1 and 2 read d0 = 1:
    // 0x06; the stop sample reads d3 = 0: a framing error.
    assert_eq!(
        simulate_wrong_baud(&[0x01], 9_600, 19_200, 0, false),
        [0x06]
    );
    assert_eq!(simulate_wrong_baud(&[0x01], 9_600, 19_200, 0, true), [0x00]);
}

#[test]
fn a_slower_device_needs_fewer_level_changes_than_three_quarters_of_text() {
    // 0x55 frames (samples 0,1,0,1,…) change level at all 8 sample boundaries, runs of one
    // sample, so no device bit spans several port bits; 0x80 frames (start and d0–d6 low,
    // d7 high) change once. 17 of the first and 53 of the second: 17·8 + 53 = 189 changes in
    // 70·8 intervals, 0.3375 per interval, exactly 0.75·P_T: not below it, not slower.
    let mut window = vec![0x55_u8; 17];
    window.extend([0x80_u8; 53]);
    let d = diagnose_baud(&window, Some(115_200));
    assert_eq!(
        d.transitions_per_bit.to_bits(),
        (0.75 * ASCII_TRANSITION_PROBABILITY).to_bits()
    );
    assert_eq!(d.verdict, BaudVerdict::DeviceFaster, "{d:?}");
    // One more 0x80 frame: 190 changes in 71·8 intervals, 0.3345 < 0.3375: a device bit of
    // P_T / 0.3345 ≈ 1.345 port bits, 115200 / 1.345 ≈ 85 600 baud.
    window.push(0x80);
    let d = diagnose_baud(&window, Some(115_200));
    assert_eq!(d.verdict, BaudVerdict::DeviceSlower, "{d:?}");
    let estimate = d.estimated_device_baud.expect("an estimate");
    assert!(
        (estimate - 115_200.0 * 190.0 / (568.0 * 0.45)).abs() < 1e-6,
        "{estimate}"
    );
}
