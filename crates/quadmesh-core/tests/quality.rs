//! Degenerate geometry is accepted topologically and reported by
//! [`quality_report`].

use quadmesh_core::{DVec3, Mesh, quality_report};

fn mesh(points: &[[f64; 3]], quads: &[[u32; 4]]) -> Mesh {
    let p: Vec<DVec3> = points.iter().map(|&a| DVec3::from_array(a)).collect();
    let m = Mesh::from_quads(&p, quads).expect("topologically valid");
    m.check_invariants().expect("valid");
    m
}

/// Expected figures of one case: zero-area faces, zero-length edges and
/// coincident vertex pairs (by index), share of non-convex faces.
struct Want {
    zero_area: &'static [usize],
    zero_length: &'static [usize],
    coincident: &'static [[usize; 2]],
    non_convex: f64,
}

/// The one helper: the report of `m` matches `want`.
fn check(name: &str, m: &Mesh, want: Want) {
    let r = quality_report(m);
    let idx = |v: Vec<usize>| v;
    assert_eq!(
        idx(r.zero_area_faces.iter().map(|f| f.index()).collect()),
        want.zero_area,
        "{name}: zero-area faces"
    );
    assert_eq!(
        idx(r.zero_length_edges.iter().map(|e| e.index()).collect()),
        want.zero_length,
        "{name}: zero-length edges"
    );
    let pairs: Vec<[usize; 2]> = r
        .coincident_vertices
        .iter()
        .map(|[a, b]| [a.index(), b.index()])
        .collect();
    assert_eq!(pairs, want.coincident, "{name}: coincident vertices");
    assert_eq!(
        r.non_convex_share, want.non_convex,
        "{name}: non-convex share"
    );
    assert!(r.min_corner_angle <= r.max_corner_angle, "{name}: angles");
}

const SQUARE: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

#[test]
fn clean_square() {
    let m = mesh(&SQUARE, &[[0, 1, 2, 3]]);
    check(
        "square",
        &m,
        Want {
            zero_area: &[],
            zero_length: &[],
            coincident: &[],
            non_convex: 0.0,
        },
    );
    let r = quality_report(&m);
    let right = std::f64::consts::FRAC_PI_2;
    assert!((r.min_corner_angle - right).abs() < 1e-12);
    assert!((r.max_corner_angle - right).abs() < 1e-12);
    assert!((r.diagonal - 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn zero_area_quad_is_accepted_and_reported() {
    // All four corners on a line.
    let line = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 0.0, 0.0],
    ];
    let m = mesh(&line, &[[0, 1, 2, 3]]);
    let r = quality_report(&m);
    assert_eq!(r.zero_area_faces.len(), 1);
    assert!(r.zero_length_edges.is_empty() && r.coincident_vertices.is_empty());
    // A square next to a quad folded flat onto its shared edge.
    let pts = [
        SQUARE[0],
        SQUARE[1],
        SQUARE[2],
        SQUARE[3],
        [1.0, 0.0, 0.0 + 1e-20],
        [1.0, 1.0, 1e-20],
    ];
    let m = mesh(&pts, &[[0, 1, 2, 3], [1, 4, 5, 2]]);
    check(
        "folded",
        &m,
        Want {
            zero_area: &[1],
            zero_length: &[4, 6],
            coincident: &[[1, 4], [2, 5]],
            non_convex: 0.0,
        },
    );
}

#[test]
fn coincident_vertices_are_accepted_and_reported() {
    // Two corners of one quad at the same place: a zero-length edge.
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let m = mesh(&pts, &[[0, 1, 2, 3]]);
    check(
        "collapsed edge",
        &m,
        Want {
            zero_area: &[],
            zero_length: &[1],
            coincident: &[[1, 2]],
            non_convex: 0.0,
        },
    );
    // An unwelded seam: two components whose border vertices coincide, with
    // no edge between them.
    let pts = [
        SQUARE[0],
        SQUARE[1],
        SQUARE[2],
        SQUARE[3],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let m = mesh(&pts, &[[0, 1, 2, 3], [4, 5, 6, 7]]);
    assert_eq!(m.num_components(), 2);
    assert_eq!(m.num_boundary_edges(), 8);
    check(
        "seam",
        &m,
        Want {
            zero_area: &[],
            zero_length: &[],
            coincident: &[[1, 4], [2, 7]],
            non_convex: 0.0,
        },
    );
    // Every vertex at one point: valid topology, every pair reported
    // against the lowest vertex, every face of zero area.
    let m = mesh(&[[5.0, 5.0, 5.0]; 4], &[[0, 1, 2, 3]]);
    check(
        "point",
        &m,
        Want {
            zero_area: &[0],
            zero_length: &[0, 1, 2, 3],
            coincident: &[[0, 1], [0, 2], [0, 3]],
            non_convex: 0.0,
        },
    );
}

#[test]
fn far_from_origin_and_non_convex() {
    // A unit square a billion units away is not degenerate.
    let far: Vec<[f64; 3]> = SQUARE
        .iter()
        .map(|p| [p[0] + 1e9, p[1] - 1e9, p[2] + 1e9])
        .collect();
    let m = mesh(&far, &[[0, 1, 2, 3]]);
    check(
        "far",
        &m,
        Want {
            zero_area: &[],
            zero_length: &[],
            coincident: &[],
            non_convex: 0.0,
        },
    );
    // An arrowhead: the corner at (1, 1) turns the other way.
    let dart = [
        [0.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [0.0, 2.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let m = mesh(&dart, &[[0, 1, 2, 3]]);
    check(
        "dart",
        &m,
        Want {
            zero_area: &[],
            zero_length: &[],
            coincident: &[],
            non_convex: 1.0,
        },
    );
    let r = quality_report(&m);
    assert!(
        (r.max_corner_angle - 1.5 * std::f64::consts::PI).abs() < 1e-12,
        "{}",
        r.max_corner_angle
    );
}
