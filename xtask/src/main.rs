//! Project automation. Run as `cargo xtask <command>`:
//!
//! - `quadmesh [ARGS]`: the `quadmesh` command itself, from the current folder, in the same
//!   release build as `train` (so after `cargo xtask train` it costs no second build of
//!   Burn; `cargo quadmesh ARGS` is its alias in `.cargo/config.toml`).
//! - `train [ARGS]`: `quadmesh train [ARGS]` from the workspace root (by default the quick
//!   preset on the embedded dataset in `data/zoo`); `cargo xtask train --help` lists the flags.
//! - `bench [-- CRITERION ARGS]`: run the criterion benches and write
//!   `docs/benchmarks.json` and the table in `docs/BENCHMARKS.md`
//!   (`--collect-only` re-reads existing results).
//! - `gen-data [OUT]`: regenerate the embedded creature dataset (default
//!   `data/zoo`) bit-identically from its seed.
//! - `help`: this list.

use std::ffi::OsString;
use std::process::ExitCode;

mod bench;

fn main() -> ExitCode {
    let args: Vec<OsString> = std::env::args_os().skip(1).collect();
    // `train` takes its arguments as given (non-UTF-8 paths included); the other commands'
    // arguments are text.
    if args.first().is_some_and(|a| a == "train") {
        return train(&args[1..]);
    }
    if args.first().is_some_and(|a| a == "quadmesh") {
        return quadmesh_cli::run(args);
    }
    let args: Vec<String> = match args.into_iter().map(OsString::into_string).collect() {
        Ok(a) => a,
        Err(bad) => {
            eprintln!(
                "error: argument `{}` is not valid UTF-8",
                bad.to_string_lossy()
            );
            return ExitCode::from(2);
        }
    };
    match args.first().map(String::as_str) {
        Some("bench") => bench::run(&args[1..]),
        Some("gen-data") => gen_data(&args[1..]),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!(
                "usage: cargo xtask <command>\n\ncommands:\n  quadmesh ARGS  the quadmesh command (alias: cargo quadmesh ARGS)\n  train [ARGS]   quadmesh train from the workspace root (default: data/zoo)\n  bench          run the benchmarks, write docs/BENCHMARKS.md\n  gen-data [OUT] regenerate the embedded dataset (default data/zoo)"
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

/// `cargo xtask train [ARGS]`: `quadmesh train` (quadmesh-cli parses the arguments) with
/// the workspace root as the current folder, so that relative paths (data, run folder,
/// config) are taken from it and the command works from any folder. Without arguments it
/// trains the quick preset on `data/zoo` into `runs/train`.
fn train(args: &[OsString]) -> ExitCode {
    if let Err(e) = std::env::set_current_dir(workspace_root()) {
        eprintln!("error: cannot enter the workspace root: {e}");
        return ExitCode::FAILURE;
    }
    quadmesh_cli::run_train("cargo xtask train", args.iter().cloned())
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
