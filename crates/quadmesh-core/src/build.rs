//! Construction from positions and face lists, with full validation.

use std::collections::HashMap;
use std::path::PathBuf;

use glam::{DVec3, Vec3};

use crate::error::{MeshError, Source, TopologyError};
use crate::ids::INVALID;
use crate::mesh::Mesh;

/// Positions and polygons as read from a file, before validation.
///
/// Faces are stored flat: face `i` has corners
/// `corners[offsets[i]..offsets[i + 1]]` (0-based vertex indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolygonSoup {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Corner indices of all faces, concatenated.
    pub corners: Vec<u32>,
    /// `faces + 1` offsets into `corners`, starting at 0.
    pub offsets: Vec<u32>,
    /// Optional 1-based source line of each vertex (empty when unknown).
    pub vertex_lines: Vec<u32>,
    /// Optional 1-based source line of each face (empty when unknown).
    pub face_lines: Vec<u32>,
    /// The file it came from, if any.
    pub path: Option<PathBuf>,
}

impl PolygonSoup {
    /// An empty soup.
    pub fn new() -> Self {
        PolygonSoup {
            offsets: vec![0],
            ..Default::default()
        }
    }
    /// A soup from positions and faces given as slices of corners.
    pub fn from_faces<F: AsRef<[u32]>>(positions: Vec<DVec3>, faces: &[F]) -> Self {
        let mut s = PolygonSoup::new();
        s.positions = positions;
        for f in faces {
            s.push_face(f.as_ref());
        }
        s
    }
    /// Append a face.
    pub fn push_face(&mut self, corners: &[u32]) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.corners.extend_from_slice(corners);
        self.offsets.push(self.corners.len() as u32);
    }
    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// Corners of face `i`.
    ///
    /// # Panics
    /// If `i >= num_faces()` or the offsets are malformed (a hand-made soup;
    /// [`Mesh::from_soup`] checks them first and refuses instead).
    pub fn face(&self, i: usize) -> &[u32] {
        &self.corners[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    fn face_source(&self, i: usize) -> Source {
        Source {
            path: self.path.clone(),
            line: self.face_lines.get(i).map(|&l| l as usize),
        }
    }
    fn vertex_source(&self, i: usize) -> Source {
        Source {
            path: self.path.clone(),
            line: self.vertex_lines.get(i).map(|&l| l as usize),
        }
    }
    /// Reverse the corner order of face `i`.
    ///
    /// # Panics
    /// As [`PolygonSoup::face`].
    pub fn flip_face(&mut self, i: usize) {
        let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        self.corners[a..b].reverse();
    }
}

/// How [`Mesh::from_soup`] treats its input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    /// Refuse any face that is not a quad (default true).
    pub require_quads: bool,
    /// Flip faces so that each component is consistently oriented, instead of
    /// refusing inconsistent orientation (default false).
    pub orient: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            require_quads: true,
            orient: false,
        }
    }
}

/// What construction did besides building.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Vertices referenced by no face, dropped.
    pub unused_vertices_dropped: usize,
    /// For each input vertex, its index in the mesh (`None` if dropped).
    pub vertex_remap: Vec<Option<u32>>,
    /// Faces reversed by orientation repair.
    pub faces_flipped: usize,
}

fn topo(at: Source, kind: TopologyError) -> MeshError {
    MeshError::Topology { at, kind }
}

impl Mesh {
    /// Build a pure-quad mesh from positions and quads (0-based indices).
    pub fn from_quads(positions: &[DVec3], quads: &[[u32; 4]]) -> Result<Mesh, MeshError> {
        let soup = PolygonSoup::from_faces(positions.to_vec(), quads);
        Mesh::from_soup(&soup, &BuildOptions::default()).map(|(m, _)| m)
    }
    /// Build a pure-quad mesh from single-precision positions.
    pub fn from_quads_f32(positions: &[Vec3], quads: &[[u32; 4]]) -> Result<Mesh, MeshError> {
        let p: Vec<DVec3> = positions.iter().map(|p| p.as_dvec3()).collect();
        Mesh::from_quads(&p, quads)
    }
    /// Build a polygon mesh (any arity >= 3) from positions and faces.
    pub fn from_polygons<F: AsRef<[u32]>>(
        positions: &[DVec3],
        faces: &[F],
    ) -> Result<Mesh, MeshError> {
        let soup = PolygonSoup::from_faces(positions.to_vec(), faces);
        let opts = BuildOptions {
            require_quads: false,
            orient: false,
        };
        Mesh::from_soup(&soup, &opts).map(|(m, _)| m)
    }

