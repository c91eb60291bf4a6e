//! The `quadmesh` binary on a generated corpus of bad inputs: every error
//! class of quadmesh-core, binary garbage, truncated files, huge indices,
//! NaN / infinite / 1e30-scale coordinates, empty files, a directory, a
//! path through a regular file, odd file names. For each file, and for a
//! data set folder holding one such file next to a good mesh, `check`,
//! `features` and `convert` must exit non-zero with exactly one line naming
//! the file (and, where the class is known, the problem), and never panic.
//! Unwritable outputs must be refused with a clear error before any
//! conversion work is done.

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
    c.add(
        "count_2e8.off",
        b"OFF\n200000000 1 0\n0 0 0\n",
        bad("file ends early"),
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
    c
}

fn os(s: &Path) -> &std::ffi::OsStr {
    s.as_os_str()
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
            check(&o, path, e.problem, &what);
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
        if path.is_dir() {
            std::fs::create_dir_all(&bad_path).expect("mkdir");
        } else {
            std::fs::copy(path, &bad_path).expect("copy");
        }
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
            check(&o, path, e.problem, &what);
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
    // a folder given where a file is expected
    for cmd in ["check", "features"] {
        let o = quadmesh(&[cmd.as_ref(), os(&c.dir)]);
        check(&o, &c.dir, None, &format!("quadmesh {cmd} FOLDER"));
    }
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
}
