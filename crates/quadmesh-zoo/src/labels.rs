//! Segmentation labels of the final mesh, recomputed from the implicit field.
//!
//! Simplification does not say which raw faces a final face came from, so
//! the labels of the final mesh are computed from the creature's field:
//!
//! * **Faces.** A face's part is the part of the primitive nearest to its
//!   centroid (mapped back into the field's frame), see
//!   [`Field::part_at`]. Then one smoothing pass: a face whose part appears
//!   on none of its edge-neighbours takes the most frequent neighbour part
//!   (the smallest part id on ties). All faces are updated from the labels
//!   before the pass, so the result does not depend on face order.
//! * **Edges.** An edge between two faces of the same part gets that part.
//!   An edge between two parts gets the one whose nearest primitive is closer
//!   to the edge midpoint (the part of the edge's first face on ties), so it
//!   is always the label of one of its two faces.

use glam::{DAffine3, DVec3};
use quadmesh_core::Mesh;

use crate::field::Field;
use crate::parts::Part;

/// The part of every face of `mesh`, in face order. `to_field` maps mesh
/// coordinates into the field's frame.
pub fn face_labels(mesh: &Mesh, field: &Field, to_field: &DAffine3) -> Vec<Part> {
    let mut slot = vec![usize::MAX; mesh.face_capacity()];
    let mut raw = Vec::with_capacity(mesh.num_faces());
    for f in mesh.faces() {
        slot[f.index()] = raw.len();
        let (mut c, mut n) = (DVec3::ZERO, 0.0);
        for v in mesh.face_vertices(f) {
            c += mesh.position(v);
            n += 1.0;
        }
        let p = to_field.transform_point3(c / n);
        raw.push(field.part_at(p).unwrap_or(Part::Body));
    }
    let mut out = raw.clone();
    for (k, f) in mesh.faces().enumerate() {
        let mut count = [0u32; Part::ALL.len()];
        let mut same = false;
        for h in mesh.face_halfedges(f) {
            if let Some(g) = mesh.face_of(h.twin()) {
                let part = raw[slot[g.index()]];
                same |= part == raw[k];
                count[part.id() as usize] += 1;
            }
        }
        if !same {
            let best = (0..count.len()).fold(0, |b, i| if count[i] > count[b] { i } else { b });
            if count[best] > 0 {
                out[k] = Part::ALL[best];
            }
        }
    }
    out
}

/// The part of every edge of `mesh`, in edge order, from the face parts
/// (`face_parts` in face order, as from [`face_labels`]).
pub fn edge_labels(
    mesh: &Mesh,
    field: &Field,
    to_field: &DAffine3,
    face_parts: &[Part],
) -> Vec<Part> {
    let mut slot = vec![usize::MAX; mesh.face_capacity()];
    for (k, f) in mesh.faces().enumerate() {
        slot[f.index()] = k;
    }
    let part_of = |f: Option<quadmesh_core::FaceId>| f.map(|f| face_parts[slot[f.index()]]);
    mesh.edges()
        .map(|e| {
            let [f0, f1] = mesh.edge_faces(e);
            match (part_of(f0), part_of(f1)) {
                (Some(a), Some(b)) if a != b => {
                    let [v0, v1] = mesh.edge_vertices(e);
                    let m =
                        to_field.transform_point3(0.5 * (mesh.position(v0) + mesh.position(v1)));
                    if part_distance(field, b, m) < part_distance(field, a, m) {
                        b
                    } else {
                        a
                    }
                }
                (Some(a), _) | (None, Some(a)) => a,
                (None, None) => Part::Body,
            }
        })
        .collect()
}

/// Smallest distance from `p` to a primitive of `part`.
fn part_distance(field: &Field, part: Part, p: DVec3) -> f64 {
    field
        .primitives
        .iter()
        .filter(|q| q.part == part)
        .map(|q| q.shape.distance(p))
        .fold(f64::INFINITY, f64::min)
}
