//! Canonical re-tessellation (`model.canonical_edges`): every mesh the network reads,
//! training variants, test meshes, `eval` and `predict` inputs alike, is re-tessellated to one
//! edge count by one simplifier, whatever its own tessellation and resolution.

mod common;

use std::path::Path;

use quadmesh_core::Mesh;
use quadmesh_core::testing::{cube_sphere, grid, torus};
use quadmesh_train::augment::{Canonical, canonicalise};
use quadmesh_train::dataset::Dataset;
use quadmesh_train::prep::{PrepSettings, prepare_all};
use quadmesh_train::{
    ModelMeta, Task, TrainError, default_device, eval, predict, train, tta_augment,
};

fn plain(edges: usize) -> Canonical {
    Canonical {
        edges,
        smooth: false,
        limit: false,
        quadric: 0.0,
        presimplify: 0,
        refine: 2.0,
        coarse: 0.0,
    }
}

fn near(edges: usize, target: usize) -> bool {
    edges <= target && edges * 10 >= target * 8
}

/// Within a quarter of the target either way (a thin torus stops above a small target: the
/// simplifier keeps its genus).
fn about(edges: usize, target: usize) -> bool {
    edges * 4 <= target * 5 && edges * 4 >= target * 3
}

#[test]
fn canonical_meshes_have_the_target_size_whatever_the_input() {
    let target = 150;
    let inputs: Vec<(&str, Mesh)> = vec![
        ("cube-sphere 48 edges", cube_sphere(2, true).mesh()),
        ("cube-sphere 192 edges", cube_sphere(4, true).mesh()),
        ("cube-sphere 1,200 edges", cube_sphere(10, true).mesh()),
        ("torus", torus(12, 6).mesh()),
        ("open grid", grid(9, 7).mesh()),
    ];
    for (name, mesh) in &inputs {
        let ways = [(false, false), (true, false), (true, true), (false, true)];
        for ((smooth, limit), quadric) in ways.into_iter().flat_map(|w| [(w, 0.0), (w, 3.0)]) {
            let how = Canonical {
                edges: target,
                smooth,
                limit,
                quadric,
                presimplify: 0,
                refine: 2.0,
                coarse: 0.0,
            };
            let c = canonicalise(mesh, how, Path::new(name)).expect(name);
            assert!(c.check_invariants().is_ok(), "{name}");
            assert!(c.is_pure_quad(), "{name}");
            assert!(
                near(c.num_edges(), target),
                "{name}: {} edges for {target}",
                c.num_edges()
            );
            assert_eq!(c.genus(), mesh.genus(), "{name}: genus");
            assert_eq!(
                c.num_boundary_loops(),
                mesh.num_boundary_loops(),
                "{name}: boundary loops"
            );
            // Deterministic.
            let again = canonicalise(mesh, how, Path::new(name)).expect(name);
            assert_eq!(again.positions(), c.positions(), "{name}");
            assert_eq!(again.face_corner_lists(), c.face_corner_lists(), "{name}");
            if smooth || limit {
                // The Catmull-Clark step or the limit moved the vertices: another mesh than the
                // plain one.
                let flat = canonicalise(mesh, plain(target), Path::new(name)).expect(name);
                assert_ne!(flat.positions(), c.positions(), "{name}");
            }
            if smooth && limit {
                let step = Canonical {
                    limit: false,
                    ..how
                };
                let step = canonicalise(mesh, step, Path::new(name)).expect(name);
                assert_ne!(
                    step.positions(),
                    c.positions(),
                    "{name}: the limit moved nothing"
                );
            }
        }
    }
    // Two tessellations of one surface at 4x different resolutions land at one size.
    let coarse = canonicalise(&inputs[1].1, plain(target), Path::new("a")).expect("coarse");
    let fine = canonicalise(&inputs[2].1, plain(target), Path::new("b")).expect("fine");
    assert!(coarse.num_edges().abs_diff(fine.num_edges()) * 10 <= target);
}

