//! Priority-driven quad mesh simplification (paper Algorithm 1 with updated
//! priorities), for data preparation.
//!
//! Candidates are edge collapses (one per interior edge) and diagonal
//! collapses (one per quad: its cheaper diagonal), costed by a [`Priority`].
//! They live in an indexed min-heap of 16-byte packed keys with one entry
//! per element ([`crate::keyed_heap`]). After each operation the doublets it
//! created are cleaned, the entries of the edges and faces it removed are
//! taken out, and the costs of every face around the merged vertex (and
//! around each vertex a doublet removal touched) and of every edge at those
//! vertices are recomputed; a changed cost moves the element's entry, a
//! vanished one removes it. The far edges of those faces (not at the vertex)
//! keep their costs, so a queued one is left alone, and one that is out of the
//! heap (refused when it was popped) is recomputed and queued again. The heap
//! never holds more than one entry per element and none for a removed one, so
//! nothing stale is ever popped or pruned: the heap, the largest and most
//! randomly accessed structure of a large run, stays small.
//!
//! A candidate that fails its checks is dropped until its neighbourhood is
//! touched again; when the heap runs dry before the target, all candidates
//! are pushed once more (a *round*), and the run ends when a round makes no
//! progress. Memory is linear in the mesh size.
//!
//! Boundary edges are never collapsed. Collapses that move a boundary vertex
//! are placed at the boundary vertex (the boundary shape is kept); others at
//! the midpoint.
//!
//! ## Labelled simplification
//! [`simplify_labelled`] carries one label per face and never merges faces of
//! different labels: a vertex whose faces carry more than one label (a *label
//! boundary vertex*) is treated like a boundary vertex. A diagonal collapse
//! whose two corners are both on the boundary or a label boundary is refused;
//! otherwise the corner on one survives, in place. An edge collapse rotates
//! the faces around its pivot, so its pivot must have faces of one label (the
//! other endpoint is tried, as [`Pivot::LowerValence`] does); the merged
//! endpoint, when on a label boundary, keeps its position. A doublet whose two
//! quads differ in label is left in place. So no face ever changes label, no
//! edge between two labels is ever removed and no vertex on one ever moves:
//! each label boundary stays exactly the polyline it was. Each refusal is
//! counted ([`LabelRefusals`]); every removed face hands what it covered to a
//! live face of its own label (the first such face around the merged vertex,
//! or the quad a doublet merges into), which [`LabelledSimplify::survivor`]
//! reports.

use std::cmp::Ordering;

use quadmesh_core::{DVec3, EdgeId, FaceId, FaceMap, Mesh, Remap, VertexId, Violation};

use crate::clean::{run_worklist, run_worklist_with};
use crate::keyed_heap::KeyedHeap;
use crate::ops::{Pivot, Placement, do_edge_collapse, pivot_order, plan_edge_collapse};
use crate::record::OpRecord;

/// Costs of the candidate operations (lower goes first; `None`: never).
///
/// An element's cost may depend only on its own vertices (their positions, whether they are
/// on the boundary, and what the priority keeps for them, updated in
/// [`Priority::performed`]): after an operation the simplifier recomputes the costs of the
/// faces and edges at the vertex a collapse merged into and at the vertices a doublet removal
/// touched, and of no queued element elsewhere ([`SimplifyOptions::verify`] checks every
/// queued cost against a fresh one).
pub trait Priority {
    /// Cost of collapsing interior edge `e`.
    fn edge_cost(&mut self, mesh: &Mesh, e: EdgeId) -> Option<f64>;
    /// Cost of collapsing quad `f` along the diagonal `(a, b)`.
    fn diagonal_cost(&mut self, mesh: &Mesh, f: FaceId, a: VertexId, b: VertexId) -> Option<f64> {
        let _ = (mesh, f, a, b);
        None
    }
    /// Costs of both diagonal collapses of quad `f` with corners `c` (in face
    /// order): `[diagonal_cost(c[0], c[2]), diagonal_cost(c[1], c[3])]`, which
    /// is the default; an implementation may share work between the two, but
    /// must return exactly those values.
    fn quad_diagonal_costs(
        &mut self,
        mesh: &Mesh,
        f: FaceId,
        c: [VertexId; 4],
    ) -> [Option<f64>; 2] {
        [
            self.diagonal_cost(mesh, f, c[0], c[2]),
            self.diagonal_cost(mesh, f, c[1], c[3]),
        ]
    }
    /// Told of each operation the simplifier performed (a collapse, then each doublet
    /// removal of the cleaning after it), with its record, before any cost around it is
    /// recomputed: a priority that keeps state per vertex updates it here. The default does
    /// nothing.
    fn performed(&mut self, mesh: &Mesh, rec: &OpRecord) {
        let _ = (mesh, rec);
    }
}

