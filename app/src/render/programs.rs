//! The shader programs of the 3D views and the vertex layouts they read. Safe code; the GL
//! calls live in [`super::gl`].
//!
//! Lighting: colours of lit geometry are linear RGB; the mesh shader lights them (hemisphere
//! ambient, one diffuse key light fixed relative to the camera, a Blinn–Phong highlight) and
//! encodes the result with gamma 2 (`sqrt`, cheap on software rasterisers) because egui's framebuffer holds gamma-encoded values.
//! Unlit geometry (lines, the background) carries gamma-encoded colours ([`srgb_encoded`]).

use eframe::egui_glow::ShaderVersion;
use eframe::glow;
use glam::{Mat3, Mat4, Vec3, Vec4};

use super::gl::{self, Attribute, Geometry, Program};
use super::mesh::Mesh;

/// Floats per mesh vertex: position, normal, colour.
pub(crate) const MESH_STRIDE: i32 = 9;
/// Floats per point: position and a 0..1 sample index.
pub(crate) const POINT_STRIDE: i32 = 4;

const MESH_VS: &str = r"
uniform mat4 u_clip_from_model;
uniform mat4 u_world_from_model;
uniform mat3 u_normal_from_model;
ATTR vec3 a_pos;
ATTR vec3 a_normal;
ATTR vec3 a_color;
VARY vec3 v_world;
VARY vec3 v_normal;
VARY vec3 v_color;
void main() {
    v_world = (u_world_from_model * vec4(a_pos, 1.0)).xyz;
    v_normal = u_normal_from_model * a_normal;
    v_color = a_color;
    gl_Position = u_clip_from_model * vec4(a_pos, 1.0);
}
";

const MESH_FS: &str = r"
uniform vec3 u_light_dir;
uniform vec3 u_eye;
uniform vec3 u_up;
uniform float u_lit;
uniform vec4 u_tint;
VARY vec3 v_world;
VARY vec3 v_normal;
VARY vec3 v_color;
void main() {
    vec3 c = v_color * u_tint.rgb;
    if (u_lit > 0.5) {
        vec3 n = normalize(v_normal);
        vec3 v = normalize(u_eye - v_world);
        // Two-sided: light whichever side faces the eye (robust to OBJ winding).
        if (dot(n, v) < 0.0) { n = -n; }
        float hemi = 0.5 + 0.5 * dot(n, u_up);
        vec3 ambient = mix(vec3(0.10, 0.09, 0.085), vec3(0.34, 0.37, 0.42), hemi);
        float diff = max(dot(n, u_light_dir), 0.0);
        vec3 h = normalize(u_light_dir + v);
        // pow() is slow on software rasterisers: x^40 and x^3 as products.
        float s1 = max(dot(n, h), 0.0);
        float s2 = s1 * s1; float s4 = s2 * s2; float s8 = s4 * s4; float s32 = s8 * s8 * s8 * s8;
        float spec = diff > 0.0 ? s32 * s8 * 0.30 : 0.0;
        float r1 = 1.0 - max(dot(n, v), 0.0);
        float rim = r1 * r1 * r1 * 0.10;
        c = c * (ambient + vec3(1.0, 0.97, 0.92) * 0.95 * diff) + vec3(spec + rim);
        // Display encoding with gamma 2 (sqrt), the inverse of `srgb()`; cheap per pixel.
        c = sqrt(clamp(c, 0.0, 1.0));
    }
    // Unlit colours (lines, background) arrive gamma-encoded already: no per-pixel pow, which
    // matters on software rasterisers (SwiftShader) for full-viewport quads.
    FRAG_COLOR = vec4(c * u_tint.a, u_tint.a);
}
";

