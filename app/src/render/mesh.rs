//! Triangle meshes for the 3D views: the procedural circuit board (the default device model),
//! user models from Wavefront OBJ files, and the small primitives (boxes, arrows, spheres) the
//! views are built from.
//!
//! Frame: a device model is given in the body frame, x forward, y right, z down (so the top of
//! the board faces `-z`). Colours are linear RGB in `[0, 1]`; the shaders apply the display
//! gamma.

mod obj;

pub use obj::{MAX_OBJ_BYTES, MAX_OBJ_TRIANGLES, MAX_OBJ_VERTICES, ObjError};

use glam::{Mat3, Quat, Vec3};

/// A triangle mesh with per-vertex normals and colours, in the body frame (metres or any unit;
/// the view scales it to fit).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<glam::Vec3>,
    /// Vertex normals (unit).
    pub normals: Vec<glam::Vec3>,
    /// Vertex colours, linear RGB.
    pub colors: Vec<glam::Vec3>,
    /// Triangle indices into the vertex arrays.
    pub indices: Vec<u32>,
}

/// Colours of the procedural board, linear RGB.
mod palette {
    use glam::Vec3;
    pub const PCB: Vec3 = Vec3::new(0.012, 0.16, 0.045);
    pub const PCB_EDGE: Vec3 = Vec3::new(0.05, 0.22, 0.08);
    pub const CHIP: Vec3 = Vec3::new(0.018, 0.018, 0.022);
    pub const CHIP_MARK: Vec3 = Vec3::new(0.45, 0.45, 0.45);
    pub const METAL: Vec3 = Vec3::new(0.62, 0.63, 0.66);
    pub const GOLD: Vec3 = Vec3::new(0.83, 0.58, 0.18);
    pub const HEADER: Vec3 = Vec3::new(0.02, 0.02, 0.02);
    pub const SILK: Vec3 = Vec3::new(0.9, 0.9, 0.86);
    pub const CAP: Vec3 = Vec3::new(0.42, 0.28, 0.13);
    pub const RESISTOR: Vec3 = Vec3::new(0.03, 0.03, 0.03);
    pub const LED: Vec3 = Vec3::new(0.9, 0.05, 0.02);
    pub const CRYSTAL: Vec3 = Vec3::new(0.7, 0.7, 0.72);
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Whether the mesh is closed and consistently wound: every edge between two vertex
    /// *positions* is used as often from a to b as from b to a (a union of closed surfaces,
    /// each with its triangles counter-clockwise seen from outside, as every shape built here
    /// is; faces may have their own vertices for flat normals). Only such a mesh may be drawn
    /// with back faces culled: each pixel it covers shows a front face. An open surface, a
    /// file with mixed winding or degenerate indices gives `false`.
    pub fn is_closed(&self) -> bool {
        use std::collections::HashMap;
        if self.indices.is_empty() || !self.indices.len().is_multiple_of(3) {
            return false;
        }
        // Vertex index → id of its position (bit-exact: shared corners are computed alike).
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let mut position_id = Vec::with_capacity(self.positions.len());
        for p in &self.positions {
            let key = p.to_array().map(f32::to_bits);
            let next = u32::try_from(ids.len()).unwrap_or(u32::MAX);
            position_id.push(*ids.entry(key).or_insert(next));
        }
        // Balance of each undirected edge: +1 for a→b, −1 for b→a (a < b).
        let mut balance: HashMap<(u32, u32), i64> = HashMap::new();
        for tri in self.indices.chunks_exact(3) {
            let Some(v) = tri
                .iter()
                .map(|&i| position_id.get(i as usize).copied())
                .collect::<Option<Vec<u32>>>()
            else {
                return false;
            };
            for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
                if a == b {
                    continue; // a degenerate edge bounds nothing
                }
                let (key, sign) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
                *balance.entry(key).or_insert(0) += sign;
            }
        }
        balance.values().all(|&b| b == 0)
    }

    /// True if there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.indices.len() < 3 || self.positions.is_empty()
    }

    /// Append `other`, offsetting its indices.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.colors.extend_from_slice(&other.colors);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Apply a linear map (rotation, scale) then a translation to every vertex; normals are
    /// transformed with the inverse transpose and renormalised.
    pub fn transform(&mut self, linear: Mat3, translation: Vec3) {
        let normal_from = if linear.determinant().abs() > 1e-12 {
            linear.inverse().transpose()
        } else {
            Mat3::IDENTITY
        };
        for p in &mut self.positions {
            *p = linear * *p + translation;
        }
        for n in &mut self.normals {
            *n = (normal_from * *n).normalize_or_zero();
        }
        if linear.determinant() < 0.0 {
            // A reflection flips the winding; keep triangles counter-clockwise.
            for tri in self.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
    }

    /// Axis-aligned bounds `(min, max)` of the vertices, or `None` when there are none (or
    /// none finite).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.positions.iter().copied().filter(|p| p.is_finite());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Centre the bounding box on the origin and scale the largest extent to 1.
    /// Returns `false` (and leaves the mesh alone) if the mesh has no finite extent.
    pub fn normalize_to_unit(&mut self) -> bool {
        let Some((lo, hi)) = self.bounds() else {
            return false;
        };
        let extent = (hi - lo).max_element();
        if !(extent.is_finite() && extent > 0.0) {
            return false;
        }
        let centre = (lo + hi) * 0.5;
        let s = 1.0 / extent;
        for p in &mut self.positions {
            *p = (*p - centre) * s;
        }
        true
    }

    /// Make the mesh safe to upload whatever its fields hold: equal array lengths (missing
    /// normals are computed, missing colours default to grey), non-finite vertices zeroed,
    /// triangles with out-of-range indices dropped.
    #[must_use]
    pub fn repaired(mut self) -> Mesh {
        let n = self.positions.len();
        for p in &mut self.positions {
            if !p.is_finite() {
                *p = Vec3::ZERO;
            }
        }
        self.indices.truncate(self.indices.len() / 3 * 3);
        let mut kept = Vec::with_capacity(self.indices.len());
        for tri in self.indices.chunks_exact(3) {
            if tri.iter().all(|&i| (i as usize) < n) {
                kept.extend_from_slice(tri);
            }
        }
        self.indices = kept;
        if self.normals.len() != n || self.normals.iter().any(|v| !v.is_finite()) {
            self.normals = smooth_normals(&self.positions, &self.indices);
        }
        if self.colors.len() != n {
            self.colors.resize(n, Vec3::splat(0.6));
        }
        for c in &mut self.colors {
            *c = if c.is_finite() {
                c.clamp(Vec3::ZERO, Vec3::ONE)
            } else {
                Vec3::splat(0.6)
            };
        }
        self
    }

    /// Parse a Wavefront OBJ file (see [`ObjError`] for what is rejected): `v` (optionally with
    /// `r g b` vertex colours), `vn` and `f` are used; `vt`, `o`, `g`, `s`, `usemtl`, `mtllib`,
    /// `l`, `p` and unknown statements are ignored. Polygons are fan-triangulated; normals the
    /// file lacks are computed (smooth within 40° creases, flat across sharper edges). The
    /// result is centred and scaled to unit size. Never panics.
    pub fn from_obj_bytes(bytes: &[u8]) -> Result<Mesh, ObjError> {
        obj::parse(bytes)
    }

    /// An axis-aligned box from `min` to `max` with flat normals (24 vertices).
    pub fn cuboid(min: Vec3, max: Vec3, color: Vec3) -> Mesh {
        let mut m = Mesh::default();
        // (normal, the two in-plane axes such that u × v = normal)
        let faces = [
            (Vec3::X, Vec3::Y, Vec3::Z),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::Z, Vec3::X),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::Y, Vec3::X),
        ];
        let centre = (min + max) * 0.5;
        let half = (max - min) * 0.5;
        for (n, u, v) in faces {
            let base = m.positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let local = n + u * su + v * sv;
                m.positions.push(centre + local * half);
                m.normals.push(n);
                m.colors.push(color);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        m
    }

    /// A closed cylinder along +x from `x0` to `x1` with `radius` and `segments` sides.
    pub fn cylinder_x(x0: f32, x1: f32, radius: f32, segments: u32, color: Vec3) -> Mesh {
        Self::lathe_x(
            &[(x0, 0.0), (x0, radius), (x1, radius), (x1, 0.0)],
            segments,
            color,
        )
    }

    /// A cone along +x with its base (`radius`) at `x0` and its tip at `x1`.
    pub fn cone_x(x0: f32, x1: f32, radius: f32, segments: u32, color: Vec3) -> Mesh {
        Self::lathe_x(&[(x0, 0.0), (x0, radius), (x1, 0.0)], segments, color)
    }

    /// A surface of revolution around the x axis through the profile `(x, r)`; each profile
    /// segment gets its own (flat-in-profile, smooth-around) normals.
    fn lathe_x(profile: &[(f32, f32)], segments: u32, color: Vec3) -> Mesh {
        let mut m = Mesh::default();
        let segments = segments.max(3);
        for w in profile.windows(2) {
            let ((xa, ra), (xb, rb)) = (w[0], w[1]);
            let (dx, dr) = (xb - xa, rb - ra);
            // Outward normal of the profile segment in the (x, r) plane.
            let (nx, nr) = {
                let len = (dx * dx + dr * dr).sqrt().max(1e-9);
                (-dr / len, dx / len)
            };
            let base = m.positions.len() as u32;
            for k in 0..=segments {
                let phi = k as f32 / segments as f32 * std::f32::consts::TAU;
                let (s, c) = phi.sin_cos();
                for (x, r) in [(xa, ra), (xb, rb)] {
                    m.positions.push(Vec3::new(x, r * c, r * s));
                    m.normals.push(Vec3::new(nx, nr * c, nr * s));
                    m.colors.push(color);
                }
            }
            for k in 0..segments {
                let a = base + 2 * k;
                // Winding chosen so the normal (above) is the front side.
                m.indices
                    .extend_from_slice(&[a, a + 2, a + 1, a + 1, a + 2, a + 3]);
            }
        }
        m
    }

    /// An arrow along +x from the origin of total `length`.
    pub fn arrow_x(length: f32, shaft_radius: f32, color: Vec3) -> Mesh {
        let head = (length * 0.22).max(shaft_radius * 4.0).min(length * 0.5);
        let mut m = Self::cylinder_x(0.0, length - head, shaft_radius, 16, color);
        m.append(&Self::cone_x(
            length - head,
            length,
            shaft_radius * 2.6,
            20,
            color,
        ));
        m
    }

    /// A UV sphere of `radius` centred at the origin.
    pub fn sphere(radius: f32, stacks: u32, slices: u32, color: Vec3) -> Mesh {
        let (stacks, slices) = (stacks.max(2), slices.max(3));
        let mut m = Mesh::default();
        for i in 0..=stacks {
            let theta = i as f32 / stacks as f32 * std::f32::consts::PI;
            for j in 0..=slices {
                let phi = j as f32 / slices as f32 * std::f32::consts::TAU;
                let n = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                m.positions.push(n * radius);
                m.normals.push(n);
                m.colors.push(color);
            }
        }
        let row = slices + 1;
        for i in 0..stacks {
            for j in 0..slices {
                let a = i * row + j;
                // Counter-clockwise seen from outside.
                m.indices
                    .extend_from_slice(&[a, a + row, a + 1, a + 1, a + row, a + row + 1]);
            }
        }
        m
    }

    /// A flat polygon (convex, counter-clockwise seen from `normal`'s side), one colour, two
    /// sided: the back is its own triangles, wound the other way with the normal reversed, so
    /// that the polygon is a closed (zero-thickness) surface that back-face culling draws from
    /// either side ([`Mesh::is_closed`]).
    fn flat_polygon(points: &[Vec3], normal: Vec3, color: Vec3) -> Mesh {
        let mut m = Mesh::default();
        let n = points.len() as u32;
        for side_normal in [normal, -normal] {
            for &p in points {
                m.positions.push(p);
                m.normals.push(side_normal);
                m.colors.push(color);
            }
        }
        for k in 1..n.saturating_sub(1) {
            m.indices.extend_from_slice(&[0, k, k + 1]);
            m.indices.extend_from_slice(&[n, n + k + 1, n + k]);
        }
        m
    }

    /// The default device model: a small green sensor board, 1.0 long (x, forward) by 0.62
    /// wide (y), components on its top (`-z`) face, a row of header pins along the +y edge, a
    /// USB connector at the back (-x) and a silkscreen arrow pointing +x. Unit size, centred.
    pub fn circuit_board() -> Mesh {
        use palette::{
            CAP, CHIP, CHIP_MARK, CRYSTAL, GOLD, HEADER, LED, METAL, PCB, PCB_EDGE, RESISTOR, SILK,
        };
        const L: f32 = 1.0;
        const W: f32 = 0.62;
        const T: f32 = 0.05;
        let top = -T / 2.0; // z of the top face (z down)
        let mut m = Mesh::default();
        // The board: core slab plus a slightly lighter edge band so the outline reads.
        m.append(&Mesh::cuboid(
            Vec3::new(-L / 2.0, -W / 2.0, top),
            Vec3::new(L / 2.0, W / 2.0, T / 2.0),
            PCB,
        ));
        for (x0, x1, y0, y1) in [
            (-L / 2.0, L / 2.0, -W / 2.0, -W / 2.0 + 0.012),
            (-L / 2.0, L / 2.0, W / 2.0 - 0.012, W / 2.0),
        ] {
            m.append(&Mesh::cuboid(
                Vec3::new(x0, y0, top - 0.001),
                Vec3::new(x1, y1, top),
                PCB_EDGE,
            ));
        }
        let on_top = |m: &mut Mesh, cx: f32, cy: f32, sx: f32, sy: f32, h: f32, c: Vec3| {
            m.append(&Mesh::cuboid(
                Vec3::new(cx - sx / 2.0, cy - sy / 2.0, top - h),
                Vec3::new(cx + sx / 2.0, cy + sy / 2.0, top),
                c,
            ));
        };
        // Microcontroller (QFP) with pins on four sides and a pin-1 dot.
        let (mcx, mcy, ms) = (-0.06, -0.05, 0.2);
        on_top(&mut m, mcx, mcy, ms, ms, 0.03, CHIP);
        on_top(
            &mut m,
            mcx - ms * 0.33,
            mcy - ms * 0.33,
            0.025,
            0.025,
            0.0305,
            CHIP_MARK,
        );
        for k in 0..8 {
            let off = -ms * 0.4 + k as f32 * ms * 0.8 / 7.0;
            for (px, py, sx, sy) in [
                (mcx + off, mcy - ms / 2.0 - 0.012, 0.009, 0.024),
                (mcx + off, mcy + ms / 2.0 + 0.012, 0.009, 0.024),
                (mcx - ms / 2.0 - 0.012, mcy + off, 0.024, 0.009),
                (mcx + ms / 2.0 + 0.012, mcy + off, 0.024, 0.009),
            ] {
                on_top(&mut m, px, py, sx, sy, 0.006, METAL);
            }
        }
        // The IMU: a small LGA package, with a silkscreen frame.
        let (ix, iy) = (0.2, -0.05);
        on_top(&mut m, ix, iy, 0.09, 0.09, 0.018, CHIP);
        on_top(
            &mut m,
            ix - 0.028,
            iy - 0.028,
            0.012,
            0.012,
            0.0185,
            CHIP_MARK,
        );
        for (cx, cy, sx, sy) in [
            (ix, iy - 0.06, 0.12, 0.006),
            (ix, iy + 0.06, 0.12, 0.006),
            (ix - 0.06, iy, 0.006, 0.12),
            (ix + 0.06, iy, 0.006, 0.12),
        ] {
            on_top(&mut m, cx, cy, sx, sy, 0.001, SILK);
        }
        // Magnetometer chip and a crystal.
        on_top(&mut m, 0.2, 0.12, 0.07, 0.05, 0.014, CHIP);
        on_top(&mut m, -0.06, 0.14, 0.09, 0.035, 0.025, CRYSTAL);
        // Passives: capacitors and resistors with metal end caps.
        let passives = [
            (0.07, -0.2, true, CAP),
            (0.12, -0.2, true, RESISTOR),
            (0.17, -0.2, true, CAP),
            (0.3, 0.07, false, CAP),
            (0.3, -0.16, false, RESISTOR),
            (-0.24, 0.0, false, CAP),
            (-0.24, -0.1, false, RESISTOR),
            (0.07, 0.06, true, CAP),
        ];
        for (cx, cy, along_y, c) in passives {
            let (sx, sy) = if along_y {
                (0.022, 0.04)
            } else {
                (0.04, 0.022)
            };
            on_top(&mut m, cx, cy, sx, sy, 0.014, c);
            let (ex, ey) = if along_y { (0.0, 0.017) } else { (0.017, 0.0) };
            for s in [-1.0, 1.0] {
                let (esx, esy) = if along_y {
                    (0.023, 0.008)
                } else {
                    (0.008, 0.023)
                };
                on_top(&mut m, cx + s * ex, cy + s * ey, esx, esy, 0.0145, METAL);
            }
        }
        // Status LED.
        on_top(&mut m, 0.38, -0.2, 0.03, 0.018, 0.012, LED);
        // Header row along the +y edge: plastic strip and gold pins, pads next to it.
        let pins = 10;
        let pitch = 0.075;
        let hy = W / 2.0 - 0.05;
        let hx0 = -(pins as f32 - 1.0) * pitch / 2.0;
        on_top(&mut m, 0.0, hy, pins as f32 * pitch, 0.06, 0.07, HEADER);
        for k in 0..pins {
            let px = hx0 + k as f32 * pitch;
            on_top(&mut m, px, hy, 0.016, 0.016, 0.16, GOLD);
            // Pin tails below the board.
            m.append(&Mesh::cuboid(
                Vec3::new(px - 0.008, hy - 0.008, T / 2.0),
                Vec3::new(px + 0.008, hy + 0.008, T / 2.0 + 0.05),
                GOLD,
            ));
        }
        // Mounting holes as gold pads in the four corners.
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let (cx, cy) = (sx * (L / 2.0 - 0.05), sy * (W / 2.0 - 0.05));
            if sy > 0.0 {
                continue; // the header row is on this side
            }
            on_top(&mut m, cx, cy, 0.05, 0.05, 0.002, GOLD);
            on_top(&mut m, cx, cy, 0.022, 0.022, 0.0025, Vec3::splat(0.01));
        }
        // USB connector at the back edge (-x), overhanging a little.
        m.append(&Mesh::cuboid(
            Vec3::new(-L / 2.0 - 0.03, -0.06, top - 0.045),
            Vec3::new(-L / 2.0 + 0.1, 0.06, top),
            METAL,
        ));
        m.append(&Mesh::cuboid(
            Vec3::new(-L / 2.0 - 0.031, -0.045, top - 0.032),
            Vec3::new(-L / 2.0 - 0.02, 0.045, top - 0.013),
            Vec3::splat(0.03),
        ));
        // Silkscreen arrow marking +x near the front edge.
        let z = top - 0.0012;
        let up = Vec3::NEG_Z;
        let (ax0, ax1, ay) = (0.3, 0.46, 0.1);
        m.append(&Mesh::flat_polygon(
            // Counter-clockwise seen from above (-z).
            &[
                Vec3::new(ax0, ay + 0.012, z),
                Vec3::new(ax1 - 0.05, ay + 0.012, z),
                Vec3::new(ax1 - 0.05, ay - 0.012, z),
                Vec3::new(ax0, ay - 0.012, z),
            ],
            up,
            SILK,
        ));
        m.append(&Mesh::flat_polygon(
            &[
                Vec3::new(ax1, ay, z),
                Vec3::new(ax1 - 0.06, ay - 0.04, z),
                Vec3::new(ax1 - 0.06, ay + 0.04, z),
            ],
            up,
            SILK,
        ));
        m.normalize_to_unit();
        m
    }

    /// The mesh rotated by `rotation` (about the origin).
    #[must_use]
    pub fn rotated(mut self, rotation: Quat) -> Mesh {
        self.transform(Mat3::from_quat(rotation), Vec3::ZERO);
        self
    }
}

