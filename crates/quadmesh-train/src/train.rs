//! The training loop (the run folder is [`crate::run_dir`], the steps [`crate::step`],
//! evaluation [`crate::eval`]).
//!
//! Because all randomness is derived from `(seed, epoch)` and model, optimiser and metrics
//! history are restored from the checkpoint, a run killed at any moment and resumed
//! continues bit-identically.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use burn::module::Module;
use burn::nn::loss::{CrossEntropyLoss, CrossEntropyLossConfig};
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use quadmesh_core::Mesh;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::average::WeightAverage;
use crate::config::{Task, TrainConfig};
use crate::dataset::Dataset;
use crate::error::TrainError;
use crate::eval::{EvalReport, add_retessellations, evaluate, evaluate_mean};
use crate::metrics::{Confusion, EpochMetrics, FaceMetrics, FaceSummary};
use crate::mix;
use crate::model::{Model, ModelMeta, Net};
use crate::prep::{PrepSettings, Prepared, feature_stats, prepare_all, progress_bar};
use crate::run_dir::{Checkpoint, ModelSlot, RunDir, SummaryFile, TrainState, dir_name};
use crate::step::{Evaluator, Learner, TrainBatch, TrainStep};
use crate::transfer::{TriangleMetrics, TriangleTruth};

/// Burn's CPU backends seed a process-wide generator: model creation holds this lock.
static INIT_LOCK: Mutex<()> = Mutex::new(());

/// What a finished run reports.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// The run folder.
    pub out: PathBuf,
    /// Class names.
    pub classes: Vec<String>,
    /// Metrics of every epoch so far (including those of a resumed run's earlier part).
    pub history: Vec<EpochMetrics>,
    /// Best test score and its epoch: the test accuracy for classification; for
    /// segmentation the face accuracy on the original triangles when the test meshes carry
    /// them, else the quad face accuracy (the figure `best/` is chosen by).
    pub best: Option<(usize, f64)>,
    /// Confusion matrix of the final model on the test split (meshes, or edges for
    /// segmentation).
    pub confusion: Confusion,
    /// Segmentation: the final model's face metrics on the test split, with every test
    /// mesh's per-face prediction; `None` for classification.
    pub faces: Option<FaceMetrics>,
    /// Trainable parameters of the network.
    pub parameters: usize,
    /// Seconds spent preprocessing (near zero with a warm cache).
    pub prep_seconds: f64,
    /// Bad mesh files left out of the data (`data.skip_bad`; each reported on stderr).
    pub skipped: usize,
    /// `run.final_tta > 0`: the re-tessellations per test mesh and the final model's test
    /// accuracy with them.
    pub tta: Option<(usize, f64)>,
}

impl RunSummary {
    /// One line on the last epoch: `final epoch N: train accuracy X%, test accuracy Y%`
    /// (for segmentation then `, face accuracy F% (area-weighted A%), mean IoU I%`; and
    /// `, N bad mesh files skipped` when `data.skip_bad` left files out).
    #[must_use]
    pub fn final_line(&self) -> Option<String> {
        let last = self.history.last()?;
        let test = last
            .test_acc
            .map_or_else(|| "-".to_string(), |a| format!("{:.1}%", 100.0 * a));
        let skipped = match self.skipped {
            0 => String::new(),
            1 => ", 1 bad mesh file skipped".to_owned(),
            n => format!(", {n} bad mesh files skipped"),
        };
        let tta = self.tta.map_or_else(String::new, |(k, a)| {
            format!(" ({:.1}% with {k} test-time re-tessellations)", 100.0 * a)
        });
        let faces = self.faces.as_ref().map_or_else(String::new, |f| {
            format!(
                ", face accuracy {:.1}% (area-weighted {:.1}%), mean IoU {}",
                100.0 * f.accuracy(),
                100.0 * f.area_accuracy(),
                f.confusion
                    .mean_iou()
                    .map_or_else(|| "-".to_owned(), |v| format!("{:.1}%", 100.0 * v))
            )
        });
        Some(format!(
            "final epoch {}: train accuracy {:.1}%, test accuracy {test}{tta}{faces}{skipped}",
            last.epoch,
            100.0 * last.train_acc
        ))
    }

