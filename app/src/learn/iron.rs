//! The hard- and soft-iron tab (NXP's Sensor Fusion Library user guide, section 11, hard and soft
//! iron magnetic compensation): true field directions on a sphere, deformed by
//! a soft-iron matrix and shifted by a hard-iron offset into the ellipsoid the sensor sees, then
//! fitted live by core's NXP 10-element fit ([`fit_ten`]), true against recovered.
//!
//! Model: the sensor reads `m_raw = W·b + h + noise` for the true field `b` (`|b| = B`), with
//! `W = R·diag(s)·Rᵀ` symmetric positive definite (scale factors `s` along axes rotated by `R`)
//! and hard iron `h`. The calibration that undoes it is core's `m_cal = S·(m_raw − h)` with
//! `S ∝ W⁻¹`; the fit normalises `det S = 1`, so the true `S` is `W⁻¹·∛det W` and the field it
//! reports is `B·∛det W`.

use std::sync::Arc;

use eframe::glow;
use imulab_core::calibration::{MagCalibration, fit_ellipsoid, fit_ten};
use imulab_core::rotation::{matrix_from_quat, quat_from_ypr};
use imulab_core::sim::Prng;
use nalgebra::{Matrix3, Vector3};

use super::{
    KeyedOverlay, angle_input, comparison_grid, glam_vec3, hash_key, number_input, section,
    text_color, value_label, vec_text,
};
use crate::render::{PointCloud, PointCloudView};

/// Prefix of the recovered hard iron's readout (followed by `(x, y, z) µT`).
pub const RECOVERED_HARD_IRON_PREFIX: &str = "Recovered hard iron: ";
/// Labels of the hard-iron inputs (µT).
pub const HARD_IRON_LABELS: [&str; 3] = ["Hard iron x", "Hard iron y", "Hard iron z"];
/// Colour of the true ellipsoid.
const TRUE_COLOR: egui::Color32 = egui::Color32::from_rgb(90, 230, 120);
/// Colour of the fitted ellipsoid.
const FIT_COLOR: egui::Color32 = egui::Color32::from_rgb(255, 150, 60);

/// A vector with two decimals (compact, for the side-by-side table).
fn short_vec_text(v: [f64; 3]) -> String {
    format!("({:+.2}, {:+.2}, {:+.2})", v[0], v[1], v[2])
}

/// A matrix row with three decimals (compact, for the side-by-side table).
fn short_row_text(r: [f64; 3]) -> String {
    format!("[{:+.3} {:+.3} {:+.3}]", r[0], r[1], r[2])
}

/// The distortion and the simulated readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IronParams {
    /// Hard-iron offset, µT.
    pub hard_iron_ut: [f64; 3],
    /// Soft-iron scale factors along its principal axes (dimensionless, > 0).
    pub scales: [f64; 3],
    /// The principal axes' rotation as yaw, pitch, roll (intrinsic ZYX), radians.
    pub axes_ypr_rad: [f64; 3],
    /// True field strength `B`, µT.
    pub field_ut: f64,
    /// Gaussian noise per component, µT.
    pub noise_ut: f64,
    /// Number of readings.
    pub count: f64,
}

impl Default for IronParams {
    fn default() -> Self {
        Self {
            hard_iron_ut: [12.0, -8.0, 20.0],
            scales: [1.4, 0.85, 0.7],
            axes_ypr_rad: [30.0_f64, 15.0, 0.0].map(f64::to_radians),
            field_ut: 50.0,
            noise_ut: 0.3,
            count: 400.0,
        }
    }
}

impl IronParams {
    /// The soft-iron distortion `W = R·diag(s)·Rᵀ` (scale factors kept ≥ 0.05, so it stays
    /// positive definite).
    pub fn distortion(&self) -> Matrix3<f64> {
        let m = matrix_from_quat(&quat_from_ypr(
            self.axes_ypr_rad[0],
            self.axes_ypr_rad[1],
            self.axes_ypr_rad[2],
        ));
        let r = Matrix3::from_fn(|i, j| m[i][j]);
        let s = Matrix3::from_diagonal(&Vector3::from(self.scales.map(|x| x.max(0.05))));
        r * s * r.transpose()
    }

