//! Conversion of one mesh, one file or a whole data set folder to simplified
//! pure-quad meshes.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use quadmesh_core::{BuildOptions, LoadReport, Mesh, MeshError, quality_report, write_mesh};
use rayon::prelude::*;

use crate::simplify::{
    GeometricPriority, SimplifyError, SimplifyOptions, SimplifyOutcome, simplify,
};

use super::{Method, QuadrangulateError, QuadrangulateReport, quadrangulate};

/// What [`convert`] does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvertOptions {
    /// How faces become quads.
    pub method: Method,
    /// Simplify to at most this many edges (`None`: no simplification).
    pub target_edges: Option<usize>,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            method: Method::Pair,
            target_edges: None,
        }
    }
}

/// Counts and quality of one conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertReport {
    /// Input vertices, edges, faces.
    pub input_counts: [usize; 3],
    /// Input genus (total over components).
    pub input_genus: i64,
    /// Vertices, edges, faces right after quadrangulation.
    pub quad_counts: [usize; 3],
    /// Output vertices, edges, faces.
    pub counts: [usize; 3],
    /// Output genus (equal to the input's).
    pub genus: i64,
    /// Smallest corner angle of the output, in degrees.
    pub min_corner_angle_deg: f64,
    /// Share of output quads that are not convex.
    pub non_convex_share: f64,
    /// The quadrangulation step.
    pub quadrangulation: QuadrangulateReport,
    /// The simplification step, when a target was given (its status says
    /// whether the target was reached).
    pub simplify: Option<SimplifyOutcome>,
}

