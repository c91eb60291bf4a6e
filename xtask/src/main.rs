//! Project automation. Run as `cargo xtask <command>`:
//!
//! - `train [ARGS]`: train the classifier on the embedded dataset in `data/`.
//! - `help`: this list.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("train") => train(&args[1..]),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!("usage: cargo xtask <command>\n\ncommands:\n  train [ARGS]   train on the embedded dataset in data/");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("error: unknown xtask command `{other}` (try `cargo xtask help`)");
            ExitCode::from(2)
        }
    }
}

fn train(_args: &[String]) -> ExitCode {
    println!("quadmesh: the training pipeline (quadmesh-train) is not built yet; it arrives with the training issue.");
    ExitCode::SUCCESS
}
