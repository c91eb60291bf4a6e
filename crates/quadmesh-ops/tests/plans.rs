//! The check / plan / mutation split of every operator: a plan from a check
//! applies exactly as the operator does, and a plan given to another mesh,
//! or to its mesh after a later edit, is refused with `StalePlan` and
//! changes nothing.

mod common;

use proptest::prelude::*;
use quadmesh_core::testing::{arb_closed_quad_mesh, arb_quad_mesh, grid};
use quadmesh_core::{DVec3, Mesh};
use quadmesh_ops::{
    DiagonalCollapsePlan, DoubletPlan, EdgeCollapsePlan, EdgeRotatePlan, OpError, OpRecord, Pivot,
    Placement, RotateDir, VertexRotatePlan, check_diagonal_collapse, check_doublet_remove,
    check_edge_collapse, check_edge_rotate, check_vertex_rotate, diagonal_collapse,
    do_diagonal_collapse, do_doublet_remove, do_edge_collapse, do_edge_rotate, do_vertex_rotate,
    doublet_remove, edge_collapse, edge_rotate, vertex_rotate,
};

/// One operator call, elements picked by index modulo the live count.
#[derive(Clone, Debug)]
enum Op {
    EdgeRotate(usize, bool),
    VertexRotate(usize),
    Diagonal(usize, usize),
    EdgeCollapse(usize, u8),
    Doublet(usize),
}

fn arb_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (any::<usize>(), any::<bool>()).prop_map(|(i, d)| Op::EdgeRotate(i, d)),
        any::<usize>().prop_map(Op::VertexRotate),
        (any::<usize>(), 0usize..4).prop_map(|(i, c)| Op::Diagonal(i, c)),
        (any::<usize>(), 0u8..3).prop_map(|(i, p)| Op::EdgeCollapse(i, p)),
        any::<usize>().prop_map(Op::Doublet),
    ]
}

/// A plan of any operator.
#[derive(Clone, Debug)]
enum Plan {
    EdgeRotate(EdgeRotatePlan),
    VertexRotate(VertexRotatePlan),
    Diagonal(DiagonalCollapsePlan),
    EdgeCollapse(EdgeCollapsePlan),
    Doublet(DoubletPlan),
}

fn nth<T>(mut it: impl Iterator<Item = T>, n: usize, len: usize) -> Option<T> {
    if len == 0 { None } else { it.nth(n % len) }
}

fn dir(d: bool) -> RotateDir {
    if d {
        RotateDir::Clockwise
    } else {
        RotateDir::CounterClockwise
    }
}

fn pivot(m: &Mesh, e: quadmesh_core::EdgeId, p: u8) -> Pivot {
    let [a, b] = m.edge_vertices(e);
    match p {
        0 => Pivot::LowerValence,
        1 => Pivot::Vertex(a),
        _ => Pivot::Vertex(b),
    }
}

/// The doublet centre to try: an actual doublet if there is one.
fn doublet_vertex(m: &Mesh, i: usize) -> Option<quadmesh_core::VertexId> {
    m.vertices()
        .find(|&v| m.valence(v) == 2 && !m.is_boundary_vertex(v))
        .or_else(|| nth(m.vertices(), i, m.num_vertices()))
}

/// The check of `op` (`None` when the mesh has no element to pick).
fn check(m: &Mesh, op: &Op) -> Option<Result<Plan, OpError>> {
    Some(match *op {
        Op::EdgeRotate(i, d) => {
            check_edge_rotate(m, nth(m.edges(), i, m.num_edges())?, dir(d)).map(Plan::EdgeRotate)
        }
        Op::VertexRotate(i) => {
            check_vertex_rotate(m, nth(m.vertices(), i, m.num_vertices())?).map(Plan::VertexRotate)
        }
        Op::Diagonal(i, c) => {
            let f = nth(m.faces(), i, m.num_faces())?;
            check_diagonal_collapse(m, f, m.quad_vertices(f)?[c]).map(Plan::Diagonal)
        }
        Op::EdgeCollapse(i, p) => {
            let e = nth(m.edges(), i, m.num_edges())?;
            check_edge_collapse(m, e, pivot(m, e, p)).map(Plan::EdgeCollapse)
        }
        Op::Doublet(i) => check_doublet_remove(m, doublet_vertex(m, i)?).map(Plan::Doublet),
    })
}

