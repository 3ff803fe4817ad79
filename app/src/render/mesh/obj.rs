//! A small, defensive Wavefront OBJ reader (geometry only).
//!
//! Used statements: `v x y z [w]` or `v x y z r g b` (vertex colours, as `MeshLab` writes them),
//! `vn x y z`, `f` with corners `v`, `v/vt`, `v//vn` or `v/vt/vn` (1-based, negative = relative
//! to the end). Everything else (`vt`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p`, unknown
//! keywords, comments) is ignored. A trailing `\` joins a line with the next. Limits bound
//! memory and time; every error names the 1-based line.

use std::collections::HashMap;

use glam::Vec3;

use super::Mesh;

/// Largest accepted file, bytes.
pub const MAX_OBJ_BYTES: usize = 128 * 1024 * 1024;
/// Most `v` (and, separately, `vn`) statements accepted.
pub const MAX_OBJ_VERTICES: usize = 2_000_000;
/// Most triangles (after fan triangulation) accepted.
pub const MAX_OBJ_TRIANGLES: usize = 2_000_000;
/// Most corners in one face.
const MAX_FACE_CORNERS: usize = 1024;
/// Faces meeting at a vertex at a larger angle than this get separate (flat) normals.
const CREASE_COS: f32 = 0.766; // cos 40°
/// Above this many faces around one vertex, its normal is plain smooth (keeps time linear).
const MAX_CREASE_VALENCE: usize = 64;
/// Colour of models without vertex colours, linear RGB.
const DEFAULT_COLOR: Vec3 = Vec3::new(0.5, 0.55, 0.6);

/// Why an OBJ file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjError {
    /// The file exceeds [`MAX_OBJ_BYTES`].
    #[error("model file is {bytes} bytes; at most {max} are accepted")]
    TooLarge {
        /// File size.
        bytes: usize,
        /// The limit.
        max: usize,
    },
    /// More vertices or normals than [`MAX_OBJ_VERTICES`].
    #[error("line {line}: more than {max} vertices")]
    TooManyVertices {
        /// 1-based line number.
        line: usize,
        /// The limit.
        max: usize,
    },
    /// More triangles than [`MAX_OBJ_TRIANGLES`].
    #[error("line {line}: more than {max} triangles")]
    TooManyTriangles {
        /// 1-based line number.
        line: usize,
        /// The limit.
        max: usize,
    },
    /// A number could not be read.
    #[error("line {line}: `{token}` is not a number")]
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// The offending text.
        token: String,
    },
    /// A number is NaN or infinite.
    #[error("line {line}: `{token}` is not a finite number")]
    NotFinite {
        /// 1-based line number.
        line: usize,
        /// The offending text.
        token: String,
    },
    /// A `v` or `vn` line has fewer than three coordinates.
    #[error("line {line}: `{keyword}` needs 3 coordinates, found {found}")]
    MissingCoordinates {
        /// 1-based line number.
        line: usize,
        /// `v` or `vn`.
        keyword: &'static str,
        /// How many were present.
        found: usize,
    },
    /// A face corner is not of the form `v`, `v/vt`, `v//vn` or `v/vt/vn`.
    #[error("line {line}: face corner `{token}` is malformed")]
    BadFaceCorner {
        /// 1-based line number.
        line: usize,
        /// The offending text.
        token: String,
    },
    /// A face has fewer than 3 or more than 1024 corners.
    #[error("line {line}: a face needs 3 to {max} corners, found {found}")]
    BadFaceSize {
        /// 1-based line number.
        line: usize,
        /// How many were present.
        found: usize,
        /// The limit.
        max: usize,
    },
    /// A face refers to a vertex or normal that does not exist (yet).
    #[error("line {line}: {what} index {index} is out of range (1..={count} or -1..=-{count})")]
    IndexOutOfRange {
        /// 1-based line number.
        line: usize,
        /// "vertex" or "normal".
        what: &'static str,
        /// The index as written.
        index: i64,
        /// How many were defined before this line.
        count: usize,
    },
    /// The file has no faces (points and lines are not drawn).
    #[error("the file has no faces (found {vertices} vertices)")]
    NoFaces {
        /// How many `v` lines were read.
        vertices: usize,
    },
    /// All the used vertices are in one point, so the model cannot be scaled to unit size.
    #[error("the model has no extent (all its vertices coincide)")]
    Degenerate,
}

