//! Quadrangulation: split, pairing and conversion (folder layouts: quadmesh-cli's tests).

mod common;

use std::path::PathBuf;

use common::{octahedron, p, polygons, tetrahedron, triangulate};
use proptest::prelude::*;
use quadmesh_core::testing::{arb_quad_mesh, cube_sphere, grid, torus};
use quadmesh_core::{DVec3, Mesh};
use quadmesh_ops::quadrangulate::{
    ConvertOptions, Method, convert, pair_triangles, quad_quality, quadrangulate,
    read_polygon_mesh, simplify_checked_quads, simplify_quads, split_to_quads,
    split_to_quads_checked,
};

// ----- fixtures ------------------------------------------------------------

/// A planar mixed mesh: a regular pentagon with a quad on one side and a
/// triangle on another.
///
/// ```text
///            3
///          /   \
///        4       2 --- 6
///         \     /     /
///          0 - 1 --- 5
///           \ /
///            7
/// ```
fn mixed_tri_quad_pentagon() -> Mesh {
    let mut v = Vec::new();
    for k in 0..5 {
        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * (k as f64 - 0.5) / 5.0;
        v.push(p(a.cos(), a.sin(), 0.0));
    }
    let (v1, v2) = (v[1], v[2]);
    let out = (v2 - v1).cross(DVec3::Z).normalize();
    v.push(v1 + out); // 5
    v.push(v2 + out); // 6
    let (v0, v1) = (v[0], v[1]);
    v.push((v0 + v1) * 0.5 + p(0.0, -0.6, 0.0)); // 7
    polygons(&v, &[vec![0, 1, 2, 3, 4], vec![1, 5, 6, 2], vec![0, 7, 1]])
}

/// Check the topology a quadrangulation must keep, and the expected
/// `[V, E, F]` of the result (when given).
fn check(name: &str, input: &Mesh, method: Method, expected: Option<[usize; 3]>) -> Mesh {
    let (out, report) = match quadrangulate(input, method) {
        Ok(r) => r,
        Err(e) => panic!("{name}: quadrangulate({method}) failed: {e}"),
    };
    if let Err(v) = out.check_invariants() {
        panic!("{name}: invalid output ({method}): {v}");
    }
    assert!(out.is_pure_quad(), "{name}: not pure quad");
    assert_eq!(
        out.euler_characteristic(),
        input.euler_characteristic(),
        "{name}: Euler characteristic ({method})"
    );
    assert_eq!(out.genus(), input.genus(), "{name}: genus ({method})");
    assert_eq!(
        out.num_components(),
        input.num_components(),
        "{name}: components ({method})"
    );
    assert_eq!(
        out.num_boundary_loops(),
        input.num_boundary_loops(),
        "{name}: boundary loops ({method})"
    );
    assert_eq!(report.method, method);
    if let Some(exp) = expected {
        assert_eq!(
            [out.num_vertices(), out.num_edges(), out.num_faces()],
            exp,
            "{name}: V/E/F ({method}), report {report:?}"
        );
    }
    out
}

/// Expected V/E/F of the topological split.
fn split_counts(m: &Mesh) -> [usize; 3] {
    let s: usize = m.faces().map(|f| m.face_arity(f)).sum();
    [
        m.num_vertices() + m.num_edges() + m.num_faces(),
        2 * m.num_edges() + s,
        s,
    ]
}

// ----- split --------------------------------------------------------------

#[test]
fn split_cases() {
    let one = polygons(
        &[p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.)],
        &[vec![0, 1, 2]],
    );
    check("one triangle", &one, Method::Split, Some([7, 9, 3]));
    check(
        "tetrahedron",
        &tetrahedron(),
        Method::Split,
        Some([14, 24, 12]),
    );
    let mixed = mixed_tri_quad_pentagon();
    // V = 8 + 10 + 3, E = 2 * 10 + (5 + 4 + 3), F = 12.
    check(
        "tri+quad+pentagon",
        &mixed,
        Method::Split,
        Some([21, 32, 12]),
    );
    let tri_grid = triangulate(&grid(3, 2), &[false, true]);
    let exp = split_counts(&tri_grid);
    check("triangulated grid", &tri_grid, Method::Split, Some(exp));
    let quad_torus = torus(4, 5).mesh();
    let exp = split_counts(&quad_torus);
    check("quad torus", &quad_torus, Method::Split, Some(exp));
}