    /// Validate a polygon soup and build the half-edge mesh.
    ///
    /// Checks in passes and reports the first problem with its file and line:
    /// malformed soup offsets, no faces, non-finite coordinates (any vertex,
    /// used or not), then per face in input order its arity, index range and
    /// repeated vertices, then duplicate faces, edges on more than two faces,
    /// inconsistent orientation (or repairs it when `opts.orient`, failing
    /// with [`TopologyError::NonOrientable`]) and finally non-manifold
    /// vertices. Unused vertices are dropped and counted in the
    /// [`LoadReport`]. Never panics, whatever the soup holds.
    pub fn from_soup(
        soup: &PolygonSoup,
        opts: &BuildOptions,
    ) -> Result<(Mesh, LoadReport), MeshError> {
        check_soup(soup, opts)?;
        let nv_in = soup.positions.len();
        let mut edges = edge_table(soup)?;
        // Orientation: repair on request, else refuse.
        let mut report = LoadReport::default();
        let repaired;
        let soup = if opts.orient {
            let (s, flipped) = orient_soup(soup, &edges)?;
            report.faces_flipped = flipped;
            repaired = s;
            if flipped > 0 {
                // Number edges as the repaired file would: the result is the
                // mesh built from the repaired soup, id for id.
                edges = edge_table(&repaired)?;
            }
            &repaired
        } else {
            soup
        };
        let (mesh, remap) = assemble(soup, &edges.corner_edge, edges.edge_faces.len())?;
        report.unused_vertices_dropped = nv_in - mesh.num_vertices();
        report.vertex_remap = remap.iter().map(|&r| (r != INVALID).then_some(r)).collect();
        debug_assert!(mesh.check_connectivity().is_ok());
        Ok((mesh, report))
    }

    /// Builds the mesh of a soup whose edges the caller names, without finding them:
    /// `corner_keys[c]` (one per corner, in the order of `soup.corners`) is a key below
    /// `num_keys` (at most 16 per corner) of the edge from corner `c` to the next corner of
    /// its face, the same key for the (at most two) corners of one edge and another key for
    /// every other edge. An
    /// operator that makes the faces of a new mesh from a valid one (a split, whose new edges
    /// are halves of old edges and spokes of old faces) knows every edge's key by
    /// construction; [`Mesh::from_soup`] finds them by sorting. The mesh is
    /// [`Mesh::from_soup`]'s for the same soup, id for id (edges numbered in order of first
    /// use, each half-edge pair directed as first used), in one linear pass.
    ///
    /// The soup is checked as [`Mesh::from_soup`] checks it (with `require_quads`, and
    /// without orientation repair), except for duplicate faces; a key out of range or used
    /// for two different pairs of vertices is refused
    /// ([`TopologyError::EdgeKey`]), and the result is checked with
    /// [`Mesh::check_invariants`] (`require_quads`) or [`Mesh::check_connectivity`], a broken
    /// invariant refused as [`TopologyError::Invariant`] (two keys for one pair of vertices
    /// make a multi-edge, for instance). Never panics, whatever the soup and keys hold.
    pub fn from_keyed_soup(
        soup: &PolygonSoup,
        corner_keys: &[u32],
        num_keys: usize,
        require_quads: bool,
    ) -> Result<Mesh, MeshError> {
        let opts = BuildOptions {
            require_quads,
            orient: false,
        };
        check_soup_faces(soup, &opts)?;
        let nf = soup.num_faces();
        let n = soup.offsets[nf] as usize;
        // The key table is `num_keys` long: at most 16 keys per corner (a split needs 1).
        let bad = if corner_keys.len() != n {
            Some(corner_keys.len())
        } else {
            (num_keys > 16 * n).then_some(num_keys)
        };
        if let Some(count) = bad {
            return Err(topo(
                soup.face_source(0).at_line(None),
                TopologyError::EdgeKey {
                    face: 0,
                    key: count as u64,
                },
            ));
        }
        // Keys numbered in order of first use, as `edge_table` numbers edges.
        let mut edge_of = vec![INVALID; num_keys];
        let mut corner_edge = Vec::with_capacity(n);
        let mut ne = 0u32;
        for i in 0..nf {
            let (a, b) = (soup.offsets[i] as usize, soup.offsets[i + 1] as usize);
            for &key in &corner_keys[a..b] {
                let Some(slot) = edge_of.get_mut(key as usize) else {
                    return Err(topo(
                        soup.face_source(i),
                        TopologyError::EdgeKey {
                            face: i,
                            key: u64::from(key),
                        },
                    ));
                };
                if *slot == INVALID {
                    *slot = ne;
                    ne += 1;
                }
                corner_edge.push(*slot);
            }
        }
        drop(edge_of);
        let (mesh, _) = assemble(soup, &corner_edge, ne as usize)?;
        let checked = if require_quads {
            mesh.check_invariants()
        } else {
            mesh.check_connectivity()
        };
        checked.map_err(|v| {
            topo(
                soup.face_source(0).at_line(None),
                TopologyError::Invariant(v),
            )
        })?;
        Ok(mesh)
    }
}

