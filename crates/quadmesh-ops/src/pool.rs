//! MeshPool's mesh half: collapse the cheapest edges until a target edge
//! count, tracking which input edges each output edge stands for.
//!
//! # Algorithm (paper Algorithm 1)
//! 1. A min-heap of all edges keyed by `priority[e]` (the squared L2 norm of
//!    the edge's feature row) is built once in O(E) and never re-keyed: like
//!    the reference, priorities are not recomputed after merges. Ties break
//!    by edge index, so results are deterministic.
//! 2. Doublets are cleaned first (worklist over all vertices).
//! 3. Pop the cheapest edge; skip it if removed or on the boundary; collapse
//!    it with [`edge_collapse`](crate::edge_collapse) around its
//!    lower-valence endpoint (the other endpoint if that one refuses; skip the
//!    edge if both refuse), merged vertex at the midpoint; then clean the
//!    doublets the collapse created (worklist seeded with the touched
//!    vertices only). Algorithm 1's "clean before the collapse" is then a
//!    no-op: the mesh is clean after every step.
//! 4. Stop when `edges <= target`, or at `target + 1` (every collapse and
//!    every doublet removal removes exactly 2 edges, so from `target + 1`
//!    any further step would undershoot), or when the heap is empty
//!    (`target_reached = false`). Cleaning is gated the same way, so the
//!    output never has fewer than `target` edges (a doublet may remain when
//!    removing it would undershoot). Boundary-heavy and tiny meshes simply
//!    return what they reached; nothing panics.
//!
//! # Groups
//! A union-find over input edge slots records every merge of the operator
//! records: diagonal collapse of `(v1, x, v2, y)` merges `(v2, x)` into
//! `(v1, x)` and `(v2, y)` into `(v1, y)`; doublet removal merges `(v, a)`
//! into `(a, b)` and `(v, c)` into `(c, d)`; a rotation keeps each edge in
//! its slot (a rotated edge stands for the edge whose slot it re-uses). On
//! return the mesh is compacted and `group_of[i]` is the index, in the
//! compacted mesh, of the edge that input edge `i` was merged into: a
//! partition of the input edges onto `0..edges_out` (every output edge
//! stands at least for itself).
//!
//! # Cost
//! No allocation per collapse once the scratch is warm: the heap, the
//! union-find and the worklist live in [`PoolScratch`], the neighbourhood
//! buffers in its [`OpRecord`]. Each collapse is O(valence²) for the link
//! checks. Per call, [`Mesh::compact`] and `group_of` allocate.
//!
//! # Parallel pooling (design note; implemented in [`crate::pool_parallel`])
//! Two collapses interact only through the elements their checks read and
//! their edits write: the rotation star of the pivot `u` (its quads and
//! their corners), the one-ring of `v` (link condition) and the faces around
//! `v`, plus the doublet cleaning that follows at the touched corners. So a
//! collapse of `(u, v)` is confined to the 2-ring of `u` and `v`. A parallel
//! pooling pass would take the next `B` heap entries in order, greedily
//! select those whose 2-ring vertex sets are disjoint from every earlier
//! selected one (a mark array, as in parallel Luby-style independent sets),
//! run their checks and edits in parallel (disjoint neighbourhoods write
//! disjoint slots, so this is data-race free with a per-thread record), and
//! leave the skipped ones for the next round. Priority order is then only
//! respected within each batch, a documented relaxation; the target test
//! must count removals per batch so as not to undershoot (take at most
//! `(edges - target) / 2` collapses per batch, before cleaning). For 2k-edge
//! meshes the serial pass is already well under a millisecond, so
//! parallelism across the meshes of a batch (one rayon task per mesh) is the
//! better first step.

use quadmesh_core::{EdgeId, Mesh, VertexId};

use crate::clean::run_worklist;
use crate::ops::{Pivot, Placement, do_edge_collapse, plan_edge_collapse};
use crate::record::OpRecord;

/// Reusable buffers for [`pool_mesh`] (heap, union-find, worklist, record).
#[derive(Clone, Debug, Default)]
pub struct PoolScratch {
    heap: Vec<u64>,
    parent: Vec<u32>,
    work: Vec<VertexId>,
    rec: OpRecord,
}

impl PoolScratch {
    /// Empty buffers (they grow to the largest mesh pooled).
    pub fn new() -> Self {
        Self::default()
    }
}

/// The result of [`pool_mesh`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PoolOutcome {
    /// For each input edge `i`, the output edge (index in the compacted
    /// mesh) its features are averaged into.
    pub group_of: Vec<u32>,
    /// Number of edges of the pooled (compacted) mesh.
    pub edges_out: usize,
    /// `edges_out <= target + 1` (see the module docs for why `target + 1`).
    pub target_reached: bool,
}

