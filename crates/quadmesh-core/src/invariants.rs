//! The one invariant checker. It walks the raw arrays with bounded loops and
//! never uses the iterators it is meant to check.

use crate::ids::INVALID;
use crate::mesh::Mesh;

/// A broken invariant, naming the element (by array index).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Violation {
    /// Array lengths disagree.
    #[error("array lengths disagree: {what}")]
    ArrayLengths {
        /// Which arrays.
        what: &'static str,
    },
    /// Stored live counts disagree with the deleted flags.
    #[error("live {what} count {stored} but {actual} slots are live")]
    LiveCount {
        /// Which element.
        what: &'static str,
        /// Stored.
        stored: usize,
        /// Counted.
        actual: usize,
    },
    /// A pointer is out of range, unset, or names a deleted element.
    #[error("half-edge h{halfedge}: its {field} is invalid or deleted")]
    BadHalfedgePointer {
        /// The half-edge.
        halfedge: usize,
        /// Which field.
        field: &'static str,
    },
    /// `prev(next(h)) != h` or `next(prev(h)) != h`.
    #[error("half-edge h{halfedge}: next/prev do not invert each other")]
    NextPrevMismatch {
        /// The half-edge.
        halfedge: usize,
    },
    /// `tail(next(h)) != head(h)`.
    #[error("half-edge h{halfedge}: next does not start where it ends")]
    Disconnected {
        /// The half-edge.
        halfedge: usize,
    },
    /// A half-edge from a vertex to itself.
    #[error("half-edge h{halfedge} is a loop at one vertex")]
    SelfLoop {
        /// The half-edge.
        halfedge: usize,
    },
    /// `face(next(h)) != face(h)`.
    #[error("half-edge h{halfedge}: next lies in another face")]
    FaceMismatch {
        /// The half-edge.
        halfedge: usize,
    },
    /// An edge with no face on either side.
    #[error("edge e{edge} has no face on either side")]
    FloatingEdge {
        /// The edge.
        edge: usize,
    },
    /// A face whose stored half-edge does not name it, or whose loop is broken.
    #[error("face f{face}: {problem}")]
    BadFace {
        /// The face.
        face: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// A face that is not a quad.
    #[error("face f{face} has {arity} corners, not 4")]
    NotQuad {
        /// The face.
        face: usize,
        /// Its arity.
        arity: usize,
    },
    /// A vertex whose stored half-edge is wrong.
    #[error("vertex v{vertex}: {problem}")]
    BadVertex {
        /// The vertex.
        vertex: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// The faces around a vertex do not form a single fan.
    #[error("vertex v{vertex} is non-manifold ({reached} of {degree} edges reachable around it)")]
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
        /// Edges reached by circulation.
        reached: usize,
        /// Edges at the vertex.
        degree: usize,
    },
    /// Two edges join the same two vertices.
    #[error("vertices v{a} and v{b} are joined by more than one edge")]
    MultiEdge {
        /// One vertex.
        a: usize,
        /// The other.
        b: usize,
    },
    /// Both half-edges of one edge lie in the same face (a fold).
    #[error("edge e{edge} has face f{face} on both sides")]
    FoldedEdge {
        /// The edge.
        edge: usize,
        /// The face.
        face: usize,
    },
    /// A live vertex used by no edge.
    #[error("vertex v{vertex} is live but isolated")]
    IsolatedVertex {
        /// The vertex.
        vertex: usize,
    },
}

impl Mesh {
    /// Check every connectivity invariant and that every face is a quad.
    /// See the crate documentation for the list.
    pub fn check_invariants(&self) -> Result<(), Violation> {
        self.check_connectivity()?;
        for f in 0..self.f_he.len() {
            if self.f_deleted[f] {
                continue;
            }
            let arity = self.raw_loop_len(self.f_he[f]);
            if arity != 4 {
                return Err(Violation::NotQuad { face: f, arity });
            }
        }
        Ok(())
    }

