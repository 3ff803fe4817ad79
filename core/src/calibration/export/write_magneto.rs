//! The Magneto writer: Magneto's own layout and precision (4 decimals for `B` and `Hm`, 6 for
//! `Ainv`), which [`super::import`] reads as it reads Magneto's output.

use super::{ExportFormat, units_label};
use crate::calibration::CalibrationReport;
use std::fmt::Write as _;

/// Magneto's `Combined bias vector B` and `Correction matrix Ainv` (`Hcalc = Ainv·(H − B)`).
pub(super) fn magneto(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let h = &c.hard_iron;
    let m = &c.soft_iron;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "imulab magnetometer calibration in Magneto's layout (model {}, units {units})\n",
        c.model.as_str()
    );
    let _ = writeln!(s, "Combined bias vector B:");
    let _ = writeln!(s, " {:10.4} {:10.4} {:10.4}\n", h.x, h.y, h.z);
    let _ = writeln!(
        s,
        "Correction matrix Ainv, using Hm= {:10.4}:",
        c.field_strength
    );
    for i in 0..3 {
        let _ = writeln!(
            s,
            " {:11.6} {:11.6} {:11.6}",
            m[(i, 0)],
            m[(i, 1)],
            m[(i, 2)]
        );
    }
    let _ = writeln!(s, "\nWhere {}", ExportFormat::Magneto.ascii_equation());
    s
}
