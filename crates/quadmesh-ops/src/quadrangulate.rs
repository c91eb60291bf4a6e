//! Polygon meshes (triangles, quads, n-gons) to pure-quad meshes.
//!
//! Two methods, both topology-preserving (same Euler characteristic, genus,
//! components and boundary loops as the input):
//!
//! - [`Method::Split`]: the Catmull-Clark-style topological split
//!   ([`split_to_quads`]). Every n-gon becomes n quads through its edge
//!   midpoints and its centroid (no smoothing). With `S` the sum of face
//!   arities: `V' = V + E + F`, `E' = 2E + S`, `F' = S`.
//! - [`Method::Pair`]: triangle pairing ([`pair_triangles`]). Two triangles
//!   that share an interior edge merge into one quad; the pairs are a
//!   matching on the dual graph weighted by the merged quad's
//!   [`quad_quality`]. The matching is a documented approximation of the
//!   maximum-weight perfect matching: greedy by weight, then Edmonds'
//!   blossom augmentation for cardinality, first only through pairs of
//!   quality at least [`PAIR_GOOD_QUALITY`], then through any pair. On a
//!   closed triangle mesh (whose dual graph is cubic and bridgeless, so by
//!   Petersen's theorem has a perfect matching) every triangle is paired.
//!   If any face is left that is not a quad (an unpaired triangle, an n-gon
//!   with n >= 5), the whole paired mesh is then split, so the result is
//!   always pure quad.
//!
//! Before either method, [`quadrangulate`] cuts every face of at least
//! [`STRIP_MIN_CORNERS`] corners into a strip of quads, whose corners keep
//! a bounded valence (a centroid split of a 100k-corner face made a vertex
//! of valence 100k, and simplifying around it took quadratic time).
//!
//! [`convert`] adds simplification to a target edge count with the
//! geometric priority of [`simplify()`](crate::simplify::simplify) (files and data set
//! folders are converted by the `quadmesh convert` command of quadmesh-cli).

mod convert;
mod matching;

use std::collections::HashSet;
use std::fmt;

use glam::DVec3;
use quadmesh_core::{FaceId, HalfedgeId, Mesh, MeshError, PolygonSoup, VertexId, Violation};

pub use convert::{
    ConvertError, ConvertOptions, ConvertReport, LabelledConversion, convert, convert_labelled,
    read_polygon_mesh, simplify_checked_quads, simplify_checked_quads_with, simplify_quads,
};

use crate::checked::CheckedQuads;

use matching::{WeightedEdge, match_graph};

/// Pairs of at least this [`quad_quality`] are preferred by the augmentation
/// of [`pair_triangles`]: unmatched triangles are first matched through such
/// pairs only, and only then through any pair.
pub const PAIR_GOOD_QUALITY: f64 = 0.3;

/// Faces with at least this many corners are cut into a strip of quads
/// (see [`quadrangulate`]) before either method runs, so that no output
/// vertex has a valence that grows with a face's size. 32 keeps the
/// centroid split of the usual small n-gons (its quads are better shaped
/// than a strip's) while bounding the centroid's valence, which the
/// simplifier's link checks pay for on every operation around it.
pub const STRIP_MIN_CORNERS: usize = 32;

/// How many rotations of a large face's strip are tried before the face is
/// refused ([`LargePolygonReason::ChordsTaken`]). Each rotation's chords
/// join other corner pairs, and an edge already in the mesh rules out at
/// most two rotations, so only a face whose corners are joined by many
/// outside edges runs out.
const STRIP_TRIES: usize = 16;

/// How [`quadrangulate`] turns faces into quads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// Split every n-gon into n quads (edge midpoints and centroid).
    Split,
    /// Pair triangles into quads; split the result if anything is left over.
    #[default]
    Pair,
}

