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
//! - [`train()`]: Adam with the paper's lambda schedule, cross-entropy, seeded and
//!   deterministic; a run folder with metrics, atomic checkpoints, `--resume`, best and
//!   last model, PNG plots, the confusion matrix and pooled meshes (see [`train`](mod@train)).
//! - [`eval`] and [`predict`] for trained models.
//!
//! Library code takes a `&Device`; binaries pick one with [`default_device`].

pub mod args;
pub mod augment;
pub mod average;
pub mod config;
pub mod dataset;
mod error;
pub mod metrics;
pub mod model;
pub mod plot;
pub mod prep;
pub mod train;

pub use args::TrainArgs;
pub use config::{InputFeatures, ReadoutKind, Task, TrainConfig};
pub use error::{Split, TrainError};
pub use metrics::{Confusion, EpochMetrics};
pub use model::{ModelMeta, Net};
pub use train::{
    EvalOptions, EvalReport, Prediction, RunSummary, eval, eval_with, load_model, predict,
    predict_with, train,
};

pub use burn::tensor::Device;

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
