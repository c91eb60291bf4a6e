//! One Catmull-Clark subdivision step of a pure-quad mesh (Catmull and
//! Clark 1978): a smoothing refinement, unlike the midpoint split of
//! [`split_to_quads`], which adds the same vertices and quads but moves
//! nothing.
//!
//! The connectivity is exactly [`split_to_quads`]'s (every quad into 4
//! through its edge points and face point; `V' = V + E + F`, `E' = 2E + 4F`,
//! `F' = 4F`). The positions follow the standard rules:
//! - face point: the centroid of the face's corners;
//! - edge point: inside, the mean of the edge's two endpoints and the two
//!   adjacent face points; on the boundary, the edge's midpoint;
//! - vertex point: inside, `(F + 2R + (n - 3) P) / n` with `n` the valence,
//!   `F` the mean of the adjacent face points and `R` the mean of the
//!   incident edges' midpoints; on the boundary, the cubic B-spline rule of
//!   the boundary curve, `(P_prev + 6 P + P_next) / 8`.
//!
//! [`project_to_limit`] moves every vertex to where infinitely many such steps
//! would take it (the limit surface, which one step does not change), keeping
//! the connectivity: a smoothing without refinement. Inside, a vertex of
//! valence `n` goes to `(n^2 P + 4 sum(E) + sum(D)) / (n (n + 5))` with `E` its
//! edge neighbours and `D` the corners of its quads opposite it (Halstead,
//! Kass and DeRose 1993; `(16, 4, 1) / 36` on a regular grid, the bicubic
//! B-spline's limit mask); on the boundary, the boundary curve's cubic B-spline
//! limit, `(P_prev + 4 P + P_next) / 6`.

use glam::DVec3;
use quadmesh_core::{FaceId, Mesh, VertexId, Violation};

use crate::checked::CheckedQuads;
#[cfg(doc)]
use crate::quadrangulate::split_to_quads;
use crate::quadrangulate::{QuadrangulateError, split_prechecked};

/// Why a subdivision step failed. The input is never modified.
#[derive(Debug, thiserror::Error)]
pub enum SubdivideError {
    /// The input breaks a connectivity invariant.
    #[error("input mesh is invalid: {0}")]
    InvalidInput(#[source] Violation),
    /// A face of the input is not a quad.
    #[error("face {face} has {arity} corners, not 4")]
    NotQuad {
        /// The face.
        face: FaceId,
        /// Its number of corners.
        arity: usize,
    },
    /// The topological split failed.
    #[error(transparent)]
    Split(QuadrangulateError),
    /// The split made another number of vertices than `V + E + F` (a bug).
    #[error("the split made {found} vertices, not {expected}")]
    VertexCount {
        /// `V + E + F` of the input.
        expected: usize,
        /// Vertices of the split.
        found: usize,
    },
    /// A subdivided position is not finite (the input's coordinates are
    /// too large).
    #[error("subdivided position of vertex {vertex} is not finite")]
    NonFinite {
        /// The vertex of the output.
        vertex: VertexId,
    },
}

/// Refuses an input that breaks a connectivity invariant or has a face that
/// is not a quad.
fn check_quads(mesh: &Mesh) -> Result<(), SubdivideError> {
    mesh.check_connectivity()
        .map_err(SubdivideError::InvalidInput)?;
    for f in mesh.faces() {
        if mesh.quad_vertices(f).is_none() {
            let arity = mesh.face_arity(f);
            return Err(SubdivideError::NotQuad { face: f, arity });
        }
    }
    Ok(())
}

/// The sum of boundary vertex `v`'s two boundary neighbours: the head of the
/// boundary half-edge leaving `v` and the tail of the one entering it.
fn boundary_neighbours(mesh: &Mesh, v: VertexId) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for h in mesh.outgoing(v) {
        if mesh.is_boundary_halfedge(h) {
            sum += mesh.position(mesh.head(h));
        }
        if mesh.is_boundary_halfedge(h.twin()) {
            sum += mesh.position(mesh.head(h));
        }
    }
    sum
}

/// One Catmull-Clark step (see the module docs). The output vertex order is
/// [`split_to_quads`]'s: the input's live vertices (moved by the vertex
/// rule), then one edge point per live edge, then one face point per live
/// face, each in index order.
pub fn catmull_clark(mesh: &Mesh) -> Result<Mesh, SubdivideError> {
    catmull_clark_checked(mesh).map(CheckedQuads::into_mesh)
}