/// The operator function itself (check then mutation), for comparison.
fn operator(m: &mut Mesh, op: &Op, rec: &mut OpRecord) -> Option<Result<(), OpError>> {
    Some(match *op {
        Op::EdgeRotate(i, d) => {
            let e = nth(m.edges(), i, m.num_edges())?;
            edge_rotate(m, e, dir(d), rec)
        }
        Op::VertexRotate(i) => {
            let v = nth(m.vertices(), i, m.num_vertices())?;
            vertex_rotate(m, v, rec)
        }
        Op::Diagonal(i, c) => {
            let f = nth(m.faces(), i, m.num_faces())?;
            let keep = m.quad_vertices(f)?[c];
            diagonal_collapse(m, f, keep, Placement::Midpoint, rec).map(|_| ())
        }
        Op::EdgeCollapse(i, p) => {
            let e = nth(m.edges(), i, m.num_edges())?;
            let pivot = pivot(m, e, p);
            edge_collapse(m, e, pivot, Placement::Midpoint, rec).map(|_| ())
        }
        Op::Doublet(i) => {
            let v = doublet_vertex(m, i)?;
            doublet_remove(m, v, rec).map(|_| ())
        }
    })
}

fn apply(m: &mut Mesh, plan: Plan, rec: &mut OpRecord) -> Result<(), OpError> {
    match plan {
        Plan::EdgeRotate(p) => do_edge_rotate(m, p, rec),
        Plan::VertexRotate(p) => do_vertex_rotate(m, p, rec),
        Plan::Diagonal(p) => do_diagonal_collapse(m, p, Placement::Midpoint, rec).map(|_| ()),
        Plan::EdgeCollapse(p) => do_edge_collapse(m, p, Placement::Midpoint, rec).map(|_| ()),
        Plan::Doublet(p) => do_doublet_remove(m, p, rec).map(|_| ()),
    }
}

/// `plan` given to `m` must be refused as stale and change nothing.
fn assert_stale(m: &mut Mesh, plan: Plan) -> Result<(), TestCaseError> {
    let before = m.clone();
    let mut rec = OpRecord::new();
    let r = apply(m, plan, &mut rec);
    prop_assert!(matches!(r, Err(OpError::StalePlan { .. })), "{r:?}");
    prop_assert_eq!(&*m, &before, "a stale plan changed the mesh");
    prop_assert_eq!(rec.kind(), None);
    Ok(())
}

