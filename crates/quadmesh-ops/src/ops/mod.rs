//! The local operators of Tarini et al. 2010 (section 3.2.2 / figure 15 of
//! the QuadMeshCNN paper).
//!
//! Each operator checks every precondition first and only then edits; on
//! refusal it returns an [`OpError`] naming the offending element and the
//! mesh is exactly as before. On success the mesh satisfies
//! [`Mesh::check_invariants`](quadmesh_core::Mesh::check_invariants) again and
//! the [`OpRecord`](crate::OpRecord) says what changed.
//!
//! ## Plans
//! Every operator is a check and a mutation, also available apart (the
//! cache-then-commit shape): `check_*` reads the mesh and returns a *plan*
//! (what the check found: the half-edges to relink, the pivot chosen), and
//! `do_*` consumes the plan and edits. The operator function itself
//! (`edge_collapse`, ...) is the check followed by the mutation.
//!
//! ```
//! # use quadmesh_core::testing::grid;
//! # use quadmesh_ops::ops::{check_edge_collapse, do_edge_collapse};
//! # use quadmesh_ops::{OpError, OpRecord, Pivot, Placement};
//! let mut mesh = grid(3, 3).mesh();
//! let centre = mesh.vertex(5).expect("vertex");
//! let e = mesh.outgoing(centre).next().expect("edge").edge();
//! let mut rec = OpRecord::new();
//! let plan = check_edge_collapse(&mesh, e, Pivot::LowerValence)?;
//! do_edge_collapse(&mut mesh, plan, Placement::Midpoint, &mut rec)?;
//! mesh.check_invariants().expect("valid");
//! # Ok::<(), OpError>(())
//! ```
//!
//! A plan cannot be built outside this crate, and it records the mesh's
//! [`EditStamp`]: a `do_*` given a plan checked on
//! another mesh (a clone included), or on this mesh before any later edit,
//! refuses with the typed [`OpError::StalePlan`] before it changes anything,
//! in release builds too (one comparison). So a mutation never runs on a
//! state its check did not see.
//!
//! ## Singlets
//! A *singlet* (a quad folded so that two consecutive edges coincide) needs
//! two distinct edges between the same two vertices, which the mesh storage
//! forbids. So no valid mesh contains one, and every operator that would
//! create one refuses with [`OpError::WouldCreateSinglet`] instead:
//! a diagonal collapse through a corner that is the centre of a doublet, a
//! doublet removal inside a two-quad "pillow", a rotation that would fold a
//! quad onto itself. Removing the doublet first ([`crate::clean()`]) makes the
//! collapse possible again.

mod collapse;
mod doublet;
mod rotate;

pub use collapse::{
    DiagonalCollapsePlan, EdgeCollapsePlan, check_diagonal_collapse, check_edge_collapse,
    diagonal_collapse, do_diagonal_collapse, do_edge_collapse, edge_collapse,
};
pub use doublet::{DoubletPlan, check_doublet_remove, do_doublet_remove, doublet_remove};
pub use rotate::{
    EdgeRotatePlan, VertexRotatePlan, check_edge_rotate, check_vertex_rotate, do_edge_rotate,
    do_vertex_rotate, edge_rotate, vertex_rotate,
};

pub(crate) use collapse::{pivot_order, plan_edge_collapse};
pub(crate) use doublet::is_interior_valence2;

use quadmesh_core::{DVec3, EdgeId, EditStamp, FaceId, Mesh, VertexId};

/// Direction of an [`edge_rotate`]: which way the edge turns inside the
/// hexagon formed by its two quads.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum RotateDir {
    /// Both endpoints move one corner counter-clockwise along the hexagon.
    CounterClockwise,
    /// Both endpoints move one corner clockwise along the hexagon.
    Clockwise,
}

/// Where the merged vertex of a collapse goes.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub enum Placement {
    /// Halfway between the two merged vertices (the default).
    #[default]
    Midpoint,
    /// At the surviving vertex (`keep` / the pivot).
    Keep,
    /// At the vertex that is merged away.
    Other,
    /// At a caller-given (finite) position.
    At(DVec3),
}

impl Placement {
    pub(crate) fn resolve(self, mesh: &Mesh, keep: VertexId, other: VertexId) -> DVec3 {
        match self {
            Placement::Midpoint => (mesh.position(keep) + mesh.position(other)) * 0.5,
            Placement::Keep => mesh.position(keep),
            Placement::Other => mesh.position(other),
            Placement::At(p) => p,
        }
    }
}

/// Which endpoint an [`edge_collapse`] rotates around (and keeps).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Pivot {
    /// The lower-valence endpoint (ties: the tail of the primary
    /// half-edge); if that one refuses, the other endpoint is tried. The
    /// one pivot rule, also used by pooling and simplification.
    LowerValence,
    /// This endpoint of the edge.
    Vertex(VertexId),
}

