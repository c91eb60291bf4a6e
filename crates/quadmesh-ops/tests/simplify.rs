//! The simplifier: every random closed mesh to 30% of its edges (or a typed
//! reason), valid results, cached heap keys equal to fresh ones.

mod common;

use proptest::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_core::testing::{arb_closed_quad_mesh, arb_quad_mesh, cube_sphere, grid, torus};
use quadmesh_ops::{
    ExternalPriority, GeometricPriority, SimplifyError, SimplifyOptions, SimplifyStatus, simplify,
};

fn verify_opts() -> SimplifyOptions {
    SimplifyOptions {
        verify: true,
        ..SimplifyOptions::default()
    }
}

fn check(mesh: &Mesh, target: usize, opts: &SimplifyOptions) -> (Mesh, SimplifyStatus) {
    let mut m = mesh.clone();
    let out = simplify(&mut m, &mut GeometricPriority::default(), target, opts).expect("simplify");
    m.check_invariants().expect("valid result");
    common::assert_no_folds(&m);
    assert_eq!(m.euler_characteristic(), mesh.euler_characteristic());
    assert_eq!(out.edges, m.num_edges());
    match out.status {
        SimplifyStatus::AtTarget => assert!(out.edges <= target),
        SimplifyStatus::OneAbove => assert_eq!(out.edges, target + 1),
        SimplifyStatus::TargetNotReached { edges } => {
            assert_eq!(edges, out.edges);
            assert!(edges > target + 1);
        }
    }
    if mesh.num_edges() >= target {
        assert!(out.edges >= target);
    }
    (m, out.status)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn closed_meshes_to_30_percent(spec in arb_closed_quad_mesh()) {
        let m = spec.mesh();
        let target = m.num_edges() * 3 / 10;
        check(&m, target, &verify_opts());
    }

    #[test]
    fn meshes_with_boundary(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        let boundary_before = m.num_boundary_edges();
        let target = m.num_edges() * 3 / 10;
        let (out, _) = check(&m, target, &verify_opts());
        prop_assert_eq!(out.num_boundary_edges(), boundary_before, "boundary edges are never collapsed");
    }
}

#[test]
fn regular_closed_meshes_reach_30_percent() {
    for spec in [cube_sphere(6, true), torus(10, 12)] {
        let m = spec.mesh();
        let target = m.num_edges() * 3 / 10;
        let (_, status) = check(&m, target, &SimplifyOptions::default());
        assert!(
            matches!(status, SimplifyStatus::AtTarget | SimplifyStatus::OneAbove),
            "{status:?}"
        );
    }
}

#[test]
fn only_edge_or_only_diagonal_collapses() {
    let m = torus(8, 8).mesh();
    for (e, d) in [(true, false), (false, true)] {
        let opts = SimplifyOptions {
            edge_collapses: e,
            diagonal_collapses: d,
            verify: true,
            ..SimplifyOptions::default()
        };
        let mut mm = m.clone();
        let out = simplify(&mut mm, &mut GeometricPriority::default(), 60, &opts).expect("ok");
        mm.check_invariants().expect("valid");
        assert!(out.edges < m.num_edges());
        assert_eq!(out.edge_collapses > 0, e);
        assert_eq!(out.diagonal_collapses > 0, d);
    }
}

#[test]
fn external_priority_and_stuck_meshes() {
    let m = cube_sphere(4, false).mesh();
    let costs: Vec<f32> = (0..m.num_edges()).map(|i| (i % 13) as f32).collect();
    let mut mm = m.clone();
    let out = simplify(
        &mut mm,
        &mut ExternalPriority { edge_costs: &costs },
        100,
        &verify_opts(),
    )
    .expect("ok");
    assert_eq!(out.diagonal_collapses, 0);
    mm.check_invariants().expect("valid");
    // a single quad and the bare cube cannot reach 0 edges: a typed outcome
    for spec in [grid(1, 1), cube_sphere(1, false)] {
        let (_, status) = check(&spec.mesh(), 0, &verify_opts());
        assert!(
            matches!(status, SimplifyStatus::TargetNotReached { .. }),
            "{status:?}"
        );
    }
}

#[test]
fn invalid_input_is_refused() {
    use quadmesh_core::unchecked::UncheckedEdits;
    let mut m = cube_sphere(2, false).mesh();
    // corrupt a copy through the raw edits that operator crates use
    let h = m.halfedges().next().expect("h");
    let v = m.vertices().nth(3).expect("v");
    m.raw_set_head(h, v);
    let before = m.clone();
    let r = simplify(
        &mut m,
        &mut GeometricPriority::default(),
        10,
        &SimplifyOptions::default(),
    );
    assert!(matches!(r, Err(SimplifyError::InvalidInput(_))));
    assert_eq!(m, before);
}
