//! The library's training entry point: trains the quick preset (`configs/quick.toml`) on
//! `data/zoo` into `runs/train`, from the workspace root:
//! `cargo run -p quadmesh-train --example train`. With arguments, use `quadmesh train` (or
//! `cargo xtask train`): only quadmesh-cli parses the command line.

fn main() {
    let args = quadmesh_train::TrainArgs::default();
    let result = args.resolve().and_then(|config| {
        quadmesh_train::train(&config, args.resume, &quadmesh_train::default_device())
    });
    match result {
        Ok(s) => {
            let last = s.history.last();
            println!(
                "run folder {}: {} epochs, final test accuracy {:.2}%, best {:?}",
                s.out.display(),
                s.history.len(),
                100.0 * last.and_then(|m| m.test_acc).unwrap_or(0.0),
                s.best
            );
        }
        Err(e) => {
            eprintln!("error: {e}");
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                eprintln!("  caused by: {s}");
                src = s.source();
            }
            std::process::exit(1);
        }
    }
}
