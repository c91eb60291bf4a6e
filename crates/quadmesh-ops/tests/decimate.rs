//! Quadric-error-metric triangle decimation: fixtures and properties.

mod common;

use common::{octahedron, p, polygons, tetrahedron, triangulate};
use proptest::prelude::*;
use quadmesh_core::testing::{
    MeshSpec, arb_closed_quad_mesh, arb_quad_mesh, cube_sphere, grid, scramble, torus,
};
use quadmesh_core::{DVec3, Mesh, VertexId};
use quadmesh_ops::decimate::{CollapseRefusal, DecimateError, Decimator, decimate_triangles};

/// Everything decimation promises about `out` made from `input` with
/// `decimator` (already run to `target`).
fn check_decimated(input: &Mesh, out: &Mesh, decimator: &mut Decimator, target: usize) {
    decimator
        .check_caches()
        .expect("caches agree with their recomputation");
    out.check_connectivity().expect("valid connectivity");
    assert!(out.is_compact());
    for f in out.faces() {
        assert_eq!(out.face_arity(f), 3, "face {f} is not a triangle");
    }
    assert_eq!(out.genus(), input.genus(), "genus");
    assert_eq!(out.num_components(), input.num_components(), "components");
    assert_eq!(
        out.num_boundary_loops(),
        input.num_boundary_loops(),
        "boundary loops"
    );
    assert_eq!(out.num_faces(), decimator.num_faces());
    let report = decimator.report().clone();
    assert_eq!(report.faces, out.num_faces());
    assert!(out.num_faces() <= input.num_faces());
    assert_eq!(
        report.collapses,
        input.num_vertices() - out.num_vertices(),
        "one vertex per collapse"
    );
    if report.reached {
        assert!(out.num_faces() <= target);
    } else {
        assert!(out.num_faces() > target);
        assert_eq!(
            decimator.admissible_collapses(),
            0,
            "stopped above the target although a collapse was allowed"
        );
    }
    let (lo, hi) = input.bounding_box().expect("non-empty");
    let slack = 0.25 * (hi - lo).length();
    for v in out.vertices() {
        let q = out.position(v);
        assert!(
            q.cmpge(lo - slack).all() && q.cmple(hi + slack).all(),
            "vertex {v} at {q} far outside the input's box {lo}..{hi}"
        );
    }
}

fn run(input: &Mesh, target: usize) -> (Mesh, Decimator) {
    let mut d = Decimator::new(input).expect("a triangle mesh");
    d.decimate_to(target);
    let out = d.mesh().expect("decimated mesh builds");
    (out, d)
}

/// A jittered sphere or torus, finely enough triangulated to decimate a lot.
fn arb_fine_closed() -> impl Strategy<Value = MeshSpec> {
    prop_oneof![
        (3usize..8).prop_map(|n| cube_sphere(n, true)),
        (8usize..16, 6usize..10).prop_map(|(u, v)| torus(u, v)),
    ]
    .prop_flat_map(scramble)
}

/// The unit square as the triangles 0-1-2 and 0-2-3 (drawn at
/// [`small_discs`]).
fn square() -> Mesh {
    let v = [
        p(0.0, 0.0, 0.0),
        p(1.0, 0.0, 0.0),
        p(1.0, 1.0, 0.0),
        p(0.0, 1.0, 0.0),
    ];
    polygons(&v, &[vec![0, 1, 2], vec![0, 2, 3]])
}

/// One triangle.
fn lone_triangle() -> Mesh {
    polygons(
        &[p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)],
        &[vec![0, 1, 2]],
    )
}

// ----- fixtures --------------------------------------------------------------

/// A regular tetrahedron: every collapse would glue two faces together, so
/// none is allowed.
#[test]
fn tetrahedron_is_kept() {
    let m = tetrahedron();
    let (out, mut d) = run(&m, 0);
    assert_eq!(out.num_faces(), 4);
    assert!(!d.report().reached);
    assert_eq!(d.admissible_collapses(), 0);
    assert!(d.report().refused_link > 0);
    check_decimated(&m, &out, &mut d, 0);
}

