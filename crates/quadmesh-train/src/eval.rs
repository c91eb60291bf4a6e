//! Evaluation: of the test split after an epoch, of a saved model on a data folder, and with
//! test-time re-tessellation.

use std::path::Path;

use burn::prelude::*;
use quadmesh_core::Mesh;

use crate::config::{AugmentConfig, Task};
use crate::dataset::Dataset;
use crate::error::TrainError;
use crate::metrics::{Confusion, FaceMetrics, face_predictions};
use crate::mix;
use crate::model::{Model, ModelMeta};
use crate::prep::{PrepSettings, Prepared, VariantPlan, make_variants, prepare_all};
use crate::step::{Evaluator, ValidStep};
use crate::transfer::TriangleMetrics;

/// An evaluation result.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalReport {
    /// Mean cross-entropy.
    pub loss: f64,
    /// Confusion matrix (meshes for classification, edges for segmentation).
    pub confusion: Confusion,
    /// Segmentation: the face metrics on the quad meshes (face confusion, face accuracy
    /// plain and area-weighted, IoU) and every test mesh's per-face prediction
    /// ([`FaceMetrics::meshes`], in the order of the test split); `None` for classification.
    pub faces: Option<FaceMetrics>,
    /// Segmentation, by [`eval`] / [`eval_with`] on converted labelled meshes: the quad
    /// predictions scored on the original triangle meshes ([`crate::transfer`]); `None`
    /// when no test mesh has a `source.json`.
    pub triangles: Option<TriangleMetrics>,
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

/// Meshes per evaluation batch of `eval` (training evaluates with `optim.batch_size`).
const EVAL_BATCH: usize = 8;

/// The most test-time re-tessellations per mesh `eval --tta` and `predict --tta` accept:
/// every re-tessellation of every mesh is held in memory at once (about 150 KB for a mesh of
/// 2,000 edges, so 64 of each of the 76 psb-quad test meshes take about 0.7 GB).
pub const MAX_TTA: usize = 64;

/// Evaluates `evaluator`'s model on variant 0 of every prepared mesh, `batch_size` at a time.
///
/// The model must live on a plain (non-autodiff) device (`net.valid()` of the training
/// model): its batch norms then normalise with their running statistics, so a mesh's
/// prediction does not depend on which other meshes share its batch (measured on the zoo's
/// test split: running statistics 65% against 40% with the statistics of each evaluation
/// batch). Returns the report and the last pooled meshes of the meshes at indices `keep`.
pub(crate) fn evaluate(
    evaluator: &Evaluator<'_>,
    data: &[Prepared],
    batch_size: usize,
    keep: &[usize],
) -> Result<(EvalReport, Vec<(usize, Mesh)>), TrainError> {
    let meta = &evaluator.model.meta;
    let mut confusion = Confusion::new(meta.classes.clone());
    let mut faces =
        (meta.task == Task::Segmentation).then(|| FaceMetrics::new(meta.classes.clone()));
    let (mut loss_sum, mut weight) = (0.0, 0usize);
    let mut pooled = Vec::new();
    for (c, chunk) in data.chunks(batch_size).enumerate() {
        let items: Vec<_> = chunk
            .iter()
            .map(|p| (&p.variants[0], p.entry.class))
            .collect();
        let forward = evaluator.step(items.as_slice())?;
        let n = forward.target_values.len();
        loss_sum += f64::from(forward.loss()) * n as f64;
        weight += n;
        for (&t, &p) in forward.target_values.iter().zip(&forward.predictions()) {
            confusion.add(t as usize, p as usize);
        }
        if let Some(faces) = &mut faces {
            add_faces(faces, chunk, &forward.probabilities(), meta.classes.len());
        }
        for (j, m) in forward.pooled.into_iter().enumerate() {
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
            faces,
            triangles: None,
        },
        pooled,
    ))
}

/// Counts the faces of the variants 0 of `chunk`, whose per-edge class probabilities are
/// `probabilities` (`classes` per edge, the meshes' edges one after the other).
fn add_faces(faces: &mut FaceMetrics, chunk: &[Prepared], probabilities: &[f32], classes: usize) {
    let mut start = 0;
    for p in chunk {
        let v = &p.variants[0];
        let end = start + v.num_edges() * classes;
        let rows = probabilities.get(start..end).unwrap_or_default();
        let predicted = face_predictions(&v.mesh, rows, classes);
        faces.add(
            p.entry.path.clone(),
            &v.mesh,
            v.face_labels.clone(),
            predicted,
        );
        start = end;
    }
}

/// Classification accuracy and loss of the mean class probabilities over every variant of
/// each prepared mesh (all meshes have the same number of variants), `batch_size` at a time.
pub(crate) fn evaluate_mean(
    evaluator: &Evaluator<'_>,
    data: &[Prepared],
    batch_size: usize,
) -> Result<EvalReport, TrainError> {
    let classes = &evaluator.model.meta.classes;
    let nc = classes.len();
    let variants = data.iter().map(|p| p.variants.len()).min().unwrap_or(0);
    let mut probs = vec![0.0f64; data.len() * nc];
    for v in 0..variants {
        for (c, chunk) in data.chunks(batch_size).enumerate() {
            let items: Vec<_> = chunk
                .iter()
                .map(|p| (&p.variants[v], p.entry.class))
                .collect();
            let p = evaluator.step(items.as_slice())?.probabilities();
            let base = c * batch_size * nc;
            for (dst, src) in probs[base..base + p.len()].iter_mut().zip(&p) {
                *dst += f64::from(*src) / variants as f64;
            }
        }
    }
    let mut confusion = Confusion::new(classes.clone());
    let mut loss = 0.0;
    for (i, p) in data.iter().enumerate() {
        let row = &probs[i * nc..(i + 1) * nc];
        let pred = argmax(row);
        let t = p.entry.class;
        confusion.add(t, pred);
        loss -= row[t].max(1e-12).ln();
    }
    Ok(EvalReport {
        loss: loss / data.len().max(1) as f64,
        confusion,
        faces: None,
        triangles: None,
    })
}

