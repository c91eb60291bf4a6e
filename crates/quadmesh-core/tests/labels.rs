//! MeshCNN's label files and edge numbering (`quadmesh_core::labels`): the numbering of
//! a small hand-made soup, edge-to-face labels, and every reader error with its file and
//! line.

mod common;

use std::path::Path;

use common::{gzip, temp_dir, write};
use quadmesh_core::labels::{
    DropReason, DroppedFace, LabelError, LabelRange, MeshcnnEdges, label_areas, majority,
    parse_eseg, parse_seseg, read_eseg, read_seseg, write_label_file,
};
use quadmesh_core::{DVec3, Mesh, MeshError, NotTextReason, PolygonSoup, Source, read_soup};

/// Seven vertices in the plane z = 0 and five triangles:
/// ```text
///   f0 = (0 1 2)   kept: edges e0 (0,1), e1 (1,2), e2 (0,2)
///   f1 = (2 1 3)   kept: e1 again, e3 (1,3), e4 (2,3)
///   f2 = (0 1 4)   dropped: its directed edge (0,1) is f0's
///   f3 = (0 2 5)   dropped: 0, 2, 5 lie on one line (zero area)
///   f4 = (1 0 4)   kept: e0 again (the other direction), e5 (0,4), e6 (1,4)
/// ```
fn soup_text() -> String {
    let v = [
        (0.0, 0.0),
        (1.0, 0.0),
        (0.0, 1.0),
        (1.0, 1.0),
        (0.5, -1.0),
        (0.0, 2.0),
    ];
    let mut s = String::from("# hand-made\n");
    for (x, y) in v {
        s += &format!("v {x} {y} 0\n");
    }
    for f in ["1 2 3", "3 2 4", "1 2 5", "1 3 6", "2 1 5"] {
        s += &format!("f {f}\n");
    }
    s
}

fn soup() -> PolygonSoup {
    match quadmesh_core::parse_obj(&soup_text(), &Source::file("hand.obj")) {
        Ok(s) => s,
        Err(e) => panic!("the fixture parses: {e}"),
    }
}

fn numbering() -> MeshcnnEdges {
    match MeshcnnEdges::of_soup(&soup()) {
        Ok(n) => n,
        Err(e) => panic!("the fixture is all triangles: {e}"),
    }
}

#[test]
fn edges_are_numbered_by_first_occurrence_over_kept_faces() {
    let n = numbering();
    assert_eq!(n.num_faces(), 5);
    assert_eq!(n.num_edges(), 7);
    assert_eq!(
        n.edges(),
        &[[0, 1], [1, 2], [0, 2], [1, 3], [2, 3], [0, 4], [1, 4]]
    );
    assert_eq!(
        n.dropped_faces(),
        &[
            DroppedFace {
                face: 2,
                reason: DropReason::RepeatedDirectedEdge { first: 0 }
            },
            DroppedFace {
                face: 3,
                reason: DropReason::ZeroArea
            },
        ]
    );
    assert_eq!(n.face_edges(0), [Some(0), Some(1), Some(2)]);
    assert_eq!(n.face_edges(1), [Some(1), Some(3), Some(4)]);
    assert_eq!(n.face_edges(4), [Some(0), Some(5), Some(6)]);
    // Dropped faces see the numbers that kept faces gave their sides.
    assert_eq!(n.face_edges(2), [Some(0), Some(6), Some(5)]);
    assert_eq!(n.face_edges(3), [Some(2), None, None]);
    assert!(n.is_kept(0) && n.is_kept(1) && n.is_kept(4));
    assert!(!n.is_kept(2) && !n.is_kept(3));
    assert_eq!(n.edge_faces(0), [Some(0), Some(4)]);
    assert_eq!(n.edge_faces(1), [Some(0), Some(1)]);
    assert_eq!(n.edge_faces(5), [Some(4), None]);
}

#[test]
fn edge_areas_give_each_edge_a_third_of_its_faces_and_sum_to_one() {
    let n = numbering();
    let a = n.edge_areas();
    assert_eq!(a.len(), 7);
    assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // kept faces f0, f1, f4 have areas 1/2, 1/2, 1/2: each edge gets 1/6 per face,
    // divided by the total 3/2.
    let third = 1.0 / 9.0;
    let want = [2.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0].map(|k| k * third);
    for (got, want) in a.iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{a:?}");
    }
}

