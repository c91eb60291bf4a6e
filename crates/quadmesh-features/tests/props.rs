//! Property tests: invariances of the features, the half-edge swap symmetry
//! of the stencil, stencil adjacency, and finiteness under degeneration.

use glam::DQuat;
use proptest::prelude::*;
use quadmesh_core::testing::{
    MeshSpec, arb_closed_quad_mesh, arb_quad_mesh, cube_sphere, grid, torus,
};
use quadmesh_core::{DVec3, EdgeId, Mesh};
use quadmesh_features::{
    EdgeData, NUM_BALL, NUM_FEATURES, NUM_RADIAL, STENCIL_WIDTH, ball, compute, compute_batch,
    compute_into, edge_features, edge_neighbours, radial,
};

/// The edges of `mesh` in row order.
fn rows(mesh: &Mesh) -> Vec<EdgeId> {
    mesh.edges().collect()
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1.0)
}

/// A similarity transform (optionally with a reflection) and a relabelling
/// of vertices, faces and starting corners.
#[derive(Clone, Debug)]
struct Motion {
    axis: DVec3,
    angle: f64,
    reflect: bool,
    log10_scale: f64,
    shift: DVec3,
    perm: Vec<u32>,
    order: Vec<usize>,
    starts: Vec<usize>,
}

fn arb_case() -> impl Strategy<Value = (MeshSpec, Motion)> {
    arb_quad_mesh().prop_flat_map(|spec| {
        let nv = spec.positions.len();
        let nf = spec.quads.len();
        let v3 = || (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0);
        (
            Just(spec),
            (
                v3(),
                0.0..std::f64::consts::TAU,
                any::<bool>(),
                -3.0f64..3.0,
                v3(),
                Just((0..nv as u32).collect::<Vec<_>>()).prop_shuffle(),
                Just((0..nf).collect::<Vec<_>>()).prop_shuffle(),
                proptest::collection::vec(0usize..4, 1..8),
            )
                .prop_map(
                    |(
                        (ax, ay, az),
                        angle,
                        reflect,
                        log10_scale,
                        (sx, sy, sz),
                        perm,
                        order,
                        starts,
                    )| {
                        let axis = DVec3::new(ax, ay, az + 1.5); // never zero
                        Motion {
                            axis: axis.normalize(),
                            angle,
                            reflect,
                            log10_scale,
                            shift: DVec3::new(sx, sy, sz) * 100.0,
                            perm,
                            order,
                            starts,
                        }
                    },
                ),
        )
    })
}

fn apply(spec: &MeshSpec, m: &Motion) -> MeshSpec {
    let mut out = spec.clone();
    let q = DQuat::from_axis_angle(m.axis, m.angle);
    let s = 10f64.powf(m.log10_scale);
    for p in &mut out.positions {
        let r = if m.reflect {
            DVec3::new(-p.x, p.y, p.z)
        } else {
            *p
        };
        *p = q * r * s + m.shift;
    }
    out.relabel(&m.perm);
    out.shuffle_faces(&m.order, &m.starts);
    out
}

/// The stencil row as two ordered triples, sorted so that the choice of
/// reference half-edge does not matter.
fn sides(row: [Option<EdgeId>; STENCIL_WIDTH]) -> [[Option<EdgeId>; 3]; 2] {
    let x = [row[0], row[1], row[2]];
    let y = [row[3], row[4], row[5]];
    if x <= y { [x, y] } else { [y, x] }
}

/// Pseudo-random per-row values, two channels, for the convolution stack.
fn values(n: usize, seed: u64) -> Vec<[f32; 2]> {
    let mut s = seed | 1;
    (0..n)
        .map(|_| {
            let mut next = || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
            };
            [next(), next()]
        })
        .collect()
}

/// The symmetric convolution input `[e, a+d, b+f, c+g, |a-d|, |b-f|, |c-g|]`
/// of edge row `i`, a missing neighbour reading as zero.
fn stack(x: &[[f32; 2]], i: usize, nb: [Option<usize>; STENCIL_WIDTH]) -> [[f32; 2]; 7] {
    let get = |k: usize| nb[k].map_or([0.0; 2], |j| x[j]);
    let mut out = [x[i]; 7];
    for p in 0..3 {
        let (u, v) = (get(p), get(p + 3));
        for c in 0..2 {
            out[1 + p][c] = u[c] + v[c];
            out[4 + p][c] = (u[c] - v[c]).abs();
        }
    }
    out
}

