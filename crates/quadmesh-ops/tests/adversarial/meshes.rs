//! Adversarial but valid quad meshes, shared by the adversarial tests of
//! quadmesh-ops and quadmesh-features (the latter includes this file by
//! path). Each builder returns positions and counter-clockwise quads; every
//! one is checked to build, with the topology it claims, by `all_build`.
#![allow(dead_code)]

use std::f64::consts::TAU;

use quadmesh_core::testing::{MeshSpec, cube_sphere, grid, torus};
use quadmesh_core::{DVec3, Mesh};

/// A named adversarial mesh and the topology it must have.
#[derive(Clone, Debug)]
pub struct Case {
    /// Short name for messages.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Quads, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
    /// Expected genus (total over components).
    pub genus: i64,
    /// Expected number of connected components.
    pub components: usize,
    /// Expected number of boundary loops.
    pub boundary_loops: usize,
}

impl Case {
    /// Build it; these inputs are valid by construction, so a failure is a
    /// bug in the builder or in quadmesh-core.
    pub fn mesh(&self) -> Mesh {
        match Mesh::from_quads(&self.positions, &self.quads) {
            Ok(m) => m,
            Err(e) => panic!("{}: adversarial mesh does not build: {e}", self.name),
        }
    }

    fn from_spec(name: impl Into<String>, s: MeshSpec) -> Case {
        Case {
            name: name.into(),
            positions: s.positions,
            quads: s.quads,
            genus: s.genus,
            components: s.components,
            boundary_loops: s.boundary_loops,
        }
    }
}

/// An open disc of `n` quads around one centre vertex of valence `n`
/// (`n >= 3`): spokes at radius 1, rim vertices between them at radius 1.5.
pub fn fan(n: usize) -> Case {
    let mut positions = vec![DVec3::ZERO];
    for i in 0..2 * n {
        let a = TAU * i as f64 / (2 * n) as f64;
        let r = if i % 2 == 0 { 1.0 } else { 1.5 };
        positions.push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
    }
    let ring = |k: usize| (1 + k % (2 * n)) as u32;
    let quads = (0..n)
        .map(|i| [0, ring(2 * i), ring(2 * i + 1), ring(2 * i + 2)])
        .collect();
    Case {
        name: format!("fan{n}"),
        positions,
        quads,
        genus: 0,
        components: 1,
        boundary_loops: 1,
    }
}

/// A closed sphere with two poles of valence `n`: a fan of `n` quads at
/// each pole and `rings` latitude bands of `2n` quads between them.
pub fn two_pole_sphere(n: usize, rings: usize) -> Case {
    let m = 2 * n;
    let layers = rings + 1; // latitude circles of m vertices
    let mut positions = vec![DVec3::new(0.0, 0.0, 1.0)];
    for k in 0..layers {
        let polar = std::f64::consts::PI * (k + 1) as f64 / (layers + 1) as f64;
        for j in 0..m {
            let a = TAU * j as f64 / m as f64;
            positions.push(DVec3::new(
                polar.sin() * a.cos(),
                polar.sin() * a.sin(),
                polar.cos(),
            ));
        }
    }
    let bottom = positions.len() as u32;
    positions.push(DVec3::new(0.0, 0.0, -1.0));
    let at = |k: usize, j: usize| (1 + k * m + j % m) as u32;
    let mut quads = Vec::new();
    for i in 0..n {
        quads.push([0, at(0, 2 * i), at(0, 2 * i + 1), at(0, 2 * i + 2)]);
    }
    for k in 0..rings {
        for j in 0..m {
            quads.push([at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1)]);
        }
    }
    let last = layers - 1;
    for i in 0..n {
        quads.push([
            bottom,
            at(last, 2 * i + 2),
            at(last, 2 * i + 1),
            at(last, 2 * i),
        ]);
    }
    Case {
        name: format!("two_pole_sphere{n}x{rings}"),
        positions,
        quads,
        genus: 0,
        components: 1,
        boundary_loops: 0,
    }
}

