//! The training loop, evaluation and the run folder.
//!
//! # Run folder
//! ```text
//! <out>/config.toml          the resolved configuration (every key)
//! <out>/metrics.jsonl        one EpochMetrics object per line
//! <out>/metrics.csv          the same as CSV
//! <out>/checkpoints/epoch-NNNNN/{model.bpk, optim.bpk, state.json}
//! <out>/checkpoints/latest   name of the newest complete checkpoint
//! <out>/best/{model.bpk, model.json}   weights of the best test accuracy
//! <out>/last/{model.bpk, model.json}   weights after the last epoch
//! <out>/plots/loss.png       training loss per epoch (paper figure 21)
//! <out>/plots/accuracy.png   train (blue) and test (orange) accuracy (paper figure 22)
//! <out>/confusion.csv, confusion.txt   on the test split after the last epoch (table 3)
//! <out>/pooled/<class>-<mesh>.obj      input and last-pooling-layer meshes (figure 23)
//! ```
//! Every file is written to a temporary name and renamed; a checkpoint folder is renamed
//! into place only when complete, and `latest` is updated after it. A run killed at any
//! moment resumes from the last complete checkpoint and, because all randomness is derived
//! from `(seed, epoch)` and model, optimizer and metrics history are restored, continues
//! bit-identically.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use burn::module::Module;
use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::{AdamConfig, AdamWConfig, GradientsParams};
use burn::prelude::*;
use burn::tensor::activation::softmax;
use quadmesh_core::{Mesh, write_mesh};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::args::TrainArgs;
use crate::average::WeightAverage;
use crate::config::{InputFeatures, Task, TrainConfig};
use crate::dataset::{Dataset, mesh_stem};
use crate::error::TrainError;
use crate::metrics::{Confusion, EpochMetrics};
use crate::model::{ModelMeta, Net, make_batch};
use crate::plot::{COLORS, Series, line_plot};
use crate::prep::{
    NormStats, PrepSettings, Prepared, feature_stats, make_variants, prepare_all, progress_bar,
    write_atomic,
};
use quadmesh_nn::MeshTopology as MeshPooler;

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
    /// Best test accuracy and its epoch.
    pub best: Option<(usize, f64)>,
    /// Confusion matrix of the final model on the test split.
    pub confusion: Confusion,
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
    /// (and `, N bad mesh files skipped` when `data.skip_bad` left files out).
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
        Some(format!(
            "final epoch {}: train accuracy {:.1}%, test accuracy {test}{tta}{skipped}",
            last.epoch,
            100.0 * last.train_acc
        ))
    }
}

/// Checkpoint state besides the weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct TrainState {
    epoch: usize,
    history: Vec<EpochMetrics>,
    best: Option<(usize, f64)>,
    stats: NormStats,
    classes: Vec<String>,
    /// Epochs in the weight average (`optim.average_last`); its mean is `average.bpk`.
    #[serde(default)]
    averaged: usize,
}

/// An evaluation result.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalReport {
    /// Mean cross-entropy.
    pub loss: f64,
    /// Confusion matrix (meshes for classification, edges for segmentation).
    pub confusion: Confusion,
}

fn mix(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn write_text(path: &Path, text: &str) -> Result<(), TrainError> {
    write_atomic(path, text.as_bytes())
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), TrainError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| TrainError::Json {
        path: path.to_owned(),
        source,
    })?;
    write_text(path, &text)
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, TrainError> {
    let text = std::fs::read_to_string(path).map_err(TrainError::read(path))?;
    serde_json::from_str(&text).map_err(|source| TrainError::Json {
        path: path.to_owned(),
        source,
    })
}

fn mkdir(path: &Path) -> Result<(), TrainError> {
    std::fs::create_dir_all(path).map_err(TrainError::write(path))
}

fn record_err(path: &Path) -> impl FnOnce(burn::store::RecordError) -> TrainError + '_ {
    move |source| TrainError::Record {
        path: path.to_owned(),
        source,
    }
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

