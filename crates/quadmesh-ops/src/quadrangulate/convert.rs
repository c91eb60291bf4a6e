//! Conversion of one in-memory mesh to a simplified pure-quad mesh. Reading,
//! writing and walking data set folders are the application's (quadmesh-cli's
//! `convert`).

use std::path::Path;

use quadmesh_core::{BuildOptions, LoadReport, Mesh, MeshError, quality_report};

use crate::simplify::{
    GeometricPriority, SimplifyError, SimplifyOptions, SimplifyOutcome, simplify,
};

use super::{Method, QuadrangulateError, QuadrangulateReport, quadrangulate};

/// What [`convert`] does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvertOptions {
    /// How faces become quads.
    pub method: Method,
    /// Simplify to at most this many edges (`None`: no simplification).
    pub target_edges: Option<usize>,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            method: Method::Pair,
            target_edges: None,
        }
    }
}

/// Counts and quality of one conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertReport {
    /// Input vertices, edges, faces.
    pub input_counts: [usize; 3],
    /// Input genus (total over components).
    pub input_genus: i64,
    /// Vertices, edges, faces right after quadrangulation.
    pub quad_counts: [usize; 3],
    /// Output vertices, edges, faces.
    pub counts: [usize; 3],
    /// Output genus (equal to the input's).
    pub genus: i64,
    /// Smallest corner angle of the output, in degrees.
    pub min_corner_angle_deg: f64,
    /// Share of output quads that are not convex.
    pub non_convex_share: f64,
    /// The quadrangulation step.
    pub quadrangulation: QuadrangulateReport,
    /// The simplification step, when a target was given (its status says
    /// whether the target was reached).
    pub simplify: Option<SimplifyOutcome>,
}

/// Why [`convert`] failed. The errors name no file; the caller that read the
/// mesh adds it.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// Quadrangulation failed.
    #[error(transparent)]
    Quadrangulate(QuadrangulateError),
    /// Simplification failed.
    #[error("simplification failed: {0}")]
    Simplify(#[source] SimplifyError),
    /// The output lost the input's topology (a bug).
    #[error("genus changed from {input} to {output}")]
    GenusChanged {
        /// Input genus.
        input: i64,
        /// Output genus.
        output: i64,
    },
    /// The output is not a valid pure-quad mesh (a bug).
    #[error("output is invalid: {0}")]
    InvalidOutput(#[source] quadmesh_core::Violation),
}

/// Read any manifold polygon mesh (triangles, quads, n-gons) from `.obj`,
/// `.off`, `.obj.gz` or `.off.gz`, repairing inconsistent orientation.
pub fn read_polygon_mesh(path: impl AsRef<Path>) -> Result<(Mesh, LoadReport), MeshError> {
    let opts = BuildOptions {
        require_quads: false,
        orient: true,
    };
    quadmesh_core::read_mesh_with(path, &opts)
}

fn counts(m: &Mesh) -> [usize; 3] {
    [m.num_vertices(), m.num_edges(), m.num_faces()]
}

/// Quadrangulate `mesh` and (if `opts.target_edges` is set) simplify it to
/// at most that many edges with the simplifier's geometric priority. The
/// result is a compact, valid pure-quad mesh with the input's genus.
pub fn convert(mesh: &Mesh, opts: &ConvertOptions) -> Result<(Mesh, ConvertReport), ConvertError> {
    let input_genus = mesh.genus();
    let (mut quad, qrep) = quadrangulate(mesh, opts.method).map_err(ConvertError::Quadrangulate)?;
    let quad_counts = counts(&quad);
    let simplified = match opts.target_edges {
        Some(target) => Some(simplify_to(&mut quad, target)?),
        None => None,
    };
    quad.compact();
    quad.check_invariants()
        .map_err(ConvertError::InvalidOutput)?;
    let genus = quad.genus();
    if genus != input_genus {
        return Err(ConvertError::GenusChanged {
            input: input_genus,
            output: genus,
        });
    }
    let q = quality_report(&quad);
    let report = ConvertReport {
        input_counts: counts(mesh),
        input_genus,
        quad_counts,
        counts: counts(&quad),
        genus,
        min_corner_angle_deg: q.min_corner_angle.to_degrees(),
        non_convex_share: q.non_convex_share,
        quadrangulation: qrep,
        simplify: simplified,
    };
    Ok((quad, report))
}

/// Simplify with the default [`GeometricPriority`] down to `target` edges.
fn simplify_to(mesh: &mut Mesh, target: usize) -> Result<SimplifyOutcome, ConvertError> {
    let opts = SimplifyOptions {
        compact: false,
        ..SimplifyOptions::default()
    };
    simplify(mesh, &mut GeometricPriority::default(), target, &opts).map_err(ConvertError::Simplify)
}
