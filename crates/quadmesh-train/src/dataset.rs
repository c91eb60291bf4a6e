//! Dataset discovery and segmentation labels.
//!
//! # Layout
//! ```text
//! <root>/<class>/train/*.obj | *.off | *.obj.gz | *.off.gz
//! <root>/<class>/test/...
//! ```
//! Classes are the sorted names of the folders of `<root>` (folders starting with `.` are
//! ignored); files are sorted by name. Every class needs both splits, each with at least one
//! mesh; every mesh must be a valid pure-quad mesh. A folder with a mesh file name
//! (`x.obj/`) is listed too, so that it fails with `is a directory` instead of vanishing.
//!
//! ## Without classes
//! ```text
//! <root>/train/*.obj (with labels beside)
//! <root>/test/...
//! ```
//! A root that holds **both** `train/` and `test/` folders directly is one data set without
//! classes ([`Dataset::classless`]): its meshes are those two folders' mesh files, other
//! folders beside them (MeshCNN's `seg/`, `sseg/`) are ignored, and [`Dataset::classes`]
//! holds one name, the root folder's. This is the layout `quadmesh convert` writes for a
//! segmentation set (COSEG). It serves segmentation only: [`Dataset::load`] for
//! classification, and evaluating a classifier on it, fail with one line
//! ([`TrainError::ClasslessClassification`]). A root with only one of the two folders is
//! read as a class layout (and `train` taken for a class).
//!
//! # Bad files
//! By default the first mesh that cannot be loaded stops a run with one error naming the
//! file and the problem. With `skip_bad` ([`crate::config::DataConfig::skip_bad`],
//! `--skip-bad`), [`Dataset::load`] reads every mesh (and, for segmentation, its labels)
//! before training, leaves out each one that fails, prints one line per skipped file on
//! stderr (`skipped bad mesh PATH: PROBLEM`) and records it in [`Dataset::skipped`].
//!
//! # Segmentation labels
//! Next to `name.obj` (or `name.off`, `.obj.gz`, `.off.gz`) lies either
//! - `name.fseg`: one label per **face**, in the order of the faces in the mesh file, or
//! - `name.eseg`: one label per **edge**, in the edge order of
//!   [`quadmesh_core::Mesh`] built from the file: edges numbered in order of first
//!   appearance when walking the faces in file order and each face's corners in order
//!   (corner `k` to `k + 1`).
//!
//! Labels are integers from 0 to [`MAX_LABEL`] separated by whitespace (one per line by
//! convention); `#` starts a comment. When both files exist `.fseg` wins, because face labels survive
//! edge rotation unambiguously. Per-face labels become per-edge labels by taking the label
//! of the edge's first face (see [`edge_labels_from_faces`]); per-edge labels become per-face
//! labels (for the face metrics of evaluation) by the majority of the face's edges, ties to
//! the smaller label (see [`face_labels_from_edges`]). The number of parts is one more than
//! the largest label over the dataset.

use std::path::{Path, PathBuf};

use quadmesh_core::{Mesh, MeshError, check_regular_file, read_mesh};
use rayon::prelude::*;

use crate::config::{DataConfig, Task};
use crate::error::{Split, TrainError};

/// One mesh file of the dataset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshEntry {
    /// The mesh file.
    pub path: PathBuf,
    /// Index of its class in [`Dataset::classes`].
    pub class: usize,
    /// Its split.
    pub split: Split,
}

/// The files of a dataset root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dataset {
    /// The root folder.
    pub root: PathBuf,
    /// Class names (sorted folder names).
    pub classes: Vec<String>,
    /// Training meshes, by class then file name.
    pub train: Vec<MeshEntry>,
    /// Test meshes, by class then file name.
    pub test: Vec<MeshEntry>,
    /// Mesh files left out because they could not be loaded (only with `skip_bad`).
    pub skipped: Vec<Skipped>,
    /// Whether the root holds `train/` and `test/` directly (a data set without classes;
    /// see the module docs): then `classes` is the root folder's name alone.
    pub classless: bool,
}

/// A mesh file left out of a dataset by `skip_bad`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The mesh file.
    pub path: PathBuf,
    /// The error that loading it gave, as printed (it names the file, and the line where
    /// there is one).
    pub problem: String,
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "skipped bad mesh {}: {}",
            self.path.display(),
            self.problem
        )
    }
}

