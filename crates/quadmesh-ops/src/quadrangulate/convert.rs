//! Conversion of one in-memory mesh to a simplified pure-quad mesh. Reading,
//! writing and walking data set folders are the application's (quadmesh-cli's
//! `convert`).

use std::path::Path;

use quadmesh_core::{
    BuildOptions, FaceMap, LoadReport, Mesh, MeshError, corner_angles, face_centroid,
};

use crate::checked::CheckedQuads;
use crate::simplify::{
    GeometricPriority, LabelRefusals, LabelledSimplifyError, SimplifyError, SimplifyOptions,
    SimplifyOutcome, simplify, simplify_labelled, simplify_prechecked,
};

use super::{
    Method, QuadrangulateError, QuadrangulateReport, Track, quadrangulate, quadrangulate_impl,
};

/// What [`convert`] does.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertOptions {
    /// How faces become quads.
    pub method: Method,
    /// Simplify to at most this many edges (`None`: no simplification).
    pub target_edges: Option<usize>,
    /// The weight of the quadric error in the simplifier's priority
    /// ([`QuadricPriority`](crate::QuadricPriority), the quadrics taken from the
    /// quadrangulated mesh's faces); 0 (the default) is the geometric priority alone, which
    /// takes small faces first and so wears thin parts (legs, fingers) away. Finite and
    /// non-negative (a negative or non-finite weight counts as 0).
    pub quadric: f64,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            method: Method::Pair,
            target_edges: None,
            quadric: 0.0,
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
    /// [`convert_labelled`] was given another number of labels than the mesh
    /// has faces.
    #[error("{found} face labels given for a mesh of {expected} faces")]
    LabelCount {
        /// The mesh's faces.
        expected: usize,
        /// Labels given.
        found: usize,
    },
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
/// at most that many edges with the simplifier's geometric priority (with the
/// quadric error added when `opts.quadric` is above 0). The
/// result is a compact, valid pure-quad mesh with the input's genus.
pub fn convert(mesh: &Mesh, opts: &ConvertOptions) -> Result<(Mesh, ConvertReport), ConvertError> {
    let (mut quad, qrep) = quadrangulate(mesh, opts.method).map_err(ConvertError::Quadrangulate)?;
    let quad_counts = counts(&quad);
    let simplified = match opts.target_edges {
        Some(target) => Some(simplify_to(&mut quad, target, opts.quadric)?),
        None => None,
    };
    quad.compact();
    finish(mesh, quad, qrep, quad_counts, simplified)
}

/// [`convert`]'s simplification alone, for a mesh that is pure-quad already
/// (the pure-quad re-tessellation of training's canonical inputs): simplify
/// with the default priority to at most `target_edges` edges, compact, and
/// check the result as [`convert`] does (valid pure-quad, the input's genus).
///
/// [`convert`] with [`Method::Pair`] rebuilds a pure-quad input face by face
/// before simplifying; for a mesh laid out as [`Mesh::from_soup`] builds it
/// (as [`split_to_quads`](super::split_to_quads) and
/// [`catmull_clark`](crate::subdivide::catmull_clark) return it) that rebuild
/// is the mesh itself, so this gives [`convert`]'s mesh, id for id, without
/// the rebuild and without the report. For another layout the same
/// simplification runs on that layout.
///
/// # Errors
/// [`ConvertError::Simplify`] (a non-quad or invalid input among them), and
/// those of [`convert`]'s final checks.
pub fn simplify_quads(mesh: Mesh, target_edges: usize) -> Result<Mesh, ConvertError> {
    // The simplifier's own input check, as a token.
    let mesh = CheckedQuads::check(mesh)
        .map_err(|v| ConvertError::Simplify(SimplifyError::InvalidInput(v)))?;
    simplify_checked_quads(mesh, target_edges)
}

