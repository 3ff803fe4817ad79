//! The `MotionCal` writer: a report's values as the 68-byte packet's `f32`s (the packet's bytes
//! and CRC are [`crate::calibration::packet`]'s).

use super::{ExportError, ExportExtras, ExportFormat};
use crate::calibration::CalibrationReport;
use crate::calibration::packet::MotionCalPacket;
use nalgebra::Vector3;

/// The `MotionCal` packet of a report (floats rounded to `f32`).
///
/// # Errors
/// [`ExportError::NotRepresentable`] naming the first value (offsets, hard iron, field
/// strength, soft iron, in the packet's order) that is NaN, infinite or beyond `±f32::MAX`:
/// the packet would carry it as NaN or ±inf, which firmware takes as a calibration.
pub fn motioncal_packet(
    report: &CalibrationReport,
    extras: &ExportExtras,
) -> Result<MotionCalPacket, ExportError> {
    let c = &report.calibration;
    let max = f64::from(f32::MAX);
    let check = |field: &dyn Fn() -> String, value: f64| {
        if value.is_finite() && value.abs() <= max {
            Ok(())
        } else {
            Err(ExportError::NotRepresentable {
                format: ExportFormat::MotionCal.name(),
                field: field(),
                value,
            })
        }
    };
    for (name, v) in [
        ("accel_offset", &extras.accel_offset_m_s2),
        ("gyro_offset", &extras.gyro_offset_rad_s),
        ("hard_iron", &c.hard_iron),
    ] {
        for (i, x) in v.iter().enumerate() {
            check(&|| format!("{name}[{i}]"), *x)?;
        }
    }
    check(&|| "field_strength".to_owned(), c.field_strength)?;
    for i in 0..3 {
        for j in 0..3 {
            check(&|| format!("soft_iron[{i}][{j}]"), c.soft_iron[(i, j)])?;
        }
    }
    // f64 → f32 is the packet's precision (the values were checked to be within f32's range).
    let v = |v: &Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    Ok(MotionCalPacket {
        accel_offset_m_s2: v(&extras.accel_offset_m_s2),
        gyro_offset_rad_s: v(&extras.gyro_offset_rad_s),
        mag_hard_iron_ut: v(&c.hard_iron),
        field_strength_ut: c.field_strength as f32,
        soft_iron: std::array::from_fn(|i| std::array::from_fn(|j| c.soft_iron[(i, j)] as f32)),
    })
}
