//! The file side of `quadmesh convert`: one mesh file, or every mesh of a data set folder,
//! read, converted with [`quadmesh_ops::quadrangulate::convert`] (or, for a mesh with
//! segmentation labels, [`convert_labelled`]) and written. Walking the input folder, probing
//! the output folder and writing the results is application I/O, so it lives here and not
//! in the operator crate.
//!
//! # Labels
//! A labelled mesh (see [`JobLabels`] and docs/LABELS.md, "Converting a data set") is
//! written as `<out>/<id>.obj` with, beside it:
//! - `<id>.fseg`: one 0-based label per quad, in the written file's face order (what the
//!   training data sets read);
//! - `<id>.cover`: one line per face of the **input** mesh (file order): the 0-based index
//!   of the output quad that covers it, which carries that face's label;
//! - `<id>.source.json`: where the labels came from, so that a metric can score on the
//!   original triangles: `mesh`, `labels` and `soft_labels` (absolute paths; `soft_labels`
//!   is `null` without a `.seseg`), `label_format` (`meshcnn-eseg` or `fseg`),
//!   `first_label` (1 for MeshCNN's files), `num_labels` (the label count checked, `null`
//!   when none was known), `input_faces` and `output_faces`.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use quadmesh_core::labels::{
    LabelError, LabelRange, MeshcnnEdges, read_eseg, read_seseg, write_label_file,
};
use quadmesh_core::{
    BuildOptions, LoadReport, Mesh, MeshError, PolygonSoup, Source, read_soup, write_atomic,
    write_mesh,
};
use quadmesh_ops::quadrangulate::{
    ConvertError, ConvertOptions, ConvertReport, convert, convert_labelled,
};
use quadmesh_train::dataset::{MAX_LABEL, parse_labels};
use quadmesh_train::{Split, TrainError};
use rayon::prelude::*;

/// Why a file (or folder) could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum FileErrorKind {
    /// Reading or validating the input failed.
    #[error(transparent)]
    Read(MeshError),
    /// The conversion of the mesh failed.
    #[error(transparent)]
    Convert(ConvertError),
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
    #[error(
        "no `<class>/<id>.off.gz`, `<class>/{{train,test}}/*.obj` or `{{train,test}}/*.obj` \
         meshes found"
    )]
    NoMeshes,
    /// A label file (MeshCNN's `.eseg` or `.seseg`) that does not match the mesh; the error
    /// names the label file and the line.
    #[error(transparent)]
    Labels(LabelError),
    /// A `.fseg` face label file that cannot be read or does not match the mesh.
    #[error(transparent)]
    FaceLabels(TrainError),
    /// The mesh belongs to a labelled data set (or was given labels) but its label file is
    /// missing.
    #[error("no segmentation labels (expected {})", or_list(.0))]
    MissingLabels(Vec<PathBuf>),
    /// The input of a folder conversion is not a folder.
    #[error("not a folder")]
    NotAFolder,
    /// The input exists but is neither a regular file nor a folder (after following
    /// links): a FIFO would block the reader, a device such as `/dev/zero` never ends.
    #[error("not a regular file ({0}); skipped")]
    NotRegular(&'static str),
    /// Several inputs of a folder conversion would be written to this output (`a.obj` and
    /// `a.off.gz` both to `a.obj`); nothing is converted.
    #[error("{}; nothing was converted (rename all but one){}", both(inputs), more_outputs(*more))]
    Collision {
        /// The inputs, in job order.
        inputs: Vec<PathBuf>,
        /// How many other outputs have several inputs too.
        more: usize,
    },
}

fn both(inputs: &[PathBuf]) -> String {
    let names: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    match names.as_slice() {
        [a, b] => format!("{a} and {b} would both be converted to this file"),
        [rest @ .., last] => format!(
            "{} and {last} would all be converted to this file",
            rest.join(", ")
        ),
        [] => String::new(),
    }
}

fn or_list(paths: &[PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(" or ")
}

fn more_outputs(more: usize) -> String {
    match more {
        0 => String::new(),
        1 => "; 1 more output has several inputs".to_owned(),
        n => format!("; {n} more outputs have several inputs"),
    }
}

/// A conversion failure and the file (or folder) it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct FileError {
    /// The input file or folder.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: FileErrorKind,
}

impl FileError {
    fn new(path: &Path, kind: FileErrorKind) -> Self {
        FileError {
            path: path.to_path_buf(),
            kind,
        }
    }
}

