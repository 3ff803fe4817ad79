//! Fast decimal number parsing that gives exactly the same `f64` as `str::parse::<f64>`.
//!
//! The fast path is Clinger's: a decimal `m · 10^e` whose integer mantissa `m` is below 2^53 and
//! whose exponent satisfies `|e| ≤ 22` is exactly `m as f64` multiplied or divided by the exactly
//! representable `10^|e|`, with one IEEE rounding — which is the correctly rounded result, the
//! same value `std` returns (`std` uses this path itself before Eisel–Lemire). Everything else
//! (more than 19 digits, large exponents, `inf`, `NaN`, stray characters) falls back to
//! `str::parse::<f64>` on the same bytes, so results never differ from `std`.

/// Exact powers of ten representable in an `f64` (10^0 ..= 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Largest mantissa for which `m as f64` is exact.
const MAX_EXACT_MANTISSA: u64 = 1 << 53;

/// Are all 8 bytes of a little-endian word ASCII digits?
#[inline]
fn is_8digits(v: u64) -> bool {
    let a = v.wrapping_add(0x4646_4646_4646_4646);
    let b = v.wrapping_sub(0x3030_3030_3030_3030);
    (a | b) & 0x8080_8080_8080_8080 == 0
}

/// The value of 8 ASCII digits read as a little-endian word (SWAR: three multiplications).
#[inline]
fn parse_8digits(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 0x000F_4240_0000_0064; // 100 + (1_000_000 << 32)
    const MUL2: u64 = 0x0000_2710_0000_0001; // 1 + (10_000 << 32)
    let v = v.wrapping_sub(0x3030_3030_3030_3030);
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let v1 = (v & MASK).wrapping_mul(MUL1);
    let v2 = ((v >> 16) & MASK).wrapping_mul(MUL2);
    u64::from(v1.wrapping_add(v2).wrapping_shr(32) as u32)
}

/// Accumulate a run of digits from `i` into `mantissa`; returns the index after the run, or
/// `None` when the mantissa would need more than 19 significant digits.
#[inline]
fn scan_digits(bytes: &[u8], mut i: usize, mantissa: &mut u64, digits: &mut u32) -> Option<usize> {
    while let Some(chunk) = bytes.get(i..i + 8) {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let v = u64::from_le_bytes(word);
        if !is_8digits(v) {
            break;
        }
        let value = parse_8digits(v);
        if *mantissa != 0 || value != 0 {
            // Counts leading zeros of the block too: conservative, never overflows.
            *digits += 8;
            if *digits > 19 {
                return None;
            }
        }
        *mantissa = *mantissa * 100_000_000 + value;
        i += 8;
    }
    while let Some(&b) = bytes.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if *mantissa != 0 || d != 0 {
            *digits += 1;
            if *digits > 19 {
                return None;
            }
            *mantissa = *mantissa * 10 + u64::from(d);
        }
        i += 1;
    }
    Some(i)
}

/// Parse a number at the start of `bytes`. Returns the value and how many bytes it used, or
/// `None` when the fast path does not apply (the caller then isolates the field and calls
/// [`parse_field`]). The number ends at the first byte that cannot continue it.
#[inline]
pub(crate) fn parse_prefix(bytes: &[u8]) -> Option<(f64, usize)> {
    let (negative, start) = match bytes.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let mut mantissa: u64 = 0;
    let mut digits = 0u32; // significant digits accumulated (leading zeros skipped)
    let mut i = scan_digits(bytes, start, &mut mantissa, &mut digits)?;
    let mut any_digit = i > start;
    let mut exp10: i32 = 0;
    if bytes.get(i) == Some(&b'.') {
        let frac_start = i + 1;
        i = scan_digits(bytes, frac_start, &mut mantissa, &mut digits)?;
        any_digit |= i > frac_start;
        exp10 = -i32::try_from(i - frac_start).ok()?;
    }
    if !any_digit {
        return None;
    }
    if let Some(&(b'e' | b'E')) = bytes.get(i) {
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
    }
    // A number must not run straight into letters or another dot ("1.2.3", "1x", "1e5e"):
    // leave those to the general path, which reports them.
    if let Some(&b) = bytes.get(i)
        && (b.is_ascii_alphanumeric() || b == b'.' || b == b'_')
    {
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
    fn prefix_takes_signed_exponents() {
        // Loggers print `1.5e+03` as often as `1.5e03`: both stay on the fast path.
        assert_eq!(parse_prefix(b"1.5e+3,"), Some((1500.0, 6)));
        assert_eq!(parse_prefix(b"-2.5E-2 "), Some((-0.025, 7)));
        assert_eq!(parse_prefix(b"7e+0"), Some((7.0, 4)));
    }

    #[test]
    fn the_word_test_accepts_exactly_eight_ascii_digits() {
        let digits = *b"20261224";
        assert!(is_8digits(u64::from_le_bytes(digits)));
        assert_eq!(parse_8digits(u64::from_le_bytes(digits)), 20_261_224);
        for pos in 0..8 {
            for b in 0..=u8::MAX {
                let mut word = digits;
                if let Some(slot) = word.get_mut(pos) {
                    *slot = b;
                }
                assert_eq!(
                    is_8digits(u64::from_le_bytes(word)),
                    b.is_ascii_digit(),
                    "byte {b:#04x} at {pos}"
                );
            }
        }
    }
}