impl Method {
    /// Parse `split` or `pair` (as on the command line).
    pub fn from_name(name: &str) -> Option<Method> {
        match name {
            "split" => Some(Method::Split),
            "pair" => Some(Method::Pair),
            _ => None,
        }
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Split => "split",
            Method::Pair => "pair",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why quadrangulation failed. The input is never modified.
#[derive(Debug, thiserror::Error)]
pub enum QuadrangulateError {
    /// The input mesh breaks a connectivity invariant.
    #[error("input mesh is invalid: {0}")]
    InvalidInput(#[source] Violation),
    /// The input mesh has no faces.
    #[error("input mesh has no faces")]
    Empty,
    /// Building the output failed (a bug: the output is valid by construction).
    #[error("building the quad mesh failed: {0}")]
    Build(#[source] MeshError),
    /// The output broke an invariant (a bug: it is valid by construction).
    #[error("output mesh is invalid: {0}")]
    InvalidOutput(#[source] Violation),
    /// A face of at least [`STRIP_MIN_CORNERS`] corners cannot be cut into
    /// a strip of quads (the centroid split it would get instead makes a
    /// vertex of valence `corners`, and simplifying around it takes time
    /// quadratic in `corners`).
    #[error("face {face} has {corners} corners and cannot be cut into a strip of quads: {reason}")]
    LargePolygon {
        /// The face (its index in the input mesh).
        face: FaceId,
        /// Its number of corners.
        corners: usize,
        /// Why it cannot be cut.
        reason: LargePolygonReason,
    },
}

/// Why a large face cannot be cut into a strip of quads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LargePolygonReason {
    /// The face visits a vertex twice.
    #[error("it visits vertex {vertex} twice")]
    RepeatedCorner {
        /// The vertex (its index in the input mesh).
        vertex: VertexId,
    },
    /// Every strip tried would add an edge between two corners that an
    /// edge outside the face (or another face's strip) already joins.
    #[error("every strip tried ({tries}) would join two corners already joined by an edge")]
    ChordsTaken {
        /// Rotations tried.
        tries: usize,
    },
}

/// What [`pair_triangles`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairingReport {
    /// Triangles in the input.
    pub triangles: usize,
    /// Triangle pairs merged into quads.
    pub pairs: usize,
    /// Pairs found by the greedy pass (the rest by augmentation).
    pub greedy_pairs: usize,
    /// Triangles left unpaired.
    pub unpaired_triangles: usize,
    /// Faces of the input that were neither triangles nor quads.
    pub other_faces: usize,
    /// Mean [`quad_quality`] of the merged pairs (0 when there are none).
    pub mean_pair_quality: f64,
    /// Smallest [`quad_quality`] of a merged pair (1 when there are none).
    pub min_pair_quality: f64,
    /// True when the augmentation's work budget ran out (some triangles may
    /// then be unpaired although a perfect pairing exists).
    pub budget_exhausted: bool,
}

/// What [`quadrangulate`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadrangulateReport {
    /// The method used.
    pub method: Method,
    /// The pairing step (for [`Method::Pair`]).
    pub pairing: Option<PairingReport>,
    /// Whether the topological split was applied (always for
    /// [`Method::Split`]; for pairing when a non-quad face was left).
    pub split_applied: bool,
    /// Faces of at least [`STRIP_MIN_CORNERS`] corners that were cut into
    /// a strip of quads first.
    pub strips: usize,
}

/// Quality of a quad in `[0, 1]`: 1 for a planar square, 0 for a
/// non-convex or degenerate quad.
///
/// It is the Blossom-Quad corner quality `max(0, 1 - (2/pi) max_k |pi/2 -
/// a_k|)` of the four 3D corner angles `a_k`, times a planarity factor
/// `(1 + c) / 2`, where `c` is the smaller cosine between the normals of the
/// two triangles of either diagonal split (`c = -1`, hence 0, when the quad
/// folds over a diagonal: non-convex).
pub fn quad_quality(p: [DVec3; 4]) -> f64 {
    let mut worst = 0.0f64;
    for k in 0..4 {
        let a = p[(k + 3) % 4] - p[k];
        let b = p[(k + 1) % 4] - p[k];
        let (la, lb) = (a.length(), b.length());
        if !(la > 0.0 && lb > 0.0) {
            return 0.0;
        }
        let ang = (a.dot(b) / (la * lb)).clamp(-1.0, 1.0).acos();
        worst = worst.max((std::f64::consts::FRAC_PI_2 - ang).abs());
    }
    let eta = (1.0 - worst * std::f64::consts::FRAC_2_PI).max(0.0);
    let tri_normal = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a).normalize_or_zero();
    let cos_split = |n1: DVec3, n2: DVec3| {
        if n1 == DVec3::ZERO || n2 == DVec3::ZERO {
            -1.0
        } else {
            n1.dot(n2)
        }
    };
    let c02 = cos_split(tri_normal(p[0], p[1], p[2]), tri_normal(p[0], p[2], p[3]));
    let c13 = cos_split(tri_normal(p[1], p[2], p[3]), tri_normal(p[1], p[3], p[0]));
    let c = c02.min(c13).clamp(-1.0, 1.0);
    let q = eta * (1.0 + c) * 0.5;
    if q.is_finite() { q } else { 0.0 }
}

fn sorted_key(mut q: [u32; 4]) -> [u32; 4] {
    q.sort_unstable();
    q
}

/// Dense renumbering of a possibly non-compact mesh's live elements.
struct Dense {
    vertex: Vec<u32>,
    edge: Vec<u32>,
    faces: Vec<FaceId>,
    num_vertices: usize,
    num_edges: usize,
}

impl Dense {
    fn new(mesh: &Mesh) -> Dense {
        let mut vertex = vec![u32::MAX; mesh.vertex_capacity()];
        for (i, v) in mesh.vertices().enumerate() {
            vertex[v.index()] = i as u32;
        }
        let mut edge = vec![u32::MAX; mesh.edge_capacity()];
        for (i, e) in mesh.edges().enumerate() {
            edge[e.index()] = i as u32;
        }
        Dense {
            vertex,
            edge,
            faces: mesh.faces().collect(),
            num_vertices: mesh.num_vertices(),
            num_edges: mesh.num_edges(),
        }
    }
}

fn check_input(mesh: &Mesh) -> Result<(), QuadrangulateError> {
    mesh.check_connectivity()
        .map_err(QuadrangulateError::InvalidInput)?;
    check_nonempty(mesh)
}

fn check_nonempty(mesh: &Mesh) -> Result<(), QuadrangulateError> {
    if mesh.num_faces() == 0 {
        return Err(QuadrangulateError::Empty);
    }
    Ok(())
}

fn live_positions(mesh: &Mesh) -> Vec<DVec3> {
    mesh.vertices().map(|v| mesh.position(v)).collect()
}

fn build(positions: Vec<DVec3>, faces: PolygonSoupFaces) -> Result<Mesh, QuadrangulateError> {
    let soup = faces.into_soup(positions);
    let opts = quadmesh_core::BuildOptions {
        require_quads: false,
        orient: false,
    };
    Mesh::from_soup(&soup, &opts)
        .map(|(m, _)| m)
        .map_err(QuadrangulateError::Build)
}

/// Flat face lists under construction.
struct PolygonSoupFaces {
    corners: Vec<u32>,
    offsets: Vec<u32>,
}

impl PolygonSoupFaces {
    fn with_capacity(faces: usize, corners: usize) -> Self {
        let mut offsets = Vec::with_capacity(faces + 1);
        offsets.push(0);
        PolygonSoupFaces {
            corners: Vec::with_capacity(corners),
            offsets,
        }
    }
    fn push(&mut self, face: &[u32]) {
        self.corners.extend_from_slice(face);
        self.offsets.push(self.corners.len() as u32);
    }
    /// The soup of these faces over `positions`.
    fn into_soup(self, positions: Vec<DVec3>) -> PolygonSoup {
        let mut soup = PolygonSoup::new();
        soup.positions = positions;
        soup.corners = self.corners;
        soup.offsets = self.offsets;
        soup
    }
}

/// Catmull-Clark-style topological split: every face of arity n becomes n
/// quads, each made of one corner, the midpoints of the corner's two edges
/// and the face centroid. Positions are midpoints and centroids (no
/// smoothing). The result is pure quad, manifold and oriented like the
/// input, with `V' = V + E + F`, `E' = 2E + S`, `F' = S` (`S` = sum of
/// arities), so the Euler characteristic is unchanged.
///
/// Output vertex order: the input's live vertices (in index order), then
/// one midpoint per live edge (in edge order), then one centroid per live
/// face (in face order).
pub fn split_to_quads(mesh: &Mesh) -> Result<Mesh, QuadrangulateError> {
    split_impl(mesh).map(|(m, _)| m)
}

/// [`split_to_quads`], its output (checked, as always) as a
/// [`CheckedQuads`] token for the next operator.
///
/// # Errors
/// As [`split_to_quads`].
pub fn split_to_quads_checked(mesh: &Mesh) -> Result<CheckedQuads, QuadrangulateError> {
    split_to_quads(mesh).map(CheckedQuads::checked_by_caller)
}

/// [`split_to_quads`] of a checked pure-quad mesh, without checking it again (a refinement
/// that splits the split: quadmesh-train's canonical re-tessellation); the output is
/// checked, as always, and handed on as a token.
///
/// # Errors
/// As [`split_to_quads`], but for the input check the token stands for.
pub fn split_checked_quads(quads: &CheckedQuads) -> Result<CheckedQuads, QuadrangulateError> {
    split_prechecked(quads.mesh()).map(CheckedQuads::checked_by_caller)
}

/// [`split_to_quads`] of a mesh whose connectivity the caller has checked
/// ([`Mesh::check_connectivity`]); the output is checked.
pub(crate) fn split_prechecked(mesh: &Mesh) -> Result<Mesh, QuadrangulateError> {
    check_nonempty(mesh)?;
    split_body(mesh).map(|(m, _)| m)
}

/// [`split_to_quads`], and for each output face the dense index of the input
/// face it lies in (face `k` of the dense order gives its arity's children in
/// a row, child `i` at the face's corner `i` from its stored half-edge).
fn split_impl(mesh: &Mesh) -> Result<(Mesh, Vec<u32>), QuadrangulateError> {
    check_input(mesh)?;
    split_body(mesh)
}

/// [`split_impl`] after its input check.
fn split_body(mesh: &Mesh) -> Result<(Mesh, Vec<u32>), QuadrangulateError> {
    let d = Dense::new(mesh);
    let (nv, ne) = (d.num_vertices as u32, d.num_edges as u32);
    let mut positions = live_positions(mesh);
    positions.reserve(d.num_edges + d.faces.len());
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        positions.push((mesh.position(a) + mesh.position(b)) * 0.5);
    }
    let mut sum_arity = 0;
    let mut ring: Vec<HalfedgeId> = Vec::with_capacity(8);
    for &f in &d.faces {
        let mut c = DVec3::ZERO;
        let mut n = 0usize;
        for v in mesh.face_vertices(f) {
            c += mesh.position(v);
            n += 1;
        }
        sum_arity += n;
        positions.push(c / n as f64);
    }
    let mut out = PolygonSoupFaces::with_capacity(sum_arity, 4 * sum_arity);
    let mut parent = Vec::with_capacity(sum_arity);
    // Every new edge is known by construction: the half of an input edge at the tail of
    // half-edge `h` (key `h`), or the spoke from the midpoint of `h`'s edge to the centre of
    // `h`'s face (key `cap + h`). So the mesh is built without finding its edges, as
    // `from_soup` would build it from the same faces.
    let cap = mesh.halfedge_capacity() as u32;
    let mut keys = Vec::with_capacity(4 * sum_arity);
    for (fi, &f) in d.faces.iter().enumerate() {
        let centre = nv + ne + fi as u32;
        ring.clear();
        ring.extend(mesh.face_halfedges(f));
        let n = ring.len();
        for i in 0..n {
            let h = ring[i];
            let hp = ring[(i + n - 1) % n];
            let corner = d.vertex[mesh.tail(h).index()];
            let mid_next = nv + d.edge[h.edge().index()];
            let mid_prev = nv + d.edge[hp.edge().index()];
            out.push(&[corner, mid_next, centre, mid_prev]);
            let (h, hp) = (h.index() as u32, hp.index() as u32);
            keys.extend_from_slice(&[h, cap + h, cap + hp, hp ^ 1]);
            parent.push(fi as u32);
        }
    }
    let soup = out.into_soup(positions);
    // Checked (every invariant, every face a quad) before it is returned.
    let m = Mesh::from_keyed_soup(&soup, &keys, 2 * cap as usize, true).map_err(|e| {
        match e.topology() {
            Some(quadmesh_core::TopologyError::Invariant(v)) => {
                QuadrangulateError::InvalidOutput(v.clone())
            }
            _ => QuadrangulateError::Build(e),
        }
    })?;
    Ok((m, parent))
}

