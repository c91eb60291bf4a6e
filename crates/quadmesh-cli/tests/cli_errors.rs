//! The `quadmesh` binary on a generated corpus of bad inputs: every error
//! class of quadmesh-core, binary garbage, truncated files, huge indices,
//! NaN / infinite / 1e30-scale coordinates, empty files, a directory, a
//! path through a regular file, odd file names, unreadable permissions
//! (where the tests do not run as root). For each file, and for a folder or
//! data set holding one such file next to good meshes, every subcommand
//! (`check`, `features`, `convert`, `train`, `eval`, `predict`) must exit
//! non-zero with exactly one line naming the file (and, where the class is
//! known, the problem), and never panic; `train --skip-bad` must leave the
//! file out, saying so in one line, and count it. Unwritable outputs must be
//! refused with a clear error before any work is done.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What a bad file must produce.
#[derive(Clone, Copy, Debug)]
struct Expect {
    /// Words of the problem that the error line must contain (None: any
    /// error, e.g. a truncation that may still parse).
    problem: Option<&'static str>,
    /// The file is valid for the pure-quad reader (`check`, `features`).
    quad_ok: bool,
    /// The file is valid for the polygon reader (`convert`).
    polygon_ok: bool,
}

const fn bad(problem: &'static str) -> Expect {
    Expect {
        problem: Some(problem),
        quad_ok: false,
        polygon_ok: false,
    }
}

/// An error for the quad reader only (the polygon reader accepts it).
const fn quad_only(problem: &'static str) -> Expect {
    Expect {
        problem: Some(problem),
        quad_ok: false,
        polygon_ok: true,
    }
}

const MAYBE: Expect = Expect {
    problem: None,
    quad_ok: false,
    polygon_ok: false,
};

const GOOD: Expect = Expect {
    problem: None,
    quad_ok: true,
    polygon_ok: true,
};

struct Corpus {
    dir: PathBuf,
    cases: Vec<(PathBuf, Expect, bool)>,
}

impl Corpus {
    fn new(tag: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("quadmesh-cli-errors-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        Corpus {
            dir,
            cases: Vec::new(),
        }
    }
    /// `certain`: the expectation holds exactly (false: "ok or any error").
    fn add(&mut self, name: &str, bytes: &[u8], expect: Expect) {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).expect("write case");
        self.cases.push((p, expect, true));
    }
    fn add_uncertain(&mut self, name: &str, bytes: &[u8]) {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).expect("write case");
        self.cases.push((p, MAYBE, false));
    }
}

