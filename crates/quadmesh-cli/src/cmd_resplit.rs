//! `quadmesh resplit`: a seeded re-split of a `<class>/{train,test}` data set
//! (quadmesh-train's [`quadmesh_train::resplit`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use quadmesh_train::{ResplitOptions, resplit};

use crate::out::{CmdResult, Out, err_line};

/// The arguments of `quadmesh resplit`.
#[derive(Debug, Clone, PartialEq, Eq, Args)]
pub struct ResplitCmd {
    /// The data set (`<class>/{train,test}/` mesh files)
    #[arg(value_name = "DATA_DIR")]
    pub data: PathBuf,
    /// The new data set's folder (must be new or empty)
    #[arg(value_name = "OUT_DIR")]
    pub out: PathBuf,
    /// Meshes per class in the new train split (the rest are test)
    #[arg(long, value_name = "N")]
    pub train: usize,
    /// Seed of the draw (the same seed gives the same split on every machine)
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Copy the files instead of linking them
    #[arg(long)]
    pub copy: bool,
}

/// Runs `quadmesh resplit`.
pub fn run(args: &ResplitCmd, out: &mut Out) -> CmdResult {
    let options = ResplitOptions {
        train: args.train,
        seed: args.seed,
        copy: args.copy,
    };
    match resplit(&args.data, &args.out, &options) {
        Ok(r) => {
            out.line(format_args!(
                "{} classes: {} train and {} test meshes in {} (split.tsv lists them)",
                r.classes,
                r.train,
                r.test,
                args.out.display()
            ))?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            Ok(ExitCode::FAILURE)
        }
    }
}
