//! Wrong baud rate diagnosis: what a UART reading ASCII text at the wrong rate produces, and
//! how to tell from a window of received bytes.
//!
//! # What a UART at the wrong rate sees (8N1: a low start bit, 8 data bits LSB first, a high
//! stop bit; the line idles high)
//! The receiver starts a frame at a falling edge, samples the middle of each of its own bit
//! times and checks the stop bit. Let `w = port baud / device baud`, the device's bit length in
//! the receiver's bits.
//! - **Device slower (`w > 1`)**: each device bit covers `w` receiver bits, so a frame's 9
//!   samples (start and data) see long runs of equal bits: bytes like `0x00`, `0x80`, `0xC0`,
//!   …, `0xFE`, `0xFF`, and many framing errors (Linux reads those as `0x00`). The level
//!   changes between adjacent samples happen at device bit boundaries that differ, so their
//!   mean count per sample interval is about `P_T / w`, `P_T` being how often adjacent bits of
//!   ASCII text in 8N1 frames differ ([`ASCII_TRANSITION_PROBABILITY`]). That estimates `w`,
//!   hence the device's rate.
//! - **Device faster (`w < 1`)**: each receiver sample lands on an unrelated device bit: the
//!   bytes look random (half of them have the high bit set, about half are framing errors) and
//!   adjacent samples differ about as often as random bits do (≥ `P_T`). Only the direction
//!   is known: faster rates are suggested, the most common first.
//! - Either way few `\n` bytes survive and lines are long or absent.
//!
//! [`simulate_wrong_baud`] models exactly this (an ideal receiver sampling an ideal line), for
//! tests and demonstrations.

use std::fmt::Write as _;

/// Standard serial rates, bits per second, ascending (the candidates suggested).
pub const COMMON_BAUD_RATES: [u32; 18] = [
    1_200, 2_400, 4_800, 9_600, 14_400, 19_200, 28_800, 38_400, 57_600, 76_800, 115_200, 230_400,
    250_000, 460_800, 500_000, 921_600, 1_000_000, 2_000_000,
];

/// Faster rates in the order they are suggested when only the direction is known (the
/// usual rates of Arduino/Teensy sketches first).
const FASTER_BY_POPULARITY: [u32; 11] = [
    115_200, 230_400, 460_800, 921_600, 57_600, 38_400, 19_200, 250_000, 500_000, 1_000_000,
    2_000_000,
];

/// Fewest bytes a diagnosis is made on.
pub const MIN_WINDOW_BYTES: usize = 64;

/// Fraction of non-text bytes above which the bytes do not look like text.
pub const NON_TEXT_THRESHOLD: f64 = 0.2;

/// How often two adjacent bits of 8N1 frames of ASCII text (digits, signs, commas, letters,
/// back to back) differ: about 0.45 (a digit `0x30`–`0x39` frame has 3–6 changes over its 10
/// bit boundaries, the stop-to-start boundary always changes).
pub const ASCII_TRANSITION_PROBABILITY: f64 = 0.45;

/// Verdict on a window of received bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BaudVerdict {
    /// Fewer than [`MIN_WINDOW_BYTES`] bytes.
    TooFewBytes,
    /// The bytes look like text: the rate is right.
    Text,
    /// Not text, with the signature of a device slower than the port.
    DeviceSlower,
    /// Not text, with the signature of a device faster than the port.
    DeviceFaster,
}

/// What [`diagnose_baud`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BaudDiagnosis {
    /// Bytes looked at.
    pub bytes: usize,
    /// Fraction of bytes that are not printable ASCII, tab, `\r` or `\n`.
    pub non_text_fraction: f64,
    /// Fraction of `0x00` bytes (framing errors on Linux, long low runs).
    pub nul_fraction: f64,
    /// `\n` bytes in the window.
    pub newlines: usize,
    /// Mean level changes per sample interval within the frames (start and data bits).
    pub transitions_per_bit: f64,
    /// The verdict.
    pub verdict: BaudVerdict,
    /// The port's rate the bytes were read at, if known.
    pub current_baud: Option<u32>,
    /// The device's rate estimated from the bit pattern (device slower only), bits/s.
    pub estimated_device_baud: Option<f64>,
    /// Rates to try, best first (empty when the rate looks right or the port rate is unknown).
    pub suggestions: Vec<u32>,
}

impl BaudDiagnosis {
    /// Whether the bytes look like a wrong baud rate.
    pub fn is_mismatch(&self) -> bool {
        matches!(
            self.verdict,
            BaudVerdict::DeviceSlower | BaudVerdict::DeviceFaster
        )
    }

