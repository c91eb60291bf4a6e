//! What can stop `cargo xtask bench`.

use std::fmt;
use std::path::PathBuf;
use std::process::ExitStatus;

use super::markdown::Marker;

/// Why `cargo xtask bench` stopped. Each variant names the command or file.
#[derive(Debug)]
pub enum BenchError {
    /// A command could not be started (`what`: the command as printed).
    Spawn {
        /// The command, as the progress lines print it.
        what: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A command exited unsuccessfully.
    Failed {
        /// The command, as the progress lines print it.
        what: String,
        /// Its exit status.
        status: ExitStatus,
        /// What it wrote to stderr, where it was captured.
        stderr: Option<String>,
    },
    /// A scaling run's standard output was not one JSON object.
    NoJson {
        /// The run, as the progress lines print it.
        what: String,
        /// What it printed.
        line: String,
    },
    /// A file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A file could not be written (or its temporary copy renamed onto it).
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The epoch timing's `metrics.csv` lacks the time columns.
    MetricsColumns {
        /// The run folder.
        run: PathBuf,
    },
    /// Walking `target/criterion` failed.
    Criterion(std::io::Error),
    /// Nothing to report: no criterion results and no scaling runs.
    NoResults,
    /// The network config of the FLOP model could not be loaded.
    Config(quadmesh_train::TrainError),
    /// The network config is not a classifier (the FLOP model counts the classifier).
    NotClassifier {
        /// The config file.
        path: PathBuf,
    },
    /// `docs/BENCHMARKS.md` lacks a marker of the generated section.
    Marker {
        /// The markdown file.
        path: PathBuf,
        /// The missing marker.
        missing: Marker,
    },
}

impl fmt::Display for BenchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Spawn { what, source } => write!(f, "cannot run {what}: {source}"),
            Self::Failed {
                what,
                status,
                stderr: None,
            } => write!(f, "`{what}` failed ({status})"),
            Self::Failed {
                what,
                status,
                stderr: Some(log),
            } => write!(f, "`{what}` failed ({status}): {log}"),
            Self::NoJson { what, line } => write!(f, "`{what}` printed no JSON: {line}"),
            Self::Read { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Write { path, source } => write!(f, "{}: cannot write: {source}", path.display()),
            Self::MetricsColumns { run } => {
                write!(f, "{}: no train_seconds/eval_seconds column", run.display())
            }
            Self::Criterion(e) => write!(f, "reading criterion results: {e}"),
            Self::NoResults => write!(
                f,
                "no criterion results under target/criterion and no scaling runs"
            ),
            Self::Config(e) => write!(f, "the network of the FLOP model: {e}"),
            Self::NotClassifier { path } => write!(
                f,
                "{}: the FLOP model counts the classifier, but the config's task is segmentation",
                path.display()
            ),
            Self::Marker { path, missing } => write!(
                f,
                "{}: no `{}` line after {}; the generated tables go between `{}` and `{}`",
                path.display(),
                missing.text(),
                missing.after(),
                Marker::Begin.text(),
                Marker::End.text()
            ),
        }
    }
}

impl std::error::Error for BenchError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Spawn { source, .. } | Self::Read { source, .. } | Self::Write { source, .. } => {
                Some(source)
            }
            Self::Criterion(e) => Some(e),
            Self::Config(e) => Some(e),
            _ => None,
        }
    }
}
