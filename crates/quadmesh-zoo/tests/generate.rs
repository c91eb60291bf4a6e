//! End-to-end checks of the generator on cheap settings.

use std::path::PathBuf;

use quadmesh_core::{Mesh, read_mesh, write_obj};
use quadmesh_zoo::{
    Class, Creature, Part, Split, ZooOptions, generate_dataset, generate_instance, instance_name,
    write_creature,
};

/// Coarse, unsimplified: the grid step alone lands in 300..=700 edges.
fn quick() -> ZooOptions {
    ZooOptions::quick()
}

/// Small but simplified: a few thousand raw quads down to 600..=900 edges.
fn simplified() -> ZooOptions {
    ZooOptions {
        raw_faces: 2500,
        feature_cells: 1.0,
        edge_range: (600, 900),
        ..ZooOptions::default()
    }
}

fn obj_bytes(mesh: &Mesh) -> Vec<u8> {
    let mut out = Vec::new();
    write_obj(mesh, &mut out).expect("writing to memory");
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-zoo-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Everything a generated creature must satisfy.
fn check(c: &Creature, opts: &ZooOptions) {
    let m = &c.mesh;
    let what = format!("{} #{}", c.class, c.index);
    m.check_invariants()
        .unwrap_or_else(|v| panic!("{what}: {v}"));
    assert!(m.is_pure_quad(), "{what}");
    assert!(m.is_compact(), "{what}");
    assert_eq!(m.num_boundary_edges(), 0, "{what}: open");
    assert_eq!(m.num_components(), 1, "{what}: components");
    assert_eq!(m.genus(), 0, "{what}: genus");
    let (lo, hi) = opts.edge_range;
    assert!(
        (lo..=hi).contains(&m.num_edges()),
        "{what}: {} edges",
        m.num_edges()
    );
    let (blo, bhi) = m.bounding_box().expect("non-empty");
    assert!(blo.min_element() >= -1.0 - 1e-9 && bhi.max_element() <= 1.0 + 1e-9);
    assert!(
        (bhi - blo).max_element() > 1.99,
        "{what}: normalised to [-1, 1]"
    );
    assert_eq!(c.face_parts.len(), m.num_faces(), "{what}");
    assert_eq!(c.edge_parts.len(), m.num_edges(), "{what}");
    let allowed = c.class.parts();
    for p in c.face_parts.iter().chain(&c.edge_parts) {
        assert!(allowed.contains(p), "{what}: part {p} not in {allowed:?}");
    }
    // The body and at least one other part are present.
    assert!(c.face_parts.contains(&Part::Body), "{what}");
    assert!(c.face_parts.iter().any(|&p| p != Part::Body), "{what}");
    // Each edge's label is one of its faces' labels.
    let faces: Vec<_> = m.faces().collect();
    for (k, e) in m.edges().enumerate() {
        let sides: Vec<Part> = m
            .edge_faces(e)
            .into_iter()
            .flatten()
            .map(|f| c.face_parts[faces.iter().position(|&g| g == f).expect("live face")])
            .collect();
        assert!(sides.contains(&c.edge_parts[k]), "{what}: edge {k}");
    }
}

#[test]
fn quick_instances_are_valid_closed_single_component_quad_meshes() {
    let opts = quick();
    for class in Class::ALL {
        for index in 0..2 {
            let c =
                generate_instance(class, index, opts.seed, &opts).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!((c.class, c.index), (class, index));
            check(&c, &opts);
        }
    }
}

#[test]
fn simplified_instances_land_in_the_edge_range() {
    let opts = simplified();
    for class in Class::ALL {
        let c = generate_instance(class, 0, opts.seed, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert!(c.raw_faces > c.mesh.num_faces(), "{class}: was simplified");
        check(&c, &opts);
    }
}

#[test]
fn same_seed_gives_identical_bytes_and_other_indices_differ() {
    let opts = quick();
    for class in [Class::Spider, Class::Bird] {
        let a = generate_instance(class, 3, 42, &opts).expect("a");
        let b = generate_instance(class, 3, 42, &opts).expect("b");
        assert_eq!(obj_bytes(&a.mesh), obj_bytes(&b.mesh), "{class}");
        assert_eq!(a, b, "{class}");
        let c = generate_instance(class, 4, 42, &opts).expect("c");
        assert_ne!(obj_bytes(&a.mesh), obj_bytes(&c.mesh), "{class}: index");
        let d = generate_instance(class, 3, 43, &opts).expect("d");
        assert_ne!(obj_bytes(&a.mesh), obj_bytes(&d.mesh), "{class}: seed");
    }
}

#[test]
fn written_files_reload_to_the_same_mesh_and_labels() {
    let opts = quick();
    let dir = temp_dir("write");
    let c = generate_instance(Class::Quadruped, 0, opts.seed, &opts).expect("instance");
    let (obj, bytes) = write_creature(&dir, &c).expect("write");
    assert!(bytes > 0);
    assert_eq!(obj, dir.join("quadruped_00.obj"));
    assert_eq!(read_mesh(&obj).expect("reload"), c.mesh);
    for (ext, want) in [("eseg", &c.edge_parts), ("fseg", &c.face_parts)] {
        let text = std::fs::read_to_string(obj.with_extension(ext)).expect("labels");
        let got: Vec<Part> = text
            .lines()
            .map(|l| Part::from_id(l.parse().expect("integer")).expect("known part"))
            .collect();
        assert_eq!(&got, want, "{ext}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dataset_layout_and_report() {
    let opts = ZooOptions {
        classes: vec![Class::Snake, Class::Spider],
        per_class: 3,
        train: 2,
        ..quick()
    };
    let dir = temp_dir("dataset");
    let report = generate_dataset(&dir, &opts).expect("dataset");
    assert_eq!(report.classes.len(), 2);
    assert_eq!(report.files, 2 * 3 * 3 + 2);
    for r in &report.classes {
        assert_eq!((r.meshes, r.train), (3, 2));
        assert!(r.min_edges >= 300 && r.max_edges <= 700 && r.min_edges <= r.max_edges);
        for index in 0..3 {
            let split = if index < 2 { Split::Train } else { Split::Test };
            let path = dir
                .join(r.class.name())
                .join(split.dir())
                .join(format!("{}.obj", instance_name(r.class, index)));
            let mesh = read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
            let eseg = std::fs::read_to_string(path.with_extension("eseg")).expect("eseg");
            assert_eq!(eseg.lines().count(), mesh.num_edges());
            let fseg = std::fs::read_to_string(path.with_extension("fseg")).expect("fseg");
            assert_eq!(fseg.lines().count(), mesh.num_faces());
        }
    }
    let parts = std::fs::read_to_string(dir.join("parts.txt")).expect("parts");
    assert_eq!(parts.lines().count(), Part::ALL.len());
    assert!(parts.starts_with("0 body\n1 head\n"));
    let manifest = std::fs::read_to_string(dir.join("manifest.tsv")).expect("manifest");
    assert_eq!(manifest.lines().count(), 1 + 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_are_refused() {
    let cases: Vec<(&str, ZooOptions)> = vec![
        (
            "range",
            ZooOptions {
                edge_range: (900, 800),
                ..quick()
            },
        ),
        (
            "split",
            ZooOptions {
                train: 9,
                per_class: 3,
                ..quick()
            },
        ),
        (
            "attempts",
            ZooOptions {
                max_attempts: 0,
                ..quick()
            },
        ),
        (
            "cells",
            ZooOptions {
                feature_cells: f64::NAN,
                ..quick()
            },
        ),
    ];
    for (name, opts) in cases {
        let err = generate_instance(Class::Snake, 0, 1, &opts).expect_err(name);
        assert!(
            matches!(err, quadmesh_zoo::ZooError::InvalidOptions { .. }),
            "{name}: {err}"
        );
    }
}
