//! Reading the text exports back (C header, x-io Fusion, MATLAB, Magneto): each format's numbers
//! are found after the name that introduces them, whatever the layout around them.

use super::{ExportError, ExportFormat, ImportedCalibration, malformed};
use nalgebra::{Matrix3, Vector3};

/// imulab's C header: the `imulab_mag_hard_iron[3]`, `imulab_mag_soft_iron[3][3]` (row-major)
/// and, if present, `imulab_mag_field_strength` initialisers.
pub(super) fn c_header(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: &str| malformed(ExportFormat::CHeader, reason);
    let hard = numbers_after(text, "imulab_mag_hard_iron[3] =", 3)
        .ok_or_else(|| malformed("no imulab_mag_hard_iron[3] with 3 numbers"))?;
    let soft = numbers_after(text, "imulab_mag_soft_iron[3][3] =", 9)
        .ok_or_else(|| malformed("no imulab_mag_soft_iron[3][3] with 9 numbers"))?;
    let field = numbers_after(text, "imulab_mag_field_strength =", 1);
    Ok(ImportedCalibration {
        hard_iron: Vector3::new(hard[0], hard[1], hard[2]),
        soft_iron: Matrix3::from_row_slice(&soft),
        field_strength: field.map(|f| f[0]),
        model: None,
        units: None,
    })
}

/// x-io Fusion's `softIronMatrix` and `hardIronOffset` initialisers, and the field strength of
/// imulab's comment if present.
pub(super) fn fusion(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: &str| malformed(ExportFormat::Fusion, reason);
    let soft = numbers_after(text, "softIronMatrix =", 9)
        .ok_or_else(|| malformed("no softIronMatrix = {9 numbers}"))?;
    let hard = numbers_after(text, "hardIronOffset =", 3)
        .ok_or_else(|| malformed("no hardIronOffset = {3 numbers}"))?;
    Ok(ImportedCalibration {
        hard_iron: Vector3::new(hard[0], hard[1], hard[2]),
        soft_iron: Matrix3::from_row_slice(&soft),
        field_strength: numbers_after(text, "field strength:", 1).map(|f| f[0]),
        model: None,
        units: None,
    })
}

/// MATLAB `magcal`'s `A`, `b` and, if present, `expmfs`; `A = soft_ironᵀ`.
pub(super) fn matlab(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: &str| malformed(ExportFormat::Matlab, reason);
    let a = numbers_after(text, "A =", 9).ok_or_else(|| malformed("no A = [9 numbers]"))?;
    let b = numbers_after(text, "b =", 3).ok_or_else(|| malformed("no b = [3 numbers]"))?;
    // A = soft_ironᵀ (row-vector convention).
    Ok(ImportedCalibration {
        hard_iron: Vector3::new(b[0], b[1], b[2]),
        soft_iron: Matrix3::from_row_slice(&a).transpose(),
        field_strength: numbers_after(text, "expmfs =", 1).map(|f| f[0]),
        model: None,
        units: None,
    })
}

/// Magneto's `Combined bias vector B` and `Correction matrix Ainv` (with its `Hm=` if present),
/// from imulab's export or Magneto's own output.
pub(super) fn magneto(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: &str| malformed(ExportFormat::Magneto, reason);
    let b = numbers_after(text, "Combined bias vector B:", 3)
        .ok_or_else(|| malformed("no 'Combined bias vector B:' with 3 numbers"))?;
    let start = text
        .find("Correction matrix Ainv")
        .ok_or_else(|| malformed("no 'Correction matrix Ainv'"))?;
    let rest = &text[start..];
    let field = rest
        .find("Hm=")
        .and_then(|k| numbers_after(&rest[k..], "Hm=", 1))
        .map(|f| f[0]);
    let colon = rest
        .find(':')
        .ok_or_else(|| malformed("no ':' after 'Correction matrix Ainv'"))?;
    let a =
        numbers_after(&rest[colon..], ":", 9).ok_or_else(|| malformed("Ainv needs 9 numbers"))?;
    Ok(ImportedCalibration {
        hard_iron: Vector3::new(b[0], b[1], b[2]),
        soft_iron: Matrix3::from_row_slice(&a),
        field_strength: field,
        model: None,
        units: None,
    })
}

/// The first `count` numbers after an occurrence of `key` in `text`, separated by spaces,
/// commas, braces, brackets, semicolons or colons (C `f` suffixes allowed). `None` unless some
/// occurrence of `key` is followed by `count` finite numbers before any other character.
fn numbers_after(text: &str, key: &str, count: usize) -> Option<Vec<f64>> {
    // The first occurrence of `key` followed by `count` numbers (earlier ones may be comments).
    text.match_indices(key)
        .find_map(|(k, _)| numbers_at(&text[k + key.len()..], count))
}

fn numbers_at(rest: &str, count: usize) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(count);
    let bytes = rest.as_bytes();
    let mut i = 0;
    while out.len() < count && i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' {
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || matches!(bytes[j], b'-' | b'+' | b'.' | b'e' | b'E'))
            {
                j += 1;
            }
            let v: f64 = rest.get(i..j)?.parse().ok()?;
            if !v.is_finite() {
                return None;
            }
            out.push(v);
            // A C `f` suffix.
            if j < bytes.len() && (bytes[j] == b'f' || bytes[j] == b'F') {
                j += 1;
            }
            i = j;
        } else if c.is_ascii_whitespace()
            || matches!(c, b',' | b'{' | b'}' | b'[' | b']' | b';' | b':')
        {
            i += 1;
        } else {
            return None;
        }
    }
    (out.len() == count).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_after_reads_c_and_matlab_literals() {
        assert_eq!(
            numbers_after("x = { 1.5f, -2e-3f, 3.0f };", "x =", 3),
            Some(vec![1.5, -0.002, 3.0])
        );
        assert_eq!(
            numbers_after("A = [1 2 3; 4 5 6; 7 8 9];", "A =", 9).map(|v| v.len()),
            Some(9)
        );
        assert_eq!(numbers_after("x = { 1, two }", "x =", 2), None);
        assert_eq!(numbers_after("x = { 1 }", "y =", 1), None);
        assert_eq!(numbers_after("x = 1e999", "x =", 1), None);
    }
}
