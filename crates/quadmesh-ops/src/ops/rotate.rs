//! Optimising operators: edge rotation and vertex rotation (counts unchanged).

use quadmesh_core::unchecked::UncheckedEdits;
use quadmesh_core::{EdgeId, EditStamp, FaceId, HalfedgeId, Mesh, VertexId};

use super::{OpError, RotateDir, adjacent, current, live_edge, live_vertex};
use crate::record::{OpKind, OpRecord};

/// Rotate interior edge `e` inside the hexagon formed by its two quads.
///
/// ```text
///   s-------r-------?          s-------r              s-------r
///   |       |       |          |      /|              |\      |
///   |   f   e   g   |   CCW    |     / |     CW       | \     |
///   |       |       |  ---->   p    /  q   or ---->   p  \    q
///   p-------q       .          |   /   |              |   \   |
///   (hexagon q r s p u w)      u--/----w              u----\--w
/// ```
/// With `f = (p, q, r, s)` on the primary side of `e = (p, q)` and
/// `g = (q, p, u, w)` on the other, [`RotateDir::CounterClockwise`] gives the
/// edge `(r, u)` and quads `(r, s, p, u)`, `(u, w, q, r)`;
/// [`RotateDir::Clockwise`] gives `(s, w)` with `(s, p, u, w)`, `(w, q, r, s)`.
///
/// Counts are unchanged; `p` and `q` lose one edge, the new endpoints gain
/// one. The edge keeps its slot (and so its identity / provenance) and the
/// two faces keep theirs.
///
/// # Errors
/// [`OpError::NoSuchEdge`], [`OpError::BoundaryEdge`],
/// [`OpError::SameFaceBothSides`], [`OpError::NotQuad`],
/// [`OpError::RepeatedCorner`] (a new quad would use a vertex twice, e.g.
/// a doublet at `p`), [`OpError::AlreadyJoined`] (the new edge exists).
pub fn edge_rotate(
    mesh: &mut Mesh,
    e: EdgeId,
    dir: RotateDir,
    rec: &mut OpRecord,
) -> Result<(), OpError> {
    rec.begin();
    let plan = check_edge_rotate(mesh, e, dir)?;
    do_edge_rotate(mesh, plan, rec)
}

/// A checked [`edge_rotate`]: made by [`check_edge_rotate`], consumed by
/// [`do_edge_rotate`] (see [the module docs](super#plans)).
#[derive(Clone, Debug, PartialEq, Eq)]
#[must_use = "a plan changes nothing until `do_edge_rotate` applies it"]
pub struct EdgeRotatePlan {
    edge: EdgeId,
    /// The quads on the primary side and on the other.
    faces: [FaceId; 2],
    /// The hexagon's half-edges `[h1, h2, h3, t1, t2, t3]`.
    hex: [HalfedgeId; 6],
    /// 1 (counter-clockwise) or 2 (clockwise): the hexagon index the new
    /// primary quad starts at.
    s0: usize,
    /// The new endpoints.
    ends: [VertexId; 2],
    stamp: EditStamp,
}

impl EdgeRotatePlan {
    /// The edge rotated.
    pub fn edge(&self) -> EdgeId {
        self.edge
    }
    /// Its endpoints after the rotation.
    pub fn new_endpoints(&self) -> [VertexId; 2] {
        self.ends
    }
}

/// Check every precondition of [`edge_rotate`], changing nothing.
///
/// # Errors
/// Those of [`edge_rotate`].
pub fn check_edge_rotate(
    mesh: &Mesh,
    e: EdgeId,
    dir: RotateDir,
) -> Result<EdgeRotatePlan, OpError> {
    live_edge(mesh, e)?;
    let h = e.halfedge(0);
    let t = h.twin();
    let (Some(f), Some(g)) = (mesh.face_of(h), mesh.face_of(t)) else {
        return Err(OpError::BoundaryEdge { edge: e });
    };
    if f == g {
        return Err(OpError::SameFaceBothSides { edge: e });
    }
    let h1 = mesh.next(h);
    let h2 = mesh.next(h1);
    let h3 = mesh.next(h2);
    if mesh.next(h3) != h {
        return Err(OpError::NotQuad { face: f });
    }
    let t1 = mesh.next(t);
    let t2 = mesh.next(t1);
    let t3 = mesh.next(t2);
    if mesh.next(t3) != t {
        return Err(OpError::NotQuad { face: g });
    }
    let hex = [h1, h2, h3, t1, t2, t3];
    let s0 = match dir {
        RotateDir::CounterClockwise => 1,
        RotateDir::Clockwise => 2,
    };
    let corner = |j: usize| mesh.tail(hex[j % 6]);
    for base in [s0, s0 + 3] {
        let c = [
            corner(base),
            corner(base + 1),
            corner(base + 2),
            corner(base + 3),
        ];
        for i in 0..4 {
            for j in 0..i {
                if c[i] == c[j] {
                    return Err(OpError::RepeatedCorner { vertex: c[i] });
                }
            }
        }
    }
    let a = corner(s0);
    let b = corner(s0 + 3);
    if adjacent(mesh, a, b) {
        return Err(OpError::AlreadyJoined { a, b });
    }
    Ok(EdgeRotatePlan {
        edge: e,
        faces: [f, g],
        hex,
        s0,
        ends: [a, b],
        stamp: mesh.edit_stamp(),
    })
}