/// Pair triangles into quads by a quality-weighted matching on the dual
/// graph (see the module docs for the matching and how close it comes to a
/// maximum-weight perfect matching).
///
/// Two triangles `(p, q, r)` and `(q, p, s)` sharing the interior edge
/// `p-q` become the quad `(p, s, q, r)`. Any matching keeps the mesh valid:
/// removing an interior edge keeps every vertex manifold, no edge is
/// created (so no multi-edge), and a vertex of valence k keeps at least
/// `ceil(k / 2) >= 2` edges. The one exception, a merged quad with the
/// same corners as another quad (a tetrahedron's pairs would make a
/// two-quad "pillow"), is refused and its triangles stay unpaired. Faces that are already quads, unpaired
/// triangles and n-gons are copied unchanged, so the result may not be pure
/// quad: see [`PairingReport::unpaired_triangles`] and
/// [`PairingReport::other_faces`], or use [`quadrangulate`].
///
/// Output vertices are the input's live vertices in index order; the merged
/// quads come first (in the order of their shared edge), then the other
/// faces in face order.
pub fn pair_triangles(mesh: &Mesh) -> Result<(Mesh, PairingReport), QuadrangulateError> {
    pair_impl(mesh, None).map(|p| (p.mesh, p.report))
}

/// What [`pair_impl`] makes.
struct Paired {
    mesh: Mesh,
    report: PairingReport,
    /// Per output face: the dense index of an input face it holds (a merged
    /// quad holds two triangles of one label).
    parent: Vec<u32>,
    /// Per input face (dense): the output face that holds it.
    child: Vec<u32>,
    /// Candidate pairs left out because their triangles differ in label.
    refused: usize,
}

