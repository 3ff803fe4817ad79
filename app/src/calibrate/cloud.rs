//! The raw and the corrected point clouds, coloured by residual, with the fitted ellipsoid on
//! the raw cloud and the ideal sphere on the corrected one.

use imulab_core::calibration::MagCalibration;
use nalgebra::Vector3;

use super::numbers;
use super::state::{FitInput, MainFit, PointStatus};
use crate::convert::vec_to_glam;
use crate::render::{GuideSphere, Overlay, PointCloud};

/// The two clouds and their overlays, rebuilt only when the fit changes.
#[derive(Default)]
pub struct Clouds {
    /// The raw readings.
    pub raw: PointCloud,
    /// The calibrated readings `soft_iron · (m_raw − hard_iron)`.
    pub corrected: PointCloud,
    /// The fitted ellipsoid (raw space).
    pub raw_overlay: Overlay,
    /// The ideal sphere of radius `field_strength` (calibrated space).
    pub corrected_overlay: Overlay,
    /// Residual that maps to the top of the colour scale, readings' units.
    pub scale: f64,
}

/// Colour wireframes.
const ELLIPSOID_COLOR: egui::Color32 = egui::Color32::from_rgb(255, 210, 90);
const SPHERE_COLOR: egui::Color32 = egui::Color32::from_rgb(120, 230, 160);

impl Clouds {
    /// Rebuild from the input and a fit (`None`: raw points only, no scalars).
    pub fn rebuild(&mut self, input: &FitInput, fit: Option<&MainFit>, unit: &str) {
        let raw: Vec<glam::Vec3> = input.mag.iter().map(vec_to_glam).collect();
        // The views label centre, radius and |m| in the readings' own unit.
        self.raw.counts = !input.units_are_ut;
        self.corrected.counts = !input.units_are_ut;
        let generation = self.raw_overlay.generation.wrapping_add(1);
        let cal = fit.and_then(MainFit::calibration);
        let (Some(fit), Some(cal)) = (fit, cal) else {
            self.raw.set_points(raw);
            self.raw.scalar_legend = None;
            self.raw.guide = None;
            self.corrected.set_points(Vec::new());
            self.corrected.scalar_legend = None;
            self.corrected.guide = None;
            self.raw_overlay = Overlay {
                generation,
                ..Overlay::default()
            };
            self.corrected_overlay = self.raw_overlay.clone();
            return;
        };
        let scale = if fit.rms.is_finite() && fit.rms > 0.0 {
            3.0 * fit.rms
        } else {
            1.0
        };
        self.scale = scale;
        let scalars: Vec<f32> = fit
            .residuals
            .iter()
            .zip(&fit.status)
            .map(|(r, s)| {
                if *s != PointStatus::Used || !r.is_finite() {
                    -1.0
                } else {
                    (r.abs() / scale).min(1.0) as f32
                }
            })
            .collect();
        let corrected: Vec<glam::Vec3> = input
            .mag
            .iter()
            .map(|m| vec_to_glam(&cal.apply(m)))
            .collect();
        let legend = Some(("|r| 0".to_owned(), format!("≥ {scale:.2} {unit}")));
        self.raw.set_points_with_scalars(raw, scalars.clone());
        self.raw.scalar_legend.clone_from(&legend);
        self.corrected.set_points_with_scalars(corrected, scalars);
        self.corrected.scalar_legend = legend;
        // The reference spheres are the fit's, labelled as the numbers beside them say it.
        self.raw.guide = Some(raw_guide(cal, unit));
        self.corrected.guide = Some(GuideSphere {
            centre: glam::Vec3::ZERO,
            radius: cal.field_strength as f32,
            label: numbers::calibrated_field_text(cal, unit),
        });
        self.raw_overlay = ellipsoid_overlay(cal, generation);
        self.corrected_overlay = sphere_overlay(cal.field_strength, generation);
    }
}