#[test]
fn a_fine_input_is_simplified_to_the_target_before_it_is_re_tessellated() {
    use quadmesh_ops::CheckedQuads;
    use quadmesh_ops::quadrangulate::simplify_checked_quads_with;
    let target = 150;
    let path = Path::new("fine");
    // 1,200 edges, more than 4 x 150.
    let fine = cube_sphere(10, true).mesh();
    // 588 edges, not more.
    let coarse = cube_sphere(7, true).mesh();
    for (smooth, quadric) in [(false, 0.0), (true, 0.0), (true, 3.0)] {
        let on = Canonical {
            edges: target,
            smooth,
            limit: false,
            quadric,
            presimplify: 4,
            refine: 2.0,
            coarse: 0.0,
        };
        let off = Canonical {
            presimplify: 0,
            ..on
        };
        let got = canonicalise(&fine, on, path).expect("fine");
        assert!(got.check_invariants().is_ok() && got.is_pure_quad());
        assert!(near(got.num_edges(), target), "{} edges", got.num_edges());
        // The step of a mesh simplified to the target with the same priority first...
        let checked = CheckedQuads::check(fine.clone()).expect("quads");
        let first = simplify_checked_quads_with(checked, target, quadric).expect("simplify");
        let want = canonicalise(&first, off, path).expect("first");
        assert_eq!(got.positions(), want.positions());
        assert_eq!(got.face_corner_lists(), want.face_corner_lists());
        // ...which is not the step of the fine mesh itself.
        let direct = canonicalise(&fine, off, path).expect("direct");
        assert_ne!(got.positions(), direct.positions());
        // An input at or below the threshold is re-tessellated as before.
        let a = canonicalise(&coarse, on, path).expect("coarse");
        let b = canonicalise(&coarse, off, path).expect("coarse");
        assert_eq!(a.positions(), b.positions());
        let eight = Canonical {
            presimplify: 8,
            ..on
        };
        let c = canonicalise(&fine, eight, path).expect("8 x 150 = 1,200");
        assert_eq!(c.positions(), direct.positions());
    }
    // A config or a model saved before the key existed takes the default.
    assert_eq!(
        without_the_new_keys()
            .model
            .canonical()
            .map(|c| c.presimplify),
        Some(quadmesh_train::DEFAULT_CANONICAL_PRESIMPLIFY)
    );
}

/// A canonical config written before `canonical_presimplify` and `canonical_refine` existed.
fn without_the_new_keys() -> quadmesh_train::TrainConfig {
    let text = "[model]\ncanonical_edges = 150\n";
    quadmesh_train::TrainConfig::from_toml(text, Path::new("x.toml")).expect("config")
}

#[test]
fn the_refinement_goes_on_until_the_configured_multiple_of_the_target() {
    let target = 150;
    let path = Path::new("refine");
    // 192 edges; the first split makes 768, 5.1 times the target.
    let mesh = cube_sphere(4, true).mesh();
    let at = |refine: f64| {
        let how = Canonical {
            refine,
            ..plain(target)
        };
        canonicalise(&mesh, how, path).expect("canonical")
    };
    let two = at(2.0);
    // Below 5.1 nothing more is split: the same mesh as the default.
    assert_eq!(at(5.0).positions(), two.positions());
    // Above it a second split: another mesh, of the same size, from 3,072 edges.
    let eight = at(8.0);
    assert_ne!(eight.positions(), two.positions());
    assert!(
        near(eight.num_edges(), target),
        "{} edges",
        eight.num_edges()
    );
    assert_eq!(eight.genus(), mesh.genus());
    // Splits stop at MAX_CANONICAL_SPLITS whatever the multiple.
    assert_eq!(at(1e9).positions(), at(1e6).positions());
    // A config without the key takes the default; a negative or NaN multiple is refused, and
    // so is a negative or non-finite quadric weight.
    let config = without_the_new_keys();
    assert_eq!(
        config.model.canonical().map(|c| c.refine),
        Some(quadmesh_train::DEFAULT_CANONICAL_REFINE)
    );
    for bad in [-1.0, f64::NAN] {
        let mut c = config.clone();
        c.model.canonical_refine = bad;
        let err = c.validate().expect_err("refused");
        assert!(err.to_string().contains("canonical_refine"), "{err}");
    }
    for bad in [-3.0, f64::NAN, f64::INFINITY] {
        let mut c = config.clone();
        c.model.canonical_quadric = bad;
        let err = c.validate().expect_err("refused");
        assert!(err.to_string().contains("canonical_quadric"), "{err}");
    }
}

/// `mesh` with every quad cut into two triangles along its first diagonal.
fn triangulated(mesh: &Mesh) -> Mesh {
    let mut soup = quadmesh_core::PolygonSoup {
        positions: mesh.vertices().map(|v| mesh.position(v)).collect(),
        corners: Vec::new(),
        offsets: vec![0],
        vertex_lines: Vec::new(),
        face_lines: Vec::new(),
        path: None,
    };
    for f in mesh.faces() {
        let c = mesh.quad_vertices(f).expect("quad");
        for t in [[c[0], c[1], c[2]], [c[0], c[2], c[3]]] {
            soup.corners.extend(t.map(|v| v.index() as u32));
            soup.offsets.push(soup.corners.len() as u32);
        }
    }
    let opts = quadmesh_core::BuildOptions {
        require_quads: false,
        orient: true,
    };
    Mesh::from_soup(&soup, &opts).expect("triangles").0
}