#[test]
fn face_labels_take_the_majority_and_the_smallest_on_a_tie() {
    let n = numbering();
    // e0..e6
    let edge = [0, 0, 1, 1, 1, 2, 2];
    assert_eq!(n.face_labels(&edge).ok(), Some(vec![0, 1, 2, 1, 2]));
    // f0 sees 3, 1, 2: three labels, the smallest wins.
    let tie = [3, 1, 2, 1, 1, 2, 2];
    assert_eq!(n.face_labels(&tie).ok().map(|l| l[0]), Some(1));
    assert_eq!(majority(&[2, 0, 1]), Some(0));
    assert_eq!(majority(&[2, 1, 2]), Some(2));
    assert_eq!(majority(&[5]), Some(5));
    assert_eq!(majority(&[]), None);
    match n.face_labels(&edge[..6]) {
        Err(e @ LabelError::Length { .. }) => {
            assert_eq!(e.to_string(), "6 labels given for 7 edges");
        }
        other => panic!("expected a length error, got {other:?}"),
    }
}

#[test]
fn soft_face_labels_are_the_mean_of_the_edge_rows() {
    let n = numbering();
    let mut rows = vec![0.0f32; 7 * 2];
    for e in 0..7 {
        rows[2 * e + usize::from(e >= 3)] = 1.0;
    }
    let soft = quadmesh_core::labels::SoftLabels::new(2, rows).expect("width 2");
    let faces = n.soft_face_labels(&soft).expect("every face has an edge");
    assert_eq!(faces.len(), 5);
    assert_eq!(faces.row(0), &[1.0, 0.0]);
    assert_eq!(faces.row(1), &[1.0 / 3.0, 2.0 / 3.0]);
    assert_eq!(faces.row(3), &[1.0, 0.0]);
}

#[test]
fn a_dropped_face_with_no_numbered_edge_is_an_error_naming_its_line() {
    let mut text = soup_text();
    // three far-away collinear vertices 7, 8, 9 and a face on them (file line 14)
    text += "v 5 0 0\nv 6 0 0\nv 7 0 0\nf 7 8 9\n";
    let soup = quadmesh_core::parse_obj(&text, &Source::file("hand.obj")).expect("parses");
    let n = MeshcnnEdges::of_soup(&soup).expect("triangles");
    let err = n
        .face_labels(&[0; 7])
        .expect_err("face 5 has no labelled edge");
    assert!(matches!(err, LabelError::UnlabelledFace { face: 5, .. }));
    assert!(err.to_string().starts_with("hand.obj:16: face 5"), "{err}");
}

#[test]
fn a_face_that_is_not_a_triangle_is_refused_with_its_line() {
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4 2\n";
    let soup = quadmesh_core::parse_obj(text, &Source::file("quad.obj")).expect("parses");
    let err = MeshcnnEdges::of_soup(&soup).expect_err("a quad");
    assert_eq!(
        err.to_string(),
        "quad.obj:6: face 1 has 4 corners; MeshCNN's edge order needs triangles"
    );
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n";
    let soup = quadmesh_core::parse_obj(text, &Source::file("bad.obj")).expect("parses");
    let err = MeshcnnEdges::of_soup(&soup).expect_err("corner 9 names no vertex");
    assert!(matches!(err, LabelError::BadFace { face: 0, .. }));
    assert!(err.to_string().starts_with("bad.obj:4: "), "{err}");
}

#[test]
fn a_flipped_face_is_dropped_from_the_numbering_but_kept_by_the_mesh() {
    // f1 runs its side (1, 2) the way f0 does: MeshCNN drops it; the half-edge build
    // repairs its orientation and keeps it, and it still gets a label from its
    // numbered side.
    let dir = temp_dir("labels-file");
    let path = write(
        &dir,
        "flip.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n",
    );
    let soup = read_soup(&path).expect("reads");
    let n = MeshcnnEdges::of_soup(&soup).expect("triangles");
    assert_eq!(n.edges(), &[[0, 1], [1, 2], [0, 2]]);
    assert_eq!(
        n.dropped_faces(),
        &[DroppedFace {
            face: 1,
            reason: DropReason::RepeatedDirectedEdge { first: 0 }
        }]
    );
    assert_eq!(n.face_edges(1), [Some(1), None, None]);
    assert_eq!(n.face_labels(&[0, 2, 0]).ok(), Some(vec![0, 2]));
    let opts = quadmesh_core::BuildOptions {
        require_quads: false,
        orient: true,
    };
    let (mesh, report) = Mesh::from_soup(&soup, &opts).expect("repaired");
    assert_eq!((mesh.num_faces(), report.faces_flipped), (2, 1));
}

// ----- readers -------------------------------------------------------------

fn eseg(text: &str, expected: usize) -> Result<Vec<u32>, LabelError> {
    parse_eseg(
        text,
        &Source::file("m.eseg"),
        expected,
        LabelRange::meshcnn(4),
    )
}

fn seseg(text: &str, expected: usize, width: Option<usize>) -> Result<Vec<f32>, LabelError> {
    parse_seseg(text, &Source::file("m.seseg"), expected, width).map(|s| s.values().to_vec())
}

