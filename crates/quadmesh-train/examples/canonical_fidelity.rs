//! How much of each shape the canonical re-tessellation keeps, against the original meshes:
//! for every test mesh of a `<class>/test/<id>.obj` data set, the canonical mesh
//! ([`quadmesh_train::augment::canonicalise`]) is compared with the original triangle mesh of
//! the same shape (`<reference>/<class>/<id>.off.gz`, psb-tri for the psb-quad family), which
//! no quadmesh tool made.
//!
//! ```sh
//! cargo run -p quadmesh-train --example canonical_fidelity -- DATA REFERENCE \
//!     [--edges 1800] [--smooth] [--quadric W]
//! ```
//!
//! `--edges 0` compares the data set's meshes themselves, not canonicalised.
//!
//! Per mesh, 3,000 points spread over the original by area (face centroids at evenly spaced
//! steps of the cumulative area) and the canonical mesh's face centroids and vertices:
//! - *missed*: the mean distance from an original point to the nearest canonical point (what
//!   the canonical mesh lost: a leg that is gone is far from every canonical point);
//! - *extra*: the mean distance from a canonical point to the nearest original point;
//! - *area*: the canonical mesh's area over the original's.
//!
//! Distances are in RMS radii of the original. One line per data set: the means over its
//! meshes and the four meshes with the most missed. Brute force (3,000 x 2,700 distances per
//! mesh); the 76 psb-quad test meshes take a few seconds.

use std::path::{Path, PathBuf};

use glam::DVec3;
use quadmesh_core::{Mesh, face_area, face_centroid};
use quadmesh_train::augment::{Canonical, canonicalise};

/// Face centroids and areas of `m`.
fn faces(m: &Mesh) -> (Vec<DVec3>, Vec<f64>) {
    m.faces()
        .map(|f| (face_centroid(m, f), face_area(m, f)))
        .unzip()
}

/// Mean distance from each of `from` to its nearest point of `to`.
fn mean_nearest(from: &[DVec3], to: &[DVec3]) -> f64 {
    let sum: f64 = from
        .iter()
        .map(|p| {
            to.iter()
                .map(|q| p.distance_squared(*q))
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .sum();
    sum / from.len().max(1) as f64
}

struct Fidelity {
    missed: f64,
    extra: f64,
    area: f64,
}

fn fidelity(original: &Mesh, canonical: &Mesh) -> Fidelity {
    const SAMPLES: usize = 3000;
    let (centroids, areas) = faces(original);
    let total: f64 = areas.iter().sum();
    let step = total / SAMPLES as f64;
    let (mut samples, mut acc, mut next) = (Vec::with_capacity(SAMPLES), 0.0, 0.0);
    for (p, a) in centroids.iter().zip(&areas) {
        acc += a;
        while next < acc && samples.len() < SAMPLES {
            samples.push(*p);
            next += step;
        }
    }
    let centre = samples.iter().copied().sum::<DVec3>() / samples.len().max(1) as f64;
    let rms = (samples
        .iter()
        .map(|p| p.distance_squared(centre))
        .sum::<f64>()
        / samples.len().max(1) as f64)
        .sqrt();
    let (mut points, canonical_areas) = faces(canonical);
    points.extend(canonical.vertices().map(|v| canonical.position(v)));
    Fidelity {
        missed: mean_nearest(&samples, &points) / rms,
        extra: mean_nearest(&points, &samples) / rms,
        area: canonical_areas.iter().sum::<f64>() / total,
    }
}

fn sorted_dirs(p: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(p)
        .map_err(|e| format!("{}: {e}", p.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    v.sort();
    Ok(v)
}

fn run() -> Result<(), String> {
    let usage = "usage: canonical_fidelity DATA REFERENCE [--edges N] [--smooth] [--quadric W]";
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut positional, mut edges, mut smooth, mut quadric) = (Vec::new(), 1800usize, false, 0.0);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--edges" => edges = it.next().and_then(|s| s.parse().ok()).ok_or(usage)?,
            "--quadric" => quadric = it.next().and_then(|s| s.parse().ok()).ok_or(usage)?,
            "--smooth" => smooth = true,
            _ => positional.push(PathBuf::from(a)),
        }
    }
    let [data, reference] = positional.as_slice() else {
        return Err(usage.into());
    };
    let how = Canonical {
        edges,
        smooth,
        limit: false,
        quadric,
        presimplify: quadmesh_train::DEFAULT_CANONICAL_PRESIMPLIFY,
        refine: quadmesh_train::DEFAULT_CANONICAL_REFINE,
        coarse: 0.0,
    };
    let (mut sum, mut n) = ((0.0, 0.0, 0.0), 0usize);
    let mut per_mesh = Vec::new();
    for class in sorted_dirs(data)?.into_iter().filter(|p| p.is_dir()) {
        let name = class
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("?")
            .to_string();
        for mesh in sorted_dirs(&class.join("test"))? {
            let Some(id) = mesh
                .file_stem()
                .and_then(|s| s.to_str())
                .map(str::to_string)
            else {
                continue;
            };
            let original_path = reference.join(&name).join(format!("{id}.off.gz"));
            let (original, _) = quadmesh_ops::quadrangulate::read_polygon_mesh(&original_path)
                .map_err(|e| format!("{}: {e}", original_path.display()))?;
            let input = quadmesh_core::read_mesh(&mesh).map_err(|e| e.to_string())?;
            let c = if edges == 0 {
                input
            } else {
                canonicalise(&input, how, &mesh).map_err(|e| e.to_string())?
            };
            let f = fidelity(&original, &c);
            sum = (sum.0 + f.missed, sum.1 + f.extra, sum.2 + f.area);
            n += 1;
            per_mesh.push((f.missed, format!("{name}/{id}")));
        }
    }
    if n == 0 {
        return Err(format!("{}: no <class>/test/*.obj meshes", data.display()));
    }
    per_mesh.sort_by(|a, b| b.0.total_cmp(&a.0));
    let worst: Vec<String> = per_mesh
        .iter()
        .take(4)
        .map(|(d, s)| format!("{s} {d:.3}"))
        .collect();
    let k = n as f64;
    println!(
        "{}: {n} meshes, missed {:.4}, extra {:.4}, area {:.3}; most missed: {}",
        data.display(),
        sum.0 / k,
        sum.1 / k,
        sum.2 / k,
        worst.join(", ")
    );
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
