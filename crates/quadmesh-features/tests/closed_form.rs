//! Closed-form feature values on meshes whose geometry is known exactly.

use std::f64::consts::{FRAC_PI_2, PI};

use quadmesh_core::testing::{MeshSpec, cube_sphere, grid};
use quadmesh_core::{DVec3, EdgeId, Mesh};
use quadmesh_features::{NUM_FEATURES, compute};

/// The one helper of this file: every edge's row equals `expected(mesh, e)`
/// to 1e-6, and the boundary-edge count is `boundary`.
fn check(mesh: &Mesh, boundary: usize, expected: impl Fn(&Mesh, EdgeId) -> [f64; NUM_FEATURES]) {
    mesh.check_invariants().expect("valid fixture");
    let data = compute(mesh);
    assert_eq!(data.num_edges, mesh.num_edges());
    assert_eq!(data.boundary_edges, boundary);
    for (i, e) in mesh.edges().enumerate() {
        let got = data.features_of(i).expect("row");
        let want = expected(mesh, e);
        for k in 0..NUM_FEATURES {
            assert!(
                (f64::from(got[k]) - want[k]).abs() <= 1e-6 * want[k].abs().max(1.0),
                "edge {e} channel {k}: got {got:?}, expected {want:?}"
            );
        }
    }
}

const SQUARE: [f64; 7] = [PI, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 1.0, 1.0];
const CUBE_EDGE: [f64; 7] = [
    FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 1.0, 1.0,
];

fn transformed(mut spec: MeshSpec, f: impl Fn(DVec3) -> DVec3) -> Mesh {
    spec.positions.iter_mut().for_each(|p| *p = f(*p));
    spec.mesh()
}

#[test]
fn unit_cube_every_edge_is_a_right_dihedral() {
    // cube_sphere(1) spans [-1, 1]^3: halve it to the unit cube.
    let cube = transformed(cube_sphere(1, false), |p| p * 0.5 + 0.5);
    check(&cube, 0, |_, _| CUBE_EDGE);
}

#[test]
fn subdivided_cube_is_flat_inside_faces() {
    // Size 2, as in the original's bug report: flat edges must read pi, not 1.6.
    for n in [2, 3] {
        let cube = cube_sphere(n, false).mesh();
        let on_cube_edge = |m: &Mesh, e: EdgeId| {
            // Both endpoints have two coordinates at +-1.
            m.edge_vertices(e).iter().all(|&v| {
                let p = m.position(v);
                p.to_array().iter().filter(|c| c.abs() == 1.0).count() >= 2
            })
        };
        let sharp = cube.edges().filter(|&e| on_cube_edge(&cube, e)).count();
        assert_eq!(sharp, 12 * n);
        check(&cube, 0, |m, e| {
            if on_cube_edge(m, e) {
                CUBE_EDGE
            } else {
                SQUARE
            }
        });
    }
}

#[test]
fn flat_grid_is_flat_with_mirrored_boundary() {
    let g = grid(4, 3).mesh();
    check(&g, 2 * (4 + 3), |_, _| SQUARE);
}

#[test]
fn rectangle_grid_has_right_angles_and_equal_diagonals() {
    // 3 x 0.25 rectangles: the diagonals of a rectangle are equal, so both
    // ratios are 1 whatever the aspect; tilted out of the xy plane.
    let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let g = transformed(grid(3, 5), |p| {
        rot * DVec3::new(3.0 * p.x, 0.25 * p.y, 0.0) + 7.0
    });
    check(&g, 2 * (3 + 5), |_, _| SQUARE);
}

#[test]
fn sheared_grid_has_known_angles_and_ratios() {
    // Parallelograms with sides (1, 0) and (s, 1): corner angles theta and
    // pi - theta; the diagonals (1 + s, 1) and (1 - s, -1). A horizontal edge
    // has each face's head-side diagonal (1 - s, -1) over (1 + s, 1), a
    // slanted one the inverse.
    for s in [0.3, 0.8, -0.5] {
        let g = transformed(grid(3, 2), |p| DVec3::new(p.x + s * p.y, p.y, 0.0));
        let theta = 1f64.atan2(s).min(PI - 1f64.atan2(s));
        let r = ((1.0 - s).powi(2) + 1.0).sqrt() / ((1.0 + s).powi(2) + 1.0).sqrt();
        check(&g, 2 * (3 + 2), |m, e| {
            let [a, b] = m.edge_vertices(e).map(|v| m.position(v));
            let horizontal = a.y == b.y;
            let q = if horizontal { r } else { 1.0 / r };
            [PI, theta, theta, PI - theta, PI - theta, q, q]
        });
    }
}

#[test]
fn degenerate_geometry_gives_finite_features() {
    // Coincident points, a zero-area quad (all corners on a line) and a
    // zero-length diagonal, on a valid connectivity.
    let mut g = grid(3, 3).mesh();
    let vs: Vec<_> = g.vertices().collect();
    // collapse the first quad's corners onto one line
    for &v in &vs[..4] {
        let p = g.position(v);
        g.set_position(v, DVec3::new(p.x, 0.0, 0.0))
            .expect("finite");
    }
    // make two vertices coincide with a neighbour
    let p5 = g.position(vs[5]);
    g.set_position(vs[6], p5).expect("finite");
    g.set_position(vs[9], p5).expect("finite");
    // and squash everything onto one point
    let mut point = grid(2, 2).mesh();
    for v in point.vertices().collect::<Vec<_>>() {
        point.set_position(v, DVec3::splat(3.0)).expect("finite");
    }
    for m in [&g, &point] {
        let data = compute(m);
        assert!(
            data.features.iter().all(|x| x.is_finite()),
            "{:?}",
            data.features
        );
    }
    check(&point, 8, |_, _| SQUARE);
}
