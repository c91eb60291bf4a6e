//! `cargo xtask bench`: run the criterion benches and the one-process-per-size
//! scaling runs, collect medians and spreads into `docs/benchmarks.json` and
//! the generated tables of `docs/BENCHMARKS.md` (criterion results, targets
//! with the roofline, scaling with fitted exponents).
//!
//! Arguments (before an optional `--` and criterion arguments, which replace
//! the default `--warm-up-time 1 --measurement-time 3`):
//! - `--collect-only`: run nothing, re-read `target/criterion` and
//!   `target/scaling.jsonl`;
//! - `--no-scaling` / `--no-criterion` / `--no-epoch`: skip a part;
//! - `--sizes 2000,20000,...`: edge counts of the scaling runs;
//! - `--epochs N`: epochs of the psb-quad timing (default 1; it runs only
//!   when `../shared/datasets/psb-quad` exists).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Packages built with the benches (no benches of its own): the `quadmesh`
/// binary of the epoch timing is built in the same dependency resolution,
/// so it reuses the benches' Burn build instead of compiling Burn again.
const WITH_BENCHES: &str = "quadmesh-cli";

/// The nn bench's matrix-product ceiling (the step bench measures the same product as
/// `train_step_ceiling/...`, which is preferred).
const NN_CEILING: &str = "mesh_conv_8x2000_64to128/matmul_ceiling";

/// Crates whose criterion benches are run, in order.
const BENCH_CRATES: [&str; 4] = [
    "quadmesh-ops",
    "quadmesh-features",
    "quadmesh-nn",
    "quadmesh-train",
];

/// One criterion result.
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// `group/function` id.
    pub id: String,
    /// Median time per iteration, nanoseconds.
    pub median_ns: f64,
    /// Median absolute deviation, nanoseconds.
    pub mad_ns: f64,
    /// Lower and upper bound of the 95% confidence interval of the median.
    pub ci_ns: (f64, f64),
    /// Throughput elements per iteration, if the bench declared them.
    pub elements: Option<f64>,
}

/// Edge counts of the scaling runs (jittered cube-spheres).
const DEFAULT_SIZES: [usize; 4] = [2_000, 20_000, 100_000, 200_000];
/// The real mesh converted for the scaling table when `../shared` exists
/// (the largest psb-tri mesh, 55,644 triangles).
const PSB_LARGE: &str = "../shared/datasets/psb-tri/Bust/305.off.gz";
/// The data set of the end-to-end epoch timing, when `../shared` exists.
const PSB_QUAD: &str = "../shared/datasets/psb-quad";
/// Epochs of the end-to-end timing unless `--epochs N` says otherwise.
const DEFAULT_EPOCHS: usize = 1;
/// Criterion arguments unless the caller gives their own after `--`.
const DEFAULT_CRITERION: [&str; 4] = ["--warm-up-time", "1", "--measurement-time", "3"];

