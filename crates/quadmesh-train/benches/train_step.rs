//! One training step of the paper's classifier, exactly as [`quadmesh_train::train()`] runs it.
//!
//! Network: `MeshClassifierConfig`'s defaults through [`quadmesh_train::Net::init`] with the paper's
//! [`ModelConfig`] (channels 64-128-256-256, pool targets 1100-900-600-400, FC 100, group
//! norms of 16, `N(0, 0.02)`), on the autodiff flex device, with Adam at the paper's
//! settings. Batch: the 8 largest training meshes of the committed `data/zoo` (1,880-1,950
//! edges, 1,917 on average; the zoo has no 2,000-edge meshes), unaugmented variants, features
//! normalised with the batch's own statistics.
//!
//! One iteration = one step of the training loop (its [`Learner`] step): batch building
//! (`make_batch`: normalised features, stencils and mesh clones onto the device), a fresh
//! `MeshTopology`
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
use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use quadmesh_train::config::{ModelConfig, OptimConfig};
use quadmesh_train::dataset::Dataset;
use quadmesh_train::prep::{Prepared, VariantPlan, feature_stats, make_variants};
use quadmesh_train::step::{Learner, TrainBatch, TrainStep};
use quadmesh_train::{Model, ModelMeta, Task, default_device};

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
                variants: make_variants(&mesh, None, &VariantPlan::plain(&entry.path, None))
                    .expect("zoo mesh prepares"),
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
    let ad = default_device().autodiff();
    ad.seed(0);
    let config = ModelConfig::default();
    let meta = ModelMeta {
        task: Task::Classification,
        classes: (0..classes).map(|k| format!("class{k}")).collect(),
        model: config,
        stats: feature_stats(&data).expect("stats"),
        epoch: 0,
        test_acc: None,
        train_edges: None,
    };
    let model = Model::init(meta, &ad).expect("paper network");
    model.net.materialize_params();
    let mut slot = Some(model);
    let o = OptimConfig::default();
    let mut optim = o.optimizer();
    let ce = CrossEntropyLossConfig::new().init(&ad);
    let items: Vec<_> = data
        .iter()
        .map(|p| (&p.variants[0], p.entry.class))
        .collect();

    let mut group = c.benchmark_group("train_step");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.throughput(Throughput::Elements(BATCH as u64));
    group.bench_function(format!("paper_8x{}_edges", edges / BATCH), |b| {
        b.iter(|| {
            let model = slot.take().expect("model is put back after every step");
            let learner = Learner {
                model: &model,
                loss: &ce,
                device: &ad,
            };
            let out = learner
                .step(TrainBatch {
                    items: items.clone(),
                    epoch: 1,
                    dropout_seed: 0,
                })
                .expect("step");
            let Model { net, meta } = model;
            let net = optim.step(o.lr, net, out.grads);
            slot = Some(Model { net, meta });
            (out.loss, out.right)
        })
    });
    group.finish();
}

