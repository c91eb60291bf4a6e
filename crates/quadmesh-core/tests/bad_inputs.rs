//! A generated corpus of bad inputs: binary garbage, truncated files, huge
//! indices, non-finite and huge coordinates, empty files, a directory and an
//! unreadable file. Every case must give the expected kind of typed error
//! (or a mesh that passes `check_invariants`), and never panic.

mod common;

use std::path::{Path, PathBuf};

use common::{cube_off, gzip};

use quadmesh_core::{BuildOptions, MeshError, read_mesh_with, write_mesh};

/// What a case may produce.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// A valid mesh.
    Ok,
    /// `MeshError::NotText`.
    NotText,
    /// `MeshError::Parse` or `MeshError::Topology`.
    Invalid,
    /// A valid mesh or a parse/topology error (truncations that may end on a
    /// line boundary, random text).
    OkOrInvalid,
    /// `MeshError::LimitExceeded` (a count beyond the default read limits).
    TooLarge,
    /// `MeshError::IsDirectory`.
    Directory,
    /// A valid mesh or `MeshError::Io` (permission bits, which root ignores).
    OkOrIo,
}

struct Corpus {
    dir: PathBuf,
    cases: Vec<(PathBuf, Expect)>,
}

impl Corpus {
    fn new() -> Self {
        let dir = std::env::temp_dir().join(format!("quadmesh-core-{}-bad", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        Corpus {
            dir,
            cases: Vec::new(),
        }
    }
    fn add(&mut self, name: &str, bytes: &[u8], expect: Expect) {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).expect("write case");
        self.cases.push((p, expect));
    }
}

/// The one helper: read `path` with every option set and compare with `expect`.
fn check(path: &Path, expect: Expect) {
    for (require_quads, orient) in [(true, false), (true, true), (false, false), (false, true)] {
        let opts = BuildOptions {
            require_quads,
            orient,
        };
        let res = read_mesh_with(path, &opts);
        let ok = match (&res, expect) {
            (Ok((m, _)), Expect::Ok | Expect::OkOrInvalid | Expect::OkOrIo) => {
                if require_quads {
                    m.check_invariants().is_ok()
                } else {
                    m.check_connectivity().is_ok()
                }
            }
            (Err(MeshError::NotText { .. }), Expect::NotText) => true,
            (
                Err(MeshError::Parse { .. } | MeshError::Topology { .. }),
                Expect::Invalid | Expect::OkOrInvalid,
            ) => true,
            (Err(MeshError::IsDirectory { .. }), Expect::Directory) => true,
            (Err(MeshError::LimitExceeded { .. }), Expect::TooLarge) => true,
            (Err(MeshError::Io { .. }), Expect::OkOrIo) => true,
            _ => false,
        };
        let got = match &res {
            Ok(_) => "a mesh".to_string(),
            Err(e) => format!("{e:?}"),
        };
        assert!(ok, "{}: expected {expect:?}, got {got}", path.display());
        if let Err(e) = &res {
            // Every message names the file.
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        }
    }
}

/// A deterministic xorshift byte stream.
fn bytes(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 32) as u8
        })
        .collect()
}