/// One face corner: position index and optional normal index (0-based, resolved).
#[derive(Clone, Copy)]
struct Corner {
    v: u32,
    vn: Option<u32>,
}

pub(super) fn parse(bytes: &[u8]) -> Result<Mesh, ObjError> {
    if bytes.len() > MAX_OBJ_BYTES {
        return Err(ObjError::TooLarge {
            bytes: bytes.len(),
            max: MAX_OBJ_BYTES,
        });
    }
    let mut positions: Vec<Vec3> = Vec::new();
    let mut colors: Vec<Option<Vec3>> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    // Triangles as corners.
    let mut triangles: Vec<[Corner; 3]> = Vec::new();
    let mut face: Vec<Corner> = Vec::new();

    let mut joined = String::new();
    let mut joined_from = 0_usize;
    for (idx, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = idx + 1;
        let text = String::from_utf8_lossy(raw);
        let text = text.trim_end_matches('\r');
        if joined.is_empty() {
            joined_from = line_no;
        }
        if let Some(head) = text.strip_suffix('\\') {
            joined.push_str(head);
            joined.push(' ');
            continue;
        }
        joined.push_str(text);
        let line = std::mem::take(&mut joined);
        let line_no = joined_from;
        let content = line.split('#').next().unwrap_or_default();
        let mut tokens = content.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                if positions.len() >= MAX_OBJ_VERTICES {
                    return Err(ObjError::TooManyVertices {
                        line: line_no,
                        max: MAX_OBJ_VERTICES,
                    });
                }
                let mut vals = [0.0_f32; 6];
                let mut found = 0;
                for tok in tokens {
                    let x = parse_f32(tok, line_no)?;
                    if found < vals.len() {
                        vals[found] = x;
                    }
                    found += 1;
                }
                if found < 3 {
                    return Err(ObjError::MissingCoordinates {
                        line: line_no,
                        keyword: "v",
                        found,
                    });
                }
                positions.push(Vec3::new(vals[0], vals[1], vals[2]));
                colors
                    .push((found >= 6).then(|| {
                        Vec3::new(vals[3], vals[4], vals[5]).clamp(Vec3::ZERO, Vec3::ONE)
                    }));
            }
            "vn" => {
                if normals.len() >= MAX_OBJ_VERTICES {
                    return Err(ObjError::TooManyVertices {
                        line: line_no,
                        max: MAX_OBJ_VERTICES,
                    });
                }
                let mut vals = [0.0_f32; 3];
                let mut found = 0;
                for tok in tokens {
                    let x = parse_f32(tok, line_no)?;
                    if found < 3 {
                        vals[found] = x;
                    }
                    found += 1;
                }
                if found < 3 {
                    return Err(ObjError::MissingCoordinates {
                        line: line_no,
                        keyword: "vn",
                        found,
                    });
                }
                normals.push(Vec3::from_array(vals));
            }
            "f" => {
                face.clear();
                for tok in tokens {
                    if face.len() >= MAX_FACE_CORNERS {
                        return Err(ObjError::BadFaceSize {
                            line: line_no,
                            found: face.len() + 1,
                            max: MAX_FACE_CORNERS,
                        });
                    }
                    face.push(parse_corner(tok, line_no, positions.len(), normals.len())?);
                }
                if face.len() < 3 {
                    return Err(ObjError::BadFaceSize {
                        line: line_no,
                        found: face.len(),
                        max: MAX_FACE_CORNERS,
                    });
                }
                if triangles.len() + face.len() - 2 > MAX_OBJ_TRIANGLES {
                    return Err(ObjError::TooManyTriangles {
                        line: line_no,
                        max: MAX_OBJ_TRIANGLES,
                    });
                }
                for k in 1..face.len() - 1 {
                    triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            // Texture coordinates, groups, objects, smoothing, materials, lines, points and
            // anything unknown carry nothing we draw.
            _ => {}
        }
    }
    if triangles.is_empty() {
        return Err(ObjError::NoFaces {
            vertices: positions.len(),
        });
    }
    build_mesh(&positions, &colors, &normals, &triangles)
}