/// Where the segmentation labels of one mesh come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LabelSource {
    /// MeshCNN's hard edge labels (`.eseg`, plain or gzip: one label a line in MeshCNN's
    /// edge numbering, labels `range.first..`), turned into face labels by
    /// [`MeshcnnEdges::face_labels`]; and MeshCNN's soft labels (`.seseg`, `.seseg.gz`),
    /// checked against the mesh (rows) and the label count (columns, `width`) when present.
    Meshcnn {
        /// The hard label file.
        eseg: PathBuf,
        /// The soft label file, if there is one.
        soft: Option<PathBuf>,
        /// The labels the hard file may hold.
        range: LabelRange,
        /// The fewest columns the soft file may have (the label count; more are allowed,
        /// each row as wide as the first; `None`: any).
        width: Option<usize>,
    },
    /// One 0-based label per face, in file order (`.fseg`, the format of the training data
    /// sets).
    Faces(PathBuf),
}

/// The labels of one conversion.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum JobLabels {
    /// No labels: the plain conversion.
    #[default]
    None,
    /// Labels from this source: [`convert_labelled`], and the label files of the module
    /// docs written beside the output.
    From(LabelSource),
    /// The mesh needs labels (its data set is labelled) but none was found: the files
    /// looked for. Converting it is a [`FileErrorKind::MissingLabels`] error.
    Missing(Vec<PathBuf>),
}

/// One file of a folder conversion.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvertJob {
    /// Input mesh file.
    pub input: PathBuf,
    /// Output file, `<out>/<class>/<split>/<id>.obj` (`<out>/<split>/<id>.obj` for a set
    /// without classes).
    pub output: PathBuf,
    /// Class (the input's class folder name); `None` for a set without classes.
    pub class: Option<String>,
    /// Train or test.
    pub split: Split,
    /// The file name without its mesh extensions.
    pub id: String,
    /// Its segmentation labels.
    pub labels: JobLabels,
}

/// What a labelled conversion did with the labels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LabelReport {
    /// Where they came from.
    pub source: LabelSource,
    /// Distinct labels on the output faces.
    pub labels: usize,
    /// Candidate triangle pairs left out because their labels differ.
    pub pairs_refused: usize,
    /// The label files written (`.fseg`, `.cover`, `.source.json`), when an output was.
    pub written: Vec<PathBuf>,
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
    /// What was done with the labels (a labelled conversion only).
    pub labels: Option<LabelReport>,
    /// Wall time of reading, converting and writing this file.
    pub elapsed: Duration,
}

/// Result of [`convert_tree`].
#[derive(Debug)]
pub struct TreeReport {
    /// The jobs, in the order of [`tree_jobs`].
    pub jobs: Vec<ConvertJob>,
    /// The outcome of each job that ran, in job order (all of them unless `stopped`).
    pub results: Vec<Result<FileReport, FileError>>,
    /// Whether `on_done` stopped the conversion before every job ran.
    pub stopped: bool,
    /// Wall time of the whole conversion.
    pub elapsed: Duration,
}

impl TreeReport {
    /// Number of failed jobs.
    pub fn failures(&self) -> usize {
        self.results.iter().filter(|r| r.is_err()).count()
    }
}

/// Read `input`, [`convert`] it and write the result to `output` (format by
/// extension; `None` writes nothing). An output without a mesh extension,
/// one that is a folder, or one whose folder cannot be created is refused
/// before the input is read; so is an input that is not a regular file (see
/// [`crate::walk::not_regular`]).
pub fn convert_file(
    input: &Path,
    output: Option<&Path>,
    opts: &ConvertOptions,
) -> Result<FileReport, FileError> {
    convert_file_labelled(input, output, opts, &JobLabels::None)
}

