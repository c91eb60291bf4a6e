//! # quadmesh-train: datasets, augmentation, training and evaluation for QuadMeshCNN
//!
//! The library half of `cargo xtask train` and `quadmesh train|eval|predict`:
//!
//! - [`dataset`]: `root/<class>/{train,test}/*.obj|*.off|*.obj.gz|*.off.gz` and
//!   segmentation label files (`.fseg` per face, `.eseg` per edge).
//! - [`augment`]: the augmentations of paper section 3.3 (anisotropic scaling, vertex slide,
//!   edge rotation), each switchable, every variant a valid pure-quad mesh.
//! - [`prep`]: variants, stencils and edge features, in parallel with a progress bar,
//!   cached on disk under a content hash.
//! - [`config`]: one TOML file ([`TrainConfig`]), the paper's values as defaults, any key
//!   overridable from the command line; [`args`] parses the command line.
//! - [`model`]: [`Model`] (a network and its [`ModelMeta`]) with the one forward pass over a
//!   batch that training, evaluation, test-time re-tessellation and prediction share;
//!   [`MeshTopology`] answers the network's pooling with quadmesh-ops.
//! - [`step`]: the training step and the validation step (burn-train's `TrainStep` /
//!   `ValidStep` shape).
//! - [`train()`]: the loop: Adam with the paper's lambda schedule, cross-entropy, seeded and
//!   deterministic, `--resume` bit-identical.
//! - [`run_dir`]: the run folder: every path and atomic write (config, metrics, checkpoints,
//!   best and last model, plots, confusion matrices, pooled meshes, `summary.json`).
//! - [`eval()`] and [`predict()`] for trained models; a segmenter's face metrics
//!   ([`FaceMetrics`]: face accuracy plain and area-weighted, IoU, every test mesh's
//!   per-face prediction) in [`metrics`], its pictures in [`render`].
//!
//! Library code takes a `&Device`; binaries pick one with [`default_device`].

/// `eprintln!` that never panics: a message to standard error that cannot be written (a
/// closed pipe, a full disk) is dropped, so a failing standard error never costs a run.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}
pub(crate) use say;

pub mod args;
pub mod augment;
pub mod average;
pub mod config;
pub mod dataset;
mod error;
mod eval;
pub mod input;
pub mod metrics;
pub mod model;
pub mod plot;
mod predict;
pub mod prep;
pub mod render;
pub mod resplit;
pub mod run_dir;
pub mod step;
mod topology;
mod train;
pub mod transfer;

pub use args::TrainArgs;
pub use config::{
    DEFAULT_CANONICAL_PRESIMPLIFY, DEFAULT_CANONICAL_REFINE, InputFeatures, Readout, Task,
    TrainConfig,
};
pub use error::{Split, TrainError};
pub use eval::{EvalOptions, EvalReport, MAX_TTA, eval, eval_with, tta_augment};
pub use metrics::{Confusion, EpochMetrics, FaceMetrics, FaceSummary, MeshFaces};
pub use model::{Model, ModelMeta, Net};
pub use predict::{Prediction, predict, predict_with};
pub use resplit::{ResplitOptions, ResplitReport, resplit};
pub use run_dir::{RunDir, SummaryFile};
pub use topology::{MeshTopology, TopologyInputError};
pub use train::{RunSummary, train};

pub use burn::tensor::Device;

/// Loads a model folder, or a run folder's `best/` (else `last/`): [`Model::load`] as a pair.
///
/// # Errors
/// [`TrainError::NotAModel`], [`TrainError::Record`], [`TrainError::Json`];
/// [`TrainError::InvalidConfigIn`] for out-of-range canonical keys ([`ModelMeta::load`]).
pub fn load_model(dir: &std::path::Path, device: &Device) -> Result<(Net, ModelMeta), TrainError> {
    let model = Model::load(dir, device)?;
    Ok((model.net, model.meta))
}

/// Mixes a seed with a stream index (SplitMix64's finaliser): the seeds of epochs, steps and
/// test-time re-tessellations.
pub(crate) fn mix(a: u64, b: u64) -> u64 {
    use quadmesh_core::rng::{GOLDEN_GAMMA, mix64};
    mix64(a ^ b.wrapping_mul(GOLDEN_GAMMA).rotate_left(17))
}

/// The device this build's cargo features select: `wgpu` if enabled, else the flex CPU
/// backend (default), else ndarray. For binaries; library code takes `&Device`.
#[must_use]
pub fn default_device() -> Device {
    #[cfg(feature = "wgpu")]
    {
        Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)
    }
    #[cfg(all(not(feature = "wgpu"), any(feature = "flex", feature = "ndarray")))]
    {
        quadmesh_nn::cpu_device()
    }
    #[cfg(not(any(feature = "wgpu", feature = "flex", feature = "ndarray")))]
    {
        Device::default()
    }
}