    /// The number of readings, at least 10 and at most 5000.
    pub fn point_count(&self) -> usize {
        if self.count.is_finite() {
            self.count.round().clamp(10.0, 5000.0) as usize
        } else {
            400
        }
    }

    /// The simulated raw readings: a Fibonacci sphere of true field directions, distorted,
    /// shifted and with seeded Gaussian noise.
    pub fn readings(&self) -> Vec<Vector3<f64>> {
        let n = self.point_count();
        let w = self.distortion();
        let h = Vector3::from(self.hard_iron_ut);
        let mut rng = Prng::new(0x001e_a211);
        let golden = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (s, c) = (golden * i as f64).sin_cos();
                let b = Vector3::new(r * c, r * s, z) * self.field_ut;
                let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * self.noise_ut;
                w * b + h + noise
            })
            .collect()
    }

    /// The true calibration in the fit's normalisation: `(S = W⁻¹·∛det W, B·∛det W)`.
    pub fn true_calibration(&self) -> (Matrix3<f64>, f64) {
        let w = self.distortion();
        let k = w.determinant().cbrt();
        let s = w.try_inverse().unwrap_or_else(Matrix3::identity) * k;
        (s, self.field_ut * k)
    }

    fn key(&self) -> u64 {
        let [h0, h1, h2] = self.hard_iron_ut;
        let [s0, s1, s2] = self.scales;
        let [a0, a1, a2] = self.axes_ypr_rad;
        hash_key(
            13,
            &[
                h0,
                h1,
                h2,
                s0,
                s1,
                s2,
                a0,
                a1,
                a2,
                self.field_ut,
                self.noise_ut,
                self.point_count() as f64,
            ],
        )
    }
}

/// The fit of the current readings.
struct Fitted {
    key: u64,
    fit: Result<MagCalibration, String>,
}

/// The parameters, the fit and the two clouds.
pub struct IronTab {
    /// What the sliders set.
    pub params: IronParams,
    fitted: Option<Fitted>,
    raw: PointCloud,
    calibrated: PointCloud,
    views: [PointCloudView; 2],
    overlays: [KeyedOverlay; 2],
}

