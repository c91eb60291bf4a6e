//! The instance pipeline and the dataset writer.

use glam::{DAffine3, DMat3, DQuat, DVec3};
use quadmesh_core::{FaceId, Mesh, Split, VertexId, quality_report};
use quadmesh_ops::{GeometricPriority, SimplifyOptions, simplify};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::anatomy::{Anatomy, build};
use crate::error::{Reject, ZooError};
use crate::field::Field;
use crate::labels::{edge_labels, face_labels};
use crate::nets::{ExtractError, Grid, extract, relax, sample, to_mesh};
use crate::parts::{Class, Part};

/// Knobs of the generator. [`ZooOptions::default`] is the committed dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct ZooOptions {
    /// Base seed; instance `(class, index)` uses its own stream derived from it.
    pub seed: u64,
    /// Classes to generate, in label order.
    pub classes: Vec<Class>,
    /// Instances per class.
    pub per_class: u32,
    /// The first `train` instances of each class form the training split,
    /// the rest the test split.
    pub train: u32,
    /// Quads the raw surface-nets mesh should have before simplification
    /// (a lower bound on resolution; thin parts may ask for more).
    pub raw_faces: usize,
    /// Grid cells across the thinnest feature radius (resolution floor).
    pub feature_cells: f64,
    /// Simplify with quadmesh-ops down to a target drawn in `edge_range`.
    /// Without it, the grid step alone is tuned to land in `edge_range`.
    pub simplify: bool,
    /// Allowed final edge counts (inclusive).
    pub edge_range: (usize, usize),
    /// Body plans drawn per instance before giving up.
    pub max_attempts: u32,
    /// Shifted grids tried per body plan when surface nets is non-manifold.
    pub max_grid_tries: u32,
    /// Largest sampling grid allowed (points).
    pub max_grid_points: usize,
    /// Newton steps that move surface-nets vertices onto the surface.
    pub relax_steps: usize,
    /// Rounds of tangential smoothing with re-projection onto the surface
    /// after simplification.
    pub fair_iterations: usize,
    /// Refuse meshes of non-zero genus (limbs that touch make handles).
    pub genus_zero: bool,
    /// Output coordinates are rounded to this many decimals (meshes are
    /// normalised into `[-1, 1]^3`).
    pub decimals: u32,
}

impl Default for ZooOptions {
    fn default() -> Self {
        ZooOptions {
            seed: 0x5155_4144_5a4f_4f35, // "QUADZOO5"
            classes: Class::ALL.to_vec(),
            per_class: 15,
            train: 11,
            raw_faces: 6000,
            feature_cells: 1.5,
            simplify: true,
            edge_range: (1400, 2000),
            max_attempts: 8,
            max_grid_tries: 4,
            max_grid_points: 12_000_000,
            relax_steps: 3,
            fair_iterations: 4,
            genus_zero: true,
            decimals: 5,
        }
    }
}

impl ZooOptions {
    /// A cheap setting for tests: coarse grids, no simplification, meshes of
    /// 300..=700 edges.
    pub fn quick() -> Self {
        ZooOptions {
            per_class: 2,
            train: 1,
            raw_faces: 250,
            feature_cells: 0.0,
            simplify: false,
            edge_range: (300, 700),
            ..ZooOptions::default()
        }
    }

    fn validate(&self) -> Result<(), ZooError> {
        let bad = |what| Err(ZooError::InvalidOptions { what });
        if self.edge_range.0 > self.edge_range.1 || self.edge_range.0 < 12 {
            return bad("edge_range must be lo..=hi with lo >= 12");
        }
        if self.train > self.per_class {
            return bad("train must not exceed per_class");
        }
        if self.max_attempts == 0 || self.max_grid_tries == 0 {
            return bad("max_attempts and max_grid_tries must be positive");
        }
        if self.raw_faces < 6 || self.max_grid_points < 64 {
            return bad("raw_faces and max_grid_points are too small");
        }
        if !(self.feature_cells.is_finite() && self.feature_cells >= 0.0) {
            return bad("feature_cells must be finite and non-negative");
        }
        if self.decimals > 15 {
            return bad("decimals must be at most 15");
        }
        Ok(())
    }

    /// The split an instance belongs to.
    pub fn split(&self, index: u32) -> Split {
        if index < self.train {
            Split::Train
        } else {
            Split::Test
        }
    }
}