    /// The contents of `summary.json` (`seed` is the run's).
    #[must_use]
    pub fn to_file(&self, seed: u64) -> Option<SummaryFile> {
        let last = self.history.last()?;
        Some(SummaryFile {
            command: None,
            commit: None,
            source: None,
            seed,
            epoch: last.epoch,
            classes: self.classes.clone(),
            train_acc: last.train_acc,
            train_loss: Some(last.train_loss),
            test_acc: self.confusion.accuracy(),
            test_loss: last.test_loss,
            class_test_acc: (0..self.classes.len())
                .map(|i| self.confusion.rates()[i][i])
                .collect(),
            tta: self.tta,
            best: self.best,
            parameters: self.parameters,
            faces: self.faces.as_ref().map(|f| FaceSummary {
                tri_acc: last.test_tri_acc,
                tri_area_acc: last.test_tri_area_acc,
                soft_edge_acc: last.test_soft_edge_acc,
                ..f.summary()
            }),
        })
    }
}

/// The prepared data of a run.
struct RunData {
    dataset: Dataset,
    train: Vec<Prepared>,
    test: Vec<Prepared>,
    classes: Vec<String>,
    prep_seconds: f64,
    /// Segmentation: each test mesh's original triangles, when it was converted from a
    /// labelled triangle mesh (`<id>.source.json`), scored every evaluated epoch.
    triangles: Vec<Option<TriangleTruth>>,
}

/// What the loop carries from epoch to epoch (and a checkpoint restores).
struct Session {
    /// The model being trained (its net on the autodiff device).
    model: Model,
    optim: ModuleOptimizer,
    state: TrainState,
    average: WeightAverage,
}

