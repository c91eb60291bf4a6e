//! Peak memory of the readers (issue 19, item 7): a gzip bomb stops at the
//! byte limit without inflating the rest, and a header's counts reserve
//! nothing the file cannot hold. Measured with the process's resident
//! high-water mark (`VmHWM`), so this binary holds one test and runs its
//! cases in sequence, each of them bounded by a margin far below what the
//! old whole-file reader needed (it inflated every byte first: 200 MiB here).
//! The high-water mark only rises, so the cases run in order of the memory
//! they need, smallest first.

#![cfg(target_os = "linux")]

mod common;

use std::path::Path;

use common::{gzip, gzip_bomb};

use quadmesh_core::{MeshError, ParseError, ReadLimit, ReadLimits, read_soup_with_limits};

const MIB: u64 = 1 << 20;

fn vm_hwm() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .expect("VmHWM")
        * 1024
}

fn limit(which: ReadLimit) -> impl Fn(&MeshError) -> bool {
    move |e| matches!(e, MeshError::LimitExceeded { limit, .. } if *limit == which)
}

fn ends_early(e: &MeshError) -> bool {
    matches!(e.parse(), Some(ParseError::UnexpectedEof { .. }))
}

/// Read `path` within `limits`; it must fail with an error `is` accepts, and
/// the peak resident memory may grow by at most `margin` bytes.
fn refused_within(path: &Path, limits: &ReadLimits, is: impl Fn(&MeshError) -> bool, margin: u64) {
    let before = vm_hwm();
    let res = read_soup_with_limits(path, limits);
    let grew = vm_hwm().saturating_sub(before);
    match res {
        Err(e) if is(&e) => {}
        other => panic!("{}: unexpected {other:?}", path.display()),
    }
    println!(
        "{}: peak grew by {:.1} MiB",
        path.file_name().unwrap_or_default().to_string_lossy(),
        grew as f64 / MIB as f64
    );
    assert!(
        grew <= margin,
        "{}: peak memory grew by {:.1} MiB (margin {:.1} MiB)",
        path.display(),
        grew as f64 / MIB as f64,
        margin as f64 / MIB as f64
    );
}

#[test]
fn reading_stays_within_the_limits_in_memory() {
    let dir = std::env::temp_dir().join(format!("quadmesh-core-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    // 200 MiB of comments in about 200 KiB, read with a 4 MiB limit: only a
    // buffer and a line are held.
    let comments = dir.join("comments.obj.gz");
    let line = "# padding padding padding padding padding padding\n";
    std::fs::write(&comments, gzip_bomb(line, 200)).expect("write bomb");
    assert!(std::fs::metadata(&comments).expect("bomb").len() < MIB);
    let four = ReadLimits {
        max_bytes: 4 * MIB,
        ..ReadLimits::default()
    };
    refused_within(&comments, &four, limit(ReadLimit::Bytes), 16 * MIB);
    // A 30-byte file announcing 2^31 vertices and faces, limits lifted: it
    // ends early, having reserved no more than its size can hold.
    let header = dir.join("header.off");
    std::fs::write(&header, b"OFF\n2147483648 2147483648 0\n0 0 0\n").expect("write");
    refused_within(&header, &ReadLimits::unlimited(), ends_early, 4 * MIB);
    let header_gz = dir.join("header.off.gz");
    std::fs::write(&header_gz, gzip(b"OFF\n2147483648 2147483648 0\n0 0 0\n")).expect("write");
    refused_within(&header_gz, &ReadLimits::unlimited(), ends_early, 8 * MIB);
    // 200 MiB in one line (no newline), with a 1 MiB line limit: one line
    // is held at a time.
    let endless = dir.join("endless.obj.gz");
    std::fs::write(&endless, gzip_bomb("# padding", 200)).expect("write bomb");
    let one_mib_lines = ReadLimits {
        max_line_bytes: MIB,
        ..ReadLimits::default()
    };
    refused_within(
        &endless,
        &one_mib_lines,
        limit(ReadLimit::LineBytes),
        16 * MIB,
    );
    // 200 MiB of `v 0 0 0` lines: with the vertex limit binding first (the
    // soup holds 100,000 vertices, about 3 MiB), then with the 4 MiB byte
    // limit (half a million vertices, about 14 MiB).
    let vertices = dir.join("vertices.obj.gz");
    std::fs::write(&vertices, gzip_bomb("v 0 0 0\n", 200)).expect("write bomb");
    let few = ReadLimits {
        max_vertices: 100_000,
        ..ReadLimits::default()
    };
    refused_within(&vertices, &few, limit(ReadLimit::Vertices), 16 * MIB);
    refused_within(&vertices, &four, limit(ReadLimit::Bytes), 48 * MIB);
    let _ = std::fs::remove_dir_all(&dir);
}