/// Saves a model folder (`model.bpk` + `model.json`) atomically.
fn save_model_dir(net: &Net, meta: &ModelMeta, dst: &Path) -> Result<(), TrainError> {
    let tmp = dst.with_extension("tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    mkdir(&tmp)?;
    let bpk = tmp.join("model.bpk");
    net.valid().save_file(&bpk).map_err(record_err(&bpk))?;
    write_json(&tmp.join("model.json"), meta)?;
    replace_dir(&tmp, dst)
}

/// Loads a model folder: a folder with `model.bpk` and `model.json`, or a run folder (its
/// `best/`, else `last/`). The network is created on `device`.
///
/// # Errors
/// [`TrainError::NotAModel`], [`TrainError::Record`], [`TrainError::Json`].
pub fn load_model(dir: &Path, device: &Device) -> Result<(Net, ModelMeta), TrainError> {
    let dir = [dir.to_owned(), dir.join("best"), dir.join("last")]
        .into_iter()
        .find(|d| d.join("model.bpk").is_file() && d.join("model.json").is_file())
        .ok_or_else(|| TrainError::NotAModel {
            path: dir.to_owned(),
        })?;
    let meta = ModelMeta::load(&dir.join("model.json"))?;
    let net = Net::init(meta.task, &meta.model, meta.classes.len(), device)?;
    let bpk = dir.join("model.bpk");
    let net = net.try_load_file(&bpk).map_err(record_err(&bpk))?;
    Ok((net, meta))
}

/// One item of a split: which prepared mesh, which variant, which class.
fn class_of(p: &Prepared) -> usize {
    p.entry.class
}

/// Evaluates `net` on variant 0 of every prepared mesh.
///
/// `net` must live on a plain (non-autodiff) device (`net.valid()` of the training model):
/// its batch norms then normalise with their running statistics, so a mesh's prediction does
/// not depend on which other meshes share its batch (measured on the zoo's test split:
/// running statistics 65% against 40% with the statistics of each evaluation batch).
/// Returns the report and the last pooled meshes of the meshes at indices `keep`.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    net: &Net,
    data: &[Prepared],
    task: Task,
    stats: &NormStats,
    features: InputFeatures,
    classes: &[String],
    batch_size: usize,
    keep: &[usize],
    device: &Device,
) -> Result<(EvalReport, Vec<(usize, Mesh)>), TrainError> {
    let mut confusion = Confusion::new(classes.to_vec());
    let ce = CrossEntropyLossConfig::new().init(device);
    let (mut loss_sum, mut weight) = (0.0, 0usize);
    let mut pooled = Vec::new();
    for (c, chunk) in data.chunks(batch_size).enumerate() {
        let items: Vec<_> = chunk
            .iter()
            .map(|p| (&p.variants[0], class_of(p)))
            .collect();
        let batch = make_batch(&items, task, stats, features, device)?;
        let mut pooler = MeshPooler::new(batch.meshes.clone());
        let logits = net.forward(batch.x, &batch.stencils, &mut pooler)?;
        let n = batch.target_values.len();
        let loss: f32 = ce.forward(logits.clone(), batch.targets).into_scalar();
        loss_sum += f64::from(loss) * n as f64;
        weight += n;
        let pred: Vec<i64> = logits.argmax(1).into_data().iter::<i64>().collect();
        for (&t, &p) in batch.target_values.iter().zip(&pred) {
            confusion.add(t as usize, p as usize);
        }
        for (j, m) in pooler.into_meshes().into_iter().enumerate() {
            let i = c * batch_size + j;
            if keep.contains(&i) {
                pooled.push((i, m));
            }
        }
    }
    Ok((
        EvalReport {
            loss: loss_sum / weight.max(1) as f64,
            confusion,
        },
        pooled,
    ))
}