pub fn run(args: &[String]) -> ExitCode {
    let root = workspace_root();
    let (own, passed): (&[String], &[String]) = match args.iter().position(|a| a == "--") {
        Some(i) => (&args[..i], &args[i + 1..]),
        None => (args, &[]),
    };
    let flag = |f: &str| own.iter().any(|a| a == f);
    let skip_run = flag("--collect-only");
    let run_criterion = !skip_run && !flag("--no-criterion");
    let run_scaling = !skip_run && !flag("--no-scaling");
    let run_epoch = !skip_run && !flag("--no-epoch");
    let epochs: usize = own
        .iter()
        .position(|a| a == "--epochs")
        .and_then(|i| own.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_EPOCHS)
        .max(1);
    let sizes: Vec<usize> = own
        .iter()
        .position(|a| a == "--sizes")
        .and_then(|i| own.get(i + 1))
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| DEFAULT_SIZES.to_vec());
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let started = std::time::Instant::now();

    let mut command_line = String::from("cargo bench --bench '*'");
    for c in BENCH_CRATES {
        write!(command_line, " -p {c}").ok();
    }
    write!(command_line, " -p {WITH_BENCHES}").ok();
    let crit_args: Vec<String> = if passed.is_empty() {
        DEFAULT_CRITERION.iter().map(|s| s.to_string()).collect()
    } else {
        passed.to_vec()
    };
    command_line.push_str(" --");
    for a in &crit_args {
        write!(command_line, " {a}").ok();
    }
    let mut build_s = 0.0;
    if run_criterion {
        // build first (timed apart: from a fresh clone it is most of the run)
        let bench_cmd = |extra: &[&str]| {
            // `--bench '*'`: the criterion targets only (`--benches` also runs
            // the libraries' libtest harnesses, which reject criterion's options)
            let mut cmd = Command::new(&cargo);
            cmd.current_dir(&root).args(["bench", "--bench", "*"]);
            for c in BENCH_CRATES {
                cmd.args(["-p", c]);
            }
            cmd.args(["-p", WITH_BENCHES]);
            cmd.args(extra);
            cmd
        };
        let t = std::time::Instant::now();
        eprintln!("xtask bench: build the benches (--no-run)");
        if let Err(e) = status_ok(&mut bench_cmd(&["--no-run"]), "cargo bench --no-run") {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
        build_s = t.elapsed().as_secs_f64();
        eprintln!("xtask bench: {command_line}");
        let mut cmd = bench_cmd(&["--"]);
        cmd.args(&crit_args);
        if let Err(e) = status_ok(&mut cmd, &command_line) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    let criterion_s = started.elapsed().as_secs_f64();

    let target_dir = target_dir(&root);
    let scaling_path = target_dir.join("scaling.jsonl");
    let scaling_cmd = format!(
        "cargo run --release -p quadmesh-ops --example scaling -- --edges E (E = {})",
        sizes
            .iter()
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if run_scaling {
        match run_scaling_sizes(&root, &cargo, &sizes) {
            Ok(lines) => {
                if let Err(e) = write_atomic(&scaling_path, lines.join("\n").as_bytes()) {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let epoch_path = target_dir.join("epoch.json");
    if run_epoch && root.join(PSB_QUAD).is_dir() {
        match run_epoch_timing(&root, &cargo, &target_dir, epochs) {
            Ok(v) => {
                let text = serde_json::to_string_pretty(&v).unwrap_or_default();
                if let Err(e) = write_atomic(&epoch_path, text.as_bytes()) {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let epoch: Option<serde_json::Value> = std::fs::read_to_string(&epoch_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let scaling: Vec<serde_json::Value> = std::fs::read_to_string(&scaling_path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();

    let results = match collect(&target_dir.join("criterion")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: reading criterion results: {e}");
            return ExitCode::FAILURE;
        }
    };
    if results.is_empty() && scaling.is_empty() {
        eprintln!("error: no criterion results under target/criterion and no scaling runs");
        return ExitCode::FAILURE;
    }
    let total_s = started.elapsed().as_secs_f64();
    let report = Report::new(&results, &scaling, epoch);
    let docs = root.join("docs");
    let json = to_json_full(
        &results,
        &command_line,
        &scaling_cmd,
        &report,
        (build_s, criterion_s, total_s),
    );
    if let Err(e) = write_atomic(&docs.join("benchmarks.json"), json.as_bytes()) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let mut tables = String::new();
    writeln!(
        tables,
        "Run: {} (criterion part {:.0} s of which building the benches {:.0} s, whole run {:.0} s{}).\n",
        if skip_run {
            "collected only"
        } else {
            "measured"
        },
        criterion_s,
        build_s,
        total_s,
        if skip_run {
            ", timings of an earlier run"
        } else {
            ""
        }
    )
    .ok();
    tables.push_str("### Targets\n\n");
    tables.push_str(&report.targets_table());
    tables.push_str("\n### Roofline\n\n");
    tables.push_str(&report.roofline_table());
    tables.push_str("\n### Scaling (one process per size, single thread)\n\n");
    write!(tables, "Command: `{scaling_cmd}`").ok();
    if Path::new(&root).join(PSB_LARGE).exists() {
        write!(tables, " and `--psb {PSB_LARGE} --method pair`").ok();
    }
    tables.push_str(".\n\n");
    tables.push_str(&report.scaling_table());
    tables.push_str("\n### Pooling: sequential against batched independent sets\n\n");
    tables.push_str(&report.pooling_table());
    tables.push_str("\n### Criterion results\n\n");
    tables.push_str(&to_markdown_table(&results));
    let md_path = docs.join("BENCHMARKS.md");
    let md = std::fs::read_to_string(&md_path).unwrap_or_default();
    let updated = replace_generated(&md, &tables, &command_line);
    if let Err(e) = write_atomic(&md_path, updated.as_bytes()) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    println!("{tables}");
    println!(
        "wrote docs/benchmarks.json and docs/BENCHMARKS.md ({} criterion results, {} scaling runs, {:.0} s)",
        results.len(),
        scaling.len(),
        total_s
    );
    ExitCode::SUCCESS
}

fn status_ok(cmd: &mut Command, what: &str) -> Result<(), String> {
    match cmd.status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(format!("`{what}` failed ({s})")),
        Err(e) => Err(format!("cannot run `{what}`: {e}")),
    }
}

/// Build the scaling example once, then run it once per size (and on the
/// converted psb-tri mesh when the shared data exists); one JSON line each.
fn run_scaling_sizes(root: &Path, cargo: &str, sizes: &[usize]) -> Result<Vec<String>, String> {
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
            .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
        if !out.status.success() {
            return Err(format!(
                "`{what}` failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ));
        }
        let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if serde_json::from_str::<serde_json::Value>(&line).is_err() {
            return Err(format!("`{what}` printed no JSON: {line}"));
        }
        lines.push(line);
    }
    Ok(lines)
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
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
fn run_epoch_timing(
    root: &Path,
    cargo: &str,
    target_dir: &Path,
    epochs: usize,
) -> Result<serde_json::Value, String> {
    let build = "cargo build --profile bench --bench '*' --bin quadmesh (the benches' packages)";
    eprintln!("xtask bench: {build}");
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root).args([
        "build",
        "--profile",
        "bench",
        "--bench",
        "*",
        "--bin",
        "quadmesh",
    ]);
    for c in BENCH_CRATES {
        cmd.args(["-p", c]);
    }
    cmd.args(["-p", WITH_BENCHES]);
    status_ok(&mut cmd, build)?;
    let exe = target_dir.join("release").join("quadmesh");
    let out = target_dir.join("bench-epoch");
    let _ = std::fs::remove_dir_all(&out);
    let out_s = out.display().to_string();
    let epochs_s = epochs.to_string();
    let args = [
        "train",
        "--config",
        "configs/paper.toml",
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
    let t = std::time::Instant::now();
    let run = Command::new(&exe)
        .current_dir(root)
        .args(args)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    let wall = t.elapsed().as_secs_f64();
    let cpu = children_cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    let log = String::from_utf8_lossy(&run.stderr).to_string();
    if !run.status.success() {
        return Err(format!("`{command}` failed ({}): {log}", run.status));
    }
    // "data: 19 classes, 304 train meshes x 30 variants, ...; prep 25.5 s"
    let data_line = log.lines().find(|l| l.starts_with("data: ")).unwrap_or("");
    let prep = data_line
        .rsplit("prep ")
        .next()
        .and_then(|x| x.trim_end_matches(" s").trim().parse::<f64>().ok());
    let train_meshes = data_line
        .split(", ")
        .find(|p| p.contains("train meshes"))
        .and_then(|p| p.split_whitespace().next())
        .and_then(|n| n.parse::<usize>().ok());
    let csv = std::fs::read_to_string(out.join("metrics.csv"))
        .map_err(|e| format!("{}: {e}", out.join("metrics.csv").display()))?;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(ct), Some(ce)) = (col("train_seconds"), col("eval_seconds")) else {
        return Err(format!(
            "{}: no train_seconds/eval_seconds column",
            out.display()
        ));
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let get = |r: &Vec<&str>, c: usize| r.get(c).and_then(|x| x.parse::<f64>().ok());
    let train: Vec<f64> = rows.iter().filter_map(|r| get(r, ct)).collect();
    let eval: Vec<f64> = rows.iter().filter_map(|r| get(r, ce)).collect();
    Ok(serde_json::json!({
        "command": command,
        "data": PSB_QUAD,
        "epochs": epochs,
        "train_meshes": train_meshes,
        "data_line": data_line,
        "train_seconds": train,
        "eval_seconds": median(&eval),
        "prep_seconds": prep,
        "wall_seconds": wall,
        "cpu_seconds": cpu,
    }))
}

fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from) {
        Some(p) if p.is_absolute() => p,
        Some(p) => root.join(p),
        None => root.join("target"),
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Walk `target/criterion/**/new/estimates.json`.
pub fn collect(dir: &Path) -> std::io::Result<Vec<BenchResult>> {
    let mut out = Vec::new();
    if !dir.exists() {
        return Ok(out);
    }
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d)? {
            let p = entry?.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "report" || n == "base") {
                    continue;
                }
                if p.file_name().is_some_and(|n| n == "new") {
                    if let Some(r) = read_result(&p) {
                        out.push(r);
                    }
                } else {
                    stack.push(p);
                }
            }
        }
    }
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

fn read_result(new_dir: &Path) -> Option<BenchResult> {
    let est: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(new_dir.join("estimates.json")).ok()?)
            .ok()?;
    let bench: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(new_dir.join("benchmark.json")).ok()?)
            .ok()?;
    let median = &est["median"];
    let elements = bench["throughput"]["Elements"]
        .as_f64()
        .or_else(|| bench["throughput"]["Bytes"].as_f64());
    Some(BenchResult {
        id: bench["full_id"].as_str()?.to_string(),
        median_ns: median["point_estimate"].as_f64()?,
        mad_ns: est["median_abs_dev"]["point_estimate"]
            .as_f64()
            .unwrap_or(0.0),
        ci_ns: (
            median["confidence_interval"]["lower_bound"]
                .as_f64()
                .unwrap_or(0.0),
            median["confidence_interval"]["upper_bound"]
                .as_f64()
                .unwrap_or(0.0),
        ),
        elements,
    })
}

fn human(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.2} s", ns / 1e9)
    } else if ns >= 1e6 {
        format!("{:.2} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.1} µs", ns / 1e3)
    } else {
        format!("{ns:.0} ns")
    }
}

pub fn to_markdown_table(results: &[BenchResult]) -> String {
    let mut s = String::from(
        "| benchmark | median | MAD | 95% CI of median | rate |\n|---|---|---|---|---|\n",
    );
    for r in results {
        let rate = r
            .elements
            .map(|e| format!("{:.1} G/s", e / r.median_ns))
            .unwrap_or_default();
        writeln!(
            s,
            "| `{}` | {} | {} | {} - {} | {} |",
            r.id,
            human(r.median_ns),
            human(r.mad_ns),
            human(r.ci_ns.0),
            human(r.ci_ns.1),
            rate
        )
        .ok();
    }
    s
}

fn to_json_full(
    results: &[BenchResult],
    command: &str,
    scaling_command: &str,
    report: &Report,
    (build_s, criterion_s, total_s): (f64, f64, f64),
) -> String {
    let items: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id,
                "median_ns": r.median_ns,
                "mad_ns": r.mad_ns,
                "ci_ns": [r.ci_ns.0, r.ci_ns.1],
                "elements": r.elements,
            })
        })
        .collect();
    let v = serde_json::json!({
        "command": "cargo xtask bench",
        "criterion_command": command,
        "scaling_command": scaling_command,
        "cores": cores(),
        "seconds": {"criterion_build": build_s, "criterion": criterion_s, "total": total_s},
        "results": items,
        "targets": report.targets_json(),
        "roofline": report.roofline_json(),
        "epoch": report.epoch,
        "scaling": {"runs": report.scaling, "fits": report.fits_json()},
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// The original's measured figures (docs/REFERENCE.md, this kind of machine).
const ORIGINAL_POOL_S: f64 = 9.3;
const ORIGINAL_STEP_S: f64 = 11.3;

/// The paper's classifier as `quadmesh_nn::MeshClassifierConfig`'s defaults:
/// input channels, per-level output channels, per-level pool targets, FC
/// width; input meshes of 2,000 edges.
const NET_INPUT: usize = 7;
const NET_CHANNELS: [usize; 4] = [64, 128, 256, 256];
const NET_TARGETS: [usize; 4] = [1100, 900, 600, 400];
const NET_FC: usize = 100;
const NET_EDGES: usize = 2000;

/// Forward FLOPs per mesh of the network's matrix products: per level a
/// residual block of two MeshConvs (`2 E 7 C_in C_out` each, one matrix
/// product over the 7-wide stencil stack), at the level's input edge count;
/// the FC head. Norms, gathers, pooling averages are left out (they are
/// memory-bound and small). A training step costs 3x forward (forward,
/// grad-input and grad-weight products).
pub fn network_forward_flops(classes: usize) -> f64 {
    let mut edges = NET_EDGES;
    let mut cin = NET_INPUT;
    let mut f = 0.0;
    for (&cout, &target) in NET_CHANNELS.iter().zip(&NET_TARGETS) {
        let e = edges as f64;
        f += 2.0 * e * 7.0 * (cin * cout) as f64 + 2.0 * e * 7.0 * (cout * cout) as f64;
        edges = target;
        cin = cout;
    }
    f + 2.0 * (cin * NET_FC + NET_FC * classes) as f64
}

/// Results arranged for the tables.
pub struct Report<'a> {
    results: &'a [BenchResult],
    scaling: Vec<serde_json::Value>,
    epoch: Option<serde_json::Value>,
}

fn ms(ns: f64) -> f64 {
    ns / 1e6
}

/// Least-squares slope of log(y) on log(x).
pub fn loglog_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The exponent `E log E` has between the smallest and largest size.
fn elog_exponent(e0: f64, e1: f64) -> f64 {
    ((e1 * e1.ln()) / (e0 * e0.ln())).ln() / (e1 / e0).ln()
}

const PHASES: [&str; 3] = ["features", "pool_half", "simplify_2k"];

/// A fitted phase: name, time exponent on thread CPU, on wall, memory exponent.
type Fit = (String, Option<f64>, Option<f64>, Option<f64>);

impl<'a> Report<'a> {
    pub fn new(
        results: &'a [BenchResult],
        scaling: &[serde_json::Value],
        epoch: Option<serde_json::Value>,
    ) -> Self {
        Self {
            results,
            scaling: scaling.to_vec(),
            epoch,
        }
    }

    fn find(&self, id: &str) -> Option<&BenchResult> {
        self.results.iter().find(|r| r.id == id)
    }

    fn find_prefix(&self, prefix: &str) -> Option<&BenchResult> {
        self.results.iter().find(|r| r.id.starts_with(prefix))
    }

    /// Matrix-product ceiling, GFLOP/s: the one the step bench measures in its own process
    /// seconds before the step, else the nn bench's (same product, same run).
    fn ceiling(&self) -> Option<(f64, &BenchResult)> {
        let r = self
            .find_prefix("train_step_ceiling/")
            .or_else(|| self.find(NN_CEILING))?;
        Some((r.elements? / r.median_ns, r))
    }

    /// Criterion's training-step bench (quadmesh-train `benches/train_step.rs`,
    /// ids `train_step/...`, per batch of 8), when it exists.
    fn step(&self) -> Option<&BenchResult> {
        self.find_prefix("train_step/")
    }

    fn generated(&self) -> Vec<&serde_json::Value> {
        self.scaling
            .iter()
            .filter(|r| {
                r["source"]
                    .as_str()
                    .is_some_and(|s| s.starts_with("cube_sphere"))
            })
            .collect()
    }

    /// Smallest and largest edge count of the generated scaling runs (`(inf, 0)` if none).
    fn generated_edge_range(&self) -> (f64, f64) {
        self.generated()
            .iter()
            .filter_map(|r| r["edges"].as_f64())
            .fold((f64::INFINITY, 0.0), |(lo, hi), e| (lo.min(e), hi.max(e)))
    }

    fn generated_at(&self, edges: f64) -> Option<&serde_json::Value> {
        self.generated()
            .into_iter()
            .min_by(|a, b| {
                let d =
                    |r: &serde_json::Value| (r["edges"].as_f64().unwrap_or(0.0) / edges).ln().abs();
                d(a).total_cmp(&d(b))
            })
            .filter(|r| {
                let ratio = r["edges"].as_f64().unwrap_or(0.0) / edges;
                (0.8..1.25).contains(&ratio)
            })
    }

    fn fits(&self) -> Vec<Fit> {
        // (phase, time exponent on thread CPU, on wall, peak-memory exponent)
        let g = self.generated();
        let mut out = Vec::new();
        for ph in PHASES {
            // simplification to 2k edges is only a measurement above 10x the target
            let rows: Vec<&&serde_json::Value> = g
                .iter()
                .filter(|r| ph != "simplify_2k" || r["edges"].as_f64().unwrap_or(0.0) >= 10_000.0)
                .collect();
            let pts = |key: &str| -> Vec<(f64, f64)> {
                rows.iter()
                    .map(|r| {
                        (
                            r["edges"].as_f64().unwrap_or(0.0),
                            r[ph][key].as_f64().unwrap_or(0.0),
                        )
                    })
                    .collect()
            };
            let mem: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| {
                    (
                        r["edges"].as_f64().unwrap_or(0.0),
                        r[ph]["peak_rss_kib"].as_f64().unwrap_or(0.0)
                            - r["rss_start_kib"].as_f64().unwrap_or(0.0),
                    )
                })
                .collect();
            out.push((
                ph.to_string(),
                loglog_slope(&pts("thread_cpu_ms")),
                loglog_slope(&pts("wall_ms")),
                loglog_slope(&mem),
            ));
        }
        let mesh: Vec<(f64, f64)> = g
            .iter()
            .map(|r| {
                (
                    r["edges"].as_f64().unwrap_or(0.0),
                    r["mesh_rss_kib"].as_f64().unwrap_or(0.0)
                        - r["rss_start_kib"].as_f64().unwrap_or(0.0),
                )
            })
            .collect();
        out.push((
            "mesh + features resident".into(),
            None,
            None,
            loglog_slope(&mesh),
        ));
        out
    }

    fn fits_json(&self) -> serde_json::Value {
        let (lo, hi) = self.generated_edge_range();
        serde_json::json!({
            "method": "least-squares slope of log(time or memory) on log(edges) over the generated sizes (simplify: sizes >= 10,000 edges); memory = phase peak VmHWM - VmRSS at process start",
            "elog_e_exponent": if hi > lo { Some(elog_exponent(lo, hi)) } else { None },
            "phases": self.fits().iter().map(|(p, c, w, m)| serde_json::json!({
                "phase": p, "time_exponent_cpu": c, "time_exponent_wall": w, "memory_exponent": m,
            })).collect::<Vec<_>>(),
        })
    }

    fn roofline_json(&self) -> serde_json::Value {
        let fwd = network_forward_flops(19);
        serde_json::json!({
            "ceiling_gflops": self.ceiling().map(|c| c.0),
            "ceiling_bench": self.ceiling().map(|c| format!("{} ([16000 x 448] x [448 x 128], flex, all cores)", c.1.id)),
            "forward_flops_per_mesh": fwd,
            "train_step_flops_per_mesh": 3.0 * fwd,
            "train_step_ms_per_mesh": self.step().map(|s| ms(s.median_ns) / 8.0),
        })
    }

    pub fn roofline_table(&self) -> String {
        let fwd = network_forward_flops(19);
        let mut s = String::from("| quantity | value |\n|---|---|\n");
        match self.ceiling() {
            Some((g, r)) => writeln!(
                s,
                "| matrix-product ceiling (fp32, {} cores, `{}`) | {g:.1} GFLOP/s (median {}, MAD {}) |",
                cores(),
                r.id,
                human(r.median_ns),
                human(r.mad_ns)
            ),
            None => writeln!(s, "| matrix-product ceiling | not measured (nn bench missing) |"),
        }
        .ok();
        // The same product in the nn bench, minutes earlier: how much the machine drifted.
        if let (Some((_, used)), Some(nn)) = (self.ceiling(), self.find(NN_CEILING))
            && used.id != nn.id
            && let Some(e) = nn.elements
        {
            writeln!(
                s,
                "| the same product in the nn bench, earlier in the run (`{}`) | {:.1} GFLOP/s (median {}, MAD {}) |",
                nn.id,
                e / nn.median_ns,
                human(nn.median_ns),
                human(nn.mad_ns)
            )
            .ok();
        }
        writeln!(
            s,
            "| network forward FLOPs per 2,000-edge mesh (analytic, matrix products) | {:.3} GFLOP |",
            fwd / 1e9
        )
        .ok();
        writeln!(
            s,
            "| training step FLOPs per mesh (3x forward) | {:.3} GFLOP |",
            3.0 * fwd / 1e9
        )
        .ok();
        if let Some((g, _)) = self.ceiling() {
            writeln!(
                s,
                "| step time per mesh at 100% / 40% of the ceiling | {:.0} ms / {:.0} ms |",
                3.0 * fwd / (g * 1e6),
                3.0 * fwd / (0.4 * g * 1e6)
            )
            .ok();
            writeln!(
                s,
                "| epoch of 304 meshes at 40% of the ceiling (steps only) | {:.0} s |",
                304.0 * 3.0 * fwd / (0.4 * g * 1e9)
            )
            .ok();
        }
        s
    }

    fn targets(&self) -> Vec<(String, String, String, String)> {
        // (target, measured, status, source)
        let mut t = Vec::new();
        let pool = self.find("pool_mesh/cube_sphere_2028_to_1100");
        t.push(match pool {
            Some(r) => (
                "MeshPool 2,028 -> 1,100 edges, one thread: <= 2 ms (>= 4,000x the original 9.3 s)"
                    .into(),
                format!(
                    "{} (MAD {}), {:.0}x the original",
                    human(r.median_ns),
                    human(r.mad_ns),
                    ORIGINAL_POOL_S * 1e9 / r.median_ns
                ),
                status(r.median_ns <= 2e6),
                format!("criterion `{}`", r.id),
            ),
            None => missing("MeshPool 2,028 -> 1,100 <= 2 ms"),
        });
        let feat = self.find("compute_into/cube_sphere_2028_edges");
        t.push(match feat {
            Some(r) => (
                "Features + stencil, 2,028-edge mesh: <= 0.2 ms".into(),
                format!("{} (MAD {})", human(r.median_ns), human(r.mad_ns)),
                status(r.median_ns <= 0.2e6),
                format!("criterion `{}`", r.id),
            ),
            None => missing("Features + stencil <= 0.2 ms"),
        });
        let fwd = network_forward_flops(19);
        t.push(match (self.step(), self.ceiling()) {
            (Some(r), Some((g, _))) => {
                let per_mesh_ms = ms(r.median_ns) / 8.0;
                let achieved = 3.0 * fwd / (per_mesh_ms * 1e6);
                (
                    "Training step, batch 8 x 2,000 edges, both cores: >= 40% of the ceiling".into(),
                    format!(
                        "{per_mesh_ms:.0} ms per mesh ({:.0}x the original 11.3 s), {achieved:.1} GFLOP/s = {:.0}% of {g:.0}",
                        ORIGINAL_STEP_S * 1e3 / per_mesh_ms,
                        100.0 * achieved / g
                    ),
                    status(achieved >= 0.4 * g),
                    format!("criterion `{}`", r.id),
                )
            }
            _ => (
                "Training step, batch 8 x 2,000 edges: >= 40% of the ceiling".into(),
                "not measured: no `train_step/*` criterion result (quadmesh-train's step bench has not landed)".into(),
                "pending".into(),
                "-".into(),
            ),
        });
        t.push(match &self.epoch {
            Some(e) => {
                let secs: Vec<f64> = e["train_seconds"]
                    .as_array()
                    .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
                    .unwrap_or_default();
                let med = median(&secs);
                let (lo, hi) = (
                    secs.iter().copied().fold(f64::INFINITY, f64::min),
                    secs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                );
                (
                    format!(
                        "One epoch of psb-quad ({} training meshes), paper network: < 2 min",
                        e["train_meshes"]
                    ),
                    format!(
                        "{med:.1} s per epoch ({}, {lo:.1}-{hi:.1} s; {:.0} ms per mesh); test evaluation {:.1} s; preprocessing {:.1} s, not in the epoch; whole process {:.0} s wall, {:.0} s CPU",
                        match secs.len() {
                            1 => format!(
                                "one epoch of {} steps",
                                e["train_meshes"].as_f64().map_or(0.0, |m| (m / 8.0).ceil())
                            ),
                            n => format!("median of {n} epochs"),
                        },
                        1e3 * med / e["train_meshes"].as_f64().unwrap_or(f64::NAN),
                        e["eval_seconds"].as_f64().unwrap_or(f64::NAN),
                        e["prep_seconds"].as_f64().unwrap_or(f64::NAN),
                        e["wall_seconds"].as_f64().unwrap_or(f64::NAN),
                        e["cpu_seconds"].as_f64().unwrap_or(f64::NAN),
                    ),
                    status(med < 120.0),
                    format!("`{}`", e["command"].as_str().unwrap_or("?")),
                )
            }
            None => (
                "One epoch of psb-quad (304 training meshes) < 2 min".into(),
                format!("not measured: needs `{PSB_QUAD}` (see the roofline's 40% estimate)"),
                "pending".into(),
                "-".into(),
            ),
        });
        let big = self.find("large/simplify/torus_100352_to_2000");
        let gen100 = self.generated_at(100_000.0);
        t.push(match (big, gen100) {
            (Some(r), g) => {
                let extra = g
                    .map(|g| {
                        format!(
                            "; jittered cube-sphere {} edges: {:.0} ms wall, {:.0} ms CPU",
                            g["edges"],
                            g["simplify_2k"]["wall_ms"].as_f64().unwrap_or(f64::NAN),
                            g["simplify_2k"]["thread_cpu_ms"]
                                .as_f64()
                                .unwrap_or(f64::NAN)
                        )
                    })
                    .unwrap_or_default();
                (
                    "Simplifier, 100k-edge quad mesh -> 2k edges: < 1 s".into(),
                    format!("{} (MAD {}){extra}", human(r.median_ns), human(r.mad_ns)),
                    status(r.median_ns < 1e9),
                    format!("criterion `{}` + scaling run", r.id),
                )
            }
            (None, Some(g)) => {
                let w = g["simplify_2k"]["wall_ms"].as_f64().unwrap_or(f64::NAN);
                (
                    "Simplifier, 100k-edge quad mesh -> 2k edges: < 1 s".into(),
                    format!("{w:.0} ms wall ({} edges)", g["edges"]),
                    status(w < 1000.0),
                    "scaling run".into(),
                )
            }
            _ => missing("Simplifier 100k -> 2k < 1 s"),
        });
        let fits = self.fits();
        let (lo, hi) = self.generated_edge_range();
        if hi > lo {
            let bound = elog_exponent(lo, hi);
            let worst_t = fits
                .iter()
                .filter_map(|f| f.1)
                .fold(f64::NEG_INFINITY, f64::max);
            let worst_m = fits
                .iter()
                .filter_map(|f| f.3)
                .fold(f64::NEG_INFINITY, f64::max);
            let list = fits
                .iter()
                .filter(|f| f.1.is_some())
                .map(|f| format!("{} {:.2}", f.0, f.1.unwrap_or(f64::NAN)))
                .collect::<Vec<_>>()
                .join(", ");
            t.push((
                format!(
                    "Scaling {lo:.0} -> {hi:.0} edges: time no worse than E log E (exponent <= {bound:.2}), memory linear (<= 1.05)"
                ),
                format!("time exponents (CPU): {list}; worst memory exponent {worst_m:.2}"),
                format!(
                    "time {}, memory {}",
                    status(worst_t <= bound + 0.05),
                    status(worst_m <= 1.05)
                ),
                "scaling runs".into(),
            ));
        }
        t
    }

    fn targets_json(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.targets()
                .into_iter()
                .map(|(t, m, s, src)| serde_json::json!({"target": t, "measured": m, "status": s, "source": src}))
                .collect(),
        )
    }

    pub fn targets_table(&self) -> String {
        let mut s =
            String::from("| target | measured (median) | status | source |\n|---|---|---|---|\n");
        for (t, m, st, src) in self.targets() {
            writeln!(s, "| {t} | {m} | {st} | {src} |").ok();
        }
        s
    }

    pub fn scaling_table(&self) -> String {
        let mut s = String::from(
            "| mesh | edges | features | pool to half | simplify to 2k | peak RSS (features / pool / simplify) | mesh + features resident |\n|---|---|---|---|---|---|---|\n",
        );
        let cell = |r: &serde_json::Value, ph: &str| {
            let p = &r[ph];
            format!(
                "{:.3} ms ({:.3} CPU; {}-{}, n={})",
                p["wall_ms"].as_f64().unwrap_or(f64::NAN),
                p["thread_cpu_ms"].as_f64().unwrap_or(f64::NAN),
                short(p["wall_min_ms"].as_f64().unwrap_or(f64::NAN)),
                short(p["wall_max_ms"].as_f64().unwrap_or(f64::NAN)),
                p["reps"]
            )
        };
        let mib = |r: &serde_json::Value, ph: &str| {
            r[ph]["peak_rss_kib"].as_f64().unwrap_or(f64::NAN) / 1024.0
        };
        for r in &self.scaling {
            writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.1} / {:.1} / {:.1} MiB | {:.1} MiB |",
                r["source"].as_str().unwrap_or("?"),
                r["edges"],
                cell(r, "features"),
                cell(r, "pool_half"),
                cell(r, "simplify_2k"),
                mib(r, "features"),
                mib(r, "pool_half"),
                mib(r, "simplify_2k"),
                (r["mesh_rss_kib"].as_f64().unwrap_or(f64::NAN)
                    - r["rss_start_kib"].as_f64().unwrap_or(f64::NAN))
                    / 1024.0
            )
            .ok();
        }
        s.push_str("\nTimes: median wall (median thread CPU; wall min-max, repetitions). Peak RSS: the process's VmHWM, reset before each phase.\n\n");
        s.push_str("| phase | time exponent (CPU) | time exponent (wall) | memory exponent |\n|---|---|---|---|\n");
        for (p, c, w, m) in self.fits() {
            let f = |x: Option<f64>| x.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into());
            writeln!(s, "| {p} | {} | {} | {} |", f(c), f(w), f(m)).ok();
        }
        let (lo, hi) = self.generated_edge_range();
        if hi > lo {
            writeln!(
                s,
                "\nFitted over the generated cube-spheres (simplify: sizes >= 10,000 edges); memory = phase peak minus the process's RSS at start. E log E corresponds to exponent {:.2} over {lo:.0}-{hi:.0} edges.",
                elog_exponent(lo, hi)
            )
            .ok();
        }
        s
    }

    pub fn pooling_table(&self) -> String {
        let mut s = String::from(
            "| mesh | edges | sequential (`pool_mesh`) | batched, 1 thread | batched, rayon | rounds | batched rayon / sequential (wall) |\n|---|---|---|---|---|---|---|\n",
        );
        for r in &self.scaling {
            let w = |ph: &str| r[ph]["wall_ms"].as_f64().unwrap_or(f64::NAN);
            let c = |ph: &str| r[ph]["thread_cpu_ms"].as_f64().unwrap_or(f64::NAN);
            let pc = |ph: &str| r[ph]["process_cpu_ms"].as_f64().unwrap_or(f64::NAN);
            writeln!(
                s,
                "| {} | {} | {:.3} ms | {:.3} ms | {:.3} ms (main thread CPU {:.3}, process CPU {:.3}) | {} | {:.2} |",
                r["source"].as_str().unwrap_or("?"),
                r["edges"],
                w("pool_half"),
                w("pool_half_batched_1thread"),
                w("pool_half_parallel"),
                c("pool_half_parallel"),
                pc("pool_half_parallel"),
                r["pool_half_parallel"]["rounds"],
                w("pool_half_parallel") / w("pool_half")
            )
            .ok();
        }
        s
    }
}

