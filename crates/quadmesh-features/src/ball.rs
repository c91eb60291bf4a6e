//! Six optional channels that describe the surface around each edge at three sizes (not in
//! the paper).
//!
//! The dihedral angle measures the bending at one edge, so it measures the tessellation as
//! much as the surface: a coarse mesher's flat facet reads 0 bend inside and a sharp one at
//! its border, where a fine mesh of the same shape bends a little everywhere. These channels
//! average the surface over a ball instead, the integral-invariant way, so that how the
//! surface is cut into faces hardly matters once the ball holds several faces. Per edge, in
//! the rows of [`Mesh::edges`](quadmesh_core::Mesh::edges), for each radius
//! `r = s * R` with `s` in [`BALL_SCALES`] (`R` the RMS radius of the radial channels,
//! module `radial`), two channels:
//!
//! - **ball curvature**: `8 R ((c_r - m) . n) / r^2`, the height of the weighted centroid
//!   `c_r` of the surface within distance `r` of the edge's midpoint `m`, along the edge's
//!   outward unit normal `n`, in the units that make a sphere read `-R / rho` at every
//!   scale (`-1` on a sphere whose radius `rho` is `R`; 0 on a plane; positive where the
//!   surface is concave, as inside a cup). It is clamped to
//!   `[-BALL_CURVATURE_MAX, BALL_CURVATURE_MAX]`.
//! - **ball area**: `ln(W_r / (pi r^2 / 3))`, the log of the weighted area within the ball
//!   over that of a flat disc (0 on a plane and, exactly, on a sphere of radius at least
//!   `r / 2`: Archimedes' cap area is `pi d^2` in the chord length `d`; negative on a thin
//!   part narrower than the ball, positive where other surface crowds in), clamped to
//!   `[-BALL_AREA_LOG_MAX, BALL_AREA_LOG_MAX]`.
//!
//! The weight of a face whose centroid lies at distance `d < r` from `m` is its area times
//! `(1 - d^2 / r^2)^2`, a kernel that goes smoothly to zero at the ball's border, so a face
//! entering or leaving the ball changes the sums continuously; faces farther than `r` weigh
//! nothing. The normal is the radial channels' edge normal, made outward by the same
//! volume sign; on a mesh with no outward side (zero volume to within rounding) the curvature
//! is its absolute value.
//!
//! **Cost.** Each edge is weighed against every face, `E x F` distance tests (about 1.6
//! million at 1,800 edges, a few milliseconds), the edges spread over rayon's threads (a
//! row is its edge's alone, so the rows do not depend on the thread count). Above
//! [`BALL_SAMPLE_MAX`] live faces, every `F / BALL_SAMPLE_MAX`-th face in index order stands
//! for its neighbours (its area scaled up to keep the total), so the cost stays linear in
//! the edges; the rows then depend on the
//! face order, which they do not below the limit.
//!
//! **Resolution.** Faces count as points at their centroids, so a ball needs faces that are
//! small against it: they are meant for meshes of a few hundred faces or more (the network's
//! canonical tessellation has about 900). Around an edge of a unit cube (6 faces) the two
//! smaller balls hold no centroid at all.
//!
//! **Invariance.** Translation, rotation, reflection of a closed mesh, uniform scale, vertex
//! relabelling, face order (below the sample limit) and orientation. Degenerate geometry
//! reads neutral: a zero radius gives 0 and 0 everywhere, an empty ball or zero normal a
//! curvature of 0, and an empty ball an area of `-BALL_AREA_LOG_MAX`.

use glam::DVec3;
use quadmesh_core::{EdgeId, Mesh};
use rayon::prelude::*;

use crate::radial::ShapeFrame;

/// The ball radii in RMS radii of the shape.
pub const BALL_SCALES: [f64; 3] = [0.35, 0.7, 1.4];

/// Number of ball channels per edge (curvature and area at each of [`BALL_SCALES`]).
pub const NUM_BALL: usize = 2 * BALL_SCALES.len();

/// Names of the ball channels, in order.
pub const BALL_NAMES: [&str; NUM_BALL] = [
    "ball_curvature_0.35",
    "ball_area_0.35",
    "ball_curvature_0.7",
    "ball_area_0.7",
    "ball_curvature_1.4",
    "ball_area_1.4",
];

