//! The data-set folder layout shared by every crate that reads or writes
//! one: `<root>/<class>/<split>/<stem>.<ext>`, with [`Split`] naming the
//! `train/` and `test/` folders and [`mesh_stem`] taking a mesh file's name
//! apart from its extension.

use std::fmt;
use std::path::Path;

use crate::io::MeshFormat;

/// A split of a data set: the `train/` or the `test/` folder of a class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Split {
    /// The `train/` folder.
    Train,
    /// The `test/` folder.
    Test,
}

impl Split {
    /// Both splits, training first.
    pub const ALL: [Split; 2] = [Split::Train, Split::Test];

    /// The folder name: `train` or `test`.
    #[must_use]
    pub fn dir(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }

    /// The split whose folder name is `name` (exactly `train` or `test`).
    #[must_use]
    pub fn from_dir(name: &str) -> Option<Split> {
        Split::ALL.into_iter().find(|s| s.dir() == name)
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.dir())
    }
}

/// The file name of a mesh without its mesh extension (`12.off.gz` -> `12`,
/// `Cat.OBJ` -> `Cat`), or `None` if [`MeshFormat::from_path`] does not take
/// the name (not `.obj`, `.off`, `.obj.gz`, `.off.gz` in any case, or not
/// UTF-8) or nothing is left before the extension.
#[must_use]
pub fn mesh_stem(path: &Path) -> Option<&str> {
    let (_, gz) = MeshFormat::from_path(path)?;
    let name = path.file_name()?.to_str()?;
    // ".obj" / ".off" are 4 ASCII bytes, ".gz" 3: the cut is a char boundary
    let ext = if gz { 7 } else { 4 };
    let stem = &name[..name.len() - ext];
    (!stem.is_empty()).then_some(stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_folders_round_trip() {
        for s in Split::ALL {
            assert_eq!(Split::from_dir(s.dir()), Some(s));
            assert_eq!(s.to_string(), s.dir());
        }
        assert_eq!(Split::Train.dir(), "train");
        assert_eq!(Split::Test.dir(), "test");
        assert_eq!(Split::from_dir("Train"), None);
        assert_eq!(Split::from_dir("val"), None);
    }

    /// A name that is not UTF-8 is still a mesh name by its extension (a folder walk
    /// reads it); it has no `&str` stem.
    #[cfg(unix)]
    #[test]
    fn mesh_names_need_not_be_utf8() {
        use std::os::unix::ffi::OsStrExt;
        let name = Path::new(std::ffi::OsStr::from_bytes(b"caf\xe9.OFF.gz"));
        assert_eq!(MeshFormat::from_path(name), Some((MeshFormat::Off, true)));
        let other = Path::new(std::ffi::OsStr::from_bytes(b"caf\xe9.ply"));
        assert_eq!(MeshFormat::from_path(other), None);
        assert_eq!(mesh_stem(name), None);
    }

    #[test]
    fn mesh_stems() {
        let check = |name: &str, want: Option<&str>| {
            assert_eq!(mesh_stem(Path::new(name)), want, "{name}");
        };
        check("12.off.gz", Some("12"));
        check("a/b/Cat.OBJ", Some("Cat"));
        check("x.obj.GZ", Some("x"));
        check("v1.2.off", Some("v1.2"));
        check("é.off", Some("é"));
        check("a.gz.obj", Some("a.gz"));
        check(".obj", None);
        check("x.ply", None);
        check("x.gz", None);
        check("obj", None);
    }
}
