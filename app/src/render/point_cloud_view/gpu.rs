//! The GL side of the point-cloud view: the programs and geometry, the static scene drawn once
//! into the scene cache while it does not change, and the current reading drawn over it.

use eframe::egui_glow::ShaderVersion;
use eframe::glow;
use glam::{Mat3, Mat4, Quat, Vec3};

use super::outline::silhouette;
use super::{MARKER_RADIUS_PER_CLOUD_RADIUS, PointFrame};
use crate::render::camera::project_to_screen;
use crate::render::gl::{self, Geometry, PixelRect, SceneCache};
use crate::render::mesh::Mesh;
use crate::render::programs::{self, MeshProgram, PointProgram, PointStyle, srgb, srgb_encoded};
use crate::render::{GpuResources, OverlayGpu};

/// Room (pixels) kept round a drawn vertex when bounding the static picture: lines are a pixel
/// wide and rasterised to the nearest pixels.
const LINE_MARGIN_PX: f32 = 2.0;

/// What the point cloud view's static picture depends on, as bits for [`SceneCache`]: the
/// uploaded cloud, camera, style, settings, overlay and the viewport's size and scale.
fn scene_key(frame: &PointFrame, info: &egui::PaintCallbackInfo) -> Vec<u32> {
    let mut key = Vec::with_capacity(64);
    let mut f = |v: f32| key.push(v.to_bits());
    frame
        .lighting
        .clip_from_world
        .to_cols_array()
        .into_iter()
        .for_each(&mut f);
    for v in [
        frame.lighting.eye,
        frame.lighting.light_dir,
        frame.style.center,
        frame.style.color,
        frame.sphere.0,
    ] {
        v.to_array().into_iter().for_each(&mut f);
    }
    let st = &frame.style;
    for v in [
        st.point_size_px,
        st.mode,
        st.radius,
        st.depth_range.0,
        st.depth_range.1,
        frame.axis_length,
        frame.stats.radius,
        frame.sphere.1,
        info.pixels_per_point,
        frame.settings.point_size,
    ] {
        f(v);
    }
    let up = frame.upload.as_ref().map_or(u64::MAX, |u| u.id);
    let (ov_a, ov_b) = frame
        .overlay
        .as_ref()
        .map_or((u64::MAX, usize::MAX), |o| o.key);
    let vp = info.viewport_in_pixels();
    let settings = &frame.settings;
    let flags = u32::from(st.round)
        | u32::from(settings.show_sphere) << 1
        | u32::from(settings.show_axes) << 2
        | u32::from(settings.gradient_background) << 3
        | u32::from(frame.upload.is_some()) << 4;
    #[expect(clippy::cast_possible_truncation, reason = "hash-like key words")]
    key.extend_from_slice(&[
        flags,
        up as u32,
        (up >> 32) as u32,
        ov_a as u32,
        (ov_a >> 32) as u32,
        ov_b as u32,
        frame.stats.count as u32,
        vp.width_px.cast_unsigned(),
        vp.height_px.cast_unsigned(),
    ]);
    key
}

/// The GL side of the point-cloud view.
pub(super) struct PointGpu {
    version: ShaderVersion,
    mesh_program: MeshProgram,
    point_program: PointProgram,
    background: Geometry,
    points: Geometry,
    uploaded: Option<u64>,
    axes: Geometry,
    circles: Geometry,
    sphere: Geometry,
    shaft: Geometry,
    overlay: OverlayGpu,
    /// The vertices of `axes` (unit length), to bound where they are drawn.
    axes_positions: Vec<Vec3>,
    cache: SceneCache,
    /// The scene key of the previous frame: a scene that changed since then is drawn directly.
    last_key: Option<Vec<u32>>,
}

impl PointGpu {
    /// Everything but the current reading: background, reference sphere, axes, the points and
    /// the overlay, with the 3D state of `begin_3d`.
    fn draw_static(
        &mut self,
        gl: &glow::Context,
        info: &egui::PaintCallbackInfo,
        frame: &PointFrame,
    ) {
        let p = &self.mesh_program;
        let lighting = &frame.lighting;
        let s = frame.stats;
        p.bind(gl, lighting);
        if frame.settings.gradient_background {
            p.draw_screen_quad(gl, lighting, &self.background);
        }
        if frame.settings.show_sphere && s.count > 0 {
            let (centre, radius) = frame.sphere;
            let m = Mat4::from_translation(centre) * Mat4::from_scale(Vec3::splat(radius));
            p.draw(gl, lighting, &m, false, &self.circles);
        }
        if frame.settings.show_axes {
            p.draw(
                gl,
                lighting,
                &Mat4::from_scale(Vec3::splat(frame.axis_length)),
                true,
                &self.axes,
            );
        }
        if self.points.count() > 0 {
            let style = PointStyle {
                point_size_px: frame.style.point_size_px * info.pixels_per_point,
                ..frame.style
            };
            self.point_program.draw(gl, &style, &self.points);
        }
        p.bind(gl, lighting);
        self.overlay.draw(gl, p, lighting, frame.overlay.as_deref());
    }