fn parse_f32(tok: &str, line: usize) -> Result<f32, ObjError> {
    let x: f32 = tok.parse().map_err(|_| ObjError::BadNumber {
        line,
        token: truncated(tok),
    })?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ObjError::NotFinite {
            line,
            token: truncated(tok),
        })
    }
}

/// Long garbage tokens are cut so error messages stay one line.
fn truncated(tok: &str) -> String {
    const MAX: usize = 40;
    if tok.chars().count() > MAX {
        let mut s: String = tok.chars().take(MAX).collect();
        s.push('…');
        s
    } else {
        tok.to_owned()
    }
}

fn parse_corner(
    tok: &str,
    line: usize,
    v_count: usize,
    vn_count: usize,
) -> Result<Corner, ObjError> {
    let bad = || ObjError::BadFaceCorner {
        line,
        token: truncated(tok),
    };
    let mut parts = tok.split('/');
    let v_text = parts.next().ok_or_else(bad)?;
    let vt_text = parts.next();
    let vn_text = parts.next();
    if parts.next().is_some() {
        return Err(bad());
    }
    // `vt` is ignored, but must be empty or an integer when present.
    if let Some(t) = vt_text
        && !t.is_empty()
        && t.parse::<i64>().is_err()
    {
        return Err(bad());
    }
    let v = resolve(v_text, line, v_count, "vertex").map_err(|e| e.unwrap_or_else(bad))?;
    let vn = match vn_text {
        None | Some("") => None,
        Some(t) => Some(resolve(t, line, vn_count, "normal").map_err(|e| e.unwrap_or_else(bad))?),
    };
    Ok(Corner { v, vn })
}

/// Resolve a 1-based or negative OBJ index against `count` defined items. `Err(None)` means
/// the text is not an integer.
fn resolve(
    text: &str,
    line: usize,
    count: usize,
    what: &'static str,
) -> Result<u32, Option<ObjError>> {
    let index: i64 = text.parse().map_err(|_| None)?;
    let out_of_range = || {
        Some(ObjError::IndexOutOfRange {
            line,
            what,
            index,
            count,
        })
    };
    let count_i = count as i64;
    let zero_based = if index > 0 && index <= count_i {
        index - 1
    } else if index < 0 && -index <= count_i {
        count_i + index
    } else {
        return Err(out_of_range());
    };
    u32::try_from(zero_based).map_err(|_| out_of_range())
}

