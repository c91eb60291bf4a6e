//! The arguments of a training run. Parsing them from argv is quadmesh-cli's job (the only
//! crate that parses argv); this is what the parsed flags mean.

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

impl TrainArgs {
    /// The configuration these arguments describe: the config file (or, for `--resume`, the
    /// run folder's `config.toml`, else the quick preset), then `--data`, `--task`, `--epochs`, `--out`, `--skip-bad`, then the overrides in
    /// order.
    ///
    /// # Errors
    /// The errors of [`TrainConfig::load`], [`TrainConfig::set`] and
    /// [`TrainConfig::validate`].
    pub fn resolve(&self) -> Result<TrainConfig, TrainError> {
        let load = |path: &std::path::Path| {
            TrainConfig::load(path)
                .map(|c| (c, path.display().to_string()))
                .map_err(|e| in_origin(e, path.display().to_string()))
        };
        let (mut c, mut origin) = match &self.config {
            Some(p) => load(p)?,
            // A resumed run continues the configuration saved in its run folder.
            None if self.resume => {
                let out = self.out.clone().unwrap_or(TrainConfig::quick().run.out);
                load(&crate::RunDir::new(out).config_path())?
            }
            None => (TrainConfig::quick(), "the quick preset".to_owned()),
        };
        let changed = self.data.is_some()
            || self.task.is_some()
            || self.epochs.is_some()
            || self.skip_bad
            || !self.overrides.is_empty();
        if changed {
            origin.push_str(" with the command line's options");
        }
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
        c.validate().map_err(|e| in_origin(e, origin))?;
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

/// [`TrainError::InvalidConfig`] as [`TrainError::InvalidConfigIn`] naming `origin`; other
/// errors as they are.
pub(crate) fn in_origin(e: TrainError, origin: String) -> TrainError {
    match e {
        TrainError::InvalidConfig { field, reason } => TrainError::InvalidConfigIn {
            origin,
            field,
            reason,
        },
        other => other,
    }
}