/// [`simplify_quads`] of a mesh known to be valid: the same mesh, without
/// the simplifier's input check (the token says it has been made).
///
/// # Errors
/// As [`simplify_quads`], but never an invalid input.
pub fn simplify_checked_quads(
    mesh: CheckedQuads,
    target_edges: usize,
) -> Result<Mesh, ConvertError> {
    simplify_checked_by(mesh, target_edges, &mut GeometricPriority::default())
}

/// [`simplify_checked_quads`] with the quadric error of each collapse in its priority
/// ([`QuadricPriority`](crate::QuadricPriority) with `quadric_weight`, the quadrics taken from
/// `mesh`'s faces): thin parts are not collapsed away first because their faces are small.
/// A weight of 0 is [`simplify_checked_quads`] itself, and so is a negative or non-finite one
/// (as [`ConvertOptions::quadric`]).
///
/// # Errors
/// As [`simplify_checked_quads`].
pub fn simplify_checked_quads_with(
    mesh: CheckedQuads,
    target_edges: usize,
    quadric_weight: f64,
) -> Result<Mesh, ConvertError> {
    let mut priority = WeightedPriority::new(mesh.mesh(), quadric_weight);
    simplify_checked_by(mesh, target_edges, &mut priority)
}

/// The simplification of [`simplify_checked_quads`] with `priority`: compacted, its output
/// checked.
fn simplify_checked_by(
    mesh: CheckedQuads,
    target_edges: usize,
    priority: &mut impl crate::Priority,
) -> Result<Mesh, ConvertError> {
    let mut mesh = mesh.into_mesh();
    let input_genus = mesh.genus();
    simplify_prechecked(&mut mesh, priority, target_edges, &SIMPLIFY)
        .map_err(ConvertError::Simplify)?;
    mesh.compact();
    check_output(&mesh, input_genus)?;
    Ok(mesh)
}

/// A conversion with per-face labels ([`convert_labelled`]).
#[derive(Clone, Debug)]
pub struct LabelledConversion {
    /// The pure-quad mesh (compact), as [`convert`] makes it but for the label
    /// rules.
    pub mesh: Mesh,
    /// As [`convert`]'s report.
    pub report: ConvertReport,
    /// One label per face of [`mesh`](Self::mesh), in its face order.
    pub face_labels: Vec<u32>,
    /// For each face of the input mesh (in [`Mesh::faces`] order): the index
    /// of the output face that covers it, which always carries the input
    /// face's label (exact provenance, then a walk to the nearest face of that
    /// label; see [`convert_labelled`]).
    pub covering_face: Vec<u32>,
    /// Candidate triangle pairs left out because their triangles differ in
    /// label.
    pub pairs_refused: usize,
    /// Simplification steps refused for labels (zero without a target).
    pub refusals: LabelRefusals,
}

