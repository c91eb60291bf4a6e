//! Geometric quality of a mesh: degeneracies that are topologically valid
//! but that later stages (features, simplification) must know about.

use std::collections::HashMap;

use crate::ids::{EdgeId, FaceId, VertexId};
use crate::mesh::Mesh;

/// Geometry figures of a mesh. Degenerate geometry is accepted by
/// construction and reported here.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QualityReport {
    /// Faces whose area is below `1e-12` times the squared bounding-box diagonal.
    pub zero_area_faces: Vec<FaceId>,
    /// Edges whose endpoints coincide (length below `1e-12` times the diagonal).
    pub zero_length_edges: Vec<EdgeId>,
    /// Vertices that coincide with a vertex of lower id (closer than `1e-12`
    /// times the diagonal), whether or not an edge joins them: each is paired
    /// with the lowest such vertex.
    pub coincident_vertices: Vec<[VertexId; 2]>,
    /// Smallest corner angle over all faces, in radians.
    pub min_corner_angle: f64,
    /// Largest corner angle over all faces, in radians (interior angle about
    /// the face normal, so a reflex corner of a non-convex face counts as
    /// more than pi).
    pub max_corner_angle: f64,
    /// Share of faces that are not convex (some corner turns the other way
    /// about the face normal).
    pub non_convex_share: f64,
    /// Bounding-box diagonal length.
    pub diagonal: f64,
}

/// The corner-angle figures of a mesh (as in [`QualityReport`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerAngles {
    /// Smallest corner angle over all faces, in radians (0 without faces).
    pub min: f64,
    /// Largest corner angle over all faces, in radians.
    pub max: f64,
    /// Share of faces that are not convex.
    pub non_convex_share: f64,
}

/// The corner-angle figures of [`quality_report`] alone, without its
/// searches for degenerate edges and coincident vertices.
pub fn corner_angles(mesh: &Mesh) -> CornerAngles {
    face_pass(mesh, None)
}

/// One pass over the faces: the corner angles, and the faces of area at most
/// `zero_area.0` pushed on `zero_area.1` when given.
fn face_pass(mesh: &Mesh, mut zero_area: Option<(f64, &mut Vec<FaceId>)>) -> CornerAngles {
    let mut angles = CornerAngles {
        min: f64::INFINITY,
        max: 0.0,
        non_convex_share: 0.0,
    };
    let mut non_convex = 0usize;
    let mut corners = Vec::with_capacity(8);
    for f in mesh.faces() {
        corners.clear();
        corners.extend(mesh.face_vertices(f).map(|v| mesh.position(v)));
        let n = corners.len();
        let normal = newell_normal(&corners);
        if let Some((eps_area, out)) = zero_area.as_mut()
            && normal.length() * 0.5 <= *eps_area
        {
            out.push(f);
        }
        let mut convex = true;
        for i in 0..n {
            let p = corners[i];
            let a = corners[(i + n - 1) % n] - p;
            let b = corners[(i + 1) % n] - p;
            let (la, lb) = (a.length(), b.length());
            let reflex = b.cross(a).dot(normal) < 0.0;
            if la > 0.0 && lb > 0.0 {
                // Interior angle: a reflex corner measures more than pi.
                let mut ang = (a.dot(b) / (la * lb)).clamp(-1.0, 1.0).acos();
                if reflex {
                    ang = std::f64::consts::TAU - ang;
                }
                angles.min = angles.min.min(ang);
                angles.max = angles.max.max(ang);
            }
            if reflex {
                convex = false;
            }
        }
        if !convex {
            non_convex += 1;
        }
    }
    if !angles.min.is_finite() {
        angles.min = 0.0;
    }
    angles.non_convex_share = if mesh.num_faces() == 0 {
        0.0
    } else {
        non_convex as f64 / mesh.num_faces() as f64
    };
    angles
}

