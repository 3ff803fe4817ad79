//! The MATLAB writer, in `magcal`'s convention. Numbers are the shortest decimal that reads back
//! to the same `f64`.

use super::{ExportFormat, units_label};
use crate::calibration::CalibrationReport;
use std::fmt::Write as _;

/// Shortest round-trip decimal of an `f64` for MATLAB (`NaN` if not finite).
fn mnum(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "NaN".to_owned()
    }
}

/// A MATLAB script defining `magcal`'s `A`, `b` and `expmfs` (`C = (D − b)·A` for row vectors,
/// so `A = soft_ironᵀ`).
pub(super) fn matlab(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    // C = (D − b)·A with row vectors: C_row = (m − h)ᵀ·A, so A = soft_ironᵀ.
    let a = c.soft_iron.transpose();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "% imulab magnetometer calibration in MATLAB magcal's convention (model {}):",
        c.model.as_str()
    );
    let _ = writeln!(s, "%   {}", ExportFormat::Matlab.ascii_equation());
    let _ = writeln!(s, "% b and expmfs in {units}; A dimensionless.");
    let _ = writeln!(
        s,
        "A = [{} {} {}; {} {} {}; {} {} {}];",
        mnum(a[(0, 0)]),
        mnum(a[(0, 1)]),
        mnum(a[(0, 2)]),
        mnum(a[(1, 0)]),
        mnum(a[(1, 1)]),
        mnum(a[(1, 2)]),
        mnum(a[(2, 0)]),
        mnum(a[(2, 1)]),
        mnum(a[(2, 2)])
    );
    let _ = writeln!(
        s,
        "b = [{} {} {}];",
        mnum(c.hard_iron.x),
        mnum(c.hard_iron.y),
        mnum(c.hard_iron.z)
    );
    let _ = writeln!(s, "expmfs = {};", mnum(c.field_strength));
    let _ = writeln!(s, "% calibrated = (raw - b) * A;");
    s
}