/// One triangle: every edge is on the boundary with both other edges, so
/// nothing collapses. Two triangles sharing an edge:
///
/// ```text
///  3 ----- 2
///  |     / |
///  |   /   |
///  | /     |
///  0 ----- 1
/// ```
///
/// the diagonal 0-2 joins two boundary vertices through the inside (its
/// collapse would pinch the disc), a boundary edge may collapse once, and
/// then the triangle is left.
#[test]
fn small_discs() {
    let one = lone_triangle();
    let (out, mut d) = run(&one, 0);
    assert_eq!(out.num_faces(), 1);
    assert_eq!(d.admissible_collapses(), 0);
    check_decimated(&one, &out, &mut d, 0);

    let two = square();
    let (out, mut d) = run(&two, 0);
    assert_eq!(out.num_faces(), 1);
    assert_eq!(d.report().collapses, 1);
    check_decimated(&two, &out, &mut d, 0);
}

/// An octahedron decimates to a tetrahedron at the least.
#[test]
fn octahedron_to_its_limit() {
    let m = octahedron();
    let (out, mut d) = run(&m, 0);
    assert!(out.num_faces() >= 4);
    assert!(out.num_faces() < 8);
    check_decimated(&m, &out, &mut d, 0);
}

#[test]
fn quads_are_refused_naming_the_face() {
    let m = grid(2, 2).mesh();
    match Decimator::new(&m) {
        Err(DecimateError::NotTriangle { face, arity: 4 }) => {
            assert_eq!(Some(face), m.faces().next());
        }
        other => panic!("expected NotTriangle, got {other:?}"),
    }
}

/// A flat grid stays flat and inside its rectangle (the quadric of a plane
/// is singular, so positions come from the endpoints and midpoints), and
/// keeps its one boundary loop.
#[test]
fn flat_grid_stays_flat() {
    let m = triangulate(&grid(8, 6), &[false, true, true]);
    let (out, mut d) = run(&m, 20);
    check_decimated(&m, &out, &mut d, 20);
    assert!(d.report().reached, "{:?}", d.report());
    for v in out.vertices() {
        let q = out.position(v);
        assert_eq!(q.z, 0.0);
        assert!(
            (0.0..=8.0).contains(&q.x) && (0.0..=6.0).contains(&q.y),
            "{q}"
        );
    }
}

/// The decimator keeps its state between targets: stopping on the way
/// changes nothing.
#[test]
fn staged_equals_straight() {
    let m = triangulate(&torus(12, 8), &[true, false]);
    let mut staged = Decimator::new(&m).expect("triangles");
    staged.decimate_to(120);
    staged.check_caches().expect("caches agree");
    let mid = staged.mesh().expect("builds");
    assert_eq!(mid.num_faces(), 120);
    staged.decimate_to(60);
    let (straight, _) = decimate_triangles(&m, 60).expect("decimates");
    assert_eq!(staged.mesh().expect("builds"), straight);
}

/// Decimation is deterministic.
#[test]
fn same_input_same_output() {
    let m = triangulate(&cube_sphere(6, true), &[false, true]);
    let (a, ra) = decimate_triangles(&m, 100).expect("decimates");
    let (b, rb) = decimate_triangles(&m, 100).expect("decimates");
    assert_eq!(a, b);
    assert_eq!(ra, rb);
}

// ----- one fixture per refusal ------------------------------------------------

fn vid(m: &Mesh, i: usize) -> VertexId {
    m.vertex(i).expect("fixture vertex")
}

/// `check_edge(a, b)` on a fresh decimator of `m`, which must not change.
fn check_edge(m: &Mesh, a: usize, b: usize) -> Result<(), CollapseRefusal> {
    let mut d = Decimator::new(m).expect("triangles");
    let before = d.mesh().expect("builds");
    let r = d.check_edge(vid(m, a), vid(m, b));
    assert_eq!(d.mesh().expect("builds"), before, "a check edited the mesh");
    assert_eq!(d.report().collapses, 0);
    r
}

