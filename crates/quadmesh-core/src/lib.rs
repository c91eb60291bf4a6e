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
//!
//! ## Sealed edits
//! Every public method of this crate leaves a valid mesh valid. The edits
//! that do not (one array entry at a time: `raw_link`, `raw_set_head`,
//! `raw_delete_edge`, ...) form the trait `unchecked::UncheckedEdits`, which
//! exists only with the cargo feature `unchecked-edits` and must be imported
//! by name. quadmesh-ops enables it for its operators (which check before
//! they edit and end every sequence of raw edits in a valid mesh); test
//! dev-dependencies enable it to build broken meshes. No other crate may
//! name it: quadmesh-ops' `sealed_edits` test fails when a source file
//! outside quadmesh-core and quadmesh-ops' `src/` does (feature
//! unification would otherwise let any crate built next to quadmesh-ops
//! import it silently).
//!
//! ## Edit stamps
//! [`Mesh::edit_stamp`] names the mesh and how many edits it has seen
//! ([`EditStamp`]): quadmesh-ops' check functions record it in the plan they
//! return, and the mutation refuses a plan made on another mesh or before a
//! later edit.

mod build;
mod edit;
mod error;
mod ids;
mod invariants;
mod io;
pub mod labels;
mod layout;
mod mesh;
mod quality;
pub mod rng;
#[cfg(feature = "proptest")]
pub mod testing;

pub use build::{BuildOptions, LoadReport, PolygonSoup};
pub use edit::{EdgeMap, FaceMap, Remap, VertexMap};
pub use error::{MeshError, NotTextReason, ParseError, ReadLimit, Source, TopologyError};
pub use ids::{EdgeId, FaceId, HalfedgeId, VertexId};
pub use invariants::Violation;
pub use io::{
    ENV_MAX_BYTES, ENV_MAX_ELEMENTS, MeshFormat, ReadLimits, check_regular_file, parse_obj,
    parse_off, read_mesh, read_mesh_with, read_mesh_with_limits, read_soup, read_soup_with_limits,
    write_atomic, write_mesh, write_obj, write_off,
};
pub use layout::{Split, mesh_stem};
pub use mesh::{EditStamp, Loop, Mesh, Outgoing};
pub use quality::{
    CornerAngles, QualityReport, corner_angles, face_area, face_centroid, quality_report,
};

pub use glam::{DVec3, Vec3};

/// Edits that may break the invariants: for quadmesh-ops' operators and for
/// tests that build broken meshes only (cargo feature `unchecked-edits`; see
/// "Sealed edits" in the crate docs).
#[cfg(feature = "unchecked-edits")]
#[doc(hidden)]
pub mod unchecked {
    pub use crate::edit::UncheckedEdits;
}