/// Why [`pool_mesh`] refused (the mesh is unchanged).
#[derive(Copy, Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PoolError {
    /// The mesh has deleted slots; call [`Mesh::compact`] first.
    #[error("mesh is not compact ({edge_slots} edge slots for {edges} live edges)")]
    NotCompact {
        /// Live edges.
        edges: usize,
        /// Edge slots.
        edge_slots: usize,
    },
    /// `priority` does not have one entry per edge.
    #[error("priority has {found} entries for {expected} edges")]
    PriorityLength {
        /// Number of edges.
        expected: usize,
        /// Length of the priority slice.
        found: usize,
    },
}

/// Order-preserving map of an `f32` to `u32` (IEEE total order: NaN last).
#[inline]
pub(crate) fn ordered_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// A max-heap of inverted keys, i.e. a min-heap of `(priority, edge index)`
/// (ties by index), built in O(E) in the reused buffer `buf`.
pub(crate) fn priority_heap(
    priority: &[f32],
    buf: &mut Vec<u64>,
) -> std::collections::BinaryHeap<u64> {
    let mut v = std::mem::take(buf);
    v.clear();
    v.extend(
        priority
            .iter()
            .enumerate()
            .map(|(i, &p)| !((u64::from(ordered_bits(p)) << 32) | i as u64)),
    );
    std::collections::BinaryHeap::from(v)
}

/// Union-find root with path halving.
#[inline]
pub(crate) fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// The input checks shared by the pooling passes: a compact mesh and one
/// priority per edge. Returns the edge count.
pub(crate) fn check_pool_input(mesh: &Mesh, priority: &[f32]) -> Result<usize, PoolError> {
    if !mesh.is_compact() {
        return Err(PoolError::NotCompact {
            edges: mesh.num_edges(),
            edge_slots: mesh.edge_capacity(),
        });
    }
    let n = mesh.num_edges();
    if priority.len() != n {
        return Err(PoolError::PriorityLength {
            expected: n,
            found: priority.len(),
        });
    }
    Ok(n)
}

/// Pool `mesh` down to `target_edges` edges, cheapest `priority` first
/// (see the module docs for the algorithm, the stopping rule and the merge
/// rules). On return the mesh is compacted.
///
/// # Errors
/// [`PoolError::NotCompact`], [`PoolError::PriorityLength`]; the mesh is
/// untouched then.
pub fn pool_mesh(
    mesh: &mut Mesh,
    priority: &[f32],
    target_edges: usize,
    scratch: &mut PoolScratch,
) -> Result<PoolOutcome, PoolError> {
    let n = check_pool_input(mesh, priority)?;
    let PoolScratch {
        heap,
        parent,
        work,
        rec,
    } = scratch;
    parent.clear();
    parent.extend(0..n as u32);
    let allow = move |m: &Mesh| m.num_edges() >= target_edges + 2;

    if n > target_edges {
        // initial cleaning
        work.clear();
        work.extend(mesh.vertices());
        run_worklist(mesh, work, rec, allow, |_, r| merge(parent, r));

        let mut h = priority_heap(priority, heap);
        while allow(mesh) {
            let Some((_, e)) = pop_interior(&mut h, mesh) else {
                break;
            };
            let Ok(plan) = plan_edge_collapse(mesh, e, Pivot::LowerValence, &mut rec.ring_a) else {
                continue;
            };
            if do_edge_collapse(mesh, plan, Placement::Midpoint, rec).is_err() {
                continue; // the midpoint overflowed: skip the edge
            }
            merge(parent, rec);
            work.clear();
            work.extend_from_slice(&rec.touched);
            run_worklist(mesh, work, rec, allow, |_, r| merge(parent, r));
        }
        *heap = h.into_vec();
    }

    Ok(finish(mesh, parent, target_edges))
}

/// Records an operation's merges in the union-find `parent` (each removed
/// edge points at its survivor).
#[inline]
pub(crate) fn merge(parent: &mut [u32], rec: &OpRecord) {
    for &(removed, survivor) in rec.merges() {
        parent[removed.index()] = survivor.index() as u32;
    }
}

/// Pops heap entries until one names a live interior edge (deleted and
/// boundary edges are dropped); `None` when the heap runs out.
pub(crate) fn pop_interior(
    h: &mut std::collections::BinaryHeap<u64>,
    mesh: &Mesh,
) -> Option<(u64, EdgeId)> {
    while let Some(key) = h.pop() {
        let idx = (!key & 0xFFFF_FFFF) as usize;
        let Some(e) = mesh.edge(idx) else { continue };
        if !mesh.is_boundary_edge(e) {
            return Some((key, e));
        }
    }
    None
}

/// The end of a pooling pass: compacts the mesh and maps each of the
/// `parent.len()` input edges to the compacted index of its group's
/// survivor.
pub(crate) fn finish(mesh: &mut Mesh, parent: &mut [u32], target_edges: usize) -> PoolOutcome {
    let edges_out = mesh.num_edges();
    let remap = mesh.compact();
    let new_index = remap.edge_indices();
    let group_of = (0..parent.len() as u32)
        .map(|i| new_index[find(parent, i) as usize])
        .collect();
    PoolOutcome {
        group_of,
        edges_out,
        target_reached: edges_out <= target_edges + 1,
    }
}
