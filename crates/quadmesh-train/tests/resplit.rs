//! Seeded re-splits (`quadmesh resplit`, the SHREC'11 "split 10"): deterministic per seed,
//! every mesh exactly once, label files along, and a result that trains.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use quadmesh_train::dataset::Dataset;
use quadmesh_train::{ResplitOptions, TrainError, resplit};

/// The tiny data set with its test meshes renamed `t0`, `t1` (the train ones are `m0`..`m3`,
/// so every file name of a class is unique).
fn unique_names(root: &Path) {
    common::tiny_dataset(root); // 2 classes x (4 train + 2 test)
    for class in ["ball", "ring"] {
        for k in 0..2 {
            for ext in ["obj", "fseg"] {
                let test = root.join(class).join("test");
                std::fs::rename(
                    test.join(format!("m{k}.{ext}")),
                    test.join(format!("t{k}.{ext}")),
                )
                .expect("rename");
            }
        }
    }
}

/// The lines of `split.tsv` after its header.
fn split_lines(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("split.tsv"))
        .expect("split.tsv")
        .lines()
        .skip(1)
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_resplit_is_seeded_complete_and_loadable() {
    let dir = common::temp_dir("resplit");
    let root = dir.join("data");
    unique_names(&root);
    let options = |seed| ResplitOptions {
        train: 3,
        seed,
        copy: false,
    };
    let a = dir.join("a");
    let report = resplit(&root, &a, &options(1)).expect("resplit");
    assert_eq!((report.classes, report.train, report.test), (2, 6, 6));
    // The same seed again: the same split, byte for byte.
    let b = dir.join("b");
    resplit(&root, &b, &options(1)).expect("resplit again");
    assert_eq!(split_lines(&a), split_lines(&b));
    // Another seed draws another split (of 2 classes x 20 ways, seeds 2..=9 cannot all
    // match seed 1).
    let differs = (2..10).any(|seed| {
        let c = dir.join(format!("c{seed}"));
        resplit(&root, &c, &options(seed)).expect("resplit");
        split_lines(&c) != split_lines(&a)
    });
    assert!(differs, "every seed drew the same split");

    // Every source mesh exactly once, in its own class.
    let ds = Dataset::scan(&a, 0).expect("the re-split is a data set");
    assert_eq!(ds.classes, ["ball", "ring"]);
    assert_eq!((ds.train.len(), ds.test.len()), (6, 6));
    let sources: BTreeSet<_> = ds
        .train
        .iter()
        .chain(&ds.test)
        .map(|e| {
            let target = std::fs::canonicalize(&e.path).expect("link resolves");
            let class = target
                .parent()
                .and_then(Path::parent)
                .and_then(Path::file_name)
                .expect("class folder")
                .to_string_lossy()
                .into_owned();
            assert_eq!(class, ds.classes[e.class], "{}", e.path.display());
            target
        })
        .collect();
    assert_eq!(sources.len(), 12);
    // The label files travel with their meshes.
    for e in ds.train.iter().chain(&ds.test) {
        assert!(
            e.path.with_extension("fseg").is_file(),
            "{}",
            e.path.display()
        );
    }
    // The re-split trains.
    let mut config = common::tiny_config(&a, &dir.join("cache"), 1);
    config.run.out = dir.join("run");
    config.run.export_pooled = 0;
    quadmesh_train::train(&config, false, &quadmesh_train::default_device())
        .expect("train on the re-split");

    // Copies instead of links.
    let copied = dir.join("copied");
    resplit(
        &root,
        &copied,
        &ResplitOptions {
            copy: true,
            ..options(1)
        },
    )
    .expect("copy");
    let first = Dataset::scan(&copied, 0).expect("scan").train[0]
        .path
        .clone();
    assert!(!first.symlink_metadata().expect("meta").is_symlink());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resplit_refuses_what_it_cannot_do() {
    let dir = common::temp_dir("resplit-errors");
    let root = dir.join("data");
    unique_names(&root);
    let options = |train| ResplitOptions {
        train,
        seed: 0,
        copy: false,
    };
    // Six meshes per class: 6 for training leaves no test mesh.
    let e = resplit(&root, &dir.join("x"), &options(6)).expect_err("too few");
    assert!(
        matches!(e, TrainError::ResplitTooFew { found: 6, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("`ball`"), "{e}");
    // A non-empty output folder.
    std::fs::create_dir_all(dir.join("full")).expect("mkdir");
    std::fs::write(dir.join("full/x"), "").expect("write");
    let e = resplit(&root, &dir.join("full"), &options(3)).expect_err("not empty");
    assert!(matches!(e, TrainError::OutNotEmpty { .. }), "{e}");
    // One file name in both splits of a class.
    std::fs::copy(
        root.join("ball/train/m0.obj"),
        root.join("ball/test/m0.obj"),
    )
    .expect("copy");
    let e = resplit(&root, &dir.join("y"), &options(3)).expect_err("collision");
    assert!(matches!(e, TrainError::ResplitCollision { .. }), "{e}");
    assert!(e.to_string().contains("m0.obj"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
