//! The training configuration: one TOML file, the paper's values as defaults.
//!
//! Every field has a default, so a config file only lists what it changes, and any key can
//! be overridden from the command line as `section.key=value` (see [`TrainConfig::set`]).
//! Unknown keys are errors. [`TrainConfig::default`] holds the paper's values (section 5 and
//! table 2, `configs/paper.toml`); [`TrainConfig::quick`] is a small preset that trains the
//! embedded zoo in minutes on two cores (`configs/quick.toml`), used when no `--config` is
//! given.

use std::path::{Path, PathBuf};

use burn::optim::{AdamConfig, AdamWConfig, ModuleOptimizer};
use quadmesh_nn::{MeshClassifierConfig, MeshNetConfig, MeshSegmenterConfig};
use serde::{Deserialize, Serialize};

use crate::error::TrainError;

/// What the network predicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// One class per mesh ([`quadmesh_nn::MeshClassifier`]).
    #[default]
    Classification,
    /// One class per edge ([`quadmesh_nn::MeshSegmenter`]).
    Segmentation,
}

/// What the classifier's head reads (`model.readout`): quadmesh-nn's [`Readout`], spelt
/// `last`, `levels` and `levels_max` in TOML and in `model.json` (see [`readout_spelling`]).
pub use quadmesh_nn::Readout;

/// The spelling of the readout in configuration files (quadmesh-nn's).
pub use quadmesh_nn::readout_spelling;

/// What the network reads of each edge (`model.features`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InputFeatures {
    /// The paper's 7 channels (dihedral, 4 inner angles, 2 diagonal ratios).
    #[default]
    Paper,
    /// The 7 and the 2 radial channels of [`quadmesh_features::radial`] (not in the paper):
    /// where on the whole shape the edge lies and which way it faces from there.
    Radial,
    /// Only the channels that describe the surface rather than the quads: the dihedral angle
    /// (the first of the paper's 7) and the 2 radial channels. The inner angles and diagonal
    /// ratios, which describe the quads' shapes, are left out (an ablation for tessellation
    /// robustness, docs/RESULTS.md).
    Surface,
    /// The `Surface` channels and the 6 ball channels of [`quadmesh_features::ball`] (not in
    /// the paper): how the surface bends and how much of it there is within balls of 0.35,
    /// 0.7 and 1.4 RMS radii around the edge, averages over many faces that hardly depend
    /// on the tessellation (an ablation for tessellation robustness, docs/RESULTS.md).
    SurfaceBall,
}

impl InputFeatures {
    /// Channels per edge.
    #[must_use]
    pub fn channels(self) -> usize {
        self.paper_channels() + self.radial_channels() + self.ball_channels()
    }

    /// How many radial channels each row has (after the paper's).
    #[must_use]
    pub fn radial_channels(self) -> usize {
        match self {
            InputFeatures::Paper => 0,
            InputFeatures::Radial | InputFeatures::Surface | InputFeatures::SurfaceBall => {
                quadmesh_features::NUM_RADIAL
            }
        }
    }

    /// How many ball channels each row has (last).
    #[must_use]
    pub fn ball_channels(self) -> usize {
        match self {
            InputFeatures::SurfaceBall => quadmesh_features::NUM_BALL,
            _ => 0,
        }
    }

    /// How many of the paper's 7 channels each row keeps, from the first: all 7, or only the
    /// dihedral angle for `Surface` and `SurfaceBall`.
    #[must_use]
    pub fn paper_channels(self) -> usize {
        match self {
            InputFeatures::Paper | InputFeatures::Radial => quadmesh_features::NUM_FEATURES,
            InputFeatures::Surface | InputFeatures::SurfaceBall => 1,
        }
    }
}

impl std::str::FromStr for Task {
    type Err = TrainError;
    fn from_str(s: &str) -> Result<Self, TrainError> {
        match s {
            "classification" | "classify" | "cls" => Ok(Task::Classification),
            "segmentation" | "segment" | "seg" => Ok(Task::Segmentation),
            _ => Err(TrainError::Args {
                arg: s.to_owned(),
                reason: "task must be `classification` or `segmentation`",
            }),
        }
    }
}

/// The smallest `model.canonical_edges` (a cube has 12 edges; below this the simplifier has
/// nothing to choose).
pub const MIN_CANONICAL_EDGES: usize = 16;