/// [`pair_triangles`]; with `labels` (one per face in dense order) two
/// triangles of different labels are never paired.
fn pair_impl(mesh: &Mesh, labels: Option<&[u32]>) -> Result<Paired, QuadrangulateError> {
    check_input(mesh)?;
    let d = Dense::new(mesh);
    let mut face_dense = vec![u32::MAX; mesh.face_capacity()];
    for (i, &f) in d.faces.iter().enumerate() {
        face_dense[f.index()] = i as u32;
    }
    let mut refused = 0;
    // Triangle numbering.
    let mut tri_of = vec![u32::MAX; mesh.face_capacity()];
    let mut tris: Vec<FaceId> = Vec::new();
    let mut other_faces = 0;
    for &f in &d.faces {
        match mesh.face_arity(f) {
            3 => {
                tri_of[f.index()] = tris.len() as u32;
                tris.push(f);
            }
            4 => {}
            _ => other_faces += 1,
        }
    }
    // Candidate pairs: interior edges between two triangles.
    let mut cands: Vec<[u32; 4]> = Vec::new();
    let mut graph: Vec<WeightedEdge> = Vec::new();
    for e in mesh.edges() {
        let h = e.halfedge(0);
        let t = h.twin();
        let (Some(f1), Some(f2)) = (mesh.face_of(h), mesh.face_of(t)) else {
            continue;
        };
        let (a, b) = (tri_of[f1.index()], tri_of[f2.index()]);
        if a == u32::MAX || b == u32::MAX {
            continue;
        }
        if let Some(l) = labels
            && l[face_dense[f1.index()] as usize] != l[face_dense[f2.index()] as usize]
        {
            refused += 1;
            continue;
        }
        let p = mesh.tail(h);
        let q = mesh.head(h);
        let r = mesh.head(mesh.next(h));
        let s = mesh.head(mesh.next(t));
        let quad = [p, s, q, r];
        let w = quad_quality(quad.map(|v| mesh.position(v)));
        cands.push(quad.map(|v| d.vertex[v.index()]));
        graph.push(WeightedEdge { a, b, weight: w });
    }
    let n = tris.len();
    let budget = 64 * (n as u64 + graph.len() as u64) + 1024;
    let matching = match_graph(n, &graph, &[PAIR_GOOD_QUALITY, f64::NEG_INFINITY], budget);
    // Merged quads, in edge order: candidate i is taken when its two
    // triangles are matched to each other.
    // A merged quad with the corners of another quad (only in tiny closed
    // meshes such as a tetrahedron, whose pairs would make a two-quad
    // "pillow") is refused: its two triangles stay unpaired.
    let mut quad_keys: HashSet<[u32; 4]> = HashSet::new();
    if !cands.is_empty() {
        for &f in &d.faces {
            if let Some(q) = mesh.quad_vertices(f) {
                quad_keys.insert(sorted_key(q.map(|v| d.vertex[v.index()])));
            }
        }
    }
    let mut out = PolygonSoupFaces::with_capacity(d.faces.len(), 4 * d.faces.len());
    let mut parent: Vec<u32> = Vec::with_capacity(d.faces.len());
    let mut child = vec![u32::MAX; d.faces.len()];
    let mut paired = vec![false; n];
    let mut pairs = 0;
    let mut quality_sum = 0.0;
    let mut quality_min = 1.0f64;
    for (i, quad) in cands.iter().enumerate() {
        let g = &graph[i];
        if matching.mate[g.a as usize] == Some(g.b)
            && !paired[g.a as usize]
            && quad_keys.insert(sorted_key(*quad))
        {
            paired[g.a as usize] = true;
            paired[g.b as usize] = true;
            pairs += 1;
            quality_sum += g.weight;
            quality_min = quality_min.min(g.weight);
            out.push(quad);
            child[face_dense[tris[g.a as usize].index()] as usize] = parent.len() as u32;
            child[face_dense[tris[g.b as usize].index()] as usize] = parent.len() as u32;
            parent.push(face_dense[tris[g.a as usize].index()]);
        }
    }
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    for &f in &d.faces {
        let t = tri_of[f.index()];
        if t != u32::MAX && paired[t as usize] {
            continue;
        }
        corners.clear();
        corners.extend(mesh.face_vertices(f).map(|v| d.vertex[v.index()]));
        out.push(&corners);
        child[face_dense[f.index()] as usize] = parent.len() as u32;
        parent.push(face_dense[f.index()]);
    }
    let report = PairingReport {
        triangles: n,
        pairs,
        greedy_pairs: matching.greedy_pairs,
        unpaired_triangles: n - 2 * pairs,
        other_faces,
        mean_pair_quality: if pairs == 0 {
            0.0
        } else {
            quality_sum / pairs as f64
        },
        min_pair_quality: quality_min,
        budget_exhausted: matching.budget_exhausted,
    };
    let m = build(live_positions(mesh), out)?;
    m.check_connectivity()
        .map_err(QuadrangulateError::InvalidOutput)?;
    Ok(Paired {
        mesh: m,
        report,
        parent,
        child,
        refused,
    })
}