/// The half-edge mesh of a checked soup from its corners' edges (`corner_edge[c]`: the
/// edge from corner `c` to the next corner of its face, `ne` edges numbered in order of first
/// use), with each input vertex's index in it ([`INVALID`] for one no face uses, dropped).
/// Refuses two corners of one edge that join different pairs of vertices
/// ([`TopologyError::EdgeKey`]; never for [`edge_table`]'s edges), inconsistent orientation,
/// a third face on an edge and non-manifold vertices.
fn assemble(
    soup: &PolygonSoup,
    corner_edge: &[u32],
    ne: usize,
) -> Result<(Mesh, Vec<u32>), MeshError> {
    let nf = soup.num_faces();
    let nv_in = soup.positions.len();
    // Drop unused vertices (corners past the last face belong to none).
    let mut remap = vec![INVALID; nv_in];
    for &c in &soup.corners[..soup.offsets[nf] as usize] {
        remap[c as usize] = 0;
    }
    let mut positions = Vec::with_capacity(nv_in);
    for (i, r) in remap.iter_mut().enumerate() {
        if *r == 0 {
            *r = positions.len() as u32;
            positions.push(soup.positions[i]);
        }
    }
    let nv = positions.len();
    let mut he_vertex = vec![INVALID; 2 * ne];
    let mut he_face = vec![INVALID; 2 * ne];
    let mut he_next = vec![INVALID; 2 * ne];
    let mut he_prev = vec![INVALID; 2 * ne];
    let mut f_he = Vec::with_capacity(nf);
    // Which face first claimed each directed half-edge (for error messages).
    let mut corner_he: Vec<u32> = Vec::with_capacity(soup.corners.len());
    for i in 0..nf {
        let f = soup.face(i);
        let first_he = corner_he.len();
        let base = soup.offsets[i] as usize;
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            let e = corner_edge[base + k];
            let (ra, rb) = (remap[a as usize], remap[b as usize]);
            // Half-edge 2e runs in the direction first seen.
            let (head, tail) = (he_vertex[2 * e as usize], he_vertex[2 * e as usize + 1]);
            let h = if head == INVALID {
                he_vertex[2 * e as usize] = rb;
                he_vertex[2 * e as usize + 1] = ra;
                2 * e
            } else if (head, tail) == (rb, ra) {
                2 * e
            } else if (head, tail) == (ra, rb) {
                2 * e + 1
            } else {
                // Another pair of vertices on the same edge: a caller's key (never edge_table's).
                return Err(topo(
                    soup.face_source(i),
                    TopologyError::EdgeKey {
                        face: i,
                        key: u64::from(e),
                    },
                ));
            };
            if he_face[h as usize] != INVALID {
                return Err(topo(
                    soup.face_source(i),
                    TopologyError::InconsistentOrientation {
                        a: a as usize,
                        b: b as usize,
                        first: he_face[h as usize] as usize,
                        face: i,
                    },
                ));
            }
            he_face[h as usize] = i as u32;
            corner_he.push(h);
        }
        let hs = &corner_he[first_he..];
        for k in 0..hs.len() {
            let (h, n) = (hs[k], hs[(k + 1) % hs.len()]);
            he_next[h as usize] = n;
            he_prev[n as usize] = h;
        }
        f_he.push(hs[0]);
    }
    // Boundary half-edges: link each to the unique outgoing boundary
    // half-edge at its head; more than one means several fans.
    let mut v_bnd_out = vec![INVALID; nv];
    for h in 0..2 * ne {
        if he_face[h] == INVALID {
            let tail = he_vertex[h ^ 1] as usize;
            if v_bnd_out[tail] != INVALID {
                let vin = original_vertex(&remap, tail);
                return Err(topo(
                    soup.vertex_source(vin),
                    TopologyError::NonManifoldVertex {
                        vertex: vin,
                        fans: count_fans(&he_vertex, &he_face, &he_prev, tail),
                    },
                ));
            }
            v_bnd_out[tail] = h as u32;
        }
    }
    for h in 0..2 * ne {
        if he_face[h] == INVALID {
            let n = v_bnd_out[he_vertex[h] as usize];
            he_next[h] = n;
            he_prev[n as usize] = h as u32;
        }
    }
    // Vertex half-edges: boundary one when there is one.
    let mut v_he = vec![INVALID; nv];
    let mut degree = vec![0u32; nv];
    for h in 0..2 * ne {
        let tail = he_vertex[h ^ 1] as usize;
        degree[tail] += 1;
        if v_he[tail] == INVALID {
            v_he[tail] = h as u32;
        }
    }
    for v in 0..nv {
        if v_bnd_out[v] != INVALID {
            v_he[v] = v_bnd_out[v];
        }
    }
    // Single fan: circulating from v_he must reach every outgoing half-edge.
    for v in 0..nv {
        let start = v_he[v];
        let mut h = start;
        let mut n = 0u32;
        loop {
            n += 1;
            h = he_prev[h as usize] ^ 1;
            if h == start || n > degree[v] {
                break;
            }
        }
        if n != degree[v] {
            let vin = original_vertex(&remap, v);
            return Err(topo(
                soup.vertex_source(vin),
                TopologyError::NonManifoldVertex {
                    vertex: vin,
                    fans: count_fans(&he_vertex, &he_face, &he_prev, v).max(2),
                },
            ));
        }
    }
    let mesh =
        Mesh::from_compact_arrays(positions, v_he, he_next, he_prev, he_vertex, he_face, f_he);
    Ok((mesh, remap))
}

