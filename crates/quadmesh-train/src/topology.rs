//! The real topology half of MeshPool: quadmesh-ops' edge collapses on the
//! CPU, in parallel across the meshes of a batch.
//!
//! It lives here, above quadmesh-nn, so that quadmesh-nn is Burn and its
//! [`PoolTopology`] trait only: the network asks the trait, this crate answers
//! with the topology crates.

use quadmesh_core::Mesh;
use quadmesh_features::stencil_into;
use quadmesh_ops::{PoolOutcome, PoolScratch, pool_mesh};
use rayon::prelude::*;

use quadmesh_nn::{BoxError, NnError, PoolPlanPart, PoolTopology};

/// A [`PoolTopology`] over a batch of meshes: each pooling layer collapses
/// the cheapest edges of every mesh with [`pool_mesh`] (paper Algorithm 1),
/// one rayon task per mesh, and keeps the pooled meshes for the next layer.
///
/// Build one per forward pass from the batch's input meshes (compact, as
/// loaded or as returned by a previous pooling). After the pass,
/// [`MeshTopology::meshes`] holds the meshes of the last pooling layer (the
/// paper's figure 23) and [`MeshTopology::outcomes`] every layer's record.
#[derive(Clone, Debug)]
pub struct MeshTopology {
    meshes: Vec<Mesh>,
    scratch: Vec<PoolScratch>,
    outcomes: Vec<Vec<PoolOutcome>>,
}

/// A mesh handed to [`MeshTopology`] had deleted slots, or the network asked
/// for a batch item the provider does not hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TopologyInputError {
    /// No mesh with this batch index.
    #[error("pooling provider holds {held} meshes; mesh {mesh} was asked for")]
    NoSuchMesh {
        /// Batch index asked for.
        mesh: usize,
        /// Meshes held.
        held: usize,
    },
}

impl MeshTopology {
    /// A provider for one forward pass over `meshes` (batch order). Meshes
    /// with deleted slots are compacted first.
    #[must_use]
    pub fn new(mut meshes: Vec<Mesh>) -> Self {
        for m in &mut meshes {
            if !m.is_compact() {
                m.compact();
            }
        }
        let scratch = (0..meshes.len()).map(|_| PoolScratch::new()).collect();
        Self {
            meshes,
            scratch,
            outcomes: Vec::new(),
        }
    }

    /// The current mesh of every batch item (after the last pooling layer run).
    #[must_use]
    pub fn meshes(&self) -> &[Mesh] {
        &self.meshes
    }

    /// Consumes the provider, returning the current meshes.
    #[must_use]
    pub fn into_meshes(self) -> Vec<Mesh> {
        self.meshes
    }

    /// Per pooling layer run so far, the outcome of every mesh (groups,
    /// edges reached, whether the target was reached).
    #[must_use]
    pub fn outcomes(&self) -> &[Vec<PoolOutcome>] {
        &self.outcomes
    }

    fn record(&mut self, layer: usize, mesh: usize, outcome: PoolOutcome) {
        while self.outcomes.len() <= layer {
            self.outcomes.push(Vec::new());
        }
        let row = &mut self.outcomes[layer];
        while row.len() <= mesh {
            row.push(PoolOutcome {
                group_of: Vec::new(),
                edges_out: 0,
                target_reached: false,
            });
        }
        row[mesh] = outcome;
    }
}

fn pool_one(
    mesh: &mut Mesh,
    scratch: &mut PoolScratch,
    target: usize,
    priorities: &[f32],
) -> Result<(PoolPlanPart, PoolOutcome), BoxError> {
    let outcome = pool_mesh(mesh, priorities, target, scratch)?;
    let mut stencil = Vec::new();
    stencil_into(mesh, &mut stencil);
    let part = PoolPlanPart {
        stencil,
        group_of: outcome.group_of.clone(),
    };
    Ok((part, outcome))
}

impl PoolTopology for MeshTopology {
    fn pool(
        &mut self,
        mesh: usize,
        layer: usize,
        target: usize,
        priorities: &[f32],
    ) -> Result<PoolPlanPart, BoxError> {
        let held = self.meshes.len();
        let (Some(m), Some(s)) = (self.meshes.get_mut(mesh), self.scratch.get_mut(mesh)) else {
            return Err(Box::new(TopologyInputError::NoSuchMesh { mesh, held }));
        };
        let (part, outcome) = pool_one(m, s, target, priorities)?;
        self.record(layer, mesh, outcome);
        Ok(part)
    }

    /// All meshes of the batch at once, one rayon task per mesh.
    fn pool_batch(
        &mut self,
        layer: usize,
        target: usize,
        priorities: &[&[f32]],
    ) -> Result<Vec<PoolPlanPart>, NnError> {
        if priorities.len() != self.meshes.len() {
            return Err(NnError::MeshCount {
                layer,
                expected: self.meshes.len(),
                found: priorities.len(),
            });
        }
        let results: Vec<Result<(PoolPlanPart, PoolOutcome), BoxError>> = self
            .meshes
            .par_iter_mut()
            .zip(self.scratch.par_iter_mut())
            .zip(priorities.par_iter())
            .map(|((m, s), p)| pool_one(m, s, target, p))
            .collect();
        let mut parts = Vec::with_capacity(results.len());
        for (mesh, r) in results.into_iter().enumerate() {
            let (part, outcome) = r.map_err(|source| NnError::Topology {
                mesh,
                layer,
                source,
            })?;
            self.record(layer, mesh, outcome);
            parts.push(part);
        }
        Ok(parts)
    }
}
