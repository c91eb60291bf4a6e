//! Shared checks for the operator tests.
#![allow(dead_code)]

use quadmesh_core::testing::MeshSpec;
use quadmesh_core::{DVec3, EdgeId, Mesh};
use quadmesh_ops::{OpError, OpRecord};

/// Every face has four distinct corners and every edge two distinct faces
/// (the storage-level meaning of "no singlet, no fold").
pub fn assert_no_folds(m: &Mesh) {
    for f in m.faces() {
        let c = m.quad_vertices(f).expect("quad");
        for i in 0..4 {
            for j in 0..i {
                assert_ne!(c[i], c[j], "face {f} repeats a corner: {c:?}");
            }
        }
    }
    for e in m.edges() {
        let [a, b] = m.edge_faces(e);
        if a.is_some() {
            assert_ne!(a, b, "edge {e} has one face on both sides");
        }
    }
}

/// Check the result of one operator call against the mesh before it.
pub fn check_step(before: &Mesh, after: &Mesh, result: Result<(), OpError>, rec: &OpRecord) {
    match result {
        Err(_) => {
            assert_eq!(before, after, "a refused operator changed the mesh");
            assert_eq!(rec.kind(), None);
        }
        Ok(()) => {
            after.check_invariants().expect("invariants after operator");
            assert_no_folds(after);
            assert_eq!(after.euler_characteristic(), before.euler_characteristic());
            let kind = rec.kind().expect("record names the operator");
            let (dv, de, df) = kind.delta();
            assert_eq!(
                after.num_vertices() as i64 - before.num_vertices() as i64,
                dv,
                "{kind:?} vertex count"
            );
            assert_eq!(
                after.num_edges() as i64 - before.num_edges() as i64,
                de,
                "{kind:?}"
            );
            assert_eq!(
                after.num_faces() as i64 - before.num_faces() as i64,
                df,
                "{kind:?}"
            );
            assert_eq!(rec.removed_vertices().len() as i64, -dv);
            assert_eq!(rec.removed_edges().len() as i64, -de);
            assert_eq!(rec.removed_faces().len() as i64, -df);
            for &v in rec.removed_vertices() {
                assert!(after.is_vertex_deleted(v));
            }
            for &f in rec.removed_faces() {
                assert!(after.is_face_deleted(f));
            }
            check_provenance(before, after, rec);
        }
    }
}

/// Provenance is a partition: each old edge stands in exactly one survivor,
/// every survivor stands for itself.
pub fn check_provenance(before: &Mesh, after: &Mesh, rec: &OpRecord) {
    let mut seen = vec![0u32; before.edge_capacity()];
    let mut total = 0;
    for e in after.edges() {
        let prov: Vec<EdgeId> = rec.provenance(e).collect();
        assert_eq!(prov[0], e);
        for &old in &prov {
            assert!(!before.is_edge_deleted(old), "provenance names a dead edge");
            seen[old.index()] += 1;
            total += 1;
        }
    }
    assert_eq!(
        total,
        before.num_edges(),
        "provenance covers every old edge once"
    );
    for e in before.edges() {
        assert_eq!(
            seen[e.index()],
            1,
            "old edge {e} in {} provenances",
            seen[e.index()]
        );
        let s = rec.merged_into(e);
        assert!(!after.is_edge_deleted(s));
    }
    for &(r, s) in rec.merges() {
        assert!(after.is_edge_deleted(r));
        assert!(!after.is_edge_deleted(s));
    }
}

/// Split each quad of `spec` into two triangles, on the diagonal chosen by
/// `diag[i % diag.len()]` (false: 0-2, true: 1-3).
pub fn triangulate(spec: &MeshSpec, diag: &[bool]) -> Mesh {
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for (i, q) in spec.quads.iter().enumerate() {
        let d = !diag.is_empty() && diag[i % diag.len()];
        if d {
            faces.push(vec![q[0], q[1], q[3]]);
            faces.push(vec![q[1], q[2], q[3]]);
        } else {
            faces.push(vec![q[0], q[1], q[2]]);
            faces.push(vec![q[0], q[2], q[3]]);
        }
    }
    match Mesh::from_polygons(&spec.positions, &faces) {
        Ok(m) => m,
        Err(e) => panic!("a triangulated quad mesh is valid: {e}"),
    }
}

/// Build a polygon mesh fixture (it must be valid).
pub fn polygons(positions: &[DVec3], faces: &[Vec<u32>]) -> Mesh {
    match Mesh::from_polygons(positions, faces) {
        Ok(m) => m,
        Err(e) => panic!("fixture must be valid: {e}"),
    }
}

/// Shorthand for a point.
pub fn p(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A regular tetrahedron (4 triangles, closed).
pub fn tetrahedron() -> Mesh {
    let v = [
        p(1.0, 1.0, 1.0),
        p(1.0, -1.0, -1.0),
        p(-1.0, 1.0, -1.0),
        p(-1.0, -1.0, 1.0),
    ];
    polygons(
        &v,
        &[vec![0, 1, 2], vec![0, 3, 1], vec![0, 2, 3], vec![1, 3, 2]],
    )
}

/// An octahedron (8 triangles, closed, every vertex of valence 4).
pub fn octahedron() -> Mesh {
    let v = [
        p(1.0, 0.0, 0.0),
        p(-1.0, 0.0, 0.0),
        p(0.0, 1.0, 0.0),
        p(0.0, -1.0, 0.0),
        p(0.0, 0.0, 1.0),
        p(0.0, 0.0, -1.0),
    ];
    let f = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    polygons(&v, &f.map(|t| t.to_vec()))
}
