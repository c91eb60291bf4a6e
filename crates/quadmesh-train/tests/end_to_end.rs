//! Trains tiny configs end to end and checks the run folder, resume and predict.

mod common;

use std::path::{Path, PathBuf};

use burn::module::Module;
use quadmesh_train::{
    Device, EvalOptions, InputFeatures, Net, Readout, RunSummary, Task, TrainArgs, TrainConfig,
    TrainError, default_device, eval, eval_with, load_model, predict, predict_with,
};

/// Trains as `args` describe, as the command line does: resolved, then trained.
fn train(args: &TrainArgs, device: &Device) -> Result<RunSummary, TrainError> {
    quadmesh_train::train(&args.resolve()?, args.resume, device)
}

/// A tiny config on the tiny dataset: 2 levels of 8 channels, 2 variants, batch 4.
fn tiny_args(root: &Path, out: &Path, task: Task, epochs: usize) -> TrainArgs {
    tiny_args_with(root, out, task, epochs, |_| {})
}

/// [`tiny_args`] with `edit` applied to the config before it is written.
fn tiny_args_with(
    root: &Path,
    out: &Path,
    task: Task,
    epochs: usize,
    edit: impl FnOnce(&mut TrainConfig),
) -> TrainArgs {
    let dir = out.parent().expect("parent");
    let config = dir.join(format!(
        "{}.toml",
        out.file_name().and_then(|n| n.to_str()).expect("name")
    ));
    let mut c = common::tiny_config(root, &dir.join("cache"), epochs);
    c.task = task;
    c.run.out = out.to_owned();
    c.run.export_pooled = 2;
    edit(&mut c);
    std::fs::write(&config, c.to_toml()).expect("write config");
    TrainArgs {
        config: Some(config),
        ..TrainArgs::default()
    }
}

