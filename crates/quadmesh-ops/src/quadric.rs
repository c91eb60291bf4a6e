//! A simplification priority that remembers the surface: Tarini's geometric cost plus the
//! quadric error of each collapse (Garland and Heckbert's plane quadrics, on quads).
//!
//! [`GeometricPriority`] takes short edges and thin quads first. That makes the faces even in
//! size, but it also means that a thin part of a shape, whose faces are small because the part
//! is thin (a table leg, an ant's leg), is collapsed first, again and again, until it has
//! shrunk to a sliver or gone: the faces there stay small however often they are collapsed.
//! Whether that happens depends on how the input was meshed (small even quads on a leg go
//! first; long thin ones along it survive), so two tessellations of one shape can come out as
//! two different shapes.
//!
//! [`QuadricPriority`] keeps, per vertex, the quadric of the planes of the faces around it in
//! the mesh it started from (each face's plane through its centroid, weighted by its area),
//! summed when two vertices merge. A collapse costs
//! `sqrt(g^2 + weight * E / A)`: `g` the geometric cost, `E` the merged quadric evaluated at
//! the merged vertex's position (the area-weighted sum of its squared distances to the
//! remembered planes), `A` the mean face area of the starting mesh. On a flat region `E` is
//! zero and the order is the geometric one; shortening a leg moves its tip off the planes of
//! its end, which costs more the further it has moved. `weight = 0` gives exactly the
//! geometric costs.
//!
//! The merged position is the one [`simplify`](crate::simplify::simplify) places the vertex at:
//! the boundary vertex when exactly one of the two is on the boundary, else the midpoint.

use quadmesh_core::{DVec3, EdgeId, FaceId, Mesh, VertexId};

use crate::record::OpRecord;
use crate::simplify::{GeometricPriority, Priority};

/// A symmetric 4x4 plane quadric: `[a11 a12 a13 a14 a22 a23 a24 a33 a34 a44]`.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
struct Quadric([f64; 10]);

impl Quadric {
    /// `w` times the squared distance to the plane `n . x + d = 0` (`n` a unit vector).
    fn plane(n: DVec3, d: f64, w: f64) -> Self {
        Self([
            w * n.x * n.x,
            w * n.x * n.y,
            w * n.x * n.z,
            w * n.x * d,
            w * n.y * n.y,
            w * n.y * n.z,
            w * n.y * d,
            w * n.z * n.z,
            w * n.z * d,
            w * d * d,
        ])
    }

    fn add(&mut self, o: &Self, s: f64) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += s * b;
        }
    }

    /// `[p 1] Q [p 1]^T`.
    fn eval(&self, p: DVec3) -> f64 {
        let [a11, a12, a13, a14, a22, a23, a24, a33, a34, a44] = self.0;
        let (x, y, z) = (p.x, p.y, p.z);
        x * (a11 * x + 2.0 * (a12 * y + a13 * z + a14))
            + y * (a22 * y + 2.0 * (a23 * z + a24))
            + z * (a33 * z + 2.0 * a34)
            + a44
    }
}

/// [`GeometricPriority`] plus the quadric error of each collapse (see the module docs).
#[derive(Clone, Debug)]
pub struct QuadricPriority {
    /// The geometric part.
    pub base: GeometricPriority,
    /// Weight of the quadric error against the squared geometric cost (0: the geometric
    /// order exactly).
    pub weight: f64,
    quadrics: Vec<Quadric>,
    /// Mean face area of the starting mesh (1 when it has no area).
    area_ref: f64,
}

