//! One mesh file to a pure-quad mesh file with the library alone (the per-mesh half of
//! `quadmesh convert`; folders are the CLI's):
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example convert -- IN OUT [--target-edges N] [--pair]
//! ```
//!
//! Prints the report's line and the seconds spent in reading, converting and writing.

use std::process::ExitCode;
use std::time::Instant;

use quadmesh_ops::quadrangulate::{ConvertOptions, Method, convert, read_polygon_mesh};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(input), Some(output)) = (args.first(), args.get(1)) else {
        eprintln!("usage: convert IN OUT [--target-edges N] [--pair]");
        return ExitCode::from(2);
    };
    let mut opts = ConvertOptions {
        method: Method::Split,
        target_edges: None,
        quadric: 0.0,
    };
    let mut rest = args[2..].iter();
    while let Some(flag) = rest.next() {
        match (flag.as_str(), rest.clone().next()) {
            ("--target-edges", Some(n)) if n.parse::<usize>().is_ok() => {
                opts.target_edges = n.parse().ok();
                rest.next();
            }
            ("--pair", _) => opts.method = Method::Pair,
            _ => {
                eprintln!("unknown or incomplete flag `{flag}`");
                return ExitCode::from(2);
            }
        }
    }
    let start = Instant::now();
    let result = read_polygon_mesh(input)
        .map_err(|e| e.to_string())
        .and_then(|(mesh, _)| convert(&mesh, &opts).map_err(|e| format!("{input}: {e}")))
        .and_then(|(quad, report)| {
            quadmesh_core::write_mesh(&quad, output).map_err(|e| e.to_string())?;
            Ok(report)
        });
    match result {
        Ok(report) => {
            println!("{report:?}");
            println!("{:.3} s", start.elapsed().as_secs_f64());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
