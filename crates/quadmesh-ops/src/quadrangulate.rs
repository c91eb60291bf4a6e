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
//! [`convert`] adds simplification to a target edge count with the
//! geometric priority of [`simplify()`](crate::simplify::simplify) (files and data set
//! folders are converted by the `quadmesh convert` command of quadmesh-cli).

mod convert;
mod matching;

use std::collections::HashSet;
use std::fmt;

use glam::DVec3;
use quadmesh_core::{FaceId, HalfedgeId, Mesh, MeshError, PolygonSoup, Violation};

pub use convert::{ConvertError, ConvertOptions, ConvertReport, convert, read_polygon_mesh};

use matching::{WeightedEdge, match_graph};

/// Pairs of at least this [`quad_quality`] are preferred by the augmentation
/// of [`pair_triangles`]: unmatched triangles are first matched through such
/// pairs only, and only then through any pair.
pub const PAIR_GOOD_QUALITY: f64 = 0.3;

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
    if mesh.num_faces() == 0 {
        return Err(QuadrangulateError::Empty);
    }
    Ok(())
}

fn live_positions(mesh: &Mesh) -> Vec<DVec3> {
    mesh.vertices().map(|v| mesh.position(v)).collect()
}

fn build(positions: Vec<DVec3>, faces: PolygonSoupFaces) -> Result<Mesh, QuadrangulateError> {
    let mut soup = PolygonSoup::new();
    soup.positions = positions;
    soup.corners = faces.corners;
    soup.offsets = faces.offsets;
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
    check_input(mesh)?;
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
        }
    }
    let m = build(positions, out)?;
    m.check_invariants()
        .map_err(QuadrangulateError::InvalidOutput)?;
    Ok(m)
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
    check_input(mesh)?;
    let d = Dense::new(mesh);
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
    for &f in &d.faces {
        if let Some(q) = mesh.quad_vertices(f) {
            quad_keys.insert(sorted_key(q.map(|v| d.vertex[v.index()])));
        }
    }
    let mut out = PolygonSoupFaces::with_capacity(d.faces.len(), 4 * d.faces.len());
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
    Ok((m, report))
}

/// Turn any valid polygon mesh into a valid pure-quad mesh with the same
/// Euler characteristic, genus, components and boundary loops.
///
/// [`Method::Split`] applies [`split_to_quads`]. [`Method::Pair`] applies
/// [`pair_triangles`] and, if any face is left that is not a quad,
/// [`split_to_quads`] on its result (every quad then becomes 4 quads and
/// every triangle 3).
pub fn quadrangulate(
    mesh: &Mesh,
    method: Method,
) -> Result<(Mesh, QuadrangulateReport), QuadrangulateError> {
    match method {
        Method::Split => Ok((
            split_to_quads(mesh)?,
            QuadrangulateReport {
                method,
                pairing: None,
                split_applied: true,
            },
        )),
        Method::Pair => {
            let (paired, report) = pair_triangles(mesh)?;
            let leftover = report.unpaired_triangles + report.other_faces > 0;
            let out = if leftover {
                split_to_quads(&paired)?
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
                },
            ))
        }
    }
}
