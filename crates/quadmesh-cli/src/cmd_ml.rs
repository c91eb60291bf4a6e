//! `quadmesh train|eval|predict`: the training pipeline of quadmesh-train.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgMatches, Args, Parser};
use quadmesh_core::{Mesh, MeshError, write_atomic};
use quadmesh_train::plot::label_colour;
use quadmesh_train::{
    Device, EvalOptions, ModelMeta, Prediction, Task, TrainArgs, TrainError, default_device,
    eval_with, predict_with, train,
};

use crate::out::{CmdResult, Out, StdoutError, err_line, shown};
use crate::walk::not_regular;

/// What `train --help` says after the flags.
const TRAIN_NOTES: &str = "\
Without --config the quick preset (configs/quick.toml) is used; configs/paper.toml holds the
paper's values. KEY is a config key such as optim.lr, augment.num_aug, model.channels; the
--set and bare KEY=VALUE overrides are applied in the order given, after everything else.
A mesh file that cannot be loaded stops the run with an error naming it; with --skip-bad
(data.skip_bad = true) bad files are left out, one line each on stderr, and counted.";

/// Train a classifier or segmenter (the arguments of `quadmesh train` and `cargo xtask
/// train`; what is not given comes from the config file, else the quick preset)
#[derive(Debug, Clone, Default, PartialEq, Parser)]
#[command(after_help = TRAIN_NOTES)]
pub struct TrainCmd {
    /// A TOML config (missing keys take the paper's defaults)
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Dataset root (`data.root`)
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The task
    #[arg(long, value_name = "classification|segmentation", value_parser = task)]
    pub task: Option<Task>,
    /// Number of epochs
    #[arg(long, value_name = "N")]
    pub epochs: Option<usize>,
    /// The run folder (`run.out`)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue the run in the run folder from its last checkpoint
    #[arg(long)]
    pub resume: bool,
    /// Leave out mesh files that cannot be loaded, reporting each (`data.skip_bad`)
    #[arg(long)]
    pub skip_bad: bool,
    /// Set a config key, e.g. `--set optim.lr=1e-4` or `--set model.channels=[16,32]`
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = key_value)]
    pub set: Vec<(String, String)>,
    /// The same as `--set KEY=VALUE`
    #[arg(value_name = "KEY=VALUE", value_parser = key_value)]
    pub overrides: Vec<(String, String)>,
}

fn task(v: &str) -> Result<Task, String> {
    v.parse().map_err(|e: TrainError| e.to_string())
}

fn key_value(v: &str) -> Result<(String, String), String> {
    let (k, val) = v
        .split_once('=')
        .ok_or_else(|| format!("`{v}`: expected KEY=VALUE"))?;
    Ok((k.trim().to_owned(), val.trim().to_owned()))
}

impl TrainCmd {
    /// The library's arguments. `matches` (the matches of these arguments) gives the order
    /// of the `--set` and bare `KEY=VALUE` overrides among each other; without it the
    /// `--set` ones come first.
    pub fn to_args(&self, matches: Option<&ArgMatches>) -> TrainArgs {
        let mut overrides: Vec<(usize, (String, String))> = Vec::new();
        for (id, values) in [("set", &self.set), ("overrides", &self.overrides)] {
            let at: Vec<usize> = matches
                .and_then(|m| m.indices_of(id))
                .map(Iterator::collect)
                .unwrap_or_default();
            for (k, v) in values.iter().enumerate() {
                let index = at.get(k).copied().unwrap_or(usize::MAX);
                overrides.push((index, v.clone()));
            }
        }
        // A stable sort: without indices the order within each kind is kept.
        overrides.sort_by_key(|(i, _)| *i);
        TrainArgs {
            config: self.config.clone(),
            data: self.data.clone(),
            task: self.task,
            epochs: self.epochs,
            out: self.out.clone(),
            resume: self.resume,
            skip_bad: self.skip_bad,
            overrides: overrides.into_iter().map(|(_, kv)| kv).collect(),
        }
    }
}

/// `quadmesh train`: check the run folder can be written, train, print the summary.
pub fn run_train(args: &TrainArgs, out: &mut Out) -> CmdResult {
    // A read-only or full output folder is reported before preprocessing.
    if let Err(e) = args.check_output() {
        err_line(format_args!("error: {e}"));
        return Ok(ExitCode::FAILURE);
    }
    match args
        .resolve()
        .and_then(|config| train(&config, args.resume, &default_device()))
    {
        Ok(summary) => {
            if let Some(line) = summary.final_line() {
                out.line(line)?;
            }
            out.line(format_args!("run folder: {}", shown(&summary.out)))?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            Ok(ExitCode::FAILURE)
        }
    }
}

