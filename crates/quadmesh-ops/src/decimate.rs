//! Quadric-error-metric triangle decimation (Garland and Heckbert,
//! "Surface Simplification Using Quadric Error Metrics", SIGGRAPH 1997),
//! written from the paper's description.
//!
//! Every vertex carries a quadric: the sum over its faces of the squared
//! distance to the face's plane, weighted by the face's area, plus (at a
//! boundary) a plane through each boundary edge perpendicular to its face,
//! weighted by [`BOUNDARY_WEIGHT`] times the edge's squared length. Edge
//! collapses run in order of least cost `v^T (Q_a + Q_b) v` from a binary heap
//! whose entries carry both endpoints' stamps: an entry whose endpoint died or
//! changed since it was pushed is skipped when popped (lazy invalidation).
//!
//! Where the merged vertex goes:
//! - both endpoints interior: the minimiser of the summed quadric (the 3x3
//!   system), unless the system is ill-conditioned or its solution lies more
//!   than [`MAX_SHIFT`] edge lengths from the edge's midpoint; then the best
//!   of the two endpoints and the midpoint;
//! - one endpoint on the boundary: that endpoint's position (a boundary
//!   vertex never moves off the boundary);
//! - both on the boundary (only along a boundary edge): the best of the two
//!   endpoints and the midpoint, all on the boundary polyline.
//!
//! A collapse is refused, and nothing is edited, when it would break the
//! mesh:
//! - the link condition: the endpoints' one-rings share exactly the edge's
//!   opposite vertices (2 inside, 1 at the boundary), where a boundary vertex
//!   also counts a virtual vertex joined to the whole boundary, and no edge
//!   of the shared link exists outside the edge's own faces (this refuses the
//!   tetrahedron's edges, an isolated triangle's edges, and an interior edge
//!   that joins two boundary vertices). On a manifold this keeps the mesh
//!   manifold and keeps genus, components and boundary loops;
//! - a face around the collapsed vertices whose normal turns by more than
//!   90 degrees ([`MIN_NORMAL_COS`]) or that becomes near-degenerate (its
//!   shape quality falls below [`MIN_QUALITY`] and below its quality before).
//!
//! A refused entry is kept aside; when the heap runs dry the entries kept
//! aside that are still current are pushed again (a "pass"), as long as the
//! last pass collapsed something. So decimation stops at the target, or when
//! no edge of the mesh passes the checks: [`DecimateReport::reached`] says
//! which, and [`Decimator::admissible_collapses`] counts (by a fresh scan)
//! the collapses still allowed.
//!
//! [`Decimator`] keeps its state between targets: decimating to 600 faces,
//! taking the mesh, then going on to 300 gives exactly the mesh that
//! decimating straight to 300 gives.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::{DMat3, DVec3};
use quadmesh_core::{FaceId, Mesh, MeshError, VertexId, Violation};

/// Weight of a boundary edge's constraint plane, relative to its squared
/// length.
pub const BOUNDARY_WEIGHT: f64 = 100.0;

/// The quadric's minimiser is used only within this many edge lengths of the
/// collapsed edge's midpoint (further, the system is nearly singular in some
/// direction and the solution is noise).
pub const MAX_SHIFT: f64 = 2.0;

/// A collapse is refused when a surviving face's unit normal would have a
/// smaller cosine than this with its normal before (a flip or near-flip).
pub const MIN_NORMAL_COS: f64 = 0.0;

/// A collapse is refused when a surviving face's shape quality
/// `4 sqrt(3) area / (sum of squared edge lengths)` (1 for an equilateral
/// triangle) would fall below this and below its quality before. It only
/// stops near-zero-area faces: at 0.02 the check refused the collapses that
/// clear the sliver triangles of psb-tri's grooved shafts (Bearing 348), and
/// the decimation ate one side of the shaft instead (17% of its volume left
/// at 166 triangles, 99.5% at this value).
pub const MIN_QUALITY: f64 = 0.001;