/// Two triangles of a square:
///
/// ```text
///  3 ----- 2
///  |     / |
///  |   /   |
///  | /     |
///  0 ----- 1
/// ```
///
/// 0-2 is an interior edge between two boundary vertices; 1-3 is no edge;
/// the boundary edge 0-1 may collapse.
#[test]
fn refuses_boundary_chords_and_non_edges() {
    let m = square();
    assert_eq!(check_edge(&m, 0, 2), Err(CollapseRefusal::BoundaryChord));
    assert_eq!(check_edge(&m, 1, 3), Err(CollapseRefusal::NotAnEdge));
    assert_eq!(check_edge(&m, 0, 0), Err(CollapseRefusal::NotAnEdge));
    assert_eq!(check_edge(&m, 0, 1), Ok(()));
}

/// One triangle: each edge's triangle has all three edges on the boundary.
#[test]
fn refuses_a_lone_triangle() {
    let m = lone_triangle();
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        assert_eq!(check_edge(&m, a, b), Err(CollapseRefusal::LoneTriangle));
    }
}

/// Every edge of a tetrahedron.
#[test]
fn refuses_a_tetrahedron() {
    let m = tetrahedron();
    for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        assert_eq!(check_edge(&m, a, b), Err(CollapseRefusal::Tetrahedron));
    }
}

/// A triangular bipyramid: equator 0, 1, 2, poles 3 (up) and 4 (down).
/// The equator edge 0-1 has opposite vertices 3 and 4, but 0 and 1 also
/// share the neighbour 2: collapsing it would make the edge 0-2 twice. A
/// pole edge 3-0 has opposite vertices 1 and 2 and no other shared
/// neighbour, and may collapse.
#[test]
fn refuses_a_shared_neighbour() {
    let v = [
        p(1.0, 0.0, 0.0),
        p(-0.5, 0.87, 0.0),
        p(-0.5, -0.87, 0.0),
        p(0.0, 0.0, 1.5),
        p(0.0, 0.0, -1.5),
    ];
    let m = polygons(
        &v,
        &[
            vec![3, 0, 1],
            vec![3, 1, 2],
            vec![3, 2, 0],
            vec![4, 1, 0],
            vec![4, 2, 1],
            vec![4, 0, 2],
        ],
    );
    assert_eq!(check_edge(&m, 0, 1), Err(CollapseRefusal::SharedNeighbour));
    assert_eq!(check_edge(&m, 3, 0), Ok(()));
}

/// A flat fan of six triangles around the interior vertex 0 at the origin,
/// with the ring 1 (2, 0), 2 (2, 0.3), 3 (1.1, y3), 4 (-1, 1), 5 (-1, -1),
/// 6 (1, -1):
///
/// ```text
///   4 .
///   |    ' .  3
///   |        ' . . 2
///   |    0 -------- 1
///   |
///   5 ------- 6
/// ```
///
/// Collapsing 0 into the boundary vertex 1 moves 0 to 1; the face 0-3-4
/// becomes 1-3-4, which flips when 3 lies below the line 1-4 (y3 < 0.3)
/// and is a sliver when 3 lies just above it.
fn dented_fan(y3: f64) -> Mesh {
    let v = [
        p(0.0, 0.0, 0.0),
        p(2.0, 0.0, 0.0),
        p(2.0, 0.3, 0.0),
        p(1.1, y3, 0.0),
        p(-1.0, 1.0, 0.0),
        p(-1.0, -1.0, 0.0),
        p(1.0, -1.0, 0.0),
    ];
    let faces: Vec<Vec<u32>> = (1..=6u32).map(|i| vec![0, i, i % 6 + 1]).collect();
    polygons(&v, &faces)
}

#[test]
fn refuses_a_flip_and_a_sliver() {
    assert_eq!(
        check_edge(&dented_fan(0.2999), 0, 1),
        Err(CollapseRefusal::Flip)
    );
    assert_eq!(
        check_edge(&dented_fan(0.3001), 0, 1),
        Err(CollapseRefusal::Degenerate)
    );
    // With 3 well above the line the same collapse is allowed.
    assert_eq!(check_edge(&dented_fan(0.6), 0, 1), Ok(()));
}

