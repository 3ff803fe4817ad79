//! Triangle meshes for the device model: the procedural circuit board and user OBJ files.

/// A triangle mesh with per-vertex normals and colours, in the body frame (metres or any unit;
/// the view scales it to fit).
#[derive(Clone, Debug, Default)]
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
