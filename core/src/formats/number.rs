//! Fast decimal number parsing that gives exactly the same `f64` as `str::parse::<f64>`.
//!
//! The fast path is Clinger's: a decimal `m · 10^e` whose integer mantissa `m` is below 2^53 and
//! whose exponent satisfies `|e| ≤ 22` is exactly `m as f64` multiplied or divided by the exactly
//! representable `10^|e|`, with one IEEE rounding — which is the correctly rounded result, the
//! same value `std` returns (`std` uses this path itself before Eisel–Lemire). Everything else
//! (a mantissa above 2^53, large exponents, `inf`, `NaN`, stray characters) falls back to
//! `str::parse::<f64>` on the same bytes, so results never differ from `std`.
//!
//! Digits are read 8 bytes at a time: one word tells how many of its bytes are digits and
//! gives their value with three multiplications (SWAR), so a field such as `-0.000729468546`
//! takes three words instead of a loop over 13 digits, and the byte that ends each run of
//! digits (`.`, `e`, the delimiter) comes out of the same word.

/// Exact powers of ten representable in an `f64` (10^0 ..= 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Largest mantissa for which `m as f64` is exact.
const MAX_EXACT_MANTISSA: u64 = 1 << 53;

/// The high bit of every byte of a word.
const HIGH_BITS: u64 = 0x8080_8080_8080_8080;

/// Eight ASCII `'0'`s as a little-endian word.
const ZEROS: u64 = 0x3030_3030_3030_3030;

// `10^n` (`n ≤ 8` here): the scale of a run of `n` digits appended to the mantissa.
use super::numfmt::POW10_U;

/// How many of the bytes of a little-endian word, from its first (lowest) byte on, are ASCII
/// digits before the first byte that is not one (0..=8).
///
/// Per byte, `b + 0x46` has its high bit set for `b` in `0x3A..=0xB9` and `b − 0x30` for `b`
/// in `0x00..=0x2F` or `0xB0..=0xFF`: together exactly the non-digits. Carries and borrows run
/// only towards higher bytes, and a digit byte makes neither, so the lowest flagged byte is the
/// first non-digit whatever follows it.
#[inline]
fn leading_digits(v: u64) -> u32 {
    let a = v.wrapping_add(0x4646_4646_4646_4646);
    let b = v.wrapping_sub(ZEROS);
    ((a | b) & HIGH_BITS).trailing_zeros() / 8
}

/// The value of 8 decimal digits (byte values 0–9, not ASCII) in a little-endian word, the
/// first byte the most significant digit (SWAR: three multiplications).
#[inline]
fn combine_8digits(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 0x000F_4240_0000_0064; // 100 + (1_000_000 << 32)
    const MUL2: u64 = 0x0000_2710_0000_0001; // 1 + (10_000 << 32)
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let v1 = (v & MASK).wrapping_mul(MUL1);
    let v2 = ((v >> 16) & MASK).wrapping_mul(MUL2);
    u64::from(v1.wrapping_add(v2).wrapping_shr(32) as u32)
}

/// The value of 8 ASCII digits read as a little-endian word, the first byte the most
/// significant digit.
#[cfg(test)]
fn parse_8digits(v: u64) -> u64 {
    combine_8digits(v.wrapping_sub(ZEROS))
}

/// The value of the first `n` bytes of `v` (ASCII digits, `1 ≤ n ≤ 8`). Less `'0'` they are
/// the digits' values (the subtraction borrows only towards higher bytes, and digits do not
/// borrow); shifted to the top of the word, the zero bytes below are leading zeros.
#[inline]
fn parse_leading(v: u64, n: u32) -> u64 {
    combine_8digits(v.wrapping_sub(ZEROS) << (8 * (8 - n)))
}