/// Ball curvatures are clamped to `[-BALL_CURVATURE_MAX, BALL_CURVATURE_MAX]`.
pub const BALL_CURVATURE_MAX: f64 = 8.0;

/// Log area ratios are clamped to `[-BALL_AREA_LOG_MAX, BALL_AREA_LOG_MAX]`.
pub const BALL_AREA_LOG_MAX: f64 = 4.0;

/// At most this many faces are weighed per edge (see the module docs).
pub const BALL_SAMPLE_MAX: usize = 4096;

/// The ball channels of every edge, `E x 6` row-major (see the module documentation).
#[must_use]
pub fn ball(mesh: &Mesh) -> Vec<f32> {
    let mut out = Vec::new();
    ball_into(mesh, &mut out);
    out
}

/// [`ball`] into a reused buffer (cleared first).
pub fn ball_into(mesh: &Mesh, out: &mut Vec<f32>) {
    out.clear();
    out.reserve(NUM_BALL * mesh.num_edges());
    let frame = ShapeFrame::new(mesh);
    let radius = frame.radius;
    if !(radius > 0.0 && radius.is_finite()) {
        out.resize(NUM_BALL * mesh.num_edges(), 0.0);
        return;
    }
    let live: Vec<usize> = mesh.faces().map(|f| f.index()).collect();
    let (picked, scale): (Vec<usize>, f64) = if live.len() > BALL_SAMPLE_MAX {
        let n = live.len();
        let picked = (0..BALL_SAMPLE_MAX)
            .map(|i| live[i * n / BALL_SAMPLE_MAX])
            .collect();
        (picked, n as f64 / BALL_SAMPLE_MAX as f64)
    } else {
        (live, 1.0)
    };
    let mut faces = Weighed::default();
    for &f in &picked {
        let (c, a2) = frame.faces[f];
        faces.cx.push(c.x);
        faces.cy.push(c.y);
        faces.cz.push(c.z);
        faces.area.push(0.5 * a2.length() * scale);
    }
    let r2: [f64; 3] = BALL_SCALES.map(|s| (s * radius) * (s * radius));
    let inv_r2 = r2.map(|r2| 1.0 / r2);
    let p = mesh.positions();
    let edges: Vec<EdgeId> = mesh.edges().collect();
    out.resize(NUM_BALL * edges.len(), 0.0);
    // Each row depends on its edge alone, so the rows are filled in parallel (the same
    // numbers as one thread, in the same order within each row's sums).
    out.par_chunks_mut(NUM_BALL)
        .zip(edges.par_iter())
        .with_min_len(EDGES_PER_TASK)
        .for_each(|(row, &e)| {
            let [a, b] = mesh.edge_vertices(e);
            let m = 0.5 * (p[a.index()] + p[b.index()]);
            let n = frame.edge_normal(mesh, e).normalize_or_zero() * frame.outward;
            let (w, h) = faces.weigh(m, n, &inv_r2);
            for k in 0..3 {
                row[2 * k] = ball_curvature(w[k], h[k], radius, r2[k], frame.oriented);
                row[2 * k + 1] = ball_log_area(w[k], r2[k]);
            }
        });
}

/// Edges per rayon task: each weighs every face, so a few dozen already pay for a task.
const EDGES_PER_TASK: usize = 32;

/// The curvature channel of one scale from the weighed area `w` and height sum `h`.
fn ball_curvature(w: f64, h: f64, radius: f64, r2: f64, oriented: bool) -> f32 {
    let curvature = if w > 0.0 {
        let c = 8.0 * radius * (h / w) / r2;
        let c = if oriented { c } else { c.abs() };
        c.clamp(-BALL_CURVATURE_MAX, BALL_CURVATURE_MAX)
    } else {
        0.0
    };
    if curvature.is_finite() {
        curvature as f32
    } else {
        0.0
    }
}