/// One generated creature.
#[derive(Clone, Debug, PartialEq)]
pub struct Creature {
    /// Its class.
    pub class: Class,
    /// Its number within the class.
    pub index: u32,
    /// The pure-quad mesh, exactly as [`quadmesh_core::read_mesh`] returns it after
    /// [`quadmesh_core::write_mesh`] to OBJ (compact; element order is the file's).
    pub mesh: Mesh,
    /// Part of every face, in face order.
    pub face_parts: Vec<Part>,
    /// Part of every edge, in edge order.
    pub edge_parts: Vec<Part>,
    /// Body plans drawn (1 when the first one succeeded).
    pub attempts: u32,
    /// Faces of the raw surface-nets mesh.
    pub raw_faces: usize,
}

/// What the pipeline keeps between stages of one attempt.
struct Sampled {
    mesh: Mesh,
}

/// A deterministic generator for one `(seed, class, index, attempt)`.
pub fn instance_rng(seed: u64, class: Class, index: u32, attempt: u32) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((class.id() as u64) << 40) | ((attempt as u64) << 32) | index as u64);
    rng
}

/// Generate instance `index` of `class` (see the crate docs for the
/// pipeline). Deterministic: the same arguments give the same creature.
pub fn generate_instance(
    class: Class,
    index: u32,
    seed: u64,
    opts: &ZooOptions,
) -> Result<Creature, ZooError> {
    opts.validate()?;
    let mut last = None;
    for attempt in 0..opts.max_attempts {
        let mut rng = instance_rng(seed, class, index, attempt);
        match attempt_instance(class, &mut rng, opts) {
            Ok((mesh, face_parts, edge_parts, raw_faces)) => {
                return Ok(Creature {
                    class,
                    index,
                    mesh,
                    face_parts,
                    edge_parts,
                    attempts: attempt + 1,
                    raw_faces,
                });
            }
            Err(r) => last = Some(r),
        }
    }
    Err(ZooError::Rejected {
        class,
        index,
        attempts: opts.max_attempts,
        reason: last.unwrap_or(Reject::Extract(ExtractError::Empty)),
    })
}

type Attempt = (Mesh, Vec<Part>, Vec<Part>, usize);

fn attempt_instance<R: Rng>(
    class: Class,
    rng: &mut R,
    opts: &ZooOptions,
) -> Result<Attempt, Reject> {
    let anatomy = build(class, rng);
    // Draw everything random up front so the stream does not depend on how
    // many grids extraction needs.
    let rotation = random_rotation(rng);
    let scale = DVec3::new(u(rng, 0.85, 1.15), u(rng, 0.85, 1.15), u(rng, 0.85, 1.15));
    let (lo, hi) = opts.edge_range;
    let margin = ((hi - lo) / 12).min(50);
    let target_edges = rng.random_range(lo + margin..=hi - margin);

    let raw_target = if opts.simplify {
        opts.raw_faces
    } else {
        target_edges / 2
    };
    let Sampled { mut mesh } = sample_surface(&anatomy, raw_target, opts, !opts.simplify)?;
    let raw_faces = mesh.num_faces();
    if opts.simplify {
        simplify_to(&mut mesh, target_edges)?;
        fair_on_surface(
            &mut mesh,
            &anatomy.field,
            opts.fair_iterations,
            opts.relax_steps,
        );
    }

    // Pose: rotation times anisotropic scale, then normalise into [-1, 1]^3.
    let pose = DAffine3::from_mat3(DMat3::from_quat(rotation) * DMat3::from_diagonal(scale));
    for p in mesh.positions_mut() {
        *p = pose.transform_point3(*p);
    }
    let (blo, bhi) = mesh
        .bounding_box()
        .ok_or(Reject::Extract(ExtractError::Empty))?;
    let half = 0.5 * (bhi - blo).max_element();
    let norm = DAffine3::from_scale_rotation_translation(
        DVec3::splat(1.0 / half),
        DQuat::IDENTITY,
        -0.5 * (blo + bhi) / half,
    );
    for p in mesh.positions_mut() {
        *p = norm.transform_point3(*p);
    }
    let mesh = canonical(&mesh, opts.decimals)?;
    validate(&mesh, opts)?;
    let to_field = (norm * pose).inverse();
    let faces = face_labels(&mesh, &anatomy.field, &to_field);
    let edges = edge_labels(&mesh, &anatomy.field, &to_field, &faces);
    Ok((mesh, faces, edges, raw_faces))
}