/// The whole training configuration (TOML).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Seed of data order, augmentation and model initialisation.
    pub seed: u64,
    /// Classification or segmentation.
    pub task: Task,
    /// Number of epochs to train (the paper: `niter + niter_decay` = 1050).
    pub epochs: usize,
    /// Dataset and cache.
    pub data: DataConfig,
    /// Augmentation of training meshes (paper section 3.3).
    pub augment: AugmentConfig,
    /// Network shape.
    pub model: ModelConfig,
    /// Optimizer and schedule.
    pub optim: OptimConfig,
    /// Run folder and outputs.
    pub run: RunConfig,
}

/// Where the data lives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// Dataset root: `<root>/<class>/{train,test}/*.obj|*.off|*.obj.gz|*.off.gz`.
    pub root: PathBuf,
    /// Folder of the preprocessing cache (content-hashed files; safe to delete).
    pub cache_dir: PathBuf,
    /// Use at most this many meshes per class and split (0 = all); for quick experiments.
    pub max_per_class: usize,
    /// Leave out mesh files that cannot be loaded, reporting each on stderr and counting
    /// them in the run's summary (`--skip-bad`); when false (the default) the first bad
    /// file stops the run with an error naming it.
    pub skip_bad: bool,
}

/// Augmentations of paper section 3.3; each can be switched off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AugmentConfig {
    /// Pre-computed variants per training mesh; one is drawn per epoch (paper: 30).
    /// Variant 0 is always the unaugmented mesh when `num_aug` is 1.
    pub num_aug: usize,
    /// Anisotropic scaling: every axis multiplied by a factor ~ N(1, `scale_sigma`).
    pub scale: bool,
    /// Standard deviation of the per-axis scale factor (the code: 0.1).
    pub scale_sigma: f64,
    /// Vertex slide along an edge.
    pub slide: bool,
    /// Fraction of vertices that slide.
    pub slide_fraction: f64,
    /// Smallest slide, as a fraction of the edge.
    pub slide_min: f64,
    /// Largest slide, as a fraction of the edge.
    pub slide_max: f64,
    /// Only vertices whose incident edges all have a dihedral angle (pi = flat) above this
    /// slide, so that sliding stays on the surface (MeshCNN: 2.65).
    pub slide_min_dihedral: f64,
    /// Edge rotation (quadmesh-ops `edge_rotate`).
    pub rotate: bool,
    /// Fraction of edges rotated.
    pub rotate_fraction: f64,
    /// Re-tessellation (not in the paper; classification only): with probability
    /// `retess_prob` a variant is replaced by a new tessellation of the same surface: every
    /// quad split into four through its edge midpoints and centre, then simplified back with
    /// quadmesh-ops' geometric priority (and the quadric error, `retess_quadric`) to
    /// `U[retess_min, retess_max]` times the mesh's edge count. It trains a network to read the
    /// shape, not one mesher's edge pattern.
    pub retess: bool,
    /// Probability that a variant is re-tessellated.
    pub retess_prob: f64,
    /// Smallest target edge count, as a fraction of the mesh's edges.
    pub retess_min: f64,
    /// Largest target edge count, as a fraction of the mesh's edges.
    pub retess_max: f64,
    /// Weight of the quadric error in the re-tessellation's simplifier priority (`quadmesh
    /// convert --quadric W`; [`quadmesh_ops::QuadricPriority`]): above 0 a coarse variant
    /// keeps thin parts and the shape's outline, as another mesher's coarse decimation does,
    /// instead of collapsing small faces first; 0 (the default): the geometric priority alone.
    /// Left out of the serialised config when 0, so that a config without it serialises, and
    /// so seeds its training variants (the preprocessing cache key, [`crate::prep`]), exactly as
    /// before the key existed.
    #[serde(skip_serializing_if = "is_zero")]
    pub retess_quadric: f64,
}

/// The keys left out of a serialised config when 0 (`is_zero`), which `--set` and the
/// `[model]` key check know all the same.
const OMITTED_WHEN_ZERO: &[&str] = &["augment.retess_quadric", "model.canonical_coarse"];

