//! Labels through conversion and simplification (`convert_labelled`,
//! `simplify_labelled`): one label per output face, no new label, label
//! boundaries kept as the same polylines, label area shares kept within a
//! stated tolerance, exact provenance, valid meshes; and one label everywhere
//! changes nothing.

mod common;

use std::collections::{BTreeSet, VecDeque};

use common::triangulate;
use proptest::prelude::*;
use quadmesh_core::labels::label_areas;
use quadmesh_core::testing::{arb_closed_quad_mesh, arb_quad_mesh, grid};
use quadmesh_core::{DVec3, FaceMap, Mesh, write_obj};
use quadmesh_ops::quadrangulate::{
    ConvertError, ConvertOptions, LabelledConversion, Method, convert, convert_labelled,
};
use quadmesh_ops::{
    GeometricPriority, LabelledSimplifyError, SimplifyOptions, SimplifyStatus, simplify_labelled,
};

/// The largest change of a label's share of the surface area allowed, for an
/// input of `faces` faces: `k / sqrt(faces)`. Label boundaries are kept as
/// polylines, so shares move only where faces change shape: folds that pairing
/// joins (a quad's area is that of its Newell normal, less than its two
/// triangles' when they fold) and region interiors that simplification
/// flattens, both along about `sqrt(faces)` faces of area about `1 / faces`.
/// Measured over 400 random cases each: `k` = 0.44 without simplification,
/// 3.4 for conversions simplified to 20% to 100% of their edges, 4.9 for the
/// simplifier alone at 10% to 90% (small curved meshes: cube-spheres, tori);
/// see `docs/LABELS.md` for the COSEG figures.
fn share_tolerance(faces: usize, simplified: bool) -> f64 {
    let k = if simplified { 6.0 } else { 1.0 };
    k / (faces as f64).sqrt()
}

/// Labels grown from `seeds` (face index modulo the face count, label) over
/// the faces' edge adjacency, breadth first, seeds in order; faces no seed
/// reaches (another component) take the first seed's label.
fn grow_labels(mesh: &Mesh, seeds: &[(usize, u32)]) -> Vec<u32> {
    let nf = mesh.num_faces();
    let mut label = vec![u32::MAX; nf];
    let mut queue = VecDeque::new();
    for &(f, l) in seeds {
        let f = f % nf;
        if label[f] == u32::MAX {
            label[f] = l;
            queue.push_back(f);
        }
    }
    while let Some(f) = queue.pop_front() {
        let Some(face) = mesh.face(f) else { continue };
        for h in mesh.face_halfedges(face) {
            if let Some(g) = mesh.face_of(h.twin())
                && label[g.index()] == u32::MAX
            {
                label[g.index()] = label[f];
                queue.push_back(g.index());
            }
        }
    }
    let first = seeds.first().map_or(0, |s| s.1);
    label
        .into_iter()
        .map(|l| if l == u32::MAX { first } else { l })
        .collect()
}

/// Total length of the edges between two faces of different labels (a
/// compact mesh, labels in face order).
fn boundary_length(mesh: &Mesh, labels: &[u32]) -> f64 {
    mesh.edges()
        .filter_map(|e| match mesh.edge_faces(e) {
            [Some(a), Some(b)] if labels[a.index()] != labels[b.index()] => {
                let [u, v] = mesh.edge_vertices(e);
                Some(mesh.position(u).distance(mesh.position(v)))
            }
            _ => None,
        })
        .sum()
}

/// Each label's share of the total area.
fn shares(mesh: &Mesh, labels: &[u32]) -> Vec<f64> {
    let areas = label_areas(mesh, labels).expect("one label per face");
    let total: f64 = areas.iter().sum();
    areas.iter().map(|a| a / total).collect()
}

/// The largest change of a label's area share from `a` to `b`.
fn share_drift(a: &[f64], b: &[f64]) -> f64 {
    (0..a.len().max(b.len()))
        .map(|k| (a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0)).abs())
        .fold(0.0, f64::max)
}

