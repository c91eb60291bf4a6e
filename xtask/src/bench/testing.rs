//! Test helpers.

use std::path::{Path, PathBuf};

/// A fresh folder under the system's temporary folder, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates `xtask-bench-<tag>-<pid>` (emptied first if a crashed run left it).
    pub fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("xtask-bench-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create a temporary folder");
        Self(p)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