    /// The viewport's pixels (origin bottom-left) that [`Self::draw_static`] may draw on:
    /// the screen box of every vertex it draws (the sphere by its outline), widened by a point's
    /// half size and a pixel more; the whole viewport with the gradient background or when
    /// something reaches behind the eye; `None` when it draws nothing.
    fn static_bounds(
        &self,
        info: &egui::PaintCallbackInfo,
        frame: &PointFrame,
    ) -> Option<PixelRect> {
        let viewport = info.viewport_in_pixels();
        let size = glam::Vec2::new(viewport.width_px as f32, viewport.height_px as f32);
        let whole = PixelRect {
            left: 0,
            bottom: 0,
            width: viewport.width_px,
            height: viewport.height_px,
        };
        if frame.settings.gradient_background {
            return Some(whole);
        }
        let clip_from_world = &frame.lighting.clip_from_world;
        let s = frame.stats;
        // Box corners in pixels, y down from the viewport's top.
        let mut lo = glam::Vec2::splat(f32::INFINITY);
        let mut hi = glam::Vec2::splat(f32::NEG_INFINITY);
        let mut add = |p: Vec3, margin: f32| -> bool {
            let Some(q) = project_to_screen(clip_from_world, p, glam::Vec2::ZERO, size) else {
                return false;
            };
            lo = lo.min(q - margin);
            hi = hi.max(q + margin);
            true
        };
        let mut bounded = true;
        if frame.settings.show_sphere && s.count > 0 {
            let (centre, radius) = frame.sphere;
            let axes = Mat3::from_diagonal(Vec3::splat(radius));
            bounded &= silhouette(centre, axes, frame.lighting.eye)
                .is_some_and(|outline| outline.into_iter().all(|p| add(p, LINE_MARGIN_PX)));
        }
        if frame.settings.show_axes {
            bounded &= self
                .axes_positions
                .iter()
                .all(|p| add(*p * frame.axis_length, LINE_MARGIN_PX));
        }
        if self.points.count() > 0
            && let Some(up) = &frame.upload
        {
            let half_px = 0.5 * frame.style.point_size_px * info.pixels_per_point;
            bounded &= up
                .vertices
                .chunks_exact(4)
                .all(|v| add(Vec3::new(v[0], v[1], v[2]), half_px + LINE_MARGIN_PX));
        }
        if let Some(overlay) = &frame.overlay {
            bounded &= overlay
                .segments
                .iter()
                .all(|(a, b, _)| add(*a, LINE_MARGIN_PX) && add(*b, LINE_MARGIN_PX));
        }
        if !bounded {
            return Some(whole);
        }
        if !(lo.x <= hi.x && lo.y <= hi.y) {
            return None;
        }
        let (left, right) = (lo.x.floor(), hi.x.ceil());
        let (bottom, top) = (size.y - hi.y.ceil(), size.y - lo.y.floor());
        #[expect(
            clippy::cast_possible_truncation,
            reason = "clamped to the viewport first"
        )]
        let px = |v: f32, max: i32| v.clamp(0.0, max as f32) as i32;
        let (left, right) = (px(left, whole.width), px(right, whole.width));
        let (bottom, top) = (px(bottom, whole.height), px(top, whole.height));
        (right > left && top > bottom).then_some(PixelRect {
            left,
            bottom,
            width: right - left,
            height: top - bottom,
        })
    }
}

impl GpuResources for PointGpu {
    type Frame = PointFrame;
    const VIEW: &'static str = "point cloud view";

    fn create(gl: &glow::Context) -> Result<Self, String> {
        let version = ShaderVersion::get(gl);
        let mesh_program = MeshProgram::new(gl, version)?;
        let point_program = PointProgram::new(gl, version)?;
        let background =
            programs::upload_background(gl, srgb_encoded(0x26_2c35), srgb_encoded(0x0e_1014))?;
        let points = PointProgram::geometry(gl)?;
        let mut axes = Mesh::arrow_x(1.0, 0.006, srgb(0xe2_3d32));
        axes.append(
            &Mesh::arrow_x(1.0, 0.006, srgb(0x32_b84c))
                .rotated(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
        );
        axes.append(
            &Mesh::arrow_x(1.0, 0.006, srgb(0x2f_73e8))
                .rotated(Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2)),
        );
        axes.append(&Mesh::sphere(0.015, 8, 12, srgb(0xdd_dddd)));
        let axes_positions = axes.positions.clone();
        let axes = programs::upload_mesh(gl, &axes)?;
        let circles = programs::upload_lines(
            gl,
            &unit_circles(srgb_encoded(0x8f_99a6), srgb_encoded(0x5a_626d)),
        )?;
        // The current reading's marker is a few pixels across: 8×12 quads look round at that size
        // and cost a third of a finer sphere's triangles (each has a fixed cost on a software
        // rasteriser, where this is drawn every frame).
        let sphere = programs::upload_mesh(gl, &Mesh::sphere(1.0, 8, 12, srgb(0xff_f2c0)))?;
        let shaft =
            programs::upload_mesh(gl, &Mesh::cylinder_x(0.0, 1.0, 1.0, 12, srgb(0xff_d35a)))?;
        Ok(Self {
            version,
            mesh_program,
            point_program,
            background,
            points,
            uploaded: None,
            axes,
            circles,
            sphere,
            shaft,
            overlay: OverlayGpu::default(),
            axes_positions,
            cache: SceneCache::new(),
            last_key: None,
        })
    }

