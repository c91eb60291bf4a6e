//! tobj as an oracle for the OBJ reader: for files without groups, both
//! readers must find the same faces, with the same arities and the same
//! corner positions in the same order (tobj stores f32, so positions are
//! compared after rounding ours to f32; vertex numbering may differ, since
//! tobj renumbers the vertices a model uses).

use quadmesh_core::{Mesh, Source, parse_obj, write_obj};

/// Faces as lists of corner positions (f32), by our reader.
fn ours(text: &str) -> Vec<Vec<[f32; 3]>> {
    let soup = parse_obj(text, &Source::default()).expect("our reader accepts it");
    (0..soup.num_faces())
        .map(|i| {
            soup.face(i)
                .iter()
                .map(|&c| soup.positions[c as usize].as_vec3().to_array())
                .collect()
        })
        .collect()
}

/// The same, by tobj (no triangulation, separate index streams).
fn theirs(name: &str, text: &str) -> Vec<Vec<[f32; 3]>> {
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
            .unwrap_or_else(|e| panic!("{name}: tobj refuses it: {e}"));
    let mut out = Vec::new();
    for m in &models {
        let mesh = &m.mesh;
        let pos = |i: u32| {
            let i = i as usize * 3;
            [
                mesh.positions[i],
                mesh.positions[i + 1],
                mesh.positions[i + 2],
            ]
        };
        // Empty arities mean all triangles.
        let arities: Vec<u32> = if mesh.face_arities.is_empty() {
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.clone()
        };
        let mut k = 0;
        for a in arities {
            out.push(
                mesh.indices[k..k + a as usize]
                    .iter()
                    .map(|&i| pos(i))
                    .collect(),
            );
            k += a as usize;
        }
    }
    out
}

/// The one helper: both readers agree on `text`.
fn check(name: &str, text: &str) {
    let a = ours(text);
    let b = theirs(name, text);
    assert!(!a.is_empty(), "{name}: no faces");
    assert_eq!(
        a.iter().map(Vec::len).collect::<Vec<_>>(),
        b.iter().map(Vec::len).collect::<Vec<_>>(),
        "{name}: face arities differ"
    );
    assert_eq!(a, b, "{name}: corner positions differ");
}

#[test]
fn hand_written_samples_agree() {
    let cases = [
        ("quad", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"),
        (
            "comments",
            // Full-line comments only: tobj reads a trailing `# ...` on a
            // `v` line as colours and fails (ours strips it; see errors.rs).
            "# a comment\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\n# faces\nf 1 2 3 4\n",
        ),
        (
            "slash_forms",
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n\
             vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
             f 1/1/1 2/2/1 5/3/1 4/4/1\nf 2//1 3//1 6//1 5//1\n",
        ),
        (
            "vt_only",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\n",
        ),
        (
            "negative",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf -4 -3 -1 -2\nv 2 0 0\nv 2 1 0\nf -5 -2 -1 -3\n",
        ),
        (
            "mixed_arity",
            "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nv 3 3 3\nf 1 2 3 4 5\nf 3 6 4\nf 1 2 6 5\n",
        ),
        (
            "unused_and_order",
            "v 5 5 5\nv 0.5 0.25 0.125\nv 1 0 0\nv 1 1 0\nv 0 1e-3 -2\nf 4 3 2 5\n",
        ),
        (
            "crlf",
            "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nf 1 2 3 4\r\n",
        ),
    ];
    for (name, text) in cases {
        check(name, text);
    }
}

#[test]
fn written_meshes_agree() {
    // A torus-like grid closed in one direction, written by write_obj.
    let n = 6u32;
    let mut positions = Vec::new();
    for j in 0..3 {
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            positions.push(quadmesh_core::DVec3::new(a.cos(), a.sin(), j as f64 * 0.3));
        }
    }
    let mut quads = Vec::new();
    for j in 0..2 {
        for i in 0..n {
            let id = |i: u32, j: u32| j * n + i % n;
            quads.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let m = Mesh::from_quads(&positions, &quads).expect("cylinder");
    let mut buf = Vec::new();
    write_obj(&m, &mut buf).expect("write");
    check("cylinder", std::str::from_utf8(&buf).expect("utf8"));
}
