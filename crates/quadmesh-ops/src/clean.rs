//! Cleaning to a fixed point: doublet removal driven by a worklist.
//!
//! A doublet (interior vertex of valence 2) is removed with
//! [`doublet_remove`](crate::doublet_remove); its two neighbours lose an edge
//! each and may become doublets in turn, so they go back on the worklist.
//! Each removal deletes a vertex, so the loop ends. Singlets cannot exist in
//! this storage (see [`crate::ops`]), so there is nothing to clean for them:
//! every operator refuses to create one.

use quadmesh_core::{Mesh, VertexId};

use crate::ops::{check_doublet_remove, do_doublet_remove, is_interior_valence2};
use crate::record::OpRecord;

/// What [`clean`] did.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct CleanCounts {
    /// Doublets removed.
    pub doublets_removed: usize,
    /// Doublets that could not be removed (a closed two-quad "pillow",
    /// whose removal would leave a singlet) and remain in the mesh.
    pub doublets_left: usize,
}

/// Reusable buffers for [`clean_around`].
#[derive(Clone, Debug, Default)]
pub struct CleanScratch {
    work: Vec<VertexId>,
    rec: OpRecord,
}

impl CleanScratch {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Remove every doublet (to a fixed point) and count what was done.
pub fn clean(mesh: &mut Mesh) -> CleanCounts {
    let mut scratch = CleanScratch::new();
    let seeds: Vec<VertexId> = mesh.vertices().collect();
    clean_around(mesh, seeds, &mut scratch)
}

/// Remove the doublets reachable from `seeds` (the seeds and, after each
/// removal, the vertices that lost an edge) to a fixed point.
pub fn clean_around(
    mesh: &mut Mesh,
    seeds: impl IntoIterator<Item = VertexId>,
    scratch: &mut CleanScratch,
) -> CleanCounts {
    scratch.work.clear();
    scratch.work.extend(seeds);
    let CleanScratch { work, rec } = scratch;
    let removed = run_worklist(mesh, work, rec, |_| true, |_, _| {});
    // a doublet is left only where removal was refused; recount the seeds' area
    let left = mesh
        .vertices()
        .filter(|&v| is_interior_valence2(mesh, v))
        .count();
    CleanCounts {
        doublets_removed: removed,
        doublets_left: left,
    }
}

/// The worklist loop shared by [`clean`], pooling and simplification.
/// `allow` is asked before each removal (pooling stops at its target);
/// `on_op` sees each removal's record. Returns the number of removals.
pub(crate) fn run_worklist(
    mesh: &mut Mesh,
    work: &mut Vec<VertexId>,
    rec: &mut OpRecord,
    allow: impl FnMut(&Mesh) -> bool,
    on_op: impl FnMut(&Mesh, &OpRecord),
) -> usize {
    run_worklist_with(mesh, work, rec, allow, |_, _| true, on_op)
}

/// [`run_worklist`] with `accept`, asked after a doublet's checks pass
/// whether to remove it (the labelled simplification refuses doublets of two
/// labels).
pub(crate) fn run_worklist_with(
    mesh: &mut Mesh,
    work: &mut Vec<VertexId>,
    rec: &mut OpRecord,
    mut allow: impl FnMut(&Mesh) -> bool,
    mut accept: impl FnMut(&Mesh, VertexId) -> bool,
    mut on_op: impl FnMut(&Mesh, &OpRecord),
) -> usize {
    let mut removed = 0;
    while let Some(v) = work.pop() {
        if !is_interior_valence2(mesh, v) {
            continue;
        }
        if !allow(mesh) {
            continue;
        }
        let Ok(plan) = check_doublet_remove(mesh, v) else {
            continue;
        };
        if !accept(mesh, v) {
            continue;
        }
        if do_doublet_remove(mesh, plan, rec).is_err() {
            continue; // not reached: the plan is fresh
        }
        removed += 1;
        on_op(mesh, rec);
        work.extend_from_slice(&rec.touched);
    }
    removed
}
