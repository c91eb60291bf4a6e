//! `quadmesh convert IN OUT [--target-edges N] [--method split|pair] [--quadric W]`:
//! polygon meshes to simplified pure-quad meshes.
//!
//! `IN` is a mesh file (`.obj`, `.off`, optionally `.gz`) or a data set
//! folder (`<class>/<id>.off.gz`, `<class>/{train,test}/*.obj`, or `{train,test}/*.obj`
//! directly, with MeshCNN's `seg/` and `sseg/` label folders or labels beside the meshes);
//! `OUT` is then a mesh file or the output folder (`<OUT>/<class>/{train,test}/<id>.obj`,
//! `<OUT>/{train,test}/<id>.obj` for a set without classes, converted in parallel).
//!
//! Segmentation labels are carried through the conversion
//! ([`crate::convert_tree::convert_file_labelled`]): for a folder, MeshCNN's layout or label
//! files beside the meshes (`.fseg`, `.eseg`); for one file, `--labels FILE` or the label
//! file found beside it (or in `../seg/`). A labelled mesh's output gets `.fseg`, `.cover`
//! and `.source.json` beside it (docs/LABELS.md). A mesh whose labels are missing or do not
//! match it is one error line naming the file (and the line), and the rest still convert.
//!
//! One line per mesh: V/E/F before and after, genus, minimum corner angle, share of
//! non-convex quads, the labels carried (if any), time. Any failure
//! prints one line naming the file and makes the exit status non-zero. A folder
//! conversion in which two inputs would be written to one output (`a.obj` and
//! `a.off.gz` -> `a.obj`) is refused before anything is converted; entries that are not
//! regular files (a FIFO, a link to a device) are reported and skipped.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

use quadmesh_ops::quadrangulate::{ConvertOptions, Method};
use quadmesh_ops::simplify::SimplifyStatus;

use crate::convert_tree::{
    ConvertJob, FileError, FileReport, JobLabels, LabelSource, convert_file_labelled, convert_tree,
    find_labels, given_labels,
};
use crate::out::{CmdResult, Out, StdoutError, err_line, shown};

/// The arguments of `quadmesh convert`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct ConvertCmd {
    /// Input mesh file (.obj, .off, optionally .gz) or data set folder
    /// (`<class>/<id>.off.gz`, `<class>/{train,test}/*.obj`, or `{train,test}/*.obj` with
    /// MeshCNN's `seg/` and `sseg/` or label files beside the meshes)
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// Output mesh file, or the output folder of a data set
    /// (`OUT/<class>/{train,test}/<id>.obj`, or `OUT/{train,test}/<id>.obj`; labelled meshes
    /// get `<id>.fseg`, `<id>.cover` and `<id>.source.json` beside them)
    #[arg(value_name = "OUT")]
    pub output: PathBuf,
    /// Simplify each mesh to about N edges
    #[arg(long, value_name = "N", value_parser = positive)]
    pub target_edges: Option<usize>,
    /// How faces become quads: `pair` (triangle pairing) or `split` (every n-gon into n
    /// quads)
    #[arg(long, value_name = "split|pair", default_value = "pair", value_parser = method)]
    pub method: Method,
    /// Weigh the quadric error (how far a collapse moves the surface off its own planes)
    /// into the simplifier's priority with weight W: thin parts (legs, fingers, handles)
    /// keep their shape instead of being collapsed away first because their faces are
    /// small. 0 (the default) is the geometric priority alone; training's canonical step
    /// takes the same weight from model.canonical_quadric. Needs --target-edges
    #[arg(long, value_name = "W", default_value_t = 0.0, value_parser = weight,
          allow_negative_numbers = true, requires = "target_edges")]
    pub quadric: f64,
    /// Segmentation labels of a single input mesh: `.fseg` (one 0-based label per face) or
    /// MeshCNN's `.eseg`/`.eseg.gz` (one label per edge from 1, MeshCNN's edge order).
    /// Without it, a label file beside the mesh (or in `../seg/`) is used when there is one
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// The number of labels of MeshCNN's label files (they hold 1..=N); default: the lines
    /// of the set's `classes.txt`, else any label from 1 to 1024
    #[arg(long, value_name = "N", value_parser = positive_u32)]
    pub num_labels: Option<u32>,
}

impl ConvertCmd {
    /// The method and target.
    pub fn options(&self) -> ConvertOptions {
        ConvertOptions {
            method: self.method,
            target_edges: self.target_edges,
            quadric: self.quadric,
        }
    }
}

fn positive(v: &str) -> Result<usize, String> {
    v.parse::<usize>()
        .ok()
        .filter(|&n| n > 0)
        .ok_or_else(|| format!("`{v}` is not a positive integer"))
}

fn weight(v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|w| w.is_finite() && *w >= 0.0)
        .ok_or_else(|| format!("`{v}` is not a finite number of at least 0"))
}

fn positive_u32(v: &str) -> Result<u32, String> {
    v.parse::<u32>()
        .ok()
        .filter(|&n| n > 0 && n <= quadmesh_train::dataset::MAX_LABEL + 1)
        .ok_or_else(|| format!("`{v}` is not an integer from 1 to 1024"))
}

fn method(v: &str) -> Result<Method, String> {
    Method::from_name(v).ok_or_else(|| format!("`{v}`: expected split or pair"))
}

fn status(r: &FileReport) -> &'static str {
    match r.report.simplify.as_ref().map(|s| s.status) {
        None => "",
        Some(SimplifyStatus::AtTarget) | Some(SimplifyStatus::OneAbove) => "",
        Some(SimplifyStatus::TargetNotReached { .. }) => " [target not reached]",
    }
}

