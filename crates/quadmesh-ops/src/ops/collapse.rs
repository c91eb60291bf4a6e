//! Coarsening operators: diagonal collapse and edge collapse.

use quadmesh_core::unchecked::UncheckedEdits;
use quadmesh_core::{DVec3, EdgeId, EditStamp, FaceId, HalfedgeId, Mesh, VertexId};

use super::rotate::{apply_vertex_rotate, check_vertex_rotate_in};
use super::{OpError, Pivot, Placement, adjacent, current, live_edge, live_face};
use crate::record::{OpKind, OpRecord};

/// Collapse quad `f` along the diagonal through corner `keep`: the opposite
/// corner is merged into `keep`, which moves to `placement`.
///
/// ```text
///        y                        y
///      /   \                      |
///    d/     \c                   d|   (c merged into d)
///    /   f   \                    |
///  v1         v2     --->        v1'
///    \       /                    |
///    a\     /b                   a|   (b merged into a)
///      \   /                      |
///        x                        x
/// ```
/// For `f = (v1, x, v2, y)` with `v1 = keep`: -1 vertex (`v2`), -2 edges
/// (`(x, v2)`, `(v2, y)`), -1 face (`f`). Merge rule (provenance / pooling):
/// edge `(v2, x)` merges into `(v1, x)` and `(v2, y)` into `(v1, y)`.
///
/// # Errors
/// [`OpError::NoSuchFace`], [`OpError::NotQuad`], [`OpError::NotACorner`],
/// [`OpError::BothOnBoundary`] (would pinch), [`OpError::AlreadyJoined`]
/// (`v1`, `v2` joined elsewhere: self-loop), [`OpError::WouldCreateSinglet`]
/// (`x` or `y` is a doublet centre with `f`, or the two quads on either side
/// of `x`/`y` coincide), [`OpError::LinkCondition`] (the rings of `v1` and
/// `v2` share a vertex other than `x`, `y`: multi-edge),
/// [`OpError::NonFinitePosition`].
pub fn diagonal_collapse(
    mesh: &mut Mesh,
    f: FaceId,
    keep: VertexId,
    placement: Placement,
    rec: &mut OpRecord,
) -> Result<VertexId, OpError> {
    rec.begin();
    let plan = check_diagonal_collapse(mesh, f, keep)?;
    do_diagonal_collapse(mesh, plan, placement, rec)
}

/// A checked [`diagonal_collapse`]: made by [`check_diagonal_collapse`],
/// consumed by [`do_diagonal_collapse`] (see [the module docs](super#plans)).
#[derive(Clone, Debug, PartialEq, Eq)]
#[must_use = "a plan changes nothing until `do_diagonal_collapse` applies it"]
pub struct DiagonalCollapsePlan {
    /// The half-edges `[a, b, c, d]` of `f = (v1, x, v2, y)` with `a = v1 -> x`.
    quad: [HalfedgeId; 4],
    /// `v1` (kept) and `v2` (merged away).
    keep: VertexId,
    other: VertexId,
    stamp: EditStamp,
}

impl DiagonalCollapsePlan {
    /// The corner that survives.
    pub fn keep(&self) -> VertexId {
        self.keep
    }
    /// The opposite corner, merged into [`keep`](Self::keep).
    pub fn merged(&self) -> VertexId {
        self.other
    }
}

/// Check every precondition of [`diagonal_collapse`] of quad `f` through
/// corner `keep`, changing nothing.
///
/// # Errors
/// Those of [`diagonal_collapse`] except [`OpError::NonFinitePosition`]
/// (the placement is given to [`do_diagonal_collapse`]).
pub fn check_diagonal_collapse(
    mesh: &Mesh,
    f: FaceId,
    keep: VertexId,
) -> Result<DiagonalCollapsePlan, OpError> {
    live_face(mesh, f)?;
    let h0 = mesh.face_halfedge(f);
    let mut hs = [h0; 4];
    for i in 1..4 {
        hs[i] = mesh.next(hs[i - 1]);
    }
    if mesh.next(hs[3]) != h0 {
        return Err(OpError::NotQuad { face: f });
    }
    let Some(s) = (0..4).find(|&i| mesh.tail(hs[i]) == keep) else {
        return Err(OpError::NotACorner {
            face: f,
            vertex: keep,
        });
    };
    let quad = [hs[s], hs[(s + 1) % 4], hs[(s + 2) % 4], hs[(s + 3) % 4]];
    check_quad_collapse(mesh, quad)?;
    Ok(DiagonalCollapsePlan {
        quad,
        keep,
        other: mesh.head(quad[1]),
        stamp: mesh.edit_stamp(),
    })
}

