//! bytes -> a small valid base mesh (grid, cube, cube-sphere, torus, or two
//! of them) -> a sequence of operator calls decoded from the bytes, with
//! elements picked by slot index modulo the largest capacity seen (so
//! deleted and out-of-range elements are asked for too), plus `clean`,
//! `compact`, `pool_mesh` with arbitrary `f32` priorities (NaN and infinities
//! included) and targets, and `simplify` with arbitrary `f64` costs.
//!
//! After every step: `check_invariants` is Ok, every face is a quad with four
//! distinct corners, the Euler characteristic is unchanged, a successful
//! operator changed the counts exactly as its record promises, and a refused
//! one (or a refused `pool_mesh`) left the mesh equal to a clone taken
//! before. `pool_mesh` results are checked to be a partition onto the pooled
//! edges and never below the target. The edge features of every state
//! (positions may be fuzzed through `Placement::At`) are finite and in range.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quadmesh_core::testing::{MeshSpec, cube_sphere, grid, torus};
use quadmesh_core::{DVec3, EdgeId, FaceId, Mesh, VertexId};
use quadmesh_ops::{
    GeometricPriority, OpError, OpRecord, Pivot, Placement, PoolScratch, Priority, RotateDir,
    SimplifyOptions, SimplifyStatus, check_edge_collapse, clean, diagonal_collapse,
    do_edge_collapse, doublet_remove, edge_collapse, edge_rotate, pool_mesh, simplify,
    vertex_rotate,
};

/// Reads the fuzz input a byte at a time; zeros once it runs out.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn u16(&mut self) -> usize {
        usize::from(self.u8()) | (usize::from(self.u8()) << 8)
    }
    fn u32(&mut self) -> u32 {
        u32::from(self.u8())
            | (u32::from(self.u8()) << 8)
            | (u32::from(self.u8()) << 16)
            | (u32::from(self.u8()) << 24)
    }
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    /// A float that is usually ordinary but may be any bit pattern.
    fn f32(&mut self) -> f32 {
        match self.u8() % 8 {
            0 => f32::from_bits(self.u32()),
            1 => [
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                -0.0,
                0.0,
                f32::MAX,
            ][self.u8() as usize % 6],
            _ => f32::from(self.u8()) / 16.0,
        }
    }
}

fn base(b: &mut Bytes) -> MeshSpec {
    let shape = |b: &mut Bytes| -> MeshSpec {
        match b.u8() % 5 {
            0 => grid(1 + b.u8() as usize % 6, 1 + b.u8() as usize % 6),
            1 => cube_sphere(1 + b.u8() as usize % 4, false),
            2 => cube_sphere(1 + b.u8() as usize % 4, true),
            3 => torus(3 + b.u8() as usize % 5, 3 + b.u8() as usize % 5),
            _ => grid(1, 1 + b.u8() as usize % 8),
        }
    };
    if b.u8() % 4 == 0 {
        let first = shape(b);
        let second = shape(b);
        MeshSpec::union(&[first, second])
    } else {
        shape(b)
    }
}

/// Costs read from the fuzz input, a pure function of the element (as
/// `simplify`'s key verification requires); some are NaN or infinite, and a
/// cost of exactly -1 means "never".
struct FuzzPriority {
    costs: Vec<f64>,
    diagonals: bool,
}

impl FuzzPriority {
    fn get(&self, k: usize) -> Option<f64> {
        if self.costs.is_empty() {
            return Some(0.0);
        }
        let c = self.costs[k % self.costs.len()];
        (c != -1.0).then_some(c)
    }
}

impl Priority for FuzzPriority {
    fn edge_cost(&mut self, _mesh: &Mesh, e: EdgeId) -> Option<f64> {
        self.get(e.index())
    }
    fn diagonal_cost(&mut self, _mesh: &Mesh, f: FaceId, a: VertexId, b: VertexId) -> Option<f64> {
        if !self.diagonals {
            return None;
        }
        self.get(3 * f.index() + a.index().min(b.index()) + 1)
    }
}

/// Every id of the base mesh. Operators never create slots and compaction
/// only shrinks, so these are all the ids there will ever be: live ones,
/// deleted ones and (after compaction) ones past the end.
struct Ids {
    vertices: Vec<VertexId>,
    edges: Vec<EdgeId>,
    faces: Vec<FaceId>,
}

fn pick<T: Copy>(list: &[T], i: usize) -> Option<T> {
    if list.is_empty() {
        None
    } else {
        Some(list[i % list.len()])
    }
}

fn placement(b: &mut Bytes) -> Placement {
    match b.u8() % 6 {
        0 => Placement::Keep,
        1 => Placement::Other,
        2 => Placement::At(DVec3::new(f64::from(b.f32()), 0.5, -0.25)),
        3 => Placement::At(DVec3::new(f64::NAN, 0.0, 0.0)),
        _ => Placement::Midpoint,
    }
}

