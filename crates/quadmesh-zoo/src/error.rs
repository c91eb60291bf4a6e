//! Errors of the generator.

use std::path::PathBuf;

use quadmesh_core::{MeshError, TopologyError, Violation};
use quadmesh_ops::SimplifyError;

use crate::nets::ExtractError;
use crate::parts::Class;

/// Why one attempt at an instance was thrown away.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Reject {
    /// Surface extraction failed.
    #[error("extraction failed: {0}")]
    Extract(#[from] ExtractError),
    /// The sampling grid would be larger than allowed.
    #[error("sampling grid of {points} points exceeds the limit of {limit}")]
    GridTooLarge {
        /// Points the grid would have.
        points: usize,
        /// The limit ([`crate::ZooOptions::max_grid_points`]).
        limit: usize,
    },
    /// Surface nets gave a non-manifold mesh on every grid that was tried.
    #[error("non-manifold surface on every grid tried (last: {0})")]
    NonManifold(TopologyError),
    /// The mesh broke an invariant.
    #[error("invariant violated: {0}")]
    Invalid(Violation),
    /// The mesh has boundary edges.
    #[error("mesh is open ({boundary_edges} boundary edges)")]
    Open {
        /// Number of boundary edges.
        boundary_edges: usize,
    },
    /// The mesh has several connected components.
    #[error("mesh has {components} connected components")]
    Components {
        /// Number of components.
        components: usize,
    },
    /// The mesh has handles although genus zero was required.
    #[error("mesh has genus {genus}")]
    Genus {
        /// Its genus.
        genus: i64,
    },
    /// The mesh has faces of (nearly) zero area.
    #[error("mesh has {faces} zero-area faces")]
    Degenerate {
        /// Number of such faces.
        faces: usize,
    },
    /// The edge count is out of the requested range.
    #[error("{edges} edges, outside {lo}..={hi}")]
    EdgeCount {
        /// Edges of the mesh.
        edges: usize,
        /// Lowest allowed.
        lo: usize,
        /// Highest allowed.
        hi: usize,
    },
    /// Simplification refused or failed.
    #[error("simplification failed: {0}")]
    Simplify(SimplifyError),
}

/// Everything that can go wrong generating an instance or the dataset.
#[derive(Debug, thiserror::Error)]
pub enum ZooError {
    /// The options are inconsistent.
    #[error("invalid options: {what}")]
    InvalidOptions {
        /// What is wrong.
        what: &'static str,
    },
    /// Every attempt at an instance was rejected.
    #[error("{class} #{index}: all {attempts} attempts rejected (last: {reason})")]
    Rejected {
        /// The class.
        class: Class,
        /// The instance number.
        index: u32,
        /// Attempts made.
        attempts: u32,
        /// Why the last attempt was rejected.
        reason: Reject,
    },
    /// A file or folder could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Writing or re-reading a mesh failed.
    #[error("{}: {source}", path.display())]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// The mesh error.
        source: MeshError,
    },
    /// A written mesh does not read back as the mesh that was written.
    #[error("{}: re-read mesh differs from the generated one", path.display())]
    ReloadMismatch {
        /// The mesh file.
        path: PathBuf,
    },
}