/// Loads one mesh file as preprocessing will (and its labels for segmentation), keeping
/// only the error.
///
/// # Errors
/// The errors of [`quadmesh_core::read_mesh`] and [`read_labels`].
pub fn check_mesh_file(path: &Path, task: Task) -> Result<(), TrainError> {
    let mesh = read_mesh(path)?;
    if task == Task::Segmentation {
        read_labels(path, &mesh)?;
    }
    Ok(())
}

/// Whether a file name is a mesh this crate reads ([`quadmesh_core::MeshFormat::from_path`]).
#[must_use]
pub fn is_mesh_file(path: &Path) -> bool {
    quadmesh_core::MeshFormat::from_path(path).is_some()
}

/// The file name of `path` without its mesh extension (`a.obj.gz` -> `a`;
/// [`quadmesh_core::mesh_stem`]), or the whole file name when it has none.
#[must_use]
pub fn mesh_stem(path: &Path) -> String {
    quadmesh_core::mesh_stem(path).map_or_else(
        || {
            path.file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .to_owned()
        },
        str::to_owned,
    )
}

/// Whether `root` holds both `train/` and `test/` folders directly: a data set without
/// classes (module docs, "Without classes").
#[must_use]
pub fn is_classless(root: &Path) -> bool {
    root.join(Split::Train.dir()).is_dir() && root.join(Split::Test.dir()).is_dir()
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, TrainError> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(TrainError::read(dir))? {
        let entry = entry.map_err(TrainError::read(dir))?;
        out.push(entry.path());
    }
    out.sort();
    Ok(out)
}

impl Dataset {
    /// Scans `root` (see the module docs for the layout). `max_per_class` > 0 keeps only the
    /// first that many files of each class and split.
    ///
    /// # Errors
    /// [`TrainError::NoClasses`], [`TrainError::MissingSplit`], [`TrainError::EmptyClass`],
    /// [`TrainError::Read`].
    pub fn scan(root: &Path, max_per_class: usize) -> Result<Self, TrainError> {
        Self::scan_checked(root, max_per_class, None, true)
    }

    /// The dataset an evaluation reads: [`Dataset::scan`], except that a class needs only
    /// its `test` folder (a `train` folder that is missing or empty leaves `train` empty), so
    /// a data set of test meshes alone (another mesher's tessellation of the test shapes,
    /// say) can be scored.
    ///
    /// # Errors
    /// As [`Dataset::scan`], for the `test` folders.
    pub fn scan_test(root: &Path) -> Result<Self, TrainError> {
        Self::scan_checked(root, 0, None, false)
    }

    /// The dataset of a training run: [`Dataset::scan`] of `data.root`, and with
    /// `data.skip_bad` every mesh read first (in parallel) and the bad ones left out, each
    /// reported on stderr as one line, followed by a count. `max_per_class` applies to the
    /// good meshes.
    ///
    /// # Errors
    /// The errors of [`Dataset::scan`]; with `skip_bad`, [`TrainError::NoGoodMeshes`] when
    /// every mesh of a class's split is bad.
    pub fn load(data: &DataConfig, task: Task) -> Result<Self, TrainError> {
        if task == Task::Classification && is_classless(&data.root) {
            return Err(TrainError::ClasslessClassification {
                root: data.root.clone(),
            });
        }
        let ds = Self::scan_checked(
            &data.root,
            data.max_per_class,
            data.skip_bad.then_some(task),
            true,
        )?;
        if !ds.skipped.is_empty() {
            for s in &ds.skipped {
                crate::say!("{s}");
            }
            crate::say!(
                "skipped {} bad mesh file{} (data.skip_bad); training on {} train and {} test meshes",
                ds.skipped.len(),
                if ds.skipped.len() == 1 { "" } else { "s" },
                ds.train.len(),
                ds.test.len()
            );
        }
        Ok(ds)
    }

