//! The reading items of issue 19: OFF faces whose corners continue on the
//! next line, an OFF face's message saying what it announced and what it
//! listed, and the read limits ([`ReadLimits`]): decompressed bytes, element
//! counts announced by a header or read, corners of one face. Every input is
//! made here, in a temporary folder.

mod common;

use std::path::Path;

use common::{CUBE_QUADS, cube_off, cube_vertices, gzip, gzip_bomb, temp_dir, write};

use quadmesh_core::{
    BuildOptions, Mesh, MeshError, NotTextReason, ParseError, ReadLimit, ReadLimits, read_mesh,
    read_mesh_with_limits, read_soup_with_limits,
};

/// Reading fails with an error `is` accepts, pointing at `line`, naming the
/// file (and the line) in its message; returns the message.
fn refused(
    path: &Path,
    limits: &ReadLimits,
    line: Option<usize>,
    is: impl Fn(&MeshError) -> bool,
) -> String {
    let err = match read_mesh_with_limits(path, &BuildOptions::default(), limits) {
        Ok(_) => panic!("{}: expected an error, got a mesh", path.display()),
        Err(e) => e,
    };
    assert!(is(&err), "{}: unexpected error {err:?}", path.display());
    assert_eq!(err.line(), line, "{}: {err:?}", path.display());
    let msg = err.to_string();
    let shown = path.display().to_string();
    match line {
        Some(l) => assert!(msg.starts_with(&format!("{shown}:{l}: ")), "{msg}"),
        None => assert!(msg.starts_with(&format!("{shown}: ")), "{msg}"),
    }
    msg
}