// ----- properties --------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any valid triangle mesh (open or closed, one to three components) to
    /// any target: valid, triangles only, same topology, and either at the
    /// target or with no collapse left that the checks allow.
    #[test]
    fn decimation_keeps_the_mesh_valid(
        spec in arb_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..6),
        frac in 0.0f64..1.0,
    ) {
        let m = triangulate(&spec, &diag);
        let target = (frac * m.num_faces() as f64) as usize;
        let (out, mut d) = run(&m, target);
        check_decimated(&m, &out, &mut d, target);
    }

    /// Closed meshes decimate well below half their faces.
    #[test]
    fn closed_meshes_reach_a_third(
        spec in arb_fine_closed(),
        diag in proptest::collection::vec(any::<bool>(), 1..6),
    ) {
        let m = triangulate(&spec, &diag);
        let target = m.num_faces() / 3;
        let (out, mut d) = run(&m, target);
        check_decimated(&m, &out, &mut d, target);
        prop_assert!(d.report().reached, "{:?}", d.report());
    }

    /// Closed meshes of several components, down to nothing: every
    /// component survives with its genus.
    #[test]
    fn closed_meshes_to_their_limit(
        spec in arb_closed_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..6),
    ) {
        let m = triangulate(&spec, &diag);
        let (out, mut d) = run(&m, 0);
        check_decimated(&m, &out, &mut d, 0);
        prop_assert!(out.num_faces() >= 4 * out.num_components());
    }
}

/// Signed enclosed volume of a closed, consistently oriented triangle mesh.
fn volume(m: &Mesh) -> f64 {
    let mut v = 0.0;
    for f in m.faces() {
        let c: Vec<DVec3> = m.face_vertices(f).map(|w| m.position(w)).collect();
        v += c[0].dot(c[1].cross(c[2])) / 6.0;
    }
    v
}

/// A closed rod (radius 0.08, length 1) whose rings come in close pairs
/// (gap `gap`), so that half of its side triangles are slivers, as on the
/// grooved shafts of psb-tri's Bearing class.
fn grooved_rod(gap: f64) -> Mesh {
    let (nu, pairs, r) = (32usize, 40usize, 0.08);
    let mut pos = Vec::new();
    let mut ys = Vec::new();
    for j in 0..pairs {
        let y = -0.5 + j as f64 / (pairs - 1) as f64;
        ys.push(y);
        if j + 1 < pairs {
            ys.push(y + gap);
        }
    }
    for &y in &ys {
        for i in 0..nu {
            let a = i as f64 / nu as f64 * std::f64::consts::TAU;
            pos.push(p(r * a.cos(), y, r * a.sin()));
        }
    }
    let rings = ys.len();
    let id = |i: usize, j: usize| (j * nu + i % nu) as u32;
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for j in 0..rings - 1 {
        for i in 0..nu {
            faces.push(vec![id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            faces.push(vec![id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
        }
    }
    let (c0, c1) = (pos.len() as u32, pos.len() as u32 + 1);
    pos.push(p(0.0, -0.5, 0.0));
    pos.push(p(0.0, 0.5, 0.0));
    for i in 0..nu {
        faces.push(vec![c0, id(i, 0), id(i + 1, 0)]);
        faces.push(vec![c1, id(i + 1, rings - 1), id(i, rings - 1)]);
    }
    polygons(&pos, &faces)
}

/// The rod keeps its volume (within 5%) down to 166 triangles: the
/// collapses that clear the slivers are not refused, and the quadrics keep
/// the surface in place.
#[test]
fn grooved_rod_keeps_its_volume() {
    for gap in [1e-5, 1e-4, 1e-3] {
        let m = grooved_rod(gap);
        assert!(volume(&m) > 0.0, "outward orientation");
        for target in [300, 167] {
            let (out, mut d) = run(&m, target);
            check_decimated(&m, &out, &mut d, target);
            assert!(d.report().reached);
            let ratio = volume(&out) / volume(&m);
            assert!(
                ratio > 0.95,
                "gap {gap}, {target} faces: volume ratio {ratio}"
            );
        }
    }
}
