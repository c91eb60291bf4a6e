//! Batched MeshPool: independent collapses by priority, checked in parallel.
//!
//! The paper's future work ("parallel pooling of non-interacting
//! collapses"). [`pool_mesh_batched`] runs [`pool_mesh`](crate::pool_mesh)'s
//! algorithm in rounds; each round works on a *window* of the cheapest heap
//! entries at once:
//!
//! 1. Pop up to `window` live interior edges from the heap (deleted and
//!    boundary edges are dropped, as in the sequential pass).
//! 2. For every window entry, on the mesh as it is at the start of the round
//!    and in parallel (read-only, one rayon task per chunk): its region
//!    `R(e)` = every corner of every face incident to either endpoint, and
//!    its collapse check (pivot = lower-valence endpoint, else the other,
//!    else refused), giving its plan.
//! 3. Sequentially, in priority order: an entry whose region meets the
//!    region of an entry already selected this round is *deferred* (pushed
//!    back on the heap, to be re-examined on the updated mesh); otherwise a
//!    refused entry is dropped (as the sequential pass drops it) and an
//!    accepted one is selected and its region marked. At most
//!    `(edges - target) / 2` entries are selected (each collapse removes 2
//!    edges), so the round never undershoots.
//! 4. The selected collapses are applied in priority order, then the
//!    doublets around all of them are cleaned (worklist, gated as in the
//!    sequential pass).
//!
//! # Why the parallel checks are exact
//! A collapse of `e = (s, t)` around pivot `u` reads only the faces incident
//! to `s` and `t` (the pivot's outgoing ring and its quads, the ring of the
//! other endpoint for the link condition, the two valences) and writes only
//! those faces, their half-edges, the `vertex -> half-edge` pointers and
//! positions of their corners, and deletes the other endpoint. If
//! `R(a) ∩ R(b) = ∅`, no face is incident to both pairs of endpoints (its
//! corners would lie in both regions), so `a`'s writes are disjoint from
//! `b`'s reads and writes: `b`'s check gives the same answer, and its edit
//! the same result, before or after `a` is applied. Hence the round's
//! outcome does not depend on the order in which its selected collapses are
//! applied, nor on whether their checks ran in parallel: the parallel run
//! equals the same algorithm run with `parallel = false` bit for bit (tested,
//! and in debug builds every selected collapse is re-checked against the
//! current mesh just before it is applied and must produce the same plan).
//! That argument is why a plan checked at the start of the round may be
//! applied after its batch mates: it is re-based onto the mesh's current
//! [`EditStamp`](quadmesh_core::EditStamp), the one place where a plan is
//! not refused as stale (crate-private).
//! The edits themselves run sequentially: applying them concurrently would
//! need disjoint mutable access to one [`Mesh`]'s arrays, which its safe API
//! cannot express (the workspace forbids `unsafe`); by the argument above
//! that would not change the result.
//!
//! # How it differs from the sequential Algorithm 1
//! With `window = 1` it *is* [`pool_mesh`](crate::pool_mesh) (tested: same
//! mesh and same groups). With a larger window two things change: an entry
//! deferred for a conflict is collapsed after more expensive entries of the
//! same round that did not conflict with anything (priority order holds
//! between interacting entries, not across the whole heap), and doublet
//! cleaning runs after the round's collapses instead of after each one. So the pooled mesh and groups are in general different
//! from the sequential pass's (they are still a valid pooling: same stopping
//! rule, every invariant kept, groups a partition; tested), and
//! [`BatchStats`] reports the rounds taken.

use quadmesh_core::{EdgeId, HalfedgeId, Mesh, VertexId};
use rayon::prelude::*;

use crate::clean::run_worklist;
use crate::ops::{EdgeCollapsePlan, Pivot, Placement, do_edge_collapse, plan_edge_collapse};
use crate::pool::{
    PoolError, PoolOutcome, check_pool_input, finish, merge, pop_interior, priority_heap,
};
use crate::record::OpRecord;

/// Parameters of [`pool_mesh_batched`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct BatchOptions {
    /// Most heap entries examined per round (at least 1; 1 = the sequential
    /// pass). A round examines at most `edges / window_divisor` entries (at
    /// least 1): two regions conflict unless their edges are about three
    /// rings apart, so a wider window mostly defers (re-examines) entries.
    pub window: usize,
    /// See [`window`](Self::window); 0 means no size-dependent cap.
    pub window_divisor: usize,
    /// Run the window's checks on the rayon pool (`false`: the same
    /// algorithm on one thread, the reference for the parallel run).
    pub parallel: bool,
    /// Window entries per parallel task.
    pub chunk: usize,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            window: 4096,
            window_divisor: 16,
            parallel: true,
            chunk: 64,
        }
    }
}

