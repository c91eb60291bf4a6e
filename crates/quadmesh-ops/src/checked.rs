//! [`CheckedQuads`]: a pure-quad mesh that has passed the invariant checker
//! and cannot have been edited since.
//!
//! Every public operator checks its input, because it cannot know where the
//! mesh came from. In a chain of operators that is the same check of the
//! same mesh again and again: the canonical re-tessellation of
//! quadmesh-train checks the refined mesh after the split, after the
//! Catmull-Clark step and before the simplifier. The token carries the check
//! from one operator to the next instead: it is made only by running
//! [`Mesh::check_invariants`] (or, inside this crate, by an operator whose
//! output has just passed it), it hands out only `&Mesh`, so nothing can edit
//! the mesh while it holds it, and the operators that take it skip their
//! input check (the plexus pattern: the check returns a token that the
//! mutation consumes).

use quadmesh_core::{Mesh, Violation};

/// A mesh that satisfies every invariant of [`Mesh::check_invariants`]
/// (connectivity, and every face a quad), unedited since the check. See the
/// module docs.
#[derive(Clone, Debug)]
pub struct CheckedQuads {
    mesh: Mesh,
}

impl CheckedQuads {
    /// Runs [`Mesh::check_invariants`] on `mesh` and keeps it.
    ///
    /// # Errors
    /// The first [`Violation`] found (the mesh is dropped; clone it first
    /// to keep it).
    pub fn check(mesh: Mesh) -> Result<Self, Violation> {
        mesh.check_invariants()?;
        Ok(Self { mesh })
    }

    /// For an operator of this crate whose output `mesh` has just passed
    /// [`Mesh::check_invariants`] (or differs from a mesh that has only in
    /// its vertex positions, which no invariant reads). Debug builds check
    /// again.
    pub(crate) fn checked_by_caller(mesh: Mesh) -> Self {
        debug_assert_eq!(mesh.check_invariants(), Ok(()));
        Self { mesh }
    }

    /// The mesh.
    #[must_use]
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The mesh, to edit it (the token is gone).
    #[must_use]
    pub fn into_mesh(self) -> Mesh {
        self.mesh
    }
}