/// The 8 bytes of `bytes` from `i` as a little-endian word; past the end of `bytes` the word
/// holds zero bytes (not digits, so a run of digits stops at the end). Near the end of a slice
/// of at least 8 bytes the last 8 are loaded and shifted down: no byte-by-byte copy.
#[inline]
fn load_word(bytes: &[u8], i: usize) -> u64 {
    if let Some(chunk) = bytes.get(i..i + 8) {
        return word_of(chunk);
    }
    let len = bytes.len();
    if let Some(last) = len.checked_sub(8).and_then(|s| bytes.get(s..)) {
        // `i + 8 > len`: the bytes from `i` are the top `len − i` of the last word.
        let past = (i + 8 - len).min(8) as u32;
        return word_of(last).checked_shr(8 * past).unwrap_or(0);
    }
    let mut word = [0_u8; 8];
    for (slot, &b) in word.iter_mut().zip(bytes.get(i..).unwrap_or_default()) {
        *slot = b;
    }
    u64::from_le_bytes(word)
}

/// The first 8 bytes of `chunk` (which has at least 8) as a little-endian word.
#[inline]
fn word_of(chunk: &[u8]) -> u64 {
    let mut word = [0_u8; 8];
    if let Some(head) = chunk.get(..8) {
        word.copy_from_slice(head);
    }
    u64::from_le_bytes(word)
}

/// The bytes that may not directly follow a number on the fast path: ASCII letters and
/// digits, `.` and `_` (a table: one load instead of four range tests a field).
const CONTINUES_NUMBER: [bool; 256] = {
    let mut table = [false; 256];
    let mut b: u8 = 0;
    loop {
        if b.is_ascii_alphanumeric() || b == b'.' || b == b'_' {
            #[expect(
                clippy::indexing_slicing,
                reason = "a u8 indexes a 256-entry table; evaluated at compile time"
            )]
            {
                table[b as usize] = true;
            }
        }
        if b == u8::MAX {
            break table;
        }
        b += 1;
    }
};

/// Largest mantissa that may take 8 more digits without overflowing a `u64`.
const MAX_BEFORE_8_DIGITS: u64 = (u64::MAX - 99_999_999) / 100_000_000;

/// Accumulate a run of digits from `i` into `mantissa`, up to 8 at a time. Returns the index
/// after the run and the byte there (0 at the end of `bytes`), or `None` when more digits
/// could overflow the mantissa (it already holds 12 significant digits or so: the caller then
/// falls back to the exact parser, as for any mantissa above 2^53). Leading zeros leave the
/// mantissa at 0, so any number of them is taken.
#[expect(
    clippy::inline_always,
    reason = "inlined into each caller's loop (the per-field call overhead was a fifth of \
              parsing a field; measured with callgrind on `imulab fuse`)"
)]
#[inline(always)]
fn scan_digits(bytes: &[u8], mut i: usize, mantissa: &mut u64) -> Option<(usize, u8)> {
    loop {
        let v = load_word(bytes, i);
        let n = leading_digits(v);
        if n == 0 {
            // The run's end: its byte is the lowest of the word (`v as u8` keeps it).
            return Some((i, v as u8));
        }
        if *mantissa > MAX_BEFORE_8_DIGITS {
            return None;
        }
        *mantissa = *mantissa * POW10_U.get(n as usize)? + parse_leading(v, n);
        i += n as usize;
        if n < 8 {
            // `n < 8`: the byte after the run is in this word.
            return Some((i, (v >> (8 * n)) as u8));
        }
    }
}

