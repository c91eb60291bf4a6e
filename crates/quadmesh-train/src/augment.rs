//! Augmentations of paper section 3.3, as the reference code really does them.
//!
//! - **Anisotropic scaling**: every axis multiplied by a factor `~ N(1, sigma)`.
//! - **Vertex slide**: about `slide_fraction` of the vertices, each on a flat-enough
//!   neighbourhood (every incident edge's dihedral angle above `slide_min_dihedral`, pi being
//!   flat) and not on the boundary, move `U[slide_min, slide_max]` of the way toward a random
//!   neighbour along their shared edge.
//! - **Edge rotation**: about `rotate_fraction` of the edges rotated with
//!   `quadmesh_ops` (an operator that refuses leaves the mesh unchanged and the edge is
//!   skipped).
//! - **Re-tessellation** (ours, not in the paper): the mesh is replaced by another quad
//!   tessellation of the same surface ([`retessellate`]): split every quad into four, then
//!   simplify back to about the same number of edges. Features 2-7 describe the shape of the
//!   quads, which depends on the mesher; this variant shows the network other quads on the same
//!   shape (docs/RESULTS.md, "Tessellation robustness").
//!
//! Scaling and sliding move vertices only, so the connectivity is untouched; rotation keeps
//! the counts of vertices, edges and faces and every face a quad; re-tessellation changes the
//! counts but keeps genus, components and boundary loops. Every variant therefore
//! stays a valid pure-quad mesh, which the property tests check with
//! [`Mesh::check_invariants`].

use glam::DVec3;
use quadmesh_core::{EdgeId, Mesh};
use rand::seq::SliceRandom;
use rand::{Rng, RngCore};

use crate::config::AugmentConfig;
use crate::error::TrainError;

/// What one call of [`augment`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AugmentReport {
    /// The per-axis scale factors applied (1 when scaling is off).
    pub scale: [f64; 3],
    /// Vertices slid.
    pub slid: usize,
    /// Edges rotated.
    pub rotated: usize,
    /// Whether the mesh was re-tessellated (false also when the re-tessellation failed and
    /// the mesh was kept as it was).
    pub retessellated: bool,
}