/// The relation each stencil slot promises with respect to edge `e`, its
/// reference half-edge `h` (face A) and twin `t` (face B): which face the
/// neighbour borders, and which endpoint of `e` it shares (`p0 = head(h)`,
/// `p1 = tail(h)`, or none for the opposite edge).
fn check_stencil_row(mesh: &Mesh, e: EdgeId, row: [Option<EdgeId>; STENCIL_WIDTH]) {
    let h = mesh.edge_face_halfedge(e);
    let t = h.twin();
    let (p0, p1) = (mesh.head(h), mesh.tail(h));
    let faces = [mesh.face_of(h), mesh.face_of(t)];
    // slot -> (side, shared endpoint: Some(true) = p0, Some(false) = p1, None = opposite)
    let promise = [
        (0, Some(true)),
        (0, None),
        (0, Some(false)),
        (1, Some(false)),
        (1, None),
        (1, Some(true)),
    ];
    for (slot, (side, shares)) in promise.into_iter().enumerate() {
        let Some(face) = faces[side] else {
            assert_eq!(
                row[slot], None,
                "edge {e} slot {slot}: boundary side must be empty"
            );
            continue;
        };
        let n = row[slot].unwrap_or_else(|| panic!("edge {e} slot {slot}: missing neighbour"));
        assert_ne!(n, e, "edge {e} slot {slot} is e itself");
        assert!(
            mesh.edge_faces(n).contains(&Some(face)),
            "edge {e} slot {slot}: {n} does not border {face}"
        );
        let ends = mesh.edge_vertices(n);
        let (has0, has1) = (ends.contains(&p0), ends.contains(&p1));
        match shares {
            Some(true) => assert!(
                has0 && !has1,
                "edge {e} slot {slot}: {n} must touch p0 only"
            ),
            Some(false) => assert!(
                has1 && !has0,
                "edge {e} slot {slot}: {n} must touch p1 only"
            ),
            None => assert!(!has0 && !has1, "edge {e} slot {slot}: {n} must be opposite"),
        }
    }
}

