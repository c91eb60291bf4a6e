//! Checks MeshCNN-layout segmentation sets against MeshCNN's edge numbering: for every
//! `<set>/{train,test}/<id>.obj`, the unique edge count of [`MeshcnnEdges`] against the
//! rows of `<set>/seg/<id>.eseg` and `<set>/sseg/<id>.seseg[.gz]`, read with the typed
//! readers; counts dropped faces and faces whose three edges carry three labels.
//!
//! `cargo run -p quadmesh-core --example meshcnn_labels -- SET_DIR [SET_DIR...]`

use std::path::{Path, PathBuf};

use quadmesh_core::labels::{LabelRange, MeshcnnEdges, majority, read_eseg, read_seseg};
use quadmesh_core::read_soup;

fn meshes(set: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for split in ["train", "test"] {
        let Ok(dir) = std::fs::read_dir(set.join(split)) else {
            continue;
        };
        for e in dir.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "obj") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn main() {
    let sets: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    if sets.is_empty() {
        eprintln!("usage: meshcnn_labels SET_DIR [SET_DIR...]");
        std::process::exit(2);
    }
    let (mut all, mut all_ok) = (0usize, 0usize);
    for set in &sets {
        let (mut n, mut agree, mut dropped, mut ties, mut faces) = (0, 0, 0, 0, 0);
        let (mut zero_credit, mut edge_total) = (0usize, 0usize);
        let mut failures = Vec::new();
        for mesh in meshes(set) {
            n += 1;
            let stem = mesh
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default();
            let result = (|| -> Result<(), String> {
                let soup = read_soup(&mesh).map_err(|e| e.to_string())?;
                let edges = MeshcnnEdges::of_soup(&soup).map_err(|e| e.to_string())?;
                let ne = edges.num_edges();
                let eseg = set.join("seg").join(format!("{stem}.eseg"));
                let hard =
                    read_eseg(&eseg, ne, LabelRange::meshcnn(4)).map_err(|e| e.to_string())?;
                let mut sseg = set.join("sseg").join(format!("{stem}.seseg.gz"));
                if !sseg.is_file() {
                    sseg = set.join("sseg").join(format!("{stem}.seseg"));
                }
                let soft = read_seseg(&sseg, ne, None).map_err(|e| e.to_string())?;
                // hard labels the soft row gives no credit
                zero_credit += (0..ne).filter(|&i| soft.value(i, hard[i]) <= 0.0).count();
                edge_total += ne;
                dropped += edges.dropped_faces().len();
                faces += edges.num_faces();
                for f in 0..edges.num_faces() {
                    let l: Vec<u32> = edges
                        .face_edges(f)
                        .iter()
                        .flatten()
                        .map(|&e| hard[e])
                        .collect();
                    if l.len() == 3 && l[0] != l[1] && l[1] != l[2] && l[0] != l[2] {
                        ties += 1;
                    }
                    debug_assert!(majority(&l).is_some());
                }
                edges.face_labels(&hard).map_err(|e| e.to_string())?;
                Ok(())
            })();
            match result {
                Ok(()) => agree += 1,
                Err(e) => failures.push(e),
            }
        }
        println!(
            "{}: {agree}/{n} meshes agree (edge count = .eseg rows = .seseg rows); \
             {dropped} faces dropped; {ties} of {faces} faces with three different edge labels; \
             {zero_credit} of {edge_total} hard labels with soft value 0",
            set.display()
        );
        for f in failures.iter().take(5) {
            println!("  {f}");
        }
        all += n;
        all_ok += agree;
    }
    println!("total: {all_ok}/{all}");
}