/// A standard normal sample (Box-Muller).
pub(crate) fn normal(rng: &mut dyn RngCore) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Applies the enabled augmentations of `config` to `mesh` in place (re-tessellation, then
/// rotation, then slide, then scaling), drawing from `rng`.
pub fn augment(mesh: &mut Mesh, config: &AugmentConfig, rng: &mut dyn RngCore) -> AugmentReport {
    let mut report = AugmentReport {
        scale: [1.0; 3],
        ..AugmentReport::default()
    };
    if config.retess {
        // Both draws are always made, so the stream does not depend on the outcome.
        let pick = rng.random::<f64>() < config.retess_prob;
        let frac = if config.retess_max > config.retess_min {
            rng.random_range(config.retess_min..config.retess_max)
        } else {
            config.retess_min
        };
        if pick {
            let target = (frac * mesh.num_edges() as f64).round() as usize;
            if let Some(m) = retessellate(mesh, target, config.retess_quadric) {
                *mesh = m;
                report.retessellated = true;
            }
        }
    }
    if config.rotate && config.rotate_fraction > 0.0 {
        report.rotated = rotate_edges(mesh, config.rotate_fraction, rng);
    }
    if config.slide && config.slide_fraction > 0.0 {
        let slide = Slide {
            fraction: config.slide_fraction,
            min: config.slide_min,
            max: config.slide_max,
            min_dihedral: config.slide_min_dihedral,
        };
        report.slid = slide_vertices(mesh, &slide, rng);
    }
    if config.scale {
        let s = [0; 3].map(|_| 1.0 + config.scale_sigma * normal(rng));
        scale_axes(mesh, s);
        report.scale = s;
    }
    report
}

/// Another pure-quad tessellation of `mesh`'s surface with about `target_edges` edges: every
/// quad split into four through its edge midpoints and centre (4x the edges), then simplified
/// down to `target_edges` with quadmesh-ops' geometric priority, the quadric error weighed in
/// with weight `quadric` when it is above 0 (`quadmesh convert --method split --target-edges N
/// --quadric W`). Genus, components and boundary loops are kept. `None` when the conversion
/// refuses (then the caller keeps the mesh as it was).
#[must_use]
pub fn retessellate(mesh: &Mesh, target_edges: usize, quadric: f64) -> Option<Mesh> {
    let opts = quadmesh_ops::quadrangulate::ConvertOptions {
        method: quadmesh_ops::quadrangulate::Method::Split,
        target_edges: Some(target_edges),
        quadric,
    };
    let (m, _) = quadmesh_ops::quadrangulate::convert(mesh, &opts).ok()?;
    (m.is_pure_quad() && m.num_edges() > 0).then_some(m)
}

/// Most 1->4 splits [`canonicalise`] makes before simplifying (a 16-edge mesh reaches
/// 1,024 edges).
pub const MAX_CANONICAL_SPLITS: usize = 3;

/// How every mesh a canonical model reads is re-tessellated ([`canonicalise`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canonical {
    /// The edge count every mesh is simplified to.
    pub edges: usize,
    /// The first split is a Catmull-Clark step (vertices moved by its rules) instead of the
    /// midpoint split: a coarse, faceted input is rounded before it is simplified.
    pub smooth: bool,
    /// After the splits, every vertex of the refined mesh is moved onto its Catmull-Clark limit
    /// surface ([`quadmesh_ops::subdivide::project_to_limit`]): the smooth surface a coarse,
    /// faceted input stands for, whatever its facets, before it is simplified.
    pub limit: bool,
    /// Weight of the quadric error in the simplifier's priority
    /// ([`quadmesh_ops::QuadricPriority`]): above 0 a collapse that moves the surface away
    /// from where the refined mesh had it costs more, so thin parts (legs) are not collapsed
    /// away first because their faces are small; 0: the geometric priority alone.
    pub quadric: f64,
    /// An input with more than `presimplify` times `edges` edges is first simplified to
    /// `edges` (with the same priority) and that mesh is re-tessellated instead; 0: off. The
    /// refinement then starts from a mesh of about the target's size, as it does for the
    /// training meshes, so the final simplification removes about three quarters of the
    /// edges, as it does for them, rather than 99% of a mesh a hundred times finer (a scan,
    /// a CAD export), which leaves other quads (docs/RESULTS.md, "Fine inputs").
    pub presimplify: usize,
    /// After the first split, the refined mesh is split 1->4 again while it has fewer than
    /// `refine` times `edges` edges (at most [`MAX_CANONICAL_SPLITS`] splits in all).
    pub refine: f64,
    /// Above 0: every input with more than `coarse` times `edges` edges is first simplified
    /// to that many (with the same priority; an input that is not pure quad is split 1->4
    /// first), and that coarse mesh is refined and simplified instead; `presimplify` then
    /// does not apply. With 0.25 and `refine` 4 the two splits bring the coarse mesh back to
    /// 4 times `edges`, so the last simplification reads the simplifier's own coarse
    /// tessellation of the surface, not the input's, at the cost of a fine mesh of 4 times
    /// the target rather than 16; measured on psb-quad with 0.5 it costs a quarter of the
    /// forward pass but loses 3-9 points on other meshers (docs/RESULTS.md, "A coarse
    /// canonical start"); 0: off.
    pub coarse: f64,
}

impl Canonical {
    /// The edge count every input is first simplified to ([`Canonical::coarse`]), if on.
    #[must_use]
    pub fn coarse_edges(&self) -> Option<usize> {
        (self.coarse > 0.0).then(|| (self.coarse * self.edges as f64).round() as usize)
    }
}

