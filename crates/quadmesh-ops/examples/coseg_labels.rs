//! Converts MeshCNN-layout segmentation sets to pure quads with their labels and
//! measures what the labels go through: for every `<set>/{train,test}/<id>.obj` with
//! `<set>/seg/<id>.eseg`, the edge labels become face labels (MeshCNN's numbering, the
//! majority rule), then [`convert_labelled`] runs with the given method and target; the
//! example prints, per set, the largest and mean change of a label's area share, how
//! many conversions reached their target, the pairs and simplification steps refused,
//! and the time per mesh with and without labels (the unlabelled [`convert`] of the same
//! mesh).
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example coseg_labels -- \
//!     [--target-edges N | --target-ratio R] [--split] [--repeat K] SET_DIR [SET_DIR...]
//! ```
//! With `--repeat K` each conversion runs `K` times and the fastest run is timed; with
//! `--nearest` the distance from each triangle to its covering quad is compared with the
//! distance to the nearest quad of its label, and the unlabelled conversion's quads are
//! labelled by their nearest triangle for a baseline area share drift (brute force).
//! `--target-ratio R` simplifies each mesh to `R` times its triangle mesh's edge count.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use quadmesh_core::labels::{LabelRange, MeshcnnEdges, label_areas, read_eseg};
use quadmesh_core::{BuildOptions, Mesh, face_centroid as centroid, read_soup};
use quadmesh_ops::SimplifyStatus;
use quadmesh_ops::quadrangulate::{ConvertOptions, Method, convert, convert_labelled};

fn meshes(set: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for split in ["train", "test"] {
        let Ok(dir) = std::fs::read_dir(set.join(split)) else {
            continue;
        };
        out.extend(
            dir.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "obj")),
        );
    }
    out.sort();
    out
}

fn shares(mesh: &Mesh, labels: &[u32]) -> Vec<f64> {
    let areas = label_areas(mesh, labels).unwrap_or_default();
    let total: f64 = areas.iter().sum();
    areas.iter().map(|a| a / total).collect()
}

