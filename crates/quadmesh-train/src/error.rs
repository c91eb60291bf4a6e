//! The one error type of this crate.

use std::path::PathBuf;

use quadmesh_core::MeshError;
use quadmesh_nn::NnError;

/// A split of the dataset (`train/` or `test/`; the one type of the workspace, from
/// quadmesh-core's data-set layout).
pub use quadmesh_core::Split;

/// Everything that can go wrong loading data, training, evaluating or predicting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A file or folder could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A file or folder could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A mesh could not be loaded (not pure quad, non-manifold, parse error, ...).
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A mesh that is not pure-quad could not be converted for the model
    /// ([`crate::input::read_for_model`]).
    #[error("{}: converting it to pure quads for the model failed: {source}", path.display())]
    Convert {
        /// The mesh file.
        path: PathBuf,
        /// The conversion's error.
        source: Box<quadmesh_ops::quadrangulate::ConvertError>,
    },
    /// A mesh could not be re-tessellated to the model's canonical edge count
    /// ([`crate::augment::canonicalise`]).
    #[error("{}: re-tessellating it to the model's {edges} canonical edges failed: {source}", path.display())]
    Canonicalise {
        /// The mesh file.
        path: PathBuf,
        /// The model's `model.canonical_edges`.
        edges: usize,
        /// The split's or the simplification's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A label, cover or sidecar file of a converted labelled mesh cannot be read or does
    /// not match its mesh ([`crate::transfer`]).
    #[error("{message}")]
    Labels {
        /// The file.
        path: PathBuf,
        /// The one-line message, naming the file.
        message: String,
    },
    /// The dataset root holds no class folder.
    #[error("{}: no class folders (expected <root>/<class>/{{train,test}}/*.obj)", root.display())]
    NoClasses {
        /// The dataset root.
        root: PathBuf,
    },
    /// A data set without classes (`<root>/{train,test}/*.obj` directly) given for
    /// classification, which needs class folders.
    #[error(
        "{}: holds train/ and test/ directly, a data set without classes: it can be used for \
         segmentation (--task segmentation), classification needs <root>/<class>/{{train,test}}/",
        root.display()
    )]
    ClasslessClassification {
        /// The dataset root.
        root: PathBuf,
    },
    /// A class folder lacks a split folder.
    #[error("{}: class `{class}` has no `{split}` folder", path.display())]
    MissingSplit {
        /// The class folder.
        path: PathBuf,
        /// The class.
        class: String,
        /// The missing split.
        split: Split,
    },
    /// A split folder of a class holds no mesh file.
    #[error("{}: class `{class}` has no {split} meshes (.obj, .off, .obj.gz, .off.gz)", path.display())]
    EmptyClass {
        /// The split folder.
        path: PathBuf,
        /// The class.
        class: String,
        /// The split.
        split: Split,
    },
    /// With `skip_bad`, every mesh of a class's split was bad.
    #[error("{}: class `{class}` has no good {split} meshes (all {skipped} skipped as bad)", path.display())]
    NoGoodMeshes {
        /// The split folder.
        path: PathBuf,
        /// The class.
        class: String,
        /// The split.
        split: Split,
        /// Files skipped there.
        skipped: usize,
    },
    /// A segmentation mesh has no label file next to it.
    #[error("{}: no segmentation labels (expected {} or {})", mesh.display(), eseg.display(), fseg.display())]
    MissingLabels {
        /// The mesh file.
        mesh: PathBuf,
        /// The per-edge label file looked for.
        eseg: PathBuf,
        /// The per-face label file looked for.
        fseg: PathBuf,
    },
    /// A label that is not a non-negative integer.
    #[error("{}:{line}: `{token}` is not a label (a non-negative integer)", path.display())]
    BadLabel {
        /// The label file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The token (at most 40 characters).
        token: String,
    },
    /// A label above [`crate::dataset::MAX_LABEL`].
    #[error("{}:{line}: label {label} is too large (labels are 0 to {max})", path.display())]
    LabelTooLarge {
        /// The label file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The label.
        label: u32,
        /// The largest label allowed.
        max: u32,
    },
    /// A label of the data that the model has no output for (evaluating a segmenter on
    /// data with more parts than it was trained on).
    #[error("{}: label {label} is beyond the model's {parts} parts", path.display())]
    LabelOutOfRange {
        /// The label (or mesh) file.
        path: PathBuf,
        /// The label.
        label: u32,
        /// Parts the model predicts.
        parts: usize,
    },
    /// A label file with the wrong number of labels.
    #[error("{}: {found} labels, but the mesh has {expected} {what}", path.display())]
    LabelCount {
        /// The label file.
        path: PathBuf,
        /// `edges` or `faces`.
        what: &'static str,
        /// Elements of the mesh.
        expected: usize,
        /// Labels in the file.
        found: usize,
    },
    /// The config file is not valid TOML or has unknown or ill-typed keys (one line: the
    /// position and the parser's message, without its source excerpt).
    #[error("{}: {}", path.display(), toml_one_line(source))]
    ConfigParse {
        /// The config file (or `<command line>`).
        path: PathBuf,
        /// The parser's error, with line and column.
        source: Box<toml::de::Error>,
    },
    /// A configuration file's `[model]` names a key that is not a model key.
    #[error("{}: unknown field `{key}` in [model], expected one of {known}", path.display())]
    UnknownModelKey {
        /// The configuration file.
        path: PathBuf,
        /// The key.
        key: String,
        /// The keys of `[model]`.
        known: String,
    },
    /// An override names a key that is not in the config.
    #[error("unknown config key `{key}` (keys look like `optim.lr` or `seed`)")]
    UnknownKey {
        /// The key.
        key: String,
    },
    /// A config value out of range or inconsistent with another, in the configuration
    /// `origin` describes (its file, and whether command-line options changed it).
    #[error("{origin}: invalid config: {field}: {reason}")]
    InvalidConfigIn {
        /// Where the configuration came from (`configs/x.toml with command-line options`).
        origin: String,
        /// The offending field.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A config value out of range or inconsistent with another.
    #[error("invalid config: {field}: {reason}")]
    InvalidConfig {
        /// The offending field.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A command-line argument is wrong.
    #[error("argument `{arg}`: {reason}")]
    Args {
        /// The argument.
        arg: String,
        /// Why.
        reason: &'static str,
    },
    /// Feature statistics could not be computed or applied (no edges, a non-finite feature).
    #[error("feature statistics: {0}")]
    Stats(#[from] quadmesh_features::NormError),
    /// Building or running the network failed.
    #[error(transparent)]
    Nn(#[from] NnError),
    /// A model or optimizer file could not be saved or loaded.
    #[error("{}: {source}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// Burn's error.
        source: burn::store::RecordError,
    },
    /// A JSON file of a run folder is malformed.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// A re-split's output folder is not empty.
    #[error("{}: not empty; a re-split writes a new folder", path.display())]
    OutNotEmpty {
        /// The folder.
        path: PathBuf,
    },
    /// A class has too few meshes for the re-split asked for.
    #[error("class `{class}` has {found} meshes; a re-split with {train} per class for training needs at least {}", train + 1)]
    ResplitTooFew {
        /// The class.
        class: String,
        /// Its meshes (both splits).
        found: usize,
        /// Meshes asked for in the new train split.
        train: usize,
    },
    /// Two meshes of one class have the same file name (one in each split), so a re-split
    /// could not keep both.
    #[error("class `{class}`: {} and {} have the same file name; rename one to re-split", first.display(), second.display())]
    ResplitCollision {
        /// The class.
        class: String,
        /// One file.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// The output folder already holds a run.
    #[error("{}: already holds a run; pass --resume to continue it or choose another --out", path.display())]
    RunExists {
        /// The run folder.
        path: PathBuf,
    },
    /// Another training holds the run folder's lock (`.lock`): it is being written.
    #[error("{}: another training is writing this run folder (it holds {}/.lock); wait for it to end or choose another --out", path.display(), path.display())]
    RunLocked {
        /// The run folder.
        path: PathBuf,
    },
    /// The config given to `--resume` differs from the run's (see
    /// [`crate::TrainConfig::resume_conflict`]).
    #[error("{}: the run was started with another configuration (`{key}` differs); resume without --config/overrides or start a new run", path.display())]
    ConfigMismatch {
        /// The run folder.
        path: PathBuf,
        /// The first key that differs.
        key: &'static str,
    },
    /// A class folder of the data that the model has no class of.
    #[error("{}: class `{class}` is not one of the model's classes ({known})", path.display())]
    UnknownClass {
        /// The class folder.
        path: PathBuf,
        /// Its name.
        class: String,
        /// The model's classes, comma-separated.
        known: String,
    },
    /// More test-time re-tessellations than [`crate::MAX_TTA`].
    #[error(
        "--tta {tta}: at most {max} test-time re-tessellations per mesh (every one is held in memory)"
    )]
    TooManyTta {
        /// The number asked for.
        tta: usize,
        /// The bound.
        max: usize,
    },
    /// A folder that is neither a run folder nor a model folder.
    #[error("{}: not a model folder (expected model.bpk and model.json, or a run folder with best/)", path.display())]
    NotAModel {
        /// The folder.
        path: PathBuf,
    },
    /// The loss became NaN or infinite.
    #[error("epoch {epoch}: training loss is not finite")]
    Diverged {
        /// The epoch (1-based).
        epoch: usize,
    },
}

/// A TOML error as one line: `TOML parse error at line L, column C: MESSAGE` (toml's own
/// display adds the source line and a caret below).
fn toml_one_line(e: &toml::de::Error) -> String {
    let full = e.to_string();
    let message = e.message().trim().replace('\n', "; ");
    match full.lines().next() {
        Some(first) if first.starts_with("TOML parse error") && first != message => {
            format!("{first}: {message}")
        }
        _ => message,
    }
}

impl TrainError {
    pub(crate) fn read(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> TrainError {
        let path = path.into();
        move |source| TrainError::Read { path, source }
    }
    pub(crate) fn write(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> TrainError {
        let path = path.into();
        move |source| TrainError::Write { path, source }
    }
}
