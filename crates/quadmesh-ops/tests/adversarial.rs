//! Adversarial but valid meshes through pooling (one and several layers,
//! with the unpooling maps), simplification and rotation "augmentation":
//! a vertex of valence 24 (open fan and a closed two-pole sphere), an
//! all-boundary strip, meshes full of doublets, a cube pooled to targets
//! above its size, a genus-6 plate, two components of very different sizes,
//! a 200k-edge torus, zero-area, one-point, collinear and extreme-scale
//! geometry. Each operation either gives a valid result or a typed error;
//! none panics. One `check` helper runs the whole pipeline on a mesh; the
//! families that can be generated run as property tests.

#[path = "adversarial/meshes.rs"]
mod meshes;

use meshes::{Case, cube, fan, genus6, holed_plate, strip, with_doublets, zero_area};
use proptest::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_core::rng::SplitMix64;
use quadmesh_core::testing::{arb_base, cube_sphere, torus};
use quadmesh_ops::{
    GeometricPriority, OpRecord, PoolError, PoolScratch, RotateDir, SimplifyOptions,
    SimplifyStatus, edge_rotate, pool_mesh, simplify, vertex_rotate,
};

/// Pooling priorities: pseudo-random, with NaN, infinities, ties and zeros
/// sprinkled in (the network's priorities are squared norms, but nothing
/// may go wrong with any float).
fn priorities(n: usize, seed: u64) -> Vec<f32> {
    let mut r = SplitMix64::new(seed);
    (0..n)
        .map(|i| match i % 23 {
            0 => f32::NAN,
            5 => f32::INFINITY,
            7 => 0.0,
            11 => 1.0,
            _ => (r.next_u64() % 10_000) as f32 / 100.0,
        })
        .collect()
}

/// Topology every operation must keep.
fn topology(m: &Mesh) -> (i64, i64, usize, usize) {
    (
        m.euler_characteristic(),
        m.genus(),
        m.num_components(),
        m.num_boundary_loops(),
    )
}

fn assert_valid(m: &Mesh, topo: (i64, i64, usize, usize), what: &str) {
    if let Err(v) = m.check_invariants() {
        panic!("{what}: invariant broken: {v}");
    }
    for f in m.faces() {
        let Some(c) = m.quad_vertices(f) else {
            panic!("{what}: face {f} is not a quad")
        };
        for i in 0..4 {
            for j in 0..i {
                assert_ne!(c[i], c[j], "{what}: face {f} repeats a corner");
            }
        }
    }
    assert_eq!(topology(m), topo, "{what}: topology changed");
}

/// Pool `m` to `target`; check the outcome; return the group map.
fn pool_checked(m: &mut Mesh, target: usize, seed: u64, what: &str) -> Vec<u32> {
    let topo = topology(m);
    let n = m.num_edges();
    let prio = priorities(n, seed);
    let before = m.clone();
    let mut scratch = PoolScratch::new();
    let out = match pool_mesh(m, &prio, target, &mut scratch) {
        Ok(o) => o,
        Err(e) => panic!("{what}: pool of a compact mesh to {target} refused: {e}"),
    };
    let what = format!("{what}: pool {n} -> {target}");
    assert_valid(m, topo, &what);
    assert!(m.is_compact(), "{what}: not compact");
    assert_eq!(out.edges_out, m.num_edges(), "{what}: edges_out");
    assert_eq!(out.group_of.len(), n, "{what}: group_of length");
    let mut size = vec![0usize; out.edges_out];
    for &g in &out.group_of {
        assert!(
            (g as usize) < out.edges_out,
            "{what}: group {g} out of range"
        );
        size[g as usize] += 1;
    }
    assert!(
        size.iter().all(|&s| s > 0),
        "{what}: an output edge stands for nothing"
    );
    assert!(
        out.edges_out >= target.min(n),
        "{what}: undershot to {}",
        out.edges_out
    );
    assert!(out.edges_out <= n, "{what}: grew to {}", out.edges_out);
    if out.target_reached {
        assert!(
            out.edges_out <= target + 1,
            "{what}: reached but {}",
            out.edges_out
        );
    } else {
        assert!(
            out.edges_out > target + 1,
            "{what}: not reached at {}",
            out.edges_out
        );
    }
    if n <= target {
        assert_eq!(
            *m, before,
            "{what}: a pool to a target above the size changed the mesh"
        );
    }
    // The same pool twice gives the same result (deterministic); skipped
    // for the 200k-edge mesh to keep the suite fast.
    if n > 50_000 {
        return out.group_of;
    }
    let mut again = before;
    let out2 = pool_mesh(&mut again, &prio, target, &mut scratch).expect("second pool");
    assert_eq!(out2.group_of, out.group_of, "{what}: not deterministic");
    assert_eq!(again, *m, "{what}: not deterministic");
    out.group_of
}

