//! MeshConv and pooling kernels at the paper's first-layer scale.
//!
//! Batch 8 x 2,000 edges (a 40 x 25 quad torus per mesh, so neighbour indices have a
//! realistic locality), 64 -> 128 channels; pooling average 2,000 -> 1,100 edges per mesh at
//! 128 channels. Throughput is reported in "elements" = floating-point operations of the
//! matrix products (2 N 7 C_in C_out forward, three times that forward+backward), so
//! criterion's `Gelem/s` reads as GFLOP/s.

use burn::prelude::*;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadmesh_nn::{MeshConvConfig, PoolPlan, StencilBatch, cpu_device};

const MESHES: usize = 8;
const N_U: usize = 40;
const N_V: usize = 25;
const EDGES: usize = 2 * N_U * N_V;
const C_IN: usize = 64;
const C_OUT: usize = 128;

/// Stencil of an `nu x nv` quad torus: horizontal edges `j nu + i`, vertical `nu nv + j nu + i`.
fn torus_stencil(nu: usize, nv: usize) -> Vec<i32> {
    let h = |i: usize, j: usize| ((j % nv) * nu + i % nu) as i32;
    let v = |i: usize, j: usize| (nu * nv + (j % nv) * nu + i % nu) as i32;
    let mut s = vec![0; 2 * nu * nv * 6];
    for j in 0..nv {
        for i in 0..nu {
            let (ip, jp) = (i + 1, j + 1);
            let (im, jm) = (i + nu - 1, j + nv - 1);
            // H(i, j): first face F(i, j), twin in F(i, j - 1).
            let e = h(i, j) as usize;
            s[e * 6..e * 6 + 6].copy_from_slice(&[
                v(ip, j),
                h(i, jp),
                v(i, j),
                v(i, jm),
                h(i, jm),
                v(ip, jm),
            ]);
            // V(i, j): first face F(i - 1, j), twin in F(i, j).
            let e = v(i, j) as usize;
            s[e * 6..e * 6 + 6].copy_from_slice(&[
                h(im, jp),
                v(im, j),
                h(im, j),
                h(i, j),
                v(ip, j),
                h(i, jp),
            ]);
        }
    }
    s
}

fn random(shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::random(shape, burn::tensor::Distribution::Normal(0.0, 1.0), device)
}

fn bench_conv(c: &mut Criterion) {
    let device = cpu_device();
    let ad = device.clone().autodiff();
    let stencil = torus_stencil(N_U, N_V);
    let stencils: Vec<&[i32]> = vec![&stencil; MESHES];
    let n = MESHES * EDGES;
    let flops = (2 * n * 7 * C_IN * C_OUT) as u64;

    let mut group = c.benchmark_group("mesh_conv_8x2000_64to128");
    group.sample_size(20);
    let st = StencilBatch::new(&stencils, &device).expect("valid torus stencil");
    let conv = MeshConvConfig::new(C_IN, C_OUT).init(&device);
    let x = random([n, C_IN], &device);
    group.throughput(Throughput::Elements(flops));
    group.bench_function("fwd_split", |b| {
        b.iter(|| {
            let y = conv.forward(x.clone(), &st);
            device.sync().expect("sync");
            y
        })
    });
    group.bench_function("fwd_stacked", |b| {
        b.iter(|| {
            let y = conv.forward_stacked(x.clone(), &st);
            device.sync().expect("sync");
            y
        })
    });
    let st_ad = StencilBatch::new(&stencils, &ad).expect("valid torus stencil");
    let conv_ad = MeshConvConfig::new(C_IN, C_OUT).init(&ad);
    let x_ad = random([n, C_IN], &ad).require_grad();
    group.throughput(Throughput::Elements(3 * flops));
    group.bench_function("fwd_bwd_split", |b| {
        b.iter(|| {
            let g = conv_ad.forward(x_ad.clone(), &st_ad).sum().backward();
            ad.sync().expect("sync");
            g
        })
    });
    group.bench_function("fwd_bwd_stacked", |b| {
        b.iter(|| {
            let g = conv_ad
                .forward_stacked(x_ad.clone(), &st_ad)
                .sum()
                .backward();
            ad.sync().expect("sync");
            g
        })
    });
    // The matrix-product ceiling: the same flops as one [N, 7 C_in] x [7 C_in, C_out].
    let a = random([n, 7 * C_IN], &device);
    let w = random([7 * C_IN, C_OUT], &device);
    group.throughput(Throughput::Elements(flops));
    group.bench_function("matmul_ceiling", |b| {
        b.iter(|| {
            let y = a.clone().matmul(w.clone());
            device.sync().expect("sync");
            y
        })
    });
    group.finish();
}

fn bench_pool(c: &mut Criterion) {
    let device = cpu_device();
    let ad = device.clone().autodiff();
    let (n_in, n_out, ch) = (2000usize, 1100usize, 128usize);
    // Groups of 1-3 edges: 900 pairs... every output row gets one edge, the rest spread.
    let group_of: Vec<u32> = (0..n_in as u32)
        .map(|i| {
            if (i as usize) < n_out {
                i
            } else {
                (i * 7919) % n_out as u32
            }
        })
        .collect();
    let groups: Vec<&[u32]> = vec![&group_of; MESHES];
    let outs = vec![n_out; MESHES];
    let mut group = c.benchmark_group("pool_mean_8x2000to1100_128ch");
    group.sample_size(30);
    group.throughput(Throughput::Elements((MESHES * n_in * ch) as u64));
    let plan = PoolPlan::new(&groups, &outs, &device).expect("partition");
    let x = random([MESHES * n_in, ch], &device);
    group.bench_function("fwd", |b| {
        b.iter(|| {
            let y = plan.mean(x.clone());
            device.sync().expect("sync");
            y
        })
    });
    let plan_ad = PoolPlan::new(&groups, &outs, &ad).expect("partition");
    let x_ad = random([MESHES * n_in, ch], &ad).require_grad();
    group.bench_function("fwd_bwd", |b| {
        b.iter(|| {
            let g = plan_ad.mean(x_ad.clone()).sum().backward();
            ad.sync().expect("sync");
            g
        })
    });
    group.bench_function("unpool_fwd_bwd", |b| {
        let pooled = random([MESHES * n_out, ch], &ad).require_grad();
        b.iter(|| {
            let g = plan_ad.unpool(pooled.clone()).sum().backward();
            ad.sync().expect("sync");
            g
        })
    });
    group.finish();
}

criterion_group!(benches, bench_conv, bench_pool);
criterion_main!(benches);