fn u<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A uniformly random rotation (Shoemake's method).
fn random_rotation<R: Rng>(rng: &mut R) -> DQuat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    DQuat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

/// Sample, extract and relax the surface at a resolution giving about
/// `target_faces` quads (and resolving the thinnest feature when
/// `opts.feature_cells > 0`). With `tune`, the step is corrected until the
/// edge count lands in `opts.edge_range`. Non-manifold results are retried
/// on shifted, slightly finer grids.
fn sample_surface(
    anatomy: &Anatomy,
    target_faces: usize,
    opts: &ZooOptions,
    tune: bool,
) -> Result<Sampled, Reject> {
    let field = &anatomy.field;
    let (lo, hi) = field.bounds().ok_or(Reject::Extract(ExtractError::Empty))?;
    let diag = (hi - lo).length();
    // Pilot pass on a coarse grid: quads scale as 1 / step^2.
    let pilot_step = diag / 48.0;
    let pilot = Grid::covering(lo, hi, pilot_step, 2, DVec3::splat(0.5));
    let pilot_faces = extract(&pilot, &sample(field, &pilot))?.quads.len().max(1);
    let mut step = pilot_step * (pilot_faces as f64 / target_faces as f64).sqrt();
    if opts.feature_cells > 0.0 {
        step = step.min(anatomy.feature_size / opts.feature_cells);
    }
    let mut last = None;
    for t in 0..opts.max_grid_tries {
        // Golden-ratio shifts: a different grid alignment every try.
        let g = 0.618_033_988_749_895 * (t + 1) as f64;
        let shift = DVec3::new(g.fract(), (g * 1.5).fract(), (g * 2.25).fract());
        let grid = Grid::covering(lo, hi, step, 2, shift);
        if grid.num_points() > opts.max_grid_points {
            return Err(Reject::GridTooLarge {
                points: grid.num_points(),
                limit: opts.max_grid_points,
            });
        }
        let mut soup = extract(&grid, &sample(field, &grid))?;
        relax(&mut soup, field, &grid, opts.relax_steps);
        let edges = 2 * soup.quads.len();
        if tune && (edges < opts.edge_range.0 || edges > opts.edge_range.1) {
            let want = 0.5 * (opts.edge_range.0 + opts.edge_range.1) as f64;
            step *= (edges as f64 / want).sqrt();
            last = Some(Reject::EdgeCount {
                edges,
                lo: opts.edge_range.0,
                hi: opts.edge_range.1,
            });
            continue;
        }
        match to_mesh(&soup) {
            Ok(mesh) => return Ok(Sampled { mesh }),
            Err(e) => {
                let kind = e
                    .topology()
                    .cloned()
                    .unwrap_or(quadmesh_core::TopologyError::NoFaces);
                last = Some(Reject::NonManifold(kind));
                step *= 0.97;
            }
        }
    }
    Err(last.unwrap_or(Reject::Extract(ExtractError::Empty)))
}

/// Simplify to `target_edges` edges (or one above) with quadmesh-ops'
/// geometric priority (short edges and thin quads first, midpoint
/// placement); the result is compact.
fn simplify_to(mesh: &mut Mesh, target_edges: usize) -> Result<(), Reject> {
    simplify(
        mesh,
        &mut GeometricPriority::default(),
        target_edges,
        &SimplifyOptions::default(),
    )
    .map_err(Reject::Simplify)?;
    Ok(())
}

/// Fair a simplified mesh on the surface (collapses place vertices at
/// midpoints, which shrinks curved parts and leaves uneven quads): each of
/// `iterations` rounds moves every vertex half-way towards the mean of its
/// neighbours within the tangent plane, then takes `steps` Newton steps
/// back onto the surface; no move exceeds a quarter of the vertex's
/// shortest edge. Rounds are computed from the previous positions only
/// (Jacobi), and a face that a round would flip keeps its corners where
/// they were.
fn fair_on_surface(mesh: &mut Mesh, field: &Field, iterations: usize, steps: usize) {
    let verts: Vec<VertexId> = mesh.vertices().collect();
    let faces: Vec<FaceId> = mesh.faces().collect();
    for _ in 0..iterations {
        let m: &Mesh = mesh;
        let moved: Vec<DVec3> = verts
            .par_iter()
            .map(|&v| {
                let p0 = m.position(v);
                let (mut sum, mut n, mut shortest) = (DVec3::ZERO, 0.0, f64::INFINITY);
                for w in m.vertex_ring(v) {
                    let q = m.position(w);
                    sum += q;
                    n += 1.0;
                    shortest = shortest.min(q.distance(p0));
                }
                let limit = 0.25 * shortest;
                let eps = 1e-4 * shortest.max(1e-9);
                let normal = field.gradient(p0, eps).normalize_or_zero();
                let mut d = sum / n - p0;
                d -= normal * d.dot(normal);
                let mut p = p0 + 0.5 * d;
                for _ in 0..steps {
                    let f = field.value(p);
                    let g = field.gradient(p, eps);
                    let g2 = g.length_squared();
                    if g2 < 1e-12 || !f.is_finite() {
                        break;
                    }
                    p -= g * (f / g2);
                }
                let d = p - p0;
                if d.length() > limit {
                    p0 + d * (limit / d.length())
                } else {
                    p
                }
            })
            .collect();
        let before: Vec<DVec3> = faces.iter().map(|&f| face_normal(mesh, f)).collect();
        let old: Vec<DVec3> = mesh.positions().to_vec();
        for (&v, &p) in verts.iter().zip(&moved) {
            mesh.positions_mut()[v.index()] = p;
        }
        for (k, &f) in faces.iter().enumerate() {
            if face_normal(mesh, f).dot(before[k]) <= 0.0 {
                let corners: Vec<VertexId> = mesh.face_vertices(f).collect();
                for v in corners {
                    mesh.positions_mut()[v.index()] = old[v.index()];
                }
            }
        }
    }
}

/// Newell normal (not normalised) of a face.
fn face_normal(mesh: &Mesh, f: FaceId) -> DVec3 {
    let c: Vec<DVec3> = mesh.face_vertices(f).map(|v| mesh.position(v)).collect();
    let mut n = DVec3::ZERO;
    for i in 0..c.len() {
        n += c[i].cross(c[(i + 1) % c.len()]);
    }
    n
}

/// Round coordinates and rebuild the mesh exactly as reading its OBJ file
/// would: live vertices in order, faces in order.
fn canonical(mesh: &Mesh, decimals: u32) -> Result<Mesh, Reject> {
    let scale = 10f64.powi(decimals as i32);
    let mut index = vec![u32::MAX; mesh.vertex_capacity()];
    let mut positions = Vec::with_capacity(mesh.num_vertices());
    for v in mesh.vertices() {
        index[v.index()] = positions.len() as u32;
        let p = mesh.position(v);
        let r = |x: f64| {
            let y = (x * scale).round() / scale;
            if y == 0.0 { 0.0 } else { y }
        };
        positions.push(DVec3::new(r(p.x), r(p.y), r(p.z)));
    }
    let mut quads = Vec::with_capacity(mesh.num_faces());
    for f in mesh.faces() {
        let q =
            mesh.quad_vertices(f)
                .ok_or(Reject::Invalid(quadmesh_core::Violation::NotQuad {
                    face: f.index(),
                    arity: mesh.face_arity(f),
                }))?;
        quads.push(q.map(|v| index[v.index()]));
    }
    Mesh::from_quads(&positions, &quads).map_err(|e| {
        Reject::NonManifold(
            e.topology()
                .cloned()
                .unwrap_or(quadmesh_core::TopologyError::NoFaces),
        )
    })
}

fn validate(mesh: &Mesh, opts: &ZooOptions) -> Result<(), Reject> {
    mesh.check_invariants().map_err(Reject::Invalid)?;
    let boundary_edges = mesh.num_boundary_edges();
    if boundary_edges > 0 {
        return Err(Reject::Open { boundary_edges });
    }
    let components = mesh.num_components();
    if components != 1 {
        return Err(Reject::Components { components });
    }
    let genus = mesh.genus();
    if opts.genus_zero && genus != 0 {
        return Err(Reject::Genus { genus });
    }
    let faces = quality_report(mesh).zero_area_faces.len();
    if faces > 0 {
        return Err(Reject::Degenerate { faces });
    }
    let (lo, hi) = opts.edge_range;
    let edges = mesh.num_edges();
    if edges < lo || edges > hi {
        return Err(Reject::EdgeCount { edges, lo, hi });
    }
    Ok(())
}