/// Trains as `config` says and writes the run folder `config.run.out`; with `resume`,
/// continues the run there from its newest checkpoint (`config` must agree with the run's
/// `config.toml`, see [`TrainConfig::resume_conflict`]).
///
/// `device` is a plain (non-autodiff) device, e.g. [`crate::default_device`]; training runs
/// on its autodiff wrapper.
///
/// # Errors
/// Data errors ([`TrainError::EmptyClass`], [`TrainError::Mesh`], ...), run-folder errors
/// ([`TrainError::RunExists`], [`TrainError::RunLocked`], [`TrainError::ConfigMismatch`])
/// and I/O errors.
pub fn train(
    config: &TrainConfig,
    resume: bool,
    device: &Device,
) -> Result<RunSummary, TrainError> {
    let (run, checkpoints) = if resume {
        RunDir::resume(config)?
    } else {
        (RunDir::create(config)?, Vec::new())
    };
    let data = prepare(config)?;
    let ad = device.clone().autodiff();
    let mut s = start(config, &data, &checkpoints, &ad)?;
    let parameters = s.model.net.num_parameters();
    if config.run.verbose {
        crate::say!(
            "model: {parameters} parameters; starting at epoch {}",
            s.state.epoch + 1
        );
    }
    // The training loss may smooth the targets (`optim.label_smoothing`); every evaluation
    // reports the plain cross-entropy.
    let smoothing = config.optim.label_smoothing;
    let loss = CrossEntropyLossConfig::new()
        .with_smoothing((smoothing > 0.0).then_some(smoothing as f32))
        .init(&ad);
    let bs = config.optim.batch_size;
    let mut last: Option<(EvalReport, Vec<(usize, Mesh)>)> = None;
    let parts = (config.task == Task::Segmentation).then_some(data.classes.len());
    while s.state.epoch < config.epochs {
        let (next, mut m) = train_epoch(config, &data.train, s, &loss, &ad)?;
        s = next;
        s.state.epoch += 1;
        let last_epoch = s.state.epoch == config.epochs;
        // From the first epoch of the averaging window on, the model of an epoch (evaluated,
        // saved as best/last) is the running mean of the window's weights so far.
        // A resumed run whose epochs were raised may hold a mean begun before the new window:
        // outside the window the mean is dropped, so the window's mean starts afresh.
        if s.state.epoch + config.optim.average_last > config.epochs {
            s.average.add(&s.model.net.valid());
        } else {
            s.average = WeightAverage::new();
        }
        s.state.averaged = s.average.count();
        let mut model = Model {
            net: s.average.apply(s.model.net.valid()),
            meta: s.model.meta.clone(),
        };
        let mut improved = false;
        if s.state.epoch.is_multiple_of(config.run.eval_every) || last_epoch {
            let t = Instant::now();
            let keep = if last_epoch {
                export_indices(&data.test, config.run.export_pooled)
            } else {
                Vec::new()
            };
            let evaluator = Evaluator {
                model: &model,
                device,
            };
            let (report, pooled) = evaluate(&evaluator, &data.test, bs, &keep)?;
            m.eval_seconds = t.elapsed().as_secs_f64();
            let acc = report.confusion.accuracy();
            m.test_loss = Some(report.loss);
            m.test_acc = Some(acc);
            if let Some(faces) = &report.faces {
                m.set_faces(faces);
                if let Some(t) = score_triangles(faces, &data.triangles) {
                    m.set_triangles(&t);
                }
            }
            let score = m.test_tri_acc.or(m.test_face_acc).unwrap_or(acc);
            if s.state.best.is_none_or(|(_, b)| score > b) {
                s.state.best = Some((s.state.epoch, score));
                improved = true;
            }
            last = Some((report, pooled));
        }
        if config.run.verbose {
            crate::say!("{}", epoch_line(&m, config.epochs));
        }
        s.state.history.push(m.clone());
        model.meta.epoch = s.state.epoch;
        model.meta.test_acc = m.test_acc;
        if improved {
            run.save_model(ModelSlot::Best, &model)?;
        }
        run.write_metrics(&s.state.history, parts)?;
        if s.state.epoch.is_multiple_of(config.run.checkpoint_every) || last_epoch {
            let checkpoint = Checkpoint {
                net: &s.model.net,
                average: (s.average.count() > 0).then_some(&model.net),
                optim: &s.optim,
                state: &s.state,
            };
            run.save_checkpoint(&checkpoint, config.run.keep_checkpoints)?;
            run.save_model(ModelSlot::Last, &model)?;
        }
    }
    let final_model = Model {
        net: s.average.apply(s.model.net.valid()),
        meta: s.model.meta.clone(),
    };
    let evaluator = Evaluator {
        model: &final_model,
        device,
    };
    let summary = RunSummary {
        parameters,
        history: s.state.history,
        best: s.state.best,
        ..finish(config, &run, &data, &evaluator, last)?
    };
    if let Some(file) = summary.to_file(config.seed) {
        run.write_summary(&file)?;
    }
    Ok(summary)
}

/// The verbose line of one epoch.
fn epoch_line(m: &EpochMetrics, epochs: usize) -> String {
    let test = m
        .test_acc
        .map(|a| {
            format!(
                " test_loss {:.4} test_acc {:.2}%",
                m.test_loss.unwrap_or(0.0),
                100.0 * a
            )
        })
        .unwrap_or_default();
    let pct = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{:.2}%", 100.0 * v));
    let mut faces = match (m.test_face_acc, m.test_mean_iou) {
        (Some(acc), iou) => format!(" face_acc {:.2}% mean_iou {}", 100.0 * acc, pct(iou)),
        (None, _) => String::new(),
    };
    if let Some(tri) = m.test_tri_acc {
        faces.push_str(&format!(
            " tri_acc {:.2}% soft_edge_acc {}",
            100.0 * tri,
            pct(m.test_soft_edge_acc)
        ));
    }
    format!(
        "epoch {:>4}/{} lr {:.2e} train_loss {:.4} train_acc {:.2}%{test}{faces} ({:.1} s + {:.1} s eval)",
        m.epoch,
        epochs,
        m.lr,
        m.train_loss,
        100.0 * m.train_acc,
        m.train_seconds,
        m.eval_seconds
    )
}