/// The chords of the strip of an `n`-gon whose first quad starts at corner
/// `start`, as pairs of corner positions (see [`cut_large_polygons`]).
fn strip_chords(n: usize, start: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..)
        .take_while(move |&k| n >= 5 + 2 * k)
        .map(move |k| ((start + k + 1) % n, (start + n - 2 - k) % n))
}

/// The faces of the strip of the polygon `ring` starting at corner `start`:
/// with `c(k) = ring[(start + k) % n]`, the quads `(c(k), c(k+1),
/// c(n-2-k), c(n-1-k))` for `k = 0, 1, ...` while more than 4 corners
/// remain, then the last quad, or for odd `n` the last triangle, `(c(k),
/// c(k+1), c(k+2))`. Each face keeps the polygon's orientation, and
/// consecutive faces share the chord `c(k+1)-c(n-2-k)`.
fn push_strip(ring: &[u32], start: usize, out: &mut PolygonSoupFaces) {
    let n = ring.len();
    let c = |k: usize| ring[(start + k) % n];
    let mut k = 0;
    while n >= 5 + 2 * k {
        out.push(&[c(k), c(k + 1), c(n - 2 - k), c(n - 1 - k)]);
        k += 1;
    }
    if n - 2 * k == 4 {
        out.push(&[c(k), c(k + 1), c(k + 2), c(k + 3)]);
    } else {
        out.push(&[c(k), c(k + 1), c(k + 2)]);
    }
}

/// The first of [`STRIP_TRIES`] rotations of the strip of `ring` whose
/// chords are all absent from `edges` (keys of [`edge_key`]).
fn strip_start(ring: &[u32], edges: &HashSet<u64>) -> Result<usize, LargePolygonReason> {
    let n = ring.len();
    let tries = STRIP_TRIES.min(n);
    (0..tries)
        .find(|&r| strip_chords(n, r).all(|(i, j)| !edges.contains(&edge_key(ring[i], ring[j]))))
        .ok_or(LargePolygonReason::ChordsTaken { tries })
}

fn edge_key(a: u32, b: u32) -> u64 {
    let (x, y) = if a < b { (a, b) } else { (b, a) };
    (u64::from(x) << 32) | u64::from(y)
}