/// Apply a checked diagonal collapse, the merged vertex at `placement`
/// (clears `rec` first; returns the surviving vertex).
///
/// # Errors
/// [`OpError::StalePlan`] if `mesh` is not the mesh the plan was checked on
/// or was edited since; [`OpError::NonFinitePosition`]. The mesh is
/// unchanged then.
pub fn do_diagonal_collapse(
    mesh: &mut Mesh,
    plan: DiagonalCollapsePlan,
    placement: Placement,
    rec: &mut OpRecord,
) -> Result<VertexId, OpError> {
    rec.begin();
    current(mesh, plan.stamp)?;
    let pos = placement.resolve(mesh, plan.keep, plan.other);
    if !pos.is_finite() {
        return Err(OpError::NonFinitePosition { vertex: plan.keep });
    }
    apply_diagonal_collapse(mesh, plan.quad, pos, rec);
    rec.kind = Some(OpKind::DiagonalCollapse);
    Ok(plan.keep)
}

fn check_quad_collapse(mesh: &Mesh, [a, b, c, d]: [HalfedgeId; 4]) -> Result<(), OpError> {
    let v1 = mesh.tail(a);
    let x = mesh.head(a);
    let v2 = mesh.head(b);
    let y = mesh.head(c);
    if mesh.is_boundary_vertex(v1) && mesh.is_boundary_vertex(v2) {
        return Err(OpError::BothOnBoundary { a: v1, b: v2 });
    }
    if adjacent(mesh, v2, v1) {
        return Err(OpError::AlreadyJoined { a: v1, b: v2 });
    }
    for (outer, inner, corner) in [(a, b, x), (d, c, y)] {
        if let Some(g) = mesh.face_of(outer.twin())
            && mesh.face_of(inner.twin()) == Some(g)
        {
            return Err(OpError::WouldCreateSinglet {
                face: g,
                vertex: corner,
            });
        }
    }
    for w in mesh.vertex_ring(v2) {
        if w != x && w != y && adjacent(mesh, v1, w) {
            return Err(OpError::LinkCondition {
                a: v1,
                b: v2,
                shared: w,
            });
        }
    }
    Ok(())
}

/// Perform a checked diagonal collapse (appends to `rec`).
fn apply_diagonal_collapse(
    mesh: &mut Mesh,
    [a, b, c, d]: [HalfedgeId; 4],
    pos: DVec3,
    rec: &mut OpRecord,
) {
    let v1 = mesh.tail(a);
    let x = mesh.head(a);
    let v2 = mesh.head(b);
    let y = mesh.head(c);
    let f = mesh.face_of(a);
    let at = a.twin();
    let bt = b.twin();
    let ct = c.twin();
    let v2_boundary = mesh.is_boundary_vertex(v2);
    let v2_he = mesh.vertex_halfedge(v2);

    // every half-edge into v2 now ends at v1
    if let Some(start) = v2_he {
        let mut g = start;
        let mut guard = mesh.halfedge_capacity();
        loop {
            mesh.raw_set_head(g.twin(), v1);
            g = mesh.ccw_rotated(g);
            guard -= 1;
            if g == start || guard == 0 {
                break;
            }
        }
    }
    let rep = |h: HalfedgeId| {
        if h == bt {
            a
        } else if h == ct {
            d
        } else {
            h
        }
    };
    let (p1, n1) = (mesh.prev(bt), mesh.next(bt));
    let (p2, n2) = (mesh.prev(ct), mesh.next(ct));
    let fb = mesh.face_of(bt);
    let fc = mesh.face_of(ct);
    mesh.raw_link(rep(p1), a);
    mesh.raw_link(a, rep(n1));
    mesh.raw_link(rep(p2), d);
    mesh.raw_link(d, rep(n2));
    mesh.raw_set_face(a, fb);
    mesh.raw_set_face(d, fc);
    if let Some(g) = fb {
        if mesh.face_halfedge(g) == bt {
            mesh.raw_set_face_halfedge(g, a);
        }
        rec.reused_faces.push(g);
    }
    if let Some(g) = fc {
        if mesh.face_halfedge(g) == ct {
            mesh.raw_set_face_halfedge(g, d);
        }
        rec.reused_faces.push(g);
    }
    if v2_boundary && let Some(h) = v2_he {
        mesh.raw_set_vertex_halfedge(v1, Some(rep(h)));
    }
    if mesh.vertex_halfedge(x) == Some(b) {
        mesh.raw_set_vertex_halfedge(x, Some(at));
    }
    if mesh.vertex_halfedge(y) == Some(ct) {
        mesh.raw_set_vertex_halfedge(y, Some(d));
    }
    if let Some(f) = f {
        mesh.raw_delete_face(f);
        rec.removed_faces.push(f);
    }
    mesh.raw_delete_edge(b.edge());
    mesh.raw_delete_edge(c.edge());
    mesh.raw_delete_vertex(v2);
    mesh.positions_mut()[v1.index()] = pos;
    rec.removed_vertices.push(v2);
    rec.removed_edges.extend([b.edge(), c.edge()]);
    rec.merges
        .extend([(b.edge(), a.edge()), (c.edge(), d.edge())]);
    rec.touched.extend([v1, x, y]);
    rec.kept_vertex = Some(v1);
}

