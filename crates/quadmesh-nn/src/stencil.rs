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
/// Entry `6 * r + k` of the gather index is the global row of neighbour `k` of global row
/// `r`: mesh `m`'s local index plus its row offset, or `N` (one past the last row) for a
/// missing neighbour; the convolution appends a zero row at `N`.
#[derive(Debug, Clone)]
pub struct StencilBatch {
    gather: Tensor<1, Int>,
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
        let mut gather = Vec::with_capacity(n_rows * STENCIL_WIDTH);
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
                gather.push(global);
            }
            offset += edges;
        }
        let len = gather.len();
        Ok(Self {
            gather: Tensor::from_data(TensorData::new(gather, [len]), device),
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

    /// The gather index, `[6 N]`, with `N` for missing neighbours.
    #[must_use]
    pub fn gather(&self) -> &Tensor<1, Int> {
        &self.gather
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
