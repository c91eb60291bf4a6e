//! MeshPool's mesh half: validity, partition of groups, stopping rule, errors.

mod common;

use proptest::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_core::testing::{arb_closed_quad_mesh, arb_quad_mesh, cube_sphere, grid, torus};
use quadmesh_ops::{OpRecord, Placement, PoolError, PoolScratch, diagonal_collapse, pool_mesh};

fn priorities(n: usize, seed: &[f32]) -> Vec<f32> {
    (0..n)
        .map(|i| seed[i % seed.len()] * (1.0 + (i % 7) as f32))
        .collect()
}

/// Pool and check everything the outcome promises.
fn check(mesh: &Mesh, prio: &[f32], target: usize, scratch: &mut PoolScratch) -> Mesh {
    let mut m = mesh.clone();
    let n = m.num_edges();
    let out = pool_mesh(&mut m, prio, target, scratch).expect("pool");
    m.check_invariants().expect("pooled mesh valid");
    common::assert_no_folds(&m);
    assert!(m.is_compact());
    assert_eq!(m.euler_characteristic(), mesh.euler_characteristic());
    assert_eq!(out.edges_out, m.num_edges());
    assert_eq!(out.group_of.len(), n);
    let mut members = vec![0usize; out.edges_out];
    for &g in &out.group_of {
        assert!((g as usize) < out.edges_out);
        members[g as usize] += 1;
    }
    assert!(
        members.iter().all(|&c| c > 0),
        "every output edge has a group"
    );
    if n >= target {
        assert!(out.edges_out >= target, "never below the target");
    }
    assert_eq!(out.target_reached, out.edges_out <= target + 1);
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn pools_closed_meshes(spec in arb_closed_quad_mesh(),
                           seed in proptest::collection::vec(0.0f32..10.0, 1..16),
                           frac in 0.2f64..0.9) {
        let m = spec.mesh();
        let n = m.num_edges();
        let target = ((n as f64) * frac) as usize;
        let mut scratch = PoolScratch::new();
        check(&m, &priorities(n, &seed), target, &mut scratch);
    }

    #[test]
    fn pools_meshes_with_boundary(spec in arb_quad_mesh(),
                                  seed in proptest::collection::vec(0.0f32..10.0, 1..16)) {
        let m = spec.mesh();
        let n = m.num_edges();
        let mut scratch = PoolScratch::new();
        check(&m, &priorities(n, &seed), n * 3 / 10, &mut scratch);
    }
}

#[test]
fn reaches_target_on_regular_meshes() {
    let mut scratch = PoolScratch::new();
    for (spec, target) in [(cube_sphere(8, true), 200), (torus(12, 16), 191)] {
        let m = spec.mesh();
        let n = m.num_edges();
        let prio: Vec<f32> = (0..n).map(|i| ((i * 7919) % 1000) as f32).collect();
        let out = check(&m, &prio, target, &mut scratch);
        let e = out.num_edges();
        assert!(
            e == target || e == target + 1,
            "{e} edges for target {target}"
        );
    }
}

#[test]
fn warm_scratch_gives_the_same_result() {
    let m = cube_sphere(6, true).mesh();
    let n = m.num_edges();
    let prio: Vec<f32> = (0..n).map(|i| ((i * 31) % 97) as f32).collect();
    let mut warm = PoolScratch::new();
    let a = check(&m, &prio, n / 2, &mut warm);
    let b = check(&m, &prio, n / 2, &mut warm);
    let c = check(&m, &prio, n / 2, &mut PoolScratch::new());
    assert_eq!(a, b);
    assert_eq!(a, c);
}

#[test]
fn groups_follow_surviving_slots() {
    // edge 0 is the only cheap one: one collapse, on a regular torus no
    // doublet follows, so exactly two groups of two and the rest singletons
    let m = torus(6, 6).mesh();
    let n = m.num_edges();
    let mut prio = vec![10.0f32; n];
    prio[0] = 0.0;
    let mut mm = m.clone();
    let out = pool_mesh(&mut mm, &prio, n - 2, &mut PoolScratch::new()).expect("pool");
    assert_eq!(out.edges_out, n - 2);
    // exactly two input edges share a group with another one
    let mut size = vec![0; out.edges_out];
    for &g in &out.group_of {
        size[g as usize] += 1;
    }
    assert_eq!(size.iter().filter(|&&s| s == 2).count(), 2);
    assert_eq!(size.iter().filter(|&&s| s == 1).count(), out.edges_out - 2);
}

#[test]
fn tiny_and_boundary_heavy_meshes_just_return() {
    let mut scratch = PoolScratch::new();
    // the cube's 12 edges with a target above its size: untouched
    let cube = cube_sphere(1, false).mesh();
    let mut m = cube.clone();
    let out = pool_mesh(&mut m, &[1.0; 12], 20, &mut scratch).expect("pool");
    assert_eq!(m, cube);
    assert!(out.target_reached);
    assert_eq!(out.group_of, (0..12).collect::<Vec<u32>>());
    // target 0 on the cube and on a grid of mostly boundary: no panic
    for spec in [cube_sphere(1, false), grid(2, 2), grid(1, 1), grid(5, 1)] {
        let m = spec.mesh();
        let n = m.num_edges();
        let out = check(&m, &vec![1.0; n], 0, &mut scratch);
        assert!(out.num_edges() > 1);
    }
    // NaN and infinite priorities are ordered, not a panic
    let m = torus(4, 4).mesh();
    let mut p = vec![f32::NAN; m.num_edges()];
    p[1] = f32::INFINITY;
    p[2] = -1.0;
    check(&m, &p, 10, &mut scratch);
}

#[test]
fn refuses_bad_input_unchanged() {
    let mut m = torus(4, 4).mesh();
    let before = m.clone();
    assert_eq!(
        pool_mesh(&mut m, &[0.0; 3], 10, &mut PoolScratch::new()),
        Err(PoolError::PriorityLength {
            expected: 32,
            found: 3
        })
    );
    assert_eq!(m, before);
    let f = m.faces().next().expect("face");
    let c = m.quad_vertices(f).expect("quad")[0];
    diagonal_collapse(&mut m, f, c, Placement::Midpoint, &mut OpRecord::new()).expect("collapse");
    let before = m.clone();
    let r = pool_mesh(&mut m, &[0.0; 30], 10, &mut PoolScratch::new());
    assert!(matches!(r, Err(PoolError::NotCompact { .. })));
    assert_eq!(m, before);
}
