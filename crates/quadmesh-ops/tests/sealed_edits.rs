//! The raw connectivity edits that may break a mesh (`quadmesh_core::unchecked`,
//! cargo feature `unchecked-edits`) are used only by quadmesh-core, by this
//! crate's operators and by tests. Cargo unifies features, so any crate
//! built next to quadmesh-ops could import them without asking: this test
//! reads the workspace's sources and manifests and names every file that
//! does.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files(&p, ext, out);
            }
        } else if name.ends_with(ext) {
            out.push(p);
        }
    }
}

/// Relative path with `/` separators.
fn rel(p: &Path) -> String {
    let root = root().canonicalize().expect("workspace root");
    let p = p.canonicalize().expect("file");
    p.strip_prefix(&root)
        .expect("inside the workspace")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Where the sealed edits may be named: quadmesh-core, quadmesh-ops' own
/// sources, and test or bench code of any crate.
fn may_use_unchecked(rel: &str) -> bool {
    rel.starts_with("crates/quadmesh-core/")
        || rel.starts_with("crates/quadmesh-ops/src/")
        || rel.split('/').any(|c| c == "tests" || c == "benches")
}

#[test]
fn only_the_operators_and_tests_name_the_unchecked_edits() {
    let mut rs = Vec::new();
    for dir in ["crates", "xtask", "fuzz"] {
        files(&root().join(dir), ".rs", &mut rs);
    }
    assert!(
        rs.iter()
            .any(|p| rel(p) == "crates/quadmesh-ops/src/ops/rotate.rs"),
        "the walk found the operators"
    );
    let offenders: Vec<String> = rs
        .iter()
        .map(|p| rel(p))
        .filter(|r| !may_use_unchecked(r))
        .filter(|r| {
            let text = std::fs::read_to_string(root().join(r)).expect("readable source");
            text.contains("unchecked::") || text.contains("UncheckedEdits")
        })
        .collect();
    assert!(
        offenders.is_empty(),
        "the sealed raw edits are named outside quadmesh-core, quadmesh-ops/src and tests: {offenders:?}"
    );
}

#[test]
fn only_quadmesh_ops_enables_unchecked_edits_outside_dev_dependencies() {
    let mut manifests = Vec::new();
    for dir in ["crates", "xtask", "fuzz"] {
        files(&root().join(dir), "Cargo.toml", &mut manifests);
    }
    assert!(manifests.len() >= 3, "the walk found the manifests");
    let mut offenders = Vec::new();
    for m in &manifests {
        let r = rel(m);
        if r == "crates/quadmesh-ops/Cargo.toml" || r == "crates/quadmesh-core/Cargo.toml" {
            continue;
        }
        let text = std::fs::read_to_string(m).expect("readable manifest");
        let mut section = String::new();
        for line in text.lines() {
            let t = line.trim();
            if t.starts_with('[') {
                section = t.to_string();
            } else if t.contains("unchecked-edits") && !t.starts_with('#') {
                let dev = section.contains("dev-dependencies");
                if !dev {
                    offenders.push(format!("{r} {section}"));
                }
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "`unchecked-edits` enabled outside dev-dependencies: {offenders:?}"
    );
}