/// The canonical tessellation of `mesh`'s surface with about `canonical.edges` edges, the
/// same for every input of the same shape up to what the simplifier keeps of it: every quad
/// split into four (once through its edge midpoints and centre, or by one Catmull-Clark step
/// with `canonical.smooth`; then again by midpoints while the mesh has fewer than
/// `canonical.refine` (2 by default) times the target's edges, at most [`MAX_CANONICAL_SPLITS`] splits in all; with `canonical.limit` every
/// vertex then moved onto the Catmull-Clark limit surface), then simplified with
/// quadmesh-ops' geometric priority (plus the quadric error with `canonical.quadric` above 0)
/// down to the target; an input finer than `canonical.presimplify` times the target is first
/// simplified to the target the same way (with `canonical.coarse` every input above that
/// share of the target is first simplified to it instead). The split erases the input's own
/// edge pattern, so every quad the network reads is placed by the one simplifier, at one
/// resolution, whoever meshed the input. Deterministic; genus, components and boundary loops
/// are kept.
///
/// # Errors
/// [`TrainError::Canonicalise`] (naming `path`) when a split or the simplification refuses
/// the mesh.
pub fn canonicalise(
    mesh: &Mesh,
    canonical: Canonical,
    path: &std::path::Path,
) -> Result<Mesh, TrainError> {
    use quadmesh_ops::quadrangulate::{
        ConvertError, simplify_checked_quads_with, split_checked_quads, split_to_quads_checked,
    };
    let target_edges = canonical.edges;
    let err = |source: Box<dyn std::error::Error + Send + Sync>| TrainError::Canonicalise {
        path: path.to_owned(),
        edges: target_edges,
        source,
    };
    let split_err = |e| err(Box::new(ConvertError::Quadrangulate(e)));
    // The edge count the input is simplified to first, if any: with a coarse start every
    // input above that size; else a fine input to the target (a pure-quad input only;
    // anything else goes the usual way, whose first split makes quads of it).
    let first = match canonical.coarse_edges() {
        Some(coarse) => (mesh.num_edges() > coarse).then_some(coarse),
        None => (canonical.presimplify > 0
            && mesh.num_edges() > canonical.presimplify.saturating_mul(target_edges)
            && mesh.is_pure_quad())
        .then_some(target_edges),
    };
    let presimplified;
    let mesh = if let Some(edges) = first {
        // An input that is not pure quad (a coarse start only) is split to quads for it.
        let checked = if mesh.is_pure_quad() {
            quadmesh_ops::CheckedQuads::check(mesh.clone()).map_err(|e| err(Box::new(e)))?
        } else {
            split_to_quads_checked(mesh).map_err(split_err)?
        };
        presimplified = simplify_checked_quads_with(checked, edges, canonical.quadric)
            .map_err(|e| err(Box::new(e)))?;
        &presimplified
    } else {
        mesh
    };
    // Each refined mesh is checked once, where it is made, and handed on as
    // a token, so the simplifier does not check it again.
    let mut m = if canonical.smooth {
        quadmesh_ops::subdivide::catmull_clark_checked(mesh).map_err(|e| err(Box::new(e)))?
    } else {
        split_to_quads_checked(mesh).map_err(split_err)?
    };
    for _ in 1..MAX_CANONICAL_SPLITS {
        if m.mesh().num_edges() as f64 >= canonical.refine * target_edges as f64 {
            break;
        }
        m = split_checked_quads(&m).map_err(split_err)?;
    }
    if canonical.limit {
        m = quadmesh_ops::subdivide::project_to_limit_checked(m).map_err(|e| err(Box::new(e)))?;
    }
    // `convert(Method::Pair)`'s mesh (at quadric weight 0), without rebuilding the
    // pure-quad mesh that the split made (`simplify_quads`).
    simplify_checked_quads_with(m, target_edges, canonical.quadric).map_err(|e| err(Box::new(e)))
}

/// Multiplies every coordinate axis `k` by `s[k]`.
pub fn scale_axes(mesh: &mut Mesh, s: [f64; 3]) {
    let s = DVec3::from_array(s);
    for p in mesh.positions_mut() {
        *p *= s;
    }
}

/// Unit normal of the face on the left of half-edge `h` (Newell's method), or zero.
fn face_normal(mesh: &Mesh, h: quadmesh_core::HalfedgeId) -> Option<DVec3> {
    let f = mesh.face_of(h)?;
    let mut n = DVec3::ZERO;
    let pts: Vec<DVec3> = mesh.face_vertices(f).map(|v| mesh.position(v)).collect();
    for i in 0..pts.len() {
        let a = pts[i];
        let b = pts[(i + 1) % pts.len()];
        n += a.cross(b);
    }
    Some(n.normalize_or_zero())
}

