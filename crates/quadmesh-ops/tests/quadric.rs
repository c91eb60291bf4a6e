//! The quadric priority: valid results with fresh heap keys on random meshes, exactly the
//! geometric order at weight 0, and a thin part kept where the geometric order wears it
//! down.

mod common;

use proptest::prelude::*;
use quadmesh_core::testing::{MeshSpec, arb_closed_quad_mesh, arb_quad_mesh, lattice_box};
use quadmesh_core::{DVec3, Mesh, face_area};
use quadmesh_ops::quadrangulate::{ConvertOptions, Method, convert, convert_labelled};
use quadmesh_ops::{GeometricPriority, QuadricPriority, SimplifyOptions, simplify};

fn verify_opts() -> SimplifyOptions {
    SimplifyOptions {
        verify: true,
        ..SimplifyOptions::default()
    }
}

/// `mesh` simplified to `target` edges with the quadric priority of `weight`, checked.
fn quadric(mesh: &Mesh, target: usize, weight: f64, opts: &SimplifyOptions) -> Mesh {
    let mut m = mesh.clone();
    let mut prio = QuadricPriority::new(&m, weight);
    let out = simplify(&mut m, &mut prio, target, opts).expect("simplify");
    m.check_invariants().expect("valid result");
    common::assert_no_folds(&m);
    assert_eq!(m.euler_characteristic(), mesh.euler_characteristic());
    assert_eq!(m.num_boundary_edges(), mesh.num_boundary_edges());
    assert_eq!(out.edges, m.num_edges());
    if mesh.num_edges() >= target {
        assert!(out.edges >= target);
    }
    m
}

fn geometric(mesh: &Mesh, target: usize) -> Mesh {
    let mut m = mesh.clone();
    simplify(
        &mut m,
        &mut GeometricPriority::default(),
        target,
        &SimplifyOptions::default(),
    )
    .expect("simplify");
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Every step leaves a valid mesh and heap keys equal to a fresh recomputation, though
    /// the costs depend on the quadrics that each collapse and doublet removal merges.
    #[test]
    fn closed_meshes_to_30_percent(spec in arb_closed_quad_mesh(), weight in 0.5f64..20.0) {
        let m = spec.mesh();
        quadric(&m, m.num_edges() * 3 / 10, weight, &verify_opts());
    }

    #[test]
    fn meshes_with_boundary(spec in arb_quad_mesh(), weight in 0.5f64..20.0) {
        let m = spec.mesh();
        quadric(&m, m.num_edges() * 3 / 10, weight, &verify_opts());
    }

    /// Weight 0 is the geometric priority, collapse for collapse.
    #[test]
    fn weight_zero_is_the_geometric_order(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        let target = m.num_edges() * 4 / 10;
        let a = quadric(&m, target, 0.0, &SimplifyOptions::default());
        let b = geometric(&m, target);
        prop_assert_eq!(a.positions(), b.positions());
        prop_assert_eq!(a.face_corner_lists(), b.face_corner_lists());
    }

    /// A negative or non-finite weight counts as 0 on every conversion path
    /// ([`ConvertOptions::quadric`]): the pure-quad simplification of the canonical step gives
    /// the geometric priority's mesh, not an order of NaN costs.
    #[test]
    fn a_weight_below_zero_or_not_finite_is_the_geometric_order(
        spec in arb_closed_quad_mesh(),
        weight in prop_oneof![Just(-3.0), Just(f64::NAN), Just(f64::INFINITY)],
    ) {
        use quadmesh_ops::CheckedQuads;
        use quadmesh_ops::quadrangulate::{simplify_checked_quads, simplify_checked_quads_with};
        let m = spec.mesh();
        let target = m.num_edges() * 4 / 10;
        let token = || CheckedQuads::check(m.clone()).expect("a valid quad mesh");
        let a = simplify_checked_quads_with(token(), target, weight).expect("simplify");
        let b = simplify_checked_quads(token(), target).expect("simplify");
        prop_assert_eq!(a.positions(), b.positions());
        prop_assert_eq!(a.face_corner_lists(), b.face_corner_lists());
    }
}

/// [`lattice_box`] with cells of size `cell`, its corner at `origin`.
fn scaled_box(n: [usize; 3], cell: f64, origin: [f64; 3]) -> MeshSpec {
    let mut spec = lattice_box(n);
    for p in &mut spec.positions {
        *p = *p * cell + DVec3::from_array(origin);
    }
    spec
}

/// A long thin post of small square faces (2 x 2 x 40 cells of 0.05) beside a block of
/// large ones (3 x 3 x 3 cells of 0.6).
fn post_and_block() -> Mesh {
    let post = scaled_box([2, 2, 40], 0.05, [0.0, 0.0, 0.0]);
    let block = scaled_box([3, 3, 3], 0.6, [1.0, 0.0, 0.0]);
    MeshSpec::union(&[post, block]).mesh()
}

/// The post's area in [`post_and_block`]'s output: the faces with a corner at x below 0.5
/// (the union shifts the block 3 along x).
fn post_area(m: &Mesh) -> f64 {
    m.faces()
        .filter(|&f| {
            m.face_vertices(f)
                .next()
                .is_some_and(|v| m.position(v).x < 0.5)
        })
        .map(|f| face_area(m, f))
        .sum::<f64>()
}

/// [`post_and_block`] simplified to 40% of the edges. The geometric order takes the post's
/// small faces first and thins it towards a needle (59% of its area left); with the quadric
/// error, pulling the post's corners in off the planes of its sides costs, so the block's flat
/// faces share the collapses and the post keeps more of itself (76%).
#[test]
fn a_thin_post_keeps_more_of_its_area() {
    let m = post_and_block();
    let target = m.num_edges() * 40 / 100;
    let before = post_area(&m);
    let plain = post_area(&geometric(&m, target));
    let kept = post_area(&quadric(&m, target, 3.0, &SimplifyOptions::default()));
    assert!(kept > 0.7 * before, "quadric: post area {kept} of {before}");
    assert!(
        plain < 0.85 * kept,
        "geometric: post area {plain} against {kept}"
    );
}

/// `convert`'s `quadric` option (what `quadmesh convert --quadric W` sets) reaches the
/// simplifier: the same post keeps more of its area through a whole conversion with the
/// weight than without, in the plain and the labelled conversion alike.
#[test]
fn conversion_with_the_quadric_weight_keeps_the_post() {
    let m = post_and_block();
    let target = m.num_edges() * 40 / 100;
    let before = post_area(&m);
    let run = |quadric: f64| {
        let opts = ConvertOptions {
            method: Method::Pair,
            target_edges: Some(target),
            quadric,
        };
        let (out, _) = convert(&m, &opts).expect("converts");
        let labelled = convert_labelled(&m, &vec![1; m.num_faces()], &opts).expect("converts");
        assert_eq!(out.positions(), labelled.mesh.positions());
        assert!(out.num_edges() <= target + 1, "{} edges", out.num_edges());
        post_area(&out)
    };
    let (plain, kept) = (run(0.0), run(3.0));
    assert!(kept > 0.7 * before, "quadric: post area {kept} of {before}");
    assert!(
        plain < 0.85 * kept,
        "geometric: post area {plain} against {kept}"
    );
}
