//! The half-edge mesh: storage, queries and low-level connectivity edits.

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;

use crate::ids::{EdgeId, FaceId, HalfedgeId, INVALID, VertexId};

/// A polygon mesh in half-edge form (usually pure quad; see the crate docs for
/// the invariants).
///
/// Storage is a set of plain arrays indexed by the typed ids. Twins are
/// implicit (`h ^ 1`), edges are half-edge pairs (`h >> 1`). Boundary
/// half-edges have no face and are linked into boundary loops by `next`.
/// Elements removed by operators are marked deleted and keep their slot until
/// [`Mesh::compact`], so ids stay stable during a sequence of edits.
///
/// Every mesh carries an [`EditStamp`] (see [`Mesh::edit_stamp`]): it is not
/// part of the mesh's value (`==` ignores it; a clone gets a stamp of its own).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub(crate) positions: Vec<DVec3>,
    /// One outgoing half-edge per vertex; a boundary one for boundary vertices.
    pub(crate) v_he: Vec<u32>,
    pub(crate) he_next: Vec<u32>,
    pub(crate) he_prev: Vec<u32>,
    /// Head (target) vertex of each half-edge.
    pub(crate) he_vertex: Vec<u32>,
    /// Face on the left of each half-edge; `INVALID` on the boundary.
    pub(crate) he_face: Vec<u32>,
    /// One half-edge per face.
    pub(crate) f_he: Vec<u32>,
    pub(crate) v_deleted: Vec<bool>,
    pub(crate) e_deleted: Vec<bool>,
    pub(crate) f_deleted: Vec<bool>,
    pub(crate) live_vertices: usize,
    pub(crate) live_edges: usize,
    pub(crate) live_faces: usize,
    /// Which mesh this is and how many edits it has seen.
    pub(crate) stamp: StampCell,
}

/// Identifies a mesh and the state it is in: two stamps are equal only if
/// they were read from the same mesh value (not a clone of it) with no edit
/// in between.
///
/// Every method that takes `&mut Mesh` (the connectivity edits, [`Mesh::compact`],
/// [`Mesh::set_position`], [`Mesh::positions_mut`]) moves the stamp on; a
/// clone, a compaction and a newly built mesh get a fresh mesh number from a
/// process-wide counter. Operators record the stamp in the plan their check
/// returns and refuse a plan whose stamp is not the mesh's current one
/// (quadmesh-ops' `OpError::StalePlan`). Stamps are never part of any result.
#[derive(Copy, Clone, PartialEq, Eq, Hash)]
pub struct EditStamp {
    mesh: u64,
    edits: u64,
}

/// The next mesh number (0 is never handed out).
static NEXT_MESH: AtomicU64 = AtomicU64::new(1);

impl EditStamp {
    /// The stamp of a mesh value that did not exist before.
    pub(crate) fn fresh() -> Self {
        EditStamp {
            mesh: NEXT_MESH.fetch_add(1, Ordering::Relaxed),
            edits: 0,
        }
    }
}

impl fmt::Debug for EditStamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "mesh #{} after {} edits", self.mesh, self.edits)
    }
}

impl fmt::Display for EditStamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// A mesh's stamp as a field: not part of the mesh's value, so `==` on
/// meshes ignores it and a clone draws a fresh one.
#[derive(Debug)]
pub(crate) struct StampCell(pub(crate) EditStamp);

impl Clone for StampCell {
    fn clone(&self) -> Self {
        StampCell(EditStamp::fresh())
    }
}

impl PartialEq for StampCell {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Mesh {
    // ----- edit stamp ---------------------------------------------------

    /// The mesh's current [`EditStamp`]: it changes with every edit, so a
    /// stamp read before a sequence of edits equals the current one only if
    /// nothing was changed in between.
    #[inline]
    pub fn edit_stamp(&self) -> EditStamp {
        self.stamp.0
    }

    /// Count one edit (every `&mut self` method calls this).
    #[inline]
    pub(crate) fn touch(&mut self) {
        self.stamp.0.edits = self.stamp.0.edits.wrapping_add(1);
    }

    // ----- counts -------------------------------------------------------