#[test]
fn split_places_midpoints_and_centroids() {
    let one = polygons(
        &[p(0., 0., 0.), p(3., 0., 0.), p(0., 3., 0.)],
        &[vec![0, 1, 2]],
    );
    let out = split_to_quads(&one).expect("valid");
    let pos = out.positions();
    assert_eq!(pos[..3], [p(0., 0., 0.), p(3., 0., 0.), p(0., 3., 0.)]);
    let mut mids: Vec<[i64; 3]> = pos[3..6]
        .iter()
        .map(|q| [(q.x * 2.0) as i64, (q.y * 2.0) as i64, 0])
        .collect();
    mids.sort();
    assert_eq!(mids, [[0, 3, 0], [3, 0, 0], [3, 3, 0]]);
    assert_eq!(pos[6], p(1., 1., 0.));
}

// ----- pairing ---------------------------------------------------------------

#[test]
fn pairing_a_triangulated_grid_recovers_every_square() {
    for (nx, ny, diag) in [
        (1, 1, vec![false]),
        (4, 3, vec![false, true, true]),
        (6, 6, vec![true]),
    ] {
        let spec = grid(nx, ny);
        let tri = triangulate(&spec, &diag);
        let (paired, rep) = pair_triangles(&tri).expect("valid");
        assert_eq!(rep.triangles, 2 * nx * ny);
        assert_eq!(rep.pairs, nx * ny, "{nx}x{ny}");
        assert_eq!(rep.unpaired_triangles, 0);
        assert!(paired.is_pure_quad());
        // The squares are the best pairs: quality 1, and the grid's edges.
        assert!((rep.mean_pair_quality - 1.0).abs() < 1e-12, "{rep:?}");
        let exp = [spec.positions.len(), spec.mesh().num_edges(), nx * ny];
        let out = check("grid pairing", &tri, Method::Pair, Some(exp));
        assert_eq!(out, paired, "pure-quad pairing is returned as is");
    }
}

#[test]
fn pairing_closed_triangle_meshes_is_perfect() {
    // Every pair of a tetrahedron has all four corners: one pair is taken,
    // the other would duplicate it, so 1 quad + 2 triangles are split.
    let (_, rep) = pair_triangles(&tetrahedron()).expect("valid");
    assert_eq!((rep.pairs, rep.unpaired_triangles), (1, 2));
    check(
        "tetrahedron",
        &tetrahedron(),
        Method::Pair,
        Some([12, 20, 10]),
    );
    check("octahedron", &octahedron(), Method::Pair, Some([6, 8, 4]));
    let sphere = triangulate(&cube_sphere(4, true), &[true, false, false]);
    let (_, rep) = pair_triangles(&sphere).expect("valid");
    assert_eq!(rep.unpaired_triangles, 0, "{rep:?}");
    assert!(!rep.budget_exhausted);
}

#[test]
fn pairing_an_odd_triangle_count_splits_the_remainder() {
    // A triangulated 2x2 grid (8 triangles) and one more triangle on its
    // bottom side: 9 triangles, at most 4 pairs.
    let spec = grid(2, 2);
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for q in &spec.quads {
        faces.push(vec![q[0], q[1], q[2]]);
        faces.push(vec![q[0], q[2], q[3]]);
    }
    let mut pos = spec.positions.clone();
    pos.push(p(0.5, -0.8, 0.0));
    faces.push(vec![0, pos.len() as u32 - 1, 1]);
    let tri = polygons(&pos, &faces);
    let (mixed, rep) = pair_triangles(&tri).expect("valid");
    assert_eq!((rep.pairs, rep.unpaired_triangles), (4, 1), "{rep:?}");
    assert!(!mixed.is_pure_quad());
    let exp = split_counts(&mixed);
    assert_eq!(exp[2], 4 * 4 + 3);
    check("odd triangles", &tri, Method::Pair, Some(exp));
    let (_, qrep) = quadrangulate(&tri, Method::Pair).expect("valid");
    assert!(qrep.split_applied);
}

#[test]
fn pairing_a_mixed_mesh_keeps_quads_and_splits_ngons() {
    let mixed = mixed_tri_quad_pentagon();
    let (paired, rep) = pair_triangles(&mixed).expect("valid");
    assert_eq!((rep.triangles, rep.pairs, rep.other_faces), (1, 0, 1));
    assert_eq!(paired.num_faces(), 3);
    check(
        "mixed pairing",
        &mixed,
        Method::Pair,
        Some(split_counts(&mixed)),
    );
}