    /// One line for the user (`None` when the bytes look fine or are too few).
    pub fn message(&self) -> Option<String> {
        if !self.is_mismatch() {
            return None;
        }
        let mut m = format!(
            "Looks like a wrong baud rate (or a binary protocol): {:.0} % of the bytes are not \
             text",
            self.non_text_fraction * 100.0
        );
        if self.newlines == 0 {
            m.push_str(", no line breaks");
        }
        let at = self
            .current_baud
            .map_or_else(|| "the port's rate".to_owned(), |b| format!("{b} baud"));
        match self.verdict {
            BaudVerdict::DeviceSlower => {
                let _ = write!(m, "; the device seems slower than {at}");
                if let Some(est) = self.estimated_device_baud {
                    let _ = write!(m, " (about {est:.0})");
                }
            }
            _ => {
                let _ = write!(m, "; the device seems faster than {at}");
            }
        }
        if !self.suggestions.is_empty() {
            let list: Vec<String> = self.suggestions.iter().map(u32::to_string).collect();
            let _ = write!(m, ": try {}", list.join(", "));
        }
        m.push('.');
        Some(m)
    }
}

fn is_text(b: u8) -> bool {
    (0x20..=0x7e).contains(&b) || matches!(b, b'\t' | b'\n' | b'\r')
}

/// Level changes between the 9 samples (start bit, then data bits LSB first) of the frame that
/// gave `byte`.
fn frame_transitions(byte: u8) -> u32 {
    // Bit 0 is the start bit (0), bits 1..=8 the data.
    let bits = u16::from(byte) << 1;
    ((bits ^ (bits >> 1)) & 0xff).count_ones()
}

/// Lengths (in samples) of the runs of equal bits within a frame's 9 samples (start bit, then
/// data LSB first) that are bounded by level changes on both sides, the start bit's falling
/// edge counting as one: the leading low run (when it ends within the frame) and the interior
/// runs. The last run is cut off by the frame's end and is not counted.
fn bounded_runs(byte: u8, runs: &mut [u32; 9]) {
    let bits = u16::from(byte) << 1;
    let mut start = 0u32;
    for k in 1..9u32 {
        let prev = (bits >> (k - 1)) & 1;
        let cur = (bits >> k) & 1;
        if prev != cur {
            let len = k - start;
            if let Some(slot) = runs.get_mut(len as usize) {
                *slot += 1;
            }
            start = k;
        }
    }
}

/// Diagnose a window of received bytes (the latest bytes of a serial port, say 1–4 KiB) read at
/// `current_baud` (if known). Never panics; any bytes.
///
/// `0x00` bytes carry no bit pattern (a framing error on Linux, or a frame inside one long low
/// device bit): the pattern statistics use the other bytes. For a slower device the shortest
/// common run (a run of one device bit) gives `w` directly when `w ≥ 2`, the mean level changes
/// per sample interval (`P_T / w`) when it is smaller; with only `0x00` bytes, `w ≥ 9`.
pub fn diagnose_baud(window: &[u8], current_baud: Option<u32>) -> BaudDiagnosis {
    let n = window.len();
    let non_text = window.iter().filter(|b| !is_text(**b)).count();
    let nuls = memchr::memchr_iter(0, window).count();
    let newlines = memchr::memchr_iter(b'\n', window).count();
    let mut transitions = 0u64;
    let mut runs = [0u32; 9];
    for &b in window.iter().filter(|b| **b != 0) {
        transitions += u64::from(frame_transitions(b));
        bounded_runs(b, &mut runs);
    }
    let patterned = n - nuls;
    let frac = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let transitions_per_bit = if patterned == 0 {
        0.0
    } else {
        transitions as f64 / (8.0 * patterned as f64)
    };
    let non_text_fraction = frac(non_text);
    let mut d = BaudDiagnosis {
        bytes: n,
        non_text_fraction,
        nul_fraction: frac(nuls),
        newlines,
        transitions_per_bit,
        verdict: BaudVerdict::Text,
        current_baud,
        estimated_device_baud: None,
        suggestions: Vec::new(),
    };
    if n < MIN_WINDOW_BYTES {
        d.verdict = BaudVerdict::TooFewBytes;
        return d;
    }
    if non_text_fraction < NON_TEXT_THRESHOLD {
        return d;
    }
    // The shortest run length seen in at least 1 % of the runs (and twice).
    let total_runs: u32 = runs.iter().sum();
    let shortest_run = runs
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, c)| **c >= 2 && f64::from(**c) >= 0.01 * f64::from(total_runs))
        .map(|(len, _)| len as f64);
    // Bit length of the device in port bits, when the device is slower.
    let w = if patterned * 20 < n {
        // (Almost) only 0x00: a device bit is longer than a whole frame; 12 is the usual case
        // (9600 on a 115200 port).
        Some(12.0)
    } else {
        let by_transitions = ASCII_TRANSITION_PROBABILITY / transitions_per_bit.max(1e-9);
        match shortest_run {
            Some(r) if r >= 2.0 => Some(r.max(by_transitions.min(r + 1.0))),
            _ if transitions_per_bit < 0.75 * ASCII_TRANSITION_PROBABILITY => {
                Some(by_transitions.max(1.0))
            }
            _ => None,
        }
    };
    d.verdict = if w.is_some() {
        BaudVerdict::DeviceSlower
    } else {
        BaudVerdict::DeviceFaster
    };
    let Some(current) = current_baud.filter(|b| *b > 0) else {
        return d;
    };
    let current_f = f64::from(current);
    if let Some(w) = w {
        let estimate = current_f / w;
        d.estimated_device_baud = Some(estimate);
        let mut candidates: Vec<u32> = COMMON_BAUD_RATES
            .iter()
            .copied()
            .filter(|r| *r < current)
            .collect();
        candidates.sort_by(|a, b| {
            let da = (f64::from(*a) / estimate).ln().abs();
            let db = (f64::from(*b) / estimate).ln().abs();
            da.total_cmp(&db)
        });
        candidates.truncate(3);
        d.suggestions = candidates;
    } else {
        d.suggestions = FASTER_BY_POPULARITY
            .iter()
            .copied()
            .filter(|r| *r > current)
            .take(3)
            .collect();
    }
    d
}

