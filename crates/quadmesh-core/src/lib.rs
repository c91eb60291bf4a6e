//! # quadmesh-core: a half-edge pure-quad mesh that refuses bad input
//!
//! [`Mesh`] stores connectivity as plain arrays indexed by typed ids
//! ([`VertexId`], [`HalfedgeId`], [`EdgeId`], [`FaceId`]). Twins are implicit
//! (`h ^ 1`), an edge is a pair of half-edges (`e = h >> 1`), and face arity
//! is not baked into the storage: every face is a loop of `next` pointers, so
//! the same structure holds triangles and n-gons (used by quadrangulation),
//! while [`Mesh::check_invariants`] and the default [`BuildOptions`] insist on
//! pure quads.
//!
//! Meshes may be open (boundary edges and vertices), have several connected
//! components and any genus. Construction ([`Mesh::from_soup`],
//! [`Mesh::from_quads`], [`read_mesh`]) validates everything and reports the
//! first problem as a [`MeshError`] naming the file, line and element.
//!
//! ## Invariants
//! Checked by [`Mesh::check_invariants`] (pure quad) and
//! [`Mesh::check_connectivity`] (any arity), which walk the raw arrays:
//! 1. Array lengths agree; the live counts equal the number of non-deleted slots.
//! 2. Every live half-edge `h` has live `next`, `prev`, head vertex and (if any)
//!    face; `prev(next(h)) == h` and `next(prev(h)) == h`.
//! 3. `tail(next(h)) == head(h)`; no half-edge starts and ends at one vertex.
//! 4. `face(next(h)) == face(h)`: every face (and boundary loop) is one cycle.
//! 5. No edge has boundary on both sides, nor one face on both sides (a fold).
//! 6. Every live face stores a half-edge of its own and has at least 3 corners
//!    (exactly 4 for `check_invariants`).
//! 7. Every live vertex stores an outgoing half-edge; a boundary vertex
//!    stores its (unique) outgoing boundary half-edge.
//! 8. Manifold vertices: circulating `twin(prev(h))` from the stored
//!    half-edge reaches every edge at the vertex (a single fan).
//! 9. No two edges join the same two vertices; no live vertex is isolated.
//!
//! Deleted elements (from operators) keep their slot until [`Mesh::compact`],
//! which returns a [`Remap`] so that [`EdgeMap`] and friends can follow.

mod build;
mod edit;
mod error;
mod ids;
mod invariants;
mod io;
mod mesh;
mod quality;
#[cfg(feature = "proptest")]
pub mod testing;

pub use build::{BuildOptions, LoadReport, PolygonSoup};
pub use edit::{EdgeMap, FaceMap, Remap, VertexMap};
pub use error::{MeshError, NotTextReason, ParseError, ReadLimit, Source, TopologyError};
pub use ids::{EdgeId, FaceId, HalfedgeId, VertexId};
pub use invariants::Violation;
pub use io::{
    ENV_MAX_BYTES, ENV_MAX_ELEMENTS, MeshFormat, ReadLimits, parse_obj, parse_off, read_mesh,
    read_mesh_with, read_mesh_with_limits, read_soup, read_soup_with_limits, write_mesh, write_obj,
    write_off,
};
pub use mesh::{Loop, Mesh, Outgoing};
pub use quality::{QualityReport, quality_report};

pub use glam::{DVec3, Vec3};