/// [`convert_file`] with labels: for [`JobLabels::From`] the labels are read and checked
/// against the mesh, the mesh converted with [`convert_labelled`], and the label files of
/// the module docs written beside `output` (before the mesh, so that a mesh is never
/// written without its labels); [`JobLabels::Missing`] is an error.
pub fn convert_file_labelled(
    input: &Path,
    output: Option<&Path>,
    opts: &ConvertOptions,
    labels: &JobLabels,
) -> Result<FileReport, FileError> {
    let start = Instant::now();
    let fail = |kind| FileError::new(input, kind);
    // Refuse an output that cannot be written before doing the work.
    if let Some(out) = output {
        check_output(out)?;
    }
    if let Some(kind) = crate::walk::not_regular(input) {
        return Err(fail(FileErrorKind::NotRegular(kind)));
    }
    let source = match labels {
        JobLabels::None => None,
        JobLabels::From(s) => Some(s),
        JobLabels::Missing(looked) => {
            return Err(fail(FileErrorKind::MissingLabels(looked.clone())));
        }
    };
    // What `read_polygon_mesh` does, keeping the soup for MeshCNN's edge numbering.
    let soup = read_soup(input).map_err(|e| fail(FileErrorKind::Read(e)))?;
    let build = BuildOptions {
        require_quads: false,
        orient: true,
    };
    let (mesh, load) = Mesh::from_soup(&soup, &build).map_err(|e| fail(FileErrorKind::Read(e)))?;
    let Some(source) = source else {
        let (quad, report) = convert(&mesh, opts).map_err(|e| fail(FileErrorKind::Convert(e)))?;
        if let Some(out) = output {
            write_mesh(&quad, out).map_err(|e| fail(FileErrorKind::Write(e)))?;
        }
        return Ok(FileReport {
            input: input.to_path_buf(),
            output: output.map(Path::to_path_buf),
            load,
            report,
            labels: None,
            elapsed: start.elapsed(),
        });
    };
    let faces = face_labels_of(&soup, &mesh, source).map_err(fail)?;
    let conv =
        convert_labelled(&mesh, &faces, opts).map_err(|e| fail(FileErrorKind::Convert(e)))?;
    let mut distinct = conv.face_labels.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let mut written = Vec::new();
    if let Some(out) = output {
        let stem = quadmesh_core::mesh_stem(out).unwrap_or("mesh");
        let beside = |ext: &str| out.with_file_name(format!("{stem}.{ext}"));
        let (fseg, cover, json) = (beside("fseg"), beside("cover"), beside("source.json"));
        let write = |e| fail(FileErrorKind::Write(e));
        write_label_file(&fseg, &conv.face_labels, 0).map_err(write)?;
        write_label_file(&cover, &conv.covering_face, 0).map_err(write)?;
        let text = source_json(input, source, mesh.num_faces(), conv.mesh.num_faces());
        write_atomic(&json, text.as_bytes()).map_err(|source| {
            write(MeshError::Write {
                path: json.clone(),
                source,
            })
        })?;
        write_mesh(&conv.mesh, out).map_err(write)?;
        written = vec![fseg, cover, json];
    }
    Ok(FileReport {
        input: input.to_path_buf(),
        output: output.map(Path::to_path_buf),
        load,
        report: conv.report,
        labels: Some(LabelReport {
            source: source.clone(),
            labels: distinct.len(),
            pairs_refused: conv.pairs_refused,
            written,
        }),
        elapsed: start.elapsed(),
    })
}

/// One label per face of `mesh` (built from `soup`), from `source`.
fn face_labels_of(
    soup: &PolygonSoup,
    mesh: &Mesh,
    source: &LabelSource,
) -> Result<Vec<u32>, FileErrorKind> {
    match source {
        LabelSource::Meshcnn {
            eseg,
            soft,
            range,
            width,
        } => {
            let edges = MeshcnnEdges::of_soup(soup).map_err(FileErrorKind::Labels)?;
            let hard = read_eseg(eseg, edges.num_edges(), *range).map_err(FileErrorKind::Labels)?;
            if let Some(soft) = soft {
                // Columns beyond the labels are allowed (COSEG chairs' soft files have a
                // fourth, all-zero column for 3 labels); fewer are not.
                let rows =
                    read_seseg(soft, edges.num_edges(), None).map_err(FileErrorKind::Labels)?;
                if let Some(need) = *width
                    && rows.width() < need
                {
                    return Err(FileErrorKind::Labels(LabelError::Width {
                        at: Source::file(soft).at_line(Some(1)),
                        expected: need,
                        found: rows.width(),
                    }));
                }
            }
            edges.face_labels(&hard).map_err(FileErrorKind::Labels)
        }
        LabelSource::Faces(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| {
                FileErrorKind::FaceLabels(TrainError::Read {
                    path: path.clone(),
                    source,
                })
            })?;
            let labels = parse_labels(&text, path).map_err(FileErrorKind::FaceLabels)?;
            if labels.len() != mesh.num_faces() {
                return Err(FileErrorKind::FaceLabels(TrainError::LabelCount {
                    path: path.clone(),
                    what: "faces",
                    expected: mesh.num_faces(),
                    found: labels.len(),
                }));
            }
            Ok(labels)
        }
    }
}

