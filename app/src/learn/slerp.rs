//! The interpolation tab: slerp between two orientations against naive Euler-angle
//! interpolation (each of yaw, pitch, roll linear in `t`), animated, side by side. Slerp turns
//! at a constant rate along the shortest arc; the Euler path is longer and its rate varies.
//! Both from core ([`slerp`], [`lerp_euler`]); the path lengths and rates are sampled.

use std::sync::Arc;

use eframe::glow;
use imulab_core::rotation::{
    EulerKind, EulerSequence, angular_distance_rad, canonical, lerp_euler, quat_from_euler,
    quat_to_wxyz, slerp,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::{
    KeyedOverlay, angle_input, comparison_grid, glam_quat, glam_vec3, hash_key, paired_device_view,
    quat_text, section, text_color, value_label,
};
use crate::render::DeviceView;

/// Label of the play/pause button while paused.
pub const PLAY_LABEL: &str = "Animate";
/// Label of the play/pause button while playing.
pub const PAUSE_LABEL: &str = "Stop";
/// Accessible label of the `t` input.
pub const T_LABEL: &str = "t";
/// Samples of each path for its length and rates.
const PATH_SAMPLES: usize = 96;
/// Seconds for one sweep `t = 0 → 1` when playing.
const SWEEP_SECS: f64 = 4.0;
/// Radius of the traced nose (body x) path: inside the floor, which is 0.8 below the centre.
const NOSE_RADIUS: f64 = 0.78;
/// Colour of the slerp path.
const SLERP_COLOR: egui::Color32 = egui::Color32::from_rgb(90, 230, 120);
/// Colour of the Euler path.
const EULER_COLOR: egui::Color32 = egui::Color32::from_rgb(255, 150, 60);

/// Sampled properties of both paths (recomputed when the end points change).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathStats {
    /// Rotation angle between the end points (slerp's path length), radians.
    pub direct_rad: f64,
    /// Slerp path length, radians (sampled).
    pub slerp_length_rad: f64,
    /// Euler path length, radians (sampled).
    pub euler_length_rad: f64,
    /// Slowest and fastest slerp rate, radians per unit `t`.
    pub slerp_rate_range: (f64, f64),
    /// Slowest and fastest Euler rate, radians per unit `t`.
    pub euler_rate_range: (f64, f64),
}

/// Path length and rate range of `f(t)`, sampled at [`PATH_SAMPLES`] steps.
fn sample_path(f: impl Fn(f64) -> UnitQuaternion<f64>) -> (f64, (f64, f64)) {
    let dt = 1.0 / PATH_SAMPLES as f64;
    let mut prev = f(0.0);
    let (mut length, mut lo, mut hi) = (0.0, f64::INFINITY, 0.0_f64);
    for k in 1..=PATH_SAMPLES {
        let q = f(k as f64 * dt);
        let step = angular_distance_rad(&prev, &q);
        length += step;
        lo = lo.min(step / dt);
        hi = hi.max(step / dt);
        prev = q;
    }
    (length, (lo, hi))
}

/// The two end orientations (yaw, pitch, roll: intrinsic ZYX), `t` and the views.
pub struct SlerpTab {
    /// Start, `[yaw, pitch, roll]` radians.
    pub start_rad: [f64; 3],
    /// End, `[yaw, pitch, roll]` radians.
    pub end_rad: [f64; 3],
    /// Interpolation parameter in `[0, 1]`.
    pub t: f64,
    /// Animating.
    pub playing: bool,
    stats: Option<(u64, PathStats)>,
    views: [DeviceView; 2],
    overlay: KeyedOverlay,
}

const SEQUENCE: EulerSequence = EulerSequence::ZYX;
const KIND: EulerKind = EulerKind::Intrinsic;

impl SlerpTab {
    /// A large turn, where the two methods differ visibly.
    pub fn new(gl: Option<Arc<glow::Context>>) -> Self {
        Self {
            start_rad: [-60.0_f64, 10.0, 0.0].map(f64::to_radians),
            end_rad: [150.0_f64, -50.0, 160.0].map(f64::to_radians),
            t: 0.35,
            playing: false,
            stats: None,
            views: [paired_device_view(gl.clone()), paired_device_view(gl)],
            overlay: KeyedOverlay::default(),
        }
    }

