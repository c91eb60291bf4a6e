//! The run folder: every path in it and every write to it.
//!
//! ```text
//! <out>/config.toml          the resolved configuration (every key)
//! <out>/metrics.jsonl        one EpochMetrics object per line (segmentation: with the
//!                            test face accuracy, area-weighted too, and per-label IoU)
//! <out>/metrics.csv          the same as CSV (segmentation: one column per label's IoU)
//! <out>/checkpoints/epoch-NNNNN/{model.bpk, optim.bpk, state.json[, average.bpk]}
//! <out>/checkpoints/latest   name of the newest complete checkpoint
//! <out>/best/{model.bpk, model.json}   weights of the best test accuracy
//! <out>/last/{model.bpk, model.json}   weights after the last epoch
//! <out>/plots/loss.png       training loss per epoch (paper figure 21)
//! <out>/plots/accuracy.png   train (blue) and test (orange) accuracy (paper figure 22)
//! <out>/confusion.csv, confusion.txt   on the test split after the last epoch (table 3;
//!                            edges for segmentation)
//! <out>/confusion-faces.csv, confusion-faces.txt   segmentation: faces of the test split,
//!                            with face accuracy (area-weighted too) and per-label IoU
//! <out>/plots/segmentation.png   segmentation: a few test meshes coloured by predicted
//!                            (left) and true (right) label ([`crate::render`])
//! <out>/confusion-tta.txt    with `run.final_tta` test-time re-tessellations
//! <out>/pooled/<class>-<mesh>-{input,pooled}.obj   last-pooling-layer meshes (figure 23)
//! <out>/summary.json         the final epoch's figures ([`crate::RunSummary::to_file`])
//! <out>/.lock                an advisory lock held by the training that writes the folder
//! ```
//! Every file is written to a temporary name and renamed; a checkpoint folder is renamed
//! into place only when complete, and `latest` is updated after it, so a run killed at any
//! moment resumes from the last complete checkpoint.
//!
//! A training holds an exclusive advisory lock on `.lock` ([`std::fs::File::try_lock`]) from
//! before it looks at the folder until it ends, so a second training into the same folder
//! (new or `--resume`) is refused with [`TrainError::RunLocked`] instead of mixing its files
//! with the first's. The operating system drops the lock when the process ends, however it
//! ends: the lock file a killed run leaves behind blocks nothing.
//!
//! Resuming ([`RunDir::resume`]) takes the checkpoint `latest` names and, after it, every
//! other kept checkpoint, newest first: when `latest` is missing, empty or names no
//! checkpoint, or its checkpoint cannot be read, training says so on standard error and
//! resumes from the next one. A run killed before its first checkpoint starts afresh.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use quadmesh_core::{Mesh, write_mesh};
use serde::{Deserialize, Serialize};

use crate::config::TrainConfig;
use crate::dataset::mesh_stem;
use crate::error::TrainError;
use crate::metrics::{Confusion, EpochMetrics, FaceMetrics, FaceSummary};
use crate::model::{Model, Net};
use crate::plot::{COLORS, Series, line_plot};
use crate::prep::{NormStats, Prepared, write_atomic};
use crate::render::{SheetRow, segmentation_sheet};

/// Checkpoint state besides the weights (`state.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct TrainState {
    pub epoch: usize,
    pub history: Vec<EpochMetrics>,
    pub best: Option<(usize, f64)>,
    pub stats: NormStats,
    pub classes: Vec<String>,
    /// Epochs in the weight average (`optim.average_last`); its mean is `average.bpk`.
    #[serde(default)]
    pub averaged: usize,
}

/// What a checkpoint holds: the raw weights, the weight average (if one is running), the
/// optimiser state and the rest of the training state.
pub(crate) struct Checkpoint<'a> {
    pub net: &'a Net,
    pub average: Option<&'a Net>,
    pub optim: &'a ModuleOptimizer,
    pub state: &'a TrainState,
}