/// Test-time re-tessellation flags of `eval` and `predict`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Args)]
pub struct TtaArgs {
    /// Average each mesh's prediction over it and K re-tessellations of it
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub tta: usize,
    /// Seed of the test-time re-tessellations
    #[arg(long = "tta-seed", value_name = "S")]
    pub tta_seed: Option<u64>,
}

impl TtaArgs {
    /// The library's options (the default seed where none is given).
    pub fn options(&self) -> EvalOptions {
        let default = EvalOptions::default();
        EvalOptions {
            tta: self.tta,
            seed: self.tta_seed.unwrap_or(default.seed),
        }
    }
}

/// The arguments of `quadmesh eval`.
#[derive(Debug, Clone, PartialEq, Eq, Args)]
pub struct EvalCmd {
    /// A model folder, or a run folder (its best model)
    #[arg(value_name = "MODEL_OR_RUN_DIR")]
    pub model: PathBuf,
    /// A data set folder (`<class>/{train,test}/...`); its test split is scored
    #[arg(value_name = "DATA_DIR")]
    pub data: PathBuf,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub tta: TtaArgs,
}

/// `quadmesh eval MODEL DATA [--tta K] [--tta-seed S]`: loss and confusion matrix on a data
/// folder; with `--tta K` each test mesh's prediction is the mean over it and K
/// re-tessellations of it. A segmenter's report has the edge confusion matrix (`edges:`),
/// then the face confusion matrix, the face accuracy plain and area-weighted and the IoU of
/// each label with their mean (`faces:`), then the loss.
pub fn run_eval(args: &EvalCmd, out: &mut Out) -> CmdResult {
    match eval_with(
        &args.model,
        &args.data,
        &args.tta.options(),
        &default_device(),
    ) {
        Ok(report) => {
            match &report.faces {
                None => out.line(report.confusion.to_table())?,
                Some(faces) => {
                    out.line("edges:")?;
                    out.line(report.confusion.to_table())?;
                    out.line("faces:")?;
                    out.line(faces.to_text())?;
                    if let Some(t) = &report.triangles {
                        let pct = |a: Option<f64>| {
                            a.map_or_else(|| "-".to_owned(), |a| format!("{:.1}%", 100.0 * a))
                        };
                        out.line(format_args!(
                            "original triangles of {} test mesh{} ({} triangles): face \
                             accuracy {} (area-weighted {}), edge accuracy against the soft \
                             labels {}",
                            t.meshes,
                            if t.meshes == 1 { "" } else { "es" },
                            t.faces,
                            pct(t.face_accuracy()),
                            pct(t.face_area_accuracy()),
                            pct(t.edge_accuracy())
                        ))?;
                    }
                }
            }
            out.line(format_args!("loss {:.4}", report.loss))?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            Ok(ExitCode::FAILURE)
        }
    }
}