fn assert_valid(m: &Mesh, euler: i64, step: usize, what: &str) {
    if let Err(v) = m.check_invariants() {
        panic!("step {step} ({what}): invariant broken: {v}");
    }
    assert_eq!(
        m.euler_characteristic(),
        euler,
        "step {step} ({what}): Euler characteristic changed"
    );
    for f in m.faces() {
        let Some(c) = m.quad_vertices(f) else {
            panic!("step {step} ({what}): face {f} is not a quad");
        };
        for i in 0..4 {
            for j in i + 1..4 {
                assert_ne!(
                    c[i], c[j],
                    "step {step} ({what}): face {f} repeats a corner"
                );
            }
        }
    }
}

/// The network's view of the mesh: every feature finite and in range, the
/// stencil pointing at real rows.
fn check_features(m: &Mesh) {
    let d = quadmesh_features::compute(m);
    let n = m.num_edges();
    assert_eq!(d.features.len(), quadmesh_features::NUM_FEATURES * n);
    for (i, x) in d.features.iter().enumerate() {
        assert!(x.is_finite(), "feature {i} is {x}");
        let c = i % quadmesh_features::NUM_FEATURES;
        if c < 5 {
            assert!((-1e-5..=3.1416).contains(x), "channel {c} is {x}");
        } else {
            assert!(*x > 0.0 && *x <= 1.001e3, "ratio {x}");
        }
    }
    assert!(d.stencil.iter().all(|&k| k >= -1 && (k as i64) < n as i64));
}

