//! What an operator did: the [`OpRecord`].
//!
//! Every operator of this crate writes into a caller-owned [`OpRecord`]. The
//! record is cleared at the start of each call and keeps its buffers, so once
//! it has grown to the largest neighbourhood seen, no call allocates.
//!
//! No operator ever appends a new slot: "created" elements always re-use the
//! slot of an element that was re-shaped, and are listed as *re-used*. So the
//! provenance of an edge that exists afterwards is always
//! `{itself} ∪ {edges merged into it}` (see [`OpRecord::provenance`]); every
//! edge of before is either alive afterwards (standing for itself, possibly
//! with new endpoints) or merged into exactly one survivor.

use quadmesh_core::{EdgeId, FaceId, HalfedgeId, VertexId};

/// Which operator produced a record.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum OpKind {
    /// [`edge_rotate`](crate::edge_rotate).
    EdgeRotate,
    /// [`vertex_rotate`](crate::vertex_rotate).
    VertexRotate,
    /// [`diagonal_collapse`](crate::diagonal_collapse).
    DiagonalCollapse,
    /// [`edge_collapse`](crate::edge_collapse): a vertex rotation then a diagonal collapse.
    EdgeCollapse,
    /// [`doublet_remove`](crate::doublet_remove).
    DoubletRemove,
}

impl OpKind {
    /// The promised change of (vertices, edges, faces).
    pub fn delta(self) -> (i64, i64, i64) {
        match self {
            OpKind::EdgeRotate | OpKind::VertexRotate => (0, 0, 0),
            OpKind::DiagonalCollapse | OpKind::EdgeCollapse | OpKind::DoubletRemove => (-1, -2, -1),
        }
    }
}

/// The report of one operator call (re-usable buffers; see the module docs).
#[derive(Clone, Debug, Default)]
pub struct OpRecord {
    pub(crate) kind: Option<OpKind>,
    pub(crate) removed_vertices: Vec<VertexId>,
    pub(crate) removed_edges: Vec<EdgeId>,
    pub(crate) removed_faces: Vec<FaceId>,
    pub(crate) reused_edges: Vec<EdgeId>,
    pub(crate) reused_faces: Vec<FaceId>,
    pub(crate) merges: Vec<(EdgeId, EdgeId)>,
    pub(crate) touched: Vec<VertexId>,
    pub(crate) kept_vertex: Option<VertexId>,
    // working memory of the checks and mutations (not part of the report,
    // and never a channel between a check and its mutation: the plan is)
    pub(crate) ring_a: Vec<HalfedgeId>,
    pub(crate) ring_b: Vec<VertexId>,
}

impl OpRecord {
    /// An empty record.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forget the last report, keeping the buffers.
    pub(crate) fn begin(&mut self) {
        self.kind = None;
        self.removed_vertices.clear();
        self.removed_edges.clear();
        self.removed_faces.clear();
        self.reused_edges.clear();
        self.reused_faces.clear();
        self.merges.clear();
        self.touched.clear();
        self.kept_vertex = None;
    }

    /// The operator that succeeded last (`None` after a refusal).
    pub fn kind(&self) -> Option<OpKind> {
        self.kind
    }
    /// Vertices removed.
    pub fn removed_vertices(&self) -> &[VertexId] {
        &self.removed_vertices
    }
    /// Edges removed (each is also the first member of one entry of [`OpRecord::merges`]).
    pub fn removed_edges(&self) -> &[EdgeId] {
        &self.removed_edges
    }
    /// Faces removed.
    pub fn removed_faces(&self) -> &[FaceId] {
        &self.removed_faces
    }
    /// Edges whose slot was re-used with new endpoints (rotations). They
    /// stand for the edge of before in the same slot.
    pub fn reused_edges(&self) -> &[EdgeId] {
        &self.reused_edges
    }
    /// Faces whose slot was re-used with new corners.
    pub fn reused_faces(&self) -> &[FaceId] {
        &self.reused_faces
    }
    /// Elements created in new slots: always none (operators re-use slots).
    pub fn created_edges(&self) -> &[EdgeId] {
        &[]
    }
    /// `(removed, survivor)`: the removed edge's features go into the survivor.
    pub fn merges(&self) -> &[(EdgeId, EdgeId)] {
        &self.merges
    }
    /// Vertices whose neighbourhood (valence, incident faces) changed.
    pub fn touched_vertices(&self) -> &[VertexId] {
        &self.touched
    }
    /// For collapses: the surviving merged vertex.
    pub fn kept_vertex(&self) -> Option<VertexId> {
        self.kept_vertex
    }
    /// The survivor an edge of before stands in afterwards: itself unless it
    /// was merged away.
    pub fn merged_into(&self, old: EdgeId) -> EdgeId {
        self.merges
            .iter()
            .find(|&&(r, _)| r == old)
            .map_or(old, |&(_, s)| s)
    }
    /// The edges of before that the live edge `e` stands for: `e` itself,
    /// then every edge merged into it.
    pub fn provenance(&self, e: EdgeId) -> impl Iterator<Item = EdgeId> + '_ {
        std::iter::once(e).chain(
            self.merges
                .iter()
                .filter(move |&&(_, s)| s == e)
                .map(|&(r, _)| r),
        )
    }
}
