//! Low-level connectivity edits, element maps and compaction.
//!
//! # Unchecked edits (sealed)
//! The `raw_*` edits of [`UncheckedEdits`] change one array entry each and
//! do **not** keep the mesh valid on their own. They exist so that the
//! operator crate (quadmesh-ops) can implement local rewrites: an operator
//! checks its preconditions first, then performs a sequence of raw edits that
//! ends in a valid mesh, and its tests call [`Mesh::check_invariants`] after
//! every call.
//!
//! They are sealed: the trait exists only with the cargo feature
//! `unchecked-edits` and must be imported by name from the hidden module
//! `quadmesh_core::unchecked`. quadmesh-ops enables the feature; so do the
//! dev-dependencies of tests that must build broken meshes. Cargo unifies
//! features, so a crate built next to quadmesh-ops could import the trait
//! without naming the feature itself: quadmesh-ops' test `sealed_edits`
//! fails when any source file outside quadmesh-core and quadmesh-ops'
//! `src/` (tests and benches excepted) names `unchecked::`.

use std::ops::{Index, IndexMut};

use glam::DVec3;

#[cfg(feature = "unchecked-edits")]
use crate::ids::HalfedgeId;
use crate::ids::{EdgeId, FaceId, INVALID, VertexId};
use crate::mesh::{EditStamp, Mesh, StampCell};

/// Connectivity edits that may break the invariants (see the module docs):
/// only for operators that check first and end in a valid mesh, and for
/// tests that build broken meshes. Each edit moves the mesh's
/// [`EditStamp`] on.
#[cfg(feature = "unchecked-edits")]
pub trait UncheckedEdits {
    /// Set `next(h) = n` and `prev(n) = h`.
    fn raw_link(&mut self, h: HalfedgeId, n: HalfedgeId);
    /// Set the head vertex of `h`.
    fn raw_set_head(&mut self, h: HalfedgeId, v: VertexId);
    /// Set the face of `h` (`None` makes it a boundary half-edge).
    fn raw_set_face(&mut self, h: HalfedgeId, f: Option<FaceId>);
    /// Set the stored outgoing half-edge of `v`.
    fn raw_set_vertex_halfedge(&mut self, v: VertexId, h: Option<HalfedgeId>);
    /// Set the stored half-edge of `f`.
    fn raw_set_face_halfedge(&mut self, f: FaceId, h: HalfedgeId);
    /// Make the stored half-edge of `v` a boundary one if `v` has one (the
    /// invariant for boundary vertices). Call after edits around `v`.
    fn adjust_vertex_halfedge(&mut self, v: VertexId);
    /// Append a new vertex with no half-edge.
    fn raw_add_vertex(&mut self, p: DVec3) -> VertexId;
    /// Append a new edge whose two half-edges are unlinked (caller links them).
    fn raw_add_edge(&mut self) -> EdgeId;
    /// Append a new face with no half-edge yet (caller sets it).
    fn raw_add_face(&mut self) -> FaceId;
    /// Mark `v` deleted (it must no longer be referenced).
    fn raw_delete_vertex(&mut self, v: VertexId);
    /// Mark `e` and its half-edges deleted (they must no longer be referenced).
    fn raw_delete_edge(&mut self, e: EdgeId);
    /// Mark `f` deleted (no half-edge may still name it).
    fn raw_delete_face(&mut self, f: FaceId);
}

