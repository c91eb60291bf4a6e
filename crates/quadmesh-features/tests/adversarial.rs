//! Adversarial but valid meshes through the features, before and after
//! pooling layers and rotation augmentation, on compact meshes and on
//! meshes with deleted slots: a vertex of valence 24, an all-boundary strip,
//! meshes full of doublets, a cube, a genus-6 plate, two components of very
//! different sizes, a 200k-edge torus, zero-area, one-point and collinear
//! quads, and coordinates from 1e-300 to 1e300. Every value must be finite
//! and in its channel's range, the stencil must point at real rows, and the
//! one-pass computation must agree with the per-edge formula. The meshes
//! come from quadmesh-ops' adversarial test (included by path).

#[path = "../../quadmesh-ops/tests/adversarial/meshes.rs"]
mod meshes;

use std::f64::consts::PI;

use meshes::{Case, cube, fan, genus6, scaled, strip, with_doublets, zero_area};
use proptest::prelude::*;
use quadmesh_core::testing::{arb_base, cube_sphere, torus};
use quadmesh_core::{EdgeId, Mesh};
use quadmesh_features::{NUM_FEATURES, RATIO_MAX, STENCIL_WIDTH, compute, edge_features};
use quadmesh_ops::{OpRecord, Pivot, Placement, PoolScratch, RotateDir, edge_collapse};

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

/// The one helper: features of `m` are finite, in range, consistent with
/// the per-edge formula, and the stencil is well formed. Returns the rows.
fn check(m: &Mesh, what: &str) -> Vec<f32> {
    let d = compute(m);
    let n = m.num_edges();
    assert_eq!(d.num_edges, n, "{what}");
    assert_eq!(d.features.len(), NUM_FEATURES * n, "{what}");
    assert_eq!(d.stencil.len(), STENCIL_WIDTH * n, "{what}");
    assert_eq!(d.boundary_edges, m.num_boundary_edges(), "{what}");
    let eps = 1e-5;
    let ratio_min = (1.0 / RATIO_MAX) as f32 * (1.0 - 1e-6);
    let ratio_max = RATIO_MAX as f32 * (1.0 + 1e-6);
    let edges: Vec<EdgeId> = m.edges().collect();
    for (row, &e) in edges.iter().enumerate() {
        let f = &d.features[NUM_FEATURES * row..NUM_FEATURES * (row + 1)];
        assert!(
            f.iter().all(|x| x.is_finite()),
            "{what}: edge {e} has {f:?}"
        );
        assert!(
            (-eps..=PI as f32 + eps).contains(&f[0]),
            "{what}: edge {e} dihedral {}",
            f[0]
        );
        for &a in &f[1..5] {
            assert!(
                (-eps..=PI as f32 + eps).contains(&a),
                "{what}: edge {e} angle {a}"
            );
        }
        assert!(
            f[1] <= f[2] && f[2] <= f[3] && f[3] <= f[4],
            "{what}: angles unsorted {f:?}"
        );
        for &r in &f[5..7] {
            assert!(
                (ratio_min..=ratio_max).contains(&r),
                "{what}: edge {e} ratio {r}"
            );
        }
        assert!(f[5] <= f[6], "{what}: ratios unsorted {f:?}");
        let h = m.edge_face_halfedge(e);
        let one = edge_features(m, h);
        for (k, (&x, &y)) in f.iter().zip(one.iter()).enumerate() {
            assert!(
                (x - y).abs() <= 1e-4 * (1.0 + x.abs()),
                "{what}: edge {e} channel {k}: one pass {x}, per edge {y}"
            );
        }
        let s = &d.stencil[STENCIL_WIDTH * row..STENCIL_WIDTH * (row + 1)];
        for &k in s {
            assert!(
                k >= -1 && (k as i64) < n as i64,
                "{what}: edge {e} stencil {s:?}"
            );
            assert_ne!(k, row as i32, "{what}: edge {e} is its own neighbour");
        }
        let boundary = m.is_boundary_edge(e);
        assert!(
            s[..3].iter().all(|&k| k >= 0),
            "{what}: edge {e} stencil {s:?}"
        );
        assert_eq!(
            s[3..].iter().all(|&k| k == -1),
            boundary,
            "{what}: edge {e} (boundary {boundary}) stencil {s:?}"
        );
    }
    d.features
}