#[test]
fn classification_run_writes_the_run_folder_and_resumes_bit_identically() {
    let dir = common::temp_dir("e2e-cls");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let device = default_device();

    let full = dir.join("full");
    let summary = train(&tiny_args(&root, &full, Task::Classification, 3), &device).expect("train");
    assert_eq!(summary.history.len(), 3);
    assert_eq!(summary.classes, ["ball", "ring"]);
    assert_eq!(summary.confusion.total(), 4);
    for f in [
        "config.toml",
        "metrics.csv",
        "metrics.jsonl",
        "checkpoints/latest",
        "best/model.bpk",
        "best/model.json",
        "last/model.bpk",
        "last/model.json",
        "plots/loss.png",
        "plots/accuracy.png",
        "confusion.csv",
        "confusion.txt",
    ] {
        assert!(full.join(f).is_file(), "missing {f}");
    }
    TrainConfig::load(&full.join("config.toml")).expect("config parses");
    let metrics = common::read_metrics(&full);
    assert_eq!(metrics.len(), 3);
    assert!(
        metrics
            .iter()
            .all(|m| m.test_acc.is_some() && m.train_loss.is_finite())
    );
    let csv = std::fs::read_to_string(full.join("metrics.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 4);
    assert!(
        std::fs::read(full.join("plots/loss.png"))
            .expect("png")
            .starts_with(b"\x89PNG")
    );
    let confusion = std::fs::read_to_string(full.join("confusion.csv")).expect("confusion");
    assert!(confusion.starts_with("true\\predicted,ball,ring\n"));
    let pooled: Vec<PathBuf> = std::fs::read_dir(full.join("pooled"))
        .expect("pooled")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(pooled.len(), 4, "{pooled:?}");
    for p in &pooled {
        quadmesh_core::read_mesh(p).expect("pooled mesh is a valid quad mesh");
    }
    // A second run into the same folder is refused.
    assert!(matches!(
        train(&tiny_args(&root, &full, Task::Classification, 3), &device),
        Err(TrainError::RunExists { .. })
    ));

    // 1 epoch, then resume to 3: the same metrics and bit-identical weights.
    let split = dir.join("split");
    train(&tiny_args(&root, &split, Task::Classification, 1), &device).expect("first part");
    let resume = TrainArgs {
        out: Some(split.clone()),
        epochs: Some(3),
        resume: true,
        ..TrainArgs::default()
    };
    let resumed = train(&resume, &device).expect("resume");
    assert_eq!(resumed.history.len(), 3);
    assert_eq!(
        common::without_times(common::read_metrics(&split)),
        common::without_times(metrics)
    );
    let (a, _) = load_model(&split.join("last"), &device).expect("split weights");
    let (b, _) = load_model(&full.join("last"), &device).expect("full weights");
    let (a, b) = (a.parameter_values(), b.parameter_values());
    assert!(!a.is_empty());
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
        "resumed weights differ"
    );

    // Evaluate and predict with the trained model.
    let report = eval(&full, &root, &device).expect("eval");
    assert_eq!(report.confusion.total(), 4);
    // Test-time re-tessellation: still one prediction per test mesh, the same for a seed;
    // with 0 re-tessellations it is the plain evaluation.
    let tta =
        |tta, seed| eval_with(&full, &root, &EvalOptions { tta, seed }, &device).expect("eval tta");
    let (a, b) = (tta(3, 1), tta(3, 1));
    assert_eq!(a.confusion.total(), 4);
    assert_eq!(a, b);
    assert!(a.loss.is_finite() && a.loss > 0.0);
    assert_ne!(a.loss, report.loss, "the re-tessellations change the mean");
    assert_eq!(tta(0, 1), report);
    let mesh = root.join("ring/test/m0.obj");
    let (meta, preds) = predict(&full, std::slice::from_ref(&mesh), &device).expect("predict");
    assert_eq!(meta.classes, ["ball", "ring"]);
    let p = &preds[0];
    assert_eq!(p.probabilities.len(), 2);
    assert!((p.probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    assert!(p.class.is_some());
    // predict with test-time re-tessellation: 0 is plain predict; a mesh's probabilities
    // follow the seed, not its place in the list, and differ from the mesh alone.
    let predict_tta = |meshes: &[PathBuf], tta, seed| {
        predict_with(&full, meshes, &EvalOptions { tta, seed }, &device)
            .expect("predict tta")
            .1
    };
    let other = root.join("ball/test/m0.obj");
    assert_eq!(predict_tta(std::slice::from_ref(&mesh), 0, 5), preds);
    let alone = predict_tta(std::slice::from_ref(&mesh), 3, 5);
    let second = predict_tta(&[other, mesh.clone()], 3, 5);
    assert_eq!(alone[0], second[1]);
    assert!((alone[0].probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-4);
    assert_ne!(alone[0].probabilities, p.probabilities);
    assert_ne!(
        predict_tta(&[mesh], 3, 6)[0].probabilities,
        alone[0].probabilities
    );
}

#[test]
fn segmentation_run_trains_per_edge() {
    let dir = common::temp_dir("e2e-seg");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let out = dir.join("seg");
    let device = default_device();
    let summary = train(&tiny_args(&root, &out, Task::Segmentation, 2), &device).expect("train");
    assert_eq!(summary.classes, ["part0", "part1"]);
    assert!(summary.confusion.total() > 100, "edges are counted");
    assert!(out.join("best/model.bpk").is_file());
    let mesh = root.join("ball/test/m0.obj");
    let (_, preds) = predict(&out, std::slice::from_ref(&mesh), &device).expect("predict");
    let m = quadmesh_core::read_mesh(&mesh).expect("mesh");
    assert_eq!(preds[0].edge_labels.len(), m.num_edges());
    // Test-time re-tessellation would replace the labelled edges: refused.
    assert!(matches!(
        eval_with(&out, &root, &EvalOptions { tta: 2, seed: 0 }, &device),
        Err(TrainError::InvalidConfig { field: "tta", .. })
    ));
    assert!(matches!(
        predict_with(&out, &[mesh], &EvalOptions { tta: 2, seed: 0 }, &device),
        Err(TrainError::InvalidConfig { field: "tta", .. })
    ));
}

/// The raw (unaveraged) weights of a checkpoint folder.
fn checkpoint_weights(run: &Path, epoch: usize, file: &str) -> Vec<f32> {
    let config = TrainConfig::load(&run.join("config.toml")).expect("config");
    let device = default_device();
    let net = Net::init(config.task, &config.model, 2, &device).expect("net");
    let path = run.join(format!("checkpoints/epoch-{epoch:05}/{file}"));
    net.try_load_file(&path)
        .expect("checkpoint weights load")
        .parameter_values()
}

#[test]
fn weight_average_is_the_mean_of_the_last_epochs_and_resumes_bit_identically() {
    let dir = common::temp_dir("e2e-average");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let device = default_device();
    let regularised = |c: &mut TrainConfig| {
        c.optim.average_last = 2;
        c.optim.weight_decay = 0.1;
        c.model.net.dropout = 0.2;
        c.run.final_tta = 2;
    };
    let run = dir.join("avg");
    let args = tiny_args_with(&root, &run, Task::Classification, 4, regularised);
    let summary = train(&args, &device).expect("train");

    // The final test-time re-tessellation figure is `eval --tta 2` of the last model.
    let again = eval_with(
        &run.join("last"),
        &root,
        &EvalOptions { tta: 2, seed: 0 },
        &device,
    )
    .expect("eval tta");
    assert_eq!(summary.tta, Some((2, again.confusion.accuracy())));
    assert!(run.join("confusion-tta.txt").is_file());
    assert!(
        summary
            .final_line()
            .expect("line")
            .contains("with 2 test-time re-tessellations")
    );

    // The saved model is the mean of the raw weights after epochs 3 and 4; the mean after
    // epoch 3 alone is epoch 3's weights.
    let (w3, w4) = (
        checkpoint_weights(&run, 3, "model.bpk"),
        checkpoint_weights(&run, 4, "model.bpk"),
    );
    assert_eq!(checkpoint_weights(&run, 3, "average.bpk"), w3);
    assert_ne!(w3, w4, "the weights moved in epoch 4");
    let (last, _) = load_model(&run.join("last"), &device).expect("last");
    let last = last.parameter_values();
    assert_eq!(last.len(), w3.len());
    for (i, ((m, a), b)) in last.iter().zip(&w3).zip(&w4).enumerate() {
        let want = 0.5 * (a + b);
        assert!(
            (m - want).abs() <= 1e-6 * (1.0 + want.abs()),
            "parameter {i}: {m} is not the mean {want} of {a} and {b}"
        );
    }

    // Resuming from the checkpoint inside the window (epoch 3) gives the same model.
    let metrics = common::read_metrics(&run);
    std::fs::remove_dir_all(run.join("checkpoints/epoch-00004")).expect("drop epoch 4");
    std::fs::write(run.join("checkpoints/latest"), "epoch-00003").expect("latest");
    let resume = TrainArgs {
        out: Some(run.clone()),
        resume: true,
        ..TrainArgs::default()
    };
    train(&resume, &device).expect("resume");
    let (again, _) = load_model(&run.join("last"), &device).expect("last again");
    let again = again.parameter_values();
    assert!(
        again
            .iter()
            .zip(&last)
            .all(|(x, y)| x.to_bits() == y.to_bits()),
        "resumed average differs"
    );
    assert_eq!(
        common::without_times(common::read_metrics(&run)),
        common::without_times(metrics)
    );

    // Without averaging the last model is the raw weights of the last epoch.
    let raw = dir.join("raw");
    let args = tiny_args_with(&root, &raw, Task::Classification, 2, |c| {
        c.optim.weight_decay = 0.1;
        c.model.net.dropout = 0.2;
    });
    train(&args, &device).expect("train raw");
    let (last, _) = load_model(&raw.join("last"), &device).expect("raw last");
    assert_eq!(
        last.parameter_values(),
        checkpoint_weights(&raw, 2, "model.bpk")
    );
    assert!(!raw.join("checkpoints/epoch-00002/average.bpk").exists());
}

/// A classifier that reads every level (`model.readout = levels_max`) trains, and the saved
/// model rebuilds with that head: evaluating `last/` gives the run's final confusion matrix.
#[test]
fn multi_level_readout_trains_and_reloads() {
    let dir = common::temp_dir("e2e-readout");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let out = dir.join("run");
    let device = default_device();
    let args = tiny_args_with(&root, &out, Task::Classification, 2, |c| {
        c.model.net.readout = Readout::LevelsMax;
    });
    let summary = train(&args, &device).expect("train");
    let (net, meta) = load_model(&out.join("last"), &device).expect("load");
    assert_eq!(meta.model.net.readout, Readout::LevelsMax);
    let Net::Classifier(c) = &net else {
        panic!("a classifier")
    };
    assert_eq!(c.fc1.weight.dims()[0], 2 * (8 + 8 + 8));
    let report = eval(&out.join("last"), &root, &device).expect("eval");
    assert_eq!(report.confusion, summary.confusion);
}

/// With `model.features = radial` both networks read 9 channels per edge (`surface`: 3,
/// `surface_ball`: 9), and
/// the saved models rebuild with them: evaluating the classifier's `last/` gives the run's
/// final confusion matrix, and prediction reads the same channels.
#[test]
fn radial_features_train_and_reload() {
    let dir = common::temp_dir("e2e-radial");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let device = default_device();
    for (features, channels, task) in [
        (InputFeatures::Radial, 9, Task::Classification),
        (InputFeatures::Radial, 9, Task::Segmentation),
        (InputFeatures::Surface, 3, Task::Classification),
        (InputFeatures::SurfaceBall, 9, Task::Classification),
    ] {
        let out = dir.join(format!("{task:?}-{features:?}"));
        let args = tiny_args_with(&root, &out, task, 2, |c| {
            c.model.features = features;
        });
        let summary = train(&args, &device).expect("train");
        let (net, meta) = load_model(&out.join("last"), &device).expect("load");
        assert_eq!(meta.model.features, features);
        let width = match &net {
            Net::Classifier(c) => c.input_channels,
            Net::Segmenter(s) => s.input_channels,
        };
        assert_eq!(width, channels, "{task:?}");
        let report = eval(&out.join("last"), &root, &device).expect("eval");
        assert_eq!(report.confusion, summary.confusion, "{task:?}");
        let mesh = root.join("ring/test/m0.obj");
        let (_, predictions) = predict(&out.join("last"), &[mesh], &device).expect("predict");
        assert_eq!(predictions.len(), 1);
    }
}

/// `surface` rows are the `radial` rows' dihedral angle and radial channels (columns 0, 7
/// and 8), and `surface_ball` rows those followed by the ball channels, for the same variant
/// and statistics.
#[test]
fn surface_rows_are_radial_rows_without_the_quad_channels() {
    use quadmesh_train::model::make_batch;
    use quadmesh_train::prep::{NormStats, VariantPlan, make_variants};
    let mesh = quadmesh_core::testing::torus(8, 5).mesh();
    let path = Path::new("torus");
    let v = make_variants(&mesh, None, &VariantPlan::plain(path, None)).expect("variant");
    let items = [(&v[0], 0usize)];
    let device = default_device();
    let stats = NormStats::identity();
    let rows = |features| {
        let b = make_batch(&items, Task::Classification, &stats, features, &device).expect("batch");
        let dims = b.x.dims();
        let data: Vec<f32> = b.x.into_data().try_to_vec::<f32>().expect("f32");
        (dims, data)
    };
    let ([n, 9], radial) = rows(InputFeatures::Radial) else {
        panic!("9 radial channels")
    };
    let ([m, 3], surface) = rows(InputFeatures::Surface) else {
        panic!("3 surface channels")
    };
    assert_eq!((n, m), (mesh.num_edges(), mesh.num_edges()));
    for (r, s) in radial.chunks_exact(9).zip(surface.chunks_exact(3)) {
        assert_eq!([r[0], r[7], r[8]], [s[0], s[1], s[2]]);
    }
    // `surface_ball` rows: the `surface` row, then the variant mesh's ball channels.
    let ([k, 9], with_ball) = rows(InputFeatures::SurfaceBall) else {
        panic!("9 surface_ball channels")
    };
    assert_eq!(k, mesh.num_edges());
    let ball = quadmesh_features::ball(&v[0].mesh);
    let nb = quadmesh_features::NUM_BALL;
    for ((w, s), b) in with_ball
        .chunks_exact(9)
        .zip(surface.chunks_exact(3))
        .zip(ball.chunks_exact(nb))
    {
        assert_eq!(&w[..3], s);
        assert_eq!(&w[3..], b);
    }
    assert!(ball.iter().any(|&x| x != 0.0), "a torus bends");
}

/// `optim.label_smoothing` changes the training loss (never below the entropy of the smoothed
/// targets) but not what the test loss measures (the plain cross-entropy, which the saved
/// model's evaluation reproduces).
#[test]
fn label_smoothing_reaches_the_training_loss_only() {
    let dir = common::temp_dir("e2e-smoothing");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let device = default_device();
    let run = |name: &str, a: f64| {
        let out = dir.join(name);
        let args = tiny_args_with(&root, &out, Task::Classification, 2, |c| {
            c.optim.label_smoothing = a;
        });
        train(&args, &device).expect("train");
        (out.clone(), common::read_metrics(&out))
    };
    let (_, plain) = run("plain", 0.0);
    let (smooth_dir, smooth) = run("smooth", 0.5);
    assert_ne!(plain[0].train_loss, smooth[0].train_loss);
    // Two classes, a = 0.5: targets 0.75 / 0.25, whose entropy bounds the smoothed loss.
    let floor = -(0.75f64 * 0.75f64.ln() + 0.25 * 0.25f64.ln());
    assert!(
        smooth.iter().all(|m| m.train_loss >= floor - 1e-6),
        "{smooth:?}"
    );
    let report = eval(&smooth_dir.join("last"), &root, &device).expect("eval");
    let last = smooth.last().expect("metrics");
    let test_loss = last.test_loss.expect("evaluated");
    assert!(
        (report.loss - test_loss).abs() < 1e-5,
        "{} vs {test_loss}",
        report.loss
    );
}