/// Why a conversion failed (see [`ConvertError`] for the file).
#[derive(Debug, thiserror::Error)]
pub enum ConvertErrorKind {
    /// Reading or validating the input failed.
    #[error(transparent)]
    Read(MeshError),
    /// Quadrangulation failed.
    #[error(transparent)]
    Quadrangulate(QuadrangulateError),
    /// Simplification failed.
    #[error("simplification failed: {0}")]
    Simplify(#[source] SimplifyError),
    /// The output lost the input's topology (a bug).
    #[error("genus changed from {input} to {output}")]
    GenusChanged {
        /// Input genus.
        input: i64,
        /// Output genus.
        output: i64,
    },
    /// The output is not a valid pure-quad mesh (a bug).
    #[error("output is invalid: {0}")]
    InvalidOutput(#[source] quadmesh_core::Violation),
    /// Writing the output failed.
    #[error(transparent)]
    Write(MeshError),
    /// Listing a folder failed.
    #[error("cannot list folder: {0}")]
    ListDir(#[source] std::io::Error),
    /// Creating an output folder failed.
    #[error("cannot create folder: {0}")]
    CreateDir(#[source] std::io::Error),
    /// A folder holds no class folders with meshes.
    #[error("no `<class>/<id>.off.gz` or `<class>/{{train,test}}/*.obj` meshes found")]
    NoMeshes,
    /// The input of a folder conversion is not a folder.
    #[error("not a folder")]
    NotAFolder,
}

/// A conversion failure and the file (or folder) it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct ConvertError {
    /// The input file or folder.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ConvertErrorKind,
}

impl ConvertError {
    fn new(path: &Path, kind: ConvertErrorKind) -> Self {
        ConvertError {
            path: path.to_path_buf(),
            kind,
        }
    }
}

/// A train/test split name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Split {
    /// Training set.
    Train,
    /// Test set.
    Test,
}

impl Split {
    /// `train` or `test`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One file of a folder conversion.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvertJob {
    /// Input mesh file.
    pub input: PathBuf,
    /// Output file, `<out>/<class>/<split>/<id>.obj`.
    pub output: PathBuf,
    /// Class (the input's class folder name).
    pub class: String,
    /// Train or test.
    pub split: Split,
    /// The file name without its mesh extensions.
    pub id: String,
}

/// Result of one file conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct FileReport {
    /// Input file.
    pub input: PathBuf,
    /// Output file (if written).
    pub output: Option<PathBuf>,
    /// What loading repaired (orientation flips, unused vertices).
    pub load: LoadReport,
    /// Counts and quality.
    pub report: ConvertReport,
    /// Wall time of reading, converting and writing this file.
    pub elapsed: Duration,
}

/// Result of [`convert_tree`]: one entry per job, in job order.
#[derive(Debug)]
pub struct TreeReport {
    /// The jobs, in the order of [`tree_jobs`].
    pub jobs: Vec<ConvertJob>,
    /// The outcome of each job.
    pub results: Vec<Result<FileReport, ConvertError>>,
    /// Wall time of the whole conversion.
    pub elapsed: Duration,
}

impl TreeReport {
    /// Number of failed jobs.
    pub fn failures(&self) -> usize {
        self.results.iter().filter(|r| r.is_err()).count()
    }
}

/// Read any manifold polygon mesh (triangles, quads, n-gons) from `.obj`,
/// `.off`, `.obj.gz` or `.off.gz`, repairing inconsistent orientation.
pub fn read_polygon_mesh(path: impl AsRef<Path>) -> Result<(Mesh, LoadReport), MeshError> {
    let opts = BuildOptions {
        require_quads: false,
        orient: true,
    };
    quadmesh_core::read_mesh_with(path, &opts)
}

fn counts(m: &Mesh) -> [usize; 3] {
    [m.num_vertices(), m.num_edges(), m.num_faces()]
}

/// Quadrangulate `mesh` and (if `opts.target_edges` is set) simplify it to
/// at most that many edges with the simplifier's geometric priority. The
/// result is a compact, valid pure-quad mesh with the input's genus.
///
/// Errors name no file; [`convert_file`] adds it.
pub fn convert(
    mesh: &Mesh,
    opts: &ConvertOptions,
) -> Result<(Mesh, ConvertReport), ConvertErrorKind> {
    let input_genus = mesh.genus();
    let (mut quad, qrep) =
        quadrangulate(mesh, opts.method).map_err(ConvertErrorKind::Quadrangulate)?;
    let quad_counts = counts(&quad);
    let simplified = match opts.target_edges {
        Some(target) => Some(simplify_to(&mut quad, target)?),
        None => None,
    };
    quad.compact();
    quad.check_invariants()
        .map_err(ConvertErrorKind::InvalidOutput)?;
    let genus = quad.genus();
    if genus != input_genus {
        return Err(ConvertErrorKind::GenusChanged {
            input: input_genus,
            output: genus,
        });
    }
    let q = quality_report(&quad);
    let report = ConvertReport {
        input_counts: counts(mesh),
        input_genus,
        quad_counts,
        counts: counts(&quad),
        genus,
        min_corner_angle_deg: q.min_corner_angle.to_degrees(),
        non_convex_share: q.non_convex_share,
        quadrangulation: qrep,
        simplify: simplified,
    };
    Ok((quad, report))
}

/// Simplify with the default [`GeometricPriority`] down to `target` edges.
fn simplify_to(mesh: &mut Mesh, target: usize) -> Result<SimplifyOutcome, ConvertErrorKind> {
    let opts = SimplifyOptions {
        compact: false,
        ..SimplifyOptions::default()
    };
    simplify(mesh, &mut GeometricPriority::default(), target, &opts)
        .map_err(ConvertErrorKind::Simplify)
}

/// Read `input`, [`convert`] it and write the result to `output` (format by
/// extension; `None` writes nothing). An output without a mesh extension,
/// one that is a folder, or one whose folder cannot be created is refused
/// before the input is read.
pub fn convert_file(
    input: &Path,
    output: Option<&Path>,
    opts: &ConvertOptions,
) -> Result<FileReport, ConvertError> {
    let start = Instant::now();
    // Refuse an output that cannot be written before doing the work.
    if let Some(out) = output {
        check_output(out)?;
    }
    let (mesh, load) = read_polygon_mesh(input)
        .map_err(|e| ConvertError::new(input, ConvertErrorKind::Read(e)))?;
    let (quad, report) = convert(&mesh, opts).map_err(|k| ConvertError::new(input, k))?;
    if let Some(out) = output {
        write_mesh(&quad, out).map_err(|e| ConvertError::new(input, ConvertErrorKind::Write(e)))?;
    }
    Ok(FileReport {
        input: input.to_path_buf(),
        output: output.map(Path::to_path_buf),
        load,
        report,
        elapsed: start.elapsed(),
    })
}

/// An output path must have a mesh extension, must not be a folder, and its
/// folder must exist or be creatable.
fn check_output(out: &Path) -> Result<(), ConvertError> {
    if quadmesh_core::MeshFormat::from_path(out).is_none() {
        return Err(ConvertError::new(
            out,
            ConvertErrorKind::Write(MeshError::UnknownFormat {
                path: out.to_path_buf(),
            }),
        ));
    }
    if out.is_dir() {
        return Err(ConvertError::new(
            out,
            ConvertErrorKind::Write(MeshError::IsDirectory {
                path: out.to_path_buf(),
            }),
        ));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| ConvertError::new(out, ConvertErrorKind::CreateDir(e)))?;
    }
    Ok(())
}

/// Create `root` and write (then remove) a probe file in it, so that an
/// unwritable or full output folder is reported once, before any work.
fn probe_output_root(root: &Path) -> Result<(), ConvertError> {
    std::fs::create_dir_all(root)
        .map_err(|e| ConvertError::new(root, ConvertErrorKind::CreateDir(e)))?;
    let probe = root.join(format!(".quadmesh-write-probe{}", std::process::id()));
    let res = std::fs::write(&probe, b"probe\n");
    let _ = std::fs::remove_file(&probe);
    res.map_err(|source| {
        ConvertError::new(
            root,
            ConvertErrorKind::Write(MeshError::Write {
                path: probe.clone(),
                source,
            }),
        )
    })
}