/// What an ideal 8N1 receiver at `rx_baud` reads from an ideal 8N1 line driven at `tx_baud`
/// with `bytes` (back to back, the line idling high for `idle_bits_after_newline` device bits
/// after each `\n`). A frame whose stop bit samples low (a framing error) gives `0x00` when
/// `framing_error_as_nul` (the Linux tty default), else its data bits. Exact in integer time;
/// rates must be nonzero (else nothing is read).
pub fn simulate_wrong_baud(
    bytes: &[u8],
    tx_baud: u32,
    rx_baud: u32,
    idle_bits_after_newline: u32,
    framing_error_as_nul: bool,
) -> Vec<u8> {
    if tx_baud == 0 || rx_baud == 0 {
        return Vec::new();
    }
    // Time unit 1 / (2 · tx · rx) s: a device bit is 2·rx units, a receiver bit 2·tx units,
    // half a receiver bit tx units.
    let tx_bit = 2 * u64::from(rx_baud);
    let rx_bit = 2 * u64::from(tx_baud);
    let half = u64::from(tx_baud);
    // Level changes (time, level), the line idling high before the first.
    let mut edges: Vec<(u64, bool)> = Vec::new();
    let mut t = 0u64;
    let mut level = true;
    let push = |t: u64, l: bool, level: &mut bool, edges: &mut Vec<(u64, bool)>| {
        if l != *level {
            edges.push((t, l));
            *level = l;
        }
    };
    // Some idle first, so the first start bit is an edge.
    t += tx_bit;
    for &b in bytes {
        push(t, false, &mut level, &mut edges);
        t += tx_bit;
        for i in 0..8 {
            push(t, (b >> i) & 1 == 1, &mut level, &mut edges);
            t += tx_bit;
        }
        push(t, true, &mut level, &mut edges);
        t += tx_bit;
        if b == b'\n' {
            t += tx_bit * u64::from(idle_bits_after_newline);
        }
    }
    let level_at = |time: u64| -> bool {
        let i = edges.partition_point(|(et, _)| *et <= time);
        // Before the first edge the line idles high.
        i.checked_sub(1)
            .and_then(|i| edges.get(i))
            .is_none_or(|(_, level)| *level)
    };
    let mut out = Vec::new();
    let mut search_from = 0u64;
    loop {
        // Next falling edge at or after `search_from`.
        let i = edges.partition_point(|(et, _)| *et < search_from);
        let Some(&(t0, _)) = edges.get(i..).and_then(|e| e.iter().find(|(_, l)| !*l)) else {
            break;
        };
        let sample = |k: u64| level_at(t0 + half + k * rx_bit);
        if sample(0) {
            // A glitch, not a start bit.
            search_from = t0 + half;
            continue;
        }
        let mut byte = 0u8;
        for k in 0..8 {
            if sample(k + 1) {
                byte |= 1 << k;
            }
        }
        let stop_ok = sample(9);
        if stop_ok || !framing_error_as_nul {
            out.push(byte);
        } else {
            out.push(0);
        }
        search_from = t0 + half + 9 * rx_bit;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_rate_reads_the_bytes_back() {
        let text = b"Raw:12,-3,8190,0,1,-2,200,31,-450\nRaw:1,2,3,4,5,6,7,8,9\n";
        for baud in [9_600, 115_200, 1_000_000] {
            assert_eq!(
                simulate_wrong_baud(text, baud, baud, 7, true),
                text.to_vec()
            );
        }
    }

    #[test]
    fn transitions_count_start_and_data_bits() {
        assert_eq!(frame_transitions(0x00), 0);
        assert_eq!(frame_transitions(0xff), 1);
        assert_eq!(frame_transitions(0x55), 8);
        // '0' = 0x30: 0 | 0000 1100 → changes at d3→d4 and d5→d6.
        assert_eq!(frame_transitions(b'0'), 2);
    }
}