/// What a canonical model adds to one prediction, next to what every prediction costs:
/// `inference/canonicalise_*` re-tessellates the largest zoo training mesh to 1,800 edges
/// (`model.canonical_edges` of the psb-quad config: a 1->4 split, then quadmesh-ops'
/// simplifier; `canonicalise_smooth_*` with a Catmull-Clark step as the split,
/// `model.canonical_smooth`; `canonicalise_smooth_quadric_*` with the quadric error in the
/// simplifier's priority too, `model.canonical_quadric = 3`, all with the refinement depth
/// `model.canonical_refine` had before it was a key (2); `canonicalise_committed_*` the step of
/// `configs/psb-quad.toml` as it is; `canonicalise_coarse*` that step with a coarse start
/// (`model.canonical_coarse`); `canonicalise_fine_*` that step for the mesh split 1->4
/// three times, with and without `model.canonical_presimplify`),
/// `inference/features_forward_*` computes that mesh's features and runs
/// `configs/psb-quad.toml`'s network (untrained weights, the same arithmetic) on it alone, on
/// the plain device, as `quadmesh predict` does for one mesh.
fn bench_inference(c: &mut Criterion) {
    let data = zoo_batch();
    let mesh = &data[0].variants[0].mesh;
    let path = data[0].entry.path.clone();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/psb-quad.toml");
    let config = quadmesh_train::TrainConfig::load(&root).expect("configs/psb-quad.toml");
    let device = default_device();
    let meta = ModelMeta {
        task: Task::Classification,
        classes: (0..19).map(|k| format!("class{k}")).collect(),
        model: config.model.clone(),
        stats: feature_stats(&data).expect("stats"),
        epoch: 0,
        test_acc: None,
        train_edges: None,
    };
    let model = Model::init(meta, &device).expect("psb-quad network");
    let evaluator = quadmesh_train::step::Evaluator {
        model: &model,
        device: &device,
    };
    let target = 1800;
    let mut group = c.benchmark_group("inference");
    group.sample_size(20);
    for (smooth, limit, quadric) in [
        (false, false, 0.0),
        (true, false, 0.0),
        (true, true, 0.0),
        (true, false, 3.0),
    ] {
        let how = quadmesh_train::augment::Canonical {
            edges: target,
            smooth,
            limit,
            quadric,
            presimplify: quadmesh_train::DEFAULT_CANONICAL_PRESIMPLIFY,
            refine: quadmesh_train::DEFAULT_CANONICAL_REFINE,
            coarse: 0.0,
        };
        let name = match (smooth, limit, quadric > 0.0) {
            (true, false, true) => "canonicalise_smooth_quadric",
            (true, true, _) => "canonicalise_smooth_limit",
            (true, false, false) => "canonicalise_smooth",
            _ => "canonicalise",
        };
        group.bench_function(format!("{name}_{}_to_{target}", mesh.num_edges()), |b| {
            b.iter(|| quadmesh_train::augment::canonicalise(mesh, how, &path).expect("canonical"))
        });
    }
    // The committed config's step (`configs/psb-quad.toml`'s `[model]`: the quadric priority and
    // its `canonical_refine`, which splits once more while the mesh has fewer than that many
    // times 1,800 edges).
    let committed = config
        .model
        .canonical()
        .expect("configs/psb-quad.toml has a canonical step");
    group.bench_function(
        format!(
            "canonicalise_committed_refine{}_{}_to_{target}",
            committed.refine,
            mesh.num_edges()
        ),
        |b| {
            b.iter(|| {
                quadmesh_train::augment::canonicalise(mesh, committed, &path).expect("canonical")
            })
        },
    );
    // The coarse start (`model.canonical_coarse`, the rest the committed step): 0.25 with
    // `canonical_refine = 4` (the input simplified to 450 edges, a Catmull-Clark step and a
    // split to 7,200, then simplified to 1,800) and 0.5 with `canonical_refine = 2` (to 900
    // edges, a Catmull-Clark step to 3,600, then 1,800).
    for (share, refine) in [(0.25, 4.0), (0.5, 2.0)] {
        let coarse = quadmesh_train::augment::Canonical {
            coarse: share,
            refine,
            ..committed
        };
        group.bench_function(
            format!(
                "canonicalise_coarse{share}_refine{refine}_{}_to_{target}",
                mesh.num_edges()
            ),
            |b| {
                b.iter(|| {
                    quadmesh_train::augment::canonicalise(mesh, coarse, &path).expect("coarse")
                })
            },
        );
    }
    // A fine input (the same mesh split 1->4 three times, like a scan or a CAD export of
    // ~100,000 edges) with and without `model.canonical_presimplify`, the committed step.
    let mut fine = mesh.clone();
    for _ in 0..3 {
        fine = quadmesh_ops::quadrangulate::split_to_quads(&fine).expect("split");
    }
    group.sample_size(10);
    for presimplify in [quadmesh_train::DEFAULT_CANONICAL_PRESIMPLIFY, 0] {
        let how = quadmesh_train::augment::Canonical {
            presimplify,
            ..committed
        };
        let name = if presimplify > 0 {
            "canonicalise_fine_presimplify"
        } else {
            "canonicalise_fine"
        };
        group.bench_function(format!("{name}_{}_to_{target}", fine.num_edges()), |b| {
            b.iter(|| quadmesh_train::augment::canonicalise(&fine, how, &path).expect("fine"))
        });
    }
    group.sample_size(20);
    group.bench_function(
        format!("features_forward_psb-quad_{}", mesh.num_edges()),
        |b| {
            b.iter(|| {
                use quadmesh_train::step::ValidStep as _;
                let v =
                    make_variants(mesh, None, &VariantPlan::plain(&path, None)).expect("variant");
                evaluator
                    .step(&[(&v[0], 0usize)][..])
                    .expect("forward")
                    .probabilities()
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench_ceiling, bench_step, bench_inference);
criterion_main!(benches);