/// Counters of one [`pool_mesh_batched`] run.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct BatchStats {
    /// Rounds run.
    pub rounds: usize,
    /// Collapses applied.
    pub collapses: usize,
    /// Window entries deferred for a conflict (re-examined later).
    pub deferred: usize,
}

/// Reusable buffers of [`pool_mesh_batched`].
#[derive(Clone, Debug, Default)]
pub struct ParallelPoolScratch {
    heap: Vec<u64>,
    parent: Vec<u32>,
    work: Vec<VertexId>,
    rec: OpRecord,
    stamp: Vec<u32>,
    window: Vec<(u64, EdgeId)>,
    deferred: Vec<u64>,
    selected: Vec<EdgeCollapsePlan>,
}

impl ParallelPoolScratch {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// One examined window entry: its plan (if accepted) and its region's range
/// in the chunk's buffer.
type Examined = (Option<EdgeCollapsePlan>, (u32, u32));

/// The result of examining one window entry on the round's starting mesh.
#[derive(Clone, Debug, Default)]
struct Chunk {
    /// Per entry: plan (if accepted), region range.
    entries: Vec<Examined>,
    regions: Vec<u32>,
}

/// Region and check of one entry, appended to `out`.
fn examine(mesh: &Mesh, e: EdgeId, out: &mut Chunk, ring: &mut Vec<HalfedgeId>) {
    let [s, t] = mesh.edge_vertices(e);
    let r0 = out.regions.len() as u32;
    for x in [s, t] {
        for o in mesh.outgoing(x) {
            match mesh.face_of(o) {
                Some(f) => out
                    .regions
                    .extend(mesh.face_vertices(f).map(|w| w.index() as u32)),
                None => out.regions.push(mesh.head(o).index() as u32),
            }
        }
        out.regions.push(x.index() as u32);
    }
    let r1 = out.regions.len() as u32;
    let plan = plan_edge_collapse(mesh, e, Pivot::LowerValence, ring).ok();
    out.entries.push((plan, (r0, r1)));
}

fn examine_chunk(mesh: &Mesh, entries: &[(u64, EdgeId)]) -> Chunk {
    let mut out = Chunk::default();
    let mut ring = Vec::new();
    for &(_, e) in entries {
        examine(mesh, e, &mut out, &mut ring);
    }
    out
}

/// Pool `mesh` to `target_edges` edges in rounds of independent collapses
/// (see the module docs). Same inputs, stopping rule and outcome as
/// [`pool_mesh`](crate::pool_mesh); identical to it when
/// `opts.window == 1`. On return the mesh is compacted.
///
/// # Errors
/// [`PoolError::NotCompact`], [`PoolError::PriorityLength`]; the mesh is
/// untouched then.
pub fn pool_mesh_batched(
    mesh: &mut Mesh,
    priority: &[f32],
    target_edges: usize,
    opts: &BatchOptions,
    scratch: &mut ParallelPoolScratch,
) -> Result<(PoolOutcome, BatchStats), PoolError> {
    let n = check_pool_input(mesh, priority)?;
    let s = scratch;
    s.parent.clear();
    s.parent.extend(0..n as u32);
    s.stamp.clear();
    s.stamp.resize(mesh.vertex_capacity(), 0);
    let allow = move |m: &Mesh| m.num_edges() >= target_edges + 2;
    let mut stats = BatchStats::default();

    if n > target_edges {
        s.work.clear();
        s.work.extend(mesh.vertices());
        let parent = &mut s.parent;
        run_worklist(mesh, &mut s.work, &mut s.rec, allow, |_, r| {
            merge(parent, r)
        });

        let mut h = priority_heap(priority, &mut s.heap);
        let mut round: u32 = 0;
        while allow(mesh) {
            let window_len = match opts.window_divisor {
                0 => opts.window.max(1),
                d => opts.window.max(1).min(mesh.num_edges() / d).max(1),
            };
            // 1. the window
            s.window.clear();
            while s.window.len() < window_len {
                let Some(entry) = pop_interior(&mut h, mesh) else {
                    break;
                };
                s.window.push(entry);
            }
            if s.window.is_empty() {
                break;
            }
            round = round.wrapping_add(1);
            if round == 0 {
                s.stamp.fill(0);
                round = 1;
            }
            stats.rounds += 1;
            // 2. regions and checks on the round's starting mesh
            let chunks = examine_window(mesh, &s.window, opts);
            // 3. greedy independent selection in priority order
            let budget = (mesh.num_edges() - target_edges) / 2;
            select_independent(s, chunks, budget, round);
            stats.deferred += s.deferred.len();
            for &key in &s.deferred {
                h.push(key);
            }
            // 4. apply in priority order, then clean around all of them
            stats.collapses += apply_selected(mesh, s, allow);
            let parent = &mut s.parent;
            run_worklist(mesh, &mut s.work, &mut s.rec, allow, |_, r| {
                merge(parent, r)
            });
        }
        s.heap = h.into_vec();
    }
    Ok((finish(mesh, &mut s.parent, target_edges), stats))
}

/// Step 2 of a round: every window entry's region and check on the round's
/// starting mesh, `opts.chunk` entries per task (on the rayon pool with
/// `opts.parallel`), in window order.
fn examine_window(mesh: &Mesh, window: &[(u64, EdgeId)], opts: &BatchOptions) -> Vec<Chunk> {
    let chunk_len = opts.chunk.max(1);
    if opts.parallel && window.len() > chunk_len {
        window
            .par_chunks(chunk_len)
            .map(|c| examine_chunk(mesh, c))
            .collect()
    } else {
        window
            .chunks(chunk_len)
            .map(|c| examine_chunk(mesh, c))
            .collect()
    }
}

/// Step 3 of a round: walks the examined window in priority order and
/// selects (into `s.selected`, marking its region with `round` in `s.stamp`)
/// each accepted entry whose region meets no selected region, at most
/// `budget` of them; the conflicting and the over-budget entries go to
/// `s.deferred`, the refused ones are dropped.
fn select_independent(s: &mut ParallelPoolScratch, chunks: Vec<Chunk>, budget: usize, round: u32) {
    s.selected.clear();
    s.deferred.clear();
    let mut window = s.window.iter();
    for c in chunks {
        for (plan, (r0, r1)) in c.entries {
            let &(key, e) = window.next().expect("one window entry per examined entry");
            if s.selected.len() >= budget {
                s.deferred.push(key);
                continue;
            }
            let region = &c.regions[r0 as usize..r1 as usize];
            if region.iter().any(|&w| s.stamp[w as usize] == round) {
                s.deferred.push(key);
                continue;
            }
            let Some(plan) = plan else { continue };
            debug_assert_eq!(plan.edge(), e);
            for &w in region {
                s.stamp[w as usize] = round;
            }
            s.selected.push(plan);
        }
    }
}

/// Step 4 of a round: applies the selected collapses in priority order
/// while `allow` holds, recording their merges and collecting the vertices
/// they touched in `s.work` for the cleaning; returns how many were applied.
fn apply_selected(
    mesh: &mut Mesh,
    s: &mut ParallelPoolScratch,
    allow: impl Fn(&Mesh) -> bool,
) -> usize {
    let mut applied = 0;
    s.work.clear();
    for plan in s.selected.drain(..) {
        if !allow(mesh) {
            break;
        }
        // checked on the round's starting mesh; the collapses applied
        // since lie outside its region (module docs)
        let plan = plan.rebased(mesh);
        #[cfg(debug_assertions)]
        {
            let again = plan_edge_collapse(
                mesh,
                plan.edge(),
                Pivot::Vertex(plan.pivot()),
                &mut s.rec.ring_a,
            );
            assert_eq!(
                again.as_ref(),
                Ok(&plan),
                "independent collapse refused or changed after its batch mates"
            );
        }
        if do_edge_collapse(mesh, plan, Placement::Midpoint, &mut s.rec).is_err() {
            continue; // the midpoint overflowed: skip the edge
        }
        merge(&mut s.parent, &s.rec);
        applied += 1;
        s.work.extend_from_slice(&s.rec.touched);
    }
    applied
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PoolScratch, pool_mesh};
    use proptest::prelude::*;
    use quadmesh_core::rng::SplitMix64;
    use quadmesh_core::testing::{
        MeshSpec, arb_closed_quad_mesh, arb_quad_mesh, cube_sphere, grid, torus,
    };