/// Relative determinant below which the quadric's 3x3 system counts as
/// ill-conditioned (`|det A| <= EPS * |A|_F^3`).
const SINGULAR_EPS: f64 = 1e-10;

/// Why decimation failed. The input is never modified.
#[derive(Debug, thiserror::Error)]
pub enum DecimateError {
    /// The input breaks a connectivity invariant.
    #[error("input mesh is invalid: {0}")]
    InvalidInput(#[source] Violation),
    /// The input has no faces.
    #[error("input mesh has no faces")]
    Empty,
    /// A face of the input is not a triangle.
    #[error("face {face} has {arity} corners, not 3")]
    NotTriangle {
        /// The face.
        face: FaceId,
        /// Its number of corners.
        arity: usize,
    },
    /// Building the output failed (a bug: the collapses keep it valid).
    #[error("building the decimated mesh failed: {0}")]
    Build(#[source] MeshError),
    /// The output broke an invariant (a bug).
    #[error("decimated mesh is invalid: {0}")]
    InvalidOutput(#[source] Violation),
    /// The output's topology differs from the input's (a bug).
    #[error("{what} changed from {input} to {output}")]
    TopologyChanged {
        /// Genus, components or boundary loops.
        what: &'static str,
        /// The input's.
        input: i64,
        /// The output's.
        output: i64,
    },
}

/// A cache of [`Decimator`] that disagrees with its recomputation (a bug;
/// see [`Decimator::check_caches`]). Vertices and faces are indices of the
/// decimator's own arrays (the input's live elements in index order).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CacheMismatch {
    /// A live face has a dead corner.
    #[error("face {face} has the dead corner {vertex}")]
    DeadCorner {
        /// The face.
        face: usize,
        /// The corner.
        vertex: usize,
    },
    /// The live face count is off.
    #[error("{stored} live faces stored, {actual} counted")]
    FaceCount {
        /// Stored.
        stored: usize,
        /// Counted.
        actual: usize,
    },
    /// The faces stored at a vertex are not the live faces around it.
    #[error("vertex {vertex}: stored faces differ from the faces holding it")]
    VertexFaces {
        /// The vertex.
        vertex: usize,
    },
    /// A boundary flag is off.
    #[error("vertex {vertex}: boundary flag differs from its edges")]
    Boundary {
        /// The vertex.
        vertex: usize,
    },
    /// A current heap entry differs from its recomputation.
    #[error("heap entry {gone} -> {keep} differs from its recomputation")]
    HeapEntry {
        /// The surviving endpoint.
        keep: usize,
        /// The removed endpoint.
        gone: usize,
    },
}

/// What decimation did (cumulative over a [`Decimator`]'s targets).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecimateReport {
    /// Triangles of the input.
    pub input_faces: usize,
    /// Triangles now.
    pub faces: usize,
    /// The last target asked for.
    pub target_faces: usize,
    /// Whether `faces <= target_faces`.
    pub reached: bool,
    /// Edge collapses done.
    pub collapses: usize,
    /// Popped current entries refused by the link condition (every
    /// [`CollapseRefusal`] but `Flip` and `Degenerate`).
    pub refused_link: usize,
    /// Popped current entries refused because a face would flip.
    pub refused_flip: usize,
    /// Popped current entries refused because a face would degenerate.
    pub refused_degenerate: usize,
    /// Times the entries kept aside were pushed again.
    pub passes: usize,
    /// Largest quadric cost of a collapse done.
    pub max_cost: f64,
}

/// Why one edge collapse is refused (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CollapseRefusal {
    /// The two vertices are not joined by a live edge (or the edge has more
    /// than two faces).
    #[error("the vertices are not joined by an edge")]
    NotAnEdge,
    /// An interior edge joins two boundary vertices: collapsing it would
    /// pinch the surface at one vertex.
    #[error("an interior edge between two boundary vertices")]
    BoundaryChord,
    /// The endpoints' rings share a vertex that is not opposite the edge.
    #[error("the endpoints share a neighbour outside the edge's faces")]
    SharedNeighbour,
    /// The edge's two opposite vertices make a face with each endpoint (a
    /// tetrahedron): the collapse would glue two faces together.
    #[error("the edge is part of a tetrahedron")]
    Tetrahedron,
    /// A boundary edge whose triangle has all three edges on the boundary.
    #[error("the edge's triangle is alone")]
    LoneTriangle,
    /// A face around the endpoints would turn by more than the limit
    /// ([`MIN_NORMAL_COS`]) or lose its area.
    #[error("a face would flip")]
    Flip,
    /// A face around the endpoints would become near-degenerate
    /// ([`MIN_QUALITY`]).
    #[error("a face would become near-degenerate")]
    Degenerate,
}

