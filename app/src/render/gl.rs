//! The only module of imulab with `unsafe` code: thin safe wrappers around glow 0.17, whose
//! `HasContext` methods are all declared `unsafe fn` (they call straight into OpenGL/WebGL).
//!
//! Why the calls below are sound: every function here is only called from inside an
//! `egui_glow::CallbackFn` (or `destroy`, on the thread that owns the context), so the context
//! is current; every GL object passed in was created by the same context through this module
//! and is deleted exactly once (its owner is consumed by `destroy`); buffer uploads pass Rust
//! slices whose length glow reads from the slice itself; draw calls only read ranges that were
//! uploaded into the bound buffers (the counts are the uploaded lengths); vertex attribute
//! pointers are offsets into the bound buffer, checked against its stride. Raw pointers are
//! never formed here.
#![expect(
    unsafe_code,
    reason = "glow declares every OpenGL call `unsafe fn`; each block says why it is sound"
)]

use eframe::egui_glow::ShaderVersion;
use eframe::glow::{self, HasContext as _};
use glam::{Mat3, Mat4, Vec3, Vec4};

pub(crate) use super::pixels::PixelRect;

/// `GL_PROGRAM_POINT_SIZE` (desktop GL only; always on in GLES/WebGL).
const PROGRAM_POINT_SIZE: u32 = 0x8642;
/// `GL_POINT_SPRITE` (needed for `gl_PointCoord` in desktop compatibility profiles).
const POINT_SPRITE: u32 = 0x8861;

/// Source-level shims so one shader body compiles as GLSL 1.20/1.40 and GLSL ES 1.00/3.00:
/// `ATTR` (vertex input), `VARY` (vertex out / fragment in) and `FRAG_COLOR`.
fn prelude(version: ShaderVersion, fragment: bool) -> String {
    let mut s = version.version_declaration().to_owned();
    if version.is_embedded() {
        s.push_str("precision highp float;\n");
    }
    match (version.is_new_shader_interface(), fragment) {
        (true, false) => s.push_str("#define ATTR in\n#define VARY out\n"),
        (true, true) => {
            s.push_str("#define VARY in\nout vec4 out_color;\n#define FRAG_COLOR out_color\n");
        }
        (false, false) => s.push_str("#define ATTR attribute\n#define VARY varying\n"),
        (false, true) => s.push_str("#define VARY varying\n#define FRAG_COLOR gl_FragColor\n"),
    }
    s
}

/// A linked shader program.
pub(crate) struct Program {
    program: glow::Program,
}

impl Program {
    /// Compile and link; attribute `(location, name)` pairs are bound before linking (GLSL 1.x
    /// has no `layout(location)`).
    pub(crate) fn new(
        gl: &glow::Context,
        version: ShaderVersion,
        vertex_body: &str,
        fragment_body: &str,
        attributes: &[(u32, &str)],
    ) -> Result<Self, String> {
        // SAFETY: see the module docs; every object created here is deleted on all paths.
        unsafe {
            let program = gl.create_program()?;
            let mut shaders = Vec::new();
            for (kind, fragment, body) in [
                (glow::VERTEX_SHADER, false, vertex_body),
                (glow::FRAGMENT_SHADER, true, fragment_body),
            ] {
                let shader = match gl.create_shader(kind) {
                    Ok(s) => s,
                    Err(e) => {
                        for s in shaders {
                            gl.delete_shader(s);
                        }
                        gl.delete_program(program);
                        return Err(e);
                    }
                };
                gl.shader_source(shader, &format!("{}{}", prelude(version, fragment), body));
                gl.compile_shader(shader);
                if !gl.get_shader_compile_status(shader) {
                    let log = gl.get_shader_info_log(shader);
                    gl.delete_shader(shader);
                    for s in shaders {
                        gl.delete_shader(s);
                    }
                    gl.delete_program(program);
                    let stage = if fragment { "fragment" } else { "vertex" };
                    return Err(format!("{stage} shader: {log}"));
                }
                gl.attach_shader(program, shader);
                shaders.push(shader);
            }
            for &(location, name) in attributes {
                gl.bind_attrib_location(program, location, name);
            }
            gl.link_program(program);
            let ok = gl.get_program_link_status(program);
            let log = if ok {
                String::new()
            } else {
                gl.get_program_info_log(program)
            };
            for s in shaders {
                gl.detach_shader(program, s);
                gl.delete_shader(s);
            }
            if ok {
                Ok(Self { program })
            } else {
                gl.delete_program(program);
                Err(format!("link: {log}"))
            }
        }
    }

