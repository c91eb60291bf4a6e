//! The QuadMeshCNN classification network.

use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::TensorData;
use burn::tensor::activation::relu;

use crate::block::{ResidualConv, ResidualConvConfig};
use crate::error::NnError;
use crate::norm::{MeshGroupNorm, MeshGroupNormConfig};
use crate::pool::{MeshPool, PoolTopology};
use crate::segments::RowSegments;
use crate::stencil::StencilBatch;

/// What the classifier's head reads of the convolution levels.
#[derive(Config, Debug, Copy, PartialEq, Eq)]
pub enum Readout {
    /// The paper's: the per-mesh mean of the last level's pooled edges.
    Last,
    /// The per-mesh mean of every level's edges before its pooling, and of the last level's
    /// pooled edges, concatenated (`sum(channels) + channels[last]` inputs): the head also
    /// sees the fine levels that pooling summarises.
    Levels,
    /// [`Readout::Levels`] with each mean followed by the per-mesh maximum of the same
    /// rows (twice the inputs).
    LevelsMax,
}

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
    /// Dropout probability on the head's two inputs (the pooled features and the hidden
    /// layer) while training; 0 (the paper's network) leaves the head as it is.
    #[config(default = 0.0)]
    pub dropout: f64,
    /// What the head reads (the paper: [`Readout::Last`]).
    #[config(default = "Readout::Last")]
    pub readout: Readout,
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
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(NnError::Config("classifier dropout must be in [0, 1)"));
        }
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
        let read = match self.readout {
            Readout::Last => cin,
            Readout::Levels => self.channels.iter().sum::<usize>() + cin,
            Readout::LevelsMax => 2 * (self.channels.iter().sum::<usize>() + cin),
        };
        Ok(MeshClassifier {
            blocks,
            norms,
            fc1: linear(read, self.fc_hidden),
            fc2: linear(self.fc_hidden, self.num_classes),
            dropout: self.dropout,
            readout: self.readout,
            pool_targets: self.pool_targets.clone(),
            input_channels: self.input_channels,
        })
    }
}

/// MeshCNN classifier for quad meshes: per level a [`ResidualConv`], a per-mesh group norm,
/// ReLU and a [`MeshPool`]; then a per-mesh global average over live edges (of the last
/// level, or of every level: [`Readout`]), `FC + ReLU`, `FC` (with optional dropout before
/// each `FC` in [`MeshClassifier::forward_train`]).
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
    /// Dropout probability on the inputs of `fc1` and `fc2` in [`Self::forward_train`].
    #[module(skip)]
    pub dropout: f64,
    /// What the head reads.
    #[module(skip)]
    pub readout: Readout,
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
        self.forward_inner(x, stencils, topology, None)
    }

    /// [`Self::forward`] for a training step: with `dropout > 0` each input of `fc1` and
    /// `fc2` is zeroed with that probability and the rest scaled by `1 / (1 - dropout)`.
    /// The masks come from `seed` alone (not from the backend's process-wide generator), so
    /// a step is reproducible, also when several trainings share a process or a run resumes.
    ///
    /// # Errors
    /// As [`Self::forward`].
    pub fn forward_train(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
        seed: u64,
    ) -> Result<Tensor<2>, NnError> {
        self.forward_inner(x, stencils, topology, Some(seed))
    }

    fn forward_inner(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
        seed: Option<u64>,
    ) -> Result<Tensor<2>, NnError> {
        check_input(&x, stencils, self.input_channels)?;
        let mut x = x;
        let mut st = stencils.clone();
        let mut reads = Vec::new();
        for (layer, ((block, norm), &target)) in self
            .blocks
            .iter()
            .zip(&self.norms)
            .zip(&self.pool_targets)
            .enumerate()
        {
            x = block.forward(x, &st);
            x = relu(norm.forward(x, st.segments()));
            if self.readout != Readout::Last {
                self.read(&x, st.segments(), &mut reads);
            }
            let out = MeshPool { target, layer }.forward(x, &st, topology)?;
            x = out.x;
            st = out.stencils;
        }
        self.read(&x, st.segments(), &mut reads);
        let pooled = if reads.len() == 1 {
            reads.remove(0)
        } else {
            Tensor::cat(reads, 1)
        };
        let mut masks = seed
            .filter(|_| self.dropout > 0.0)
            .map(|s| DropoutMasks::new(s, self.dropout));
        let mut drop = |t: Tensor<2>| match masks.as_mut() {
            Some(m) => m.apply(t),
            None => t,
        };
        let hidden = relu(self.fc1.forward(drop(pooled)));
        Ok(self.fc2.forward(drop(hidden)))
    }

    /// Appends the per-mesh mean of `x` (`[B, C]`) to `reads`, and with
    /// [`Readout::LevelsMax`] the per-mesh maximum (0 for a mesh without rows).
    fn read(&self, x: &Tensor<2>, segments: &RowSegments, reads: &mut Vec<Tensor<2>>) {
        reads.push(segments.mean(x.clone()));
        if self.readout == Readout::LevelsMax {
            let [_, c] = x.dims();
            let rows: Vec<Tensor<2>> = (0..segments.num_segments())
                .map(|m| {
                    let r = segments.range(m);
                    if r.is_empty() {
                        Tensor::zeros([1, c], &x.device())
                    } else {
                        x.clone().slice(r).max_dim(0)
                    }
                })
                .collect();
            reads.push(Tensor::cat(rows, 0));
        }
    }
}

/// Inverted-dropout masks drawn from a seed (SplitMix64).
struct DropoutMasks {
    state: u64,
    keep: f64,
}

impl DropoutMasks {
    fn new(seed: u64, p: f64) -> Self {
        Self {
            state: seed,
            keep: 1.0 - p,
        }
    }

    fn next_unit(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn apply(&mut self, t: Tensor<2>) -> Tensor<2> {
        let [rows, cols] = t.dims();
        let scale = (1.0 / self.keep) as f32;
        let mask: Vec<f32> = (0..rows * cols)
            .map(|_| {
                if self.next_unit() < self.keep {
                    scale
                } else {
                    0.0
                }
            })
            .collect();
        let mask = Tensor::<2>::from_data(TensorData::new(mask, [rows, cols]), &t.device());
        t * mask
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
