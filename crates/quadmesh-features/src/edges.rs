//! Features and stencil of every edge of a mesh, in one pass.

use glam::DVec3;
use quadmesh_core::{EdgeId, HalfedgeId, Mesh};
use rayon::prelude::*;

use crate::geometry::{self, EdgePoints};
use crate::{NUM_FEATURES, STENCIL_WIDTH};

/// Total edges below which [`compute_batch`] stays on the calling thread.
const PARALLEL_MIN_EDGES: usize = 8_192;

/// Everything the network sees of one mesh: the `E x 7` features and the
/// `E x 6` neighbour stencil, row `i` belonging to the `i`-th edge of
/// [`Mesh::edges`].
///
/// Build with [`compute`], refresh in place with [`compute_into`]. On a
/// compact mesh row `i` is edge `EdgeId::index() == i`; on a mesh with
/// deleted slots it is the dense rank of the edge among the live ones.
#[derive(Clone, Debug, Default)]
pub struct EdgeData {
    /// `num_edges x 7`, row-major: `[dihedral, angle x 4 ascending, ratio x 2
    /// ascending]` per edge.
    pub features: Vec<f32>,
    /// `num_edges x 6`, row-major: the rows of the neighbours `(a, b, c, d,
    /// f, g)` per edge, `-1` where there is none (`d, f, g` of a boundary edge).
    pub stencil: Vec<i32>,
    /// Number of edges (rows).
    pub num_edges: usize,
    /// Number of boundary edges among them.
    pub boundary_edges: usize,
    /// Reusable per-element scratch of [`compute_into`].
    scratch: Scratch,
}

/// Per-face quantities shared by the edges of a face, computed once per
/// face: corner angles and diagonal lengths per half-edge, normals per face.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Dense rank of each edge slot (only filled for non-compact meshes).
    rank: Vec<u32>,
    /// Inner angle at `head(h)` in `face(h)`, per half-edge slot.
    corner: Vec<f64>,
    /// `|head(h) - head(next²(h))|`, the diagonal leaving `head(h)`, per
    /// half-edge slot.
    diagonal: Vec<f64>,
    /// Twice the vector area, per face slot.
    normal: Vec<DVec3>,
}

impl PartialEq for EdgeData {
    fn eq(&self, other: &Self) -> bool {
        self.features == other.features
            && self.stencil == other.stencil
            && self.num_edges == other.num_edges
            && self.boundary_edges == other.boundary_edges
    }
}

/// Minimum, mean and maximum of one feature channel over a mesh's edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelSummary {
    /// Smallest value.
    pub min: f32,
    /// Mean value (accumulated in `f64`).
    pub mean: f32,
    /// Largest value.
    pub max: f32,
}

impl EdgeData {
    /// The feature row of edge row `i`, or `None` if out of range.
    pub fn features_of(&self, i: usize) -> Option<&[f32; NUM_FEATURES]> {
        self.features.as_chunks::<NUM_FEATURES>().0.get(i)
    }

    /// The stencil row of edge row `i` (`-1` for missing), or `None` if out
    /// of range.
    pub fn stencil_of(&self, i: usize) -> Option<&[i32; STENCIL_WIDTH]> {
        self.stencil.as_chunks::<STENCIL_WIDTH>().0.get(i)
    }

    /// The neighbours of edge row `i` as row indices, `None` where missing.
    pub fn neighbours_of(&self, i: usize) -> Option<[Option<usize>; STENCIL_WIDTH]> {
        self.stencil_of(i)
            .map(|row| row.map(|n| usize::try_from(n).ok()))
    }

    /// Per-channel minimum, mean and maximum (`None` for a mesh without edges).
    pub fn channel_summary(&self) -> Option<[ChannelSummary; NUM_FEATURES]> {
        let rows = self.features.as_chunks::<NUM_FEATURES>().0;
        let first = rows.first()?;
        let mut min = *first;
        let mut max = *first;
        let mut sum = [0f64; NUM_FEATURES];
        for row in rows {
            for k in 0..NUM_FEATURES {
                min[k] = min[k].min(row[k]);
                max[k] = max[k].max(row[k]);
                sum[k] += f64::from(row[k]);
            }
        }
        let n = rows.len() as f64;
        Some(std::array::from_fn(|k| ChannelSummary {
            min: min[k],
            mean: (sum[k] / n) as f32,
            max: max[k],
        }))
    }
}

/// Features and stencil of every edge of `mesh` (see [`EdgeData`]).
pub fn compute(mesh: &Mesh) -> EdgeData {
    let mut out = EdgeData::default();
    compute_into(mesh, &mut out);
    out
}

