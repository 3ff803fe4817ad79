//! The export formats: core's `imulab_core::calibration::export` (JSON, C header, the
//! `MotionCal` packet, x-io Fusion, MATLAB `magcal`, Magneto), each stating its own form of
//! `m_cal = soft_iron · (m_raw − hard_iron)`.

pub use imulab_core::calibration::export::{ExportFormat, export};
