//! Running what is measured: the criterion benches through cargo, the scaling example once
//! per size, and epochs of the paper network through the `quadmesh` binary.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use super::error::BenchError;
use super::flops::NETWORK_CONFIG;
use super::report::median;
use super::{PSB_LARGE, PSB_QUAD, target_dir};

/// Packages built with the benches (no benches of its own): the `quadmesh`
/// binary of the epoch timing is built in the same dependency resolution,
/// so it reuses the benches' Burn build instead of compiling Burn again.
pub const WITH_BENCHES: &str = "quadmesh-cli";

/// Crates whose criterion benches are run, in order.
pub const BENCH_CRATES: [&str; 4] = [
    "quadmesh-ops",
    "quadmesh-features",
    "quadmesh-nn",
    "quadmesh-train",
];

/// `cargo <args> -p <each bench crate> -p quadmesh-cli`, in `root` (the caller appends
/// the rest).
fn cargo_with_benches(root: &Path, cargo: &str, args: &[&str]) -> Command {
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root).args(args);
    for c in BENCH_CRATES {
        cmd.args(["-p", c]);
    }
    cmd.args(["-p", WITH_BENCHES]);
    cmd
}

fn status_ok(cmd: &mut Command, what: &str) -> Result<(), BenchError> {
    match cmd.status() {
        Ok(status) if status.success() => Ok(()),
        Ok(status) => Err(BenchError::Failed {
            what: what.to_string(),
            status,
            stderr: None,
        }),
        Err(source) => Err(BenchError::Spawn {
            what: format!("`{what}`"),
            source,
        }),
    }
}

/// Builds the criterion benches (timed apart: from a fresh clone it is most of the run),
/// then runs them with `criterion_args`; `command_line` is how the run is printed. Returns
/// the seconds of the build.
///
/// # Errors
/// A cargo command that cannot start or fails.
pub fn criterion(
    root: &Path,
    cargo: &str,
    criterion_args: &[String],
    command_line: &str,
) -> Result<f64, BenchError> {
    // `--bench '*'`: the criterion targets only (`--benches` also runs
    // the libraries' libtest harnesses, which reject criterion's options)
    let t = Instant::now();
    eprintln!("xtask bench: build the benches (--no-run)");
    let bench = ["bench", "--bench", "*"];
    let mut build = cargo_with_benches(root, cargo, &bench);
    status_ok(build.arg("--no-run"), "cargo bench --no-run")?;
    let build_s = t.elapsed().as_secs_f64();
    eprintln!("xtask bench: {command_line}");
    let mut cmd = cargo_with_benches(root, cargo, &bench);
    cmd.arg("--").args(criterion_args);
    status_ok(&mut cmd, command_line)?;
    Ok(build_s)
}

/// Build the scaling example once, then run it once per size (and on the
/// converted psb-tri mesh when the shared data exists); one JSON line each.
///
/// # Errors
/// A build or run that cannot start or fails, a run that prints no JSON.
pub fn scaling_sizes(root: &Path, cargo: &str, sizes: &[usize]) -> Result<Vec<String>, BenchError> {
    let build = "cargo build --release -p quadmesh-ops --example scaling";
    eprintln!("xtask bench: {build}");
    status_ok(
        Command::new(cargo).current_dir(root).args([
            "build",
            "--release",
            "-p",
            "quadmesh-ops",
            "--example",
            "scaling",
        ]),
        build,
    )?;
    let exe = target_dir(root)
        .join("release")
        .join("examples")
        .join("scaling");
    let mut runs: Vec<Vec<String>> = sizes
        .iter()
        .map(|e| vec!["--edges".to_string(), e.to_string()])
        .collect();
    if root.join(PSB_LARGE).exists() {
        runs.push(vec![
            "--psb".into(),
            PSB_LARGE.into(),
            "--method".into(),
            "pair".into(),
        ]);
    }
    let mut lines = Vec::new();
    for r in runs {
        let what = format!("scaling {}", r.join(" "));
        eprintln!("xtask bench: {what}");
        let out = Command::new(&exe)
            .current_dir(root)
            .args(&r)
            .output()
            .map_err(|source| BenchError::Spawn {
                what: exe.display().to_string(),
                source,
            })?;
        if !out.status.success() {
            return Err(BenchError::Failed {
                what,
                status: out.status,
                stderr: Some(String::from_utf8_lossy(&out.stderr).to_string()),
            });
        }
        let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if serde_json::from_str::<serde_json::Value>(&line).is_err() {
            return Err(BenchError::NoJson { what, line });
        }
        lines.push(line);
    }
    Ok(lines)
}

/// CPU seconds (user + system) of this process's waited-for children
/// (`/proc/self/stat` fields `cutime`, `cstime`; `None` off Linux).
fn children_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // after the command: state is field 3, cutime 16 and cstime 17 (1-based)
    let ticks = f.get(13)?.parse::<f64>().ok()? + f.get(14)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Build the release `quadmesh` binary and train the paper network
