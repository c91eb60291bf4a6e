//! Command-line paths to mesh files: a folder stands for every mesh file under it. Only
//! regular files are read (after following links): an argument or folder entry that is a
//! FIFO (which would block the reader), a socket or a device (`/dev/zero` never ends) is
//! reported in one line and skipped.

use std::path::{Path, PathBuf};

use quadmesh_core::MeshFormat;

/// One input of `check` or `features`.
#[derive(Debug, PartialEq, Eq)]
pub enum Input {
    /// A path to read as a mesh (a file argument, or a mesh file found in a folder).
    Mesh(PathBuf),
    /// A folder argument that could not be walked or holds no mesh file, or an entry that is
    /// not a regular file: the path and the problem.
    Bad(PathBuf, String),
}

/// What `path` is when it exists but is neither a regular file nor a folder after following
/// links (`a FIFO`, `a character device`, ...); `None` otherwise (a missing path is the
/// reader's to report).
pub fn not_regular(path: &Path) -> Option<&'static str> {
    let meta = std::fs::metadata(path).ok()?;
    if meta.is_file() || meta.is_dir() {
        return None;
    }
    Some(kind(&meta.file_type()))
}

#[cfg(unix)]
fn kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn kind(_: &std::fs::FileType) -> &'static str {
    "not a file"
}

/// A mesh path, or why it is skipped.
fn mesh_input(path: PathBuf) -> Input {
    match not_regular(&path) {
        Some(kind) => Input::Bad(path, format!("not a regular file ({kind}); skipped")),
        None => Input::Mesh(path),
    }
}

/// Whether a file name is one the mesh readers take (quadmesh-core's one rule,
/// [`MeshFormat::from_path`]).
fn is_mesh_name(path: &Path) -> bool {
    MeshFormat::from_path(path).is_some()
}

/// Every argument in order; a folder becomes the mesh files under it, recursively, sorted
/// by path (other files are left out; symbolic links to folders are not followed). A
/// folder argument without any mesh file, a folder that cannot be read, and a path that is
/// not a regular file ([`not_regular`]) are each one [`Input::Bad`].
pub fn expand(args: &[PathBuf]) -> Vec<Input> {
    let mut out = Vec::new();
    for arg in args {
        if arg.is_dir() {
            let before = out.len();
            walk(arg, &mut out);
            if out.len() == before {
                out.push(Input::Bad(
                    arg.clone(),
                    "no mesh files (.obj, .off, .obj.gz, .off.gz) in this folder".to_owned(),
                ));
            }
        } else {
            out.push(mesh_input(arg.clone()));
        }
    }
    out
}

fn walk(dir: &Path, out: &mut Vec<Input>) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            out.push(Input::Bad(dir.to_owned(), format!("cannot read: {e}")));
            return;
        }
    };
    let mut items: Vec<(PathBuf, bool)> = Vec::new();
    for entry in entries {
        match entry {
            Ok(e) => {
                let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                items.push((e.path(), is_dir));
            }
            Err(e) => out.push(Input::Bad(dir.to_owned(), format!("cannot read: {e}"))),
        }
    }
    items.sort();
    for (path, is_dir) in items {
        if is_dir {
            walk(&path, out);
        } else if is_mesh_name(&path) {
            out.push(mesh_input(path));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_expand_to_sorted_mesh_files() {
        let d = std::env::temp_dir().join(format!("quadmesh-cli-walk-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        for f in [
            "b/z.OBJ",
            "b/a.off.gz",
            "a.obj",
            "notes.txt",
            "c/deep/x.off",
        ] {
            let p = d.join(f);
            std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
            std::fs::write(&p, "").expect("write");
        }
        std::fs::create_dir_all(d.join("empty")).expect("mkdir");
        let file = d.join("a.obj");
        let got = expand(&[d.clone(), file.clone(), d.join("empty")]);
        let mesh = |p: &str| Input::Mesh(d.join(p));
        assert_eq!(
            got,
            [
                mesh("a.obj"),
                mesh("b/a.off.gz"),
                mesh("b/z.OBJ"),
                mesh("c/deep/x.off"),
                Input::Mesh(file),
                Input::Bad(
                    d.join("empty"),
                    "no mesh files (.obj, .off, .obj.gz, .off.gz) in this folder".to_owned()
                ),
            ]
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn entries_that_are_not_regular_files_are_reported() {
        let d = std::env::temp_dir().join(format!("quadmesh-cli-walk-dev-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("mkdir");
        std::fs::write(d.join("a.obj"), "").expect("write");
        std::os::unix::fs::symlink("/dev/null", d.join("null.obj")).expect("symlink");
        std::os::unix::fs::symlink(d.join("a.obj"), d.join("b.obj")).expect("symlink");
        let got = expand(std::slice::from_ref(&d));
        assert_eq!(
            got,
            [
                Input::Mesh(d.join("a.obj")),
                Input::Mesh(d.join("b.obj")),
                Input::Bad(
                    d.join("null.obj"),
                    "not a regular file (a character device); skipped".to_owned()
                ),
            ]
        );
        assert_eq!(not_regular(&d.join("missing.obj")), None);
        assert_eq!(not_regular(&d), None);
        let _ = std::fs::remove_dir_all(&d);
    }
}