/// The index of the largest value in `total_cmp` order (the last of equals; 0 when empty).
pub(crate) fn argmax<T: Copy + Into<f64>>(row: &[T]) -> usize {
    row.iter()
        .enumerate()
        .max_by(|a, b| (*a.1).into().total_cmp(&(*b.1).into()))
        .map_or(0, |(k, _)| k)
}

/// Evaluates a trained model (model or run folder) on the test split of `data`.
///
/// # Errors
/// The errors of [`crate::load_model`], [`Dataset::scan`] and preprocessing.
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
    let model = Model::load(model_dir, device)?;
    check_tta(&model.meta, options)?;
    let mut ds = Dataset::scan_test(data)?;
    if model.meta.task == Task::Classification {
        if ds.classless {
            return Err(TrainError::ClasslessClassification {
                root: data.to_owned(),
            });
        }
        match_classes(&mut ds, &model.meta.classes)?;
    }
    let settings = PrepSettings {
        augment: AugmentConfig::default(),
        num_aug: 1,
        seed: 0,
        task: model.meta.task,
        canonical: model.meta.model.canonical(),
        cache_dir: None,
        progress: true,
    };
    let mut test = prepare_all(&ds.test, &settings, "prep test")?;
    if model.meta.task == Task::Segmentation {
        check_labels_fit(&test, model.meta.classes.len())?;
    }
    let evaluator = Evaluator {
        model: &model,
        device,
    };
    if options.tta > 0 {
        add_retessellations(&mut test, options, model.meta.model.canonical())?;
        return evaluate_mean(&evaluator, &test, EVAL_BATCH);
    }
    let mut report = evaluate(&evaluator, &test, EVAL_BATCH, &[])?.0;
    if let Some(faces) = &report.faces {
        let mut triangles = TriangleMetrics::default();
        for m in &faces.meshes {
            triangles.add(&m.path, &m.predicted)?;
        }
        report.triangles = (triangles.meshes > 0).then_some(triangles);
    }
    Ok(report)
}

/// Matches the data's classes to the model's by name: every entry's class becomes the
/// model's index of its class folder's name, so a data folder may hold any subset of the
/// model's classes, in any order.
///
/// # Errors
/// [`TrainError::UnknownClass`] for a class folder whose name the model does not know (it has
/// no output to score it against), naming the folder and the model's classes.
fn match_classes(ds: &mut Dataset, classes: &[String]) -> Result<(), TrainError> {
    let index = ds
        .classes
        .iter()
        .map(|name| {
            classes
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| TrainError::UnknownClass {
                    path: ds.root.join(name),
                    class: name.clone(),
                    known: classes.join(", "),
                })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    for e in ds.train.iter_mut().chain(&mut ds.test) {
        e.class = index[e.class];
    }
    ds.classes = classes.to_vec();
    Ok(())
}

/// Refuses test-time re-tessellation beyond [`MAX_TTA`], and for a segmenter (it replaces
/// the labelled edges).
pub(crate) fn check_tta(meta: &ModelMeta, options: &EvalOptions) -> Result<(), TrainError> {
    if options.tta > MAX_TTA {
        return Err(TrainError::TooManyTta {
            tta: options.tta,
            max: MAX_TTA,
        });
    }
    if options.tta > 0 && meta.task == Task::Segmentation {
        return Err(TrainError::InvalidConfig {
            field: "tta",
            reason: "test-time re-tessellation replaces the labelled edges, so it is for classification only",
        });
    }
    Ok(())
}

/// The augmentation of test-time re-tessellation: `augment.retess` on every variant.
#[must_use]
pub fn tta_augment() -> AugmentConfig {
    AugmentConfig {
        scale: false,
        slide: false,
        rotate: false,
        retess: true,
        retess_prob: 1.0,
        ..AugmentConfig::default()
    }
}

/// Appends `options.tta` re-tessellations of variant 0 to every prepared mesh, each
/// canonicalised again when the model is canonical (in parallel; each mesh's from
/// its own seed, so the result does not depend on the thread count).
pub(crate) fn add_retessellations(
    data: &mut [Prepared],
    options: &EvalOptions,
    canonical: Option<crate::augment::Canonical>,
) -> Result<(), TrainError> {
    use rayon::prelude::*;
    let cfg = tta_augment();
    data.par_iter_mut().enumerate().try_for_each(|(i, p)| {
        let plan = VariantPlan {
            augment: Some(&cfg),
            count: options.tta,
            seed: mix(options.seed, i as u64 + 1),
            canonical,
            path: &p.entry.path,
        };
        let extra = make_variants(&p.variants[0].mesh, None, &plan)?;
        p.variants.extend(extra);
        Ok(())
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