/// A 1 x `n` strip: every vertex is on the boundary.
pub fn strip(n: usize) -> Case {
    Case::from_spec(format!("strip1x{n}"), grid(1, n))
}

/// Split every `every`-th quad `(a, b, c, d)` of `base` into `(a, b, c, v)`
/// and `(a, v, c, d)` around a new vertex `v` near its centre: `v` is an
/// interior vertex of valence 2, the centre of a doublet.
pub fn with_doublets(base: Case, every: usize) -> Case {
    let mut positions = base.positions;
    let mut quads = Vec::new();
    for (i, q) in base.quads.iter().enumerate() {
        if i % every.max(1) != 0 {
            quads.push(*q);
            continue;
        }
        let [a, b, c, d] = *q;
        let centre = (positions[a as usize]
            + positions[b as usize]
            + positions[c as usize]
            + positions[d as usize])
            * 0.25;
        let v = positions.len() as u32;
        positions.push(centre);
        quads.push([a, b, c, v]);
        quads.push([a, v, c, d]);
    }
    Case {
        name: format!("{}+doublets/{every}", base.name),
        positions,
        quads,
        ..base
    }
}

/// The unit cube: 8 vertices, 12 edges, 6 faces.
pub fn cube() -> Case {
    Case::from_spec("cube", cube_sphere(1, false))
}

/// A `w` x `h` grid of unit cells with the cells in `holes` removed,
/// thickened into a closed plate of height 1 (top, bottom and walls along
/// every boundary edge). Genus = number of holes, when the holes share no
/// vertex with each other or the outer rim.
pub fn holed_plate(w: usize, h: usize, holes: &[(usize, usize)]) -> Case {
    let solid = |i: isize, j: isize| {
        i >= 0
            && j >= 0
            && (i as usize) < w
            && (j as usize) < h
            && !holes.contains(&(i as usize, j as usize))
    };
    let top = |i: usize, j: usize| (j * (w + 1) + i) as u32;
    let layer = ((w + 1) * (h + 1)) as u32;
    let bot = |i: usize, j: usize| layer + top(i, j);
    let mut positions = Vec::new();
    for z in [1.0, 0.0] {
        for j in 0..=h {
            for i in 0..=w {
                positions.push(DVec3::new(i as f64, j as f64, z));
            }
        }
    }
    let mut quads = Vec::new();
    for j in 0..h {
        for i in 0..w {
            if !solid(i as isize, j as isize) {
                continue;
            }
            quads.push([top(i, j), top(i + 1, j), top(i + 1, j + 1), top(i, j + 1)]);
            quads.push([bot(i, j), bot(i, j + 1), bot(i + 1, j + 1), bot(i + 1, j)]);
            // directed top edges p -> q of this cell, with the neighbour across
            let (ii, jj) = (i as isize, j as isize);
            let sides = [
                ((i, j), (i + 1, j), (ii, jj - 1)),
                ((i + 1, j), (i + 1, j + 1), (ii + 1, jj)),
                ((i + 1, j + 1), (i, j + 1), (ii, jj + 1)),
                ((i, j + 1), (i, j), (ii - 1, jj)),
            ];
            for ((pi, pj), (qi, qj), (ni, nj)) in sides {
                if !solid(ni, nj) {
                    quads.push([top(qi, qj), top(pi, pj), bot(pi, pj), bot(qi, qj)]);
                }
            }
        }
    }
    // drop unused vertices (hole-only corners do not exist: every grid
    // vertex touches a solid cell when holes are isolated, but be safe)
    let mut used = vec![u32::MAX; positions.len()];
    let mut kept = Vec::new();
    for q in &mut quads {
        for c in q.iter_mut() {
            if used[*c as usize] == u32::MAX {
                used[*c as usize] = kept.len() as u32;
                kept.push(positions[*c as usize]);
            }
            *c = used[*c as usize];
        }
    }
    Case {
        name: format!("plate{w}x{h}-{}holes", holes.len()),
        positions: kept,
        quads,
        genus: holes.len() as i64,
        components: 1,
        boundary_loops: 0,
    }
}

