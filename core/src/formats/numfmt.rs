//! Fast decimal formatting of `f64` that gives exactly the bytes `std`'s `format!` gives.
//!
//! Writing a million-row orientation CSV with `format!("{:.9}")` is a large share of
//! `imulab fuse`'s time (std's exact-mode Grisu with Dragon fallback; the write stage's time:
//! BENCHMARKS.md "`imulab fuse` end to end, against a Python pipeline"); these functions take
//! the common cases with integer arithmetic and fall back to `std` for everything else, so
//! the output never differs:
//!
//! - [`push_fixed`] (`{v:.d}`, `d ≤ 9`): `x = |v|·10^d` in `f64` is within half an ulp of the
//!   exact product, so rounding `x` to the nearest integer is the correctly rounded result unless
//!   `x` lies within that error of a half-integer (then std decides, including its
//!   round-half-to-even of exact ties).
//! - [`push_shortest`] (`{v}`, the shortest decimal that parses back to `v`): for
//!   `0 ≤ v < 10^9`, the fewest decimals `d ≤ 9` with `n = round(v·10^d)` and `n / 10^d == v`.
//!   That division of two exact `f64`s is one correctly rounded operation, the same rounding
//!   `str::parse` applies to the decimal `n·10^−d`, so the test *is* the round trip; the smallest
//!   such `d` has the fewest significant digits. Timestamps (`0.01`, `1234.56`) take this path.
//!
//! The digits are written by `Line`, a row on the stack: eight digits at a time from one
//! word (SWAR, a few multiplications instead of a division per digit), each stored as a whole
//! word and the length advanced by the digits that count, and the row copied out once.

use std::fmt::Write as _;

/// `10^d` for `d ≤ 9`, as `f64` and as integer.
const POW10_F: [f64; 10] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
pub(super) const POW10_U: [u64; 10] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// Largest scaled magnitude taken by the fast paths (well below 2^53, so the integer and the
/// fraction of `x` are exact).
const MAX_SCALED: f64 = 1e15;

/// Eight ASCII `'0'`s as a little-endian word.
const ZEROS: u64 = 0x3030_3030_3030_3030;

/// The 8 decimal digits of `n < 10^8` (leading zeros kept) as ASCII in a little-endian word,
/// the most significant digit in the first byte, computed in one word (SWAR) instead of a division per digit: the
/// word is split into two lanes of 4 digits, each lane into two of 2, then into single digits,
/// each split a multiplication by a scaled reciprocal. `x·10486 >> 20` is `x / 100` for every
/// `x < 10^4`, and `x·103 >> 10` is `x / 10` for every `x < 100` (both checked exhaustively in
/// the tests); each lane is wide enough for its product, so no lane spills into the next.
#[inline]
fn ascii8(n: u32) -> u64 {
    let n = u64::from(n);
    // Lanes of 32 bits: the first 4 digits low (the first bytes in little-endian order).
    let v = (n / 10_000) | ((n % 10_000) << 32);
    let hundreds = ((v * 10_486) >> 20) & 0x0000_007F_0000_007F;
    // Lanes of 16 bits: 2 digits each.
    let v = ((v - hundreds * 100) << 16) | hundreds;
    let tens = ((v * 103) >> 10) & 0x000F_000F_000F_000F;
    // Lanes of 8 bits: a digit each.
    let v = ((v - tens * 10) << 8) | tens;
    v | ZEROS
}

/// Bytes of a [`Line`]: five numbers of up to 26 bytes each (sign, 15 digits, point, 9
/// decimals) with their separators, and the 7 bytes a whole-word store may run past the end.
const LINE_BYTES: usize = 160;

/// A row of numbers formatted on the stack, handed to the output in one copy.
///
/// Digits are stored a whole 8-byte word at a time and the length then advanced by the digits
/// that count (the bytes past it are overwritten by what follows or never copied out): no
/// per-digit loop, no variable-length copy per number. Every store that would not fit returns
/// `None`, and the caller falls back to `std`'s formatting: nothing here can panic.
pub(crate) struct Line {
    buf: [u8; LINE_BYTES],
    len: usize,
}

impl Line {
    pub(crate) fn new() -> Self {
        Self {
            buf: [0; LINE_BYTES],
            len: 0,
        }
    }

