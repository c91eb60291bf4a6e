//! One training step of the paper's classifier, exactly as [`quadmesh_train::train()`] runs it.
//!
//! Network: `MeshClassifierConfig`'s defaults through [`Net::init`] with the paper's
//! [`ModelConfig`] (channels 64-128-256-256, pool targets 1100-900-600-400, FC 100, group
//! norms of 16, `N(0, 0.02)`), on the autodiff flex device, with Adam at the paper's
//! settings. Batch: the 8 largest training meshes of the committed `data/zoo` (1,880-1,950
//! edges, 1,917 on average; the zoo has no 2,000-edge meshes), unaugmented variants, features
//! normalised with the batch's own statistics.
//!
//! One iteration = one step of the training loop: batch building (`make_batch`: normalised
//! features, stencils, targets and mesh clones onto the device), a fresh `MeshTopology`
//! (quadmesh-ops' `pool_mesh`, parallel over the batch), forward, cross-entropy, reading the
//! loss and the predictions back, backward, `GradientsParams` and the Adam step. The id
//! starts with `train_step/`; `cargo xtask bench` divides its median by 8 for ms per mesh and
//! compares it with the measured matrix-product ceiling.
//!
//! `train_step_ceiling/matmul_16000x448x128` is that ceiling measured in this process just
//! before the step (the same product as quadmesh-nn's `matmul_ceiling`, on the plain device):
//! this machine's throughput drifts by a quarter between minutes (84 to 112 GFLOP/s for the
//! same product on an idle machine), so the ratio is taken between figures seconds apart.

use std::path::Path;

use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::{AdamConfig, GradientsParams};
use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use quadmesh_nn::MeshTopology;
use quadmesh_train::config::{ModelConfig, OptimConfig};
use quadmesh_train::dataset::Dataset;
use quadmesh_train::model::make_batch;
use quadmesh_train::prep::{Prepared, feature_stats, make_variants};
use quadmesh_train::{InputFeatures, Net, Task, default_device};

/// Meshes per batch (paper: 8).
const BATCH: usize = 8;

/// The `BATCH` largest training meshes of `data/zoo` (ties by path), prepared as the training
/// loop prepares them (canonical edge order, features, stencil), without augmentation.
fn zoo_batch() -> Vec<Prepared> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/zoo");
    let ds = Dataset::scan(&root, 0).expect("data/zoo is committed");
    let mut prepared: Vec<Prepared> = ds
        .train
        .iter()
        .map(|entry| {
            let mesh = quadmesh_core::read_mesh(&entry.path).expect("zoo mesh reads");
            Prepared {
                entry: entry.clone(),
                variants: make_variants(&mesh, None, None, 1, 0).expect("zoo mesh prepares"),
            }
        })
        .collect();
    prepared.sort_by(|a, b| {
        b.variants[0]
            .num_edges()
            .cmp(&a.variants[0].num_edges())
            .then_with(|| a.entry.path.cmp(&b.entry.path))
    });
    prepared.truncate(BATCH);
    prepared
}

/// Rows, inner and output size of the ceiling product: `[16000 x 448] x [448 x 128]`, one
/// first-level MeshConv product of 8 x 2,000 edges at 64 -> 128 channels.
const CEILING: [usize; 3] = [16_000, 448, 128];

fn bench_ceiling(c: &mut Criterion) {
    let device = default_device();
    let [n, k, m] = CEILING;
    let normal = burn::tensor::Distribution::Normal(0.0, 1.0);
    let a = burn::Tensor::<2>::random([n, k], normal, &device);
    let w = burn::Tensor::<2>::random([k, m], normal, &device);
    let mut group = c.benchmark_group("train_step_ceiling");
    group.throughput(Throughput::Elements((2 * n * k * m) as u64));
    group.bench_function(format!("matmul_{n}x{k}x{m}"), |b| {
        b.iter(|| {
            let y = a.clone().matmul(w.clone());
            device.sync().expect("sync");
            y
        })
    });
    group.finish();
}

fn bench_step(c: &mut Criterion) {
    let data = zoo_batch();
    let edges: usize = data.iter().map(|p| p.variants[0].num_edges()).sum();
    let classes = 5;
    let stats = feature_stats(&data).expect("stats");
    let ad = default_device().autodiff();
    ad.seed(0);
    let net = Net::init(Task::Classification, &ModelConfig::default(), classes, &ad)
        .expect("paper network");
    net.materialize_params();
    let o = OptimConfig::default();
    let mut optim = AdamConfig::new()
        .with_beta_1(o.beta1)
        .with_beta_2(o.beta2)
        .with_epsilon(o.epsilon)
        .init();
    let ce = CrossEntropyLossConfig::new().init(&ad);
    let items: Vec<_> = data
        .iter()
        .map(|p| (&p.variants[0], p.entry.class))
        .collect();

    let mut net = Some(net);
    let mut group = c.benchmark_group("train_step");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.throughput(Throughput::Elements(BATCH as u64));
    group.bench_function(format!("paper_8x{}_edges", edges / BATCH), |b| {
        b.iter(|| {
            let model = net.take().expect("model is put back after every step");
            let batch = make_batch(
                &items,
                Task::Classification,
                &stats,
                InputFeatures::Paper,
                &ad,
            )
            .expect("batch");
            let mut pooler = MeshTopology::new(batch.meshes);
            let logits = model
                .forward(batch.x, &batch.stencils, &mut pooler)
                .expect("forward");
            let loss = ce.forward(logits.clone(), batch.targets);
            let value: f32 = loss.clone().into_scalar();
            let pred: Vec<i64> = logits.argmax(1).into_data().iter::<i64>().collect();
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            net = Some(optim.step(o.lr, model, grads));
            (value, pred)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_ceiling, bench_step);
criterion_main!(benches);