fn build_mesh(
    positions: &[Vec3],
    colors: &[Option<Vec3>],
    normals: &[Vec3],
    triangles: &[[Corner; 3]],
) -> Result<Mesh, ObjError> {
    // Face normals (unnormalised: length = 2 × area, used as weights).
    let face_normals: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| positions[k.v as usize]);
            let n = (b - a).cross(c - a);
            if n.is_finite() { n } else { Vec3::ZERO }
        })
        .collect();

    // Faces around each position (CSR), only needed for corners without a normal.
    let needs_computed = triangles.iter().flatten().any(|c| c.vn.is_none());
    let (offsets, incident) = if needs_computed {
        let mut counts = vec![0_u32; positions.len() + 1];
        for t in triangles {
            for c in t {
                counts[c.v as usize + 1] += 1;
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut incident = vec![0_u32; counts[positions.len()] as usize];
        for (f, t) in triangles.iter().enumerate() {
            for c in t {
                let slot = &mut fill[c.v as usize];
                incident[*slot as usize] = f as u32;
                *slot += 1;
            }
        }
        (counts, incident)
    } else {
        (Vec::new(), Vec::new())
    };

    let mut mesh = Mesh::default();
    let mut index_of: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        let own = face_normals[f].normalize_or_zero();
        for c in t {
            let n = if let Some(i) = c.vn {
                normals[i as usize].normalize_or(own)
            } else {
                let (lo, hi) = (
                    offsets[c.v as usize] as usize,
                    offsets[c.v as usize + 1] as usize,
                );
                let around = &incident[lo..hi];
                let sum: Vec3 = if around.len() > MAX_CREASE_VALENCE {
                    around.iter().map(|&g| face_normals[g as usize]).sum()
                } else {
                    around
                        .iter()
                        .map(|&g| face_normals[g as usize])
                        .filter(|gn| gn.normalize_or_zero().dot(own) >= CREASE_COS)
                        .sum()
                };
                sum.normalize_or(if own == Vec3::ZERO { Vec3::NEG_Z } else { own })
            };
            let key = (c.v, n.to_array().map(f32::to_bits));
            let next = mesh.positions.len() as u32;
            let idx = *index_of.entry(key).or_insert_with(|| {
                mesh.positions.push(positions[c.v as usize]);
                mesh.normals.push(n);
                mesh.colors
                    .push(colors[c.v as usize].unwrap_or(DEFAULT_COLOR));
                next
            });
            mesh.indices.push(idx);
        }
    }
    if !mesh.normalize_to_unit() {
        return Err(ObjError::Degenerate);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: &str = "\
# a unit cube, quads, no normals
o cube
mtllib cube.mtl
v 0 0 0
v 2 0 0
v 2 2 0
v 0 2 0
v 0 0 2
v 2 0 2
v 2 2 2
v 0 2 2
vt 0 0
usemtl red
s off
g sides
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
";

    fn parse_str(s: &str) -> Result<Mesh, ObjError> {
        Mesh::from_obj_bytes(s.as_bytes())
    }

    #[test]
    fn cube_quads_are_fan_triangulated_with_flat_normals_and_unit_size() {
        let m = parse_str(CUBE).expect("valid cube");
        assert_eq!(m.triangle_count(), 12);
        // 40° creases: every corner of a cube keeps its face's normal → 24 vertices.
        assert_eq!(m.positions.len(), 24);
        let (lo, hi) = m.bounds().expect("vertices");
        assert!((lo - Vec3::splat(-0.5)).length() < 1e-6);
        assert!((hi - Vec3::splat(0.5)).length() < 1e-6);
        for tri in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
            let face = (b - a).cross(c - a).normalize();
            for &k in tri {
                assert!(m.normals[k as usize].dot(face) > 0.999);
            }
            assert!(face.dot(a) > 0.0, "outward winding in this file");
        }
    }

    #[test]
    fn all_corner_forms_negative_indices_and_given_normals() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 2\nvt 0 0\n\
                   f 1/1/1 2//1 3/1\nf -3 -1 -2\n";
        let m = parse_str(obj).expect("valid");
        assert_eq!(m.triangle_count(), 2);
        // The given normal is normalised; all normals point +z here.
        assert!(m.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
    }

    #[test]
    fn smooth_normals_on_a_gentle_surface() {
        // Two triangles with a 20° fold share the edge vertices' normals.
        let z = (10.0_f32).to_radians().tan();
        let obj =
            format!("v 0 0 0\nv 1 0 {z}\nv 1 1 {z}\nv -1 0 {z}\nv -1 1 {z}\nf 1 2 3\nf 1 5 4\n");
        let m = parse_str(&obj).expect("valid");
        let at_origin: Vec<Vec3> = m
            .positions
            .iter()
            .zip(&m.normals)
            .filter(|(p, _)| p.x.abs() < 1e-6)
            .map(|(_, n)| *n)
            .collect();
        assert_eq!(at_origin.len(), 1, "shared smooth vertex");
    }

    #[test]
    fn vertex_colours_w_and_continuation_lines() {
        let obj = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 1.0\nf 1 \\\n 2 3\n";
        let m = parse_str(obj).expect("valid");
        assert_eq!(m.triangle_count(), 1);
        assert!(m.colors.contains(&Vec3::X));
        assert!(m.colors.contains(&Vec3::Y));
        assert!(m.colors.contains(&DEFAULT_COLOR));
    }

    #[test]
    fn crlf_comments_and_unknown_statements() {
        let obj = "# hi\r\nv 0 0 0 # trailing\r\nv 1 0 0\r\nv 0 1 0\r\nl 1 2\r\np 1\r\n\
                   curv 0 1 1 2\r\nf 1 2 3\r\n";
        assert_eq!(parse_str(obj).expect("valid").triangle_count(), 1);
    }

    #[test]
    fn errors_name_the_line() {
        let cases: &[(&str, ObjError)] = &[
            (
                "v 0 0 0\nv 1 x 0\n",
                ObjError::BadNumber {
                    line: 2,
                    token: "x".into(),
                },
            ),
            (
                "v 0 0\n",
                ObjError::MissingCoordinates {
                    line: 1,
                    keyword: "v",
                    found: 2,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
                ObjError::IndexOutOfRange {
                    line: 4,
                    what: "vertex",
                    index: 4,
                    count: 3,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
                ObjError::IndexOutOfRange {
                    line: 4,
                    what: "vertex",
                    index: 0,
                    count: 3,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n",
                ObjError::IndexOutOfRange {
                    line: 4,
                    what: "vertex",
                    index: -4,
                    count: 3,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2 3\n",
                ObjError::IndexOutOfRange {
                    line: 4,
                    what: "normal",
                    index: 1,
                    count: 0,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nf 1 2\n",
                ObjError::BadFaceSize {
                    line: 3,
                    found: 2,
                    max: MAX_FACE_CORNERS,
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n",
                ObjError::BadFaceCorner {
                    line: 4,
                    token: "1/2/3/4".into(),
                },
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf a 2 3\n",
                ObjError::BadFaceCorner {
                    line: 4,
                    token: "a".into(),
                },
            ),
            (
                "v nan 0 0\n",
                ObjError::NotFinite {
                    line: 1,
                    token: "nan".into(),
                },
            ),
            ("v 0 0 0\nv 1 1 1\n", ObjError::NoFaces { vertices: 2 }),
            ("", ObjError::NoFaces { vertices: 0 }),
            ("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", ObjError::Degenerate),
        ];
        for (input, want) in cases {
            assert_eq!(parse_str(input).as_ref(), Err(want), "input {input:?}");
        }
        // Messages are readable and carry the line.
        let msg = parse_str("v 0 0 0\nv 1 x 0\n")
            .expect_err("bad")
            .to_string();
        assert_eq!(msg, "line 2: `x` is not a number");
    }

    #[test]
    fn index_forward_reference_is_an_error_not_a_panic() {
        let e = parse_str("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").expect_err("forward ref");
        assert!(matches!(e, ObjError::IndexOutOfRange { line: 1, .. }));
    }

    #[test]
    fn huge_index_and_long_token_do_not_panic() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n";
        assert!(matches!(
            parse_str(obj),
            Err(ObjError::BadFaceCorner { line: 4, .. })
        ));
        let long = format!("v {} 0 0\n", "9".repeat(5000));
        assert!(matches!(parse_str(&long), Err(ObjError::NotFinite { .. })));
        let long = format!("v {} 0 0\n", "z".repeat(5000));
        let e = parse_str(&long).expect_err("garbage").to_string();
        assert!(e.len() < 100, "{e}");
    }

    #[test]
    fn face_corner_limit() {
        let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
        for _ in 0..=MAX_FACE_CORNERS {
            obj.push_str(" 1");
        }
        assert!(matches!(
            parse_str(&obj),
            Err(ObjError::BadFaceSize { line: 4, .. })
        ));
    }

    #[test]
    fn garbage_bytes_never_panic() {
        // A deterministic pseudo-random byte soup plus OBJ-looking fragments.
        let mut state = 0x1234_5678_u32;
        let fragments: [&[u8]; 8] = [b"v ", b"f ", b"vn ", b"/", b"-", b"1", b" ", b"\n"];
        for round in 0..300 {
            let mut bytes = Vec::new();
            for _ in 0..(round % 97 + 5) {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                if state.is_multiple_of(3) {
                    bytes.push((state >> 8) as u8);
                } else {
                    bytes.extend_from_slice(fragments[(state >> 4) as usize % fragments.len()]);
                }
            }
            let _ = Mesh::from_obj_bytes(&bytes);
        }
        assert!(Mesh::from_obj_bytes(&[0xff, 0xfe, 0x00, b'\n', b'f']).is_err());
    }

    #[test]
    fn big_fan_around_one_vertex_stays_linear() {
        use std::fmt::Write as _;
        // 20k triangles around vertex 1: the valence cap keeps this fast.
        let n = 20_000;
        let mut obj = String::from("v 0 0 0\n");
        for k in 0..=n {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            let _ = writeln!(obj, "v {} {} 0.1", a.cos(), a.sin());
        }
        for k in 0..n {
            let _ = writeln!(obj, "f 1 {} {}", k + 2, k + 3);
        }
        let m = parse_str(&obj).expect("valid");
        assert_eq!(m.triangle_count(), n);
    }
}