    fn paint(&mut self, gl: &glow::Context, info: &egui::PaintCallbackInfo, frame: &PointFrame) {
        if let Some(up) = &frame.upload
            && self.uploaded != Some(up.id)
        {
            self.points.upload(gl, &up.vertices, &[]);
            self.uploaded = Some(up.id);
        }
        let bg = srgb_encoded(0x0e_1014);
        // The static scene (everything but the current reading) is drawn once into the scene
        // cache and copied every frame while it shows the same thing. A scene that changed since
        // the previous frame (a live stream adding readings, an orbit drag) is drawn directly:
        // caching a picture that the next frame replaces costs an offscreen pass and a copy for
        // nothing.
        let key = scene_key(frame, info);
        let steady = self.last_key.as_ref() == Some(&key);
        self.last_key = Some(key.clone());
        let from_cache = steady && self.cache.usable(gl, self.version);
        // The cached picture paints every pixel of the view (copied, or cleared where it shows
        // only the background): no colour clear before it.
        if !gl::begin_3d(gl, info, self.version, (!from_cache).then_some(bg)) {
            return;
        }
        let cached = from_cache && {
            let mut cache = std::mem::replace(&mut self.cache, SceneCache::new());
            let ok = cache.update(gl, info, key, bg, || {
                self.draw_static(gl, info, frame);
                self.static_bounds(info, frame)
            });
            self.cache = cache;
            ok
        };
        if cached {
            self.cache.blit(gl, info, bg);
        } else {
            if from_cache {
                // No cached picture after all: the colour clear that was left out.
                gl::begin_3d(gl, info, self.version, Some(bg));
            }
            self.draw_static(gl, info, frame);
        }
        let p = &self.mesh_program;
        let lighting = &frame.lighting;
        let s = frame.stats;
        p.bind(gl, lighting);
        if let Some(h) = frame.highlight {
            let len = h.length();
            if len > 1e-6 {
                let thickness = s.radius * 0.006;
                let m = Mat4::from_quat(Quat::from_rotation_arc(Vec3::X, h / len))
                    * Mat4::from_scale(Vec3::new(len, thickness, thickness));
                p.draw(gl, lighting, &m, true, &self.shaft);
            }
            let m = Mat4::from_translation(h)
                * Mat4::from_scale(Vec3::splat(s.radius * MARKER_RADIUS_PER_CLOUD_RADIUS));
            p.draw(gl, lighting, &m, true, &self.sphere);
        }
        gl::end_3d(gl, info, self.version);
    }

    fn destroy(self, gl: &glow::Context) {
        self.mesh_program.destroy(gl);
        self.point_program.destroy(gl);
        self.background.destroy(gl);
        self.points.destroy(gl);
        self.axes.destroy(gl);
        self.circles.destroy(gl);
        self.sphere.destroy(gl);
        self.shaft.destroy(gl);
        self.overlay.destroy(gl);
        self.cache.destroy(gl);
    }
}

/// Three unit great circles (xy bright — the horizontal one —, yz and zx dimmer) and two
/// latitude circles at ±45°, as line segments.
fn unit_circles(main: Vec3, dim: Vec3) -> Vec<(Vec3, Vec3, Vec3)> {
    let segs = 120;
    let mut out = Vec::new();
    let mut circle = |f: &dyn Fn(f32) -> Vec3, color: Vec3| {
        for k in 0..segs {
            let a0 = k as f32 / segs as f32 * std::f32::consts::TAU;
            let a1 = (k + 1) as f32 / segs as f32 * std::f32::consts::TAU;
            out.push((f(a0), f(a1), color));
        }
    };
    circle(&|a| Vec3::new(a.cos(), a.sin(), 0.0), main);
    circle(&|a| Vec3::new(0.0, a.cos(), a.sin()), dim);
    circle(&|a| Vec3::new(a.cos(), 0.0, a.sin()), dim);
    let (s, c) = 45.0_f32.to_radians().sin_cos();
    circle(&|a| Vec3::new(c * a.cos(), c * a.sin(), s), dim * 0.7);
    circle(&|a| Vec3::new(c * a.cos(), c * a.sin(), -s), dim * 0.7);
    out
}
