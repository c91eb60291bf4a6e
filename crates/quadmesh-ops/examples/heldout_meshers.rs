//! Held-out meshers: pure-quad tessellations of psb-tri made by methods that
//! share as little as possible with quadmesh's converter and its
//! re-tessellation augmentation (both use the quad simplifier of
//! `simplify`; none of these does). See docs/HELDOUT.md.
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example heldout_meshers -- \
//!     PSB_TRI_DIR OUT_DIR [--only-test] [--per-shape]
//! ```
//!
//! reads `PSB_TRI_DIR/<Class>/<id>.off.gz` (inside each class the 5th, 10th,
//! 15th and 20th id are test) and writes `OUT_DIR/<mesher>/<Class>/{train,
//! test}/<id>.obj` for each mesher (train shapes too unless `--only-test`;
//! `--per-shape` also prints one line per shape and mesher):
//!
//! | mesher | triangles after QEM | then | edges |
//! |---|---|---|---|
//! | `orig-tri3` | none: psb-tri's own triangles (2,682-55,644) | 1->3 split | ~16,000-334,000 |
//! | `orig-pair4` | none: psb-tri's own triangles | triangle pairing, one 1->4 split | ~11,000-223,000 |
//! | `qem-tri3-4k` | 667 | 1->3 split of every triangle | ~4,000 |
//! | `qem-tri3-3k` | 500 | 1->3 split | ~3,000 |
//! | `qem-pair4` | 450 | triangle pairing, one 1->4 split | ~1,800 |
//! | `qem-tri3` | 300 | 1->3 split | ~1,800 |
//! | `qem-pair4-1k` | 250 | triangle pairing, one 1->4 split | ~1,000 |
//! | `qem-tri3-1k` | 167 | 1->3 split | ~1,000 |
//! | `qem-cc` | 150 | 1->3 split, one Catmull-Clark step | ~3,600 |
//!
//! QEM is [`quadmesh_ops::decimate`]; one decimator per shape goes through
//! the targets in decreasing order, which gives exactly what separate runs
//! give. Every output is checked (valid pure-quad, closed, the input's genus
//! and components), in memory and again as read back from its file; a shape
//! that fails is one line on stderr and is left out. Prints per mesher the
//! count, the min/median/max edges, the enclosed volume over the input's
//! (min/median/max), the median share of non-convex quads and the median
//! smallest corner angle; then the time in a summary line. Exits non-zero
//! when any mesh failed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use quadmesh_core::{Mesh, Split};
use quadmesh_ops::decimate::Decimator;
use quadmesh_ops::quadrangulate::{Method, quadrangulate, read_polygon_mesh, split_to_quads};
use quadmesh_ops::subdivide::catmull_clark;
use rayon::prelude::*;

/// What follows the decimation.
#[derive(Clone, Copy, Debug)]
enum Finish {
    /// 1->3 midpoint split of every triangle.
    Tri3,
    /// Triangle pairing (left-overs split as the pairing fallback does),
    /// then one 1->4 midpoint split.
    Pair4,
    /// 1->3 split, then one Catmull-Clark step.
    Cc,
}

struct Mesher {
    name: &'static str,
    /// The QEM target; `None`: no decimation, the input's own triangles.
    triangles: Option<usize>,
    finish: Finish,
}

/// In decreasing order of triangles (one decimator walks through them).
const MESHERS: [Mesher; 9] = [
    Mesher {
        name: "orig-tri3",
        triangles: None,
        finish: Finish::Tri3,
    },
    Mesher {
        name: "orig-pair4",
        triangles: None,
        finish: Finish::Pair4,
    },
    Mesher {
        name: "qem-tri3-4k",
        triangles: Some(667),
        finish: Finish::Tri3,
    },
    Mesher {
        name: "qem-tri3-3k",
        triangles: Some(500),
        finish: Finish::Tri3,
    },
    Mesher {
        name: "qem-pair4",
        triangles: Some(450),
        finish: Finish::Pair4,
    },
    Mesher {
        name: "qem-tri3",
        triangles: Some(300),
        finish: Finish::Tri3,
    },
    Mesher {
        name: "qem-pair4-1k",
        triangles: Some(250),
        finish: Finish::Pair4,
    },
    Mesher {
        name: "qem-tri3-1k",
        triangles: Some(167),
        finish: Finish::Tri3,
    },
    Mesher {
        name: "qem-cc",
        triangles: Some(150),
        finish: Finish::Cc,
    },
];

struct Shape {
    class: String,
    id: u64,
    split: Split,
    path: PathBuf,
}