/// `summary.json` of a run folder: the final epoch's figures, per class as well.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryFile {
    /// How the figures were produced (a command line), when known.
    #[serde(default)]
    pub command: Option<String>,
    /// The commit of the code that produced them, when known.
    #[serde(default)]
    pub commit: Option<String>,
    /// Where the figures come from when they were not written by the run itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// The run's seed.
    pub seed: u64,
    /// The final epoch.
    pub epoch: usize,
    /// Class names.
    pub classes: Vec<String>,
    /// Training accuracy of the final epoch, 0..=1.
    pub train_acc: f64,
    /// Training loss of the final epoch.
    #[serde(default)]
    pub train_loss: Option<f64>,
    /// Test accuracy of the final model, one pass per test mesh, 0..=1.
    pub test_acc: f64,
    /// Test loss of the final model.
    #[serde(default)]
    pub test_loss: Option<f64>,
    /// Per class: the final model's test accuracy on that class, 0..=1.
    #[serde(default)]
    pub class_test_acc: Vec<f64>,
    /// With `run.final_tta = K`: `(K, test accuracy with K re-tessellations per test mesh)`.
    #[serde(default)]
    pub tta: Option<(usize, f64)>,
    /// Best one-pass test accuracy and its epoch (for reference only).
    #[serde(default)]
    pub best: Option<(usize, f64)>,
    /// Trainable parameters.
    #[serde(default)]
    pub parameters: usize,
    /// Segmentation: the final model's face figures on the test split.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faces: Option<FaceSummary>,
}

/// A run folder (see the module docs).
#[derive(Debug)]
pub struct RunDir {
    root: PathBuf,
    /// The open `.lock`, locked, for a folder being written ([`RunDir::create`],
    /// [`RunDir::resume`]); the lock goes with it.
    lock: Option<std::fs::File>,
}

/// The two model folders of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelSlot {
    /// `best/`: the weights of the best test accuracy so far.
    Best,
    /// `last/`: the weights after the latest checkpointed epoch.
    Last,
}

impl ModelSlot {
    fn name(self) -> &'static str {
        match self {
            ModelSlot::Best => "best",
            ModelSlot::Last => "last",
        }
    }
}