impl IronTab {
    /// The default distortion (fitted on first show).
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self {
            params: IronParams::default(),
            fitted: None,
            raw: PointCloud::default(),
            calibrated: PointCloud::default(),
            views: [PointCloudView::new(gl.clone()), PointCloudView::new(gl)],
            overlays: [KeyedOverlay::default(), KeyedOverlay::default()],
        }
    }

    /// The fit of the current parameters (`None` until first shown).
    pub fn fit(&self) -> Option<&Result<MagCalibration, String>> {
        self.fitted.as_ref().map(|f| &f.fit)
    }

    /// Simulate and refit if the parameters changed since the last fit (only then: O(n)).
    fn refit_if_changed(&mut self) {
        let key = self.params.key();
        if self.fitted.as_ref().is_some_and(|f| f.key == key) {
            return;
        }
        let readings = self.params.readings();
        let fit = fit_ten(&readings)
            .or_else(|_| fit_ellipsoid(&readings))
            .map_err(|e| e.to_string());
        self.raw
            .set_points(readings.iter().map(glam_vec3).collect());
        match &fit {
            Ok(cal) => self
                .calibrated
                .set_points(readings.iter().map(|m| glam_vec3(&cal.apply(m))).collect()),
            Err(_) => self.calibrated.set_points(Vec::new()),
        }
        let (_, true_b) = self.params.true_calibration();
        let w = self.params.distortion();
        let h = Vector3::from(self.params.hard_iron_ut);
        let field = self.params.field_ut;
        let to_mat3 = |m: &Matrix3<f64>| {
            glam::Mat3::from_cols(
                glam_vec3(&m.column(0).into_owned()),
                glam_vec3(&m.column(1).into_owned()),
                glam_vec3(&m.column(2).into_owned()),
            )
        };
        let fit_ref = fit.as_ref().ok();
        self.overlays[0].update(key, |o| {
            o.push_ellipsoid_wireframe(glam_vec3(&h), to_mat3(&(w * field)), TRUE_COLOR, 8);
            o.push_arrow(glam::Vec3::ZERO, glam_vec3(&h), TRUE_COLOR);
            o.push_label(glam_vec3(&h) * 1.1, "h (true)", TRUE_COLOR);
            if let Some(cal) = fit_ref
                && let Some(inv) = cal.soft_iron.try_inverse()
            {
                o.push_ellipsoid_wireframe(
                    glam_vec3(&cal.hard_iron),
                    to_mat3(&(inv * cal.field_strength)),
                    FIT_COLOR,
                    8,
                );
            }
        });
        self.overlays[1].update(key, |o| {
            let b = fit_ref.map_or(true_b, |c| c.field_strength) as f32;
            o.push_ellipsoid_wireframe(
                glam::Vec3::ZERO,
                glam::Mat3::from_diagonal(glam::Vec3::splat(b)),
                TRUE_COLOR,
                8,
            );
        });
        self.fitted = Some(Fitted { key, fit });
    }

    /// The sliders and true against recovered.
    pub fn side_ui(&mut self, ui: &mut egui::Ui) {
        ui.weak(
            "Iron near the sensor shifts (hard iron h) and squeezes (soft iron) the sphere of \
             field directions into an ellipsoid (NXP's Sensor Fusion Library user guide, section \
             11, hard and soft iron magnetic compensation). Sensor reads m = W·b + h.",
        );
        let p = &mut self.params;
        section(ui, "Hard iron h (µT)");
        for (n, label) in HARD_IRON_LABELS.iter().enumerate() {
            number_input(ui, label, &mut p.hard_iron_ut[n], -60.0..=60.0, " µT");
        }
        section(ui, "Soft iron W = R·diag(s)·R^T");
        for (n, label) in ["Scale 1", "Scale 2", "Scale 3"].into_iter().enumerate() {
            let mut s = p.scales[n];
            if number_input(ui, label, &mut s, 0.3..=2.0, "") {
                p.scales[n] = s.max(0.05);
            }
        }
        for (n, label) in ["Axes yaw", "Axes pitch", "Axes roll"]
            .into_iter()
            .enumerate()
        {
            angle_input(ui, label, &mut p.axes_ypr_rad[n], -180.0..=180.0);
        }
        section(ui, "Readings");
        let mut field = p.field_ut;
        if number_input(ui, "Field B", &mut field, 10.0..=100.0, " µT") && field > 0.0 {
            p.field_ut = field;
        }
        let mut noise = p.noise_ut;
        if number_input(ui, "Noise σ", &mut noise, 0.0..=5.0, " µT") && noise >= 0.0 {
            p.noise_ut = noise;
        }
        number_input(ui, "Points", &mut p.count, 20.0..=2000.0, "");
        if ui.button("Reset distortion").clicked() {
            *p = IronParams::default();
        }

        self.refit_if_changed();
        let (true_s, true_b) = self.params.true_calibration();
        let h = self.params.hard_iron_ut;
        section(ui, "True vs recovered (NXP 10-element fit)");
        let Some(fitted) = &self.fitted else {
            return;
        };
        match &fitted.fit {
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("The fit failed: {e}"));
            }
            Ok(cal) => {
                value_label(
                    ui,
                    &format!(
                        "{RECOVERED_HARD_IRON_PREFIX}{} µT",
                        vec_text([cal.hard_iron.x, cal.hard_iron.y, cal.hard_iron.z])
                    ),
                );
                comparison_grid(
                    ui,
                    "learn_iron_grid",
                    ("true", TRUE_COLOR),
                    ("recovered", FIT_COLOR),
                    |ui| {
                        ui.label("h (µT)");
                        value_label(ui, &short_vec_text(h));
                        value_label(
                            ui,
                            &short_vec_text([cal.hard_iron.x, cal.hard_iron.y, cal.hard_iron.z]),
                        );
                        ui.end_row();
                        for r in 0..3 {
                            ui.label(if r == 0 { "S (det 1)" } else { "" });
                            let row = |m: &Matrix3<f64>| [m[(r, 0)], m[(r, 1)], m[(r, 2)]];
                            value_label(ui, &short_row_text(row(&true_s)));
                            value_label(ui, &short_row_text(row(&cal.soft_iron)));
                            ui.end_row();
                        }
                        ui.label("field (µT)");
                        value_label(ui, &format!("{true_b:.3}"));
                        value_label(ui, &format!("{:.3}", cal.field_strength));
                        ui.end_row();
                    },
                );
                let dh = (cal.hard_iron - Vector3::from(h)).norm();
                let ds = (cal.soft_iron - true_s).abs().max();
                ui.label(format!(
                    "|Δh| = {dh:.3} µT, max |ΔS| = {ds:.4}, fit error {:.3} % ({} readings)",
                    cal.fit_error_percent, cal.samples_used
                ));
                ui.weak(
                    "S = k·W^-1 undoes the squeeze; the fit fixes det S = 1, so its field is \
                     B·k with k = (det W)^(1/3). Calibrated readings m_cal = S·(m − h) lie on a sphere (right).",
                );
            }
        }
    }

    /// The raw cloud with the true and fitted ellipsoids, and the calibrated cloud.
    pub fn central_ui(&mut self, ui: &mut egui::Ui) {
        self.refit_if_changed();
        let clouds = [&self.raw, &self.calibrated];
        let (views, overlays) = (&mut self.views, &self.overlays);
        super::two_views(ui, |n, col| {
            if n == 0 {
                crate::panels::plain_label(
                    col,
                    egui::RichText::new("Raw readings m (what the sensor sees)").strong(),
                );
                col.horizontal(|ui| {
                    ui.colored_label(text_color(ui, TRUE_COLOR), "true ellipsoid");
                    ui.colored_label(text_color(ui, FIT_COLOR), "fitted ellipsoid");
                });
            } else {
                crate::panels::plain_label(
                    col,
                    egui::RichText::new("Calibrated m_cal = S·(m − h)").strong(),
                );
                col.colored_label(text_color(col, TRUE_COLOR), "sphere of the fitted field");
            }
            if let (Some(view), Some(cloud), Some(o)) =
                (views.get_mut(n), clouds.get(n), overlays.get(n))
            {
                view.ui_with_overlay(col, cloud, None, &o.overlay);
            }
        });
    }

    /// Free the views' GL resources.
    pub fn destroy(&mut self) {
        for v in &mut self.views {
            v.destroy();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without noise the true calibration maps every reading onto the sphere of radius
    /// `B·∛det W`, and `S` has determinant 1.
    #[test]
    fn true_calibration_undoes_the_distortion() {
        let p = IronParams {
            noise_ut: 0.0,
            ..IronParams::default()
        };
        let (s, b) = p.true_calibration();
        assert!((s.determinant() - 1.0).abs() < 1e-12);
        let h = Vector3::from(p.hard_iron_ut);
        for m in p.readings() {
            assert!(((s * (m - h)).norm() - b).abs() < 1e-9);
        }
    }

    /// The NXP 10-element fit recovers it to rounding without noise.
    #[test]
    fn the_fit_recovers_the_truth_without_noise() {
        let p = IronParams {
            noise_ut: 0.0,
            ..IronParams::default()
        };
        let fit = fit_ten(&p.readings()).expect("fit");
        let (s, b) = p.true_calibration();
        assert!((fit.hard_iron - Vector3::from(p.hard_iron_ut)).norm() < 1e-6);
        assert!((fit.soft_iron - s).abs().max() < 1e-6);
        assert!((fit.field_strength - b).abs() < 1e-6);
    }

    #[test]
    fn silly_counts_are_clamped() {
        for (count, expected) in [(f64::NAN, 400), (1e12, 5000), (-3.0, 10), (123.4, 123)] {
            let p = IronParams {
                count,
                ..IronParams::default()
            };
            assert_eq!(p.point_count(), expected);
        }
    }
}
