//! The topology half of MeshPool for training: a [`PoolTopology`] over a batch of meshes.

use quadmesh_core::Mesh;
use quadmesh_nn::{BoxError, PoolPlanPart, PoolTopology};
use quadmesh_ops::{PoolScratch, pool_mesh};

use crate::prep::stencil;

/// Pools the meshes of one batch, keeping the current mesh of each batch item between layers
/// and, after the forward pass, the meshes of the last pooling layer (paper figure 23).
#[derive(Clone, Debug)]
pub struct MeshPooler {
    meshes: Vec<Mesh>,
    scratch: PoolScratch,
}

impl MeshPooler {
    /// A provider for one forward pass over `meshes` (batch order).
    #[must_use]
    pub fn new(meshes: Vec<Mesh>) -> Self {
        Self {
            meshes,
            scratch: PoolScratch::new(),
        }
    }

    /// The current (after the last pooling layer run so far) mesh of every batch item.
    #[must_use]
    pub fn meshes(&self) -> &[Mesh] {
        &self.meshes
    }

    /// Consumes the provider, returning the current meshes.
    #[must_use]
    pub fn into_meshes(self) -> Vec<Mesh> {
        self.meshes
    }
}

/// The network asked to pool a batch item the provider does not hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("pooling provider holds no mesh {mesh}")]
pub struct NoSuchMesh {
    /// The batch index asked for.
    pub mesh: usize,
}

impl PoolTopology for MeshPooler {
    fn pool(
        &mut self,
        mesh: usize,
        _layer: usize,
        target: usize,
        priorities: &[f32],
    ) -> Result<PoolPlanPart, BoxError> {
        let m = self.meshes.get_mut(mesh).ok_or(NoSuchMesh { mesh })?;
        let outcome = pool_mesh(m, priorities, target, &mut self.scratch)?;
        Ok(PoolPlanPart {
            stencil: stencil(m),
            group_of: outcome.group_of,
        })
    }
}
