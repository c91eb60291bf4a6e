//! One fixture per refusal branch (and a few successes). Every call goes
//! through `check`, which also asserts that a refusal left the mesh exactly
//! as it was and that a success keeps every invariant and provenance.

mod common;

use quadmesh_core::testing::{cube_sphere, grid, torus};
use quadmesh_core::{DVec3, EdgeId, FaceId, Mesh, VertexId};
use quadmesh_ops::{
    OpError, OpRecord, Pivot, Placement, RotateDir, diagonal_collapse, doublet_remove,
    edge_collapse, edge_rotate, vertex_rotate,
};

type OpFn<'a> = Box<dyn FnOnce(&mut Mesh, &mut OpRecord) -> Result<(), OpError> + 'a>;

/// Run `op` on `mesh` and compare with `expected`: `Ok(())` or an error
/// predicate.
fn check(mesh: &Mesh, op: OpFn<'_>, expected: Result<(), fn(&OpError) -> bool>) -> Mesh {
    let mut m = mesh.clone();
    let mut rec = OpRecord::new();
    let r = op(&mut m, &mut rec);
    match (&r, expected) {
        (Ok(()), Ok(())) => {}
        (Err(e), Err(pred)) => assert!(pred(e), "unexpected refusal {e:?}"),
        (r, _) => panic!("unexpected result {r:?}"),
    }
    common::check_step(mesh, &m, r, &rec);
    m
}

fn v(m: &Mesh, i: usize) -> VertexId {
    m.vertex(i).expect("vertex")
}
fn face_with(m: &Mesh, corners: [usize; 4]) -> FaceId {
    m.faces()
        .find(|&f| {
            let c = m.quad_vertices(f).expect("quad").map(|x| x.index());
            (0..4).any(|s| (0..4).all(|k| c[(s + k) % 4] == corners[k]))
        })
        .expect("face")
}
fn edge(m: &Mesh, a: usize, b: usize) -> EdgeId {
    m.find_halfedge(v(m, a), v(m, b)).expect("edge").edge()
}

/// ```text
///  12--13--14--15
///  |   |   |   |
///  8---9---10--11
///  |   | g/ |  |       the centre quad of a 3x3 grid split into a doublet:
///  |   | 16 f  |       f = (5, 6, 10, 16), g = (5, 16, 10, 9); 16 has valence 2
///  4---5---6---7
///  |   |   |   |
///  0---1---2---3
/// ```
fn grid_with_doublet() -> Mesh {
    let spec = grid(3, 3);
    let mut pos = spec.positions.clone();
    pos.push(DVec3::new(1.6, 1.4, 0.0));
    let mut quads: Vec<[u32; 4]> = spec
        .quads
        .iter()
        .copied()
        .filter(|q| *q != [5, 6, 10, 9])
        .collect();
    quads.push([5, 6, 10, 16]);
    quads.push([5, 16, 10, 9]);
    Mesh::from_quads(&pos, &quads).expect("valid doublet mesh")
}

/// ```text
///   a ----- b        two quads glued along all four edges: (a, b, c, d) and
///   |       |        (a, d, c, b), a closed sphere (V 4, E 4, F 2); every
///   d ----- c        vertex is a doublet centre
/// ```
/// The builder rejects it (duplicate face), but operators reach it: the
/// cube, greedily collapsed and cleaned until nothing applies, ends here.
fn pillow() -> Mesh {
    let mut m = cube_sphere(1, false).mesh();
    let mut rec = OpRecord::new();
    loop {
        let mut done = false;
        'search: for f in m.faces().collect::<Vec<_>>() {
            for c in m.quad_vertices(f).expect("quad") {
                if diagonal_collapse(&mut m, f, c, Placement::Midpoint, &mut rec).is_ok() {
                    quadmesh_ops::clean(&mut m);
                    done = true;
                    break 'search;
                }
            }
        }
        if !done {
            break;
        }
    }
    assert_eq!((m.num_vertices(), m.num_edges(), m.num_faces()), (4, 4, 2));
    m
}

// ---- edge_rotate -------------------------------------------------------

