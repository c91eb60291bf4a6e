//! Prediction of single mesh files with a trained model.

use std::path::{Path, PathBuf};

use burn::prelude::*;

use crate::config::Task;
use crate::error::TrainError;
use crate::eval::{EvalOptions, argmax, check_tta, tta_augment};
use crate::input::{Conversion, read_for_model};
use crate::metrics::face_predictions;
use crate::mix;
use crate::model::{Model, ModelMeta};
use crate::prep::{VariantPlan, make_variants};
use crate::step::{Evaluator, ValidStep};

/// The prediction for one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// The mesh file.
    pub path: PathBuf,
    /// Predicted class name (classification) or `None` (segmentation).
    pub class: Option<String>,
    /// Class probabilities (classification), in the order of the model's classes.
    pub probabilities: Vec<f32>,
    /// Per-edge labels (segmentation), in the mesh's edge order (the argmax of each edge's
    /// logits).
    pub edge_labels: Vec<u32>,
    /// How the file was made pure-quad for the model, when it was not
    /// ([`crate::input::read_for_model`]); the labels are then of the converted mesh.
    pub converted: Option<Conversion>,
    /// Per-face labels (segmentation), in the face order of the mesh file (the order of a
    /// `.fseg` file): [`crate::metrics::face_predictions`] of the edges' probabilities.
    pub face_labels: Vec<u32>,
}

/// Predicts each mesh file with a trained model (model or run folder).
///
/// # Errors
/// The errors of [`crate::load_model`] and of reading the meshes.
pub fn predict(
    model_dir: &Path,
    meshes: &[PathBuf],
    device: &Device,
) -> Result<(ModelMeta, Vec<Prediction>), TrainError> {
    predict_with(model_dir, meshes, &EvalOptions::default(), device)
}

/// [`predict`] with options: with `options.tta = K` a class prediction is the mean of the
/// class probabilities over the mesh and K re-tessellations of it, as [`crate::eval_with`]
/// scores a test mesh. Each mesh's re-tessellations are seeded by `options.seed` alone, so a
/// mesh gets the same probabilities wherever it stands in the list (and the same as
/// `eval_with` gives the only test mesh of a data folder).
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
    let model = Model::load(model_dir, device)?;
    check_tta(&model.meta, options)?;
    let evaluator = Evaluator {
        model: &model,
        device,
    };
    let out = meshes
        .iter()
        .map(|path| predict_one(&evaluator, path, options))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((model.meta, out))
}

/// The prediction for the mesh file `path`.
fn predict_one(
    evaluator: &Evaluator<'_>,
    path: &Path,
    options: &EvalOptions,
) -> Result<Prediction, TrainError> {
    let meta = &evaluator.model.meta;
    let canonical = meta.model.canonical();
    // A canonical model brings every mesh to its size itself: a non-quad file is only paired.
    let sized = if canonical.is_some() {
        None
    } else {
        meta.train_edges
    };
    let (mesh, mut converted) = read_for_model(path, sized)?;
    let mut variants = make_variants(&mesh, None, &VariantPlan::plain(path, canonical))?;
    if let (Some(c), Some(conversion)) = (canonical, converted.as_mut()) {
        conversion.steps.push_str(&format!(
            ", the model's canonical re-tessellation to {} edges",
            c.edges
        ));
        conversion.edges = variants[0].num_edges();
    }
    if options.tta > 0 {
        let tta = tta_augment();
        let plan = VariantPlan {
            augment: Some(&tta),
            count: options.tta,
            seed: mix(options.seed, 1),
            canonical,
            path,
        };
        variants.extend(make_variants(&variants[0].mesh, None, &plan)?);
    }
    match meta.task {
        Task::Classification => {
            let mut mean = vec![0.0f64; meta.classes.len()];
            for v in &variants {
                let p = evaluator.step(&[(v, 0usize)][..])?.probabilities();
                for (dst, src) in mean.iter_mut().zip(p) {
                    *dst += f64::from(src) / variants.len() as f64;
                }
            }
            let probabilities: Vec<f32> = mean.iter().map(|&p| p as f32).collect();
            Ok(Prediction {
                path: path.to_owned(),
                class: meta.classes.get(argmax(&probabilities)).cloned(),
                probabilities,
                edge_labels: Vec::new(),
                converted,
                face_labels: Vec::new(),
            })
        }
        Task::Segmentation => {
            let forward = evaluator.step(&[(&variants[0], 0usize)][..])?;
            let labels = forward
                .predictions()
                .into_iter()
                .map(|l| l.max(0) as u32)
                .collect();
            let face_labels = face_predictions(
                &variants[0].mesh,
                &forward.probabilities(),
                meta.classes.len(),
            );
            Ok(Prediction {
                path: path.to_owned(),
                class: None,
                probabilities: Vec::new(),
                edge_labels: labels,
                converted,
                face_labels,
            })
        }
    }
}