/// Everything a labelled conversion promises, checked against its input.
fn check_conversion(input: &Mesh, labels: &[u32], out: &LabelledConversion) -> Result<(), String> {
    let m = &out.mesh;
    m.check_invariants().map_err(|v| format!("invalid: {v}"))?;
    if out.face_labels.len() != m.num_faces() {
        return Err(format!(
            "{} labels for {} faces",
            out.face_labels.len(),
            m.num_faces()
        ));
    }
    let before: BTreeSet<u32> = labels.iter().copied().collect();
    let after: BTreeSet<u32> = out.face_labels.iter().copied().collect();
    if !after.is_subset(&before) {
        return Err(format!("new labels: {after:?} from {before:?}"));
    }
    if out.covering_face.len() != input.num_faces() {
        return Err("one covering face per input face".into());
    }
    for (t, &f) in out.covering_face.iter().enumerate() {
        match out.face_labels.get(f as usize) {
            Some(&l) if l == labels[t] => {}
            other => return Err(format!("input face {t} -> {f} labelled {other:?}")),
        }
    }
    // Label boundaries are the same polylines (split at midpoints).
    let (lb, la) = (
        boundary_length(input, labels),
        boundary_length(m, &out.face_labels),
    );
    if (lb - la).abs() > 1e-9 * lb.max(1.0) {
        return Err(format!("label boundary length {lb} became {la}"));
    }
    Ok(())
}

fn convert_with(input: &Mesh, labels: &[u32], opts: &ConvertOptions) -> LabelledConversion {
    match convert_labelled(input, labels, opts) {
        Ok(c) => c,
        Err(e) => panic!("labelled conversion failed: {e}"),
    }
}

fn obj_text(m: &Mesh) -> Vec<u8> {
    let mut out = Vec::new();
    write_obj(m, &mut out).expect("in memory");
    out
}

// ----- small cases -----------------------------------------------------------

/// A unit square cut along its diagonal into two triangles.
fn square() -> Mesh {
    let p = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
    ];
    Mesh::from_polygons(&p, &[vec![0, 1, 2], vec![0, 2, 3]]).expect("valid")
}

#[test]
fn two_triangles_of_two_labels_are_not_paired() {
    let tri = square();
    let opts = ConvertOptions::default();
    let same = convert_with(&tri, &[4, 4], &opts);
    assert_eq!(same.mesh.num_faces(), 1);
    assert_eq!(same.face_labels, vec![4]);
    assert_eq!(same.covering_face, vec![0, 0]);
    assert_eq!(same.pairs_refused, 0);
    let two = convert_with(&tri, &[4, 7], &opts);
    assert_eq!(two.pairs_refused, 1);
    assert!(two.report.quadrangulation.split_applied);
    assert_eq!(two.mesh.num_faces(), 6);
    assert_eq!(two.face_labels, vec![4, 4, 4, 7, 7, 7]);
    // Each triangle is split into three quads, one per corner; the one covering
    // it is the child nearest its centroid: for (0,0) (1,0) (1,1) the child at
    // (1,0) (face 1), for (0,0) (1,1) (0,1) the child at (0,1) (face 5).
    assert_eq!(two.covering_face, vec![1, 5]);
    check_conversion(&tri, &[4, 7], &two).expect("promises");
}

#[test]
fn after_a_split_each_triangle_of_a_pair_is_covered_by_the_child_at_its_own_corner() {
    // a 2 x 1 strip of squares as 4 triangles plus one more triangle on top:
    // an odd count, so pairing leaves one and the whole mesh is split
    //   6
    //   3--4--5
    //   |  |  |
    //   0--1--2
    let mut pos = grid(2, 1).positions;
    pos.push(DVec3::new(1.0, 2.0, 0.0));
    let faces = [
        vec![0, 1, 4],
        vec![0, 4, 3],
        vec![1, 2, 5],
        vec![1, 5, 4],
        vec![3, 4, 6],
    ];
    let tri = Mesh::from_polygons(&pos, &faces).expect("valid");
    let labels = [1, 1, 1, 1, 1];
    let out = convert_with(&tri, &labels, &ConvertOptions::default());
    assert!(out.report.quadrangulation.split_applied);
    check_conversion(&tri, &labels, &out).expect("promises");
    // the two triangles of each pair land in two different children
    let mut covered: Vec<u32> = out.covering_face.clone();
    covered.sort_unstable();
    covered.dedup();
    assert_eq!(covered.len(), 5, "{:?}", out.covering_face);
    // each covering child has a corner of its triangle
    for (t, &f) in out.covering_face.iter().enumerate() {
        let tface = tri.face(t).expect("face");
        let corners: Vec<DVec3> = tri.face_vertices(tface).map(|v| tri.position(v)).collect();
        let child = out.mesh.face(f as usize).expect("face");
        assert!(
            out.mesh
                .face_vertices(child)
                .any(|v| corners.contains(&out.mesh.position(v))),
            "triangle {t} -> face {f}"
        );
    }
}