    /// [`Dataset::scan`]; with `check = Some(task)` every mesh is loaded first and the ones
    /// that fail are left out and listed in [`Dataset::skipped`]; without `need_train` a
    /// class's `train` folder may be missing or empty.
    fn scan_checked(
        root: &Path,
        max_per_class: usize,
        check: Option<Task>,
        need_train: bool,
    ) -> Result<Self, TrainError> {
        let mut skipped = Vec::new();
        let mut classes = Vec::new();
        let mut train = Vec::new();
        let mut test = Vec::new();
        let classless = is_classless(root);
        let class_dirs: Vec<PathBuf> = if classless {
            vec![root.to_owned()]
        } else {
            sorted_entries(root)?
        };
        for dir in class_dirs {
            let hidden = !classless
                && dir
                    .file_name()
                    .and_then(|n| n.to_str())
                    .is_none_or(|n| n.starts_with('.'));
            if hidden || !dir.is_dir() {
                continue;
            }
            let class = dir
                .file_name()
                .and_then(|n| n.to_str())
                .filter(|n| !n.is_empty())
                .unwrap_or("all")
                .to_owned();
            let index = classes.len();
            for split in [Split::Train, Split::Test] {
                let sdir = dir.join(split.dir());
                let optional = split == Split::Train && !need_train;
                if optional && !sdir.is_dir() {
                    continue;
                }
                if !sdir.is_dir() {
                    return Err(TrainError::MissingSplit {
                        path: dir.clone(),
                        class,
                        split,
                    });
                }
                let mut files: Vec<PathBuf> = sorted_entries(&sdir)?
                    .into_iter()
                    .filter(|p| is_mesh_file(p))
                    .collect();
                if files.is_empty() && optional {
                    continue;
                }
                if files.is_empty() {
                    return Err(TrainError::EmptyClass {
                        path: sdir,
                        class,
                        split,
                    });
                }
                // A folder, FIFO or device named like a mesh is refused before its bytes are
                // read for the cache key (a FIFO would block, a device never end); with a
                // check, core's reader refuses it the same way and `--skip-bad` skips it.
                if check.is_none() {
                    for p in &files {
                        if let Err(
                            e @ (MeshError::IsDirectory { .. } | MeshError::NotAFile { .. }),
                        ) = check_regular_file(p)
                        {
                            return Err(e.into());
                        }
                    }
                }
                if let Some(task) = check {
                    let results: Vec<Result<(), TrainError>> =
                        files.par_iter().map(|p| check_mesh_file(p, task)).collect();
                    let before = skipped.len();
                    let mut good = Vec::with_capacity(files.len());
                    for (path, r) in files.into_iter().zip(results) {
                        match r {
                            Ok(()) => good.push(path),
                            Err(e) => skipped.push(Skipped {
                                path,
                                problem: e.to_string(),
                            }),
                        }
                    }
                    if good.is_empty() {
                        return Err(TrainError::NoGoodMeshes {
                            path: sdir,
                            class,
                            split,
                            skipped: skipped.len() - before,
                        });
                    }
                    files = good;
                }
                if max_per_class > 0 {
                    files.truncate(max_per_class);
                }
                let list = if split == Split::Train {
                    &mut train
                } else {
                    &mut test
                };
                list.extend(files.into_iter().map(|path| MeshEntry {
                    path,
                    class: index,
                    split,
                }));
            }
            classes.push(class);
        }
        if classes.is_empty() {
            return Err(TrainError::NoClasses {
                root: root.to_owned(),
            });
        }
        Ok(Self {
            root: root.to_owned(),
            classes,
            train,
            test,
            skipped,
            classless,
        })
    }

    /// The entries of one split.
    #[must_use]
    pub fn split(&self, split: Split) -> &[MeshEntry] {
        match split {
            Split::Train => &self.train,
            Split::Test => &self.test,
        }
    }
}

/// Segmentation labels of one mesh, as stored on disk.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SegLabels {
    /// One label per face (`.fseg`).
    Faces(Vec<u32>),
    /// One label per edge (`.eseg`).
    Edges(Vec<u32>),
}

impl SegLabels {
    /// The largest label.
    #[must_use]
    pub fn max_label(&self) -> u32 {
        match self {
            SegLabels::Faces(v) | SegLabels::Edges(v) => v.iter().copied().max().unwrap_or(0),
        }
    }
}

/// The label files looked for next to `mesh`: `(eseg, fseg)`.
#[must_use]
pub fn label_paths(mesh: &Path) -> (PathBuf, PathBuf) {
    let stem = mesh_stem(mesh);
    let dir = mesh.parent().unwrap_or(Path::new(""));
    (
        dir.join(format!("{stem}.eseg")),
        dir.join(format!("{stem}.fseg")),
    )
}

/// The largest segmentation label: a dataset has at most 1,024 parts. (The network has one
/// output per part and the confusion matrix parts x parts entries, so a stray huge label
/// would otherwise ask for gigabytes.)
pub const MAX_LABEL: u32 = 1023;

