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
//! is not (or a folder holds none), and 2 when no file was given. Uses only quadmesh-core
//! and std.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use quadmesh_core::{BuildOptions, read_mesh_with};

use crate::walk::{Input, expand};

/// Check every file in `paths`, printing one line each to standard output.
/// Returns exit status 1 if any file is invalid, 2 if `paths` is empty.
pub fn run(paths: &[PathBuf]) -> ExitCode {
    if paths.is_empty() {
        eprintln!("usage: quadmesh check FILE|DIR...");
        return ExitCode::from(2);
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    ExitCode::from(check_to(paths, &mut out))
}

/// The line printed for one file, and whether the file is valid.
pub fn check_line(path: &std::path::Path) -> (String, bool) {
    match read_mesh_with(path, &BuildOptions::default()) {
        Ok((m, report)) => {
            let mut line = format!(
                "{}: ok  V={} E={} F={}  boundary_edges={} genus={} components={}",
                path.display(),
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
        Err(e) => (format!("{}: error: {e}", path.display()), false),
    }
}

/// Check every file (folders: every mesh file under them), writing one line each to `out`;
/// returns the exit
/// status (0 all valid, 1 some invalid, 2 no paths). A closed output (for
/// example `quadmesh check *.obj | head`) stops printing but not the status.
pub fn check_to(paths: &[PathBuf], out: &mut impl Write) -> u8 {
    if paths.is_empty() {
        return 2;
    }
    let mut all_ok = true;
    let mut printing = true;
    for input in expand(paths) {
        let (line, ok) = match input {
            Input::Mesh(p) => check_line(&p),
            Input::Bad(p, problem) => (format!("{}: error: {problem}", p.display()), false),
        };
        all_ok &= ok;
        if printing && writeln!(out, "{line}").is_err() {
            printing = false;
        }
    }
    let _ = out.flush();
    if all_ok { 0 } else { 1 }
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

        let mut out = Vec::new();
        assert_eq!(check_to(std::slice::from_ref(&good), &mut out), 0);
        let text = String::from_utf8(out).expect("utf8");
        assert_eq!(
            text,
            format!(
                "{}: ok  V=4 E=4 F=1  boundary_edges=4 genus=0 components=1  dropped_unused_vertices=1\n",
                good.display()
            )
        );

        let mut out = Vec::new();
        let paths = [good.clone(), bad.clone(), missing.clone()];
        assert_eq!(check_to(&paths, &mut out), 1);
        let text = String::from_utf8(out).expect("utf8");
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
        assert_eq!(check_to(&[], &mut Vec::new()), 2);
        let _ = std::fs::remove_dir_all(&d);
    }
}
