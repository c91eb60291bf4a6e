//! Typed element handles.
//!
//! Handles are plain `u32` indices into the mesh's arrays. They are created
//! only by this crate (through a [`Mesh`](crate::Mesh) or its iterators), print
//! as `v12`, `h7`, `e3`, `f0`, and the invalid sentinel never leaves the crate:
//! the API answers `Option<Id>` instead.

use std::fmt;

/// Internal sentinel for "no element".
pub(crate) const INVALID: u32 = u32::MAX;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) u32);

        impl $name {
            /// The array index of this element.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            #[inline]
            pub(crate) fn new(index: usize) -> Self {
                debug_assert!(index < INVALID as usize);
                Self(index as u32)
            }

            /// `None` for the internal sentinel.
            #[inline]
            pub(crate) fn from_raw(raw: u32) -> Option<Self> {
                (raw != INVALID).then_some(Self(raw))
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }
    };
}

id_type!(
    /// A vertex.
    VertexId,
    "v"
);
id_type!(
    /// A half-edge. Its twin is `h ^ 1` and its edge `h >> 1` (use the methods).
    HalfedgeId,
    "h"
);
id_type!(
    /// An undirected edge: the pair of half-edges `2e` and `2e + 1`.
    EdgeId,
    "e"
);
id_type!(
    /// A face.
    FaceId,
    "f"
);

impl HalfedgeId {
    /// The opposite half-edge of the same edge.
    #[inline]
    pub fn twin(self) -> HalfedgeId {
        HalfedgeId(self.0 ^ 1)
    }

    /// The edge this half-edge belongs to.
    #[inline]
    pub fn edge(self) -> EdgeId {
        EdgeId(self.0 >> 1)
    }
}

impl EdgeId {
    /// Half-edge `side` (0 or 1) of this edge; side 0 is the edge's primary half-edge.
    #[inline]
    pub fn halfedge(self, side: u32) -> HalfedgeId {
        debug_assert!(side < 2);
        HalfedgeId(self.0 * 2 + (side & 1))
    }
}