/// Collapse interior edge `e` (paper Algorithm 2): rotate the quads around
/// the pivot endpoint `u` so that `e = (u, v)` becomes a diagonal of one of
/// them, then collapse that quad merging `v` into `u` at `placement`
/// ([`Placement::Keep`] is `u`'s position, [`Placement::Other`] is `v`'s).
///
/// ```text
///   d0----v----d1         d0----v----d1         d0--------d1
///   |     |     |         |   / : \   |         | \      / |
///   |     e     |  rotate | /   e   \ | collapse|   \  /   |
///   n-----u-----m  ---->  n     u     m  ---->  n    u'    m
///   |     |     |  around | \       / |  u, v   |   /  \   |
///   d3----w----d2    u    d3----w----d2         d3--w-----d2
/// ```
/// After the rotation `u` is joined to the old diagonal corners and `e`
/// is the diagonal `(u, v)` of quad `(u, d0, v, d1)`; the collapse merges
/// `v` into `u`.
///
/// Counts: -1 vertex, -2 edges, -1 face, as for a diagonal collapse. Edge
/// identity follows the two steps: the rotation keeps every edge at `u` in
/// its slot (`e` itself becomes `(u, d_i)`), then the collapse merges the
/// edges `(v, d_{i-1})` and `(v, d_i)` into `(u, d_{i-1})` and `(u, d_i)`.
/// Only the pivot must be interior; `v` may lie on the boundary.
///
/// # Errors
/// [`OpError::NoSuchEdge`], [`OpError::BoundaryEdge`],
/// [`OpError::NotAnEndpoint`], every refusal of [`vertex_rotate`](crate::vertex_rotate)
/// around the pivot, [`OpError::LinkCondition`] (after the rotation the
/// rings of `u` and `v` would share more than the two expected corners),
/// [`OpError::NonFinitePosition`]. With [`Pivot::LowerValence`] the other
/// endpoint is tried when the first refuses; the first refusal is reported
/// unless it was [`OpError::BoundaryVertex`].
pub fn edge_collapse(
    mesh: &mut Mesh,
    e: EdgeId,
    pivot: Pivot,
    placement: Placement,
    rec: &mut OpRecord,
) -> Result<VertexId, OpError> {
    rec.begin();
    let plan = plan_edge_collapse(mesh, e, pivot, &mut rec.ring_a)?;
    do_edge_collapse(mesh, plan, placement, rec)
}

/// A checked [`edge_collapse`]: made by [`check_edge_collapse`], consumed
/// by [`do_edge_collapse`] (see [the module docs](super#plans)).
#[derive(Clone, Debug, PartialEq, Eq)]
#[must_use = "a plan changes nothing until `do_edge_collapse` applies it"]
pub struct EdgeCollapsePlan {
    edge: EdgeId,
    /// `u`, the endpoint rotated around and kept.
    pivot: VertexId,
    /// `v`, merged into `u`.
    other: VertexId,
    stamp: EditStamp,
}

