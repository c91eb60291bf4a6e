//! MeshConv: the edge convolution over a quad mesh's six-neighbour stencil.

use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;

use crate::stencil::StencilBatch;

/// Configuration of a [`MeshConv`].
#[derive(Config, Debug)]
pub struct MeshConvConfig {
    /// Input channels `C_in`.
    pub channels_in: usize,
    /// Output channels `C_out`.
    pub channels_out: usize,
    /// Whether to add a bias.
    #[config(default = true)]
    pub bias: bool,
    /// Weight initialiser. The default is the reference's `N(0, 0.02)` (MeshCNN
    /// `init_type = normal`, `init_gain = 0.02`); `Initializer::XavierNormal { gain: 1.0 }`
    /// uses fan-in `7 C_in` and fan-out `C_out`. The bias starts at 0 as in the reference.
    #[config(default = "Initializer::Normal { mean: 0.0, std: 0.02 }")]
    pub initializer: Initializer,
}

impl MeshConvConfig {
    /// Creates the layer on `device`.
    #[must_use]
    pub fn init(&self, device: &Device) -> MeshConv {
        let k = 7 * self.channels_in;
        let weight = self.initializer.init_with(
            [k, self.channels_out],
            Some(k),
            Some(self.channels_out),
            device,
        );
        let bias = self
            .bias
            .then(|| Initializer::Zeros.init([self.channels_out], device));
        MeshConv { weight, bias }
    }
}

/// Mesh convolution (QuadMeshCNN eq. 8-9).
///
/// For every edge `e` with neighbours `(a, b, c, d, f, g)` it forms the order-invariant stack
/// `[e, a+d, b+f, c+g, |a-d|, |b-f|, |c-g|]` (`7 C_in` values) and applies one linear map
/// `[7 C_in, C_out]` plus a bias. Missing neighbours read as zero rows.
///
/// The computation never materialises the `[N, 7 C_in]` stack: it gathers the neighbour
/// rows with two `select`s into `p = (a, b, c)` and `q = (d, f, g)` (`[N, 3 C_in]` each)
/// and sums three products `x W_e + (p + q) W_s + |p - q| W_d`, where
/// `W_e, W_s, W_d` are the row blocks of the weight.
#[derive(Module, Debug)]
pub struct MeshConv {
    /// Weight `[7 C_in, C_out]`, row blocks in the order of the stack above.
    pub weight: Param<Tensor<2>>,
    /// Bias `[C_out]`.
    pub bias: Option<Param<Tensor<1>>>,
}

impl MeshConv {
    /// Input channels.
    #[must_use]
    pub fn channels_in(&self) -> usize {
        self.weight.dims()[0] / 7
    }

    /// Output channels.
    #[must_use]
    pub fn channels_out(&self) -> usize {
        self.weight.dims()[1]
    }

    /// Applies the convolution.
    ///
    /// # Shapes
    /// - `x`: `[N, C_in]`, the concatenated edge features of the batch
    /// - `stencil`: gather index of the same `N` rows
    /// - output: `[N, C_out]`
    ///
    /// # Panics
    /// If `x` does not have `stencil.num_rows()` rows or `C_in` columns.
    #[must_use]
    pub fn forward(&self, x: Tensor<2>, stencil: &StencilBatch) -> Tensor<2> {
        let [n, c] = x.dims();
        assert_eq!(n, stencil.num_rows(), "MeshConv: rows of x vs stencil");
        assert_eq!(c, self.channels_in(), "MeshConv: channels of x");
        let (p, q) = gather_pq(x.clone(), stencil);
        let w = self.weight.val();
        let co = self.channels_out();
        let w_e = w.clone().slice([0..c, 0..co]);
        let w_s = w.clone().slice([c..4 * c, 0..co]);
        let w_d = w.slice([4 * c..7 * c, 0..co]);
        let sum = p.clone() + q.clone();
        let diff = (p - q).abs();
        let y = x.matmul(w_e) + sum.matmul(w_s) + diff.matmul(w_d);
        self.add_bias(y)
    }

    /// The same convolution through the explicit `[N, 7 C_in]` stack and one matrix product
    /// (slower; kept for benchmarks and as a readable reference).
    ///
    /// # Shapes
    /// As [`MeshConv::forward`].
    ///
    /// # Panics
    /// As [`MeshConv::forward`].
    #[must_use]
    pub fn forward_stacked(&self, x: Tensor<2>, stencil: &StencilBatch) -> Tensor<2> {
        let [n, c] = x.dims();
        assert_eq!(n, stencil.num_rows(), "MeshConv: rows of x vs stencil");
        assert_eq!(c, self.channels_in(), "MeshConv: channels of x");
        let (p, q) = gather_pq(x.clone(), stencil);
        let stack = Tensor::cat(vec![x, p.clone() + q.clone(), (p - q).abs()], 1);
        self.add_bias(stack.matmul(self.weight.val()))
    }

    fn add_bias(&self, y: Tensor<2>) -> Tensor<2> {
        match &self.bias {
            Some(b) => y + b.val().unsqueeze_dim(0),
            None => y,
        }
    }
}

/// Gathers `p = (a, b, c)` and `q = (d, f, g)` neighbour rows, each `[N, 3 C]`, with two
/// `select`s (their backward is two scatter-adds; no slicing of a `[N, 6 C]` block).
fn gather_pq(x: Tensor<2>, stencil: &StencilBatch) -> (Tensor<2>, Tensor<2>) {
    let [n, c] = x.dims();
    let device = x.device();
    let padded = Tensor::cat(vec![x, Tensor::zeros([1, c], &device)], 0);
    let p = padded
        .clone()
        .select(0, stencil.gather_p().clone())
        .reshape([n, 3 * c]);
    let q = padded
        .select(0, stencil.gather_q().clone())
        .reshape([n, 3 * c]);
    (p, q)
}
