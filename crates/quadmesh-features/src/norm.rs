//! Per-channel normalisation statistics: accumulate over a data set, save
//! next to a model, apply as `(x - mean) / std`.

use std::fmt;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::edges::EdgeData;
use crate::{FEATURE_NAMES, NUM_FEATURES};

/// Smallest standard deviation used: a channel that is constant over the
/// training set (every edge of a flat grid has dihedral exactly pi) gets
/// this instead of 0, so that applying the statistics stays finite. The
/// features are dimensionless angles and ratios of order 1, so `1e-4` is far
/// below any real spread.
pub const STD_FLOOR: f32 = 1e-4;

/// The conventional file name for statistics saved next to a model.
pub const STATS_FILE_NAME: &str = "norm_stats.json";

/// Version written in the JSON file; [`NormStats::from_json`] accepts only it.
pub const STATS_FORMAT_VERSION: u32 = 1;

const STATS_FORMAT_NAME: &str = "quadmesh-norm-stats";

/// Where statistics were read from, for error messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StatsOrigin(pub Option<PathBuf>);

impl fmt::Display for StatsOrigin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Some(p) => write!(f, "{}", p.display()),
            None => f.write_str("<json text>"),
        }
    }
}

/// What is wrong with a statistics file whose JSON parsed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StatsProblem {
    /// The `format` field is not `quadmesh-norm-stats`.
    #[error("not a quadmesh normalisation file (format {found:?})")]
    WrongFormat {
        /// The format name found.
        found: String,
    },
    /// A version this code does not read.
    #[error("unsupported version {found} (expected {STATS_FORMAT_VERSION})")]
    UnsupportedVersion {
        /// The version found.
        found: u32,
    },
    /// `mean` or `std` does not have 7 entries.
    #[error("{field} has {found} channels, expected {NUM_FEATURES}")]
    ChannelCount {
        /// `"mean"` or `"std"`.
        field: &'static str,
        /// Number of entries found.
        found: usize,
    },
    /// A non-finite mean or standard deviation.
    #[error("{field}[{channel}] is not finite")]
    NonFinite {
        /// `"mean"` or `"std"`.
        field: &'static str,
        /// The channel index.
        channel: usize,
    },
    /// A standard deviation below [`STD_FLOOR`].
    #[error("std[{channel}] = {value} is below the floor {STD_FLOOR}")]
    StdBelowFloor {
        /// The channel index.
        channel: usize,
        /// The value found.
        value: f32,
    },
}

/// Errors of [`NormStats`] and [`NormAccumulator`].
#[derive(Debug, thiserror::Error)]
pub enum NormError {
    /// The file could not be read.
    #[error("cannot read normalisation statistics {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write normalisation statistics {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not valid JSON of the expected shape.
    #[error("{origin}: invalid normalisation JSON: {source}")]
    Json {
        /// The file, if any.
        origin: StatsOrigin,
        /// The parser's error (with line and column).
        source: serde_json::Error,
    },
    /// The JSON parsed but its values are unusable.
    #[error("{origin}: {problem}")]
    Invalid {
        /// The file, if any.
        origin: StatsOrigin,
        /// What is wrong.
        problem: StatsProblem,
    },
    /// A feature buffer whose length is not a multiple of 7.
    #[error("feature buffer of length {len} is not a whole number of {NUM_FEATURES}-channel rows")]
    Shape {
        /// The buffer length.
        len: usize,
    },
    /// Statistics requested before any row was accumulated.
    #[error("no feature rows were accumulated")]
    Empty,
    /// An accumulated value was not finite (the channel named).
    #[error("channel {channel} accumulated a non-finite value")]
    NonFiniteInput {
        /// The channel index.
        channel: usize,
    },
}

/// Running per-channel mean and variance, in `f64`.
///
/// Each added block of rows is reduced with a two-pass mean and sum of
/// squared deviations and merged with Chan et al.'s parallel form of
/// Welford's update, so blocks (meshes) can be accumulated in any order or in
/// parallel ([`NormAccumulator::merge`]). Pass only real rows: an
/// [`EdgeData`] holds exactly one row per edge, so padding added later for
/// batching never enters the statistics (the original included it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NormAccumulator {
    count: u64,
    mean: [f64; NUM_FEATURES],
    m2: [f64; NUM_FEATURES],
}

