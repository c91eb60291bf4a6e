//! Rows of a concatenated batch, grouped by mesh.

use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;

/// Which rows of a concatenated `[N, C]` batch belong to which mesh.
///
/// Mesh `m` owns rows `offsets[m]..offsets[m + 1]`. Besides the CPU offsets this holds the
/// row-to-mesh index and the reciprocal row counts on the device, so that segmented sums and
/// means (per-mesh group norm, global average) cost one scatter-add and one gather.
#[derive(Debug, Clone)]
pub struct RowSegments {
    offsets: Vec<usize>,
    row_segment: Tensor<1, Int>,
    inv_counts: Tensor<2>,
}

impl RowSegments {
    /// Builds the segments of meshes with `counts[m]` rows each, in order.
    #[must_use]
    pub fn from_counts(counts: &[usize], device: &Device) -> Self {
        let mut offsets = Vec::with_capacity(counts.len() + 1);
        offsets.push(0);
        let mut row_segment = Vec::with_capacity(counts.iter().sum());
        for (m, &n) in counts.iter().enumerate() {
            let last = offsets.last().copied().unwrap_or(0);
            offsets.push(last + n);
            row_segment.extend(std::iter::repeat_n(m as i64, n));
        }
        let inv: Vec<f32> = counts
            .iter()
            .map(|&n| if n == 0 { 0.0 } else { 1.0 / n as f32 })
            .collect();
        let n_rows = row_segment.len();
        Self {
            offsets,
            row_segment: Tensor::from_data(TensorData::new(row_segment, [n_rows]), device),
            inv_counts: Tensor::from_data(TensorData::new(inv, [counts.len(), 1]), device),
        }
    }

    /// Number of meshes.
    #[must_use]
    pub fn num_segments(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Total number of rows `N`.
    #[must_use]
    pub fn num_rows(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Row offsets, `num_segments() + 1` entries starting at 0.
    #[must_use]
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// Row range of mesh `m`.
    ///
    /// # Panics
    /// If `m >= num_segments()`.
    #[must_use]
    pub fn range(&self, m: usize) -> std::ops::Range<usize> {
        self.offsets[m]..self.offsets[m + 1]
    }

    /// Rows per mesh.
    #[must_use]
    pub fn counts(&self) -> Vec<usize> {
        self.offsets.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// The mesh of each row, `[N]`, on the device.
    #[must_use]
    pub fn row_segment(&self) -> &Tensor<1, Int> {
        &self.row_segment
    }

    /// Per-mesh sum of rows.
    ///
    /// # Shapes
    /// - `x`: `[N, K]`
    /// - output: `[B, K]`
    #[must_use]
    pub fn sum(&self, x: Tensor<2>) -> Tensor<2> {
        let [_, k] = x.dims();
        let zeros = Tensor::zeros([self.num_segments(), k], &x.device());
        zeros.select_assign(0, self.row_segment.clone(), x, IndexingUpdateOp::Add)
    }

    /// Per-mesh mean of rows (0 for a mesh without rows): the global average pool.
    ///
    /// # Shapes
    /// - `x`: `[N, K]`
    /// - output: `[B, K]`
    #[must_use]
    pub fn mean(&self, x: Tensor<2>) -> Tensor<2> {
        self.sum(x) * self.inv_counts.clone()
    }

    /// Repeats each mesh's row of `s` over that mesh's rows.
    ///
    /// # Shapes
    /// - `s`: `[B, K]`
    /// - output: `[N, K]`
    #[must_use]
    pub fn broadcast(&self, s: Tensor<2>) -> Tensor<2> {
        s.select(0, self.row_segment.clone())
    }
}
