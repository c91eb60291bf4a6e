//! The file side of `quadmesh convert`: one mesh file, or every mesh of a data set folder,
//! read, converted with [`quadmesh_ops::quadrangulate::convert`] and written. Walking the
//! input folder, probing the output folder and writing the results is application I/O, so
//! it lives here and not in the operator crate.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use quadmesh_core::{LoadReport, MeshError, write_mesh};
use quadmesh_ops::quadrangulate::{
    ConvertError, ConvertOptions, ConvertReport, convert, read_polygon_mesh,
};
use quadmesh_train::Split;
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
    #[error("no `<class>/<id>.off.gz` or `<class>/{{train,test}}/*.obj` meshes found")]
    NoMeshes,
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
    let start = Instant::now();
    // Refuse an output that cannot be written before doing the work.
    if let Some(out) = output {
        check_output(out)?;
    }
    if let Some(kind) = crate::walk::not_regular(input) {
        return Err(FileError::new(input, FileErrorKind::NotRegular(kind)));
    }
    let (mesh, load) =
        read_polygon_mesh(input).map_err(|e| FileError::new(input, FileErrorKind::Read(e)))?;
    let (quad, report) =
        convert(&mesh, opts).map_err(|e| FileError::new(input, FileErrorKind::Convert(e)))?;
    if let Some(out) = output {
        write_mesh(&quad, out).map_err(|e| FileError::new(input, FileErrorKind::Write(e)))?;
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

/// The jobs of a folder conversion. Two input layouts are recognised, per
/// class folder (classes are the sorted sub-folder names of `in_root`):
/// - `<class>/{train,test}/<id>.<ext>`: the split is kept;
/// - `<class>/<id>.<ext>` (the psb-tri layout): ids sorted (numerically
///   when numeric), the 5th, 10th, 15th, ... id of each class is test, the
///   others train.
///
/// `<ext>` is `obj`, `off`, `obj.gz` or `off.gz`. Each job writes
/// `<out_root>/<class>/<split>/<id>.obj`. Inputs that would be written to one output
/// (`a.obj` and `a.off.gz`) are refused: [`FileErrorKind::Collision`] names the first such
/// output in job order and its inputs.
pub fn tree_jobs(in_root: &Path, out_root: &Path) -> Result<Vec<ConvertJob>, FileError> {
    if !in_root.is_dir() {
        return Err(FileError::new(in_root, FileErrorKind::NotAFolder));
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
                .join(split.dir())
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
        return Err(FileError::new(in_root, FileErrorKind::NoMeshes));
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
/// layouts) in parallel with rayon, writing `<out_root>/<class>/<split>/<id>.obj`.
/// `on_done` is called (from worker threads) as each file finishes; when it breaks, jobs
/// not started yet are not run. Per-file failures are collected in the report, not
/// returned early. The output root is created and probed with a small write first: if that
/// fails, nothing is converted and that one error is returned.
pub fn convert_tree(
    in_root: &Path,
    out_root: &Path,
    opts: &ConvertOptions,
    on_done: &OnDone<'_>,
) -> Result<TreeReport, FileError> {
    let start = Instant::now();
    let jobs = tree_jobs(in_root, out_root)?;
    probe_output_root(out_root)?;
    let stop = AtomicBool::new(false);
    let results: Vec<Result<FileReport, FileError>> = jobs
        .par_iter()
        .filter_map(|job| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = convert_file(&job.input, Some(&job.output), opts);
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
        let jobs = tree_jobs(&root.join("in"), &out).expect("layout");
        let summary: Vec<(String, Split, String)> = jobs
            .iter()
            .map(|j| (j.class.clone(), j.split, j.id.clone()))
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
        let rep = convert_tree(&root.join("in"), &out, &opts, &|_, _| {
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
        let err = tree_jobs(&root, &root.join("out")).expect_err("no meshes");
        assert!(matches!(err.kind, FileErrorKind::NoMeshes));
        let _ = std::fs::remove_dir_all(&root);
    }
}