/// Unpool per-edge values through a chain of group maps: the value an
/// input edge gets is the value of the edge its group ended in.
fn unpool(values: &[f32], layers: &[Vec<u32>]) -> Vec<f32> {
    let mut v = values.to_vec();
    for groups in layers.iter().rev() {
        v = groups.iter().map(|&g| v[g as usize]).collect();
    }
    v
}

/// Random edge and vertex rotations (the paper's augmentation: about 10%
/// of the edges), checking after each; returns how many were applied.
fn augment(m: &mut Mesh, seed: u64, what: &str) -> usize {
    let topo = topology(m);
    let mut r = SplitMix64::new(seed);
    let mut rec = OpRecord::new();
    let mut done = 0;
    let tries = (m.num_edges() / 10).clamp(1, 400);
    for k in 0..tries {
        let before = m.clone();
        let res = if k % 2 == 0 {
            let Some(e) = m.edges().nth(r.below(m.num_edges().max(1))) else {
                break;
            };
            let dir = if r.next_u64().is_multiple_of(2) {
                RotateDir::Clockwise
            } else {
                RotateDir::CounterClockwise
            };
            edge_rotate(m, e, dir, &mut rec)
        } else {
            let Some(v) = m.vertices().nth(r.below(m.num_vertices().max(1))) else {
                break;
            };
            vertex_rotate(m, v, &mut rec)
        };
        match res {
            Ok(()) => {
                done += 1;
                assert_valid(m, topo, &format!("{what}: rotation {k}"));
                assert_eq!(
                    (m.num_vertices(), m.num_edges(), m.num_faces()),
                    (
                        before.num_vertices(),
                        before.num_edges(),
                        before.num_faces()
                    ),
                    "{what}: a rotation changed the counts"
                );
            }
            Err(_) => assert_eq!(*m, before, "{what}: refused rotation {k} changed the mesh"),
        }
    }
    done
}

fn simplify_checked(m: &mut Mesh, target: usize, verify: bool, what: &str) {
    let topo = topology(m);
    let n = m.num_edges();
    let opts = SimplifyOptions {
        verify,
        ..SimplifyOptions::default()
    };
    let out = match simplify(m, &mut GeometricPriority::default(), target, &opts) {
        Ok(o) => o,
        Err(e) => panic!("{what}: simplify {n} -> {target} failed: {e}"),
    };
    let what = format!("{what}: simplify {n} -> {target}");
    assert_valid(m, topo, &what);
    assert_eq!(out.edges, m.num_edges(), "{what}: edge count");
    assert!(
        out.edges >= target.min(n),
        "{what}: undershot to {}",
        out.edges
    );
    match out.status {
        SimplifyStatus::AtTarget => assert_eq!(out.edges, target.min(n), "{what}"),
        SimplifyStatus::OneAbove => assert_eq!(out.edges, target + 1, "{what}"),
        SimplifyStatus::TargetNotReached { edges } => {
            assert_eq!(edges, out.edges, "{what}");
            assert!(edges > target + 1, "{what}: TargetNotReached at {edges}");
        }
    }
}

/// The one helper: every pooling target, a chain of pooling layers with
/// unpooling, simplification and augmentation on one mesh. Returns the
/// number of checked operations.
fn check(case: &Case, verify: bool) -> usize {
    let base = case.mesh();
    let what = case.name.as_str();
    let topo = (
        2 * case.components as i64 - 2 * case.genus - case.boundary_loops as i64,
        case.genus,
        case.components,
        case.boundary_loops,
    );
    assert_valid(&base, topo, what);
    let n = base.num_edges();
    let mut ops = 0;

    // one layer, every kind of target
    for (k, target) in [
        0,
        1,
        2,
        n / 4,
        n / 2,
        n.saturating_sub(2),
        n.saturating_sub(1),
        n,
        n + 1,
        20,
        100,
        10 * n,
    ]
    .into_iter()
    .enumerate()
    {
        let mut m = base.clone();
        pool_checked(&mut m, target, 7 + k as u64, what);
        ops += 1;
    }

    // a refused pool leaves the mesh alone
    let mut m = base.clone();
    let mut scratch = PoolScratch::new();
    assert_eq!(
        pool_mesh(&mut m, &[1.0, 2.0], 0, &mut scratch),
        Err(PoolError::PriorityLength {
            expected: n,
            found: 2,
        }),
        "{what}"
    );
    assert_eq!(m, base, "{what}: refused pool changed the mesh");

    // the classification network's four layers (1100/900/600/400 of 2028,
    // as shares of n), then unpooling back to the input edges
    let mut m = base.clone();
    let mut layers = Vec::new();
    for (k, share) in [0.54, 0.44, 0.30, 0.20].into_iter().enumerate() {
        let target = (n as f64 * share) as usize;
        layers.push(pool_checked(&mut m, target, 100 + k as u64, what));
        ops += 1;
    }
    let pooled: Vec<f32> = (0..m.num_edges()).map(|i| i as f32).collect();
    let restored = unpool(&pooled, &layers);
    assert_eq!(restored.len(), n, "{what}: unpooled length");
    let mut hit = vec![false; m.num_edges()];
    for &x in &restored {
        hit[x as usize] = true;
    }
    assert!(
        hit.iter().all(|&h| h),
        "{what}: unpooling misses a pooled edge"
    );

    // augmentation, then pooling the augmented mesh
    let mut m = base.clone();
    ops += augment(&mut m, 99, what);
    m.compact();
    pool_checked(&mut m, n / 2, 5, &format!("{what}+augmented"));
    ops += 1;

    // simplification (typed TargetNotReached where it gets stuck)
    for target in [n / 2, 0] {
        let mut m = base.clone();
        simplify_checked(&mut m, target, verify, what);
        ops += 1;
    }
    ops
}