    /// Look up a uniform (`None` if the linker removed it).
    pub(crate) fn uniform(&self, gl: &glow::Context, name: &str) -> Option<glow::UniformLocation> {
        // SAFETY: the program belongs to this context (module docs).
        unsafe { gl.get_uniform_location(self.program, name) }
    }

    /// Make this the current program.
    pub(crate) fn bind(&self, gl: &glow::Context) {
        // SAFETY: the program belongs to this context and is linked.
        unsafe { gl.use_program(Some(self.program)) }
    }

    /// Delete the program.
    pub(crate) fn destroy(self, gl: &glow::Context) {
        // SAFETY: deleted once; `self` is consumed.
        unsafe { gl.delete_program(self.program) }
    }
}

/// Set a `mat4` uniform of the bound program.
pub(crate) fn set_mat4(gl: &glow::Context, loc: Option<&glow::UniformLocation>, m: &Mat4) {
    // SAFETY: the slice has the 16 floats a mat4 needs; a `None` location is a no-op.
    unsafe { gl.uniform_matrix_4_f32_slice(loc, false, &m.to_cols_array()) }
}

/// Set a `mat3` uniform of the bound program.
pub(crate) fn set_mat3(gl: &glow::Context, loc: Option<&glow::UniformLocation>, m: &Mat3) {
    // SAFETY: 9 floats for a mat3.
    unsafe { gl.uniform_matrix_3_f32_slice(loc, false, &m.to_cols_array()) }
}

/// Set a `vec3` uniform of the bound program.
pub(crate) fn set_vec3(gl: &glow::Context, loc: Option<&glow::UniformLocation>, v: Vec3) {
    // SAFETY: plain value upload.
    unsafe { gl.uniform_3_f32(loc, v.x, v.y, v.z) }
}

/// Set a `vec4` uniform of the bound program.
pub(crate) fn set_vec4(gl: &glow::Context, loc: Option<&glow::UniformLocation>, v: Vec4) {
    // SAFETY: plain value upload.
    unsafe { gl.uniform_4_f32(loc, v.x, v.y, v.z, v.w) }
}

/// Set a `vec2` uniform of the bound program.
pub(crate) fn set_vec2(gl: &glow::Context, loc: Option<&glow::UniformLocation>, x: f32, y: f32) {
    // SAFETY: plain value upload.
    unsafe { gl.uniform_2_f32(loc, x, y) }
}

/// Set a `float` uniform of the bound program.
pub(crate) fn set_f32(gl: &glow::Context, loc: Option<&glow::UniformLocation>, x: f32) {
    // SAFETY: plain value upload.
    unsafe { gl.uniform_1_f32(loc, x) }
}

/// One float vertex attribute inside an interleaved vertex.
#[derive(Clone, Copy)]
pub(crate) struct Attribute {
    /// The location bound with [`Program::new`].
    pub location: u32,
    /// 1 to 4 floats.
    pub components: i32,
    /// Offset in floats from the start of the vertex.
    pub offset_floats: i32,
}

/// A vertex array with one interleaved float buffer and optional `u32` indices.
pub(crate) struct Geometry {
    vao: glow::VertexArray,
    vbo: glow::Buffer,
    ebo: Option<glow::Buffer>,
    mode: u32,
    stride_floats: i32,
    /// Number of vertices (or indices, if indexed) uploaded.
    count: i32,
}

