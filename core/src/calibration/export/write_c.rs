//! The C writers: imulab's own header and x-io Fusion's initialisers. Both store `float`, so
//! every number is the shortest decimal that reads back to the same `f32`.

use super::{ExportFormat, units_label};
use crate::calibration::CalibrationReport;
use std::fmt::Write as _;

/// A C `float` literal: shortest round-trip decimal of the `f32`, always with `.` or an exponent.
fn cnum(x: f64) -> String {
    // The C arrays are `float`.
    let f = x as f32;
    if f.is_finite() {
        format!("{f:?}f")
    } else {
        "0.0f /* not finite */".to_owned()
    }
}

/// The C header: `static const float` arrays of the hard iron, the soft iron (row-major) and the
/// field strength, with the model's equation in a comment.
pub(super) fn c_header(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* imulab magnetometer calibration (model {}).",
        c.model.as_str()
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(s, " *   {}", ExportFormat::CHeader.ascii_equation());
    let _ = writeln!(
        s,
        " *   m_cal[i] = sum_j imulab_mag_soft_iron[i][j] * (m_raw[j] - imulab_mag_hard_iron[j])"
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " * hard iron and field strength in {units}; soft iron dimensionless (row-major)."
    );
    let _ = writeln!(
        s,
        " * NXP fit error {:.3} %, {} readings used.",
        c.fit_error_percent, c.samples_used
    );
    let _ = writeln!(s, " */");
    let _ = writeln!(s, "#ifndef IMULAB_MAG_CAL_H\n#define IMULAB_MAG_CAL_H\n");
    let _ = writeln!(s, "/* Hard-iron offset, {units}. */");
    let _ = writeln!(
        s,
        "static const float imulab_mag_hard_iron[3] = {{ {}, {}, {} }};\n",
        cnum(c.hard_iron.x),
        cnum(c.hard_iron.y),
        cnum(c.hard_iron.z)
    );
    let _ = writeln!(s, "/* Soft-iron matrix, row-major, dimensionless. */");
    let _ = writeln!(s, "static const float imulab_mag_soft_iron[3][3] = {{");
    for i in 0..3 {
        let _ = writeln!(
            s,
            "    {{ {}, {}, {} }},",
            cnum(c.soft_iron[(i, 0)]),
            cnum(c.soft_iron[(i, 1)]),
            cnum(c.soft_iron[(i, 2)])
        );
    }
    let _ = writeln!(s, "}};\n");
    let _ = writeln!(s, "/* Field strength |m_cal|, {units}. */");
    let _ = writeln!(
        s,
        "static const float imulab_mag_field_strength = {};\n",
        cnum(c.field_strength)
    );
    let _ = writeln!(s, "#endif /* IMULAB_MAG_CAL_H */");
    s
}

/// x-io Fusion's `FusionMatrix softIronMatrix` and `FusionVector hardIronOffset` initialisers
/// (`FusionCalibrationMagnetic` computes `softIronMatrix · (uncalibrated − hardIronOffset)`).
pub(super) fn fusion(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let m = &c.soft_iron;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* imulab magnetometer calibration for x-io Fusion (model {}).",
        c.model.as_str()
    );
    let _ = writeln!(s, " *   {}", ExportFormat::Fusion.ascii_equation());
    let _ = writeln!(
        s,
        " *   magnetometer = FusionCalibrationMagnetic(magnetometer, softIronMatrix, hardIronOffset);"
    );
    let _ = writeln!(
        s,
        " * hardIronOffset in {units}; softIronMatrix row by row, dimensionless."
    );
    let _ = writeln!(s, " * field strength: {} {units}", cnum(c.field_strength));
    let _ = writeln!(s, " */");
    let _ = writeln!(
        s,
        "const FusionMatrix softIronMatrix = {{{}, {}, {}, {}, {}, {}, {}, {}, {}}};",
        cnum(m[(0, 0)]),
        cnum(m[(0, 1)]),
        cnum(m[(0, 2)]),
        cnum(m[(1, 0)]),
        cnum(m[(1, 1)]),
        cnum(m[(1, 2)]),
        cnum(m[(2, 0)]),
        cnum(m[(2, 1)]),
        cnum(m[(2, 2)])
    );
    let _ = writeln!(
        s,
        "const FusionVector hardIronOffset = {{{}, {}, {}}};",
        cnum(c.hard_iron.x),
        cnum(c.hard_iron.y),
        cnum(c.hard_iron.z)
    );
    s
}
