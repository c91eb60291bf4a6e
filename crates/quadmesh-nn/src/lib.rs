//! MeshCNN-style layers and networks for pure-quad meshes on Burn 0.22.
//!
//! This crate holds the tensor half of QuadMeshCNN: the mesh convolution, the feature
//! averaging of mesh pooling and its inverse (unpooling), per-mesh normalisation, and the
//! classification and segmentation networks. Its layers see no topology code: meshes enter as
//! plain index arrays (an `E x 6` neighbour stencil per mesh, and per pooling layer a
//! `group_of` partition), and the topology of pooling is delegated to a [`PoolTopology`]
//! provider. This crate is Burn and that trait only: the real provider (quadmesh-train's
//! `MeshTopology`, quadmesh-ops' edge collapses in parallel across the meshes of a batch)
//! lives above it.
//!
//! # Data layout
//!
//! A batch of `B` meshes is stored **channels-last and concatenated without padding**: the
//! features of mesh `m` are rows `offsets[m]..offsets[m + 1]` of one `[N, C]` tensor, where
//! `N` is the total number of edges in the batch. Meshes of different sizes therefore need
//! no mask: every row is a live edge. Per-mesh statistics (group norm, global average) are
//! segmented by mesh with [`RowSegments`].
//!
//! # Stencil convention
//!
//! For edge `e` with half-edge `h` in its first face and twin `t`, its six neighbours are
//! `(a, b, c, d, f, g) = [next(h), next²(h), prev(h), next(t), next²(t), prev(t)]`, stored as
//! six consecutive `i32` per edge; `-1` marks a missing neighbour (boundary), which reads as
//! a zero feature row.
//!
//! # Backends
//!
//! Library code takes a `&Device`. The cargo features `flex` (default), `ndarray` and `wgpu`
//! select which Burn backends are compiled; never enable `flex` and `ndarray` together.

mod block;
mod classifier;
mod conv;
mod error;
mod net;
mod norm;
mod pool;
mod segmenter;
mod segments;
mod stencil;

pub use block::{ResidualConv, ResidualConvConfig};
pub use classifier::{MeshClassifier, MeshClassifierConfig, Readout};
pub use conv::{MeshConv, MeshConvConfig};
pub use error::{BoxError, NnError};
pub use net::{MeshNetConfig, readout_spelling};
pub use norm::{MeshGroupNorm, MeshGroupNormConfig};
pub use pool::{MeshPool, PoolOutput, PoolPlan, PoolPlanPart, PoolTopology, group_mean};
pub use segmenter::{MeshSegmenter, MeshSegmenterConfig};
pub use segments::RowSegments;
pub use stencil::{STENCIL_WIDTH, StencilBatch};

/// The CPU device this build's features select: flex (default) or ndarray.
///
/// For tests, benches and examples; binaries choose their device once from configuration.
#[cfg(any(feature = "flex", feature = "ndarray"))]
#[must_use]
pub fn cpu_device() -> burn::tensor::Device {
    #[cfg(feature = "flex")]
    {
        burn::tensor::Device::flex()
    }
    #[cfg(all(feature = "ndarray", not(feature = "flex")))]
    {
        #[allow(deprecated)]
        burn::tensor::Device::ndarray()
    }
}
