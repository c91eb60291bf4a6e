//! `quadmesh convert` without the CLI binary: runs the CLI's own
//! `cmd_convert` module against the library.
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example convert -- \
//!     ../shared/datasets/psb-tri /tmp/psb-quad --target-edges 1800
//! ```

#[path = "../../quadmesh-cli/src/cmd_convert.rs"]
#[allow(dead_code)]
mod cmd_convert;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    cmd_convert::run(&args)
}