fn cube_obj(scale: &str) -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |b: i32| if b == 1 { scale } else { "0" };
        s += &format!("v {} {} {}\n", c(i & 1), c((i >> 1) & 1), c((i >> 2) & 1));
    }
    for q in common::CUBE_QUADS {
        s += &format!("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
    s
}

#[test]
fn bad_input_corpus() {
    use Expect::*;
    let mut c = Corpus::new();
    let obj = cube_obj("1");
    let off = cube_off();
    c.add("cube.obj", obj.as_bytes(), Ok);
    c.add("cube.off", off.as_bytes(), Ok);

    // Binary garbage: random bytes (NUL or bad UTF-8 within a few bytes),
    // plain and behind a gzip header or inside a valid gzip stream.
    for seed in 0..24u64 {
        let n = [1usize, 7, 64, 4096][seed as usize % 4];
        let mut b = bytes(seed, n);
        b.push(0); // guarantees a NUL even for the rare all-text draw
        for ext in ["obj", "off"] {
            c.add(&format!("garbage{seed}.{ext}"), &b, NotText);
        }
        c.add(&format!("garbage{seed}.obj.gz"), &gzip(&b), NotText);
        let mut fake = vec![0x1f, 0x8b];
        fake.extend_from_slice(&b);
        c.add(&format!("fakegz{seed}.off.gz"), &fake, NotText);
    }
    // Random printable text: never a valid mesh, never a panic.
    for seed in 0..16u64 {
        let text: Vec<u8> = bytes(seed + 100, 300)
            .into_iter()
            .map(|b| b" vf0123456789./-#\nOFFe"[b as usize % 22])
            .collect();
        c.add(&format!("noise{seed}.obj"), &text, OkOrInvalid);
        let mut off_text = b"OFF\n".to_vec();
        off_text.extend_from_slice(&text);
        c.add(&format!("noise{seed}.off"), &off_text, OkOrInvalid);
    }
    // Truncations at every byte, and of the gzip stream.
    for (name, text) in [("obj", &obj), ("off", &off)] {
        for cut in 0..text.len() {
            c.add(
                &format!("cut{cut}.{name}"),
                &text.as_bytes()[..cut],
                OkOrInvalid,
            );
        }
        let gz = gzip(text.as_bytes());
        for cut in (2..gz.len()).step_by(5) {
            c.add(&format!("cutgz{cut}.{name}.gz"), &gz[..cut], NotText);
        }
    }
    // Huge indices and counts.
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
    for (k, f) in [
        "f 1 2 3 4294967296",
        "f 1 2 3 4294967295",
        "f 1 2 3 18446744073709551615",
        "f 1 2 3 99999999999999999999999",
        "f 1 2 3 -9223372036854775808",
        "f 1 2 3 -4294967296",
        "f 1/99999999999 2 3 4",
    ]
    .iter()
    .enumerate()
    {
        // The last one has a bogus texture index, which is ignored.
        let expect = if k == 6 { Ok } else { Invalid };
        c.add(
            &format!("huge_index{k}.obj"),
            format!("{quad}{f}\n").as_bytes(),
            expect,
        );
    }
    for (k, text) in [
        "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 4294967295\n",
        "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 18446744073709551616\n",
        "OFF\n18446744073709551615 1 0\n",
        "OFF\n4 18446744073709551615 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n",
        "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n18446744073709551615 0 1 2 3\n",
        "OFF\n200000000 1 0\n0 0 0\n",
    ]
    .iter()
    .enumerate()
    {
        // Counts beyond the default limits (k = 2, 3, 4, 5) are refused by
        // the limit, before anything is allocated; huge indices by parsing
        // or validation.
        let expect = if k >= 2 { TooLarge } else { Invalid };
        c.add(&format!("huge_count{k}.off"), text.as_bytes(), expect);
    }
    // One face with a hundred thousand corners (a hostile line; must stay fast).
    let big: String = std::iter::once("f".to_string())
        .chain((1..=100_000).map(|i| format!(" {}", i % 4 + 1)))
        .collect();
    c.add("big_face.obj", format!("{quad}{big}\n").as_bytes(), Invalid);
    // Non-finite coordinates.
    for (k, bad) in ["nan", "NaN", "inf", "-inf", "infinity", "1e309", "-1e999"]
        .iter()
        .enumerate()
    {
        let text = cube_obj("1").replacen("v 1 0 0", &format!("v {bad} 0 0"), 1);
        c.add(&format!("nonfinite{k}.obj"), text.as_bytes(), Invalid);
        let text = cube_off().replacen("1 0 0", &format!("{bad} 0 0"), 1);
        c.add(&format!("nonfinite{k}.off"), text.as_bytes(), Invalid);
    }
    // Huge but finite coordinates load.
    for (k, s) in [
        "1e30",
        "-1e30",
        "1e300",
        "1.7976931348623157e308",
        "1e-300",
        "5e-324",
    ]
    .iter()
    .enumerate()
    {
        c.add(&format!("scale{k}.obj"), cube_obj(s).as_bytes(), Ok);
    }
    // Empty and nearly empty files.
    for (name, bytes) in [
        ("empty.obj", &b""[..]),
        ("empty.off", b""),
        ("blank.obj", b"\n\n   \n\t\n"),
        ("blank.off", b"   \n"),
        ("comment.obj", b"# nothing here\n"),
        ("vertices_only.obj", b"v 0 0 0\nv 1 1 1\n"),
        ("header_only.off", b"OFF\n"),
        ("zero_counts.off", b"OFF\n0 0 0\n"),
        ("lone_f.obj", b"f\n"),
        ("lone_v.obj", b"v\n"),
    ] {
        c.add(name, bytes, Invalid);
    }
    c.add("empty_gz.obj.gz", &gzip(b""), Invalid);
    c.add("empty_file.obj.gz", b"", Invalid);
    c.add("only_magic.obj.gz", &[0x1f, 0x8b], NotText);
    // A byte-order mark is skipped.
    c.add("bom.obj", format!("\u{feff}{obj}").as_bytes(), Ok);
    c.add("bom.off", format!("\u{feff}{off}").as_bytes(), Ok);
    // A directory with a mesh extension.
    let d = c.dir.join("folder.off");
    std::fs::create_dir_all(&d).expect("mkdir");
    c.cases.push((d, Directory));

    // Write a 1e30-scale cube through gzip as well.
    let big_cube = c.dir.join("scale_src.obj");
    std::fs::write(&big_cube, cube_obj("1e30")).expect("write");
    let (m, _) = read_mesh_with(&big_cube, &BuildOptions::default()).expect("1e30 cube");
    let gz = c.dir.join("scale_gz.off.gz");
    write_mesh(&m, &gz).expect("write gz");
    c.cases.push((gz, Ok));

    for (p, e) in &c.cases {
        check(p, *e);
    }
    let mut count = c.cases.len();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let p = c.dir.join("unreadable.obj");
        std::fs::write(&p, &obj).expect("write");
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).expect("chmod");
        check(&p, OkOrIo);
        if std::fs::read(&p).is_ok() {
            println!("unreadable.obj: permission bits do not apply to this user (root): it loads");
        }
        let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644));
        count += 1;
    }
    println!("bad_input_corpus: {count} cases, each read with 4 option sets");
    let _ = std::fs::remove_dir_all(&c.dir);
}
