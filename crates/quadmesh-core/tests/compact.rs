//! Deleting elements with the raw edits, then compacting: the invariants hold
//! at every step and element maps follow the remap.

use quadmesh_core::unchecked::UncheckedEdits;
use quadmesh_core::{DVec3, EdgeMap, FaceMap, Mesh, VertexMap};

/// An `nx` by `ny` grid of unit quads whose vertex ids start at `base`,
/// offset by `shift`: positions and quads to append.
fn grid(nx: u32, ny: u32, base: u32, shift: DVec3) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let mut p = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            p.push(DVec3::new(i as f64, j as f64, 0.0) + shift);
        }
    }
    let id = |i: u32, j: u32| base + j * (nx + 1) + i;
    let mut q = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            q.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (p, q)
}

/// Edge key by endpoint positions, to follow edges across a remap.
fn edge_key(m: &Mesh, e: quadmesh_core::EdgeId) -> [[i64; 3]; 2] {
    let [a, b] = m.edge_vertices(e);
    let k = |v| (m.position(v) * 4.0).as_i64vec3().to_array();
    let (ka, kb) = (k(a), k(b));
    if ka <= kb { [ka, kb] } else { [kb, ka] }
}

#[test]
fn delete_isolated_quad_component_and_compact() {
    // The isolated quad comes first, so compaction shifts every id.
    let (mut pos, mut quads) = grid(1, 1, 0, DVec3::new(10.0, 0.0, 0.0));
    let (gp, gq) = grid(2, 2, pos.len() as u32, DVec3::ZERO);
    pos.extend(gp.iter().copied());
    quads.extend(gq.iter().copied());
    let mut m = Mesh::from_quads(&pos, &quads).expect("valid");
    m.check_invariants().expect("valid");
    assert_eq!(m.num_components(), 2);

    // Per-element data: each slot remembers its old index / key.
    let mut emap = EdgeMap::from_vec(m.edges().map(|e| (e.index(), edge_key(&m, e))).collect());
    let mut vmap = VertexMap::new(&m, DVec3::ZERO);
    for v in m.vertices() {
        vmap[v] = m.position(v);
    }
    let mut fmap = FaceMap::from_vec(m.faces().map(|f| f.index()).collect());

    // Delete face 0 with its edges and vertices, raw edit by raw edit.
    let f0 = m.face(0).expect("face 0");
    let hs: Vec<_> = m.face_halfedges(f0).collect();
    let vs: Vec<_> = m.face_vertices(f0).collect();
    m.raw_delete_face(f0);
    for h in &hs {
        m.raw_delete_edge(h.edge());
    }
    for v in vs {
        m.raw_delete_vertex(v);
    }
    m.check_invariants().expect("valid with deleted slots");
    assert!(!m.is_compact());
    assert_eq!((m.num_vertices(), m.num_edges(), m.num_faces()), (9, 12, 4));
    assert_eq!(m.num_components(), 1);
    assert_eq!(m.euler_characteristic(), 1);
    let old = m.clone();

    let remap = m.compact();
    m.check_invariants().expect("valid after compaction");
    assert!(m.is_compact());
    for e in old.edges() {
        let new = remap.edge(e).expect("live edge survives");
        assert_eq!(edge_key(&m, new), edge_key(&old, e));
    }
    assert_eq!(remap.edge_indices()[..4], [u32::MAX; 4]);
    assert_eq!(
        remap.vertex_indices()[..5],
        [u32::MAX, u32::MAX, u32::MAX, u32::MAX, 0]
    );
    emap.remap(&remap);
    vmap.remap(&remap);
    fmap.remap(&remap);
    assert_eq!(emap.len(), m.num_edges());
    assert_eq!(vmap.len(), m.num_vertices());
    assert_eq!(fmap.as_slice(), &[1, 2, 3, 4]);
    for e in m.edges() {
        assert_eq!(emap[e].1, edge_key(&m, e), "edge data follows {e}");
        assert_eq!(emap[e].0, e.index() + 4);
    }
    for v in m.vertices() {
        assert_eq!(vmap[v], m.position(v));
    }
    // The result is exactly the grid built on its own.
    let shifted: Vec<[u32; 4]> = gq.iter().map(|q| q.map(|i| i - 4)).collect();
    assert_eq!(m, Mesh::from_quads(&gp, &shifted).expect("grid"));
    // Compacting a compact mesh changes nothing and maps every id to itself.
    let again = m.clone();
    let id = m.compact();
    assert_eq!(m, again);
    assert!(m.edges().all(|e| id.edge(e) == Some(e)));
}

#[test]
fn punch_a_hole_and_compact() {
    // Remove the centre face of a 3x3 grid: its loop becomes a hole.
    let (pos, quads) = grid(3, 3, 0, DVec3::ZERO);
    let mut m = Mesh::from_quads(&pos, &quads).expect("valid");
    let centre = m.face(4).expect("centre");
    let hs: Vec<_> = m.face_halfedges(centre).collect();
    for &h in &hs {
        m.raw_set_face(h, None);
    }
    m.raw_delete_face(centre);
    for &h in &hs {
        let v = m.tail(h);
        m.adjust_vertex_halfedge(v);
    }
    m.check_invariants().expect("valid with a hole");
    assert_eq!(m.num_boundary_loops(), 2);
    assert_eq!(m.euler_characteristic(), 0);
    assert_eq!(m.genus(), 0);
    let mut fmap = FaceMap::from_vec((0..9).collect::<Vec<u32>>());
    let remap = m.compact();
    m.check_invariants().expect("valid after compaction");
    fmap.remap(&remap);
    assert_eq!(fmap.as_slice(), &[0, 1, 2, 3, 5, 6, 7, 8]);
    assert_eq!(m.num_faces(), 8);
    assert_eq!(m.num_boundary_edges(), 16);
    assert_eq!(remap.face_indices()[4], u32::MAX);
    assert_eq!(remap.face_indices()[5], 4);
}
