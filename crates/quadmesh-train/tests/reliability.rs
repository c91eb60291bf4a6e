//! Reliability of evaluation (docs/RELIABILITY.md, "Second round"): `eval` scores classes by
//! name, and `eval` / `predict` bound `--tta`.

mod common;

use std::path::{Path, PathBuf};

use quadmesh_core::testing::cube_sphere;
use quadmesh_train::{
    Device, EvalOptions, MAX_TTA, TrainConfig, TrainError, default_device, eval, eval_with,
    predict_with, train,
};

/// The tiny config of `end_to_end.rs` on the tiny data set, into `out`.
fn tiny(root: &Path, out: &Path, epochs: usize) -> TrainConfig {
    let mut c = common::tiny_config(root, &out.with_extension("cache"), epochs);
    c.run.out = out.to_owned();
    c.run.export_pooled = 0;
    c
}

/// A trained tiny model (2 epochs) in `dir/model`, on the tiny data set in `dir/data`.
fn trained(dir: &Path, device: &Device) -> (PathBuf, PathBuf) {
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let out = dir.join("model");
    train(&tiny(&root, &out, 2), false, device).expect("train");
    (root, out)
}

fn one_line(e: &TrainError) -> String {
    let text = e.to_string();
    assert_eq!(text.lines().count(), 1, "one line: {text}");
    text
}

/// A data folder holding a subset of the model's classes scores each mesh against its own
/// class (by folder name, not position); a class the model does not know is a one-line
/// error naming it, with and without test-time re-tessellation (it panicked in the gather
/// before, and with `--tta 1` in the mean's indexing).
#[test]
fn eval_matches_classes_by_name() {
    let dir = common::temp_dir("rel-eval-names");
    let device = default_device();
    let (root, model) = trained(&dir, &device);
    let full = eval(&model, &root, &device).expect("eval");

    let only_ring = dir.join("only-ring");
    common::copy_tree(&root.join("ring"), &only_ring.join("ring"));
    let sub = eval(&model, &only_ring, &device).expect("eval of a subset");
    assert_eq!(sub.confusion.classes, ["ball", "ring"]);
    assert_eq!(sub.confusion.counts[0], [0, 0], "no ball was given");
    assert_eq!(
        sub.confusion.counts[1], full.confusion.counts[1],
        "each ring is scored as it is in the full folder"
    );
    let tta = EvalOptions { tta: 1, seed: 3 };
    let sub = eval_with(&model, &only_ring, &tta, &device).expect("eval --tta 1 of a subset");
    assert_eq!(sub.confusion.counts[0], [0, 0]);
    assert_eq!(sub.confusion.counts[1].iter().sum::<u64>(), 2);

    let renamed = dir.join("renamed");
    common::copy_tree(&root.join("ring"), &renamed.join("donut"));
    common::copy_tree(&root.join("ball"), &renamed.join("ball"));
    for options in [EvalOptions::default(), EvalOptions { tta: 1, seed: 3 }] {
        let err = eval_with(&model, &renamed, &options, &device).expect_err("unknown class");
        let text = one_line(&err);
        assert!(
            matches!(&err, TrainError::UnknownClass { class, .. } if class == "donut"),
            "{text}"
        );
        assert!(
            text.contains(&renamed.join("donut").display().to_string())
                && text.contains("ball, ring"),
            "{text}"
        );
    }
    let extra = dir.join("extra");
    common::copy_tree(&root, &extra);
    for split in ["train", "test"] {
        common::put(
            &extra.join("cube").join(split).join("c.obj"),
            &cube_sphere(2, true).mesh(),
        );
    }
    for options in [EvalOptions::default(), EvalOptions { tta: 1, seed: 3 }] {
        let err = eval_with(&model, &extra, &options, &device).expect_err("a third class");
        assert!(
            matches!(&err, TrainError::UnknownClass { class, .. } if class == "cube"),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--tta` above [`MAX_TTA`] is a one-line error naming the bound, before any work, for
/// `eval` and `predict` alike (100000 ran on past 60 s and 540 MB before).
#[test]
fn tta_is_bounded() {
    let dir = common::temp_dir("rel-tta-bound");
    let device = default_device();
    let (root, model) = trained(&dir, &device);
    let options = EvalOptions {
        tta: MAX_TTA + 1,
        seed: 0,
    };
    let err = eval_with(&model, &root, &options, &device).expect_err("eval over the bound");
    assert!(matches!(err, TrainError::TooManyTta { .. }), "{err}");
    assert!(one_line(&err).contains(&MAX_TTA.to_string()));
    let mesh = root.join("ring").join("test");
    let first = std::fs::read_dir(&mesh)
        .expect("test folder")
        .next()
        .expect("a test mesh")
        .expect("entry")
        .path();
    let err =
        predict_with(&model, &[first], &options, &device).expect_err("predict over the bound");
    assert!(matches!(err, TrainError::TooManyTta { .. }), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A FIFO named like a mesh in a data folder is refused in one line naming it, before any
/// read (eval read its bytes for the cache key and blocked forever). A regression fails after
/// two minutes instead of hanging.
#[test]
fn eval_refuses_a_fifo_named_like_a_mesh() {
    let dir = common::temp_dir("rel-eval-fifo");
    let device = default_device();
    let (root, model) = trained(&dir, &device);
    let fifo = root.join("ring").join("test").join("x.obj");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo made {}", fifo.display());
    let (send, recv) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let result = eval(&model, &root, &default_device()).map(|_| ());
        let _ = send.send(result.map_err(|e| e.to_string()));
    });
    let result = recv
        .recv_timeout(std::time::Duration::from_secs(120))
        .expect("eval ends instead of blocking on the FIFO");
    let err = result.expect_err("a FIFO is not a mesh");
    assert!(
        err.contains("not a regular file") && err.contains("x.obj") && err.lines().count() == 1,
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
