//! Typed errors of this crate.

/// A boxed error from a [`PoolTopology`](crate::PoolTopology) provider.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong when building batches or running the networks.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NnError {
    /// A stencil's length is not a multiple of six.
    #[error("mesh {mesh}: stencil length {len} is not a multiple of 6")]
    StencilLength {
        /// Mesh index in the batch.
        mesh: usize,
        /// Length of the stencil slice.
        len: usize,
    },
    /// A stencil entry is neither -1 nor a valid edge index of its mesh.
    #[error("mesh {mesh}: edge {edge} slot {slot} names neighbour {value}, mesh has {edges} edges")]
    NeighbourOutOfRange {
        /// Mesh index in the batch.
        mesh: usize,
        /// Edge whose stencil is wrong.
        edge: usize,
        /// Slot 0..6 in (a, b, c, d, f, g).
        slot: usize,
        /// The offending value.
        value: i32,
        /// Number of edges of the mesh.
        edges: usize,
    },
    /// A `group_of` array has the wrong length.
    #[error("mesh {mesh}: group_of has {found} entries, the mesh has {expected} input rows")]
    GroupOfLength {
        /// Mesh index in the batch.
        mesh: usize,
        /// Input rows of the mesh.
        expected: usize,
        /// Length of `group_of`.
        found: usize,
    },
    /// A `group_of` entry is not an output row.
    #[error("mesh {mesh}: input row {row} goes to group {group}, but there are {n_out} groups")]
    GroupOutOfRange {
        /// Mesh index in the batch.
        mesh: usize,
        /// Input row (local to the mesh).
        row: usize,
        /// The offending group.
        group: u32,
        /// Number of output rows.
        n_out: usize,
    },
    /// An output row receives no input row (not a partition).
    #[error("mesh {mesh}: output row {group} receives no input row")]
    EmptyGroup {
        /// Mesh index in the batch.
        mesh: usize,
        /// The empty output row.
        group: usize,
    },
    /// The number of feature rows does not match the number of edges.
    #[error("{what}: expected {expected} rows, found {found}")]
    RowCount {
        /// Which input.
        what: &'static str,
        /// Expected number of rows.
        expected: usize,
        /// Rows found.
        found: usize,
    },
    /// The number of feature channels does not match the network.
    #[error("{what}: expected {expected} channels, found {found}")]
    ChannelCount {
        /// Which input.
        what: &'static str,
        /// Expected number of channels.
        expected: usize,
        /// Channels found.
        found: usize,
    },
    /// The topology provider returned the wrong number of meshes.
    #[error("pool layer {layer}: provider returned {found} meshes, the batch has {expected}")]
    MeshCount {
        /// Pool layer.
        layer: usize,
        /// Meshes in the batch.
        expected: usize,
        /// Parts returned.
        found: usize,
    },
    /// An invalid network or layer configuration.
    #[error("invalid configuration: {0}")]
    Config(&'static str),
    /// Channels are not divisible by the number of groups of a group norm.
    #[error("group norm: {channels} channels are not divisible into {groups} groups")]
    Groups {
        /// Channels of the layer.
        channels: usize,
        /// Requested groups.
        groups: usize,
    },
    /// The pooling topology provider failed.
    #[error("pool layer {layer}, mesh {mesh}: topology provider failed")]
    Topology {
        /// Mesh index in the batch.
        mesh: usize,
        /// Pool layer.
        layer: usize,
        /// The provider's error.
        #[source]
        source: BoxError,
    },
    /// Reading tensor data back to the CPU failed.
    #[error("reading tensor data back to the CPU")]
    Read(#[source] BoxError),
}
