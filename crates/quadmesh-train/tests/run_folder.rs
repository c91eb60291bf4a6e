//! Reliability of the run folder (docs/RELIABILITY.md, "Second round", item 2 and the
//! resume cases): one training at a time writes a folder, a run killed before its first
//! checkpoint resumes afresh, and resuming falls back past a bad `latest` or a corrupt
//! newest checkpoint.

mod common;

use std::path::Path;

use quadmesh_train::{
    EpochMetrics, RunDir, TrainConfig, TrainError, default_device, load_model, train,
};

/// The tiny config on the tiny data set, into `out`: `epochs` epochs, a checkpoint every
/// epoch, two kept.
fn tiny(root: &Path, out: &Path, epochs: usize) -> TrainConfig {
    let mut c = common::tiny_config(root, &out.with_extension("cache"), epochs);
    c.run.out = out.to_owned();
    c.run.export_pooled = 0;
    c.run.checkpoint_every = 1;
    c.run.keep_checkpoints = 2;
    c
}

/// `metrics.jsonl` without its wall-time columns.
fn metrics(out: &Path) -> Vec<EpochMetrics> {
    common::without_times(common::read_metrics(out))
}

/// The final weights of run `out`, bit for bit.
fn weights(out: &Path) -> Vec<u32> {
    let (net, _) = load_model(&out.join("last"), &default_device()).expect("last/ loads");
    net.parameter_values().iter().map(|x| x.to_bits()).collect()
}

/// While one training holds a run folder, neither a new training nor `--resume` may write
/// it: both are refused with a one-line error naming the folder (before, the "already holds
/// a run" check and the first write were separate steps and two trainings both ran). Once
/// the holder is gone its `.lock` file blocks nothing.
#[test]
fn a_run_folder_is_written_by_one_training_at_a_time() {
    let dir = common::temp_dir("run-lock");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let out = dir.join("run");
    let config = tiny(&root, &out, 2);
    let device = default_device();

    let holder = RunDir::create(&config).expect("the first training takes the folder");
    assert!(holder.is_locked());
    for resume in [false, true] {
        let e = train(&config, resume, &device).expect_err("the folder is held");
        assert!(matches!(e, TrainError::RunLocked { .. }), "{resume}: {e}");
        let text = e.to_string();
        assert_eq!(text.lines().count(), 1, "{text}");
        assert!(text.contains(&*out.to_string_lossy()), "{text}");
    }
    let e = RunDir::create(&config).expect_err("held");
    assert!(matches!(e, TrainError::RunLocked { .. }), "{e}");
    drop(holder);

    // The holder ended before its first checkpoint: its lock file is still there and
    // blocks nothing; `--resume` starts the run afresh.
    assert!(out.join(".lock").is_file());
    let resumed = train(&config, true, &device).expect("resume after the holder ended");
    assert_eq!(resumed.history.len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Several trainings started at once into one folder: exactly one runs, every other is
/// refused, and the folder holds that one run's files only.
#[test]
fn trainings_started_at_once_into_one_folder_leave_one_run() {
    let dir = common::temp_dir("run-race");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let out = dir.join("run");
    let config = tiny(&root, &out, 1);
    let results: Vec<Result<_, TrainError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| train(&config, false, &default_device())))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("no panic"))
            .collect()
    });
    let ok = results.iter().filter(|r| r.is_ok()).count();
    assert_eq!(ok, 1, "{results:?}");
    for e in results.iter().filter_map(|r| r.as_ref().err()) {
        assert!(
            matches!(
                e,
                TrainError::RunLocked { .. } | TrainError::RunExists { .. }
            ),
            "{e}"
        );
    }
    assert_eq!(metrics(&out).len(), 1);
    assert!(out.join("last/model.bpk").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 3-epoch reference run, and a copy of its folder in which to break things.
fn reference_and_copy(name: &str) -> (std::path::PathBuf, TrainConfig, TrainConfig) {
    let dir = common::temp_dir(name);
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let reference = tiny(&root, &dir.join("reference"), 3);
    train(&reference, false, &default_device()).expect("reference run");
    let broken = tiny(&root, &dir.join("broken"), 3);
    common::copy_tree(&reference.run.out, &broken.run.out);
    // The copy's preprocessing cache too, so both read the same prepared data.
    common::copy_tree(&reference.data.cache_dir, &broken.data.cache_dir);
    std::fs::write(broken.run.out.join("config.toml"), broken.to_toml()).expect("config");
    (dir, reference, broken)
}

/// An empty `checkpoints/latest` (a disk that filled up as it was written) resumes from the
/// newest kept checkpoint, saying so; before, the error named `checkpoints/model.bpk`, a
/// file that does not exist.
#[test]
fn an_empty_latest_resumes_from_the_newest_kept_checkpoint() {
    let (dir, reference, mut broken) = reference_and_copy("empty-latest");
    std::fs::write(broken.run.out.join("checkpoints/latest"), "").expect("truncate latest");
    // One more epoch than the reference: the resumed run must start from epoch 3.
    broken.epochs = 4;
    train(&broken, true, &default_device()).expect("resume past an empty latest");
    let got = metrics(&broken.run.out);
    assert_eq!(got.len(), 4);
    assert_eq!(got[..3], metrics(&reference.run.out)[..]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A corrupt newest checkpoint (weights or state) falls back to the previous kept one and
/// retrains from there to the same numbers as the uninterrupted run; with every kept
/// checkpoint corrupt, the error names the file.
#[test]
fn a_corrupt_newest_checkpoint_falls_back_to_the_previous_one() {
    let (dir, reference, broken) = reference_and_copy("corrupt-checkpoint");
    let checkpoints = broken.run.out.join("checkpoints");
    let newest = checkpoints.join("epoch-00003");
    let previous = checkpoints.join("epoch-00002");
    assert!(newest.is_dir() && previous.is_dir());
    let want = metrics(&reference.run.out);
    for file in ["model.bpk", "state.json", "optim.bpk"] {
        let path = newest.join(file);
        let good = std::fs::read(&path).expect("read");
        std::fs::write(&path, &good[..good.len() / 2]).expect("corrupt");
        // The folder as the killed run left it: metrics past epoch 2 are rewritten.
        train(&broken, true, &default_device()).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(metrics(&broken.run.out), want, "{file}");
        assert_eq!(
            weights(&reference.run.out),
            weights(&broken.run.out),
            "{file}: the final weights differ"
        );
    }
    // Every kept checkpoint corrupt: the error names the oldest one's file.
    for kept in [&newest, &previous] {
        std::fs::write(kept.join("state.json"), "{").expect("corrupt");
    }
    let e = train(&broken, true, &default_device()).expect_err("nothing to resume from");
    let text = e.to_string();
    assert!(text.contains("epoch-00002"), "{text}");
    assert!(text.contains("state.json"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