impl NormAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of rows accumulated.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Add `rows.len() / 7` feature rows (row-major).
    ///
    /// # Errors
    /// [`NormError::Shape`] if the length is not a multiple of 7 (nothing is
    /// added then).
    pub fn add_rows(&mut self, rows: &[f32]) -> Result<(), NormError> {
        let (chunks, rest) = rows.as_chunks::<NUM_FEATURES>();
        if !rest.is_empty() {
            return Err(NormError::Shape { len: rows.len() });
        }
        if chunks.is_empty() {
            return Ok(());
        }
        let n = chunks.len() as f64;
        let mut mean = [0f64; NUM_FEATURES];
        for row in chunks {
            for k in 0..NUM_FEATURES {
                mean[k] += f64::from(row[k]);
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut m2 = [0f64; NUM_FEATURES];
        for row in chunks {
            for k in 0..NUM_FEATURES {
                let d = f64::from(row[k]) - mean[k];
                m2[k] += d * d;
            }
        }
        self.merge(&NormAccumulator {
            count: chunks.len() as u64,
            mean,
            m2,
        });
        Ok(())
    }

    /// Add every edge of one mesh.
    ///
    /// # Errors
    /// [`NormError::Shape`] if `data.features` was altered to a length that
    /// is not a multiple of 7.
    pub fn add(&mut self, data: &EdgeData) -> Result<(), NormError> {
        self.add_rows(&data.features)
    }

    /// Combine with another accumulator (as if its rows had been added here).
    pub fn merge(&mut self, other: &NormAccumulator) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = other.clone();
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        for k in 0..NUM_FEATURES {
            let delta = other.mean[k] - self.mean[k];
            self.mean[k] += delta * nb / n;
            self.m2[k] += other.m2[k] + delta * delta * na * nb / n;
        }
        self.count += other.count;
    }

    /// The statistics: mean and population standard deviation per channel,
    /// the deviation floored at [`STD_FLOOR`].
    ///
    /// # Errors
    /// [`NormError::Empty`] if nothing was added, [`NormError::NonFiniteInput`]
    /// if some input was NaN or infinite.
    pub fn finish(&self) -> Result<NormStats, NormError> {
        if self.count == 0 {
            return Err(NormError::Empty);
        }
        let n = self.count as f64;
        let mut mean = [0f32; NUM_FEATURES];
        let mut std = [0f32; NUM_FEATURES];
        for k in 0..NUM_FEATURES {
            let s = (self.m2[k] / n).max(0.0).sqrt();
            if !self.mean[k].is_finite() || !s.is_finite() {
                return Err(NormError::NonFiniteInput { channel: k });
            }
            mean[k] = self.mean[k] as f32;
            std[k] = (s as f32).max(STD_FLOOR);
        }
        Ok(NormStats {
            mean,
            std,
            count: self.count,
        })
    }
}

/// Per-channel normalisation `(x - mean) / std` of the 7 edge features.
///
/// With serde it (de)serialises as the same object [`NormStats::to_json`] writes, and
/// deserialising validates it as [`NormStats::from_json`] does (7 finite entries, each std at
/// least [`STD_FLOOR`]), so statistics embedded in another file (a model's metadata) are
/// checked on reading too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StatsFile", into = "StatsFile")]
pub struct NormStats {
    /// Mean of each channel over the training edges.
    pub mean: [f32; NUM_FEATURES],
    /// Population standard deviation of each channel, at least [`STD_FLOOR`].
    pub std: [f32; NUM_FEATURES],
    /// Number of edges the statistics were computed from.
    pub count: u64,
}

#[derive(Clone, Serialize, Deserialize)]
struct StatsFile {
    format: String,
    version: u32,
    channels: Vec<String>,
    count: u64,
    mean: Vec<f32>,
    std: Vec<f32>,
}

impl From<NormStats> for StatsFile {
    fn from(stats: NormStats) -> Self {
        StatsFile {
            format: STATS_FORMAT_NAME.to_owned(),
            version: STATS_FORMAT_VERSION,
            channels: FEATURE_NAMES.iter().map(|s| (*s).to_owned()).collect(),
            count: stats.count,
            mean: stats.mean.to_vec(),
            std: stats.std.to_vec(),
        }
    }
}

impl TryFrom<StatsFile> for NormStats {
    type Error = StatsProblem;

    fn try_from(file: StatsFile) -> Result<Self, StatsProblem> {
        Self::validate(file)
    }
}

impl NormStats {
    /// Statistics that change nothing (mean 0, std 1).
    pub fn identity() -> Self {
        NormStats {
            mean: [0.0; NUM_FEATURES],
            std: [1.0; NUM_FEATURES],
            count: 0,
        }
    }