#[test]
fn quad_quality_cases() {
    let sq = [p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(0., 1., 0.)];
    let cases: &[(&str, [DVec3; 4], f64)] = &[
        ("unit square", sq, 1.0),
        // 45-degree corners: 1 - (2/pi)(pi/4) = 0.5.
        (
            "rhombus",
            [p(0., 0., 0.), p(1., 0., 0.), p(2., 1., 0.), p(1., 1., 0.)],
            0.5,
        ),
        (
            "arrow (non-convex)",
            [p(0., 0., 0.), p(2., 1., 0.), p(0., 2., 0.), p(0.5, 1., 0.)],
            0.0,
        ),
        ("repeated corner", [sq[0], sq[0], sq[2], sq[3]], 0.0),
        // Folded 90 degrees over the 0-2 diagonal halves the planarity factor.
        (
            "folded",
            [p(0., 0., 0.), p(1., -1., 0.), p(2., 0., 0.), p(1., 0., 1.)],
            f64::NAN,
        ),
    ];
    for (name, quad, expected) in cases {
        let q = quad_quality(*quad);
        assert!((0.0..=1.0).contains(&q), "{name}: {q}");
        if expected.is_nan() {
            assert!(q < 0.5, "{name}: {q}");
        } else {
            assert!((q - expected).abs() < 1e-9, "{name}: {q} != {expected}");
        }
    }
}

// ----- conversion and folders --------------------------------------------------

#[test]
fn convert_reports_counts_and_quality() {
    let tri = triangulate(&torus(6, 5), &[false, true]);
    let opts = ConvertOptions {
        method: Method::Pair,
        target_edges: None,
        quadric: 0.0,
    };
    let (out, rep) = convert(&tri, &opts).expect("valid");
    assert_eq!(
        rep.input_counts,
        [tri.num_vertices(), tri.num_edges(), tri.num_faces()]
    );
    assert_eq!(
        rep.counts,
        [out.num_vertices(), out.num_edges(), out.num_faces()]
    );
    assert_eq!((rep.input_genus, rep.genus), (1, 1));
    assert!(rep.min_corner_angle_deg > 0.0 && rep.min_corner_angle_deg <= 90.0);
    assert!((0.0..=1.0).contains(&rep.non_convex_share));
}

#[test]
fn convert_simplifies_to_the_target() {
    use quadmesh_ops::simplify::SimplifyStatus;
    // 288 triangles -> 144 quads, 288 edges; both methods down to 120 edges.
    let tri = triangulate(&torus(12, 12), &[false, true, true]);
    for method in [Method::Pair, Method::Split] {
        let opts = ConvertOptions {
            method,
            target_edges: Some(120),
            quadric: 0.0,
        };
        let (out, rep) = convert(&tri, &opts).expect("valid");
        out.check_invariants().expect("valid");
        assert!(out.is_compact());
        let status = rep.simplify.as_ref().map(|s| s.status);
        assert!(
            matches!(
                status,
                Some(SimplifyStatus::AtTarget | SimplifyStatus::OneAbove)
            ),
            "{method}: {status:?}"
        );
        assert!(
            (120..=121).contains(&out.num_edges()),
            "{method}: {}",
            out.num_edges()
        );
        assert_eq!((rep.genus, out.euler_characteristic()), (1, 0), "{method}");
        assert!(rep.quad_counts[1] > rep.counts[1]);
    }
}

