//! Project automation. Run as `cargo xtask <command>`:
//!
//! - `train [ARGS]`: train the classifier on the embedded dataset in `data/`.
//! - `bench [-- CRITERION ARGS]`: run the criterion benches and write
//!   `docs/benchmarks.json` and the table in `docs/BENCHMARKS.md`
//!   (`--collect-only` re-reads existing results).
//! - `gen-data [OUT]`: regenerate the embedded creature dataset (default
//!   `data/zoo`) bit-identically from its seed.
//! - `help`: this list.

use std::process::ExitCode;

mod bench;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("train") => train(&args[1..]),
        Some("bench") => bench::run(&args[1..]),
        Some("gen-data") => gen_data(&args[1..]),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!(
                "usage: cargo xtask <command>\n\ncommands:\n  train [ARGS]   train on the embedded dataset in data/\n  bench          run the benchmarks, write docs/BENCHMARKS.md\n  gen-data [OUT] regenerate the embedded dataset (default data/zoo)"
            );
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("error: unknown xtask command `{other}` (try `cargo xtask help`)");
            ExitCode::from(2)
        }
    }
}

fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default()
}

/// `cargo xtask train [ARGS]`: relative paths (data, run folder, config) are
/// taken from the workspace root, so the command works from any folder.
fn train(args: &[String]) -> ExitCode {
    let parsed = match quadmesh_train::parse_train_args(args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!(
                "error: {e}\n\nusage: cargo xtask {}",
                quadmesh_train::TRAIN_USAGE
            );
            return ExitCode::from(2);
        }
    };
    if let Err(e) = std::env::set_current_dir(workspace_root()) {
        eprintln!("error: cannot enter the workspace root: {e}");
        return ExitCode::FAILURE;
    }
    // A read-only or full output folder is reported before preprocessing.
    if let Err(e) = parsed.check_output() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let device = quadmesh_train::default_device();
    match parsed
        .resolve()
        .and_then(|config| quadmesh_train::train(&config, parsed.resume, &device))
    {
        Ok(summary) => {
            if let Some(line) = summary.final_line() {
                println!("{line}");
            }
            println!("run folder: {}", summary.out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn gen_data(args: &[String]) -> ExitCode {
    let root = workspace_root();
    let out = args
        .first()
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("data").join("zoo"));
    let opts = quadmesh_zoo::ZooOptions::default();
    match quadmesh_zoo::generate_dataset(&out, &opts) {
        Ok(report) => {
            for c in &report.classes {
                println!(
                    "{:?}: {} meshes ({} train), {}-{} edges",
                    c.class, c.meshes, c.train, c.min_edges, c.max_edges
                );
            }
            println!(
                "wrote {} files ({} bytes) to {} in {:.1} s",
                report.files,
                report.bytes,
                out.display(),
                report.seconds
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