/// What [`Mesh::from_soup`] checks before building: [`check_soup_faces`], and no duplicate
/// face.
fn check_soup(soup: &PolygonSoup, opts: &BuildOptions) -> Result<(), MeshError> {
    check_soup_faces(soup, opts)?;
    // Duplicate faces (same corner set, any rotation or orientation).
    if let Some((face, first)) = duplicate_face(soup) {
        return Err(topo(
            soup.face_source(face),
            TopologyError::DuplicateFace { face, first },
        ));
    }
    Ok(())
}

/// The offsets, the vertex count, finite coordinates and each face (arity, indices in
/// range, no repeated corner; quads when required).
fn check_soup_faces(soup: &PolygonSoup, opts: &BuildOptions) -> Result<(), MeshError> {
    let nf = soup.num_faces();
    let nv_in = soup.positions.len();
    // The soup's fields are public: check the offsets before slicing.
    if let Some(&first) = soup.offsets.first()
        && first != 0
    {
        return Err(topo(
            soup.face_source(0),
            TopologyError::BadFaceOffsets { face: 0 },
        ));
    }
    for i in 0..nf {
        let (a, b) = (soup.offsets[i], soup.offsets[i + 1]);
        if a > b || b as usize > soup.corners.len() {
            return Err(topo(
                soup.face_source(i),
                TopologyError::BadFaceOffsets { face: i },
            ));
        }
    }
    if nv_in >= INVALID as usize {
        return Err(topo(
            soup.face_source(0).at_line(None),
            TopologyError::TooManyVertices { count: nv_in },
        ));
    }
    if nf == 0 {
        return Err(topo(
            soup.face_source(0).at_line(None),
            TopologyError::NoFaces,
        ));
    }
    for (i, p) in soup.positions.iter().enumerate() {
        if !p.is_finite() {
            return Err(topo(
                soup.vertex_source(i),
                TopologyError::NonFiniteCoordinate { vertex: i },
            ));
        }
    }
    // Per-face checks.
    for i in 0..nf {
        let f = soup.face(i);
        if opts.require_quads && f.len() != 4 {
            return Err(topo(
                soup.face_source(i),
                TopologyError::NonQuadFace {
                    face: i,
                    arity: f.len(),
                },
            ));
        }
        if f.len() < 3 {
            return Err(topo(
                soup.face_source(i),
                TopologyError::FaceTooSmall {
                    face: i,
                    arity: f.len(),
                },
            ));
        }
        for &c in f {
            if c as usize >= nv_in {
                return Err(topo(
                    soup.face_source(i),
                    TopologyError::IndexOutOfRange {
                        face: i,
                        index: c as u64,
                        vertex_count: nv_in,
                    },
                ));
            }
        }
        if let Some(c) = repeated_corner(f) {
            return Err(topo(
                soup.face_source(i),
                TopologyError::RepeatedVertex {
                    face: i,
                    vertex: c as usize,
                },
            ));
        }
    }
    Ok(())
}