const POINT_VS: &str = r"
uniform mat4 u_clip_from_world;
uniform float u_point_size;
uniform float u_mode;
uniform vec3 u_center;
uniform float u_radius;
uniform vec3 u_color;
uniform vec2 u_depth_range;
ATTR vec3 a_pos;
ATTR float a_t;
VARY vec3 v_color;
// Turbo colour map (A. Mikhailov, Google, Apache-2.0), polynomial approximation; sRGB out.
vec3 turbo(float x) {
    x = clamp(x, 0.0, 1.0);
    vec4 v4 = vec4(1.0, x, x * x, x * x * x);
    vec2 v2 = v4.zw * v4.z;
    return vec3(
        dot(v4, vec4(0.13572138, 4.61539260, -42.66032258, 132.13108234)) + dot(v2, vec2(-152.94239396, 59.28637943)),
        dot(v4, vec4(0.09140261, 2.19418839, 4.84296658, -14.18503333)) + dot(v2, vec2(4.27729857, 2.82956604)),
        dot(v4, vec4(0.10667330, 12.64194608, -60.58204836, 110.36276771)) + dot(v2, vec2(-89.90310912, 27.34824973)));
}
void main() {
    gl_Position = u_clip_from_world * vec4(a_pos, 1.0);
    gl_PointSize = u_point_size;
    vec3 c;
    if (u_mode > 2.5) {
        c = a_t < 0.0 ? vec3(0.42) : turbo(0.1 + 0.85 * a_t);
    } else if (u_mode < 0.5) {
        c = turbo(0.15 + 0.8 * a_t);
    } else if (u_mode < 1.5) {
        float d = (length(a_pos - u_center) - u_radius) / max(u_radius * 0.2, 1e-6);
        c = turbo(0.5 + 0.45 * clamp(d, -1.0, 1.0));
    } else {
        c = u_color;
    }
    float depth = clamp((gl_Position.w - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-6), 0.0, 1.0);
    v_color = clamp(c, 0.0, 1.0) * mix(1.0, 0.5, depth);
}
";

const POINT_FS: &str = r"
uniform float u_round;
VARY vec3 v_color;
void main() {
    vec3 c = v_color;
    if (u_round > 0.5) {
        vec2 d = gl_PointCoord - vec2(0.5);
        float r2 = dot(d, d);
        if (r2 > 0.25) { discard; }
        c *= 1.0 - 1.6 * r2;
    }
    FRAG_COLOR = vec4(c, 1.0);
}
";

/// The lit/unlit triangle and line program.
pub(crate) struct MeshProgram {
    program: Program,
    clip_from_model: Option<glow::UniformLocation>,
    world_from_model: Option<glow::UniformLocation>,
    normal_from_model: Option<glow::UniformLocation>,
    light_dir: Option<glow::UniformLocation>,
    eye: Option<glow::UniformLocation>,
    up: Option<glow::UniformLocation>,
    lit: Option<glow::UniformLocation>,
    tint: Option<glow::UniformLocation>,
}

/// Per-frame values shared by every draw with [`MeshProgram`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lighting {
    pub clip_from_world: Mat4,
    pub eye: Vec3,
    pub light_dir: Vec3,
    pub up: Vec3,
}

impl MeshProgram {
    pub(crate) fn new(gl: &glow::Context, version: ShaderVersion) -> Result<Self, String> {
        let program = Program::new(
            gl,
            version,
            MESH_VS,
            MESH_FS,
            &[(0, "a_pos"), (1, "a_normal"), (2, "a_color")],
        )?;
        let u = |name| program.uniform(gl, name);
        Ok(Self {
            clip_from_model: u("u_clip_from_model"),
            world_from_model: u("u_world_from_model"),
            normal_from_model: u("u_normal_from_model"),
            light_dir: u("u_light_dir"),
            eye: u("u_eye"),
            up: u("u_up"),
            lit: u("u_lit"),
            tint: u("u_tint"),
            program,
        })
    }