// ----- properties ------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// On the pure-quad meshes that the split and Catmull-Clark return (laid
    /// out as `Mesh::from_soup` builds them), `simplify_quads` gives
    /// `convert`'s mesh id for id (training's canonical re-tessellation
    /// relies on it), and a valid mesh at the target; so does the token path
    /// (`*_checked`, then `simplify_checked_quads`, which skips the checks
    /// the token stands for), and its token's mesh passes the checker.
    #[test]
    fn simplify_quads_is_convert_on_built_quads(
        spec in arb_quad_mesh(),
        smooth in any::<bool>(),
        share in 0.2f64..0.9,
    ) {
        let base = spec.mesh();
        let (quads, token) = if smooth {
            (
                quadmesh_ops::subdivide::catmull_clark(&base).expect("subdivides"),
                quadmesh_ops::subdivide::catmull_clark_checked(&base).expect("subdivides"),
            )
        } else {
            (
                split_to_quads(&base).expect("splits"),
                split_to_quads_checked(&base).expect("splits"),
            )
        };
        token.mesh().check_invariants().expect("the token's mesh is valid");
        prop_assert_eq!(token.mesh(), &quads);
        let target = ((quads.num_edges() as f64 * share) as usize).max(16);
        let opts = ConvertOptions {
            method: Method::Pair,
            target_edges: Some(target),
            quadric: 0.0,
        };
        let (want, _) = convert(&quads, &opts).expect("converts");
        let got = simplify_quads(quads, target).expect("simplifies");
        got.check_invariants().expect("valid");
        prop_assert_eq!(&got, &want);
        let got = simplify_checked_quads(token, target).expect("simplifies");
        prop_assert_eq!(got, want);
    }

    /// The split builds its mesh from edges it knows by construction
    /// (`Mesh::from_keyed_soup`): it is, id for id, the mesh `Mesh::from_soup` builds from
    /// the split's own faces, for quad meshes, triangulated ones (triangles and quads) and
    /// the split of a split (the token path of the canonical re-tessellation).
    #[test]
    fn the_split_is_from_soup_of_its_faces(
        spec in arb_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..16),
    ) {
        let as_built = |m: &Mesh| {
            let positions = m.vertices().map(|v| m.position(v)).collect();
            let faces: Vec<Vec<u32>> = m
                .faces()
                .map(|f| m.face_vertices(f).map(|v| v.index() as u32).collect())
                .collect();
            let soup = quadmesh_core::PolygonSoup::from_faces(positions, &faces);
            Mesh::from_soup(&soup, &Default::default()).expect("the split's faces build").0
        };
        for base in [spec.mesh(), triangulate(&spec, &diag)] {
            let split = split_to_quads(&base).expect("splits");
            prop_assert_eq!(&as_built(&split), &split);
            let token = split_to_quads_checked(&base).expect("splits");
            let twice = quadmesh_ops::quadrangulate::split_checked_quads(&token).expect("splits");
            prop_assert_eq!(&as_built(twice.mesh()), twice.mesh());
            prop_assert_eq!(twice.mesh(), &split_to_quads(&split).expect("splits"));
        }
    }

    /// Random triangulated quad meshes (open, closed, several components,
    /// genus 0 and 1): both methods give valid pure-quad meshes with the
    /// same topology; the split has the promised counts; pairing a closed
    /// mesh pairs every triangle.
    #[test]
    fn quadrangulation_preserves_topology(
        spec in arb_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..16),
    ) {
        let tri = triangulate(&spec, &diag);
        prop_assert_eq!(tri.euler_characteristic(), spec.euler);
        check("split", &tri, Method::Split, Some(split_counts(&tri)));
        check("pair", &tri, Method::Pair, None);
        let (_, rep) = pair_triangles(&tri).expect("valid");
        prop_assert!(!rep.budget_exhausted);
        if spec.boundary_loops == 0 {
            prop_assert_eq!(rep.unpaired_triangles, 0, "{:?}", rep);
        }
        prop_assert_eq!(rep.pairs * 2 + rep.unpaired_triangles, rep.triangles);
    }
}

// ----- large polygons ----------------------------------------------------------

#[path = "../examples/polygon_scaling/shapes.rs"]
mod shapes;
use shapes::{cap, disc, ringed_disc};

fn max_valence(m: &Mesh) -> usize {
    m.vertices().map(|v| m.valence(v)).max().unwrap_or(0)
}

/// Simplifying around a vertex costs its valence on every check and update
/// (an edge collapse's link check pairs the rings of both ends), so the
/// largest valence bounds the work per operation. A centroid split of an
/// n-gon made one vertex of valence n, and converting it took time ~n^2
/// (63 s of CPU for 100k corners); the strip keeps every valence at most 4.
#[test]
fn large_polygons_become_quads_of_bounded_valence() {
    let cases = [
        ("disc 20000", disc(20000)),
        ("disc 20001", disc(20001)),
        ("cap 20000", cap(20000)),
        ("cap 2001", cap(2001)),
        ("ringed disc 2001", ringed_disc(2001)),
    ];
    for (name, mesh) in &cases {
        for method in [Method::Pair, Method::Split] {
            let out = check(name, mesh, method, None);
            let v = max_valence(&out);
            assert!(v <= 4, "{name} ({method}): a vertex of valence {v}");
        }
    }
    // Pairing an even disc gives its strip: with the face's own sides as the
    // boundary and no inner vertex, the fewest edges a quad mesh can have.
    check(
        "disc 20000",
        &disc(20000),
        Method::Pair,
        Some([20000, 29998, 9999]),
    );
    // An odd disc gets one midpoint on a side, then the same.
    check(
        "disc 20001",
        &disc(20001),
        Method::Pair,
        Some([20002, 30001, 10000]),
    );
    // Even caps are cut and need no split: n side quads and 2 strips.
    check(
        "cap 2000",
        &cap(2000),
        Method::Pair,
        Some([4000, 7996, 3998]),
    );
}