fn arb_mesh() -> impl Strategy<Value = Mesh> {
    prop_oneof![arb_quad_mesh(), arb_closed_quad_mesh()].prop_map(|s| s.mesh())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// A check refuses exactly when the operator does, with the same reason;
    /// its plan, applied, gives the operator's mesh and record.
    #[test]
    fn a_plan_from_a_check_applies_as_the_operator_does(mesh in arb_mesh(), op in arb_op()) {
        let Some(checked) = check(&mesh, &op) else { return Ok(()) };
        let mut by_op = mesh.clone();
        let mut rec_op = OpRecord::new();
        let Some(want) = operator(&mut by_op, &op, &mut rec_op) else { return Ok(()) };
        let mut by_plan = mesh.clone();
        let mut rec = OpRecord::new();
        match checked {
            Err(e) => prop_assert_eq!(want, Err(e)),
            Ok(plan) => {
                // the plan was checked on `mesh`: a clone is another mesh
                assert_stale(&mut by_plan, plan.clone())?;
                let mut m = mesh;
                let got = apply(&mut m, plan, &mut rec);
                prop_assert_eq!(got, want);
                prop_assert_eq!(&m, &by_op);
                prop_assert_eq!(rec.kind(), rec_op.kind());
                prop_assert_eq!(rec.merges(), rec_op.merges());
                common::check_step(&by_plan, &m, got, &rec);
            }
        }
    }

    /// Any edit between the check and the mutation makes the plan stale:
    /// other operators (then compacting, or not), moving a vertex (even onto
    /// itself).
    #[test]
    fn a_plan_for_a_mesh_changed_since_is_refused(
        mesh in arb_mesh(),
        op in arb_op(),
        edits in proptest::collection::vec(arb_op(), 1..4),
        how in 0u8..3,
        k in any::<usize>(),
    ) {
        let mut m = mesh;
        let Some(Ok(plan)) = check(&m, &op) else { return Ok(()) };
        let mut rec = OpRecord::new();
        if how == 1 {
            let v = nth(m.vertices(), k, m.num_vertices()).expect("a vertex");
            let p = m.position(v);
            m.set_position(v, p).expect("finite");
        } else {
            let mut changed = false;
            for edit in &edits {
                changed |= matches!(operator(&mut m, edit, &mut rec), Some(Ok(())));
            }
            if !changed {
                // every edit refused: nothing changed, the plan still applies
                let before = m.clone();
                let r = apply(&mut m, plan, &mut rec);
                prop_assert!(r.is_ok(), "{r:?}");
                common::check_step(&before, &m, r, &rec);
                return Ok(());
            }
            if how == 2 {
                m.compact();
            }
        }
        assert_stale(&mut m, plan)?;
    }
}

/// Compacting a mesh with deleted slots renumbers it: an earlier plan is stale.
#[test]
fn compaction_makes_plans_stale() {
    let mut m = grid(3, 3).mesh();
    let mut rec = OpRecord::new();
    let centre = m.vertex(5).expect("vertex");
    let e = m.outgoing(centre).next().expect("edge").edge();
    edge_collapse(
        &mut m,
        e,
        Pivot::LowerValence,
        Placement::Midpoint,
        &mut rec,
    )
    .expect("collapse");
    let v = m.vertex(10).expect("vertex");
    let plan = check_vertex_rotate(&m, v).expect("rotation checks");
    m.compact();
    let before = m.clone();
    let r = do_vertex_rotate(&mut m, plan, &mut rec);
    assert!(matches!(r, Err(OpError::StalePlan { .. })), "{r:?}");
    assert_eq!(m, before);
}

/// A plan names what its check chose, and a plan applies once only.
#[test]
fn a_plan_applies_once() {
    let mut m = grid(3, 3).mesh();
    let v = |i: usize| m.vertex(i).expect("vertex");
    let (u, w) = (v(5), v(6));
    let e = m.find_halfedge(u, w).expect("edge").edge();
    let plan = check_edge_collapse(&m, e, Pivot::Vertex(w)).expect("collapse checks");
    assert_eq!((plan.edge(), plan.pivot(), plan.merged()), (e, w, u));
    let mut rec = OpRecord::new();
    let again = plan.clone();
    let kept = do_edge_collapse(&mut m, plan, Placement::At(DVec3::ZERO), &mut rec);
    assert_eq!(kept, Ok(w));
    assert_eq!(m.position(w), DVec3::ZERO);
    m.check_invariants().expect("valid");
    let before = m.clone();
    let r = do_edge_collapse(&mut m, again, Placement::Midpoint, &mut rec);
    assert!(matches!(r, Err(OpError::StalePlan { .. })), "{r:?}");
    assert_eq!(m, before);
}

/// The placement is refused at the mutation, before any edit.
#[test]
fn a_non_finite_placement_leaves_the_mesh_unchanged() {
    let mut m = grid(3, 3).mesh();
    let f = m.faces().nth(4).expect("centre face");
    let keep = m.quad_vertices(f).expect("quad")[0];
    let plan = check_diagonal_collapse(&m, f, keep).expect("collapse checks");
    let before = m.clone();
    let mut rec = OpRecord::new();
    let r = do_diagonal_collapse(&mut m, plan, Placement::At(DVec3::NAN), &mut rec);
    assert_eq!(r, Err(OpError::NonFinitePosition { vertex: keep }));
    assert_eq!(m, before);
}