#[test]
fn edge_rotate_refuses_boundary_edge() {
    let m = grid(2, 1).mesh();
    let e = edge(&m, 0, 1);
    check(
        &m,
        Box::new(move |m, r| edge_rotate(m, e, RotateDir::Clockwise, r)),
        Err(|e| matches!(e, OpError::BoundaryEdge { .. })),
    );
}

#[test]
fn edge_rotate_inner_edge_of_grid_both_ways() {
    let m = grid(2, 1).mesh();
    let e = edge(&m, 1, 4);
    for dir in [RotateDir::Clockwise, RotateDir::CounterClockwise] {
        let out = check(&m, Box::new(move |m, r| edge_rotate(m, e, dir, r)), Ok(()));
        let [a, b] = out.edge_vertices(e);
        let mut ends = [a.index(), b.index()];
        ends.sort();
        // 0 1 2 / 3 4 5: CCW joins (2, 3), CW joins (0, 5)
        let want = if dir == RotateDir::CounterClockwise {
            [2, 3]
        } else {
            [0, 5]
        };
        assert_eq!(ends, want, "{dir:?}");
    }
}

#[test]
fn edge_rotate_refuses_at_a_doublet() {
    // rotating (5, 16) inside f and g: the hexagon repeats 10, so one way
    // a new quad would use it twice and the other way the new edge exists
    let m = grid_with_doublet();
    let e = edge(&m, 5, 16);
    check(
        &m,
        Box::new(move |m, r| edge_rotate(m, e, RotateDir::CounterClockwise, r)),
        Err(|e| {
            matches!(
                e,
                OpError::RepeatedCorner { .. } | OpError::AlreadyJoined { .. }
            )
        }),
    );
    check(
        &m,
        Box::new(move |m, r| edge_rotate(m, e, RotateDir::Clockwise, r)),
        Err(|e| {
            matches!(
                e,
                OpError::RepeatedCorner { .. } | OpError::AlreadyJoined { .. }
            )
        }),
    );
}

#[test]
fn edge_rotate_refuses_existing_edge() {
    // A torus of 3 x 3 after one diagonal collapse: some hexagons have
    // opposite corners that are already joined across the torus.
    let m = collapsed_torus();
    let found = m.edges().any(|e| {
        [RotateDir::Clockwise, RotateDir::CounterClockwise]
            .iter()
            .any(|&dir| {
                let mut mm = m.clone();
                let mut rec = OpRecord::new();
                let r = edge_rotate(&mut mm, e, dir, &mut rec);
                common::check_step(&m, &mm, r, &rec);
                matches!(r, Err(OpError::AlreadyJoined { .. }))
            })
    });
    assert!(found);
}

// ---- vertex_rotate -------------------------------------------------------

#[test]
fn vertex_rotate_refuses_boundary_vertex() {
    let m = grid(3, 3).mesh();
    let b = v(&m, 1);
    check(
        &m,
        Box::new(move |m, r| vertex_rotate(m, b, r)),
        Err(|e| matches!(e, OpError::BoundaryVertex { .. })),
    );
}

#[test]
fn vertex_rotate_on_grid_and_cube() {
    let m = grid(3, 3).mesh();
    let c = v(&m, 5);
    let out = check(&m, Box::new(move |m, r| vertex_rotate(m, c, r)), Ok(()));
    let mut ring: Vec<usize> = out.vertex_ring(c).map(|x| x.index()).collect();
    ring.sort();
    assert_eq!(
        ring,
        vec![0, 2, 8, 10],
        "edges now go to the old diagonal corners"
    );
    let m = cube_sphere(1, false).mesh();
    let c = v(&m, 0);
    check(&m, Box::new(move |m, r| vertex_rotate(m, c, r)), Ok(()));
}

#[test]
fn vertex_rotate_refuses_singlet_next_to_doublet() {
    // around 5, the doublet centre 16 lies between two quads whose far
    // corner is 10: the rotated quad (5, 10, 16, 10) would be a singlet
    let m = grid_with_doublet();
    let c = v(&m, 5);
    check(
        &m,
        Box::new(move |m, r| vertex_rotate(m, c, r)),
        Err(|e| matches!(e, OpError::WouldCreateSinglet { .. })),
    );
}