    /// An empty geometry in this program's vertex layout.
    pub(crate) fn geometry(
        gl: &glow::Context,
        mode: u32,
        indexed: bool,
    ) -> Result<Geometry, String> {
        Geometry::new(
            gl,
            &[
                Attribute {
                    location: 0,
                    components: 3,
                    offset_floats: 0,
                },
                Attribute {
                    location: 1,
                    components: 3,
                    offset_floats: 3,
                },
                Attribute {
                    location: 2,
                    components: 3,
                    offset_floats: 6,
                },
            ],
            MESH_STRIDE,
            mode,
            indexed,
        )
    }

    /// Bind and set the per-frame uniforms.
    pub(crate) fn bind(&self, gl: &glow::Context, lighting: &Lighting) {
        self.program.bind(gl);
        gl::set_vec3(gl, self.light_dir.as_ref(), lighting.light_dir);
        gl::set_vec3(gl, self.eye.as_ref(), lighting.eye);
        gl::set_vec3(gl, self.up.as_ref(), lighting.up);
        gl::set_vec4(gl, self.tint.as_ref(), Vec4::ONE);
    }

    /// Draw `geometry` placed by `world_from_model`; `lit = false` draws flat colours (lines,
    /// background). The program must be bound.
    pub(crate) fn draw(
        &self,
        gl: &glow::Context,
        lighting: &Lighting,
        world_from_model: &Mat4,
        lit: bool,
        geometry: &Geometry,
    ) {
        self.set_model(gl, lighting, world_from_model, lit);
        geometry.draw(gl);
    }

    /// Draw `geometry` given in clip space (a full-viewport background such as
    /// [`upload_background`]), unlit, behind everything: depth test off for it, on afterwards.
    pub(crate) fn draw_screen_quad(
        &self,
        gl: &glow::Context,
        lighting: &Lighting,
        geometry: &Geometry,
    ) {
        gl::set_depth_test(gl, false);
        let screen = Lighting {
            clip_from_world: Mat4::IDENTITY,
            ..*lighting
        };
        self.draw(gl, &screen, &Mat4::IDENTITY, false, geometry);
        gl::set_depth_test(gl, true);
    }

    /// Set the model uniforms only (for several draws with one model).
    pub(crate) fn set_model(
        &self,
        gl: &glow::Context,
        lighting: &Lighting,
        world_from_model: &Mat4,
        lit: bool,
    ) {
        let linear = Mat3::from_mat4(*world_from_model);
        let normal_from = if linear.determinant().abs() > 1e-20 {
            linear.inverse().transpose()
        } else {
            Mat3::IDENTITY
        };
        gl::set_mat4(
            gl,
            self.clip_from_model.as_ref(),
            &(lighting.clip_from_world * *world_from_model),
        );
        gl::set_mat4(gl, self.world_from_model.as_ref(), world_from_model);
        gl::set_mat3(gl, self.normal_from_model.as_ref(), &normal_from);
        gl::set_f32(gl, self.lit.as_ref(), if lit { 1.0 } else { 0.0 });
    }

    /// Multiply colours by `rgb` and use `alpha` (premultiplied; enable blending yourself).
    pub(crate) fn set_tint(&self, gl: &glow::Context, tint: Vec4) {
        gl::set_vec4(gl, self.tint.as_ref(), tint);
    }

    pub(crate) fn destroy(self, gl: &glow::Context) {
        self.program.destroy(gl);
    }
}

/// Per-frame values of a point draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PointStyle {
    pub clip_from_world: Mat4,
    pub point_size_px: f32,
    /// 0 by index, 1 by radius deviation, 2 uniform colour.
    pub mode: f32,
    pub center: Vec3,
    pub radius: f32,
    pub color: Vec3,
    /// Eye distances mapped to full and half brightness (depth cue).
    pub depth_range: (f32, f32),
    pub round: bool,
}