/// `serde`'s test for leaving a weight of 0 out.
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// What the network is and reads (`[model]`): quadmesh-nn's [`MeshNetConfig`] (the shape:
/// channels, pool targets, head, norms, initialisation; its keys sit directly in `[model]`)
/// and the input the network reads of each mesh.
///
/// Its keys are checked against the known ones when a configuration is read
/// ([`TrainConfig::from_toml`]): `#[serde(flatten)]` cannot deny unknown fields itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelConfig {
    /// The network's shape (quadmesh-nn).
    #[serde(flatten)]
    pub net: MeshNetConfig,
    /// What the network reads of each edge: `paper` (the 7 channels) or `radial` (those and
    /// 2 radial channels).
    pub features: InputFeatures,
    /// Classification: re-tessellate every mesh the network reads (training variants, test
    /// meshes, `eval`, `predict`) to this many edges before its features are computed
    /// ([`crate::augment::canonicalise`]: split 1->4 until at least twice as many edges, then
    /// simplified by quadmesh-ops' simplifier), so that the network sees one mesher's quads at
    /// one resolution whoever meshed the input; 0 (the default): meshes are read as they are.
    pub canonical_edges: usize,
    /// With `canonical_edges`: the canonical re-tessellation's first split is a
    /// Catmull-Clark step, which rounds a coarse, faceted input before it is simplified
    /// ([`crate::augment::Canonical::smooth`]).
    pub canonical_smooth: bool,
    /// With `canonical_edges`: after the splits, every vertex of the refined mesh is moved onto
    /// its Catmull-Clark limit surface before it is simplified (smoothing without refinement,
    /// [`crate::augment::Canonical::limit`]).
    pub canonical_limit: bool,
    /// With `canonical_edges`: the weight of the quadric error in the canonical
    /// simplification's priority ([`crate::augment::Canonical::quadric`]; 0, the default: the
    /// geometric priority alone).
    pub canonical_quadric: f64,
    /// With `canonical_edges`: an input with more than this many times `canonical_edges`
    /// edges is first simplified to `canonical_edges` (same priority), and that mesh is
    /// re-tessellated as any other ([`crate::augment::Canonical::presimplify`]), so that the
    /// refinement always starts from a mesh of about the target's size, as it does for the
    /// training meshes; 0: off. [`DEFAULT_CANONICAL_PRESIMPLIFY`] by default, also for a model
    /// saved before the key existed (every mesh its committed configs train on is below it).
    pub canonical_presimplify: usize,
    /// With `canonical_edges`: after the first split the refined mesh is split 1->4 again
    /// while it has fewer than this many times `canonical_edges` edges (at most
    /// [`crate::augment::MAX_CANONICAL_SPLITS`] splits in all), so that the simplification
    /// removes at least that share of what the refinement made
    /// ([`crate::augment::Canonical::refine`]); [`DEFAULT_CANONICAL_REFINE`] by default, also
    /// for a model saved before the key existed.
    pub canonical_refine: f64,
    /// With `canonical_edges`: above 0, every input with more than this share of
    /// `canonical_edges` is first simplified to it (same priority) and that coarse mesh is
    /// refined and simplified instead ([`crate::augment::Canonical::coarse`];
    /// `canonical_presimplify` then does not apply); at most 1. 0 (the default, also for a
    /// model saved before the key existed): off. Left out of the serialised config when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub canonical_coarse: f64,
}

/// The default of [`ModelConfig::canonical_refine`]: refine to at least twice the canonical
/// edge count.
pub const DEFAULT_CANONICAL_REFINE: f64 = 2.0;

/// The default of [`ModelConfig::canonical_presimplify`]: inputs with more than 4 times the
/// canonical edge count are simplified to it first.
pub const DEFAULT_CANONICAL_PRESIMPLIFY: usize = 4;

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            net: MeshNetConfig::default(),
            features: InputFeatures::default(),
            canonical_edges: 0,
            canonical_smooth: false,
            canonical_limit: false,
            canonical_quadric: 0.0,
            canonical_presimplify: DEFAULT_CANONICAL_PRESIMPLIFY,
            canonical_refine: DEFAULT_CANONICAL_REFINE,
            canonical_coarse: 0.0,
        }
    }
}