/// Apply a checked edge rotation (clears `rec` first).
///
/// # Errors
/// [`OpError::StalePlan`] if `mesh` is not the mesh the plan was checked on
/// or was edited since; the mesh is unchanged then.
pub fn do_edge_rotate(
    mesh: &mut Mesh,
    plan: EdgeRotatePlan,
    rec: &mut OpRecord,
) -> Result<(), OpError> {
    rec.begin();
    current(mesh, plan.stamp)?;
    let EdgeRotatePlan {
        edge: e,
        faces: [f, g],
        hex,
        s0,
        ends: [a, b],
        ..
    } = plan;
    let h = e.halfedge(0);
    let t = h.twin();
    let t1 = hex[3];
    let h1 = hex[0];
    let p = mesh.tail(h);
    let q = mesh.head(h);
    let fl = [hex[s0], hex[s0 + 1], hex[s0 + 2], h];
    let gl = [hex[(s0 + 3) % 6], hex[(s0 + 4) % 6], hex[(s0 + 5) % 6], t];
    for (face, lp) in [(f, fl), (g, gl)] {
        for i in 0..4 {
            mesh.raw_link(lp[i], lp[(i + 1) % 4]);
            mesh.raw_set_face(lp[i], Some(face));
        }
    }
    mesh.raw_set_head(h, a);
    mesh.raw_set_head(t, b);
    mesh.raw_set_face_halfedge(f, h);
    mesh.raw_set_face_halfedge(g, t);
    if mesh.vertex_halfedge(p) == Some(h) {
        mesh.raw_set_vertex_halfedge(p, Some(t1));
    }
    if mesh.vertex_halfedge(q) == Some(t) {
        mesh.raw_set_vertex_halfedge(q, Some(h1));
    }
    rec.reused_edges.push(e);
    rec.reused_faces.extend([f, g]);
    rec.touched.extend([p, q, a, b]);
    rec.kind = Some(OpKind::EdgeRotate);
    Ok(())
}

/// Rotate the `k` quads around interior vertex `v`: their diagonals through
/// `v` become the new edges.
///
/// ```text
///   d3------n0------d0           d3------n0------d0
///   |       |       |            | \           / |
///   |  Q3   |  Q0   |            |   \       /   |
///   n3------v------n1    --->    n3     v------- n1     (each Q_i = (v, n_i, d_i, n_i+1)
///   |       |       |            |   /       \   |      becomes (v, d_i-1, n_i, d_i))
///   |  Q2   |  Q1   |            | /           \ |
///   d2------n2------d1           d2------n2------d1
/// ```
/// The edge that joined `v` to `n_i` is re-used for `(v, d_i)` (`d_i` is the
/// corner of `Q_i` opposite `v`, counter-clockwise after `n_i`), so it keeps
/// its identity; face slot `Q_i` holds the new quad `(v, d_{i-1}, n_i, d_i)`.
/// Every `n_i` loses one edge, every `d_i` gains one; counts are unchanged.
///
/// # Errors
/// [`OpError::NoSuchVertex`], [`OpError::BoundaryVertex`],
/// [`OpError::NotQuad`], [`OpError::AlreadyJoined`] (some `d_i` is already a
/// neighbour of `v`, or two `d_i` coincide), [`OpError::WouldCreateSinglet`]
/// (two consecutive `d_i` coincide: `n_i` is a doublet centre).
pub fn vertex_rotate(mesh: &mut Mesh, v: VertexId, rec: &mut OpRecord) -> Result<(), OpError> {
    rec.begin();
    check_vertex_rotate_in(mesh, v, &mut rec.ring_a)?;
    let plan = VertexRotatePlan {
        vertex: v,
        stamp: mesh.edit_stamp(),
    };
    do_vertex_rotate(mesh, plan, rec)
}

/// A checked [`vertex_rotate`]: made by [`check_vertex_rotate`], consumed
/// by [`do_vertex_rotate`] (see [the module docs](super#plans)).
#[derive(Clone, Debug, PartialEq, Eq)]
#[must_use = "a plan changes nothing until `do_vertex_rotate` applies it"]
pub struct VertexRotatePlan {
    vertex: VertexId,
    stamp: EditStamp,
}

impl VertexRotatePlan {
    /// The vertex rotated around.
    pub fn vertex(&self) -> VertexId {
        self.vertex
    }
}

/// Check every precondition of [`vertex_rotate`] around `v`, changing nothing.
///
/// # Errors
/// Those of [`vertex_rotate`].
pub fn check_vertex_rotate(mesh: &Mesh, v: VertexId) -> Result<VertexRotatePlan, OpError> {
    check_vertex_rotate_in(mesh, v, &mut Vec::new())?;
    Ok(VertexRotatePlan {
        vertex: v,
        stamp: mesh.edit_stamp(),
    })
}