/// Parses a label file's text: integers from 0 to [`MAX_LABEL`] separated by whitespace,
/// `#` comments.
///
/// # Errors
/// [`TrainError::BadLabel`] and [`TrainError::LabelTooLarge`] naming the file and line.
pub fn parse_labels(text: &str, path: &Path) -> Result<Vec<u32>, TrainError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default();
        for token in line.split_whitespace() {
            // Accept `3` and `3.0` (some exporters write floats), nothing else.
            let value = token
                .parse::<u32>()
                .ok()
                .or_else(|| {
                    token
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.fract() == 0.0 && *v >= 0.0 && *v <= f64::from(u32::MAX))
                        .map(|v| v as u32)
                })
                .ok_or_else(|| TrainError::BadLabel {
                    path: path.to_owned(),
                    line: i + 1,
                    token: token.chars().take(40).collect(),
                })?;
            if value > MAX_LABEL {
                return Err(TrainError::LabelTooLarge {
                    path: path.to_owned(),
                    line: i + 1,
                    label: value,
                    max: MAX_LABEL,
                });
            }
            out.push(value);
        }
    }
    Ok(out)
}

/// Reads the labels of `mesh_path` (`.fseg` preferred over `.eseg`) and checks their count
/// against `mesh`.
///
/// # Errors
/// [`TrainError::MissingLabels`], [`TrainError::BadLabel`], [`TrainError::LabelCount`],
/// [`TrainError::Read`].
pub fn read_labels(mesh_path: &Path, mesh: &Mesh) -> Result<SegLabels, TrainError> {
    let (eseg, fseg) = label_paths(mesh_path);
    let (path, faces) = if fseg.is_file() {
        (fseg, true)
    } else if eseg.is_file() {
        (eseg, false)
    } else {
        return Err(TrainError::MissingLabels {
            mesh: mesh_path.to_owned(),
            eseg,
            fseg,
        });
    };
    let text = std::fs::read_to_string(&path).map_err(TrainError::read(&path))?;
    let labels = parse_labels(&text, &path)?;
    let (what, expected) = if faces {
        ("faces", mesh.num_faces())
    } else {
        ("edges", mesh.num_edges())
    };
    if labels.len() != expected {
        return Err(TrainError::LabelCount {
            path,
            what,
            expected,
            found: labels.len(),
        });
    }
    Ok(if faces {
        SegLabels::Faces(labels)
    } else {
        SegLabels::Edges(labels)
    })
}

/// Per-edge labels from per-face labels: each edge takes the label of its first face (the
/// face of [`Mesh::edge_face_halfedge`]). The mesh must be compact (faces `0..F`).
#[must_use]
pub fn edge_labels_from_faces(mesh: &Mesh, face_labels: &[u32]) -> Vec<u32> {
    mesh.edges()
        .map(|e| {
            mesh.face_of(mesh.edge_face_halfedge(e))
                .and_then(|f| face_labels.get(f.index()).copied())
                .unwrap_or(0)
        })
        .collect()
}

/// Per-face labels from per-edge labels: each face takes the label that most of its edges
/// carry, the smaller label on a tie (a quad whose edges are labelled 2, 2, 1, 1 gets 1).
/// The mesh must be compact (edges `0..E`, the order of `edge_labels`); a missing edge label
/// counts as 0.
#[must_use]
pub fn face_labels_from_edges(mesh: &Mesh, edge_labels: &[u32]) -> Vec<u32> {
    let mut votes: Vec<(u32, usize)> = Vec::with_capacity(4);
    mesh.faces()
        .map(|f| {
            votes.clear();
            for h in mesh.face_halfedges(f) {
                let l = edge_labels.get(h.edge().index()).copied().unwrap_or(0);
                match votes.iter_mut().find(|(label, _)| *label == l) {
                    Some((_, n)) => *n += 1,
                    None => votes.push((l, 1)),
                }
            }
            votes
                .iter()
                .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
                .map_or(0, |&(l, _)| l)
        })
        .collect()
}

/// Per-face labels of `mesh` (as for [`edge_labels`]): `.fseg` labels as they are, `.eseg`
/// labels by [`face_labels_from_edges`] of the mesh's per-edge labels `edge`.
#[must_use]
pub fn face_labels(mesh: &Mesh, labels: &SegLabels, edge: &[u32]) -> Vec<u32> {
    match labels {
        SegLabels::Faces(f) => f.clone(),
        SegLabels::Edges(_) => face_labels_from_edges(mesh, edge),
    }
}

/// Per-edge labels of `mesh` (which may be an augmented variant of the labelled mesh with
/// the same face and edge ids).
#[must_use]
pub fn edge_labels(mesh: &Mesh, labels: &SegLabels) -> Vec<u32> {
    match labels {
        SegLabels::Faces(f) => edge_labels_from_faces(mesh, f),
        SegLabels::Edges(e) => e.clone(),
    }
}
