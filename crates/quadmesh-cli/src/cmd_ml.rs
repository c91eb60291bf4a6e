//! `quadmesh train|eval|predict`: the training pipeline of quadmesh-train.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use quadmesh_core::{Mesh, read_mesh};
use quadmesh_train::{
    EvalOptions, TRAIN_USAGE, default_device, eval_with, parse_train_args, predict_with, train,
};

/// `quadmesh train [ARGS]` (see `TRAIN_USAGE`).
pub fn run_train(args: &[String]) -> ExitCode {
    let parsed = match parse_train_args(args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n\nusage: quadmesh {TRAIN_USAGE}");
            return ExitCode::from(2);
        }
    };
    // A read-only or full output folder is reported before preprocessing.
    if let Err(e) = parsed.check_output() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    match parsed
        .resolve()
        .and_then(|config| train(&config, parsed.resume, &default_device()))
    {
        Ok(summary) => {
            if let Some(line) = summary.final_line() {
                println!("{line}");
            }
            println!("run folder: {}", summary.out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `quadmesh eval MODEL DATA [--tta K] [--tta-seed S]`: loss and confusion matrix on a data
/// folder; with `--tta K` each test mesh's prediction is the mean over it and K
/// re-tessellations of it.
pub fn run_eval(args: &[String]) -> ExitCode {
    const USAGE: &str = "usage: quadmesh eval MODEL_OR_RUN_DIR DATA_DIR [--tta K] [--tta-seed S]";
    let Some((positional, options)) = split_tta_flags(args, USAGE) else {
        return ExitCode::from(2);
    };
    let [model, data] = positional.as_slice() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    match eval_with(
        Path::new(model),
        Path::new(data),
        &options,
        &default_device(),
    ) {
        Ok(report) => {
            println!("{}", report.confusion.to_table());
            println!("loss {:.4}", report.loss);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `quadmesh predict MODEL MESH... [--tta K] [--tta-seed S]`: class and probabilities per
/// mesh (with `--tta K` the mean over the mesh and K re-tessellations of it); for a
/// segmenter the per-edge labels, written as `<mesh>.seg.ply` with coloured edges next to
/// each mesh.
pub fn run_predict(args: &[String]) -> ExitCode {
    const USAGE: &str = "usage: quadmesh predict MODEL_OR_RUN_DIR MESH... [--tta K] [--tta-seed S]";
    let Some((positional, options)) = split_tta_flags(args, USAGE) else {
        return ExitCode::from(2);
    };
    let Some((model, meshes)) = positional.split_first().filter(|(_, m)| !m.is_empty()) else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let paths: Vec<PathBuf> = meshes.iter().map(PathBuf::from).collect();
    let device = default_device();
    let (meta, predictions) = match predict_with(Path::new(model), &paths, &options, &device) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut status = ExitCode::SUCCESS;
    for p in &predictions {
        if let Some(class) = &p.class {
            let mut line = format!("{}: {class}", p.path.display());
            for (name, prob) in meta.classes.iter().zip(&p.probabilities) {
                write!(line, "  {name}={prob:.3}").ok();
            }
            println!("{line}");
        } else {
            let mut counts = vec![0usize; meta.classes.len().max(1)];
            for &l in &p.edge_labels {
                if let Some(c) = counts.get_mut(l as usize) {
                    *c += 1;
                }
            }
            let out = seg_path(&p.path);
            match read_mesh(&p.path).and_then(|m| {
                write_seg_ply(&m, &p.edge_labels, &out).map_err(|source| {
                    quadmesh_core::MeshError::Write {
                        path: out.clone(),
                        source,
                    }
                })
            }) {
                Ok(()) => println!(
                    "{}: {} edges labelled {:?} -> {}",
                    p.path.display(),
                    p.edge_labels.len(),
                    counts,
                    out.display()
                ),
                Err(e) => {
                    eprintln!("error: {e}");
                    status = ExitCode::FAILURE;
                }
            }
        }
    }
    status
}

/// Splits `--tta K` / `--tta-seed S` (also `--flag=V`) from the positional arguments; on a
/// usage error prints it with `usage` and returns `None`.
fn split_tta_flags(args: &[String], usage: &str) -> Option<(Vec<String>, EvalOptions)> {
    let mut positional = Vec::new();
    let mut options = EvalOptions::default();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_owned())),
            _ => (arg.as_str(), None),
        };
        if !flag.starts_with("--") {
            positional.push(arg.clone());
            continue;
        }
        if flag != "--tta" && flag != "--tta-seed" {
            eprintln!("error: unknown flag `{flag}`\n{usage}");
            return None;
        }
        let Some(value) = inline
            .or_else(|| it.next().cloned())
            .and_then(|v| v.parse::<u64>().ok())
        else {
            eprintln!("error: `{flag}` needs a non-negative integer\n{usage}");
            return None;
        };
        if flag == "--tta" {
            options.tta = usize::try_from(value).unwrap_or(usize::MAX);
        } else {
            options.seed = value;
        }
    }
    Some((positional, options))
}

fn seg_path(mesh: &Path) -> PathBuf {
    let mut name = mesh
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".seg.ply");
    mesh.with_file_name(name)
}

/// A distinct colour per label.
fn colour(label: u32) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 10] = [
        [228, 26, 28],
        [55, 126, 184],
        [77, 175, 74],
        [152, 78, 163],
        [255, 127, 0],
        [166, 86, 40],
        [247, 129, 191],
        [153, 153, 153],
        [255, 255, 51],
        [0, 0, 0],
    ];
    PALETTE[label as usize % PALETTE.len()]
}

/// ASCII PLY: vertices, faces, and every edge with its label's colour
/// (edges in the mesh's edge order, the order of `labels`).
fn write_seg_ply(mesh: &Mesh, labels: &[u32], out: &Path) -> std::io::Result<()> {
    let mut index = vec![u32::MAX; mesh.vertex_capacity()];
    for (i, v) in mesh.vertices().enumerate() {
        index[v.index()] = i as u32;
    }
    let mut s = String::new();
    writeln!(
        s,
        "ply\nformat ascii 1.0\ncomment quadmesh predict: edges coloured by predicted label\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\n\
         element edge {}\nproperty int vertex1\nproperty int vertex2\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header",
        mesh.num_vertices(),
        mesh.num_faces(),
        mesh.num_edges()
    )
    .ok();
    for v in mesh.vertices() {
        let p = mesh.position(v);
        writeln!(s, "{} {} {}", p.x, p.y, p.z).ok();
    }
    for f in mesh.faces() {
        let c: Vec<String> = mesh
            .face_vertices(f)
            .map(|v| index[v.index()].to_string())
            .collect();
        writeln!(s, "{} {}", c.len(), c.join(" ")).ok();
    }
    for (k, e) in mesh.edges().enumerate() {
        let [a, b] = mesh.edge_vertices(e);
        let [r, g, bl] = colour(labels.get(k).copied().unwrap_or(0));
        writeln!(s, "{} {} {r} {g} {bl}", index[a.index()], index[b.index()]).ok();
    }
    let tmp = out.with_extension("ply.tmp");
    std::fs::write(&tmp, s)?;
    std::fs::rename(&tmp, out)
}