    /// The bytes formatted so far.
    pub(crate) fn as_bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or_default()
    }

    #[inline]
    pub(crate) fn byte(&mut self, b: u8) -> Option<()> {
        *self.buf.get_mut(self.len)? = b;
        self.len += 1;
        Some(())
    }

    /// Store the 8 bytes of `word` (little-endian) and keep the first `n ≤ 8`.
    #[inline]
    fn word(&mut self, word: u64, n: usize) -> Option<()> {
        self.buf
            .get_mut(self.len..self.len + 8)?
            .copy_from_slice(&word.to_le_bytes());
        self.len += n;
        Some(())
    }

    /// `v` as the shortest decimal that parses back to it, the bytes of `format!("{v}")`;
    /// `None` (and the line unchanged in what counts) when `std` must decide.
    #[inline]
    pub(crate) fn shortest(&mut self, v: f64) -> Option<()> {
        let (n, d) = shortest_scaled(v)?;
        let scale = *POW10_U.get(d)?;
        // The integer part is `v`'s (`0 ≤ v < 10^9`: the cast truncates) when `n` splits into it
        // and fewer than `10^d` below, which the subtraction checks: no division by a `10^d`
        // known only at run time.
        let int = (v as i64) as u64;
        let (int, frac) = match n.checked_sub(int * scale) {
            Some(frac) if frac < scale => (int, frac),
            _ => (n / scale, n % scale),
        };
        let start = self.len;
        let done = self.scaled(int, frac, d);
        if done.is_none() {
            self.len = start;
        }
        done
    }
}

// The writers that are always inlined, in a block of their own so that one attribute covers
// exactly them.
#[expect(
    clippy::inline_always,
    reason = "inlined into the row formatter, where the decimals are a constant and the \
              divisions by powers of ten become multiplications (callgrind: a third fewer \
              instructions a row)"
)]
impl Line {
    /// The decimal digits of `n < 10^16` (no leading zeros; `0` for zero).
    #[inline(always)]
    fn int(&mut self, n: u64) -> Option<()> {
        if n < 10 {
            // The integer part of every quaternion component: one byte (`n < 10`).
            return self.byte(b'0' + n as u8);
        }
        let (high, low) = (n / 100_000_000, n % 100_000_000);
        if high >= 100_000_000 {
            return None;
        }
        // Both below 10^8: the casts cannot truncate.
        let (lead, tail) = if high > 0 {
            (high as u32, Some(low as u32))
        } else {
            (low as u32, None)
        };
        let digits = ascii8(lead);
        // Drop the leading zeros (the first byte that is not '0'), keeping the last digit.
        let zeros = ((digits ^ ZEROS).trailing_zeros() / 8).min(7) as usize;
        self.word(digits >> (8 * zeros), 8 - zeros)?;
        match tail {
            Some(t) => self.word(ascii8(t), 8),
            None => Some(()),
        }
    }

    /// Exactly `d` digits of `n < 10^d` (`1 ≤ d ≤ 9`, leading zeros kept).
    #[inline(always)]
    fn padded(&mut self, n: u64, d: usize) -> Option<()> {
        if d == 9 {
            // The first digit, then eight at once (`n < 10^9`: the casts cannot truncate).
            self.byte(b'0' + (n / 100_000_000 % 10) as u8)?;
            return self.word(ascii8((n % 100_000_000) as u32), 8);
        }
        // `n < 10^d ≤ 10^8`: eight digits with `8 − d` leading zeros, which are dropped.
        let skip = 8_usize.checked_sub(d)?;
        self.word(ascii8((n % 100_000_000) as u32) >> (8 * skip), d)
    }

    /// `int.frac` with `d ≤ 9` decimals (`frac < 10^d`; no point when `d == 0`).
    #[inline(always)]
    fn scaled(&mut self, int: u64, frac: u64, d: usize) -> Option<()> {
        self.int(int)?;
        if d > 0 {
            self.byte(b'.')?;
            self.padded(frac, d)?;
        }
        Some(())
    }

    /// `v` with `decimals` digits after the point, the bytes of `format!("{v:.decimals$}")`;
    /// `None` (and the line unchanged in what counts) when `std` must decide. Inlined, so a
    /// constant `decimals` makes the divisions by `10^decimals` multiplications.
    #[inline(always)]
    pub(crate) fn fixed(&mut self, v: f64, decimals: usize) -> Option<()> {
        let n = fixed_scaled(v, decimals)?;
        let scale = *POW10_U.get(decimals)?;
        let start = self.len;
        // The minus sign stored always and kept when negative: no branch on a sign that is as
        // often negative as not.
        *self.buf.get_mut(self.len)? = b'-';
        self.len += usize::from(v.is_sign_negative());
        let done = self.scaled(n / scale, n % scale, decimals);
        if done.is_none() {
            self.len = start;
        }
        done
    }
}

/// `y` rounded to the nearest integer, halves away from zero (`f64::round`), for
/// `0 ≤ y < 2^63`; without the libm call that `round` is on baseline x86-64. The cast
/// truncates; `y − trunc(y)` is exact (a float's fraction is representable), and for
/// `y ≥ 2^52` it is 0 (`y` is an integer).
#[inline]
fn round_nonnegative(y: f64) -> f64 {
    let t = (y as i64) as f64;
    if y - t >= 0.5 { t + 1.0 } else { t }
}