impl EdgeCollapsePlan {
    /// The edge collapsed.
    pub fn edge(&self) -> EdgeId {
        self.edge
    }
    /// The pivot chosen: the endpoint that survives.
    pub fn pivot(&self) -> VertexId {
        self.pivot
    }
    /// The other endpoint, merged into the [`pivot`](Self::pivot).
    pub fn merged(&self) -> VertexId {
        self.other
    }
    /// The same plan for the current state of `mesh`, without checking it
    /// again: only for the batched pooling, whose independence argument
    /// shows that the edits made since the check did not touch what it read
    /// (debug builds check again and compare).
    pub(crate) fn rebased(self, mesh: &Mesh) -> Self {
        EdgeCollapsePlan {
            stamp: mesh.edit_stamp(),
            ..self
        }
    }
}

/// The endpoints of `e` in the order [`Pivot::LowerValence`] tries them:
/// the lower-valence one first, ties to the tail of the primary half-edge.
/// The one pivot rule of [`edge_collapse`], pooling and simplification.
pub(crate) fn pivot_order(mesh: &Mesh, e: EdgeId) -> [VertexId; 2] {
    let [s, t] = mesh.edge_vertices(e);
    if mesh.valence(s) <= mesh.valence(t) {
        [s, t]
    } else {
        [t, s]
    }
}

/// Check every precondition of [`edge_collapse`] of `e` with `pivot`,
/// changing nothing; with [`Pivot::LowerValence`] the plan names the pivot
/// that passed.
///
/// # Errors
/// Those of [`edge_collapse`] except [`OpError::NonFinitePosition`] (the
/// placement is given to [`do_edge_collapse`]).
pub fn check_edge_collapse(
    mesh: &Mesh,
    e: EdgeId,
    pivot: Pivot,
) -> Result<EdgeCollapsePlan, OpError> {
    plan_edge_collapse(mesh, e, pivot, &mut Vec::new())
}

/// [`check_edge_collapse`] with a caller's buffer for the pivot's ring
/// (no allocation once it has grown).
pub(crate) fn plan_edge_collapse(
    mesh: &Mesh,
    e: EdgeId,
    pivot: Pivot,
    ring: &mut Vec<HalfedgeId>,
) -> Result<EdgeCollapsePlan, OpError> {
    let u = match pivot {
        Pivot::Vertex(u) => {
            check_edge_collapse_around(mesh, e, u, ring)?;
            u
        }
        Pivot::LowerValence => {
            live_edge(mesh, e)?;
            let [first, second] = pivot_order(mesh, e);
            match check_edge_collapse_around(mesh, e, first, ring) {
                Ok(()) => first,
                Err(err) => match check_edge_collapse_around(mesh, e, second, ring) {
                    Ok(()) => second,
                    Err(err2) => {
                        return Err(if matches!(err, OpError::BoundaryVertex { .. }) {
                            err2
                        } else {
                            err
                        });
                    }
                },
            }
        }
    };
    let [s, t] = mesh.edge_vertices(e);
    Ok(EdgeCollapsePlan {
        edge: e,
        pivot: u,
        other: if s == u { t } else { s },
        stamp: mesh.edit_stamp(),
    })
}

/// Apply a checked edge collapse, the merged vertex at `placement` (clears
/// `rec` first; returns the surviving vertex, the plan's pivot).
///
/// # Errors
/// [`OpError::StalePlan`] if `mesh` is not the mesh the plan was checked on
/// or was edited since; [`OpError::NonFinitePosition`]. The mesh is
/// unchanged then.
pub fn do_edge_collapse(
    mesh: &mut Mesh,
    plan: EdgeCollapsePlan,
    placement: Placement,
    rec: &mut OpRecord,
) -> Result<VertexId, OpError> {
    rec.begin();
    current(mesh, plan.stamp)?;
    let (u, v) = (plan.pivot, plan.other);
    let pos = placement.resolve(mesh, u, v);
    if !pos.is_finite() {
        return Err(OpError::NonFinitePosition { vertex: u });
    }
    apply_edge_collapse(mesh, u, v, pos, rec);
    rec.kind = Some(OpKind::EdgeCollapse);
    Ok(u)
}

