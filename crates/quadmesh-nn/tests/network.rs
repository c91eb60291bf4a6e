//! Classifier and segmenter: batching invariance, shapes, config errors, overfitting.

mod common;

use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use common::{PairMerge, Rng, random_stencil, tensor2, test_device, values};
use quadmesh_nn::{
    MeshClassifier, MeshClassifierConfig, MeshNetConfig, MeshSegmenterConfig, NnError, Readout,
    StencilBatch,
};

fn small_classifier(classes: usize) -> MeshClassifierConfig {
    MeshClassifierConfig::new(classes)
        .with_channels(vec![16, 16])
        .with_pool_targets(vec![20, 12])
        .with_fc_hidden(16)
        .with_norm_groups(4)
}

struct Meshes {
    sizes: Vec<usize>,
    stencils: Vec<Vec<i32>>,
    features: Vec<Vec<f64>>,
}

fn meshes(rng: &mut Rng, sizes: &[usize]) -> Meshes {
    Meshes {
        sizes: sizes.to_vec(),
        stencils: sizes.iter().map(|&e| random_stencil(rng, e)).collect(),
        features: sizes.iter().map(|&e| rng.normals(e * 7)).collect(),
    }
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * (1.0 + y.abs()),
            "entry {i}: {x} vs {y}"
        );
    }
}

/// For every readout: a mesh's logits in a batch are its logits alone (the per-mesh means
/// and maxima of every level keep to their mesh), and the head reads the documented width.
#[test]
fn classifier_batch_equals_each_mesh_alone() {
    for (readout, width) in [
        (Readout::Last, 16),
        (Readout::Levels, 16 + 16 + 16),
        (Readout::LevelsMax, 2 * (16 + 16 + 16)),
    ] {
        let model = small_classifier(3)
            .with_readout(readout)
            .init(&test_device())
            .expect("config");
        assert_eq!(model.fc1.weight.dims(), [width, 16], "{readout:?}");
        batch_equals_each_mesh_alone(&model);
    }
}

fn batch_equals_each_mesh_alone(model: &MeshClassifier) {
    let device = test_device();
    let mut rng = Rng::new(30);
    let m = meshes(&mut rng, &[40, 26, 33]);
    let batch = StencilBatch::from_vecs(&m.stencils, &device).expect("valid");
    let total: usize = m.sizes.iter().sum();
    let mut provider = PairMerge::new(m.stencils.clone(), false);
    let logits = model
        .forward(
            tensor2(m.features.concat(), total, 7, &device),
            &batch,
            &mut provider,
        )
        .expect("forward");
    assert_eq!(logits.dims(), [3, 3]);
    let logits = values(logits);
    for i in 0..3 {
        let alone = StencilBatch::new(&[&m.stencils[i]], &device).expect("valid");
        let mut provider = PairMerge::new(vec![m.stencils[i].clone()], false);
        let x = tensor2(m.features[i].clone(), m.sizes[i], 7, &device);
        let y = values(model.forward(x, &alone, &mut provider).expect("forward"));
        assert_close(&logits[i * 3..i * 3 + 3], &y, 1e-4);
    }
}

#[test]
fn segmenter_shapes_and_batch_invariance() {
    let device = test_device();
    let mut rng = Rng::new(31);
    let m = meshes(&mut rng, &[30, 21]);
    let model = MeshSegmenterConfig::new(4)
        .with_channels(vec![8, 16, 16])
        .with_pool_targets(vec![18, 10])
        .with_norm_groups(4)
        .init(&device)
        .expect("config");
    let batch = StencilBatch::from_vecs(&m.stencils, &device).expect("valid");
    let mut provider = PairMerge::new(m.stencils.clone(), false);
    let y = model
        .forward(
            tensor2(m.features.concat(), 51, 7, &device),
            &batch,
            &mut provider,
        )
        .expect("forward");
    assert_eq!(y.dims(), [51, 4]);
    let y = values(y);
    let alone = StencilBatch::new(&[&m.stencils[1]], &device).expect("valid");
    let mut provider = PairMerge::new(vec![m.stencils[1].clone()], false);
    let y1 = model
        .forward(
            tensor2(m.features[1].clone(), 21, 7, &device),
            &alone,
            &mut provider,
        )
        .expect("forward");
    assert_close(&y[30 * 4..], &values(y1), 1e-4);
}

#[test]
fn configs_and_inputs_are_validated() {
    let device = test_device();
    assert!(matches!(
        MeshClassifierConfig::new(2)
            .with_pool_targets(vec![10])
            .init(&device),
        Err(NnError::Config(_))
    ));
    assert!(matches!(
        small_classifier(2).with_norm_groups(5).init(&device),
        Err(NnError::Groups {
            channels: 16,
            groups: 5
        })
    ));
    assert!(matches!(
        MeshSegmenterConfig::new(2)
            .with_pool_targets(vec![])
            .init(&device),
        Err(NnError::Config(_))
    ));
    let model = small_classifier(2).init(&device).expect("config");
    let mut rng = Rng::new(32);
    let s = random_stencil(&mut rng, 10);
    let batch = StencilBatch::new(&[&s], &device).expect("valid");
    let mut provider = PairMerge::new(vec![s.clone()], false);
    let wrong_rows = Tensor::<2>::zeros([9, 7], &device);
    assert!(matches!(
        model.forward(wrong_rows, &batch, &mut provider),
        Err(NnError::RowCount {
            expected: 10,
            found: 9,
            ..
        })
    ));
    let wrong_channels = Tensor::<2>::zeros([10, 5], &device);
    assert!(matches!(
        model.forward(wrong_channels, &batch, &mut provider),
        Err(NnError::ChannelCount {
            expected: 7,
            found: 5,
            ..
        })
    ));
}

