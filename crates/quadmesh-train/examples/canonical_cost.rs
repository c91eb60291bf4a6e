//! What a canonical model's re-tessellation costs against its forward pass, measured side by
//! side: for each mesh and repetition, each canonical step is timed and then, straight after,
//! the features and forward pass of the committed step's canonical mesh, as `quadmesh predict`
//! runs them for one mesh. The ratio of each pair is taken before the medians, so a machine
//! whose speed drifts over minutes (other jobs, frequency) changes both sides of a pair alike.
//!
//! ```sh
//! cargo run --release -p quadmesh-train --example canonical_cost -- \
//!     [--config configs/psb-quad.toml | --model RUN/last] [--coarse 0.5]... [--refine 2]... \
//!     [--reps 5] [--out FILE.json] MESH...
//! ```
//!
//! The steps: the model's own (`[model]` of the config or of the model's `model.json`), then
//! that step with each `--coarse` share (`model.canonical_coarse`), then with each `--refine`
//! depth (`model.canonical_refine`). With `--config` the network
//! is the config's, untrained (the same arithmetic as a trained one; 19 classes, psb-quad's),
//! its feature statistics those of the meshes' canonical versions; with `--model` the trained network. Meshes are read
//! as `quadmesh predict` reads them (triangles paired to quads). One line per step: the median
//! step time, the median forward time and the median ratio over all mesh x repetition pairs;
//! `--out` writes the same as JSON.

use std::path::{Path, PathBuf};
use std::time::Instant;

use quadmesh_train::augment::{Canonical, canonicalise};
use quadmesh_train::dataset::MeshEntry;
use quadmesh_train::input::read_for_model;
use quadmesh_train::prep::{Prepared, VariantPlan, feature_stats, make_variants};
use quadmesh_train::step::{Evaluator, ValidStep as _};
use quadmesh_train::{Model, ModelMeta, Split, Task, TrainConfig, default_device};

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut config = PathBuf::from("configs/psb-quad.toml");
    let mut model_dir: Option<PathBuf> = None;
    let mut coarse: Vec<f64> = Vec::new();
    let mut refine: Vec<f64> = Vec::new();
    let mut reps = 5usize;
    let mut out: Option<PathBuf> = None;
    let mut paths: Vec<PathBuf> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--config" => config = value("--config")?.into(),
            "--model" => model_dir = Some(value("--model")?.into()),
            "--coarse" => coarse.push(value("--coarse")?.parse()?),
            "--refine" => refine.push(value("--refine")?.parse()?),
            "--reps" => reps = value("--reps")?.parse()?,
            "--out" => out = Some(value("--out")?.into()),
            _ if a.starts_with("--") => return Err(format!("unknown option {a}").into()),
            _ => paths.push(a.into()),
        }
    }
    if paths.is_empty() || reps == 0 {
        return Err(
            "usage: canonical_cost [--config F | --model DIR] [--coarse S]... \
                    [--refine R]... [--reps N] [--out F] MESH..."
                .into(),
        );
    }
    let device = default_device();
    let meshes: Vec<_> = paths
        .iter()
        .map(|p| read_for_model(p, None).map(|(m, _)| m))
        .collect::<Result<_, _>>()?;
    // The step timed against the forward pass: the trained model's, or the config's.
    let (shape, loaded) = match &model_dir {
        Some(dir) => {
            let model = Model::load(dir, &device)?;
            (model.meta.model.clone(), Some(model))
        }
        None => (TrainConfig::load(&config)?.model, None),
    };
    let committed = shape
        .canonical()
        .ok_or("no canonical step (model.canonical_edges = 0)")?;
    // Each mesh's canonical version, made once: the forward pass reads it.
    let canonical: Vec<_> = meshes
        .iter()
        .zip(&paths)
        .map(|(m, p)| canonicalise(m, committed, p))
        .collect::<Result<_, _>>()?;
    let model = match loaded {
        Some(model) => model,
        None => {
            // Statistics of the canonical meshes, as training takes them from its meshes.
            let data = canonical
                .iter()
                .zip(&paths)
                .map(|(m, p)| {
                    Ok(Prepared {
                        entry: MeshEntry {
                            path: p.clone(),
                            class: 0,
                            split: Split::Test,
                        },
                        variants: make_variants(m, None, &VariantPlan::plain(p, None))?,
                    })
                })
                .collect::<Result<Vec<_>, quadmesh_train::TrainError>>()?;
            let meta = ModelMeta {
                task: Task::Classification,
                classes: (0..19).map(|k| format!("class{k}")).collect(),
                model: shape,
                stats: feature_stats(&data)?,
                epoch: 0,
                test_acc: None,
                train_edges: None,
            };
            Model::init(meta, &device)?
        }
    };
    let mut steps: Vec<(String, Canonical)> = vec![("model".into(), committed)];
    for &share in &coarse {
        steps.push((
            format!("coarse {share}"),
            Canonical {
                coarse: share,
                ..committed
            },
        ));
    }
    for &depth in &refine {
        steps.push((
            format!("refine {depth}"),
            Canonical {
                refine: depth,
                ..committed
            },
        ));
    }
    let evaluator = Evaluator {
        model: &model,
        device: &device,
    };
    // Features and forward of the committed canonical mesh (one warm-up run first).
    let forward =
        |mesh: &quadmesh_core::Mesh, path: &Path| -> Result<f64, quadmesh_train::TrainError> {
            let t = Instant::now();
            let v = make_variants(mesh, None, &VariantPlan::plain(path, None))?;
            let p = evaluator.step(&[(&v[0], 0usize)][..])?.probabilities();
            std::hint::black_box(p);
            Ok(t.elapsed().as_secs_f64() * 1e3)
        };
    forward(&canonical[0], &paths[0])?;
    let mut step_ms = vec![Vec::new(); steps.len()];
    let mut fwd_ms = vec![Vec::new(); steps.len()];
    let mut ratio = vec![Vec::new(); steps.len()];
    for _ in 0..reps {
        for (i, (mesh, path)) in meshes.iter().zip(&paths).enumerate() {
            for (k, (_, how)) in steps.iter().enumerate() {
                let t = Instant::now();
                let c = canonicalise(mesh, *how, path)?;
                let s = t.elapsed().as_secs_f64() * 1e3;
                std::hint::black_box(c);
                let f = forward(&canonical[i], path)?;
                step_ms[k].push(s);
                fwd_ms[k].push(f);
                ratio[k].push(s / f);
            }
        }
    }
    let mut json = Vec::new();
    for (k, (name, how)) in steps.iter().enumerate() {
        let (s, f, r) = (median(&step_ms[k]), median(&fwd_ms[k]), median(&ratio[k]));
        println!(
            "step {name} (coarse {}, refine {}): median {s:.2} ms; features + forward median \
             {f:.2} ms; median ratio {r:.2} ({} pairs)",
            how.coarse,
            how.refine,
            ratio[k].len()
        );
        json.push(serde_json::json!({
            "step": name,
            "coarse": how.coarse,
            "refine": how.refine,
            "edges": how.edges,
            "step_ms_median": s,
            "forward_ms_median": f,
            "ratio_median": r,
            "pairs": ratio[k].len(),
        }));
    }
    if let Some(out) = out {
        let doc = serde_json::json!({
            "meshes": paths.len(),
            "reps": reps,
            "model": model_dir.map(|d| d.display().to_string()),
            "steps": json,
        });
        std::fs::write(&out, serde_json::to_string_pretty(&doc)? + "\n")?;
    }
    Ok(())
}
