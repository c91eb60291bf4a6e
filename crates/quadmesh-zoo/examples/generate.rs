//! Generate the embedded creature dataset.
//!
//! ```text
//! cargo run --release -p quadmesh-zoo --example generate -- data/zoo
//! ```
//!
//! The one argument is the output folder (default `data/zoo`).

use std::path::PathBuf;
use std::process::ExitCode;

use quadmesh_zoo::{ZooOptions, generate_dataset};

fn main() -> ExitCode {
    let out = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("data/zoo"));
    let opts = ZooOptions::default();
    match generate_dataset(&out, &opts) {
        Ok(report) => {
            println!("class      meshes  train  edges        attempts  seconds");
            for c in &report.classes {
                println!(
                    "{:<10} {:>6} {:>6}  {:>4}..{:<4}  {:>8}  {:>7.1}",
                    c.class.name(),
                    c.meshes,
                    c.train,
                    c.min_edges,
                    c.max_edges,
                    c.attempts,
                    c.seconds
                );
            }
            println!(
                "{} files, {} bytes, {:.1} s wall, written to {}",
                report.files,
                report.bytes,
                report.seconds,
                out.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
