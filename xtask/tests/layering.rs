//! Architecture invariant: the topology crates (core, ops, features, zoo)
//! never depend on Burn or any other ML crate, directly or transitively.
//! Reads `cargo metadata` so that a new dependency anywhere in their
//! closure fails CI.

use std::collections::{BTreeSet, HashMap};
use std::process::Command;

const TOPOLOGY_CRATES: [&str; 4] = [
    "quadmesh-core",
    "quadmesh-ops",
    "quadmesh-features",
    "quadmesh-zoo",
];

/// Names that mark an ML dependency.
fn is_ml(name: &str) -> bool {
    name.starts_with("burn") || name.starts_with("cubecl") || name == "tch" || name == "ndarray"
}

#[test]
fn topology_crates_have_no_ml_dependency() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    // id -> name, and id -> normal (non-dev, non-build) dependency ids
    let mut name_of = HashMap::new();
    for p in meta["packages"].as_array().expect("packages") {
        name_of.insert(
            p["id"].as_str().unwrap_or_default().to_string(),
            p["name"].as_str().unwrap_or_default().to_string(),
        );
    }
    let mut deps: HashMap<String, Vec<String>> = HashMap::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve graph") {
        let id = node["id"].as_str().unwrap_or_default().to_string();
        let normal: Vec<String> = node["deps"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|d| {
                d["dep_kinds"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .any(|k| k["kind"].is_null())
            })
            .filter_map(|d| d["pkg"].as_str().map(str::to_string))
            .collect();
        deps.insert(id, normal);
    }
    let mut checked = 0;
    for (id, name) in &name_of {
        if !TOPOLOGY_CRATES.contains(&name.as_str()) {
            continue;
        }
        checked += 1;
        let mut seen = BTreeSet::new();
        let mut stack = vec![id.clone()];
        while let Some(cur) = stack.pop() {
            for d in deps.get(&cur).into_iter().flatten() {
                if seen.insert(d.clone()) {
                    stack.push(d.clone());
                }
            }
        }
        let ml: Vec<&String> = seen
            .iter()
            .filter_map(|d| name_of.get(d))
            .filter(|n| is_ml(n))
            .collect();
        assert!(
            ml.is_empty(),
            "{name} depends on ML crates {ml:?}: the topology crates must stay free of Burn"
        );
    }
    assert_eq!(
        checked,
        TOPOLOGY_CRATES.len(),
        "every topology crate was found in the workspace"
    );
}

#[test]
fn ml_marker_recognises_burn() {
    assert!(is_ml("burn-core"));
    assert!(is_ml("burn"));
    assert!(!is_ml("glam"));
}