#[test]
fn vertex_rotate_refuses_existing_edge() {
    let m = collapsed_torus();
    let found = m.vertices().any(|x| {
        let mut mm = m.clone();
        let mut rec = OpRecord::new();
        let r = vertex_rotate(&mut mm, x, &mut rec);
        common::check_step(&m, &mm, r, &rec);
        matches!(r, Err(OpError::AlreadyJoined { .. }))
    });
    assert!(found);
}

// ---- diagonal_collapse ----------------------------------------------------

#[test]
fn diagonal_collapse_refuses_not_a_corner() {
    let m = grid(2, 2).mesh();
    let f = face_with(&m, [0, 1, 4, 3]);
    let x = v(&m, 8);
    check(
        &m,
        Box::new(move |m, r| diagonal_collapse(m, f, x, Placement::Midpoint, r).map(|_| ())),
        Err(|e| matches!(e, OpError::NotACorner { .. })),
    );
}

#[test]
fn diagonal_collapse_refuses_pinch_of_two_boundary_vertices() {
    // grid 2 x 2, face (0, 1, 4, 3): corners 1 and 3 are both on the boundary
    let m = grid(2, 2).mesh();
    let f = face_with(&m, [0, 1, 4, 3]);
    let keep = v(&m, 1);
    check(
        &m,
        Box::new(move |m, r| diagonal_collapse(m, f, keep, Placement::Midpoint, r).map(|_| ())),
        Err(|e| matches!(e, OpError::BothOnBoundary { .. })),
    );
    // the other diagonal (0, 4) is fine: 4 is interior; keep 0 at its place
    let keep = v(&m, 0);
    let out = check(
        &m,
        Box::new(move |m, r| diagonal_collapse(m, f, keep, Placement::Keep, r).map(|_| ())),
        Ok(()),
    );
    assert_eq!(out.position(keep), DVec3::ZERO);
}

#[test]
fn diagonal_collapse_placements() {
    let m = cube_sphere(2, false).mesh();
    let f = m.faces().next().expect("face");
    let c = m.quad_vertices(f).expect("quad");
    let (p0, p2) = (m.position(c[0]), m.position(c[2]));
    let target = DVec3::new(0.1, 0.2, 0.3);
    for (pl, want) in [
        (Placement::Midpoint, (p0 + p2) * 0.5),
        (Placement::Keep, p0),
        (Placement::Other, p2),
        (Placement::At(target), target),
    ] {
        let keep = c[0];
        let out = check(
            &m,
            Box::new(move |m, r| diagonal_collapse(m, f, keep, pl, r).map(|_| ())),
            Ok(()),
        );
        assert_eq!(out.position(keep), want, "{pl:?}");
    }
    let keep = c[0];
    check(
        &m,
        Box::new(move |m, r| {
            diagonal_collapse(m, f, keep, Placement::At(DVec3::NAN), r).map(|_| ())
        }),
        Err(|e| matches!(e, OpError::NonFinitePosition { .. })),
    );
}

#[test]
fn diagonal_collapse_refuses_singlet_through_doublet_corner() {
    // f = (5, 6, 10, 16): collapsing 5 with 10 would fold g = (5, 16, 10, 9)
    // into (5, 16, 5, 9), a singlet; refused, and fine after cleaning
    let m = grid_with_doublet();
    let f = face_with(&m, [5, 6, 10, 16]);
    let keep = v(&m, 5);
    check(
        &m,
        Box::new(move |m, r| diagonal_collapse(m, f, keep, Placement::Midpoint, r).map(|_| ())),
        Err(|e| matches!(e, OpError::WouldCreateSinglet { vertex, .. } if vertex.index() == 16)),
    );
    let mut cleaned = m.clone();
    assert_eq!(quadmesh_ops::clean(&mut cleaned).doublets_removed, 1);
    cleaned.check_invariants().expect("valid");
    let f = cleaned
        .faces()
        .find(|&f| {
            cleaned.quad_vertices(f).expect("q").contains(&keep)
                && cleaned
                    .quad_vertices(f)
                    .expect("q")
                    .contains(&v(&cleaned, 10))
        })
        .expect("merged quad");
    check(
        &cleaned,
        Box::new(move |m, r| diagonal_collapse(m, f, keep, Placement::Midpoint, r).map(|_| ())),
        Ok(()),
    );
}

