//! The tensor half of MeshPool and MeshUnpool: sparse group averaging and its inverse.
//!
//! Pooling a mesh collapses edges; every input edge ends up in exactly one output edge (its
//! *group*), and the output edge's feature is the mean of its group's input features. The
//! partition is given as `group_of[i]` = output row of input row `i`. Both directions are
//! linear in the number of rows (one scatter-add and one gather; no dense `E x E` matrix).

use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;

use crate::error::{BoxError, NnError};
use crate::stencil::{STENCIL_WIDTH, StencilBatch};

/// A batched pooling partition: per mesh, which output row each input row merges into.
///
/// Input rows and output rows are both concatenated by mesh; mesh `m`'s local group `g`
/// becomes global output row `out_offsets[m] + g`.
#[derive(Debug, Clone)]
pub struct PoolPlan {
    group_index: Tensor<1, Int>,
    inv_counts: Tensor<2>,
    in_offsets: Vec<usize>,
    out_offsets: Vec<usize>,
}

impl PoolPlan {
    /// Builds the plan from each mesh's `group_of` and its number of output rows.
    ///
    /// # Errors
    /// [`NnError::MeshCount`] if the two slices differ in length, [`NnError::GroupOutOfRange`]
    /// if an entry is not below its `n_out`, [`NnError::EmptyGroup`] if some output row gets
    /// no input row (the groups must partition the input rows onto `0..n_out`).
    pub fn new(group_of: &[&[u32]], n_out: &[usize], device: &Device) -> Result<Self, NnError> {
        if group_of.len() != n_out.len() {
            return Err(NnError::MeshCount {
                layer: 0,
                expected: n_out.len(),
                found: group_of.len(),
            });
        }
        let total_in: usize = group_of.iter().map(|g| g.len()).sum();
        let total_out: usize = n_out.iter().sum();
        let mut index = Vec::with_capacity(total_in);
        let mut counts = vec![0u32; total_out];
        let mut in_offsets = vec![0usize];
        let mut out_offsets = vec![0usize];
        for (mesh, (groups, &n)) in group_of.iter().zip(n_out).enumerate() {
            let base = out_offsets[mesh];
            for (row, &group) in groups.iter().enumerate() {
                if group as usize >= n {
                    return Err(NnError::GroupOutOfRange {
                        mesh,
                        row,
                        group,
                        n_out: n,
                    });
                }
                let global = base + group as usize;
                counts[global] += 1;
                index.push(global as i64);
            }
            if let Some(group) = counts[base..base + n].iter().position(|&c| c == 0) {
                return Err(NnError::EmptyGroup { mesh, group });
            }
            in_offsets.push(in_offsets[mesh] + groups.len());
            out_offsets.push(base + n);
        }
        let inv: Vec<f32> = counts.iter().map(|&c| 1.0 / c as f32).collect();
        Ok(Self {
            group_index: Tensor::from_data(TensorData::new(index, [total_in]), device),
            inv_counts: Tensor::from_data(TensorData::new(inv, [total_out, 1]), device),
            in_offsets,
            out_offsets,
        })
    }

    /// Total input rows `N_in`.
    #[must_use]
    pub fn num_in(&self) -> usize {
        self.in_offsets.last().copied().unwrap_or(0)
    }

    /// Total output rows `N_out`.
    #[must_use]
    pub fn num_out(&self) -> usize {
        self.out_offsets.last().copied().unwrap_or(0)
    }

    /// Input row offsets per mesh (`B + 1` entries).
    #[must_use]
    pub fn in_offsets(&self) -> &[usize] {
        &self.in_offsets
    }

    /// Output row offsets per mesh (`B + 1` entries).
    #[must_use]
    pub fn out_offsets(&self) -> &[usize] {
        &self.out_offsets
    }

    /// The global output row of every input row, `[N_in]`.
    #[must_use]
    pub fn group_index(&self) -> &Tensor<1, Int> {
        &self.group_index
    }