/// OFF is whitespace-separated: a face's corners may continue on the next
/// lines (libigl reads and real files use this), with comments and blank
/// lines between; the result is the mesh of the one-line file.
#[test]
fn off_faces_continue_on_next_lines() {
    let dir = temp_dir("multiline");
    let want =
        read_mesh(write(&dir, "one_line.off", cube_off().as_bytes())).expect("one-line cube");
    let v = cube_vertices();
    let q = CUBE_QUADS;
    let split_after_count: String = q
        .iter()
        .map(|f| format!("4\n{} {} {} {}\n", f[0], f[1], f[2], f[3]))
        .collect();
    let split_mid: String = q
        .iter()
        .map(|f| format!("4 {} {}\n  {} {}\n", f[0], f[1], f[2], f[3]))
        .collect();
    let one_token_per_line: String = q
        .iter()
        .map(|f| {
            format!(
                "4\n# corners follow\n{}\n\n{}\n{} # third\n{}\n",
                f[0], f[1], f[2], f[3]
            )
        })
        .collect();
    // COFF: colours after the coordinates and after one-line faces' corners.
    let coff_vertices: String = v.lines().map(|l| format!("{l} 0.5 0.5 0.5 1\n")).collect();
    let coff_faces: String = q
        .iter()
        .enumerate()
        .map(|(k, f)| {
            if k % 2 == 0 {
                format!("4 {} {} {} {} 255 0 0\n", f[0], f[1], f[2], f[3])
            } else {
                format!("4 {} {} {}\n{}\n", f[0], f[1], f[2], f[3])
            }
        })
        .collect();
    let cases = [
        (
            "after_count.off",
            format!("OFF\n8 6 12\n{v}{split_after_count}"),
        ),
        ("mid_face.off", format!("OFF\n8 6 12\n{v}{split_mid}")),
        (
            "token_lines.off",
            format!("OFF\n# counts\n8 6 12\n{v}{one_token_per_line}"),
        ),
        (
            "counts_on_header.off",
            format!("OFF 8 6 12\n{v}{split_mid}"),
        ),
        (
            "coff.off",
            format!("COFF\n8 6 12\n{coff_vertices}{coff_faces}"),
        ),
        (
            "crlf.off",
            format!("OFF\n8 6 12\n{v}{split_mid}").replace('\n', "\r\n"),
        ),
    ];
    for (name, text) in &cases {
        let p = write(&dir, name, text.as_bytes());
        let m = read_mesh(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m, want, "{name}");
        let gz = write(&dir, &format!("{name}.gz"), &gzip(text.as_bytes()));
        assert_eq!(read_mesh(&gz).expect("gzip"), want, "{name}.gz");
    }
    // A bad token on a continuation line names that line.
    let text = format!("OFF\n8 6 12\n{v}4 0 2\n3 x\n");
    let p = write(&dir, "bad_continuation.off", text.as_bytes());
    refused(
        &p,
        &ReadLimits::default(),
        Some(12),
        |e| matches!(e.parse(), Some(ParseError::BadNumber { token }) if token == "x"),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A face that announces 5 corners and lists 4 is reported as such, at its
/// line, whether the file ends there or the next line is another face.
#[test]
fn off_face_says_what_it_announced_and_what_it_listed() {
    let dir = temp_dir("announce");
    let square = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
    // File name, text, the expected error, what its message says.
    type Case = (&'static str, String, fn(&MeshError) -> bool, &'static str);
    let cases: [Case; 3] = [
        (
            "at_end.off",
            format!("OFF\n4 1 0\n{square}5 0 1 2 3\n"),
            |e| is_corner_count(e, 5, 4, false),
            "face announces 5 corners but lists 4 before the file ends",
        ),
        (
            "then_next_face.off",
            format!("OFF\n4 2 0\n{square}5 0 1 2 3\n4 0 1 2 3\n"),
            |e| is_corner_count(e, 5, 4, true),
            "face announces 5 corners but lists 4 (the next line does not complete it)",
        ),
        (
            "two.off",
            format!("OFF\n4 1 0\n{square}2 0 1\n"),
            |e| e.parse() == Some(&ParseError::AnnouncedTooFewCorners { announced: 2 }),
            "face announces 2 corners; a face needs at least 3",
        ),
    ];
    for (name, text, is, says) in cases {
        let p = write(&dir, name, text.as_bytes());
        let msg = refused(&p, &ReadLimits::default(), Some(7), is);
        assert!(msg.contains(says), "{msg}");
        assert!(!msg.contains("face has"), "{msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn is_corner_count(e: &MeshError, announced: u64, found: usize, continued: bool) -> bool {
    e.parse()
        == Some(&ParseError::FaceCornerCount {
            announced,
            found,
            continued,
        })
}

fn is_limit(e: &MeshError, which: ReadLimit, max: u64, ann: Option<u64>) -> bool {
    matches!(e, MeshError::LimitExceeded { limit, max: m, announced, .. }
        if *limit == which && *m == max && *announced == ann)
}

/// A tiny file whose header announces 2^31 vertices (or faces) is refused by
/// the limit at the counts line; with the limits lifted it is refused as
/// ending early, without reserving room for 2^31 vertices (which would abort
/// the process).
#[test]
fn header_counts_are_checked_before_allocating() {
    let dir = temp_dir("header");
    let defaults = ReadLimits::default();
    let nv = 1u64 << 31;
    let p = write(
        &dir,
        "many_vertices.off",
        format!("OFF\n{nv} 1 0\n0 0 0\n").as_bytes(),
    );
    let msg = refused(&p, &defaults, Some(2), |e| {
        is_limit(e, ReadLimit::Vertices, defaults.max_vertices, Some(nv))
    });
    for part in [
        "the header's vertex count 2147483648 is too large (the limit is 50000000)",
        "QUADMESH_MAX_MESH_ELEMENTS",
    ] {
        assert!(msg.contains(part), "{msg}");
    }
    let gz = write(
        &dir,
        "many_vertices.off.gz",
        &gzip(&std::fs::read(&p).expect("read")),
    );
    refused(&gz, &defaults, Some(2), |e| {
        is_limit(e, ReadLimit::Vertices, defaults.max_vertices, Some(nv))
    });
    let p = write(
        &dir,
        "many_faces.off",
        format!("OFF 1 {nv} 0\n0 0 0\n").as_bytes(),
    );
    refused(&p, &defaults, Some(1), |e| {
        is_limit(e, ReadLimit::Faces, defaults.max_faces, Some(nv))
    });
    let lifted = ReadLimits::unlimited();
    for name in [
        "many_vertices.off",
        "many_vertices.off.gz",
        "many_faces.off",
    ] {
        refused(&dir.join(name), &lifted, None, |e| {
            matches!(e.parse(), Some(ParseError::UnexpectedEof { .. }))
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Element limits while reading: the first element over the limit is
/// refused at its line, in OBJ and OFF, plain and gzip.
#[test]
fn element_limits_stop_at_the_offending_line() {
    let dir = temp_dir("elements");
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 4 3 2 1\n";
    let tight = |f: fn(&mut ReadLimits)| {
        let mut l = ReadLimits::default();
        f(&mut l);
        l
    };
    let three_vertices = tight(|l| l.max_vertices = 3);
    let one_face = tight(|l| l.max_faces = 1);
    let three_corners = tight(|l| l.max_face_corners = 3);
    for (name, bytes) in [
        ("square.obj", obj.as_bytes().to_vec()),
        ("square.obj.gz", gzip(obj.as_bytes())),
    ] {
        let p = write(&dir, name, &bytes);
        refused(&p, &three_vertices, Some(4), |e| {
            is_limit(e, ReadLimit::Vertices, 3, None)
        });
        refused(&p, &one_face, Some(6), |e| {
            is_limit(e, ReadLimit::Faces, 1, None)
        });
        let msg = refused(&p, &three_corners, Some(5), |e| {
            is_limit(e, ReadLimit::FaceCorners, 3, None)
        });
        assert!(
            msg.contains("a face has more than the limit of 3 corners"),
            "{msg}"
        );
    }
    let off = "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let p = write(&dir, "square.off", off.as_bytes());
    refused(&p, &three_vertices, Some(2), |e| {
        is_limit(e, ReadLimit::Vertices, 3, Some(4))
    });
    let msg = refused(&p, &three_corners, Some(7), |e| {
        is_limit(e, ReadLimit::FaceCorners, 3, Some(4))
    });
    assert!(
        msg.contains("a face's corner count 4 is too large (the limit is 3)"),
        "{msg}"
    );
    // Exactly at the limits is accepted.
    let exact = ReadLimits::default().with_max_elements(4);
    read_soup_with_limits(&p, &exact).expect("at the limits");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A gzip bomb: 1 MiB of comment lines compressed, the member repeated 200
/// times (200 MiB of text in about 200 KiB). With a 4 MiB limit reading stops
/// at the limit with a typed error naming the option; the same text within
/// the limit is read to its end.
#[test]
fn decompressed_bytes_are_capped() {
    let dir = temp_dir("bomb");
    let line = "# padding padding padding padding padding padding\n";
    let bomb = gzip_bomb(line, 200);
    assert!(
        bomb.len() < 1 << 20,
        "the bomb is small: {} bytes",
        bomb.len()
    );
    let p = write(&dir, "bomb.obj.gz", &bomb);
    let limits = ReadLimits {
        max_bytes: 4 << 20,
        ..ReadLimits::default()
    };
    let err = read_soup_with_limits(&p, &limits).expect_err("over the limit");
    assert!(is_limit(&err, ReadLimit::Bytes, 4 << 20, None), "{err:?}");
    let msg = err.to_string();
    for part in [
        "larger than the limit of 4194304 bytes",
        "QUADMESH_MAX_MESH_BYTES",
    ] {
        assert!(msg.contains(part), "{msg}");
    }
    // The line where the limit was crossed.
    assert_eq!(err.line(), Some((4 << 20) / line.len() + 1), "{err:?}");
    // Two members fit: read to the end (no faces, so not a mesh).
    let small = write(&dir, "two.obj.gz", &gzip_bomb(line, 2));
    let soup = read_soup_with_limits(&small, &limits).expect("within the limit");
    assert_eq!(soup.num_faces(), 0);
    // A plain file over the limit is refused by its size, before reading.
    let plain_text = "# padding\n".repeat(1000);
    let plain = write(&dir, "big.obj", plain_text.as_bytes());
    let tiny = ReadLimits {
        max_bytes: 9_999,
        ..ReadLimits::default()
    };
    refused(&plain, &tiny, None, |e| {
        is_limit(e, ReadLimit::Bytes, 9_999, None)
    });
    // Exactly at the limit is accepted, plain and gzip; one byte less is not.
    let cube = cube_off();
    let n = cube.len() as u64;
    let gz = write(&dir, "cube.off.gz", &gzip(cube.as_bytes()));
    let plain = write(&dir, "cube.off", cube.as_bytes());
    for p in [&plain, &gz] {
        let at = ReadLimits {
            max_bytes: n,
            ..ReadLimits::default()
        };
        read_soup_with_limits(p, &at).expect("exactly at the limit");
        let under = ReadLimits {
            max_bytes: n - 1,
            ..ReadLimits::default()
        };
        let err = read_soup_with_limits(p, &under).expect_err("one byte over");
        assert!(is_limit(&err, ReadLimit::Bytes, n - 1, None), "{err:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A file of one endless line (a comment without a newline, inflated from
/// a gzip bomb) stops at the line limit: the reader holds one line at a time.
#[test]
fn one_endless_line_is_capped() {
    let dir = temp_dir("line");
    let text = format!("# {}", "a".repeat(4 << 20));
    let p = write(&dir, "endless.obj.gz", &gzip(text.as_bytes()));
    let limits = ReadLimits {
        max_line_bytes: 1 << 20,
        ..ReadLimits::default()
    };
    let msg = refused(&p, &limits, Some(1), |e| {
        is_limit(e, ReadLimit::LineBytes, 1 << 20, None)
    });
    for part in [
        "a line is longer than the limit of 1048576 bytes",
        "QUADMESH_MAX_MESH_BYTES",
    ] {
        assert!(msg.contains(part), "{msg}");
    }
    // A line exactly at the limit (its ending included) is read.
    let cube = cube_off();
    let longest = cube.lines().map(|l| l.len() + 1).max().unwrap_or(0) as u64;
    let p = write(&dir, "cube.off", cube.as_bytes());
    for (max, ok) in [(longest, true), (longest - 1, false)] {
        let limits = ReadLimits {
            max_line_bytes: max,
            ..ReadLimits::default()
        };
        let res = read_soup_with_limits(&p, &limits);
        assert_eq!(res.is_ok(), ok, "line limit {max}: {res:?}");
    }
    // `QUADMESH_MAX_MESH_BYTES` (`with_max_bytes`) sets both the text and the line limit.
    let both = ReadLimits::default().with_max_bytes(1000);
    assert_eq!((both.max_bytes, both.max_line_bytes), (1000, 1000));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Only regular files are read (after following links): a link to a device
/// named like a mesh, or a FIFO, is refused before it is opened (opening a
/// FIFO blocks until a writer comes; `/dev/zero` never ends).
#[cfg(unix)]
#[test]
fn only_regular_files_are_read() {
    let dir = temp_dir("special");
    let limits = ReadLimits::default();
    for (name, target) in [("null.obj", "/dev/null"), ("zero.off.gz", "/dev/zero")] {
        let link = dir.join(name);
        std::os::unix::fs::symlink(target, &link).expect("symlink");
        let msg = refused(&link, &limits, None, |e| {
            matches!(e, MeshError::NotAFile { .. })
        });
        assert!(msg.contains("not a regular file"), "{msg}");
    }
    let fifo = dir.join("pipe.obj");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if made {
        refused(&fifo, &limits, None, |e| {
            matches!(e, MeshError::NotAFile { .. })
        });
    } else {
        println!("only_regular_files_are_read: no mkfifo here; the FIFO case is left out");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Streaming keeps the old priority of errors: a NUL byte after a parse
/// error, or after an OFF file's last face, still makes the file "not text".
#[test]
fn not_text_beats_a_parse_error_later_in_the_stream() {
    let dir = temp_dir("priority");
    let limits = ReadLimits::default();
    let p = write(&dir, "bad_then_nul.obj", b"v 0 x 0\n# fine\n\0\n");
    refused(&p, &limits, None, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::NulByte { offset: 15 },
                ..
            }
        )
    });
    let mut off = cube_off().into_bytes();
    let at = off.len();
    off.extend_from_slice(b"trailing\xff\n");
    let p = write(&dir, "trailing.off", &off);
    refused(&p, &limits, None, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::InvalidUtf8 { offset },
                ..
            } if *offset == at + 8
        )
    });
    let p = write(&dir, "trailing.off.gz", &gzip(&off));
    refused(&p, &limits, None, |e| {
        matches!(
            e,
            MeshError::NotText {
                reason: NotTextReason::InvalidUtf8 { offset },
                ..
            } if *offset == at + 8
        )
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn limit_counts_parse() {
    for (text, want) in [
        ("0", Some(0)),
        ("2000000", Some(2_000_000)),
        ("1k", Some(1024)),
        ("512M", Some(512 << 20)),
        ("2GiB", Some(2 << 30)),
        (" 3 G ", None),
        ("3G ", Some(3 << 30)),
        ("1T", Some(1 << 40)),
        ("", None),
        ("M", None),
        ("-1", None),
        ("1.5G", None),
        ("99999999999999999999", None),
        ("99999999999G", None),
        ("12 bytes", None),
    ] {
        assert_eq!(ReadLimits::parse_count(text), want, "{text:?}");
    }
}

/// `QUADMESH_MAX_MESH_BYTES` and `QUADMESH_MAX_MESH_ELEMENTS` reach every
/// reader without explicit limits: run in a child process of this test
/// binary (the environment is process-wide).
#[test]
fn environment_raises_and_lowers_the_limits() {
    let exe = std::env::current_exe().expect("test binary");
    let run = |vars: &[(&str, &str)]| {
        let mut cmd = std::process::Command::new(&exe);
        cmd.args(["--exact", "env_child", "--ignored", "--test-threads=1"]);
        cmd.env_remove("QUADMESH_MAX_MESH_BYTES");
        cmd.env_remove("QUADMESH_MAX_MESH_ELEMENTS");
        for (k, v) in vars {
            cmd.env(k, v);
        }
        let out = cmd.output().expect("run child");
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{vars:?}: {text}");
        assert!(text.contains("1 passed"), "{vars:?}: {text}");
    };
    run(&[
        ("QUADMESH_MAX_MESH_BYTES", "100"),
        ("CHILD_EXPECT", "bytes"),
    ]);
    run(&[
        ("QUADMESH_MAX_MESH_ELEMENTS", "3"),
        ("CHILD_EXPECT", "elements"),
    ]);
    run(&[("QUADMESH_MAX_MESH_BYTES", "lots"), ("CHILD_EXPECT", "bad")]);
    run(&[("QUADMESH_MAX_MESH_BYTES", "1M"), ("CHILD_EXPECT", "ok")]);
}

/// The child of [`environment_raises_and_lowers_the_limits`].
#[test]
#[ignore = "run by environment_raises_and_lowers_the_limits with its environment"]
fn env_child() {
    let expect = std::env::var("CHILD_EXPECT").expect("run by the parent test");
    let dir = temp_dir(&format!("env-{expect}"));
    let p = write(&dir, "cube.off", cube_off().as_bytes());
    let res = read_mesh(&p);
    match expect.as_str() {
        "bytes" => assert!(
            matches!(&res, Err(e) if is_limit(e, ReadLimit::Bytes, 100, None)),
            "{res:?}"
        ),
        "elements" => assert!(
            matches!(&res, Err(e) if is_limit(e, ReadLimit::Vertices, 3, Some(8))),
            "{res:?}"
        ),
        "bad" => assert!(
            matches!(&res, Err(MeshError::BadLimitSetting { var: "QUADMESH_MAX_MESH_BYTES", value }) if value == "lots"),
            "{res:?}"
        ),
        _ => {
            let m: Mesh = res.expect("within 1M");
            assert_eq!(m.num_faces(), 6);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