/// Tarini-style geometric priority: short edges and thin quads first.
///
/// Edge collapse costs the edge length; the diagonal collapse of a quad
/// costs `|d| * (|d| / |d'|) * diagonal_factor` for diagonal `d` and the
/// other diagonal `d'`, so a quad that is thin across `d` (a flat rhombus)
/// goes before a square of the same size. Both are lengths, so the two kinds
/// compete on one scale.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct GeometricPriority {
    /// Weight of diagonal collapses against edge collapses.
    pub diagonal_factor: f64,
}

impl Default for GeometricPriority {
    fn default() -> Self {
        Self {
            diagonal_factor: 1.0,
        }
    }
}

impl Priority for GeometricPriority {
    fn edge_cost(&mut self, mesh: &Mesh, e: EdgeId) -> Option<f64> {
        let [a, b] = mesh.edge_vertices(e);
        Some(mesh.position(a).distance(mesh.position(b)))
    }
    fn diagonal_cost(&mut self, mesh: &Mesh, f: FaceId, a: VertexId, b: VertexId) -> Option<f64> {
        let c = mesh.quad_vertices(f)?;
        let i = c.iter().position(|&x| x == a)?;
        let (p, q) = (c[(i + 1) % 4], c[(i + 3) % 4]);
        let d = mesh.position(a).distance(mesh.position(b));
        let other = mesh.position(p).distance(mesh.position(q));
        Some(self.diagonal_price(d, other))
    }
    fn quad_diagonal_costs(
        &mut self,
        mesh: &Mesh,
        _f: FaceId,
        c: [VertexId; 4],
    ) -> [Option<f64>; 2] {
        // Each diagonal's length taken once.
        let p = c.map(|v| mesh.position(v));
        let (d0, d1) = (p[0].distance(p[2]), p[1].distance(p[3]));
        [
            Some(self.diagonal_price(d0, d1)),
            Some(self.diagonal_price(d1, d0)),
        ]
    }
}

impl GeometricPriority {
    /// The cost of collapsing a diagonal of length `d` whose quad's other diagonal has
    /// length `other` (infinite for a degenerate other diagonal).
    fn diagonal_price(&self, d: f64, other: f64) -> f64 {
        if other <= 0.0 {
            return f64::INFINITY;
        }
        d * (d / other) * self.diagonal_factor
    }
}

/// An externally supplied per-edge cost (pooling-style: e.g. feature norms),
/// indexed by edge slot; edges past the end are never collapsed. No
/// diagonal collapses.
#[derive(Copy, Clone, Debug)]
pub struct ExternalPriority<'a> {
    /// Cost of each edge slot.
    pub edge_costs: &'a [f32],
}

impl Priority for ExternalPriority<'_> {
    fn edge_cost(&mut self, _mesh: &Mesh, e: EdgeId) -> Option<f64> {
        self.edge_costs.get(e.index()).map(|&c| f64::from(c))
    }
}

/// Options of [`simplify`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct SimplifyOptions {
    /// Consider edge collapses.
    pub edge_collapses: bool,
    /// Consider diagonal collapses.
    pub diagonal_collapses: bool,
    /// Compact the mesh at the end (the outcome then carries the [`Remap`]).
    pub compact: bool,
    /// After every step, check the mesh invariants and recompute every
    /// current heap key (slow: for tests).
    pub verify: bool,
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        Self {
            edge_collapses: true,
            diagonal_collapses: true,
            compact: true,
            verify: false,
        }
    }
}

/// Where a [`simplify`] run stopped.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum SimplifyStatus {
    /// `edges <= target` (exactly the target unless the input was already smaller).
    AtTarget,
    /// `edges == target + 1`: every operation removes 2 edges, so this is
    /// the closest count above the target.
    OneAbove,
    /// No valid operation is left above the target.
    TargetNotReached {
        /// The edge count reached.
        edges: usize,
    },
}

/// What [`simplify`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct SimplifyOutcome {
    /// Edge count at the end.
    pub edges: usize,
    /// Where it stopped.
    pub status: SimplifyStatus,
    /// Edge collapses performed.
    pub edge_collapses: usize,
    /// Diagonal collapses performed.
    pub diagonal_collapses: usize,
    /// Doublets removed by cleaning.
    pub doublets_removed: usize,
    /// Old-to-new maps when [`SimplifyOptions::compact`] was set.
    pub remap: Option<Remap>,
}

