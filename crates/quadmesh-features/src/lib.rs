//! # quadmesh-features: everything the network sees of a quad mesh
//!
//! Per edge, 7 geometric features (QuadMeshCNN, paper section 3.1, eq. 3-7)
//! and the 6-neighbour convolution stencil, computed from
//! [`quadmesh_core::Mesh`] in one pass, with no ML dependency:
//!
//! ```
//! # use quadmesh_core::{DVec3, Mesh};
//! let p = [[0., 0.], [1., 0.], [2., 0.], [0., 1.], [1., 1.], [2., 1.]]
//!     .map(|[x, y]| DVec3::new(x, y, 0.0));
//! let mesh = Mesh::from_quads(&p, &[[0, 1, 4, 3], [1, 2, 5, 4]]).unwrap();
//! let data = quadmesh_features::compute(&mesh);
//! assert_eq!(data.features.len(), 7 * mesh.num_edges()); // E x 7, row-major
//! assert_eq!(data.stencil.len(), 6 * mesh.num_edges()); // E x 6, -1 = none
//! assert_eq!(data.boundary_edges, 6);
//! ```
//!
//! ## Edge order
//! Row `i` of every array (and column `i` of every later tensor) is the
//! `i`-th edge of [`Mesh::edges`](quadmesh_core::Mesh::edges), i.e. edges in
//! increasing index order. On a compact mesh that is `EdgeId::index()`; on a
//! mesh with deleted slots (during pooling) it is the dense rank of the edge
//! among the live ones, the index it gets after `Mesh::compact`.
//!
//! ## Points
//! For edge `e` let `h = Mesh::edge_face_halfedge(e)` (side 0 unless that
//! side is boundary) and `t = twin(h)`. Then (all from `next`/`prev`)
//! `p0 = head(h)`, `p1 = tail(h)`, `p2 = head(next(h))` (adjacent to `p0`),
//! `p3 = tail(prev(h))` (adjacent to `p1`), `p4 = head(next(t))` (adjacent
//! to `p1`), `p5 = tail(prev(t))` (adjacent to `p0`). Face A is
//! `p1 -> p0 -> p2 -> p3`, face B is `p0 -> p1 -> p4 -> p5`.
//!
//! ## Features (channel order)
//! - Channel 0, **dihedral**: `pi` minus the angle between the normals of A and B (the
//!   reference convention: a flat edge gives `pi`, a cube edge `pi / 2`, a
//!   knife edge near 0). Each normal is the quad's vector area, the cross
//!   product of its diagonals (`(p2 - p1) x (p3 - p0)` for A); for a planar
//!   quad this is the corner normal the original uses, for a non-planar one
//!   it is the average plane and does not depend on one corner.
//! - Channels 1-4, **inner angles** at the four corners not on `e` (`p2`, `p3` of A,
//!   `p4`, `p5` of B), each between the corner's two sides in its face,
//!   sorted ascending together.
//! - Channels 5-6, **diagonal ratios** `rA = |p0 - p3| / |p1 - p2|` and
//!   `rB = |p1 - p5| / |p0 - p4|` (the diagonal leaving `head` over the one
//!   leaving `tail` in each face), sorted ascending, clamped to
//!   `[1 / RATIO_MAX, RATIO_MAX]`.
//!
//! Sorting removes the order ambiguity, so both half-edges of an interior
//! edge give the same row ([`edge_features`]). Angles are computed as
//! `atan2(|u x v|, u . v)` on unnormalised vectors and ratios as quotients
//! of lengths, all in `f64`, so the features are exactly invariant (up to
//! rounding) to translation, rotation, reflection, uniform scale, vertex
//! relabelling, face order and each face's starting corner.
//!
//! **Difference from the original.** The Python code normalises vectors as
//! `v / (|v| + 0.1)`, which makes every feature depend on the mesh's absolute
//! size (a flat edge of a cube of size 2 reads 1.6 instead of `pi`). Nothing
//! here adds a constant to a length; there is no normalisation step to get
//! wrong. Its statistics also counted zero padding; [`NormAccumulator`] sees
//! only real rows.
//!
//! ## Boundary edges
//! A boundary edge has only face A. Its face B is taken as the mirror image
//! of A across `e`: dihedral `pi` (the surface continues flat), angles
//! `[a1, a2, a1, a2]` sorted, ratios `[rA, rA]`. The original also reuses face
//! A, but by substituting `p4 := p2, p5 := p3`, which makes its `rB` a ratio
//! of two sides rather than diagonals; the mirror keeps every channel's
//! meaning. The stencil of a boundary edge has `d, f, g = -1`.
//!
//! ## Degenerate geometry
//! Degenerate measurements read as those of a flat square, so the output is
//! always finite: a zero normal (zero-area quad) gives dihedral `pi`
//! ([`DEGENERATE_DIHEDRAL`]), a zero-length side at a corner gives angle
//! `pi / 2` ([`DEGENERATE_ANGLE`]), a zero-length diagonal gives ratio 1
//! ([`DEGENERATE_RATIO`]); any other ratio is clamped to `RATIO_MAX`. Only
//! exactly-zero vectors count as degenerate (a test that is itself scale
//! invariant). A non-quad face (polygon meshes are allowed by the core) is
//! read through the same `next`/`prev` points, so a triangle has `p2 == p3`.
//!
//! ## Stencil
//! Per edge `(a, b, c, d, f, g) = [next(h), next²(h), prev(h), next(t),
//! next²(t), prev(t)]` as rows (see Edge order), `-1` where missing. `b` and
//! `f` are opposite `e` in A and B, `a` and `g` touch `p0`, `c` and `d` touch
//! `p1`. Swapping `h` and `t` exchanges `(a, b, c)` and `(d, f, g)`.
//!
//! ## Cost
//! [`compute_into`] makes one pass over the faces (corner angles and
//! diagonal lengths per half-edge, a normal per face: each computed once,
//! though every corner serves two edges) and one pass over the edges (the
//! dihedral, the stencil, reading the rest), with no hashing and no
//! allocation once its buffers have grown. The cached values are exactly
//! those of the per-edge formula ([`edge_features`]), which is also the
//! fallback for a mesh with a non-quad face. [`compute_batch`] spreads
//! meshes over rayon's threads when the batch is large enough to pay.
//!
//! ## Radial channels (optional, not in the paper)
//! [`radial`] gives 2 more channels per edge that place it in the whole shape: its distance
//! from the surface's area-weighted centroid in RMS radii and the cosine between its normal
//! and the outward radial direction (module `radial`). They are already of order 1 and
//! are not part of [`NormStats`]; quadmesh-train appends them to the 7 when a model asks
//! for them (`model.features = "radial"`).
//!
//! ## Ball channels (optional, not in the paper)
//! [`ball`] gives 6 more: at three ball radii (0.35, 0.7 and 1.4 RMS radii) the
//! height of the surface's weighted centroid within the ball along the edge's outward normal
//! (a curvature averaged over the ball, `-1` on a sphere of the shape's RMS radius) and the
//! log of the weighted area within the ball over a flat disc's (module `ball`). They average
//! over many faces, so they hardly depend on the tessellation; quadmesh-train appends them
//! for `model.features = "surface_ball"`.
//!
//! ## Normalisation
//! [`NormAccumulator`] (Welford/Chan in `f64`) gathers per-channel mean and
//! std over a data set, [`NormStats`] saves them as JSON next to a model and
//! applies `(x - mean) / std` with `std >= STD_FLOOR`.