/// What is measured of one output mesh.
#[derive(Clone, Copy, Debug)]
struct Measured {
    edges: usize,
    /// Enclosed volume over the input's (shape fidelity of the decimation).
    volume_ratio: f64,
    /// Share of non-convex quads.
    non_convex: f64,
    /// Smallest corner angle, degrees.
    min_angle_deg: f64,
}

/// One mesher's result on one shape, or why it failed.
type Outcome = Result<Measured, String>;

/// Signed enclosed volume of a closed oriented mesh (fan of each face).
fn volume(m: &Mesh) -> f64 {
    let mut v = 0.0;
    for f in m.faces() {
        let c: Vec<_> = m.face_vertices(f).map(|w| m.position(w)).collect();
        for k in 1..c.len().saturating_sub(1) {
            v += c[0].dot(c[k].cross(c[k + 1])) / 6.0;
        }
    }
    v
}

fn list_shapes(root: &Path, only_test: bool) -> Result<Vec<Shape>, String> {
    let read = |p: &Path| std::fs::read_dir(p).map_err(|e| format!("{}: {e}", p.display()));
    let mut classes: Vec<(String, PathBuf)> = Vec::new();
    for entry in read(root)? {
        let entry = entry.map_err(|e| format!("{}: {e}", root.display()))?;
        if entry.path().is_dir() {
            classes.push((
                entry.file_name().to_string_lossy().into_owned(),
                entry.path(),
            ));
        }
    }
    classes.sort();
    let mut shapes = Vec::new();
    for (class, dir) in classes {
        let mut ids: Vec<u64> = Vec::new();
        for entry in read(&dir)? {
            let entry = entry.map_err(|e| format!("{}: {e}", dir.display()))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(id) = name.strip_suffix(".off.gz").and_then(|s| s.parse().ok()) {
                ids.push(id);
            }
        }
        ids.sort_unstable();
        for (i, id) in ids.into_iter().enumerate() {
            let split = if (i + 1) % 5 == 0 {
                Split::Test
            } else {
                Split::Train
            };
            if only_test && split != Split::Test {
                continue;
            }
            shapes.push(Shape {
                class: class.clone(),
                id,
                split,
                path: dir.join(format!("{id}.off.gz")),
            });
        }
    }
    Ok(shapes)
}

fn finish(tri: &Mesh, how: Finish) -> Result<Mesh, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    match how {
        Finish::Tri3 => split_to_quads(tri).map_err(|x| e(&x)),
        Finish::Pair4 => {
            let (paired, report) = quadrangulate(tri, Method::Pair).map_err(|x| e(&x))?;
            // The pairing fallback already split everything when a triangle
            // was left over; splitting again would make 4 times the edges.
            if report.split_applied {
                Ok(paired)
            } else {
                split_to_quads(&paired).map_err(|x| e(&x))
            }
        }
        Finish::Cc => {
            let quads = split_to_quads(tri).map_err(|x| e(&x))?;
            catmull_clark(&quads).map_err(|x| e(&x))
        }
    }
}

/// Valid pure-quad, closed, and the input's genus and components.
fn validate(out: &Mesh, input: &Mesh) -> Result<(), String> {
    out.check_invariants().map_err(|e| e.to_string())?;
    let open = out.num_boundary_edges();
    if open > 0 {
        return Err(format!("{open} boundary edges"));
    }
    if out.genus() != input.genus() {
        return Err(format!("genus {} (input {})", out.genus(), input.genus()));
    }
    if out.num_components() != input.num_components() {
        return Err(format!(
            "{} components (input {})",
            out.num_components(),
            input.num_components()
        ));
    }
    Ok(())
}

