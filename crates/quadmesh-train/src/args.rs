//! Command-line arguments of `train` (hand-rolled; no argument-parser dependency).

use std::path::PathBuf;

use crate::config::{Task, TrainConfig};
use crate::error::TrainError;

/// Arguments of a training run; everything optional falls back to the config file, then to
/// [`TrainConfig::quick`] when no `--config` is given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainArgs {
    /// `--config PATH`: a TOML config (missing keys take the paper's defaults).
    pub config: Option<PathBuf>,
    /// `--data DIR`: dataset root (`data.root`).
    pub data: Option<PathBuf>,
    /// `--task classification|segmentation`.
    pub task: Option<Task>,
    /// `--epochs N`.
    pub epochs: Option<usize>,
    /// `--out DIR`: the run folder (`run.out`).
    pub out: Option<PathBuf>,
    /// `--resume`: continue the run in the run folder from its last checkpoint.
    pub resume: bool,
    /// `--skip-bad`: leave out mesh files that cannot be loaded, reporting each
    /// (`data.skip_bad`).
    pub skip_bad: bool,
    /// `--set key=value` or a bare `key=value`, applied in order after everything else
    /// (e.g. `optim.lr=1e-4`, `model.channels=[16,32]`).
    pub overrides: Vec<(String, String)>,
}

/// Size of the probe file [`TrainArgs::check_output`] writes: about one checkpoint of the
/// quick preset (its model, Adam state and metrics take about 1.4 MB).
pub const PROBE_BYTES: usize = 1 << 20;

/// Usage text of the train arguments.
pub const TRAIN_USAGE: &str = "\
train [--config FILE] [--data DIR] [--task classification|segmentation] [--epochs N]
      [--out DIR] [--resume] [--skip-bad] [--set KEY=VALUE]... [KEY=VALUE]...
  Without --config the quick preset (configs/quick.toml) is used; configs/paper.toml holds
  the paper's values. KEY is a config key such as optim.lr, augment.num_aug, model.channels.
  A mesh file that cannot be loaded stops the run with an error naming it; with --skip-bad
  (data.skip_bad = true) bad files are left out, one line each on stderr, and counted.";

/// Parses train arguments (without the program or subcommand name).
///
/// # Errors
/// [`TrainError::Args`] for an unknown flag, a missing or malformed value, and
/// [`TrainError::Args`] for a bad task name.
pub fn parse_train_args(args: &[String]) -> Result<TrainArgs, TrainError> {
    let mut out = TrainArgs::default();
    let mut it = args.iter();
    let err = |arg: &str, reason| TrainError::Args {
        arg: arg.to_owned(),
        reason,
    };
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_owned())),
            _ => (arg.as_str(), None),
        };
        let mut value = |name: &str| -> Result<String, TrainError> {
            match &inline {
                Some(v) => Ok(v.clone()),
                None => it.next().cloned().ok_or_else(|| err(name, "needs a value")),
            }
        };
        match flag {
            "--config" => out.config = Some(PathBuf::from(value(flag)?)),
            "--data" => out.data = Some(PathBuf::from(value(flag)?)),
            "--out" => out.out = Some(PathBuf::from(value(flag)?)),
            "--task" => out.task = Some(value(flag)?.parse()?),
            "--epochs" => {
                let v = value(flag)?;
                out.epochs = Some(
                    v.parse()
                        .map_err(|_| err(&v, "--epochs needs a whole number"))?,
                );
            }
            "--resume" => out.resume = true,
            "--skip-bad" => out.skip_bad = true,
            "--set" => {
                let v = value(flag)?;
                let (k, val) = v
                    .split_once('=')
                    .ok_or_else(|| err(&v, "--set needs KEY=VALUE"))?;
                out.overrides
                    .push((k.trim().to_owned(), val.trim().to_owned()));
            }
            _ if !arg.starts_with('-') && arg.contains('=') => {
                if let Some((k, v)) = arg.split_once('=') {
                    out.overrides
                        .push((k.trim().to_owned(), v.trim().to_owned()));
                }
            }
            _ => return Err(err(arg, "unknown argument (see `train --help`)")),
        }
    }
    Ok(out)
}

impl TrainArgs {
    /// The configuration these arguments describe: the config file (or, for `--resume`, the
    /// run folder's `config.toml`, else the quick preset), then `--data`, `--task`, `--epochs`, `--out`, `--skip-bad`, then the overrides in
    /// order.
    ///
    /// # Errors
    /// The errors of [`TrainConfig::load`], [`TrainConfig::set`] and
    /// [`TrainConfig::validate`].
    pub fn resolve(&self) -> Result<TrainConfig, TrainError> {
        let mut c = match &self.config {
            Some(p) => TrainConfig::load(p)?,
            // A resumed run continues the configuration saved in its run folder.
            None if self.resume => {
                let out = self.out.clone().unwrap_or(TrainConfig::quick().run.out);
                TrainConfig::load(&crate::RunDir::new(out).config_path())?
            }
            None => TrainConfig::quick(),
        };
        if let Some(d) = &self.data {
            c.data.root.clone_from(d);
        }
        if let Some(t) = self.task {
            c.task = t;
        }
        if let Some(e) = self.epochs {
            c.epochs = e;
        }
        if let Some(o) = &self.out {
            c.run.out.clone_from(o);
        }
        if self.skip_bad {
            c.data.skip_bad = true;
        }
        for (k, v) in &self.overrides {
            c.set(k, v)?;
        }
        c.validate()?;
        Ok(c)
    }

    /// Checks before any work that the run folder can be written: creates it if missing
    /// (except for `--resume`, which needs it to exist) and writes, syncs and removes a
    /// [`PROBE_BYTES`] probe file in it, so that a read-only folder or a (nearly) full disk
    /// is reported at once rather than after preprocessing and the first epoch. Returns the
    /// run folder.
    ///
    /// # Errors
    /// The errors of [`TrainArgs::resolve`]; [`TrainError::Write`] naming the folder.
    pub fn check_output(&self) -> Result<PathBuf, TrainError> {
        let out = self.resolve()?.run.out;
        if self.resume && !out.is_dir() {
            // `train` reports the missing run.
            return Ok(out);
        }
        std::fs::create_dir_all(&out).map_err(|source| TrainError::Write {
            path: out.clone(),
            source,
        })?;
        let probe = out.join(format!(".quadmesh-write-probe{}", std::process::id()));
        let write = || -> std::io::Result<()> {
            use std::io::Write as _;
            let mut f = std::fs::File::create(&probe)?;
            f.write_all(&vec![0u8; PROBE_BYTES])?;
            f.sync_all()
        };
        let result = write();
        let _ = std::fs::remove_file(&probe);
        // Name the folder: the probe file is an internal detail.
        result.map_err(|source| TrainError::Write {
            path: out.clone(),
            source,
        })?;
        Ok(out)
    }
}