/// Adam and the lambda learning-rate schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimConfig {
    /// Base learning rate (paper: 1e-3).
    pub lr: f64,
    /// Adam beta 1.
    pub beta1: f32,
    /// Adam beta 2.
    pub beta2: f32,
    /// Adam epsilon (PyTorch's default 1e-8).
    pub epsilon: f32,
    /// Meshes per batch (paper: 8).
    pub batch_size: usize,
    /// Epochs at the base learning rate (paper: 350).
    pub niter: usize,
    /// Epochs of linear decay to zero after `niter` (paper: 700).
    pub niter_decay: usize,
    /// Decoupled weight decay (AdamW) per unit learning rate; 0 (the paper) is plain Adam.
    pub weight_decay: f64,
    /// Average the weights of the last this-many epochs (their running mean is the model
    /// evaluated and saved from the first of them on); 0 (the paper) keeps the raw weights.
    pub average_last: usize,
    /// Label smoothing of the training loss: each target becomes `1 - a + a / classes` on
    /// its class and `a / classes` on the others; 0 (the paper) is plain cross-entropy. The
    /// printed training loss is the smoothed one, every test loss the plain one.
    pub label_smoothing: f64,
}

/// Run folder and what it holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// The run folder.
    pub out: PathBuf,
    /// Write a checkpoint every this many epochs (and always after the last).
    pub checkpoint_every: usize,
    /// Checkpoints kept (older ones are deleted).
    pub keep_checkpoints: usize,
    /// Evaluate on the test split every this many epochs (and always after the last).
    pub eval_every: usize,
    /// Classification: after the last epoch, also evaluate the final model with this many
    /// test-time re-tessellations per test mesh (`quadmesh eval --tta`; seeded by `seed`),
    /// written to `confusion-tta.txt`; 0: not done.
    pub final_tta: usize,
    /// Test meshes whose last pooling layer is written as OBJ (paper figure 23).
    pub export_pooled: usize,
    /// Show progress bars (they hide themselves when stderr is not a terminal).
    pub progress: bool,
    /// Print one line per epoch.
    pub verbose: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            task: Task::Classification,
            epochs: 1050,
            data: DataConfig::default(),
            augment: AugmentConfig::default(),
            model: ModelConfig::default(),
            optim: OptimConfig::default(),
            run: RunConfig::default(),
        }
    }
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            root: PathBuf::from("data/zoo"),
            cache_dir: PathBuf::from("target/quadmesh-cache"),
            max_per_class: 0,
            skip_bad: false,
        }
    }
}

impl Default for AugmentConfig {
    fn default() -> Self {
        Self {
            num_aug: 30,
            scale: true,
            scale_sigma: 0.1,
            slide: true,
            slide_fraction: 0.1,
            slide_min: 0.2,
            slide_max: 0.5,
            slide_min_dihedral: 2.65,
            rotate: true,
            rotate_fraction: 0.1,
            retess: false,
            retess_prob: 0.5,
            retess_min: 0.8,
            retess_max: 1.2,
            retess_quadric: 0.0,
        }
    }
}

impl Default for OptimConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
            batch_size: 8,
            niter: 350,
            niter_decay: 700,
            weight_decay: 0.0,
            average_last: 0,
            label_smoothing: 0.0,
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            out: PathBuf::from("runs/train"),
            checkpoint_every: 1,
            keep_checkpoints: 2,
            eval_every: 1,
            final_tta: 0,
            export_pooled: 4,
            progress: true,
            verbose: true,
        }
    }
}

impl ModelConfig {
    /// The keys of `[model]`: the shape's and the input's.
    #[must_use]
    pub fn keys() -> Vec<String> {
        let mut keys: Vec<String> = match toml::Table::try_from(Self::default()) {
            Ok(t) => t.keys().cloned().collect(),
            Err(_) => Vec::new(),
        };
        keys.extend(
            OMITTED_WHEN_ZERO
                .iter()
                .filter_map(|k| k.strip_prefix("model."))
                .map(str::to_owned),
        );
        keys
    }