/// Cut every face of at least [`STRIP_MIN_CORNERS`] corners into a strip of
/// quads (a "ladder" whose rungs are chords between corners, see
/// [`push_strip`]): `n` corners give `(n - 2) / 2` quads, and for odd `n`
/// one triangle. No vertex is added and every corner gains at most one
/// edge, so the valence of no vertex grows with the face's size; for a
/// convex face every quad is convex. Other faces are copied. Returns `None`
/// (and builds nothing) when there is no such face, and the number of faces
/// cut otherwise.
///
/// A face with an odd number of corners would leave one triangle (and the
/// pairing a split of the whole mesh). When one of its sides is on the
/// boundary, the longest such side gets a new vertex at its midpoint
/// (appended after the input's vertices), so that its strip is all quads;
/// otherwise the triangle stays.
///
/// Of all quad meshes of an `n`-gon whose boundary is the face's own `n`
/// edges, the strip has the fewest edges (`3n/2 - 2` for even `n`: with no
/// interior vertex, Euler's formula leaves `n/2 - 2` interior edges). The
/// quads are thin (a rung is as long as the face is wide); the simplifier
/// collapses the short ones where the face's corners are interior.
///
/// A chord that would duplicate an edge already in the mesh (an outside
/// edge joining two of the face's corners, or another face's chord) is
/// avoided by rotating the strip; a face for which [`STRIP_TRIES`]
/// rotations all fail is refused with [`QuadrangulateError::LargePolygon`],
/// as is one that visits a vertex twice. Time and memory are linear in the
/// mesh size.
fn cut_large_polygons(mesh: &Mesh) -> Result<Option<(Mesh, usize, Vec<u32>)>, QuadrangulateError> {
    check_input(mesh)?;
    let large = mesh
        .faces()
        .filter(|&f| mesh.face_arity(f) >= STRIP_MIN_CORNERS)
        .count();
    if large == 0 {
        return Ok(None);
    }
    let d = Dense::new(mesh);
    let mut edges: HashSet<u64> = mesh
        .edges()
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            edge_key(d.vertex[a.index()], d.vertex[b.index()])
        })
        .collect();
    let mut seen = vec![false; d.num_vertices];
    let mut corners = 0;
    for &f in &d.faces {
        corners += mesh.face_arity(f);
    }
    let mut out = PolygonSoupFaces::with_capacity(d.faces.len() + corners / 2, 2 * corners);
    let mut parent: Vec<u32> = Vec::with_capacity(d.faces.len() + corners / 2);
    let mut positions = live_positions(mesh);
    let mut ids: Vec<VertexId> = Vec::new();
    let mut ring: Vec<u32> = Vec::new();
    let mut sides: Vec<HalfedgeId> = Vec::new();
    for (fi, &f) in d.faces.iter().enumerate() {
        let before = out.offsets.len();
        sides.clear();
        sides.extend(mesh.face_halfedges(f));
        ids.clear();
        ids.extend(sides.iter().map(|&h| mesh.tail(h)));
        ring.clear();
        ring.extend(ids.iter().map(|v| d.vertex[v.index()]));
        let n = ring.len();
        if n < STRIP_MIN_CORNERS {
            out.push(&ring);
            parent.push(fi as u32);
            continue;
        }
        let refuse = |reason| QuadrangulateError::LargePolygon {
            face: f,
            corners: n,
            reason,
        };
        let repeated = ring.iter().position(|&v| {
            let again = seen[v as usize];
            seen[v as usize] = true;
            again
        });
        for &v in &ring {
            seen[v as usize] = false;
        }
        if let Some(i) = repeated {
            return Err(refuse(LargePolygonReason::RepeatedCorner {
                vertex: ids[i],
            }));
        }
        if n % 2 == 1 {
            // An odd face on the boundary gets a midpoint on its longest
            // boundary side (no other face has that side), so that its
            // strip is all quads.
            let longest = (0..n)
                .filter(|&i| mesh.is_boundary_halfedge(sides[i].twin()))
                .map(|i| {
                    let [a, b] = [mesh.tail(sides[i]), mesh.head(sides[i])];
                    (i, mesh.position(a).distance_squared(mesh.position(b)))
                })
                .max_by(|x, y| x.1.total_cmp(&y.1));
            if let Some((i, _)) = longest {
                let [a, b] = [mesh.tail(sides[i]), mesh.head(sides[i])];
                ring.insert(i + 1, positions.len() as u32);
                positions.push((mesh.position(a) + mesh.position(b)) * 0.5);
            }
        }
        let n = ring.len();
        let start = strip_start(&ring, &edges).map_err(refuse)?;
        edges.extend(strip_chords(n, start).map(|(i, j)| edge_key(ring[i], ring[j])));
        push_strip(&ring, start, &mut out);
        parent.resize(parent.len() + out.offsets.len() - before, fi as u32);
    }
    let m = build(positions, out)?;
    Ok(Some((m, large, parent)))
}

/// Turn any valid polygon mesh into a valid pure-quad mesh with the same
/// Euler characteristic, genus, components and boundary loops.
///
/// First, every face of at least [`STRIP_MIN_CORNERS`] corners is cut into
/// a strip of quads (and one triangle when its corner count is odd; see
/// [`QuadrangulateReport::strips`]), so that the output has no vertex whose
/// valence grows with a face's size and both steps and the simplification
/// of the result stay linear in time. A face that cannot be cut is refused
/// with [`QuadrangulateError::LargePolygon`].
///
/// Then [`Method::Split`] applies [`split_to_quads`]. [`Method::Pair`] applies
/// [`pair_triangles`] and, if any face is left that is not a quad,
/// [`split_to_quads`] on its result (every quad then becomes 4 quads and
/// every triangle 3).
pub fn quadrangulate(
    mesh: &Mesh,
    method: Method,
) -> Result<(Mesh, QuadrangulateReport), QuadrangulateError> {
    quadrangulate_impl(mesh, method, None)
}

