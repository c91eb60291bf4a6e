//! Proptest strategies for random valid pure-quad meshes (feature `proptest`).
//!
//! Every generated [`MeshSpec`] records the topology its construction
//! implies (Euler characteristic, genus, components, boundary loops) so tests
//! can compare it with what the mesh reports.

use std::collections::HashMap;

use glam::DVec3;
use proptest::prelude::*;

use crate::Mesh;

/// Positions and quads of a generated mesh with the topology they imply.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSpec {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Quads (0-based, counter-clockwise seen from outside).
    pub quads: Vec<[u32; 4]>,
    /// Implied Euler characteristic V - E + F.
    pub euler: i64,
    /// Implied total genus.
    pub genus: i64,
    /// Implied number of connected components.
    pub components: usize,
    /// Implied number of boundary loops.
    pub boundary_loops: usize,
}

impl MeshSpec {
    /// Build the mesh (generated specs are always valid).
    pub fn mesh(&self) -> Mesh {
        match Mesh::from_quads(&self.positions, &self.quads) {
            Ok(m) => m,
            Err(e) => panic!("generated mesh must be valid: {e}"),
        }
    }

    /// Merge several specs into one mesh of several components.
    pub fn union(parts: &[MeshSpec]) -> MeshSpec {
        let mut out = MeshSpec {
            positions: Vec::new(),
            quads: Vec::new(),
            euler: 0,
            genus: 0,
            components: 0,
            boundary_loops: 0,
        };
        for (k, p) in parts.iter().enumerate() {
            let base = out.positions.len() as u32;
            let shift = DVec3::new(3.0 * k as f64, 0.0, 0.0);
            out.positions.extend(p.positions.iter().map(|&q| q + shift));
            out.quads
                .extend(p.quads.iter().map(|q| q.map(|i| i + base)));
            out.euler += p.euler;
            out.genus += p.genus;
            out.components += p.components;
            out.boundary_loops += p.boundary_loops;
        }
        out
    }

    /// Move every vertex by up to `amount` times the smallest edge length in
    /// each coordinate (`unit` values in -1..1, three per vertex, cycled).
    pub fn jitter(&mut self, amount: f64, unit: &[f64]) {
        if unit.is_empty() {
            return;
        }
        let mut min_len = f64::INFINITY;
        for q in &self.quads {
            for k in 0..4 {
                let d = self.positions[q[k] as usize] - self.positions[q[(k + 1) % 4] as usize];
                min_len = min_len.min(d.length());
            }
        }
        let s = amount * min_len;
        for (i, p) in self.positions.iter_mut().enumerate() {
            let u = |k: usize| unit[(3 * i + k) % unit.len()];
            *p += DVec3::new(u(0), u(1), u(2)) * s;
        }
    }

    /// Relabel vertices by `perm` (new index of each old vertex).
    pub fn relabel(&mut self, perm: &[u32]) {
        let mut pos = vec![DVec3::ZERO; self.positions.len()];
        for (old, &new) in perm.iter().enumerate() {
            pos[new as usize] = self.positions[old];
        }
        self.positions = pos;
        for q in &mut self.quads {
            *q = q.map(|i| perm[i as usize]);
        }
    }

    /// Reorder faces by `order` (a permutation of face indices) and rotate the
    /// starting corner of face `i` by `starts[i % starts.len()]`.
    pub fn shuffle_faces(&mut self, order: &[usize], starts: &[usize]) {
        let mut quads: Vec<[u32; 4]> = order.iter().map(|&i| self.quads[i]).collect();
        if !starts.is_empty() {
            for (i, q) in quads.iter_mut().enumerate() {
                q.rotate_left(starts[i % starts.len()] % 4);
            }
        }
        self.quads = quads;
    }
}