impl Drop for Corpus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn quadmesh(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadmesh"))
        .args(args)
        .output()
        .expect("run quadmesh")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Nothing panicked, and the process ended by exiting (not by a signal).
fn assert_no_panic(o: &Output, what: &str) {
    let (out, err) = text(o);
    for s in [&out, &err] {
        assert!(
            !s.contains("panicked") && !s.contains("RUST_BACKTRACE"),
            "{what}: panicked:\n{out}\n{err}"
        );
    }
    assert!(o.status.code().is_some(), "{what}: killed by a signal");
    assert_ne!(o.status.code(), Some(101), "{what}: exit status of a panic");
}

/// The one helper: `o` failed, and exactly one line of its output names
/// `path`; that line says `error` and contains `problem` if given.
fn check(o: &Output, path: &Path, problem: Option<&str>, what: &str) {
    assert_no_panic(o, what);
    let (out, err) = text(o);
    assert!(
        !o.status.success(),
        "{what}: exit status 0 for a bad input\n{out}\n{err}"
    );
    // the path as a whole word: followed by `:` (so `cube` does not match
    // `cube.obj`)
    let name = format!("{}:", path.display());
    let lines: Vec<&str> = out
        .lines()
        .chain(err.lines())
        .filter(|l| l.contains(&name))
        .collect();
    assert_eq!(
        lines.len(),
        1,
        "{what}: expected one line naming {name}\nstdout:\n{out}\nstderr:\n{err}"
    );
    assert!(lines[0].contains("error"), "{what}: {}", lines[0]);
    if let Some(p) = problem {
        assert!(
            lines[0].contains(p),
            "{what}: line does not say `{p}`: {}",
            lines[0]
        );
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

const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";

const CUBE_OFF: &str = "OFF\n8 6 12\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n\
4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";

/// The cube with its first "v 1 0 0" coordinate replaced.
fn cube_with(x: &str) -> String {
    CUBE_OBJ.replacen("v 1 0 0", &format!("v {x} 0 0"), 1)
}

fn gzip(data: &[u8]) -> Vec<u8> {
    // A stored (uncompressed) deflate stream inside a gzip member: enough
    // to make valid gzip without a compression crate.
    let mut out = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255];
    let mut chunks = data.chunks(65_535).peekable();
    if data.is_empty() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(c) = chunks.next() {
        out.push(u8::from(chunks.peek().is_none()));
        let n = c.len() as u16;
        out.extend_from_slice(&n.to_le_bytes());
        out.extend_from_slice(&(!n).to_le_bytes());
        out.extend_from_slice(c);
    }
    out.extend_from_slice(&crc32(data).to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// The corpus: every error class of quadmesh-core and the hostile inputs
/// of the reliability issue.
fn corpus(tag: &str) -> Corpus {
    let mut c = Corpus::new(tag);
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    // good files (the reference: exit 0)
    c.add("cube.obj", CUBE_OBJ.as_bytes(), GOOD);
    c.add("cube.off", CUBE_OFF.as_bytes(), GOOD);
    c.add("cube.obj.gz", &gzip(CUBE_OBJ.as_bytes()), GOOD);
    c.add("scale 1e30 é.obj", cube_with("1e30").as_bytes(), GOOD);
    let big: String = CUBE_OBJ
        .lines()
        .map(|l| {
            if l.starts_with("v ") {
                l.replace('1', "1e30") + "\n"
            } else {
                l.to_string() + "\n"
            }
        })
        .collect();
    c.add("cube1e30.obj", big.as_bytes(), GOOD);

    // binary garbage (NUL, invalid UTF-8), bad gzip
    for seed in 0..4u64 {
        let mut b = bytes(seed, [5usize, 64, 700, 4096][seed as usize]);
        b.push(0);
        c.add(&format!("garbage{seed}.obj"), &b, bad("binary data"));
    }
    c.add("latin1.off", b"OFF\n\xe9\xe8\n", bad("invalid UTF-8"));
    c.add("fake.obj.gz", b"\x1f\x8b\x08garbage", bad("gzip"));
    let gz = gzip(CUBE_OBJ.as_bytes());
    c.add("truncated.obj.gz", &gz[..gz.len() - 9], bad("gzip"));
    c.add("binary.off.gz", &gzip(b"\0\0\0\x01"), bad("binary data"));

    // unknown format
    c.add("cube.stl", CUBE_OBJ.as_bytes(), bad("unknown mesh format"));
    c.add("cube", CUBE_OBJ.as_bytes(), bad("unknown mesh format"));

    // parse errors
    c.add(
        "bad_number.obj",
        format!("{quad}v 1 x 0\nf 1 2 3 4\n").as_bytes(),
        bad("is not a number"),
    );
    c.add(
        "two_coords.obj",
        b"v 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
        bad("coordinates, expected 3"),
    );
    c.add(
        "zero_index.obj",
        format!("{quad}f 0 1 2 3\n").as_bytes(),
        bad("face index 0"),
    );
    c.add(
        "relative.obj",
        format!("{quad}f -1 -2 -3 -9\n").as_bytes(),
        bad("relative face index"),
    );
    c.add(
        "two_corners.obj",
        format!("{quad}f 1 2\n").as_bytes(),
        bad("at least 3"),
    );
    c.add("bad_header.off", b"COFF_NOT\n1 2 3\n", bad("OFF header"));
    c.add(
        "short.off",
        b"OFF\n8 6 0\n0 0 0\n1 0 0\n",
        bad("file ends early"),
    );
    c.add(
        "huge_count.off",
        b"OFF\n18446744073709551615 1 0\n",
        bad("too large"),
    );
    // Beyond the default read limit of 50 million vertices (quadmesh-core's
    // ReadLimits): refused at the header, before reading on.
    c.add(
        "count_2e8.off",
        b"OFF\n200000000 1 0\n0 0 0\n",
        bad("is too large"),
    );

    // huge indices
    for (k, f) in [
        "f 1 2 3 4294967296",
        "f 1 2 3 18446744073709551616",
        "f 1 2 3 99999999999999999999999",
        "f 1 2 3 -9223372036854775808",
    ]
    .iter()
    .enumerate()
    {
        let expect = Expect {
            problem: None,
            ..bad("")
        };
        c.add(
            &format!("huge_index{k}.obj"),
            format!("{quad}{f}\n").as_bytes(),
            expect,
        );
    }
    c.add(
        "index_out_of_range.off",
        b"OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 4294967295\n",
        bad("there are only 4 vertices"),
    );

    // non-finite coordinates
    for (k, x) in ["nan", "NaN", "inf", "-inf", "1e309", "-1e999"]
        .iter()
        .enumerate()
    {
        c.add(
            &format!("nonfinite{k}.obj"),
            cube_with(x).as_bytes(),
            bad("non-finite coordinate"),
        );
    }
    c.add(
        "nan.off",
        CUBE_OFF.replacen("1 0 0", "NaN 0 0", 1).as_bytes(),
        bad("non-finite coordinate"),
    );

    // topology errors
    c.add(
        "triangle.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        quad_only("expected a quad"),
    );
    c.add(
        "repeated_vertex.obj",
        format!("{quad}f 1 2 2 4\n").as_bytes(),
        bad("more than once"),
    );
    c.add(
        "duplicate_face.obj",
        format!("{quad}f 1 2 3 4\nf 2 3 4 1\n").as_bytes(),
        bad("repeats the corners"),
    );
    // three quads on one edge
    c.add(
        "nonmanifold_edge.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 -1 0\nv 0 -1 0\nv 0 0 1\nv 1 0 1\n\
f 1 2 3 4\nf 2 1 6 5\nf 1 2 8 7\n",
        bad("more than two faces"),
    );
    // two quads touching at one vertex (a bow tie)
    c.add(
        "bowtie.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 1 0\nv 2 2 0\nv 1 2 0\n\
f 1 2 3 4\nf 3 5 6 7\n",
        bad("non-manifold"),
    );
    let flipped = CUBE_OBJ.replacen("f 1 3 4 2", "f 2 4 3 1", 1);
    c.add(
        "flipped.obj",
        flipped.as_bytes(),
        quad_only("inconsistent orientation"),
    );
    // a Moebius strip of 4 quads
    let mut moebius = String::new();
    for i in 0..4 {
        let a = std::f64::consts::TAU * f64::from(i) / 4.0;
        for s in [-1.0, 1.0] {
            moebius += &format!("v {} {} {}\n", a.cos() * 2.0, a.sin() * 2.0, s * 0.3);
        }
    }
    moebius += "f 1 3 4 2\nf 3 5 6 4\nf 5 7 8 6\nf 7 2 1 8\n";
    c.add(
        "moebius.obj",
        moebius.as_bytes(),
        Expect {
            problem: None,
            ..bad("")
        },
    );

    // empty and nearly empty files
    for (name, b) in [
        ("empty.obj", &b""[..]),
        ("empty.off", b""),
        ("blank.obj", b"\n \n\t\n"),
        ("comment.obj", b"# nothing\n"),
        ("vertices_only.obj", b"v 0 0 0\nv 1 1 1\n"),
        ("header_only.off", b"OFF\n"),
        ("zero_counts.off", b"OFF\n0 0 0\n"),
    ] {
        c.add(name, b, MAYBE);
    }
    c.add(
        "empty.obj.gz",
        &gzip(b""),
        Expect {
            problem: None,
            ..bad("")
        },
    );
    for i in 0..c.cases.len() {
        if c.cases[i].0.file_name().is_some_and(|n| {
            n.to_str()
                .is_some_and(|n| n.starts_with("empty") || n.starts_with("blank"))
        }) {
            c.cases[i].1 = Expect {
                problem: None,
                ..bad("")
            };
        }
    }

    // truncations of a good file at a spread of byte offsets
    for cut in (1..CUBE_OBJ.len()).step_by(13) {
        c.add_uncertain(&format!("cut{cut}.obj"), &CUBE_OBJ.as_bytes()[..cut]);
    }
    for cut in (5..CUBE_OFF.len()).step_by(17) {
        c.add_uncertain(&format!("cut{cut}.off"), &CUBE_OFF.as_bytes()[..cut]);
    }

    // a directory with a mesh name, a path through a regular file, a
    // missing file
    let d = c.dir.join("folder.obj");
    std::fs::create_dir_all(&d).expect("mkdir");
    c.cases.push((d, bad("is a directory"), true));
    let plain = c.dir.join("plain.txt");
    std::fs::write(&plain, "not a folder").expect("write");
    c.cases
        .push((plain.join("x.obj"), bad("cannot read"), true));
    c.cases
        .push((c.dir.join("missing.off"), bad("cannot read"), true));
    // unreadable permission bits (only where they bite: not as root)
    if permissions_bite(&c.dir) {
        let p = c.dir.join("unreadable.obj");
        std::fs::write(&p, CUBE_OBJ).expect("write");
        set_mode(&p, 0o000);
        c.cases.push((p, bad("Permission denied"), true));
    }
    c
}

#[cfg(unix)]
fn set_mode(p: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).expect("chmod");
}

#[cfg(not(unix))]
fn set_mode(_: &Path, _: u32) {}

/// Whether permission bits stop this process (false as root, which ignores
/// them): a 0o000 file must be unreadable.
fn permissions_bite(dir: &Path) -> bool {
    if !cfg!(unix) {
        return false;
    }
    let probe = dir.join(".permission-probe");
    std::fs::write(&probe, "x").expect("write probe");
    set_mode(&probe, 0o000);
    let bites = std::fs::read(&probe).is_err();
    let _ = std::fs::remove_file(&probe);
    bites
}

/// Puts a copy of corpus case `src` at `dst` (a folder stays a folder, an
/// unreadable file stays unreadable).
fn place(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst.parent().expect("parent")).expect("mkdir");
    if src.is_dir() {
        std::fs::create_dir_all(dst).expect("mkdir");
    } else if src.file_name().is_some_and(|n| n == "unreadable.obj") {
        std::fs::write(dst, CUBE_OBJ).expect("write");
        set_mode(dst, 0o000);
    } else {
        std::fs::copy(src, dst).expect("copy");
    }
}

fn os(s: &Path) -> &std::ffi::OsStr {
    s.as_os_str()
}

/// `check` and `features` walk a folder: an empty one is reported as such.
fn folder_problem(path: &Path, problem: Option<&'static str>) -> Option<&'static str> {
    if path.is_dir() {
        Some("no mesh files")
    } else {
        problem
    }
}

#[test]
fn check_and_features_on_each_bad_file() {
    let c = corpus("each");
    let mut runs = 0;
    for (path, e, certain) in &c.cases {
        for cmd in ["check", "features"] {
            let o = quadmesh(&[cmd.as_ref(), os(path)]);
            runs += 1;
            let what = format!("quadmesh {cmd} {}", path.display());
            if e.quad_ok {
                assert_no_panic(&o, &what);
                let (out, err) = text(&o);
                assert!(o.status.success(), "{what}: failed\n{out}\n{err}");
                continue;
            }
            if !certain && o.status.success() {
                assert_no_panic(&o, &what);
                continue;
            }
            check(&o, path, folder_problem(path, e.problem), &what);
        }
    }
    println!(
        "check_and_features_on_each_bad_file: {} files, {runs} runs",
        c.cases.len()
    );
}

#[test]
fn convert_each_bad_file() {
    let c = corpus("convert");
    let out_dir = c.dir.join("converted");
    let mut runs = 0;
    for (k, (path, e, certain)) in c.cases.iter().enumerate() {
        let out = out_dir.join(format!("{k}.obj"));
        let o = quadmesh(&["convert".as_ref(), os(path), os(&out)]);
        runs += 1;
        let what = format!("quadmesh convert {}", path.display());
        if e.polygon_ok || (!certain && o.status.success()) {
            assert_no_panic(&o, &what);
            if o.status.success() {
                assert!(out.is_file(), "{what}: reported success, wrote nothing");
            }
            continue;
        }
        // a folder given to convert is a data set root, and holds no meshes
        let problem = if path.is_dir() {
            Some("meshes found")
        } else {
            e.problem
        };
        check(&o, path, problem, &what);
        assert!(!out.exists(), "{what}: failed but wrote {}", out.display());
    }
    println!(
        "convert_each_bad_file: {} files, {runs} runs",
        c.cases.len()
    );
}

/// A data set folder with one good mesh and one bad file: one line names
/// the bad file, the good one is still converted, the status is non-zero.
#[test]
fn convert_a_folder_with_one_bad_file() {
    let c = corpus("folder");
    let mut runs = 0;
    for (k, (path, e, certain)) in c.cases.iter().enumerate() {
        if e.polygon_ok || !certain || !path.exists() {
            continue;
        }
        let Some(name) = path.file_name() else {
            continue;
        };
        let root = c.dir.join(format!("ds{k}"));
        let split = root.join("thing").join("train");
        std::fs::create_dir_all(&split).expect("mkdir");
        std::fs::write(split.join("good.obj"), CUBE_OBJ).expect("write");
        let bad_path = split.join(name);
        place(path, &bad_path);
        let out = c.dir.join(format!("out{k}"));
        let o = quadmesh(&["convert".as_ref(), os(&root), os(&out)]);
        runs += 1;
        let what = format!(
            "quadmesh convert {} (holding {})",
            root.display(),
            name.display()
        );
        if e.problem == Some("unknown mesh format") {
            // not a mesh file name: skipped, the good mesh converts
            assert_no_panic(&o, &what);
            assert!(o.status.success(), "{what}: {:?}", text(&o));
        } else {
            check(&o, &bad_path, e.problem, &what);
        }
        assert!(
            out.join("thing/train/good.obj").is_file(),
            "{what}: the good mesh was not converted"
        );
    }
    assert!(runs > 30, "only {runs} folder runs");
    println!("convert_a_folder_with_one_bad_file: {runs} folders");
}

/// `check` and `features` on a folder, and on a bad file among good ones.
#[test]
fn check_and_features_on_folders_and_mixed_lists() {
    let c = corpus("mixed");
    let good = c.dir.join("cube.obj");
    for (path, e, _) in c.cases.iter().filter(|(_, e, c)| !e.quad_ok && *c) {
        for cmd in ["check", "features"] {
            let o = quadmesh(&[cmd.as_ref(), os(&good), os(path), os(&good)]);
            let what = format!("quadmesh {cmd} good {} good", path.display());
            check(&o, path, folder_problem(path, e.problem), &what);
            let (out, _) = text(&o);
            assert_eq!(
                out.lines()
                    .filter(|l| l.starts_with(&format!("{}:", good.display())))
                    .count(),
                2,
                "{what}: the good files are still reported\n{out}"
            );
        }
    }
    // a folder without mesh files
    let empty = c.dir.join("empty_folder");
    std::fs::create_dir_all(empty.join("sub")).expect("mkdir");
    std::fs::write(empty.join("sub/readme.txt"), "no meshes").expect("write");
    for cmd in ["check", "features"] {
        let o = quadmesh(&[cmd.as_ref(), os(&empty)]);
        check(
            &o,
            &empty,
            Some("no mesh files"),
            &format!("quadmesh {cmd} EMPTY_FOLDER"),
        );
    }
}

/// `features` prints every channel a network can read: the 7, the 2 radial ones (on a unit
/// cube every edge midpoint lies sqrt(2) RMS radii out and faces outward) and the 6 ball ones.
#[test]
fn features_prints_the_radial_channels() {
    let c = corpus("features");
    let o = quadmesh(&["features".as_ref(), os(&c.dir.join("cube.obj"))]);
    assert!(o.status.success());
    let (out, _) = text(&o);
    let row = |name: &str| -> Vec<f64> {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no {name} row\n{out}"));
        line.split_whitespace()
            .skip(1)
            .map(|x| x.parse().expect("number"))
            .collect()
    };
    assert_eq!(row("dihedral").len(), 3);
    for x in row("radial_distance") {
        assert!((x - 2f64.sqrt()).abs() < 1e-5, "{out}");
    }
    for x in row("radial_alignment") {
        assert!((x - 1.0).abs() < 1e-5, "{out}");
    }
    // The ball channels: the largest ball around a cube's edge holds face centroids below
    // its outward normal (convex); the smaller ones hold no centroid of so coarse a mesh
    // (an empty ball reads curvature 0 and the lowest log area).
    for name in quadmesh_features::BALL_NAMES {
        assert_eq!(row(name).len(), 3, "{name}");
    }
    assert!(row("ball_curvature_1.4")[2] < 0.0, "{out}");
    assert_eq!(row("ball_area_0.35"), [-4.0; 3], "{out}");
}

#[test]
fn convert_refuses_unwritable_outputs_before_working() {
    let c = corpus("unwritable");
    let good = c.dir.join("cube.obj");
    let plain = c.dir.join("plain.txt");
    // parent of the output is a regular file
    let out = plain.join("sub").join("out.obj");
    let o = quadmesh(&["convert".as_ref(), os(&good), os(&out)]);
    check(
        &o,
        &out,
        Some("cannot create folder"),
        "convert to a path under a file",
    );
    // output is an existing directory
    let dir_out = c.dir.join("folder.obj");
    let o = quadmesh(&["convert".as_ref(), os(&good), os(&dir_out)]);
    assert_no_panic(&o, "convert onto a folder");
    assert!(!o.status.success(), "convert onto a folder succeeded");
    assert!(dir_out.is_dir());
    // output with an unknown extension
    let stl = c.dir.join("out.stl");
    let o = quadmesh(&["convert".as_ref(), os(&good), os(&stl)]);
    check(&o, &stl, Some("unknown mesh format"), "convert to .stl");
    assert!(!stl.exists());

    // a folder conversion into a root under a regular file: one error, up
    // front, not one per mesh after converting it
    let root = c.dir.join("ds");
    for k in 0..5 {
        let split = root.join(format!("class{k}")).join("train");
        std::fs::create_dir_all(&split).expect("mkdir");
        std::fs::write(split.join("m.obj"), CUBE_OBJ).expect("write");
    }
    let out_root = plain.join("converted");
    let o = quadmesh(&["convert".as_ref(), os(&root), os(&out_root)]);
    check(
        &o,
        &out_root,
        Some("cannot"),
        "convert a folder into a path under a file",
    );
    let (out, err) = text(&o);
    assert!(
        !out.contains("converted 0 meshes") || !out.contains("5 failed"),
        "the work was done before the output was found unwritable:\n{out}\n{err}"
    );
    assert!(
        !out.contains(" -> quads "),
        "meshes were converted although the output is unwritable:\n{out}"
    );
}

#[test]
fn usage_errors_do_not_panic() {
    let cases: &[&[&str]] = &[
        &[],
        &["frobnicate"],
        &["check"],
        &["features"],
        &["convert"],
        &["convert", "a.obj"],
        &["convert", "a.obj", "b.obj", "c.obj"],
        &["convert", "a.obj", "b.obj", "--target-edges"],
        &["convert", "a.obj", "b.obj", "--target-edges", "-1"],
        &[
            "convert",
            "a.obj",
            "b.obj",
            "--target-edges",
            "99999999999999999999999",
        ],
        &["convert", "a.obj", "b.obj", "--method", "magic"],
        &["convert", "a.obj", "b.obj", "--bogus"],
        &["check", ""],
        &["features", ""],
        &["convert", "", ""],
        &["eval", "model"],
        &["eval", "model", "data", "--tta"],
        &["eval", "model", "data", "--tta", "-2"],
        &["eval", "model", "data", "--tta=x"],
        &["eval", "model", "data", "--tta-seed", "1.5"],
        &["eval", "model", "data", "--bogus"],
        &["predict", "model"],
        &["predict", "model", "--tta", "2"],
        &["predict", "model", "m.obj", "--tta"],
        &["predict", "model", "m.obj", "--tta=-1"],
        &["predict", "model", "m.obj", "--tta-seed", "x"],
        &["predict", "model", "m.obj", "--bogus"],
    ];
    for args in cases {
        let os_args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_ref()).collect();
        let o = quadmesh(&os_args);
        let what = format!("quadmesh {}", args.join(" "));
        assert_no_panic(&o, &what);
        assert!(!o.status.success(), "{what}: exit status 0");
        let (out, err) = text(&o);
        assert!(
            !(out.trim().is_empty() && err.trim().is_empty()),
            "{what}: no message"
        );
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        // a file name that is not UTF-8
        let o = quadmesh(&[
            "check".as_ref(),
            std::ffi::OsStr::from_bytes(b"\xff\xfe.obj"),
        ]);
        assert_no_panic(&o, "check with a non-UTF-8 name");
        assert!(!o.status.success());
    }
    // `COMMAND --help` prints a usage and succeeds (train: its own flags).
    for cmd in ["check", "features", "convert", "train", "eval", "predict"] {
        let o = quadmesh(&[cmd.as_ref(), "--help".as_ref()]);
        assert_no_panic(&o, &format!("{cmd} --help"));
        let (out, _) = text(&o);
        assert!(o.status.success(), "{cmd} --help: status");
        assert!(out.starts_with("usage: quadmesh"), "{cmd} --help: {out}");
        if cmd == "train" {
            assert!(
                out.contains("--skip-bad"),
                "train --help lists its flags: {out}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// check and features on folders

/// `check DIR` and `features DIR` walk the folder recursively: the bad file
/// deep inside is named in one line, the good meshes beside it are still
/// reported, the status is non-zero.
#[test]
fn check_and_features_walk_a_folder_to_the_bad_file() {
    let c = corpus("walk");
    let mut runs = 0;
    for (k, (path, e, certain)) in c.cases.iter().enumerate() {
        if e.quad_ok || !certain || !path.exists() || path.is_dir() {
            continue;
        }
        let Some(name) = path.file_name() else {
            continue;
        };
        let root = c.dir.join(format!("tree{k}"));
        for good in ["a/good.obj", "b/c/good.off"] {
            let p = root.join(good);
            std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
            let text = if good.ends_with(".off") {
                CUBE_OFF
            } else {
                CUBE_OBJ
            };
            std::fs::write(&p, text).expect("write");
        }
        let bad_path = root.join("b/c/d").join(name);
        place(path, &bad_path);
        for cmd in ["check", "features"] {
            let o = quadmesh(&[cmd.as_ref(), os(&root)]);
            runs += 1;
            let what = format!(
                "quadmesh {cmd} {} (holding {})",
                root.display(),
                name.display()
            );
            if e.problem == Some("unknown mesh format") {
                // not a mesh file name: not part of the walk
                assert_no_panic(&o, &what);
                assert!(o.status.success(), "{what}: {:?}", text(&o));
                continue;
            }
            check(&o, &bad_path, e.problem, &what);
            let (out, _) = text(&o);
            for good in ["a/good.obj", "b/c/good.off"] {
                let name = format!("{}:", root.join(good).display());
                assert!(
                    out.lines().any(|l| l.starts_with(&name)),
                    "{what}: {good} not reported\n{out}"
                );
            }
        }
    }
    assert!(runs > 60, "only {runs} runs");
    println!("check_and_features_walk_a_folder_to_the_bad_file: {runs} runs");
}

// ---------------------------------------------------------------------------
// train, eval and predict

/// A torus of `n x m` quads, radii `big` and `small`, as OBJ text.
fn torus_obj(n: usize, m: usize, big: f64, small: f64) -> String {
    let mut s = String::new();
    for i in 0..n {
        let u = std::f64::consts::TAU * i as f64 / n as f64;
        for j in 0..m {
            let v = std::f64::consts::TAU * j as f64 / m as f64;
            let r = big + small * v.cos();
            s += &format!("v {} {} {}\n", r * u.cos(), r * u.sin(), small * v.sin());
        }
    }
    for i in 0..n {
        for j in 0..m {
            let id = |a: usize, b: usize| (a % n) * m + (b % m) + 1;
            s += &format!(
                "f {} {} {} {}\n",
                id(i, j),
                id(i + 1, j),
                id(i + 1, j + 1),
                id(i, j + 1)
            );
        }
    }
    s
}

/// A tiny two-class data set: fat and thin tori, 3 train and 1 test each.
fn tiny_dataset(root: &Path) {
    for (class, small) in [("fat", 0.8), ("thin", 0.2)] {
        for (split, n) in [("train", 3), ("test", 1)] {
            let dir = root.join(class).join(split);
            std::fs::create_dir_all(&dir).expect("mkdir");
            for k in 0..n {
                let big = 2.0 + 0.1 * k as f64 + if split == "test" { 0.05 } else { 0.0 };
                std::fs::write(
                    dir.join(format!("m{k}.obj")),
                    torus_obj(8 + k, 5, big, small),
                )
                .expect("write");
            }
        }
    }
}

/// A tiny training config (1 epoch, 2 levels of 8 channels, no
/// augmentation) with its cache under `dir`.
fn tiny_config(dir: &Path) -> PathBuf {
    let text = format!(
        "seed = 1\nepochs = 1\n\n[data]\ncache_dir = {:?}\n\n[augment]\nnum_aug = 1\n\n\
         [model]\nchannels = [8, 8]\npool_targets = [40, 30]\nfc_hidden = 8\nnorm_groups = 4\n\n\
         [optim]\nbatch_size = 4\n\n[run]\nprogress = false\nverbose = false\nexport_pooled = 0\n",
        dir.join("cache").display().to_string()
    );
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).expect("write config");
    path
}

/// Trains the tiny model once with the binary; returns its run folder.
fn tiny_model(dir: &Path) -> PathBuf {
    let data = dir.join("tiny-data");
    tiny_dataset(&data);
    let config = tiny_config(dir);
    let out = dir.join("tiny-model");
    let o = quadmesh(&[
        "train".as_ref(),
        "--config".as_ref(),
        os(&config),
        "--data".as_ref(),
        os(&data),
        "--out".as_ref(),
        os(&out),
    ]);
    assert_no_panic(&o, "train the tiny model");
    assert!(o.status.success(), "train the tiny model: {:?}", text(&o));
    out
}

#[test]
fn predict_each_bad_file() {
    let c = corpus("predict");
    let model = tiny_model(&c.dir);
    let mut runs = 0;
    for (path, e, certain) in &c.cases {
        let o = quadmesh(&["predict".as_ref(), os(&model), os(path)]);
        runs += 1;
        let what = format!("quadmesh predict MODEL {}", path.display());
        // A valid polygon mesh that is not pure-quad is converted for the model, said on
        // standard error (quadmesh-train's `input`).
        let converted = e.polygon_ok && e.problem == Some("expected a quad");
        if e.quad_ok || converted || (!certain && o.status.success()) {
            assert_no_panic(&o, &what);
            let (out, err) = text(&o);
            assert!(o.status.success(), "{what}: failed\n{out}\n{err}");
            assert!(
                out.starts_with(&format!("{}: ", path.display())),
                "{what}: {out}"
            );
            if converted {
                assert!(
                    err.starts_with("note: ") && err.contains("converted"),
                    "{what}: {err}"
                );
            }
            continue;
        }
        check(&o, path, e.problem, &what);
    }
    // bad models: a missing folder, a mesh file, a folder of corrupt files
    let good = c.dir.join("cube.obj");
    let mut bad_models: Vec<(PathBuf, PathBuf, &str)> = vec![
        (
            c.dir.join("no-model"),
            c.dir.join("no-model"),
            "not a model folder",
        ),
        (good.clone(), good.clone(), "not a model folder"),
    ];
    let last = model.join("last");
    let bpk = std::fs::read(last.join("model.bpk")).expect("model.bpk");
    let json = std::fs::read(last.join("model.json")).expect("model.json");
    let variants: [(&str, Vec<u8>, Vec<u8>); 5] = [
        ("empty-bpk", Vec::new(), json.clone()),
        ("half-bpk", bpk[..bpk.len() / 2].to_vec(), json.clone()),
        ("garbage-bpk", bytes(7, bpk.len()), json.clone()),
        ("empty-json", bpk.clone(), Vec::new()),
        (
            "wrong-json",
            bpk.clone(),
            String::from_utf8_lossy(&json)
                .replace("\"classification\"", "\"painting\"")
                .into_bytes(),
        ),
    ];
    for (name, b, j) in variants {
        let d = c.dir.join(name);
        std::fs::create_dir_all(&d).expect("mkdir");
        std::fs::write(d.join("model.bpk"), b).expect("write");
        std::fs::write(d.join("model.json"), j).expect("write");
        let culprit = if name.ends_with("bpk") {
            d.join("model.bpk")
        } else {
            d.join("model.json")
        };
        bad_models.push((d, culprit, ""));
    }
    for (m, culprit, problem) in &bad_models {
        let o = quadmesh(&["predict".as_ref(), os(m), os(&good)]);
        runs += 1;
        let what = format!("quadmesh predict {} cube.obj", m.display());
        check(
            &o,
            culprit,
            (!problem.is_empty()).then_some(*problem),
            &what,
        );
        let o = quadmesh(&["eval".as_ref(), os(m), os(&c.dir.join("tiny-data"))]);
        runs += 1;
        check(
            &o,
            culprit,
            None,
            &format!("quadmesh eval {} DATA", m.display()),
        );
    }
    println!(
        "predict_each_bad_file: {} files + {} bad models, {runs} runs",
        c.cases.len(),
        bad_models.len()
    );
}

/// The tiny data set plus corpus case `path` as `<class>/<split>/NAME`.
fn dataset_with(c: &Corpus, tag: &str, path: &Path, split: &str) -> (PathBuf, PathBuf) {
    let root = c.dir.join(tag);
    tiny_dataset(&root);
    let bad_path = root
        .join("fat")
        .join(split)
        .join(path.file_name().expect("name"));
    place(path, &bad_path);
    (root, bad_path)
}

/// `train` on a data set holding one bad training file, with and without
/// `--skip-bad`, and `eval` on one holding a bad test file.
#[test]
fn train_and_eval_on_a_dataset_with_each_bad_file() {
    let c = corpus("train");
    let model = tiny_model(&c.dir);
    let config = tiny_config(&c.dir);
    let (mut runs, mut skipped) = (0, 0);
    for (k, (path, e, certain)) in c.cases.iter().enumerate() {
        if !path.exists() {
            continue;
        }
        let (root, bad_path) = dataset_with(&c, &format!("ds{k}"), path, "train");
        let not_a_mesh_name = e.problem == Some("unknown mesh format");
        for skip in [false, true] {
            let out = c.dir.join(format!("run{k}-{skip}"));
            let mut args = vec![
                "train".as_ref(),
                "--config".as_ref(),
                os(&config),
                "--data".as_ref(),
                os(&root),
                "--out".as_ref(),
                os(&out),
            ];
            if skip {
                args.push("--skip-bad".as_ref());
            }
            let o = quadmesh(&args);
            runs += 1;
            let what = format!(
                "quadmesh train{} on {}",
                if skip { " --skip-bad" } else { "" },
                bad_path.display()
            );
            let (stdout, stderr) = text(&o);
            if e.quad_ok || not_a_mesh_name || (!certain && o.status.success()) {
                assert_no_panic(&o, &what);
                assert!(o.status.success(), "{what}: failed\n{stdout}\n{stderr}");
                if !stderr.contains("skipped bad mesh") {
                    continue;
                }
            }
            if !skip {
                check(&o, &bad_path, e.problem, &what);
                continue;
            }
            // --skip-bad: the run succeeds, one line names the file and the
            // problem, the summary counts it
            assert_no_panic(&o, &what);
            assert!(o.status.success(), "{what}: failed\n{stdout}\n{stderr}");
            let name = format!("skipped bad mesh {}: ", bad_path.display());
            let lines: Vec<&str> = stderr.lines().filter(|l| l.contains(&name)).collect();
            assert_eq!(lines.len(), 1, "{what}: one skip line expected\n{stderr}");
            if let Some(p) = e.problem {
                assert!(lines[0].contains(p), "{what}: `{p}` missing: {}", lines[0]);
            }
            assert!(
                stderr.contains("skipped 1 bad mesh file (data.skip_bad)"),
                "{what}: no count on stderr\n{stderr}"
            );
            assert!(
                stdout.contains(", 1 bad mesh file skipped"),
                "{what}: no count in the summary\n{stdout}"
            );
            skipped += 1;
        }

        // eval with the bad file among the test meshes
        let (root, bad_path) = dataset_with(&c, &format!("test{k}"), path, "test");
        let o = quadmesh(&["eval".as_ref(), os(&model), os(&root)]);
        runs += 1;
        let what = format!("quadmesh eval MODEL on {}", bad_path.display());
        if e.quad_ok || not_a_mesh_name || (!certain && o.status.success()) {
            assert_no_panic(&o, &what);
            assert!(o.status.success(), "{what}: {:?}", text(&o));
        } else {
            check(&o, &bad_path, e.problem, &what);
        }
        let _ = std::fs::remove_dir_all(c.dir.join(format!("ds{k}")));
        let _ = std::fs::remove_dir_all(c.dir.join(format!("test{k}")));
    }
    assert!(skipped > 40, "only {skipped} skip runs");
    println!(
        "train_and_eval_on_a_dataset_with_each_bad_file: {runs} runs, {skipped} files skipped"
    );
}

/// `train` into an output folder it cannot write stops before any
/// preprocessing (no cache entry is written) with one line naming it.
#[test]
fn train_refuses_an_unwritable_out_before_preprocessing() {
    let c = corpus("train-out");
    let data = c.dir.join("data");
    tiny_dataset(&data);
    let config = tiny_config(&c.dir);
    let plain = c.dir.join("plain.txt");
    let mut outs = vec![
        (plain.join("run"), "cannot write"),
        (plain.clone(), "cannot write"),
    ];
    let locked = c.dir.join("locked");
    std::fs::create_dir_all(&locked).expect("mkdir");
    set_mode(&locked, 0o500);
    let blocked = std::fs::write(locked.join("x"), "x").is_err();
    if blocked {
        outs.push((locked.clone(), "Permission denied"));
        outs.push((locked.join("run"), "Permission denied"));
    } else {
        println!("permission bits do not bite here (root?): 0o500 cases skipped");
    }
    for (out, problem) in &outs {
        for resume in [false, true] {
            let mut args = vec![
                "train".as_ref(),
                "--config".as_ref(),
                os(&config),
                "--data".as_ref(),
                os(&data),
                "--out".as_ref(),
                os(out),
            ];
            if resume {
                args = vec![
                    "train".as_ref(),
                    "--resume".as_ref(),
                    "--out".as_ref(),
                    os(out),
                ];
            }
            let o = quadmesh(&args);
            let what = format!(
                "quadmesh train{} --out {}",
                if resume { " --resume" } else { "" },
                out.display()
            );
            assert_no_panic(&o, &what);
            assert!(!o.status.success(), "{what}: succeeded");
            let (stdout, stderr) = text(&o);
            let all = format!("{stdout}{stderr}");
            assert_eq!(all.lines().count(), 1, "{what}: one line expected\n{all}");
            assert!(
                all.contains("error") && all.contains(&out.display().to_string()),
                "{what}: {all}"
            );
            if !resume {
                assert!(all.contains(problem), "{what}: `{problem}` missing: {all}");
            }
            let cached = std::fs::read_dir(c.dir.join("cache")).map_or(0, |d| d.count());
            assert_eq!(
                cached, 0,
                "{what}: preprocessing ran before the output was checked"
            );
        }
    }
    // a run folder that becomes unwritable before --resume
    if blocked {
        let out = c.dir.join("run");
        let o = quadmesh(&[
            "train".as_ref(),
            "--config".as_ref(),
            os(&config),
            "--data".as_ref(),
            os(&data),
            "--out".as_ref(),
            os(&out),
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
        std::fs::remove_dir_all(c.dir.join("cache")).expect("rm cache");
        set_mode(&out, 0o500);
        let o = quadmesh(&[
            "train".as_ref(),
            "--resume".as_ref(),
            "--epochs".as_ref(),
            "2".as_ref(),
            "--out".as_ref(),
            os(&out),
        ]);
        set_mode(&out, 0o755);
        let what = "resume into a read-only run folder";
        check(&o, &out, Some("Permission denied"), what);
        assert!(
            !c.dir.join("cache").exists(),
            "{what}: preprocessing ran first"
        );
    }
    set_mode(&locked, 0o755);
}

/// Per-face labels for every mesh of the tiny data set (faces alternate
/// between parts 0 and 1), and a segmentation config.
fn label_tiny_dataset(root: &Path) {
    for class in ["fat", "thin"] {
        for split in ["train", "test"] {
            let dir = root.join(class).join(split);
            for entry in std::fs::read_dir(&dir).expect("read_dir") {
                let p = entry.expect("entry").path();
                if p.extension().is_some_and(|e| e == "obj") {
                    let text = std::fs::read_to_string(&p).expect("read");
                    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
                    let labels: Vec<String> = (0..faces).map(|i| (i % 2).to_string()).collect();
                    std::fs::write(p.with_extension("fseg"), labels.join("\n")).expect("write");
                }
            }
        }
    }
}

/// `train --task segmentation` on a data set with one bad label file: one
/// line names the label file (or the mesh, when its labels are missing) and
/// the problem; with `--skip-bad` the mesh is left out and said to be.
#[test]
fn segmentation_train_with_each_bad_label_file() {
    let c = corpus("labels");
    let config = tiny_config(&c.dir);
    let faces = torus_obj(8, 5, 2.0, 0.8)
        .lines()
        .filter(|l| l.starts_with("f "))
        .count();
    let ones = |n: usize| vec!["1"; n].join("\n");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("missing", Vec::new(), "no segmentation labels"),
        ("word", b"x\n".to_vec(), "is not a label"),
        ("negative", b"-1\n".to_vec(), "is not a label"),
        ("fraction", b"1.5\n".to_vec(), "is not a label"),
        ("1e20", b"1e20\n".to_vec(), "is not a label"),
        ("nan", b"NaN\n".to_vec(), "is not a label"),
        (
            "u32 max",
            format!("4294967295\n{}", ones(faces - 1)).into_bytes(),
            "is too large",
        ),
        (
            "1024",
            format!("1024\n{}", ones(faces - 1)).into_bytes(),
            "is too large",
        ),
        (
            "too few",
            ones(faces - 1).into_bytes(),
            "labels, but the mesh has",
        ),
        (
            "too many",
            ones(faces + 1).into_bytes(),
            "labels, but the mesh has",
        ),
        ("empty", Vec::new(), "0 labels, but the mesh has"),
        ("binary", bytes(3, 64), "cannot read"),
        ("folder", Vec::new(), "no segmentation labels"),
    ];
    let mut runs = 0;
    for (k, (name, content, problem)) in cases.iter().enumerate() {
        let root = c.dir.join(format!("seg{k}"));
        tiny_dataset(&root);
        label_tiny_dataset(&root);
        let mesh = root.join("fat/train/m0.obj");
        let labels = mesh.with_extension("fseg");
        std::fs::remove_file(&labels).expect("rm");
        let culprit = match *name {
            "missing" => mesh.clone(),
            "folder" => {
                std::fs::create_dir_all(&labels).expect("mkdir");
                mesh.clone()
            }
            _ => {
                std::fs::write(&labels, content).expect("write");
                labels.clone()
            }
        };
        for skip in [false, true] {
            let out = c.dir.join(format!("segrun{k}-{skip}"));
            let mut args = vec![
                "train".as_ref(),
                "--config".as_ref(),
                os(&config),
                "--task".as_ref(),
                "segmentation".as_ref(),
                "--data".as_ref(),
                os(&root),
                "--out".as_ref(),
                os(&out),
            ];
            if skip {
                args.push("--skip-bad".as_ref());
            }
            let o = quadmesh(&args);
            runs += 1;
            let what = format!("quadmesh train --task segmentation, labels {name}, skip {skip}");
            if !skip {
                check(&o, &culprit, Some(problem), &what);
                continue;
            }
            assert_no_panic(&o, &what);
            let (stdout, stderr) = text(&o);
            assert!(o.status.success(), "{what}: failed\n{stdout}\n{stderr}");
            let lines: Vec<&str> = stderr
                .lines()
                .filter(|l| l.starts_with(&format!("skipped bad mesh {}: ", mesh.display())))
                .collect();
            assert_eq!(lines.len(), 1, "{what}: one skip line expected\n{stderr}");
            assert!(lines[0].contains(problem), "{what}: {}", lines[0]);
            assert!(
                stdout.contains(", 1 bad mesh file skipped"),
                "{what}: {stdout}"
            );
        }
        let _ = std::fs::remove_dir_all(&root);
    }
    println!(
        "segmentation_train_with_each_bad_label_file: {} label cases, {runs} runs",
        cases.len()
    );
}

/// Model metadata that parses but does not fit the weights or the features
/// must be an error naming `model.json`, not a panic or NaN output.
/// (The statistics are a `NormStats`, validated when `model.json` is read: a
/// 1-entry `stats.mean` once panicked with an index out of bounds and a zero
/// `stats.std` gave NaN probabilities with exit status 0.)
#[test]
fn corrupt_model_metadata_is_an_error() {
    let c = corpus("meta");
    let model = tiny_model(&c.dir);
    let last = model.join("last");
    let json = std::fs::read_to_string(last.join("model.json")).expect("model.json");
    let good = c.dir.join("cube.obj");
    let one = |key: &str| -> String {
        // replace the 7-entry array after `key` by a single 0.0
        let start = json.find(key).expect("key") + key.len();
        let open = start + json[start..].find('[').expect("[");
        let close = open + json[open..].find(']').expect("]");
        format!("{}[0.0]{}", &json[..open], &json[close + 1..])
    };
    let zeros = {
        let start = json.find("\"std\"").expect("std");
        let open = start + json[start..].find('[').expect("[");
        let close = open + json[open..].find(']').expect("]");
        format!("{}[0,0,0,0,0,0,0]{}", &json[..open], &json[close + 1..])
    };
    for (name, text) in [
        ("short-mean", one("\"mean\"")),
        ("short-std", one("\"std\"")),
        ("zero-std", zeros),
    ] {
        let d = c.dir.join(name);
        std::fs::create_dir_all(&d).expect("mkdir");
        std::fs::copy(last.join("model.bpk"), d.join("model.bpk")).expect("copy");
        std::fs::write(d.join("model.json"), text).expect("write");
        let o = quadmesh(&["predict".as_ref(), os(&d), os(&good)]);
        check(
            &o,
            &d.join("model.json"),
            None,
            &format!("predict with {name}"),
        );
    }
}

/// A labelled tiny data set under `dir/data` and a segmenter trained on it
/// (`dir/seg-model`), for the tests of segmentation outputs.
fn tiny_segmenter(dir: &Path) -> (PathBuf, PathBuf) {
    let root = dir.join("data");
    tiny_dataset(&root);
    label_tiny_dataset(&root);
    let config = tiny_config(dir);
    let model = dir.join("seg-model");
    let o = quadmesh(&[
        "train".as_ref(),
        "--config".as_ref(),
        os(&config),
        "--task".as_ref(),
        "segmentation".as_ref(),
        "--data".as_ref(),
        os(&root),
        "--out".as_ref(),
        os(&model),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    (root, model)
}

/// The faces of a `predict` PLY with per-face colours: checks the header (vertices, then
/// faces with `red`/`green`/`blue` face properties, no other element) and returns, per face,
/// its corner positions and its colour.
fn ply_faces(ply: &str) -> Vec<(Vec<[f64; 3]>, [u8; 3])> {
    let (header, body) = ply.split_once("end_header\n").expect("header");
    let elements: Vec<&str> = header
        .lines()
        .filter_map(|l| l.strip_prefix("element "))
        .collect();
    assert_eq!(
        elements.len(),
        2,
        "vertex and face elements only:\n{header}"
    );
    let count = |e: &str| -> usize {
        e.split_whitespace()
            .nth(1)
            .and_then(|n| n.parse().ok())
            .expect("count")
    };
    let (nv, nf) = (count(elements[0]), count(elements[1]));
    let face_props: Vec<&str> = header
        .split("element face")
        .nth(1)
        .expect("face element")
        .lines()
        .filter(|l| l.starts_with("property"))
        .collect();
    assert_eq!(
        face_props,
        [
            "property list uchar int vertex_indices",
            "property uchar red",
            "property uchar green",
            "property uchar blue"
        ]
    );
    let lines: Vec<&str> = body.lines().collect();
    assert_eq!(lines.len(), nv + nf, "one line per element");
    fn numbers<T: std::str::FromStr>(line: &str) -> Vec<T> {
        let parse = |t: &str| t.parse().ok().unwrap_or_else(|| panic!("number: {t}"));
        line.split_whitespace().map(parse).collect()
    }
    let vertices: Vec<[f64; 3]> = lines[..nv]
        .iter()
        .map(|l| {
            let c: Vec<f64> = numbers(l);
            [c[0], c[1], c[2]]
        })
        .collect();
    lines[nv..]
        .iter()
        .map(|l| {
            let t: Vec<usize> = numbers(l);
            assert_eq!(t.len(), 1 + t[0] + 3, "corners then red green blue: {l}");
            let corners = t[1..=t[0]].iter().map(|&i| vertices[i]).collect();
            let rgb = [t[1 + t[0]], t[2 + t[0]], t[3 + t[0]]].map(|c| c as u8);
            (corners, rgb)
        })
        .collect()
}

/// `predict` with a segmenter writes, next to the mesh, `<mesh>.seg.ply`: the mesh's
/// vertices and faces (in the mesh file's face order), each face with its predicted label's
/// colour as PLY face colours, and `<mesh>.seg.fseg`: one label per face, whose per-label
/// counts the printed line reports and which the data-set reader takes as the mesh's
/// labels. With `--out DIR` the files are `DIR/<stem>.seg.ply` and `DIR/<stem>.fseg`; a
/// second mesh of the same stem, or a DIR that holds the mesh's own labels, is one error
/// line and exit status 1, the other meshes still written; a DIR that cannot be created is
/// one error line.
#[test]
fn predict_with_a_segmenter_writes_a_coloured_ply() {
    let c = corpus("seg-ply");
    let (root, model) = tiny_segmenter(&c.dir);
    let mesh_path = root.join("fat/test/m0.obj");
    // Test-time re-tessellation would replace the labelled edges: a one-line error.
    let o = quadmesh(&[
        "predict".as_ref(),
        os(&model),
        os(&mesh_path),
        "--tta=2".as_ref(),
    ]);
    assert_no_panic(&o, "predict --tta with a segmenter");
    assert!(!o.status.success());
    assert!(text(&o).1.contains("tta"), "{:?}", text(&o));
    let o = quadmesh(&["predict".as_ref(), os(&model), os(&mesh_path)]);
    assert_no_panic(&o, "predict with a segmenter");
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    // `<mesh>: <F> faces labelled [n0, n1] (<E> edges) -> <ply>, <fseg>`
    let counts: Vec<usize> = stdout
        .split_once('[')
        .and_then(|(_, r)| r.split_once(']'))
        .map(|(inside, _)| {
            inside
                .split(',')
                .map(|t| t.trim().parse().expect("count"))
                .collect()
        })
        .expect("label counts in the output");
    let ply_path = root.join("fat/test/m0.obj.seg.ply");
    let fseg_path = root.join("fat/test/m0.obj.seg.fseg");
    assert!(
        stdout.contains(&format!(
            "-> {}, {}",
            ply_path.display(),
            fseg_path.display()
        )),
        "{stdout}"
    );
    let mesh = quadmesh_core::read_mesh(&mesh_path).expect("mesh");
    let faces = ply_faces(&std::fs::read_to_string(&ply_path).expect("ply"));
    assert_eq!(faces.len(), mesh.num_faces());
    for ((corners, _), f) in faces.iter().zip(mesh.faces()) {
        let want: Vec<[f64; 3]> = mesh
            .face_vertices(f)
            .map(|v| mesh.position(v).to_array())
            .collect();
        assert_eq!(
            corners, &want,
            "faces in the mesh's order, corners in order"
        );
    }
    let labels = quadmesh_train::dataset::parse_labels(
        &std::fs::read_to_string(&fseg_path).expect("fseg"),
        &fseg_path,
    )
    .expect("the label file parses");
    assert_eq!(labels.len(), mesh.num_faces());
    let palette = [[228, 26, 28], [55, 126, 184]];
    let mut per_label = vec![0usize; palette.len()];
    for ((_, rgb), &l) in faces.iter().zip(&labels) {
        assert_eq!(
            *rgb, palette[l as usize],
            "the face's colour is its label's"
        );
        per_label[l as usize] += 1;
    }
    assert_eq!(per_label, counts, "labels match the printed label counts");
    assert_eq!(per_label.iter().sum::<usize>(), mesh.num_faces());

    // --out DIR: <stem>.seg.ply and <stem>.fseg; the label file is a data set's: a copy of
    // the mesh beside it reads it as its labels.
    let out = c.dir.join("predicted");
    let thin = root.join("thin/test/m0.obj");
    let o = quadmesh(&[
        "predict".as_ref(),
        os(&model),
        os(&mesh_path),
        os(&thin),
        "--out".as_ref(),
        os(&out),
    ]);
    assert_no_panic(&o, "predict --out");
    // The second m0 would replace the first's files.
    check(
        &o,
        &out.join("m0.seg.ply"),
        Some("also the output of"),
        "same stem",
    );
    let fed = out.join("m0.obj");
    std::fs::copy(&mesh_path, &fed).expect("copy mesh");
    match quadmesh_train::dataset::read_labels(&fed, &mesh).expect("labels read back") {
        quadmesh_train::dataset::SegLabels::Faces(back) => assert_eq!(back, labels),
        other => panic!("per-face labels expected: {other:?}"),
    }
    let again = ply_faces(&std::fs::read_to_string(out.join("m0.seg.ply")).expect("ply"));
    assert_eq!(again, faces, "the same prediction wherever it is written");
    // --out DIR holding the mesh's own labels: refused, the labels untouched.
    let own = root.join("fat/test/m0.fseg");
    let before = std::fs::read(&own).expect("own labels");
    let o = quadmesh(&[
        "predict".as_ref(),
        os(&model),
        os(&mesh_path),
        "--out".as_ref(),
        os(&root.join("fat/test")),
    ]);
    check(
        &o,
        &own,
        Some("is the label file of"),
        "--out the mesh's folder",
    );
    assert_eq!(std::fs::read(&own).expect("own labels"), before);
    // An --out that cannot be created: one line naming it, before any prediction.
    let blocked = c.dir.join("a-file").join("out");
    std::fs::write(c.dir.join("a-file"), b"x").expect("write");
    let o = quadmesh(&[
        "predict".as_ref(),
        os(&model),
        os(&mesh_path),
        "--out".as_ref(),
        os(&blocked),
    ]);
    check(
        &o,
        &blocked,
        Some("cannot write"),
        "--out under a regular file",
    );
    assert!(text(&o).0.is_empty(), "nothing predicted");
}

/// `eval` of a segmenter prints the edge confusion matrix, then the face one with the face
/// accuracy plain and area-weighted and each label's IoU with their mean, then the loss.
#[test]
fn eval_of_a_segmenter_prints_the_face_metrics() {
    let c = corpus("seg-eval-faces");
    let (root, model) = tiny_segmenter(&c.dir);
    let o = quadmesh(&["eval".as_ref(), os(&model), os(&root)]);
    assert_no_panic(&o, "eval of a segmenter");
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    let at = |needle: &str| {
        stdout
            .find(needle)
            .unwrap_or_else(|| panic!("`{needle}` missing:\n{stdout}"))
    };
    assert!(at("edges:") < at("faces:") && at("faces:") < at("face accuracy "));
    assert!(at("face accuracy ") < at("IoU: part0 ") && at("IoU: part0 ") < at("loss "));
    // The two test meshes' faces are counted.
    let faces: usize = ["fat", "thin"]
        .iter()
        .map(|class| {
            let mesh = quadmesh_core::read_mesh(root.join(class).join("test/m0.obj"));
            mesh.expect("mesh").num_faces()
        })
        .sum();
    assert!(
        stdout.contains(&format!(" over {faces} faces of 2 meshes")),
        "{stdout}"
    );
}

/// `eval` of a segmenter on data with a label it has no output for must be
/// an error naming the label file (the cross-entropy's gather once panicked:
/// `index 7 out of bounds for dimension of size 2`).
#[test]
fn eval_with_labels_beyond_the_model_is_an_error() {
    let c = corpus("seg-eval");
    let (root, model) = tiny_segmenter(&c.dir);
    let labels = root.join("fat/test/m0.fseg");
    let mut text_labels = std::fs::read_to_string(&labels).expect("labels");
    text_labels.replace_range(0..1, "7");
    std::fs::write(&labels, text_labels).expect("write");
    let o = quadmesh(&["eval".as_ref(), os(&model), os(&root)]);
    check(
        &o,
        &labels,
        Some("beyond the model"),
        "eval with label 7 of 2 parts",
    );
}

/// A bad config file or override: one line naming the file (or the key),
/// exit status non-zero, no panic, nothing trained.
#[test]
fn train_config_errors_are_one_line() {
    let c = corpus("config");
    let data = c.dir.join("data");
    tiny_dataset(&data);
    let files: &[(&str, &[u8], &str)] = &[
        ("unclosed.toml", b"epochs = [\n", "unclosed array"),
        (
            "unknown.toml",
            b"[optim]\nlearning_rate = 2\n",
            "unknown field `learning_rate`",
        ),
        (
            "unknown_model.toml",
            b"[model]\nchanels = [8]\n",
            "unknown field `chanels` in [model]",
        ),
        ("type.toml", b"epochs = \"many\"\n", "invalid type"),
        ("negative.toml", b"seed = -1\n", "invalid value"),
        ("skip.toml", b"[data]\nskip_bad = 3\n", "expected a boolean"),
        (
            "zero_batch.toml",
            b"[optim]\nbatch_size = 0\n",
            "batch_size",
        ),
        ("groups.toml", b"[model]\nnorm_groups = 5\n", "norm_groups"),
        ("binary.toml", b"\x00\xff\xfe\x01", "cannot read"),
        ("empty_table.toml", b"[]\n", "TOML parse error"),
    ];
    let mut runs = 0;
    for (name, content, problem) in files {
        let p = c.dir.join(name);
        std::fs::write(&p, content).expect("write");
        let o = quadmesh(&[
            "train".as_ref(),
            "--config".as_ref(),
            os(&p),
            "--data".as_ref(),
            os(&data),
            "--out".as_ref(),
            os(&c.dir.join("never")),
        ]);
        runs += 1;
        let what = format!("quadmesh train --config {name}");
        // A value out of range names the file and the key (before, only the key).
        check(&o, &p, Some(problem), &what);
        if name.starts_with("zero_batch") || name.starts_with("groups") {
            let (_, stderr) = text(&o);
            assert!(
                stderr.contains(&format!("{name}: invalid config: ")),
                "{what}: {stderr}"
            );
        }
        assert!(!c.dir.join("never").exists(), "{what}: wrote a run folder");
    }
    // A value made out of range by an override: the file is named, with the options.
    let good = c.dir.join("good.toml");
    std::fs::write(&good, b"epochs = 1\n").expect("write");
    let o = quadmesh(&[
        "train".as_ref(),
        "--config".as_ref(),
        os(&good),
        "--set".as_ref(),
        "optim.batch_size=0".as_ref(),
        "--out".as_ref(),
        os(&c.dir.join("never")),
    ]);
    assert_no_panic(&o, "train --set optim.batch_size=0");
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(format!("{stdout}{stderr}").lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&format!(
            "{} with the command line's options: invalid config: optim.batch_size",
            good.display()
        )),
        "{stderr}"
    );
    for (name, problem) in [
        ("folder.obj", "cannot read"),
        ("missing.off", "cannot read"),
    ] {
        let p = c.dir.join(name);
        let o = quadmesh(&["train".as_ref(), "--config".as_ref(), os(&p)]);
        runs += 1;
        check(
            &o,
            &p,
            Some(problem),
            &format!("quadmesh train --config {name}"),
        );
    }
    for set in [
        "optim.lr=fast",
        "model.channels=[",
        "optim.lr_typo=1",
        "optim=1",
        "epochs=-3",
    ] {
        let o = quadmesh(&[
            "train".as_ref(),
            "--data".as_ref(),
            os(&data),
            "--out".as_ref(),
            os(&c.dir.join("never")),
            "--set".as_ref(),
            set.as_ref(),
        ]);
        runs += 1;
        let what = format!("quadmesh train --set {set}");
        assert_no_panic(&o, &what);
        assert!(!o.status.success(), "{what}: succeeded");
        let (stdout, stderr) = text(&o);
        let all = format!("{stdout}{stderr}");
        assert_eq!(all.lines().count(), 1, "{what}: one line expected\n{all}");
        assert!(all.starts_with("error: "), "{what}: {all}");
        assert!(!c.dir.join("never").exists(), "{what}: wrote a run folder");
    }
    println!("train_config_errors_are_one_line: {runs} runs");
}

// ---------------------------------------------------------------------------
// second round (issue 19): failed writes to standard output, entries that are
// not regular files, colliding outputs, names that could split a line, one bad
// file among the meshes given to predict

/// Runs `quadmesh` with `stdout` as its standard output (standard error captured).
fn quadmesh_to(args: &[&std::ffi::OsStr], stdout: std::process::Stdio) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadmesh"))
        .args(args)
        .stdout(stdout)
        .output()
        .expect("run quadmesh")
}

/// A pipe whose reading end is already closed: every write to it fails with EPIPE.
fn closed_pipe() -> std::process::Stdio {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    writer.into()
}

/// The commands that write to standard output, on small inputs under `dir`; `tag` keeps
/// their output folders apart.
fn printing_commands(dir: &Path, model: &Path, tag: &str) -> Vec<Vec<std::ffi::OsString>> {
    let cube = dir.join("cube.obj");
    let data = dir.join("tiny-data");
    let config = dir.join("tiny.toml");
    let argv = |a: &[&std::ffi::OsStr]| a.iter().map(|s| s.to_os_string()).collect();
    vec![
        argv(&["check".as_ref(), os(&cube)]),
        argv(&["check".as_ref(), os(&data)]),
        argv(&["features".as_ref(), os(&cube)]),
        argv(&[
            "convert".as_ref(),
            os(&cube),
            os(&dir.join(format!("{tag}.obj"))),
        ]),
        // a folder: the lines are written from worker threads
        argv(&[
            "convert".as_ref(),
            os(&data),
            os(&dir.join(format!("{tag}-converted"))),
        ]),
        argv(&["predict".as_ref(), os(model), os(&cube)]),
        argv(&["eval".as_ref(), os(model), os(&data)]),
        argv(&[
            "train".as_ref(),
            "--config".as_ref(),
            os(&config),
            "--data".as_ref(),
            os(&data),
            "--out".as_ref(),
            os(&dir.join(format!("{tag}-run"))),
        ]),
        argv(&["--help".as_ref()]),
        argv(&["check".as_ref(), "--help".as_ref()]),
        argv(&["train".as_ref(), "--help".as_ref()]),
        argv(&["--version".as_ref()]),
        argv(&["completions".as_ref(), "bash".as_ref()]),
    ]
}

/// A full disk (`/dev/full`) as standard output is one line on standard error and exit
/// status 1, in every command; a closed pipe (`| head`) ends the command quietly with status
/// 141. Never a panic (each once panicked with `failed printing to stdout`, `check` exited 0
/// having written nothing).
#[cfg(target_os = "linux")]
#[test]
fn a_failed_write_to_stdout_is_an_error_or_a_quiet_end() {
    let c = corpus("stdout");
    let model = tiny_model(&c.dir);
    let mut runs = 0;
    for (tag, full) in [("full", true), ("pipe", false)] {
        for args in printing_commands(&c.dir, &model, tag) {
            let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let stdout: std::process::Stdio = if full {
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/full")
                    .expect("/dev/full")
                    .into()
            } else {
                closed_pipe()
            };
            let o = quadmesh_to(&args, stdout);
            runs += 1;
            let what = format!(
                "quadmesh {} > {}",
                args.iter()
                    .map(|a| a.to_string_lossy())
                    .collect::<Vec<_>>()
                    .join(" "),
                if full { "/dev/full" } else { "a closed pipe" }
            );
            assert_no_panic(&o, &what);
            let (_, err) = text(&o);
            if full {
                assert_eq!(o.status.code(), Some(1), "{what}\n{err}");
                assert_eq!(err.lines().count(), 1, "{what}: one line expected\n{err}");
                assert!(
                    err.starts_with("error: cannot write to standard output: ")
                        && err.contains("No space left"),
                    "{what}: {err}"
                );
            } else {
                assert_eq!(o.status.code(), Some(141), "{what}\n{err}");
                assert!(
                    !err.lines().any(|l| l.starts_with("error")),
                    "{what}: not quiet\n{err}"
                );
            }
        }
    }
    println!("a_failed_write_to_stdout_is_an_error_or_a_quiet_end: {runs} runs");
}

/// Runs `quadmesh` and waits for it at most `limit` (then kills it and fails): a guard
/// against a command that blocks forever, not a measurement.
#[cfg(unix)]
fn quadmesh_or_hang(args: &[&std::ffi::OsStr], limit: std::time::Duration, what: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadmesh"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run quadmesh");
    let start = std::time::Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?} (blocked on a FIFO?)");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

/// A FIFO named `fifo.obj` (which blocked `check` and `features` forever) and a link to
/// `/dev/zero` named `zero.obj` (read until memory ran out) are each reported in one line
/// and skipped by `check`, `features` and `convert`, in a folder and as arguments; the good
/// mesh beside them is still read.
#[cfg(unix)]
#[test]
fn folder_walks_read_only_regular_files() {
    let c = corpus("special");
    let root = c.dir.join("ds");
    let split = root.join("thing").join("train");
    std::fs::create_dir_all(&split).expect("mkdir");
    let good = split.join("good.obj");
    std::fs::write(&good, CUBE_OBJ).expect("write");
    let fifo = split.join("fifo.obj");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success(), "mkfifo failed");
    let zero = split.join("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &zero).expect("symlink");
    let limit = std::time::Duration::from_secs(120);
    for cmd in ["check", "features", "convert"] {
        let out = c.dir.join(format!("out-{cmd}"));
        let mut args = vec![cmd.as_ref(), os(&root)];
        if cmd == "convert" {
            args.push(os(&out));
        }
        let what = format!("quadmesh {cmd} DATA (holding a FIFO and a link to /dev/zero)");
        let o = quadmesh_or_hang(&args, limit, &what);
        for special in [&fifo, &zero] {
            check(&o, special, Some("not a regular file"), &what);
        }
        if cmd == "convert" {
            assert!(
                out.join("thing/train/good.obj").is_file(),
                "{what}: the good mesh was not converted"
            );
        } else {
            let (stdout, _) = text(&o);
            assert!(
                stdout.contains(&format!("{}:", good.display())),
                "{what}: the good mesh was not read\n{stdout}"
            );
        }
        // as an argument
        let fifo_out = c.dir.join("fifo-out.obj");
        let mut args = vec![cmd.as_ref(), os(&fifo)];
        if cmd == "convert" {
            args.push(os(&fifo_out));
        }
        let what = format!("quadmesh {cmd} FIFO");
        let o = quadmesh_or_hang(&args, limit, &what);
        check(&o, &fifo, Some("not a regular file (a FIFO)"), &what);
    }
}

/// A folder `convert` whose inputs map to one output (`a.obj` and `a.off.gz` -> `a.obj`)
/// is refused before anything is converted, with one line naming both inputs and the
/// output, the same on every run (it once overwrote one with the other, which one
/// depending on thread timing, and exited 0).
#[test]
fn convert_refuses_two_inputs_for_one_output() {
    let c = corpus("collide");
    let root = c.dir.join("ds");
    let split = root.join("cup").join("train");
    std::fs::create_dir_all(&split).expect("mkdir");
    let (a_obj, a_gz) = (split.join("a.obj"), split.join("a.off.gz"));
    std::fs::write(&a_obj, CUBE_OBJ).expect("write");
    std::fs::write(&a_gz, gzip(CUBE_OFF.as_bytes())).expect("write");
    std::fs::write(split.join("b.off"), CUBE_OFF).expect("write");
    let out = c.dir.join("out");
    let target = out.join("cup").join("train").join("a.obj");
    let mut first = None;
    for run in 0..2 {
        let o = quadmesh(&["convert".as_ref(), os(&root), os(&out)]);
        let what = format!("quadmesh convert (a.obj and a.off.gz), run {run}");
        assert_no_panic(&o, &what);
        let (stdout, stderr) = text(&o);
        assert!(
            !o.status.success(),
            "{what}: exit status 0\n{stdout}{stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{what}: one line\n{stderr}");
        for p in [&a_obj, &a_gz, &target] {
            assert!(
                stderr.contains(&p.display().to_string()),
                "{what}: {} not named\n{stderr}",
                p.display()
            );
        }
        assert!(
            !stdout.contains(" -> quads ") && !target.exists() && !out.join("cup").exists(),
            "{what}: something was converted\n{stdout}"
        );
        match &first {
            None => first = Some(stderr),
            Some(f) => assert_eq!(f, &stderr, "{what}: not deterministic"),
        }
    }
}

/// File names with a newline, a tab, a double quote or bytes that are not UTF-8 keep
/// `check` at one line per file: names that could split a line or are not UTF-8 are quoted
/// with escapes (a newline once split the line in two; a non-UTF-8 argument was refused).
#[cfg(unix)]
#[test]
fn check_writes_one_line_per_file_whatever_the_names() {
    use std::os::unix::ffi::OsStrExt;
    let c = corpus("names");
    let d = c.dir.join("names");
    std::fs::create_dir_all(&d).expect("mkdir");
    // (a folder: quadmesh-core tells the format from a file name that is UTF-8)
    let non_utf8 = d
        .join(std::ffi::OsStr::from_bytes(b"\xff\xfe"))
        .join("cube.obj");
    let files: [(PathBuf, &str, String); 4] = [
        (
            d.join("new\nline.obj"),
            CUBE_OBJ,
            format!("\"{}/new\\nline.obj\": ok  ", d.display()),
        ),
        (
            d.join("tab\tbad.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            format!("\"{}/tab\\tbad.obj\": error: ", d.display()),
        ),
        (
            // a quote inside the path is left as it is (only a leading one is quoted)
            d.join("\"quoted\".obj"),
            CUBE_OBJ,
            format!("{}/\"quoted\".obj: ok  ", d.display()),
        ),
        (
            non_utf8.clone(),
            CUBE_OBJ,
            format!("\"{}/\\xff\\xfe/cube.obj\": ok  ", d.display()),
        ),
    ];
    for (p, content, _) in &files {
        std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
        std::fs::write(p, content).expect("write");
    }
    let o = quadmesh(&["check".as_ref(), os(&d)]);
    assert_no_panic(&o, "check NAMES");
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{stdout}{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), files.len(), "one line per file\n{stdout}");
    for (_, _, start) in &files {
        assert!(
            lines.iter().any(|l| l.starts_with(start.as_str())),
            "no line starts with {start}\n{stdout}"
        );
    }
    // a name that is not UTF-8, as an argument
    let o = quadmesh(&["check".as_ref(), os(&non_utf8)]);
    assert_no_panic(&o, "check NON-UTF-8");
    assert!(o.status.success(), "{:?}", text(&o));
}

/// `predict` with one bad file among good ones predicts the good ones, names the bad one in
/// one line and exits non-zero (it once printed no prediction at all).
#[test]
fn predict_reports_a_bad_file_and_predicts_the_others() {
    let c = corpus("predict-mixed");
    let model = tiny_model(&c.dir);
    let (good, bad, other) = (
        c.dir.join("cube.obj"),
        c.dir.join("repeated_vertex.obj"),
        c.dir.join("cube.off"),
    );
    let o = quadmesh(&[
        "predict".as_ref(),
        os(&model),
        os(&good),
        os(&bad),
        os(&other),
    ]);
    let what = "quadmesh predict MODEL good bad good";
    check(&o, &bad, Some("more than once"), what);
    let (stdout, _) = text(&o);
    for p in [&good, &other] {
        assert_eq!(
            stdout
                .lines()
                .filter(|l| l.starts_with(&format!("{}: ", p.display())))
                .count(),
            1,
            "{what}: {} not predicted\n{stdout}",
            p.display()
        );
    }
}

/// The read limits are options of every command (they were only environment variables):
/// `--max-mesh-bytes` and `--max-mesh-elements`, before or after the subcommand, over the
/// environment's; the error of a crossed limit names the option and the variable; a
/// malformed value is a usage error.
#[test]
fn read_limits_are_command_line_options() {
    let dir = std::env::temp_dir().join(format!("quadmesh-cli-limits-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    let cube = dir.join("cube.obj");
    std::fs::write(&cube, CUBE_OBJ).expect("write");
    let run = |args: &[&str], env: Option<&str>| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_quadmesh"));
        cmd.args(args).arg(&cube);
        cmd.env_remove("QUADMESH_MAX_MESH_BYTES")
            .env_remove("QUADMESH_MAX_MESH_ELEMENTS");
        if let Some(v) = env {
            cmd.env("QUADMESH_MAX_MESH_BYTES", v);
        }
        let o = cmd.output().expect("run quadmesh");
        assert_no_panic(&o, &format!("{args:?}"));
        o
    };
    for args in [
        &["--max-mesh-bytes", "100", "check"][..],
        &["check", "--max-mesh-bytes=100"],
        &["features", "--max-mesh-bytes", "100"],
    ] {
        let o = run(args, None);
        // `check` reports each file on standard output, the others on standard error.
        let (out, err) = text(&o);
        let err = format!("{out}{err}");
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("limit of 100 bytes"), "{args:?}: {err}");
        assert!(err.contains("--max-mesh-bytes"), "{args:?}: {err}");
        assert!(err.contains("QUADMESH_MAX_MESH_BYTES"), "{args:?}: {err}");
    }
    let o = run(&["check", "--max-mesh-elements", "4"], None);
    let (err, _) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("--max-mesh-elements"), "{err}");
    // The option wins over the environment, and the environment alone still works.
    assert!(
        run(&["check", "--max-mesh-bytes", "1K"], Some("100"))
            .status
            .success()
    );
    assert_eq!(run(&["check"], Some("100")).status.code(), Some(1));
    assert!(run(&["check"], None).status.success());
    for bad in ["12X", "", "-1", "99999999999999999999T"] {
        let o = run(&["check", "--max-mesh-bytes", bad], None);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o).1);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Training writes its progress to standard error; a standard error that fails (a full
/// disk, a closed pipe) must not cost the run: before, the first progress line panicked
/// (`failed printing to stderr`) and the run died before its first epoch.
#[test]
fn train_survives_a_failing_stderr() {
    let dir =
        std::env::temp_dir().join(format!("quadmesh-cli-train-stderr-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    let data = dir.join("data");
    tiny_dataset(&data);
    let config = tiny_config(&dir);
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full");
    for (tag, stderr) in [
        ("full", full().ok().map(std::process::Stdio::from)),
        ("pipe", Some(closed_pipe())),
    ] {
        let Some(stderr) = stderr else { continue };
        let out = dir.join(format!("run-{tag}"));
        let o = Command::new(env!("CARGO_BIN_EXE_quadmesh"))
            .args(["train".as_ref(), "--config".as_ref(), os(&config)])
            .args(["--data".as_ref(), os(&data), "--out".as_ref(), os(&out)])
            .args(["--set", "run.verbose=true", "--set", "run.progress=true"])
            .stderr(stderr)
            .output()
            .expect("run quadmesh");
        assert_eq!(o.status.code(), Some(0), "{tag}: {o:?}");
        assert!(out.join("last/model.bpk").is_file(), "{tag}: no model");
        assert!(out.join("summary.json").is_file(), "{tag}: no summary");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
