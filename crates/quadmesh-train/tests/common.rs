//! Shared helpers: temporary folders and a tiny synthetic dataset.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use quadmesh_core::testing::{cube_sphere, torus};
use quadmesh_core::{Mesh, write_mesh};

/// A fresh, empty temporary folder unique to this process and `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-train-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// Writes `mesh` to `path`, creating folders.
pub fn put(path: &Path, mesh: &Mesh) {
    std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
    write_mesh(mesh, path).expect("write mesh");
}

/// A tiny two-class dataset: cube-spheres ("ball") and tori ("ring"), 4 train and 2 test
/// meshes each, with per-face labels (`.fseg`: faces on the upper half get label 1).
pub fn tiny_dataset(root: &Path) {
    for (class, make) in [
        (
            "ball",
            (|k: usize| cube_sphere(2 + k % 2, true).mesh()) as fn(usize) -> Mesh,
        ),
        ("ring", |k: usize| torus(6 + k % 3, 4).mesh()),
    ] {
        for (split, n) in [("train", 4), ("test", 2)] {
            for k in 0..n {
                let i = k + if split == "test" { 4 } else { 0 };
                let mut mesh = make(i);
                // Every file distinct: a different stretch per mesh.
                let s = 1.0 + 0.1 * i as f64;
                for p in mesh.positions_mut() {
                    p.x *= s;
                }
                let path = root.join(class).join(split).join(format!("m{k}.obj"));
                put(&path, &mesh);
                let labels: Vec<String> = mesh
                    .faces()
                    .map(|f| {
                        let z: f64 = mesh.face_vertices(f).map(|v| mesh.position(v).z).sum();
                        if z > 0.0 { "1" } else { "0" }.to_owned()
                    })
                    .collect();
                std::fs::write(path.with_extension("fseg"), labels.join("\n"))
                    .expect("write labels");
            }
        }
    }
}