/// Dropout leaves `forward` (evaluation) alone; `forward_train` drops with masks fixed by
/// its seed: the same seed gives the same logits, another seed others, and with dropout 0 it
/// is `forward`. An out-of-range probability is refused.
#[test]
fn dropout_acts_only_while_training_and_follows_its_seed() {
    let device = test_device();
    let mut rng = Rng::new(33);
    let m = meshes(&mut rng, &[40, 26]);
    let batch = StencilBatch::from_vecs(&m.stencils, &device).expect("valid");
    let x = || tensor2(m.features.concat(), 66, 7, &device);
    let provider = || PairMerge::new(m.stencils.clone(), false);
    let plain = small_classifier(3).init(&device).expect("config");
    let mut dropped = plain.clone();
    dropped.dropout = 0.5;
    let eval = |net: &quadmesh_nn::MeshClassifier| {
        values(net.forward(x(), &batch, &mut provider()).expect("forward"))
    };
    let step = |net: &quadmesh_nn::MeshClassifier, seed| {
        values(
            net.forward_train(x(), &batch, &mut provider(), seed)
                .expect("forward"),
        )
    };
    assert_eq!(eval(&plain), eval(&dropped));
    assert_eq!(step(&plain, 1), eval(&plain));
    assert_ne!(step(&dropped, 1), eval(&dropped));
    assert_eq!(step(&dropped, 1), step(&dropped, 1));
    assert_ne!(step(&dropped, 1), step(&dropped, 2));

    for p in [1.0, -0.5] {
        assert!(matches!(
            small_classifier(3).with_dropout(p).init(&device),
            Err(NnError::Config(_))
        ));
    }
}

/// Eight synthetic meshes of two classes that differ in the mean of feature 0 (by 0.6
/// against unit noise); a small classifier must fit them exactly, with mean cross-entropy
/// below 0.05, within a bounded number of Adam steps.
#[test]
fn tiny_classifier_overfits_eight_samples() {
    let device = test_device().autodiff();
    device.seed(7);
    let mut rng = Rng::new(33);
    let sizes = [30, 34, 28, 36, 32, 30, 35, 29];
    let mut m = meshes(&mut rng, &sizes);
    let labels: Vec<i64> = (0..8).map(|i| (i % 2) as i64).collect();
    for (f, &y) in m.features.iter_mut().zip(&labels) {
        for row in f.chunks_mut(7) {
            row[0] += if y == 1 { 0.3 } else { -0.3 };
        }
    }
    let total: usize = sizes.iter().sum();
    let x_all = m.features.concat();
    let batch = StencilBatch::from_vecs(&m.stencils, &device).expect("valid");
    let targets = Tensor::<1, Int>::from_data(TensorData::new(labels.clone(), [8]), &device);
    let mut model = small_classifier(2).init(&device).expect("config");
    let mut optim = AdamConfig::new().init();
    let mut solved_at = None;
    for step in 0..150 {
        let mut provider = PairMerge::new(m.stencils.clone(), true);
        let x = tensor2(x_all.clone(), total, 7, &device);
        let logits = model.forward(x, &batch, &mut provider).expect("forward");
        let predicted: Vec<i64> = logits.clone().argmax(1).into_data().iter::<i64>().collect();
        let loss = CrossEntropyLossConfig::new()
            .init(&device)
            .forward(logits, targets.clone());
        let loss_value = values(loss.clone())[0];
        // Solved: every sample right, and confidently so (mean cross-entropy < 0.05).
        if predicted == labels && loss_value < 0.05 {
            solved_at = Some(step);
            break;
        }
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-2, model, grads);
    }
    eprintln!("solved at step {solved_at:?}");
    assert!(
        solved_at.is_some(),
        "did not reach 100% train accuracy in 150 steps"
    );
}

/// One shape config builds both networks: its defaults are the paper's classifier, and the
/// segmenter takes the first `levels - 1` pool targets.
#[test]
fn one_shape_config_builds_both_networks() {
    let paper = MeshClassifierConfig::new(5);
    let from_net = MeshNetConfig::default().classifier(7, 5);
    assert_eq!(from_net.channels, paper.channels);
    assert_eq!(from_net.pool_targets, paper.pool_targets);
    assert_eq!(from_net.fc_hidden, paper.fc_hidden);
    assert_eq!(from_net.norm_groups, paper.norm_groups);
    assert_eq!(from_net.dropout, paper.dropout);
    assert_eq!(from_net.readout, paper.readout);
    assert_eq!(from_net.input_channels, 7);
    let net = MeshNetConfig {
        channels: vec![8, 16, 16],
        pool_targets: vec![40, 30, 20],
        norm_groups: 4,
        init_std: 0.1,
        readout: Readout::Levels,
        ..MeshNetConfig::default()
    };
    let seg = net.segmenter(9, 3);
    assert_eq!(seg.pool_targets, [40, 30]);
    assert_eq!((seg.input_channels, seg.num_classes), (9, 3));
    let cls = net.classifier(9, 4);
    assert_eq!(cls.readout, Readout::Levels);
    assert!(matches!(
        cls.initializer,
        burn::nn::Initializer::Normal { std, .. } if std == 0.1
    ));
    let device = test_device();
    assert!(seg.init(&device).is_ok());
    assert!(cls.init(&device).is_ok());
}