fn write_metrics(out: &Path, history: &[EpochMetrics]) -> Result<(), TrainError> {
    let mut jsonl = String::new();
    let mut csv = format!("{}\n", EpochMetrics::CSV_HEADER);
    for m in history {
        jsonl.push_str(&serde_json::to_string(m).unwrap_or_default());
        jsonl.push('\n');
        csv.push_str(&m.csv_row());
        csv.push('\n');
    }
    write_text(&out.join("metrics.jsonl"), &jsonl)?;
    write_text(&out.join("metrics.csv"), &csv)?;
    let plots = out.join("plots");
    mkdir(&plots)?;
    let loss: Vec<(f64, f64)> = history
        .iter()
        .map(|m| (m.epoch as f64, m.train_loss))
        .collect();
    let train_acc: Vec<(f64, f64)> = history
        .iter()
        .map(|m| (m.epoch as f64, m.train_acc))
        .collect();
    let test_acc: Vec<(f64, f64)> = history
        .iter()
        .filter_map(|m| m.test_acc.map(|a| (m.epoch as f64, a)))
        .collect();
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

/// Prepares the train and test splits of `config` (cached).
fn prepare(config: &TrainConfig) -> Result<(Dataset, Vec<Prepared>, Vec<Prepared>), TrainError> {
    let ds = Dataset::load(&config.data, config.task)?;
    let settings = PrepSettings {
        augment: config.augment.clone(),
        num_aug: config.augment.num_aug,
        seed: config.seed,
        task: config.task,
        cache_dir: Some(config.data.cache_dir.clone()),
        progress: config.run.progress,
    };
    let train = prepare_all(&ds.train, &settings, "prep train")?;
    let test = prepare_all(&ds.test, &settings, "prep test")?;
    Ok((ds, train, test))
}

fn class_names(
    config: &TrainConfig,
    ds: &Dataset,
    train: &[Prepared],
    test: &[Prepared],
) -> Vec<String> {
    match config.task {
        Task::Classification => ds.classes.clone(),
        Task::Segmentation => {
            let max = train
                .iter()
                .chain(test)
                .flat_map(|p| &p.variants)
                .flat_map(|v| v.labels.iter().copied())
                .max()
                .unwrap_or(0);
            (0..=max).map(|k| format!("part{k}")).collect()
        }
    }
}

/// Trains as `args` describe (see [`TrainArgs::resolve`]) and writes the run folder.
///
/// `device` is a plain (non-autodiff) device, e.g. [`crate::default_device`]; training runs
/// on its autodiff wrapper.
///
/// # Errors
/// Data errors ([`TrainError::EmptyClass`], [`TrainError::Mesh`], ...), run-folder errors
/// ([`TrainError::RunExists`], [`TrainError::NoCheckpoint`], [`TrainError::ConfigMismatch`])
/// and I/O errors.
pub fn train(args: &TrainArgs, device: &Device) -> Result<RunSummary, TrainError> {
    let mut config = args.resolve()?;
    let out = config.run.out.clone();
    let config_path = out.join("config.toml");
    let latest = out.join("checkpoints").join("latest");
    let resume_from = if args.resume {
        let saved = TrainConfig::load(&config_path)?;
        // Only the number of epochs (and output verbosity) may change on resume.
        let mut a = saved.clone();
        let mut b = config.clone();
        a.epochs = 0;
        b.epochs = 0;
        a.run.progress = b.run.progress;
        a.run.verbose = b.run.verbose;
        let explicit = args.config.is_some() || !args.overrides.is_empty() || args.task.is_some();
        if explicit && a != b {
            return Err(TrainError::ConfigMismatch { path: out });
        }
        let (progress, verbose) = (config.run.progress, config.run.verbose);
        let epochs = args.epochs.unwrap_or(saved.epochs);
        config = saved;
        config.epochs = epochs;
        config.run.progress = progress;
        config.run.verbose = verbose;
        config.run.out.clone_from(&out);
        let name = std::fs::read_to_string(&latest)
            .map_err(|_| TrainError::NoCheckpoint { path: out.clone() })?;
        Some(out.join("checkpoints").join(name.trim()))
    } else {
        if config_path.exists() || latest.exists() {
            return Err(TrainError::RunExists { path: out });
        }
        None
    };
    mkdir(&out)?;
    mkdir(&out.join("checkpoints"))?;
    if resume_from.is_none() {
        write_text(&config_path, &config.to_toml())?;
    }
    let verbose = config.run.verbose;

    let t0 = Instant::now();
    let (ds, train_data, test_data) = prepare(&config)?;
    let prep_seconds = t0.elapsed().as_secs_f64();
    let classes = class_names(&config, &ds, &train_data, &test_data);
    if verbose {
        let edges: usize = train_data.iter().map(|p| p.variants[0].num_edges()).sum();
        eprintln!(
            "data: {} classes, {} train meshes x {} variants, {} test meshes, {:.0} edges per mesh; prep {:.1} s",
            classes.len(),
            train_data.len(),
            config.augment.num_aug,
            test_data.len(),
            edges as f64 / train_data.len().max(1) as f64,
            prep_seconds
        );
    }

    let ad = device.clone().autodiff();
    let mut average = WeightAverage::new();
    let (mut net, mut optim, mut state) = {
        let _guard = INIT_LOCK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        ad.seed(config.seed);
        let net = Net::init(config.task, &config.model, classes.len(), &ad)?;
        net.materialize_params();
        let optim = if config.optim.weight_decay > 0.0 {
            AdamWConfig::new()
                .with_beta_1(config.optim.beta1)
                .with_beta_2(config.optim.beta2)
                .with_epsilon(config.optim.epsilon)
                .with_weight_decay(config.optim.weight_decay as f32)
                .init()
        } else {
            AdamConfig::new()
                .with_beta_1(config.optim.beta1)
                .with_beta_2(config.optim.beta2)
                .with_epsilon(config.optim.epsilon)
                .init()
        };
        match &resume_from {
            None => (
                net,
                optim,
                TrainState {
                    epoch: 0,
                    history: Vec::new(),
                    best: None,
                    stats: feature_stats(&train_data)?,
                    classes: classes.clone(),
                    averaged: 0,
                },
            ),
            Some(dir) => {
                let bpk = dir.join("model.bpk");
                let net = net.try_load_file(&bpk).map_err(record_err(&bpk))?;
                let opk = dir.join("optim.bpk");
                let optim = optim.load(&opk).map_err(record_err(&opk))?;
                let mut state: TrainState = read_json(&dir.join("state.json"))?;
                // The saved mean is kept only if all its epochs lie in this run's window
                // (raising `epochs` on resume moves the window later).
                let first_averaged = (state.epoch + 1).saturating_sub(state.averaged);
                let window_start = (config.epochs + 1).saturating_sub(config.optim.average_last);
                if first_averaged < window_start {
                    state.averaged = 0;
                }
                if state.averaged > 0 {
                    let apk = dir.join("average.bpk");
                    let mean = net.valid().try_load_file(&apk).map_err(record_err(&apk))?;
                    average = WeightAverage::from_net(&mean, state.averaged);
                }
                (net, optim, state)
            }
        }
    };
    let parameters = net.num_parameters();
    if verbose {
        eprintln!(
            "model: {parameters} parameters; starting at epoch {}",
            state.epoch + 1
        );
    }
    // The training loss may smooth the targets (`optim.label_smoothing`); every evaluation
    // reports the plain cross-entropy.
    let smoothing = config.optim.label_smoothing;
    let ce = CrossEntropyLossConfig::new()
        .with_smoothing((smoothing > 0.0).then_some(smoothing as f32))
        .init(&ad);
    let bs = config.optim.batch_size;

    let mut last_pooled: Vec<(usize, Mesh)> = Vec::new();
    let mut last_confusion = Confusion::new(classes.clone());
    while state.epoch < config.epochs {
        let epoch = state.epoch; // 0-based
        let lr = config.optim.lr_at(epoch);
        let mut rng = ChaCha8Rng::seed_from_u64(mix(config.seed, epoch as u64 + 1));
        let mut order: Vec<usize> = (0..train_data.len()).collect();
        order.shuffle(&mut rng);
        let picks: Vec<usize> = order
            .iter()
            .map(|&i| rng.random_range(0..train_data[i].variants.len()))
            .collect();
        let bar = progress_bar(
            order.len().div_ceil(bs) as u64,
            &format!("epoch {}/{}", epoch + 1, config.epochs),
            config.run.progress,
        );
        let t = Instant::now();
        let (mut loss_sum, mut right, mut count) = (0.0f64, 0usize, 0usize);
        for (step, (idx, pick)) in order.chunks(bs).zip(picks.chunks(bs)).enumerate() {
            let items: Vec<_> = idx
                .iter()
                .zip(pick)
                .map(|(&i, &k)| (&train_data[i].variants[k], class_of(&train_data[i])))
                .collect();
            let batch = make_batch(
                &items,
                config.task,
                &state.stats,
                config.model.features,
                &ad,
            )?;
            let mut pooler = MeshPooler::new(batch.meshes);
            let dropout_seed = mix(mix(config.seed, epoch as u64 + 1), step as u64 + 1);
            let logits = net.forward_train(batch.x, &batch.stencils, &mut pooler, dropout_seed)?;
            let loss = ce.forward(logits.clone(), batch.targets);
            let value: f32 = loss.clone().into_scalar();
            if !value.is_finite() {
                return Err(TrainError::Diverged { epoch: epoch + 1 });
            }
            let n = batch.target_values.len();
            loss_sum += f64::from(value) * n as f64;
            count += n;
            let pred: Vec<i64> = logits.argmax(1).into_data().iter::<i64>().collect();
            right += pred
                .iter()
                .zip(&batch.target_values)
                .filter(|(p, t)| p == t)
                .count();
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optim.step(lr, net, grads);
            bar.inc(1);
        }
        bar.finish_and_clear();
        let train_seconds = t.elapsed().as_secs_f64();
        state.epoch += 1;
        let last_epoch = state.epoch == config.epochs;
        // From the first epoch of the averaging window on, the model of an epoch (evaluated,
        // saved as best/last) is the running mean of the window's weights so far.
        // A resumed run whose epochs were raised may hold a mean begun before the new window:
        // outside the window the mean is dropped, so the window's mean starts afresh.
        if state.epoch + config.optim.average_last > config.epochs {
            average.add(&net.valid());
        } else {
            average = WeightAverage::new();
        }
        state.averaged = average.count();
        let model = average.apply(net.valid());
        let mut m = EpochMetrics {
            epoch: state.epoch,
            lr,
            train_loss: loss_sum / count.max(1) as f64,
            train_acc: right as f64 / count.max(1) as f64,
            test_loss: None,
            test_acc: None,
            train_seconds,
            eval_seconds: 0.0,
        };
        let mut improved = false;
        if state.epoch.is_multiple_of(config.run.eval_every) || last_epoch {
            let t = Instant::now();
            let keep = if last_epoch {
                export_indices(&test_data, config.run.export_pooled)
            } else {
                Vec::new()
            };
            let (report, pooled) = evaluate(
                &model,
                &test_data,
                config.task,
                &state.stats,
                config.model.features,
                &classes,
                bs,
                &keep,
                device,
            )?;
            m.eval_seconds = t.elapsed().as_secs_f64();
            let acc = report.confusion.accuracy();
            m.test_loss = Some(report.loss);
            m.test_acc = Some(acc);
            if state.best.is_none_or(|(_, b)| acc > b) {
                state.best = Some((state.epoch, acc));
                improved = true;
            }
            last_confusion = report.confusion;
            last_pooled = pooled;
        }
        if verbose {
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
            eprintln!(
                "epoch {:>4}/{} lr {:.2e} train_loss {:.4} train_acc {:.2}%{test} ({:.1} s + {:.1} s eval)",
                m.epoch,
                config.epochs,
                lr,
                m.train_loss,
                100.0 * m.train_acc,
                m.train_seconds,
                m.eval_seconds
            );
        }
        state.history.push(m.clone());
        let meta = ModelMeta {
            task: config.task,
            classes: classes.clone(),
            model: config.model.clone(),
            stats: state.stats.clone(),
            epoch: state.epoch,
            test_acc: m.test_acc,
        };
        if improved {
            save_model_dir(&model, &meta, &out.join("best"))?;
        }
        write_metrics(&out, &state.history)?;
        if state.epoch.is_multiple_of(config.run.checkpoint_every) || last_epoch {
            let mean = (average.count() > 0).then_some(&model);
            checkpoint(
                &out,
                &net,
                mean,
                &optim,
                &state,
                config.run.keep_checkpoints,
            )?;
            save_model_dir(&model, &meta, &out.join("last"))?;
        }
    }

    // Final outputs (also when resuming a finished run: evaluate the last model again).
    if last_confusion.total() == 0 {
        let (report, pooled) = evaluate(
            &average.apply(net.valid()),
            &test_data,
            config.task,
            &state.stats,
            config.model.features,
            &classes,
            bs,
            &export_indices(&test_data, config.run.export_pooled),
            device,
        )?;
        last_confusion = report.confusion;
        last_pooled = pooled;
    }
    write_text(&out.join("confusion.csv"), &last_confusion.to_csv())?;
    write_text(&out.join("confusion.txt"), &last_confusion.to_table())?;
    if verbose {
        eprintln!(
            "confusion on the test split:\n{}",
            last_confusion.to_table()
        );
    }
    export_pooled(&out, &test_data, &ds.classes, &last_pooled)?;
    let tta = if config.run.final_tta > 0 && config.task == Task::Classification {
        let mut data = test_data.clone();
        add_retessellations(&mut data, config.run.final_tta, config.seed)?;
        let report = evaluate_mean(
            &average.apply(net.valid()),
            &data,
            &state.stats,
            config.model.features,
            &classes,
            bs,
            device,
        )?;
        let acc = report.confusion.accuracy();
        write_text(&out.join("confusion-tta.txt"), &report.confusion.to_table())?;
        if verbose {
            eprintln!(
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
        tta,
        out,
        classes,
        history: state.history,
        best: state.best,
        confusion: last_confusion,
        parameters,
        prep_seconds,
        skipped: ds.skipped.len(),
    })
}

fn checkpoint(
    out: &Path,
    net: &Net,
    average: Option<&Net>,
    optim: &burn::optim::ModuleOptimizer,
    state: &TrainState,
    keep: usize,
) -> Result<(), TrainError> {
    let dir = out.join("checkpoints");
    let name = format!("epoch-{:05}", state.epoch);
    let tmp = dir.join(format!(".{name}.tmp"));
    let _ = std::fs::remove_dir_all(&tmp);
    mkdir(&tmp)?;
    let bpk = tmp.join("model.bpk");
    net.valid().save_file(&bpk).map_err(record_err(&bpk))?;
    let opk = tmp.join("optim.bpk");
    optim.save(&opk).map_err(record_err(&opk))?;
    if let Some(mean) = average {
        let apk = tmp.join("average.bpk");
        mean.clone().save_file(&apk).map_err(record_err(&apk))?;
    }
    write_json(&tmp.join("state.json"), state)?;
    replace_dir(&tmp, &dir.join(&name))?;
    write_text(&dir.join("latest"), &name)?;
    // Keep the newest `keep` checkpoints.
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
    if all.len() > keep {
        for p in &all[..all.len() - keep] {
            let _ = std::fs::remove_dir_all(p);
        }
    }
    Ok(())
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

fn export_pooled(
    out: &Path,
    test: &[Prepared],
    class_names: &[String],
    pooled: &[(usize, Mesh)],
) -> Result<(), TrainError> {
    if pooled.is_empty() {
        return Ok(());
    }
    let dir = out.join("pooled");
    mkdir(&dir)?;
    for (i, m) in pooled {
        let Some(p) = test.get(*i) else { continue };
        let class = class_names.get(p.entry.class).map_or("?", String::as_str);
        let stem = format!("{class}-{}", mesh_stem(&p.entry.path));
        write_mesh(&p.variants[0].mesh, dir.join(format!("{stem}-input.obj")))?;
        write_mesh(m, dir.join(format!("{stem}-pooled.obj")))?;
    }
    Ok(())
}

/// How [`eval_with`] evaluates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EvalOptions {
    /// Test-time re-tessellations per test mesh (classification only): the prediction is the
    /// mean of the class probabilities over the mesh and `tta` re-tessellations of it (the
    /// `augment.retess` operation, each drawn to `U[0.8, 1.2]` x its edges). 0: the mesh alone.
    pub tta: usize,
    /// Seed of the test-time re-tessellations.
    pub seed: u64,
}

/// Evaluates a trained model (model or run folder) on the test split of `data`.
///
/// # Errors
/// The errors of [`load_model`], [`Dataset::scan`] and preprocessing.
pub fn eval(model_dir: &Path, data: &Path, device: &Device) -> Result<EvalReport, TrainError> {
    eval_with(model_dir, data, &EvalOptions::default(), device)
}

/// [`eval`] with options (test-time re-tessellation).
///
/// # Errors
/// As [`eval`]; [`TrainError::InvalidConfig`] (`tta`) for test-time re-tessellation of a
/// segmenter (its labels belong to the original edges).
pub fn eval_with(
    model_dir: &Path,
    data: &Path,
    options: &EvalOptions,
    device: &Device,
) -> Result<EvalReport, TrainError> {
    let (net, meta) = load_model(model_dir, device)?;
    refuse_tta_for_segmenter(&meta, options)?;
    let ds = Dataset::scan(data, 0)?;
    let settings = PrepSettings {
        augment: crate::config::AugmentConfig::default(),
        num_aug: 1,
        seed: 0,
        task: meta.task,
        cache_dir: None,
        progress: true,
    };
    let mut test = prepare_all(&ds.test, &settings, "prep test")?;
    if meta.task == Task::Segmentation {
        check_labels_fit(&test, meta.classes.len())?;
    }
    if options.tta > 0 {
        add_retessellations(&mut test, options.tta, options.seed)?;
        return evaluate_mean(
            &net,
            &test,
            &meta.stats,
            meta.model.features,
            &meta.classes,
            8,
            device,
        );
    }
    let (report, _) = evaluate(
        &net,
        &test,
        meta.task,
        &meta.stats,
        meta.model.features,
        &meta.classes,
        8,
        &[],
        device,
    )?;
    Ok(report)
}

/// Test-time re-tessellation replaces the labelled edges: refused for a segmenter.
fn refuse_tta_for_segmenter(meta: &ModelMeta, options: &EvalOptions) -> Result<(), TrainError> {
    if options.tta > 0 && meta.task == Task::Segmentation {
        return Err(TrainError::InvalidConfig {
            field: "tta",
            reason: "test-time re-tessellation replaces the labelled edges, so it is for classification only",
        });
    }
    Ok(())
}

/// The augmentation of test-time re-tessellation: `augment.retess` on every variant.
fn tta_augment() -> crate::config::AugmentConfig {
    crate::config::AugmentConfig {
        scale: false,
        slide: false,
        rotate: false,
        retess: true,
        retess_prob: 1.0,
        ..crate::config::AugmentConfig::default()
    }
}

/// Appends `k` re-tessellations of variant 0 to every prepared mesh (in parallel; each mesh's
/// from its own seed, so the result does not depend on the thread count).
fn add_retessellations(data: &mut [Prepared], k: usize, seed: u64) -> Result<(), TrainError> {
    use rayon::prelude::*;
    let cfg = tta_augment();
    data.par_iter_mut().enumerate().try_for_each(|(i, p)| {
        let s = mix(seed, i as u64 + 1);
        let extra = make_variants(&p.variants[0].mesh, None, Some(&cfg), k, s)?;
        p.variants.extend(extra);
        Ok(())
    })
}

/// Classification accuracy and loss of the mean class probabilities over every variant of
/// each prepared mesh (all meshes have the same number of variants).
fn evaluate_mean(
    net: &Net,
    data: &[Prepared],
    stats: &NormStats,
    features: InputFeatures,
    classes: &[String],
    batch_size: usize,
    device: &Device,
) -> Result<EvalReport, TrainError> {
    let nc = classes.len();
    let variants = data.iter().map(|p| p.variants.len()).min().unwrap_or(0);
    let mut probs = vec![0.0f64; data.len() * nc];
    for v in 0..variants {
        for (c, chunk) in data.chunks(batch_size).enumerate() {
            let items: Vec<_> = chunk
                .iter()
                .map(|p| (&p.variants[v], class_of(p)))
                .collect();
            let batch = make_batch(&items, Task::Classification, stats, features, device)?;
            let mut pooler = MeshPooler::new(batch.meshes.clone());
            let logits = net.forward(batch.x, &batch.stencils, &mut pooler)?;
            let p: Vec<f32> = softmax(logits, 1).into_data().iter::<f32>().collect();
            let base = c * batch_size * nc;
            for (dst, src) in probs[base..base + p.len()].iter_mut().zip(&p) {
                *dst += f64::from(*src) / variants as f64;
            }
        }
    }
    let mut confusion = Confusion::new(classes.to_vec());
    let mut loss = 0.0;
    for (i, p) in data.iter().enumerate() {
        let row = &probs[i * nc..(i + 1) * nc];
        let pred = row
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(k, _)| k);
        let t = class_of(p);
        confusion.add(t, pred);
        loss -= row[t].max(1e-12).ln();
    }
    Ok(EvalReport {
        loss: loss / data.len().max(1) as f64,
        confusion,
    })
}

/// Refuses segmentation labels the model has no output for (data with more parts than the
/// model was trained on), naming the label file.
fn check_labels_fit(data: &[Prepared], parts: usize) -> Result<(), TrainError> {
    for p in data {
        let Some(&label) = p.variants[0].labels.iter().max() else {
            continue;
        };
        if label as usize >= parts {
            let (eseg, fseg) = crate::dataset::label_paths(&p.entry.path);
            let path = if eseg.is_file() { eseg } else { fseg };
            return Err(TrainError::LabelOutOfRange { path, label, parts });
        }
    }
    Ok(())
}

/// The prediction for one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// The mesh file.
    pub path: PathBuf,
    /// Predicted class name (classification) or `None` (segmentation).
    pub class: Option<String>,
    /// Class probabilities (classification), in the order of the model's classes.
    pub probabilities: Vec<f32>,
    /// Per-edge labels (segmentation), in the mesh's edge order.
    pub edge_labels: Vec<u32>,
}

