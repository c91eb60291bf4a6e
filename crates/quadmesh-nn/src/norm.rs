//! Group normalisation segmented by mesh.
//!
//! Batch normalisation needs no segmenting here: rows are concatenated without padding, so
//! Burn's [`BatchNorm`](burn::nn::BatchNorm) applied to `[N, C]` already averages over the
//! live edges of the whole batch (the original included zero padding; this does not).

use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;

use crate::error::NnError;
use crate::segments::RowSegments;

/// Configuration of a [`MeshGroupNorm`].
#[derive(Config, Debug)]
pub struct MeshGroupNormConfig {
    /// Number of groups (the reference uses 16).
    pub num_groups: usize,
    /// Number of channels; must be divisible by `num_groups`.
    pub num_channels: usize,
    /// Added to the variance.
    #[config(default = 1e-5)]
    pub epsilon: f64,
}

impl MeshGroupNormConfig {
    /// Creates the layer (scale 1, shift 0).
    ///
    /// # Errors
    /// [`NnError::Groups`] if the channels are not divisible into the groups.
    pub fn init(&self, device: &Device) -> Result<MeshGroupNorm, NnError> {
        if self.num_groups == 0 || !self.num_channels.is_multiple_of(self.num_groups) {
            return Err(NnError::Groups {
                channels: self.num_channels,
                groups: self.num_groups,
            });
        }
        Ok(MeshGroupNorm {
            gamma: Initializer::Ones.init([self.num_channels], device),
            beta: Initializer::Zeros.init([self.num_channels], device),
            num_groups: self.num_groups,
            epsilon: self.epsilon,
        })
    }
}

/// Group normalisation whose statistics are taken per mesh, over that mesh's own edges and
/// the channels of each group (as `GroupNorm` on one unpadded `[1, C, E_m]` mesh).
///
/// The output of a mesh therefore does not depend on the other meshes of its batch.
#[derive(Module, Debug)]
pub struct MeshGroupNorm {
    /// Per-channel scale `[C]`.
    pub gamma: Param<Tensor<1>>,
    /// Per-channel shift `[C]`.
    pub beta: Param<Tensor<1>>,
    /// Number of groups.
    pub num_groups: usize,
    /// Added to the variance.
    pub epsilon: f64,
}

impl MeshGroupNorm {
    /// Normalises every (mesh, group) block to zero mean and unit variance, then scales and
    /// shifts per channel. Variance is the biased (population) one, computed in two passes.
    ///
    /// # Shapes
    /// - `x`: `[N, C]`
    /// - `segments`: the meshes of the `N` rows
    /// - output: `[N, C]`
    ///
    /// # Panics
    /// If `x` does not have `C` channels or `segments.num_rows()` rows.
    #[must_use]
    pub fn forward(&self, x: Tensor<2>, segments: &RowSegments) -> Tensor<2> {
        let [n, c] = x.dims();
        assert_eq!(c, self.gamma.dims()[0], "MeshGroupNorm: channels of x");
        assert_eq!(n, segments.num_rows(), "MeshGroupNorm: rows of x");
        let g = self.num_groups;
        let cg = c / g;
        let scale = 1.0 / cg as f64;
        let xg = x.reshape([n, g, cg]);
        let row_mean = xg.clone().sum_dim(2).reshape([n, g]);
        let mean = segments.mean(row_mean).mul_scalar(scale);
        let centred = xg - segments.broadcast(mean).reshape([n, g, 1]);
        let row_sq = (centred.clone() * centred.clone())
            .sum_dim(2)
            .reshape([n, g]);
        let var = segments.mean(row_sq).mul_scalar(scale);
        let inv_std = var.add_scalar(self.epsilon).sqrt().recip();
        let normed = (centred * segments.broadcast(inv_std).reshape([n, g, 1])).reshape([n, c]);
        normed * self.gamma.val().unsqueeze_dim(0) + self.beta.val().unsqueeze_dim(0)
    }
}
