//! Geometric quality of a mesh: degeneracies that are topologically valid
//! but that later stages (features, simplification) must know about.

use crate::ids::{EdgeId, FaceId};
use crate::mesh::Mesh;

/// Geometry figures of a mesh. Degenerate geometry is accepted by
/// construction and reported here.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QualityReport {
    /// Faces whose area is below `1e-12` times the squared bounding-box diagonal.
    pub zero_area_faces: Vec<FaceId>,
    /// Edges whose endpoints coincide (length below `1e-12` times the diagonal).
    pub zero_length_edges: Vec<EdgeId>,
    /// Smallest corner angle over all faces, in radians.
    pub min_corner_angle: f64,
    /// Largest corner angle over all faces, in radians.
    pub max_corner_angle: f64,
    /// Share of faces that are not convex (some corner turns the other way
    /// about the face normal).
    pub non_convex_share: f64,
    /// Bounding-box diagonal length.
    pub diagonal: f64,
}

/// Compute the [`QualityReport`] of a mesh.
pub fn quality_report(mesh: &Mesh) -> QualityReport {
    let diag = mesh
        .bounding_box()
        .map(|(lo, hi)| (hi - lo).length())
        .unwrap_or(0.0);
    let eps_len = 1e-12 * diag.max(f64::MIN_POSITIVE);
    let eps_area = eps_len * eps_len.max(1e-12 * diag);
    let mut rep = QualityReport {
        diagonal: diag,
        min_corner_angle: f64::INFINITY,
        max_corner_angle: 0.0,
        ..Default::default()
    };
    let mut non_convex = 0usize;
    let mut corners = Vec::with_capacity(8);
    for f in mesh.faces() {
        corners.clear();
        corners.extend(mesh.face_vertices(f).map(|v| mesh.position(v)));
        let n = corners.len();
        // Newell normal: robust for non-planar polygons.
        let mut normal = glam::DVec3::ZERO;
        for i in 0..n {
            let (a, b) = (corners[i], corners[(i + 1) % n]);
            normal += a.cross(b);
        }
        if normal.length() * 0.5 <= eps_area {
            rep.zero_area_faces.push(f);
        }
        let mut convex = true;
        for i in 0..n {
            let p = corners[i];
            let a = corners[(i + n - 1) % n] - p;
            let b = corners[(i + 1) % n] - p;
            let (la, lb) = (a.length(), b.length());
            if la > 0.0 && lb > 0.0 {
                let ang = (a.dot(b) / (la * lb)).clamp(-1.0, 1.0).acos();
                rep.min_corner_angle = rep.min_corner_angle.min(ang);
                rep.max_corner_angle = rep.max_corner_angle.max(ang);
            }
            if b.cross(a).dot(normal) < 0.0 {
                convex = false;
            }
        }
        if !convex {
            non_convex += 1;
        }
    }
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        if (mesh.position(a) - mesh.position(b)).length() <= eps_len {
            rep.zero_length_edges.push(e);
        }
    }
    if !rep.min_corner_angle.is_finite() {
        rep.min_corner_angle = 0.0;
    }
    rep.non_convex_share = if mesh.num_faces() == 0 {
        0.0
    } else {
        non_convex as f64 / mesh.num_faces() as f64
    };
    rep
}