/// The text of `<id>.source.json` (module docs).
fn source_json(
    input: &Path,
    source: &LabelSource,
    input_faces: usize,
    output_faces: usize,
) -> String {
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .to_string_lossy()
            .into_owned()
    };
    let (labels, soft, format, first, count) = match source {
        LabelSource::Meshcnn {
            eseg,
            soft,
            range,
            width,
        } => (
            abs(eseg),
            soft.as_deref().map(abs),
            "meshcnn-eseg",
            range.first,
            width.map(|_| range.count),
        ),
        LabelSource::Faces(p) => (abs(p), None, "fseg", 0, None),
    };
    let value = serde_json::json!({
        "mesh": abs(input),
        "labels": labels,
        "soft_labels": soft,
        "label_format": format,
        "first_label": first,
        "num_labels": count,
        "input_faces": input_faces,
        "output_faces": output_faces,
    });
    let mut text = serde_json::to_string_pretty(&value).unwrap_or_default();
    text.push('\n');
    text
}

/// An output path must have a mesh extension, must not be a folder, and its
/// folder must exist or be creatable.
fn check_output(out: &Path) -> Result<(), FileError> {
    if quadmesh_core::MeshFormat::from_path(out).is_none() {
        return Err(FileError::new(
            out,
            FileErrorKind::Write(MeshError::UnknownFormat {
                path: out.to_path_buf(),
            }),
        ));
    }
    if out.is_dir() {
        return Err(FileError::new(
            out,
            FileErrorKind::Write(MeshError::IsDirectory {
                path: out.to_path_buf(),
            }),
        ));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| FileError::new(out, FileErrorKind::CreateDir(e)))?;
    }
    Ok(())
}