/// The error's message, which must start with `prefix` (file and line).
fn message<T: std::fmt::Debug>(r: Result<T, LabelError>, prefix: &str) -> (LabelError, String) {
    let e = match r {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e,
    };
    let m = e.to_string();
    assert!(m.starts_with(prefix), "`{m}` should start with `{prefix}`");
    (e, m)
}

#[test]
fn hard_labels_are_read_zero_based() {
    assert_eq!(eseg("1\n2\n\n4\n3.0\n", 4).ok(), Some(vec![0, 1, 3, 2]));
    assert_eq!(eseg("3.000000e+00\r\n1\r\n", 2).ok(), Some(vec![2, 0]));
    let zero_based = parse_eseg(
        "0\n2\n",
        &Source::file("m.eseg"),
        2,
        LabelRange { first: 0, count: 3 },
    );
    assert_eq!(zero_based.ok(), Some(vec![0, 2]));
}

#[test]
fn a_count_mismatch_says_both_counts() {
    let (e, m) = message(eseg("1\n2\n3\n4\n", 3), "m.eseg:4: ");
    assert!(matches!(
        e,
        LabelError::Count {
            expected: 3,
            found: 4,
            ..
        }
    ));
    assert_eq!(
        m,
        "m.eseg:4: 4 label rows, but the mesh has 3 edges (this is the first row too many)"
    );
    let (_, m) = message(eseg("1\n2\n", 3), "m.eseg: ");
    assert_eq!(m, "m.eseg: 2 label rows, but the mesh has 3 edges");
    let (e, _) = message(seseg("1 0\n0 1\n", 1, None), "m.seseg:2: ");
    assert!(matches!(
        e,
        LabelError::Count {
            expected: 1,
            found: 2,
            ..
        }
    ));
}

#[test]
fn a_label_out_of_range_is_named_with_its_line() {
    let (e, m) = message(eseg("1\n0\n", 2), "m.eseg:2: ");
    assert!(matches!(e, LabelError::OutOfRange { label: 0, .. }));
    assert_eq!(m, "m.eseg:2: label 0 is out of range (labels are 1..=4)");
    let (_, m) = message(eseg("1\n2\n5\n", 3), "m.eseg:3: ");
    assert!(m.contains("label 5"), "{m}");
    let (_, m) = message(eseg("-1\n", 1), "m.eseg:1: ");
    assert!(m.contains("label -1"), "{m}");
}

#[test]
fn a_token_that_is_not_an_integer_is_named_with_its_line() {
    for bad in ["2.5", "x", "nan", "1e400"] {
        let (e, m) = message(eseg(&format!("1\n{bad}\n"), 2), "m.eseg:2: ");
        assert!(matches!(e, LabelError::NotInteger { .. }), "{bad}");
        assert_eq!(m, format!("m.eseg:2: `{bad}` is not an integer label"));
    }
    for bad in ["1.5", "-0.1", "abc"] {
        let (e, m) = message(seseg(&format!("0 1\n0 {bad}\n"), 2, None), "m.seseg:2: ");
        assert!(matches!(e, LabelError::NotSoftValue { .. }), "{bad}");
        assert!(m.contains(&format!("`{bad}`")), "{m}");
    }
}

#[test]
fn an_empty_file_is_named() {
    for text in ["", "\n\n  \n"] {
        let (e, m) = message(eseg(text, 3), "m.eseg: ");
        assert!(matches!(e, LabelError::Empty { expected: 3, .. }));
        assert_eq!(
            m,
            "m.eseg: empty label file (expected 3 rows, one per edge)"
        );
        let (e, _) = message(seseg(text, 3, None), "m.seseg: ");
        assert!(matches!(e, LabelError::Empty { .. }));
    }
}

#[test]
fn a_row_of_the_wrong_width_is_named_with_its_line() {
    let (e, m) = message(eseg("1\n2 3\n", 2), "m.eseg:2: ");
    let LabelError::Width {
        expected, found, ..
    } = e
    else {
        panic!("expected a width error, got {e:?}");
    };
    assert_eq!((expected, found), (1, 2));
    assert_eq!(m, "m.eseg:2: row has 2 columns, expected 1");
    let (_, m) = message(seseg("0 1 0 0\n1 0 0\n", 2, None), "m.seseg:2: ");
    assert_eq!(m, "m.seseg:2: row has 3 columns, expected 4");
    let (_, m) = message(seseg("0 1 0\n", 1, Some(4)), "m.seseg:1: ");
    assert_eq!(m, "m.seseg:1: row has 3 columns, expected 4");
}