    fn units(n: usize, seed: u64) -> Vec<f32> {
        let mut r = SplitMix64::new(seed);
        (0..n).map(|_| r.next_f32()).collect()
    }

    fn jittered(mut spec: MeshSpec, seed: u64) -> Mesh {
        let units: Vec<f64> = units(3 * spec.positions.len(), seed)
            .iter()
            .map(|&x| f64::from(x) * 2.0 - 1.0)
            .collect();
        spec.jitter(0.2, &units);
        spec.mesh()
    }

    fn meshes() -> Vec<Mesh> {
        vec![
            jittered(cube_sphere(13, true), 1),
            jittered(torus(48, 21), 2),
            grid(20, 15).mesh(),
            cube_sphere(3, false).mesh(),
        ]
    }

    fn batched(
        mesh: &Mesh,
        prio: &[f32],
        target: usize,
        opts: &BatchOptions,
    ) -> (Mesh, PoolOutcome, BatchStats) {
        let mut m = mesh.clone();
        let (out, st) =
            pool_mesh_batched(&mut m, prio, target, opts, &mut ParallelPoolScratch::new())
                .expect("pool");
        (m, out, st)
    }

    /// Everything a pooling promises (as for `pool_mesh`).
    fn check_outcome(mesh: &Mesh, pooled: &Mesh, out: &PoolOutcome, target: usize) {
        pooled.check_invariants().expect("pooled mesh valid");
        assert!(pooled.is_compact());
        assert_eq!(pooled.euler_characteristic(), mesh.euler_characteristic());
        assert_eq!(out.edges_out, pooled.num_edges());
        assert_eq!(out.group_of.len(), mesh.num_edges());
        let mut members = vec![0usize; out.edges_out];
        for &g in &out.group_of {
            members[g as usize] += 1;
        }
        assert!(
            members.iter().all(|&c| c > 0),
            "groups are a partition onto the output"
        );
        if mesh.num_edges() >= target {
            assert!(out.edges_out >= target, "never below the target");
        }
        assert_eq!(out.target_reached, out.edges_out <= target + 1);
    }

