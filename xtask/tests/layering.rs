//! Architecture invariant: the topology crates (core, ops, features, zoo)
//! never depend on Burn or any other ML crate, directly or transitively.
//!
//! The check reads the committed `Cargo.lock` and nothing else: no `cargo metadata`, no
//! network, no cargo home. `cargo metadata --offline` needs every package of the lock file
//! for every platform in the cargo home, while a build downloads only what this platform
//! compiles, so a check built on it failed on a fresh machine after the README's commands.
//!
//! The lock file is stricter than the build: it lists the dependencies of every platform and,
//! for workspace members, their dev-dependencies as well. So a topology crate fails here if
//! an ML crate is reachable from it through any dependency of any kind on any platform; a
//! future ML dev-dependency of a topology crate would fail too, which is intended (tests of
//! those crates must not need Burn either). Because `cargo test --locked` refuses a stale
//! lock file, the lock file the check reads is the one the build used.

use std::collections::{BTreeSet, HashMap};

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

/// One `[[package]]` entry of a lock file.
#[derive(Debug, Default)]
struct Package {
    name: String,
    version: String,
    /// As written: `name`, `name version` or `name version (source)`.
    deps: Vec<String>,
}

/// The value of a `key = "value"` line.
fn string_value(line: &str, key: &str) -> Option<String> {
    let rest = line
        .strip_prefix(key)?
        .trim_start()
        .strip_prefix('=')?
        .trim();
    Some(rest.trim_matches('"').to_string())
}

/// Parses the parts of a version-4 (or 3) `Cargo.lock` that the check needs.
fn parse_lock(text: &str) -> Result<Vec<Package>, String> {
    let mut packages = Vec::new();
    let mut cur: Option<Package> = None;
    let mut in_deps = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line == "[[package]]" {
            packages.extend(cur.take());
            cur = Some(Package::default());
            in_deps = false;
            continue;
        }
        if line.starts_with('[') && !in_deps {
            // another table ([metadata], [[patch.unused]]): not a package
            packages.extend(cur.take());
            continue;
        }
        let Some(p) = cur.as_mut() else { continue };
        if in_deps {
            if line == "]" {
                in_deps = false;
            } else if let Some(d) = line.strip_suffix(',').unwrap_or(line).strip_prefix('"') {
                p.deps.push(d.trim_end_matches('"').to_string());
            } else if !line.is_empty() {
                return Err(format!(
                    "Cargo.lock:{}: unexpected line in dependencies: {raw}",
                    i + 1
                ));
            }
        } else if let Some(v) = string_value(line, "name") {
            p.name = v;
        } else if let Some(v) = string_value(line, "version") {
            p.version = v;
        } else if line.starts_with("dependencies") {
            if line.ends_with("[]") {
                continue;
            }
            if !line.ends_with('[') {
                return Err(format!(
                    "Cargo.lock:{}: expected `dependencies = [`: {raw}",
                    i + 1
                ));
            }
            in_deps = true;
        }
    }
    packages.extend(cur);
    if packages
        .iter()
        .any(|p| p.name.is_empty() || p.version.is_empty())
    {
        return Err("Cargo.lock: a [[package]] without name or version".into());
    }
    Ok(packages)
}

/// For each topology crate of `packages`, the ML crates reachable from it. Errors when a
/// dependency cannot be resolved or a topology crate is missing.
fn ml_reachable(packages: &[Package]) -> Result<Vec<(String, Vec<String>)>, String> {
    // "name" resolves when the name is unique; "name version" always
    let mut by_name: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, p) in packages.iter().enumerate() {
        by_name.entry(p.name.as_str()).or_default().push(i);
    }
    let resolve = |dep: &str| -> Result<usize, String> {
        let mut words = dep.split_whitespace();
        let name = words.next().unwrap_or_default();
        let version = words.next();
        let candidates = by_name.get(name).map(Vec::as_slice).unwrap_or_default();
        let hits: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&i| version.is_none_or(|v| packages[i].version == v))
            .collect();
        match hits.as_slice() {
            [one] => Ok(*one),
            [] => Err(format!("Cargo.lock: dependency `{dep}` names no package")),
            _ => Err(format!("Cargo.lock: dependency `{dep}` is ambiguous")),
        }
    };
    let mut out = Vec::new();
    for root in TOPOLOGY_CRATES {
        let start = match by_name.get(root).map(Vec::as_slice) {
            Some([one]) => *one,
            _ => return Err(format!("Cargo.lock: no single package `{root}`")),
        };
        let mut seen = BTreeSet::from([start]);
        let mut stack = vec![start];
        while let Some(cur) = stack.pop() {
            for dep in &packages[cur].deps {
                let d = resolve(dep)?;
                if seen.insert(d) {
                    stack.push(d);
                }
            }
        }
        let ml: Vec<String> = seen
            .iter()
            .map(|&i| &packages[i])
            .filter(|p| is_ml(&p.name))
            .map(|p| format!("{} {}", p.name, p.version))
            .collect();
        out.push((root.to_string(), ml));
    }
    Ok(out)
}

