//! The network of a run, its metadata file, batching of variants into tensors, and the one
//! forward pass over a batch ([`Model::forward`]) that training, evaluation, test-time
//! re-tessellation and prediction share.

use std::path::Path;

use burn::module::Module;
use burn::nn::loss::CrossEntropyLossConfig;
use burn::prelude::*;
use burn::tensor::activation::softmax;
use quadmesh_core::Mesh;
use quadmesh_nn::{MeshClassifier, MeshSegmenter, NnError, PoolTopology, StencilBatch};
use serde::{Deserialize, Serialize};

use crate::config::{InputFeatures, ModelConfig, Task};
use crate::error::TrainError;
use crate::prep::{FEATURES, NormStats, Variant};
use crate::run_dir::{find_model_dir, read_json, record_err};
use crate::topology::MeshTopology;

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
    /// Median edge count of the training meshes (unaugmented): the size a mesh that is not
    /// pure-quad is converted to for this model ([`crate::input`]). `None` in models
    /// written before it was recorded.
    #[serde(default)]
    pub train_edges: Option<usize>,
}

impl ModelMeta {
    /// Reads `model.json`, and checks its canonical step's keys
    /// ([`crate::config::ModelConfig::check_canonical`]: every prediction goes through that step).
    ///
    /// # Errors
    /// [`TrainError::Read`], [`TrainError::Json`]; [`TrainError::InvalidConfigIn`] naming the
    /// file and the key.
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let meta: Self = read_json(path)?;
        meta.model
            .check_canonical()
            .map_err(|e| crate::args::in_origin(e, path.display().to_string()))?;
        Ok(meta)
    }
}

/// A network and what it needs to read a mesh: its task, classes, shape and the feature
/// statistics it was trained with.
#[derive(Debug)]
pub struct Model {
    /// The network (on a plain device for evaluation and prediction, on its autodiff
    /// wrapper while training).
    pub net: Net,
    /// Task, classes, shape, feature statistics.
    pub meta: ModelMeta,
}

/// What one forward pass over a batch gives.
pub struct Forward {
    /// Logits: `[B, classes]` for a classifier, `[N, classes]` for a segmenter.
    pub logits: Tensor<2>,
    /// Targets on the CPU: one class per mesh (classification) or per edge (segmentation).
    pub target_values: Vec<i64>,
    /// Each mesh of the batch after the last pooling layer (paper figure 23).
    pub pooled: Vec<Mesh>,
}

impl Forward {
    /// The targets as a tensor on the logits' device.
    #[must_use]
    pub fn targets(&self) -> Tensor<1, Int> {
        let n = self.target_values.len();
        Tensor::from_data(
            TensorData::new(self.target_values.clone(), [n]),
            &self.logits.device(),
        )
    }

    /// The plain (unsmoothed) mean cross-entropy of the logits against the targets.
    #[must_use]
    pub fn loss(&self) -> f32 {
        let ce = CrossEntropyLossConfig::new().init(&self.logits.device());
        ce.forward(self.logits.clone(), self.targets())
            .into_scalar()
    }

    /// The predicted class of every row (argmax of the logits).
    #[must_use]
    pub fn predictions(&self) -> Vec<i64> {
        self.logits
            .clone()
            .argmax(1)
            .into_data()
            .iter::<i64>()
            .collect()
    }

    /// The class probabilities of every row (softmax of the logits), row-major.
    #[must_use]
    pub fn probabilities(&self) -> Vec<f32> {
        softmax(self.logits.clone(), 1)
            .into_data()
            .iter::<f32>()
            .collect()
    }
}

impl Model {
    /// A fresh network for `meta` on `device` (see [`Net::init`]).
    ///
    /// # Errors
    /// [`TrainError::Nn`] for an inconsistent shape.
    pub fn init(meta: ModelMeta, device: &Device) -> Result<Self, TrainError> {
        let net = Net::init(meta.task, &meta.model, meta.classes.len(), device)?;
        Ok(Self { net, meta })
    }

