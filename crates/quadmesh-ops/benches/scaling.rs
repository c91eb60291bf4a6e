//! Sequential against batched (independent-set) pooling.
//!
//! `cargo bench -p quadmesh-ops --bench scaling`. Pools jittered
//! cube-spheres of 2,028 and 19,692 edges to half their edges, priorities =
//! the squared norm of each edge's feature row, with [`pool_mesh`] and with
//! [`pool_mesh_batched`] (window 512) on one thread and on the rayon pool.
//! End-to-end scaling up to 200k edges (one process per size, peak memory)
//! is the `scaling` example, run by `cargo xtask bench`.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use quadmesh_core::Mesh;
use quadmesh_core::testing::cube_sphere;
use quadmesh_features::{NUM_FEATURES, compute};
use quadmesh_ops::pool_parallel::{BatchOptions, ParallelPoolScratch, pool_mesh_batched};
use quadmesh_ops::{PoolScratch, pool_mesh};

fn mesh(n: usize) -> (Mesh, Vec<f32>) {
    let mut spec = cube_sphere(n, true);
    let mut s = 17u64;
    let units: Vec<f64> = (0..3 * spec.positions.len())
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect();
    spec.jitter(0.2, &units);
    let m = spec.mesh();
    let prio = compute(&m)
        .features
        .chunks_exact(NUM_FEATURES)
        .map(|r| r.iter().map(|x| x * x).sum())
        .collect();
    (m, prio)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("pool_half");
    g.sample_size(20);
    for n in [13, 41] {
        let (m, prio) = mesh(n);
        let e = m.num_edges();
        let half = e / 2;
        let mut scratch = PoolScratch::new();
        g.bench_function(format!("sequential/{e}"), |b| {
            b.iter_batched_ref(
                || m.clone(),
                |m| black_box(pool_mesh(m, &prio, half, &mut scratch).expect("pool")),
                BatchSize::LargeInput,
            )
        });
        let mut ps = ParallelPoolScratch::new();
        for parallel in [false, true] {
            let opts = BatchOptions {
                parallel,
                ..BatchOptions::default()
            };
            let name = if parallel {
                "batched_rayon"
            } else {
                "batched_1thread"
            };
            g.bench_function(format!("{name}/{e}"), |b| {
                b.iter_batched_ref(
                    || m.clone(),
                    |m| black_box(pool_mesh_batched(m, &prio, half, &opts, &mut ps).expect("pool")),
                    BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