/// The `GL_POINTS` program.
pub(crate) struct PointProgram {
    program: Program,
    clip_from_world: Option<glow::UniformLocation>,
    point_size: Option<glow::UniformLocation>,
    mode: Option<glow::UniformLocation>,
    center: Option<glow::UniformLocation>,
    radius: Option<glow::UniformLocation>,
    color: Option<glow::UniformLocation>,
    depth_range: Option<glow::UniformLocation>,
    round: Option<glow::UniformLocation>,
}

impl PointProgram {
    pub(crate) fn new(gl: &glow::Context, version: ShaderVersion) -> Result<Self, String> {
        let program = Program::new(gl, version, POINT_VS, POINT_FS, &[(0, "a_pos"), (1, "a_t")])?;
        let u = |name| program.uniform(gl, name);
        Ok(Self {
            clip_from_world: u("u_clip_from_world"),
            point_size: u("u_point_size"),
            mode: u("u_mode"),
            center: u("u_center"),
            radius: u("u_radius"),
            color: u("u_color"),
            depth_range: u("u_depth_range"),
            round: u("u_round"),
            program,
        })
    }

    /// An empty point geometry in this program's layout.
    pub(crate) fn geometry(gl: &glow::Context) -> Result<Geometry, String> {
        Geometry::new(
            gl,
            &[
                Attribute {
                    location: 0,
                    components: 3,
                    offset_floats: 0,
                },
                Attribute {
                    location: 1,
                    components: 1,
                    offset_floats: 3,
                },
            ],
            POINT_STRIDE,
            glow::POINTS,
            false,
        )
    }

    pub(crate) fn draw(&self, gl: &glow::Context, style: &PointStyle, geometry: &Geometry) {
        self.program.bind(gl);
        gl::set_mat4(gl, self.clip_from_world.as_ref(), &style.clip_from_world);
        gl::set_f32(gl, self.point_size.as_ref(), style.point_size_px);
        gl::set_f32(gl, self.mode.as_ref(), style.mode);
        gl::set_vec3(gl, self.center.as_ref(), style.center);
        gl::set_f32(gl, self.radius.as_ref(), style.radius);
        gl::set_vec3(gl, self.color.as_ref(), style.color);
        gl::set_f32(gl, self.round.as_ref(), if style.round { 1.0 } else { 0.0 });
        let (near, far) = style.depth_range;
        gl::set_vec2(gl, self.depth_range.as_ref(), near, far);
        geometry.draw(gl);
    }

    pub(crate) fn destroy(self, gl: &glow::Context) {
        self.program.destroy(gl);
    }
}

/// Interleave a mesh for [`MeshProgram`] (the mesh must be consistent; see
/// [`Mesh::repaired`]).
pub(crate) fn mesh_vertices(mesh: &Mesh) -> Vec<f32> {
    let mut out = Vec::with_capacity(mesh.positions.len() * MESH_STRIDE as usize);
    for ((p, n), c) in mesh.positions.iter().zip(&mesh.normals).zip(&mesh.colors) {
        out.extend_from_slice(&[p.x, p.y, p.z, n.x, n.y, n.z, c.x, c.y, c.z]);
    }
    out
}

/// Interleave coloured line segments `(a, b, colour)` for [`MeshProgram`] in `GL_LINES` mode
/// (normals zero: drawn unlit).
pub(crate) fn line_vertices(segments: &[(Vec3, Vec3, Vec3)]) -> Vec<f32> {
    let mut out = Vec::with_capacity(segments.len() * 2 * MESH_STRIDE as usize);
    for (a, b, c) in segments {
        for p in [a, b] {
            out.extend_from_slice(&[p.x, p.y, p.z, 0.0, 0.0, 0.0, c.x, c.y, c.z]);
        }
    }
    out
}