impl Geometry {
    /// Create an empty geometry drawn as `mode` (`glow::TRIANGLES`, `LINES`, `POINTS`, …).
    pub(crate) fn new(
        gl: &glow::Context,
        attributes: &[Attribute],
        stride_floats: i32,
        mode: u32,
        indexed: bool,
    ) -> Result<Self, String> {
        if attributes.iter().any(|a| {
            !(1..=4).contains(&a.components) || a.offset_floats + a.components > stride_floats
        }) {
            return Err("vertex attribute outside the vertex stride".to_owned());
        }
        // SAFETY: module docs; objects are created and configured while bound, then unbound.
        unsafe {
            let vao = gl.create_vertex_array()?;
            let vbo = match gl.create_buffer() {
                Ok(b) => b,
                Err(e) => {
                    gl.delete_vertex_array(vao);
                    return Err(e);
                }
            };
            let ebo = if indexed {
                match gl.create_buffer() {
                    Ok(b) => Some(b),
                    Err(e) => {
                        gl.delete_buffer(vbo);
                        gl.delete_vertex_array(vao);
                        return Err(e);
                    }
                }
            } else {
                None
            };
            gl.bind_vertex_array(Some(vao));
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(vbo));
            for a in attributes {
                gl.enable_vertex_attrib_array(a.location);
                gl.vertex_attrib_pointer_f32(
                    a.location,
                    a.components,
                    glow::FLOAT,
                    false,
                    stride_floats * 4,
                    a.offset_floats * 4,
                );
            }
            if let Some(ebo) = ebo {
                gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, Some(ebo));
            }
            gl.bind_vertex_array(None);
            gl.bind_buffer(glow::ARRAY_BUFFER, None);
            gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, None);
            Ok(Self {
                vao,
                vbo,
                ebo,
                mode,
                stride_floats,
                count: 0,
            })
        }
    }

    /// Replace the contents (`vertices.len()` a multiple of the stride; indices are ignored
    /// for a non-indexed geometry). Indices must be `< vertex count`, which the callers ensure
    /// (meshes are [`super::mesh::Mesh::repaired`]); out-of-range ones are dropped here anyway.
    pub(crate) fn upload(&mut self, gl: &glow::Context, vertices: &[f32], indices: &[u32]) {
        let stride = self.stride_floats.max(1) as usize;
        let vertex_count = vertices.len() / stride;
        let vertex_bytes: Vec<u8> = vertices[..vertex_count * stride]
            .iter()
            .flat_map(|f| f.to_ne_bytes())
            .collect();
        // SAFETY: module docs; the buffers are this geometry's own.
        unsafe {
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.vbo));
            gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, &vertex_bytes, glow::STATIC_DRAW);
            gl.bind_buffer(glow::ARRAY_BUFFER, None);
            if let Some(ebo) = self.ebo {
                let index_bytes: Vec<u8> = indices
                    .chunks_exact(3)
                    .filter(|t| t.iter().all(|&i| (i as usize) < vertex_count))
                    .flatten()
                    .flat_map(|i| i.to_ne_bytes())
                    .collect();
                // ELEMENT_ARRAY_BUFFER binding is VAO state: bind ours while uploading.
                gl.bind_vertex_array(Some(self.vao));
                gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, Some(ebo));
                gl.buffer_data_u8_slice(
                    glow::ELEMENT_ARRAY_BUFFER,
                    &index_bytes,
                    glow::STATIC_DRAW,
                );
                gl.bind_vertex_array(None);
                self.count = i32::try_from(index_bytes.len() / 4).unwrap_or(0);
            } else {
                self.count = i32::try_from(vertex_count).unwrap_or(0);
            }
        }
    }

    /// Number of vertices (or indices) that a draw would read.
    pub(crate) fn count(&self) -> i32 {
        self.count
    }

    /// Draw everything uploaded with the bound program.
    pub(crate) fn draw(&self, gl: &glow::Context) {
        self.draw_first(gl, 0, self.count);
    }

    /// Draw `count` vertices/indices starting at `first` (clamped to what was uploaded).
    pub(crate) fn draw_first(&self, gl: &glow::Context, first: i32, count: i32) {
        let first = first.clamp(0, self.count);
        let count = count.clamp(0, self.count - first);
        if count == 0 {
            return;
        }
        // SAFETY: the range lies within the uploaded buffers (clamped above).
        unsafe {
            gl.bind_vertex_array(Some(self.vao));
            if self.ebo.is_some() {
                gl.draw_elements(self.mode, count, glow::UNSIGNED_INT, first * 4);
            } else {
                gl.draw_arrays(self.mode, first, count);
            }
        }
    }

    /// Delete the GL objects.
    pub(crate) fn destroy(self, gl: &glow::Context) {
        // SAFETY: deleted once; `self` is consumed.
        unsafe {
            gl.delete_vertex_array(self.vao);
            gl.delete_buffer(self.vbo);
            if let Some(ebo) = self.ebo {
                gl.delete_buffer(ebo);
            }
        }
    }
}

