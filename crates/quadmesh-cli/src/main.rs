//! `quadmesh`: the command-line tool.
//!
//! ```text
//! quadmesh check FILE...          validate meshes, print V/E/F, boundary, genus, components
//! quadmesh features FILE...       per-channel min/mean/max of the 7 edge features
//! quadmesh convert IN OUT [--target-edges N] [--method split|pair]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

mod cmd_check;
mod cmd_convert;
mod cmd_features;

const USAGE: &str = "usage: quadmesh <command> [args]

commands:
  check FILE...      validate mesh files (.obj, .off, .obj.gz, .off.gz) and print
                     V/E/F, boundary edges, genus and components; exit 1 if any is invalid
  features FILE...   per-channel min/mean/max of the 7 edge features the network
                     sees, and the number of boundary edges
  convert IN OUT [--target-edges N] [--method split|pair]
                     triangle/polygon meshes (a file, or a <class>/... folder) to
                     pure-quad meshes simplified to about N edges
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
    let paths = || rest.iter().map(PathBuf::from).collect::<Vec<_>>();
    match cmd.as_str() {
        "check" => cmd_check::run(&paths()),
        "convert" => cmd_convert::run(rest),
        "features" => cmd_features::run(&paths()),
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
