//! # quadmesh-ops: exact, checked quad mesh operators
//!
//! The local operators of "Practical Quad Mesh Simplification" (Tarini et
//! al. 2010) on [`quadmesh_core::Mesh`], and what is built on them:
//!
//! - [`ops`]: [`edge_rotate`], [`vertex_rotate`], [`diagonal_collapse`],
//!   [`edge_collapse`], [`doublet_remove`]. Each checks every precondition
//!   before it edits (a refusal returns an [`OpError`] and leaves the mesh
//!   exactly as it was), keeps every invariant of
//!   [`Mesh::check_invariants`](quadmesh_core::Mesh::check_invariants), and
//!   writes what it did into an [`OpRecord`] (removed and re-used elements,
//!   edge provenance). Singlets are not representable; operators refuse to
//!   create one (see [`ops`]). Each is also a `check_*` returning a plan
//!   and a `do_*` consuming it; a plan applied to another mesh or after a
//!   later edit is refused ([`OpError::StalePlan`]; see [`ops`]).
//! - [`clean`](clean()): doublet removal to a fixed point.
//! - [`pool`]: [`pool_mesh`], the MeshPool entry point (paper Algorithm 1
//!   with static priorities and a union-find of edge groups).
//! - [`simplify`](mod@simplify): priority-driven simplification with an
//!   indexed heap (one entry per edge and face), for data preparation.
//! - [`checked`]: [`CheckedQuads`], a mesh that has passed the invariant
//!   checker, so that a chain of operators checks it once.
//! - [`decimate`]: quadric-error-metric triangle decimation (Garland and
//!   Heckbert), and [`subdivide`]: one Catmull-Clark step of a quad mesh;
//!   the held-out meshers of `examples/heldout_meshers.rs` are made of them.

pub mod checked;
pub mod clean;
pub mod decimate;
mod keyed_heap;
pub mod ops;
pub mod pool;
pub mod pool_parallel;
pub mod quadrangulate;
pub mod quadric;
pub mod record;
pub mod simplify;
pub mod subdivide;

pub use checked::CheckedQuads;
pub use clean::{CleanCounts, CleanScratch, clean, clean_around};
pub use ops::{
    DiagonalCollapsePlan, DoubletPlan, EdgeCollapsePlan, EdgeRotatePlan, OpError, Pivot, Placement,
    RotateDir, VertexRotatePlan, check_diagonal_collapse, check_doublet_remove,
    check_edge_collapse, check_edge_rotate, check_vertex_rotate, diagonal_collapse,
    do_diagonal_collapse, do_doublet_remove, do_edge_collapse, do_edge_rotate, do_vertex_rotate,
    doublet_remove, edge_collapse, edge_rotate, vertex_rotate,
};
pub use pool::{PoolError, PoolOutcome, PoolScratch, pool_mesh};
pub use quadric::QuadricPriority;
pub use record::{OpKind, OpRecord};
pub use simplify::{
    ExternalPriority, GeometricPriority, LabelRefusals, LabelledSimplify, LabelledSimplifyError,
    Priority, SimplifyError, SimplifyOptions, SimplifyOutcome, SimplifyStatus, simplify,
    simplify_labelled,
};