/// The whole-mesh stencil check: rows point at the right edges as slots say.
fn check_stencil(mesh: &Mesh, data: &EdgeData) {
    let order = rows(mesh);
    assert_eq!(data.stencil.len(), STENCIL_WIDTH * order.len());
    for (i, &e) in order.iter().enumerate() {
        let nb = data.neighbours_of(i).expect("row");
        let row = nb.map(|n| n.map(|j| order[j]));
        assert_eq!(row, edge_neighbours(mesh, mesh.edge_face_halfedge(e)));
        check_stencil_row(mesh, e, row);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Rigid motion (with or without reflection), uniform scale 1e-3..1e3,
    /// vertex relabelling, face order and corner rotation leave every edge's
    /// features equal to 1e-5 relative, and its neighbours the same edges.
    #[test]
    fn features_are_invariant((spec, motion) in arb_case()) {
        let a = spec.mesh();
        let b = apply(&spec, &motion).mesh();
        prop_assert_eq!(a.num_edges(), b.num_edges());
        let (da, db) = (compute(&a), compute(&b));
        prop_assert_eq!(da.boundary_edges, db.boundary_edges);
        let (ra, rb) = (rows(&a), rows(&b));
        let mut inv = vec![0u32; motion.perm.len()];
        for (old, &new) in motion.perm.iter().enumerate() {
            inv[new as usize] = old as u32;
        }
        // b's edge -> a's edge through the vertex correspondence
        let to_a = |e: EdgeId| -> EdgeId {
            let [u, v] = b.edge_vertices(e).map(|v| inv[v.index()] as usize);
            let (u, v) = (a.vertex(u).expect("vertex"), a.vertex(v).expect("vertex"));
            a.find_halfedge(u, v).expect("edge exists in both").edge()
        };
        for (j, &eb) in rb.iter().enumerate() {
            let ea = to_a(eb);
            let i = ea.index(); // a is compact
            let (fa, fb) = (da.features_of(i).expect("row"), db.features_of(j).expect("row"));
            for k in 0..NUM_FEATURES {
                prop_assert!(close(fa[k], fb[k]), "edge {} channel {}: {:?} vs {:?}", ea, k, fa, fb);
            }
            let na = da.neighbours_of(i).expect("row").map(|n| n.map(|r| ra[r]));
            let nb = db.neighbours_of(j).expect("row").map(|n| n.map(|r| to_a(rb[r])));
            prop_assert_eq!(sides(na), sides(nb));
        }
    }

    /// Taking `t` instead of `h` exchanges `(a, b, c)` and `(d, f, g)`, keeps
    /// the features bit for bit, and leaves the symmetric convolution input
    /// `[e, a+d, b+f, c+g, |a-d|, |b-f|, |c-g|]` unchanged.
    #[test]
    fn halfedge_swap_keeps_the_symmetric_stack(spec in arb_quad_mesh(), seed in any::<u64>()) {
        let m = spec.mesh();
        let order = rows(&m);
        let mut row_of = vec![usize::MAX; m.edge_capacity()];
        order.iter().enumerate().for_each(|(i, e)| row_of[e.index()] = i);
        let x = values(order.len(), seed);
        for (i, &e) in order.iter().enumerate() {
            if m.is_boundary_edge(e) {
                continue;
            }
            let h = e.halfedge(0);
            let (nh, nt) = (edge_neighbours(&m, h), edge_neighbours(&m, h.twin()));
            prop_assert_eq!([nh[3], nh[4], nh[5], nh[0], nh[1], nh[2]], nt);
            prop_assert_eq!(edge_features(&m, h), edge_features(&m, h.twin()));
            let idx = |r: [Option<EdgeId>; 6]| r.map(|n| n.map(|n| row_of[n.index()]));
            prop_assert_eq!(stack(&x, i, idx(nh)), stack(&x, i, idx(nt)));
        }
    }

    /// Every neighbour is adjacent to its edge as its slot says.
    #[test]
    fn stencil_slots_are_adjacent_as_promised(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        check_stencil(&m, &compute(&m));
    }

    /// The per-face cached computation of `compute` equals the direct
    /// per-edge formula of `edge_features` bit for bit, degenerate or not.
    #[test]
    fn cached_rows_equal_the_direct_formula(spec in arb_quad_mesh(), picks in proptest::collection::vec(any::<prop::sample::Index>(), 0..4)) {
        let mut m = spec.mesh();
        let vs: Vec<_> = m.vertices().collect();
        for p in picks {
            let v = vs[p.index(vs.len())];
            let target = m.vertex_ring(v).next().map(|w| m.position(w));
            if let Some(target) = target {
                m.set_position(v, target).expect("finite");
            }
        }
        let data = compute(&m);
        for (i, e) in m.edges().enumerate() {
            prop_assert_eq!(data.features_of(i), Some(&edge_features(&m, m.edge_face_halfedge(e))));
        }
    }

    /// Moving vertices onto their neighbours (coincident points, collapsed
    /// diagonals and zero-area quads) never yields NaN or infinity.
    #[test]
    fn degenerate_moves_stay_finite(spec in arb_quad_mesh(), picks in proptest::collection::vec(any::<prop::sample::Index>(), 1..12)) {
        let mut m = spec.mesh();
        let vs: Vec<_> = m.vertices().collect();
        for p in picks {
            let v = vs[p.index(vs.len())];
            let target = m.vertex_ring(v).next().map(|w| m.position(w)).unwrap_or(DVec3::ZERO);
            m.set_position(v, target).expect("finite");
        }
        let data = compute(&m);
        prop_assert!(data.features.iter().all(|x| x.is_finite()));
        let r = radial(&m);
        prop_assert_eq!(r.len(), NUM_RADIAL * m.num_edges());
        prop_assert!(r.iter().all(|x| x.is_finite()));
        prop_assert!(r.chunks_exact(2).all(|row| row[0] >= 0.0 && (-1.0..=1.0).contains(&row[1])));
        let b = ball(&m);
        prop_assert_eq!(b.len(), NUM_BALL * m.num_edges());
        prop_assert!(b.iter().all(|x| x.is_finite() && x.abs() <= 8.0));
    }

    /// The radial channels do not change under rigid motion, uniform scale, relabelling and
    /// face order; the alignment of a closed mesh also not under reflection (which reverses
    /// its orientation; an open surface's volume seen from its centroid can be near zero).
    #[test]
    fn radial_channels_are_invariant((spec, motion) in arb_case()) {
        let a = spec.mesh();
        let b = apply(&spec, &motion).mesh();
        let (ra, rb) = (radial(&a), radial(&b));
        let mut inv = vec![0u32; motion.perm.len()];
        for (old, &new) in motion.perm.iter().enumerate() {
            inv[new as usize] = old as u32;
        }
        let check_alignment = !motion.reflect || a.num_boundary_edges() == 0;
        for (j, eb) in b.edges().enumerate() {
            let [u, v] = b.edge_vertices(eb).map(|v| inv[v.index()] as usize);
            let (u, v) = (a.vertex(u).expect("vertex"), a.vertex(v).expect("vertex"));
            let i = a.find_halfedge(u, v).expect("edge exists in both").edge().index();
            prop_assert!(close(ra[2 * i], rb[2 * j]), "edge {} distance {} vs {}", i, ra[2 * i], rb[2 * j]);
            if check_alignment {
                prop_assert!(close(ra[2 * i + 1], rb[2 * j + 1]), "edge {} alignment {} vs {}", i, ra[2 * i + 1], rb[2 * j + 1]);
            }
        }
    }

    /// The ball channels do not change under rigid motion, uniform scale, relabelling and face
    /// order (these meshes are far below the sample limit); the curvature of a closed mesh
    /// also not under reflection, as for the radial alignment.
    #[test]
    fn ball_channels_are_invariant((spec, motion) in arb_case()) {
        let a = spec.mesh();
        let b = apply(&spec, &motion).mesh();
        let (ra, rb) = (ball(&a), ball(&b));
        let mut inv = vec![0u32; motion.perm.len()];
        for (old, &new) in motion.perm.iter().enumerate() {
            inv[new as usize] = old as u32;
        }
        let check_curvature = !motion.reflect || a.num_boundary_edges() == 0;
        let near = |x: f32, y: f32| (x - y).abs() <= 1e-4 * x.abs().max(y.abs()).max(1.0);
        for (j, eb) in b.edges().enumerate() {
            let [u, v] = b.edge_vertices(eb).map(|v| inv[v.index()] as usize);
            let (u, v) = (a.vertex(u).expect("vertex"), a.vertex(v).expect("vertex"));
            let i = a.find_halfedge(u, v).expect("edge exists in both").edge().index();
            for k in 0..NUM_BALL {
                if k % 2 == 0 && !check_curvature {
                    continue;
                }
                let (x, y) = (ra[NUM_BALL * i + k], rb[NUM_BALL * j + k]);
                prop_assert!(near(x, y), "edge {} channel {}: {} vs {}", i, k, x, y);
            }
        }
    }

    /// Reversing every face of a closed mesh (its inward-facing copy) gives the same rows.
    #[test]
    fn radial_channels_ignore_orientation(spec in arb_closed_quad_mesh()) {
        let a = spec.mesh();
        let mut flipped = spec.clone();
        flipped.quads.iter_mut().for_each(|q| q.reverse());
        let b = flipped.mesh();
        let (ra, rb) = (radial(&a), radial(&b));
        for (j, eb) in b.edges().enumerate() {
            let [u, v] = b.edge_vertices(eb);
            let (u, v) = (a.vertex(u.index()).expect("vertex"), a.vertex(v.index()).expect("vertex"));
            let i = a.find_halfedge(u, v).expect("edge exists in both").edge().index();
            prop_assert!(close(ra[2 * i], rb[2 * j]) && close(ra[2 * i + 1], rb[2 * j + 1]));
        }
    }
}

/// On a sphere every edge lies about one RMS radius out and faces away from the centre; the
/// same shape at two tessellations gives nearly the same rows.
#[test]
fn sphere_edges_face_outward_at_unit_distance() {
    for n in [2, 6] {
        let m = cube_sphere(n, true).mesh();
        for row in radial(&m).chunks_exact(2) {
            assert!((row[0] - 1.0).abs() < 0.1, "n {n}: distance {}", row[0]);
            assert!(row[1] > 0.95, "n {n}: alignment {}", row[1]);
        }
    }
    // A flat grid: every normal is perpendicular to the in-plane radial directions.
    let g = grid(6, 6).mesh();
    assert!(radial(&g).chunks_exact(2).all(|r| r[1].abs() < 1e-6));
}

#[test]
fn compute_into_reuses_buffers_and_matches_compute() {
    let big = cube_sphere(4, true).mesh();
    let small = grid(2, 1).mesh();
    let mut d = EdgeData::default();
    for m in [&big, &small, &big] {
        compute_into(m, &mut d);
        assert_eq!(d, compute(m));
        assert_eq!(d.features.len(), NUM_FEATURES * m.num_edges());
    }
}

#[test]
fn batch_matches_one_by_one_in_order() {
    // Enough edges for the parallel path and a small batch for the serial one.
    let meshes: Vec<Mesh> = (0..6)
        .map(|k| {
            if k % 2 == 0 {
                cube_sphere(12, true).mesh()
            } else {
                torus(40 + k, 30).mesh()
            }
        })
        .collect();
    let refs: Vec<&Mesh> = meshes.iter().collect();
    assert!(meshes.iter().map(|m| m.num_edges()).sum::<usize>() > 10_000);
    for batch in [&refs[..], &refs[..2]] {
        let out = compute_batch(batch);
        assert_eq!(out.len(), batch.len());
        for (d, m) in out.iter().zip(batch) {
            assert_eq!(d, &compute(m));
        }
    }
}

/// Remove face f0 of a two-quad strip with raw edits, leaving deleted edge
/// slots 0..3 in front of the live ones:
///
/// ```text
/// 3 --- 4 --- 5        3 --- 4
/// | f1  | f0  |   ->   | f1  |
/// 0 --- 1 --- 2        0 --- 1
/// ```
fn strip_with_hole() -> Mesh {
    use quadmesh_core::unchecked::UncheckedEdits;
    let p = [[0., 0.], [1., 0.], [2., 0.], [0., 1.], [1., 1.], [2., 1.]]
        .map(|[x, y]| DVec3::new(x, y, 0.3 * x * y));
    let mut m = Mesh::from_quads(&p, &[[1, 2, 5, 4], [0, 1, 4, 3]]).expect("valid strip");
    let v = |i: usize| m.vertex(i).expect("vertex");
    let (v0, v1, v2, v3, v4, v5) = (v(0), v(1), v(2), v(3), v(4), v(5));
    let he = |m: &Mesh, a, b| m.find_halfedge(a, b).expect("half-edge");
    let f0 = m.face_of(he(&m, v1, v2)).expect("face");
    let inner = he(&m, v4, v1); // f0's side of the shared edge
    let (h34, h10) = (he(&m, v3, v4), he(&m, v1, v0));
    let dead = [
        he(&m, v1, v2).edge(),
        he(&m, v2, v5).edge(),
        he(&m, v5, v4).edge(),
    ];
    m.raw_set_face(inner, None);
    m.raw_link(h34, inner);
    m.raw_link(inner, h10);
    m.raw_set_vertex_halfedge(v4, Some(inner));
    m.raw_set_vertex_halfedge(v1, Some(h10));
    for e in dead {
        m.raw_delete_edge(e);
    }
    m.raw_delete_vertex(v2);
    m.raw_delete_vertex(v5);
    m.raw_delete_face(f0);
    m.check_invariants().expect("valid after removing f0");
    m
}

#[test]
fn non_compact_mesh_uses_dense_ranks() {
    let m = strip_with_hole();
    assert!(!m.is_compact());
    assert!(
        m.edges().next().map(|e| e.index()) > Some(0),
        "a deleted slot comes first"
    );
    let d = compute(&m);
    check_stencil(&m, &d);
    assert!(
        d.stencil
            .iter()
            .all(|&s| (-1..m.num_edges() as i32).contains(&s))
    );
    let mut c = m.clone();
    c.compact();
    assert_eq!(d, compute(&c));
    assert_eq!(d.boundary_edges, 4);
}

#[test]
fn non_quad_faces_use_the_direct_formula() {
    // A quad and a triangle sharing an edge (polygon meshes are allowed by
    // the core): features stay finite, the stencil adjacency holds.
    //
    // 3 --- 2
    // |     | \
    // 0 --- 1 - 4
    let p = [[0., 0.], [1., 0.], [1., 1.], [0., 1.], [2., 0.]].map(|[x, y]| DVec3::new(x, y, 0.0));
    let faces: [&[u32]; 2] = [&[0, 1, 2, 3], &[1, 4, 2]];
    let m = Mesh::from_polygons(&p, &faces).expect("valid polygon mesh");
    let d = compute(&m);
    assert!(d.features.iter().all(|x| x.is_finite()));
    for (i, e) in m.edges().enumerate() {
        assert_eq!(
            d.features_of(i),
            Some(&edge_features(&m, m.edge_face_halfedge(e)))
        );
        assert_eq!(
            d.neighbours_of(i)
                .expect("row")
                .map(|n| n.map(|j| rows(&m)[j])),
            edge_neighbours(&m, m.edge_face_halfedge(e))
        );
    }
    assert_eq!(d.boundary_edges, 5);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The stencil-only pass gives exactly the stencil of `compute`.
    #[test]
    fn stencil_only_pass_equals_compute(spec in arb_quad_mesh()) {
        let m = spec.mesh();
        let mut s = Vec::new();
        quadmesh_features::stencil_into(&m, &mut s);
        prop_assert_eq!(&s, &compute(&m).stencil);
    }
}
