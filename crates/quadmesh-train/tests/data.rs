//! Dataset scanning, labels, augmentation validity, preprocessing and its cache.

mod common;

use std::path::Path;

use proptest::prelude::*;
use quadmesh_core::Mesh;
use quadmesh_core::testing::{arb_quad_mesh, cube_sphere, grid};
use quadmesh_train::augment::{Slide, augment, retessellate, scale_axes, slide_vertices};
use quadmesh_train::config::{AugmentConfig, InputFeatures, Readout, TrainConfig as Config};
use quadmesh_train::dataset::{Dataset, SegLabels, parse_labels, read_labels};
use quadmesh_train::prep::{PrepSettings, VariantPlan, feature_stats, make_variants, prepare_all};
use quadmesh_train::{Split, Task, TrainError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn scan_finds_sorted_classes_and_splits() {
    let root = common::temp_dir("scan");
    common::tiny_dataset(&root);
    std::fs::create_dir_all(root.join(".hidden")).expect("mkdir");
    let ds = Dataset::scan(&root, 0).expect("scan");
    assert_eq!(ds.classes, ["ball", "ring"]);
    assert_eq!(ds.train.len(), 8);
    assert_eq!(ds.test.len(), 4);
    assert!(ds.train.iter().all(|e| e.split == Split::Train));
    assert_eq!(ds.train[4].class, 1);
    let ds = Dataset::scan(&root, 1).expect("scan");
    assert_eq!(ds.train.len(), 2);
}

fn check_scan_error(setup: impl FnOnce(&Path), want: impl Fn(&TrainError) -> bool, name: &str) {
    let root = common::temp_dir(name);
    setup(&root);
    let err = Dataset::scan(&root, 0).expect_err("must fail");
    assert!(want(&err), "{name}: unexpected {err}");
    // Errors name the offending folder.
    assert!(
        err.to_string().contains(root.to_str().expect("utf8")),
        "{err}"
    );
}

#[test]
fn scan_errors_are_clear() {
    check_scan_error(
        |_| {},
        |e| matches!(e, TrainError::NoClasses { .. }),
        "noclass",
    );
    check_scan_error(
        |r| {
            common::put(&r.join("a/train/x.obj"), &grid(2, 2).mesh());
        },
        |e| {
            matches!(
                e,
                TrainError::MissingSplit {
                    split: Split::Test,
                    ..
                }
            )
        },
        "nosplit",
    );
    check_scan_error(
        |r| {
            common::put(&r.join("a/train/x.obj"), &grid(2, 2).mesh());
            std::fs::create_dir_all(r.join("a/test")).expect("mkdir");
            std::fs::write(r.join("a/test/readme.txt"), "no mesh").expect("write");
        },
        |e| {
            matches!(
                e,
                TrainError::EmptyClass {
                    split: Split::Test,
                    ..
                }
            )
        },
        "empty",
    );
}

#[test]
fn a_mesh_that_is_not_pure_quad_is_rejected_with_its_file_and_line() {
    let root = common::temp_dir("nonquad");
    common::tiny_dataset(&root);
    let bad = root.join("ball/train/tri.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    let ds = Dataset::scan(&root, 0).expect("scan");
    let settings = PrepSettings {
        augment: AugmentConfig::default(),
        num_aug: 1,
        seed: 0,
        task: Task::Classification,
        canonical: None,
        cache_dir: None,
        progress: false,
    };
    let err = prepare_all(&ds.train, &settings, "t").expect_err("triangle");
    let text = err.to_string();
    assert!(text.contains("tri.obj:4"), "{text}");
    assert!(text.contains("expected a quad"), "{text}");
}

#[test]
fn labels_parse_and_are_counted() {
    let p = Path::new("x.eseg");
    assert_eq!(
        parse_labels("0\n1 2 # c\n\n3.0\n", p).expect("ok"),
        [0, 1, 2, 3]
    );
    let err = parse_labels("0\nx1\n", p).expect_err("bad");
    assert!(matches!(err, TrainError::BadLabel { line: 2, .. }), "{err}");
    let root = common::temp_dir("labels");
    let mesh = grid(2, 1).mesh();
    let path = root.join("g.obj");
    common::put(&path, &mesh);
    assert!(matches!(
        read_labels(&path, &mesh),
        Err(TrainError::MissingLabels { .. })
    ));
    std::fs::write(root.join("g.eseg"), "0 1 2").expect("write");
    assert!(matches!(
        read_labels(&path, &mesh),
        Err(TrainError::LabelCount {
            what: "edges",
            expected: 7,
            found: 3,
            ..
        })
    ));
    std::fs::write(root.join("g.fseg"), "4\n5\n").expect("write");
    assert_eq!(
        read_labels(&path, &mesh).expect("ok"),
        SegLabels::Faces(vec![4, 5])
    );
}

/// Every prepared variant carries exactly quadmesh-features' features and
/// stencil of its own (augmented, canonical) mesh.
#[test]
fn variants_carry_the_features_crate_data() {
    let mesh = cube_sphere(3, true).mesh();
    let vs = make_variants(&mesh, None, &plan(&all_on(), 3, 5)).expect("variants");
    assert_eq!(vs.len(), 3);
    for v in &vs {
        let d = quadmesh_features::compute(&v.mesh);
        assert_eq!(v.features, d.features);
        assert_eq!(v.stencil, d.stencil);
    }
}

fn all_on() -> AugmentConfig {
    AugmentConfig {
        slide_fraction: 0.3,
        rotate_fraction: 0.3,
        ..AugmentConfig::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Every augmented variant is a valid pure-quad mesh with the same counts.
    #[test]
    fn augmented_meshes_stay_valid_pure_quad(spec in arb_quad_mesh(), seed in any::<u64>()) {
        let mesh = spec.mesh();
        let mut m = mesh.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        augment(&mut m, &all_on(), &mut rng);
        prop_assert!(m.check_invariants().is_ok());
        prop_assert!(m.is_pure_quad());
        prop_assert_eq!(m.num_vertices(), mesh.num_vertices());
        prop_assert_eq!(m.num_edges(), mesh.num_edges());
        prop_assert_eq!(m.num_faces(), mesh.num_faces());
        prop_assert!(m.positions().iter().all(|p| p.is_finite()));
        // And the preprocessed variants are consistent.
        let vs = make_variants(&mesh, None, &plan(&all_on(), 3, seed)).expect("variants");
        prop_assert_eq!(vs.len(), 3);
        for v in &vs {
            prop_assert!(v.mesh.check_invariants().is_ok());
            prop_assert_eq!(v.features.len(), 7 * v.mesh.num_edges());
            prop_assert_eq!(v.stencil.len(), 6 * v.mesh.num_edges());
            prop_assert!(v.features.iter().all(|x| x.is_finite()));
        }
    }
}

#[test]
fn each_augmentation_does_what_it_says() {
    let mesh = cube_sphere(4, true).mesh();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut m = mesh.clone();
    scale_axes(&mut m, [2.0, 1.0, 0.5]);
    let (lo, hi) = m.bounding_box().expect("box");
    let (lo0, hi0) = mesh.bounding_box().expect("box");
    assert!(((hi - lo).x - 2.0 * (hi0 - lo0).x).abs() < 1e-9);
    assert!(((hi - lo).z - 0.5 * (hi0 - lo0).z).abs() < 1e-9);
    // Slide on a flat grid: about 10% of the interior vertices move, each along an edge.
    let g = grid(10, 10).mesh();
    let mut m = g.clone();
    let slide = Slide {
        fraction: 0.1,
        min: 0.2,
        max: 0.5,
        min_dihedral: 2.65,
    };
    let n = slide_vertices(&mut m, &slide, &mut rng);
    assert!(n > 0 && n <= 13, "{n}");
    let moved = g
        .positions()
        .iter()
        .zip(m.positions())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(moved, n);
    // Switched off: nothing changes.
    let off = AugmentConfig {
        scale: false,
        slide: false,
        rotate: false,
        ..AugmentConfig::default()
    };
    let mut m = mesh.clone();
    augment(&mut m, &off, &mut rng);
    assert_eq!(m.positions(), mesh.positions());
    // Deterministic for a seed.
    let a = make_variants(&mesh, None, &plan(&all_on(), 2, 9)).expect("a");
    let b = make_variants(&mesh, None, &plan(&all_on(), 2, 9)).expect("b");
    assert_eq!(a[1].features, b[1].features);
    assert_ne!(a[0].features, a[1].features);
}

fn retess_only() -> AugmentConfig {
    AugmentConfig {
        scale: false,
        slide: false,
        rotate: false,
        retess: true,
        retess_prob: 1.0,
        ..AugmentConfig::default()
    }
}

#[test]
fn retessellation_is_a_new_quad_mesh_of_the_same_surface() {
    let mesh = cube_sphere(10, true).mesh();
    let e = mesh.num_edges();
    let m = retessellate(&mesh, e, 0.0).expect("retessellated");
    m.check_invariants().expect("valid");
    assert!(m.is_pure_quad());
    assert_eq!(m.genus(), mesh.genus());
    // Simplification stops at the target or one above it.
    assert!(
        m.num_edges() <= e + 1 && m.num_edges() + 50 >= e,
        "{} vs {e}",
        m.num_edges()
    );
    // Same surface: the bounding box barely moves; different tessellation: other features.
    let (lo, hi) = m.bounding_box().expect("box");
    let (lo0, hi0) = mesh.bounding_box().expect("box");
    assert!((hi - lo - (hi0 - lo0)).abs().max_element() < 0.05 * (hi0 - lo0).max_element());
    assert_ne!(
        quadmesh_features::compute(&m).features,
        quadmesh_features::compute(&mesh).features
    );
    // Through `augment`: probability 1 always, probability 0 never; the target follows the
    // configured fraction of the edges.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut a = mesh.clone();
    let cfg = AugmentConfig {
        retess_min: 0.5,
        retess_max: 0.5,
        ..retess_only()
    };
    assert!(augment(&mut a, &cfg, &mut rng).retessellated);
    assert!(a.num_edges() <= e / 2 + 1, "{}", a.num_edges());
    let mut b = mesh.clone();
    let never = AugmentConfig {
        retess_prob: 0.0,
        ..retess_only()
    };
    assert!(!augment(&mut b, &never, &mut rng).retessellated);
    assert_eq!(b.positions(), mesh.positions());
    // Deterministic for a seed; variants differ.
    let v1 = make_variants(&mesh, None, &plan(&retess_only(), 3, 4)).expect("variants");
    let v2 = make_variants(&mesh, None, &plan(&retess_only(), 3, 4)).expect("variants");
    for (x, y) in v1.iter().zip(&v2) {
        assert_eq!(x.features, y.features);
    }
    assert_ne!(v1[0].features, v1[1].features);
}

#[test]
fn the_quadric_weight_of_re_tessellation_reaches_the_simplifier() {
    let mesh = cube_sphere(10, true).mesh();
    let frac = 0.4;
    // The target `augment` aims at for this fraction.
    let target = (frac * mesh.num_edges() as f64).round() as usize;
    let convert = |quadric| {
        let opts = quadmesh_ops::quadrangulate::ConvertOptions {
            method: quadmesh_ops::quadrangulate::Method::Split,
            target_edges: Some(target),
            quadric,
        };
        quadmesh_ops::quadrangulate::convert(&mesh, &opts)
            .expect("converted")
            .0
    };
    let plain = retessellate(&mesh, target, 0.0).expect("retessellated");
    let quadric = retessellate(&mesh, target, 3.0).expect("retessellated");
    quadric.check_invariants().expect("valid");
    assert_eq!(plain.positions(), convert(0.0).positions());
    assert_eq!(quadric.positions(), convert(3.0).positions());
    assert_ne!(plain.positions(), quadric.positions());
    // `augment` passes the configured weight on.
    let cfg = AugmentConfig {
        retess_min: frac,
        retess_max: frac,
        retess_quadric: 3.0,
        ..retess_only()
    };
    let mut a = mesh.clone();
    assert!(augment(&mut a, &cfg, &mut ChaCha8Rng::seed_from_u64(1)).retessellated);
    assert_eq!(a.positions(), quadric.positions());
}

#[test]
fn retessellation_is_refused_for_segmentation_and_out_of_range_values() {
    let base = Config::quick();
    let with = |f: &dyn Fn(&mut Config)| {
        let mut c = base.clone();
        c.augment.retess = true;
        f(&mut c);
        c.validate()
    };
    assert!(with(&|_| {}).is_ok());
    for (name, f) in [
        (
            "augment.retess",
            &(|c: &mut Config| c.task = Task::Segmentation) as &dyn Fn(&mut Config),
        ),
        ("augment.retess_prob", &|c: &mut Config| {
            c.augment.retess_prob = 1.5
        }),
        ("augment.retess_min", &|c: &mut Config| {
            c.augment.retess_min = 1.3
        }),
        ("augment.retess_min", &|c: &mut Config| {
            c.augment.retess_min = 0.0
        }),
        ("augment.retess_quadric", &|c: &mut Config| {
            c.augment.retess_quadric = -1.0
        }),
        ("augment.retess_quadric", &|c: &mut Config| {
            c.augment.retess_quadric = f64::NAN
        }),
    ] {
        match with(f) {
            Err(TrainError::InvalidConfig { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {other:?}"),
        }
    }
}

#[test]
fn regularisation_keys_are_validated() {
    let with = |f: &dyn Fn(&mut Config)| {
        let mut c = Config::quick();
        c.model.net.dropout = 0.3;
        c.optim.weight_decay = 0.1;
        c.optim.average_last = 20;
        f(&mut c);
        c.validate()
    };
    assert!(with(&|_| {}).is_ok());
    for (name, f) in [
        (
            "model.dropout",
            &(|c: &mut Config| c.model.net.dropout = 1.0) as &dyn Fn(&mut Config),
        ),
        ("model.dropout", &|c: &mut Config| {
            c.model.net.dropout = -0.1
        }),
        ("model.dropout", &|c: &mut Config| {
            c.task = Task::Segmentation;
        }),
        ("optim.weight_decay", &|c: &mut Config| {
            c.optim.weight_decay = f64::NAN
        }),
        ("optim.weight_decay", &|c: &mut Config| {
            c.optim.weight_decay = -1.0
        }),
        ("optim.average_last", &|c: &mut Config| {
            c.optim.average_last = c.epochs + 1
        }),
        ("optim.label_smoothing", &|c: &mut Config| {
            c.optim.label_smoothing = 1.0
        }),
        ("optim.label_smoothing", &|c: &mut Config| {
            c.optim.label_smoothing = f64::NAN
        }),
        ("run.final_tta", &|c: &mut Config| {
            (c.task, c.model.net.dropout, c.run.final_tta) = (Task::Segmentation, 0.0, 2);
        }),
        ("model.readout", &|c: &mut Config| {
            (c.task, c.model.net.dropout) = (Task::Segmentation, 0.0);
            c.model.net.readout = Readout::Levels;
        }),
    ] {
        match with(f) {
            Err(TrainError::InvalidConfig { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    // The keys can be set from the command line.
    let mut c = Config::quick();
    c.set("optim.average_last", "5").expect("set");
    c.set("model.dropout", "0.25").expect("set");
    c.set("optim.weight_decay", "0.05").expect("set");
    c.set("optim.label_smoothing", "0.1").expect("set");
    assert_eq!(c.optim.label_smoothing, 0.1);
    assert_eq!(
        (
            c.optim.average_last,
            c.model.net.dropout,
            c.optim.weight_decay
        ),
        (5, 0.25, 0.05)
    );
    for (text, readout) in [
        ("last", Readout::Last),
        ("levels", Readout::Levels),
        ("levels_max", Readout::LevelsMax),
    ] {
        c.set("model.readout", text).expect("set");
        assert_eq!(c.model.net.readout, readout);
    }
    assert!(c.set("model.readout", "everything").is_err());
    for (text, features) in [
        ("radial", InputFeatures::Radial),
        ("surface", InputFeatures::Surface),
        ("surface_ball", InputFeatures::SurfaceBall),
        ("paper", InputFeatures::Paper),
    ] {
        c.set("model.features", text).expect("set");
        assert_eq!(c.model.features, features);
    }
    assert!(c.set("model.features", "curvature").is_err());
    // A config (or a model's metadata) written before the key existed reads as the paper's.
    let text = Config::quick()
        .to_toml()
        .replace("features = \"paper\"\n", "");
    assert!(!text.contains("features ="));
    let old = Config::from_toml(&text, std::path::Path::new("old.toml")).expect("old config");
    assert_eq!(old.model.features, InputFeatures::Paper);
    assert_eq!(
        (
            InputFeatures::Paper.channels(),
            InputFeatures::Radial.channels(),
            InputFeatures::Surface.channels(),
            InputFeatures::SurfaceBall.channels()
        ),
        (7, 9, 3, 9)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// A re-tessellated variant is a valid pure-quad mesh of the same genus, or the mesh is
    /// kept unchanged when the conversion refuses.
    #[test]
    fn retessellated_variants_stay_valid(spec in arb_quad_mesh(), seed in any::<u64>()) {
        let mesh = spec.mesh();
        let mut m = mesh.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let r = augment(&mut m, &retess_only(), &mut rng);
        prop_assert!(m.check_invariants().is_ok());
        prop_assert!(m.is_pure_quad());
        prop_assert_eq!(m.genus(), mesh.genus());
        if !r.retessellated {
            prop_assert_eq!(m.positions(), mesh.positions());
        }
    }
}

#[test]
fn preprocessing_is_cached_and_survives_a_corrupt_entry() {
    let root = common::temp_dir("cache");
    common::tiny_dataset(&root);
    let cache = root.join(".cache");
    let ds = Dataset::scan(&root, 0).expect("scan");
    let settings = PrepSettings {
        augment: all_on(),
        num_aug: 3,
        seed: 5,
        task: Task::Segmentation,
        canonical: None,
        cache_dir: Some(cache.clone()),
        progress: false,
    };
    let first = prepare_all(&ds.train, &settings, "t").expect("first");
    let files: Vec<_> = std::fs::read_dir(&cache).expect("cache").collect();
    assert_eq!(files.len(), ds.train.len(), "one entry per distinct mesh");
    let second = prepare_all(&ds.train, &settings, "t").expect("second");
    for (a, b) in first.iter().zip(&second) {
        assert_eq!(a.variants.len(), 3);
        for (va, vb) in a.variants.iter().zip(&b.variants) {
            assert_eq!(va.features, vb.features);
            assert_eq!(va.stencil, vb.stencil);
            assert_eq!(va.labels, vb.labels);
            assert_eq!(va.labels.len(), va.mesh.num_edges());
            assert_eq!(va.mesh.positions(), vb.mesh.positions());
        }
    }
    for f in std::fs::read_dir(&cache).expect("cache") {
        std::fs::write(f.expect("entry").path(), b"garbage").expect("corrupt");
    }
    let third = prepare_all(&ds.train, &settings, "t").expect("third");
    assert_eq!(third[0].variants[2].features, first[0].variants[2].features);
    // Normalisation statistics.
    let stats = feature_stats(&first).expect("stats");
    let mut z = first[0].variants[0].features.clone();
    stats.apply(&mut z).expect("7 channels");
    assert!(z.iter().all(|x| x.is_finite()));
    // The statistics are those of every edge of every variant: standardised, they have mean 0.
    let mut all: Vec<f32> = first
        .iter()
        .flat_map(|p| &p.variants)
        .flat_map(|v| v.features.iter().copied())
        .collect();
    stats.apply(&mut all).expect("7 channels");
    let rows = (all.len() / 7) as f64;
    for k in 0..7 {
        let mean: f64 = all
            .iter()
            .skip(k)
            .step_by(7)
            .map(|&x| f64::from(x))
            .sum::<f64>()
            / rows;
        assert!(mean.abs() < 1e-3, "channel {k}: mean {mean}");
    }
    let _unused: Option<Mesh> = None;
}

/// The plan of `count` augmented variants seeded by `seed`, without canonicalisation.
fn plan(augment: &AugmentConfig, count: usize, seed: u64) -> VariantPlan<'_> {
    VariantPlan {
        augment: Some(augment),
        count,
        seed,
        canonical: None,
        path: Path::new("generated"),
    }
}