/// Append `v` with `decimals` digits after the point: the bytes of `format!("{v:.decimals$}")`.
pub fn push_fixed(out: &mut Vec<u8>, v: f64, decimals: usize) {
    let mut line = Line::new();
    match line.fixed(v, decimals) {
        Some(()) => out.extend_from_slice(line.as_bytes()),
        None => push_std(out, format_args!("{v:.decimals$}")),
    }
}

/// The fast path of [`push_fixed`]: `|v|·10^decimals` rounded to the nearest integer, or
/// `None` when `std` must decide.
#[inline]
fn fixed_scaled(v: f64, decimals: usize) -> Option<u64> {
    let pow10 = POW10_F.get(decimals)?;
    if !v.is_finite() {
        return None;
    }
    let x = v.abs() * pow10;
    if x < MAX_SCALED {
        // `0 ≤ x < 10^15`: the cast truncates, which is the floor (no libm call; `i64`, as
        // each conversion between `i64` and `f64` is one instruction on x86-64, where `u64`
        // takes a dozen).
        let floor = x as i64;
        let frac = x - floor as f64;
        // The product's rounding error is at most half an ulp of x (≤ x·2^−53); stay
        // clear of the half-integer by twice that (and of exact ties).
        let guard = x * 2.3e-16;
        if (frac - 0.5).abs() > guard {
            return Some((floor + i64::from(frac > 0.5)) as u64);
        }
    }
    None
}

/// Append `v` as the shortest decimal that parses back to it: the bytes of `format!("{v}")`.
pub fn push_shortest(out: &mut Vec<u8>, v: f64) {
    let mut line = Line::new();
    match line.shortest(v) {
        Some(()) => out.extend_from_slice(line.as_bytes()),
        None => push_std(out, format_args!("{v}")),
    }
}

/// The fast path of [`push_shortest`]: `v` as `n / 10^d` with the fewest decimals `d`, or
/// `None` when `std` must decide.
#[inline]
fn shortest_scaled(v: f64) -> Option<(u64, usize)> {
    // Positive zero and positive values below 10^9 (−0.0 prints as "-0": std); `v·10^d`
    // stays below 10^18, in the range of `round_nonnegative`.
    if v.is_sign_positive() && v < 1e9 {
        for (d, scale) in POW10_F.iter().enumerate() {
            let n = round_nonnegative(v * scale);
            // Bit equality: both are positive (or +0), so this is `==` without the float lint.
            if n < MAX_SCALED && (n / scale).to_bits() == v.to_bits() {
                return Some((n as u64, d));
            }
        }
    }
    None
}