/// (`configs/paper.toml`) on psb-quad for `epochs` epochs in a fresh run
/// folder; the epoch and evaluation seconds come from its `metrics.csv`,
/// preprocessing from its log (the preprocessing cache under `target/` is
/// used when warm).
///
/// # Errors
/// A build or training that cannot start or fails, a `metrics.csv` that cannot be read or
/// lacks the time columns.
pub fn epoch_timing(
    root: &Path,
    cargo: &str,
    target_dir: &Path,
    epochs: usize,
) -> Result<serde_json::Value, BenchError> {
    let build = "cargo build --profile bench --bench '*' --bin quadmesh (the benches' packages)";
    eprintln!("xtask bench: {build}");
    status_ok(
        &mut cargo_with_benches(
            root,
            cargo,
            &[
                "build",
                "--profile",
                "bench",
                "--bench",
                "*",
                "--bin",
                "quadmesh",
            ],
        ),
        build,
    )?;
    let exe = target_dir.join("release").join("quadmesh");
    let out = target_dir.join("bench-epoch");
    let _ = std::fs::remove_dir_all(&out);
    let out_s = out.display().to_string();
    let epochs_s = epochs.to_string();
    let args = [
        "train",
        "--config",
        NETWORK_CONFIG,
        "--data",
        PSB_QUAD,
        "--epochs",
        &epochs_s,
        "--out",
        &out_s,
    ];
    let command = format!("quadmesh {}", args.join(" ")).replace(&out_s, "target/bench-epoch");
    eprintln!("xtask bench: {command}");
    let cpu0 = children_cpu_seconds();
    let t = Instant::now();
    let run = Command::new(&exe)
        .current_dir(root)
        .args(args)
        .output()
        .map_err(|source| BenchError::Spawn {
            what: exe.display().to_string(),
            source,
        })?;
    let wall = t.elapsed().as_secs_f64();
    let cpu = children_cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    let log = String::from_utf8_lossy(&run.stderr).to_string();
    if !run.status.success() {
        return Err(BenchError::Failed {
            what: command,
            status: run.status,
            stderr: Some(log),
        });
    }
    let data = DataLine::parse(&log);
    let (train, eval) = read_metrics(&out)?;
    Ok(serde_json::json!({
        "command": command,
        "data": PSB_QUAD,
        "epochs": epochs,
        "train_meshes": data.train_meshes,
        "data_line": data.line,
        "train_seconds": train,
        "eval_seconds": median(&eval),
        "prep_seconds": data.prep_seconds,
        "wall_seconds": wall,
        "cpu_seconds": cpu,
    }))
}

/// The training log's `data: ` line:
/// `data: 19 classes, 304 train meshes x 30 variants, ...; prep 25.5 s`.
#[derive(Debug, PartialEq)]
struct DataLine<'a> {
    /// The line (empty when the log has none).
    line: &'a str,
    /// Training meshes.
    train_meshes: Option<usize>,
    /// Seconds of preprocessing.
    prep_seconds: Option<f64>,
}

impl<'a> DataLine<'a> {
    fn parse(log: &'a str) -> Self {
        let line = log.lines().find(|l| l.starts_with("data: ")).unwrap_or("");
        let prep_seconds = line
            .rsplit("prep ")
            .next()
            .and_then(|x| x.trim_end_matches(" s").trim().parse::<f64>().ok());
        let train_meshes = line
            .split(", ")
            .find(|p| p.contains("train meshes"))
            .and_then(|p| p.split_whitespace().next())
            .and_then(|n| n.parse::<usize>().ok());
        Self {
            line,
            train_meshes,
            prep_seconds,
        }
    }
}

/// The `train_seconds` and `eval_seconds` columns of the run folder's `metrics.csv`
/// (cells that are not numbers are left out).
fn read_metrics(run: &Path) -> Result<(Vec<f64>, Vec<f64>), BenchError> {
    let path = run.join("metrics.csv");
    let csv = std::fs::read_to_string(&path).map_err(|source| BenchError::Read { path, source })?;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(ct), Some(ce)) = (col("train_seconds"), col("eval_seconds")) else {
        return Err(BenchError::MetricsColumns {
            run: run.to_path_buf(),
        });
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let get = |r: &Vec<&str>, c: usize| r.get(c).and_then(|x| x.parse::<f64>().ok());
    let train = rows.iter().filter_map(|r| get(r, ct)).collect();
    let eval = rows.iter().filter_map(|r| get(r, ce)).collect();
    Ok((train, eval))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::testing::TempDir;

    #[test]
    fn data_line_gives_meshes_and_prep_seconds() {
        let log = "loading\ndata: 19 classes, 304 train meshes x 30 variants, 76 test; prep 25.5 s\nepoch 1\n";
        let d = DataLine::parse(log);
        assert_eq!(d.train_meshes, Some(304));
        assert_eq!(d.prep_seconds, Some(25.5));
        assert!(d.line.starts_with("data: 19 classes"));
        let none = DataLine::parse("no such line\n");
        assert_eq!(
            (none.line, none.train_meshes, none.prep_seconds),
            ("", None, None)
        );
    }

    #[test]
    fn metrics_columns_are_found_by_name() {
        let tmp = TempDir::new("metrics");
        let write =
            |text: &str| std::fs::write(tmp.path().join("metrics.csv"), text).expect("write");
        write("epoch,train_loss,eval_seconds,train_seconds\n1,2.5,3.0,40.5\n2,2.1,,41.5\n");
        let (train, eval) = read_metrics(tmp.path()).expect("columns present");
        assert_eq!((train, eval), (vec![40.5, 41.5], vec![3.0]));
        write("epoch,train_loss\n1,2.5\n");
        let err = read_metrics(tmp.path()).expect_err("no time columns");
        assert!(
            err.to_string()
                .ends_with("no train_seconds/eval_seconds column"),
            "{err}"
        );
        let absent = read_metrics(&tmp.path().join("absent"));
        assert!(matches!(absent, Err(BenchError::Read { .. })));
    }
}