    #[test]
    fn window_one_is_the_sequential_pass() {
        for (k, mesh) in meshes().iter().enumerate() {
            let prio = units(mesh.num_edges(), 10 + k as u64);
            let target = mesh.num_edges() * 11 / 20;
            let mut seq = mesh.clone();
            let want = pool_mesh(&mut seq, &prio, target, &mut PoolScratch::new()).expect("pool");
            let opts = BatchOptions {
                window: 1,
                ..BatchOptions::default()
            };
            let (m, got, st) = batched(mesh, &prio, target, &opts);
            assert_eq!(got, want, "mesh {k}: groups");
            assert_eq!(
                m.face_corner_lists(),
                seq.face_corner_lists(),
                "mesh {k}: faces"
            );
            assert_eq!(m.positions(), seq.positions(), "mesh {k}: positions");
            assert_eq!(st.deferred, 0);
        }
    }

    #[test]
    fn parallel_equals_its_single_thread_reference() {
        for (k, mesh) in meshes().iter().enumerate() {
            let prio = units(mesh.num_edges(), 20 + k as u64);
            let target = mesh.num_edges() / 2;
            // small chunks so that even the small meshes run on several tasks
            for (window, divisor) in [(4096, 16), (64, 0), (4096, 0)] {
                let par = BatchOptions {
                    window,
                    window_divisor: divisor,
                    parallel: true,
                    chunk: 4,
                };
                let ser = BatchOptions {
                    parallel: false,
                    ..par
                };
                let (mp, op, sp) = batched(mesh, &prio, target, &par);
                let (ms, os, ss) = batched(mesh, &prio, target, &ser);
                assert_eq!(op, os, "mesh {k} window {window}: groups");
                assert_eq!(sp, ss, "mesh {k} window {window}: rounds");
                assert_eq!(mp.face_corner_lists(), ms.face_corner_lists());
                assert_eq!(mp.positions(), ms.positions());
                check_outcome(mesh, &mp, &op, target);
            }
        }
    }

    /// The batched algorithm is a relaxation of Algorithm 1: on a 2k-edge
    /// mesh with random priorities it pools differently (documented in the
    /// module docs), while reaching the same edge count.
    #[test]
    fn wide_window_differs_from_sequential_but_reaches_the_target() {
        let mesh = jittered(cube_sphere(13, true), 1);
        let prio = units(mesh.num_edges(), 5);
        let target = 1100;
        let mut seq = mesh.clone();
        let want = pool_mesh(&mut seq, &prio, target, &mut PoolScratch::new()).expect("pool");
        let (m, got, st) = batched(&mesh, &prio, target, &BatchOptions::default());
        check_outcome(&mesh, &m, &got, target);
        assert_eq!(got.edges_out, want.edges_out);
        assert!(st.rounds > 1 && st.deferred > 0);
        assert_ne!(got.group_of, want.group_of);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn batched_pooling_is_valid_and_thread_independent(
            spec in prop_oneof![arb_closed_quad_mesh(), arb_quad_mesh()],
            seed in any::<u64>(),
            frac in 0.2f64..0.9,
        ) {
            let mesh = spec.mesh();
            let prio = units(mesh.num_edges(), seed);
            let target = (mesh.num_edges() as f64 * frac) as usize;
            let par = BatchOptions { window: 32, window_divisor: 0, parallel: true, chunk: 2 };
            let ser = BatchOptions { parallel: false, ..par };
            let (mp, op, _) = batched(&mesh, &prio, target, &par);
            let (ms, os, _) = batched(&mesh, &prio, target, &ser);
            prop_assert_eq!(&op, &os);
            prop_assert_eq!(mp.face_corner_lists(), ms.face_corner_lists());
            check_outcome(&mesh, &mp, &op, target);
        }
    }
}