/// Why [`simplify`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimplifyError {
    /// The input mesh breaks an invariant (it is untouched).
    #[error("input mesh is invalid: {0}")]
    InvalidInput(Violation),
    /// [`SimplifyOptions::verify`]: an invariant broke after a step.
    #[error("invariant broken after step {step}: {violation}")]
    Verify {
        /// Step number (operations performed so far).
        step: usize,
        /// The violation.
        violation: Violation,
    },
    /// [`SimplifyOptions::verify`]: a current heap key differs from a fresh recomputation.
    #[error("stale heap key after step {step} for edge {edge:?} / face {face:?}")]
    StaleKey {
        /// Step number.
        step: usize,
        /// The edge, for an edge key.
        edge: Option<EdgeId>,
        /// The face, for a face key.
        face: Option<FaceId>,
    },
}

/// Order-preserving map of an `f64` to `u64` (the order of `f64::total_cmp`).
#[inline]
fn ordered_f64(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

/// A heap key packed into one `u128`, compared as `(cost, tag, id)` (cheapest
/// first; ties by kind, then element index): `[cost: 64][tag: 2][id: 32]`,
/// the low 30 bits zero. 16 bytes: the heap is the largest and most randomly
/// accessed structure of a run, so its footprint is what cache misses scale
/// with. Keys are distinct across elements, so they alone fix the order in
/// which candidates are taken.
#[inline]
fn pack(cost: f64, tag: u8, id: u32) -> u128 {
    (u128::from(ordered_f64(cost)) << 64) | (u128::from(tag) << 62) | (u128::from(id) << 30)
}

/// `(tag, id)` of a packed key.
#[inline]
fn unpack(key: u128) -> (u8, u32) {
    let low = key as u64;
    (((low >> 62) & 3) as u8, (low >> 30) as u32)
}

struct State<'p, P: Priority> {
    prio: &'p mut P,
    opts: SimplifyOptions,
    /// One entry per candidate: edge `i` in slot `i`, face `i` in slot
    /// `face_base + i`.
    heap: KeyedHeap,
    face_base: usize,
    /// Cost of the last recomputation (NaN: none), kept for
    /// [`SimplifyOptions::verify`]; an element popped and refused keeps it.
    edge_key: Vec<f64>,
    face_key: Vec<(f64, u8)>,
    edge_seen: Vec<u32>,
    face_seen: Vec<u32>,
    epoch: u32,
}