impl RunDir {
    /// The run folder at `root` (nothing is read or written).
    #[must_use]
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self {
            root: root.into(),
            lock: None,
        }
    }

    /// The folder at `root`, created if need be, with its `.lock` held.
    ///
    /// # Errors
    /// [`TrainError::RunLocked`]; [`TrainError::Write`].
    fn locked(root: &Path) -> Result<Self, TrainError> {
        mkdir(root)?;
        let path = root.join(".lock");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(TrainError::write(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(TrainError::RunLocked {
                    path: root.to_owned(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(TrainError::write(&path)(e)),
        }
        Ok(Self {
            root: root.to_owned(),
            lock: Some(file),
        })
    }

    /// Starts a new run in `config.run.out`: takes the folder's lock, refuses a folder that
    /// already holds a run, creates the folder and writes `config.toml`. The lock is held
    /// until the returned value is dropped.
    ///
    /// # Errors
    /// [`TrainError::RunLocked`], [`TrainError::RunExists`]; [`TrainError::Write`].
    pub fn create(config: &TrainConfig) -> Result<Self, TrainError> {
        let run = Self::locked(&config.run.out)?;
        if run.config_path().exists() || run.latest_path().exists() {
            return Err(TrainError::RunExists { path: run.root });
        }
        mkdir(&run.checkpoints())?;
        write_text(&run.config_path(), &config.to_toml())?;
        Ok(run)
    }

    /// Opens the run in `config.run.out` to continue it with `config`: takes the folder's
    /// lock; its saved `config.toml` must agree with `config`
    /// ([`TrainConfig::resume_conflict`]). Returns the folder and its kept checkpoints in
    /// the order to try them: the one `latest` names, then the others, newest first (see
    /// the module docs). No checkpoint at all (a run killed before its first) is an empty
    /// list: the run starts afresh. What does not match the expected layout is said on
    /// standard error.
    ///
    /// # Errors
    /// [`TrainError::RunLocked`], [`TrainError::Read`] (no `config.toml`),
    /// [`TrainError::ConfigMismatch`]; [`TrainError::Write`].
    pub fn resume(config: &TrainConfig) -> Result<(Self, Vec<PathBuf>), TrainError> {
        let root = &config.run.out;
        if !root.join("config.toml").is_file() {
            // Read the missing file for its error, before anything is created.
            TrainConfig::load(&root.join("config.toml"))?;
        }
        let run = Self::locked(root)?;
        let saved = TrainConfig::load(&run.config_path())?;
        if let Some(key) = config.resume_conflict(&saved) {
            return Err(TrainError::ConfigMismatch {
                path: run.root.clone(),
                key,
            });
        }
        mkdir(&run.checkpoints())?;
        let mut order = run.checkpoint_dirs()?;
        order.reverse();
        let latest = std::fs::read_to_string(run.latest_path()).ok();
        let named = latest.as_deref().map(str::trim).and_then(|name| {
            order
                .iter()
                .position(|p| p.file_name() == Some(name.as_ref()))
        });
        match (named, &latest, order.first()) {
            (Some(i), _, _) => {
                let first = order.remove(i);
                order.insert(0, first);
            }
            (None, _, None) => crate::say!(
                "{}: no checkpoint yet (the run ended before its first); starting it afresh",
                run.root.display()
            ),
            (None, latest, Some(newest)) => crate::say!(
                "{}: {}; resuming from the newest kept checkpoint, {}",
                run.latest_path().display(),
                match latest.as_deref().map(str::trim) {
                    None => "missing".to_owned(),
                    Some("") => "empty".to_owned(),
                    Some(name) => format!("names {}, which is not a kept checkpoint", quoted(name)),
                },
                dir_name(newest)
            ),
        }
        Ok((run, order))
    }

    /// Whether this value holds the folder's lock.
    #[must_use]
    pub fn is_locked(&self) -> bool {
        self.lock.is_some()
    }

    /// The folder.
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `config.toml`.
    #[must_use]
    pub fn config_path(&self) -> PathBuf {
        self.root.join("config.toml")
    }

    /// `checkpoints/`.
    #[must_use]
    pub fn checkpoints(&self) -> PathBuf {
        self.root.join("checkpoints")
    }

    /// `checkpoints/latest`.
    #[must_use]
    pub fn latest_path(&self) -> PathBuf {
        self.checkpoints().join("latest")
    }

    /// `best/` or `last/`.
    #[must_use]
    pub fn model_dir(&self, slot: ModelSlot) -> PathBuf {
        self.root.join(slot.name())
    }

    /// Saves `model` as `best/` or `last/` (`model.bpk` + `model.json`), atomically.
    ///
    /// # Errors
    /// [`TrainError::Write`], [`TrainError::Record`], [`TrainError::Json`].
    pub fn save_model(&self, slot: ModelSlot, model: &Model) -> Result<(), TrainError> {
        let dst = self.model_dir(slot);
        let tmp = dst.with_extension("tmp");
        let _ = std::fs::remove_dir_all(&tmp);
        mkdir(&tmp)?;
        let bpk = tmp.join("model.bpk");
        model
            .net
            .valid()
            .save_file(&bpk)
            .map_err(record_err(&bpk))?;
        write_json(&tmp.join("model.json"), &model.meta)?;
        replace_dir(&tmp, &dst)
    }

    /// Writes checkpoint `epoch-NNNNN` (complete before it is renamed into place), points
    /// `latest` at it and keeps the newest `keep` checkpoints.
    ///
    /// # Errors
    /// [`TrainError::Write`], [`TrainError::Record`], [`TrainError::Json`],
    /// [`TrainError::Read`].
    pub(crate) fn save_checkpoint(
        &self,
        checkpoint: &Checkpoint<'_>,
        keep: usize,
    ) -> Result<(), TrainError> {
        let dir = self.checkpoints();
        let name = format!("epoch-{:05}", checkpoint.state.epoch);
        let tmp = dir.join(format!(".{name}.tmp"));
        let _ = std::fs::remove_dir_all(&tmp);
        mkdir(&tmp)?;
        let bpk = tmp.join("model.bpk");
        checkpoint
            .net
            .valid()
            .save_file(&bpk)
            .map_err(record_err(&bpk))?;
        let opk = tmp.join("optim.bpk");
        checkpoint.optim.save(&opk).map_err(record_err(&opk))?;
        if let Some(mean) = checkpoint.average {
            let apk = tmp.join("average.bpk");
            mean.clone().save_file(&apk).map_err(record_err(&apk))?;
        }
        write_json(&tmp.join("state.json"), checkpoint.state)?;
        replace_dir(&tmp, &dir.join(&name))?;
        write_text(&self.latest_path(), &name)?;
        let all = self.checkpoint_dirs()?;
        if all.len() > keep {
            for p in &all[..all.len() - keep] {
                let _ = std::fs::remove_dir_all(p);
            }
        }
        Ok(())
    }

    /// The checkpoint folders, oldest first.
    fn checkpoint_dirs(&self) -> Result<Vec<PathBuf>, TrainError> {
        let dir = self.checkpoints();
        let mut all: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(TrainError::read(&dir))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.is_dir()
                    && p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("epoch-"))
            })
            .collect();
        all.sort();
        Ok(all)
    }

    /// Restores the raw weights, the optimiser and the state of checkpoint `dir` into the
    /// freshly initialised `net` and `optim`.
    ///
    /// # Errors
    /// [`TrainError::Record`], [`TrainError::Read`], [`TrainError::Json`].
    pub(crate) fn load_checkpoint(
        dir: &Path,
        net: Net,
        optim: ModuleOptimizer,
    ) -> Result<(Net, ModuleOptimizer, TrainState), TrainError> {
        let bpk = dir.join("model.bpk");
        let net = net.try_load_file(&bpk).map_err(record_err(&bpk))?;
        let opk = dir.join("optim.bpk");
        let optim = optim.load(&opk).map_err(record_err(&opk))?;
        let state: TrainState = read_json(&dir.join("state.json"))?;
        Ok((net, optim, state))
    }

    /// The weight average of checkpoint `dir`, loaded into `template`.
    ///
    /// # Errors
    /// [`TrainError::Record`].
    pub(crate) fn load_average(dir: &Path, template: Net) -> Result<Net, TrainError> {
        let apk = dir.join("average.bpk");
        template.try_load_file(&apk).map_err(record_err(&apk))
    }

    /// Writes `metrics.jsonl`, `metrics.csv` and the two plots of `history`; `parts` is the
    /// number of labels of a segmentation run (the face columns of
    /// [`EpochMetrics::csv_header`]), `None` for classification.
    ///
    /// # Errors
    /// [`TrainError::Write`].
    pub fn write_metrics(
        &self,
        history: &[EpochMetrics],
        parts: Option<usize>,
    ) -> Result<(), TrainError> {
        let mut jsonl = String::new();
        let mut csv = format!("{}\n", EpochMetrics::csv_header(parts));
        for m in history {
            jsonl.push_str(&serde_json::to_string(m).unwrap_or_default());
            jsonl.push('\n');
            csv.push_str(&m.csv_row_parts(parts));
            csv.push('\n');
        }
        write_text(&self.root.join("metrics.jsonl"), &jsonl)?;
        write_text(&self.root.join("metrics.csv"), &csv)?;
        let plots = self.root.join("plots");
        mkdir(&plots)?;
        let series = |f: &dyn Fn(&EpochMetrics) -> Option<f64>| -> Vec<(f64, f64)> {
            history
                .iter()
                .filter_map(|m| f(m).map(|v| (m.epoch as f64, v)))
                .collect()
        };
        let loss = series(&|m| Some(m.train_loss));
        let train_acc = series(&|m| Some(m.train_acc));
        let test_acc = series(&|m| m.test_acc);
        let img = line_plot(
            &[Series {
                points: &loss,
                color: COLORS[0],
            }],
            640,
            400,
            None,
        );
        write_atomic(&plots.join("loss.png"), &img.to_png())?;
        let img = line_plot(
            &[
                Series {
                    points: &train_acc,
                    color: COLORS[0],
                },
                Series {
                    points: &test_acc,
                    color: COLORS[1],
                },
            ],
            640,
            400,
            Some((0.0, 1.0)),
        );
        write_atomic(&plots.join("accuracy.png"), &img.to_png())
    }

    /// Writes `confusion.csv` and `confusion.txt`.
    ///
    /// # Errors
    /// [`TrainError::Write`].
    pub fn write_confusion(&self, confusion: &Confusion) -> Result<(), TrainError> {
        write_text(&self.root.join("confusion.csv"), &confusion.to_csv())?;
        write_text(&self.root.join("confusion.txt"), &confusion.to_table())
    }

    /// Writes a segmentation run's `confusion-faces.csv` and `confusion-faces.txt` (the
    /// face confusion matrix, then in the text the face accuracy, area-weighted too, and the
    /// IoU) and `plots/segmentation.png`: the test meshes at indices `shown` of `test` (whose
    /// per-face labels `faces.meshes` holds, in the same order) by predicted and true label.
    ///
    /// # Errors
    /// [`TrainError::Write`].
    pub fn write_faces(
        &self,
        faces: &FaceMetrics,
        test: &[Prepared],
        shown: &[usize],
    ) -> Result<(), TrainError> {
        write_text(
            &self.root.join("confusion-faces.csv"),
            &faces.confusion.to_csv(),
        )?;
        write_text(&self.root.join("confusion-faces.txt"), &faces.to_text())?;
        let rows: Vec<SheetRow<'_>> = shown
            .iter()
            .filter_map(|&i| {
                let (p, m) = (test.get(i)?, faces.meshes.get(i)?);
                Some(SheetRow {
                    mesh: &p.variants[0].mesh,
                    predicted: &m.predicted,
                    truth: &m.truth,
                })
            })
            .collect();
        if rows.is_empty() {
            return Ok(());
        }
        let plots = self.root.join("plots");
        mkdir(&plots)?;
        write_atomic(
            &plots.join("segmentation.png"),
            &segmentation_sheet(&rows).to_png(),
        )
    }

    /// Writes `confusion-tta.txt`.
    ///
    /// # Errors
    /// [`TrainError::Write`].
    pub fn write_confusion_tta(&self, confusion: &Confusion) -> Result<(), TrainError> {
        write_text(&self.root.join("confusion-tta.txt"), &confusion.to_table())
    }

    /// Writes `summary.json`.
    ///
    /// # Errors
    /// [`TrainError::Write`], [`TrainError::Json`].
    pub fn write_summary(&self, summary: &SummaryFile) -> Result<(), TrainError> {
        write_json(&self.root.join("summary.json"), summary)
    }

    /// Writes `pooled/<class>-<mesh>-input.obj` and `-pooled.obj` for each `(index into
    /// test, last pooled mesh)`.
    ///
    /// # Errors
    /// [`TrainError::Write`], [`TrainError::Mesh`].
    pub fn export_pooled(
        &self,
        test: &[Prepared],
        classes: &[String],
        pooled: &[(usize, Mesh)],
    ) -> Result<(), TrainError> {
        if pooled.is_empty() {
            return Ok(());
        }
        let dir = self.root.join("pooled");
        mkdir(&dir)?;
        for (i, m) in pooled {
            let Some(p) = test.get(*i) else { continue };
            let class = classes.get(p.entry.class).map_or("?", String::as_str);
            let stem = format!("{class}-{}", mesh_stem(&p.entry.path));
            write_mesh(&p.variants[0].mesh, dir.join(format!("{stem}-input.obj")))?;
            write_mesh(m, dir.join(format!("{stem}-pooled.obj")))?;
        }
        Ok(())
    }
}