/// Predicts each mesh file with a trained model (model or run folder).
///
/// # Errors
/// The errors of [`load_model`] and of reading the meshes.
pub fn predict(
    model_dir: &Path,
    meshes: &[PathBuf],
    device: &Device,
) -> Result<(ModelMeta, Vec<Prediction>), TrainError> {
    predict_with(model_dir, meshes, &EvalOptions::default(), device)
}

/// [`predict`] with options: with `options.tta = K` a class prediction is the mean of the
/// class probabilities over the mesh and K re-tessellations of it, as [`eval_with`] scores a
/// test mesh. Each mesh's re-tessellations are seeded by `options.seed` alone, so a mesh gets
/// the same probabilities wherever it stands in the list (and the same as `eval_with` gives
/// the only test mesh of a data folder).
///
/// # Errors
/// As [`predict`]; [`TrainError::InvalidConfig`] (`tta`) for test-time re-tessellation with
/// a segmenter.
pub fn predict_with(
    model_dir: &Path,
    meshes: &[PathBuf],
    options: &EvalOptions,
    device: &Device,
) -> Result<(ModelMeta, Vec<Prediction>), TrainError> {
    let (net, meta) = load_model(model_dir, device)?;
    refuse_tta_for_segmenter(&meta, options)?;
    let tta = tta_augment();
    let mut out = Vec::with_capacity(meshes.len());
    for path in meshes {
        let mesh = quadmesh_core::read_mesh(path)?;
        let mut variants = crate::prep::make_variants(&mesh, None, None, 1, 0)?;
        if options.tta > 0 {
            let extra = make_variants(
                &variants[0].mesh,
                None,
                Some(&tta),
                options.tta,
                mix(options.seed, 1),
            )?;
            variants.extend(extra);
        }
        let task = meta.task;
        match task {
            Task::Classification => {
                let nc = meta.classes.len();
                let mut mean = vec![0.0f64; nc];
                for v in &variants {
                    let batch = make_batch(
                        &[(v, 0usize)],
                        task,
                        &meta.stats,
                        meta.model.features,
                        device,
                    )?;
                    let mut pooler = MeshPooler::new(batch.meshes);
                    let logits = net.forward(batch.x, &batch.stencils, &mut pooler)?;
                    let p = softmax(logits, 1).into_data();
                    for (dst, src) in mean.iter_mut().zip(p.iter::<f32>()) {
                        *dst += f64::from(src) / variants.len() as f64;
                    }
                }
                let probs: Vec<f32> = mean.iter().map(|&p| p as f32).collect();
                let best = probs
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(i, _)| i);
                out.push(Prediction {
                    path: path.clone(),
                    class: meta.classes.get(best).cloned(),
                    probabilities: probs,
                    edge_labels: Vec::new(),
                });
            }
            Task::Segmentation => {
                let items = [(&variants[0], 0usize)];
                let batch = make_batch(
                    &items,
                    Task::Classification,
                    &meta.stats,
                    meta.model.features,
                    device,
                )?;
                let mut pooler = MeshPooler::new(batch.meshes);
                let logits = net.forward(batch.x, &batch.stencils, &mut pooler)?;
                let labels: Vec<u32> = logits
                    .argmax(1)
                    .into_data()
                    .iter::<i64>()
                    .map(|l| l.max(0) as u32)
                    .collect();
                out.push(Prediction {
                    path: path.clone(),
                    class: None,
                    probabilities: Vec::new(),
                    edge_labels: labels,
                });
            }
        }
    }
    Ok((meta, out))
}
