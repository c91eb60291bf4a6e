//! Normalisation statistics: accumulation, application, JSON and files.

use std::path::PathBuf;

use proptest::prelude::*;
use quadmesh_core::testing::{cube_sphere, grid, torus};
use quadmesh_features::{
    NUM_FEATURES, NormAccumulator, NormError, NormStats, STD_FLOOR, StatsProblem, compute,
};

/// Naive two-pass mean and population std per channel.
fn naive(rows: &[f32]) -> ([f64; 7], [f64; 7]) {
    let n = (rows.len() / NUM_FEATURES) as f64;
    let mut mean = [0.0; 7];
    for r in rows.chunks_exact(7) {
        (0..7).for_each(|k| mean[k] += f64::from(r[k]) / n);
    }
    let mut var = [0.0; 7];
    for r in rows.chunks_exact(7) {
        (0..7).for_each(|k| var[k] += (f64::from(r[k]) - mean[k]).powi(2) / n);
    }
    (mean, var.map(f64::sqrt))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-features-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Adding rows in any split and merge order gives the naive statistics.
    #[test]
    fn accumulation_matches_naive(
        rows in proptest::collection::vec(-10.0f32..10.0, 7..700),
        cut in any::<prop::sample::Index>(),
    ) {
        let rows = &rows[..rows.len() / 7 * 7];
        let at = cut.index(rows.len() / 7 + 1) * 7;
        let (mut a, mut b) = (NormAccumulator::new(), NormAccumulator::new());
        a.add_rows(&rows[..at]).expect("whole rows");
        b.add_rows(&rows[at..]).expect("whole rows");
        b.merge(&a);
        prop_assert_eq!(b.count(), (rows.len() / 7) as u64);
        let stats = b.finish().expect("non-empty");
        let (mean, std) = naive(rows);
        for k in 0..7 {
            prop_assert!((f64::from(stats.mean[k]) - mean[k]).abs() < 1e-4);
            prop_assert!((f64::from(stats.std[k]) - std[k].max(f64::from(STD_FLOOR))).abs() < 1e-4);
        }
    }
}

#[test]
fn applied_statistics_standardise_the_training_set() {
    let meshes = [
        cube_sphere(3, true).mesh(),
        torus(5, 7).mesh(),
        grid(4, 2).mesh(),
    ];
    let data: Vec<_> = meshes.iter().map(compute).collect();
    let stats = NormStats::from_edge_data(&data).expect("statistics");
    assert_eq!(
        stats.count as usize,
        meshes.iter().map(|m| m.num_edges()).sum::<usize>()
    );
    let mut all: Vec<f32> = data
        .iter()
        .flat_map(|d| d.features.iter().copied())
        .collect();
    stats.apply(&mut all).expect("whole rows");
    let (mean, std) = naive(&all);
    for k in 0..7 {
        assert!(mean[k].abs() < 1e-4, "channel {k} mean {}", mean[k]);
        // constant channels stay 0 instead of dividing by zero
        assert!(
            (std[k] - 1.0).abs() < 1e-3 || std[k] == 0.0,
            "channel {k} std {}",
            std[k]
        );
    }
}

#[test]
fn constant_channel_gets_the_floor() {
    let flat = compute(&grid(3, 3).mesh());
    let stats = NormStats::from_edge_data(std::slice::from_ref(&flat)).expect("statistics");
    assert_eq!(stats.std[0], STD_FLOOR); // every dihedral is pi
    let mut x = flat.features.clone();
    stats.apply(&mut x).expect("whole rows");
    assert!(x.iter().all(|v| v.is_finite()));
    // a hand-made zero std is floored too, never divided by
    let mut zero = stats.clone();
    zero.std = [0.0; 7];
    let mut y = flat.features;
    zero.apply(&mut y).expect("whole rows");
    assert!(y.iter().all(|v| v.is_finite()));
}

#[test]
fn shape_and_empty_errors() {
    let mut acc = NormAccumulator::new();
    assert!(matches!(acc.finish(), Err(NormError::Empty)));
    assert!(matches!(
        acc.add_rows(&[0.0; 8]),
        Err(NormError::Shape { len: 8 })
    ));
    assert_eq!(acc.count(), 0);
    let mut x = [0.0f32; 13];
    assert!(matches!(
        NormStats::identity().apply(&mut x),
        Err(NormError::Shape { len: 13 })
    ));
    assert!(matches!(
        NormStats::from_edge_data(&[]),
        Err(NormError::Empty)
    ));
    acc.add_rows(&[f32::NAN, 0., 0., 0., 0., 0., 0.])
        .expect("whole rows");
    assert!(matches!(
        acc.finish(),
        Err(NormError::NonFiniteInput { channel: 0 })
    ));
}

#[test]
fn json_and_file_round_trip() {
    let stats = NormStats::from_edge_data(&[compute(&torus(4, 6).mesh())]).expect("statistics");
    assert_eq!(
        NormStats::from_json(&stats.to_json()).expect("parse"),
        stats
    );
    let path = scratch("norm_stats.json");
    stats.save(&path).expect("save");
    assert_eq!(NormStats::load(&path).expect("load"), stats);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn file_errors_name_the_path() {
    let missing = scratch("does-not-exist.json");
    match NormStats::load(&missing) {
        Err(e @ NormError::Read { .. }) => {
            assert!(e.to_string().contains("does-not-exist.json"), "{e}")
        }
        other => panic!("expected a read error, got {other:?}"),
    }
    let bad = scratch("bad.json");
    std::fs::write(&bad, "{ not json").expect("write");
    match NormStats::load(&bad) {
        Err(e @ NormError::Json { .. }) => assert!(e.to_string().contains("bad.json"), "{e}"),
        other => panic!("expected a JSON error, got {other:?}"),
    }
    let _ = std::fs::remove_file(&bad);
    let dir = scratch("");
    assert!(matches!(
        NormStats::identity().save(&dir),
        Err(NormError::Write { .. })
    ));
}

/// One data-driven case: a JSON edit of valid statistics and the problem it
/// must be refused with.
fn check_invalid(edit: impl Fn(&mut serde_json::Value), expected: StatsProblem) {
    let mut v: serde_json::Value =
        serde_json::from_str(&NormStats::identity().to_json()).expect("valid JSON");
    edit(&mut v);
    match NormStats::from_json(&v.to_string()) {
        Err(NormError::Invalid { problem, .. }) => assert_eq!(problem, expected),
        other => panic!("expected {expected:?}, got {other:?}"),
    }
}

#[test]
fn invalid_statistics_are_refused() {
    check_invalid(
        |v| v["format"] = "other".into(),
        StatsProblem::WrongFormat {
            found: "other".into(),
        },
    );
    check_invalid(
        |v| v["version"] = 9.into(),
        StatsProblem::UnsupportedVersion { found: 9 },
    );
    check_invalid(
        |v| v["mean"] = serde_json::json!([0.0, 1.0]),
        StatsProblem::ChannelCount {
            field: "mean",
            found: 2,
        },
    );
    check_invalid(
        |v| v["std"] = serde_json::json!(vec![1.0; 8]),
        StatsProblem::ChannelCount {
            field: "std",
            found: 8,
        },
    );
    check_invalid(
        |v| v["std"][3] = 0.0.into(),
        StatsProblem::StdBelowFloor {
            channel: 3,
            value: 0.0,
        },
    );
    check_invalid(
        |v| v["mean"][6] = 1e39.into(), // overflows f32 to infinity
        StatsProblem::NonFinite {
            field: "mean",
            channel: 6,
        },
    );
}