/// Create `root` and write (then remove) a probe file in it, so that an
/// unwritable or full output folder is reported once, before any work.
fn probe_output_root(root: &Path) -> Result<(), FileError> {
    std::fs::create_dir_all(root).map_err(|e| FileError::new(root, FileErrorKind::CreateDir(e)))?;
    let probe = root.join(format!(".quadmesh-write-probe{}", std::process::id()));
    let res = std::fs::write(&probe, b"probe\n");
    let _ = std::fs::remove_file(&probe);
    res.map_err(|source| {
        FileError::new(
            root,
            FileErrorKind::Write(MeshError::Write {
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

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, FileError> {
    let rd = std::fs::read_dir(dir).map_err(|e| FileError::new(dir, FileErrorKind::ListDir(e)))?;
    let mut out = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| FileError::new(dir, FileErrorKind::ListDir(e)))?;
        out.push(entry.path());
    }
    out.sort();
    Ok(out)
}

/// Entries with mesh file names directly in `dir`, as (id, path), ids sorted numerically
/// when they are numbers (so `5` comes before `10`) and by name otherwise. Every entry with
/// a mesh name is listed (a folder, a FIFO, a broken link), so that it is reported rather
/// than silently skipped.
fn mesh_files(dir: &Path) -> Result<Vec<(String, PathBuf)>, FileError> {
    let mut files: Vec<(String, PathBuf)> = sorted_entries(dir)?
        .into_iter()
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

/// The label range of MeshCNN's `.eseg` files: `count` labels from 1 when known
/// (`--num-labels`, else the line count of a `classes.txt` in `set`), else every label from
/// 1 to the training data sets' largest ([`MAX_LABEL`] + 1) with the soft files' width
/// taken from their first row.
pub fn meshcnn_range(num_labels: Option<u32>, set: Option<&Path>) -> (LabelRange, Option<usize>) {
    let from_file = || {
        let text = std::fs::read_to_string(set?.join("classes.txt")).ok()?;
        let n = text.lines().filter(|l| !l.trim().is_empty()).count();
        u32::try_from(n).ok().filter(|&n| n > 0)
    };
    match num_labels.or_else(from_file) {
        Some(n) => (LabelRange::meshcnn(n), Some(n as usize)),
        None => (LabelRange::meshcnn(MAX_LABEL + 1), None),
    }
}

/// The first of `names` in `dir` that is a file.
fn first_file(dir: &Path, names: &[String]) -> Option<PathBuf> {
    names.iter().map(|n| dir.join(n)).find(|p| p.is_file())
}

/// The labels of a mesh at `dir/<stem>.<ext>` found beside it: `<stem>.fseg` (0-based face
/// labels; preferred, as for the training data sets), else `<stem>.eseg` or `.eseg.gz`
/// (MeshCNN's edge labels, with `<stem>.seseg` or `.seseg.gz` as soft labels when there is
/// one). `Err` holds the files looked for.
pub fn labels_beside(mesh: &Path, num_labels: Option<u32>) -> Result<LabelSource, Vec<PathBuf>> {
    let dir = mesh.parent().unwrap_or(Path::new(""));
    let stem = quadmesh_core::mesh_stem(mesh).unwrap_or_default();
    let fseg = dir.join(format!("{stem}.fseg"));
    if fseg.is_file() {
        return Ok(LabelSource::Faces(fseg));
    }
    let hard = [format!("{stem}.eseg"), format!("{stem}.eseg.gz")];
    let Some(eseg) = first_file(dir, &hard) else {
        return Err(vec![fseg, dir.join(&hard[0])]);
    };
    let soft = first_file(dir, &[format!("{stem}.seseg"), format!("{stem}.seseg.gz")]);
    let (range, width) = meshcnn_range(num_labels, None);
    Ok(LabelSource::Meshcnn {
        eseg,
        soft,
        range,
        width,
    })
}

/// The labels of mesh `id` of a set in MeshCNN's layout (`set/seg/<id>.eseg[.gz]`, and
/// `set/sseg/<id>.seseg[.gz]`, which must exist when `set/sseg/` does). `Err` holds the
/// files looked for.
pub fn meshcnn_labels(
    set: &Path,
    id: &str,
    num_labels: Option<u32>,
) -> Result<LabelSource, Vec<PathBuf>> {
    let (seg, sseg) = (set.join("seg"), set.join("sseg"));
    let hard = [format!("{id}.eseg"), format!("{id}.eseg.gz")];
    let softs = [format!("{id}.seseg.gz"), format!("{id}.seseg")];
    let Some(eseg) = first_file(&seg, &hard) else {
        return Err(vec![seg.join(&hard[0])]);
    };
    let soft = first_file(&sseg, &softs);
    if soft.is_none() && sseg.is_dir() {
        return Err(vec![sseg.join(&softs[0]), sseg.join(&softs[1])]);
    }
    let (range, width) = meshcnn_range(num_labels, Some(set));
    Ok(LabelSource::Meshcnn {
        eseg,
        soft,
        range,
        width,
    })
}

/// The labels a single mesh file is converted with when none is given: those beside it
/// ([`labels_beside`]), else, for `set/{train,test}/<id>.obj` with a `set/seg/` folder,
/// MeshCNN's ([`meshcnn_labels`]); `None` when there are none (a plain conversion).
pub fn find_labels(mesh: &Path, num_labels: Option<u32>) -> Option<LabelSource> {
    if let Ok(found) = labels_beside(mesh, num_labels) {
        return Some(found);
    }
    let dir = mesh.parent()?;
    let split = dir.file_name()?.to_str()?;
    if split != Split::Train.dir() && split != Split::Test.dir() {
        return None;
    }
    let set = dir.parent()?;
    let set = if set.as_os_str().is_empty() {
        Path::new(".")
    } else {
        set
    };
    if !set.join("seg").is_dir() {
        return None;
    }
    meshcnn_labels(set, quadmesh_core::mesh_stem(mesh)?, num_labels).ok()
}

/// The labels of `--labels FILE` for `mesh`: `.fseg` is 0-based face labels, `.eseg` or
/// `.eseg.gz` MeshCNN's edge labels (soft labels taken from `<stem>.seseg[.gz]` beside the
/// file, or from `../sseg/` when the file lies in a `seg/` folder). `None` for another
/// name.
pub fn given_labels(file: &Path, num_labels: Option<u32>) -> Option<LabelSource> {
    let name = file.file_name()?.to_str()?.to_ascii_lowercase();
    if name.ends_with(".fseg") {
        return Some(LabelSource::Faces(file.to_path_buf()));
    }
    let full = file.file_name()?.to_str()?;
    let stem = if name.ends_with(".eseg") {
        &full[..full.len() - 5]
    } else if name.ends_with(".eseg.gz") {
        &full[..full.len() - 8]
    } else {
        return None;
    };
    let dir = file.parent().unwrap_or(Path::new(""));
    let softs = [format!("{stem}.seseg"), format!("{stem}.seseg.gz")];
    let in_seg = dir.file_name().is_some_and(|n| n == "seg");
    let set = in_seg.then(|| dir.parent().unwrap_or(Path::new("")));
    let soft = first_file(dir, &softs).or_else(|| first_file(&set?.join("sseg"), &softs));
    let (range, width) = meshcnn_range(num_labels, set);
    Some(LabelSource::Meshcnn {
        eseg: file.to_path_buf(),
        soft,
        range,
        width,
    })
}

/// The jobs of a folder conversion. The input layouts recognised:
/// - `<set>/{train,test}/<id>.<ext>` beside `<set>/seg/<id>.eseg` and
///   `<set>/sseg/<id>.seseg[.gz]` (MeshCNN's segmentation layout as shipped, COSEG): every
///   mesh is labelled ([`meshcnn_labels`]) and written to `<out_root>/<split>/<id>.obj`;
/// - `<set>/{train,test}/<id>.<ext>` without `seg/` (a set without classes, as the first
///   layout's output): written to `<out_root>/<split>/<id>.obj`;
/// - per class folder (classes are the sorted sub-folder names of `in_root`),
///   `<class>/{train,test}/<id>.<ext>`: the split is kept;
/// - `<class>/<id>.<ext>` (the psb-tri layout): ids sorted (numerically when numeric), the
///   5th, 10th, 15th, ... id of each class is test, the others train; these write
///   `<out_root>/<class>/<split>/<id>.obj`.
///
/// A set is without classes when it holds both `train/` and `test/` (the rule of
/// `quadmesh_train::dataset`). `<ext>` is `obj`, `off`, `obj.gz` or `off.gz`. In all but
/// the first layout a mesh's labels are those beside it ([`labels_beside`]); when any mesh
/// of the folder has labels, every mesh must ([`JobLabels::Missing`] otherwise). Inputs
/// that would be written to one output (`a.obj` and `a.off.gz`) are refused:
/// [`FileErrorKind::Collision`] names the first such output in job order and its inputs.
pub fn tree_jobs(
    in_root: &Path,
    out_root: &Path,
    num_labels: Option<u32>,
) -> Result<Vec<ConvertJob>, FileError> {
    if !in_root.is_dir() {
        return Err(FileError::new(in_root, FileErrorKind::NotAFolder));
    }
    let mut jobs = Vec::new();
    let beside = |path: &Path| match labels_beside(path, num_labels) {
        Ok(found) => JobLabels::From(found),
        Err(_) => JobLabels::None,
    };
    let classless = quadmesh_train::dataset::is_classless(in_root);
    if classless {
        let meshcnn = in_root.join("seg").is_dir();
        for split in [Split::Train, Split::Test] {
            for (id, input) in mesh_files(&in_root.join(split.dir()))? {
                let labels = if meshcnn {
                    match meshcnn_labels(in_root, &id, num_labels) {
                        Ok(found) => JobLabels::From(found),
                        Err(looked) => JobLabels::Missing(looked),
                    }
                } else {
                    beside(&input)
                };
                jobs.push(ConvertJob {
                    output: out_root.join(split.dir()).join(format!("{id}.obj")),
                    input,
                    class: None,
                    split,
                    id,
                    labels,
                });
            }
        }
    }
    let class_dirs = if classless {
        Vec::new()
    } else {
        sorted_entries(in_root)?
    };
    for class_dir in class_dirs.into_iter().filter(|p| p.is_dir()) {
        let Some(class) = class_dir.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let class = class.to_string();
        let mut job = |split: Split, id: String, input: PathBuf| {
            let output = out_root
                .join(&class)
                .join(split.dir())
                .join(format!("{id}.obj"));
            let labels = beside(&input);
            jobs.push(ConvertJob {
                input,
                output,
                class: Some(class.clone()),
                split,
                id,
                labels,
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
        return Err(FileError::new(in_root, FileErrorKind::NoMeshes));
    }
    // A labelled folder: a mesh without labels would make a data set that cannot train.
    if jobs.iter().any(|j| matches!(j.labels, JobLabels::From(_))) {
        for j in &mut jobs {
            if j.labels == JobLabels::None {
                j.labels = JobLabels::Missing(
                    labels_beside(&j.input, num_labels)
                        .err()
                        .unwrap_or_default(),
                );
            }
        }
    }
    refuse_collisions(&jobs)?;
    Ok(jobs)
}

/// An error naming the first output (in job order) that several jobs would write.
fn refuse_collisions(jobs: &[ConvertJob]) -> Result<(), FileError> {
    let mut inputs_of: BTreeMap<&Path, Vec<&Path>> = BTreeMap::new();
    for job in jobs {
        inputs_of.entry(&job.output).or_default().push(&job.input);
    }
    let shared = |job: &&ConvertJob| {
        inputs_of
            .get(job.output.as_path())
            .is_some_and(|v| v.len() > 1)
    };
    let Some(first) = jobs.iter().find(shared) else {
        return Ok(());
    };
    let more = inputs_of.values().filter(|v| v.len() > 1).count() - 1;
    let inputs = inputs_of[first.output.as_path()]
        .iter()
        .map(|p| p.to_path_buf())
        .collect();
    Err(FileError::new(
        &first.output,
        FileErrorKind::Collision { inputs, more },
    ))
}

/// What a folder conversion calls after each file (from worker threads): `Break` stops
/// starting new files.
pub type OnDone<'a> =
    dyn Fn(&ConvertJob, &Result<FileReport, FileError>) -> ControlFlow<()> + Sync + 'a;

/// Convert every mesh of a data set folder (see [`tree_jobs`] for the
/// layouts and labels) in parallel with rayon, writing `<out_root>/<class>/<split>/<id>.obj`
/// (`<out_root>/<split>/<id>.obj` for a set without classes) and the label files of the
/// module docs beside each labelled mesh.
/// `on_done` is called (from worker threads) as each file finishes; when it breaks, jobs
/// not started yet are not run. Per-file failures are collected in the report, not
/// returned early. The output root is created and probed with a small write first: if that
/// fails, nothing is converted and that one error is returned.
pub fn convert_tree(
    in_root: &Path,
    out_root: &Path,
    opts: &ConvertOptions,
    num_labels: Option<u32>,
    on_done: &OnDone<'_>,
) -> Result<TreeReport, FileError> {
    let start = Instant::now();
    let jobs = tree_jobs(in_root, out_root, num_labels)?;
    probe_output_root(out_root)?;
    let stop = AtomicBool::new(false);
    let results: Vec<Result<FileReport, FileError>> = jobs
        .par_iter()
        .filter_map(|job| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = convert_file_labelled(&job.input, Some(&job.output), opts, &job.labels);
            if on_done(job, &r).is_break() {
                stop.store(true, Ordering::Relaxed);
            }
            Some(r)
        })
        .collect();
    Ok(TreeReport {
        jobs,
        results,
        stopped: stop.into_inner(),
        elapsed: start.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("quadmesh-cli-tree-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    const TETRAHEDRON: &str =
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

    fn write(path: &Path, text: &str) {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
        std::fs::write(path, text).expect("write");
    }

    #[test]
    fn tree_layouts_and_split_rule() {
        let root = temp_dir("layout");
        // psb-tri layout: ids 1..=11, numeric order decides the split.
        for id in 1..=11 {
            write(&root.join("in/Cup").join(format!("{id}.off")), TETRAHEDRON);
        }
        // train/test layout is kept.
        write(&root.join("in/Ant/train/a.off"), TETRAHEDRON);
        write(&root.join("in/Ant/test/b.off"), TETRAHEDRON);
        let out = root.join("out");
        let jobs = tree_jobs(&root.join("in"), &out, None).expect("layout");
        let summary: Vec<(String, Split, String)> = jobs
            .iter()
            .map(|j| (j.class.clone().unwrap_or_default(), j.split, j.id.clone()))
            .collect();
        let mut expected = vec![
            ("Ant".to_string(), Split::Train, "a".to_string()),
            ("Ant".to_string(), Split::Test, "b".to_string()),
        ];
        for id in 1..=11 {
            let split = if id % 5 == 0 {
                Split::Test
            } else {
                Split::Train
            };
            expected.push(("Cup".to_string(), split, id.to_string()));
        }
        assert_eq!(summary, expected);
        assert_eq!(jobs[0].output, out.join("Ant/train/a.obj"));
        assert_eq!(jobs[6].output, out.join("Cup/test/5.obj"));

        let opts = ConvertOptions::default();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let rep = convert_tree(&root.join("in"), &out, &opts, None, &|_, _| {
            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            ControlFlow::Continue(())
        })
        .expect("tree");
        assert_eq!(rep.failures(), 0);
        assert_eq!(done.into_inner(), jobs.len());
        for j in &jobs {
            let m = quadmesh_core::read_mesh(&j.output).expect("written mesh is pure quad");
            m.check_invariants().expect("valid");
            assert_eq!(m.euler_characteristic(), 2);
        }
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn set_layouts_without_classes_and_their_labels() {
        let root = temp_dir("sets");
        // MeshCNN's layout: labels in seg/ and sseg/, split kept, no class folder.
        let set = root.join("coseg_x");
        write(&set.join("train/1.obj"), TETRAHEDRON);
        write(&set.join("train/2.obj"), TETRAHEDRON);
        write(&set.join("test/3.obj"), TETRAHEDRON);
        write(&set.join("seg/1.eseg"), "1\n");
        write(&set.join("seg/3.eseg.gz"), "1\n");
        write(&set.join("sseg/1.seseg.gz"), "1\n");
        write(&set.join("sseg/3.seseg"), "1\n");
        write(&set.join("classes.txt"), "1\n2\n\n");
        let out = root.join("out");
        let jobs = tree_jobs(&set, &out, None).expect("layout");
        let outputs: Vec<&Path> = jobs.iter().map(|j| j.output.as_path()).collect();
        assert_eq!(
            outputs,
            [
                out.join("train/1.obj"),
                out.join("train/2.obj"),
                out.join("test/3.obj")
            ]
        );
        assert!(jobs.iter().all(|j| j.class.is_none()));
        let meshcnn = |eseg: &str, soft: &str| {
            JobLabels::From(LabelSource::Meshcnn {
                eseg: set.join(eseg),
                soft: Some(set.join(soft)),
                range: LabelRange::meshcnn(2),
                width: Some(2),
            })
        };
        assert_eq!(jobs[0].labels, meshcnn("seg/1.eseg", "sseg/1.seseg.gz"));
        assert_eq!(
            jobs[1].labels,
            JobLabels::Missing(vec![set.join("seg/2.eseg")])
        );
        assert_eq!(jobs[2].labels, meshcnn("seg/3.eseg.gz", "sseg/3.seseg"));
        // --num-labels wins over classes.txt.
        let jobs = tree_jobs(&set, &out, Some(5)).expect("layout");
        assert!(matches!(
            &jobs[0].labels,
            JobLabels::From(LabelSource::Meshcnn { range, width: Some(5), .. })
                if *range == LabelRange::meshcnn(5)
        ));
        // Without seg/: a set without classes, labels beside the meshes (.fseg first).
        std::fs::remove_dir_all(set.join("seg")).expect("rm");
        write(&set.join("train/1.fseg"), "0\n");
        write(&set.join("train/1.eseg"), "1\n");
        let jobs = tree_jobs(&set, &out, None).expect("layout");
        assert_eq!(
            jobs[0].labels,
            JobLabels::From(LabelSource::Faces(set.join("train/1.fseg")))
        );
        // One mesh labelled: every other one needs labels too.
        assert_eq!(
            jobs[1].labels,
            JobLabels::Missing(vec![set.join("train/2.fseg"), set.join("train/2.eseg")])
        );
        // Unlabelled: plain jobs.
        std::fs::remove_file(set.join("train/1.fseg")).expect("rm");
        std::fs::remove_file(set.join("train/1.eseg")).expect("rm");
        let jobs = tree_jobs(&set, &out, None).expect("layout");
        assert!(jobs.iter().all(|j| j.labels == JobLabels::None));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn conversion_errors_name_the_file() {
        let root = temp_dir("errors");
        let missing = root.join("missing.off");
        let err = convert_file(&missing, None, &ConvertOptions::default()).expect_err("missing");
        assert_eq!(err.path, missing);
        assert!(matches!(err.kind, FileErrorKind::Read(_)));
        assert!(err.to_string().contains("missing.off"), "{err}");
        // Three triangles on one edge: not manifold.
        let bad = root.join("bad.obj");
        std::fs::write(
            &bad,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
        )
        .expect("write");
        let err = convert_file(&bad, None, &ConvertOptions::default()).expect_err("non-manifold");
        assert!(
            matches!(&err.kind, FileErrorKind::Read(e) if e.topology().is_some()),
            "{err}"
        );
        let err = tree_jobs(&root, &root.join("out"), None).expect_err("no meshes");
        assert!(matches!(err.kind, FileErrorKind::NoMeshes));
        let _ = std::fs::remove_dir_all(&root);
    }
}
