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
//!
//! The modules: [`measure`] runs cargo and the measured programs, [`criterion`] reads
//! criterion's results, [`flops`] counts the network of `configs/paper.toml`, [`report`] and
//! [`scaling`] make the tables and the JSON, [`markdown`] splices the tables into
//! `docs/BENCHMARKS.md`.

mod criterion;
mod error;
mod flops;
mod markdown;
mod measure;
mod report;
mod scaling;
#[cfg(test)]
mod testing;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use self::criterion::BenchResult;
use self::error::BenchError;
use self::flops::{FlopModel, NETWORK_CONFIG};
use self::report::Report;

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

/// What to run, from the command line.
#[derive(Debug, Clone, PartialEq)]
struct Options {
    /// `--collect-only`: run nothing, re-read earlier results.
    collect_only: bool,
    /// Run the criterion benches.
    criterion: bool,
    /// Run the scaling example.
    scaling: bool,
    /// Time epochs of the paper network on psb-quad (when it exists).
    epoch: bool,
    /// Epochs of that timing (at least 1).
    epochs: usize,
    /// Edge counts of the scaling runs.
    sizes: Vec<usize>,
    /// Criterion's arguments.
    criterion_args: Vec<String>,
}

impl Options {
    fn parse(args: &[String]) -> Self {
        let (own, passed): (&[String], &[String]) = match args.iter().position(|a| a == "--") {
            Some(i) => (&args[..i], &args[i + 1..]),
            None => (args, &[]),
        };
        let flag = |f: &str| own.iter().any(|a| a == f);
        let value = |f: &str| own.iter().position(|a| a == f).and_then(|i| own.get(i + 1));
        let collect_only = flag("--collect-only");
        Self {
            collect_only,
            criterion: !collect_only && !flag("--no-criterion"),
            scaling: !collect_only && !flag("--no-scaling"),
            epoch: !collect_only && !flag("--no-epoch"),
            epochs: value("--epochs")
                .and_then(|v| v.parse().ok())
                .unwrap_or(DEFAULT_EPOCHS)
                .max(1),
            sizes: value("--sizes")
                .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
                .unwrap_or_else(|| DEFAULT_SIZES.to_vec()),
            criterion_args: if passed.is_empty() {
                DEFAULT_CRITERION.iter().map(|s| s.to_string()).collect()
            } else {
                passed.to_vec()
            },
        }
    }
}

/// How the run went, for the report's header and `docs/benchmarks.json`.
pub struct RunInfo {
    /// The criterion command, as printed.
    pub criterion_command: String,
    /// The scaling command, as printed.
    pub scaling_command: String,
    /// `--collect-only`: the timings are of an earlier run.
    pub collected_only: bool,
    /// Whether the psb-tri mesh of the scaling table exists.
    pub psb_large: bool,
    /// Seconds building the benches.
    pub build_s: f64,
    /// Seconds of the criterion part (building included).
    pub criterion_s: f64,
    /// Seconds of the whole run.
    pub total_s: f64,
}

impl RunInfo {
    fn new(opts: &Options, root: &Path) -> Self {
        let mut criterion_command = String::from("cargo bench --bench '*'");
        for c in measure::BENCH_CRATES {
            write!(criterion_command, " -p {c}").ok();
        }
        write!(criterion_command, " -p {}", measure::WITH_BENCHES).ok();
        criterion_command.push_str(" --");
        for a in &opts.criterion_args {
            write!(criterion_command, " {a}").ok();
        }
        let sizes: Vec<String> = opts.sizes.iter().map(|e| e.to_string()).collect();
        Self {
            criterion_command,
            scaling_command: format!(
                "cargo run --release -p quadmesh-ops --example scaling -- --edges E (E = {})",
                sizes.join(", ")
            ),
            collected_only: opts.collect_only,
            psb_large: root.join(PSB_LARGE).exists(),
            build_s: 0.0,
            criterion_s: 0.0,
            total_s: 0.0,
        }
    }
}