/// Whether `gl` renders on a software rasteriser (llvmpipe, softpipe, `SwiftShader`), from its
/// `GL_RENDERER` string. (In a browser that string is masked; the web crate asks WebGL's
/// debug extension instead.)
pub(crate) fn renderer_is_software(gl: &glow::Context) -> bool {
    // SAFETY: a query of a string constant on a current context.
    let renderer = unsafe { gl.get_parameter_string(glow::RENDERER) }.to_ascii_lowercase();
    ["llvmpipe", "softpipe", "swiftshader", "software"]
        .iter()
        .any(|s| renderer.contains(s))
}

/// An offscreen colour + depth target holding a view's static picture, for views whose scene
/// changes far less often than the frame (the point cloud: only when the cloud, the camera or
/// the view's size change, while a recording plays every frame). Drawing it is one
/// `blitFramebuffer` instead of thousands of points, which on a software rasteriser is most of
/// the view's cost.
///
/// Only used when the window's framebuffer is single-sampled: a blit into a multisampled
/// framebuffer is an error in GLES 3 / WebGL 2 (with MSAA, on a GPU, the view draws directly).
///
/// A software rasteriser pays for every pixel it copies (on `SwiftShader` a copied pixel costs
/// about three cleared ones): the copy covers only the part of the picture that shows the scene
/// (its `content`), and the rest of the view is cleared to the background colour.
pub(crate) struct SceneCache {
    /// Whether the window framebuffer takes a blit, asked once (a `getParameter` in WebGL can
    /// be a synchronous round trip to the GPU process).
    usable: Option<bool>,
    target: Option<CacheTarget>,
    /// What the cached picture shows (`None`: nothing valid).
    key: Option<Vec<u32>>,
    /// The part of the picture (its pixels, origin bottom-left) outside which it is all
    /// background; `None`: all background.
    content: Option<PixelRect>,
}

struct CacheTarget {
    framebuffer: glow::Framebuffer,
    color: glow::Renderbuffer,
    depth: glow::Renderbuffer,
    width: i32,
    height: i32,
}

impl SceneCache {
    pub(crate) fn new() -> Self {
        Self {
            usable: None,
            target: None,
            key: None,
            content: None,
        }
    }

    /// Whether the framebuffer being drawn can receive the cache's blit (WebGL 2 or GL 3+,
    /// single-sampled).
    pub(crate) fn usable(&mut self, gl: &glow::Context, version: ShaderVersion) -> bool {
        *self.usable.get_or_insert_with(|| {
            // GLSL 1.40 / ES 3.00 contexts are GL 3.1+ / WebGL 2, which have blitFramebuffer.
            version.is_new_shader_interface()
                // SAFETY: plain query on a current context.
                && unsafe { gl.get_parameter_i32(glow::SAMPLES) } == 0
        })
    }