#[cfg(feature = "unchecked-edits")]
impl UncheckedEdits for Mesh {
    #[inline]
    fn raw_link(&mut self, h: HalfedgeId, n: HalfedgeId) {
        self.touch();
        self.he_next[h.index()] = n.0;
        self.he_prev[n.index()] = h.0;
    }
    #[inline]
    fn raw_set_head(&mut self, h: HalfedgeId, v: VertexId) {
        self.touch();
        self.he_vertex[h.index()] = v.0;
    }
    #[inline]
    fn raw_set_face(&mut self, h: HalfedgeId, f: Option<FaceId>) {
        self.touch();
        self.he_face[h.index()] = f.map_or(INVALID, |f| f.0);
    }
    #[inline]
    fn raw_set_vertex_halfedge(&mut self, v: VertexId, h: Option<HalfedgeId>) {
        self.touch();
        self.v_he[v.index()] = h.map_or(INVALID, |h| h.0);
    }
    #[inline]
    fn raw_set_face_halfedge(&mut self, f: FaceId, h: HalfedgeId) {
        self.touch();
        self.f_he[f.index()] = h.0;
    }
    fn adjust_vertex_halfedge(&mut self, v: VertexId) {
        self.touch();
        if let Some(h) = self.outgoing(v).find(|&h| self.is_boundary_halfedge(h)) {
            self.v_he[v.index()] = h.0;
        }
    }
    fn raw_add_vertex(&mut self, p: DVec3) -> VertexId {
        self.touch();
        self.positions.push(p);
        self.v_he.push(INVALID);
        self.v_deleted.push(false);
        self.live_vertices += 1;
        VertexId::new(self.positions.len() - 1)
    }
    fn raw_add_edge(&mut self) -> EdgeId {
        self.touch();
        for _ in 0..2 {
            self.he_next.push(INVALID);
            self.he_prev.push(INVALID);
            self.he_vertex.push(INVALID);
            self.he_face.push(INVALID);
        }
        self.e_deleted.push(false);
        self.live_edges += 1;
        EdgeId::new(self.e_deleted.len() - 1)
    }
    fn raw_add_face(&mut self) -> FaceId {
        self.touch();
        self.f_he.push(INVALID);
        self.f_deleted.push(false);
        self.live_faces += 1;
        FaceId::new(self.f_he.len() - 1)
    }
    fn raw_delete_vertex(&mut self, v: VertexId) {
        self.touch();
        if !self.v_deleted[v.index()] {
            self.v_deleted[v.index()] = true;
            self.v_he[v.index()] = INVALID;
            self.live_vertices -= 1;
        }
    }
    fn raw_delete_edge(&mut self, e: EdgeId) {
        self.touch();
        if !self.e_deleted[e.index()] {
            self.e_deleted[e.index()] = true;
            self.live_edges -= 1;
        }
    }
    fn raw_delete_face(&mut self, f: FaceId) {
        self.touch();
        if !self.f_deleted[f.index()] {
            self.f_deleted[f.index()] = true;
            self.live_faces -= 1;
        }
    }
}

impl Mesh {
    /// Remove deleted slots, keeping the relative order of live elements.
    /// Returns the old-to-new index maps so per-element data can follow.
    pub fn compact(&mut self) -> Remap {
        let vertex = order_map(&self.v_deleted);
        let edge = order_map(&self.e_deleted);
        let face = order_map(&self.f_deleted);
        if self.is_compact() {
            return Remap { vertex, edge, face };
        }
        // A pointer to a missing or deleted half-edge (only in a mesh that
        // breaks the invariants) becomes the sentinel instead of overflowing.
        let he_map = |h: u32| -> u32 {
            match edge.get((h >> 1) as usize) {
                Some(&e) if h != INVALID && e != INVALID => e * 2 + (h & 1),
                _ => INVALID,
            }
        };
        let nv = self.live_vertices;
        let ne = self.live_edges;
        let nf = self.live_faces;
        let mut positions = Vec::with_capacity(nv);
        let mut v_he = Vec::with_capacity(nv);
        for (i, &d) in self.v_deleted.iter().enumerate() {
            if !d {
                positions.push(self.positions[i]);
                v_he.push(he_map(self.v_he[i]));
            }
        }
        let mut he_next = Vec::with_capacity(2 * ne);
        let mut he_prev = Vec::with_capacity(2 * ne);
        let mut he_vertex = Vec::with_capacity(2 * ne);
        let mut he_face = Vec::with_capacity(2 * ne);
        for (e, &d) in self.e_deleted.iter().enumerate() {
            if d {
                continue;
            }
            for h in [2 * e, 2 * e + 1] {
                he_next.push(he_map(self.he_next[h]));
                he_prev.push(he_map(self.he_prev[h]));
                he_vertex.push(
                    vertex
                        .get(self.he_vertex[h] as usize)
                        .copied()
                        .unwrap_or(INVALID),
                );
                let f = self.he_face[h];
                he_face.push(face.get(f as usize).copied().unwrap_or(INVALID));
            }
        }
        let mut f_he = Vec::with_capacity(nf);
        for (i, &d) in self.f_deleted.iter().enumerate() {
            if !d {
                f_he.push(he_map(self.f_he[i]));
            }
        }
        *self =
            Mesh::from_compact_arrays(positions, v_he, he_next, he_prev, he_vertex, he_face, f_he);
        Remap { vertex, edge, face }
    }

