//! Recording live samples to the x-io CSV layout (core's writer), with the calibration in
//! force noted in a `#` comment line before the header. Core's parser skips text before the
//! header (with a warning), so the file replays through the normal loader.

use imulab_core::calibration::MagCalibration;
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};

/// Most samples one recording keeps (≈ 17 minutes at 1 kHz, ≈ 100 MB); recording stops there
/// and says so.
pub const MAX_RECORDED_SAMPLES: usize = 1_000_000;

/// A running recording (bounded by [`MAX_RECORDED_SAMPLES`]).
#[derive(Debug, Default)]
pub struct Recorder {
    samples: Vec<ImuSample>,
    full: bool,
}

impl Recorder {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add samples; returns `false` once the recording is full (the rest are not kept).
    pub fn extend<'a>(&mut self, samples: impl IntoIterator<Item = &'a ImuSample>) -> bool {
        for s in samples {
            if self.samples.len() >= MAX_RECORDED_SAMPLES {
                self.full = true;
                return false;
            }
            self.samples.push(*s);
        }
        true
    }

    /// Samples recorded.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether nothing is recorded yet.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Whether the cap was reached.
    pub fn is_full(&self) -> bool {
        self.full
    }

    /// The samples.
    pub fn samples(&self) -> &[ImuSample] {
        &self.samples
    }

    /// The file's bytes (see [`recording_bytes`]).
    pub fn to_bytes(&self, source: &str, calibration: Option<&MagCalibration>) -> Vec<u8> {
        recording_bytes(&self.samples, source, calibration)
    }
}

/// The x-io CSV text of `samples` (shortest round-trip decimals), preceded by one comment line
/// naming the source and the magnetometer calibration in force (the file's magnetometer
/// columns stay raw: `m_cal = soft_iron · (m_raw − hard_iron)`, µT).
pub fn recording_bytes(
    samples: &[ImuSample],
    source: &str,
    calibration: Option<&MagCalibration>,
) -> Vec<u8> {
    let mut out = String::from("# imulab live recording from ");
    // No delimiters, colons or line ends from the source name: the note never looks like a
    // header or a `Raw:` line.
    out.extend(source.chars().map(|c| {
        if matches!(c, ',' | ';' | ':' | '\t' | '\n' | '\r') {
            ' '
        } else {
            c
        }
    }));
    out.push_str(". Magnetometer columns are raw. ");
    out.push_str(&calibration_note(calibration));
    out.push('\n');
    out.push_str(&xio_csv_string(samples, &CsvWriteOptions::default()));
    out.into_bytes()
}

/// The calibration in force as one line of text without commas or semicolons.
pub fn calibration_note(calibration: Option<&MagCalibration>) -> String {
    match calibration {
        None => "Calibration in force: none.".to_owned(),
        Some(c) => {
            let h = c.hard_iron;
            let s = c.soft_iron;
            format!(
                "Calibration in force (m_cal = soft_iron (m_raw - hard_iron)): model {} \
                 hard_iron_ut [{:.4} {:.4} {:.4}] soft_iron [[{:.6} {:.6} {:.6}] [{:.6} {:.6} \
                 {:.6}] [{:.6} {:.6} {:.6}]] fit_error_percent {:.3}.",
                c.model.as_str(),
                h.x,
                h.y,
                h.z,
                s[(0, 0)],
                s[(0, 1)],
                s[(0, 2)],
                s[(1, 0)],
                s[(1, 1)],
                s[(1, 2)],
                s[(2, 0)],
                s[(2, 1)],
                s[(2, 2)],
                c.fit_error_percent
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imulab_core::formats::{FormatKind, ParseOptions, parse_bytes};

    #[test]
    fn recording_parses_back_to_the_same_samples() {
        let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
            duration_secs: 3.0,
            hard_iron_ut: nalgebra::Vector3::new(10.0, -5.0, 3.0),
            ..imulab_core::sim::SimConfig::default()
        })
        .expect("sim");
        let mut rec = Recorder::new();
        assert!(rec.extend(&out.samples));
        let cal = MagCalibration::identity(49.0);
        let bytes = rec.to_bytes("Simulated device (100 Hz, MotionCal Raw:)", Some(&cal));
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("# imulab live recording"), "{text:.200}");
        assert!(
            text.lines()
                .next()
                .is_some_and(|l| l.contains("hard_iron_ut"))
        );
        let back = parse_bytes(&bytes, &ParseOptions::default()).expect("parse");
        assert_eq!(back.format, FormatKind::XioCsv);
        assert_eq!(back.samples.len(), out.samples.len());
        for (a, b) in back.samples.iter().zip(&out.samples) {
            assert!((a.time_secs - b.time_secs).abs() < 1e-12);
            let close = |x: Option<nalgebra::Vector3<f64>>, y: Option<nalgebra::Vector3<f64>>| {
                let (x, y) = (x.expect("x"), y.expect("y"));
                (x - y).norm() <= 1e-12 * (1.0 + y.norm())
            };
            assert!(close(a.gyro_rad_per_s, b.gyro_rad_per_s));
            assert!(close(a.accel_m_per_s2, b.accel_m_per_s2));
            assert!(close(a.mag_ut, b.mag_ut));
        }
    }
}