/// The file name of a mesh without its mesh extensions (`12.off.gz` -> `12`),
/// or `None` if it is not a mesh file name.
fn mesh_id(path: &Path) -> Option<String> {
    quadmesh_core::MeshFormat::from_path(path)?;
    let name = path.file_name()?.to_str()?;
    let lower = name.to_ascii_lowercase();
    let mut cut = lower.len();
    for ext in [".gz", ".obj", ".off"] {
        if lower[..cut].ends_with(ext) {
            cut -= ext.len();
        }
    }
    (cut > 0).then(|| name[..cut].to_string())
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, ConvertError> {
    let rd =
        std::fs::read_dir(dir).map_err(|e| ConvertError::new(dir, ConvertErrorKind::ListDir(e)))?;
    let mut out = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| ConvertError::new(dir, ConvertErrorKind::ListDir(e)))?;
        out.push(entry.path());
    }
    out.sort();
    Ok(out)
}

/// Mesh files directly in `dir`, as (id, path), ids sorted numerically when
/// they are numbers (so `5` comes before `10`) and by name otherwise. A
/// folder with a mesh file name is listed too, so that it is reported
/// rather than silently skipped.
fn mesh_files(dir: &Path) -> Result<Vec<(String, PathBuf)>, ConvertError> {
    let mut files: Vec<(String, PathBuf)> = sorted_entries(dir)?
        .into_iter()
        .filter(|p| p.is_file() || p.is_dir())
        .filter_map(|p| mesh_id(&p).map(|id| (id, p)))
        .collect();
    files.sort_by(
        |(a, _), (b, _)| match (a.parse::<u64>(), b.parse::<u64>()) {
            (Ok(x), Ok(y)) => x.cmp(&y).then(a.cmp(b)),
            (Ok(_), Err(_)) => std::cmp::Ordering::Less,
            (Err(_), Ok(_)) => std::cmp::Ordering::Greater,
            (Err(_), Err(_)) => a.cmp(b),
        },
    );
    Ok(files)
}

/// The jobs of a folder conversion. Two input layouts are recognised, per
/// class folder (classes are the sorted sub-folder names of `in_root`):
/// - `<class>/{train,test}/<id>.<ext>`: the split is kept;
/// - `<class>/<id>.<ext>` (the psb-tri layout): ids sorted (numerically
///   when numeric), the 5th, 10th, 15th, ... id of each class is test, the
///   others train.
///
/// `<ext>` is `obj`, `off`, `obj.gz` or `off.gz`. Each job writes
/// `<out_root>/<class>/<split>/<id>.obj`.
pub fn tree_jobs(in_root: &Path, out_root: &Path) -> Result<Vec<ConvertJob>, ConvertError> {
    if !in_root.is_dir() {
        return Err(ConvertError::new(in_root, ConvertErrorKind::NotAFolder));
    }
    let mut jobs = Vec::new();
    for class_dir in sorted_entries(in_root)?.into_iter().filter(|p| p.is_dir()) {
        let Some(class) = class_dir.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let class = class.to_string();
        let mut job = |split: Split, id: String, input: PathBuf| {
            let output = out_root
                .join(&class)
                .join(split.name())
                .join(format!("{id}.obj"));
            jobs.push(ConvertJob {
                input,
                output,
                class: class.clone(),
                split,
                id,
            });
        };
        let (train, test) = (class_dir.join("train"), class_dir.join("test"));
        if train.is_dir() || test.is_dir() {
            for (split, dir) in [(Split::Train, train), (Split::Test, test)] {
                if dir.is_dir() {
                    for (id, path) in mesh_files(&dir)? {
                        job(split, id, path);
                    }
                }
            }
        } else {
            for (k, (id, path)) in mesh_files(&class_dir)?.into_iter().enumerate() {
                let split = if (k + 1) % 5 == 0 {
                    Split::Test
                } else {
                    Split::Train
                };
                job(split, id, path);
            }
        }
    }
    if jobs.is_empty() {
        return Err(ConvertError::new(in_root, ConvertErrorKind::NoMeshes));
    }
    Ok(jobs)
}

/// Convert every mesh of a data set folder (see [`tree_jobs`] for the
/// layouts) in parallel with rayon, writing `<out_root>/<class>/<split>/<id>.obj`.
/// `on_done` is called (from worker threads) as each file finishes.
/// Per-file failures are collected in the report, not returned early. The
/// output root is created and probed with a small write first: if that
/// fails, nothing is converted and that one error is returned.
pub fn convert_tree(
    in_root: &Path,
    out_root: &Path,
    opts: &ConvertOptions,
    on_done: &(dyn Fn(&ConvertJob, &Result<FileReport, ConvertError>) + Sync),
) -> Result<TreeReport, ConvertError> {
    let start = Instant::now();
    let jobs = tree_jobs(in_root, out_root)?;
    probe_output_root(out_root)?;
    let results: Vec<Result<FileReport, ConvertError>> = jobs
        .par_iter()
        .map(|job| {
            let r = convert_file(&job.input, Some(&job.output), opts);
            on_done(job, &r);
            r
        })
        .collect();
    Ok(TreeReport {
        jobs,
        results,
        elapsed: start.elapsed(),
    })
}