/// Parse a number at the start of `bytes`. Returns the value and how many bytes it used, or
/// `None` when the fast path does not apply (the caller then isolates the field and calls
/// [`parse_field`]). The number ends at the first byte that cannot continue it.
#[expect(
    clippy::inline_always,
    reason = "inlined into the CSV row loop: without it the call, its register saves and the \
              result through memory cost about 40 instructions a field (callgrind)"
)]
#[inline(always)]
pub(crate) fn parse_prefix(bytes: &[u8]) -> Option<(f64, usize)> {
    let (negative, start) = match bytes.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let mut mantissa: u64 = 0;
    let (mut i, mut next) = scan_digits(bytes, start, &mut mantissa)?;
    let mut any_digit = i > start;
    let mut exp10: i32 = 0;
    if next == b'.' {
        let frac_start = i + 1;
        (i, next) = scan_digits(bytes, frac_start, &mut mantissa)?;
        any_digit |= i > frac_start;
        exp10 = -i32::try_from(i - frac_start).ok()?;
    }
    if !any_digit {
        return None;
    }
    if next | 0x20 == b'e' {
        i += 1;
        let mut exp_negative = false;
        match bytes.get(i) {
            Some(b'-') => {
                exp_negative = true;
                i += 1;
            }
            Some(b'+') => i += 1,
            _ => {}
        }
        let exp_start = i;
        let mut e: i32 = 0;
        while let Some(&b) = bytes.get(i) {
            let d = b.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            if e > 10_000 {
                return None;
            }
            e = e * 10 + i32::from(d);
            i += 1;
        }
        if i == exp_start {
            return None;
        }
        exp10 += if exp_negative { -e } else { e };
        next = bytes.get(i).copied().unwrap_or(0);
    }
    // A number must not run straight into letters or another dot ("1.2.3", "1x", "1e5e"):
    // leave those to the general path, which reports them. (A zero byte, the end of `bytes`
    // included, ends it.)
    if CONTINUES_NUMBER.get(usize::from(next)) != Some(&false) {
        return None;
    }
    if mantissa > MAX_EXACT_MANTISSA {
        return None;
    }
    let m = mantissa as f64;
    let value = if mantissa == 0 {
        0.0
    } else if exp10 >= 0 {
        let e = usize::try_from(exp10).ok()?;
        m * *POW10.get(e)?
    } else {
        let e = usize::try_from(-exp10).ok()?;
        m / *POW10.get(e)?
    };
    Some((if negative { -value } else { value }, i))
}

/// Parse one whole field (already trimmed): the fast path when it applies to all of it, else
/// `std`'s parser. `None` when it is not a number at all.
#[inline]
pub(crate) fn parse_field(field: &[u8]) -> Option<f64> {
    if let Some((v, n)) = parse_prefix(field)
        && n == field.len()
    {
        return Some(v);
    }
    std::str::from_utf8(field).ok()?.parse::<f64>().ok()
}