    /// Checks the canonical step's keys (`canonical_edges` 0 or at least
    /// [`MIN_CANONICAL_EDGES`], `canonical_quadric` and `canonical_refine` finite and at least
    /// 0, `canonical_coarse` 0 or a share of at most 1 that leaves at least
    /// [`MIN_CANONICAL_EDGES`]): [`TrainConfig::validate`] for a config, [`crate::ModelMeta::load`] for a saved model.
    ///
    /// # Errors
    /// [`TrainError::InvalidConfig`] naming the key.
    pub fn check_canonical(&self) -> Result<(), TrainError> {
        let bad = |field, reason| Err(TrainError::InvalidConfig { field, reason });
        if self.canonical_edges > 0 && self.canonical_edges < MIN_CANONICAL_EDGES {
            return bad("model.canonical_edges", "must be 0 (off) or at least 16");
        }
        if !(self.canonical_quadric.is_finite() && self.canonical_quadric >= 0.0) {
            return bad(
                "model.canonical_quadric",
                "must be a finite number, at least 0",
            );
        }
        if !(self.canonical_refine.is_finite() && self.canonical_refine >= 0.0) {
            return bad(
                "model.canonical_refine",
                "must be a finite number, at least 0",
            );
        }
        let c = self.canonical_coarse;
        let coarse_edges = c * self.canonical_edges as f64;
        if !(c.is_finite() && (0.0..=1.0).contains(&c))
            || (c > 0.0
                && self.canonical_edges > 0
                && coarse_edges.round() < MIN_CANONICAL_EDGES as f64)
        {
            return bad(
                "model.canonical_coarse",
                "must be 0 (off) or a share of model.canonical_edges of at most 1 that leaves at least 16 edges",
            );
        }
        Ok(())
    }

    /// The canonical re-tessellation every mesh goes through, if on
    /// ([`ModelConfig::canonical_edges`] above 0).
    #[must_use]
    pub fn canonical(&self) -> Option<crate::augment::Canonical> {
        (self.canonical_edges > 0).then_some(crate::augment::Canonical {
            edges: self.canonical_edges,
            smooth: self.canonical_smooth,
            limit: self.canonical_limit,
            quadric: self.canonical_quadric,
            presimplify: self.canonical_presimplify,
            refine: self.canonical_refine,
            coarse: self.canonical_coarse,
        })
    }

    /// quadmesh-nn's classifier config of this shape and input, for `num_classes` classes.
    #[must_use]
    pub fn classifier(&self, num_classes: usize) -> MeshClassifierConfig {
        self.net.classifier(self.features.channels(), num_classes)
    }

    /// quadmesh-nn's segmenter config of this shape and input (the first `levels - 1` pool
    /// targets), for `num_parts` parts.
    #[must_use]
    pub fn segmenter(&self, num_parts: usize) -> MeshSegmenterConfig {
        self.net.segmenter(self.features.channels(), num_parts)
    }
}

impl OptimConfig {
    /// Burn's optimiser of this config: AdamW when `weight_decay > 0`, else Adam.
    #[must_use]
    pub fn optimizer(&self) -> ModuleOptimizer {
        if self.weight_decay > 0.0 {
            AdamWConfig::new()
                .with_beta_1(self.beta1)
                .with_beta_2(self.beta2)
                .with_epsilon(self.epsilon)
                .with_weight_decay(self.weight_decay as f32)
                .init()
        } else {
            AdamConfig::new()
                .with_beta_1(self.beta1)
                .with_beta_2(self.beta2)
                .with_epsilon(self.epsilon)
                .init()
        }
    }

    /// Learning rate of 0-based `epoch`: the paper's lambda rule (eq. 12),
    /// `lr * (1 - max(0, epoch + 1 - niter) / (niter_decay + 1))`, never below 0.
    #[must_use]
    pub fn lr_at(&self, epoch: usize) -> f64 {
        let over = (epoch + 1).saturating_sub(self.niter) as f64;
        let factor = 1.0 - over / (self.niter_decay as f64 + 1.0);
        self.lr * factor.max(0.0)
    }
}

impl TrainConfig {
    /// A small preset that finishes in a few minutes on two cores and clearly learns on the
    /// embedded zoo (about 2 s per epoch): 3 levels of 32/64/64 channels pooled to
    /// 450/300/200 edges, 8 augmented variants, 100 epochs, 1e-3 held for 50 epochs then
    /// decayed linearly.
    #[must_use]
    #[allow(clippy::field_reassign_with_default)]
    pub fn quick() -> Self {
        let mut c = Self::default();
        c.epochs = 100;
        c.augment.num_aug = 8;
        c.model.net.channels = vec![32, 64, 64];
        c.model.net.pool_targets = vec![450, 300, 200];
        c.model.net.fc_hidden = 64;
        c.model.net.norm_groups = 8;
        c.optim.niter = 50;
        c.optim.niter_decay = 50;
        c
    }

