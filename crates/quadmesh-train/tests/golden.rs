//! The golden run: tiny deterministic trainings (the tiny data set of `common`, a fixed seed,
//! a few epochs) whose printed figures are pinned to the digits the training loop prints:
//! every epoch's learning rate, training loss and accuracy, test loss and accuracy, and the
//! saved model's `eval`, `eval --tta 2` and `predict` (`--tta 0` and `2`) figures.
//!
//! Any change that alters what training, evaluation or prediction computes fails here until
//! its author updates the pin below (the test prints the new lines) and re-measures the
//! figures that depend on it: README's quick-preset figure and the run summaries under
//! `docs/results/` (checked by `tests/figures.rs`).

mod common;

use std::fmt::Write as _;
use std::path::Path;

use quadmesh_train::{
    EvalOptions, Task, TrainConfig, default_device, eval_with, predict_with, train,
};

/// The pinned lines of the classification run.
const GOLDEN_CLASSIFICATION: &str = "\
epoch 1 lr 1.00e-2 train_loss 0.7230 train_acc 50.00% test_loss 0.6981 test_acc 50.00%
epoch 2 lr 1.00e-2 train_loss 0.6880 train_acc 50.00% test_loss 0.6878 test_acc 50.00%
epoch 3 lr 6.67e-3 train_loss 0.6773 train_acc 50.00% test_loss 0.6693 test_acc 50.00%
eval tta 0: loss 0.6693 accuracy 50.00%
predict tta 0 ring/test/m0.obj: ball=0.4317 ring=0.5683
predict tta 0 ball/test/m1.obj: ball=0.4516 ring=0.5484
eval tta 2: loss 0.6694 accuracy 50.00%
predict tta 2 ring/test/m0.obj: ball=0.4380 ring=0.5620
predict tta 2 ball/test/m1.obj: ball=0.4630 ring=0.5370";

/// The pinned lines of the segmentation run.
const GOLDEN_SEGMENTATION: &str = "\
epoch 1 lr 1.00e-2 train_loss 0.9723 train_acc 47.16% test_loss 0.8968 test_acc 52.17%
epoch 2 lr 1.00e-2 train_loss 0.8303 train_acc 52.27% test_loss 0.8347 test_acc 47.83%
eval tta 0: loss 0.8347 accuracy 47.83%
predict tta 0 ring/test/m0.obj: 56 edges, 4 labelled 1
predict tta 0 ball/test/m1.obj: 108 edges, 35 labelled 1";

/// The tiny network and schedule: 2 levels of 8 channels initialised `N(0, 0.2)` (so that
/// its outputs, and the pinned losses, move from the first epoch on), 2 variants, batch 4,
/// the learning rate held for 2 epochs then decayed.
fn golden_config(dir: &Path, root: &Path, task: Task, epochs: usize) -> TrainConfig {
    let mut c = common::tiny_config(root, &dir.join("cache"), epochs);
    c.seed = 11;
    c.task = task;
    c.model.net.init_std = 0.2;
    c.optim.niter = 2;
    c.optim.niter_decay = 2;
    c.run.out = dir.join(format!("{task:?}"));
    c.run.export_pooled = 0;
    c
}

/// Trains `config` and prints what the pin holds.
fn golden_lines(config: &TrainConfig, root: &Path) -> String {
    let device = default_device();
    let summary = run(config, &device);
    let mut s = String::new();
    for m in &summary.history {
        writeln!(
            s,
            "epoch {} lr {:.2e} train_loss {:.4} train_acc {:.2}% test_loss {:.4} test_acc {:.2}%",
            m.epoch,
            m.lr,
            m.train_loss,
            100.0 * m.train_acc,
            m.test_loss.expect("evaluated every epoch"),
            100.0 * m.test_acc.expect("evaluated every epoch"),
        )
        .ok();
    }
    let last = config.run.out.join("last");
    let tta = if config.task == Task::Classification {
        &[0, 2][..]
    } else {
        &[0][..]
    };
    for &k in tta {
        let options = EvalOptions { tta: k, seed: 5 };
        let report = eval_with(&last, root, &options, &device).expect("eval");
        writeln!(
            s,
            "eval tta {k}: loss {:.4} accuracy {:.2}%",
            report.loss,
            100.0 * report.confusion.accuracy()
        )
        .ok();
        let meshes = [root.join("ring/test/m0.obj"), root.join("ball/test/m1.obj")];
        let (meta, predictions) = predict_with(&last, &meshes, &options, &device).expect("predict");
        for p in &predictions {
            let name = p
                .path
                .strip_prefix(root)
                .expect("under the data root")
                .display();
            write!(s, "predict tta {k} {name}:").ok();
            for (class, prob) in meta.classes.iter().zip(&p.probabilities) {
                write!(s, " {class}={prob:.4}").ok();
            }
            if !p.edge_labels.is_empty() {
                let ones = p.edge_labels.iter().filter(|&&l| l == 1).count();
                write!(s, " {} edges, {ones} labelled 1", p.edge_labels.len()).ok();
            }
            writeln!(s).ok();
        }
    }
    s
}

fn run(config: &TrainConfig, device: &quadmesh_train::Device) -> quadmesh_train::RunSummary {
    train(config, false, device).expect("train")
}

fn check(actual: &str, pinned: &str, what: &str) {
    assert_eq!(
        actual.trim_end(),
        pinned.trim_end(),
        "{what}: what training computes changed. If that is intended, pin these lines and \
         re-measure the figures under docs/results/ and README:\n{actual}"
    );
}

#[test]
fn golden_classification_run() {
    let dir = common::temp_dir("golden-cls");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let config = golden_config(&dir, &root, Task::Classification, 3);
    check(
        &golden_lines(&config, &root),
        GOLDEN_CLASSIFICATION,
        "classification",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn golden_segmentation_run() {
    let dir = common::temp_dir("golden-seg");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let config = golden_config(&dir, &root, Task::Segmentation, 2);
    check(
        &golden_lines(&config, &root),
        GOLDEN_SEGMENTATION,
        "segmentation",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