    /// Number of live vertices.
    pub fn num_vertices(&self) -> usize {
        self.live_vertices
    }
    /// Number of live edges.
    pub fn num_edges(&self) -> usize {
        self.live_edges
    }
    /// Number of live faces.
    pub fn num_faces(&self) -> usize {
        self.live_faces
    }
    /// Number of live half-edges (twice the edges).
    pub fn num_halfedges(&self) -> usize {
        2 * self.live_edges
    }
    /// Number of vertex slots, live or deleted (ids are `< vertex_capacity`).
    pub fn vertex_capacity(&self) -> usize {
        self.positions.len()
    }
    /// Number of edge slots, live or deleted.
    pub fn edge_capacity(&self) -> usize {
        self.e_deleted.len()
    }
    /// Number of half-edge slots, live or deleted.
    pub fn halfedge_capacity(&self) -> usize {
        self.he_next.len()
    }
    /// Number of face slots, live or deleted.
    pub fn face_capacity(&self) -> usize {
        self.f_he.len()
    }
    /// True when no element is marked deleted (ids are then `0..num_*`).
    pub fn is_compact(&self) -> bool {
        self.live_vertices == self.positions.len()
            && self.live_edges == self.e_deleted.len()
            && self.live_faces == self.f_he.len()
    }

    // ----- id lookup and iteration -------------------------------------

    /// The vertex with array index `i`, if it exists and is live.
    pub fn vertex(&self, i: usize) -> Option<VertexId> {
        (i < self.positions.len() && !self.v_deleted[i]).then(|| VertexId::new(i))
    }
    /// The edge with array index `i`, if it exists and is live.
    pub fn edge(&self, i: usize) -> Option<EdgeId> {
        (i < self.e_deleted.len() && !self.e_deleted[i]).then(|| EdgeId::new(i))
    }
    /// The half-edge with array index `i`, if it exists and is live.
    pub fn halfedge(&self, i: usize) -> Option<HalfedgeId> {
        (i < self.he_next.len() && !self.e_deleted[i >> 1]).then(|| HalfedgeId::new(i))
    }
    /// The face with array index `i`, if it exists and is live.
    pub fn face(&self, i: usize) -> Option<FaceId> {
        (i < self.f_he.len() && !self.f_deleted[i]).then(|| FaceId::new(i))
    }