    /// Loads a model folder: a folder with `model.bpk` and `model.json`, or a run folder (its
    /// `best/`, else `last/`). The network is created on `device`.
    ///
    /// # Errors
    /// [`TrainError::NotAModel`], [`TrainError::Record`], [`TrainError::Json`];
    /// [`TrainError::InvalidConfigIn`] for out-of-range canonical keys ([`ModelMeta::load`]).
    pub fn load(dir: &Path, device: &Device) -> Result<Self, TrainError> {
        let dir = find_model_dir(dir)?;
        let model = Self::init(ModelMeta::load(&dir.join("model.json"))?, device)?;
        let bpk = dir.join("model.bpk");
        let net = model.net.try_load_file(&bpk).map_err(record_err(&bpk))?;
        Ok(Self {
            net,
            meta: model.meta,
        })
    }

    /// The one forward pass over a batch: the `(variant, class)` items become a batch on
    /// `device` (features normalised with the model's statistics, in its input width), a
    /// fresh [`MeshTopology`] pools their meshes, and the network runs; with
    /// `dropout = Some(seed)` as a training step ([`Net::forward_train`]), else as
    /// [`Net::forward`].
    ///
    /// # Errors
    /// [`TrainError::Nn`] (an invalid stencil, a failed pooling), [`TrainError::Stats`].
    pub fn forward(
        &self,
        items: &[(&Variant, usize)],
        dropout: Option<u64>,
        device: &Device,
    ) -> Result<Forward, TrainError> {
        let meta = &self.meta;
        let batch = make_batch(items, meta.task, &meta.stats, meta.model.features, device)?;
        let mut topology = MeshTopology::new(batch.meshes);
        let logits = match dropout {
            Some(seed) => self
                .net
                .forward_train(batch.x, &batch.stencils, &mut topology, seed)?,
            None => self.net.forward(batch.x, &batch.stencils, &mut topology)?,
        };
        Ok(Forward {
            logits,
            target_values: batch.target_values,
            pooled: topology.into_meshes(),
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
        Ok(match task {
            Task::Classification => Net::Classifier(model.classifier(num_classes).init(device)?),
            Task::Segmentation => Net::Segmenter(model.segmenter(num_classes).init(device)?),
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
    /// Normalised features `[N, 7]` (`[N, 9]` with the radial channels, `[N, 3]` with
    /// `InputFeatures::Surface`, `[N, 9]` with `SurfaceBall`).
    pub x: Tensor<2>,
    /// Stencils of the batch.
    pub stencils: StencilBatch,
    /// Targets on the CPU: one class per mesh (classification) or per edge (segmentation).
    pub target_values: Vec<i64>,
    /// The meshes, for the pooling provider.
    pub meshes: Vec<Mesh>,
}

/// Builds a batch from `(variant, class)` pairs: each variant's 7 features normalised by
/// `stats` (with `InputFeatures::Surface` and `SurfaceBall` only the first, the dihedral
/// angle), followed on each row by its radial channels and then its ball channels when
/// `features` asks for them (computed from the variant's mesh).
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
    let (mut paper, mut radial) = (Vec::new(), Vec::new());
    let mut target_values = Vec::new();
    let mut stencils = Vec::with_capacity(items.len());
    let mut meshes = Vec::with_capacity(items.len());
    let keep = features.paper_channels();
    let (nr, nb) = (features.radial_channels(), features.ball_channels());
    for (v, class) in items {
        paper.clear();
        paper.extend_from_slice(&v.features);
        stats.apply(&mut paper)?;
        radial.clear();
        if nr > 0 {
            quadmesh_features::radial_into(&v.mesh, &mut radial);
        }
        let ball = if nb > 0 { v.ball_channels() } else { &[] };
        for (i, row) in paper.chunks_exact(FEATURES).enumerate() {
            x.extend_from_slice(&row[..keep]);
            x.extend_from_slice(&radial[nr * i..nr * (i + 1)]);
            x.extend_from_slice(&ball[nb * i..nb * (i + 1)]);
        }
        stencils.push(v.stencil.as_slice());
        meshes.push(v.mesh.clone());
        match task {
            Task::Classification => target_values.push(*class as i64),
            Task::Segmentation => target_values.extend(v.labels.iter().map(|&l| i64::from(l))),
        }
    }
    let n = x.len() / width;
    Ok(Batch {
        x: Tensor::from_data(TensorData::new(x, [n, width]), device),
        stencils: StencilBatch::new(&stencils, device)?,
        target_values,
        meshes,
    })
}