/// Why an operator refused. The mesh is unchanged whenever one is returned.
#[derive(Copy, Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OpError {
    /// The edge is deleted or out of range.
    #[error("edge {0} does not exist")]
    NoSuchEdge(EdgeId),
    /// The vertex is deleted or out of range.
    #[error("vertex {0} does not exist")]
    NoSuchVertex(VertexId),
    /// The face is deleted or out of range.
    #[error("face {0} does not exist")]
    NoSuchFace(FaceId),
    /// A face the operator works on is not a quad.
    #[error("face {face} is not a quad")]
    NotQuad {
        /// The face.
        face: FaceId,
    },
    /// The vertex given is not a corner of the face.
    #[error("vertex {vertex} is not a corner of face {face}")]
    NotACorner {
        /// The face.
        face: FaceId,
        /// The vertex.
        vertex: VertexId,
    },
    /// The vertex given is not an endpoint of the edge.
    #[error("vertex {vertex} is not an endpoint of edge {edge}")]
    NotAnEndpoint {
        /// The edge.
        edge: EdgeId,
        /// The vertex.
        vertex: VertexId,
    },
    /// The operator needs an interior edge.
    #[error("edge {edge} is on the boundary")]
    BoundaryEdge {
        /// The edge.
        edge: EdgeId,
    },
    /// The operator needs an interior vertex.
    #[error("vertex {vertex} is on the boundary")]
    BoundaryVertex {
        /// The vertex.
        vertex: VertexId,
    },
    /// Merging two boundary vertices that are not joined along the boundary
    /// would pinch the surface into a non-manifold vertex.
    #[error("vertices {a} and {b} are both on the boundary: merging them would pinch the surface")]
    BothOnBoundary {
        /// One vertex.
        a: VertexId,
        /// The other.
        b: VertexId,
    },
    /// The two vertices an operator would join are already joined (the
    /// result would hold a multi-edge or, after a merge, a self-loop).
    #[error("vertices {a} and {b} are already joined by an edge")]
    AlreadyJoined {
        /// One vertex.
        a: VertexId,
        /// The other.
        b: VertexId,
    },
    /// The link condition fails: the one-rings of the merged vertices share a
    /// vertex besides the quad's other two corners.
    #[error("link condition: {a} and {b} both neighbour {shared}")]
    LinkCondition {
        /// Surviving vertex.
        a: VertexId,
        /// Vertex merged away.
        b: VertexId,
        /// The extra shared neighbour.
        shared: VertexId,
    },
    /// The result would contain a singlet (not representable; see the module docs).
    #[error("would fold face {face} into a singlet at vertex {vertex}")]
    WouldCreateSinglet {
        /// The face that would fold.
        face: FaceId,
        /// The vertex at the fold.
        vertex: VertexId,
    },
    /// A re-formed quad would use one vertex twice.
    #[error("a new quad would use vertex {vertex} twice")]
    RepeatedCorner {
        /// The vertex.
        vertex: VertexId,
    },
    /// The vertex is not the interior valence-2 centre of a doublet.
    #[error("vertex {vertex} has valence {valence}, not a doublet")]
    NotDoublet {
        /// The vertex.
        vertex: VertexId,
        /// Its valence.
        valence: usize,
    },
    /// Both sides of the edge lie in one face.
    #[error("edge {edge} has the same face on both sides")]
    SameFaceBothSides {
        /// The edge.
        edge: EdgeId,
    },
    /// A caller-given position is not finite.
    #[error("placement for vertex {vertex} is not finite")]
    NonFinitePosition {
        /// The vertex that would move.
        vertex: VertexId,
    },
    /// The plan was checked on another mesh, or on this one before a later
    /// edit (see [the module docs](self#plans)).
    #[error("stale plan: checked on {planned}, applied to {found}")]
    StalePlan {
        /// The stamp of the mesh the plan was checked on.
        planned: EditStamp,
        /// The stamp of the mesh it was given to.
        found: EditStamp,
    },
}

// ----- small shared helpers -------------------------------------------------

/// `Ok` if `mesh` is still in the state a plan with `planned` was checked on.
#[inline]
pub(crate) fn current(mesh: &Mesh, planned: EditStamp) -> Result<(), OpError> {
    let found = mesh.edit_stamp();
    if found == planned {
        Ok(())
    } else {
        Err(OpError::StalePlan { planned, found })
    }
}

pub(crate) fn live_edge(mesh: &Mesh, e: EdgeId) -> Result<(), OpError> {
    match mesh.edge(e.index()) {
        Some(_) => Ok(()),
        None => Err(OpError::NoSuchEdge(e)),
    }
}

pub(crate) fn live_vertex(mesh: &Mesh, v: VertexId) -> Result<(), OpError> {
    match mesh.vertex(v.index()) {
        Some(_) => Ok(()),
        None => Err(OpError::NoSuchVertex(v)),
    }
}

pub(crate) fn live_face(mesh: &Mesh, f: FaceId) -> Result<(), OpError> {
    match mesh.face(f.index()) {
        Some(_) => Ok(()),
        None => Err(OpError::NoSuchFace(f)),
    }
}

/// Is `b` a neighbour of `a`? (Circulates `a`.)
#[inline]
pub(crate) fn adjacent(mesh: &Mesh, a: VertexId, b: VertexId) -> bool {
    mesh.vertex_ring(a).any(|w| w == b)
}