/// [`convert`] carrying one label per face: `face_labels` holds a label per
/// face of `mesh` in [`Mesh::faces`] order; the result has one label per
/// output face.
///
/// The rules: triangle pairing never pairs two triangles of different labels;
/// faces cut into strips and faces split into quads hand their label to every
/// piece; the simplifier never merges faces of different labels and never
/// moves a vertex where labels meet ([`simplify_labelled`]). So every output
/// face has exactly one label, every label of the output is one of the input,
/// and the edges between labels stay the same polylines (split at midpoints
/// when the split step runs). Pairing that leaves a triangle unpaired (an odd
/// label region) makes the whole mesh split, as in [`convert`], so a labelled
/// conversion splits far more often; simplification to the target then has
/// fewer operations available and may stop above it (its status says so).
///
/// Provenance is exact: each input face is followed through every step to the
/// face that holds it (a merged pair; after a split, the child at the face's
/// own corner; a face removed by simplification hands its inputs to the live
/// face of its label that took its place); then, since such hand-overs chain,
/// each input face walks from that face across edges to neighbours of the same
/// label while their centroids come closer to its own. The label is exact by
/// construction and the face near; [`LabelledConversion::covering_face`]
/// reports it. Time and memory stay linear in the mesh size.
///
/// # Errors
/// [`ConvertError::LabelCount`] before anything is done; those of [`convert`].
pub fn convert_labelled(
    mesh: &Mesh,
    face_labels: &[u32],
    opts: &ConvertOptions,
) -> Result<LabelledConversion, ConvertError> {
    if face_labels.len() != mesh.num_faces() {
        return Err(ConvertError::LabelCount {
            expected: mesh.num_faces(),
            found: face_labels.len(),
        });
    }
    let mut track = Track::new(mesh, face_labels);
    let (mut quad, qrep) = quadrangulate_impl(mesh, opts.method, Some(&mut track))
        .map_err(ConvertError::Quadrangulate)?;
    let quad_counts = counts(&quad);
    // The quadrangulated mesh is compact: its face slots are the dense order.
    let mut labels = FaceMap::from_vec(std::mem::take(&mut track.labels));
    let mut covering = std::mem::take(&mut track.of_input);
    let (simplified, refusals) = match opts.target_edges {
        Some(target) => {
            let mut priority = WeightedPriority::new(&quad, opts.quadric);
            let run = simplify_labelled(&mut quad, &mut priority, target, &SIMPLIFY, &mut labels)
                .map_err(|e| match e {
                LabelledSimplifyError::Simplify(e) => ConvertError::Simplify(e),
                LabelledSimplifyError::LabelCount { expected, found } => {
                    ConvertError::LabelCount { expected, found }
                }
            })?;
            for f in &mut covering {
                let s = run.survivor.get(*f as usize).copied().flatten();
                *f = s.map_or(u32::MAX, |s| s.index() as u32);
            }
            (Some(run.outcome), run.refusals)
        }
        None => (None, LabelRefusals::default()),
    };
    let remap = quad.compact();
    labels.remap(&remap);
    for f in &mut covering {
        *f = remap
            .face_indices()
            .get(*f as usize)
            .copied()
            .unwrap_or(u32::MAX);
    }
    let (mesh_out, report) = finish(mesh, quad, qrep, quad_counts, simplified)?;
    let face_labels = labels.into_vec();
    walk_to_nearest(mesh, &mesh_out, &face_labels, &mut covering);
    Ok(LabelledConversion {
        mesh: mesh_out,
        report,
        face_labels,
        covering_face: covering,
        pairs_refused: track.pairs_refused,
        refusals,
    })
}

/// Move each input face's covering face (`covering`, output face indices in
/// the input's face order) across edges to neighbours of the same label while
/// that brings its centroid closer to the input face's centroid: the
/// provenance keeps the label exact, the walk keeps it near (a face removed by
/// simplification hands its inputs to a neighbour, and chains of such hand-overs
/// drift). Each step strictly shortens the distance, so the walk ends; it is a
/// few steps per face in practice.
fn walk_to_nearest(input: &Mesh, out: &Mesh, labels: &[u32], covering: &mut [u32]) {
    let centres: Vec<quadmesh_core::DVec3> = out.faces().map(|f| face_centroid(out, f)).collect();
    for (t, cover) in input.faces().zip(covering.iter_mut()) {
        let Some(mut f) = out.face(*cover as usize) else {
            continue;
        };
        let c = face_centroid(input, t);
        let mut best = c.distance_squared(centres[f.index()]);
        loop {
            let l = labels[f.index()];
            let next = out
                .face_halfedges(f)
                .filter_map(|h| out.face_of(h.twin()))
                .filter(|g| labels[g.index()] == l)
                .map(|g| (g, c.distance_squared(centres[g.index()])))
                .filter(|&(_, d)| d < best)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((g, d)) = next else {
                break;
            };
            (f, best) = (g, d);
        }
        *cover = f.index() as u32;
    }
}