/// One pass over the training data in the epoch's seeded order, one variant drawn per mesh:
/// the session after it and the epoch's metrics without evaluation.
fn train_epoch(
    config: &TrainConfig,
    train: &[Prepared],
    mut s: Session,
    loss: &CrossEntropyLoss,
    ad: &Device,
) -> Result<(Session, EpochMetrics), TrainError> {
    let epoch = s.state.epoch; // 0-based
    let lr = config.optim.lr_at(epoch);
    let bs = config.optim.batch_size;
    let mut rng = ChaCha8Rng::seed_from_u64(mix(config.seed, epoch as u64 + 1));
    let mut order: Vec<usize> = (0..train.len()).collect();
    order.shuffle(&mut rng);
    let picks: Vec<usize> = order
        .iter()
        .map(|&i| rng.random_range(0..train[i].variants.len()))
        .collect();
    let bar = progress_bar(
        order.len().div_ceil(bs) as u64,
        &format!("epoch {}/{}", epoch + 1, config.epochs),
        config.run.progress,
    );
    let t = Instant::now();
    let (mut loss_sum, mut right, mut count) = (0.0f64, 0usize, 0usize);
    for (step, (idx, pick)) in order.chunks(bs).zip(picks.chunks(bs)).enumerate() {
        let batch = TrainBatch {
            items: idx
                .iter()
                .zip(pick)
                .map(|(&i, &k)| (&train[i].variants[k], train[i].entry.class))
                .collect(),
            epoch: epoch + 1,
            dropout_seed: mix(mix(config.seed, epoch as u64 + 1), step as u64 + 1),
        };
        let learner = Learner {
            model: &s.model,
            loss,
            device: ad,
        };
        let out = learner.step(batch)?;
        loss_sum += f64::from(out.loss) * out.samples as f64;
        count += out.samples;
        right += out.right;
        s.model.net = s.optim.step(lr, s.model.net, out.grads);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let metrics = EpochMetrics {
        epoch: epoch + 1,
        lr,
        train_loss: loss_sum / count.max(1) as f64,
        train_acc: right as f64 / count.max(1) as f64,
        test_loss: None,
        test_acc: None,
        train_seconds: t.elapsed().as_secs_f64(),
        eval_seconds: 0.0,
        test_face_acc: None,
        test_face_area_acc: None,
        test_mean_iou: None,
        test_iou: None,
        test_tri_acc: None,
        test_tri_area_acc: None,
        test_soft_edge_acc: None,
    };
    Ok((s, metrics))
}

/// Test meshes drawn in `plots/segmentation.png` after a segmentation run.
pub(crate) const SHEET_MESHES: usize = 4;

/// Final outputs after the loop (also when resuming a finished run: the last model is
/// evaluated again): the confusion matrices, pooled meshes, for segmentation the face
/// metrics and the picture of a few test meshes, the test-time re-tessellation figure and
/// `summary.json`.
fn finish(
    config: &TrainConfig,
    run: &RunDir,
    data: &RunData,
    evaluator: &Evaluator<'_>,
    last: Option<(EvalReport, Vec<(usize, Mesh)>)>,
) -> Result<RunSummary, TrainError> {
    let bs = config.optim.batch_size;
    let (report, pooled) = match last {
        Some(last) => last,
        None => {
            let keep = export_indices(&data.test, config.run.export_pooled);
            evaluate(evaluator, &data.test, bs, &keep)?
        }
    };
    let EvalReport {
        confusion, faces, ..
    } = report;
    run.write_confusion(&confusion)?;
    if config.run.verbose {
        crate::say!("confusion on the test split:\n{}", confusion.to_table());
    }
    if let Some(faces) = &faces {
        let shown = export_indices(&data.test, SHEET_MESHES);
        run.write_faces(faces, &data.test, &shown)?;
        if config.run.verbose {
            crate::say!("faces of the test split:\n{}", faces.to_text());
        }
    }
    run.export_pooled(&data.test, &data.dataset.classes, &pooled)?;
    let tta = if config.run.final_tta > 0 && config.task == Task::Classification {
        let mut test = data.test.clone();
        let options = crate::eval::EvalOptions {
            tta: config.run.final_tta,
            seed: config.seed,
        };
        add_retessellations(&mut test, &options, config.model.canonical())?;
        let report: EvalReport = evaluate_mean(evaluator, &test, bs)?;
        let acc = report.confusion.accuracy();
        run.write_confusion_tta(&report.confusion)?;
        if config.run.verbose {
            crate::say!(
                "with {} test-time re-tessellations per test mesh: test accuracy {:.2}%, loss {:.4}",
                config.run.final_tta,
                100.0 * acc,
                report.loss
            );
        }
        Some((config.run.final_tta, acc))
    } else {
        None
    };
    Ok(RunSummary {
        out: run.root().to_owned(),
        classes: data.classes.clone(),
        history: Vec::new(),
        best: None,
        confusion,
        faces,
        parameters: 0,
        prep_seconds: data.prep_seconds,
        skipped: data.dataset.skipped.len(),
        tta,
    })
}

/// Prepares the train and test splits of `config` (cached).
fn prepare(config: &TrainConfig) -> Result<RunData, TrainError> {
    let t0 = Instant::now();
    let dataset = Dataset::load(&config.data, config.task)?;
    let settings = PrepSettings {
        augment: config.augment.clone(),
        num_aug: config.augment.num_aug,
        seed: config.seed,
        task: config.task,
        canonical: config.model.canonical(),
        cache_dir: Some(config.data.cache_dir.clone()),
        progress: config.run.progress,
    };
    let train = prepare_all(&dataset.train, &settings, "prep train")?;
    let test = prepare_all(&dataset.test, &settings, "prep test")?;
    let prep_seconds = t0.elapsed().as_secs_f64();
    let classes = match config.task {
        Task::Classification => dataset.classes.clone(),
        Task::Segmentation => {
            let max = train
                .iter()
                .chain(&test)
                .flat_map(|p| &p.variants)
                .flat_map(|v| v.labels.iter().copied())
                .max()
                .unwrap_or(0);
            (0..=max).map(|k| format!("part{k}")).collect()
        }
    };
    if config.run.verbose {
        let edges: usize = train.iter().map(|p| p.variants[0].num_edges()).sum();
        crate::say!(
            "data: {} classes, {} train meshes x {} variants, {} test meshes, {:.0} edges per mesh; prep {:.1} s",
            classes.len(),
            train.len(),
            config.augment.num_aug,
            test.len(),
            edges as f64 / train.len().max(1) as f64,
            prep_seconds
        );
    }
    let triangles = match config.task {
        Task::Classification => Vec::new(),
        Task::Segmentation => test
            .iter()
            .map(|p| TriangleTruth::load(&p.entry.path, p.variants[0].mesh.num_faces()))
            .collect::<Result<_, _>>()?,
    };
    Ok(RunData {
        dataset,
        train,
        test,
        classes,
        prep_seconds,
        triangles,
    })
}

/// The face predictions of `faces` (one mesh per test mesh, in test order) scored on the
/// original triangles of the test meshes that have them; `None` when none has.
fn score_triangles(
    faces: &FaceMetrics,
    truths: &[Option<TriangleTruth>],
) -> Option<TriangleMetrics> {
    let mut t = TriangleMetrics::default();
    for (mesh, truth) in faces.meshes.iter().zip(truths) {
        if let Some(truth) = truth {
            t.score(truth, &mesh.predicted);
        }
    }
    (t.meshes > 0).then_some(t)
}

/// The session at the start of training: a fresh seeded model and optimiser, or those of
/// the first of `checkpoints` that loads, with its state and weight average (a checkpoint
/// that does not load is said on standard error and the next one tried).
fn start(
    config: &TrainConfig,
    data: &RunData,
    checkpoints: &[PathBuf],
    ad: &Device,
) -> Result<Session, TrainError> {
    let fresh = || -> Result<(Net, ModuleOptimizer), TrainError> {
        let _guard = INIT_LOCK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        ad.seed(config.seed);
        let net = Net::init(config.task, &config.model, data.classes.len(), ad)?;
        net.materialize_params();
        Ok((net, config.optim.optimizer()))
    };
    let (net, optim, state, average) = match checkpoints.split_first() {
        None => {
            let (net, optim) = fresh()?;
            let state = TrainState {
                epoch: 0,
                history: Vec::new(),
                best: None,
                stats: feature_stats(&data.train)?,
                classes: data.classes.clone(),
                averaged: 0,
            };
            (net, optim, state, WeightAverage::new())
        }
        Some((first, rest)) => {
            let (net, optim) = fresh()?;
            let mut result = restore(config, first, net, optim);
            for dir in rest {
                let Err(e) = &result else { break };
                crate::say!(
                    "{e}; resuming from the previous kept checkpoint, {}",
                    dir_name(dir)
                );
                let (net, optim) = fresh()?;
                result = restore(config, dir, net, optim);
            }
            result?
        }
    };
    let meta = ModelMeta {
        task: config.task,
        classes: data.classes.clone(),
        model: config.model.clone(),
        stats: state.stats.clone(),
        epoch: state.epoch,
        test_acc: None,
        train_edges: median_edges(&data.train),
    };
    Ok(Session {
        model: Model { net, meta },
        optim,
        state,
        average,
    })
}

/// Checkpoint `dir` restored into the fresh `net` and `optim`, with its state and weight
/// average.
fn restore(
    config: &TrainConfig,
    dir: &Path,
    net: Net,
    optim: ModuleOptimizer,
) -> Result<(Net, ModuleOptimizer, TrainState, WeightAverage), TrainError> {
    let (net, optim, mut state) = RunDir::load_checkpoint(dir, net, optim)?;
    // The saved mean is kept only if all its epochs lie in this run's window
    // (raising `epochs` on resume moves the window later).
    let first_averaged = (state.epoch + 1).saturating_sub(state.averaged);
    let window_start = (config.epochs + 1).saturating_sub(config.optim.average_last);
    if first_averaged < window_start {
        state.averaged = 0;
    }
    let average = if state.averaged > 0 {
        let mean = RunDir::load_average(dir, net.valid())?;
        WeightAverage::from_net(&mean, state.averaged)
    } else {
        WeightAverage::new()
    };
    Ok((net, optim, state, average))
}

/// The median edge count of the meshes' first variants (`None` for no meshes).
fn median_edges(meshes: &[Prepared]) -> Option<usize> {
    let mut edges: Vec<usize> = meshes
        .iter()
        .filter_map(|p| p.variants.first().map(|v| v.mesh.num_edges()))
        .collect();
    edges.sort_unstable();
    edges.get(edges.len() / 2).copied()
}

/// Up to `n` test meshes, spread over the classes: the first of each class, then the
/// second, and so on.
fn export_indices(test: &[Prepared], n: usize) -> Vec<usize> {
    let mut rank = std::collections::HashMap::new();
    let mut keyed: Vec<(usize, usize, usize)> = test
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let r = rank.entry(p.entry.class).or_insert(0usize);
            *r += 1;
            (*r, p.entry.class, i)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().take(n).map(|(_, _, i)| i).collect()
}
