//! Cleaning operator: doublet removal.

use quadmesh_core::unchecked::UncheckedEdits;
use quadmesh_core::{EditStamp, FaceId, HalfedgeId, Mesh, VertexId};

use super::{OpError, current, live_vertex};
use crate::record::{OpKind, OpRecord};

/// Remove the doublet at interior valence-2 vertex `v`: its two quads
/// become one.
///
/// ```text
///        b                    b
///      /   \                /   \
///     a  f  c     --->     a  f  c
///      \ | /                \   /
///       \v/  g               \ /
///        d                    d
///   (f = (v, a, b, c) and g = (v, c, d, a) share (v, a) and (v, c))
/// ```
/// -1 vertex (`v`), -2 edges, -1 face (`g`; `f` keeps its slot and becomes
/// `(a, b, c, d)`). Merge rule (provenance / pooling): each removed edge
/// merges into the new quad's edge that follows it in its old face:
/// `(v, a)` into `(a, b)` and `(v, c)` into `(c, d)`.
///
/// # Errors
/// [`OpError::NoSuchVertex`], [`OpError::BoundaryVertex`],
/// [`OpError::NotDoublet`] (valence not 2), [`OpError::NotQuad`],
/// [`OpError::SameFaceBothSides`], [`OpError::WouldCreateSinglet`] (`b == d`:
/// the two quads form a closed pillow; removing `v` would fold the last quad).
pub fn doublet_remove(mesh: &mut Mesh, v: VertexId, rec: &mut OpRecord) -> Result<FaceId, OpError> {
    rec.begin();
    let plan = check_doublet_remove(mesh, v)?;
    do_doublet_remove(mesh, plan, rec)
}

/// A checked [`doublet_remove`]: made by [`check_doublet_remove`], consumed
/// by [`do_doublet_remove`] (see [the module docs](super#plans)).
#[derive(Clone, Debug, PartialEq, Eq)]
#[must_use = "a plan changes nothing until `do_doublet_remove` applies it"]
pub struct DoubletPlan {
    /// `[h1, k1]`, the two outgoing half-edges of the doublet's centre.
    hs: [HalfedgeId; 2],
    centre: VertexId,
    stamp: EditStamp,
}

impl DoubletPlan {
    /// The doublet's centre, the vertex removed.
    pub fn vertex(&self) -> VertexId {
        self.centre
    }
}

/// Apply a checked doublet removal (clears `rec` first); returns the merged face.
///
/// # Errors
/// [`OpError::StalePlan`] if `mesh` is not the mesh the plan was checked on
/// or was edited since; the mesh is unchanged then.
pub fn do_doublet_remove(
    mesh: &mut Mesh,
    plan: DoubletPlan,
    rec: &mut OpRecord,
) -> Result<FaceId, OpError> {
    rec.begin();
    current(mesh, plan.stamp)?;
    Ok(apply_doublet_remove(mesh, plan.hs, rec))
}

/// Interior vertex of valence exactly 2 (cheap; no full circulation).
#[inline]
pub(crate) fn is_interior_valence2(mesh: &Mesh, v: VertexId) -> bool {
    if mesh.is_vertex_deleted(v) {
        return false;
    }
    let Some(h) = mesh.vertex_halfedge(v) else {
        return false;
    };
    if mesh.is_boundary_halfedge(h) {
        return false;
    }
    let k = mesh.ccw_rotated(h);
    k != h && mesh.ccw_rotated(k) == h
}

/// Check every precondition of [`doublet_remove`] at `v`, changing nothing.
///
/// # Errors
/// Those of [`doublet_remove`].
pub fn check_doublet_remove(mesh: &Mesh, v: VertexId) -> Result<DoubletPlan, OpError> {
    live_vertex(mesh, v)?;
    if mesh.is_boundary_vertex(v) {
        return Err(OpError::BoundaryVertex { vertex: v });
    }
    if !is_interior_valence2(mesh, v) {
        return Err(OpError::NotDoublet {
            vertex: v,
            valence: mesh.valence(v),
        });
    }
    let Some(h1) = mesh.vertex_halfedge(v) else {
        return Err(OpError::NotDoublet {
            vertex: v,
            valence: 0,
        });
    };
    let k1 = mesh.ccw_rotated(h1);
    let (Some(f), Some(g)) = (mesh.face_of(h1), mesh.face_of(k1)) else {
        return Err(OpError::BoundaryVertex { vertex: v });
    };
    if f == g {
        return Err(OpError::SameFaceBothSides { edge: h1.edge() });
    }
    for (h, face) in [(h1, f), (k1, g)] {
        let mut x = h;
        for _ in 0..4 {
            x = mesh.next(x);
        }
        if x != h || mesh.next(mesh.next(h)) == h {
            return Err(OpError::NotQuad { face });
        }
    }
    let b = mesh.head(mesh.next(h1));
    let d = mesh.head(mesh.next(k1));
    if b == d {
        return Err(OpError::WouldCreateSinglet { face: f, vertex: b });
    }
    Ok(DoubletPlan {
        hs: [h1, k1],
        centre: v,
        stamp: mesh.edit_stamp(),
    })
}

/// Perform a checked doublet removal (appends to `rec`); returns the merged face.
fn apply_doublet_remove(mesh: &mut Mesh, [h1, k1]: [HalfedgeId; 2], rec: &mut OpRecord) -> FaceId {
    let v = mesh.tail(h1);
    let h2 = mesh.next(h1);
    let h3 = mesh.next(h2);
    let h4 = mesh.next(h3);
    let k2 = mesh.next(k1);
    let k3 = mesh.next(k2);
    let k4 = mesh.next(k3);
    let a = mesh.head(h1);
    let c = mesh.head(k1);
    let (f, g) = match (mesh.face_of(h1), mesh.face_of(k1)) {
        (Some(f), Some(g)) => (f, g),
        _ => unreachable!("checked doublet has faces on both sides"),
    };
    mesh.raw_link(h3, k2);
    mesh.raw_link(k3, h2);
    mesh.raw_set_face(k2, Some(f));
    mesh.raw_set_face(k3, Some(f));
    mesh.raw_set_face_halfedge(f, h2);
    if mesh.vertex_halfedge(a) == Some(k4) {
        mesh.raw_set_vertex_halfedge(a, Some(h2));
    }
    if mesh.vertex_halfedge(c) == Some(h4) {
        mesh.raw_set_vertex_halfedge(c, Some(k2));
    }
    mesh.raw_delete_face(g);
    mesh.raw_delete_edge(h1.edge());
    mesh.raw_delete_edge(h4.edge());
    mesh.raw_delete_vertex(v);
    rec.removed_vertices.push(v);
    rec.removed_edges.extend([h1.edge(), h4.edge()]);
    rec.removed_faces.push(g);
    rec.reused_faces.push(f);
    rec.merges
        .extend([(h1.edge(), h2.edge()), (h4.edge(), k2.edge())]);
    rec.touched.extend([a, c]);
    rec.kind = Some(OpKind::DoubletRemove);
    f
}
