//! Two optional channels that place each edge in the whole shape (not in the paper).
//!
//! The paper's 7 channels are local: the dihedral angle says how the surface bends at the
//! edge, the 4 angles and 2 ratios how the two quads are shaped, which depends on the mesher
//! as much as on the surface. Nothing tells the network where on the shape an edge lies. A
//! cup and a vase bend alike everywhere locally; where the bending happens relative to the
//! whole shape differs. Per edge, in the rows of [`Mesh::edges`](quadmesh_core::Mesh::edges):
//!
//! - channel 0, **radial distance**: `|m - c| / R`, the distance of the edge's midpoint `m`
//!   from the surface's centroid `c` over the surface's RMS radius `R`;
//! - channel 1, **radial alignment**: the cosine between the edge's normal and `m - c`
//!   (1: the surface faces away from the centre there, -1: towards it, as inside a cup).
//!
//! `c` is the area-weighted mean of the face centroids, `R` the square root of the
//! area-weighted mean of `|centroid - c|²`; a face's area and normal come from its vector
//! area (half the sum of `p_i x p_{i+1}` over its corners, the quad's cross product of its
//! diagonals halved). The edge's normal is the sum of its faces' unit normals. Both channels
//! are invariant to translation, rotation, reflection, uniform scale, vertex relabelling and
//! face order, and because `c` and `R` are area-weighted they hardly change with the
//! tessellation of the same surface. The sign of the alignment follows the surface's
//! orientation; it is made outward by the sign of the signed volume the faces enclose seen
//! from `c`, so a closed mesh and its flipped (or mirrored) copy give the same rows. An open
//! surface gets the orientation whose volume seen from `c` is positive; a mesh whose volume
//! is zero to within rounding (a flat one, or an open one symmetric about `c`) has no
//! outward side, and its alignment is the unsigned `|cos|`, which a rigid motion's rounding
//! cannot flip.
//!
//! Degenerate geometry reads as neutral values, so the output is always finite: a mesh with
//! zero area uses the vertex mean as `c`; a zero `R` gives distance 1 everywhere; a zero
//! normal or a midpoint at `c` (to within rounding) gives alignment 0. Distances are clamped to
//! [`RADIAL_DISTANCE_MAX`].

use glam::DVec3;
use quadmesh_core::Mesh;

/// Number of radial channels per edge.
pub const NUM_RADIAL: usize = 2;

/// Names of the radial channels, in order.
pub const RADIAL_NAMES: [&str; NUM_RADIAL] = ["radial_distance", "radial_alignment"];

/// Radial distances (in RMS radii) are clamped to `[0, RADIAL_DISTANCE_MAX]`.
pub const RADIAL_DISTANCE_MAX: f64 = 16.0;

/// The radial channels of every edge, `E x 2` row-major (see the module documentation).
#[must_use]
pub fn radial(mesh: &Mesh) -> Vec<f32> {
    let mut out = Vec::new();
    radial_into(mesh, &mut out);
    out
}

/// Radii below this fraction of the mesh's extent (its farthest vertex from the centre) are
/// taken as zero: the distance channel then reads the neutral 1.
const RADIUS_NOISE: f64 = 1e-9;

/// [`radial`] into a reused buffer (cleared first).
pub fn radial_into(mesh: &Mesh, out: &mut Vec<f32>) {
    out.clear();
    out.reserve(NUM_RADIAL * mesh.num_edges());
    let frame = ShapeFrame::new(mesh);
    let p = mesh.positions();
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        let m = 0.5 * (p[a.index()] + p[b.index()]);
        let d = m - frame.centre;
        let distance = if frame.radius > 0.0 && frame.radius.is_finite() {
            (d.length() / frame.radius).clamp(0.0, RADIAL_DISTANCE_MAX)
        } else {
            1.0
        };
        let n = frame.edge_normal(mesh, e);
        // A midpoint at the centre (to within the same noise as the radius) has no radial
        // direction: normalising the noise of a rigid motion would give any alignment.
        let radial = if d.length() > RADIUS_NOISE * frame.extent {
            d.try_normalize()
        } else {
            None
        };
        let alignment = match (n.try_normalize(), radial) {
            (Some(n), Some(d)) if frame.oriented => (frame.outward * n.dot(d)).clamp(-1.0, 1.0),
            (Some(n), Some(d)) => n.dot(d).abs().min(1.0),
            _ => 0.0,
        };
        let distance = if distance.is_finite() { distance } else { 1.0 };
        let alignment = if alignment.is_finite() {
            alignment
        } else {
            0.0
        };
        out.push(distance as f32);
        out.push(alignment as f32);
    }
}