    /// Mean of each group (the feature half of MeshPool); differentiable.
    ///
    /// # Shapes
    /// - `x`: `[N_in, C]`
    /// - output: `[N_out, C]`
    ///
    /// # Panics
    /// If `x` does not have `num_in()` rows.
    #[must_use]
    pub fn mean(&self, x: Tensor<2>) -> Tensor<2> {
        let [n, c] = x.dims();
        assert_eq!(n, self.num_in(), "PoolPlan::mean: rows of x");
        let sums = Tensor::zeros([self.num_out(), c], &x.device()).select_assign(
            0,
            self.group_index.clone(),
            x,
            IndexingUpdateOp::Add,
        );
        sums * self.inv_counts.clone()
    }

    /// Unpooling: every input row takes its group's pooled feature, `out[i] = y[group_of[i]]`.
    ///
    /// # Shapes
    /// - `y`: `[N_out, C]`
    /// - output: `[N_in, C]`
    ///
    /// # Panics
    /// If `y` does not have `num_out()` rows.
    #[must_use]
    pub fn unpool(&self, y: Tensor<2>) -> Tensor<2> {
        assert_eq!(y.dims()[0], self.num_out(), "PoolPlan::unpool: rows of y");
        y.select(0, self.group_index.clone())
    }
}

/// Mean of `x`'s rows per group of one mesh: `out[g] = mean { x[i] : group_of[i] = g }`.
///
/// # Shapes
/// - `x`: `[N_in, C]` with `N_in = group_of.len()`
/// - output: `[n_out, C]`
///
/// # Errors
/// [`NnError::GroupOfLength`] if `group_of` does not have one entry per row, and the errors
/// of [`PoolPlan::new`].
pub fn group_mean(x: Tensor<2>, group_of: &[u32], n_out: usize) -> Result<Tensor<2>, NnError> {
    let [n, _] = x.dims();
    if group_of.len() != n {
        return Err(NnError::GroupOfLength {
            mesh: 0,
            expected: n,
            found: group_of.len(),
        });
    }
    let plan = PoolPlan::new(&[group_of], &[n_out], &x.device())?;
    Ok(plan.mean(x))
}

/// What a topology provider returns for one mesh and one pooling layer.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PoolPlanPart {
    /// Stencil of the pooled (compacted) mesh, `6 * E_out` entries, `-1` for missing.
    pub stencil: Vec<i32>,
    /// For each input edge of the layer, the compacted output edge it merged into
    /// (`E_in` entries, each `< E_out`, every output edge hit at least once).
    pub group_of: Vec<u32>,
}

impl PoolPlanPart {
    /// Number of output edges `E_out`.
    #[must_use]
    pub fn num_out(&self) -> usize {
        self.stencil.len() / STENCIL_WIDTH
    }
}

/// The topology half of MeshPool, implemented outside this crate (edge collapses on the CPU).
///
/// A provider is stateful: it owns the current mesh of every batch item, collapses edges in
/// the order given by the priorities, and keeps the pooled mesh for the next layer. Layer
/// numbers count from 0 and are called in increasing order for one forward pass.
///
/// Any `FnMut(mesh, layer, target, priorities) -> Result<PoolPlanPart, BoxError>` closure is
/// a provider.
pub trait PoolTopology {
    /// Pools mesh `mesh` (batch index) at pooling layer `layer` towards `target` edges.
    ///
    /// `priorities[e]` is the squared L2 norm of edge `e`'s feature row: the original collapses
    /// edges in increasing priority. A mesh that cannot reach `target` keeps more edges.
    ///
    /// # Errors
    /// Whatever the provider reports; it is wrapped in [`NnError::Topology`].
    fn pool(
        &mut self,
        mesh: usize,
        layer: usize,
        target: usize,
        priorities: &[f32],
    ) -> Result<PoolPlanPart, BoxError>;