/// The log area channel of one scale from the weighed area `w`.
fn ball_log_area(w: f64, r2: f64) -> f32 {
    let disc = std::f64::consts::PI * r2 / 3.0;
    let log_area = if w > 0.0 {
        (w / disc).ln().clamp(-BALL_AREA_LOG_MAX, BALL_AREA_LOG_MAX)
    } else {
        -BALL_AREA_LOG_MAX
    };
    if log_area.is_finite() {
        log_area as f32
    } else {
        -BALL_AREA_LOG_MAX as f32
    }
}

/// The weighed faces, as separate coordinate arrays: centroid and area.
#[derive(Default)]
struct Weighed {
    cx: Vec<f64>,
    cy: Vec<f64>,
    cz: Vec<f64>,
    area: Vec<f64>,
}

impl Weighed {
    /// Per scale, the kernel-weighted area of the faces around `m` and the weighted sum of
    /// their heights along `n` (faces beyond the largest ball are skipped).
    fn weigh(&self, m: DVec3, n: DVec3, inv_r2: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        let (mut w, mut h) = ([0.0f64; 3], [0.0f64; 3]);
        let faces = self
            .cx
            .iter()
            .zip(&self.cy)
            .zip(self.cz.iter().zip(&self.area));
        for ((&x, &y), (&z, &a)) in faces {
            let (dx, dy, dz) = (x - m.x, y - m.y, z - m.z);
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 * inv_r2[2] >= 1.0 {
                continue;
            }
            let dn = dx * n.x + dy * n.y + dz * n.z;
            for k in 0..3 {
                let t = 1.0 - d2 * inv_r2[k];
                if t > 0.0 {
                    let weight = a * t * t;
                    w[k] += weight;
                    h[k] += weight * dn;
                }
            }
        }
        (w, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadmesh_core::testing::{cube_sphere, grid};

    /// On a sphere of radius 1 (which is its own RMS radius, nearly) every edge reads a
    /// curvature near -1 and an area ratio near 1 at every scale, at 1,728 edges as at 6,912.
    #[test]
    fn a_sphere_reads_minus_one_and_a_flat_disc_area() {
        for n in [12, 24] {
            let m = cube_sphere(n, true).mesh();
            let rows = ball(&m);
            assert_eq!(rows.len(), NUM_BALL * m.num_edges());
            for row in rows.chunks_exact(NUM_BALL) {
                for k in 0..3 {
                    let (c, a) = (row[2 * k], row[2 * k + 1]);
                    assert!((c + 1.0).abs() < 0.25, "n {n} scale {k}: curvature {c}");
                    assert!(a.abs() < 0.2, "n {n} scale {k}: log area {a}");
                }
            }
        }
    }

    /// A flat grid has no outward side and no bend: every curvature is 0.
    #[test]
    fn a_plane_has_zero_curvature() {
        let g = grid(8, 8).mesh();
        let rows = ball(&g);
        assert!(
            rows.chunks_exact(NUM_BALL)
                .all(|r| r[0].abs() < 1e-6 && r[2].abs() < 1e-6 && r[4].abs() < 1e-6)
        );
    }

    /// Flipping a closed mesh inside out gives the same rows (the normal is made outward).
    #[test]
    fn a_cube_is_convex_either_way_round() {
        let spec = cube_sphere(4, false);
        let mut flipped = spec.clone();
        flipped.quads.iter_mut().for_each(|q| q.reverse());
        let (ma, mb) = (spec.mesh(), flipped.mesh());
        let (a, b) = (ball(&ma), ball(&mb));
        for (j, eb) in mb.edges().enumerate() {
            let [u, v] = mb.edge_vertices(eb);
            let (u, v) = (ma.vertex(u.index()), ma.vertex(v.index()));
            let (u, v) = (u.expect("vertex"), v.expect("vertex"));
            let i = ma.find_halfedge(u, v).expect("same edges").edge().index();
            for k in 0..NUM_BALL {
                let (x, y) = (a[NUM_BALL * i + k], b[NUM_BALL * j + k]);
                assert!((x - y).abs() < 1e-5, "edge {i} channel {k}: {x} vs {y}");
            }
        }
        assert!(a.chunks_exact(NUM_BALL).all(|r| r[4] < 0.0));
    }
}