    /// A mesh from fully linked compact arrays (no deleted slots): the one
    /// place that sets the deleted flags and live counts of a new mesh.
    pub(crate) fn from_compact_arrays(
        positions: Vec<DVec3>,
        v_he: Vec<u32>,
        he_next: Vec<u32>,
        he_prev: Vec<u32>,
        he_vertex: Vec<u32>,
        he_face: Vec<u32>,
        f_he: Vec<u32>,
    ) -> Mesh {
        let (nv, ne, nf) = (positions.len(), he_next.len() / 2, f_he.len());
        Mesh {
            positions,
            v_he,
            he_next,
            he_prev,
            he_vertex,
            he_face,
            f_he,
            v_deleted: vec![false; nv],
            e_deleted: vec![false; ne],
            f_deleted: vec![false; nf],
            live_vertices: nv,
            live_edges: ne,
            live_faces: nf,
            stamp: StampCell(EditStamp::fresh()),
        }
    }
}

fn order_map(deleted: &[bool]) -> Vec<u32> {
    let mut next = 0u32;
    deleted
        .iter()
        .map(|&d| {
            if d {
                INVALID
            } else {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// Old-to-new index maps returned by [`Mesh::compact`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Remap {
    vertex: Vec<u32>,
    edge: Vec<u32>,
    face: Vec<u32>,
}

impl Remap {
    /// New id of an old vertex (`None` if it was deleted).
    pub fn vertex(&self, old: VertexId) -> Option<VertexId> {
        VertexId::from_raw(self.vertex[old.index()])
    }
    /// New id of an old edge (`None` if it was deleted).
    pub fn edge(&self, old: EdgeId) -> Option<EdgeId> {
        EdgeId::from_raw(self.edge[old.index()])
    }
    /// New id of an old face (`None` if it was deleted).
    pub fn face(&self, old: FaceId) -> Option<FaceId> {
        FaceId::from_raw(self.face[old.index()])
    }
    /// New edge index for each old edge slot (`u32::MAX` for deleted).
    pub fn edge_indices(&self) -> &[u32] {
        &self.edge
    }
    /// New vertex index for each old vertex slot (`u32::MAX` for deleted).
    pub fn vertex_indices(&self) -> &[u32] {
        &self.vertex
    }
    /// New face index for each old face slot (`u32::MAX` for deleted).
    pub fn face_indices(&self) -> &[u32] {
        &self.face
    }
}

macro_rules! element_map {
    ($(#[$doc:meta])* $name:ident, $id:ident, $remap:ident, $cap:ident) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq, Default)]
        pub struct $name<T>(Vec<T>);

        impl<T: Clone> $name<T> {
            /// A map with `value` for every slot of `mesh`.
            pub fn new(mesh: &Mesh, value: T) -> Self {
                $name(vec![value; mesh.$cap()])
            }
            /// Follow a compaction: keep live entries in their new order.
            ///
            /// # Panics
            /// If the map has fewer slots than the mesh had before compacting
            /// (call [`resize`](Self::resize) after adding elements).
            pub fn remap(&mut self, remap: &Remap) {
                let map = &remap.$remap;
                let mut out = Vec::with_capacity(map.len());
                for (i, &m) in map.iter().enumerate() {
                    if m != INVALID {
                        out.push(self.0[i].clone());
                    }
                }
                self.0 = out;
            }
        }

        impl<T> $name<T> {
            /// Wrap a vector indexed by element index.
            pub fn from_vec(values: Vec<T>) -> Self {
                $name(values)
            }
            /// The values, indexed by element index.
            pub fn as_slice(&self) -> &[T] {
                &self.0
            }
            /// The values, mutably.
            pub fn as_mut_slice(&mut self) -> &mut [T] {
                &mut self.0
            }
            /// Unwrap into the vector.
            pub fn into_vec(self) -> Vec<T> {
                self.0
            }
            /// Number of slots.
            pub fn len(&self) -> usize {
                self.0.len()
            }
            /// No slots?
            pub fn is_empty(&self) -> bool {
                self.0.is_empty()
            }
            /// Grow to `n` slots with `value` (after elements were added).
            pub fn resize(&mut self, n: usize, value: T)
            where
                T: Clone,
            {
                self.0.resize(n, value);
            }
        }

        impl<T> Index<$id> for $name<T> {
            type Output = T;
            fn index(&self, id: $id) -> &T {
                &self.0[id.index()]
            }
        }

        impl<T> IndexMut<$id> for $name<T> {
            fn index_mut(&mut self, id: $id) -> &mut T {
                &mut self.0[id.index()]
            }
        }
    };
}

element_map!(
    /// Per-vertex data indexed by [`VertexId`].
    VertexMap, VertexId, vertex, vertex_capacity
);
element_map!(
    /// Per-edge data indexed by [`EdgeId`].
    EdgeMap, EdgeId, edge, edge_capacity
);
element_map!(
    /// Per-face data indexed by [`FaceId`].
    FaceMap, FaceId, face, face_capacity
);
