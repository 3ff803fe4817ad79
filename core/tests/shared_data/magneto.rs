//! Magneto 1.4's answer read from its `.lis` output (the combined bias vector `B` and the
//! correction matrix `Ainv`), shared by the core and CLI tests that compare against it.

use nalgebra::{Matrix3, Vector3};

/// `B` and `Ainv` from the text of a Magneto `.lis` file; `None` when either is missing or
/// malformed.
pub fn parse_lis(text: &str) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let lines: Vec<&str> = text.lines().collect();
    let nums = |l: &str| -> Vec<f64> {
        l.split_whitespace()
            .filter_map(|s| s.parse::<f64>().ok())
            .collect()
    };
    let row = |marker: &str, k: usize| -> Option<Vec<f64>> {
        let at = lines.iter().position(|l| l.contains(marker))?;
        let v = nums(lines.get(at + k)?);
        (v.len() == 3).then_some(v)
    };
    let b = row("Combined bias vector B", 1)?;
    let rows: Vec<Vec<f64>> = (1..=3)
        .map(|k| row("Correction matrix Ainv", k))
        .collect::<Option<_>>()?;
    Some((
        Vector3::new(b[0], b[1], b[2]),
        Matrix3::from_fn(|i, j| rows[i][j]),
    ))
}
