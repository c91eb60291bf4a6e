//! Trains from the command line: `cargo run -p quadmesh-train --example train -- [ARGS]`
//! (the same arguments as `cargo xtask train`; see `quadmesh_train::TRAIN_USAGE`).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{}", quadmesh_train::TRAIN_USAGE);
        return;
    }
    let result = quadmesh_train::parse_train_args(&args).and_then(|a| {
        quadmesh_train::train(&a.resolve()?, a.resume, &quadmesh_train::default_device())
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
