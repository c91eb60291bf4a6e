//! Batch-level neighbour gather index.

use burn::prelude::*;

use crate::error::NnError;
use crate::segments::RowSegments;

/// Number of neighbours per edge in a stencil: `(a, b, c, d, f, g)`.
pub const STENCIL_WIDTH: usize = 6;

/// The neighbour stencils of a batch of meshes, as one gather index over concatenated rows.
///
/// Built once per batch (and once per pooling level) from per-mesh `E x 6` stencils, and
/// shared by every [`MeshConv`](crate::MeshConv) that works on that topology.
///
/// Two gather indices of `3 N` entries are kept: entry `3 r + k` of [`gather_p`] is the
/// global row of neighbour `k` of global row `r` (`k` in `a, b, c`), and of [`gather_q`]
/// of neighbour `3 + k` (`d, f, g`): mesh `m`'s local index plus its row offset, or `N`
/// (one past the last row) for a missing neighbour; the convolution appends a zero row at
/// `N`.
///
/// [`gather_p`]: StencilBatch::gather_p
/// [`gather_q`]: StencilBatch::gather_q
#[derive(Debug, Clone)]
pub struct StencilBatch {
    gather_p: Tensor<1, Int>,
    gather_q: Tensor<1, Int>,
    segments: RowSegments,
}

impl StencilBatch {
    /// Builds the batch from each mesh's stencil, `6 * E_m` entries in order
    /// `(a, b, c, d, f, g)` per edge, `-1` for a missing neighbour.
    ///
    /// # Errors
    /// [`NnError::StencilLength`] if a stencil's length is not a multiple of 6,
    /// [`NnError::NeighbourOutOfRange`] if an entry is neither -1 nor an edge of its mesh.
    pub fn new(stencils: &[&[i32]], device: &Device) -> Result<Self, NnError> {
        let mut counts = Vec::with_capacity(stencils.len());
        for (mesh, s) in stencils.iter().enumerate() {
            if s.len() % STENCIL_WIDTH != 0 {
                return Err(NnError::StencilLength { mesh, len: s.len() });
            }
            counts.push(s.len() / STENCIL_WIDTH);
        }
        let n_rows: usize = counts.iter().sum();
        let zero_row = n_rows as i64;
        let mut gather_p = Vec::with_capacity(n_rows * 3);
        let mut gather_q = Vec::with_capacity(n_rows * 3);
        let mut offset = 0usize;
        for (mesh, (s, &edges)) in stencils.iter().zip(&counts).enumerate() {
            for (i, &value) in s.iter().enumerate() {
                let global = match value {
                    -1 => zero_row,
                    v if v >= 0 && (v as usize) < edges => (offset + v as usize) as i64,
                    _ => {
                        return Err(NnError::NeighbourOutOfRange {
                            mesh,
                            edge: i / STENCIL_WIDTH,
                            slot: i % STENCIL_WIDTH,
                            value,
                            edges,
                        });
                    }
                };
                if i % STENCIL_WIDTH < 3 {
                    gather_p.push(global);
                } else {
                    gather_q.push(global);
                }
            }
            offset += edges;
        }
        let len = gather_p.len();
        Ok(Self {
            gather_p: Tensor::from_data(TensorData::new(gather_p, [len]), device),
            gather_q: Tensor::from_data(TensorData::new(gather_q, [len]), device),
            segments: RowSegments::from_counts(&counts, device),
        })
    }

    /// Builds the batch from owned stencils (see [`StencilBatch::new`]).
    ///
    /// # Errors
    /// As [`StencilBatch::new`].
    pub fn from_vecs(stencils: &[Vec<i32>], device: &Device) -> Result<Self, NnError> {
        let slices: Vec<&[i32]> = stencils.iter().map(Vec::as_slice).collect();
        Self::new(&slices, device)
    }

    /// Gather index of the `(a, b, c)` neighbours, `[3 N]`, with `N` for missing ones.
    #[must_use]
    pub fn gather_p(&self) -> &Tensor<1, Int> {
        &self.gather_p
    }

    /// Gather index of the `(d, f, g)` neighbours, `[3 N]`, with `N` for missing ones.
    #[must_use]
    pub fn gather_q(&self) -> &Tensor<1, Int> {
        &self.gather_q
    }

    /// Which rows belong to which mesh.
    #[must_use]
    pub fn segments(&self) -> &RowSegments {
        &self.segments
    }

    /// Total number of edges (rows) `N`.
    #[must_use]
    pub fn num_rows(&self) -> usize {
        self.segments.num_rows()
    }

    /// Number of meshes `B`.
    #[must_use]
    pub fn num_meshes(&self) -> usize {
        self.segments.num_segments()
    }
}