/// The sphere `cal` puts raw readings on: at the hard iron, of the fitted field strength `B`
/// (the fitted ellipsoid's semi-axes multiply to `B³`: its soft iron of determinant 1 maps it
/// onto that sphere), labelled `"B = 48.66 µT"` as the Calibrate mode's numbers write it.
pub fn raw_guide(cal: &MagCalibration, unit: &str) -> GuideSphere {
    GuideSphere {
        centre: vec_to_glam(&cal.hard_iron),
        radius: cal.raw_field_strength as f32,
        label: numbers::field_text(cal, unit),
    }
}

/// The raw-space ellipsoid `{h + F·S⁻¹·u : |u| = 1}` of a calibration, where it puts the raw
/// readings of a field of its strength `F`, as (centre, axes); `None` if `S` is singular.
pub fn raw_ellipsoid(cal: &MagCalibration) -> Option<(glam::Vec3, glam::Mat3)> {
    let axes = cal.soft_iron.try_inverse()? * cal.field_strength;
    let a = |c: usize| vec_to_glam(&Vector3::new(axes[(0, c)], axes[(1, c)], axes[(2, c)]));
    let m = glam::Mat3::from_cols(a(0), a(1), a(2));
    let centre = vec_to_glam(&cal.hard_iron);
    (m.is_finite() && centre.is_finite()).then_some((centre, m))
}

/// The wireframe of a calibration's [`raw_ellipsoid`] (empty if there is none).
fn ellipsoid_overlay(cal: &MagCalibration, generation: u64) -> Overlay {
    let mut overlay = Overlay {
        generation,
        ..Overlay::default()
    };
    if let Some((centre, m)) = raw_ellipsoid(cal) {
        overlay.push_ellipsoid_wireframe(centre, m, ELLIPSOID_COLOR, 8);
        overlay.push_label(centre, "hard iron", ELLIPSOID_COLOR);
    }
    overlay
}

/// The ideal sphere of radius `field` at the origin.
fn sphere_overlay(field: f64, generation: u64) -> Overlay {
    let mut overlay = Overlay {
        generation,
        ..Overlay::default()
    };
    if field.is_finite() && field > 0.0 {
        let r = field as f32;
        overlay.push_ellipsoid_wireframe(
            glam::Vec3::ZERO,
            glam::Mat3::from_diagonal(glam::Vec3::splat(r)),
            SPHERE_COLOR,
            8,
        );
    }
    overlay
}

#[cfg(test)]
mod tests {
    use imulab_core::calibration::MagCalibration;
    use nalgebra::{Matrix3, Vector3};

    use super::raw_ellipsoid;

    /// The readings a calibration explains, `m = h + S⁻¹·b` for a field `b` of its strength
    /// in any direction, lie on its raw ellipsoid.
    #[test]
    fn the_raw_ellipsoid_holds_the_readings_the_calibration_explains() {
        let soft_iron = Matrix3::new(
            1.0523, 0.0397, -0.0297, 0.0397, 0.9433, 0.0498, -0.0297, 0.0498, 1.0127,
        );
        let cal = MagCalibration {
            hard_iron: Vector3::new(11.98, -8.02, 25.02),
            soft_iron,
            ..MagCalibration::identity(48.66)
        };
        let (centre, axes) = raw_ellipsoid(&cal).expect("an invertible soft iron");
        let to_unit = axes.inverse();
        let inverse = soft_iron.try_inverse().expect("invertible");
        for k in 0..64 {
            let (t, p) = (f64::from(k) * 0.7, f64::from(k) * 1.3);
            let b = 48.66 * Vector3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
            let m = cal.hard_iron + inverse * b;
            let m = glam::Vec3::new(m.x as f32, m.y as f32, m.z as f32);
            let u = to_unit * (m - centre);
            assert!((u.length() - 1.0).abs() < 1e-4, "|u| = {}", u.length());
        }
        let singular = MagCalibration {
            soft_iron: Matrix3::zeros(),
            ..cal
        };
        assert!(raw_ellipsoid(&singular).is_none());
    }
}
