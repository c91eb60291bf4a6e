//! The network of a run, its metadata file and batching of variants into tensors.

use std::path::Path;

use burn::module::Module;
use burn::nn::Initializer;
use burn::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_nn::{
    MeshClassifier, MeshClassifierConfig, MeshSegmenter, MeshSegmenterConfig, NnError,
    PoolTopology, Readout, StencilBatch,
};
use serde::{Deserialize, Serialize};

use crate::config::{InputFeatures, ModelConfig, ReadoutKind, Task};
use crate::error::TrainError;
use crate::prep::{FEATURES, NormStats, Variant};

/// Everything needed to rebuild and use a trained model (`model.json` next to `model.bpk`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// Classification or segmentation.
    pub task: Task,
    /// Class names (segmentation: `part0`, `part1`, ...).
    pub classes: Vec<String>,
    /// Network shape.
    pub model: ModelConfig,
    /// Feature normalisation of the training set.
    pub stats: NormStats,
    /// Epoch (1-based) these weights come from.
    pub epoch: usize,
    /// Test accuracy at that epoch, if evaluated.
    pub test_acc: Option<f64>,
}

impl ModelMeta {
    /// Reads `model.json`.
    ///
    /// # Errors
    /// [`TrainError::Read`], [`TrainError::Json`].
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(TrainError::read(path))?;
        serde_json::from_str(&text).map_err(|source| TrainError::Json {
            path: path.to_owned(),
            source,
        })
    }
}

/// A classifier or a segmenter.
#[derive(Module, Debug)]
pub enum Net {
    /// Mesh classification.
    Classifier(MeshClassifier),
    /// Per-edge segmentation.
    Segmenter(MeshSegmenter),
}

impl Net {
    /// Creates the network of `meta` on `device` (weights `N(0, init_std)`, seeded by the
    /// device's seed).
    ///
    /// # Errors
    /// [`TrainError::Nn`] for an inconsistent shape.
    pub fn init(
        task: Task,
        model: &ModelConfig,
        num_classes: usize,
        device: &Device,
    ) -> Result<Self, TrainError> {
        let init = Initializer::Normal {
            mean: 0.0,
            std: model.init_std,
        };
        Ok(match task {
            Task::Classification => Net::Classifier(
                MeshClassifierConfig::new(num_classes)
                    .with_input_channels(model.features.channels())
                    .with_channels(model.channels.clone())
                    .with_pool_targets(model.pool_targets.clone())
                    .with_fc_hidden(model.fc_hidden)
                    .with_norm_groups(model.norm_groups)
                    .with_dropout(model.dropout)
                    .with_readout(match model.readout {
                        ReadoutKind::Last => Readout::Last,
                        ReadoutKind::Levels => Readout::Levels,
                        ReadoutKind::LevelsMax => Readout::LevelsMax,
                    })
                    .with_initializer(init)
                    .init(device)?,
            ),
            Task::Segmentation => {
                let levels = model.channels.len();
                Net::Segmenter(
                    MeshSegmenterConfig::new(num_classes)
                        .with_input_channels(model.features.channels())
                        .with_channels(model.channels.clone())
                        .with_pool_targets(model.pool_targets[..levels - 1].to_vec())
                        .with_norm_groups(model.norm_groups)
                        .with_initializer(init)
                        .init(device)?,
                )
            }
        })
    }

    /// Logits: `[B, classes]` for a classifier, `[N, classes]` for a segmenter.
    ///
    /// # Errors
    /// The network's [`NnError`].
    pub fn forward(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
    ) -> Result<Tensor<2>, NnError> {
        match self {
            Net::Classifier(m) => m.forward(x, stencils, topology),
            Net::Segmenter(m) => m.forward(x, stencils, topology),
        }
    }

