//! One Catmull-Clark step: fixtures computed by hand, and properties.

use proptest::prelude::*;
use quadmesh_core::testing::{arb_quad_mesh, cube_sphere, grid};
use quadmesh_core::{DVec3, Mesh, Violation};
use quadmesh_ops::CheckedQuads;
use quadmesh_ops::quadrangulate::split_to_quads;
use quadmesh_ops::subdivide::{
    SubdivideError, catmull_clark, project_to_limit, project_to_limit_checked,
};

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-12
}

fn has_vertex_at(m: &Mesh, q: DVec3) -> bool {
    m.vertices().any(|v| close(m.position(v), q))
}

/// The cube [-1, 1]^3 by hand: a corner (valence 3) goes to
/// `(F + 2R) / 3` with `F = (1/3, 1/3, 1/3)` and `R = (2/3, 2/3, 2/3)`, so
/// to `5/9` in each coordinate; the edge point of the edge from (1, 1, 1)
/// to (1, 1, -1) is the mean of its ends and the centres (1, 0, 0) and
/// (0, 1, 0) of its faces, `(3/4, 3/4, 0)`; face points are face centres.
#[test]
fn cube_by_hand() {
    let cube = cube_sphere(1, false).mesh();
    let out = catmull_clark(&cube).expect("a quad mesh");
    assert_eq!(out.num_vertices(), 8 + 12 + 6);
    assert_eq!(out.num_faces(), 24);
    let s = 5.0 / 9.0;
    for x in [-s, s] {
        for y in [-s, s] {
            for z in [-s, s] {
                assert!(
                    has_vertex_at(&out, DVec3::new(x, y, z)),
                    "corner {x} {y} {z}"
                );
            }
        }
    }
    assert!(has_vertex_at(&out, DVec3::new(0.75, 0.75, 0.0)));
    assert!(has_vertex_at(&out, DVec3::new(-0.75, 0.0, 0.75)));
    assert!(has_vertex_at(&out, DVec3::new(1.0, 0.0, 0.0)));
    assert!(has_vertex_at(&out, DVec3::new(0.0, 0.0, -1.0)));
    // The input's vertices come first, in order.
    let v0 = cube.vertices().next().map(|v| cube.position(v) * s);
    let w0 = out.vertices().next().map(|v| out.position(v));
    assert_eq!(v0.is_some(), w0.is_some());
    if let (Some(a), Some(b)) = (v0, w0) {
        assert!(close(a, b), "{a} vs {b}");
    }
}

/// One unit quad: every vertex is on the boundary, so each corner goes to
/// `(P_prev + 6 P + P_next) / 8` and each edge point is a midpoint.
///
/// ```text
///  3 ----- 2
///  |       |
///  0 ----- 1
/// ```
#[test]
fn boundary_rules_by_hand() {
    let out = catmull_clark(&grid(1, 1).mesh()).expect("a quad mesh");
    for q in [
        DVec3::new(0.125, 0.125, 0.0),
        DVec3::new(0.875, 0.125, 0.0),
        DVec3::new(0.875, 0.875, 0.0),
        DVec3::new(0.125, 0.875, 0.0),
        DVec3::new(0.5, 0.0, 0.0),
        DVec3::new(1.0, 0.5, 0.0),
        DVec3::new(0.5, 0.5, 0.0),
    ] {
        assert!(has_vertex_at(&out, q), "{q}");
    }
}

/// A regular grid's interior is a uniform bicubic B-spline of a plane: it
/// stays in the plane, interior vertices stay where they are and interior
/// edge points are edge midpoints.
#[test]
fn regular_grid_interior_is_fixed() {
    let g = grid(5, 4).mesh();
    let out = catmull_clark(&g).expect("a quad mesh");
    for v in out.vertices() {
        assert_eq!(out.position(v).z, 0.0);
    }
    for (v, w) in g.vertices().zip(out.vertices()) {
        if !g.is_boundary_vertex(v) {
            assert!(close(g.position(v), out.position(w)), "vertex {v} moved");
        }
    }
    let nv = g.num_vertices();
    for (k, e) in g.edges().enumerate() {
        if g.is_boundary_edge(e) {
            continue;
        }
        let [a, b] = g.edge_vertices(e);
        let interior = !g.is_boundary_vertex(a) && !g.is_boundary_vertex(b);
        let w = out.vertex(nv + k).map(|w| out.position(w));
        if interior {
            let mid = (g.position(a) + g.position(b)) * 0.5;
            assert!(w.is_some_and(|w| close(w, mid)), "edge {e}");
        }
    }
}

fn one_triangle() -> Mesh {
    Mesh::from_polygons(
        &[
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ],
        &[[0u32, 1, 2]],
    )
    .expect("one triangle")
}

/// The cube [-1, 1]^3's corner (1, 1, 1) by hand: valence 3, edge neighbours
/// summing to (1, 1, 1), opposite corners to (-1, -1, -1), so
/// `(9 + 4 - 1) / (3 * 8) = 1/2` in each coordinate; every corner alike.
#[test]
fn cube_limit_by_hand() {
    let cube = cube_sphere(1, false).mesh();
    let out = project_to_limit(&cube).expect("a quad mesh");
    assert_eq!(out.face_corner_lists(), cube.face_corner_lists());
    for (v, w) in cube.vertices().zip(out.vertices()) {
        assert!(close(out.position(w), cube.position(v) * 0.5), "vertex {v}");
    }
}