/// Every mesher on one shape, writing each output that passes.
fn run_shape(shape: &Shape, out: &Path) -> Vec<Outcome> {
    let input = match read_polygon_mesh(&shape.path) {
        Ok((m, _)) => m,
        Err(e) => return vec![Err(format!("reading: {e}")); MESHERS.len()],
    };
    let mut dec = match Decimator::new(&input) {
        Ok(d) => d,
        Err(e) => return vec![Err(format!("decimation: {e}")); MESHERS.len()],
    };
    MESHERS
        .iter()
        .map(|m| {
            // The input itself when there is no decimation: no copy.
            let decimated;
            let tri = match m.triangles {
                None => &input,
                Some(target) => {
                    let report = dec.decimate_to(target);
                    if !report.reached {
                        eprintln!(
                            "note: {}/{} {}: decimation stopped at {} triangles (target {target})",
                            shape.class, shape.id, m.name, report.faces
                        );
                    }
                    decimated = dec.mesh().map_err(|e| format!("decimation: {e}"))?;
                    &decimated
                }
            };
            let quad = finish(tri, m.finish)?;
            validate(&quad, &input)?;
            let dir = out.join(m.name).join(&shape.class).join(shape.split.dir());
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let path = dir.join(format!("{}.obj", shape.id));
            quadmesh_core::write_mesh(&quad, &path).map_err(|e| e.to_string())?;
            // The file as a reader of psb-quad's layout sees it.
            let back = quadmesh_core::read_mesh(&path).map_err(|e| format!("reading back: {e}"))?;
            validate(&back, &input).map_err(|e| format!("read back: {e}"))?;
            if back.num_edges() != quad.num_edges() || back.num_faces() != quad.num_faces() {
                return Err(format!(
                    "read back with other counts than written: {}",
                    path.display()
                ));
            }
            let q = quadmesh_core::quality_report(&quad);
            Ok(Measured {
                edges: quad.num_edges(),
                volume_ratio: volume(&quad) / volume(&input),
                non_convex: q.non_convex_share,
                min_angle_deg: q.min_corner_angle.to_degrees(),
            })
        })
        .collect()
}

/// Minimum, median and maximum (zeros when empty).
fn spread(mut x: Vec<f64>) -> [f64; 3] {
    x.sort_unstable_by(f64::total_cmp);
    match (x.first(), x.get(x.len() / 2), x.last()) {
        (Some(a), Some(b), Some(c)) => [*a, *b, *c],
        _ => [0.0; 3],
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: heldout_meshers PSB_TRI_DIR OUT_DIR [--only-test] [--per-shape]";
    let (Some(src), Some(out)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    let (mut only_test, mut per_shape) = (false, false);
    for flag in &args[2..] {
        match flag.as_str() {
            "--only-test" => only_test = true,
            "--per-shape" => per_shape = true,
            _ => {
                eprintln!("unknown flag `{flag}`; {usage}");
                return ExitCode::from(2);
            }
        }
    }
    let start = Instant::now();
    let shapes = match list_shapes(Path::new(src), only_test) {
        Ok(s) if !s.is_empty() => s,
        Ok(_) => {
            eprintln!("error: no <Class>/<id>.off.gz under {src}");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let out = Path::new(out);
    let results: Vec<Vec<Outcome>> = shapes.par_iter().map(|s| run_shape(s, out)).collect();
    let mut failed = 0;
    if per_shape {
        println!("class\tid\tsplit\tmesher\tedges\tvolume_ratio\tnon_convex\tmin_angle_deg");
    }
    for (shape, res) in shapes.iter().zip(&results) {
        for (m, r) in MESHERS.iter().zip(res) {
            if let (true, Ok(x)) = (per_shape, r) {
                println!(
                    "{}\t{}\t{}\t{}\t{}\t{:.4}\t{:.4}\t{:.2}",
                    shape.class,
                    shape.id,
                    shape.split.dir(),
                    m.name,
                    x.edges,
                    x.volume_ratio,
                    x.non_convex,
                    x.min_angle_deg
                );
            }
            if let Err(why) = r {
                failed += 1;
                eprintln!(
                    "failed: {} {}/{} ({}): {why}",
                    m.name,
                    shape.class,
                    shape.id,
                    shape.path.display()
                );
            }
        }
    }
    println!(
        "mesher\tmeshes\tmin_edges\tmedian_edges\tmax_edges\
         \tvolume_ratio_min/median/max\tnon_convex_median\tmin_angle_deg_median"
    );
    for (k, m) in MESHERS.iter().enumerate() {
        let ok: Vec<Measured> = results
            .iter()
            .filter_map(|r| r[k].as_ref().ok().copied())
            .collect();
        let edges = spread(ok.iter().map(|x| x.edges as f64).collect());
        let vol = spread(ok.iter().map(|x| x.volume_ratio).collect());
        let nc = spread(ok.iter().map(|x| x.non_convex).collect());
        let ang = spread(ok.iter().map(|x| x.min_angle_deg).collect());
        println!(
            "{}\t{}\t{}\t{}\t{}\t{:.3}/{:.3}/{:.3}\t{:.3}\t{:.1}",
            m.name,
            ok.len(),
            edges[0],
            edges[1],
            edges[2],
            vol[0],
            vol[1],
            vol[2],
            nc[1],
            ang[1]
        );
    }
    let written = shapes.len() * MESHERS.len() - failed;
    println!(
        "{} shapes, {written} meshes written to {}, {failed} failed, {:.1} s",
        shapes.len(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