impl<P: Priority> State<'_, P> {
    fn edge_cost(&mut self, mesh: &Mesh, e: EdgeId) -> Option<f64> {
        if self.opts.edge_collapses && !mesh.is_boundary_edge(e) {
            self.prio.edge_cost(mesh, e)
        } else {
            None
        }
    }

    /// Recomputes edge `e`'s cost, records it, and returns its heap slot and
    /// key (`None`: not a candidate).
    fn recompute_edge(&mut self, mesh: &Mesh, e: EdgeId) -> (usize, Option<u128>) {
        let i = e.index();
        let cost = self.edge_cost(mesh, e);
        self.edge_key[i] = cost.unwrap_or(f64::NAN);
        (i, cost.map(|c| pack(c, 0, i as u32)))
    }

    fn push_edge(&mut self, mesh: &Mesh, e: EdgeId) {
        match self.recompute_edge(mesh, e) {
            (slot, Some(key)) => self.heap.set(slot, key),
            (slot, None) => self.heap.remove(slot),
        }
    }

    fn face_cost(&mut self, mesh: &Mesh, f: FaceId) -> Option<(f64, u8)> {
        if !self.opts.diagonal_collapses {
            return None;
        }
        let c = mesh.quad_vertices(f)?;
        let [c0, c1] = self.prio.quad_diagonal_costs(mesh, f, c);
        match (c0, c1) {
            (Some(a), Some(b)) => Some(if b.total_cmp(&a) == Ordering::Less {
                (b, 2)
            } else {
                (a, 1)
            }),
            (Some(a), None) => Some((a, 1)),
            (None, Some(b)) => Some((b, 2)),
            (None, None) => None,
        }
    }

    /// [`Self::recompute_edge`] for face `f`'s cheaper diagonal.
    fn recompute_face(&mut self, mesh: &Mesh, f: FaceId) -> (usize, Option<u128>) {
        let i = f.index();
        let cost = self.face_cost(mesh, f);
        self.face_key[i] = cost.unwrap_or((f64::NAN, 0));
        (
            self.face_base + i,
            cost.map(|(c, tag)| pack(c, tag, i as u32)),
        )
    }

    fn push_face(&mut self, mesh: &Mesh, f: FaceId) {
        match self.recompute_face(mesh, f) {
            (slot, Some(key)) => self.heap.set(slot, key),
            (slot, None) => self.heap.remove(slot),
        }
    }

    /// Recomputes every candidate and refills the heap in one pass.
    fn push_all(&mut self, mesh: &Mesh) {
        self.heap.clear();
        let mut entries = Vec::with_capacity(mesh.num_edges() + mesh.num_faces());
        for e in mesh.edges() {
            if let (slot, Some(key)) = self.recompute_edge(mesh, e) {
                entries.push((slot, key));
            }
        }
        for f in mesh.faces() {
            if let (slot, Some(key)) = self.recompute_face(mesh, f) {
                entries.push((slot, key));
            }
        }
        self.heap.fill(entries);
    }

    /// Recompute the faces around `v` and their edges (once per epoch each).
    fn touch_vertex(&mut self, mesh: &Mesh, v: VertexId) {
        if mesh.is_vertex_deleted(v) {
            return;
        }
        let Some(start) = mesh.vertex_halfedge(v) else {
            return;
        };
        let mut h = start;
        let mut guard = mesh.halfedge_capacity();
        loop {
            let e = h.edge();
            if self.edge_seen[e.index()] != self.epoch {
                self.edge_seen[e.index()] = self.epoch;
                self.push_edge(mesh, e);
            }
            if let Some(f) = mesh.face_of(h)
                && self.face_seen[f.index()] != self.epoch
            {
                self.face_seen[f.index()] = self.epoch;
                self.push_face(mesh, f);
                // The face's other edges are not incident to `v`: their costs did not
                // change, so a queued one keeps its key (and is left unmarked, for a touched
                // vertex it is incident to); one out of the heap (refused when popped) is
                // recomputed, as the operation may have made it valid again.
                let mut g = mesh.next(h);
                for _ in 0..3 {
                    let e = g.edge();
                    if self.edge_seen[e.index()] != self.epoch && self.heap.key(e.index()).is_none()
                    {
                        self.edge_seen[e.index()] = self.epoch;
                        self.push_edge(mesh, e);
                    }
                    g = mesh.next(g);
                }
            }
            h = mesh.ccw_rotated(h);
            guard -= 1;
            if h == start || guard == 0 {
                break;
            }
        }
    }

    /// Takes the entries of the edges and faces `rec`'s operation removed out of the heap:
    /// their slots are never used again (operators re-use no removed slot), so popped they
    /// would only be skipped; left in, they deepen the heap and cost a sift-down each.
    fn forget_removed(&mut self, rec: &OpRecord) {
        for e in rec.removed_edges() {
            self.heap.remove(e.index());
        }
        for f in rec.removed_faces() {
            self.heap.remove(self.face_base + f.index());
        }
    }

    /// Takes the cheapest candidate off the heap: `(tag, id)`, tag 0 for an
    /// edge, 1 and 2 for a face's diagonal through corner 0 / corner 1 (the
    /// element may have been deleted since its cost was computed).
    fn pop(&mut self) -> Option<(u8, usize)> {
        let (_, key) = self.heap.pop()?;
        let (tag, id) = unpack(key);
        Some((tag, id as usize))
    }

    fn verify_keys(&mut self, mesh: &Mesh, step: usize) -> Result<(), SimplifyError> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let edges: Vec<EdgeId> = mesh.edges().collect();
        for e in edges {
            let fresh = self.edge_cost(mesh, e).unwrap_or(f64::NAN);
            // a queued entry must be the key of the last recomputation
            let queued = self.heap.key(e.index());
            if !same(fresh, self.edge_key[e.index()])
                || queued.is_some_and(|k| k != pack(fresh, 0, e.index() as u32))
            {
                return Err(SimplifyError::StaleKey {
                    step,
                    edge: Some(e),
                    face: None,
                });
            }
        }
        let faces: Vec<FaceId> = mesh.faces().collect();
        for f in faces {
            let fresh = self.face_cost(mesh, f).unwrap_or((f64::NAN, 0));
            let key = self.face_key[f.index()];
            let queued = self.heap.key(self.face_base + f.index());
            if !same(fresh.0, key.0)
                || fresh.1 != key.1
                || queued.is_some_and(|k| k != pack(fresh.0, fresh.1, f.index() as u32))
            {
                return Err(SimplifyError::StaleKey {
                    step,
                    edge: None,
                    face: Some(f),
                });
            }
        }
        Ok(())
    }
}