#[test]
fn a_label_count_that_does_not_match_is_refused() {
    let tri = square();
    match convert_labelled(&tri, &[1], &ConvertOptions::default()) {
        Err(e @ ConvertError::LabelCount { .. }) => {
            assert_eq!(e.to_string(), "1 face labels given for a mesh of 2 faces");
        }
        other => panic!("expected a label count error, got {other:?}"),
    }
    let mut quads = grid(2, 2).mesh();
    let mut labels = FaceMap::from_vec(vec![0u32; 3]);
    let r = simplify_labelled(
        &mut quads,
        &mut GeometricPriority::default(),
        4,
        &SimplifyOptions::default(),
        &mut labels,
    );
    assert!(matches!(
        r,
        Err(LabelledSimplifyError::LabelCount {
            expected: 4,
            found: 3
        })
    ));
}

#[test]
fn the_simplifier_refuses_to_merge_across_a_label_line_and_counts_it() {
    // an 8 x 8 grid, left half label 0, right half label 1
    let spec = grid(8, 8);
    let mut mesh = spec.mesh();
    let lab: Vec<u32> = mesh
        .faces()
        .map(|f| {
            let x: f64 = mesh
                .face_vertices(f)
                .map(|v| mesh.position(v).x)
                .sum::<f64>()
                / 4.0;
            u32::from(x > 4.0)
        })
        .collect();
    let line = boundary_length(&mesh, &lab);
    assert_eq!(line, 8.0);
    let mut labels = FaceMap::from_vec(lab.clone());
    let opts = SimplifyOptions {
        verify: true,
        ..SimplifyOptions::default()
    };
    let run = simplify_labelled(
        &mut mesh,
        &mut GeometricPriority::default(),
        8,
        &opts,
        &mut labels,
    )
    .expect("valid input");
    mesh.check_invariants().expect("valid output");
    assert!(matches!(
        run.outcome.status,
        SimplifyStatus::TargetNotReached { .. }
    ));
    assert!(run.refusals.total() > 0, "{:?}", run.refusals);
    let out = labels.into_vec();
    assert_eq!(out.len(), mesh.num_faces());
    assert_eq!(boundary_length(&mesh, &out), line);
    for (i, s) in run.survivor.iter().enumerate() {
        let s = s.expect("every input face is held by a live face");
        assert_eq!(out[s.index()], lab[i], "input face {i}");
    }
    // both labels keep half of the area (the line and the boundary stay)
    let sh = shares(&mesh, &out);
    assert!(
        (sh[0] - 0.5).abs() < 1e-9 && (sh[1] - 0.5).abs() < 1e-9,
        "{sh:?}"
    );
}

// ----- properties ------------------------------------------------------------

