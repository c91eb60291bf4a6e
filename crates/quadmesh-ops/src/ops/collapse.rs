//! Coarsening operators: diagonal collapse and edge collapse.

use quadmesh_core::{DVec3, EdgeId, FaceId, HalfedgeId, Mesh, VertexId};

use super::rotate::{check_vertex_rotate, do_vertex_rotate};
use super::{OpError, Pivot, Placement, adjacent, live_edge, live_face};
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
    let quad = check_diagonal_collapse(mesh, f, keep)?;
    let other = mesh.head(quad[1]);
    let pos = placement.resolve(mesh, keep, other);
    if !pos.is_finite() {
        return Err(OpError::NonFinitePosition { vertex: keep });
    }
    do_diagonal_collapse(mesh, quad, pos, rec);
    rec.kind = Some(OpKind::DiagonalCollapse);
    Ok(keep)
}

/// The half-edges `[a, b, c, d]` of `f = (v1, x, v2, y)` with `a = v1 -> x`.
pub(crate) fn check_diagonal_collapse(
    mesh: &Mesh,
    f: FaceId,
    keep: VertexId,
) -> Result<[HalfedgeId; 4], OpError> {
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
    Ok(quad)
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
pub(crate) fn do_diagonal_collapse(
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
    let u = match pivot {
        Pivot::Vertex(u) => {
            check_edge_collapse(mesh, e, u, &mut rec.ring_a)?;
            u
        }
        Pivot::LowerValence => {
            live_edge(mesh, e)?;
            let [s, t] = mesh.edge_vertices(e);
            let (first, second) = if mesh.valence(s) <= mesh.valence(t) {
                (s, t)
            } else {
                (t, s)
            };
            match check_edge_collapse(mesh, e, first, &mut rec.ring_a) {
                Ok(()) => first,
                Err(err) => match check_edge_collapse(mesh, e, second, &mut rec.ring_a) {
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
    let v = if s == u { t } else { s };
    let pos = placement.resolve(mesh, u, v);
    if !pos.is_finite() {
        return Err(OpError::NonFinitePosition { vertex: u });
    }
    do_edge_collapse(mesh, u, v, pos, rec);
    rec.kind = Some(OpKind::EdgeCollapse);
    Ok(u)
}

/// Check an edge collapse of `e` around pivot `u`; fills `ring` with `u`'s
/// outgoing half-edges.
pub(crate) fn check_edge_collapse(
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
    check_vertex_rotate(mesh, u, ring)?;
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

/// Perform a checked edge collapse (ring of `u` in `rec.ring_a`); appends to `rec`.
pub(crate) fn do_edge_collapse(
    mesh: &mut Mesh,
    u: VertexId,
    v: VertexId,
    pos: DVec3,
    rec: &mut OpRecord,
) {
    let Some(i) = rec.ring_a.iter().position(|&o| mesh.head(o) == v) else {
        return;
    };
    let k = rec.ring_a.len();
    let o_prev = rec.ring_a[(i + k - 1) % k];
    do_vertex_rotate(mesh, u, rec);
    // slot Q_i now holds (u, d_{i-1}, v, d_i), starting with o_{i-1}
    let a = o_prev;
    let b = mesh.next(a);
    let c = mesh.next(b);
    let d = mesh.next(c);
    debug_assert_eq!(mesh.head(b), v);
    debug_assert_eq!(check_quad_collapse(mesh, [a, b, c, d]), Ok(()));
    do_diagonal_collapse(mesh, [a, b, c, d], pos, rec);
}