impl QuadricPriority {
    /// The quadrics of `mesh`'s face planes at its vertices; the priority for simplifying
    /// `mesh` (its vertex slots are what the costs are looked up by).
    #[must_use]
    pub fn new(mesh: &Mesh, weight: f64) -> Self {
        let mut quadrics = vec![Quadric::default(); mesh.vertex_capacity()];
        let (mut area_sum, mut faces) = (0.0, 0usize);
        let mut corners: Vec<VertexId> = Vec::with_capacity(8);
        for f in mesh.faces() {
            corners.clear();
            corners.extend(mesh.face_vertices(f));
            let k = corners.len();
            let (mut n, mut c) = (DVec3::ZERO, DVec3::ZERO);
            for i in 0..k {
                let (a, b) = (
                    mesh.position(corners[i]),
                    mesh.position(corners[(i + 1) % k]),
                );
                n += a.cross(b);
                c += a;
            }
            let area = 0.5 * n.length();
            faces += 1;
            if !(area > 0.0 && area.is_finite()) {
                continue;
            }
            area_sum += area;
            let n = n / (2.0 * area);
            let c = c / k as f64;
            let q = Quadric::plane(n, -n.dot(c), area);
            for &v in &corners {
                quadrics[v.index()].add(&q, 1.0);
            }
        }
        let area_ref = if faces > 0 && area_sum > 0.0 {
            area_sum / faces as f64
        } else {
            1.0
        };
        Self {
            base: GeometricPriority::default(),
            weight,
            quadrics,
            area_ref,
        }
    }

    /// The position `simplify` gives the merge of `a` and `b`.
    fn placement(mesh: &Mesh, a: VertexId, b: VertexId) -> DVec3 {
        match (mesh.is_boundary_vertex(a), mesh.is_boundary_vertex(b)) {
            (true, false) => mesh.position(a),
            (false, true) => mesh.position(b),
            _ => 0.5 * (mesh.position(a) + mesh.position(b)),
        }
    }

    /// The quadric error of merging `a` and `b`, over the reference area.
    fn error(&self, mesh: &Mesh, a: VertexId, b: VertexId) -> f64 {
        let (Some(qa), Some(qb)) = (self.quadrics.get(a.index()), self.quadrics.get(b.index()))
        else {
            return 0.0;
        };
        let mut q = *qa;
        q.add(qb, 1.0);
        (q.eval(Self::placement(mesh, a, b)) / self.area_ref).max(0.0)
    }

    fn combine(&self, g: f64, err: f64) -> f64 {
        if self.weight == 0.0 {
            g
        } else {
            (g * g + self.weight * err).sqrt()
        }
    }
}

impl Priority for QuadricPriority {
    fn edge_cost(&mut self, mesh: &Mesh, e: EdgeId) -> Option<f64> {
        let g = self.base.edge_cost(mesh, e)?;
        let [a, b] = mesh.edge_vertices(e);
        Some(self.combine(g, self.error(mesh, a, b)))
    }

    fn diagonal_cost(&mut self, mesh: &Mesh, f: FaceId, a: VertexId, b: VertexId) -> Option<f64> {
        let g = self.base.diagonal_cost(mesh, f, a, b)?;
        Some(self.combine(g, self.error(mesh, a, b)))
    }

    fn quad_diagonal_costs(
        &mut self,
        mesh: &Mesh,
        f: FaceId,
        c: [VertexId; 4],
    ) -> [Option<f64>; 2] {
        let [g0, g1] = self.base.quad_diagonal_costs(mesh, f, c);
        [
            g0.map(|g| self.combine(g, self.error(mesh, c[0], c[2]))),
            g1.map(|g| self.combine(g, self.error(mesh, c[1], c[3]))),
        ]
    }

    fn performed(&mut self, _mesh: &Mesh, rec: &OpRecord) {
        let removed = rec.removed_vertices();
        match rec.kept_vertex() {
            // a collapse: the survivor takes the planes of the vertex merged into it
            Some(k) => {
                for &r in removed {
                    if let Some(&q) = self.quadrics.get(r.index())
                        && let Some(t) = self.quadrics.get_mut(k.index())
                    {
                        t.add(&q, 1.0);
                    }
                }
            }
            // a doublet removal: its vertex's planes are shared by the vertices around it
            None => {
                let around = || {
                    rec.touched_vertices()
                        .iter()
                        .filter(|v| !removed.contains(v))
                };
                let count = around().count();
                if count == 0 {
                    return;
                }
                let s = 1.0 / count as f64;
                for &r in removed {
                    let Some(&q) = self.quadrics.get(r.index()) else {
                        continue;
                    };
                    for t in around() {
                        if let Some(dst) = self.quadrics.get_mut(t.index()) {
                            dst.add(&q, s);
                        }
                    }
                }
            }
        }
    }
}