    /// Make the cached picture show `key`: if it shows something else (or the view's size
    /// changed), bind the offscreen target, clear it to `clear_rgb`, run `draw` (which draws the
    /// static scene with the 3D state of [`begin_3d`] and returns the part of the viewport's
    /// pixels, origin bottom-left, that it may have drawn on: `None` for none), and rebind the
    /// window's framebuffer. Returns `false` if the target cannot be made (then draw directly).
    pub(crate) fn update(
        &mut self,
        gl: &glow::Context,
        info: &eframe::egui::PaintCallbackInfo,
        key: Vec<u32>,
        clear_rgb: Vec3,
        draw: impl FnOnce() -> Option<PixelRect>,
    ) -> bool {
        let viewport = PixelRect::from_egui(&info.viewport_in_pixels());
        let clip = PixelRect::from_egui(&info.clip_rect_in_pixels());
        let (w, h) = (viewport.width, viewport.height);
        if w <= 0 || h <= 0 || w > 8192 || h > 8192 {
            return false;
        }
        if self
            .target
            .as_ref()
            .is_none_or(|t| t.width != w || t.height != h)
        {
            if let Some(t) = self.target.take() {
                t.destroy(gl);
            }
            self.key = None;
            match CacheTarget::new(gl, w, h) {
                Ok(t) => self.target = Some(t),
                Err(e) => {
                    log::warn!("scene cache: {e}; drawing directly");
                    return false;
                }
            }
        }
        if self.key.as_ref() == Some(&key) {
            return true;
        }
        let Some(target) = &self.target else {
            return false;
        };
        // SAFETY: binds and state changes on objects of this context (module docs).
        unsafe {
            let window = window_framebuffer(gl);
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(target.framebuffer));
            gl.viewport(0, 0, w, h);
            gl.disable(glow::SCISSOR_TEST);
            gl.clear_color(clear_rgb.x, clear_rgb.y, clear_rgb.z, 1.0);
            gl.clear(glow::COLOR_BUFFER_BIT | glow::DEPTH_BUFFER_BIT);
            let all = PixelRect {
                left: 0,
                bottom: 0,
                width: w,
                height: h,
            };
            self.content = draw().and_then(|c| c.intersect(all));
            gl.bind_framebuffer(glow::FRAMEBUFFER, window);
            gl.viewport(viewport.left, viewport.bottom, w, h);
            if let Some(visible) = viewport.intersect(clip) {
                gl.enable(glow::SCISSOR_TEST);
                gl.scissor(visible.left, visible.bottom, visible.width, visible.height);
            }
        }
        self.key = Some(key);
        true
    }

    /// Paint the cached picture into the view's viewport of the window's framebuffer, which
    /// [`begin_3d`] left uncleared: its content copied (colour only), the rest of the viewport
    /// cleared to `clear_rgb` (the colour the picture was cleared to). Both are clipped to the
    /// visible part by the scissor of [`begin_3d`], which is set again at the end.
    pub(crate) fn blit(
        &self,
        gl: &glow::Context,
        info: &eframe::egui::PaintCallbackInfo,
        clear_rgb: Vec3,
    ) {
        let Some(target) = &self.target else { return };
        let viewport = PixelRect::from_egui(&info.viewport_in_pixels());
        let clip = PixelRect::from_egui(&info.clip_rect_in_pixels());
        let Some(visible) = viewport.intersect(clip) else {
            return;
        };
        let content = self.content.map(|c| PixelRect {
            left: viewport.left + c.left,
            bottom: viewport.bottom + c.bottom,
            ..c
        });
        // SAFETY: state changes, clears and binds on objects of this context; the blit's
        // rectangles lie within the target and the viewport.
        unsafe {
            gl.clear_color(clear_rgb.x, clear_rgb.y, clear_rgb.z, 1.0);
            let empty = PixelRect {
                width: 0,
                height: 0,
                ..viewport
            };
            for band in viewport.around(content.unwrap_or(empty)) {
                if let Some(band) = band.intersect(visible) {
                    gl.scissor(band.left, band.bottom, band.width, band.height);
                    gl.clear(glow::COLOR_BUFFER_BIT);
                }
            }
            gl.scissor(visible.left, visible.bottom, visible.width, visible.height);
            let (Some(c), Some(local)) = (content, self.content) else {
                return;
            };
            let window = window_framebuffer(gl);
            gl.bind_framebuffer(glow::READ_FRAMEBUFFER, Some(target.framebuffer));
            gl.blit_framebuffer(
                local.left,
                local.bottom,
                local.left + local.width,
                local.bottom + local.height,
                c.left,
                c.bottom,
                c.left + c.width,
                c.bottom + c.height,
                glow::COLOR_BUFFER_BIT,
                glow::NEAREST,
            );
            gl.bind_framebuffer(glow::READ_FRAMEBUFFER, None);
            gl.bind_framebuffer(glow::DRAW_FRAMEBUFFER, window);
        }
    }

    pub(crate) fn destroy(self, gl: &glow::Context) {
        if let Some(t) = self.target {
            t.destroy(gl);
        }
    }
}

/// The framebuffer egui draws the window into (restored after drawing offscreen). In the
/// browser that is the canvas's default framebuffer (`None`), and glow's WebGL backend cannot
/// map a bound object back to its own handles (it panics), so it is not asked there.
fn window_framebuffer(gl: &glow::Context) -> Option<glow::Framebuffer> {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = gl;
        None
    }
    #[cfg(not(target_arch = "wasm32"))]
    // SAFETY: plain query on a current context.
    unsafe {
        gl.get_parameter_framebuffer(glow::FRAMEBUFFER_BINDING)
    }
}