/// `cargo xtask bench [ARGS] [-- CRITERION ARGS]`.
pub fn run(args: &[String]) -> ExitCode {
    let root = workspace_root();
    match bench(&Options::parse(args), &root, &target_dir(&root)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The run in `root`, with cargo's output folder `target`.
fn bench(opts: &Options, root: &Path, target: &Path) -> Result<(), BenchError> {
    // Both are needed at the end: refuse a broken config or markdown before measuring.
    let flops = FlopModel::load(&root.join(NETWORK_CONFIG))?;
    splice_into(&root.join("docs").join("BENCHMARKS.md"), "", "")?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let started = Instant::now();
    let mut info = RunInfo::new(opts, root);
    if opts.criterion {
        info.build_s =
            measure::criterion(root, &cargo, &opts.criterion_args, &info.criterion_command)?;
    }
    info.criterion_s = started.elapsed().as_secs_f64();
    if opts.scaling {
        let lines = measure::scaling_sizes(root, &cargo, &opts.sizes)?;
        write_atomic(&target.join("scaling.jsonl"), lines.join("\n").as_bytes())?;
    }
    if opts.epoch && root.join(PSB_QUAD).is_dir() {
        let v = measure::epoch_timing(root, &cargo, target, opts.epochs)?;
        let text = serde_json::to_string_pretty(&v).unwrap_or_default();
        write_atomic(&target.join("epoch.json"), text.as_bytes())?;
    }
    let inputs = Inputs::read(target)?;
    if inputs.results.is_empty() && inputs.scaling.is_empty() {
        return Err(BenchError::NoResults);
    }
    info.total_s = started.elapsed().as_secs_f64();
    let report = Report::new(
        &inputs.results,
        &inputs.scaling,
        inputs.epoch,
        flops.bench_forward_flops(),
    );
    write_docs(&report, &info, root)
}

/// What the report is made of, as the runs left it under `target/`.
struct Inputs {
    /// `target/criterion`'s results.
    results: Vec<BenchResult>,
    /// `target/scaling.jsonl`, one run a line (lines that are not JSON are left out).
    scaling: Vec<serde_json::Value>,
    /// `target/epoch.json`, if present and JSON.
    epoch: Option<serde_json::Value>,
}

impl Inputs {
    fn read(target: &Path) -> Result<Self, BenchError> {
        let epoch = std::fs::read_to_string(target.join("epoch.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let scaling = std::fs::read_to_string(target.join("scaling.jsonl"))
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect();
        let results =
            criterion::collect(&target.join("criterion")).map_err(BenchError::Criterion)?;
        Ok(Self {
            results,
            scaling,
            epoch,
        })
    }
}

/// Writes `docs/benchmarks.json` and the generated section of `docs/BENCHMARKS.md`, and
/// prints the tables.
fn write_docs(report: &Report, info: &RunInfo, root: &Path) -> Result<(), BenchError> {
    let docs = root.join("docs");
    write_atomic(&docs.join("benchmarks.json"), report.json(info).as_bytes())?;
    let tables = report.tables(info);
    let updated = splice_into(
        &docs.join("BENCHMARKS.md"),
        &tables,
        &info.criterion_command,
    )?;
    write_atomic(&docs.join("BENCHMARKS.md"), updated.as_bytes())?;
    println!("{tables}");
    println!(
        "wrote docs/benchmarks.json and docs/BENCHMARKS.md ({} criterion results, {} scaling runs, {:.0} s)",
        report.results().len(),
        report.scaling.len(),
        info.total_s
    );
    Ok(())
}

/// The markdown file at `path` with `tables` (made by `command`) in its generated section
/// (see [`markdown::splice`]).
fn splice_into(path: &Path, tables: &str, command: &str) -> Result<String, BenchError> {
    let md = std::fs::read_to_string(path).map_err(|source| BenchError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let block = markdown::generated_block(tables, command, report::cores());
    markdown::splice(&md, &block).map_err(|missing| BenchError::Marker {
        path: path.to_path_buf(),
        missing,
    })
}

/// Writes `bytes` to `path` atomically ([`quadmesh_core::write_atomic`]).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), BenchError> {
    quadmesh_core::write_atomic(path, bytes).map_err(|source| BenchError::Write {
        path: path.to_path_buf(),
        source,
    })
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

#[cfg(test)]
mod tests {
    use super::criterion::tests::{benchmark, estimates, write_result};
    use super::markdown::{BEGIN, END, Marker};
    use super::testing::TempDir;
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn options_parse_flags_values_and_criterion_args() {
        let d = Options::parse(&[]);
        assert!(d.criterion && d.scaling && d.epoch && !d.collect_only);
        assert_eq!((d.epochs, d.sizes.as_slice()), (1, &DEFAULT_SIZES[..]));
        assert_eq!(d.criterion_args, args(&DEFAULT_CRITERION));
        let c = Options::parse(&args(&["--collect-only", "--", "--quick"]));
        assert!(c.collect_only && !c.criterion && !c.scaling && !c.epoch);
        assert_eq!(c.criterion_args, args(&["--quick"]));
        let o = Options::parse(&args(&[
            "--no-epoch",
            "--sizes",
            "10, 20,x",
            "--epochs",
            "0",
            "--",
            "--sizes",
            "5",
        ]));
        assert!(o.criterion && o.scaling && !o.epoch);
        // `--epochs 0` means 1; after `--` everything is criterion's
        assert_eq!((o.epochs, o.sizes.as_slice()), (1, &[10, 20][..]));
        assert_eq!(o.criterion_args, args(&["--sizes", "5"]));
        let info = RunInfo::new(&o, Path::new("/nonexistent"));
        assert_eq!(
            info.criterion_command,
            "cargo bench --bench '*' -p quadmesh-ops -p quadmesh-features -p quadmesh-nn -p quadmesh-train -p quadmesh-cli -- --sizes 5"
        );
        assert!(info.scaling_command.ends_with("--edges E (E = 10, 20)"));
    }

    const PROSE_BEFORE: &str = "# Benchmarks\n\nHow the figures are made.\n\n";
    const PROSE_AFTER: &str = "\n\n## Notes\n\nkept as written\n";

    /// A workspace with a 1-level network config, one criterion result and two generated
    /// scaling runs (and a line that is not JSON), as `--collect-only` finds them.
    fn tree(tag: &str, md: &str) -> TempDir {
        let tmp = TempDir::new(&format!("tree-{tag}"));
        let root = tmp.path();
        for d in ["configs", "docs", "target"] {
            std::fs::create_dir_all(root.join(d)).expect("folder");
        }
        std::fs::write(
            root.join(NETWORK_CONFIG),
            "[model]\nchannels = [4]\npool_targets = [5]\nfc_hidden = 3\nnorm_groups = 2\n",
        )
        .expect("config");
        std::fs::write(root.join("docs/BENCHMARKS.md"), md).expect("markdown");
        write_result(
            &root.join("target/criterion"),
            ("pool_mesh", "cube_sphere_2028_to_1100"),
            &estimates(1.5e6, 1.4e6, 1.6e6, 1e4),
            &benchmark(
                "pool_mesh",
                "cube_sphere_2028_to_1100",
                r#"{"Elements":2028}"#,
            ),
        );
        let run = |edges: u32| {
            format!(
                r#"{{"source":"cube_sphere_{edges}","edges":{edges},"rss_start_kib":1000,"mesh_rss_kib":2000,"features":{{"wall_ms":{w},"thread_cpu_ms":{w},"peak_rss_kib":3000}}}}"#,
                w = f64::from(edges) / 1000.0
            )
        };
        let scaling = format!("{}\n{}\nnot json", run(2000), run(20000));
        std::fs::write(root.join("target/scaling.jsonl"), scaling).expect("scaling runs");
        tmp
    }

    /// `--collect-only` in a [`tree`] with cargo's output folder `target` (below the tree).
    fn collect_only(tag: &str, md: &str, target: &str) -> (TempDir, Result<(), BenchError>) {
        let tmp = tree(tag, md);
        let opts = Options::parse(&args(&["--collect-only"]));
        let result = bench(&opts, tmp.path(), &tmp.path().join(target));
        (tmp, result)
    }

    #[test]
    fn collect_only_rewrites_the_docs_from_the_results_and_the_config() {
        let md = format!("{PROSE_BEFORE}{BEGIN}\nold tables\n{END}{PROSE_AFTER}");
        let (tmp, result) = collect_only("collect", &md, "target");
        result.expect("collect-only run");
        let root = tmp.path();

        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(root.join("docs/benchmarks.json")).expect("json written"),
        )
        .expect("json");
        assert_eq!(
            json["results"][0]["id"],
            "pool_mesh/cube_sphere_2028_to_1100"
        );
        assert_eq!(json["scaling"]["runs"].as_array().map(Vec::len), Some(2));
        // the config's network at 2,000 edges and 19 classes:
        // 2*2000*(7*7)*4 + 2*2000*(7*4)*4 + 2*4*3 + 2*3*19 = 784000 + 448000 + 24 + 114
        assert_eq!(json["roofline"]["forward_flops_per_mesh"], 1_232_138.0);

        let out = std::fs::read_to_string(root.join("docs/BENCHMARKS.md")).expect("markdown");
        assert!(
            out.starts_with(&format!("{PROSE_BEFORE}{BEGIN}\nMachine: ")),
            "{out}"
        );
        assert!(out.ends_with(&format!("{END}{PROSE_AFTER}")), "{out}");
        assert!(!out.contains("old tables"));
        assert!(out.contains("Run: collected only"));
        assert!(out.contains("| MeshPool 2,028 -> 1,100 edges, one thread: <= 2 ms"));
        assert!(out.contains("| `pool_mesh/cube_sphere_2028_to_1100` | 1.50 ms | 10.0 µs |"));
        assert!(out.contains("| cube_sphere_20000 | 20000 |"));
    }

    #[test]
    fn missing_markers_stop_the_run_before_anything_is_written() {
        let md = format!("{PROSE_BEFORE}{BEGIN}\nno end marker\n");
        let (tmp, result) = collect_only("markers", &md, "target");
        let err = result.expect_err("no END marker");
        let root = tmp.path();
        assert!(
            matches!(&err, BenchError::Marker { missing: Marker::End, path } if path.ends_with("docs/BENCHMARKS.md")),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .contains(&format!("no `{END}` line after the BEGIN marker")),
            "{err}"
        );
        assert!(!root.join("docs/benchmarks.json").exists());
        assert_eq!(
            std::fs::read_to_string(root.join("docs/BENCHMARKS.md")).expect("markdown"),
            md
        );
    }

    #[test]
    fn nothing_collected_is_an_error() {
        let md = format!("{BEGIN}\n{END}\n");
        let (tmp, result) = collect_only("empty", &md, "empty-target");
        let err = result.expect_err("nothing to report");
        assert!(!tmp.path().join("docs/benchmarks.json").exists());
        assert!(matches!(err, BenchError::NoResults), "{err:?}");
    }
}