#[test]
fn a_coarse_start_simplifies_every_input_to_its_share_first() {
    let target = 150;
    let path = Path::new("coarse");
    // 768 edges (a finer cube-sphere than the refinement test's), 5.1 times the target.
    let mesh = cube_sphere(8, true).mesh();
    let coarse = |share: f64, refine: f64| Canonical {
        coarse: share,
        refine,
        quadric: 3.0,
        ..plain(target)
    };
    let out = canonicalise(&mesh, coarse(0.25, 4.0), path).expect("coarse start");
    assert!(near(out.num_edges(), target), "{} edges", out.num_edges());
    assert_eq!(out.genus(), mesh.genus());
    assert!(out.is_pure_quad());
    // Another mesh than without the coarse start...
    let without = canonicalise(&mesh, coarse(0.0, 4.0), path).expect("without");
    assert_ne!(out.positions(), without.positions());
    // ... and the same as refining the mesh the simplifier makes of the input at 38 edges
    // (a quarter of 150, rounded), which is what the step reads instead of the input.
    let checked = quadmesh_ops::CheckedQuads::check(mesh.clone()).expect("quads");
    let small = quadmesh_ops::quadrangulate::simplify_checked_quads_with(checked, 38, 3.0)
        .expect("coarse mesh");
    assert!(small.num_edges() <= 39, "{} edges", small.num_edges());
    let from_small = canonicalise(&small, coarse(0.0, 4.0), path).expect("from the coarse mesh");
    assert_eq!(out.positions(), from_small.positions());
    // An input already at or below the coarse size is refined as it is.
    assert_eq!(
        canonicalise(&small, coarse(0.25, 4.0), path)
            .expect("small input")
            .positions(),
        from_small.positions()
    );
    // A triangle input is split to quads for its coarse mesh.
    let tri = triangulated(&mesh);
    assert!(!tri.is_pure_quad());
    let out = canonicalise(&tri, coarse(0.25, 4.0), path).expect("triangles");
    assert!(out.is_pure_quad() && near(out.num_edges(), target));
    // The key: absent, 0; refused when negative, not finite, above 1 or leaving fewer than
    // 16 edges.
    let config = without_the_new_keys();
    assert_eq!(config.model.canonical().map(|c| c.coarse), Some(0.0));
    for bad in [-0.25, f64::NAN, f64::INFINITY, 1.5, 0.1] {
        let mut c = config.clone();
        c.model.canonical_coarse = bad;
        let err = c.validate().expect_err("refused");
        assert!(err.to_string().contains("canonical_coarse"), "{bad}: {err}");
    }
    let mut c = config.clone();
    c.model.canonical_coarse = 0.25;
    c.validate().expect("a quarter of 150 edges");
    // A config file may set it (it is left out of the serialised default).
    let text = "[model]\ncanonical_edges = 150\ncanonical_coarse = 0.25\n";
    let read = quadmesh_train::TrainConfig::from_toml(text, Path::new("x.toml")).expect("config");
    assert_eq!(read.model.canonical().map(|c| c.coarse), Some(0.25));
    // And so may the command line.
    let mut set = config.clone();
    set.set("model.canonical_coarse", "0.5").expect("--set");
    assert_eq!(set.model.canonical_coarse, 0.5);
    // The other key left out when 0 (it used to be refused as unknown).
    set.set("augment.retess_quadric", "3").expect("--set");
    assert_eq!(set.augment.retess_quadric, 3.0);
    assert!(set.set("model.canonical_coarsest", "1").is_err());
}

