//! A training step and a validation step, in the shape of burn-train's `TrainStep` and
//! `ValidStep`: a trait with one `fn step(&self, item) -> output`, implemented by what holds
//! the model. Both run the one forward pass of [`Model::forward`].

use burn::nn::loss::CrossEntropyLoss;
use burn::optim::GradientsParams;
use burn::prelude::*;

use crate::error::TrainError;
use crate::model::{Forward, Model};
use crate::prep::Variant;

/// One step of training: a batch in, gradients and the step's figures out.
pub trait TrainStep<I, O> {
    /// Runs the step.
    fn step(&self, item: I) -> O;
}

/// One step of validation: a batch in, the model's output on it out.
pub trait ValidStep<I, O> {
    /// Runs the step.
    fn step(&self, item: I) -> O;
}

/// The items of one batch: each a variant and its class.
pub type Items<'a> = [(&'a Variant, usize)];

/// A training batch: its items, the 1-based epoch (for the divergence error) and the
/// step's dropout seed.
pub struct TrainBatch<'a> {
    /// The batch's variants and classes.
    pub items: Vec<(&'a Variant, usize)>,
    /// The epoch, 1-based.
    pub epoch: usize,
    /// Seed of the head's dropout masks in this step.
    pub dropout_seed: u64,
}

/// What a training step gives.
pub struct TrainOutput {
    /// The gradients of the training loss.
    pub grads: GradientsParams,
    /// The training loss of the batch (mean over its samples).
    pub loss: f32,
    /// Samples in the batch (meshes, or edges for segmentation).
    pub samples: usize,
    /// Samples predicted right.
    pub right: usize,
}

/// A model being trained, with its training loss (`optim.label_smoothing`) and the autodiff
/// device it lives on.
pub struct Learner<'a> {
    /// The model (its net on `device`).
    pub model: &'a Model,
    /// The training loss.
    pub loss: &'a CrossEntropyLoss,
    /// The autodiff device.
    pub device: &'a Device,
}

impl TrainStep<TrainBatch<'_>, Result<TrainOutput, TrainError>> for Learner<'_> {
    /// Forward with dropout, the training loss (refused when not finite), the predictions and
    /// the backward pass.
    fn step(&self, batch: TrainBatch<'_>) -> Result<TrainOutput, TrainError> {
        let forward = self
            .model
            .forward(&batch.items, Some(batch.dropout_seed), self.device)?;
        let loss = self.loss.forward(forward.logits.clone(), forward.targets());
        let value: f32 = loss.clone().into_scalar();
        if !value.is_finite() {
            return Err(TrainError::Diverged { epoch: batch.epoch });
        }
        let right = forward
            .predictions()
            .iter()
            .zip(&forward.target_values)
            .filter(|(p, t)| p == t)
            .count();
        let grads = GradientsParams::from_grads(loss.backward(), &self.model.net);
        Ok(TrainOutput {
            grads,
            loss: value,
            samples: forward.target_values.len(),
            right,
        })
    }
}

/// A model evaluated on a plain (non-autodiff) device: its batch norms use their running
/// statistics, so a mesh's output does not depend on its batch partners.
pub struct Evaluator<'a> {
    /// The model (its net on `device`).
    pub model: &'a Model,
    /// The plain device.
    pub device: &'a Device,
}

impl<'a> ValidStep<&Items<'a>, Result<Forward, TrainError>> for Evaluator<'_> {
    /// The forward pass without dropout.
    fn step(&self, items: &Items<'a>) -> Result<Forward, TrainError> {
        self.model.forward(items, None, self.device)
    }
}
