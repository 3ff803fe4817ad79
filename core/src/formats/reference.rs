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

/// The reference at each of `times_secs` (the recording's sample times, same clock): a row
/// whose time matches (within 1 ns) is taken as it is, a time between two rows is slerped
/// between them when both have an orientation and they are at most `max_gap_secs` apart (the
/// movement flag then needs both), anything else (before the first row, after the last, in a
/// gap) has no reference. Rows with a non-finite time are ignored; rows out of time order are
/// sorted first. When no row has a finite time, row `k` is taken for sample `k` (the layout of
/// BROAD's truth: one row per IMU sample). Output: one sample per time, `time_secs` set to it.
pub fn align_reference(
    reference: &[ReferenceSample],
    times_secs: &[f64],
    max_gap_secs: f64,
) -> Vec<ReferenceSample> {
    let none = |t: f64| ReferenceSample {
        time_secs: t,
        earth_from_body: None,
        movement: false,
    };
    let mut rows: Vec<&ReferenceSample> = reference
        .iter()
        .filter(|r| r.time_secs.is_finite())
        .collect();
    if rows.is_empty() {
        return times_secs
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                reference
                    .get(k)
                    .map_or_else(|| none(t), |r| ReferenceSample { time_secs: t, ..*r })
            })
            .collect();
    }
    if rows.array_windows().any(|[a, b]| b.time_secs < a.time_secs) {
        rows.sort_by(|a, b| a.time_secs.total_cmp(&b.time_secs));
    }
    times_secs
        .iter()
        .map(|&t| {
            if !t.is_finite() {
                return none(t);
            }
            let after = rows.partition_point(|r| r.time_secs <= t);
            let tolerance = 1e-9 * t.abs().max(1.0);
            let before = after.checked_sub(1).and_then(|i| rows.get(i));
            let next = rows.get(after);
            // An exact match (either side, within the tolerance).
            for r in [before, next].into_iter().flatten() {
                if (r.time_secs - t).abs() <= tolerance {
                    return ReferenceSample {
                        time_secs: t,
                        ..**r
                    };
                }
            }
            let (Some(a), Some(b)) = (before, next) else {
                return none(t);
            };
            let span = b.time_secs - a.time_secs;
            let (Some(qa), Some(qb)) = (a.earth_from_body, b.earth_from_body) else {
                return none(t);
            };
            // `!(span <= max)` also refuses a NaN `max_gap_secs`.
            if !(span > 0.0 && span <= max_gap_secs) {
                return none(t);
            }
            let frac = ((t - a.time_secs) / span).clamp(0.0, 1.0);
            // The shorter way round (q and −q are the same rotation); equal rotations have no
            // slerp axis: either end will do.
            let qb = if qa.coords.dot(&qb.coords) < 0.0 {
                UnitQuaternion::new_unchecked(-qb.into_inner())
            } else {
                qb
            };
            let q = qa.try_slerp(&qb, frac, 1e-12).unwrap_or(qa);
            ReferenceSample {
                time_secs: t,
                earth_from_body: Some(q),
                movement: a.movement && b.movement,
            }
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
    fn aligned_samples_carry_the_recording_times() {
        let q = UnitQuaternion::identity();
        let row = |t| ReferenceSample {
            time_secs: t,
            earth_from_body: Some(q),
            movement: true,
        };
        // A row within the 1 ns match tolerance is taken, at the sample's own time.
        let t = 1.0 + 5e-10;
        let got = align_reference(&[row(0.0), row(1.0)], &[t], 0.1);
        let [s] = got.as_slice() else {
            panic!("{got:?}")
        };
        assert_eq!(s.time_secs.to_bits(), t.to_bits());
        assert!(s.earth_from_body == Some(q) && s.movement);
        // Rows without times: row k for sample k, at the sample's time.
        let got = align_reference(&[row(f64::NAN), row(f64::NAN)], &[0.5, 0.75], 0.1);
        let times: Vec<f64> = got.iter().map(|s| s.time_secs).collect();
        assert_eq!(times, [0.5, 0.75]);
    }

    #[test]
    fn truth_rows_from_the_movement_start_on_are_in_the_movement_phase() {
        let q = UnitQuaternion::identity();
        let r = reference_from_truth(&[0.0, 1.0, 2.0, 3.0], &[q; 4], 2.0);
        let movement: Vec<bool> = r.iter().map(|s| s.movement).collect();
        assert_eq!(movement, [false, false, true, true]);
        assert!(r.iter().all(|s| s.earth_from_body == Some(q)));
        let times: Vec<f64> = r.iter().map(|s| s.time_secs).collect();
        assert_eq!(times, [0.0, 1.0, 2.0, 3.0]);
    }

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

    #[test]
    fn aligns_by_time_with_slerp_and_by_row_without_times() {
        use nalgebra::Vector3;
        let quarter =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let row = |t: f64, q: Option<UnitQuaternion<f64>>, movement: bool| ReferenceSample {
            time_secs: t,
            earth_from_body: q,
            movement,
        };
        // A quarter turn about z in 1 s, a gap at 2 s, a row at 3 s; stored as −q (same rotation).
        let neg = UnitQuaternion::new_unchecked(-quarter.into_inner());
        let reference = [
            row(0.0, Some(UnitQuaternion::identity()), true),
            row(1.0, Some(neg), true),
            row(2.0, None, true),
            row(3.0, Some(quarter), false),
        ];
        let times = [-0.5, 0.0, 0.25, 1.0, 1.5, 2.5, 2.9, 3.0, 4.0, f64::NAN];
        let a = align_reference(&reference, &times, 1.5);
        assert_eq!(a.len(), times.len());
        assert!(a[0].earth_from_body.is_none() && !a[0].movement);
        assert!(a[1].earth_from_body.expect("t=0").angle() < 1e-12);
        // A quarter of the quarter turn, about z, the short way round.
        let q = a[2].earth_from_body.expect("t=0.25");
        let expected =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_8);
        assert!(q.angle_to(&expected) < 1e-12, "{q:?}");
        assert!(a[2].movement);
        assert!(a[3].earth_from_body.expect("t=1").angle_to(&quarter) < 1e-12);
        // Next to the gap row: no reference.
        assert!(a[4].earth_from_body.is_none() && a[5].earth_from_body.is_none());
        assert!(a[6].earth_from_body.is_none());
        let last = a[7];
        assert!(last.earth_from_body.is_some() && !last.movement);
        assert!(a[8].earth_from_body.is_none() && a[9].earth_from_body.is_none());
        assert!((a[2].time_secs - 0.25).abs() < 1e-15);
        // Rows 1 s apart with a 0.5 s limit: only exact matches.
        let strict = align_reference(&reference, &[0.25, 1.0], 0.5);
        assert!(strict[0].earth_from_body.is_none() && strict[1].earth_from_body.is_some());
        // No times in the file: row k for sample k.
        let untimed: Vec<_> = reference
            .iter()
            .map(|r| row(f64::NAN, r.earth_from_body, r.movement))
            .collect();
        let b = align_reference(&untimed, &[10.0, 11.0, 12.0, 13.0, 14.0], 0.1);
        assert!(b[1].earth_from_body.expect("row 1").angle_to(&quarter) < 1e-12);
        assert!((b[1].time_secs - 11.0).abs() < 1e-15);
        assert!(b[2].earth_from_body.is_none() && b[4].earth_from_body.is_none());
        // Out of order: sorted first.
        let shuffled = [reference[1], reference[0]];
        let c = align_reference(&shuffled, &[0.5], 1.5);
        assert!(
            (c[0].earth_from_body.expect("t=0.5").angle() - std::f64::consts::FRAC_PI_4).abs()
                < 1e-12
        );
    }
}