#[test]
fn diagonal_collapse_refuses_joined_and_link() {
    let m = collapsed_torus();
    let mut joined = false;
    let mut link = false;
    for f in m.faces() {
        for c in m.quad_vertices(f).expect("quad") {
            let mut mm = m.clone();
            let mut rec = OpRecord::new();
            let r = diagonal_collapse(&mut mm, f, c, Placement::Midpoint, &mut rec).map(|_| ());
            common::check_step(&m, &mm, r, &rec);
            joined |= matches!(r, Err(OpError::AlreadyJoined { .. }));
            link |= matches!(r, Err(OpError::LinkCondition { .. }));
        }
    }
    assert!(joined && link);
}

#[test]
fn diagonal_collapse_of_doublet_quad_equals_doublet_removal() {
    // in the small doublet square, collapsing v=4 into b=1 removes the doublet
    // ```
    // 3-------2
    // |  g  / |
    // |   4   |   f = (0, 1, 2, 4), g = (0, 4, 2, 3)
    // | /   f |
    // 0-------1
    // ```
    let pos = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.6, 0.4, 0.0),
    ];
    let m = Mesh::from_quads(&pos, &[[0, 1, 2, 4], [0, 4, 2, 3]]).expect("valid");
    let f = face_with(&m, [0, 1, 2, 4]);
    let keep = v(&m, 1);
    let out = check(
        &m,
        Box::new(move |m, r| diagonal_collapse(m, f, keep, Placement::Keep, r).map(|_| ())),
        Ok(()),
    );
    assert_eq!(out.num_faces(), 1);
    let d = v(&m, 4);
    let out2 = check(
        &m,
        Box::new(move |m, r| doublet_remove(m, d, r).map(|_| ())),
        Ok(()),
    );
    assert_eq!(
        out.face_corner_lists().len(),
        out2.face_corner_lists().len()
    );
}

// ---- edge_collapse -------------------------------------------------------

#[test]
fn edge_collapse_refusals() {
    let m = grid(3, 3).mesh();
    let b = edge(&m, 0, 1);
    check(
        &m,
        Box::new(move |m, r| {
            edge_collapse(m, b, Pivot::LowerValence, Placement::Midpoint, r).map(|_| ())
        }),
        Err(|e| matches!(e, OpError::BoundaryEdge { .. })),
    );
    let e = edge(&m, 5, 6);
    let far = v(&m, 0);
    check(
        &m,
        Box::new(move |m, r| {
            edge_collapse(m, e, Pivot::Vertex(far), Placement::Midpoint, r).map(|_| ())
        }),
        Err(|e| matches!(e, OpError::NotAnEndpoint { .. })),
    );
    // pivot on the boundary: the rotation needs an interior vertex
    let e = edge(&m, 1, 5);
    let p = v(&m, 1);
    check(
        &m,
        Box::new(move |m, r| {
            edge_collapse(m, e, Pivot::Vertex(p), Placement::Midpoint, r).map(|_| ())
        }),
        Err(|e| matches!(e, OpError::BoundaryVertex { .. })),
    );
    // ... but LowerValence falls back to the interior endpoint; 1 stays on the boundary
    let out = check(
        &m,
        Box::new(move |m, r| {
            edge_collapse(m, e, Pivot::LowerValence, Placement::Other, r).map(|_| ())
        }),
        Ok(()),
    );
    assert_eq!(out.position(v(&m, 5)), m.position(p));
    // pivot 5 has the doublet centre 16 in its ring: singlet refused
    let m = grid_with_doublet();
    let e = edge(&m, 5, 6);
    let p = v(&m, 5);
    check(
        &m,
        Box::new(move |m, r| {
            edge_collapse(m, e, Pivot::Vertex(p), Placement::Midpoint, r).map(|_| ())
        }),
        Err(|e| matches!(e, OpError::WouldCreateSinglet { .. })),
    );
}

