//! Peak memory of reading a mesh, against the mesh's own size.
//!
//! ```text
//! cargo run -p quadmesh-core --example read_peak -- [GRID] [--bombs] [--keep]
//! cargo run -p quadmesh-core --example read_peak -- child FILE
//! ```
//!
//! Writes a GRID x GRID quad grid (default 1000: a million faces) as `.obj`,
//! `.obj.gz`, `.off` and `.off.gz` in a temporary folder, then reads each in
//! a fresh child process (the high-water mark `VmHWM` of `/proc/self/status`
//! only grows, so one process per measurement) and prints the peak resident
//! memory the read added, after parsing (the polygon soup) and after
//! building the half-edge mesh, relative to the mesh's own heap size.
//! `--bombs` adds gzip bombs read with the default [`ReadLimits`]: 2 GiB of
//! comment lines (about 6 MB on disk) and 2 GiB of `v 0 0 0` lines (about 3
//! MB); both must stop with the typed limit error. `--keep` keeps the folder; `child
//! FILE` measures one file. Linux only (reads `/proc`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use quadmesh_core::{BuildOptions, DVec3, Mesh, ReadLimits, read_soup_with_limits, write_mesh};

/// Peak resident memory of this process so far, in bytes (`VmHWM`).
fn vm_hwm() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Heap bytes of a compact mesh: positions, one half-edge per vertex and per
/// face, four arrays per half-edge, and the deletion flags.
fn mesh_bytes(m: &Mesh) -> u64 {
    let (v, e, f) = (
        m.num_vertices() as u64,
        m.num_edges() as u64,
        m.num_faces() as u64,
    );
    v * (24 + 4 + 1) + 2 * e * 16 + e + f * (4 + 1)
}

fn mib(b: u64) -> f64 {
    b as f64 / (1024.0 * 1024.0)
}

fn grid(n: u32) -> Mesh {
    let mut pos = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            // Coordinates with a full-length shortest representation, as
            // real scans have.
            pos.push(DVec3::new(x, y, (x * 7.1).sin() * (y * 3.3).cos() * 0.1));
        }
    }
    let mut quads = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            quads.push([a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    Mesh::from_quads(&pos, &quads).expect("grid is a valid quad mesh")
}

/// One measurement, in this (fresh) process.
fn child(path: &Path) {
    let before = vm_hwm();
    let limits = ReadLimits::default();
    let start = std::time::Instant::now();
    let soup = match read_soup_with_limits(path, &limits) {
        Ok(s) => s,
        Err(e) => {
            let peak = vm_hwm();
            let file = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            println!(
                "{:<14} {:>8.1} MiB file  refused after +{:.1} MiB peak in {:.2} s: {e}",
                name(path),
                mib(file),
                mib(peak.saturating_sub(before)),
                start.elapsed().as_secs_f64()
            );
            return;
        }
    };
    let parse_s = start.elapsed().as_secs_f64();
    let after_soup = vm_hwm();
    let opts = BuildOptions::default();
    let (mesh, _) = Mesh::from_soup(&soup, &opts).expect("grid reads back");
    drop(soup);
    let after_mesh = vm_hwm();
    let own = mesh_bytes(&mesh);
    let file = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    println!(
        "{:<14} {:>8.1} MiB file  mesh {:>7.1} MiB  peak after parse +{:>7.1} MiB ({:.2}x mesh)  after build +{:>7.1} MiB ({:.2}x mesh)  parse {:.2} s",
        name(path),
        mib(file),
        mib(own),
        mib(after_soup - before),
        (after_soup - before) as f64 / own as f64,
        mib(after_mesh - before),
        (after_mesh - before) as f64 / own as f64,
        parse_s,
    );
}

fn name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `members` gzip members, each 1 MiB of `line` repeated.
fn bomb(path: &Path, line: &str, members: usize) {
    let text = line.repeat((1 << 20) / line.len());
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(text.as_bytes()).expect("gzip");
    let member = enc.finish().expect("gzip");
    let mut f = std::fs::File::create(path).expect("create bomb");
    for _ in 0..members {
        f.write_all(&member).expect("write bomb");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("child") {
        child(Path::new(&args[1]));
        return;
    }
    let n: u32 = args.iter().find_map(|a| a.parse().ok()).unwrap_or(1000);
    let bombs = args.iter().any(|a| a == "--bombs");
    let dir = std::env::temp_dir().join(format!("quadmesh-read-peak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mesh = grid(n);
    println!(
        "grid {n} x {n}: {} vertices, {} faces; mesh heap {:.1} MiB",
        mesh.num_vertices(),
        mesh.num_faces(),
        mib(mesh_bytes(&mesh))
    );
    let mut files: Vec<PathBuf> = Vec::new();
    for ext in ["obj", "obj.gz", "off", "off.gz"] {
        let p = dir.join(format!("grid.{ext}"));
        write_mesh(&mesh, &p).expect("write grid");
        files.push(p);
    }
    drop(mesh);
    if bombs {
        let p = dir.join("comments.obj.gz");
        bomb(
            &p,
            "# padding padding padding padding padding padding\n",
            2048,
        );
        files.push(p);
        let p = dir.join("vertices.obj.gz");
        bomb(&p, "v 0 0 0\n", 2048);
        files.push(p);
    }
    let exe = std::env::current_exe().expect("own path");
    for p in &files {
        let status = Command::new(&exe)
            .arg("child")
            .arg(p)
            .status()
            .expect("run child");
        assert!(status.success(), "{}: child failed", p.display());
    }
    if args.iter().any(|a| a == "--keep") {
        println!("files kept in {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