/// Placement keeping the boundary: a boundary vertex does not move.
fn boundary_placement(mesh: &Mesh, keep: VertexId, other: VertexId) -> DVec3 {
    let bk = mesh.is_boundary_vertex(keep);
    let bo = mesh.is_boundary_vertex(other);
    match (bk, bo) {
        (true, false) => Placement::Keep,
        (false, true) => Placement::Other,
        _ => Placement::Midpoint,
    }
    .resolve(mesh, keep, other)
}

/// Operations [`simplify_labelled`] refused because they would merge faces of
/// different labels (each refusal counts once; a candidate refused in one round
/// may be refused again in the next).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct LabelRefusals {
    /// Edge collapses whose endpoints both have faces of more than one label
    /// (the rotation around either would re-form faces of two labels).
    pub edge_collapses: usize,
    /// Diagonal collapses whose two corners are both on a label boundary (or
    /// one on it and one on the mesh boundary).
    pub diagonal_collapses: usize,
    /// Doublets whose two quads carry different labels (left in the mesh).
    pub doublets: usize,
}

impl LabelRefusals {
    /// All refusals.
    pub fn total(&self) -> usize {
        self.edge_collapses + self.diagonal_collapses + self.doublets
    }
}

/// What [`simplify_labelled`] did besides [`simplify`]'s outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledSimplify {
    /// As for [`simplify`].
    pub outcome: SimplifyOutcome,
    /// For each face slot of the input mesh: the face that holds it at the end
    /// (itself when it survived, else the face of the same label that took it
    /// over), with the ids of the output (compacted when
    /// [`SimplifyOptions::compact`] was set); `None` for a slot that was not a
    /// live face.
    pub survivor: Vec<Option<FaceId>>,
    /// Operations refused for labels.
    pub refusals: LabelRefusals,
}

/// Why [`simplify_labelled`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LabelledSimplifyError {
    /// As for [`simplify`].
    #[error(transparent)]
    Simplify(#[from] SimplifyError),
    /// The label map does not have one entry per face slot.
    #[error("{found} face labels given for {expected} face slots")]
    LabelCount {
        /// The mesh's face capacity.
        expected: usize,
        /// Labels given.
        found: usize,
    },
}

/// [`simplify`] with one label per face that no operation mixes (see the
/// module docs, "Labelled simplification"). `labels` holds a label for every
/// face slot; a face keeps its label, and when [`SimplifyOptions::compact`] is
/// set `labels` follows the compaction (one entry per output face, in order).
///
/// # Errors
/// [`LabelledSimplifyError::LabelCount`] before anything is changed; those of
/// [`simplify`].
pub fn simplify_labelled(
    mesh: &mut Mesh,
    priority: &mut impl Priority,
    target_edges: usize,
    opts: &SimplifyOptions,
    labels: &mut FaceMap<u32>,
) -> Result<LabelledSimplify, LabelledSimplifyError> {
    if labels.len() != mesh.face_capacity() {
        return Err(LabelledSimplifyError::LabelCount {
            expected: mesh.face_capacity(),
            found: labels.len(),
        });
    }
    let live: Vec<bool> = (0..mesh.face_capacity())
        .map(|i| mesh.face(i).is_some())
        .collect();
    let mut guard = LabelGuard {
        label: labels.as_mut_slice(),
        absorbed: vec![NO_FACE; mesh.face_capacity()],
        refusals: LabelRefusals::default(),
    };
    let outcome = simplify_impl(mesh, priority, target_edges, opts, Some(&mut guard))?;
    let LabelGuard {
        absorbed, refusals, ..
    } = guard;
    let resolve = |mut f: usize| {
        while absorbed[f] != NO_FACE {
            f = absorbed[f] as usize;
        }
        f
    };
    let survivor = (0..live.len())
        .map(|i| {
            if !live[i] {
                return None;
            }
            let f = resolve(i);
            let now = match &outcome.remap {
                Some(r) => r.face_indices()[f] as usize,
                None => f,
            };
            mesh.face(now)
        })
        .collect();
    if let Some(r) = &outcome.remap {
        labels.remap(r);
    }
    Ok(LabelledSimplify {
        outcome,
        survivor,
        refusals,
    })
}

const NO_FACE: u32 = u32::MAX;

