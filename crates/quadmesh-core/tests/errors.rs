//! One data-driven case per loading error: each is a tiny hand-written OBJ or
//! OFF file in a temporary folder, and [`check`] asserts the exact error
//! variant, the reported line and that the message names the file. Then the
//! repairs and the accepted OBJ forms: orientation repair, unused vertices,
//! gzip round trips, `v/vt/vn` corners, negative indices, comments, groups.

mod common;

use std::path::{Path, PathBuf};

use common::{gzip, temp_dir, write};

use quadmesh_core::{
    BuildOptions, DVec3, Mesh, MeshError, NotTextReason, ParseError, PolygonSoup, ReadLimit,
    TopologyError, read_mesh, read_mesh_with, write_mesh,
};

/// The one helper of this file: reading `path` fails, `is` accepts the
/// error, the error points at `line`, and its message names the file (and
/// the line, when there is one).
fn check_path(path: &Path, line: Option<usize>, is: fn(&MeshError) -> bool, orient: bool) {
    let opts = BuildOptions {
        orient,
        ..BuildOptions::default()
    };
    let err = match read_mesh_with(path, &opts) {
        Ok(_) => panic!("{}: expected an error, got a mesh", path.display()),
        Err(e) => e,
    };
    assert!(is(&err), "{}: unexpected error {err:?}", path.display());
    assert_eq!(
        err.line(),
        line,
        "{}: wrong line in {err:?}",
        path.display()
    );
    let msg = err.to_string();
    let shown = path.display().to_string();
    assert!(
        msg.contains(&shown),
        "message `{msg}` does not name {shown}"
    );
    if let Some(l) = line {
        assert!(
            msg.contains(&format!("{shown}:{l}: ")),
            "message `{msg}` does not name line {l}"
        );
    }
}

/// Write `text` to `name` in `dir` and [`check_path`] it.
fn check(dir: &Path, name: &str, text: &str, line: Option<usize>, is: fn(&MeshError) -> bool) {
    let p = write(dir, name, text.as_bytes());
    check_path(&p, line, is, false);
}

const SQUARE_VERTICES: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