#[test]
fn every_variant_of_a_canonical_run_is_canonical() {
    let dir = common::temp_dir("canonical-prep");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let ds = Dataset::scan(&root, 0).expect("scan");
    let settings = |canonical_edges: Option<usize>| PrepSettings {
        // Every variant re-tessellated, then canonicalised.
        augment: tta_augment(),
        num_aug: 3,
        seed: 1,
        task: Task::Classification,
        canonical: canonical_edges.map(|edges| Canonical {
            edges,
            smooth: false,
            limit: false,
            quadric: 0.0,
            presimplify: 0,
            refine: 2.0,
            coarse: 0.0,
        }),
        cache_dir: Some(dir.join("cache")),
        progress: false,
    };
    let target = 100;
    for split in [&ds.train, &ds.test] {
        let plain = prepare_all(split, &settings(None), "t").expect("plain");
        let canonical = prepare_all(split, &settings(Some(target)), "t").expect("canonical");
        for (p, c) in plain.iter().zip(&canonical) {
            for v in &c.variants {
                assert!(
                    about(v.num_edges(), target),
                    "{}: {} edges",
                    c.entry.path.display(),
                    v.num_edges()
                );
            }
            // The plain test mesh is read as it is; canonical differs from it.
            assert_ne!(p.variants[0].num_edges(), c.variants[0].num_edges());
        }
    }
    // The canonical entries are cached apart from the plain ones.
    let count = || std::fs::read_dir(dir.join("cache")).expect("cache").count();
    assert_eq!(count(), 2 * (ds.train.len() + ds.test.len()));
    // Pre-simplification (`model.canonical_presimplify`) has entries of its own, and on these
    // small meshes (below 4 x 100 edges) the same variants: it changes no seed.
    let mut with = settings(Some(target));
    if let Some(c) = with.canonical.as_mut() {
        c.presimplify = 4;
    }
    for split in [&ds.train, &ds.test] {
        let before = prepare_all(split, &settings(Some(target)), "t").expect("canonical");
        let after = prepare_all(split, &with, "t").expect("presimplify");
        for (b, a) in before.iter().zip(&after) {
            for (vb, va) in b.variants.iter().zip(&a.variants) {
                assert_eq!(vb.num_edges(), va.num_edges());
                assert_eq!(vb.features, va.features, "{}", a.entry.path.display());
            }
        }
    }
    assert_eq!(count(), 3 * (ds.train.len() + ds.test.len()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_canonical_model_reads_every_input_canonicalised() {
    let dir = common::temp_dir("canonical-model");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let mut config = common::tiny_config(&root, &dir.join("cache"), 4);
    config.run.out = dir.join("run");
    config.run.export_pooled = 0;
    config.model.canonical_edges = 90;
    train(&config, false, &default_device()).expect("train");
    let json = dir.join("run/last/model.json");
    let meta = ModelMeta::load(&json).expect("model.json");
    let presimplify = quadmesh_train::DEFAULT_CANONICAL_PRESIMPLIFY;
    assert_eq!(
        meta.model.canonical(),
        Some(Canonical {
            presimplify,
            ..plain(90)
        })
    );

    // eval reads a data set of test meshes alone (no train folders) as it reads the whole.
    let test_only = dir.join("test-only");
    for class in ["ball", "ring"] {
        common::copy_tree(
            &root.join(class).join("test"),
            &test_only.join(class).join("test"),
        );
    }
    let device = default_device();
    let whole = eval(&dir.join("run/last"), &root, &device).expect("eval");
    let alone =
        eval(&dir.join("run/last"), &test_only, &device).expect("eval of test meshes alone");
    assert_eq!(whole.confusion, alone.confusion);

    // A mesh of another resolution than the training meshes.
    let mesh_path = dir.join("sphere.obj");
    common::put(&mesh_path, &cube_sphere(7, true).mesh());
    let (_, with) = predict(
        &dir.join("run/last"),
        std::slice::from_ref(&mesh_path),
        &device,
    )
    .expect("predict");
    // The same weights reading the mesh as it is predict something else.
    let text = std::fs::read_to_string(&json).expect("read");
    let off = text.replace("\"canonical_edges\": 90", "\"canonical_edges\": 0");
    assert_ne!(off, text, "model.json spells the field");
    std::fs::write(&json, off).expect("write");
    let (_, without) = predict(&dir.join("run/last"), &[mesh_path], &device).expect("predict");
    assert_ne!(with[0].probabilities, without[0].probabilities);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn canonical_edges_are_refused_for_segmentation_and_below_the_minimum() {
    let dir = common::temp_dir("canonical-config");
    let mut config = common::tiny_config(&dir, &dir.join("cache"), 1);
    config.model.canonical_edges = 8;
    let err = config.validate().expect_err("too small");
    assert!(
        matches!(
            err,
            TrainError::InvalidConfig {
                field: "model.canonical_edges",
                ..
            }
        ),
        "{err}"
    );
    config.model.canonical_edges = 200;
    assert!(config.validate().is_ok());
    config.task = Task::Segmentation;
    config.augment.retess = false;
    let err = config.validate().expect_err("segmentation");
    assert!(err.to_string().contains("classification only"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