fn line(path: &Path, r: &FileReport) -> String {
    let c = &r.report;
    let [v0, e0, f0] = c.input_counts;
    let [v1, e1, f1] = c.quad_counts;
    let [v, e, f] = c.counts;
    let pairing = match &c.quadrangulation.pairing {
        Some(p) => format!(
            " ({} pairs, {} by augmentation, {} unpaired{}, mean pair quality {:.2})",
            p.pairs,
            p.pairs.saturating_sub(p.greedy_pairs),
            p.unpaired_triangles,
            if c.quadrangulation.split_applied {
                ", split"
            } else {
                ""
            },
            p.mean_pair_quality
        ),
        None => String::new(),
    };
    let labels = match &r.labels {
        Some(l) => format!(
            ", {} labels ({}; {} pairs refused)",
            l.labels,
            match &l.source {
                LabelSource::Meshcnn { .. } => "MeshCNN edges",
                LabelSource::Faces(_) => "faces",
            },
            l.pairs_refused
        ),
        None => String::new(),
    };
    format!(
        "{}: in V/E/F {v0}/{e0}/{f0} -> quads {v1}/{e1}/{f1}{pairing} -> out {v}/{e}/{f}, \
         genus {}, min angle {:.1} deg, non-convex {:.1}%{labels}, {:.2} s{}",
        shown(path),
        c.genus,
        c.min_corner_angle_deg,
        100.0 * c.non_convex_share,
        r.elapsed.as_secs_f64(),
        status(r),
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn summary(
    reports: &[&FileReport],
    failures: usize,
    wall: Duration,
    out: &mut Out,
) -> Result<(), StdoutError> {
    let times: Vec<f64> = reports.iter().map(|r| r.elapsed.as_secs_f64()).collect();
    let edges: Vec<usize> = reports.iter().map(|r| r.report.counts[1]).collect();
    let angles: Vec<f64> = reports
        .iter()
        .map(|r| r.report.min_corner_angle_deg)
        .collect();
    let nonconvex: Vec<f64> = reports.iter().map(|r| r.report.non_convex_share).collect();
    let max_t = times.iter().copied().fold(0.0, f64::max);
    out.line(format_args!(
        "converted {} meshes, {failures} failed, in {:.1} s; per mesh: median {:.2} s, max {:.2} s",
        reports.len(),
        wall.as_secs_f64(),
        median(times.clone()),
        max_t
    ))?;
    if !reports.is_empty() {
        out.line(format_args!(
            "edges: min {}, median {}, max {}; min corner angle (deg): min {:.1}, median {:.1}; \
             non-convex share: median {:.1}%, max {:.1}%",
            edges.iter().min().copied().unwrap_or(0),
            median(edges.iter().map(|&e| e as f64).collect()),
            edges.iter().max().copied().unwrap_or(0),
            angles.iter().copied().fold(f64::INFINITY, f64::min),
            median(angles),
            100.0 * median(nonconvex.clone()),
            100.0 * nonconvex.iter().copied().fold(0.0, f64::max),
        ))?;
    }
    Ok(())
}

/// Run `quadmesh convert`, writing one line per converted mesh to `out` (from the worker
/// threads of a folder conversion, in the order they finish) and errors to standard error.
/// A failed write to `out` stops the conversion: meshes not started yet are not converted.
pub fn run(args: &ConvertCmd, out: &mut Out) -> CmdResult {
    let options = args.options();
    if !args.input.is_dir() {
        let labels = match &args.labels {
            Some(file) => match given_labels(file, args.num_labels) {
                Some(found) => JobLabels::From(found),
                None => {
                    err_line(format_args!(
                        "error: --labels {}: expected a .fseg, .eseg or .eseg.gz file",
                        shown(file)
                    ));
                    return Ok(ExitCode::from(2));
                }
            },
            None => {
                find_labels(&args.input, args.num_labels).map_or(JobLabels::None, JobLabels::From)
            }
        };
        return match convert_file_labelled(&args.input, Some(&args.output), &options, &labels) {
            Ok(rep) => {
                out.line(line(&args.input, &rep))?;
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => {
                err_line(format_args!("error: {e}"));
                Ok(ExitCode::FAILURE)
            }
        };
    }
    if let Some(file) = &args.labels {
        err_line(format_args!(
            "error: --labels {} is for one mesh; a folder's labels are found beside its meshes \
             or in its seg/ folder",
            shown(file)
        ));
        return Ok(ExitCode::from(2));
    }
    // The first failed write, and the writer, shared by the worker threads.
    let shared: Mutex<(&mut Out, Option<StdoutError>)> = Mutex::new((out, None));
    let on_done = |job: &ConvertJob, r: &Result<FileReport, FileError>| match r {
        Ok(rep) => {
            let mut guard = shared.lock().unwrap_or_else(PoisonError::into_inner);
            let (out, failed) = &mut *guard;
            if failed.is_some() {
                return ControlFlow::Break(());
            }
            match out.line(line(&job.input, rep)) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    *failed = Some(e);
                    ControlFlow::Break(())
                }
            }
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            ControlFlow::Continue(())
        }
    };
    let result = convert_tree(
        &args.input,
        &args.output,
        &options,
        args.num_labels,
        &on_done,
    );
    let (out, failed) = shared.into_inner().unwrap_or_else(PoisonError::into_inner);
    if let Some(e) = failed {
        return Err(e);
    }
    match result {
        Ok(tree) => {
            let ok: Vec<&FileReport> = tree
                .results
                .iter()
                .filter_map(|r| r.as_ref().ok())
                .collect();
            summary(&ok, tree.failures(), tree.elapsed, out)?;
            Ok(if tree.failures() == 0 {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            Ok(ExitCode::FAILURE)
        }
    }
}