/// Mean of the features over each pooling group (MeshPool's feature merge),
/// then back through the groups (MeshUnpool): everything stays finite.
fn merge_and_unpool(features: &[f32], group_of: &[u32], edges_out: usize, what: &str) {
    let mut sum = vec![0f64; NUM_FEATURES * edges_out];
    let mut count = vec![0usize; edges_out];
    for (i, &g) in group_of.iter().enumerate() {
        let g = g as usize;
        count[g] += 1;
        for c in 0..NUM_FEATURES {
            sum[NUM_FEATURES * g + c] += f64::from(features[NUM_FEATURES * i + c]);
        }
    }
    assert!(count.iter().all(|&c| c > 0), "{what}: empty group");
    for (g, &c) in count.iter().enumerate() {
        for x in &mut sum[NUM_FEATURES * g..NUM_FEATURES * (g + 1)] {
            *x /= c as f64;
            assert!(x.is_finite(), "{what}: merged feature not finite");
        }
    }
    let back: Vec<f64> = group_of
        .iter()
        .flat_map(|&g| sum[NUM_FEATURES * g as usize..NUM_FEATURES * (g as usize + 1)].to_vec())
        .collect();
    assert_eq!(back.len(), features.len(), "{what}: unpooled size");
    assert!(
        back.iter().all(|x| x.is_finite()),
        "{what}: unpooled not finite"
    );
}

/// Features through the whole pipeline of one mesh: as built; after each of
/// four pooling layers (priorities = squared feature norms, as MeshPool
/// does) with the merge and unpooling; after rotations; and with deleted
/// slots (collapses without compaction). Returns the number of feature
/// computations checked.
fn pipeline(case: &Case) -> usize {
    let what = case.name.as_str();
    let mut m = case.mesh();
    let n = m.num_edges();
    let mut checked = 0;
    let mut feats = check(&m, what);
    checked += 1;
    let mut scratch = PoolScratch::new();
    for share in [0.54, 0.44, 0.30, 0.20] {
        let prio: Vec<f32> = feats
            .chunks(NUM_FEATURES)
            .map(|r| r.iter().map(|x| x * x).sum())
            .collect();
        let target = (n as f64 * share) as usize;
        let out = match quadmesh_ops::pool_mesh(&mut m, &prio, target, &mut scratch) {
            Ok(o) => o,
            Err(e) => panic!("{what}: pool to {target}: {e}"),
        };
        merge_and_unpool(&feats, &out.group_of, out.edges_out, what);
        feats = check(&m, &format!("{what}: pooled to {target}"));
        checked += 1;
    }

    // augmentation: edge and vertex rotations
    let mut m = case.mesh();
    let mut rng = quadmesh_core::rng::SplitMix64::new(17);
    let mut next = move || rng.next_u64();
    let mut rec = OpRecord::new();
    for k in 0..(n / 10).clamp(1, 200) {
        let r = next() as usize;
        let e = m.edges().nth(r % m.num_edges());
        let v = m.vertices().nth(r % m.num_vertices());
        if k % 2 == 0 {
            if let Some(e) = e {
                let _ = quadmesh_ops::edge_rotate(&mut m, e, RotateDir::Clockwise, &mut rec);
            }
        } else if let Some(v) = v {
            let _ = quadmesh_ops::vertex_rotate(&mut m, v, &mut rec);
        }
    }
    check(&m, &format!("{what}: rotated"));
    checked += 1;

    // deleted slots: rows follow the live edges in index order
    let mut collapsed = 0;
    for _ in 0..(n / 20).clamp(1, 50) {
        let r = next() as usize;
        let e = m.edges().nth(r % m.num_edges());
        if let Some(e) = e {
            let placement = if r.is_multiple_of(3) {
                Placement::Keep
            } else {
                Placement::Midpoint
            };
            if edge_collapse(&mut m, e, Pivot::LowerValence, placement, &mut rec).is_ok() {
                collapsed += 1;
            }
        }
    }
    let sparse = check(&m, &format!("{what}: {collapsed} collapses, not compact"));
    m.compact();
    let dense = check(&m, &format!("{what}: compacted"));
    assert_eq!(sparse, dense, "{what}: compaction changed the rows");
    checked + 2
}