    /// [`Net::forward`] for a training step: the classifier's dropout (`model.dropout`)
    /// draws its masks from `seed`; the segmenter has none.
    ///
    /// # Errors
    /// The network's [`NnError`].
    pub fn forward_train(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
        seed: u64,
    ) -> Result<Tensor<2>, NnError> {
        match self {
            Net::Classifier(m) => m.forward_train(x, stencils, topology, seed),
            Net::Segmenter(m) => m.forward(x, stencils, topology),
        }
    }

    /// Draws every lazily initialised parameter now (Burn initialises a parameter on first
    /// use); called while the device seed is held so that initialisation is reproducible.
    pub fn materialize_params(&self) {
        struct Touch;
        impl burn::module::ModuleVisitor for Touch {
            fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
                let _ = param.val();
            }
        }
        self.visit(&mut Touch);
    }

    /// Every float parameter's values, in module order (for comparing two models exactly).
    #[must_use]
    pub fn parameter_values(&self) -> Vec<f32> {
        struct Collect(Vec<f32>);
        impl burn::module::ModuleVisitor for Collect {
            fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
                self.0.extend(param.val().into_data().iter::<f32>());
            }
        }
        let mut c = Collect(Vec::new());
        self.visit(&mut c);
        c.0
    }

    /// Number of trainable scalars.
    #[must_use]
    pub fn num_parameters(&self) -> usize {
        self.num_params()
    }
}

/// The tensors of one batch.
pub struct Batch {
    /// Normalised features `[N, 7]` (`[N, 9]` with the radial channels).
    pub x: Tensor<2>,
    /// Stencils of the batch.
    pub stencils: StencilBatch,
    /// Targets: one class per mesh (classification) or per edge (segmentation).
    pub targets: Tensor<1, Int>,
    /// Target values on the CPU, in the order of `targets`.
    pub target_values: Vec<i64>,
    /// The meshes, for the pooling provider.
    pub meshes: Vec<Mesh>,
}

/// Builds a batch from `(variant, class)` pairs: each variant's 7 features normalised by
/// `stats`, followed on each row by its radial channels when `features` asks for them
/// (computed from the variant's mesh).
///
/// # Errors
/// [`TrainError::Nn`] for an invalid stencil.
pub fn make_batch(
    items: &[(&Variant, usize)],
    task: Task,
    stats: &NormStats,
    features: InputFeatures,
    device: &Device,
) -> Result<Batch, TrainError> {
    let width = features.channels();
    let mut x = Vec::new();
    let (mut paper, mut extra) = (Vec::new(), Vec::new());
    let mut target_values = Vec::new();
    let mut stencils = Vec::with_capacity(items.len());
    let mut meshes = Vec::with_capacity(items.len());
    for (v, class) in items {
        match features {
            InputFeatures::Paper => {
                let start = x.len();
                x.extend_from_slice(&v.features);
                stats.apply(&mut x[start..])?;
            }
            InputFeatures::Radial => {
                paper.clear();
                paper.extend_from_slice(&v.features);
                stats.apply(&mut paper)?;
                quadmesh_features::radial_into(&v.mesh, &mut extra);
                let k = quadmesh_features::NUM_RADIAL;
                for (row, more) in paper.chunks_exact(FEATURES).zip(extra.chunks_exact(k)) {
                    x.extend_from_slice(row);
                    x.extend_from_slice(more);
                }
            }
        }
        stencils.push(v.stencil.as_slice());
        meshes.push(v.mesh.clone());
        match task {
            Task::Classification => target_values.push(*class as i64),
            Task::Segmentation => target_values.extend(v.labels.iter().map(|&l| i64::from(l))),
        }
    }
    let n = x.len() / width;
    let nt = target_values.len();
    Ok(Batch {
        x: Tensor::from_data(TensorData::new(x, [n, width]), device),
        stencils: StencilBatch::new(&stencils, device)?,
        targets: Tensor::from_data(TensorData::new(target_values.clone(), [nt]), device),
        target_values,
        meshes,
    })
}