/// An open `nx` by `ny` grid of unit quads in the plane z = 0.
pub fn grid(nx: usize, ny: usize) -> MeshSpec {
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push(DVec3::new(i as f64, j as f64, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut quads = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            quads.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    MeshSpec {
        positions,
        quads,
        euler: 1,
        genus: 0,
        components: 1,
        boundary_loops: 1,
    }
}

/// A cube whose faces are split `n` by `n`, projected onto the unit sphere
/// when `sphere` is true (genus 0, closed).
pub fn cube_sphere(n: usize, sphere: bool) -> MeshSpec {
    let n = n.max(1);
    let mut spec = lattice_box([n, n, n]);
    for p in &mut spec.positions {
        let c = *p / n as f64 * 2.0 - 1.0;
        *p = if sphere { c.normalize() } else { c };
    }
    spec
}

/// The surface of a box of `n[0] x n[1] x n[2]` unit cells with a corner at the origin
/// (each `n[k]` at least 1): a closed genus-0 mesh of quads, each side split into its cells,
/// facing outward.
pub fn lattice_box(n: [usize; 3]) -> MeshSpec {
    let n = n.map(|k| k.max(1) as i64);
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut quads = Vec::new();
    let mut vid = |p: [i64; 3], positions: &mut Vec<DVec3>| -> u32 {
        *index.entry(p).or_insert_with(|| {
            positions.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            (positions.len() - 1) as u32
        })
    };
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, n[axis]] {
            for i in 0..n[u] {
                for j in 0..n[v] {
                    let corner = |di: i64, dj: i64| {
                        let mut p = [0i64; 3];
                        p[axis] = side;
                        p[u] = i + di;
                        p[v] = j + dj;
                        p
                    };
                    let mut c = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    // u x v = +axis: counter-clockwise seen from +axis side
                    if side == 0 {
                        c.reverse();
                    }
                    quads.push(c.map(|p| vid(p, &mut positions)));
                }
            }
        }
    }
    MeshSpec {
        positions,
        quads,
        euler: 2,
        genus: 0,
        components: 1,
        boundary_loops: 0,
    }
}

/// A torus of `nu` by `nv` quads (both at least 3; genus 1, closed).
pub fn torus(nu: usize, nv: usize) -> MeshSpec {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let (big, small) = (1.0, 0.4);
    let mut positions = Vec::new();
    for i in 0..nu {
        let a = i as f64 / nu as f64 * std::f64::consts::TAU;
        for j in 0..nv {
            let b = j as f64 / nv as f64 * std::f64::consts::TAU;
            let r = big + small * b.cos();
            positions.push(DVec3::new(r * a.cos(), r * a.sin(), small * b.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut quads = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            quads.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    MeshSpec {
        positions,
        quads,
        euler: 0,
        genus: 1,
        components: 1,
        boundary_loops: 0,
    }
}

/// One random base shape: open grid, cube-sphere or torus.
pub fn arb_base() -> impl Strategy<Value = MeshSpec> {
    prop_oneof![
        (1usize..7, 1usize..7).prop_map(|(x, y)| grid(x, y)),
        (1usize..5, any::<bool>()).prop_map(|(n, s)| cube_sphere(n, s)),
        (3usize..7, 3usize..7).prop_map(|(u, v)| torus(u, v)),
    ]
}

/// Only closed shapes (cube-spheres and tori).
pub fn arb_closed_base() -> impl Strategy<Value = MeshSpec> {
    prop_oneof![
        (2usize..6, any::<bool>()).prop_map(|(n, s)| cube_sphere(n, s)),
        (3usize..8, 3usize..8).prop_map(|(u, v)| torus(u, v)),
    ]
}

/// Apply random jitter, vertex relabelling, face order and starting corners.
pub fn scramble(spec: MeshSpec) -> impl Strategy<Value = MeshSpec> {
    let nv = spec.positions.len();
    let nf = spec.quads.len();
    (
        Just(spec),
        Just((0..nv as u32).collect::<Vec<u32>>()).prop_shuffle(),
        Just((0..nf).collect::<Vec<usize>>()).prop_shuffle(),
        proptest::collection::vec(0usize..4, 1..8),
        proptest::collection::vec(-1.0f64..1.0, 3..24),
        0.0f64..0.2,
    )
        .prop_map(|(mut s, perm, order, starts, unit, amount)| {
            s.jitter(amount, &unit);
            s.relabel(&perm);
            s.shuffle_faces(&order, &starts);
            s
        })
}

/// A random valid pure-quad mesh: one to three components drawn from
/// [`arb_base`], scrambled.
pub fn arb_quad_mesh() -> impl Strategy<Value = MeshSpec> {
    proptest::collection::vec(arb_base(), 1..=3)
        .prop_map(|parts| MeshSpec::union(&parts))
        .prop_flat_map(scramble)
}

/// A random closed valid pure-quad mesh (one or two components), scrambled.
pub fn arb_closed_quad_mesh() -> impl Strategy<Value = MeshSpec> {
    proptest::collection::vec(arb_closed_base(), 1..=2)
        .prop_map(|parts| MeshSpec::union(&parts))
        .prop_flat_map(scramble)
}