#[test]
fn adversarial_meshes_build_with_their_topology() {
    for c in meshes::small_cases() {
        let m = c.mesh();
        assert!(m.check_invariants().is_ok(), "{}", c.name);
        assert_eq!(m.genus(), c.genus, "{}: genus", c.name);
        assert_eq!(m.num_components(), c.components, "{}: components", c.name);
        assert_eq!(
            m.num_boundary_loops(),
            c.boundary_loops,
            "{}: boundary loops",
            c.name
        );
    }
    let m = fan(24).mesh();
    let centre = m.vertices().next().expect("centre");
    assert_eq!(m.valence(centre), 24);
    let m = meshes::two_pole_sphere(24, 3).mesh();
    assert_eq!(m.vertices().map(|v| m.valence(v)).max(), Some(24));
    let m = strip(12).mesh();
    assert!(m.vertices().all(|v| m.is_boundary_vertex(v)));
    let m = with_doublets(cube(), 1).mesh();
    assert_eq!(m.vertices().filter(|&v| m.valence(v) == 2).count(), 6);
    assert_eq!(cube().mesh().num_edges(), 12);
    assert_eq!(genus6().mesh().genus(), 6);
}

#[test]
fn small_adversarial_cases() {
    let mut ops = 0;
    let cases = meshes::small_cases();
    for c in &cases {
        ops += check(c, c.positions.len() < 2_000);
    }
    println!(
        "small_adversarial_cases: {} meshes, {ops} checked operations",
        cases.len()
    );
}

#[test]
fn cube_pooled_to_targets_above_its_size() {
    for target in [11, 12, 13, 20, 100, usize::MAX / 2] {
        let mut m = cube().mesh();
        let before = m.clone();
        let g = pool_checked(&mut m, target, 3, "cube");
        if target >= 12 {
            assert_eq!(m, before);
            assert_eq!(g, (0..12).collect::<Vec<u32>>());
        }
    }
}

#[test]
fn a_200k_edge_torus() {
    let c = meshes::big_torus(400, 250);
    let mut m = c.mesh();
    assert_eq!(m.num_edges(), 200_000);
    let topo = topology(&m);
    pool_checked(&mut m, 120_000, 1, &c.name);
    pool_checked(&mut m, 60_000, 2, &c.name);
    let mut m = c.mesh();
    augment(&mut m, 4, &c.name);
    assert_valid(&m, topo, &c.name);
}

fn arb_case() -> impl Strategy<Value = Case> {
    prop_oneof![
        (3usize..40).prop_map(fan),
        (3usize..30, 1usize..4).prop_map(|(n, r)| meshes::two_pole_sphere(n, r)),
        (1usize..30).prop_map(strip),
        (arb_base(), 1usize..4).prop_map(|(s, every)| with_doublets(spec_case(s), every)),
        (arb_base(), 1usize..5).prop_map(|(s, every)| zero_area(spec_case(s), every)),
        prop::collection::btree_set((0usize..4, 0usize..3), 0..7).prop_map(|cells| {
            // holes at odd cells of a 9 x 7 plate never share a vertex
            let holes: Vec<(usize, usize)> = cells
                .into_iter()
                .map(|(i, j)| (2 * i + 1, 2 * j + 1))
                .collect();
            holed_plate(9, 7, &holes)
        }),
        (3usize..60, 3usize..40).prop_map(|(u, v)| meshes::cube_and_torus(u, v)),
    ]
}

fn spec_case(s: quadmesh_core::testing::MeshSpec) -> Case {
    Case {
        name: "arb_base".into(),
        positions: s.positions,
        quads: s.quads,
        genus: s.genus,
        components: s.components,
        boundary_loops: s.boundary_loops,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn generated_adversarial_meshes(case in arb_case()) {
        check(&case, true);
    }

    #[test]
    fn extreme_scales(exp in -300i32..300, seed in 0u64..1000) {
        let mut c = spec_case(cube_sphere(3, true));
        if seed % 2 == 0 {
            c = spec_case(torus(5, 4));
        }
        let c = meshes::scaled(c, 10f64.powi(exp));
        check(&c, false);
    }
}

#[test]
fn zero_area_everywhere() {
    let c = meshes::all_at_one_point(spec_case(torus(6, 5)));
    check(&c, true);
    let c = meshes::collinear(genus6());
    check(&c, true);
}