/// A symmetric 4x4 quadric, upper triangle row by row:
/// `xx xy xz xw yy yz yw zz zw ww`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Quadric([f64; 10]);

impl Quadric {
    /// `w` times the squared distance to the plane `n . p + d = 0` (`n` unit).
    fn plane(n: DVec3, d: f64, w: f64) -> Quadric {
        let (a, b, c) = (n.x, n.y, n.z);
        Quadric([
            w * a * a,
            w * a * b,
            w * a * c,
            w * a * d,
            w * b * b,
            w * b * c,
            w * b * d,
            w * c * c,
            w * c * d,
            w * d * d,
        ])
    }
    fn add(&mut self, o: &Quadric) {
        for (a, b) in self.0.iter_mut().zip(o.0.iter()) {
            *a += b;
        }
    }
    fn sum(&self, o: &Quadric) -> Quadric {
        let mut s = *self;
        s.add(o);
        s
    }
    /// `v^T Q v` (clamped at 0 against rounding).
    fn eval(&self, p: DVec3) -> f64 {
        let q = &self.0;
        let (x, y, z) = (p.x, p.y, p.z);
        let e = x * x * q[0]
            + 2.0 * x * y * q[1]
            + 2.0 * x * z * q[2]
            + 2.0 * x * q[3]
            + y * y * q[4]
            + 2.0 * y * z * q[5]
            + 2.0 * y * q[6]
            + z * z * q[7]
            + 2.0 * z * q[8]
            + q[9];
        e.max(0.0)
    }
    /// The point of least error, when the 3x3 system is well-conditioned.
    fn minimiser(&self) -> Option<DVec3> {
        let q = &self.0;
        let a = DMat3::from_cols(
            DVec3::new(q[0], q[1], q[2]),
            DVec3::new(q[1], q[4], q[5]),
            DVec3::new(q[2], q[5], q[7]),
        );
        let norm = q[0] * q[0]
            + q[4] * q[4]
            + q[7] * q[7]
            + 2.0 * (q[1] * q[1] + q[2] * q[2] + q[5] * q[5]);
        let norm = norm.sqrt();
        let det = a.determinant();
        if norm.is_nan() || norm <= 0.0 || det.abs() <= SINGULAR_EPS * norm * norm * norm {
            return None;
        }
        let v = a.inverse() * -DVec3::new(q[3], q[6], q[8]);
        v.is_finite().then_some(v)
    }
}

/// A heap entry: collapse `gone` into `keep`, moving `keep` to `pos`.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    cost: f64,
    keep: u32,
    gone: u32,
    keep_stamp: u32,
    gone_stamp: u32,
    pos: DVec3,
}

impl PartialEq for Candidate {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Candidate {
    /// Reversed, so that the max-heap pops the least cost first; ties go to
    /// the smaller vertex pair (deterministic).
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost
            .total_cmp(&self.cost)
            .then_with(|| o.keep.min(o.gone).cmp(&self.keep.min(self.gone)))
            .then_with(|| o.keep.max(o.gone).cmp(&self.keep.max(self.gone)))
            .then_with(|| o.keep.cmp(&self.keep))
    }
}