/// Apply a checked vertex rotation (clears `rec` first).
///
/// # Errors
/// [`OpError::StalePlan`] if `mesh` is not the mesh the plan was checked on
/// or was edited since; the mesh is unchanged then.
pub fn do_vertex_rotate(
    mesh: &mut Mesh,
    plan: VertexRotatePlan,
    rec: &mut OpRecord,
) -> Result<(), OpError> {
    rec.begin();
    current(mesh, plan.stamp)?;
    apply_vertex_rotate(mesh, plan.vertex, rec);
    rec.kind = Some(OpKind::VertexRotate);
    Ok(())
}

/// Check a vertex rotation around `v`; `ring` is scratch (it ends holding
/// the outgoing half-edges `o_i`, counter-clockwise).
pub(crate) fn check_vertex_rotate_in(
    mesh: &Mesh,
    v: VertexId,
    ring: &mut Vec<HalfedgeId>,
) -> Result<(), OpError> {
    live_vertex(mesh, v)?;
    if mesh.is_boundary_vertex(v) {
        return Err(OpError::BoundaryVertex { vertex: v });
    }
    ring.clear();
    for o in mesh.outgoing(v) {
        let Some(face) = mesh.face_of(o) else {
            return Err(OpError::BoundaryVertex { vertex: v });
        };
        let p = mesh.next(o);
        let q = mesh.next(p);
        let r = mesh.next(q);
        if mesh.next(r) != o {
            return Err(OpError::NotQuad { face });
        }
        ring.push(o);
    }
    let k = ring.len();
    for i in 0..k {
        let di = mesh.head(mesh.next(ring[i]));
        for &o in ring.iter() {
            if mesh.head(o) == di {
                return Err(OpError::AlreadyJoined { a: v, b: di });
            }
        }
        for j in 0..i {
            let dj = mesh.head(mesh.next(ring[j]));
            if dj == di {
                let consecutive = j + 1 == i || (j == 0 && i == k - 1);
                return Err(if consecutive {
                    // n between them would be left with one edge
                    let n = if j + 1 == i { ring[i] } else { ring[0] };
                    match mesh.face_of(n) {
                        Some(face) => OpError::WouldCreateSinglet {
                            face,
                            vertex: mesh.head(n),
                        },
                        None => OpError::BoundaryVertex { vertex: v },
                    }
                } else {
                    OpError::AlreadyJoined { a: v, b: di }
                });
            }
        }
    }
    Ok(())
}

/// Perform a checked vertex rotation around `v`. Appends to `rec` (does not
/// clear it); on return `rec.ring_a` holds `v`'s outgoing half-edges `o_i`
/// and `rec.ring_b` their heads before the rotation, then the `d_i`.
pub(crate) fn apply_vertex_rotate(mesh: &mut Mesh, v: VertexId, rec: &mut OpRecord) {
    rec.ring_a.clear();
    rec.ring_a.extend(mesh.outgoing(v));
    let k = rec.ring_a.len();
    // ring_a = [o_0..o_k, p_0..p_k, q_0..q_k]; ring_b = [n_0..n_k, d_0..d_k]
    rec.ring_b.clear();
    for i in 0..k {
        let p = mesh.next(rec.ring_a[i]);
        rec.ring_a.push(p);
    }
    for i in 0..k {
        let q = mesh.next(rec.ring_a[k + i]);
        rec.ring_a.push(q);
    }
    for i in 0..k {
        rec.ring_b.push(mesh.head(rec.ring_a[i]));
    }
    for i in 0..k {
        rec.ring_b.push(mesh.head(rec.ring_a[k + i]));
    }
    // face slot of Q_i, read before any face pointer is rewritten
    for i in 0..k {
        let face: FaceId = match mesh.face_of(rec.ring_a[i]) {
            Some(f) => f,
            None => unreachable_face(),
        };
        rec.reused_faces.push(face);
    }
    for i in 0..k {
        let im = (i + k - 1) % k;
        let o_prev = rec.ring_a[im];
        let q_prev = rec.ring_a[2 * k + im];
        let p_i = rec.ring_a[k + i];
        let t_i = rec.ring_a[i].twin();
        let face = rec.reused_faces[rec.reused_faces.len() - k + i];
        let lp = [o_prev, q_prev, p_i, t_i];
        for j in 0..4 {
            mesh.raw_link(lp[j], lp[(j + 1) % 4]);
            mesh.raw_set_face(lp[j], Some(face));
        }
        mesh.raw_set_face_halfedge(face, p_i);
    }
    for i in 0..k {
        let o = rec.ring_a[i];
        let n = rec.ring_b[i];
        let d = rec.ring_b[k + i];
        mesh.raw_set_head(o, d);
        if mesh.vertex_halfedge(n) == Some(o.twin()) {
            mesh.raw_set_vertex_halfedge(n, Some(rec.ring_a[k + i]));
        }
        rec.reused_edges.push(o.edge());
    }
    rec.touched.push(v);
    rec.touched.extend_from_slice(&rec.ring_b);
    rec.ring_a.truncate(k);
}

#[cold]
fn unreachable_face() -> FaceId {
    // the check verified that every outgoing half-edge has a face
    unreachable!("vertex rotation on a checked interior vertex")
}