    fn raw_loop_len(&self, start: u32) -> usize {
        let mut h = start;
        let mut n = 0;
        loop {
            n += 1;
            h = self.he_next[h as usize];
            if h == start || n > self.he_next.len() {
                return n;
            }
        }
    }

    /// Check every connectivity invariant for a polygon mesh of any arity.
    pub fn check_connectivity(&self) -> Result<(), Violation> {
        self.check_array_lengths()?;
        self.check_live_counts()?;
        let (degree, boundary_out) = self.check_halfedges()?;
        self.check_faces()?;
        for v in 0..self.positions.len() {
            if !self.v_deleted[v] {
                self.check_vertex(v, degree[v], boundary_out[v])?;
            }
        }
        Ok(())
    }

    /// The arrays have the lengths of their vertex, half-edge and face counts.
    fn check_array_lengths(&self) -> Result<(), Violation> {
        let nv = self.positions.len();
        let nhe = self.he_next.len();
        let ne = self.e_deleted.len();
        let nf = self.f_he.len();
        if self.v_he.len() != nv || self.v_deleted.len() != nv {
            return Err(Violation::ArrayLengths {
                what: "vertex arrays",
            });
        }
        if nhe != 2 * ne
            || self.he_prev.len() != nhe
            || self.he_vertex.len() != nhe
            || self.he_face.len() != nhe
        {
            return Err(Violation::ArrayLengths {
                what: "half-edge arrays",
            });
        }
        if self.f_deleted.len() != nf {
            return Err(Violation::ArrayLengths {
                what: "face arrays",
            });
        }
        Ok(())
    }

    /// The stored live counts are the numbers of live slots.
    fn check_live_counts(&self) -> Result<(), Violation> {
        let count = |d: &[bool]| d.iter().filter(|&&x| !x).count();
        for (what, stored, actual) in [
            ("vertex", self.live_vertices, count(&self.v_deleted)),
            ("edge", self.live_edges, count(&self.e_deleted)),
            ("face", self.live_faces, count(&self.f_deleted)),
        ] {
            if stored != actual {
                return Err(Violation::LiveCount {
                    what,
                    stored,
                    actual,
                });
            }
        }
        Ok(())
    }

    fn he_live(&self, h: u32) -> bool {
        (h as usize) < self.he_next.len() && !self.e_deleted[(h >> 1) as usize]
    }

    fn v_live(&self, v: u32) -> bool {
        (v as usize) < self.positions.len() && !self.v_deleted[v as usize]
    }

    fn f_live(&self, f: u32) -> bool {
        (f as usize) < self.f_he.len() && !self.f_deleted[f as usize]
    }

    /// Every live half-edge's pointers and its edge's two sides; returns each vertex's
    /// number of outgoing live half-edges and of outgoing boundary half-edges.
    fn check_halfedges(&self) -> Result<(Vec<u32>, Vec<u32>), Violation> {
        let nv = self.positions.len();
        let nhe = self.he_next.len();
        let mut degree = vec![0u32; nv];
        let mut boundary_out = vec![0u32; nv];
        for h in 0..nhe {
            if self.e_deleted[h >> 1] {
                continue;
            }
            let bad = |field| Err(Violation::BadHalfedgePointer { halfedge: h, field });
            let (n, p, v, f) = (
                self.he_next[h],
                self.he_prev[h],
                self.he_vertex[h],
                self.he_face[h],
            );
            if !self.he_live(n) {
                return bad("next");
            }
            if !self.he_live(p) {
                return bad("prev");
            }
            if !self.v_live(v) {
                return bad("head vertex");
            }
            if f != INVALID && !self.f_live(f) {
                return bad("face");
            }
            if self.he_prev[n as usize] as usize != h || self.he_next[p as usize] as usize != h {
                return Err(Violation::NextPrevMismatch { halfedge: h });
            }
            let tail = self.he_vertex[h ^ 1];
            if tail == v {
                return Err(Violation::SelfLoop { halfedge: h });
            }
            if self.he_vertex[(n ^ 1) as usize] != v {
                return Err(Violation::Disconnected { halfedge: h });
            }
            if self.he_face[n as usize] != f {
                return Err(Violation::FaceMismatch { halfedge: h });
            }
            if f == INVALID && self.he_face[h ^ 1] == INVALID {
                return Err(Violation::FloatingEdge { edge: h >> 1 });
            }
            if f != INVALID && self.he_face[h ^ 1] == f {
                return Err(Violation::FoldedEdge {
                    edge: h >> 1,
                    face: f as usize,
                });
            }
            if self.v_live(tail) {
                degree[tail as usize] += 1;
                if f == INVALID {
                    boundary_out[tail as usize] += 1;
                }
            }
        }
        Ok((degree, boundary_out))
    }