/// A closed genus-6 mesh: a 7 x 5 plate with six isolated square holes.
pub fn genus6() -> Case {
    holed_plate(7, 5, &[(1, 1), (3, 1), (5, 1), (1, 3), (3, 3), (5, 3)])
}

/// Two components of very different sizes: a cube and a `nu` x `nv` torus.
pub fn cube_and_torus(nu: usize, nv: usize) -> Case {
    let s = MeshSpec::union(&[cube_sphere(1, false), torus(nu, nv)]);
    Case::from_spec(format!("cube+torus{nu}x{nv}"), s)
}

/// A torus of `nu * nv` quads (`2 nu nv` edges).
pub fn big_torus(nu: usize, nv: usize) -> Case {
    Case::from_spec(format!("torus{nu}x{nv}"), torus(nu, nv))
}

/// `base` with zero-area quads: every vertex of every `every`-th face
/// moved onto that face's first corner (the faces then have zero area and
/// zero-length sides; their neighbours become degenerate too).
pub fn zero_area(base: Case, every: usize) -> Case {
    let mut positions = base.positions;
    for (i, q) in base.quads.iter().enumerate() {
        if i % every.max(1) == 0 {
            let p = positions[q[0] as usize];
            for &c in &q[1..] {
                positions[c as usize] = p;
            }
        }
    }
    Case {
        name: format!("{}+zero_area/{every}", base.name),
        positions,
        ..base
    }
}

/// `base` with every vertex at one point.
pub fn all_at_one_point(base: Case) -> Case {
    let n = base.positions.len();
    Case {
        name: format!("{}+one_point", base.name),
        positions: vec![DVec3::new(0.5, -2.0, 3.0); n],
        ..base
    }
}

/// `base` flattened onto a line (all quads have zero area, sides do not).
pub fn collinear(base: Case) -> Case {
    let positions = base
        .positions
        .iter()
        .map(|p| DVec3::new(p.x + 2.0 * p.y + 3.0 * p.z, 0.0, 0.0))
        .collect();
    Case {
        name: format!("{}+collinear", base.name),
        positions,
        ..base
    }
}

/// `base` scaled by `s` (1e30, 1e300, 1e-300: still finite).
pub fn scaled(base: Case, s: f64) -> Case {
    Case {
        name: format!("{}*{s:e}", base.name),
        positions: base.positions.iter().map(|&p| p * s).collect(),
        ..base
    }
}

/// The small adversarial meshes (each well under 10k edges).
pub fn small_cases() -> Vec<Case> {
    vec![
        fan(24),
        fan(3),
        two_pole_sphere(24, 3),
        strip(12),
        strip(1),
        with_doublets(Case::from_spec("cube_sphere3", cube_sphere(3, true)), 1),
        with_doublets(Case::from_spec("torus6x5", torus(6, 5)), 2),
        with_doublets(Case::from_spec("grid4x3", grid(4, 3)), 1),
        with_doublets(cube(), 1),
        cube(),
        genus6(),
        cube_and_torus(40, 30),
        zero_area(Case::from_spec("cube_sphere4", cube_sphere(4, true)), 3),
        zero_area(genus6(), 2),
        all_at_one_point(two_pole_sphere(24, 2)),
        collinear(Case::from_spec("torus8x6", torus(8, 6))),
        scaled(genus6(), 1e30),
        scaled(Case::from_spec("cube_sphere3", cube_sphere(3, true)), 1e300),
        scaled(
            Case::from_spec("cube_sphere3", cube_sphere(3, true)),
            1e-300,
        ),
    ]
}
