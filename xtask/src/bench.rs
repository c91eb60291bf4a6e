//! `cargo xtask bench`: run the criterion benches and the one-process-per-size
//! scaling runs, collect medians and spreads into `docs/benchmarks.json` and
//! the generated tables of `docs/BENCHMARKS.md` (criterion results, targets
//! with the roofline, scaling with fitted exponents).
//!
//! Arguments (before an optional `--` and criterion arguments, which replace
//! the default `--warm-up-time 1 --measurement-time 3`):
//! - `--collect-only`: run nothing, re-read `target/criterion` and
//!   `target/scaling.jsonl`;
//! - `--no-scaling` / `--no-criterion`: skip one half;
//! - `--sizes 2000,20000,...`: edge counts of the scaling runs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Crates whose criterion benches are run, in order.
const BENCH_CRATES: [&str; 3] = ["quadmesh-ops", "quadmesh-features", "quadmesh-nn"];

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
    let sizes: Vec<usize> = own
        .iter()
        .position(|a| a == "--sizes")
        .and_then(|i| own.get(i + 1))
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| DEFAULT_SIZES.to_vec());
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let started = std::time::Instant::now();

    let mut command_line = String::from("cargo bench --benches");
    for c in BENCH_CRATES {
        write!(command_line, " -p {c}").ok();
    }
    let crit_args: Vec<String> = if passed.is_empty() {
        DEFAULT_CRITERION.iter().map(|s| s.to_string()).collect()
    } else {
        passed.to_vec()
    };
    command_line.push_str(" --");
    for a in &crit_args {
        write!(command_line, " {a}").ok();
    }
    if run_criterion {
        let mut cmd = Command::new(&cargo);
        cmd.current_dir(&root).args(["bench", "--benches"]);
        for c in BENCH_CRATES {
            cmd.args(["-p", c]);
        }
        cmd.arg("--").args(&crit_args);
        eprintln!("xtask bench: {command_line}");
        if let Err(e) = status_ok(&mut cmd, &command_line) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    let criterion_s = started.elapsed().as_secs_f64();

    let scaling_path = root.join("target").join("scaling.jsonl");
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
    let scaling: Vec<serde_json::Value> = std::fs::read_to_string(&scaling_path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();

    let results = match collect(&root.join("target").join("criterion")) {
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
    let report = Report::new(&results, &scaling);
    let docs = root.join("docs");
    let json = to_json_full(
        &results,
        &command_line,
        &scaling_cmd,
        &report,
        (criterion_s, total_s),
    );
    if let Err(e) = write_atomic(&docs.join("benchmarks.json"), json.as_bytes()) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let mut tables = String::new();
    writeln!(
        tables,
        "Run: {} (criterion part {:.0} s, whole run {:.0} s{}).\n",
        if skip_run {
            "collected only"
        } else {
            "measured"
        },
        criterion_s,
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
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let exe = target_dir.join("release").join("examples").join("scaling");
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

fn to_json(results: &[BenchResult], command: &str) -> String {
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
        "command": command,
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "results": items,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

const BEGIN: &str = "<!-- BEGIN GENERATED: cargo xtask bench -->";
const END: &str = "<!-- END GENERATED -->";

/// Replace the generated block of BENCHMARKS.md (or append one).
pub fn replace_generated(md: &str, table: &str, command: &str) -> String {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let block = format!(
        "{BEGIN}\nMachine: {cores} cores. Command: `cargo xtask bench` (runs `{command}`).\n\n{table}{END}"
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
}