#[test]
fn edge_collapse_refuses_link_condition() {
    let m = collapsed_cube();
    let found = m.edges().any(|e| {
        m.edge_vertices(e).iter().any(|&p| {
            let mut mm = m.clone();
            let mut rec = OpRecord::new();
            let r = edge_collapse(&mut mm, e, Pivot::Vertex(p), Placement::Midpoint, &mut rec)
                .map(|_| ());
            common::check_step(&m, &mm, r, &rec);
            matches!(r, Err(OpError::LinkCondition { .. }))
        })
    });
    assert!(found);
}

#[test]
fn edge_collapse_on_cube_keeps_shape_counts() {
    let m = cube_sphere(1, false).mesh();
    for e in m.edges() {
        let out = check(
            &m,
            Box::new(move |m, r| {
                edge_collapse(m, e, Pivot::LowerValence, Placement::Midpoint, r).map(|_| ())
            }),
            Ok(()),
        );
        assert_eq!(
            (out.num_vertices(), out.num_edges(), out.num_faces()),
            (7, 10, 5)
        );
    }
}

// ---- doublet_remove -------------------------------------------------------

#[test]
fn doublet_remove_refusals_and_success() {
    let m = grid_with_doublet();
    let d = v(&m, 16);
    let out = check(
        &m,
        Box::new(move |m, r| doublet_remove(m, d, r).map(|_| ())),
        Ok(()),
    );
    assert_eq!(out.num_faces(), 9);
    let inner = v(&m, 5);
    check(
        &m,
        Box::new(move |m, r| doublet_remove(m, inner, r).map(|_| ())),
        Err(|e| matches!(e, OpError::NotDoublet { valence: 5, .. })),
    );
    let corner = v(&m, 0);
    check(
        &m,
        Box::new(move |m, r| doublet_remove(m, corner, r).map(|_| ())),
        Err(|e| matches!(e, OpError::BoundaryVertex { .. })),
    );
}

#[test]
fn doublet_remove_refuses_pillow() {
    let m = pillow();
    m.check_invariants().expect("pillow is valid");
    for x in m.vertices().collect::<Vec<_>>() {
        check(
            &m,
            Box::new(move |m, r| doublet_remove(m, x, r).map(|_| ())),
            Err(|e| matches!(e, OpError::WouldCreateSinglet { .. })),
        );
    }
    // and nothing else applies to it either
    let mut rec = OpRecord::new();
    for f in m.faces() {
        for c in m.quad_vertices(f).expect("quad") {
            let mut mm = m.clone();
            let r = diagonal_collapse(&mut mm, f, c, Placement::Midpoint, &mut rec).map(|_| ());
            assert!(r.is_err());
            common::check_step(&m, &mm, r, &rec);
        }
    }
    let mut mm = m.clone();
    assert_eq!(quadmesh_ops::clean(&mut mm).doublets_left, 4);
    assert_eq!(mm, m);
}

// ---- shared fixtures ------------------------------------------------------

/// torus 3 x 3 after collapsing the first face on its first corner: its
/// short cycles make some opposite corners already adjacent.
fn collapsed_torus() -> Mesh {
    let mut m = torus(3, 3).mesh();
    let f = m.faces().next().expect("face");
    let c = m.quad_vertices(f).expect("quad")[0];
    diagonal_collapse(&mut m, f, c, Placement::Midpoint, &mut OpRecord::new()).expect("collapse");
    m
}

/// the cube after one diagonal collapse (7 vertices, 10 edges, 5 faces).
fn collapsed_cube() -> Mesh {
    let mut m = cube_sphere(1, false).mesh();
    let f = m.faces().next().expect("face");
    let c = m.quad_vertices(f).expect("quad")[0];
    diagonal_collapse(&mut m, f, c, Placement::Midpoint, &mut OpRecord::new()).expect("collapse");
    m
}