/// The fallback: std's formatting, appended.
fn push_std(out: &mut Vec<u8>, args: std::fmt::Arguments<'_>) {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = s.write_fmt(args);
    out.extend_from_slice(s.as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(v: f64, d: usize) -> String {
        let mut out = Vec::new();
        push_fixed(&mut out, v, d);
        String::from_utf8(out).expect("ascii")
    }

    fn shortest(v: f64) -> String {
        let mut out = Vec::new();
        push_shortest(&mut out, v);
        String::from_utf8(out).expect("ascii")
    }

    /// A deterministic stream of f64 bit patterns and scaled values (xorshift).
    fn values() -> Vec<f64> {
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut v = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            0.125,
            1e-10,
            -1e-12,
            0.999_999_999_5,
            -0.999_999_999_5,
            0.000_000_000_5,
            1.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            f64::MAX,
            1e15,
            1e9,
            999_999_999.999_999_9,
            0.1 + 0.2,
            1.0 / 3.0,
        ];
        for _ in 0..10_000 {
            let r = next();
            // Uniform in [-1, 1] (quaternion components), times and arbitrary bit patterns.
            let unit = (r >> 11) as f64 / (1_u64 << 53) as f64;
            v.push(2.0 * unit - 1.0);
            v.push(unit * 10f64.powi((r % 24) as i32 - 12));
            v.push(f64::from_bits(next()));
        }
        for k in (0..2_000_000_u32).step_by(401) {
            v.push(f64::from(k) / 100.0);
            v.push(f64::from(k) * 0.01);
            v.push(f64::from(k) * 0.001_25);
            v.push(f64::from(k) / 256.0);
            v.push(f64::from(k) * 0.1 + 0.05);
        }
        v
    }

    #[test]
    fn the_word_formatter_writes_every_eight_digit_number() {
        // The reciprocal multiplications, exhaustively over their ranges.
        assert!((0..10_000_u64).all(|x| (x * 10_486) >> 20 == x / 100));
        assert!((0..100_u64).all(|x| (x * 103) >> 10 == x / 10));
        // Every value near the lane boundaries and a stride through the rest.
        let probes = (0..100_000_000_u32)
            .step_by(9_973)
            .chain((0..10_000).map(|k| k * 10_000 + 9_990))
            .chain([0, 1, 9, 10, 99, 100, 9_999, 10_000, 99_999_999]);
        for n in probes {
            let bytes = ascii8(n).to_le_bytes();
            assert_eq!(
                std::str::from_utf8(&bytes).ok(),
                Some(format!("{n:08}").as_str())
            );
        }
    }

    #[test]
    fn integers_and_padded_digits_match_std() {
        let mut state = 0x2545_F491_4F6C_DD1D_u64;
        let mut values = vec![0, 1, 9, 10, 99_999_999, 100_000_000, u64::MAX];
        values.extend((0..20).map(|k| 10_u64.pow(k)));
        values.extend((1..20).map(|k| 10_u64.pow(k) - 1));
        for _ in 0..10_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            values.push(state);
            values.push(state >> (state % 64));
        }
        for n in values {
            let mut line = Line::new();
            if n < 10_000_000_000_000_000 {
                assert_eq!(line.int(n), Some(()));
                assert_eq!(line.as_bytes(), n.to_string().as_bytes());
            } else {
                assert_eq!(
                    line.int(n),
                    None,
                    "{n} has more digits than the fast path takes"
                );
            }
            for digits in 1..=9_usize {
                let m = n % POW10_U.get(digits).copied().unwrap_or(1);
                let mut line = Line::new();
                assert_eq!(line.padded(m, digits), Some(()));
                assert_eq!(
                    line.as_bytes(),
                    format!("{m:0digits$}").as_bytes(),
                    "{m} to {digits} digits"
                );
            }
        }
    }

    #[test]
    fn a_full_line_falls_back_instead_of_overflowing() {
        let mut line = Line::new();
        let mut fitted = 0;
        while line.fixed(-123_456.123_456_789, 9).is_some() {
            fitted += 1;
        }
        // 17 bytes a number, and room for a whole-word store at the end.
        assert_eq!(fitted, (LINE_BYTES - 7) / 17);
        assert!(line.byte(b',').is_some());
        assert!(line.as_bytes().len() <= LINE_BYTES);
    }

    #[test]
    fn rounding_without_libm_is_round() {
        let mut ys = vec![
            0.0,
            0.5,
            1.5,
            2.5,
            0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9_007_199_254_740_994.0,
            1e18,
        ];
        ys.extend(values().into_iter().map(f64::abs).filter(|y| *y < 9.2e18));
        for y in ys {
            assert_eq!(round_nonnegative(y).to_bits(), y.round().to_bits(), "{y:e}");
        }
    }

    #[test]
    fn fixed_is_byte_identical_to_std() {
        for v in values() {
            for d in [0, 1, 3, 6, 9, 10] {
                assert_eq!(fixed(v, d), format!("{v:.d$}"), "{v:e} with {d} decimals");
            }
        }
    }

    #[test]
    fn common_values_take_the_fast_paths() {
        // What the orientation CSV writes: quaternion components to 9 decimals, timestamps.
        assert_eq!(fixed_scaled(0.25, 3), Some(250));
        assert_eq!(
            fixed_scaled(-std::f64::consts::FRAC_1_SQRT_2, 9),
            Some(707_106_781)
        );
        assert_eq!(fixed_scaled(0.999_999_999_7, 9), Some(1_000_000_000));
        assert_eq!(shortest_scaled(0.01), Some((1, 2)));
        assert_eq!(shortest_scaled(1234.56), Some((123_456, 2)));
        assert_eq!(shortest_scaled(42.0), Some((42, 0)));
        assert_eq!(shortest_scaled(0.0), Some((0, 0)));
        // Every timestamp of a 100 Hz clock up to 1000 s.
        assert!((0..100_000_u32).all(|k| shortest_scaled(f64::from(k) / 100.0).is_some()));
        // `std` decides exact ties, what is out of range and negative zero.
        assert_eq!(fixed_scaled(0.125, 2), None);
        assert_eq!(fixed_scaled(1e300, 2), None);
        assert_eq!(fixed_scaled(f64::NAN, 2), None);
        assert_eq!(fixed_scaled(0.5, 10), None);
        assert_eq!(shortest_scaled(-0.0), None);
        assert_eq!(shortest_scaled(1e9), None);
    }

    #[test]
    fn shortest_is_byte_identical_to_std() {
        for v in values() {
            assert_eq!(shortest(v), format!("{v}"), "{v:e}");
        }
    }
}
