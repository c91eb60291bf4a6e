//! The MeshCNN U-Net for per-edge segmentation.

use burn::nn::Initializer;
use burn::prelude::*;
use burn::tensor::activation::relu;

use crate::block::{ResidualConv, ResidualConvConfig};
use crate::classifier::check_input;
use crate::conv::{MeshConv, MeshConvConfig};
use crate::error::NnError;
use crate::norm::{MeshGroupNorm, MeshGroupNormConfig};
use crate::pool::{MeshPool, PoolPlan, PoolTopology};
use crate::stencil::StencilBatch;

/// Configuration of a [`MeshSegmenter`]; defaults follow MeshCNN's segmentation setup.
#[derive(Config, Debug)]
pub struct MeshSegmenterConfig {
    /// Number of per-edge classes.
    pub num_classes: usize,
    /// Input features per edge.
    #[config(default = 7)]
    pub input_channels: usize,
    /// Channels of each encoder level (`L` levels).
    #[config(default = "vec![32, 64, 128, 256]")]
    pub channels: Vec<usize>,
    /// Pool targets between levels (`L - 1` entries).
    #[config(default = "vec![1800, 1350, 600]")]
    pub pool_targets: Vec<usize>,
    /// Groups of every group norm.
    #[config(default = 16)]
    pub norm_groups: usize,
    /// Initialiser of every weight.
    #[config(default = "Initializer::Normal { mean: 0.0, std: 0.02 }")]
    pub initializer: Initializer,
}

impl MeshSegmenterConfig {
    /// Creates the network on `device`.
    ///
    /// # Errors
    /// [`NnError::Config`] if there are no levels or not `L - 1` pool targets,
    /// [`NnError::Groups`] if some channels are not divisible by `norm_groups`.
    pub fn init(&self, device: &Device) -> Result<MeshSegmenter, NnError> {
        let levels = self.channels.len();
        if levels == 0 {
            return Err(NnError::Config("segmenter needs at least one level"));
        }
        if self.pool_targets.len() + 1 != levels {
            return Err(NnError::Config(
                "segmenter needs one pool target between each pair of levels",
            ));
        }
        let res = |i, o| {
            ResidualConvConfig::new(i, o)
                .with_initializer(self.initializer.clone())
                .init(device)
        };
        let conv = |i, o| {
            MeshConvConfig::new(i, o)
                .with_initializer(self.initializer.clone())
                .init(device)
        };
        let norm = |c| MeshGroupNormConfig::new(self.norm_groups, c).init(device);
        let mut down = Vec::new();
        let mut down_norms = Vec::new();
        let mut cin = self.input_channels;
        for &c in &self.channels {
            down.push(res(cin, c));
            down_norms.push(norm(c)?);
            cin = c;
        }
        let mut up = Vec::new();
        let mut merge = Vec::new();
        let mut up_norms = Vec::new();
        for k in (0..levels - 1).rev() {
            let c = self.channels[k];
            up.push(conv(self.channels[k + 1], c));
            merge.push(res(2 * c, c));
            up_norms.push(norm(c)?);
        }
        Ok(MeshSegmenter {
            down,
            down_norms,
            up,
            merge,
            up_norms,
            head: conv(self.channels[0], self.num_classes),
            pool_targets: self.pool_targets.clone(),
            input_channels: self.input_channels,
        })
    }
}

/// MeshCNN-style encoder-decoder producing per-edge class scores.
///
/// Encoder level `k`: [`ResidualConv`] to `channels[k]`, group norm, ReLU (kept as the skip),
/// then [`MeshPool`] to `pool_targets[k]` (all but the last level). Decoder, from the deepest
/// level up: [`MeshConv`] to `channels[k]` on the coarse mesh, unpool with level `k`'s
/// [`PoolPlan`], concatenate the skip (`2 channels[k]`), [`ResidualConv`] back to
/// `channels[k]`, group norm, ReLU. A final [`MeshConv`] gives the scores.
#[derive(Module, Debug)]
pub struct MeshSegmenter {
    /// Encoder blocks, one per level.
    pub down: Vec<ResidualConv>,
    /// Encoder group norms.
    pub down_norms: Vec<MeshGroupNorm>,
    /// Decoder convolutions on the coarse mesh, deepest first.
    pub up: Vec<MeshConv>,
    /// Decoder blocks after the skip concatenation, deepest first.
    pub merge: Vec<ResidualConv>,
    /// Decoder group norms, deepest first.
    pub up_norms: Vec<MeshGroupNorm>,
    /// Output convolution to class scores.
    pub head: MeshConv,
    /// Pool targets between levels.
    #[module(skip)]
    pub pool_targets: Vec<usize>,
    /// Input features per edge.
    pub input_channels: usize,
}

impl MeshSegmenter {
    /// Per-edge class scores for a batch of meshes.
    ///
    /// # Shapes
    /// - `x`: `[N, input_channels]`
    /// - `stencils`: the meshes' stencils (`N` rows)
    /// - output: `[N, num_classes]`, rows in the order of `x`
    ///
    /// # Errors
    /// As [`MeshClassifier::forward`](crate::MeshClassifier::forward).
    pub fn forward(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
    ) -> Result<Tensor<2>, NnError> {
        check_input(&x, stencils, self.input_channels)?;
        let levels = self.down.len();
        let mut x = x;
        let mut st = vec![stencils.clone()];
        let mut skips = Vec::with_capacity(levels);
        let mut plans: Vec<PoolPlan> = Vec::with_capacity(levels);
        for (k, (block, norm)) in self.down.iter().zip(&self.down_norms).enumerate() {
            let cur = &st[k];
            x = block.forward(x, cur);
            x = relu(norm.forward(x, cur.segments()));
            if let Some(&target) = self.pool_targets.get(k) {
                skips.push(x.clone());
                let out = MeshPool { target, layer: k }.forward(x, cur, topology)?;
                x = out.x;
                st.push(out.stencils);
                plans.push(out.plan);
            }
        }
        for (j, ((up, merge), norm)) in self
            .up
            .iter()
            .zip(&self.merge)
            .zip(&self.up_norms)
            .enumerate()
        {
            let k = levels - 2 - j;
            x = up.forward(x, &st[k + 1]);
            x = plans[k].unpool(x);
            x = Tensor::cat(vec![x, skips[k].clone()], 1);
            x = merge.forward(x, &st[k]);
            x = relu(norm.forward(x, st[k].segments()));
        }
        Ok(self.head.forward(x, &st[0]))
    }
}
