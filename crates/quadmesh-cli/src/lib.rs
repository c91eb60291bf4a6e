//! `quadmesh`: the command-line tool, as a library so that `cargo xtask train` can be a thin
//! alias of `quadmesh train`. This crate is the only one that parses argv (with clap).
//!
//! ```text
//! quadmesh check FILE|DIR...      validate meshes, print V/E/F, boundary, genus, components
//! quadmesh features FILE|DIR...   per-channel min/mean/max of the edge features
//! quadmesh convert IN OUT [--target-edges N] [--method split|pair] [--quadric W] [--labels FILE]
//! quadmesh train [ARGS] | eval MODEL DATA [--tta K] | predict MODEL MESH... [--tta K]
//! quadmesh resplit DATA OUT --train N [--seed S] [--copy]   a seeded re-split
//! quadmesh completions SHELL      a completion script for bash, zsh, fish, elvish, powershell
//! ```
//!
//! Usage errors (clap's included) exit with status 2; `--help` and `--version` with 0. No
//! write to standard output panics: see [`out`] for the statuses of a closed pipe (141) and
//! of a full disk (1, one line on standard error).

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, CommandFactory, FromArgMatches, Subcommand};

mod cmd_check;
mod cmd_convert;
mod cmd_features;
mod cmd_ml;
mod cmd_resplit;
pub mod convert_tree;
pub mod out;
mod walk;

pub use cmd_check::check_to;
pub use cmd_convert::ConvertCmd;
pub use cmd_ml::{EvalCmd, PredictCmd, TrainCmd, TtaArgs};
pub use cmd_resplit::ResplitCmd;

use out::{CmdResult, Out};

/// Every help text starts with its usage line, `usage: quadmesh ...`.
const HELP_TEMPLATE: &str = "usage: {usage}\n\n{about-with-newline}\n{all-args}{after-help}";

/// The `quadmesh` command line.
#[derive(Debug, clap::Parser)]
#[command(
    name = "quadmesh",
    version,
    about = "Pure-quad meshes: validate, inspect and convert them; train, evaluate and apply \
             QuadMeshCNN models",
    subcommand_required = true,
    arg_required_else_help = true
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
    /// Read limits for every mesh this command reads.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The read limits of every mesh a command reads (quadmesh-core's `ReadLimits`): the
/// defaults, then the environment variables `QUADMESH_MAX_MESH_BYTES` and
/// `QUADMESH_MAX_MESH_ELEMENTS`, then these options.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Args)]
pub struct LimitArgs {
    /// Largest mesh text to read, counted after decompression, and longest line (a count,
    /// K/M/G/T allowed; default 1G, or QUADMESH_MAX_MESH_BYTES)
    #[arg(long, global = true, value_name = "N", value_parser = count)]
    pub max_mesh_bytes: Option<u64>,
    /// Most vertices, faces and corners of one face a mesh may have (a count, K/M/G/T
    /// allowed; default 50M vertices or faces and 1M corners, or QUADMESH_MAX_MESH_ELEMENTS)
    #[arg(long, global = true, value_name = "N", value_parser = count)]
    pub max_mesh_elements: Option<u64>,
}

impl LimitArgs {
    /// Makes these limits, over the environment's, those of every reader of this process.
    ///
    /// # Errors
    /// A malformed environment variable (`MeshError::BadLimitSetting`).
    pub fn apply(self) -> Result<(), quadmesh_core::MeshError> {
        let mut limits = quadmesh_core::ReadLimits::from_env()?;
        if let Some(n) = self.max_mesh_bytes {
            limits = limits.with_max_bytes(n);
        }
        if let Some(n) = self.max_mesh_elements {
            limits = limits.with_max_elements(n);
        }
        quadmesh_core::ReadLimits::set_process_default(Some(limits));
        Ok(())
    }
}

fn count(text: &str) -> Result<u64, String> {
    quadmesh_core::ReadLimits::parse_count(text)
        .ok_or_else(|| "expected a count: digits with an optional K, M, G or T".to_owned())
}