/// The checks and the report shared by [`convert`] and [`convert_labelled`],
/// on the compacted output `quad`.
fn finish(
    mesh: &Mesh,
    quad: Mesh,
    qrep: QuadrangulateReport,
    quad_counts: [usize; 3],
    simplified: Option<SimplifyOutcome>,
) -> Result<(Mesh, ConvertReport), ConvertError> {
    let input_genus = mesh.genus();
    let genus = check_output(&quad, input_genus)?;
    let q = corner_angles(&quad);
    let report = ConvertReport {
        input_counts: counts(mesh),
        input_genus,
        quad_counts,
        counts: counts(&quad),
        genus,
        min_corner_angle_deg: q.min.to_degrees(),
        non_convex_share: q.non_convex_share,
        quadrangulation: qrep,
        simplify: simplified,
    };
    Ok((quad, report))
}

/// A conversion's output is a valid pure-quad mesh of the input's genus (a failure is a
/// bug); its genus.
fn check_output(out: &Mesh, input_genus: i64) -> Result<i64, ConvertError> {
    out.check_invariants()
        .map_err(ConvertError::InvalidOutput)?;
    let genus = out.genus();
    if genus != input_genus {
        return Err(ConvertError::GenusChanged {
            input: input_genus,
            output: genus,
        });
    }
    Ok(genus)
}

/// Simplify down to `target` edges with the default [`GeometricPriority`], or with the
/// [`QuadricPriority`](crate::QuadricPriority) of weight `quadric` when it is above 0.
fn simplify_to(
    mesh: &mut Mesh,
    target: usize,
    quadric: f64,
) -> Result<SimplifyOutcome, ConvertError> {
    let mut priority = WeightedPriority::new(mesh, quadric);
    simplify(mesh, &mut priority, target, &SIMPLIFY).map_err(ConvertError::Simplify)
}

/// The priority of a conversion's simplification for a quadric weight
/// ([`ConvertOptions::quadric`]): the geometric one when the weight is 0, negative or not
/// finite, else the quadric one of that weight with the quadrics of `mesh`'s faces. The one
/// place that reads the weight, so every conversion path treats it alike.
enum WeightedPriority {
    Geometric(GeometricPriority),
    Quadric(crate::QuadricPriority),
}

impl WeightedPriority {
    fn new(mesh: &Mesh, quadric: f64) -> Self {
        if quadric.is_finite() && quadric > 0.0 {
            Self::Quadric(crate::QuadricPriority::new(mesh, quadric))
        } else {
            Self::Geometric(GeometricPriority::default())
        }
    }
}

impl crate::Priority for WeightedPriority {
    fn edge_cost(&mut self, mesh: &Mesh, e: quadmesh_core::EdgeId) -> Option<f64> {
        match self {
            Self::Geometric(p) => p.edge_cost(mesh, e),
            Self::Quadric(p) => p.edge_cost(mesh, e),
        }
    }

    fn diagonal_cost(
        &mut self,
        mesh: &Mesh,
        f: quadmesh_core::FaceId,
        a: quadmesh_core::VertexId,
        b: quadmesh_core::VertexId,
    ) -> Option<f64> {
        match self {
            Self::Geometric(p) => p.diagonal_cost(mesh, f, a, b),
            Self::Quadric(p) => p.diagonal_cost(mesh, f, a, b),
        }
    }

    fn quad_diagonal_costs(
        &mut self,
        mesh: &Mesh,
        f: quadmesh_core::FaceId,
        c: [quadmesh_core::VertexId; 4],
    ) -> [Option<f64>; 2] {
        match self {
            Self::Geometric(p) => p.quad_diagonal_costs(mesh, f, c),
            Self::Quadric(p) => p.quad_diagonal_costs(mesh, f, c),
        }
    }

    fn performed(&mut self, mesh: &Mesh, rec: &crate::OpRecord) {
        match self {
            Self::Geometric(p) => p.performed(mesh, rec),
            Self::Quadric(p) => p.performed(mesh, rec),
        }
    }
}

/// The simplifier's options in a conversion: the defaults, without compaction
/// (the conversion compacts once at the end).
const SIMPLIFY: SimplifyOptions = SimplifyOptions {
    edge_collapses: true,
    diagonal_collapses: true,
    compact: false,
    verify: false,
};