/// The labels of a labelled run, by face slot, and what it refused and merged.
struct LabelGuard<'a> {
    label: &'a mut [u32],
    /// Per face slot: the slot that took it over (`NO_FACE`: none, alive).
    absorbed: Vec<u32>,
    refusals: LabelRefusals,
}

impl LabelGuard<'_> {
    /// Whether the faces around `v` carry more than one label.
    fn mixed(&self, mesh: &Mesh, v: VertexId) -> bool {
        let mut labels = mesh.vertex_faces(v).map(|f| self.label[f.index()]);
        let first = labels.next();
        labels.any(|l| Some(l) != first)
    }
    /// On the mesh boundary or a label boundary: a vertex that must not move.
    fn fixed(&self, mesh: &Mesh, v: VertexId) -> bool {
        mesh.is_boundary_vertex(v) || self.mixed(mesh, v)
    }
    /// After a collapse that removed `rec`'s face: hand it to the first face of
    /// its label around the merged vertex.
    fn absorb_collapse(&mut self, mesh: &Mesh, rec: &OpRecord) {
        let (Some(&gone), Some(v)) = (rec.removed_faces().first(), rec.kept_vertex()) else {
            return;
        };
        let l = self.label[gone.index()];
        let heir = mesh
            .vertex_faces(v)
            .find(|f| self.label[f.index()] == l)
            .or_else(|| mesh.vertex_faces(v).next());
        if let Some(h) = heir {
            self.absorbed[gone.index()] = h.index() as u32;
        }
    }
    /// After a doublet removal: the removed quad goes into the merged one.
    fn absorb_doublet(&mut self, rec: &OpRecord) {
        if let (Some(&gone), Some(&kept)) =
            (rec.removed_faces().first(), rec.reused_faces().first())
        {
            self.absorbed[gone.index()] = kept.index() as u32;
        }
    }
    /// Whether the doublet at `v` joins two quads of one label (counts a refusal).
    fn doublet_ok(&mut self, mesh: &Mesh, v: VertexId) -> bool {
        if self.mixed(mesh, v) {
            self.refusals.doublets += 1;
            false
        } else {
            true
        }
    }
}

/// Simplify `mesh` to `target_edges` edges by cheapest-first edge and
/// diagonal collapses with cleaning (see the module docs).
///
/// Stops at the target, or one above it ([`SimplifyStatus::OneAbove`]), or
/// where no valid operation is left ([`SimplifyStatus::TargetNotReached`]);
/// the mesh is valid in every case and never has fewer than `target_edges`
/// edges unless it started with fewer.
///
/// # Errors
/// [`SimplifyError::InvalidInput`] before anything is changed; with
/// [`SimplifyOptions::verify`], [`SimplifyError::Verify`] and
/// [`SimplifyError::StaleKey`].
pub fn simplify(
    mesh: &mut Mesh,
    priority: &mut impl Priority,
    target_edges: usize,
    opts: &SimplifyOptions,
) -> Result<SimplifyOutcome, SimplifyError> {
    simplify_impl(mesh, priority, target_edges, opts, None)
}

/// [`simplify`] of a mesh the caller holds a
/// [`CheckedQuads`](crate::CheckedQuads) token for: no input check.
pub(crate) fn simplify_prechecked(
    mesh: &mut Mesh,
    priority: &mut impl Priority,
    target_edges: usize,
    opts: &SimplifyOptions,
) -> Result<SimplifyOutcome, SimplifyError> {
    simplify_body(mesh, priority, target_edges, opts, None)
}

/// [`simplify`], with the label rules when `labels` is given.
fn simplify_impl(
    mesh: &mut Mesh,
    priority: &mut impl Priority,
    target_edges: usize,
    opts: &SimplifyOptions,
    labels: Option<&mut LabelGuard<'_>>,
) -> Result<SimplifyOutcome, SimplifyError> {
    mesh.check_invariants()
        .map_err(SimplifyError::InvalidInput)?;
    simplify_body(mesh, priority, target_edges, opts, labels)
}