/// Mesh files and folders (a folder stands for every mesh file under it).
#[derive(Debug, Clone, PartialEq, Eq, Args)]
pub struct PathsArgs {
    /// Mesh files (.obj, .off, .obj.gz, .off.gz) or folders (every mesh file under them,
    /// recursively, sorted by path)
    #[arg(value_name = "FILE|DIR", required = true)]
    pub paths: Vec<PathBuf>,
}

/// The subcommands of `quadmesh`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate mesh files and print V/E/F, boundary edges, genus and components; exit 1 if
    /// any is invalid
    Check(PathsArgs),
    /// Per-channel min/mean/max of the edge features the network sees, and the number of
    /// boundary edges
    Features(PathsArgs),
    /// Triangle/polygon meshes (a file, or a <class>/... or {train,test}/ folder) to
    /// pure-quad meshes, optionally simplified to about N edges; segmentation labels carried
    /// (MeshCNN's seg/ layout, or label files beside the meshes)
    Convert(ConvertCmd),
    /// Train a classifier or segmenter (`cargo xtask train` is the same command)
    Train(TrainCmd),
    /// Loss and confusion matrix of a trained model on a data folder's test split
    Eval(EvalCmd),
    /// Class and probabilities per mesh; a segmenter writes a PLY with per-face colours and a
    /// .fseg label file per mesh (into --out DIR, else next to the mesh)
    Predict(PredictCmd),
    /// A seeded re-split of a data set: N meshes per class for training, the rest for test
    /// (the SHREC'11 "split 10"), as links (or copies) and a split.tsv
    Resplit(ResplitCmd),
    /// Print a shell completion script (e.g. `quadmesh completions bash > quadmesh.bash`)
    Completions {
        /// The shell
        #[arg(value_name = "SHELL")]
        shell: clap_complete::Shell,
    },
}

/// The clap command of `quadmesh`, with the help layout of every subcommand.
pub fn command() -> clap::Command {
    Cli::command()
        .help_template(HELP_TEMPLATE)
        .mut_subcommands(|s| s.help_template(HELP_TEMPLATE))
}

/// Runs `quadmesh` with `args` (the program name first, as in `std::env::args_os`) and
/// returns its exit status.
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let mut out = Out::stdout();
    let result = dispatch(args, &mut out);
    out::finish(result, &mut out)
}

