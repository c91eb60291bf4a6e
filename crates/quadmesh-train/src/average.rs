//! Tail averaging of a network's weights (`optim.average_last`).
//!
//! The running mean of the weights at the end of each of a run's last epochs. Adam at a small,
//! decaying learning rate still moves the weights from epoch to epoch, and on a small test set
//! the accuracy of single epochs scatters by a few points (a mesh or two on either side of a
//! decision boundary); the mean of the last epochs' weights is one deterministic model of the
//! whole tail instead. It is chosen before training by the config, never by a test score.
//!
//! The mean is kept as one `Vec<f32>` per float parameter in the module's visiting order,
//! which [`WeightAverage::apply`] walks again in the same order; no parameter ids are needed,
//! so a mean read back from a checkpoint fits the network it is applied to. Running batch-norm
//! statistics are buffers, not parameters: with `model.norm_groups` batch norm they stay the
//! last epoch's (the group norms of the shipped configs have none).

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Tensor, TensorData};

use crate::model::Net;

/// The running mean of the weights added so far.
#[derive(Clone, Debug, Default)]
pub struct WeightAverage {
    mean: Vec<Vec<f32>>,
    count: usize,
}

struct Collect(Vec<Vec<f32>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let values = param.val().into_data().convert::<f32>();
        self.0.push(values.try_to_vec::<f32>().unwrap_or_default());
    }
}

struct Replace<'a> {
    mean: &'a [Vec<f32>],
    next: usize,
}

impl ModuleMapper for Replace<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(values) = self.mean.get(self.next) else {
            return param;
        };
        self.next += 1;
        param.map(|t| {
            let shape = t.shape();
            if values.len() != shape.num_elements() {
                return t;
            }
            let device = t.device();
            Tensor::from_data(TensorData::new(values.clone(), shape), &device)
        })
    }
}

impl WeightAverage {
    /// An empty mean.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// How many weight sets the mean holds.
    #[must_use]
    pub fn count(&self) -> usize {
        self.count
    }

    /// The mean of one weight set (`count` taken as given, as when read from a checkpoint
    /// written after `count` epochs of averaging).
    #[must_use]
    pub fn from_net(net: &Net, count: usize) -> Self {
        let mut c = Collect(Vec::new());
        net.visit(&mut c);
        Self { mean: c.0, count }
    }

    /// Adds `net`'s weights: `mean += (w - mean) / count`.
    pub fn add(&mut self, net: &Net) {
        let mut c = Collect(Vec::new());
        net.visit(&mut c);
        let fits = self.mean.len() == c.0.len()
            && self.mean.iter().zip(&c.0).all(|(m, w)| m.len() == w.len());
        if self.count == 0 || !fits {
            self.mean = c.0;
            self.count = 1;
            return;
        }
        self.count += 1;
        let k = 1.0 / self.count as f32;
        for (m, w) in self.mean.iter_mut().zip(&c.0) {
            for (a, b) in m.iter_mut().zip(w) {
                *a += (b - *a) * k;
            }
        }
    }

    /// `net` with its float parameters replaced by the mean (unchanged if the mean is empty).
    #[must_use]
    pub fn apply(&self, net: Net) -> Net {
        if self.count == 0 {
            return net;
        }
        net.map(&mut Replace {
            mean: &self.mean,
            next: 0,
        })
    }
}
