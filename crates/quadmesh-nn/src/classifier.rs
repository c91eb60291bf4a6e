//! The QuadMeshCNN classification network.

use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

use crate::block::{ResidualConv, ResidualConvConfig};
use crate::error::NnError;
use crate::norm::{MeshGroupNorm, MeshGroupNormConfig};
use crate::pool::{MeshPool, PoolTopology};
use crate::stencil::StencilBatch;

/// Configuration of a [`MeshClassifier`]; the defaults are the paper's (table 2).
#[derive(Config, Debug)]
pub struct MeshClassifierConfig {
    /// Number of classes.
    pub num_classes: usize,
    /// Input features per edge.
    #[config(default = 7)]
    pub input_channels: usize,
    /// Output channels of each level's residual block.
    #[config(default = "vec![64, 128, 256, 256]")]
    pub channels: Vec<usize>,
    /// Target edges per mesh after each level's pooling (one per level).
    #[config(default = "vec![1100, 900, 600, 400]")]
    pub pool_targets: Vec<usize>,
    /// Hidden width of the fully connected head.
    #[config(default = 100)]
    pub fc_hidden: usize,
    /// Groups of the per-level group norm.
    #[config(default = 16)]
    pub norm_groups: usize,
    /// Initialiser of every weight (reference: `N(0, 0.02)`; biases start at 0).
    #[config(default = "Initializer::Normal { mean: 0.0, std: 0.02 }")]
    pub initializer: Initializer,
}

impl MeshClassifierConfig {
    /// Creates the network on `device`.
    ///
    /// # Errors
    /// [`NnError::Config`] if there are no levels or `pool_targets` does not have one entry
    /// per level, [`NnError::Groups`] if a level's channels are not divisible by
    /// `norm_groups`.
    pub fn init(&self, device: &Device) -> Result<MeshClassifier, NnError> {
        if self.channels.is_empty() {
            return Err(NnError::Config("classifier needs at least one level"));
        }
        if self.pool_targets.len() != self.channels.len() {
            return Err(NnError::Config(
                "classifier needs one pool target per level",
            ));
        }
        let mut blocks = Vec::new();
        let mut norms = Vec::new();
        let mut cin = self.input_channels;
        for &c in &self.channels {
            blocks.push(
                ResidualConvConfig::new(cin, c)
                    .with_initializer(self.initializer.clone())
                    .init(device),
            );
            norms.push(MeshGroupNormConfig::new(self.norm_groups, c).init(device)?);
            cin = c;
        }
        let linear = |i, o| {
            LinearConfig::new(i, o)
                .with_initializer(self.initializer.clone())
                .init(device)
        };
        Ok(MeshClassifier {
            blocks,
            norms,
            fc1: linear(cin, self.fc_hidden),
            fc2: linear(self.fc_hidden, self.num_classes),
            pool_targets: self.pool_targets.clone(),
            input_channels: self.input_channels,
        })
    }
}

/// MeshCNN classifier for quad meshes: per level a [`ResidualConv`], a per-mesh group norm,
/// ReLU and a [`MeshPool`]; then a per-mesh global average over live edges, `FC + ReLU`, `FC`.
#[derive(Module, Debug)]
pub struct MeshClassifier {
    /// Residual convolution blocks, one per level.
    pub blocks: Vec<ResidualConv>,
    /// Group norms, one per level.
    pub norms: Vec<MeshGroupNorm>,
    /// First fully connected layer.
    pub fc1: Linear,
    /// Output layer.
    pub fc2: Linear,
    /// Pool targets, one per level.
    #[module(skip)]
    pub pool_targets: Vec<usize>,
    /// Input features per edge.
    pub input_channels: usize,
}

impl MeshClassifier {
    /// Classifies a batch of meshes.
    ///
    /// `topology` is asked, at each level `l`, to pool every mesh towards `pool_targets[l]`.
    ///
    /// # Shapes
    /// - `x`: `[N, input_channels]`, the concatenated edge features of `B` meshes
    /// - `stencils`: the `B` meshes' stencils (`N` rows)
    /// - output: logits `[B, num_classes]`
    ///
    /// # Errors
    /// [`NnError::RowCount`] / [`NnError::ChannelCount`] if `x` does not fit, and the
    /// errors of [`MeshPool::forward`].
    pub fn forward(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
    ) -> Result<Tensor<2>, NnError> {
        check_input(&x, stencils, self.input_channels)?;
        let mut x = x;
        let mut st = stencils.clone();
        for (layer, ((block, norm), &target)) in self
            .blocks
            .iter()
            .zip(&self.norms)
            .zip(&self.pool_targets)
            .enumerate()
        {
            x = block.forward(x, &st);
            x = relu(norm.forward(x, st.segments()));
            let out = MeshPool { target, layer }.forward(x, &st, topology)?;
            x = out.x;
            st = out.stencils;
        }
        let pooled = st.segments().mean(x);
        Ok(self.fc2.forward(relu(self.fc1.forward(pooled))))
    }
}

pub(crate) fn check_input(
    x: &Tensor<2>,
    stencils: &StencilBatch,
    channels: usize,
) -> Result<(), NnError> {
    let [n, c] = x.dims();
    if n != stencils.num_rows() {
        return Err(NnError::RowCount {
            what: "features",
            expected: stencils.num_rows(),
            found: n,
        });
    }
    if c != channels {
        return Err(NnError::ChannelCount {
            what: "features",
            expected: channels,
            found: c,
        });
    }
    Ok(())
}