/// [`simplify_impl`] after its input check.
fn simplify_body(
    mesh: &mut Mesh,
    priority: &mut impl Priority,
    target_edges: usize,
    opts: &SimplifyOptions,
    mut labels: Option<&mut LabelGuard<'_>>,
) -> Result<SimplifyOutcome, SimplifyError> {
    let mut st = State {
        prio: priority,
        opts: *opts,
        heap: KeyedHeap::new(mesh.edge_capacity() + mesh.face_capacity()),
        face_base: mesh.edge_capacity(),
        edge_key: vec![f64::NAN; mesh.edge_capacity()],
        face_key: vec![(f64::NAN, 0); mesh.face_capacity()],
        edge_seen: vec![0; mesh.edge_capacity()],
        face_seen: vec![0; mesh.face_capacity()],
        epoch: 0,
    };
    let allow = move |m: &Mesh| m.num_edges() >= target_edges + 2;
    let mut rec = OpRecord::new();
    let mut clean_rec = OpRecord::new();
    let mut work: Vec<VertexId> = Vec::new();
    let mut touched: Vec<VertexId> = Vec::new();
    let (mut n_edge, mut n_diag, mut n_doublet) = (0usize, 0usize, 0usize);

    work.extend(mesh.vertices());
    let lab = labels.as_deref_mut();
    n_doublet += clean_step(mesh, &mut work, &mut clean_rec, allow, lab, |m, r| {
        st.prio.performed(m, r);
    });
    st.push_all(mesh);
    let mut progress_since_round = 0usize;
    let mut rounds = 0usize;
    let mut step = 0usize;
    if opts.verify {
        st.verify_keys(mesh, step)?;
    }
    while allow(mesh) {
        let Some((tag, id)) = st.pop() else {
            if progress_since_round == 0 || rounds >= 64 {
                break;
            }
            rounds += 1;
            progress_since_round = 0;
            st.push_all(mesh);
            continue;
        };
        let ok = if tag == 0 {
            let Some(e) = mesh.edge(id) else {
                continue;
            };
            match labels.as_deref_mut() {
                None => try_edge(mesh, e, &mut rec),
                Some(g) => try_edge_labelled(mesh, e, &mut rec, g),
            }
        } else {
            let Some(f) = mesh.face(id) else {
                continue;
            };
            match labels.as_deref_mut() {
                None => try_diagonal(mesh, f, tag, &mut rec),
                Some(g) => try_diagonal_labelled(mesh, f, tag, &mut rec, g),
            }
        };
        if !ok {
            continue;
        }
        if let Some(g) = labels.as_deref_mut() {
            g.absorb_collapse(mesh, &rec);
        }
        st.prio.performed(mesh, &rec);
        st.forget_removed(&rec);
        if tag == 0 {
            n_edge += 1;
        } else {
            n_diag += 1;
        }
        step += 1;
        progress_since_round += 1;
        touched.clear();
        touched.extend(rec.kept_vertex());
        work.clear();
        work.extend_from_slice(rec.touched_vertices());
        let lab = labels.as_deref_mut();
        n_doublet += clean_step(mesh, &mut work, &mut clean_rec, allow, lab, |m, r| {
            st.prio.performed(m, r);
            st.forget_removed(r);
            touched.extend_from_slice(r.touched_vertices());
        });
        st.epoch = st.epoch.wrapping_add(1);
        for &v in &touched {
            st.touch_vertex(mesh, v);
        }
        if opts.verify {
            mesh.check_invariants()
                .map_err(|violation| SimplifyError::Verify { step, violation })?;
            st.verify_keys(mesh, step)?;
        }
    }
    let edges = mesh.num_edges();
    let status = if edges <= target_edges {
        SimplifyStatus::AtTarget
    } else if edges == target_edges + 1 {
        SimplifyStatus::OneAbove
    } else {
        SimplifyStatus::TargetNotReached { edges }
    };
    let remap = opts.compact.then(|| mesh.compact());
    Ok(SimplifyOutcome {
        edges,
        status,
        edge_collapses: n_edge,
        diagonal_collapses: n_diag,
        doublets_removed: n_doublet,
        remap,
    })
}

/// Doublet removal from `work` ([`run_worklist`]); in a labelled run only of
/// doublets of one label, each removed quad handed to the one it merges into.
/// `on_op` sees each removal's record.
fn clean_step(
    mesh: &mut Mesh,
    work: &mut Vec<VertexId>,
    rec: &mut OpRecord,
    allow: impl FnMut(&Mesh) -> bool,
    labels: Option<&mut LabelGuard<'_>>,
    mut on_op: impl FnMut(&Mesh, &OpRecord),
) -> usize {
    match labels {
        None => run_worklist(mesh, work, rec, allow, |m, r| on_op(m, r)),
        Some(g) => {
            let g = std::cell::RefCell::new(g);
            run_worklist_with(
                mesh,
                work,
                rec,
                allow,
                |m, v| g.borrow_mut().doublet_ok(m, v),
                |m, r| {
                    g.borrow_mut().absorb_doublet(r);
                    on_op(m, r);
                },
            )
        }
    }
}