/// Like [`compute`], reusing the buffers of `out` (no allocation once they
/// are large enough: pooling calls this after every layer).
///
/// One pass over the live edges: for each, the half-edge `h =
/// Mesh::edge_face_halfedge(e)` and its twin give the six points of the
/// features and the six neighbours of the stencil. No hashing; a non-compact
/// mesh costs one extra linear pass to rank its edge slots.
pub fn compute_into(mesh: &Mesh, out: &mut EdgeData) {
    let ne = mesh.num_edges();
    // Edge rows are stored as i32 in the stencil; a mesh with 2^31 edges would
    // need hundreds of GB and cannot be loaded.
    debug_assert!(ne <= i32::MAX as usize);
    out.num_edges = ne;
    out.features.clear();
    out.features.resize(ne * NUM_FEATURES, 0.0);
    out.stencil.clear();
    out.stencil.resize(ne * STENCIL_WIDTH, -1);
    let compact = mesh.is_compact();
    let scratch = &mut out.scratch;
    if !compact {
        scratch.rank.clear();
        scratch.rank.resize(mesh.edge_capacity(), u32::MAX);
        for (r, e) in mesh.edges().enumerate() {
            scratch.rank[e.index()] = r as u32;
        }
    }
    let quads = face_pass(mesh, scratch);
    let Scratch {
        rank,
        corner,
        diagonal,
        normal,
    } = &*scratch;
    let row_of = |e: EdgeId| -> i32 {
        if compact {
            e.index() as i32
        } else {
            rank[e.index()] as i32
        }
    };
    let mut boundary = 0;
    let rows = mesh
        .edges()
        .zip(out.features.chunks_exact_mut(NUM_FEATURES))
        .zip(out.stencil.chunks_exact_mut(STENCIL_WIDTH));
    for ((e, frow), srow) in rows {
        let h = mesh.edge_face_halfedge(e);
        let t = h.twin();
        let n = mesh.next(h);
        let nn = mesh.next(n);
        let p = mesh.prev(h);
        srow[0] = row_of(n.edge());
        srow[1] = row_of(nn.edge());
        srow[2] = row_of(p.edge());
        let fa = mesh.face_of(h);
        let fb = mesh.face_of(t);
        if fb.is_none() {
            boundary += 1;
        }
        if !quads {
            frow.copy_from_slice(&geometry::features(&gather(mesh, h).0));
            if fb.is_some() {
                let nt = mesh.next(t);
                srow[3] = row_of(nt.edge());
                srow[4] = row_of(mesh.next(nt).edge());
                srow[5] = row_of(mesh.prev(t).edge());
            }
            continue;
        }
        // The same arithmetic as `geometry::features`, read from the face
        // pass: p2 = head(n), p3 = head(nn), p4 = head(nt), p5 = head(nnt).
        let a_angles = [corner[n.index()], corner[nn.index()]];
        let ra = geometry::ratio(diagonal[h.index()], diagonal[n.index()]);
        let row = match (fa, fb) {
            (Some(fa), Some(fb)) => {
                let nt = mesh.next(t);
                let nnt = mesh.next(nt);
                srow[3] = row_of(nt.edge());
                srow[4] = row_of(nnt.edge());
                srow[5] = row_of(mesh.prev(t).edge());
                let rb = geometry::ratio(diagonal[t.index()], diagonal[nt.index()]);
                geometry::assemble(
                    geometry::dihedral(normal[fa.index()], normal[fb.index()]),
                    [
                        a_angles[0],
                        a_angles[1],
                        corner[nt.index()],
                        corner[nnt.index()],
                    ],
                    [ra, rb],
                )
            }
            _ => geometry::assemble_boundary(a_angles, ra),
        };
        frow.copy_from_slice(&row);
    }
    out.boundary_edges = boundary;
}

/// The stencil alone (no features), written into `out` (`6 * E` entries,
/// `-1` for a missing neighbour), in the same edge order and with the same
/// values as [`compute`]'s. For pooled meshes, whose features come from the
/// network rather than from geometry.
pub fn stencil_into(mesh: &Mesh, out: &mut Vec<i32>) {
    out.clear();
    out.reserve(mesh.num_edges() * STENCIL_WIDTH);
    let compact = mesh.is_compact();
    let mut rank = Vec::new();
    if !compact {
        rank.resize(mesh.edge_capacity(), u32::MAX);
        for (r, e) in mesh.edges().enumerate() {
            rank[e.index()] = r as u32;
        }
    }
    let row_of = |e: EdgeId| -> i32 {
        if compact {
            e.index() as i32
        } else {
            rank[e.index()] as i32
        }
    };
    for e in mesh.edges() {
        let h = mesh.edge_face_halfedge(e);
        let t = h.twin();
        let n = mesh.next(h);
        out.extend([
            row_of(n.edge()),
            row_of(mesh.next(n).edge()),
            row_of(mesh.prev(h).edge()),
        ]);
        if mesh.is_boundary_halfedge(t) {
            out.extend([-1, -1, -1]);
        } else {
            let nt = mesh.next(t);
            out.extend([
                row_of(nt.edge()),
                row_of(mesh.next(nt).edge()),
                row_of(mesh.prev(t).edge()),
            ]);
        }
    }
}