fn counts(m: &Mesh) -> (i64, i64, i64) {
    (
        m.num_vertices() as i64,
        m.num_edges() as i64,
        m.num_faces() as i64,
    )
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes { data, pos: 0 };
    let spec = base(&mut b);
    let mut m = spec.mesh();
    let euler = m.euler_characteristic();
    assert_eq!(euler, spec.euler);
    let ids = Ids {
        vertices: m.vertices().collect(),
        edges: m.edges().collect(),
        faces: m.faces().collect(),
    };
    let mut rec = OpRecord::new();
    let mut scratch = PoolScratch::new();
    let mut step = 0usize;
    while !b.done() && step < 64 {
        step += 1;
        let before = m.clone();
        let (v0, e0, f0) = counts(&m);
        let op = b.u8() % 16;
        let i = b.u16();
        // Ok(true): the op promised its record's delta; Ok(false): no delta
        // check; Err(()): refused, must be unchanged.
        let result: Result<bool, String> = match op {
            0 | 1 => match pick(&ids.edges, i) {
                None => continue,
                Some(e) => {
                    let dir = if op == 0 {
                        RotateDir::Clockwise
                    } else {
                        RotateDir::CounterClockwise
                    };
                    edge_rotate(&mut m, e, dir, &mut rec)
                        .map(|()| true)
                        .map_err(|e| e.to_string())
                }
            },
            2 | 3 => match pick(&ids.vertices, i) {
                None => continue,
                Some(v) => vertex_rotate(&mut m, v, &mut rec)
                    .map(|()| true)
                    .map_err(|e| e.to_string()),
            },
            4 | 5 => match pick(&ids.faces, i) {
                None => continue,
                Some(f) => {
                    let k = b.u8();
                    let keep = match m.face(f.index()).and_then(|f| m.quad_vertices(f)) {
                        Some(c) if k < 224 => c[k as usize % 4],
                        _ => match pick(&ids.vertices, usize::from(k)) {
                            Some(v) => v,
                            None => continue,
                        },
                    };
                    let p = placement(&mut b);
                    diagonal_collapse(&mut m, f, keep, p, &mut rec)
                        .map(|_| true)
                        .map_err(|e| e.to_string())
                }
            },
            6 | 7 => match pick(&ids.edges, i) {
                None => continue,
                Some(e) => {
                    let k = b.u8();
                    let pivot = match k % 4 {
                        0 | 1 => Pivot::LowerValence,
                        2 if m.edge(e.index()).is_some() => {
                            Pivot::Vertex(m.edge_vertices(e)[usize::from(k >> 7)])
                        }
                        _ => match pick(&ids.vertices, usize::from(k)) {
                            Some(v) => Pivot::Vertex(v),
                            None => continue,
                        },
                    };
                    let p = placement(&mut b);
                    if op == 6 {
                        edge_collapse(&mut m, e, pivot, p, &mut rec)
                            .map(|_| true)
                            .map_err(|e| e.to_string())
                    } else {
                        // the same operator as check, then mutation; the
                        // plan is refused by a clone (another mesh)
                        match check_edge_collapse(&m, e, pivot) {
                            Err(err) => Err(err.to_string()),
                            Ok(plan) => {
                                let mut other = m.clone();
                                let stale = do_edge_collapse(&mut other, plan.clone(), p, &mut rec);
                                assert!(
                                    matches!(stale, Err(OpError::StalePlan { .. })),
                                    "step {step}: a plan applied to a clone: {stale:?}"
                                );
                                assert_eq!(other, m, "step {step}: a stale plan changed a mesh");
                                do_edge_collapse(&mut m, plan, p, &mut rec)
                                    .map(|_| true)
                                    .map_err(|e| e.to_string())
                            }
                        }
                    }
                }
            },
            8 => match pick(&ids.vertices, i) {
                None => continue,
                Some(v) => doublet_remove(&mut m, v, &mut rec)
                    .map(|_| true)
                    .map_err(|e| e.to_string()),
            },
            9 => {
                let c = clean(&mut m);
                assert_eq!(
                    (v0, e0, f0),
                    (
                        m.num_vertices() as i64 + c.doublets_removed as i64,
                        m.num_edges() as i64 + 2 * c.doublets_removed as i64,
                        m.num_faces() as i64 + c.doublets_removed as i64,
                    ),
                    "step {step}: clean counts"
                );
                Ok(false)
            }
            10 => {
                let remap = m.compact();
                assert_eq!(remap.edge_indices().len(), before.edge_capacity());
                assert!(m.is_compact());
                Ok(false)
            }
            11 | 12 | 13 => {
                if op == 11 && b.u8() % 2 == 0 {
                    m.compact();
                }
                let n = m.num_edges();
                let len = match b.u8() {
                    0 => n + 1,
                    1 => n.saturating_sub(1),
                    _ => n,
                };
                let prio: Vec<f32> = (0..len).map(|_| b.f32()).collect();
                let target = match b.u8() % 4 {
                    0 => i,
                    1 => n + i % 8,
                    _ => i % (n + 1),
                };
                let compacted = m.clone();
                match pool_mesh(&mut m, &prio, target, &mut scratch) {
                    Err(e) => {
                        assert_eq!(
                            m, compacted,
                            "step {step}: refused pool ({e}) changed the mesh"
                        );
                        Ok(false)
                    }
                    Ok(out) => {
                        assert!(m.is_compact(), "step {step}: pooled mesh not compact");
                        assert_eq!(out.edges_out, m.num_edges());
                        assert_eq!(out.group_of.len(), n, "step {step}: group_of length");
                        let mut hit = vec![false; out.edges_out];
                        for &g in &out.group_of {
                            assert!(
                                (g as usize) < out.edges_out,
                                "step {step}: group out of range"
                            );
                            hit[g as usize] = true;
                        }
                        assert!(hit.iter().all(|&h| h), "step {step}: empty group");
                        assert!(
                            out.edges_out >= target.min(n),
                            "step {step}: pooled {n} edges to {} below target {target}",
                            out.edges_out
                        );
                        if out.target_reached {
                            assert!(out.edges_out <= target + 1);
                        }
                        if n <= target {
                            assert_eq!(
                                m, compacted,
                                "step {step}: pool below target changed the mesh"
                            );
                        }
                        Ok(false)
                    }
                }
            }
            14 | 15 => {
                let n = m.num_edges();
                let target = match b.u8() % 3 {
                    0 => i,
                    _ => i % (n + 1),
                };
                let flags = b.u8();
                let opts = SimplifyOptions {
                    edge_collapses: flags & 1 == 0,
                    diagonal_collapses: flags & 2 == 0,
                    compact: flags & 4 != 0,
                    verify: flags & 8 != 0,
                };
                let k = b.u8() as usize % 16;
                let mut prio = FuzzPriority {
                    costs: (0..k).map(|_| f64::from(b.f32())).collect(),
                    diagonals: flags & 16 == 0,
                };
                let res = if flags & 32 == 0 {
                    simplify(&mut m, &mut prio, target, &opts)
                } else {
                    let mut geo = GeometricPriority {
                        diagonal_factor: f64::from(b.f32()),
                    };
                    simplify(&mut m, &mut geo, target, &opts)
                };
                match res {
                    Err(e) => panic!("step {step}: simplify failed on a valid mesh: {e}"),
                    Ok(out) => {
                        assert_eq!(out.edges, m.num_edges(), "step {step}: simplify edge count");
                        assert!(
                            out.edges >= target.min(n),
                            "step {step}: simplified {n} edges to {} below target {target}",
                            out.edges
                        );
                        match out.status {
                            SimplifyStatus::AtTarget => {
                                assert_eq!(out.edges, if n >= target { target } else { n });
                            }
                            SimplifyStatus::OneAbove => assert_eq!(out.edges, target + 1),
                            SimplifyStatus::TargetNotReached { edges } => {
                                assert_eq!(edges, out.edges);
                                assert!(edges > target);
                            }
                        }
                        assert_eq!(out.remap.is_some(), opts.compact);
                        Ok(false)
                    }
                }
            }
            _ => unreachable!(),
        };
        match result {
            Ok(true) => {
                let kind = rec.kind().expect("a successful operator records its kind");
                let (dv, de, df) = kind.delta();
                assert_eq!(
                    counts(&m),
                    (v0 + dv, e0 + de, f0 + df),
                    "step {step}: {kind:?} changed the counts wrongly"
                );
            }
            Ok(false) => {}
            Err(why) => {
                assert_eq!(
                    m, before,
                    "step {step}: refused op ({why}) changed the mesh"
                );
            }
        }
        assert_valid(&m, euler, step, &format!("op {op}"));
        check_features(&m);
        assert!(m.vertex_capacity() <= ids.vertices.len());
        assert!(m.edge_capacity() <= ids.edges.len());
        assert!(m.face_capacity() <= ids.faces.len());
    }
});