    /// Pools every mesh of the batch; `priorities[m]` belongs to mesh `m`. The default calls
    /// [`PoolTopology::pool`] in order; a provider may override it to pool in parallel.
    ///
    /// # Errors
    /// [`NnError::Topology`] with the failing mesh.
    fn pool_batch(
        &mut self,
        layer: usize,
        target: usize,
        priorities: &[&[f32]],
    ) -> Result<Vec<PoolPlanPart>, NnError> {
        priorities
            .iter()
            .enumerate()
            .map(|(mesh, p)| {
                self.pool(mesh, layer, target, p)
                    .map_err(|source| NnError::Topology {
                        mesh,
                        layer,
                        source,
                    })
            })
            .collect()
    }
}

impl<F> PoolTopology for F
where
    F: FnMut(usize, usize, usize, &[f32]) -> Result<PoolPlanPart, BoxError>,
{
    fn pool(
        &mut self,
        mesh: usize,
        layer: usize,
        target: usize,
        priorities: &[f32],
    ) -> Result<PoolPlanPart, BoxError> {
        self(mesh, layer, target, priorities)
    }
}

/// The result of one [`MeshPool`] layer.
#[derive(Debug, Clone)]
pub struct PoolOutput {
    /// Pooled features `[N_out, C]`.
    pub x: Tensor<2>,
    /// Stencils of the pooled meshes.
    pub stencils: StencilBatch,
    /// The partition used, for unpooling.
    pub plan: PoolPlan,
}

/// MeshPool: priorities on the tensor, topology from a [`PoolTopology`], group averaging.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshPool {
    /// Target number of edges per mesh.
    pub target: usize,
    /// Index of this pooling layer, passed to the provider.
    pub layer: usize,
}

impl MeshPool {
    /// Pools a batch.
    ///
    /// Priorities (squared L2 norm per row) are computed on the device and read back once.
    ///
    /// # Shapes
    /// - `x`: `[N_in, C]`
    /// - output `x`: `[N_out, C]`
    ///
    /// # Errors
    /// [`NnError::RowCount`] if `x` does not match `stencils`, the provider's errors, and
    /// [`NnError::GroupOfLength`] or the errors of [`PoolPlan::new`] and
    /// [`StencilBatch::new`] if the provider's answer is inconsistent.
    pub fn forward(
        &self,
        x: Tensor<2>,
        stencils: &StencilBatch,
        topology: &mut dyn PoolTopology,
    ) -> Result<PoolOutput, NnError> {
        let [n, _] = x.dims();
        if n != stencils.num_rows() {
            return Err(NnError::RowCount {
                what: "MeshPool input",
                expected: stencils.num_rows(),
                found: n,
            });
        }
        let detached = x.clone().detach();
        let prio: Vec<f32> = (detached.clone() * detached)
            .sum_dim(1)
            .try_into_data_as::<f32>()
            .map_err(|e| NnError::Read(Box::new(e)))?
            .try_into_vec::<f32>()
            .map_err(|e| NnError::Read(Box::new(e)))?;
        let segments = stencils.segments();
        let per_mesh: Vec<&[f32]> = (0..segments.num_segments())
            .map(|m| &prio[segments.range(m)])
            .collect();
        let parts = topology.pool_batch(self.layer, self.target, &per_mesh)?;
        if parts.len() != per_mesh.len() {
            return Err(NnError::MeshCount {
                layer: self.layer,
                expected: per_mesh.len(),
                found: parts.len(),
            });
        }
        for (mesh, (part, p)) in parts.iter().zip(&per_mesh).enumerate() {
            if part.group_of.len() != p.len() {
                return Err(NnError::GroupOfLength {
                    mesh,
                    expected: p.len(),
                    found: part.group_of.len(),
                });
            }
        }
        let device = x.device();
        let groups: Vec<&[u32]> = parts.iter().map(|p| p.group_of.as_slice()).collect();
        let n_out: Vec<usize> = parts.iter().map(PoolPlanPart::num_out).collect();
        let new_stencils: Vec<&[i32]> = parts.iter().map(|p| p.stencil.as_slice()).collect();
        let stencils = StencilBatch::new(&new_stencils, &device)?;
        let plan = PoolPlan::new(&groups, &n_out, &device)?;
        Ok(PoolOutput {
            x: plan.mean(x),
            stencils,
            plan,
        })
    }
}
