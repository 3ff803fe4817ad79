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

use std::fmt::Write as _;

/// `10^d` for `d ≤ 9`, as `f64` and as integer.
const POW10_F: [f64; 10] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
const POW10_U: [u64; 10] = [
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

/// Append the decimal digits of `n`.
#[expect(
    clippy::indexing_slicing,
    reason = "a u64 has at most 20 digits: `i` stays within the 20-byte buffer"
)]
#[inline]
fn push_u64(out: &mut Vec<u8>, mut n: u64) {
    let mut buf = [0_u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        // `n % 10 < 10`: the cast cannot truncate.
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

/// Append exactly `digits` decimal digits of `n < 10^digits` (leading zeros kept).
#[expect(
    clippy::indexing_slicing,
    reason = "`digits` is clamped to the buffer's length first"
)]
#[inline]
fn push_padded(out: &mut Vec<u8>, mut n: u64, digits: usize) {
    let mut buf = [b'0'; 9];
    let digits = digits.min(buf.len());
    for slot in buf[..digits].iter_mut().rev() {
        *slot = b'0' + (n % 10) as u8;
        n /= 10;
    }
    out.extend_from_slice(&buf[..digits]);
}

/// Append `n / 10^d` as `int.frac` with `d` decimals (no point when `d == 0`).
#[inline]
fn push_scaled(out: &mut Vec<u8>, n: u64, d: usize) {
    // `d < 10` at every call (the decimals of `POW10_F`); 1 would print the digits unscaled.
    let scale = POW10_U.get(d).copied().unwrap_or(1);
    push_u64(out, n / scale);
    if d > 0 {
        out.push(b'.');
        push_padded(out, n % scale, d);
    }
}

/// Append `v` with `decimals` digits after the point: the bytes of `format!("{v:.decimals$}")`.
pub fn push_fixed(out: &mut Vec<u8>, v: f64, decimals: usize) {
    if let Some(n) = fixed_scaled(v, decimals) {
        if v.is_sign_negative() {
            out.push(b'-');
        }
        push_scaled(out, n, decimals);
        return;
    }
    push_std(out, format_args!("{v:.decimals$}"));
}

/// The fast path of [`push_fixed`]: `|v|·10^decimals` rounded to the nearest integer, or
/// `None` when `std` must decide.
fn fixed_scaled(v: f64, decimals: usize) -> Option<u64> {
    let pow10 = POW10_F.get(decimals)?;
    if !v.is_finite() {
        return None;
    }
    let x = v.abs() * pow10;
    if x < MAX_SCALED {
        let floor = x.floor();
        let frac = x - floor;
        // The product's rounding error is at most half an ulp of x (≤ x·2^−53); stay
        // clear of the half-integer by twice that (and of exact ties).
        let guard = x * 2.3e-16;
        if (frac - 0.5).abs() > guard {
            return Some(if frac > 0.5 { floor + 1.0 } else { floor } as u64);
        }
    }
    None
}

/// Append `v` as the shortest decimal that parses back to it: the bytes of `format!("{v}")`.
pub fn push_shortest(out: &mut Vec<u8>, v: f64) {
    match shortest_scaled(v) {
        Some((n, d)) => push_scaled(out, n, d),
        None => push_std(out, format_args!("{v}")),
    }
}

/// The fast path of [`push_shortest`]: `v` as `n / 10^d` with the fewest decimals `d`, or
/// `None` when `std` must decide.
fn shortest_scaled(v: f64) -> Option<(u64, usize)> {
    // Positive zero and positive values below 10^9 (−0.0 prints as "-0": std).
    if v.is_sign_positive() && v < 1e9 {
        for (d, scale) in POW10_F.iter().enumerate() {
            let n = (v * scale).round();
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