impl CacheTarget {
    fn new(gl: &glow::Context, width: i32, height: i32) -> Result<Self, String> {
        // SAFETY: creates and binds objects of this context; deleted in `destroy` (or here on
        // failure).
        unsafe {
            let window = window_framebuffer(gl);
            let framebuffer = gl.create_framebuffer()?;
            let color = gl.create_renderbuffer()?;
            let depth = gl.create_renderbuffer()?;
            gl.bind_renderbuffer(glow::RENDERBUFFER, Some(color));
            gl.renderbuffer_storage(glow::RENDERBUFFER, glow::RGBA8, width, height);
            gl.bind_renderbuffer(glow::RENDERBUFFER, Some(depth));
            gl.renderbuffer_storage(glow::RENDERBUFFER, glow::DEPTH_COMPONENT24, width, height);
            gl.bind_renderbuffer(glow::RENDERBUFFER, None);
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(framebuffer));
            gl.framebuffer_renderbuffer(
                glow::FRAMEBUFFER,
                glow::COLOR_ATTACHMENT0,
                glow::RENDERBUFFER,
                Some(color),
            );
            gl.framebuffer_renderbuffer(
                glow::FRAMEBUFFER,
                glow::DEPTH_ATTACHMENT,
                glow::RENDERBUFFER,
                Some(depth),
            );
            let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
            gl.bind_framebuffer(glow::FRAMEBUFFER, window);
            let target = Self {
                framebuffer,
                color,
                depth,
                width,
                height,
            };
            if status == glow::FRAMEBUFFER_COMPLETE {
                Ok(target)
            } else {
                target.destroy(gl);
                Err(format!(
                    "offscreen framebuffer incomplete (status {status:#x})"
                ))
            }
        }
    }

    fn destroy(self, gl: &glow::Context) {
        // SAFETY: objects of this context, deleted once (consumed).
        unsafe {
            gl.delete_framebuffer(self.framebuffer);
            gl.delete_renderbuffer(self.color);
            gl.delete_renderbuffer(self.depth);
        }
    }
}

/// Set up the 3D state inside a paint callback: scissor to the visible part of the viewport,
/// clear depth there and colour to `clear_rgb` (`None`: the caller covers every pixel itself,
/// as [`SceneCache::blit`] does; a clear of part of the window costs a software rasteriser
/// about as much per pixel as filling it), depth test on, blending off. Returns `false` (and
/// changes nothing) when nothing of the viewport is visible. Pair with [`end_3d`].
pub(crate) fn begin_3d(
    gl: &glow::Context,
    info: &eframe::egui::PaintCallbackInfo,
    version: ShaderVersion,
    clear_rgb: Option<Vec3>,
) -> bool {
    let viewport = PixelRect::from_egui(&info.viewport_in_pixels());
    let clip = PixelRect::from_egui(&info.clip_rect_in_pixels());
    let Some(visible) = viewport.intersect(clip) else {
        return false;
    };
    // SAFETY: state changes only (module docs).
    unsafe {
        gl.enable(glow::SCISSOR_TEST);
        gl.scissor(visible.left, visible.bottom, visible.width, visible.height);
        gl.disable(glow::BLEND);
        gl.disable(glow::CULL_FACE);
        gl.enable(glow::DEPTH_TEST);
        gl.depth_func(glow::LEQUAL);
        gl.depth_mask(true);
        gl.clear_depth_f32(1.0);
        if let Some(c) = clear_rgb {
            gl.clear_color(c.x, c.y, c.z, 1.0);
            gl.clear(glow::COLOR_BUFFER_BIT | glow::DEPTH_BUFFER_BIT);
        } else {
            gl.clear(glow::DEPTH_BUFFER_BIT);
        }
        if !version.is_embedded() {
            gl.enable(PROGRAM_POINT_SIZE);
            gl.enable(POINT_SPRITE);
            // Core profiles reject GL_POINT_SPRITE (always on there): drop that error so egui's
            // error check after the callback stays quiet.
            drain_errors(gl);
        }
    }
    true
}

/// Read and drop pending GL errors (bounded: a lost context reports one forever).
fn drain_errors(gl: &glow::Context) {
    for _ in 0..8 {
        // SAFETY: plain query (module docs).
        if unsafe { gl.get_error() } == glow::NO_ERROR {
            break;
        }
    }
}

/// Enable or disable depth writes and testing for overlays drawn on top (depth test off).
pub(crate) fn set_depth_test(gl: &glow::Context, on: bool) {
    // SAFETY: state change only.
    unsafe {
        if on {
            gl.enable(glow::DEPTH_TEST);
        } else {
            gl.disable(glow::DEPTH_TEST);
        }
    }
}

