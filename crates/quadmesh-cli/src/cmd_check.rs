//! `quadmesh check FILE...`: validate mesh files and print their topology.
//!
//! One line per file, in the order given; a folder stands for the mesh files under it
//! (recursively, sorted by path):
//!
//! ```text
//! PATH: ok  V=8 E=12 F=6  boundary_edges=0 genus=0 components=1
//! PATH: ok  V=4 E=4 F=1  boundary_edges=4 genus=0 components=1  dropped_unused_vertices=2
//! PATH: error: PATH:5: face 0 has 3 corners, expected a quad (4)
//! FOLDER: error: no mesh files (.obj, .off, .obj.gz, .off.gz) in this folder
//! ```
//!
//! The exit status is 0 when every file is a valid pure-quad mesh, 1 when any
//! is not (or a folder holds none, or an entry that is not a regular file), and 2 when no
//! file was given. A name that could split its line (a newline in it, not UTF-8, ...) is
//! written quoted, with escapes (`crate::out::shown`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use quadmesh_core::{BuildOptions, read_mesh_with};

use crate::out::{CmdResult, Out, StdoutError, escape_controls, shown};
use crate::walk::{Input, expand};

/// Check every file in `paths`, printing one line each to `out`. Exit status 1 if any file
/// is invalid, 2 if `paths` is empty.
pub fn run(paths: &[PathBuf], out: &mut Out) -> CmdResult {
    check_to(paths, out).map(ExitCode::from)
}

/// The line printed for one file, and whether the file is valid. The file's name is written
/// by [`shown`] (quoted when it could split the line), the problem with its control
/// characters escaped.
pub fn check_line(path: &Path) -> (String, bool) {
    match read_mesh_with(path, &BuildOptions::default()) {
        Ok((m, report)) => {
            let mut line = format!(
                "{}: ok  V={} E={} F={}  boundary_edges={} genus={} components={}",
                shown(path),
                m.num_vertices(),
                m.num_edges(),
                m.num_faces(),
                m.num_boundary_edges(),
                m.genus(),
                m.num_components(),
            );
            if report.unused_vertices_dropped > 0 {
                line += &format!(
                    "  dropped_unused_vertices={}",
                    report.unused_vertices_dropped
                );
            }
            (line, true)
        }
        Err(e) => (error_line(path, &e.to_string()), false),
    }
}

fn error_line(path: &Path, problem: &str) -> String {
    format!("{}: error: {}", shown(path), escape_controls(problem))
}

/// Check every file (folders: every mesh file under them), writing one line each to `out`;
/// returns the exit status (0 all valid, 1 some invalid, 2 no paths), or the failed write
/// that stopped it.
pub fn check_to<W: Write>(paths: &[PathBuf], out: &mut Out<W>) -> Result<u8, StdoutError> {
    if paths.is_empty() {
        return Ok(2);
    }
    let mut all_ok = true;
    for input in expand(paths) {
        let (line, ok) = match input {
            Input::Mesh(p) => check_line(&p),
            Input::Bad(p, problem) => (error_line(&p, &problem), false),
        };
        all_ok &= ok;
        out.line(line)?;
    }
    out.flush()?;
    Ok(if all_ok { 0 } else { 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("quadmesh-cli-check-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("temp dir");
        d
    }

    #[test]
    fn prints_one_line_per_file_and_sets_the_status() {
        let d = temp_dir();
        let square = "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 2 3 4 5\n";
        let good = d.join("square.obj");
        std::fs::write(&good, square).expect("write");
        let bad = d.join("tri.off");
        std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").expect("write");
        let missing = d.join("missing.obj");

        let mut out = Out::new(Vec::new());
        assert_eq!(
            check_to(std::slice::from_ref(&good), &mut out).expect("out"),
            0
        );
        let text = String::from_utf8(out.into_inner()).expect("utf8");
        assert_eq!(
            text,
            format!(
                "{}: ok  V=4 E=4 F=1  boundary_edges=4 genus=0 components=1  dropped_unused_vertices=1\n",
                good.display()
            )
        );

        let mut out = Out::new(Vec::new());
        let paths = [good.clone(), bad.clone(), missing.clone()];
        assert_eq!(check_to(&paths, &mut out).expect("out"), 1);
        let text = String::from_utf8(out.into_inner()).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].contains(": ok  "));
        assert_eq!(
            lines[1],
            format!(
                "{0}: error: {0}:6: face 0 has 3 corners, expected a quad (4)",
                bad.display()
            )
        );
        assert!(lines[2].starts_with(&format!("{}: error: ", missing.display())));
        assert_eq!(check_to(&[], &mut Out::new(Vec::new())).expect("out"), 2);
        let _ = std::fs::remove_dir_all(&d);
    }
}