/// Shape quality `4 sqrt(3) A / (l0^2 + l1^2 + l2^2)` in `[0, 1]`.
fn tri_quality(p: [DVec3; 3]) -> f64 {
    let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length();
    let l = (p[1] - p[0]).length_squared()
        + (p[2] - p[1]).length_squared()
        + (p[0] - p[2]).length_squared();
    if l > 0.0 {
        2.0 * 3f64.sqrt() * area2 / l
    } else {
        0.0
    }
}

/// Topology that decimation keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Topology {
    genus: i64,
    components: usize,
    boundary_loops: usize,
}

impl Topology {
    fn of(m: &Mesh) -> Topology {
        Topology {
            genus: m.genus(),
            components: m.num_components(),
            boundary_loops: m.num_boundary_loops(),
        }
    }
}

/// Incremental QEM decimation of one triangle mesh, on compact index arrays
/// of its own (the input [`Mesh`] is read once, and the result is built
/// anew by [`Decimator::mesh`]).
#[derive(Clone, Debug)]
pub struct Decimator {
    pos: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    tri_alive: Vec<bool>,
    /// Live faces at each vertex.
    vfaces: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    boundary: Vec<bool>,
    alive: Vec<bool>,
    stamp: Vec<u32>,
    heap: BinaryHeap<Candidate>,
    /// Refused entries, pushed again when the heap runs dry.
    aside: Vec<Candidate>,
    /// Whether a collapse happened since the last pass began.
    progress: bool,
    live_faces: usize,
    topology: Topology,
    report: DecimateReport,
    ring_a: Vec<u32>,
    ring_b: Vec<u32>,
    /// The input's vertex slots to the decimator's indices.
    dense: Vec<u32>,
}

