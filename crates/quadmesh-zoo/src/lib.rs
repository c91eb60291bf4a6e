//! # quadmesh-zoo: the embedded pure-quad creature dataset
//!
//! QuadZoo5 (the dataset of the QuadMeshCNN paper) cannot be downloaded, so
//! this crate generates a look-alike: five classes of animal-like shapes
//! ([`Class`]), each instance a closed, manifold, single-component pure-quad
//! mesh of 1,400..=2,000 edges whose faces and edges carry the body [`Part`]
//! they belong to (for segmentation).
//!
//! ## Pipeline of one instance ([`generate_instance`])
//! 1. **Body plan** ([`anatomy`]): a class-specific builder draws proportions,
//!    limb poses and bends, and places tapered capsules and ellipsoids, each
//!    tagged with a part; then sculpting adds a few small blobs, shallow
//!    dents and a faint sine undulation. The surface is the zero set of the
//!    polynomial smooth union of the primitives ([`field`]).
//! 2. **Surface nets** ([`nets`]): the field is sampled on a regular grid
//!    whose step gives about [`ZooOptions::raw_faces`] quads and at least
//!    [`ZooOptions::feature_cells`] cells across the thinnest radius; one
//!    vertex per sign-changing cell, one quad per sign-changing grid edge.
//!    Only the largest component is kept, and vertices take a few Newton
//!    steps onto the surface. A non-manifold result (detected by
//!    [`quadmesh_core::Mesh::from_quads`]) is re-sampled on a shifted,
//!    slightly finer grid; after [`ZooOptions::max_grid_tries`] grids, or
//!    if any later check fails, the body plan is rejected and a new one is
//!    drawn (at most [`ZooOptions::max_attempts`]).
//! 3. **Pose**: a uniformly random rotation times an anisotropic scale
//!    (0.85..1.15 per axis), then normalisation into `[-1, 1]^3`.
//! 4. **Simplification** with quadmesh-ops to an edge target drawn in the
//!    edge range.
//! 5. **Canonical form**: coordinates rounded to [`ZooOptions::decimals`]
//!    decimals and the mesh rebuilt exactly as reading its OBJ file would
//!    build it, so element order is the file's.
//! 6. **Checks**: invariants, closed, one component, no zero-area face, edge
//!    count in range.
//! 7. **Labels** ([`labels`]): recomputed on the final mesh from the field.
//!
//! ## Determinism
//! Instance `(class, index)` draws from its own ChaCha8 stream derived from
//! the base seed (and the attempt number), never from a shared generator;
//! parallel evaluation only computes independent values, and nothing is
//! iterated in hash order. The same options give byte-identical files on the
//! same platform (the rounding of coordinates makes libm differences between
//! platforms unlikely to show).

pub mod anatomy;
mod dataset;
mod error;
pub mod field;
mod generate;
pub mod labels;
pub mod nets;
mod parts;

pub use dataset::{
    ClassReport, DatasetReport, generate_dataset, instance_name, labels_text, write_creature,
};
pub use error::{Reject, ZooError};
pub use generate::{Creature, ZooOptions, generate_instance, instance_rng};
pub use parts::{Class, Part};
/// The split an instance is written to (quadmesh-core's, one for every crate).
pub use quadmesh_core::Split;
