//! Reference (ground-truth) orientations: BROAD's truth CSV and the simulator's truth.
//!
//! The text format is a header row, then one row per sample:
//! `Time (s),W,X,Y,Z,Movement` — the reference `earth_from_body` scalar first (Hamilton), in
//! whatever earth frame the file states elsewhere (BROAD: ENU), and `Movement` 1 in the
//! evaluated movement phase, 0 outside it. `Time (s)` and `Movement` are optional (missing
//! `Movement` means every row counts); columns are found by name, case-insensitively, in any
//! order. Rows whose quaternion is not finite (BROAD writes NaN where the optical markers were
//! lost) or zero are kept as gaps (`earth_from_body: None`) so that row `k` stays sample `k` of
//! the IMU file. Bytes in (plain text or gzip, detected from the `1f 8b` magic), never paths;
//! no panic on any input.

use super::write::TIME_HEADER;
use crate::rotation::quat_from_wxyz;
use nalgebra::UnitQuaternion;
use std::fmt::Write as _;
use std::io::Read;
use thiserror::Error;

/// One row of a reference file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// Time, seconds (NaN when the file has no time column or the field is unreadable).
    pub time_secs: f64,
    /// The reference `earth_from_body` (earth frame as the file defines it); `None` in a gap.
    pub earth_from_body: Option<UnitQuaternion<f64>>,
    /// Whether the row belongs to the evaluated (movement) phase.
    pub movement: bool,
}

/// Why a reference file could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReferenceError {
    /// The gzip stream is corrupt.
    #[error("reference file: gzip stream is corrupt ({message})")]
    Gzip {
        /// The decoder's message.
        message: String,
    },
    /// The text is not UTF-8.
    #[error("reference file is not UTF-8 text")]
    NotText,
    /// The header lacks one of the quaternion columns.
    #[error("reference file: header has no `{column}` column (need W,X,Y,Z)")]
    MissingColumn {
        /// The missing column's name.
        column: &'static str,
    },
    /// No data rows.
    #[error("reference file has no data rows")]
    Empty,
}

fn decompress(bytes: &[u8]) -> Result<std::borrow::Cow<'_, [u8]>, ReferenceError> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .map_err(|e| ReferenceError::Gzip {
                message: e.to_string(),
            })?;
        Ok(out.into())
    } else {
        Ok(bytes.into())
    }
}

/// Parse a reference file's bytes (plain or gzip). Unreadable numbers become gaps (quaternion)
/// or NaN (time); a row with too few fields is a gap.
pub fn parse_reference(bytes: &[u8]) -> Result<Vec<ReferenceSample>, ReferenceError> {
    let bytes = decompress(bytes)?;
    let text = std::str::from_utf8(&bytes).map_err(|_| ReferenceError::NotText)?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .ok_or(ReferenceError::Empty)?
        .split(',')
        .map(|h| h.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let mut quat_cols = [0usize; 4];
    for (slot, name) in quat_cols.iter_mut().zip(["W", "X", "Y", "Z"]) {
        *slot = col(&name.to_ascii_lowercase())
            .ok_or(ReferenceError::MissingColumn { column: name })?;
    }
    let time_col = col(&TIME_HEADER.to_ascii_lowercase()).or_else(|| col("time"));
    let movement_col = col("movement");
    let mut out = Vec::new();
    let mut fields: Vec<f64> = Vec::with_capacity(header.len());
    for line in lines {
        fields.clear();
        fields.extend(
            line.split(',')
                .map(|f| super::parse_number(f.trim().as_bytes()).unwrap_or(f64::NAN)),
        );
        let get = |i: usize| fields.get(i).copied().unwrap_or(f64::NAN);
        let wxyz = quat_cols.map(get);
        let norm_sq: f64 = wxyz.iter().map(|x| x * x).sum();
        let earth_from_body =
            (norm_sq.is_finite() && norm_sq > 1e-12).then(|| quat_from_wxyz(wxyz));
        out.push(ReferenceSample {
            time_secs: time_col.map_or(f64::NAN, get),
            earth_from_body,
            movement: movement_col.is_none_or(|c| get(c) > 0.5),
        });
    }
    if out.is_empty() {
        return Err(ReferenceError::Empty);
    }
    Ok(out)
}

/// Reference samples from known orientations (e.g. [`crate::sim::SimTruth::earth_from_body`])
/// with their times; rows at `time_secs < movement_from_secs` are outside the movement phase.
pub fn reference_from_truth(
    times_secs: &[f64],
    earth_from_body: &[UnitQuaternion<f64>],
    movement_from_secs: f64,
) -> Vec<ReferenceSample> {
    times_secs
        .iter()
        .zip(earth_from_body)
        .map(|(&t, &q)| ReferenceSample {
            time_secs: t,
            earth_from_body: Some(q),
            movement: t >= movement_from_secs,
        })
        .collect()
}

/// Write reference samples as `Time (s),W,X,Y,Z,Movement` text (gaps as NaN), the format
/// [`parse_reference`] reads.
pub fn reference_csv_string(samples: &[ReferenceSample]) -> String {
    let mut s = String::with_capacity(64 * (samples.len() + 1));
    s.push_str(TIME_HEADER);
    s.push_str(",W,X,Y,Z,Movement\n");
    for r in samples {
        let [w, x, y, z] = r
            .earth_from_body
            .map_or([f64::NAN; 4], |q| [q.w, q.i, q.j, q.k]);
        // Writing into a String cannot fail.
        let _ = writeln!(
            s,
            "{},{w:.9},{x:.9},{y:.9},{z:.9},{}",
            r.time_secs,
            u8::from(r.movement)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_broad_rows_gaps_and_round_trips() {
        let text = b"Time (s),W,X,Y,Z,Movement\n0,1,0,0,0,0\n0.0035,NaN,NaN,NaN,NaN,1\n\
                     0.007,0.7071067811865476,0,0,0.7071067811865476,1\nbroken\n";
        let r = parse_reference(text).expect("parses");
        assert_eq!(r.len(), 4);
        assert!(r[0].earth_from_body.is_some() && !r[0].movement);
        assert!(r[1].earth_from_body.is_none() && r[1].movement);
        assert!(r[3].earth_from_body.is_none());
        let q = r[2].earth_from_body.expect("row 3");
        assert!((q.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let again = parse_reference(reference_csv_string(&r).as_bytes()).expect("round trip");
        assert_eq!(again.len(), 4);
        assert!(again[2].earth_from_body.expect("q").angle_to(&q) < 1e-8);
        let gz = super::super::write::gzip(text);
        assert_eq!(parse_reference(&gz).expect("gzip").len(), 4);
        assert!(matches!(
            parse_reference(b"Time (s),W,X,Y\n1,2,3,4\n"),
            Err(ReferenceError::MissingColumn { column: "Z" })
        ));
        assert!(parse_reference(b"").is_err());
        assert!(parse_reference(&[0x1f, 0x8b, 0, 1]).is_err());
    }
}