    /// Every live face's stored half-edge and loop.
    fn check_faces(&self) -> Result<(), Violation> {
        let nhe = self.he_next.len();
        for f in 0..self.f_he.len() {
            if self.f_deleted[f] {
                continue;
            }
            let h = self.f_he[f];
            if !self.he_live(h) {
                return Err(Violation::BadFace {
                    face: f,
                    problem: "stored half-edge is invalid or deleted",
                });
            }
            if self.he_face[h as usize] as usize != f {
                return Err(Violation::BadFace {
                    face: f,
                    problem: "stored half-edge lies in another face",
                });
            }
            let arity = self.raw_loop_len(h);
            if arity > nhe {
                return Err(Violation::BadFace {
                    face: f,
                    problem: "half-edge loop does not close",
                });
            }
            if arity < 3 {
                return Err(Violation::BadFace {
                    face: f,
                    problem: "fewer than 3 corners",
                });
            }
        }
        Ok(())
    }

    /// Live vertex `v` (with `degree` outgoing live half-edges, `boundary_out` of them on
    /// the boundary): its stored half-edge, a single fan of faces, no two edges to one
    /// neighbour.
    fn check_vertex(&self, v: usize, degree: u32, boundary_out: u32) -> Result<(), Violation> {
        let h = self.v_he[v];
        if h == INVALID {
            return Err(Violation::IsolatedVertex { vertex: v });
        }
        if !self.he_live(h) {
            return Err(Violation::BadVertex {
                vertex: v,
                problem: "stored half-edge is deleted",
            });
        }
        if self.he_vertex[(h ^ 1) as usize] as usize != v {
            return Err(Violation::BadVertex {
                vertex: v,
                problem: "stored half-edge does not start here",
            });
        }
        if boundary_out > 1 {
            return Err(Violation::NonManifoldVertex {
                vertex: v,
                reached: 0,
                degree: degree as usize,
            });
        }
        if boundary_out == 1 && self.he_face[h as usize] != INVALID {
            return Err(Violation::BadVertex {
                vertex: v,
                problem: "boundary vertex does not store its boundary half-edge",
            });
        }
        // circulate: twin(prev(h)), bounded by the degree
        let mut g = h;
        let mut reached = 0u32;
        loop {
            reached += 1;
            g = self.he_prev[g as usize] ^ 1;
            if g == h || reached > degree {
                break;
            }
        }
        if reached != degree {
            return Err(Violation::NonManifoldVertex {
                vertex: v,
                reached: reached as usize,
                degree: degree as usize,
            });
        }
        // no two edges to the same neighbour
        let mut g = h;
        let mut ring: [u32; 32] = [INVALID; 32];
        let mut big: Vec<u32> = Vec::new();
        for k in 0..degree as usize {
            let w = self.he_vertex[g as usize];
            let dup = if k < 32 {
                let d = ring[..k].contains(&w);
                ring[k] = w;
                d
            } else {
                if big.is_empty() {
                    big.extend_from_slice(&ring);
                }
                let d = big.contains(&w);
                big.push(w);
                d
            };
            if dup {
                return Err(Violation::MultiEdge {
                    a: v,
                    b: w as usize,
                });
            }
            g = self.he_prev[g as usize] ^ 1;
        }
        Ok(())
    }
}
