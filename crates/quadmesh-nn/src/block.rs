//! The residual MeshConv block of the reference (MeshCNN `MResConv` with one skip).

use burn::nn::{BatchNorm, BatchNormConfig, Initializer};
use burn::prelude::*;
use burn::tensor::activation::relu;

use crate::conv::{MeshConv, MeshConvConfig};
use crate::stencil::StencilBatch;

/// Configuration of a [`ResidualConv`].
#[derive(Config, Debug)]
pub struct ResidualConvConfig {
    /// Input channels.
    pub channels_in: usize,
    /// Output channels.
    pub channels_out: usize,
    /// Weight initialiser of both convolutions (see [`MeshConvConfig::initializer`]).
    #[config(default = "Initializer::Normal { mean: 0.0, std: 0.02 }")]
    pub initializer: Initializer,
}

impl ResidualConvConfig {
    /// Creates the block on `device`.
    #[must_use]
    pub fn init(&self, device: &Device) -> ResidualConv {
        let conv = |cin, cout| {
            MeshConvConfig::new(cin, cout)
                .with_initializer(self.initializer.clone())
                .init(device)
        };
        ResidualConv {
            conv0: conv(self.channels_in, self.channels_out),
            bn: BatchNormConfig::new(self.channels_out).init(device),
            conv1: conv(self.channels_out, self.channels_out),
        }
    }
}

/// `x1 = conv0(x); y = relu(conv1(BN(relu(x1))) + x1)`.
///
/// The batch norm is Burn's, over all `N` rows of the batch (all live edges); in training
/// (autodiff device) it uses batch statistics, otherwise its running statistics.
#[derive(Module, Debug)]
pub struct ResidualConv {
    /// First convolution `C_in -> C_out`.
    pub conv0: MeshConv,
    /// Batch norm between the two convolutions.
    pub bn: BatchNorm,
    /// Second convolution `C_out -> C_out`.
    pub conv1: MeshConv,
}

impl ResidualConv {
    /// Applies the block.
    ///
    /// # Shapes
    /// - `x`: `[N, C_in]`
    /// - output: `[N, C_out]`
    ///
    /// # Panics
    /// As [`MeshConv::forward`].
    #[must_use]
    pub fn forward(&self, x: Tensor<2>, stencil: &StencilBatch) -> Tensor<2> {
        let x1 = self.conv0.forward(x, stencil);
        let h = self.bn.forward(relu(x1.clone()));
        let h = self.conv1.forward(h, stencil);
        relu(h + x1)
    }
}