/// A regular grid is a uniform bicubic B-spline: its limit is the plane, and
/// an interior vertex of it stays where it is; a boundary vertex follows the
/// boundary curve's rule, `(P_prev + 4 P + P_next) / 6` (a straight side's
/// vertex stays, a corner moves in).
#[test]
fn regular_grid_limit_is_the_grid_inside() {
    let g = grid(4, 3).mesh();
    let out = project_to_limit(&g).expect("a quad mesh");
    for (v, w) in g.vertices().zip(out.vertices()) {
        let (p, q) = (g.position(v), out.position(w));
        assert_eq!(q.z, 0.0);
        let corner = (p.x == 0.0 || p.x == 4.0) && (p.y == 0.0 || p.y == 3.0);
        if corner {
            // Neighbours one step along each side: 1/6 of a unit towards the middle.
            let inward = DVec3::new(
                if p.x == 0.0 { 1.0 } else { -1.0 },
                if p.y == 0.0 { 1.0 } else { -1.0 },
                0.0,
            );
            assert!(close(q, p + inward / 6.0), "corner {p}: {q}");
        } else {
            assert!(close(p, q), "vertex {p} moved to {q}");
        }
    }
}

#[test]
fn triangles_are_refused_naming_the_face() {
    let m = one_triangle();
    match catmull_clark(&m) {
        Err(SubdivideError::NotQuad { face, arity: 3 }) => {
            assert_eq!(Some(face), m.faces().next());
        }
        other => panic!("expected NotQuad, got {other:?}"),
    }
    match project_to_limit(&m) {
        Err(SubdivideError::NotQuad { face, arity: 3 }) => {
            assert_eq!(Some(face), m.faces().next());
        }
        other => panic!("expected NotQuad, got {other:?}"),
    }
}

/// The token is made only by the checker: a triangle is refused, naming its
/// face, and a quad mesh is kept as it was.
#[test]
fn checked_quads_come_only_from_the_checker() {
    let tri = one_triangle();
    let face = tri.faces().next().expect("a face").index();
    assert_eq!(
        CheckedQuads::check(tri).map(|_| ()),
        Err(Violation::NotQuad { face, arity: 3 })
    );
    let quads = grid(3, 2).mesh();
    let token = CheckedQuads::check(quads.clone()).expect("a valid quad mesh");
    assert_eq!(token.mesh(), &quads);
    assert_eq!(token.into_mesh(), quads);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Counts, pure quads, invariants and topology; the connectivity is the
    /// midpoint split's; every new point is a convex combination of old ones,
    /// so the result stays in the input's box.
    #[test]
    fn catmull_clark_counts_and_invariants(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        let out = catmull_clark(&m).expect("a quad mesh");
        out.check_invariants().expect("valid pure-quad mesh");
        let (v, e, f) = (m.num_vertices(), m.num_edges(), m.num_faces());
        prop_assert_eq!(out.num_vertices(), v + e + f);
        prop_assert_eq!(out.num_edges(), 2 * e + 4 * f);
        prop_assert_eq!(out.num_faces(), 4 * f);
        prop_assert_eq!(out.genus(), m.genus());
        prop_assert_eq!(out.num_components(), m.num_components());
        prop_assert_eq!(out.num_boundary_loops(), m.num_boundary_loops());
        let split = split_to_quads(&m).expect("a quad mesh");
        prop_assert_eq!(out.face_corner_lists(), split.face_corner_lists());
        let (lo, hi) = m.bounding_box().expect("non-empty");
        for w in out.vertices() {
            let q = out.position(w);
            prop_assert!(q.cmpge(lo - 1e-12).all() && q.cmple(hi + 1e-12).all(), "{}", q);
        }
    }

    /// The limit surface is what every step keeps: a vertex's limit position
    /// on the mesh is its limit position on the mesh after one Catmull-Clark
    /// step (where the input's vertices come first, in order). Connectivity
    /// and ids are unchanged, the token path gives the same mesh, and every
    /// limit point is a convex combination of old ones.
    #[test]
    fn limit_is_stationary_under_catmull_clark(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        let lim = project_to_limit(&m).expect("a quad mesh");
        lim.check_invariants().expect("valid pure-quad mesh");
        prop_assert_eq!(lim.face_corner_lists(), m.face_corner_lists());
        let token = CheckedQuads::check(m.clone()).expect("valid");
        let via_token = project_to_limit_checked(token).expect("finite");
        prop_assert_eq!(via_token.mesh(), &lim);
        let once = project_to_limit(&catmull_clark(&m).expect("a quad mesh")).expect("a quad mesh");
        let (lo, hi) = m.bounding_box().expect("non-empty");
        let scale = (hi - lo).length().max(1.0);
        for (v, w) in lim.vertices().zip(once.vertices()) {
            let (a, b) = (lim.position(v), once.position(w));
            prop_assert!((a - b).length() < 1e-9 * scale, "vertex {}: {} vs {}", v, a, b);
            prop_assert!(a.cmpge(lo - 1e-12).all() && a.cmple(hi + 1e-12).all(), "{}", a);
        }
    }
}