/// [`quadrangulate`], carrying `track` (labels and provenance) through each
/// step; with it, pairing never joins two triangles of different labels.
fn quadrangulate_impl(
    mesh: &Mesh,
    method: Method,
    mut track: Option<&mut Track>,
) -> Result<(Mesh, QuadrangulateReport), QuadrangulateError> {
    let cut = cut_large_polygons(mesh)?;
    let strips = cut.as_ref().map_or(0, |(_, k, _)| *k);
    if let (Some(t), Some((_, _, parent))) = (track.as_deref_mut(), &cut) {
        t.follow(parent, None);
    }
    let mesh = cut.as_ref().map_or(mesh, |(m, _, _)| m);
    let split = |m: &Mesh, track: Option<&mut Track>| -> Result<Mesh, QuadrangulateError> {
        let (out, parent) = split_impl(m)?;
        if let Some(t) = track {
            t.follow_split(m, &parent);
        }
        Ok(out)
    };
    match method {
        Method::Split => Ok((
            split(mesh, track)?,
            QuadrangulateReport {
                method,
                pairing: None,
                split_applied: true,
                strips,
            },
        )),
        Method::Pair => {
            let labels = track.as_deref().map(|t| &t.labels[..]);
            let Paired {
                mesh: paired,
                report,
                parent,
                child,
                refused,
            } = pair_impl(mesh, labels)?;
            if let Some(t) = track.as_deref_mut() {
                t.follow(&parent, Some(&child));
                t.pairs_refused += refused;
            }
            let leftover = report.unpaired_triangles + report.other_faces > 0;
            let out = if leftover {
                split(&paired, track)?
            } else {
                paired
                    .check_invariants()
                    .map_err(QuadrangulateError::InvalidOutput)?;
                paired
            };
            Ok((
                out,
                QuadrangulateReport {
                    method,
                    pairing: Some(report),
                    split_applied: leftover,
                    strips,
                },
            ))
        }
    }
}

/// What a labelled conversion carries from step to step: the label of every
/// face of the current mesh, and for every face of the original input the
/// face of the current mesh that covers it.
///
/// Every step keeps the original vertices as the first vertices of its output,
/// in their dense order, so an original face's corners (dense indices) stay
/// valid throughout.
struct Track {
    /// Per face of the current mesh, in dense face order.
    labels: Vec<u32>,
    /// Per original input face: its face in the current mesh (dense index).
    of_input: Vec<u32>,
    /// Corners of the original faces (dense vertex indices), flat.
    corners: Vec<u32>,
    /// `faces + 1` offsets into `corners`.
    offsets: Vec<u32>,
    /// Candidate pairs that pairing left out for their labels.
    pairs_refused: usize,
}

impl Track {
    /// `labels` holds one label per face of `mesh` in [`Mesh::faces`] order.
    fn new(mesh: &Mesh, labels: &[u32]) -> Track {
        let d = Dense::new(mesh);
        let mut corners = Vec::new();
        let mut offsets = vec![0u32];
        for &f in &d.faces {
            corners.extend(mesh.face_vertices(f).map(|v| d.vertex[v.index()]));
            offsets.push(corners.len() as u32);
        }
        Track {
            labels: labels.to_vec(),
            of_input: (0..d.faces.len() as u32).collect(),
            corners,
            offsets,
            pairs_refused: 0,
        }
    }

    fn original(&self, t: usize) -> &[u32] {
        &self.corners[self.offsets[t] as usize..self.offsets[t + 1] as usize]
    }

    /// First output face of each input face, from the step's `parent` list
    /// (`u32::MAX` for an input face with no output face, which no step makes).
    fn first_children(parent: &[u32], inputs: usize) -> Vec<u32> {
        let mut first = vec![u32::MAX; inputs];
        for (i, &p) in parent.iter().enumerate().rev() {
            first[p as usize] = i as u32;
        }
        first
    }

    /// After a step whose output face `i` lies in input face `parent[i]`: each
    /// output face takes its parent's label; each original face moves to the
    /// output face `child` names for its current face (pairing: the merged
    /// quad or the copy), else to the first output face in it (a strip's
    /// first quad stands for its polygon).
    fn follow(&mut self, parent: &[u32], child: Option<&[u32]>) {
        let first = match child {
            Some(c) => c.to_vec(),
            None => Track::first_children(parent, self.labels.len()),
        };
        self.labels = parent.iter().map(|&p| self.labels[p as usize]).collect();
        for f in &mut self.of_input {
            *f = first[*f as usize];
        }
    }