#[test]
fn the_report_counts_the_faces_cut_into_strips() {
    let strips = |m: &Mesh| quadrangulate(m, Method::Pair).map(|(_, r)| r.strips).ok();
    assert_eq!(strips(&cap(2001)), Some(2));
    assert_eq!(strips(&disc(32)), Some(1));
    assert_eq!(strips(&disc(31)), Some(0));
    assert_eq!(strips(&mixed_tri_quad_pentagon()), Some(0));
}

/// A large face converts to a valid mesh near the target when the target
/// can be reached (a closed mesh), and to the fewest edges its kept
/// boundary allows otherwise, with no vertex of runaway valence.
#[test]
fn converting_large_polygons_reaches_the_target_or_the_boundary() {
    use quadmesh_ops::simplify::SimplifyStatus;
    let opts = ConvertOptions {
        method: Method::Pair,
        target_edges: Some(2000),
        quadric: 0.0,
    };
    let run = |name: &str, m: &Mesh| match convert(m, &opts) {
        Ok((out, rep)) => {
            if let Err(v) = out.check_invariants() {
                panic!("{name}: invalid output: {v}");
            }
            let v = max_valence(&out);
            assert!(v <= 64, "{name}: a vertex of valence {v}");
            assert_eq!(rep.genus, m.genus(), "{name}");
            let status = rep.simplify.as_ref().map(|s| s.status);
            (out.num_edges(), status, rep.quad_counts[1])
        }
        Err(e) => panic!("{name}: {e}"),
    };
    for n in [4000, 4001] {
        let (edges, status, _) = run("cap", &cap(n));
        assert!((2000..=2001).contains(&edges), "cap {n}: {edges} edges");
        assert!(
            matches!(
                status,
                Some(SimplifyStatus::AtTarget | SimplifyStatus::OneAbove)
            ),
            "cap {n}: {status:?}"
        );
    }
    // A disc's boundary is kept, so 4002 boundary edges (one midpoint
    // added) and the strip's 2000 chords are the least it can have.
    let (edges, status, _) = run("disc 4001", &disc(4001));
    assert_eq!(
        (edges, status),
        (6001, Some(SimplifyStatus::TargetNotReached { edges: 6001 }))
    );
    // The ringed disc's odd face leaves a triangle, so the mesh is split
    // (4002 boundary edges): the interior is simplified as far as the
    // merged valences allow.
    let (edges, _, split) = run("ringed disc 2001", &ringed_disc(2001));
    assert!(
        (4002..split / 3).contains(&edges),
        "ringed disc: {edges} of {split} edges"
    );
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-quad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A closed mesh whose large face is listed the wrong way round reads with
/// that face reversed (the orientation repair looks each neighbour's
/// direction up instead of scanning the large face), then converts.
#[test]
fn a_misoriented_large_face_is_repaired_on_reading() {
    use std::fmt::Write as _;
    let n = 2001;
    let mesh = cap(n);
    let dir = temp_dir("misoriented");
    let path = dir.join("cap.off");
    let mut text = format!("OFF\n{} {} 0\n", mesh.num_vertices(), mesh.num_faces());
    for v in mesh.vertices() {
        let q = mesh.position(v);
        let _ = writeln!(text, "{} {} {}", q.x, q.y, q.z);
    }
    for f in mesh.faces() {
        let mut c: Vec<usize> = mesh.face_vertices(f).map(|v| v.index()).collect();
        // The top face (corners n..2n) is written reversed.
        if c.len() == n && c.iter().all(|&i| i >= n) {
            c.reverse();
        }
        let _ = write!(text, "{}", c.len());
        for i in c {
            let _ = write!(text, " {i}");
        }
        text.push('\n');
    }
    std::fs::write(&path, text).expect("write the OFF file");
    let (read, load) = match read_polygon_mesh(&path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(load.faces_flipped, 1);
    assert_eq!(read.num_faces(), n + 2);
    read.check_connectivity().expect("repaired");
    let opts = ConvertOptions {
        method: Method::Pair,
        target_edges: Some(2000),
        quadric: 0.0,
    };
    let (out, _) = convert(&read, &opts).expect("converts");
    assert_eq!(out.num_edges(), 2000);
    let _ = std::fs::remove_dir_all(&dir);
}