impl Decimator {
    /// Read `mesh` (every face a triangle, valid connectivity) into the
    /// decimator's arrays and fill the heap.
    pub fn new(mesh: &Mesh) -> Result<Decimator, DecimateError> {
        mesh.check_connectivity()
            .map_err(DecimateError::InvalidInput)?;
        if mesh.num_faces() == 0 {
            return Err(DecimateError::Empty);
        }
        for f in mesh.faces() {
            let arity = mesh.face_arity(f);
            if arity != 3 {
                return Err(DecimateError::NotTriangle { face: f, arity });
            }
        }
        let mut dense = vec![u32::MAX; mesh.vertex_capacity()];
        let mut pos = Vec::with_capacity(mesh.num_vertices());
        for v in mesh.vertices() {
            dense[v.index()] = pos.len() as u32;
            pos.push(mesh.position(v));
        }
        let nv = pos.len();
        let mut tris = Vec::with_capacity(mesh.num_faces());
        let mut vfaces = vec![Vec::new(); nv];
        let mut quadric = vec![Quadric::default(); nv];
        for f in mesh.faces() {
            let mut t = [0u32; 3];
            for (k, v) in mesh.face_vertices(f).enumerate() {
                t[k] = dense[v.index()];
            }
            let fi = tris.len() as u32;
            for &v in &t {
                vfaces[v as usize].push(fi);
            }
            let p = t.map(|v| pos[v as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            let len = n.length();
            if len > 0.0 && len.is_finite() {
                let u = n / len;
                let q = Quadric::plane(u, -u.dot(p[0]), 0.5 * len);
                for &v in &t {
                    quadric[v as usize].add(&q);
                }
            }
            tris.push(t);
        }
        let mut boundary = vec![false; nv];
        for e in mesh.edges() {
            if !mesh.is_boundary_edge(e) {
                continue;
            }
            let h = mesh.edge_face_halfedge(e);
            let (a, b) = (dense[mesh.tail(h).index()], dense[mesh.head(h).index()]);
            boundary[a as usize] = true;
            boundary[b as usize] = true;
            let Some(f) = mesh.face_of(h) else { continue };
            let c: Vec<DVec3> = mesh.face_vertices(f).map(|v| mesh.position(v)).collect();
            let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            let m = (pb - pa).cross(n).normalize_or_zero();
            if m != DVec3::ZERO {
                let q = Quadric::plane(m, -m.dot(pa), BOUNDARY_WEIGHT * (pb - pa).length_squared());
                quadric[a as usize].add(&q);
                quadric[b as usize].add(&q);
            }
        }
        let nf = tris.len();
        let mut d = Decimator {
            pos,
            tri_alive: vec![true; nf],
            tris,
            vfaces,
            quadric,
            boundary,
            alive: vec![true; nv],
            stamp: vec![0; nv],
            heap: BinaryHeap::new(),
            aside: Vec::new(),
            progress: true,
            live_faces: nf,
            topology: Topology::of(mesh),
            report: DecimateReport {
                input_faces: nf,
                faces: nf,
                target_faces: nf,
                reached: true,
                ..DecimateReport::default()
            },
            ring_a: Vec::new(),
            ring_b: Vec::new(),
            dense: Vec::new(),
        };
        let mut entries = Vec::with_capacity(mesh.num_edges());
        for e in mesh.edges() {
            let [a, b] = mesh.edge_vertices(e);
            entries.push(d.candidate(dense[a.index()], dense[b.index()]));
        }
        d.heap = BinaryHeap::from(entries);
        d.dense = dense;
        Ok(d)
    }

    /// Triangles now.
    pub fn num_faces(&self) -> usize {
        self.live_faces
    }

    /// What was done so far.
    pub fn report(&self) -> &DecimateReport {
        &self.report
    }

    /// Collapse edges until at most `target_faces` triangles are left or no
    /// edge passes the checks. A target above the current count does nothing.
    pub fn decimate_to(&mut self, target_faces: usize) -> &DecimateReport {
        self.report.target_faces = target_faces;
        while self.live_faces > target_faces {
            let Some(c) = self.heap.pop() else {
                if !self.progress || self.aside.is_empty() {
                    break;
                }
                self.progress = false;
                self.report.passes += 1;
                let aside = std::mem::take(&mut self.aside);
                let fresh: Vec<Candidate> = aside.into_iter().filter(|c| self.fresh(c)).collect();
                self.heap.extend(fresh);
                continue;
            };
            if !self.fresh(&c) {
                continue;
            }
            match self.check(&c) {
                Ok(()) => {
                    self.collapse(&c);
                    self.progress = true;
                }
                Err(r) => {
                    match r {
                        CollapseRefusal::Flip => self.report.refused_flip += 1,
                        CollapseRefusal::Degenerate => self.report.refused_degenerate += 1,
                        _ => self.report.refused_link += 1,
                    }
                    self.aside.push(c);
                }
            }
        }
        self.report.faces = self.live_faces;
        self.report.reached = self.live_faces <= target_faces;
        &self.report
    }

    /// Whether the edge between input vertices `a` and `b` could be collapsed
    /// now (into the endpoint and position the heap would use), checked
    /// without editing. Vertices are named as in the mesh given to
    /// [`Decimator::new`]; one that was collapsed away is not joined to
    /// anything ([`CollapseRefusal::NotAnEdge`]).
    pub fn check_edge(&mut self, a: VertexId, b: VertexId) -> Result<(), CollapseRefusal> {
        let look = |v: VertexId| {
            self.dense
                .get(v.index())
                .copied()
                .filter(|&d| d != u32::MAX)
        };
        let (Some(a), Some(b)) = (look(a), look(b)) else {
            return Err(CollapseRefusal::NotAnEdge);
        };
        if a == b || !self.alive[a as usize] || !self.alive[b as usize] {
            return Err(CollapseRefusal::NotAnEdge);
        }
        let c = self.candidate(a, b);
        self.check(&c)
    }

    /// How many edges of the current mesh could be collapsed now (a fresh
    /// scan of every edge with the same checks, independent of the heap).
    pub fn admissible_collapses(&mut self) -> usize {
        let mut edges = Vec::new();
        for (f, t) in self.tris.iter().enumerate() {
            if !self.tri_alive[f] {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.push((a.min(b), a.max(b)));
            }
        }
        edges.sort_unstable();
        edges.dedup();
        edges
            .into_iter()
            .filter(|&(a, b)| {
                let c = self.candidate(a, b);
                self.check(&c).is_ok()
            })
            .count()
    }

    /// Recompute every cache from the triangles and compare: the faces at
    /// each vertex, the live face count, the boundary flags, and each
    /// current heap entry's cost, position and endpoint order (the quadrics
    /// themselves accumulate and cannot be recomputed). For tests.
    pub fn check_caches(&self) -> Result<(), CacheMismatch> {
        let nv = self.pos.len();
        let mut faces_at = vec![Vec::new(); nv];
        let mut live = 0;
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for (f, t) in self.tris.iter().enumerate() {
            if !self.tri_alive[f] {
                continue;
            }
            live += 1;
            for k in 0..3 {
                let v = t[k] as usize;
                if !self.alive[v] {
                    return Err(CacheMismatch::DeadCorner { face: f, vertex: v });
                }
                faces_at[v].push(f as u32);
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.push((a.min(b), a.max(b)));
            }
        }
        if live != self.live_faces {
            return Err(CacheMismatch::FaceCount {
                stored: self.live_faces,
                actual: live,
            });
        }
        for (v, want) in faces_at.iter_mut().enumerate() {
            let mut have = self.vfaces[v].clone();
            have.sort_unstable();
            want.sort_unstable();
            if have != *want {
                return Err(CacheMismatch::VertexFaces { vertex: v });
            }
        }
        edges.sort_unstable();
        let mut on_boundary = vec![false; nv];
        let mut i = 0;
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && edges[j] == edges[i] {
                j += 1;
            }
            if j - i == 1 {
                on_boundary[edges[i].0 as usize] = true;
                on_boundary[edges[i].1 as usize] = true;
            }
            i = j;
        }
        for (v, &want) in on_boundary.iter().enumerate() {
            if self.alive[v] && !self.vfaces[v].is_empty() && want != self.boundary[v] {
                return Err(CacheMismatch::Boundary { vertex: v });
            }
        }
        for c in self.heap.iter().chain(&self.aside) {
            if !self.fresh(c) {
                continue;
            }
            let r = self.candidate(c.keep, c.gone);
            if r.keep != c.keep || r.cost.to_bits() != c.cost.to_bits() || r.pos != c.pos {
                return Err(CacheMismatch::HeapEntry {
                    keep: c.keep as usize,
                    gone: c.gone as usize,
                });
            }
        }
        Ok(())
    }

    /// The current triangle mesh, built and checked: valid connectivity,
    /// only triangles, and the input's genus, components and boundary loops.
    pub fn mesh(&self) -> Result<Mesh, DecimateError> {
        let mut dense = vec![u32::MAX; self.pos.len()];
        let mut positions = Vec::new();
        for (v, &alive) in self.alive.iter().enumerate() {
            if alive && !self.vfaces[v].is_empty() {
                dense[v] = positions.len() as u32;
                positions.push(self.pos[v]);
            }
        }
        let faces: Vec<[u32; 3]> = self
            .tris
            .iter()
            .zip(&self.tri_alive)
            .filter(|(_, a)| **a)
            .map(|(t, _)| t.map(|v| dense[v as usize]))
            .collect();
        let m = Mesh::from_polygons(&positions, &faces).map_err(DecimateError::Build)?;
        m.check_connectivity()
            .map_err(DecimateError::InvalidOutput)?;
        let t = Topology::of(&m);
        let want = self.topology;
        for (what, input, output) in [
            ("genus", want.genus, t.genus),
            ("components", want.components as i64, t.components as i64),
            (
                "boundary loops",
                want.boundary_loops as i64,
                t.boundary_loops as i64,
            ),
        ] {
            if input != output {
                return Err(DecimateError::TopologyChanged {
                    what,
                    input,
                    output,
                });
            }
        }
        Ok(m)
    }

    fn fresh(&self, c: &Candidate) -> bool {
        let (k, g) = (c.keep as usize, c.gone as usize);
        self.alive[k]
            && self.alive[g]
            && self.stamp[k] == c.keep_stamp
            && self.stamp[g] == c.gone_stamp
    }

    /// The entry for edge `a-b` with the current quadrics and positions.
    fn candidate(&self, a: u32, b: u32) -> Candidate {
        let (ba, bb) = (self.boundary[a as usize], self.boundary[b as usize]);
        // A boundary vertex survives an interior neighbour's collapse.
        let (keep, gone) = if bb && !ba { (b, a) } else { (a, b) };
        let (pk, pg) = (self.pos[keep as usize], self.pos[gone as usize]);
        let q = self.quadric[keep as usize].sum(&self.quadric[gone as usize]);
        let mid = (pk + pg) * 0.5;
        let best_of_three = || {
            [pk, pg, mid]
                .into_iter()
                .map(|p| (q.eval(p), p))
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .unwrap_or((q.eval(mid), mid))
        };
        let (cost, pos) = if ba != bb {
            (q.eval(pk), pk)
        } else if ba {
            best_of_three()
        } else {
            match q.minimiser() {
                Some(v) if (v - mid).length() <= MAX_SHIFT * (pk - pg).length() => (q.eval(v), v),
                _ => best_of_three(),
            }
        };
        Candidate {
            cost,
            keep,
            gone,
            keep_stamp: self.stamp[keep as usize],
            gone_stamp: self.stamp[gone as usize],
            pos,
        }
    }

    fn ring(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in &self.vfaces[v as usize] {
            for &w in &self.tris[f as usize] {
                if w != v {
                    out.push(w);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// Faces at `a` that also hold `b`.
    fn edge_faces(&self, a: u32, b: u32) -> impl Iterator<Item = u32> + '_ {
        self.vfaces[a as usize]
            .iter()
            .copied()
            .filter(move |&f| self.tris[f as usize].contains(&b))
    }

    fn is_boundary_edge(&self, a: u32, b: u32) -> bool {
        self.edge_faces(a, b).count() == 1
    }

    /// The third corner of triangle `f` besides `a` and `b`.
    fn third(&self, f: u32, a: u32, b: u32) -> u32 {
        let t = self.tris[f as usize];
        t.into_iter().find(|&w| w != a && w != b).unwrap_or(t[0])
    }

    /// Whether some live face at `a` has corners `x` and `y`.
    fn has_face(&self, a: u32, x: u32, y: u32) -> bool {
        self.vfaces[a as usize].iter().any(|&f| {
            let t = &self.tris[f as usize];
            t.contains(&x) && t.contains(&y)
        })
    }

    /// The link condition and the geometric checks, without editing.
    fn check(&mut self, c: &Candidate) -> Result<(), CollapseRefusal> {
        let (a, b) = (c.keep, c.gone);
        let mut opposite = [u32::MAX; 2];
        let mut n_opp = 0;
        for f in self.edge_faces(a, b) {
            if n_opp == 2 {
                return Err(CollapseRefusal::NotAnEdge);
            }
            opposite[n_opp] = self.third(f, a, b);
            n_opp += 1;
        }
        if n_opp == 0 {
            return Err(CollapseRefusal::NotAnEdge);
        }
        let boundary_edge = n_opp == 1;
        if self.boundary[a as usize] && self.boundary[b as usize] && !boundary_edge {
            return Err(CollapseRefusal::BoundaryChord);
        }
        let mut ra = std::mem::take(&mut self.ring_a);
        let mut rb = std::mem::take(&mut self.ring_b);
        self.ring(a, &mut ra);
        self.ring(b, &mut rb);
        let mut shared = 0;
        let mut ok = true;
        for &w in &ra {
            if w != b && rb.binary_search(&w).is_ok() {
                shared += 1;
                ok &= opposite[..n_opp].contains(&w);
            }
        }
        self.ring_a = ra;
        self.ring_b = rb;
        if !ok || shared != n_opp {
            return Err(CollapseRefusal::SharedNeighbour);
        }
        if n_opp == 2 {
            let [x, y] = opposite;
            if self.has_face(a, x, y) && self.has_face(b, x, y) {
                return Err(CollapseRefusal::Tetrahedron);
            }
        } else {
            let x = opposite[0];
            if self.is_boundary_edge(a, x) && self.is_boundary_edge(b, x) {
                return Err(CollapseRefusal::LoneTriangle);
            }
        }
        // Geometry of every face that survives around a and b.
        for v in [a, b] {
            for &f in &self.vfaces[v as usize] {
                let t = self.tris[f as usize];
                if t.contains(&a) && t.contains(&b) {
                    continue;
                }
                let old = t.map(|w| self.pos[w as usize]);
                let new = t.map(|w| if w == v { c.pos } else { self.pos[w as usize] });
                let n0 = (old[1] - old[0]).cross(old[2] - old[0]).normalize_or_zero();
                let n1 = (new[1] - new[0]).cross(new[2] - new[0]).normalize_or_zero();
                if n1 == DVec3::ZERO || (n0 != DVec3::ZERO && n0.dot(n1) < MIN_NORMAL_COS) {
                    return Err(CollapseRefusal::Flip);
                }
                let q1 = tri_quality(new);
                if q1 < MIN_QUALITY && q1 < tri_quality(old) {
                    return Err(CollapseRefusal::Degenerate);
                }
            }
        }
        Ok(())
    }

    /// Collapse `c.gone` into `c.keep` (checked by [`Decimator::check`]).
    fn collapse(&mut self, c: &Candidate) {
        let (a, b) = (c.keep, c.gone);
        let faces_b = std::mem::take(&mut self.vfaces[b as usize]);
        for &f in &faces_b {
            let t = self.tris[f as usize];
            if t.contains(&a) {
                self.tri_alive[f as usize] = false;
                self.live_faces -= 1;
                if let Some(x) = t.into_iter().find(|&w| w != a && w != b) {
                    self.vfaces[x as usize].retain(|&g| g != f);
                }
            } else {
                self.tris[f as usize] = t.map(|w| if w == b { a } else { w });
                self.vfaces[a as usize].push(f);
            }
        }
        let alive = &self.tri_alive;
        self.vfaces[a as usize].retain(|&f| alive[f as usize]);
        self.alive[b as usize] = false;
        self.pos[a as usize] = c.pos;
        let qb = self.quadric[b as usize];
        self.quadric[a as usize].add(&qb);
        self.boundary[a as usize] |= self.boundary[b as usize];
        self.stamp[a as usize] = self.stamp[a as usize].wrapping_add(1);
        self.report.collapses += 1;
        self.report.max_cost = self.report.max_cost.max(c.cost);
        let mut ring = std::mem::take(&mut self.ring_a);
        self.ring(a, &mut ring);
        for &w in &ring {
            let e = self.candidate(a, w);
            self.heap.push(e);
        }
        self.ring_a = ring;
    }
}

/// Decimate a triangle mesh to at most `target_faces` triangles (or as far
/// as the checks allow: see [`DecimateReport::reached`]). The result is a
/// compact triangle mesh with valid connectivity and the input's genus,
/// components and boundary loops.
pub fn decimate_triangles(
    mesh: &Mesh,
    target_faces: usize,
) -> Result<(Mesh, DecimateReport), DecimateError> {
    let mut d = Decimator::new(mesh)?;
    d.decimate_to(target_faces);
    Ok((d.mesh()?, d.report.clone()))
}