#[test]
fn small_adversarial_cases() {
    let cases = meshes::small_cases();
    let mut checked = 0;
    for c in &cases {
        checked += pipeline(c);
    }
    println!(
        "small_adversarial_cases: {} meshes, {checked} feature computations",
        cases.len()
    );
}

#[test]
fn named_cases_read_as_expected() {
    // valence 24: the fan's spokes see 24 thin quads
    let m = fan(24).mesh();
    check(&m, "fan24");
    // all boundary: every stencil has d, f, g missing on the rim
    let m = strip(8).mesh();
    let d = compute(&m);
    assert_eq!(d.boundary_edges, 2 * 8 + 2);
    // doublets: the two quads of a doublet meet at two edges
    check(&with_doublets(cube(), 1).mesh(), "cube+doublets");
    // zero area: degenerate readings are the flat-square values
    let m = meshes::all_at_one_point(spec_case(torus(4, 3))).mesh();
    let f = check(&m, "one point");
    for r in f.chunks(NUM_FEATURES) {
        assert_eq!(r[0], PI as f32, "dihedral of a point mesh");
        assert!(r[1..5].iter().all(|&a| a == std::f32::consts::FRAC_PI_2));
        assert!(r[5..].iter().all(|&x| x == 1.0));
    }
    check(&genus6().mesh(), "genus6");
}

/// Features are invariant to uniform scale wherever the arithmetic is
/// exact enough; at every scale a float can hold they stay finite.
#[test]
fn scale_invariance_from_1e_minus_30_to_1e30() {
    for base in [spec_case(cube_sphere(3, true)), genus6(), fan(24)] {
        let reference = check(&base.mesh(), &base.name);
        for s in [1e-30, 1e-10, 1e10, 1e30] {
            let c = scaled(base.clone(), s);
            let f = check(&c.mesh(), &c.name);
            for (x, y) in f.iter().zip(&reference) {
                assert!(
                    (x - y).abs() <= 1e-4 * (1.0 + y.abs()),
                    "{}: {x} vs {y}",
                    c.name
                );
            }
        }
    }
}

#[test]
fn a_200k_edge_torus() {
    let c = meshes::big_torus(400, 250);
    let m = c.mesh();
    assert_eq!(m.num_edges(), 200_000);
    let d = compute(&m);
    assert!(d.features.iter().all(|x| x.is_finite()));
    assert!(d.stencil.iter().all(|&k| (0..200_000).contains(&k)));
}

fn arb_case() -> impl Strategy<Value = Case> {
    prop_oneof![
        (3usize..40).prop_map(fan),
        (3usize..30, 1usize..4).prop_map(|(n, r)| meshes::two_pole_sphere(n, r)),
        (1usize..30).prop_map(strip),
        (arb_base(), 1usize..4).prop_map(|(s, every)| with_doublets(spec_case(s), every)),
        (arb_base(), 1usize..5).prop_map(|(s, every)| zero_area(spec_case(s), every)),
        arb_base().prop_map(|s| meshes::collinear(spec_case(s))),
        (3usize..60, 3usize..40).prop_map(|(u, v)| meshes::cube_and_torus(u, v)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn generated_adversarial_meshes(case in arb_case()) {
        pipeline(&case);
    }

    #[test]
    fn every_finite_scale(exp in -307i32..=307, mantissa in 1.0f64..9.99, which in 0usize..3) {
        let base = match which {
            0 => spec_case(cube_sphere(2, true)),
            1 => fan(24),
            _ => zero_area(spec_case(torus(5, 4)), 3),
        };
        let c = scaled(base, mantissa * 10f64.powi(exp));
        check(&c.mesh(), &c.name);
    }
}