/// Fill the per-face scratch; `false` (and scratch unusable) if some face is
/// not a quad, in which case every edge is computed directly.
fn face_pass(mesh: &Mesh, s: &mut Scratch) -> bool {
    s.corner.clear();
    s.corner.resize(mesh.halfedge_capacity(), 0.0);
    s.diagonal.clear();
    s.diagonal.resize(mesh.halfedge_capacity(), 0.0);
    s.normal.clear();
    s.normal.resize(mesh.face_capacity(), DVec3::ZERO);
    for f in mesh.faces() {
        let h0 = mesh.face_halfedge(f);
        let h1 = mesh.next(h0);
        let h2 = mesh.next(h1);
        let h3 = mesh.next(h2);
        if mesh.next(h3) != h0 {
            return false;
        }
        let hs = [h0, h1, h2, h3];
        let q = [
            mesh.position(mesh.head(h0)),
            mesh.position(mesh.head(h1)),
            mesh.position(mesh.head(h2)),
            mesh.position(mesh.head(h3)),
        ];
        // h_i runs q[i-1] -> q[i]: the corner at q[i] lies between q[i-1] and q[i+1].
        for i in 0..4 {
            s.corner[hs[i].index()] = geometry::corner(q[i], q[(i + 3) % 4], q[(i + 1) % 4]);
        }
        let d02 = (q[0] - q[2]).length();
        let d13 = (q[1] - q[3]).length();
        s.diagonal[h0.index()] = d02;
        s.diagonal[h2.index()] = d02;
        s.diagonal[h1.index()] = d13;
        s.diagonal[h3.index()] = d13;
        // The loop is q3 -> q0 -> q1 -> q2.
        s.normal[f.index()] = geometry::quad_normal(q[3], q[0], q[1], q[2]);
    }
    true
}

/// [`compute`] for many meshes, in parallel (rayon) when the batch holds
/// enough edges for that to pay; results in input order.
pub fn compute_batch(meshes: &[&Mesh]) -> Vec<EdgeData> {
    let mut out = Vec::new();
    compute_batch_into(meshes, &mut out);
    out
}

/// [`compute_batch`] reusing the buffers of `out` (resized to `meshes.len()`).
pub fn compute_batch_into(meshes: &[&Mesh], out: &mut Vec<EdgeData>) {
    out.resize_with(meshes.len(), EdgeData::default);
    let total: usize = meshes.iter().map(|m| m.num_edges()).sum();
    if meshes.len() > 1 && total >= PARALLEL_MIN_EDGES {
        out.par_iter_mut()
            .zip(meshes.par_iter())
            .for_each(|(d, m)| compute_into(m, d));
    } else {
        for (d, m) in out.iter_mut().zip(meshes) {
            compute_into(m, d);
        }
    }
}

/// The 7 features of the edge of `h`, taking `h` as the reference half-edge
/// (face A is `h`'s face). If `h` is a boundary half-edge its twin is used,
/// so the result is the row [`compute`] gives that edge. For an interior
/// edge both half-edges give the same row.
pub fn edge_features(mesh: &Mesh, h: HalfedgeId) -> [f32; NUM_FEATURES] {
    let h = face_side(mesh, h);
    geometry::features(&gather(mesh, h).0)
}

/// The neighbours `(a, b, c, d, f, g)` of the edge of `h` with `h` as the
/// reference half-edge: `[next(h), next²(h), prev(h), next(t), next²(t),
/// prev(t)]` with `t = twin(h)`, `None` for the side of a boundary
/// half-edge. If `h` itself is a boundary half-edge its twin is used.
/// Swapping `h` for `t` on an interior edge exchanges `(a, b, c)` and
/// `(d, f, g)`.
pub fn edge_neighbours(mesh: &Mesh, h: HalfedgeId) -> [Option<EdgeId>; STENCIL_WIDTH] {
    gather(mesh, face_side(mesh, h)).1
}

fn face_side(mesh: &Mesh, h: HalfedgeId) -> HalfedgeId {
    if mesh.is_boundary_halfedge(h) {
        h.twin()
    } else {
        h
    }
}

/// The six points and six neighbours around the edge of `h` (`h` has a face).
#[inline]
fn gather(mesh: &Mesh, h: HalfedgeId) -> (EdgePoints, [Option<EdgeId>; STENCIL_WIDTH]) {
    let pos = |v| -> DVec3 { mesh.position(v) };
    let t = h.twin();
    let n = mesh.next(h);
    let p = mesh.prev(h);
    let nn = mesh.next(n);
    let points_a = (
        pos(mesh.head(h)),
        pos(mesh.head(t)),
        pos(mesh.head(n)),
        pos(mesh.tail(p)),
    );
    let (b, side_b) = if mesh.is_boundary_halfedge(t) {
        (None, [None; 3])
    } else {
        let nt = mesh.next(t);
        let pt = mesh.prev(t);
        let nnt = mesh.next(nt);
        (
            Some((pos(mesh.head(nt)), pos(mesh.tail(pt)))),
            [Some(nt.edge()), Some(nnt.edge()), Some(pt.edge())],
        )
    };
    let points = EdgePoints {
        p0: points_a.0,
        p1: points_a.1,
        p2: points_a.2,
        p3: points_a.3,
        b,
    };
    (
        points,
        [
            Some(n.edge()),
            Some(nn.edge()),
            Some(p.edge()),
            side_b[0],
            side_b[1],
            side_b[2],
        ],
    )
}