/// Cull back faces (on) for a closed, consistently wound mesh ([`crate::render::mesh::Mesh::is_closed`]),
/// or draw both sides (off, the state `begin_3d` leaves). `reflected`: the model matrix has a
/// negative determinant, which turns counter-clockwise faces clockwise on screen.
pub(crate) fn set_back_face_culling(gl: &glow::Context, on: bool, reflected: bool) {
    // SAFETY: state change only.
    unsafe {
        if on {
            gl.enable(glow::CULL_FACE);
            gl.cull_face(glow::BACK);
            gl.front_face(if reflected { glow::CW } else { glow::CCW });
        } else {
            gl.disable(glow::CULL_FACE);
            gl.front_face(glow::CCW);
        }
    }
}

/// Stages of the planar shadow (see `DeviceGpu::paint`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ShadowStage {
    /// Darken with the flattened model: blended, depth written and tested with `LESS`, so of
    /// its coplanar triangles only the first per pixel darkens it.
    Darken,
    /// Back to normal opaque drawing.
    Off,
}

/// Set the GL state for a [`ShadowStage`].
pub(crate) fn set_shadow_stage(gl: &glow::Context, stage: ShadowStage) {
    // SAFETY: state changes only.
    unsafe {
        match stage {
            ShadowStage::Darken => {
                gl.color_mask(true, true, true, true);
                gl.depth_mask(true);
                gl.depth_func(glow::LESS);
                gl.enable(glow::BLEND);
                gl.blend_func(glow::ONE, glow::ONE_MINUS_SRC_ALPHA);
            }
            ShadowStage::Off => {
                gl.color_mask(true, true, true, true);
                gl.depth_mask(true);
                gl.depth_func(glow::LEQUAL);
                gl.disable(glow::BLEND);
            }
        }
    }
}

/// Translucent drawing for ghost models (`on`): blended with premultiplied alpha, depth tested
/// but not written; `false` goes back to opaque drawing.
pub(crate) fn set_ghost_stage(gl: &glow::Context, on: bool) {
    // SAFETY: state changes only.
    unsafe {
        if on {
            gl.depth_mask(false);
            gl.enable(glow::BLEND);
            gl.blend_func(glow::ONE, glow::ONE_MINUS_SRC_ALPHA);
        } else {
            gl.depth_mask(true);
            gl.disable(glow::BLEND);
        }
    }
}

/// Restore the state egui's painter expects after [`begin_3d`]: depth test off, blending on
/// (egui's premultiplied blend function), no VAO/program/array buffer bound, scissor back to
/// the clip rectangle. (`egui_glow` also re-applies its own state after every callback; this
/// keeps us correct even if it stops doing so.)
pub(crate) fn end_3d(
    gl: &glow::Context,
    info: &eframe::egui::PaintCallbackInfo,
    version: ShaderVersion,
) {
    let clip = PixelRect::from_egui(&info.clip_rect_in_pixels());
    // SAFETY: state changes only.
    unsafe {
        gl.disable(glow::DEPTH_TEST);
        gl.depth_mask(true);
        gl.depth_func(glow::LESS);
        gl.color_mask(true, true, true, true);
        gl.enable(glow::BLEND);
        gl.blend_equation_separate(glow::FUNC_ADD, glow::FUNC_ADD);
        gl.blend_func_separate(
            glow::ONE,
            glow::ONE_MINUS_SRC_ALPHA,
            glow::ONE_MINUS_DST_ALPHA,
            glow::ONE,
        );
        gl.bind_vertex_array(None);
        gl.use_program(None);
        gl.bind_buffer(glow::ARRAY_BUFFER, None);
        if !version.is_embedded() {
            gl.disable(PROGRAM_POINT_SIZE);
            gl.disable(POINT_SPRITE);
            drain_errors(gl);
        }
        gl.enable(glow::SCISSOR_TEST);
        gl.scissor(
            clip.left,
            clip.bottom,
            clip.width.max(0),
            clip.height.max(0),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prelude_fits_each_glsl_dialect() {
        let es3 = prelude(ShaderVersion::Es300, true);
        assert!(es3.starts_with("#version 300 es\n") && es3.contains("precision highp float;"));
        assert!(es3.contains("out vec4 out_color;"));
        let gl140 = prelude(ShaderVersion::Gl140, false);
        assert!(gl140.starts_with("#version 140\n") && !gl140.contains("precision"));
        assert!(prelude(ShaderVersion::Es100, true).contains("gl_FragColor"));
    }
}