/// [`catmull_clark`], its output as a [`CheckedQuads`] token (for the
/// simplifier that follows it in a canonical re-tessellation). The output is
/// the split's, which passed the invariant checker, with only its positions
/// moved, so it is not checked again.
pub fn catmull_clark_checked(mesh: &Mesh) -> Result<CheckedQuads, SubdivideError> {
    check_quads(mesh)?;
    let mut out = split_prechecked(mesh).map_err(SubdivideError::Split)?;
    let mut face_dense = vec![u32::MAX; mesh.face_capacity()];
    let mut face_point = Vec::with_capacity(mesh.num_faces());
    for f in mesh.faces() {
        face_dense[f.index()] = face_point.len() as u32;
        let sum: DVec3 = mesh.face_vertices(f).map(|v| mesh.position(v)).sum();
        face_point.push(sum / 4.0);
    }
    let fp = |f: FaceId| face_point[face_dense[f.index()] as usize];
    let mut positions = Vec::with_capacity(out.num_vertices());
    for v in mesh.vertices() {
        let p = mesh.position(v);
        let moved = if mesh.is_boundary_vertex(v) {
            (boundary_neighbours(mesh, v) + 6.0 * p) / 8.0
        } else {
            let (mut faces, mut mids, mut n) = (DVec3::ZERO, DVec3::ZERO, 0usize);
            for h in mesh.outgoing(v) {
                n += 1;
                mids += (p + mesh.position(mesh.head(h))) * 0.5;
                if let Some(f) = mesh.face_of(h) {
                    faces += fp(f);
                }
            }
            let k = n as f64;
            (faces / k + 2.0 * mids / k + (k - 3.0) * p) / k
        };
        positions.push(moved);
    }
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        let (pa, pb) = (mesh.position(a), mesh.position(b));
        positions.push(match mesh.edge_faces(e) {
            [Some(f), Some(g)] => (pa + pb + fp(f) + fp(g)) / 4.0,
            _ => (pa + pb) * 0.5,
        });
    }
    positions.extend_from_slice(&face_point);
    // The split's live vertices are compact and in the documented order.
    let slots: Vec<VertexId> = out.vertices().collect();
    if slots.len() != positions.len() {
        return Err(SubdivideError::VertexCount {
            expected: positions.len(),
            found: slots.len(),
        });
    }
    for (v, p) in slots.into_iter().zip(positions) {
        out.set_position(v, p)
            .map_err(|_| SubdivideError::NonFinite { vertex: v })?;
    }
    Ok(CheckedQuads::checked_by_caller(out))
}

/// Every vertex of `mesh` moved onto the Catmull-Clark limit surface of the
/// mesh (see the module docs); connectivity, ids and order unchanged.
///
/// # Errors
/// [`SubdivideError::InvalidInput`] or [`SubdivideError::NotQuad`] for an
/// invalid or not pure-quad input, [`SubdivideError::NonFinite`] when a
/// position overflows.
pub fn project_to_limit(mesh: &Mesh) -> Result<Mesh, SubdivideError> {
    check_quads(mesh)?;
    project_to_limit_checked(CheckedQuads::checked_by_caller(mesh.clone()))
        .map(CheckedQuads::into_mesh)
}

/// [`project_to_limit`] of a checked mesh, without checking it again; the
/// output is a token too (only positions moved).
///
/// # Errors
/// [`SubdivideError::NonFinite`] when a position overflows.
pub fn project_to_limit_checked(quads: CheckedQuads) -> Result<CheckedQuads, SubdivideError> {
    let mesh = quads.mesh();
    // Every new position is computed from the old ones before any is set.
    let mut moved = Vec::with_capacity(mesh.num_vertices());
    for v in mesh.vertices() {
        let p = mesh.position(v);
        let q = if mesh.is_boundary_vertex(v) {
            (boundary_neighbours(mesh, v) + 4.0 * p) / 6.0
        } else {
            let (mut edges, mut diagonals, mut n) = (DVec3::ZERO, DVec3::ZERO, 0usize);
            for h in mesh.outgoing(v) {
                n += 1;
                edges += mesh.position(mesh.head(h));
                diagonals += mesh.position(mesh.head(mesh.next(h)));
            }
            let k = n as f64;
            (k * k * p + 4.0 * edges + diagonals) / (k * (k + 5.0))
        };
        moved.push((v, q));
    }
    let mut out = quads.into_mesh();
    for (v, q) in moved {
        out.set_position(v, q)
            .map_err(|_| SubdivideError::NonFinite { vertex: v })?;
    }
    Ok(CheckedQuads::checked_by_caller(out))
}
