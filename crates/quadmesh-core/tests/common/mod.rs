//! Shared helpers of the reader tests: temporary folders, files, gzip.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// The unit cube's outward quads, 0-based, with corners i = x + 2y + 4z.
pub const CUBE_QUADS: [[u32; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
];

/// The unit cube's corners as OFF vertex lines, `x y z` each.
pub fn cube_vertices() -> String {
    (0..8)
        .map(|i| format!("{} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1))
        .collect()
}

/// The unit cube as OFF, one face a line.
pub fn cube_off() -> String {
    let mut s = format!("OFF\n8 6 12\n{}", cube_vertices());
    for q in CUBE_QUADS {
        s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

/// A fresh folder of this test process, unique per `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-core-{}-{}", std::process::id(), tag));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// Write `bytes` to `name` in `dir`.
pub fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write test file");
    p
}

/// `bytes` as one gzip member.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).expect("gzip");
    enc.finish().expect("gzip")
}

/// A gzip bomb: `members` gzip members, each 1 MiB of `line` repeated (a
/// file of about a thousandth of the text it inflates to).
pub fn gzip_bomb(line: &str, members: usize) -> Vec<u8> {
    let text = line.repeat((1 << 20) / line.len());
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(text.as_bytes()).expect("gzip");
    enc.finish().expect("gzip").repeat(members)
}