/// Interleaved vertices of line segments whose colour changes along them:
/// `(from, from_colour, to, to_colour)`, interpolated in between.
pub(crate) fn graded_line_vertices(segments: &[(Vec3, Vec3, Vec3, Vec3)]) -> Vec<f32> {
    let mut out = Vec::with_capacity(segments.len() * 2 * MESH_STRIDE as usize);
    for (a, ca, b, cb) in segments {
        for (p, c) in [(a, ca), (b, cb)] {
            out.extend_from_slice(&[p.x, p.y, p.z, 0.0, 0.0, 0.0, c.x, c.y, c.z]);
        }
    }
    out
}

/// Upload line segments with a colour per end into a new `GL_LINES` geometry.
pub(crate) fn upload_graded_lines(
    gl: &glow::Context,
    segments: &[(Vec3, Vec3, Vec3, Vec3)],
) -> Result<Geometry, String> {
    let mut g = MeshProgram::geometry(gl, glow::LINES, false)?;
    g.upload(gl, &graded_line_vertices(segments), &[]);
    Ok(g)
}

/// Upload `mesh` into a new indexed triangle geometry.
pub(crate) fn upload_mesh(gl: &glow::Context, mesh: &Mesh) -> Result<Geometry, String> {
    let mut g = MeshProgram::geometry(gl, glow::TRIANGLES, true)?;
    g.upload(gl, &mesh_vertices(mesh), &mesh.indices);
    Ok(g)
}

/// Upload line segments into a new `GL_LINES` geometry.
pub(crate) fn upload_lines(
    gl: &glow::Context,
    segments: &[(Vec3, Vec3, Vec3)],
) -> Result<Geometry, String> {
    let mut g = MeshProgram::geometry(gl, glow::LINES, false)?;
    g.upload(gl, &line_vertices(segments), &[]);
    Ok(g)
}

/// A full-viewport vertical gradient (clip-space quad, drawn unlit with identity matrices and
/// the depth test off), colours gamma-encoded.
pub(crate) fn upload_background(
    gl: &glow::Context,
    top: Vec3,
    bottom: Vec3,
) -> Result<Geometry, String> {
    let mut m = Mesh::default();
    for (x, y, c) in [
        (-1.0, -1.0, bottom),
        (1.0, -1.0, bottom),
        (1.0, 1.0, top),
        (-1.0, 1.0, top),
    ] {
        m.positions.push(Vec3::new(x, y, 0.0));
        m.normals.push(Vec3::ZERO);
        m.colors.push(c);
    }
    m.indices = vec![0, 1, 2, 0, 2, 3];
    upload_mesh(gl, &m)
}

/// An sRGB hex colour (`0xRRGGBB`) as gamma-encoded floats, for unlit geometry.
pub(crate) fn srgb_encoded(hex: u32) -> Vec3 {
    let ch = |shift: u32| ((hex >> shift) & 0xff) as f32 / 255.0;
    Vec3::new(ch(16), ch(8), ch(0))
}

/// Convert an sRGB hex colour (`0xRRGGBB`) to linear RGB, with the gamma-2 curve the mesh
/// shader inverts (so an unlit-looking surface shows exactly the hex colour).
pub(crate) fn srgb(hex: u32) -> Vec3 {
    let ch = |shift: u32| {
        let c = ((hex >> shift) & 0xff) as f32 / 255.0;
        c * c
    };
    Vec3::new(ch(16), ch(8), ch(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip_endpoints() {
        assert_eq!(srgb(0x00_0000), Vec3::ZERO);
        assert!((srgb(0xff_ffff) - Vec3::ONE).length() < 1e-6);
        let mid = srgb(0x80_8080);
        assert!((mid.x - 0.2522).abs() < 0.01);
    }

    #[test]
    fn interleaving_lengths() {
        let m = Mesh::cuboid(Vec3::ZERO, Vec3::ONE, Vec3::ONE);
        assert_eq!(mesh_vertices(&m).len(), m.positions.len() * 9);
        assert_eq!(line_vertices(&[(Vec3::ZERO, Vec3::X, Vec3::ONE)]).len(), 18);
    }
}
