//! `quadmesh`: the command-line tool.
//!
//! ```text
//! quadmesh check FILE|DIR...      validate meshes, print V/E/F, boundary, genus, components
//! quadmesh features FILE|DIR...   per-channel min/mean/max of the 7 edge features
//! quadmesh convert IN OUT [--target-edges N] [--method split|pair]
//! quadmesh train [ARGS] | eval MODEL DATA [--tta K] | predict MODEL MESH... [--tta K]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

mod cmd_check;
mod cmd_convert;
mod cmd_features;
mod cmd_ml;
mod walk;

const USAGE: &str = "usage: quadmesh <command> [args]

commands:
  check FILE|DIR...  validate mesh files (.obj, .off, .obj.gz, .off.gz; a folder: every
                     mesh file under it) and print V/E/F, boundary edges, genus and
                     components; exit 1 if any is invalid
  features FILE|DIR...
                     per-channel min/mean/max of the 7 edge features the network
                     sees, and the number of boundary edges
  convert IN OUT [--target-edges N] [--method split|pair]
                     triangle/polygon meshes (a file, or a <class>/... folder) to
                     pure-quad meshes simplified to about N edges
  train [ARGS]       train a classifier or segmenter (cargo xtask train uses the same code;
                     see `quadmesh train --help`)
  eval MODEL DATA [--tta K] [--tta-seed S]
                     loss and confusion matrix of a trained model on a data folder; --tta K
                     averages each test mesh's prediction over it and K re-tessellations
  predict MODEL MESH... [--tta K] [--tta-seed S]
                     class and probabilities per mesh (--tta K: the mean over the mesh and
                     K re-tessellations of it); a segmenter writes MESH.seg.ply
  help               this text";

fn main() -> ExitCode {
    // `std::env::args` panics on an argument that is not UTF-8; refuse it.
    let args: Vec<String> = match std::env::args_os()
        .skip(1)
        .map(|a| a.into_string())
        .collect()
    {
        Ok(a) => a,
        Err(bad) => {
            eprintln!(
                "error: argument `{}` is not valid UTF-8",
                bad.to_string_lossy()
            );
            return ExitCode::from(2);
        }
    };
    let Some(cmd) = args.first() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let rest = &args[1..];
    // `quadmesh COMMAND --help`: the command's usage (the whole list for all but train).
    if matches!(rest.first().map(String::as_str), Some("--help" | "-h")) {
        match cmd.as_str() {
            "train" => println!("usage: quadmesh {}", quadmesh_train::TRAIN_USAGE),
            _ => println!("{USAGE}"),
        }
        return ExitCode::SUCCESS;
    }
    let paths = || rest.iter().map(PathBuf::from).collect::<Vec<_>>();
    match cmd.as_str() {
        "check" => cmd_check::run(&paths()),
        "convert" => cmd_convert::run(rest),
        "features" => cmd_features::run(&paths()),
        "train" => cmd_ml::run_train(rest),
        "eval" => cmd_ml::run_eval(rest),
        "predict" => cmd_ml::run_predict(rest),
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        other => {
            eprintln!("error: unknown command `{other}`\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}