fn seeds() -> impl Strategy<Value = Vec<(usize, u32)>> {
    proptest::collection::vec((0usize..10_000, 0u32..9), 1..6)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Random labelled triangle meshes (label regions grown from seeds) of
    /// random quad meshes, open or closed, through both methods with and
    /// without simplification: valid, one label per face from the input's,
    /// exact provenance, label boundaries kept, area shares within
    /// [`share_tolerance`].
    #[test]
    fn labelled_conversion_keeps_labels_boundaries_and_area_shares(
        spec in arb_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..16),
        seeds in seeds(),
        split in any::<bool>(),
        keep in 0.2f64..1.0,
        quadric in prop_oneof![Just(0.0), 0.5f64..10.0],
    ) {
        let tri = triangulate(&spec, &diag);
        let labels = grow_labels(&tri, &seeds);
        let method = if split { Method::Split } else { Method::Pair };
        let plain = convert_with(&tri, &labels, &ConvertOptions { method, target_edges: None, quadric: 0.0 });
        check_conversion(&tri, &labels, &plain).map_err(TestCaseError::fail)?;
        let before = shares(&tri, &labels);
        let drift = share_drift(&before, &shares(&plain.mesh, &plain.face_labels));
        let tol = share_tolerance(tri.num_faces(), false);
        prop_assert!(drift <= tol, "area share drift {} > {}", drift, tol);
        let target = ((plain.mesh.num_edges() as f64 * keep) as usize).max(4);
        let opts = ConvertOptions { method, target_edges: Some(target), quadric };
        let out = convert_with(&tri, &labels, &opts);
        check_conversion(&tri, &labels, &out).map_err(TestCaseError::fail)?;
        let drift = share_drift(&before, &shares(&out.mesh, &out.face_labels));
        let tol = share_tolerance(tri.num_faces(), true);
        prop_assert!(drift <= tol, "area share drift {} > {}", drift, tol);
    }

    /// With one label everywhere the labelled conversion is the conversion:
    /// the same mesh, byte for byte, and nothing refused, with either priority.
    #[test]
    fn one_label_everywhere_changes_nothing(
        spec in arb_quad_mesh(),
        diag in proptest::collection::vec(any::<bool>(), 1..16),
        split in any::<bool>(),
        keep in 0.2f64..1.0,
        label in 0u32..5,
        quadric in prop_oneof![Just(0.0), 0.5f64..10.0],
    ) {
        let tri = triangulate(&spec, &diag);
        let method = if split { Method::Split } else { Method::Pair };
        let target = ((tri.num_edges() as f64 * keep) as usize).max(4);
        for target_edges in [None, Some(target)] {
            let opts = ConvertOptions { method, target_edges, quadric };
            let (plain, report) = convert(&tri, &opts).expect("converts");
            let labelled = convert_with(&tri, &vec![label; tri.num_faces()], &opts);
            prop_assert_eq!(obj_text(&plain), obj_text(&labelled.mesh));
            prop_assert_eq!(&report, &labelled.report);
            prop_assert_eq!(labelled.pairs_refused, 0);
            prop_assert_eq!(labelled.refusals.total(), 0);
            prop_assert!(labelled.face_labels.iter().all(|&l| l == label));
        }
    }

    /// The simplifier alone on random labelled quad meshes (with boundaries,
    /// several components), checking the heap and the invariants after every
    /// step: labels kept, boundaries kept, survivors of the same label.
    #[test]
    fn labelled_simplification_keeps_labels_and_boundaries(
        spec in prop_oneof![arb_quad_mesh(), arb_closed_quad_mesh()],
        seeds in seeds(),
        keep in 0.1f64..0.9,
    ) {
        let mut mesh = spec.mesh();
        let lab = grow_labels(&mesh, &seeds);
        let line = boundary_length(&mesh, &lab);
        let before = shares(&mesh, &lab);
        let target = (mesh.num_edges() as f64 * keep) as usize;
        let mut labels = FaceMap::from_vec(lab.clone());
        let opts = SimplifyOptions { verify: true, ..SimplifyOptions::default() };
        let run = simplify_labelled(
            &mut mesh,
            &mut GeometricPriority::default(),
            target,
            &opts,
            &mut labels,
        )
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
        mesh.check_invariants().map_err(|v| TestCaseError::fail(v.to_string()))?;
        let out = labels.into_vec();
        prop_assert_eq!(out.len(), mesh.num_faces());
        let (a, b): (BTreeSet<u32>, BTreeSet<u32>) =
            (lab.iter().copied().collect(), out.iter().copied().collect());
        prop_assert!(b.is_subset(&a));
        prop_assert!((boundary_length(&mesh, &out) - line).abs() <= 1e-9 * line.max(1.0));
        for (i, s) in run.survivor.iter().enumerate() {
            let s = s.ok_or_else(|| TestCaseError::fail(format!("face {i} has no survivor")))?;
            prop_assert_eq!(out[s.index()], lab[i]);
        }
        let drift = share_drift(&before, &shares(&mesh, &out));
        let tol = share_tolerance(lab.len(), true);
        prop_assert!(drift <= tol, "area share drift {} > {}", drift, tol);
    }
}
