//! Features + stencil of one mesh, single-threaded, and of a batch; the radial and ball
//! channels.
//!
//! `cargo bench -p quadmesh-features`. Uses a 2,028-edge cube-sphere (the
//! size of the reference's measured mesh) and, when `../shared/datasets`
//! exists, a real psb-quad mesh.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use quadmesh_core::testing::cube_sphere;
use quadmesh_core::{Mesh, read_mesh};
use quadmesh_features::{EdgeData, ball_into, compute_batch_into, compute_into, radial_into};

fn real_mesh() -> Option<(String, Mesh)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets/psb-quad");
    let dir = std::fs::read_dir(root.join("Human/train")).ok()?;
    let mut files: Vec<_> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
    files.sort();
    let path = files.into_iter().next()?;
    let mesh = read_mesh(&path).ok()?;
    Some((path.display().to_string(), mesh))
}

/// Nanoseconds this thread has spent on a CPU (Linux), to tell the cost of
/// the code from the wait for a core on a shared machine.
fn on_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Wall and on-CPU time per call, printed next to criterion's wall time.
fn cpu_time(name: &str, mesh: &Mesh, out: &mut EdgeData) {
    let n = 2_000u32;
    let (wall, cpu) = (Instant::now(), on_cpu_ns());
    for _ in 0..n {
        compute_into(black_box(mesh), out);
    }
    let wall = wall.elapsed().as_nanos() as f64 / f64::from(n) / 1e3;
    if let (Some(a), Some(b)) = (cpu, on_cpu_ns()) {
        let cpu = (b - a) as f64 / f64::from(n) / 1e3;
        eprintln!("{name}: wall {wall:.1} us/call, on-CPU {cpu:.1} us/call");
    }
}

fn bench(c: &mut Criterion) {
    let sphere = cube_sphere(13, true).mesh();
    assert_eq!(sphere.num_edges(), 2028);
    let mut out = EdgeData::default();
    cpu_time("cube_sphere_2028_edges", &sphere, &mut out);
    c.bench_function("compute_into/cube_sphere_2028_edges", |b| {
        b.iter(|| compute_into(black_box(&sphere), &mut out))
    });
    let mut rows = Vec::new();
    c.bench_function("radial_into/cube_sphere_2028_edges", |b| {
        b.iter(|| radial_into(black_box(&sphere), &mut rows))
    });
    c.bench_function("ball_into/cube_sphere_2028_edges", |b| {
        b.iter(|| ball_into(black_box(&sphere), &mut rows))
    });
    if let Some((name, mesh)) = real_mesh() {
        eprintln!("real mesh {name}: {} edges", mesh.num_edges());
        cpu_time("psb_quad", &mesh, &mut out);
        c.bench_function(
            &format!("compute_into/psb_quad_{}_edges", mesh.num_edges()),
            |b| b.iter(|| compute_into(black_box(&mesh), &mut out)),
        );
    }
    let batch: Vec<Mesh> = (0..8).map(|_| sphere.clone()).collect();
    let refs: Vec<&Mesh> = batch.iter().collect();
    let mut outs = Vec::new();
    c.bench_function("compute_batch_into/8x2028_edges", |b| {
        b.iter(|| compute_batch_into(black_box(&refs), &mut outs))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