    /// After [`split_impl`] of `mesh`: children take their parent's label; an
    /// original face moves to the child at the first corner of its current
    /// face that is its own and no other original's there (the corner not on
    /// a merged pair's diagonal), else at its first own corner.
    fn follow_split(&mut self, mesh: &Mesh, parent: &[u32]) {
        let inputs = self.labels.len();
        let first = Track::first_children(parent, inputs);
        // originals by current face, as linked lists
        let mut head = vec![u32::MAX; inputs];
        let mut next = vec![u32::MAX; self.of_input.len()];
        for (t, &f) in self.of_input.iter().enumerate() {
            next[t] = head[f as usize];
            head[f as usize] = t as u32;
        }
        let d = Dense::new(mesh);
        let mut own = vec![0u32; d.num_vertices];
        let mut other = vec![0u32; d.num_vertices];
        let mut epoch = 0u32;
        let mut ring: Vec<u32> = Vec::with_capacity(8);
        let mut moved = self.of_input.clone();
        for (fi, &f) in d.faces.iter().enumerate() {
            ring.clear();
            ring.extend(
                mesh.face_halfedges(f)
                    .map(|h| d.vertex[mesh.tail(h).index()]),
            );
            let mut t = head[fi];
            while t != u32::MAX {
                epoch += 1;
                let mut u = head[fi];
                while u != u32::MAX {
                    if u != t {
                        for &c in self.original(u as usize) {
                            other[c as usize] = epoch;
                        }
                    }
                    u = next[u as usize];
                }
                for &c in self.original(t as usize) {
                    own[c as usize] = epoch;
                }
                let is_own = |c: &u32| own.get(*c as usize) == Some(&epoch);
                let k = ring
                    .iter()
                    .position(|c| is_own(c) && other.get(*c as usize) != Some(&epoch))
                    .or_else(|| ring.iter().position(is_own))
                    .unwrap_or(0);
                moved[t as usize] = first[fi] + k as u32;
                t = next[t as usize];
            }
        }
        self.of_input = moved;
        self.labels = parent.iter().map(|&p| self.labels[p as usize]).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strip(n: usize, start: usize) -> Vec<Vec<u32>> {
        let ring: Vec<u32> = (0..n as u32).collect();
        let mut out = PolygonSoupFaces::with_capacity(n, 2 * n);
        push_strip(&ring, start, &mut out);
        out.offsets
            .windows(2)
            .map(|w| out.corners[w[0] as usize..w[1] as usize].to_vec())
            .collect()
    }

    #[test]
    fn strips_of_small_polygons() {
        // 0---1---2        the hexagon from corner 0: quads (0 1 4 5), (1 2 3 4)
        // |   |   |        sharing the chord 1-4
        // 5---4---3
        assert_eq!(strip(6, 0), vec![vec![0, 1, 4, 5], vec![1, 2, 3, 4]]);
        assert_eq!(strip(6, 2), vec![vec![2, 3, 0, 1], vec![3, 4, 5, 0]]);
        assert_eq!(strip(5, 0), vec![vec![0, 1, 3, 4], vec![1, 2, 3]]);
        assert_eq!(strip(4, 0), vec![vec![0, 1, 2, 3]]);
        assert_eq!(strip(3, 0), vec![vec![0, 1, 2]]);
        for n in 4..40 {
            let faces = strip(n, 7 % n);
            assert_eq!(faces.len(), (n - 1) / 2, "{n}-gon");
            // The strip's chords are the interior edges, each on two faces.
            let chords: Vec<(usize, usize)> = strip_chords(n, 7 % n).collect();
            assert_eq!(chords.len(), faces.len() - 1, "{n}-gon");
        }
    }

    #[test]
    fn a_refused_face_is_named_with_its_corner_count() {
        let square = [DVec3::ZERO, DVec3::X, DVec3::X + DVec3::Y, DVec3::Y];
        let mesh = match Mesh::from_polygons(&square, &[vec![0, 1, 2, 3]]) {
            Ok(m) => m,
            Err(e) => panic!("a square is a valid mesh: {e}"),
        };
        let (Some(face), Some(vertex)) = (mesh.faces().next(), mesh.vertices().nth(2)) else {
            panic!("a square has a face and four vertices");
        };
        let err = |reason| QuadrangulateError::LargePolygon {
            face,
            corners: 40,
            reason,
        };
        assert_eq!(
            err(LargePolygonReason::ChordsTaken { tries: STRIP_TRIES }).to_string(),
            "face f0 has 40 corners and cannot be cut into a strip of quads: every strip \
             tried (16) would join two corners already joined by an edge"
        );
        assert_eq!(
            err(LargePolygonReason::RepeatedCorner { vertex }).to_string(),
            "face f0 has 40 corners and cannot be cut into a strip of quads: it visits \
             vertex v2 twice"
        );
    }

    #[test]
    fn a_strip_rotates_past_taken_chords_and_refuses_when_all_are_taken() {
        let n = 40;
        let ring: Vec<u32> = (0..n as u32).collect();
        let chords_of = |r: usize| -> Vec<u64> {
            strip_chords(n, r)
                .map(|(i, j)| edge_key(ring[i], ring[j]))
                .collect()
        };
        let mut taken: HashSet<u64> = HashSet::new();
        assert_eq!(strip_start(&ring, &taken), Ok(0));
        // One taken chord of rotation 0 (its last one) moves the strip on.
        taken.insert(*chords_of(0).last().expect("a 40-gon has chords"));
        assert_eq!(strip_start(&ring, &taken), Ok(1));
        for r in 0..STRIP_TRIES {
            taken.insert(chords_of(r)[r % 3]);
        }
        assert_eq!(
            strip_start(&ring, &taken),
            Err(LargePolygonReason::ChordsTaken { tries: STRIP_TRIES })
        );
    }
}
