//! Cost of the canonical re-tessellation's topology chain on real meshes, one step at a time,
//! and a digest of what it makes (so a faster simplifier can be checked to give the very same
//! meshes).
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example canonical_chain -- \
//!     --edges 1800 --refine 8 --quadric 3 ../shared/datasets/psb-quad/*/test/*.obj
//! ```
//!
//! For each mesh: with `--coarse N`, first `simplify_checked_quads_with` to N edges when it
//! has more (quadmesh-train's `model.canonical_coarse` start; timed with the splits); then one
//! Catmull-Clark step, then 1->4 midpoint splits while the mesh has fewer
//! than `--refine` times `--edges` edges (at most 3 splits in all), then
//! `simplify_checked_quads_with` to `--edges` with quadric weight `--quadric`: the chain of
//! quadmesh-train's `canonicalise` for an input that is not presimplified. Each mesh's chain
//! is run `--reps` times (default 3); the median wall time of each step over the meshes is
//! printed, with the sum over meshes and an FNV digest of every output's positions and faces.

use std::time::Instant;

use quadmesh_core::Mesh;
use quadmesh_ops::quadrangulate::{
    read_polygon_mesh, simplify_checked_quads_with, split_checked_quads,
};
use quadmesh_ops::subdivide::catmull_clark_checked;

fn digest(mesh: &Mesh, h: &mut u64) {
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            *h ^= u64::from(b);
            *h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for v in mesh.vertices() {
        for c in mesh.position(v).to_array() {
            eat(c.to_bits());
        }
    }
    for f in mesh.faces() {
        for v in mesh.face_vertices(f) {
            eat(v.index() as u64);
        }
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut edges = 1800usize;
    let mut refine = 8.0f64;
    let mut quadric = 3.0f64;
    let mut reps = 3usize;
    let mut coarse = 0usize;
    let mut paths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--edges" => edges = args.next().ok_or("--edges N")?.parse()?,
            "--refine" => refine = args.next().ok_or("--refine X")?.parse()?,
            "--quadric" => quadric = args.next().ok_or("--quadric W")?.parse()?,
            "--coarse" => coarse = args.next().ok_or("--coarse N")?.parse()?,
            "--reps" => reps = args.next().ok_or("--reps N")?.parse()?,
            _ => paths.push(a),
        }
    }
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let (mut split_ms, mut simp_ms) = (Vec::new(), Vec::new());
    let (mut split_sum, mut simp_sum, mut fine_edges) = (0.0, 0.0, 0usize);
    for p in &paths {
        let (mesh, _) = read_polygon_mesh(p).map_err(|e| format!("{p}: {e}"))?;
        let (mut best_split, mut best_simp) = (f64::INFINITY, f64::INFINITY);
        let mut out = None;
        for _ in 0..reps {
            let t = Instant::now();
            let coarse_mesh;
            let input = if coarse > 0 && mesh.num_edges() > coarse {
                let checked = quadmesh_ops::CheckedQuads::check(mesh.clone())?;
                coarse_mesh = simplify_checked_quads_with(checked, coarse, quadric)?;
                &coarse_mesh
            } else {
                &mesh
            };
            let mut m = catmull_clark_checked(input)?;
            for _ in 1..3 {
                if m.mesh().num_edges() as f64 >= refine * edges as f64 {
                    break;
                }
                m = split_checked_quads(&m)?;
            }
            let n = m.mesh().num_edges();
            let t1 = Instant::now();
            let s = simplify_checked_quads_with(m, edges, quadric)?;
            let t2 = Instant::now();
            best_split = best_split.min((t1 - t).as_secs_f64() * 1e3);
            best_simp = best_simp.min((t2 - t1).as_secs_f64() * 1e3);
            fine_edges = fine_edges.max(n);
            out = Some(s);
        }
        if let Some(s) = out {
            digest(&s, &mut h);
        }
        split_sum += best_split;
        simp_sum += best_simp;
        split_ms.push(best_split);
        simp_ms.push(best_simp);
    }
    println!(
        "{} meshes; refined up to {} edges; split median {:.2} ms (sum {:.0}); simplify median {:.2} ms (sum {:.0}); digest {:016x}",
        paths.len(),
        fine_edges,
        median(&mut split_ms),
        split_sum,
        median(&mut simp_ms),
        simp_sum,
        h
    );
    Ok(())
}