    /// Statistics over the edges of many meshes (accumulated in parallel).
    ///
    /// # Errors
    /// As [`NormAccumulator::add`] and [`NormAccumulator::finish`].
    pub fn from_edge_data(data: &[EdgeData]) -> Result<Self, NormError> {
        let acc = data
            .par_iter()
            .try_fold(NormAccumulator::new, |mut acc, d| {
                acc.add(d)?;
                Ok::<_, NormError>(acc)
            })
            .try_reduce(NormAccumulator::new, |mut a, b| {
                a.merge(&b);
                Ok(a)
            })?;
        acc.finish()
    }

    /// Normalise feature rows in place: channel `k` becomes
    /// `(x - mean[k]) / max(std[k], STD_FLOOR)`.
    ///
    /// # Errors
    /// [`NormError::Shape`] if the length is not a multiple of 7 (nothing is
    /// changed then).
    pub fn apply(&self, features: &mut [f32]) -> Result<(), NormError> {
        let len = features.len();
        let (rows, rest) = features.as_chunks_mut::<NUM_FEATURES>();
        if !rest.is_empty() {
            return Err(NormError::Shape { len });
        }
        let inv: [f32; NUM_FEATURES] = std::array::from_fn(|k| 1.0 / self.std[k].max(STD_FLOOR));
        for row in rows {
            for k in 0..NUM_FEATURES {
                row[k] = (row[k] - self.mean[k]) * inv[k];
            }
        }
        Ok(())
    }

    /// The statistics as pretty JSON (format `quadmesh-norm-stats`, version
    /// [`STATS_FORMAT_VERSION`], channel names for readers).
    pub fn to_json(&self) -> String {
        let file = StatsFile::from(self.clone());
        // Serialising plain numbers and strings into a String cannot fail;
        // non-finite floats would become `null` and be refused on reading.
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Parse statistics written by [`NormStats::to_json`].
    ///
    /// # Errors
    /// [`NormError::Json`] for malformed JSON, [`NormError::Invalid`] for a
    /// wrong format name or version, a channel count other than 7, a
    /// non-finite value or a std below [`STD_FLOOR`].
    pub fn from_json(text: &str) -> Result<Self, NormError> {
        Self::parse(text, StatsOrigin(None))
    }

    /// Write [`NormStats::to_json`] to `path`.
    ///
    /// # Errors
    /// [`NormError::Write`] naming the path.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), NormError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json()).map_err(|source| NormError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Read statistics saved by [`NormStats::save`].
    ///
    /// # Errors
    /// [`NormError::Read`] naming the path, or the errors of
    /// [`NormStats::from_json`] with the path as origin.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, NormError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| NormError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, StatsOrigin(Some(path.to_path_buf())))
    }

    fn parse(text: &str, origin: StatsOrigin) -> Result<Self, NormError> {
        let file: StatsFile = match serde_json::from_str(text) {
            Ok(f) => f,
            Err(source) => return Err(NormError::Json { origin, source }),
        };
        match Self::validate(file) {
            Ok(s) => Ok(s),
            Err(problem) => Err(NormError::Invalid { origin, problem }),
        }
    }

    fn validate(file: StatsFile) -> Result<Self, StatsProblem> {
        if file.format != STATS_FORMAT_NAME {
            return Err(StatsProblem::WrongFormat { found: file.format });
        }
        if file.version != STATS_FORMAT_VERSION {
            return Err(StatsProblem::UnsupportedVersion {
                found: file.version,
            });
        }
        let fixed = |field: &'static str, v: &[f32]| -> Result<[f32; NUM_FEATURES], StatsProblem> {
            let arr: [f32; NUM_FEATURES] =
                v.try_into().map_err(|_| StatsProblem::ChannelCount {
                    field,
                    found: v.len(),
                })?;
            if let Some(channel) = arr.iter().position(|x| !x.is_finite()) {
                return Err(StatsProblem::NonFinite { field, channel });
            }
            Ok(arr)
        };
        let mean = fixed("mean", &file.mean)?;
        let std = fixed("std", &file.std)?;
        if let Some(channel) = std.iter().position(|&s| s < STD_FLOOR) {
            return Err(StatsProblem::StdBelowFloor {
                channel,
                value: std[channel],
            });
        }
        Ok(NormStats {
            mean,
            std,
            count: file.count,
        })
    }
}