/// Check an edge collapse of `e` around pivot `u`; `ring` is scratch (it
/// ends holding `u`'s outgoing half-edges).
fn check_edge_collapse_around(
    mesh: &Mesh,
    e: EdgeId,
    u: VertexId,
    ring: &mut Vec<HalfedgeId>,
) -> Result<(), OpError> {
    live_edge(mesh, e)?;
    let [s, t] = mesh.edge_vertices(e);
    let v = if s == u {
        t
    } else if t == u {
        s
    } else {
        return Err(OpError::NotAnEndpoint { edge: e, vertex: u });
    };
    if mesh.is_boundary_edge(e) {
        return Err(OpError::BoundaryEdge { edge: e });
    }
    check_vertex_rotate_in(mesh, u, ring)?;
    let k = ring.len();
    let Some(i) = ring.iter().position(|&o| mesh.head(o) == v) else {
        return Err(OpError::NotAnEndpoint { edge: e, vertex: v });
    };
    let im = (i + k - 1) % k;
    for (j, &o) in ring.iter().enumerate() {
        if j == i || j == im {
            continue;
        }
        let dj = mesh.head(mesh.next(o));
        if adjacent(mesh, v, dj) {
            return Err(OpError::LinkCondition {
                a: u,
                b: v,
                shared: dj,
            });
        }
    }
    Ok(())
}

/// Perform a checked edge collapse of `(u, v)` around `u`; appends to `rec`.
fn apply_edge_collapse(mesh: &mut Mesh, u: VertexId, v: VertexId, pos: DVec3, rec: &mut OpRecord) {
    apply_vertex_rotate(mesh, u, rec);
    // ring_a = [o_0..o_k] (u's outgoing half-edges before the rotation),
    // ring_b[..k] = [n_0..n_k] (their heads before it); v = n_i
    let k = rec.ring_a.len();
    let Some(i) = rec.ring_b[..k].iter().position(|&n| n == v) else {
        unreachable!("checked edge collapse: {v:?} is a neighbour of {u:?}")
    };
    // slot Q_i now holds (u, d_{i-1}, v, d_i), starting with o_{i-1}
    let a = rec.ring_a[(i + k - 1) % k];
    let b = mesh.next(a);
    let c = mesh.next(b);
    let d = mesh.next(c);
    debug_assert_eq!(mesh.head(b), v);
    debug_assert_eq!(check_quad_collapse(mesh, [a, b, c, d]), Ok(()));
    apply_diagonal_collapse(mesh, [a, b, c, d], pos, rec);
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadmesh_core::testing::grid;

    /// ```text
    ///  12--13--14--15
    ///  |   |   |   |     valences: corners 2, other boundary vertices 3,
    ///  8---9---10--11    interior vertices (5, 6, 9, 10) 4
    ///  |   |   |   |
    ///  4---5---6---7
    ///  |   |   |   |
    ///  0---1---2---3
    /// ```
    #[test]
    fn pivot_order_puts_the_lower_valence_first_and_ties_to_the_tail() {
        let mesh = grid(3, 3).mesh();
        let v = |i: usize| mesh.vertex(i).expect("vertex");
        let check = |a: usize, b: usize, want: [usize; 2]| {
            for (x, y) in [(a, b), (b, a)] {
                let e = mesh.find_halfedge(v(x), v(y)).expect("grid edge").edge();
                assert_eq!(pivot_order(&mesh, e), want.map(v), "edge ({x}, {y})");
            }
        };
        check(0, 1, [0, 1]); // 2 against 3
        check(1, 5, [1, 5]); // 3 against 4
        check(11, 10, [11, 10]); // 3 against 4
        check(15, 14, [15, 14]); // 2 against 3
        // ties: the tail of the primary half-edge first
        for (a, b) in [(5, 6), (1, 2), (9, 10)] {
            let e = mesh.find_halfedge(v(a), v(b)).expect("grid edge").edge();
            let [s, t] = mesh.edge_vertices(e);
            assert_eq!(mesh.valence(s), mesh.valence(t));
            assert_eq!(pivot_order(&mesh, e), [s, t], "edge ({a}, {b})");
        }
    }
}