#[test]
fn parse_errors() {
    let dir = temp_dir("parse");
    let c = |name: &str, text: &str, line: Option<usize>, is: fn(&MeshError) -> bool| {
        check(&dir, name, text, line, is)
    };
    c(
        "bad_number.obj",
        "v 0 0 0\nv 1 x 0\n",
        Some(2),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "x"),
    );
    c(
        "bad_index.obj",
        "v 0 0 0\nf 1 two 3\n",
        Some(2),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "two"),
    );
    c(
        "long_token.obj",
        &format!("v 0 0 {}\n", "9".repeat(60) + "z"),
        Some(1),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token.chars().count() == 40),
    );
    c(
        "missing_coordinate.obj",
        "# two coordinates\nv 1 2\n",
        Some(2),
        |e| matches!(e.parse(), Some(ParseError::MissingCoordinate { found: 2 })),
    );
    let zero = format!("{SQUARE_VERTICES}f 0 1 2 3\n");
    c("zero_index.obj", &zero, Some(5), |e| {
        matches!(e.parse(), Some(ParseError::ZeroIndex))
    });
    let rel = format!("{SQUARE_VERTICES}f -1 -2 -3 -5\n");
    c("relative_out_of_range.obj", &rel, Some(5), |e| {
        matches!(
            e.parse(),
            Some(ParseError::RelativeIndexOutOfRange { index: -5, seen: 4 })
        )
    });
    let two = format!("{SQUARE_VERTICES}f 1 2\n");
    c("too_few_corners.obj", &two, Some(5), |e| {
        matches!(e.parse(), Some(ParseError::TooFewCorners { corners: 2 }))
    });
    // OFF
    c("empty.off", "", None, |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("comments_only.off", "# nothing\n\n", None, |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("not_off.off", "# header\nOOF\n4 1 0\n", Some(2), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("four_d.off", "4OFF\n4 1 0\n", Some(1), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("binary.off", "OFF BINARY\n", Some(1), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("glued.off", "OFF4 1 0\n", Some(1), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("no_counts.off", "OFF\n", Some(1), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c("one_count.off", "OFF\n4\n", Some(2), |e| {
        matches!(e.parse(), Some(ParseError::BadHeader { .. }))
    });
    c(
        "bad_count.off",
        "OFF\n4 one 0\n",
        Some(2),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "one"),
    );
    c("huge_count.off", "OFF\n999999999999 1 0\n", Some(2), |e| {
        matches!(
            e,
            MeshError::LimitExceeded {
                limit: ReadLimit::Vertices,
                announced: Some(999_999_999_999),
                ..
            }
        )
    });
    c("eof_vertices.off", "OFF\n4 1 0\n0 0 0\n", None, |e| {
        matches!(
            e.parse(),
            Some(ParseError::UnexpectedEof {
                expected: 4,
                found: 1,
                what: "vertices"
            })
        )
    });
    let off_v = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
    c("eof_faces.off", &format!("{off_v}4 0 1 2 3\n"), None, |e| {
        matches!(
            e.parse(),
            Some(ParseError::UnexpectedEof {
                expected: 2,
                found: 1,
                what: "faces"
            })
        )
    });
    c(
        "off_missing_coordinate.off",
        "OFF\n1 1 0\n0 0\n",
        Some(3),
        |e| matches!(e.parse(), Some(ParseError::MissingCoordinate { found: 2 })),
    );
    c(
        "off_bad_coordinate.off",
        "OFF\n1 1 0\n0 0 z\n",
        Some(3),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "z"),
    );
    c(
        "off_negative_index.off",
        &format!("{off_v}4 0 1 2 -3\n"),
        Some(7),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "-3"),
    );
    c(
        "off_short_face.off",
        &format!("{off_v}4 0 1 2\n"),
        Some(7),
        |e| {
            matches!(
                e.parse(),
                Some(ParseError::FaceCornerCount {
                    announced: 4,
                    found: 3,
                    continued: false
                })
            )
        },
    );
    c(
        "off_two_corners.off",
        &format!("{off_v}2 0 1\n"),
        Some(7),
        |e| {
            matches!(
                e.parse(),
                Some(ParseError::AnnouncedTooFewCorners { announced: 2 })
            )
        },
    );
    c(
        "off_huge_arity.off",
        &format!("{off_v}99999999 0 1 2 3\n"),
        Some(7),
        |e| {
            matches!(
                e,
                MeshError::LimitExceeded {
                    limit: ReadLimit::FaceCorners,
                    announced: Some(99_999_999),
                    ..
                }
            )
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two unit squares side by side: vertices 1..6, faces on lines 7 and 8.
const STRIP: &str = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n";

#[test]
fn topology_errors() {
    let dir = temp_dir("topology");
    let c = |name: &str, text: &str, line: Option<usize>, is: fn(&MeshError) -> bool| {
        check(&dir, name, text, line, is)
    };
    c("no_faces.obj", SQUARE_VERTICES, None, |e| {
        matches!(e.topology(), Some(TopologyError::NoFaces))
    });
    c("no_faces.off", "OFF\n1 0 0\n0 0 0\n", None, |e| {
        matches!(e.topology(), Some(TopologyError::NoFaces))
    });
    c("nan.obj", "v 0 0 0\nv nan 0 0\nf 1 2 3 4\n", Some(2), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::NonFiniteCoordinate { vertex: 1 })
        )
    });
    c(
        "inf.obj",
        "v 0 0 0\nv 0 0 0\nv 0 -inf 0\nf 1 2 3 4\n",
        Some(3),
        |e| {
            matches!(
                e.topology(),
                Some(TopologyError::NonFiniteCoordinate { vertex: 2 })
            )
        },
    );
    c(
        "overflow.off",
        "OFF\n2 1 0\n0 0 0\n1e400 0 0\n3 0 1 0\n",
        Some(4),
        |e| {
            matches!(
                e.topology(),
                Some(TopologyError::NonFiniteCoordinate { vertex: 1 })
            )
        },
    );
    let tri = format!("{STRIP}f 1 2 5 4\nf 2 3 6\n");
    c("triangle.obj", &tri, Some(8), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::NonQuadFace { face: 1, arity: 3 })
        )
    });
    let penta = "OFF\n5 1 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n5 0 1 2 3 4\n";
    c("pentagon.off", penta, Some(8), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::NonQuadFace { face: 0, arity: 5 })
        )
    });
    let oor = format!("{SQUARE_VERTICES}f 1 2 3 9\n");
    c("index_out_of_range.obj", &oor, Some(5), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::IndexOutOfRange {
                face: 0,
                index: 8,
                vertex_count: 4
            })
        )
    });
    let huge = format!("{SQUARE_VERTICES}f 1 2 3 99999999999\n");
    c("huge_index.obj", &huge, Some(5), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::IndexOutOfRange {
                face: 0,
                vertex_count: 4,
                ..
            })
        )
    });
    let off_oor = "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 4\n";
    c("index_out_of_range.off", off_oor, Some(7), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::IndexOutOfRange {
                face: 0,
                index: 4,
                vertex_count: 4
            })
        )
    });
    let rep = format!("{SQUARE_VERTICES}f 1 2 2 3\n");
    c("repeated_vertex.obj", &rep, Some(5), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::RepeatedVertex { face: 0, vertex: 1 })
        )
    });
    // Same corners, rotated and reversed: still the same face.
    let dup = format!("{SQUARE_VERTICES}f 1 2 3 4\n# again\nf 3 2 1 4\n");
    c("duplicate_face.obj", &dup, Some(7), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::DuplicateFace { face: 1, first: 0 })
        )
    });
    // Three quads on the edge (2, 5) (1-based; 0-based 1 and 4).
    let fin = format!("{STRIP}v 1 0 1\nv 1 1 1\nf 1 2 5 4\nf 2 3 6 5\nf 2 7 8 5\n");
    c("non_manifold_edge.obj", &fin, Some(11), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::NonManifoldEdge {
                a: 4,
                b: 1,
                face: 2
            })
        )
    });
    // Bowtie: two squares touching at vertex 3 (0-based 2), defined on line 3.
    let bow = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 1 0\nv 2 2 0\nv 1 2 0\n\
               f 1 2 3 4\nf 3 5 6 7\n";
    c("bowtie.obj", bow, Some(3), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::NonManifoldVertex { vertex: 2, fans: 2 })
        )
    });
    // Two closed cubes sharing one corner: the vertex has two closed fans.
    c(
        "two_cubes.obj",
        &two_cubes_sharing_a_corner(),
        Some(1),
        |e| {
            matches!(
                e.topology(),
                Some(TopologyError::NonManifoldVertex { vertex: 0, fans: 2 })
            )
        },
    );
    // Both faces run the edge 2 -> 5 (0-based 1 -> 4).
    let inc = format!("{STRIP}f 1 2 5 4\n\nf 2 5 6 3\n");
    c("inconsistent.obj", &inc, Some(9), |e| {
        matches!(
            e.topology(),
            Some(TopologyError::InconsistentOrientation {
                a: 1,
                b: 4,
                first: 0,
                face: 1
            })
        )
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two unit cubes sharing vertex 1 (the first line); corners of the second
/// are mirrored through it.
fn two_cubes_sharing_a_corner() -> String {
    let mut s = String::new();
    let corners = |sign: f64| {
        (0..8).map(move |i| {
            let (x, y, z) = ((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
            DVec3::new(x, y, z) * sign
        })
    };
    for p in corners(1.0) {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for p in corners(-1.0).skip(1) {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    // Outward quads of the cube with corners i = x + 2y + 4z (0-based).
    let cube = common::CUBE_QUADS;
    for q in cube {
        s += &format!("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
    // The mirrored cube: index 0 stays shared, i > 0 becomes 7 + i; the
    // mirror reverses orientation, so reverse each quad.
    let m = |i: u32| if i == 0 { 1 } else { 8 + i };
    for q in cube {
        s += &format!("f {} {} {} {}\n", m(q[3]), m(q[2]), m(q[1]), m(q[0]));
    }
    s
}

/// The unit cube as OBJ with its six outward quads, faces given by
/// `flip[i]` reversed.
fn cube_obj(flip: [bool; 6]) -> String {
    let mut s = String::from("# unit cube\n");
    for i in 0..8 {
        s += &format!("v {} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    let cube = common::CUBE_QUADS.map(|q| q.map(|c| c + 1));
    for (q, f) in cube.iter().zip(flip) {
        let mut q = *q;
        if f {
            q.reverse();
        }
        s += &format!("f {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

/// A band of `n` quads closed with a half twist (a quad Moebius strip).
fn moebius_obj(n: usize) -> String {
    let mut s = String::new();
    // bottom b_i = i + 1, top t_i = n + i + 1 (1-based), i in 0..n
    for i in 0..n {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        s += &format!("v {} {} -0.2\n", a.cos(), a.sin());
    }
    for i in 0..n {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        s += &format!("v {} {} 0.2\n", a.cos(), a.sin());
    }
    let b = |i: usize| if i < n { i + 1 } else { n + 1 };
    let t = |i: usize| if i < n { n + i + 1 } else { 1 };
    for i in 0..n {
        s += &format!("f {} {} {} {}\n", b(i), b(i + 1), t(i + 1), t(i));
    }
    s
}

#[test]
fn orientation_repair() {
    let dir = temp_dir("orient");
    let flip = [false, true, false, false, true, false];
    let p = write(&dir, "flipped_cube.obj", cube_obj(flip).as_bytes());
    // Refused without repair, naming the first face that disagrees with an
    // earlier one: faces 0 and 1 (bottom, top) share no edge, so face 2
    // (line 12) is the first to meet the flipped face 1.
    check_path(
        &p,
        Some(12),
        |e| {
            matches!(
                e.topology(),
                Some(TopologyError::InconsistentOrientation {
                    face: 2,
                    first: 1,
                    ..
                })
            )
        },
        false,
    );
    let opts = BuildOptions {
        orient: true,
        ..BuildOptions::default()
    };
    let (m, report) = read_mesh_with(&p, &opts).expect("orient repairs the cube");
    m.check_invariants().expect("repaired cube is valid");
    assert_eq!(report.faces_flipped, 2);
    assert_eq!((m.num_vertices(), m.num_edges(), m.num_faces()), (8, 12, 6));
    assert_eq!((m.euler_characteristic(), m.genus()), (2, 0));
    // Same mesh as the cube given consistently.
    let good = write(&dir, "cube.obj", cube_obj([false; 6]).as_bytes());
    assert_eq!(read_mesh(&good).expect("cube"), m);
    let (_, r) = read_mesh_with(&good, &opts).expect("cube");
    assert_eq!(r.faces_flipped, 0);

    // Moebius strips refuse both ways.
    for n in [3, 5] {
        let p = write(&dir, &format!("moebius{n}.obj"), moebius_obj(n).as_bytes());
        check_path(
            &p,
            Some(2 * n + n),
            |e| {
                matches!(
                    e.topology(),
                    Some(TopologyError::InconsistentOrientation { .. })
                )
            },
            false,
        );
        let err = read_mesh_with(&p, &opts).expect_err("not orientable");
        assert!(
            matches!(err.topology(), Some(TopologyError::NonOrientable { .. })),
            "{err:?}"
        );
        let line = err.line().expect("names a face line");
        assert!((2 * n + 1..=3 * n).contains(&line), "line {line}");
        assert!(err.to_string().contains(&p.display().to_string()));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn soup_errors_without_a_file() {
    let pos: Vec<DVec3> = (0..4).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
    // Arity below 3 when quads are not required (parsers never produce it).
    let soup = PolygonSoup::from_faces(pos.clone(), &[vec![0u32, 1]]);
    let opts = BuildOptions {
        require_quads: false,
        orient: false,
    };
    let err = Mesh::from_soup(&soup, &opts).expect_err("too small");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::FaceTooSmall { face: 0, arity: 2 })
    );
    // Hand-made soups with broken offsets are refused, not sliced.
    let mut bad = PolygonSoup::from_faces(pos.clone(), &[[0u32, 1, 2, 3]]);
    bad.offsets = vec![0, 9];
    let err = Mesh::from_soup(&bad, &opts).expect_err("bad offsets");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::BadFaceOffsets { face: 0 })
    );
    bad.offsets = vec![1, 4];
    let err = Mesh::from_soup(&bad, &opts).expect_err("bad offsets");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::BadFaceOffsets { face: 0 })
    );
    bad.offsets = vec![0, 4, 2];
    let err = Mesh::from_soup(&bad, &opts).expect_err("bad offsets");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::BadFaceOffsets { face: 1 })
    );
    // A soup naming a path reports it.
    let mut named = PolygonSoup::from_faces(pos, &[[0u32, 1, 2, 2]]);
    named.path = Some(PathBuf::from("made/up.obj"));
    named.face_lines = vec![42];
    let err = Mesh::from_soup(&named, &BuildOptions::default()).expect_err("repeated");
    assert_eq!(err.line(), Some(42));
    assert!(err.to_string().starts_with("made/up.obj:42: "), "{err}");
    // Corners past the last offset belong to no face: ignored, even out of range.
    let mut trailing = PolygonSoup::from_faces(pos_of(4), &[[0u32, 1, 2, 3]]);
    trailing.corners.push(77);
    let (mesh, report) = Mesh::from_soup(&trailing, &opts).expect("trailing corners ignored");
    assert_eq!(
        (mesh.num_vertices(), report.unused_vertices_dropped),
        (4, 0)
    );
    // The duplicate reported is the first face, in file order, that repeats an
    // earlier one, with the earliest face it repeats.
    let faces: [[u32; 3]; 5] = [[0, 1, 2], [2, 3, 4], [5, 6, 7], [4, 3, 2], [2, 1, 0]];
    let dup = PolygonSoup::from_faces(pos_of(8), &faces);
    let err = Mesh::from_soup(&dup, &opts).expect_err("duplicates");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::DuplicateFace { face: 3, first: 1 })
    );
    let faces: [[u32; 3]; 3] = [[0, 1, 2], [0, 2, 1], [1, 2, 0]];
    let err = Mesh::from_soup(&PolygonSoup::from_faces(pos_of(3), &faces), &opts)
        .expect_err("triplicate");
    assert_eq!(
        err.topology(),
        Some(&TopologyError::DuplicateFace { face: 1, first: 0 })
    );
}

/// `n` distinct points on a parabola (no three on a line).
fn pos_of(n: usize) -> Vec<DVec3> {
    (0..n)
        .map(|i| DVec3::new(i as f64, (i * i) as f64, 0.0))
        .collect()
}

#[test]
fn file_errors() {
    let dir = temp_dir("files");
    let c = |p: &Path, is: fn(&MeshError) -> bool| check_path(p, None, is, false);
    let nul = write(&dir, "nul.obj", b"v 0 0 0\n\0v 1 0 0\n");
    c(&nul, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::NulByte { offset: 8 },
                ..
            }
        )
    });
    let utf8 = write(&dir, "latin1.off", b"OFF\n# caf\xe9\n");
    c(&utf8, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::InvalidUtf8 { offset: 9 },
                ..
            }
        )
    });
    let gz = write(
        &dir,
        "garbage.obj.gz",
        &[0x1f, 0x8b, 8, 0, 1, 2, 3, 4, 5, 6, 7],
    );
    c(&gz, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::BadGzip,
                ..
            }
        )
    });
    // A valid gzip stream cut in half.
    let full = gzip(cube_obj([false; 6]).as_bytes());
    let cut = write(&dir, "truncated.off.gz", &full[..full.len() / 2]);
    c(&cut, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::BadGzip,
                ..
            }
        )
    });
    // Gzip of binary data is still not text.
    let bin = write(&dir, "binary.obj.gz", &gzip(b"v 0 0 0\n\0\0\0"));
    c(&bin, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::NulByte { offset: 8 },
                ..
            }
        )
    });
    for name in ["folder.obj", "folder"] {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).expect("mkdir");
        c(&d, |e| matches!(e, MeshError::IsDirectory { .. }));
    }
    for name in ["mesh.stl", "mesh", "mesh.obj.zip", "obj"] {
        let p = write(&dir, name, cube_obj([false; 6]).as_bytes());
        c(&p, |e| matches!(e, MeshError::UnknownFormat { .. }));
    }
    let missing = dir.join("missing.obj");
    c(
        &missing,
        |e| matches!(e, MeshError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound),
    );
    // A path through a regular file fails for every user, root included.
    let plain = write(&dir, "plain.obj", b"v 0 0 0\n");
    c(&plain.join("inner.obj"), |e| {
        matches!(e, MeshError::Io { .. })
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn unreadable_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("perm");
    let p = write(&dir, "secret.obj", cube_obj([false; 6]).as_bytes());
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).expect("chmod");
    if std::fs::read(&p).is_ok() {
        // Root (or a capability) ignores permission bits: the file is
        // readable after all, so the meaningful check is that it loads.
        println!(
            "unreadable_file: permission bits do not apply to this user (root); checking the file still loads"
        );
        read_mesh(&p).expect("readable despite mode 000");
    } else {
        check_path(
            &p,
            None,
            |e| {
                matches!(e, MeshError::Io { source, .. }
                    if source.kind() == std::io::ErrorKind::PermissionDenied)
            },
            false,
        );
    }
    let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unused_vertices_are_dropped_and_reported() {
    let dir = temp_dir("unused");
    let text = "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 8 8 8\nv 1 1 0\nv 0 1 0\nf 2 3 5 6\n";
    let p = write(&dir, "unused.obj", text.as_bytes());
    let (m, report) = read_mesh_with(&p, &BuildOptions::default()).expect("valid");
    m.check_invariants().expect("valid");
    assert_eq!(report.unused_vertices_dropped, 2);
    assert_eq!(
        report.vertex_remap,
        vec![None, Some(0), Some(1), None, Some(2), Some(3)]
    );
    assert_eq!(m.num_vertices(), 4);
    assert_eq!(m.positions()[2], DVec3::new(1.0, 1.0, 0.0));
    assert_eq!(m.num_boundary_edges(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gzip_round_trip() {
    let dir = temp_dir("gzip");
    let src = write(&dir, "cube.obj", cube_obj([false; 6]).as_bytes());
    let m = read_mesh(&src).expect("cube");
    for name in [
        "cube.obj.gz",
        "cube.off.gz",
        "CUBE.OFF.GZ",
        "cube.off",
        "again.obj",
    ] {
        let p = dir.join(name);
        write_mesh(&m, &p).expect("write");
        let bytes = std::fs::read(&p).expect("read back");
        assert_eq!(
            bytes.starts_with(&[0x1f, 0x8b]),
            name.to_ascii_lowercase().ends_with(".gz"),
            "{name}"
        );
        assert_eq!(read_mesh(&p).expect("read"), m, "{name}");
    }
    // A file's extension decides; no temporary file is left behind.
    assert!(matches!(
        write_mesh(&m, dir.join("cube.stl")),
        Err(MeshError::UnknownFormat { .. })
    ));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("list")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // Writing into a missing folder is a typed error naming the file.
    let nowhere = dir.join("no/such/dir/cube.obj");
    let err = write_mesh(&m, &nowhere).expect_err("no folder");
    assert!(matches!(err, MeshError::Write { .. }));
    assert!(err.to_string().contains(&nowhere.display().to_string()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn obj_forms() {
    let dir = temp_dir("forms");
    // Reference: two quads sharing the edge 2-5, plain indices.
    let plain = format!("{STRIP}f 1 2 5 4\nf 2 3 6 5\n");
    let want = read_mesh(write(&dir, "plain.obj", plain.as_bytes())).expect("plain");
    let cases = [
        (
            "slashes.obj",
            "# texture and normal indices\n\
             v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n\
             vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
             f 1/1/1 2/2/1 5/3/1 4/4/1\n\
             f 2//1 3//1 6//1 5//1\n",
        ),
        (
            "vt_only.obj",
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nvt 0 0\n\
             f 1/1 2/1 5/1 4/1   # trailing comment\n\
             f 2/1 3/1 6/1 5/1\n",
        ),
        (
            "negative.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf -4 -3 -1 -2\n\
             v 2 0 0\nv 2 1 0\nf -5 -2 -1 -3\n",
        ),
        (
            "groups.obj",
            "mtllib none.mtl\no strip\nv 0 0 0\nv 1 0 0\nv 2 0 0\n\
             v 0 1 0\nv 1 1 0\nv 2 1 0\n\
             g left\nusemtl red\ns 1\nf 1 2 5 4\n\
             g right\ns off\nf 2 3 6 5\n",
        ),
        (
            "spacing.obj",
            "\t v  0 0 0 \r\nv 1 0 0 1.0\r\nv 2 0 0\r\nv 0 1 0\r\nv 1 1 0\r\nv 2 1 0\r\n\
             \r\n# comment\r\nf 1 2 5 4\r\nf\t2 3 6 5\r\n",
        ),
    ];
    for (name, text) in cases {
        let p = write(&dir, name, text.as_bytes());
        let m = read_mesh(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        m.check_invariants().expect("valid");
        assert_eq!(m.num_components(), 1, "{name}");
        assert_eq!(m.num_vertices(), 6, "{name}");
        assert_eq!(
            (m.num_edges(), m.num_faces(), m.num_boundary_edges()),
            (7, 2, 6),
            "{name}"
        );
        // Same corners at the same places (vertex numbering may differ).
        let corners = |m: &Mesh| -> Vec<Vec<[i64; 3]>> {
            m.faces()
                .map(|f| {
                    m.face_vertices(f)
                        .map(|v| m.position(v).as_i64vec3().to_array())
                        .collect()
                })
                .collect()
        };
        assert_eq!(corners(&m), corners(&want), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