/// Dihedral angle of an edge: `pi` minus the angle between its faces' normals (pi = flat);
/// a boundary edge counts as flat.
#[must_use]
pub fn dihedral(mesh: &Mesh, e: EdgeId) -> f64 {
    let h = e.halfedge(0);
    match (face_normal(mesh, h), face_normal(mesh, h.twin())) {
        (Some(a), Some(b)) if a != DVec3::ZERO && b != DVec3::ZERO => {
            std::f64::consts::PI - a.dot(b).clamp(-1.0, 1.0).acos()
        }
        _ => std::f64::consts::PI,
    }
}

/// How [`slide_vertices`] slides (the `augment.slide_*` keys).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slide {
    /// Fraction of the vertices that slide.
    pub fraction: f64,
    /// Smallest slide, as a fraction of the edge.
    pub min: f64,
    /// Largest slide, as a fraction of the edge.
    pub max: f64,
    /// A vertex slides only when every edge around it has a dihedral angle above this.
    pub min_dihedral: f64,
}

/// Slides about `slide.fraction` of the vertices (see the module docs); returns how many slid.
pub fn slide_vertices(mesh: &mut Mesh, slide: &Slide, rng: &mut dyn RngCore) -> usize {
    let Slide {
        fraction,
        min,
        max,
        min_dihedral,
    } = *slide;
    let dihedrals: Vec<f64> = (0..mesh.edge_capacity())
        .map(|i| match mesh.edge(i) {
            Some(e) if !mesh.is_edge_deleted(e) => dihedral(mesh, e),
            _ => 0.0,
        })
        .collect();
    let mut order: Vec<_> = mesh.vertices().collect();
    order.shuffle(rng);
    let target = (fraction * order.len() as f64).round() as usize;
    let mut moved = vec![false; mesh.vertex_capacity()];
    let mut slid = 0;
    for v in order {
        if slid >= target {
            break;
        }
        if mesh.is_boundary_vertex(v) || moved[v.index()] {
            continue;
        }
        let out: Vec<_> = mesh.outgoing(v).collect();
        if out.is_empty()
            || out
                .iter()
                .any(|h| dihedrals[h.edge().index()] <= min_dihedral)
        {
            continue;
        }
        let h = out[rng.random_range(0..out.len())];
        let u = mesh.head(h);
        // Two slides along one edge toward each other could make it vanish: slide each
        // edge's endpoints at most once.
        if moved[u.index()] {
            continue;
        }
        let t = if max > min {
            rng.random_range(min..max)
        } else {
            min
        };
        let (pv, pu) = (mesh.position(v), mesh.position(u));
        if mesh.set_position(v, pv + t * (pu - pv)).is_ok() {
            moved[v.index()] = true;
            slid += 1;
        }
    }
    slid
}

/// Rotates about `fraction` of the edges with `quadmesh_ops::edge_rotate` in a random
/// direction; returns how many rotated.
///
/// Edges are tried in random order; boundary edges, edges with an endpoint of valence 3 or
/// less (a rotation would leave a doublet behind) and rotations the operator refuses are
/// skipped, so fewer edges may rotate on small or irregular meshes.
pub fn rotate_edges(mesh: &mut Mesh, fraction: f64, rng: &mut dyn RngCore) -> usize {
    let mut order: Vec<EdgeId> = mesh.edges().collect();
    order.shuffle(rng);
    let target = (fraction * order.len() as f64).round() as usize;
    let mut rec = quadmesh_ops::OpRecord::default();
    let mut rotated = 0;
    for e in order {
        if rotated >= target {
            break;
        }
        if mesh.is_boundary_edge(e) {
            continue;
        }
        let [a, b] = mesh.edge_vertices(e);
        if mesh.valence(a) <= 3 || mesh.valence(b) <= 3 {
            continue;
        }
        let dir = if rng.random::<bool>() {
            quadmesh_ops::RotateDir::Clockwise
        } else {
            quadmesh_ops::RotateDir::CounterClockwise
        };
        if quadmesh_ops::edge_rotate(mesh, e, dir, &mut rec).is_ok() {
            rotated += 1;
        }
    }
    rotated
}