mod ball;
mod edges;
mod geometry;
mod norm;
mod radial;

pub use ball::{
    BALL_AREA_LOG_MAX, BALL_CURVATURE_MAX, BALL_NAMES, BALL_SAMPLE_MAX, BALL_SCALES, NUM_BALL,
    ball, ball_into,
};
pub use edges::{
    ChannelSummary, EdgeData, compute, compute_batch, compute_batch_into, compute_into,
    edge_features, edge_neighbours, stencil_into,
};
pub use norm::{
    NormAccumulator, NormError, NormStats, STATS_FILE_NAME, STATS_FORMAT_VERSION, STD_FLOOR,
    StatsOrigin, StatsProblem,
};
pub use radial::{NUM_RADIAL, RADIAL_DISTANCE_MAX, RADIAL_NAMES, radial, radial_into};

/// Number of feature channels per edge.
pub const NUM_FEATURES: usize = 7;

/// Number of neighbours per edge in the stencil: `(a, b, c, d, f, g)`.
pub const STENCIL_WIDTH: usize = 6;

/// Names of the feature channels, in order.
pub const FEATURE_NAMES: [&str; NUM_FEATURES] = [
    "dihedral", "angle_0", "angle_1", "angle_2", "angle_3", "ratio_0", "ratio_1",
];

/// Diagonal ratios are clamped to `[1 / RATIO_MAX, RATIO_MAX]` so that a
/// nearly-collapsed diagonal stays finite in `f32` and does not swamp the
/// normalisation statistics.
pub const RATIO_MAX: f64 = 1e3;

/// Dihedral of an edge whose face normal is zero (zero-area quad): flat.
pub const DEGENERATE_DIHEDRAL: f64 = std::f64::consts::PI;

/// Inner angle at a corner with a zero-length side: a right angle.
pub const DEGENERATE_ANGLE: f64 = std::f64::consts::FRAC_PI_2;

/// Diagonal ratio of a quad with a zero-length diagonal.
pub const DEGENERATE_RATIO: f64 = 1.0;
