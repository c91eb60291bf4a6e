//! Command-line paths to mesh files: a folder stands for every mesh file under it.

use std::path::{Path, PathBuf};

/// One input of `check` or `features`.
#[derive(Debug, PartialEq, Eq)]
pub enum Input {
    /// A path to read as a mesh (a file argument, or a mesh file found in a folder).
    Mesh(PathBuf),
    /// A folder argument that could not be walked or holds no mesh file: the folder and
    /// the problem.
    Bad(PathBuf, String),
}

/// Whether a file name is one the mesh readers take (`.obj`, `.off`, `.obj.gz`,
/// `.off.gz`, any case).
fn is_mesh_name(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    [".obj", ".off", ".obj.gz", ".off.gz"]
        .iter()
        .any(|ext| name.ends_with(ext))
}

/// Every argument in order; a folder becomes the mesh files under it, recursively, sorted
/// by path (other files are left out; symbolic links to folders are not followed). A
/// folder argument without any mesh file, or a folder that cannot be read, is one
/// [`Input::Bad`].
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
            out.push(Input::Mesh(arg.clone()));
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
            out.push(Input::Mesh(path));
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
}