/// The model folder `dir` names: `dir` itself when it holds `model.bpk` and `model.json`,
/// else a run folder's `best/`, else its `last/`.
///
/// # Errors
/// [`TrainError::NotAModel`].
pub(crate) fn find_model_dir(dir: &Path) -> Result<PathBuf, TrainError> {
    [dir.to_owned(), dir.join("best"), dir.join("last")]
        .into_iter()
        .find(|d| d.join("model.bpk").is_file() && d.join("model.json").is_file())
        .ok_or_else(|| TrainError::NotAModel {
            path: dir.to_owned(),
        })
}

/// The last component of `path`, for messages.
pub(crate) fn dir_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// `name` in quotes, with control characters escaped, cut at 64 characters.
fn quoted(name: &str) -> String {
    let cut: String = name.chars().take(64).collect();
    format!("{cut:?}")
}

pub(crate) fn record_err(path: &Path) -> impl FnOnce(burn::store::RecordError) -> TrainError + '_ {
    move |source| TrainError::Record {
        path: path.to_owned(),
        source,
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), TrainError> {
    write_atomic(path, text.as_bytes())
}

fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), TrainError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| TrainError::Json {
        path: path.to_owned(),
        source,
    })?;
    write_text(path, &text)
}

pub(crate) fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, TrainError> {
    let text = std::fs::read_to_string(path).map_err(TrainError::read(path))?;
    serde_json::from_str(&text).map_err(|source| TrainError::Json {
        path: path.to_owned(),
        source,
    })
}

fn mkdir(path: &Path) -> Result<(), TrainError> {
    std::fs::create_dir_all(path).map_err(TrainError::write(path))
}

/// Replaces folder `dst` by the complete folder `tmp` (rename; the old one is removed).
fn replace_dir(tmp: &Path, dst: &Path) -> Result<(), TrainError> {
    let old = dst.with_extension("old");
    if dst.exists() {
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(dst, &old).map_err(TrainError::write(dst))?;
    }
    std::fs::rename(tmp, dst).map_err(TrainError::write(dst))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}