/// The undirected edges of a soup.
struct EdgeTable {
    /// Per face corner (by position in `soup.corners`): the edge from it to
    /// the next corner of its face, numbered in order of first use.
    corner_edge: Vec<u32>,
    /// The (at most two) faces of each edge, in order of use.
    edge_faces: Vec<[u32; 2]>,
}

/// Items `0..n` grouped by a vertex key below `nv` (a counting sort, stable):
/// the items in key order, and each key's range in it (`nv + 1` offsets).
fn group_by_vertex(n: usize, nv: usize, key: impl Fn(usize) -> u32) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; nv + 1];
    for i in 0..n {
        start[key(i) as usize + 1] += 1;
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut cursor = start.clone();
    let mut items = vec![0u32; n];
    for i in 0..n {
        let k = key(i) as usize;
        items[cursor[k] as usize] = i as u32;
        cursor[k] += 1;
    }
    (items, start)
}

/// The [`EdgeTable`] of a soup whose offsets and corners are checked and
/// which has a face. Refuses an edge on a third face. The corners are grouped
/// by the edge's smaller vertex (a counting sort), then sorted by the larger
/// one within each group: no hashing, `O(n log d)` for `n` corners of largest
/// valence `d`, whatever the file holds.
fn edge_table(soup: &PolygonSoup) -> Result<EdgeTable, MeshError> {
    let nf = soup.num_faces();
    let n = soup.offsets[nf] as usize;
    // Per corner, the other end of the edge leaving it.
    let mut next = vec![0u32; n];
    for i in 0..nf {
        let (a, b) = (soup.offsets[i] as usize, soup.offsets[i + 1] as usize);
        for (c, slot) in next[a..b].iter_mut().enumerate() {
            *slot = soup.corners[if a + c + 1 == b { a } else { a + c + 1 }];
        }
    }
    let lo = |c: usize| soup.corners[c].min(next[c]);
    let hi = |c: usize| soup.corners[c].max(next[c]);
    let (mut by_lo, start) = group_by_vertex(n, soup.positions.len(), lo);
    // Per corner, the first corner (lowest position) with the same edge.
    let mut first_use = vec![0u32; n];
    for w in start.windows(2) {
        let group = &mut by_lo[w[0] as usize..w[1] as usize];
        // Stable: corners of one edge stay in position order.
        group.sort_by_key(|&c| hi(c as usize));
        let mut first = 0;
        for (j, &c) in group.iter().enumerate() {
            if j == 0 || hi(group[j - 1] as usize) != hi(c as usize) {
                first = c;
            }
            first_use[c as usize] = first;
        }
    }
    drop(by_lo);
    let mut corner_edge = vec![INVALID; n];
    let mut edge_faces: Vec<[u32; 2]> = Vec::with_capacity(n / 2 + 1);
    for i in 0..nf {
        let (a, b) = (soup.offsets[i] as usize, soup.offsets[i + 1] as usize);
        for c in a..b {
            let first = first_use[c] as usize;
            // `first <= c`: its edge is numbered already when it is another corner.
            let e = if first == c {
                edge_faces.push([INVALID, INVALID]);
                (edge_faces.len() - 1) as u32
            } else {
                corner_edge[first]
            };
            corner_edge[c] = e;
            let slot = &mut edge_faces[e as usize];
            if slot[0] == INVALID {
                slot[0] = i as u32;
            } else if slot[1] == INVALID {
                slot[1] = i as u32;
            } else {
                return Err(topo(
                    soup.face_source(i),
                    TopologyError::NonManifoldEdge {
                        a: soup.corners[c] as usize,
                        b: next[c] as usize,
                        face: i,
                    },
                ));
            }
        }
    }
    Ok(EdgeTable {
        corner_edge,
        edge_faces,
    })
}

