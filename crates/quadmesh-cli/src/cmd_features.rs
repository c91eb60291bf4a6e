//! `quadmesh features FILE...`: look at a mesh the way the network will.
//!
//! For each file, prints its element counts, the number of boundary edges and
//! the per-channel minimum, mean and maximum of the 7 edge features (before
//! normalisation), of the 2 radial channels (`model.features = "radial"`) and of the 6
//! ball channels (`model.features = "surface_ball"`). A
//! folder stands for the mesh files under it (recursively, sorted by path). A
//! file that cannot be read is reported on stderr and the others are still
//! shown; the exit status is then a failure.

use std::path::PathBuf;
use std::process::ExitCode;

use quadmesh_core::read_mesh;
use quadmesh_features::{BALL_NAMES, FEATURE_NAMES, RADIAL_NAMES, ball, compute, radial};

use crate::out::{CmdResult, Out, StdoutError, err_line, shown};
use crate::walk::{Input, expand};

/// Run the `features` command on `paths`, writing to `out`.
pub fn run(paths: &[PathBuf], out: &mut Out) -> CmdResult {
    let mut failed = false;
    for (i, input) in expand(paths).into_iter().enumerate() {
        let path = match input {
            Input::Mesh(p) => p,
            Input::Bad(p, problem) => {
                err_line(format_args!("error: {}: {problem}", p.display()));
                failed = true;
                continue;
            }
        };
        let mesh = match read_mesh(&path) {
            Ok(m) => m,
            Err(e) => {
                err_line(format_args!("error: {e}"));
                failed = true;
                continue;
            }
        };
        let data = compute(&mesh);
        if i > 0 {
            out.line("")?;
        }
        out.line(format_args!(
            "{}: {} vertices, {} edges, {} faces, {} boundary edges",
            shown(&path),
            mesh.num_vertices(),
            data.num_edges,
            mesh.num_faces(),
            data.boundary_edges
        ))?;
        match data.channel_summary() {
            None => out.line("  (no edges)")?,
            Some(summary) => {
                out.line(format_args!(
                    "  {:<20} {:>12} {:>12} {:>12}",
                    "channel", "min", "mean", "max"
                ))?;
                for (name, s) in FEATURE_NAMES.iter().zip(summary) {
                    out.line(format_args!(
                        "  {:<20} {:>12.6} {:>12.6} {:>12.6}",
                        name, s.min, s.mean, s.max
                    ))?;
                }
                summarise(out, &RADIAL_NAMES, &radial(&mesh))?;
                summarise(out, &BALL_NAMES, &ball(&mesh))?;
            }
        }
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

/// One min / mean / max line per channel of `rows` (`E x names.len()`, at least one edge).
fn summarise(out: &mut Out, names: &[&str], rows: &[f32]) -> Result<(), StdoutError> {
    let edges = rows.len() / names.len();
    for (k, name) in names.iter().enumerate() {
        let values = rows.iter().skip(k).step_by(names.len());
        let (mut min, mut max, mut sum) = (f32::INFINITY, f32::NEG_INFINITY, 0f64);
        for &x in values {
            (min, max, sum) = (min.min(x), max.max(x), sum + f64::from(x));
        }
        let mean = sum / edges.max(1) as f64;
        out.line(format_args!(
            "  {name:<20} {min:>12.6} {mean:>12.6} {max:>12.6}"
        ))?;
    }
    Ok(())
}
