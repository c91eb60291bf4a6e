//! A data set without classes: a root holding `train/` and `test/` directly (what
//! `quadmesh convert` writes for a segmentation set such as COSEG).

mod common;

use quadmesh_core::testing::grid;
use quadmesh_train::config::DataConfig;
use quadmesh_train::dataset::Dataset;
use quadmesh_train::{Split, Task, TrainError};

#[test]
fn a_root_with_train_and_test_is_one_data_set_without_classes() {
    let root = common::temp_dir("classless");
    for (f, n) in [("train/a.obj", 2), ("train/b.obj", 3), ("test/c.obj", 2)] {
        common::put(&root.join(f), &grid(n, 2).mesh());
    }
    // MeshCNN's label folders beside the splits are not classes.
    std::fs::create_dir_all(root.join("seg")).expect("mkdir");
    std::fs::create_dir_all(root.join("sseg")).expect("mkdir");
    let ds = Dataset::scan(&root, 0).expect("scan");
    assert!(ds.classless);
    assert_eq!(ds.classes.len(), 1);
    assert_eq!((ds.train.len(), ds.test.len()), (2, 1));
    assert!(ds.train.iter().chain(&ds.test).all(|e| e.class == 0));
    assert_eq!(ds.train[0].path, root.join("train/a.obj"));
    assert_eq!(ds.test[0].split, Split::Test);
    assert_eq!(Dataset::scan(&root, 1).expect("scan").train.len(), 1);

    let data = DataConfig {
        root: root.clone(),
        ..DataConfig::default()
    };
    let err = Dataset::load(&data, Task::Classification).expect_err("needs classes");
    assert!(
        matches!(&err, TrainError::ClasslessClassification { root: r } if *r == root),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        !msg.contains('\n') && msg.contains(root.to_str().expect("utf8")),
        "{msg}"
    );
    assert!(msg.contains("segmentation"), "{msg}");
    assert!(
        Dataset::load(&data, Task::Segmentation)
            .expect("segmentation")
            .classless
    );

    // With only one of the two folders it is the class layout, as before.
    std::fs::remove_dir_all(root.join("test")).expect("rm");
    let err = Dataset::scan(&root, 0).expect_err("train taken for a class");
    assert!(matches!(err, TrainError::MissingSplit { .. }), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_class_layout_is_unchanged() {
    let root = common::temp_dir("classes-kept");
    common::tiny_dataset(&root);
    let ds = Dataset::scan(&root, 0).expect("scan");
    assert!(!ds.classless);
    assert_eq!(ds.classes, ["ball", "ring"]);
    let _ = std::fs::remove_dir_all(&root);
}