/// The first face (in order) whose corner set equals an earlier face's, with
/// that earlier face: `(face, first)`. The faces are grouped by their
/// smallest corner (a counting sort), then compared within each group: no
/// hashing, no allocation per face.
fn duplicate_face(soup: &PolygonSoup) -> Option<(usize, usize)> {
    let nf = soup.num_faces();
    let mut sorted = soup.corners[..soup.offsets[nf] as usize].to_vec();
    for i in 0..nf {
        sorted[soup.offsets[i] as usize..soup.offsets[i + 1] as usize].sort_unstable();
    }
    let key = |i: u32| {
        let i = i as usize;
        &sorted[soup.offsets[i] as usize..soup.offsets[i + 1] as usize]
    };
    // Faces have at least three corners here.
    let (mut by_min, start) = group_by_vertex(nf, soup.positions.len(), |i| key(i as u32)[0]);
    // In each run of equal sets the first is the lowest face and the second
    // the first duplicate found in face order; report the earliest of those.
    let mut found: Option<(usize, usize)> = None;
    for w in start.windows(2) {
        let group = &mut by_min[w[0] as usize..w[1] as usize];
        if group.len() < 2 {
            continue;
        }
        // Stable: equal sets stay in face order.
        group.sort_by(|&x, &y| key(x).cmp(key(y)));
        for run in group.chunk_by(|&x, &y| key(x) == key(y)) {
            if let [first, face, ..] = *run {
                let (face, first) = (face as usize, first as usize);
                if found.is_none_or(|(f, _)| face < f) {
                    found = Some((face, first));
                }
            }
        }
    }
    found
}

/// The first corner (in face order) that occurs earlier in the face too.
/// Quadratic for small faces, sorting for large ones (a hostile file may hold
/// one face with millions of corners).
fn repeated_corner(f: &[u32]) -> Option<u32> {
    if f.len() <= 16 {
        return f
            .iter()
            .enumerate()
            .find(|&(k, c)| f[..k].contains(c))
            .map(|(_, &c)| c);
    }
    let mut sorted: Vec<(u32, usize)> = f.iter().copied().zip(0..).collect();
    sorted.sort_unstable();
    // For each repeated value, its second occurrence; report the earliest.
    sorted
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| w[1])
        .min_by_key(|&(_, k)| k)
        .map(|(c, _)| c)
}

fn original_vertex(remap: &[u32], v: usize) -> usize {
    remap.iter().position(|&r| r as usize == v).unwrap_or(v)
}