/// The first `N` values of `v` as an array (`None` when it has fewer): for rows whose length
/// was checked, without indexing (a parser never panics on any input).
pub(crate) fn leading<const N: usize>(v: &[f64]) -> Option<[f64; N]> {
    v.get(..N)?.try_into().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(s: &str) {
        let std = s.parse::<f64>().ok();
        let ours = parse_field(s.as_bytes());
        match (std, ours) {
            (Some(a), Some(b)) => assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{s}: std {a:e} ours {b:e}"
            ),
            (None, None) => {}
            _ => panic!("{s}: std {std:?} ours {ours:?}"),
        }
    }

    #[test]
    fn matches_std_on_edge_cases() {
        for s in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0",
            "1",
            "-1",
            ".5",
            "5.",
            "-.5",
            ".",
            "-",
            "+",
            "",
            "e5",
            "1e",
            "1e+",
            "1e-5",
            "5.40E-05",
            "0.010078907",
            "135.3165627",
            "9007199254740993",
            "9007199254740992",
            "12345678901234567890",
            "0.1234567890123456789",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "123456789e-30",
            "1.7976931348623157e308",
            "4.9e-324",
            "inf",
            "-inf",
            "NaN",
            "nan",
            "infinity",
            "1.2.3",
            "1x",
            "0x10",
            "1_000",
            " 1",
            "1 ",
            "00000000000000000000001.5",
            "0.00000000000000000000000000001",
            "-0.061",
            "0.9976448",
            "1e99999999999",
        ] {
            same(s);
        }
    }

    #[test]
    fn matches_std_on_pseudo_random_decimals() {
        // A small deterministic generator (xorshift) so the test needs no dependency.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let r = next();
            let int_digits = (r % 12) as usize;
            let frac_digits = ((r >> 8) % 21) as usize;
            let mut s = String::new();
            if r & (1 << 20) != 0 {
                s.push('-');
            }
            let mut d = next();
            for _ in 0..int_digits {
                s.push(char::from(b'0' + (d % 10) as u8));
                d /= 10;
            }
            if frac_digits > 0 || int_digits == 0 {
                s.push('.');
                let mut d = next();
                for _ in 0..frac_digits.max(1) {
                    s.push(char::from(b'0' + (d % 10) as u8));
                    d /= 10;
                }
            }
            if r & (1 << 21) != 0 {
                s.push('e');
                let e = (next() % 60) as i64 - 30;
                s.push_str(&e.to_string());
            }
            same(&s);
        }
    }

    #[test]
    fn prefix_stops_at_delimiter() {
        assert_eq!(parse_prefix(b"1.5,2"), Some((1.5, 3)));
        assert_eq!(parse_prefix(b"-2;"), Some((-2.0, 2)));
        assert_eq!(parse_prefix(b"abc"), None);
    }

    #[test]
    fn a_number_ends_at_any_byte_that_cannot_continue_it() {
        for b in 0..=u8::MAX {
            let continues = b.is_ascii_alphanumeric() || b == b'.' || b == b'_';
            assert_eq!(CONTINUES_NUMBER.get(usize::from(b)), Some(&continues));
            for text in [&b"12.5"[..], b"-0.000729468546", b"7", b"3e2", b"123456789"] {
                let mut field = text.to_vec();
                field.push(b);
                let got = parse_prefix(&field);
                let std_value = |t: &[u8]| std::str::from_utf8(t).ok()?.parse::<f64>().ok();
                if continues {
                    // Either left to the general path, or the byte is part of the number
                    // ("7." and "12.55"), which is then the whole field, as std reads it.
                    if let Some((v, n)) = got {
                        assert_eq!((Some(v), n), (std_value(&field), field.len()), "{field:?}");
                    }
                } else {
                    let expected = std_value(text).map(|v| (v, text.len()));
                    assert_eq!(got, expected, "{field:?}");
                }
            }
        }
    }

    #[test]
    fn prefix_takes_signed_exponents() {
        // Loggers print `1.5e+03` as often as `1.5e03`: both stay on the fast path.
        assert_eq!(parse_prefix(b"1.5e+3,"), Some((1500.0, 6)));
        assert_eq!(parse_prefix(b"-2.5E-2 "), Some((-0.025, 7)));
        assert_eq!(parse_prefix(b"7e+0"), Some((7.0, 4)));
    }

    #[test]
    fn the_word_test_finds_the_first_non_digit() {
        let digits = *b"20261224";
        assert_eq!(leading_digits(u64::from_le_bytes(digits)), 8);
        assert_eq!(parse_8digits(u64::from_le_bytes(digits)), 20_261_224);
        // Every byte at every place, with every byte after it: carries and borrows out of a
        // non-digit must not hide it, whatever follows.
        for pos in 0..8 {
            for b in 0..=u8::MAX {
                for next in 0..=u8::MAX {
                    let mut word = digits;
                    if let Some(slot) = word.get_mut(pos) {
                        *slot = b;
                    }
                    if let Some(slot) = word.get_mut(pos + 1) {
                        *slot = next;
                    }
                    let expected = if !b.is_ascii_digit() {
                        pos
                    } else if pos + 1 < 8 && !next.is_ascii_digit() {
                        pos + 1
                    } else {
                        8
                    };
                    assert_eq!(
                        leading_digits(u64::from_le_bytes(word)) as usize,
                        expected,
                        "bytes {b:#04x} {next:#04x} at {pos}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_run_of_leading_digits_has_its_value() {
        // "12345678" cut after n digits and followed by a delimiter and junk.
        for n in 1..=8_u32 {
            let mut word = *b"12345678";
            for slot in word.iter_mut().skip(n as usize) {
                *slot = b',';
            }
            let v = u64::from_le_bytes(word);
            assert_eq!(leading_digits(v), n);
            let expected: u64 = "12345678"
                .get(..n as usize)
                .and_then(|s| s.parse().ok())
                .unwrap_or(u64::MAX);
            assert_eq!(parse_leading(v, n), expected, "{n} digits");
        }
        assert_eq!(load_word(b"12", 0), u64::from_le_bytes(*b"12\0\0\0\0\0\0"));
        assert_eq!(load_word(b"12", 5), 0);
        // Near the end of a longer slice: the last word shifted down, zeros above.
        let ten = b"0123456789";
        assert_eq!(load_word(ten, 2), u64::from_le_bytes(*b"23456789"));
        assert_eq!(load_word(ten, 5), u64::from_le_bytes(*b"56789\0\0\0"));
        assert_eq!(load_word(ten, 9), u64::from_le_bytes(*b"9\0\0\0\0\0\0\0"));
        assert_eq!(load_word(ten, 10), 0);
        assert_eq!(load_word(ten, 99), 0);
    }
}
