//! `data.skip_bad`: bad mesh files are left out and reported only when asked;
//! otherwise the first one stops the run with an error naming it.

mod common;

use std::path::Path;

use quadmesh_train::config::DataConfig;
use quadmesh_train::dataset::Dataset;
use quadmesh_train::{Split, Task, TrainArgs, TrainError};

fn data(root: &Path, skip_bad: bool, max_per_class: usize) -> DataConfig {
    DataConfig {
        root: root.to_owned(),
        skip_bad,
        max_per_class,
        ..DataConfig::default()
    }
}

/// The tiny dataset plus a triangle, garbage, a folder named like a mesh and
/// a mesh without its labels.
fn dataset_with_bad_files(name: &str) -> (std::path::PathBuf, Vec<std::path::PathBuf>) {
    let root = common::temp_dir(name);
    common::tiny_dataset(&root);
    let tri = root.join("ball/train/a_tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    let garbage = root.join("ring/test/garbage.off");
    std::fs::write(&garbage, b"\x00\xff\xfe OFF").expect("write");
    let folder = root.join("ring/train/folder.obj");
    std::fs::create_dir_all(&folder).expect("mkdir");
    (root, vec![tri, folder, garbage])
}

#[test]
fn without_the_flag_every_file_is_listed_and_with_it_bad_ones_are_skipped() {
    let (root, bad) = dataset_with_bad_files("skip");
    // Without skip_bad a folder with a mesh name is an error naming it; the
    // other bad files are listed (loading them fails later, naming them).
    let err = Dataset::load(&data(&root, false, 0), Task::Classification).expect_err("folder");
    assert_eq!(
        err.to_string(),
        format!("{}: is a directory, not a mesh file", bad[1].display())
    );
    std::fs::remove_dir(&bad[1]).expect("rmdir");
    let ds = Dataset::load(&data(&root, false, 0), Task::Classification).expect("scan");
    assert_eq!((ds.train.len(), ds.test.len()), (9, 5));
    assert!(ds.skipped.is_empty());
    assert!(ds.train.iter().any(|e| e.path == bad[0]));
    std::fs::create_dir_all(&bad[1]).expect("mkdir");

    let ds = Dataset::load(&data(&root, true, 0), Task::Classification).expect("load");
    assert_eq!((ds.train.len(), ds.test.len()), (8, 4));
    let skipped: Vec<_> = ds.skipped.iter().map(|s| s.path.clone()).collect();
    assert_eq!(skipped, bad);
    for (s, problem) in ds
        .skipped
        .iter()
        .zip(["expected a quad", "is a directory", "binary data"])
    {
        let line = s.to_string();
        assert!(
            line.starts_with(&format!("skipped bad mesh {}: ", s.path.display()))
                && line.contains(problem)
                && !line.contains('\n'),
            "{line}"
        );
    }
    // max_per_class counts good meshes only: the triangle sorts first in ball/train.
    let ds = Dataset::load(&data(&root, true, 1), Task::Classification).expect("load");
    assert_eq!(ds.train.len(), 2);
    assert!(ds.train.iter().all(|e| !bad.contains(&e.path)));

    // For segmentation a mesh without labels is bad too.
    let unlabelled = root.join("ball/test/zz_nolabels.obj");
    std::fs::copy(root.join("ball/test/m0.obj"), &unlabelled).expect("copy");
    let ds = Dataset::load(&data(&root, true, 0), Task::Segmentation).expect("load");
    let s = ds
        .skipped
        .iter()
        .find(|s| s.path == unlabelled)
        .expect("skipped");
    assert!(
        s.problem.contains("no segmentation labels"),
        "{}",
        s.problem
    );
    let ds = Dataset::load(&data(&root, true, 0), Task::Classification).expect("load");
    assert!(ds.skipped.iter().all(|s| s.path != unlabelled));
}

#[test]
fn a_split_with_only_bad_files_is_an_error_naming_it() {
    let root = common::temp_dir("skip-all");
    common::tiny_dataset(&root);
    let test = root.join("ring/test");
    std::fs::remove_dir_all(&test).expect("rm");
    std::fs::create_dir_all(&test).expect("mkdir");
    std::fs::write(test.join("empty.obj"), "").expect("write");
    let err = Dataset::load(&data(&root, true, 0), Task::Classification).expect_err("all bad");
    assert!(
        matches!(
            &err,
            TrainError::NoGoodMeshes {
                split: Split::Test,
                skipped: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains(test.to_str().expect("utf8")),
        "{err}"
    );
}

#[test]
fn the_flag_and_the_config_key() {
    // `--skip-bad --epochs 1` (the flag's parsing is quadmesh-cli's test)
    let a = TrainArgs {
        skip_bad: true,
        epochs: Some(1),
        ..TrainArgs::default()
    };
    assert!(a.resolve().expect("resolve").data.skip_bad);
    assert!(
        !TrainArgs::default()
            .resolve()
            .expect("resolve")
            .data
            .skip_bad
    );
    let a = TrainArgs {
        overrides: vec![("data.skip_bad".to_owned(), "true".to_owned())],
        ..TrainArgs::default()
    };
    assert!(a.resolve().expect("resolve").data.skip_bad);
    let c = quadmesh_train::TrainConfig::from_toml("[data]\nskip_bad = true\n", "c.toml".as_ref())
        .expect("config");
    assert!(c.data.skip_bad);
}