/// What the radial and ball channels measure against (module docs): per face slot its
/// centroid and twice its vector area, the area-weighted centre, the RMS radius (0 when it is
/// rounding noise), the extent and the outward sign.
pub(crate) struct ShapeFrame {
    /// Per face slot: centroid and twice the vector area (zero for a deleted slot, which then
    /// adds nothing to any sum).
    pub(crate) faces: Vec<(DVec3, DVec3)>,
    /// The area-weighted mean of the face centroids (the vertex mean without area).
    pub(crate) centre: DVec3,
    /// The RMS radius, 0 when it is rounding noise against the extent.
    pub(crate) radius: f64,
    /// The farthest vertex from the centre.
    pub(crate) extent: f64,
    /// Whether the volume seen from the centre has a sign to trust.
    pub(crate) oriented: bool,
    /// `1` or `-1`: the sign that makes the faces' normals point outward (when `oriented`).
    pub(crate) outward: f64,
}

impl ShapeFrame {
    pub(crate) fn new(mesh: &Mesh) -> Self {
        let p = mesh.positions();
        let mut faces = vec![(DVec3::ZERO, DVec3::ZERO); mesh.face_capacity()];
        let (mut area_sum, mut weighted) = (0.0f64, DVec3::ZERO);
        for f in mesh.faces() {
            let (mut vec_area2, mut sum, mut n) = (DVec3::ZERO, DVec3::ZERO, 0usize);
            let (mut first, mut last) = (None, DVec3::ZERO);
            for v in mesh.face_vertices(f) {
                let a = p[v.index()];
                if first.is_none() {
                    first = Some(a);
                } else {
                    vec_area2 += last.cross(a);
                }
                last = a;
                sum += a;
                n += 1;
            }
            if let Some(a) = first {
                vec_area2 += last.cross(a);
            }
            let centroid = sum / n.max(1) as f64;
            let area = 0.5 * vec_area2.length();
            area_sum += area;
            weighted += centroid * area;
            faces[f.index()] = (centroid, vec_area2);
        }
        let centre = if area_sum > 0.0 {
            weighted / area_sum
        } else {
            let n = mesh.num_vertices().max(1) as f64;
            mesh.vertices().map(|v| p[v.index()]).sum::<DVec3>() / n
        };
        // RMS radius and the signed volume seen from the centre (times 6), both translation
        // invariant (the volume of an open surface too, being taken from `centre`).
        let (mut m2, mut volume6) = (0.0f64, 0.0f64);
        for &(c, a2) in &faces {
            let d = c - centre;
            m2 += 0.5 * a2.length() * d.length_squared();
            volume6 += d.dot(a2);
        }
        // A radius that is rounding noise against the mesh's own extent (every face centroid
        // at the centre: a single face, or faces placed symmetrically) is no radius: dividing
        // by it would turn the noise of a rigid motion into distances anywhere in [0, 16].
        let extent = mesh
            .vertices()
            .map(|v| (p[v.index()] - centre).length())
            .fold(0.0f64, f64::max);
        let radius = if area_sum > 0.0 && (m2 / area_sum).sqrt() > RADIUS_NOISE * extent {
            (m2 / area_sum).sqrt()
        } else {
            0.0
        };
        // A volume that is rounding noise against radius times area has no sign to trust.
        let area2: f64 = faces.iter().map(|(_, a2)| a2.length()).sum();
        let oriented = volume6.abs() > RADIUS_NOISE * radius * area2;
        let outward = if volume6 < 0.0 { -1.0 } else { 1.0 };
        ShapeFrame {
            faces,
            centre,
            radius,
            extent,
            oriented,
            outward,
        }
    }

    /// The edge's normal: the sum of its faces' unit normals, as the faces are oriented (not
    /// yet made outward).
    pub(crate) fn edge_normal(&self, mesh: &Mesh, e: quadmesh_core::EdgeId) -> DVec3 {
        mesh.edge_faces(e)
            .into_iter()
            .flatten()
            .map(|f| self.faces[f.index()].1.normalize_or_zero())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadmesh_core::testing::cube_sphere;

    fn rows(mesh: &Mesh) -> Vec<[f32; 2]> {
        radial(mesh).chunks_exact(2).map(|r| [r[0], r[1]]).collect()
    }

    #[test]
    fn cube_edges_are_equidistant_and_face_outward() {
        let mesh = cube_sphere(1, false).mesh();
        let r = rows(&mesh);
        assert_eq!(r.len(), mesh.num_edges());
        // Face centroids of the cube [-1, 1]^3 lie 1 from its centre, edge midpoints sqrt(2).
        let want = 2f64.sqrt();
        for [d, a] in r {
            assert!((f64::from(d) - want).abs() < 1e-6, "{d}");
            assert!((f64::from(a) - 1.0).abs() < 1e-6, "{a}");
        }
    }
}