/// An operation that merges two vertices with more than this many edges
/// together is refused: it would make a vertex of valence about that sum,
/// and every later check and update around a vertex costs its valence.
/// Without a bound, simplifying a disc far below its (kept) boundary's
/// length gathers the interior into a few vertices of valence about the
/// boundary's length, and the run takes time quadratic in it.
pub const MAX_MERGED_VALENCE: usize = 32;

fn too_many_edges(mesh: &Mesh, a: VertexId, b: VertexId) -> bool {
    mesh.valence(a) + mesh.valence(b) > MAX_MERGED_VALENCE
}

fn try_edge(mesh: &mut Mesh, e: EdgeId, rec: &mut OpRecord) -> bool {
    if mesh.is_boundary_edge(e) {
        return false;
    }
    let [s, t] = mesh.edge_vertices(e);
    if too_many_edges(mesh, s, t) {
        return false;
    }
    let Ok(plan) = plan_edge_collapse(mesh, e, Pivot::LowerValence, &mut rec.ring_a) else {
        return false;
    };
    let pos = boundary_placement(mesh, plan.pivot(), plan.merged());
    do_edge_collapse(mesh, plan, Placement::At(pos), rec).is_ok()
}

fn try_diagonal(mesh: &mut Mesh, f: FaceId, tag: u8, rec: &mut OpRecord) -> bool {
    let Some(c) = mesh.quad_vertices(f) else {
        return false;
    };
    let (a, b) = if tag == 1 { (c[0], c[2]) } else { (c[1], c[3]) };
    if too_many_edges(mesh, a, b) {
        return false;
    }
    // keep the boundary corner (its position too)
    let keep = if mesh.is_boundary_vertex(b) { b } else { a };
    let other = if keep == a { b } else { a };
    let pos = boundary_placement(mesh, keep, other);
    crate::ops::diagonal_collapse(mesh, f, keep, Placement::At(pos), rec).is_ok()
}

/// [`try_edge`] under the label rules (see the module docs): the pivot must
/// have faces of one label; a merged endpoint on a label boundary keeps its
/// position.
fn try_edge_labelled(mesh: &mut Mesh, e: EdgeId, rec: &mut OpRecord, g: &mut LabelGuard) -> bool {
    if mesh.is_boundary_edge(e) {
        return false;
    }
    let [s, t] = mesh.edge_vertices(e);
    if too_many_edges(mesh, s, t) {
        return false;
    }
    let order = pivot_order(mesh, e);
    let pure = order.map(|p| !g.mixed(mesh, p));
    if !pure[0] && !pure[1] {
        g.refusals.edge_collapses += 1;
        return false;
    }
    let plan = (0..2)
        .filter(|&k| pure[k])
        .find_map(|k| plan_edge_collapse(mesh, e, Pivot::Vertex(order[k]), &mut rec.ring_a).ok());
    let Some(plan) = plan else {
        return false;
    };
    let (u, v) = (plan.pivot(), plan.merged());
    let pos = if g.fixed(mesh, v) {
        mesh.position(v)
    } else {
        Placement::Midpoint.resolve(mesh, u, v)
    };
    do_edge_collapse(mesh, plan, Placement::At(pos), rec).is_ok()
}

/// [`try_diagonal`] under the label rules: the corner on the mesh boundary or
/// a label boundary survives in place; two such corners refuse.
fn try_diagonal_labelled(
    mesh: &mut Mesh,
    f: FaceId,
    tag: u8,
    rec: &mut OpRecord,
    g: &mut LabelGuard,
) -> bool {
    let Some(c) = mesh.quad_vertices(f) else {
        return false;
    };
    let (a, b) = if tag == 1 { (c[0], c[2]) } else { (c[1], c[3]) };
    if too_many_edges(mesh, a, b) {
        return false;
    }
    let (fa, fb) = (g.fixed(mesh, a), g.fixed(mesh, b));
    if fa && fb {
        if !(mesh.is_boundary_vertex(a) && mesh.is_boundary_vertex(b)) {
            g.refusals.diagonal_collapses += 1;
        }
        return false;
    }
    let (keep, other) = if fb { (b, a) } else { (a, b) };
    let pos = if fb || fa {
        mesh.position(keep)
    } else {
        Placement::Midpoint.resolve(mesh, keep, other)
    };
    crate::ops::diagonal_collapse(mesh, f, keep, Placement::At(pos), rec).is_ok()
}
