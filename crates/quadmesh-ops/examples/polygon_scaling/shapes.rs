//! The large-polygon meshes of the `polygon_scaling` example, shared with
//! `tests/quadrangulate.rs` (which includes this file by path).

use std::f64::consts::TAU;

use quadmesh_core::{DVec3, Mesh};

/// One planar regular `n`-gon: a disc with one boundary loop.
pub fn disc(n: usize) -> Mesh {
    let pos: Vec<DVec3> = (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .collect();
    let face: Vec<u32> = (0..n as u32).collect();
    Mesh::from_polygons(&pos, &[face]).expect("a regular n-gon is a valid mesh")
}

/// A closed cylinder of `n` quads around, whose bottom is one planar
/// `n`-gon and whose top is one non-planar `n`-gon (its rim waves up and
/// down eight times).
pub fn cap(n: usize) -> Mesh {
    let mut pos = Vec::with_capacity(2 * n);
    for i in 0..n {
        let t = TAU * i as f64 / n as f64;
        pos.push(DVec3::new(t.cos(), t.sin(), 0.0));
    }
    for i in 0..n {
        let t = TAU * i as f64 / n as f64;
        pos.push(DVec3::new(t.cos(), t.sin(), 1.0 + 0.3 * (8.0 * t).sin()));
    }
    let n32 = n as u32;
    let mut faces: Vec<Vec<u32>> = Vec::with_capacity(n + 2);
    for i in 0..n32 {
        let j = (i + 1) % n32;
        faces.push(vec![i, j, n32 + j, n32 + i]);
    }
    faces.push((0..n32).rev().collect());
    faces.push((n32..2 * n32).collect());
    Mesh::from_polygons(&pos, &faces).expect("a capped cylinder is a valid mesh")
}

/// A planar regular `n`-gon inside a ring of `n` quads: a disc whose large
/// face has no side on the boundary.
pub fn ringed_disc(n: usize) -> Mesh {
    let mut pos = Vec::with_capacity(2 * n);
    for r in [1.0, 1.2] {
        for i in 0..n {
            let t = TAU * i as f64 / n as f64;
            pos.push(DVec3::new(r * t.cos(), r * t.sin(), 0.0));
        }
    }
    let n32 = n as u32;
    let mut faces: Vec<Vec<u32>> = Vec::with_capacity(n + 1);
    for i in 0..n32 {
        let j = (i + 1) % n32;
        faces.push(vec![i, n32 + i, n32 + j, j]);
    }
    faces.push((0..n32).collect());
    Mesh::from_polygons(&pos, &faces).expect("a ringed n-gon is a valid mesh")
}
