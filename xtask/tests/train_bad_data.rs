//! `cargo xtask train` on a data folder holding one bad mesh file: without
//! `--skip-bad` one line names the file and the problem and the status is
//! non-zero; with it (or `data.skip_bad = true` in the config) the run goes
//! on without the file, says so in one line and counts it in the summary.
//! An output folder under a regular file is refused before any work.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadmesh-xtask-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A torus of `n x m` quads as OBJ text.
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
    let id = |a: usize, b: usize| (a % n) * m + (b % m) + 1;
    for i in 0..n {
        for j in 0..m {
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

/// Two classes of tori, 2 train and 1 test meshes each, and a tiny config
/// (1 epoch, 2 levels of 8 channels); `skip_bad` goes into `[data]`.
fn setup(dir: &Path, skip_bad: bool) -> (PathBuf, PathBuf) {
    let data = dir.join("data");
    for (class, small) in [("fat", 0.8), ("thin", 0.2)] {
        for (split, n) in [("train", 2), ("test", 1)] {
            let d = data.join(class).join(split);
            std::fs::create_dir_all(&d).expect("mkdir");
            for k in 0..n {
                let big = 2.0 + 0.1 * k as f64 + if split == "test" { 0.05 } else { 0.0 };
                std::fs::write(d.join(format!("m{k}.obj")), torus_obj(8 + k, 5, big, small))
                    .expect("write");
            }
        }
    }
    let config = dir.join("tiny.toml");
    std::fs::write(
        &config,
        format!(
            "seed = 1\nepochs = 1\n\n[data]\ncache_dir = {:?}\nskip_bad = {skip_bad}\n\n\
             [augment]\nnum_aug = 1\n\n[model]\nchannels = [8, 8]\npool_targets = [40, 30]\n\
             fc_hidden = 8\nnorm_groups = 4\n\n[optim]\nbatch_size = 4\n\n\
             [run]\nprogress = false\nverbose = false\nexport_pooled = 0\n",
            dir.join("cache").display().to_string()
        ),
    )
    .expect("write config");
    (data, config)
}

fn xtask_train(config: &Path, data: &Path, out: &Path, extra: &[&str]) -> (Output, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("train")
        .arg("--config")
        .arg(config)
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("run xtask");
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !stdout.contains("panicked")
            && !stderr.contains("panicked")
            && o.status.code() != Some(101),
        "xtask train panicked:\n{stdout}\n{stderr}"
    );
    (o, stdout, stderr)
}

#[test]
fn a_bad_mesh_stops_the_run_unless_skipping_is_asked_for() {
    let dir = temp_dir("bad-data");
    let (data, config) = setup(&dir, false);
    let bad = data.join("thin/train/broken.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");

    let (o, stdout, stderr) = xtask_train(&config, &data, &dir.join("run1"), &[]);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected:\n{stderr}");
    assert!(
        lines[0].starts_with("error: ")
            && lines[0].contains(&format!("{}:", bad.display()))
            && lines[0].contains("expected a quad"),
        "{}",
        lines[0]
    );

    let check_skipped = |o: &Output, stdout: &str, stderr: &str| {
        assert!(o.status.success(), "{stdout}\n{stderr}");
        let skip: Vec<&str> = stderr
            .lines()
            .filter(|l| l.starts_with(&format!("skipped bad mesh {}: ", bad.display())))
            .collect();
        assert_eq!(skip.len(), 1, "{stderr}");
        assert!(skip[0].contains("expected a quad"), "{}", skip[0]);
        assert!(stderr.contains("skipped 1 bad mesh file"), "{stderr}");
        assert!(stdout.contains(", 1 bad mesh file skipped"), "{stdout}");
    };
    let (o, stdout, stderr) = xtask_train(&config, &data, &dir.join("run2"), &["--skip-bad"]);
    check_skipped(&o, &stdout, &stderr);
    let saved = std::fs::read_to_string(dir.join("run2/config.toml")).expect("config.toml");
    assert!(saved.contains("skip_bad = true"), "{saved}");

    let (_, config) = setup(&dir, true);
    let (o, stdout, stderr) = xtask_train(&config, &data, &dir.join("run3"), &[]);
    check_skipped(&o, &stdout, &stderr);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_out_is_refused_before_work() {
    let dir = temp_dir("bad-out");
    let (data, config) = setup(&dir, false);
    let plain = dir.join("plain.txt");
    std::fs::write(&plain, "a file").expect("write");
    let out = plain.join("run");
    let (o, stdout, stderr) = xtask_train(&config, &data, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&format!("{}: cannot write", out.display())),
        "{stderr}"
    );
    assert!(!dir.join("cache").exists(), "preprocessing ran first");
    let _ = std::fs::remove_dir_all(&dir);
}