    fn ends(&self) -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
        (
            quat_from_euler(SEQUENCE, KIND, self.start_rad),
            quat_from_euler(SEQUENCE, KIND, self.end_rad),
        )
    }

    fn slerp_at(&self, t: f64) -> UnitQuaternion<f64> {
        let (a, b) = self.ends();
        slerp(&a, &b, t)
    }

    fn euler_at(&self, t: f64) -> UnitQuaternion<f64> {
        lerp_euler(SEQUENCE, KIND, self.start_rad, self.end_rad, t)
    }

    fn key_values(&self) -> [f64; 6] {
        let (s, e) = (self.start_rad, self.end_rad);
        [s[0], s[1], s[2], e[0], e[1], e[2]]
    }

    /// The path statistics, recomputed only when the end points changed.
    pub fn stats(&mut self) -> PathStats {
        let key = hash_key(3, &self.key_values());
        if let Some((k, s)) = self.stats
            && k == key
        {
            return s;
        }
        let (a, b) = self.ends();
        let (slerp_length_rad, slerp_rate_range) = sample_path(|t| slerp(&a, &b, t));
        let (euler_length_rad, euler_rate_range) = sample_path(|t| self.euler_at(t));
        let s = PathStats {
            direct_rad: angular_distance_rad(&a, &b),
            slerp_length_rad,
            euler_length_rad,
            slerp_rate_range,
            euler_rate_range,
        };
        self.stats = Some((key, s));
        s
    }

    /// Advance the animation by this frame's time.
    fn animate(&mut self, ui: &egui::Ui) {
        if self.playing {
            let dt = f64::from(ui.input(|i| i.stable_dt).min(0.1));
            self.t += dt / SWEEP_SECS;
            if self.t > 1.0 {
                self.t = 0.0;
            }
            ui.ctx().request_repaint();
        }
    }

    /// The end points, `t`, play, and the comparison.
    pub fn side_ui(&mut self, ui: &mut egui::Ui) {
        ui.weak("Ends as yaw, pitch, roll (intrinsic ZYX: earth_from_body = R_z·R_y·R_x).");
        for (name, angles) in [("Start", &mut self.start_rad), ("End", &mut self.end_rad)] {
            section(ui, name);
            ui.push_id(name, |ui| {
                for (n, part) in ["yaw", "pitch", "roll"].into_iter().enumerate() {
                    let mut a = angles[n];
                    if angle_input(ui, &format!("{name} {part}"), &mut a, -180.0..=180.0) {
                        angles[n] = a;
                    }
                }
            });
        }
        section(ui, "Animation");
        ui.horizontal(|ui| {
            let label = if self.playing {
                PAUSE_LABEL
            } else {
                PLAY_LABEL
            };
            if ui.button(label).clicked() {
                self.playing = !self.playing;
            }
            let label_id = ui.label(T_LABEL).id;
            let mut t = self.t;
            if ui
                .add(
                    egui::Slider::new(&mut t, 0.0..=1.0)
                        .fixed_decimals(3)
                        .clamping(egui::SliderClamping::Never),
                )
                .labelled_by(label_id)
                .changed()
                && t.is_finite()
            {
                self.t = t.clamp(0.0, 1.0);
                self.playing = false;
            }
        });
        self.animate(ui);

        let s = self.stats();
        let (a, _) = self.ends();
        let t = self.t;
        let (qs, qe) = (self.slerp_at(t), self.euler_at(t));
        let h = 1e-3;
        let rate = |f: &dyn Fn(f64) -> UnitQuaternion<f64>| {
            let (t0, t1) = ((t - h).max(0.0), (t + h).min(1.0));
            angular_distance_rad(&f(t0), &f(t1)) / (t1 - t0)
        };
        let slerp_rate = rate(&|x| self.slerp_at(x));
        let euler_rate = rate(&|x| self.euler_at(x));
        section(ui, "At t");
        comparison_grid(
            ui,
            "learn_slerp_now",
            ("slerp", SLERP_COLOR),
            ("Euler lerp", EULER_COLOR),
            |ui| {
                ui.label("turned from start");
                value_label(
                    ui,
                    &format!("{:.1}°", angular_distance_rad(&a, &qs).to_degrees()),
                );
                value_label(
                    ui,
                    &format!("{:.1}°", angular_distance_rad(&a, &qe).to_degrees()),
                );
                ui.end_row();
                ui.label("rate now");
                value_label(ui, &format!("{:.1}°/t", slerp_rate.to_degrees()));
                value_label(ui, &format!("{:.1}°/t", euler_rate.to_degrees()));
                ui.end_row();
            },
        );
        egui::Grid::new("learn_slerp_quats")
            .num_columns(2)
            .spacing([10.0, 4.0])
            .show(ui, |ui| {
                ui.colored_label(text_color(ui, SLERP_COLOR), "q slerp");
                value_label(ui, &quat_text(quat_to_wxyz(&canonical(&qs))));
                ui.end_row();
                ui.colored_label(text_color(ui, EULER_COLOR), "q Euler");
                value_label(ui, &quat_text(quat_to_wxyz(&canonical(&qe))));
                ui.end_row();
            });
        ui.weak(format!(
            "The two are {:.1}° apart at this t.",
            angular_distance_rad(&qs, &qe).to_degrees()
        ));
        section(ui, "Whole path (t from 0 to 1)");
        comparison_grid(
            ui,
            "learn_slerp_path",
            ("slerp", SLERP_COLOR),
            ("Euler lerp", EULER_COLOR),
            |ui| {
                ui.label("path length");
                value_label(ui, &format!("{:.1}°", s.slerp_length_rad.to_degrees()));
                value_label(ui, &format!("{:.1}°", s.euler_length_rad.to_degrees()));
                ui.end_row();
                ui.label("rate, min … max");
                for (lo, hi) in [s.slerp_rate_range, s.euler_rate_range] {
                    value_label(
                        ui,
                        &format!("{:.1} … {:.1}°/t", lo.to_degrees(), hi.to_degrees()),
                    );
                }
                ui.end_row();
            },
        );
        ui.weak(format!(
            "The shortest rotation between the ends is {:.1}°. Slerp follows it at a constant \
             rate; the Euler path is {:.1}° longer and speeds up and slows down.",
            s.direct_rad.to_degrees(),
            (s.euler_length_rad - s.slerp_length_rad).to_degrees()
        ));
    }

    /// The two views side by side, with the paths of the nose (body x axis) of both methods.
    pub fn central_ui(&mut self, ui: &mut egui::Ui) {
        let key = hash_key(7, &self.key_values());
        let (a, b) = self.ends();
        let (start, end) = (self.start_rad, self.end_rad);
        self.overlay.update(key, |o| {
            let nose = |q: UnitQuaternion<f64>| glam_vec3(&(q * Vector3::x() * NOSE_RADIUS));
            let n = 64;
            let at = |k: usize| k as f64 / n as f64;
            for (f, color) in [
                (
                    &(|t: f64| slerp(&a, &b, t)) as &dyn Fn(f64) -> UnitQuaternion<f64>,
                    SLERP_COLOR,
                ),
                (
                    &|t: f64| lerp_euler(SEQUENCE, KIND, start, end, t),
                    EULER_COLOR,
                ),
            ] {
                for k in 0..n {
                    o.push_line(nose(f(at(k))), nose(f(at(k + 1))), color);
                }
            }
            o.push_label(nose(a) * 1.08, "start", egui::Color32::WHITE);
            o.push_label(nose(b) * 1.08, "end", egui::Color32::WHITE);
        });
        let t = self.t;
        let qs = [self.slerp_at(t), self.euler_at(t)];
        // Where each method's nose is now: labels only (drawn every frame, no line upload), so
        // the animation changes no geometry.
        let overlay = &mut self.overlay.overlay;
        overlay.labels.truncate(2);
        for (q, (name, color)) in qs
            .iter()
            .zip([("slerp", SLERP_COLOR), ("Euler", EULER_COLOR)])
        {
            overlay.push_label(glam_vec3(&(q * Vector3::x() * NOSE_RADIUS)), name, color);
        }
        let overlay = &self.overlay.overlay;
        let views = &mut self.views;
        super::two_views(ui, |n, col| {
            let (title, color) = if n == 0 {
                ("slerp: shortest arc, constant rate", SLERP_COLOR)
            } else {
                ("Euler lerp: yaw, pitch, roll each linear", EULER_COLOR)
            };
            let title = egui::RichText::new(title)
                .strong()
                .color(text_color(col, color));
            crate::panels::plain_label(col, title);
            if let (Some(view), Some(q)) = (views.get_mut(n), qs.get(n)) {
                view.ui_with_overlay(col, glam_quat(q), overlay);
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

    /// Slerp's sampled path is the direct angle at a constant rate; the Euler path is longer.
    #[test]
    fn slerp_is_the_shortest_constant_rate_path() {
        let mut tab = SlerpTab::new(None);
        let s = tab.stats();
        assert!((s.slerp_length_rad - s.direct_rad).abs() < 1e-9);
        let (lo, hi) = s.slerp_rate_range;
        assert!((hi - lo) < 1e-6 * hi && (hi - s.direct_rad).abs() < 1e-6);
        assert!(s.euler_length_rad > s.slerp_length_rad + 0.1);
        assert!(s.euler_rate_range.1 > s.euler_rate_range.0 * 1.1);
    }
}