    /// Parses a TOML config; missing keys take the paper's defaults.
    ///
    /// # Errors
    /// [`TrainError::ConfigParse`] (with line and column) for bad TOML, unknown keys or
    /// wrong types, and the errors of [`TrainConfig::validate`].
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, TrainError> {
        let parse_err = |e| TrainError::ConfigParse {
            path: path.to_owned(),
            source: Box::new(e),
        };
        let table: toml::Table = toml::from_str(text).map_err(parse_err)?;
        if let Some(toml::Value::Table(model)) = table.get("model") {
            let known = ModelConfig::keys();
            if let Some(key) = model.keys().find(|k| !known.contains(k)) {
                return Err(TrainError::UnknownModelKey {
                    path: path.to_owned(),
                    key: key.clone(),
                    known: known.join(", "),
                });
            }
        }
        let config: Self = toml::from_str(text).map_err(parse_err)?;
        config.validate()?;
        Ok(config)
    }

    /// Reads a TOML config file (see [`TrainConfig::from_toml`]).
    ///
    /// # Errors
    /// [`TrainError::Read`] and the errors of [`TrainConfig::from_toml`].
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(TrainError::read(path))?;
        Self::from_toml(&text, path)
    }

    /// The config as TOML text (every key, so a run folder documents itself).
    #[must_use]
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, strings, paths and vectors cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Sets one key, `section.key` or a top-level key, from its TOML spelling (`1e-4`,
    /// `[16, 32]`, `true`); a bare word is taken as a string (`task=segmentation`).
    ///
    /// # Errors
    /// [`TrainError::UnknownKey`] for a key that is not in the config,
    /// [`TrainError::ConfigParse`] for a value of the wrong type.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), TrainError> {
        let cli = PathBuf::from("<command line>");
        let mut table: toml::Table =
            toml::from_str(&self.to_toml()).map_err(|e| TrainError::ConfigParse {
                path: cli.clone(),
                source: Box::new(e),
            })?;
        let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
            Ok(mut t) => t
                .remove("v")
                .unwrap_or(toml::Value::String(value.to_owned())),
            Err(_) => toml::Value::String(value.to_owned()),
        };
        let parts: Vec<&str> = key.split('.').collect();
        let unknown = || TrainError::UnknownKey {
            key: key.to_owned(),
        };
        let omitted = OMITTED_WHEN_ZERO.contains(&key);
        let mut cur = &mut table;
        for (i, part) in parts.iter().enumerate() {
            if i + 1 == parts.len() {
                if !(cur.contains_key(*part) || omitted)
                    || cur.get(*part).is_some_and(toml::Value::is_table)
                {
                    return Err(unknown());
                }
                cur.insert((*part).to_owned(), parsed);
                break;
            }
            cur = match cur.get_mut(*part) {
                Some(toml::Value::Table(t)) => t,
                _ => return Err(unknown()),
            };
        }
        let text = toml::to_string(&table).unwrap_or_default();
        *self = toml::from_str(&text).map_err(|e| TrainError::ConfigParse {
            path: cli,
            source: Box::new(e),
        })?;
        Ok(())
    }

    /// Whether a run saved with `saved` may be continued with this config, and if not the
    /// first key that differs.
    ///
    /// A resume may change only `epochs` (train on to another end), `run.progress` and
    /// `run.verbose` (what is printed) and `run.out` (the run folder is where it is now).
    /// Every other key changes what the remaining epochs compute or where their outputs go,
    /// so it must equal the saved run's. The comparison destructures every struct without
    /// `..`: a key added to the config does not compile here until it is placed on one side.
    #[must_use]
    pub fn resume_conflict(&self, saved: &TrainConfig) -> Option<&'static str> {
        let TrainConfig {
            seed,
            task,
            epochs: _,
            data,
            augment,
            model,
            optim,
            run,
        } = self;
        let RunConfig {
            out: _,
            checkpoint_every,
            keep_checkpoints,
            eval_every,
            final_tta,
            export_pooled,
            progress: _,
            verbose: _,
        } = run;
        let s = &saved.run;
        [
            ("seed", *seed == saved.seed),
            ("task", *task == saved.task),
            ("data", *data == saved.data),
            ("augment", *augment == saved.augment),
            ("model", *model == saved.model),
            ("optim", *optim == saved.optim),
            (
                "run.checkpoint_every",
                *checkpoint_every == s.checkpoint_every,
            ),
            (
                "run.keep_checkpoints",
                *keep_checkpoints == s.keep_checkpoints,
            ),
            ("run.eval_every", *eval_every == s.eval_every),
            ("run.final_tta", *final_tta == s.final_tta),
            ("run.export_pooled", *export_pooled == s.export_pooled),
        ]
        .into_iter()
        .find_map(|(key, same)| (!same).then_some(key))
    }

    /// Checks ranges and consistency.
    ///
    /// # Errors
    /// [`TrainError::InvalidConfig`] naming the field.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |field, reason| Err(TrainError::InvalidConfig { field, reason });
        if self.optim.batch_size == 0 {
            return bad("optim.batch_size", "must be at least 1");
        }
        if !(self.optim.lr.is_finite() && self.optim.lr > 0.0) {
            return bad("optim.lr", "must be a positive number");
        }
        if self.augment.num_aug == 0 {
            return bad("augment.num_aug", "must be at least 1");
        }
        if !(0.0..1.0).contains(&self.model.net.dropout) {
            return bad("model.dropout", "must lie in 0..1");
        }
        if self.model.net.dropout > 0.0 && self.task == Task::Segmentation {
            return bad(
                "model.dropout",
                "dropout is on the classifier's head; the segmenter has none",
            );
        }
        if self.model.net.readout != Readout::Last && self.task == Task::Segmentation {
            return bad(
                "model.readout",
                "the readout is the classifier's head; the segmenter has none",
            );
        }
        if !(self.optim.weight_decay.is_finite() && self.optim.weight_decay >= 0.0) {
            return bad("optim.weight_decay", "must be a non-negative number");
        }
        if !(0.0..1.0).contains(&self.optim.label_smoothing) {
            return bad("optim.label_smoothing", "must lie in 0..1");
        }
        if self.optim.average_last > self.epochs {
            return bad("optim.average_last", "must not exceed epochs");
        }
        if self.model.net.channels.is_empty() {
            return bad("model.channels", "needs at least one level");
        }
        let levels = self.model.net.channels.len();
        let ok = match self.task {
            Task::Classification => self.model.net.pool_targets.len() == levels,
            Task::Segmentation => self.model.net.pool_targets.len() + 1 >= levels,
        };
        if !ok {
            return bad(
                "model.pool_targets",
                "classification needs one target per level, segmentation at least one per level but the last",
            );
        }
        if self.model.net.norm_groups == 0
            || self
                .model
                .net
                .channels
                .iter()
                .any(|c| c % self.model.net.norm_groups != 0)
        {
            return bad(
                "model.norm_groups",
                "every entry of model.channels must be divisible by it",
            );
        }
        if self.model.canonical_edges > 0 && self.task == Task::Segmentation {
            return bad(
                "model.canonical_edges",
                "re-tessellation replaces the labelled edges, so it is for classification only",
            );
        }
        self.model.check_canonical()?;
        let a = &self.augment;
        if !(0.0..=1.0).contains(&a.slide_fraction) || !(0.0..=1.0).contains(&a.rotate_fraction) {
            return bad("augment", "fractions must lie in 0..=1");
        }
        if !(0.0 <= a.slide_min && a.slide_min <= a.slide_max && a.slide_max < 1.0) {
            return bad("augment.slide_min", "need 0 <= slide_min <= slide_max < 1");
        }
        if !(0.0..=1.0).contains(&a.retess_prob) {
            return bad("augment.retess_prob", "must lie in 0..=1");
        }
        if !(0.1 <= a.retess_min && a.retess_min <= a.retess_max && a.retess_max <= 4.0) {
            return bad(
                "augment.retess_min",
                "need 0.1 <= retess_min <= retess_max <= 4",
            );
        }
        if !(a.retess_quadric.is_finite() && a.retess_quadric >= 0.0) {
            return bad("augment.retess_quadric", "must be a non-negative number");
        }
        if a.retess && self.task == Task::Segmentation {
            return bad(
                "augment.retess",
                "re-tessellation replaces the labelled edges, so it is for classification only",
            );
        }
        if !(a.scale_sigma.is_finite() && a.scale_sigma >= 0.0) {
            return bad("augment.scale_sigma", "must be a non-negative number");
        }
        if self.run.checkpoint_every == 0 || self.run.eval_every == 0 {
            return bad("run", "checkpoint_every and eval_every must be at least 1");
        }
        if self.run.final_tta > 0 && self.task == Task::Segmentation {
            return bad(
                "run.final_tta",
                "test-time re-tessellation replaces the labelled edges, so it is for classification only",
            );
        }
        if self.run.keep_checkpoints == 0 {
            return bad("run.keep_checkpoints", "must be at least 1");
        }
        Ok(())
    }
}