/// The arguments of `quadmesh predict`.
#[derive(Debug, Clone, PartialEq, Eq, Args)]
pub struct PredictCmd {
    /// A model folder, or a run folder (its best model)
    #[arg(value_name = "MODEL_OR_RUN_DIR")]
    pub model: PathBuf,
    /// The mesh files
    #[arg(value_name = "MESH", required = true)]
    pub meshes: Vec<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub tta: TtaArgs,
    /// Segmenter: write DIR/<mesh stem>.seg.ply and DIR/<mesh stem>.fseg (DIR is created);
    /// without it each mesh's go next to it as <mesh>.seg.ply and <mesh>.seg.fseg
    #[arg(long = "out", value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

/// `quadmesh predict MODEL MESH... [--tta K] [--tta-seed S] [--out DIR]`: class and
/// probabilities per mesh (with `--tta K` the mean over the mesh and K re-tessellations of
/// it); for a segmenter the per-face labels (see [`quadmesh_train::metrics`] for the rule
/// from the per-edge output), written as a PLY with per-face colours (`<stem>.seg.ply`) and
/// a label file in the `.fseg` format of the data sets (`<stem>.fseg`, one label per face in
/// the mesh file's face order) into `--out DIR`, or without it next to each mesh as
/// `<mesh>.seg.ply` and `<mesh>.seg.fseg` (names the data-set reader never takes for a
/// mesh's own labels). A mesh that cannot be predicted or written (its outputs would
/// replace another mesh's of the same command, or its own label file) is reported on
/// standard error and the others are still predicted; the exit status is then 1.
pub fn run_predict(args: &PredictCmd, out: &mut Out) -> CmdResult {
    let device = default_device();
    if let Some(dir) = &args.out_dir
        && let Err(source) = std::fs::create_dir_all(dir)
    {
        err_line(format_args!(
            "error: {}",
            MeshError::Write {
                path: dir.clone(),
                source
            }
        ));
        return Ok(ExitCode::FAILURE);
    }
    let mut written = Written::default();
    let mut failed = false;
    let mut meshes = Vec::with_capacity(args.meshes.len());
    for path in &args.meshes {
        match not_regular(path) {
            Some(kind) => {
                err_line(format_args!(
                    "error: {}: not a regular file ({kind}); skipped",
                    path.display()
                ));
                failed = true;
            }
            None => meshes.push(path.clone()),
        }
    }
    // The library predicts a list or fails as a whole; when the list fails, each mesh is
    // predicted alone, so that one bad file costs only its own prediction. (A model that
    // cannot be loaded fails every mesh alike: that message is printed once.)
    let mut last_error = String::new();
    let mut report = |e: TrainError| {
        let msg = format!("error: {e}");
        if msg != last_error {
            err_line(&msg);
            last_error = msg;
        }
    };
    let together = if meshes.is_empty() {
        Ok(true)
    } else {
        predict_and_print(args, &meshes, &device, &mut written, out)?
    };
    match together {
        Ok(ok) => failed |= !ok,
        Err(e) if meshes.len() == 1 => {
            report(e);
            failed = true;
        }
        Err(_) => {
            for path in &meshes {
                let one = std::slice::from_ref(path);
                match predict_and_print(args, one, &device, &mut written, out)? {
                    Ok(ok) => failed |= !ok,
                    Err(e) => {
                        report(e);
                        failed = true;
                    }
                }
            }
        }
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

/// Predicts `meshes` and prints each prediction: whether every one was printed (and a
/// segmenter's files written), or the library's error (nothing printed).
fn predict_and_print(
    args: &PredictCmd,
    meshes: &[PathBuf],
    device: &Device,
    written: &mut Written,
    out: &mut Out,
) -> Result<Result<bool, TrainError>, StdoutError> {
    let options = args.tta.options();
    let (meta, predictions) = match predict_with(&args.model, meshes, &options, device) {
        Ok(r) => r,
        Err(e) => return Ok(Err(e)),
    };
    let mut ok = true;
    for p in &predictions {
        ok &= print_prediction(&meta, p, args.out_dir.as_deref(), written, out)?;
    }
    Ok(Ok(ok))
}

/// The files a `predict` command has written so far, each with the mesh it belongs to.
type Written = std::collections::HashMap<PathBuf, PathBuf>;

/// Prints one prediction (a segmenter's: writes its PLY and label file too, under `out_dir`
/// or next to the mesh); false if that failed.
fn print_prediction(
    meta: &ModelMeta,
    p: &Prediction,
    out_dir: Option<&Path>,
    written: &mut Written,
    out: &mut Out,
) -> Result<bool, StdoutError> {
    if let Some(c) = &p.converted {
        err_line(format_args!("note: {}: {c}", shown(&p.path)));
    }
    if let Some(class) = &p.class {
        let mut line = format!("{}: {class}", shown(&p.path));
        for (name, prob) in meta.classes.iter().zip(&p.probabilities) {
            write!(line, "  {name}={prob:.3}").ok();
        }
        out.line(line)?;
        return Ok(true);
    }
    let mut counts = vec![0usize; meta.classes.len().max(1)];
    for &l in &p.face_labels {
        if let Some(c) = counts.get_mut(l as usize) {
            *c += 1;
        }
    }
    let (ply, fseg) = seg_paths(&p.path, out_dir);
    let result = check_outputs(&p.path, [&ply, &fseg], written).and_then(|()| {
        // The mesh the prediction is of: the file, or its conversion (deterministic).
        let (mesh, _) = quadmesh_train::input::read_for_model(&p.path, meta.train_edges)
            .map_err(|e| e.to_string())?;
        write_outputs(&mesh, meta, p, &ply, &fseg).map_err(|e| e.to_string())
    });
    match result {
        Ok(()) => {
            for f in [&ply, &fseg] {
                written.insert(f.clone(), p.path.clone());
            }
            out.line(format_args!(
                "{}: {} faces labelled {:?} ({} edges) -> {}, {}",
                shown(&p.path),
                p.face_labels.len(),
                counts,
                p.edge_labels.len(),
                shown(&ply),
                shown(&fseg)
            ))?;
            Ok(true)
        }
        Err(e) => {
            err_line(format_args!("error: {e}"));
            Ok(false)
        }
    }
}

/// Refuses outputs that another mesh of the command has written, or that would replace the
/// label file of the mesh itself (a `.fseg` beside it): the message names the file.
fn check_outputs(mesh: &Path, files: [&PathBuf; 2], written: &Written) -> Result<(), String> {
    for f in files {
        if let Some(other) = written.get(f)
            && other != mesh
        {
            return Err(format!(
                "{}: also the output of {}; {} skipped",
                f.display(),
                other.display(),
                mesh.display()
            ));
        }
    }
    let own = quadmesh_train::dataset::label_paths(mesh).1;
    let folder = |p: &Path| {
        let parent = p.parent().filter(|d| !d.as_os_str().is_empty());
        std::fs::canonicalize(parent.unwrap_or(Path::new(".")))
    };
    let same_folder = matches!((folder(&own), folder(files[1])), (Ok(x), Ok(y)) if x == y);
    if own.file_name() == files[1].file_name() && same_folder {
        return Err(format!(
            "{}: is the label file of {}; predict into another folder (--out DIR)",
            files[1].display(),
            mesh.display()
        ));
    }
    Ok(())
}

/// The PLY and the label file of the prediction for `mesh`: `DIR/<stem>.seg.ply` and
/// `DIR/<stem>.fseg` under `out_dir`, else `<mesh>.seg.ply` and `<mesh>.seg.fseg`.
fn seg_paths(mesh: &Path, out_dir: Option<&Path>) -> (PathBuf, PathBuf) {
    match out_dir {
        Some(dir) => {
            let stem = quadmesh_train::dataset::mesh_stem(mesh);
            (
                dir.join(format!("{stem}.seg.ply")),
                dir.join(format!("{stem}.fseg")),
            )
        }
        None => {
            let with = |suffix: &str| {
                let mut name = mesh
                    .file_name()
                    .map(|n| n.to_os_string())
                    .unwrap_or_default();
                name.push(suffix);
                mesh.with_file_name(name)
            };
            (with(".seg.ply"), with(".seg.fseg"))
        }
    }
}

/// Writes the PLY (faces coloured by predicted label) and the label file of `p`.
fn write_outputs(
    mesh: &Mesh,
    meta: &ModelMeta,
    p: &Prediction,
    ply: &Path,
    fseg: &Path,
) -> Result<(), MeshError> {
    let write = |path: &Path, text: String| {
        write_atomic(path, text.as_bytes()).map_err(|source| MeshError::Write {
            path: path.to_owned(),
            source,
        })
    };
    write(ply, seg_ply(mesh, meta, &p.face_labels))?;
    let name = p.path.file_name().map(|n| n.to_string_lossy());
    let mut text = format!(
        "# quadmesh predict: one label per face of {}, in its face order\n",
        name.unwrap_or_default()
    );
    for l in &p.face_labels {
        writeln!(text, "{l}").ok();
    }
    write(fseg, text)
}

/// ASCII PLY: vertices, then faces (in the mesh's face order, the order of `labels`), each
/// with its label's colour as `red`, `green`, `blue` face properties (which MeshLab and
/// Blender show); a comment names each label's colour.
fn seg_ply(mesh: &Mesh, meta: &ModelMeta, labels: &[u32]) -> String {
    let mut index = vec![u32::MAX; mesh.vertex_capacity()];
    for (i, v) in mesh.vertices().enumerate() {
        index[v.index()] = i as u32;
    }
    let mut s = String::from(
        "ply\nformat ascii 1.0\ncomment quadmesh predict: faces coloured by predicted label\n",
    );
    for (k, name) in meta.classes.iter().enumerate() {
        let [r, g, b] = label_colour(k as u32);
        writeln!(s, "comment label {k} {name}: {r} {g} {b}").ok();
    }
    writeln!(
        s,
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header",
        mesh.num_vertices(),
        mesh.num_faces(),
    )
    .ok();
    for v in mesh.vertices() {
        let p = mesh.position(v);
        writeln!(s, "{} {} {}", p.x, p.y, p.z).ok();
    }
    for (k, f) in mesh.faces().enumerate() {
        let c: Vec<String> = mesh
            .face_vertices(f)
            .map(|v| index[v.index()].to_string())
            .collect();
        let [r, g, b] = label_colour(labels.get(k).copied().unwrap_or(0));
        writeln!(s, "{} {} {r} {g} {b}", c.len(), c.join(" ")).ok();
    }
    s
}