    /// Live vertices in index order.
    pub fn vertices(&self) -> impl Iterator<Item = VertexId> + '_ {
        (0..self.positions.len())
            .filter(|&i| !self.v_deleted[i])
            .map(VertexId::new)
    }
    /// Live edges in index order (the stable edge order used by features).
    pub fn edges(&self) -> impl Iterator<Item = EdgeId> + '_ {
        (0..self.e_deleted.len())
            .filter(|&i| !self.e_deleted[i])
            .map(EdgeId::new)
    }
    /// Live half-edges in index order.
    pub fn halfedges(&self) -> impl Iterator<Item = HalfedgeId> + '_ {
        (0..self.he_next.len())
            .filter(|&i| !self.e_deleted[i >> 1])
            .map(HalfedgeId::new)
    }
    /// Live faces in index order.
    pub fn faces(&self) -> impl Iterator<Item = FaceId> + '_ {
        (0..self.f_he.len())
            .filter(|&i| !self.f_deleted[i])
            .map(FaceId::new)
    }

    /// Is this vertex marked deleted?
    pub fn is_vertex_deleted(&self, v: VertexId) -> bool {
        self.v_deleted[v.index()]
    }
    /// Is this edge marked deleted?
    pub fn is_edge_deleted(&self, e: EdgeId) -> bool {
        self.e_deleted[e.index()]
    }
    /// Is this face marked deleted?
    pub fn is_face_deleted(&self, f: FaceId) -> bool {
        self.f_deleted[f.index()]
    }

    // ----- half-edge navigation ---------------------------------------

    /// Next half-edge around the same face (or boundary loop).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_next[h.index()])
    }
    /// Previous half-edge around the same face (or boundary loop).
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_prev[h.index()])
    }
    /// Head (target) vertex of `h`.
    #[inline]
    pub fn head(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_vertex[h.index()])
    }
    /// Tail (source) vertex of `h`.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_vertex[h.twin().index()])
    }
    /// Face on the left of `h`; `None` for a boundary half-edge.
    #[inline]
    pub fn face_of(&self, h: HalfedgeId) -> Option<FaceId> {
        FaceId::from_raw(self.he_face[h.index()])
    }
    /// One outgoing half-edge of `v` (a boundary one if `v` is on the
    /// boundary); `None` for an isolated vertex.
    #[inline]
    pub fn vertex_halfedge(&self, v: VertexId) -> Option<HalfedgeId> {
        HalfedgeId::from_raw(self.v_he[v.index()])
    }
    /// One half-edge of face `f`.
    #[inline]
    pub fn face_halfedge(&self, f: FaceId) -> HalfedgeId {
        HalfedgeId(self.f_he[f.index()])
    }
    /// Next outgoing half-edge of the same tail vertex, counter-clockwise
    /// (`twin(prev(h))`).
    #[inline]
    pub fn ccw_rotated(&self, h: HalfedgeId) -> HalfedgeId {
        self.prev(h).twin()
    }
    /// Next outgoing half-edge of the same tail vertex, clockwise
    /// (`next(twin(h))`).
    #[inline]
    pub fn cw_rotated(&self, h: HalfedgeId) -> HalfedgeId {
        self.next(h.twin())
    }

    // ----- geometry -------------------------------------------------------

    /// Position of `v`.
    #[inline]
    pub fn position(&self, v: VertexId) -> DVec3 {
        self.positions[v.index()]
    }
    /// All position slots (deleted vertices included), indexed by vertex id.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }
    /// Move vertex `v`. Geometry edits never break connectivity invariants;
    /// a non-finite position is refused.
    pub fn set_position(&mut self, v: VertexId, p: DVec3) -> Result<(), crate::MeshError> {
        if !p.is_finite() {
            return Err(crate::MeshError::Topology {
                at: crate::Source::default(),
                kind: crate::TopologyError::NonFiniteCoordinate { vertex: v.index() },
            });
        }
        self.touch();
        self.positions[v.index()] = p;
        Ok(())
    }
    /// Mutable access to every position at once (for augmentation). The
    /// caller must keep every live position finite.
    pub fn positions_mut(&mut self) -> &mut [DVec3] {
        self.touch();
        &mut self.positions
    }

    // ----- element queries --------------------------------------------------

    /// Is `h` a boundary half-edge (no face on its left)?
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        self.he_face[h.index()] == INVALID
    }
    /// Is `e` a boundary edge (one of its half-edges has no face)?
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.is_boundary_halfedge(e.halfedge(0)) || self.is_boundary_halfedge(e.halfedge(1))
    }
    /// Is `v` on the boundary (or isolated)?
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        match self.vertex_halfedge(v) {
            None => true,
            Some(h) => self.is_boundary_halfedge(h),
        }
    }
    /// The two endpoints of `e` (tail and head of its primary half-edge).
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = e.halfedge(0);
        [self.tail(h), self.head(h)]
    }
    /// The faces on the two sides of `e` (primary side first).
    pub fn edge_faces(&self, e: EdgeId) -> [Option<FaceId>; 2] {
        [self.face_of(e.halfedge(0)), self.face_of(e.halfedge(1))]
    }
    /// The primary half-edge of `e` that has a face: side 0 unless side 0 is
    /// on the boundary. This is "the half-edge of e in its first face" of the
    /// feature definitions.
    pub fn edge_face_halfedge(&self, e: EdgeId) -> HalfedgeId {
        let h = e.halfedge(0);
        if self.is_boundary_halfedge(h) {
            h.twin()
        } else {
            h
        }
    }
    /// Number of edges at `v`.
    pub fn valence(&self, v: VertexId) -> usize {
        self.outgoing(v).count()
    }
    /// Number of corners of face `f`.
    pub fn face_arity(&self, f: FaceId) -> usize {
        self.face_halfedges(f).count()
    }
    /// The half-edge from `a` to `b`, if they are joined by an edge.
    pub fn find_halfedge(&self, a: VertexId, b: VertexId) -> Option<HalfedgeId> {
        self.outgoing(a).find(|&h| self.head(h) == b)
    }

    // ----- circulators -------------------------------------------------------

    /// Outgoing half-edges of `v`, counter-clockwise, starting at
    /// [`Mesh::vertex_halfedge`] (so a boundary vertex starts at its boundary
    /// half-edge).
    pub fn outgoing(&self, v: VertexId) -> Outgoing<'_> {
        let start = self.v_he[v.index()];
        Outgoing {
            mesh: self,
            start,
            current: start,
            guard: self.he_next.len() + 1,
        }
    }
    /// The one-ring: neighbouring vertices of `v`, counter-clockwise.
    pub fn vertex_ring(&self, v: VertexId) -> impl Iterator<Item = VertexId> + '_ {
        self.outgoing(v).map(move |h| self.head(h))
    }
    /// The faces around `v`, counter-clockwise (boundary gaps skipped).
    pub fn vertex_faces(&self, v: VertexId) -> impl Iterator<Item = FaceId> + '_ {
        self.outgoing(v).filter_map(move |h| self.face_of(h))
    }
    /// The half-edges of face `f` in order, starting at its stored half-edge.
    pub fn face_halfedges(&self, f: FaceId) -> Loop<'_> {
        self.halfedge_loop(self.face_halfedge(f))
    }
    /// The half-edges of the loop (face or boundary loop) through `h`.
    pub fn halfedge_loop(&self, h: HalfedgeId) -> Loop<'_> {
        Loop {
            mesh: self,
            start: h.0,
            current: h.0,
            guard: self.he_next.len() + 1,
        }
    }
    /// The corners of face `f` in order: the tail of each of its half-edges.
    pub fn face_vertices(&self, f: FaceId) -> impl Iterator<Item = VertexId> + '_ {
        self.face_halfedges(f).map(move |h| self.tail(h))
    }
    /// The corners of a quad face as an array (`None` if `f` is not a quad).
    pub fn quad_vertices(&self, f: FaceId) -> Option<[VertexId; 4]> {
        let h0 = self.face_halfedge(f);
        let h1 = self.next(h0);
        let h2 = self.next(h1);
        let h3 = self.next(h2);
        (self.next(h3) == h0).then(|| [self.tail(h0), self.tail(h1), self.tail(h2), self.tail(h3)])
    }

    // ----- global queries ----------------------------------------------------

    /// Number of boundary edges.
    pub fn num_boundary_edges(&self) -> usize {
        self.edges().filter(|&e| self.is_boundary_edge(e)).count()
    }
    /// Number of boundary loops.
    pub fn num_boundary_loops(&self) -> usize {
        let mut seen = vec![false; self.he_next.len()];
        let mut loops = 0;
        for h in self.halfedges() {
            if self.is_boundary_halfedge(h) && !seen[h.index()] {
                loops += 1;
                for g in self.halfedge_loop(h) {
                    seen[g.index()] = true;
                }
            }
        }
        loops
    }
    /// Euler characteristic V - E + F.
    pub fn euler_characteristic(&self) -> i64 {
        self.live_vertices as i64 - self.live_edges as i64 + self.live_faces as i64
    }
    /// Connected components: a component index per vertex slot (`u32::MAX`
    /// for deleted or isolated vertices) and the number of components.
    pub fn components(&self) -> (Vec<u32>, usize) {
        let mut comp = vec![INVALID; self.positions.len()];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for v in self.vertices() {
            if comp[v.index()] != INVALID || self.v_he[v.index()] == INVALID {
                continue;
            }
            comp[v.index()] = count;
            stack.push(v);
            while let Some(u) = stack.pop() {
                for w in self.vertex_ring(u) {
                    if comp[w.index()] == INVALID {
                        comp[w.index()] = count;
                        stack.push(w);
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }
    /// Number of connected components.
    pub fn num_components(&self) -> usize {
        self.components().1
    }
    /// Total genus, summed over components: for each component
    /// `g = (2 - chi - b) / 2` with `b` its boundary loops.
    pub fn genus(&self) -> i64 {
        let (comp, n) = self.components();
        let mut chi = vec![0i64; n];
        let mut loops = vec![0i64; n];
        for v in self.vertices() {
            if comp[v.index()] != INVALID {
                chi[comp[v.index()] as usize] += 1;
            }
        }
        for e in self.edges() {
            let [a, _] = self.edge_vertices(e);
            chi[comp[a.index()] as usize] -= 1;
        }
        for f in self.faces() {
            let v = self.tail(self.face_halfedge(f));
            chi[comp[v.index()] as usize] += 1;
        }
        let mut seen = vec![false; self.he_next.len()];
        for h in self.halfedges() {
            if self.is_boundary_halfedge(h) && !seen[h.index()] {
                loops[comp[self.head(h).index()] as usize] += 1;
                for g in self.halfedge_loop(h) {
                    seen[g.index()] = true;
                }
            }
        }
        (0..n).map(|c| (2 - chi[c] - loops[c]) / 2).sum()
    }
    /// Axis-aligned bounding box of the live vertices (`None` if empty).
    pub fn bounding_box(&self) -> Option<(DVec3, DVec3)> {
        let mut it = self.vertices().map(|v| self.position(v));
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
    /// Is every live face a quad?
    pub fn is_pure_quad(&self) -> bool {
        self.faces().all(|f| self.quad_vertices(f).is_some())
    }

    /// Corner lists of every live face (vertex indices), in face order.
    pub fn face_corner_lists(&self) -> Vec<Vec<u32>> {
        self.faces()
            .map(|f| self.face_vertices(f).map(|v| v.0).collect())
            .collect()
    }
}

/// Circulator over the outgoing half-edges of a vertex. See [`Mesh::outgoing`].
pub struct Outgoing<'a> {
    mesh: &'a Mesh,
    start: u32,
    current: u32,
    guard: usize,
}

impl Iterator for Outgoing<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        if self.current == INVALID || self.guard == 0 {
            return None;
        }
        self.guard -= 1;
        let h = HalfedgeId(self.current);
        // counter-clockwise: twin(prev(h))
        let n = self.mesh.he_prev[h.index()] ^ 1;
        self.current = if n == self.start { INVALID } else { n };
        Some(h)
    }
}

/// Iterator over a loop of half-edges linked by `next`. See [`Mesh::halfedge_loop`].
pub struct Loop<'a> {
    mesh: &'a Mesh,
    start: u32,
    current: u32,
    guard: usize,
}