fn short(ms: f64) -> String {
    if ms >= 100.0 {
        format!("{ms:.0}")
    } else if ms >= 1.0 {
        format!("{ms:.2}")
    } else {
        format!("{ms:.3}")
    }
}

fn status(ok: bool) -> String {
    if ok { "met".into() } else { "MISSED".into() }
}

fn missing(target: &str) -> (String, String, String, String) {
    (
        target.into(),
        "not measured in this run".into(),
        "pending".into(),
        "-".into(),
    )
}

const BEGIN: &str = "<!-- BEGIN GENERATED: cargo xtask bench -->";
const END: &str = "<!-- END GENERATED -->";

/// Replace the generated block of BENCHMARKS.md (or append one).
pub fn replace_generated(md: &str, table: &str, command: &str) -> String {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let block = format!(
        "{BEGIN}\nMachine: {cores} cores. Command: `cargo xtask bench` (runs `{command}` and the scaling example).\n\n{table}{END}"
    );
    match (md.find(BEGIN), md.find(END)) {
        (Some(a), Some(b)) if b > a => format!("{}{}{}", &md[..a], block, &md[b + END.len()..]),
        _ => {
            let head = if md.is_empty() {
                "# Benchmarks\n\n".to_string()
            } else {
                format!("{md}\n")
            };
            format!("{head}{block}\n")
        }
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| format!("{}: cannot write: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_block_is_replaced_not_duplicated() {
        let r = vec![BenchResult {
            id: "g/f".into(),
            median_ns: 1.5e6,
            mad_ns: 1e4,
            ci_ns: (1.4e6, 1.6e6),
            elements: Some(3e6),
        }];
        let t = to_markdown_table(&r);
        assert!(t.contains("1.50 ms"));
        assert!(t.contains("2.0 G/s"));
        let once = replace_generated("# B\n\nprose\n", &t, "cargo bench");
        let twice = replace_generated(&once, &t, "cargo bench");
        assert_eq!(once, twice);
        assert!(twice.contains("prose"));
        assert_eq!(twice.matches(BEGIN).count(), 1);
    }

    #[test]
    fn loglog_slope_recovers_exponents() {
        let pts: Vec<(f64, f64)> = [1e3, 1e4, 1e5].iter().map(|&x| (x, 3.0 * x * x)).collect();
        assert!((loglog_slope(&pts).unwrap_or(0.0) - 2.0).abs() < 1e-9);
        assert!(loglog_slope(&pts[..1]).is_none());
        let e = elog_exponent(2e3, 2e5);
        assert!(e > 1.0 && e < 1.2);
    }

    #[test]
    fn network_flops_match_the_paper_config() {
        // level sums: 2000*(7*64+64*64), 1100*(64*128+128*128), 900*(128*256+256*256), 600*(256*256*2)
        let want = 14.0 * (2000.0 * 4544.0 + 1100.0 * 24576.0 + 900.0 * 98304.0 + 600.0 * 131072.0)
            + 2.0 * (256.0 * 100.0 + 100.0 * 19.0);
        assert!((network_forward_flops(19) - want).abs() < 1.0);
    }
}