/// Compute the [`QualityReport`] of a mesh.
pub fn quality_report(mesh: &Mesh) -> QualityReport {
    let diag = mesh
        .bounding_box()
        .map(|(lo, hi)| (hi - lo).length())
        .unwrap_or(0.0);
    // Relative thresholds; when every vertex coincides (diagonal 0) only
    // exact zeros count.
    let eps_len = 1e-12 * diag;
    let eps_area = 1e-12 * diag * diag;
    let mut zero_area_faces = Vec::new();
    let angles = face_pass(mesh, Some((eps_area, &mut zero_area_faces)));
    let zero_length_edges = mesh
        .edges()
        .filter(|&e| {
            let [a, b] = mesh.edge_vertices(e);
            (mesh.position(a) - mesh.position(b)).length() <= eps_len
        })
        .collect();
    QualityReport {
        zero_area_faces,
        zero_length_edges,
        coincident_vertices: coincident_vertices(mesh, eps_len),
        min_corner_angle: angles.min,
        max_corner_angle: angles.max,
        non_convex_share: angles.non_convex_share,
        diagonal: diag,
    }
}

/// Pairs `[first, v]` of vertices closer than `eps` (`first` the lowest such
/// id), found through a hash grid of cell size `eps`: linear time, since few
/// points more than `eps` apart fit in one cell.
fn coincident_vertices(mesh: &Mesh, eps: f64) -> Vec<[VertexId; 2]> {
    let Some((lo, _)) = mesh.bounding_box() else {
        return Vec::new();
    };
    let cell_size = if eps > 0.0 { eps } else { 1.0 };
    // `as i64` saturates, so even non-finite positions cannot panic here.
    let cell = |v: VertexId| ((mesh.position(v) - lo) / cell_size).floor().as_i64vec3();
    let mut grid: HashMap<glam::I64Vec3, Vec<VertexId>> = HashMap::new();
    let mut out = Vec::new();
    for v in mesh.vertices() {
        let c = cell(v);
        let p = mesh.position(v);
        let mut first: Option<VertexId> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = c.saturating_add(glam::I64Vec3::new(dx, dy, dz));
                    let Some(list) = grid.get(&key) else {
                        continue;
                    };
                    // Lists hold ids in increasing order: the first match
                    // is the cell's lowest.
                    if let Some(&u) = list
                        .iter()
                        .find(|&&u| (mesh.position(u) - p).length() <= eps)
                        && first.is_none_or(|w| u < w)
                    {
                        first = Some(u);
                    }
                }
            }
        }
        if let Some(u) = first {
            out.push([u, v]);
        }
        grid.entry(c).or_default().push(v);
    }
    out
}

/// The Newell normal of a polygon (robust for non-planar polygons; twice its
/// vector area), taken relative to the first corner so that far-away meshes
/// keep their precision. Zero for fewer than three corners.
pub(crate) fn newell_normal(corners: &[glam::DVec3]) -> glam::DVec3 {
    let n = corners.len();
    let Some(&origin) = corners.first() else {
        return glam::DVec3::ZERO;
    };
    let mut normal = glam::DVec3::ZERO;
    for i in 0..n {
        let (a, b) = (corners[i] - origin, corners[(i + 1) % n] - origin);
        normal += a.cross(b);
    }
    normal
}

/// The area of face `f`: half the length of its Newell normal (the area of a
/// planar polygon; for a non-planar quad, the area of its projection on the
/// plane that maximises it, which is at most the sum of its two triangles'
/// areas on either diagonal).
pub fn face_area(mesh: &Mesh, f: FaceId) -> f64 {
    let mut corners: Vec<glam::DVec3> = Vec::with_capacity(8);
    corners.extend(mesh.face_vertices(f).map(|v| mesh.position(v)));
    0.5 * newell_normal(&corners).length()
}

/// The centroid of face `f`: the mean of its corners.
pub fn face_centroid(mesh: &Mesh, f: FaceId) -> glam::DVec3 {
    let (mut c, mut n) = (glam::DVec3::ZERO, 0.0);
    for v in mesh.face_vertices(f) {
        c += mesh.position(v);
        n += 1.0;
    }
    c / n
}