/// Area-weighted smooth vertex normals for an indexed triangle list (indices must be valid).
pub(crate) fn smooth_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if let (Some(pa), Some(pb), Some(pc)) =
            (positions.get(a), positions.get(b), positions.get(c))
        {
            let n = (*pb - *pa).cross(*pc - *pa);
            if n.is_finite() {
                for i in [a, b, c] {
                    normals[i] += n;
                }
            }
        }
    }
    for n in &mut normals {
        *n = n.normalize_or(Vec3::NEG_Z);
    }
    normals
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_consistent(m: &Mesh) {
        let n = m.positions.len();
        assert_eq!(m.normals.len(), n);
        assert_eq!(m.colors.len(), n);
        assert_eq!(m.indices.len() % 3, 0);
        assert!(m.indices.iter().all(|&i| (i as usize) < n));
        assert!(m.positions.iter().all(|p| p.is_finite()));
        assert!(m.normals.iter().all(|v| (v.length() - 1.0).abs() < 1e-3));
    }

    #[test]
    fn circuit_board_is_unit_sized_flat_and_consistent() {
        let m = Mesh::circuit_board();
        check_consistent(&m);
        assert!(m.triangle_count() > 500);
        let (lo, hi) = m.bounds().expect("has vertices");
        let ext = hi - lo;
        assert!((ext.max_element() - 1.0).abs() < 1e-5);
        assert!(
            ext.x > ext.y && ext.y > ext.z * 2.0,
            "long in x, flat in z: {ext}"
        );
        assert!(((lo + hi) * 0.5).length() < 1e-5);
    }

    #[test]
    fn closed_meshes_are_told_from_open_and_mixed_ones() {
        assert!(Mesh::circuit_board().is_closed(), "the default model");
        let cube = Mesh::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::ONE);
        assert!(cube.is_closed());
        // One face removed: open.
        let mut open = cube.clone();
        open.indices.truncate(open.indices.len() - 6);
        assert!(!open.is_closed());
        // One triangle flipped: mixed winding.
        let mut mixed = cube.clone();
        mixed.indices.swap(1, 2);
        assert!(!mixed.is_closed());
        // Reflected (the winding is kept counter-clockwise by `transform`): still closed.
        let mut reflected = cube;
        reflected.transform(Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)), Vec3::ZERO);
        assert!(reflected.is_closed());
        assert!(!Mesh::default().is_closed());
    }

    #[test]
    fn cuboid_normals_point_outwards_and_winding_matches() {
        let m = Mesh::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::ONE);
        check_consistent(&m);
        for tri in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
            let face_n = (b - a).cross(c - a).normalize();
            assert!(face_n.dot(m.normals[tri[0] as usize]) > 0.99);
            assert!(face_n.dot(a) > 0.0, "outwards");
        }
    }

    #[test]
    fn lathe_winding_matches_normals() {
        for m in [
            Mesh::cylinder_x(0.0, 1.0, 0.2, 8, Vec3::ONE),
            Mesh::cone_x(0.0, 1.0, 0.2, 8, Vec3::ONE),
            Mesh::sphere(1.0, 8, 8, Vec3::ONE),
        ] {
            check_consistent(&m);
            for tri in m.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
                let face_n = (b - a).cross(c - a);
                if face_n.length() > 1e-6 {
                    let vn = m.normals[tri[0] as usize] + m.normals[tri[1] as usize];
                    assert!(face_n.dot(vn) >= 0.0);
                }
            }
        }
    }

    #[test]
    fn repaired_fixes_any_field_combination() {
        let m = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::splat(f32::NAN)],
            normals: vec![],
            colors: vec![Vec3::splat(2.0)],
            indices: vec![0, 1, 2, 0, 1, 99, 3],
        }
        .repaired();
        check_consistent(&m);
        assert_eq!(m.indices, vec![0, 1, 2]);
        assert_eq!(m.colors[0], Vec3::ONE);
    }

    #[test]
    fn reflection_keeps_winding_front_facing() {
        let mut m = Mesh::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::ONE);
        m.transform(Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)), Vec3::ZERO);
        for tri in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
            let face_n = (b - a).cross(c - a).normalize();
            assert!(face_n.dot(m.normals[tri[0] as usize]) > 0.99);
        }
    }
}
