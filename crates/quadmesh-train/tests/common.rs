//! Shared helpers: temporary folders and a tiny synthetic dataset.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use quadmesh_core::testing::{cube_sphere, torus};
use quadmesh_core::{Mesh, write_mesh};
use quadmesh_train::{EpochMetrics, TrainConfig};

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

/// The tiny network the end-to-end tests train: the quick preset with 2 levels of 8 channels
/// (pools 60 and 40), an FC of 8, 4 norm groups, 2 variants per mesh, batch 4, learning rate
/// 1e-2, no progress or per-epoch lines, `epochs` epochs on `root` (cache in `cache_dir`).
/// Callers set the run folder and whatever else their test is about.
pub fn tiny_config(root: &Path, cache_dir: &Path, epochs: usize) -> TrainConfig {
    let mut c = TrainConfig::quick();
    c.epochs = epochs;
    c.data.root = root.to_owned();
    c.data.cache_dir = cache_dir.to_owned();
    c.augment.num_aug = 2;
    c.model.net.channels = vec![8, 8];
    c.model.net.pool_targets = vec![60, 40];
    c.model.net.fc_hidden = 8;
    c.model.net.norm_groups = 4;
    c.optim.batch_size = 4;
    c.optim.lr = 1e-2;
    c.run.progress = false;
    c.run.verbose = false;
    c
}

/// A fresh folder for test `name` with the tiny dataset in `data/`, and [`tiny_config`] on it
/// (cache in `cache/`) training into `run/`: `(folder, data root, config)`.
pub fn tiny_run(name: &str, epochs: usize) -> (PathBuf, PathBuf, TrainConfig) {
    let dir = temp_dir(name);
    let root = dir.join("data");
    tiny_dataset(&root);
    let mut config = tiny_config(&root, &dir.join("cache"), epochs);
    config.run.out = dir.join("run");
    (dir, root, config)
}

/// The epochs of `<out>/metrics.jsonl`.
pub fn read_metrics(out: &Path) -> Vec<EpochMetrics> {
    std::fs::read_to_string(out.join("metrics.jsonl"))
        .expect("metrics.jsonl")
        .lines()
        .map(|l| serde_json::from_str(l).expect("metrics line parses"))
        .collect()
}

/// `metrics` with the wall-time columns zeroed (they differ between equal runs).
pub fn without_times(mut metrics: Vec<EpochMetrics>) -> Vec<EpochMetrics> {
    for e in &mut metrics {
        e.train_seconds = 0.0;
        e.eval_seconds = 0.0;
    }
    metrics
}

/// Copies the folder `from` to `to`, recursively.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for entry in std::fs::read_dir(from).expect("read_dir") {
        let p = entry.expect("entry").path();
        let dst = to.join(p.file_name().expect("name"));
        if p.is_dir() {
            copy_tree(&p, &dst);
        } else {
            std::fs::copy(&p, &dst).expect("copy");
        }
    }
}

/// Writes `mesh` to `path` as an OBJ triangle mesh, each quad cut into two triangles along
/// its first diagonal; returns the triangle count.
pub fn write_triangulated(mesh: &Mesh, path: &Path) -> usize {
    use std::fmt::Write as _;
    let index: std::collections::HashMap<_, _> = mesh
        .vertices()
        .enumerate()
        .map(|(i, v)| (v, i + 1))
        .collect();
    let mut text = String::new();
    for v in mesh.vertices() {
        let p = mesh.position(v);
        writeln!(text, "v {} {} {}", p.x, p.y, p.z).ok();
    }
    let mut triangles = 0;
    for f in mesh.faces() {
        let c: Vec<usize> = mesh.face_vertices(f).map(|v| index[&v]).collect();
        writeln!(
            text,
            "f {} {} {}\nf {} {} {}",
            c[0], c[1], c[2], c[0], c[2], c[3]
        )
        .ok();
        triangles += 2;
    }
    std::fs::write(path, text).expect("write");
    triangles
}