fn dispatch<I, T>(args: I, out: &mut Out) -> CmdResult
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let matches = match command().try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => return clap_error(&e, out),
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => return clap_error(&e, out),
    };
    if let Err(e) = cli.limits.apply() {
        out::err_line(format_args!("error: {e}"));
        return Ok(ExitCode::FAILURE);
    }
    match cli.command {
        Command::Check(a) => cmd_check::run(&a.paths, out),
        Command::Features(a) => cmd_features::run(&a.paths, out),
        Command::Convert(a) => cmd_convert::run(&a, out),
        Command::Train(a) => {
            cmd_ml::run_train(&a.to_args(matches.subcommand_matches("train")), out)
        }
        Command::Eval(a) => cmd_ml::run_eval(&a, out),
        Command::Predict(a) => cmd_ml::run_predict(&a, out),
        Command::Resplit(a) => cmd_resplit::run(&a, out),
        Command::Completions { shell } => {
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut command(), "quadmesh", &mut script);
            out.bytes(&script)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Runs the train command with `args` (the arguments after `train`), `bin_name` naming it in
/// usage texts (`cargo xtask train`). Relative paths are taken from the current folder.
pub fn run_train<I, T>(bin_name: &str, args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let mut out = Out::stdout();
    let cmd = TrainCmd::command()
        .name("train")
        .bin_name(bin_name.to_owned())
        .help_template(HELP_TEMPLATE);
    let argv = std::iter::once(OsString::from(bin_name)).chain(args.into_iter().map(Into::into));
    let result = match cmd
        .try_get_matches_from(argv)
        .and_then(|m| TrainCmd::from_arg_matches(&m).map(|a| a.to_args(Some(&m))))
    {
        Ok(a) => cmd_ml::run_train(&a, &mut out),
        Err(e) => clap_error(&e, &mut out),
    };
    out::finish(result, &mut out)
}

/// Writes a clap error (standard error) or help text (standard output); its status is 2
/// for a usage error, 0 for `--help` and `--version`.
fn clap_error(e: &clap::Error, out: &mut Out) -> CmdResult {
    let text = e.render().to_string();
    if e.use_stderr() {
        out::err_text(&text);
    } else {
        out.bytes(text.as_bytes())?;
    }
    Ok(ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadmesh_ops::quadrangulate::Method;
    use quadmesh_train::Task;

    fn parse(args: &[&str]) -> Result<Command, clap::Error> {
        let argv = std::iter::once("quadmesh").chain(args.iter().copied());
        let m = command().try_get_matches_from(argv)?;
        Cli::from_arg_matches(&m).map(|c| c.command)
    }

    fn convert(
        args: &[&str],
    ) -> Result<(String, String, Method, Option<usize>), clap::error::ErrorKind> {
        let mut all = vec!["convert"];
        all.extend_from_slice(args);
        match parse(&all).map_err(|e| e.kind())? {
            Command::Convert(c) => Ok((
                c.input.display().to_string(),
                c.output.display().to_string(),
                c.method,
                c.target_edges,
            )),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn convert_arguments() {
        use clap::error::ErrorKind as K;
        let ok = |i: &str, o: &str, m, t| Ok((i.to_owned(), o.to_owned(), m, t));
        assert_eq!(
            convert(&["a.off", "b.obj"]),
            ok("a.off", "b.obj", Method::Pair, None)
        );
        assert_eq!(
            convert(&["a", "--target-edges", "1800", "b", "--method", "split"]),
            ok("a", "b", Method::Split, Some(1800))
        );
        assert_eq!(convert(&["a"]), Err(K::MissingRequiredArgument));
        assert_eq!(convert(&["a", "b", "c"]), Err(K::UnknownArgument));
        assert_eq!(convert(&["a", "b", "--target-edges"]), Err(K::InvalidValue));
        assert_eq!(
            convert(&["a", "b", "--target-edges", "0"]),
            Err(K::ValueValidation)
        );
        assert_eq!(
            convert(&["a", "b", "--method", "x"]),
            Err(K::ValueValidation)
        );
        assert_eq!(convert(&["a", "b", "--fast"]), Err(K::UnknownArgument));
    }

    #[test]
    fn convert_quadric_argument() {
        use clap::error::ErrorKind as K;
        let quadric = |extra: &[&str]| {
            let mut all = vec!["convert", "a", "b", "--target-edges", "900"];
            all.extend_from_slice(extra);
            match parse(&all).map_err(|e| e.kind())? {
                Command::Convert(c) => Ok(c.options().quadric),
                other => panic!("{other:?}"),
            }
        };
        assert_eq!(quadric(&[]), Ok(0.0));
        assert_eq!(quadric(&["--quadric", "3"]), Ok(3.0));
        assert_eq!(quadric(&["--quadric", "0.5"]), Ok(0.5));
        // Without a target there is nothing to simplify: refused, not ignored.
        assert_eq!(
            parse(&["convert", "a", "b", "--quadric", "3"])
                .map_err(|e| e.kind())
                .err(),
            Some(K::MissingRequiredArgument)
        );
        for bad in ["-1", "inf", "NaN", "x"] {
            assert_eq!(
                quadric(&["--quadric", bad]),
                Err(K::ValueValidation),
                "{bad}"
            );
        }
    }

    #[test]
    fn convert_label_arguments() {
        let argv = [
            "convert",
            "a.obj",
            "b.obj",
            "--labels",
            "seg/a.eseg",
            "--num-labels",
            "4",
        ];
        match parse(&argv).expect("parse") {
            Command::Convert(c) => {
                assert_eq!(c.labels, Some(PathBuf::from("seg/a.eseg")));
                assert_eq!(c.num_labels, Some(4));
            }
            other => panic!("{other:?}"),
        }
        match parse(&["convert", "a", "b"]).expect("parse") {
            Command::Convert(c) => assert_eq!((c.labels, c.num_labels), (None, None)),
            other => panic!("{other:?}"),
        }
        for bad in ["0", "1025", "x", "-1"] {
            let e = parse(&["convert", "a", "b", "--num-labels", bad]).expect_err(bad);
            assert_eq!(e.exit_code(), 2, "{bad}");
        }
    }

    #[test]
    fn train_arguments_keep_the_order_of_the_overrides() {
        let Command::Train(_) = parse(&["train"]).expect("no arguments") else {
            panic!("not train")
        };
        let argv = [
            "quadmesh",
            "train",
            "--config",
            "c.toml",
            "--data=d",
            "--task",
            "segmentation",
            "--epochs",
            "3",
            "--out",
            "o",
            "--resume",
            "b=2",
            "--set",
            "optim.lr=1e-4",
            "seed=3",
            "--set=a = 1",
            "--skip-bad",
        ];
        let m = command().try_get_matches_from(argv).expect("parse");
        let Command::Train(t) = Cli::from_arg_matches(&m).expect("train").command else {
            panic!("not train")
        };
        let a = t.to_args(m.subcommand_matches("train"));
        assert_eq!(a.config.as_deref(), Some("c.toml".as_ref()));
        assert_eq!(a.data.as_deref(), Some("d".as_ref()));
        assert_eq!(a.task, Some(Task::Segmentation));
        assert_eq!(a.epochs, Some(3));
        assert_eq!(a.out.as_deref(), Some("o".as_ref()));
        assert!(a.resume && a.skip_bad);
        let kv = |k: &str, v: &str| (k.to_owned(), v.to_owned());
        assert_eq!(
            a.overrides,
            [
                kv("b", "2"),
                kv("optim.lr", "1e-4"),
                kv("seed", "3"),
                kv("a", "1")
            ]
        );
        for bad in [
            &["--epochs", "x"][..],
            &["--bogus"],
            &["--out"],
            &["--task", "cut"],
            &["--set", "novalue"],
            &["word"],
        ] {
            let mut argv = vec!["train"];
            argv.extend_from_slice(bad);
            let e = parse(&argv).expect_err("a usage error");
            assert_eq!(e.exit_code(), 2, "{bad:?}");
        }
        let a = TrainCmd::default().to_args(None);
        assert_eq!(a, quadmesh_train::TrainArgs::default());
    }

    #[test]
    fn eval_and_predict_arguments() {
        match parse(&["eval", "m", "d", "--tta=3", "--tta-seed", "7"]).expect("eval") {
            Command::Eval(e) => {
                assert_eq!((e.tta.tta, e.tta.tta_seed), (3, Some(7)));
                assert_eq!(e.tta.options().seed, 7);
            }
            other => panic!("{other:?}"),
        }
        match parse(&["predict", "m", "a.obj", "--tta", "2", "b.obj"]).expect("predict") {
            Command::Predict(p) => {
                assert_eq!(p.meshes, [PathBuf::from("a.obj"), PathBuf::from("b.obj")]);
                assert_eq!(
                    p.tta.options().seed,
                    quadmesh_train::EvalOptions::default().seed
                );
            }
            other => panic!("{other:?}"),
        }
        for bad in [
            &["eval", "m"][..],
            &["predict", "m"],
            &["predict", "m", "x.obj", "--tta=-1"],
            &["eval", "m", "d", "--tta-seed", "1.5"],
        ] {
            assert_eq!(
                parse(bad).expect_err("usage error").exit_code(),
                2,
                "{bad:?}"
            );
        }
    }

    #[test]
    fn every_subcommand_has_a_help_starting_with_its_usage() {
        for sub in command().get_subcommands() {
            let mut sub = sub.clone();
            let help = sub.render_help().to_string();
            assert!(help.starts_with("usage: "), "{}: {help}", sub.get_name());
        }
    }
}