#[test]
fn topology_crates_have_no_ml_dependency() {
    let lock = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.lock");
    let text = std::fs::read_to_string(&lock).expect("the workspace's Cargo.lock is readable");
    let packages = parse_lock(&text).expect("Cargo.lock parses");
    // sanity: the lock file really holds the ML stack the check looks for
    assert!(
        packages.iter().any(|p| p.name == "burn"),
        "Cargo.lock lists burn (the check would prove nothing otherwise)"
    );
    let reach = ml_reachable(&packages).expect("every dependency resolves");
    assert_eq!(reach.len(), TOPOLOGY_CRATES.len());
    for (name, ml) in reach {
        assert!(
            ml.is_empty(),
            "{name} depends on ML crates {ml:?}: the topology crates must stay free of Burn"
        );
    }
}

/// A small lock file in the real format: `quadmesh-ops` reaches burn through `helper`.
const SYNTHETIC_LOCK: &str = r#"
version = 4

[[package]]
name = "burn"
version = "0.22.1"
source = "registry+https://github.com/rust-lang/crates.io-index"

[[package]]
name = "helper"
version = "1.0.0"
dependencies = [
 "burn",
]

[[package]]
name = "glam"
version = "0.34.3"

[[package]]
name = "glam"
version = "0.29.0"

[[package]]
name = "quadmesh-core"
version = "0.1.0"
dependencies = [
 "glam 0.34.3",
]

[[package]]
name = "quadmesh-ops"
version = "0.1.0"
dependencies = [
 "helper 1.0.0 (registry+https://github.com/rust-lang/crates.io-index)",
 "quadmesh-core",
]

[[package]]
name = "quadmesh-features"
version = "0.1.0"
dependencies = [
 "quadmesh-core",
]

[[package]]
name = "quadmesh-zoo"
version = "0.1.0"
dependencies = [
 "quadmesh-ops",
]
"#;

#[test]
fn check_finds_an_ml_crate_reached_through_another() {
    let packages = parse_lock(SYNTHETIC_LOCK).expect("synthetic lock parses");
    assert_eq!(packages.len(), 8);
    let reach: HashMap<String, Vec<String>> = ml_reachable(&packages)
        .expect("resolves")
        .into_iter()
        .collect();
    assert!(reach["quadmesh-core"].is_empty());
    assert!(reach["quadmesh-features"].is_empty());
    assert_eq!(reach["quadmesh-ops"], vec!["burn 0.22.1".to_string()]);
    // zoo reaches burn through ops
    assert_eq!(reach["quadmesh-zoo"], vec!["burn 0.22.1".to_string()]);
}

#[test]
fn check_refuses_what_it_cannot_resolve() {
    // `glam` alone is ambiguous when two versions are locked
    let ambiguous = SYNTHETIC_LOCK.replace(" \"glam 0.34.3\",", " \"glam\",");
    let err = ml_reachable(&parse_lock(&ambiguous).expect("parses")).expect_err("refused");
    assert!(err.contains("ambiguous"), "{err}");
    // a missing topology crate is an error, not a pass
    let missing = SYNTHETIC_LOCK.replace("name = \"quadmesh-zoo\"", "name = \"other\"");
    let err = ml_reachable(&parse_lock(&missing).expect("parses")).expect_err("refused");
    assert!(err.contains("quadmesh-zoo"), "{err}");
}

#[test]
fn ml_marker_recognises_burn() {
    assert!(is_ml("burn-core"));
    assert!(is_ml("burn"));
    assert!(!is_ml("glam"));
}