#[test]
fn soft_labels_keep_their_values() {
    let s = parse_seseg(
        "0 0.25 0.75 0\n1 0 0 0\n",
        &Source::file("m.seseg"),
        2,
        None,
    )
    .expect("valid");
    assert_eq!(s.width(), 4);
    assert_eq!(s.len(), 2);
    assert_eq!(s.row(0), &[0.0, 0.25, 0.75, 0.0]);
    assert_eq!(s.value(0, 2), 0.75);
    assert_eq!(s.value(1, 0), 1.0);
    assert_eq!(s.value(1, 9), 0.0);
}

fn read_both(dir: &Path, name: &str, bytes: &[u8]) -> Result<Vec<u32>, LabelError> {
    read_eseg(write(dir, name, bytes), 3, LabelRange::meshcnn(4))
}

#[test]
fn files_are_read_plain_or_gzip_with_the_file_named_in_errors() {
    let dir = temp_dir("labels-read");
    assert_eq!(
        read_both(&dir, "a.eseg", b"1\n2\n3\n").ok(),
        Some(vec![0, 1, 2])
    );
    // gzip by its magic bytes, whatever the name
    assert_eq!(
        read_both(&dir, "b.eseg", &gzip(b"4\n3\n2\n")).ok(),
        Some(vec![3, 2, 1])
    );
    let path = write(&dir, "c.seseg.gz", &gzip(b"0 1\n1 0\n1 1\n"));
    let soft = read_seseg(&path, 3, Some(2)).expect("gzip soft labels");
    assert_eq!(soft.values(), &[0.0, 1.0, 1.0, 0.0, 1.0, 1.0]);
    // errors name the file on disk and the line
    let path = write(&dir, "d.eseg.gz", &gzip(b"1\n7\n1\n"));
    let err = read_eseg(&path, 3, LabelRange::meshcnn(4)).expect_err("7 is out of range");
    assert!(
        err.to_string()
            .starts_with(&format!("{}:2: label 7", path.display())),
        "{err}"
    );
    // a broken gzip stream, binary data, a folder, a missing file
    let mut broken = gzip(b"1\n2\n3\n");
    broken.truncate(broken.len() - 6);
    let err = read_both(&dir, "e.eseg", &broken).expect_err("truncated gzip");
    assert!(matches!(
        err,
        LabelError::Read(MeshError::NotText {
            reason: NotTextReason::BadGzip,
            ..
        })
    ));
    let err = read_both(&dir, "f.eseg", b"1\n\0\n3\n").expect_err("a NUL byte");
    assert!(matches!(err, LabelError::Read(MeshError::NotText { .. })));
    let err = read_eseg(&dir, 3, LabelRange::meshcnn(4)).expect_err("a folder");
    assert!(matches!(
        err,
        LabelError::Read(MeshError::IsDirectory { .. })
    ));
    let err = read_eseg(dir.join("none.eseg"), 3, LabelRange::meshcnn(4)).expect_err("missing");
    assert!(matches!(err, LabelError::Read(MeshError::Io { .. })));
}

#[test]
fn written_label_files_read_back() {
    let dir = temp_dir("labels-write");
    for name in ["w.eseg", "w.eseg.gz"] {
        let path = dir.join(name);
        write_label_file(&path, &[0, 3, 1], 1).expect("writes");
        assert_eq!(
            read_eseg(&path, 3, LabelRange::meshcnn(4)).ok(),
            Some(vec![0, 3, 1]),
            "{name}"
        );
    }
    let path = dir.join("w.fseg");
    write_label_file(&path, &[2, 0], 0).expect("writes");
    assert_eq!(
        std::fs::read_to_string(&path).ok().as_deref(),
        Some("2\n0\n")
    );
}

#[test]
fn label_areas_sum_face_areas_per_label() {
    let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
    // two unit squares side by side and a 2 x 1 rectangle on top
    let pos = [
        p(0.0, 0.0),
        p(1.0, 0.0),
        p(2.0, 0.0),
        p(0.0, 1.0),
        p(1.0, 1.0),
        p(2.0, 1.0),
        p(0.0, 2.0),
        p(2.0, 2.0),
    ];
    let faces = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 5, 7]];
    let mut soup = PolygonSoup::from_faces(pos.to_vec(), &faces);
    soup.push_face(&[3, 7, 6]);
    let opts = quadmesh_core::BuildOptions {
        require_quads: false,
        orient: false,
    };
    let (mesh, _) = Mesh::from_soup(&soup, &opts).expect("valid");
    let areas = label_areas(&mesh, &[0, 2, 2, 0]).expect("one label per face");
    assert_eq!(areas, vec![2.0, 0.0, 2.0]);
    assert!(matches!(
        label_areas(&mesh, &[0]),
        Err(LabelError::Length {
            what: "faces",
            expected: 4,
            found: 1
        })
    ));
}
