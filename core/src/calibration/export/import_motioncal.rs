//! Reading a `MotionCal` packet back: the packet's CRC and layout are checked by
//! [`crate::calibration::packet`]; here its values are refused if any is not finite.

use super::{ExportError, ExportFormat, ImportedCalibration, malformed};
use crate::calibration::packet::decode_motioncal_packet;
use nalgebra::{Matrix3, Vector3};

/// The calibration a `MotionCal` packet carries (its accelerometer and gyroscope offsets are
/// not part of an [`ImportedCalibration`]).
pub(super) fn motioncal(bytes: &[u8]) -> Result<ImportedCalibration, ExportError> {
    let p = decode_motioncal_packet(bytes)?;
    // A packet may carry any bits (an f64 calibration beyond f32's range is written as
    // infinity): refused here as the text formats refuse non-finite numbers.
    let values = p.cal1_values().into_iter().chain(p.cal2_values());
    if let Some(bad) = values.into_iter().find(|x| !x.is_finite()) {
        return Err(malformed(
            ExportFormat::MotionCal,
            format!("the packet holds a non-finite value ({bad})"),
        ));
    }
    let v = |a: [f32; 3]| Vector3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    Ok(ImportedCalibration {
        hard_iron: v(p.mag_hard_iron_ut),
        soft_iron: Matrix3::from_fn(|i, j| f64::from(p.soft_iron[i][j])),
        field_strength: Some(f64::from(p.field_strength_ut)),
        model: None,
        units: None,
    })
}
