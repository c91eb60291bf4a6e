//! Pooling and simplification timings, single-threaded.
//!
//! `cargo bench -p quadmesh-ops --bench ops`. Pools a 2,028-edge cube-sphere
//! (the size of the reference's measured mesh) to 1,100 edges with random
//! priorities, simplifies it split 1->4 (8,112 edges) back to 2,000 with the geometric and
//! the quadric priority, and simplifies a 100,352-edge torus to 2,000 edges. When
//! `../shared/datasets/psb-quad` exists it also pools real meshes to 1,100
//! and simplifies them to 600, checking invariants (a manual check).

use std::hint::black_box;
use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use quadmesh_core::testing::{cube_sphere, torus};
use quadmesh_core::{Mesh, read_mesh};
use quadmesh_ops::{
    GeometricPriority, PoolScratch, QuadricPriority, SimplifyOptions, pool_mesh, simplify,
};

fn lcg_priorities(n: usize, mut s: u64) -> Vec<f32> {
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        })
        .collect()
}

fn real_meshes() -> Vec<(String, Mesh)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets/psb-quad");
    let Ok(classes) = std::fs::read_dir(&root) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut classes: Vec<_> = classes.filter_map(|e| e.ok().map(|e| e.path())).collect();
    classes.sort();
    for class in classes {
        let Ok(dir) = std::fs::read_dir(class.join("train")) else {
            continue;
        };
        let mut files: Vec<_> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        if let Some(path) = files.into_iter().next()
            && let Ok(mesh) = read_mesh(&path)
        {
            out.push((path.display().to_string(), mesh));
        }
    }
    out
}

fn manual_checks() {
    let meshes = real_meshes();
    let mut scratch = PoolScratch::new();
    for (name, mesh) in &meshes {
        let mut m = mesh.clone();
        m.compact();
        let prio = lcg_priorities(m.num_edges(), 7);
        let e0 = m.num_edges();
        let t = std::time::Instant::now();
        let out = pool_mesh(&mut m, &prio, 1100, &mut scratch).expect("pool");
        let dt = t.elapsed();
        m.check_invariants().expect("pooled psb mesh valid");
        let mut s = mesh.clone();
        let t2 = std::time::Instant::now();
        let so = simplify(
            &mut s,
            &mut GeometricPriority::default(),
            600,
            &SimplifyOptions::default(),
        )
        .expect("simplify");
        let dt2 = t2.elapsed();
        s.check_invariants().expect("simplified psb mesh valid");
        eprintln!(
            "{name}: {e0} edges; pool -> {} ({:?}, reached {}); simplify -> {} ({:?}, {:?})",
            out.edges_out, dt, out.target_reached, so.edges, dt2, so.status
        );
    }
}

fn bench(c: &mut Criterion) {
    manual_checks();
    let sphere = cube_sphere(13, true).mesh();
    assert_eq!(sphere.num_edges(), 2028);
    let prio = lcg_priorities(sphere.num_edges(), 1);
    let mut scratch = PoolScratch::new();
    c.bench_function("pool_mesh/cube_sphere_2028_to_1100", |b| {
        b.iter_batched_ref(
            || sphere.clone(),
            |m| black_box(pool_mesh(m, &prio, 1100, &mut scratch).expect("pool")),
            BatchSize::SmallInput,
        )
    });
    let tor = torus(48, 21).mesh();
    let prio = lcg_priorities(tor.num_edges(), 2);
    c.bench_function("pool_mesh/torus_2016_to_1100", |b| {
        b.iter_batched_ref(
            || tor.clone(),
            |m| black_box(pool_mesh(m, &prio, 1100, &mut scratch).expect("pool")),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("simplify/cube_sphere_2028_to_1100", |b| {
        b.iter_batched_ref(
            || sphere.clone(),
            |m| {
                black_box(
                    simplify(
                        m,
                        &mut GeometricPriority::default(),
                        1100,
                        &SimplifyOptions::default(),
                    )
                    .expect("simplify"),
                )
            },
            BatchSize::SmallInput,
        )
    });
    // The canonical re-tessellation's simplification: a 2,028-edge mesh split 1->4 (8,112
    // edges) back to 2,000, with the geometric priority and with the quadric error (the
    // quadrics' set-up included). Thread CPU time per call is printed too, since the wall
    // time of a shared machine moves with its load.
    let refined = quadmesh_ops::quadrangulate::split_to_quads(&sphere).expect("split");
    assert_eq!(refined.num_edges(), 8112);
    let geometric = |m: &mut Mesh| {
        simplify(
            m,
            &mut GeometricPriority::default(),
            2000,
            &SimplifyOptions::default(),
        )
        .expect("simplify")
    };
    let quadric = |m: &mut Mesh| {
        let mut prio = QuadricPriority::new(m, 3.0);
        simplify(m, &mut prio, 2000, &SimplifyOptions::default()).expect("simplify")
    };
    for _ in 0..3 {
        for (name, f) in [
            ("geometric", &geometric as &dyn Fn(&mut Mesh) -> _),
            ("quadric 3", &quadric),
        ] {
            let n = 40u32;
            let before = on_cpu_ns();
            for _ in 0..n {
                let mut m = refined.clone();
                black_box(f(&mut m));
            }
            if let (Some(a), Some(b)) = (before, on_cpu_ns()) {
                let ms = (b - a) as f64 / f64::from(n) / 1e6;
                eprintln!(
                    "simplify 8112 -> 2000, {name}: on-CPU {ms:.2} ms per call (with the clone)"
                );
            }
        }
    }
    c.bench_function("simplify/split_cube_sphere_8112_to_2000_geometric", |b| {
        b.iter_batched_ref(
            || refined.clone(),
            |m| black_box(geometric(m)),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("simplify/split_cube_sphere_8112_to_2000_quadric", |b| {
        b.iter_batched_ref(
            || refined.clone(),
            |m| black_box(quadric(m)),
            BatchSize::SmallInput,
        )
    });
    let big = torus(224, 224).mesh();
    assert_eq!(big.num_edges(), 100_352);
    let mut g = c.benchmark_group("large");
    g.sample_size(10);
    g.bench_function("simplify/torus_100352_to_2000", |b| {
        b.iter_batched_ref(
            || big.clone(),
            |m| {
                black_box(
                    simplify(
                        m,
                        &mut GeometricPriority::default(),
                        2000,
                        &SimplifyOptions::default(),
                    )
                    .expect("simplify"),
                )
            },
            BatchSize::LargeInput,
        )
    });
    let prio = lcg_priorities(big.num_edges(), 3);
    g.bench_function("pool_mesh/torus_100352_to_2000", |b| {
        b.iter_batched_ref(
            || big.clone(),
            |m| black_box(pool_mesh(m, &prio, 2000, &mut scratch).expect("pool")),
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

/// Nanoseconds this thread has spent on a CPU (Linux), to tell the cost of
/// the code from the wait for a core on a shared machine.
fn on_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}
