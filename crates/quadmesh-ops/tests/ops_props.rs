//! Property tests: random meshes from quadmesh-core's strategies, random
//! operator sequences. After every step the invariants hold, every face is a
//! quad with distinct corners, the Euler characteristic is unchanged, the
//! counts change exactly as the operator promises, a refusal changed
//! nothing, and provenance is a partition of the old edges.

mod common;

use proptest::prelude::*;
use quadmesh_core::testing::{arb_closed_quad_mesh, arb_quad_mesh};
use quadmesh_core::{DVec3, Mesh};
use quadmesh_ops::{
    OpError, OpRecord, Pivot, Placement, RotateDir, clean, diagonal_collapse, doublet_remove,
    edge_collapse, edge_rotate, vertex_rotate,
};

#[derive(Clone, Debug)]
enum Op {
    EdgeRotate(usize, bool),
    VertexRotate(usize),
    Diagonal(usize, usize, u8),
    EdgeCollapse(usize, u8),
    Doublet(usize),
    Clean,
}

fn arb_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        2 => (any::<usize>(), any::<bool>()).prop_map(|(i, d)| Op::EdgeRotate(i, d)),
        2 => any::<usize>().prop_map(Op::VertexRotate),
        3 => (any::<usize>(), 0usize..4, 0u8..4).prop_map(|(i, c, p)| Op::Diagonal(i, c, p)),
        3 => (any::<usize>(), 0u8..3).prop_map(|(i, p)| Op::EdgeCollapse(i, p)),
        2 => any::<usize>().prop_map(Op::Doublet),
        1 => Just(Op::Clean),
    ]
}

fn nth<T>(mut it: impl Iterator<Item = T>, n: usize, len: usize) -> Option<T> {
    if len == 0 { None } else { it.nth(n % len) }
}

/// Apply one op; `None` when the mesh has no element to pick.
fn apply(m: &mut Mesh, op: &Op, rec: &mut OpRecord) -> Option<Result<(), OpError>> {
    let ne = m.num_edges();
    let nv = m.num_vertices();
    let nf = m.num_faces();
    Some(match *op {
        Op::EdgeRotate(i, d) => {
            let e = nth(m.edges(), i, ne)?;
            let dir = if d {
                RotateDir::Clockwise
            } else {
                RotateDir::CounterClockwise
            };
            edge_rotate(m, e, dir, rec)
        }
        Op::VertexRotate(i) => {
            let v = nth(m.vertices(), i, nv)?;
            vertex_rotate(m, v, rec)
        }
        Op::Diagonal(i, c, p) => {
            let f = nth(m.faces(), i, nf)?;
            let keep = m.quad_vertices(f)?[c];
            let placement = match p {
                0 => Placement::Midpoint,
                1 => Placement::Keep,
                2 => Placement::Other,
                _ => Placement::At(DVec3::new(0.25, -0.5, 1.0)),
            };
            diagonal_collapse(m, f, keep, placement, rec).map(|kept| assert_eq!(kept, keep))
        }
        Op::EdgeCollapse(i, p) => {
            let e = nth(m.edges(), i, ne)?;
            let [a, b] = m.edge_vertices(e);
            let pivot = match p {
                0 => Pivot::LowerValence,
                1 => Pivot::Vertex(a),
                _ => Pivot::Vertex(b),
            };
            edge_collapse(m, e, pivot, Placement::Midpoint, rec).map(|_| ())
        }
        Op::Doublet(i) => {
            // prefer actual doublets so that removals happen
            let v = m
                .vertices()
                .find(|&v| m.valence(v) == 2 && !m.is_boundary_vertex(v))
                .or_else(|| nth(m.vertices(), i, nv))?;
            doublet_remove(m, v, rec).map(|_| ())
        }
        Op::Clean => {
            let before = m.clone();
            let counts = clean(m);
            m.check_invariants().expect("clean keeps invariants");
            assert_eq!(m.euler_characteristic(), before.euler_characteristic());
            assert_eq!(
                before.num_vertices() - m.num_vertices(),
                counts.doublets_removed
            );
            assert_eq!(
                before.num_edges() - m.num_edges(),
                2 * counts.doublets_removed
            );
            let left = m
                .vertices()
                .filter(|&v| m.valence(v) == 2 && !m.is_boundary_vertex(v))
                .count();
            assert_eq!(left, counts.doublets_left);
            return None;
        }
    })
}

fn run(spec_mesh: Mesh, ops: &[Op]) -> (usize, usize) {
    let mut m = spec_mesh;
    let mut rec = OpRecord::new();
    let (mut ok, mut refused) = (0, 0);
    for op in ops {
        let before = m.clone();
        if let Some(result) = apply(&mut m, op, &mut rec) {
            if result.is_ok() {
                ok += 1;
            } else {
                refused += 1;
            }
            common::check_step(&before, &m, result, &rec);
        }
    }
    (ok, refused)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_operator_sequences(spec in arb_quad_mesh(), ops in proptest::collection::vec(arb_op(), 1..40)) {
        run(spec.mesh(), &ops);
    }

    #[test]
    fn random_sequences_on_closed_meshes(spec in arb_closed_quad_mesh(), ops in proptest::collection::vec(arb_op(), 1..60)) {
        run(spec.mesh(), &ops);
    }
}

/// The sequences above must exercise successes of every operator, not only refusals.
#[test]
fn every_operator_succeeds_somewhere() {
    use quadmesh_core::testing::{cube_sphere, torus};
    let mut counts = [0usize; 5];
    for spec in [
        cube_sphere(3, true),
        torus(5, 6),
        quadmesh_core::testing::grid(4, 4),
    ] {
        for seed in 0..40usize {
            let mut m = spec.mesh();
            let mut rec = OpRecord::new();
            let ops = [
                Op::EdgeRotate(seed * 7, seed % 2 == 0),
                Op::Doublet(0),
                Op::VertexRotate(seed * 13),
                Op::Diagonal(seed * 5, seed % 4, (seed % 4) as u8),
                Op::EdgeCollapse(seed * 11, (seed % 3) as u8),
            ];
            for (k, op) in ops.iter().enumerate() {
                let before = m.clone();
                if let Some(r) = apply(&mut m, op, &mut rec) {
                    counts[k] += usize::from(r.is_ok());
                    common::check_step(&before, &m, r, &rec);
                }
            }
        }
    }
    assert!(
        counts.iter().all(|&c| c > 0),
        "successes per operator: {counts:?}"
    );
}