/// Labelled triangle mesh of `path` (MeshCNN numbering, majority face labels).
fn load(path: &Path, set: &Path) -> Result<(Mesh, Vec<u32>), String> {
    let soup = read_soup(path).map_err(|e| e.to_string())?;
    let edges = MeshcnnEdges::of_soup(&soup).map_err(|e| e.to_string())?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default();
    let eseg = set.join("seg").join(format!("{stem}.eseg"));
    let hard =
        read_eseg(&eseg, edges.num_edges(), LabelRange::meshcnn(4)).map_err(|e| e.to_string())?;
    let faces = edges.face_labels(&hard).map_err(|e| e.to_string())?;
    let opts = BuildOptions {
        require_quads: false,
        orient: true,
    };
    let (mesh, _) = Mesh::from_soup(&soup, &opts).map_err(|e| e.to_string())?;
    Ok((mesh, faces))
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1).peekable();
    let (mut target, mut ratio, mut method) = (None, None, Method::Pair);
    let mut repeat = 1usize;
    let mut brute = false;
    let mut sets = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--target-edges" => target = args.next().and_then(|n| n.parse::<usize>().ok()),
            "--target-ratio" => ratio = args.next().and_then(|n| n.parse::<f64>().ok()),
            "--split" => method = Method::Split,
            "--nearest" => brute = true,
            "--repeat" => {
                repeat = args
                    .next()
                    .and_then(|n| n.parse::<usize>().ok())
                    .unwrap_or(1)
            }
            _ => sets.push(PathBuf::from(a)),
        }
    }
    if sets.is_empty() {
        eprintln!("usage: coseg_labels [--target-edges N | --target-ratio R] [--split] SET...");
        return ExitCode::from(2);
    }
    for set in &sets {
        let (mut n, mut reached, mut split, mut failed) = (0usize, 0usize, 0usize, 0usize);
        let (mut drift_max, mut drift_sum) = (0.0f64, 0.0f64);
        let mut worst = String::new();
        let mut cover_dist: Vec<f64> = Vec::new();
        let mut non_convex = [0.0f64; 2];
        let mut kinds = [0usize; 3];
        let mut left = [0usize; 2];
        let (mut plain_drift_max, mut plain_drift_sum) = (0.0f64, 0.0f64);
        let mut nearest_dist: Vec<f64> = Vec::new();
        let (mut refused_pairs, mut refused_ops) = (0usize, 0usize);
        let (mut t_plain, mut t_labelled) = (0.0f64, 0.0f64);
        let (mut faces_in, mut faces_out, mut faces_plain) = (0usize, 0usize, 0usize);
        for path in meshes(set) {
            let (mesh, labels) = match load(&path, set) {
                Ok(x) => x,
                Err(e) => {
                    eprintln!("{}: {e}", path.display());
                    failed += 1;
                    continue;
                }
            };
            let target_edges =
                target.or(ratio.map(|r| (r * mesh.num_edges() as f64).round() as usize));
            let opts = ConvertOptions {
                method,
                target_edges,
                quadric: 0.0,
            };
            // the fastest of `repeat` runs of each
            let (mut best_plain, mut best_labelled) = (f64::INFINITY, f64::INFINITY);
            let (mut plain, mut out) = (None, None);
            for _ in 0..repeat.max(1) {
                let t0 = Instant::now();
                plain = Some(convert(&mesh, &opts));
                let t1 = Instant::now();
                out = Some(convert_labelled(&mesh, &labels, &opts));
                let t2 = Instant::now();
                best_plain = best_plain.min((t1 - t0).as_secs_f64());
                best_labelled = best_labelled.min((t2 - t1).as_secs_f64());
            }
            let (Some(Ok((plain, plain_report))), Some(Ok(out))) = (plain, out) else {
                eprintln!("{}: conversion failed", path.display());
                failed += 1;
                continue;
            };
            if brute {
                // the unlabelled conversion, each quad labelled by the nearest triangle
                let tri_c: Vec<_> = mesh.faces().map(|f| centroid(&mesh, f)).collect();
                let guess: Vec<u32> = plain
                    .faces()
                    .map(|g| {
                        let c = centroid(&plain, g);
                        let k = (0..tri_c.len())
                            .min_by(|&i, &j| {
                                c.distance_squared(tri_c[i])
                                    .total_cmp(&c.distance_squared(tri_c[j]))
                            })
                            .unwrap_or(0);
                        labels[k]
                    })
                    .collect();
                let (a, b) = (shares(&mesh, &labels), shares(&plain, &guess));
                let d = (0..a.len().max(b.len()))
                    .map(|k| (a.get(k).unwrap_or(&0.0) - b.get(k).unwrap_or(&0.0)).abs())
                    .fold(0.0, f64::max);
                plain_drift_max = plain_drift_max.max(d);
                plain_drift_sum += d;
            }
            non_convex[0] += plain_report.non_convex_share;
            non_convex[1] += out.report.non_convex_share;
            t_plain += best_plain;
            t_labelled += best_labelled;
            n += 1;
            faces_in += mesh.num_faces();
            faces_out += out.mesh.num_faces();
            faces_plain += plain.num_faces();
            split += usize::from(out.report.quadrangulation.split_applied);
            reached += usize::from(!matches!(
                out.report.simplify.as_ref().map(|s| s.status),
                Some(SimplifyStatus::TargetNotReached { .. })
            ));
            refused_pairs += out.pairs_refused;
            refused_ops += out.refusals.total();
            kinds[0] += out.refusals.edge_collapses;
            kinds[1] += out.refusals.diagonal_collapses;
            kinds[2] += out.refusals.doublets;
            let doublets = |m: &Mesh| {
                m.vertices()
                    .filter(|&v| !m.is_boundary_vertex(v) && m.valence(v) == 2)
                    .count()
            };
            left[0] += doublets(&plain);
            left[1] += doublets(&out.mesh);
            let (a, b) = (shares(&mesh, &labels), shares(&out.mesh, &out.face_labels));
            let d = (0..a.len().max(b.len()))
                .map(|k| (a.get(k).unwrap_or(&0.0) - b.get(k).unwrap_or(&0.0)).abs())
                .fold(0.0, f64::max);
            if d > drift_max {
                let area = |m: &Mesh| {
                    m.faces()
                        .map(|f| quadmesh_core::face_area(m, f))
                        .sum::<f64>()
                };
                worst = format!(
                    "{} (drift {d:.4}; total area {:.4} -> {:.4} with labels, {:.4} without; shares {:?} -> {:?})",
                    path.display(),
                    area(&mesh),
                    area(&out.mesh),
                    area(&plain),
                    a.iter()
                        .map(|x| (x * 1000.0).round() / 1000.0)
                        .collect::<Vec<_>>(),
                    b.iter()
                        .map(|x| (x * 1000.0).round() / 1000.0)
                        .collect::<Vec<_>>(),
                );
            }
            drift_max = drift_max.max(d);
            drift_sum += d;
            // provenance: every triangle's covering quad carries its label
            let wrong = out
                .covering_face
                .iter()
                .zip(&labels)
                .filter(|&(&f, &l)| out.face_labels[f as usize] != l)
                .count();
            assert_eq!(wrong, 0, "{}", path.display());
            // how far a triangle's covering quad lies, in mean input edge lengths
            let mean_edge = mesh
                .edges()
                .map(|e| {
                    let [a, b] = mesh.edge_vertices(e);
                    mesh.position(a).distance(mesh.position(b))
                })
                .sum::<f64>()
                / mesh.num_edges() as f64;
            for (f, &q) in mesh.faces().zip(&out.covering_face) {
                let Some(qf) = out.mesh.face(q as usize) else {
                    continue;
                };
                let c = centroid(&mesh, f);
                let d = c.distance(centroid(&out.mesh, qf)) / mean_edge;
                cover_dist.push(d);
                if brute {
                    // the nearest face of the same label, by brute force
                    let l = out.face_labels[q as usize];
                    let best = out
                        .mesh
                        .faces()
                        .filter(|g| out.face_labels[g.index()] == l)
                        .map(|g| c.distance(centroid(&out.mesh, g)))
                        .fold(f64::INFINITY, f64::min);
                    nearest_dist.push(best / mean_edge);
                }
            }
        }
        let nf = n.max(1) as f64;
        println!(
            "{}: {n} meshes ({failed} failed), method {method}, target {:?}/{:?}: faces {:.0} -> \
             {:.0} with labels ({:.0} without); split applied {split}; target reached {reached}; \
             area share drift max {drift_max:.4} mean {:.4}; refused per mesh: {:.1} pairs, {:.1} \
             simplification steps; ms per mesh: {:.1} without labels, {:.1} with",
            set.display(),
            target,
            ratio,
            faces_in as f64 / nf,
            faces_out as f64 / nf,
            faces_plain as f64 / nf,
            drift_sum / nf,
            refused_pairs as f64 / nf,
            refused_ops as f64 / nf,
            1e3 * t_plain / nf,
            1e3 * t_labelled / nf,
        );
        println!("  largest drift: {worst}");
        if brute {
            println!(
                "  without labels, quads labelled by the nearest triangle: area share drift max \
                 {plain_drift_max:.4} mean {:.4}",
                plain_drift_sum / nf
            );
        }
        println!(
            "  refused per mesh: {:.1} edge collapses, {:.1} diagonal collapses, {:.1} doublets; \
             doublets left per mesh: {:.2} without labels, {:.2} with",
            kinds[0] as f64 / nf,
            kinds[1] as f64 / nf,
            kinds[2] as f64 / nf,
            left[0] as f64 / nf,
            left[1] as f64 / nf
        );
        println!(
            "  non-convex quads: {:.2}% without labels, {:.2}% with",
            100.0 * non_convex[0] / nf,
            100.0 * non_convex[1] / nf
        );
        for (what, v) in [
            ("covering quad", &mut cover_dist),
            ("nearest quad of its label", &mut nearest_dist),
        ] {
            if v.is_empty() {
                continue;
            }
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v[((v.len() as f64 - 1.0) * p) as usize];
            println!(
                "  triangle centroid to {what}'s centroid, in mean edge lengths: median {:.2}, \
                 90% {:.2}, 99% {:.2}, max {:.2}",
                q(0.5),
                q(0.9),
                q(0.99),
                q(1.0)
            );
        }
    }
    ExitCode::SUCCESS
}