impl Iterator for Loop<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        if self.current == INVALID || self.guard == 0 {
            return None;
        }
        self.guard -= 1;
        let h = HalfedgeId(self.current);
        let n = self.mesh.he_next[h.index()];
        self.current = if n == self.start { INVALID } else { n };
        Some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_quads() -> Mesh {
        let p = [[0., 0.], [1., 0.], [2., 0.], [0., 1.], [1., 1.], [2., 1.]]
            .map(|[x, y]| DVec3::new(x, y, 0.0));
        Mesh::from_quads(&p, &[[0, 1, 4, 3], [1, 2, 5, 4]]).expect("valid strip")
    }

    #[test]
    fn every_edit_moves_the_stamp_and_reads_do_not() {
        let mut m = two_quads();
        let s0 = m.edit_stamp();
        let _ = (m.num_edges(), m.positions(), m.check_invariants());
        assert_eq!(m.edit_stamp(), s0, "reads leave the stamp");
        let v = m.vertex(4).expect("vertex");
        let p = m.position(v);
        m.set_position(v, p).expect("finite");
        let s1 = m.edit_stamp();
        assert_ne!(s1, s0, "an edit moves it, even one that keeps the value");
        assert!(m.set_position(v, DVec3::NAN).is_err());
        assert_eq!(m.edit_stamp(), s1, "a refused edit leaves it");
        m.positions_mut();
        assert_ne!(m.edit_stamp(), s1);
    }

    #[test]
    fn a_clone_is_equal_with_a_stamp_of_its_own() {
        let m = two_quads();
        let c = m.clone();
        assert_eq!(c, m, "the stamp is not part of the value");
        assert_ne!(c.edit_stamp(), m.edit_stamp());
        assert_ne!(two_quads().edit_stamp(), two_quads().edit_stamp());
        let mut c2 = m.clone();
        let s = c2.edit_stamp();
        c2.compact(); // already compact: nothing changes, the stamp stays
        assert_eq!(c2.edit_stamp(), s);
    }
}