/// Count the fans around vertex `v` (for error messages): the connected
/// components of its outgoing half-edges, where a face corner at `v` joins
/// the outgoing half-edge `h` of that face to `twin(prev(h))`. Linear in the
/// number of half-edges (a hostile file may hold a vertex of huge valence).
fn count_fans(he_vertex: &[u32], he_face: &[u32], he_prev: &[u32], v: usize) -> usize {
    let outgoing: Vec<u32> = (0..he_vertex.len() as u32)
        .filter(|&h| he_vertex[(h ^ 1) as usize] as usize == v)
        .collect();
    let local: HashMap<u32, usize> = outgoing.iter().enumerate().map(|(k, &h)| (h, k)).collect();
    let mut parent: Vec<usize> = (0..outgoing.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut fans = outgoing.len();
    for (k, &h) in outgoing.iter().enumerate() {
        if he_face[h as usize] == INVALID || he_prev[h as usize] == INVALID {
            continue;
        }
        let Some(&j) = local.get(&(he_prev[h as usize] ^ 1)) else {
            continue;
        };
        let (rk, rj) = (find(&mut parent, k), find(&mut parent, j));
        if rk != rj {
            parent[rk] = rj;
            fans -= 1;
        }
    }
    fans
}

/// Flip faces so every component agrees in orientation (breadth-first over
/// shared edges). Fails on a non-orientable component.
fn orient_soup(soup: &PolygonSoup, edges: &EdgeTable) -> Result<(PolygonSoup, usize), MeshError> {
    let (corner_edge, edge_faces) = (&edges.corner_edge, &edges.edge_faces);
    let nf = soup.num_faces();
    // state: 0 unvisited, 1 keep, 2 flip
    let mut state = vec![0u8; nf];
    let mut out = soup.clone();
    let mut flipped = 0;
    let mut queue = std::collections::VecDeque::new();
    // Whether the face in each slot of `edge_faces` runs the edge from its
    // smaller vertex to its larger one (as given, before flips): one pass,
    // so that a face's direction on an edge costs O(1) and not its arity (a
    // scan of a 100k-corner face per neighbour made reading it quadratic).
    // A face is on an edge at most once (repeated corners are refused).
    let slot = |e: usize, f: usize| usize::from(edge_faces[e][0] as usize != f);
    let mut up = vec![[false; 2]; edge_faces.len()];
    for f in 0..nf {
        let c = soup.face(f);
        let base = soup.offsets[f] as usize;
        for k in 0..c.len() {
            let (a, b) = (c[k], c[(k + 1) % c.len()]);
            let e = corner_edge[base + k] as usize;
            up[e][slot(e, f)] = a < b;
        }
    }
    // does face f traverse a -> b on edge e (as given, before flips)?
    let runs = |f: usize, e: usize, a: u32, b: u32| up[e][slot(e, f)] == (a < b);
    for seed in 0..nf {
        if state[seed] != 0 {
            continue;
        }
        state[seed] = 1;
        queue.push_back(seed);
        while let Some(f) = queue.pop_front() {
            let c = soup.face(f);
            let base = soup.offsets[f] as usize;
            for k in 0..c.len() {
                let (a, b) = (c[k], c[(k + 1) % c.len()]);
                let e = corner_edge[base + k] as usize;
                let g = if edge_faces[e][0] as usize == f {
                    edge_faces[e][1]
                } else {
                    edge_faces[e][0]
                };
                if g == INVALID {
                    continue;
                }
                let g = g as usize;
                // f's effective direction on this edge
                let f_runs_ab = state[f] == 1;
                // g agrees when it runs the edge the other way (effectively)
                let g_runs_ab_raw = runs(g, e, a, b);
                let want_flip_g = g_runs_ab_raw == f_runs_ab;
                let want = if want_flip_g { 2 } else { 1 };
                if state[g] == 0 {
                    state[g] = want;
                    queue.push_back(g);
                } else if state[g] != want {
                    return Err(topo(
                        soup.face_source(g),
                        TopologyError::NonOrientable { face: g },
                    ));
                }
            }
        }
    }
    for (f, &s) in state.iter().enumerate() {
        if s == 2 {
            out.flip_face(f);
            flipped += 1;
        }
    }
    Ok((out, flipped))
}
