//! The headline figures of README.md and docs/RESULTS.md are the run summaries committed
//! under docs/results/ (`summary.json` of a run folder, or the documented figures of runs
//! that cannot be repeated here, each with its command and commit): a figure that changes in
//! the text without its summary, or in a summary without the text, fails here.

use std::path::{Path, PathBuf};

use quadmesh_train::SummaryFile;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The file's text with every run of whitespace as one space (prose wraps anywhere).
fn prose(path: &str) -> String {
    let text = std::fs::read_to_string(repo().join(path)).expect("the document reads");
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn summary(name: &str) -> SummaryFile {
    let path = repo().join("docs/results").join(name);
    let text = std::fs::read_to_string(&path).expect("the summary reads");
    let s: SummaryFile = serde_json::from_str(&text).expect("the summary parses");
    assert!(
        s.command.is_some() && s.commit.is_some(),
        "{name}: a committed summary names its command and commit"
    );
    s
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

/// The mean of `v`.
fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// "a / b / c" of per-seed figures, as the documents write them.
fn per_seed(v: &[f64]) -> String {
    v.iter().map(|&a| pct(a)).collect::<Vec<_>>().join(" / ")
}

fn assert_says(text: &str, doc: &str, phrase: &str) {
    assert!(
        text.contains(phrase),
        "{doc} does not say `{phrase}`: its figure disagrees with docs/results/"
    );
}

/// "a, b and c" of a list of names.
fn and_list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// README's quick-preset paragraph: the final epoch's train and test accuracy of
/// `docs/results/quick-s0.json`, and each class's test accuracy (classes of equal accuracy
/// listed together, best first).
#[test]
fn readme_quick_preset_figures_are_the_committed_summary() {
    let s = summary("quick-s0.json");
    assert_eq!(s.seed, 0);
    let readme = prose("README.md");
    assert_says(
        &readme,
        "README.md",
        &format!(
            "seed {}: {}% train and **{}% test** accuracy",
            s.seed,
            pct(s.train_acc),
            pct(s.test_acc)
        ),
    );
    assert_eq!(s.class_test_acc.len(), s.classes.len());
    let mut rates: Vec<f64> = s.class_test_acc.clone();
    rates.sort_by(|a, b| b.total_cmp(a));
    rates.dedup();
    let groups: Vec<String> = rates
        .iter()
        .map(|&r| {
            let names: Vec<&str> = s
                .classes
                .iter()
                .zip(&s.class_test_acc)
                .filter(|(_, a)| **a == r)
                .map(|(c, _)| c.as_str())
                .collect();
            format!("{} {:.0}%", and_list(&names), 100.0 * r)
        })
        .collect();
    assert_says(
        &readme,
        "README.md",
        &format!("per class: {}", groups.join(", ")),
    );
}

/// README's and RESULTS' psb-quad headline: the mean over the committed config's 3 seeds
/// (canonical re-tessellation refined to 8 times the canonical edges, the quadric-error
/// simplifier, the surface and ball channels, label smoothing 0.2 and anisotropic scaling
/// N(1, 0.075) of the training variants, `psb-quad-scale075-s*`) of
/// the final test accuracy, one pass and with 32 test-time re-tessellations, and RESULTS'
/// per-seed figures.
#[test]
fn psb_quad_headline_figures_are_the_committed_summaries() {
    let runs: Vec<SummaryFile> = (0..3)
        .map(|seed| {
            let s = summary(&format!("psb-quad-scale075-s{seed}.json"));
            assert!(
                s.command
                    .as_deref()
                    .is_some_and(|c| c.contains("augment.scale_sigma=0.075")),
                "seed {seed}: a run of the committed scaling"
            );
            assert_eq!((s.seed, s.classes.len()), (seed, 19));
            s
        })
        .collect();
    let one: Vec<f64> = runs.iter().map(|s| s.test_acc).collect();
    let tta: Vec<f64> = runs
        .iter()
        .map(|s| {
            let (k, a) = s.tta.expect("scored with test-time re-tessellation");
            assert_eq!(k, 32);
            a
        })
        .collect();
    let (one_mean, tta_mean) = (pct(mean(&one)), pct(mean(&tta)));

    let readme = prose("README.md");
    assert_says(
        &readme,
        "README.md",
        &format!("{one_mean}% mean of 3 seeds with one forward pass per test mesh"),
    );
    assert_says(
        &readme,
        "README.md",
        &format!("{tta_mean}% with 32 test-time re-tessellations per test mesh"),
    );

    let results = prose("docs/RESULTS.md");
    let doc = "docs/RESULTS.md";
    assert_says(
        &results,
        doc,
        &format!(
            "**{one_mean}% final-epoch test accuracy with one forward pass per test mesh** ({}, mean of 3 seeds",
            per_seed(&one)
        ),
    );
    assert_says(
        &results,
        doc,
        &format!(
            "**{tta_mean}% with 32 test-time re-tessellations per test mesh** ({};",
            per_seed(&tta)
        ),
    );
    assert_says(
        &results,
        doc,
        &format!(
            "**{one_mean}%** ({}) | **{tta_mean}%** ({})",
            per_seed(&one),
            per_seed(&tta)
        ),
    );
}

/// One committed held-out evaluation (`docs/results/<name>`: `quadmesh eval RUN/last DATA` of
/// a config's three final models on every test set of the tessellation-robustness section):
/// its set names and one row of accuracies per seed, the psb-quad column checked against the
/// runs' own summaries `<runs>-s<seed>.json`.
fn heldout_evaluation(name: &str, runs: &str) -> (serde_json::Value, Vec<String>, Vec<Vec<f64>>) {
    let path = repo().join("docs/results").join(name);
    let text = std::fs::read_to_string(&path).expect("the evaluations read");
    let v: serde_json::Value = serde_json::from_str(&text).expect("the evaluations parse");
    assert!(v["command"].is_string() && v["commit"].is_string());
    let sets: Vec<String> = v["sets"]
        .as_array()
        .expect("sets")
        .iter()
        .map(|s| s.as_str().expect("a set name").to_owned())
        .collect();
    let acc: Vec<Vec<f64>> = (0..3)
        .map(|seed| {
            let row: Vec<f64> = v["accuracy"][seed.to_string()]
                .as_array()
                .expect("a row per seed")
                .iter()
                .map(|a| a.as_f64().expect("an accuracy"))
                .collect();
            assert_eq!(row.len(), sets.len());
            row
        })
        .collect();
    // The psb-quad column is the run's own final one-pass figure.
    let psb = sets.iter().position(|s| s == "psb-quad").expect("psb-quad");
    for (seed, row) in acc.iter().enumerate() {
        let s = summary(&format!("{runs}-s{seed}.json"));
        assert!(
            (row[psb] - s.test_acc).abs() < 1e-9,
            "{name}, seed {seed}: psb-quad"
        );
    }
    (v, sets, acc)
}

/// "a% | b% | ..." of a table row.
fn cells(row: &[f64]) -> String {
    row.iter()
        .map(|&a| format!("{:.2}%", 100.0 * a))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// RESULTS' mean row `| label | a% | b% | ... |` of a per-seed table, the figures in bold with
/// `bold`.
fn assert_mean_row(results: &str, label: &str, means: &[f64], bold: bool) {
    let cells = means
        .iter()
        .map(|&a| {
            if bold {
                format!("**{}%**", pct(a))
            } else {
                format!("{}%", pct(a))
            }
        })
        .collect::<Vec<_>>()
        .join(" | ");
    assert_says(
        results,
        "docs/RESULTS.md",
        &format!("| {label} | {cells} |"),
    );
}

/// The mean over the seeds of each column.
fn column_means(acc: &[Vec<f64>]) -> Vec<f64> {
    (0..acc[0].len())
        .map(|k| mean(&acc.iter().map(|r| r[k]).collect::<Vec<_>>()))
        .collect()
}

/// The one-pass accuracy of the committed psb-quad config's final models on every test set of
/// the tessellation-robustness section, `docs/results/psb-quad-scale075-heldout.json`
/// (`scripts/heldout-eval.sh RUN/last --all`: the twelve sets, `orig-tri3` and `orig-pair4`
/// included), of the config before (no scaling, `psb-quad-r8ls02-heldout.json`), of the one
/// before it (label smoothing 0.1, `psb-quad-refine8-heldout.json`) and of the one before
/// that (`canonical_refine = 2`,
/// `docs/results/psb-quad-quadric-heldout.json`; `orig-tri3` and `orig-pair4` in the key
/// `fine`, scored later, with and without `model.canonical_presimplify`): RESULTS' per-seed
/// rows and mean rows, and README's figures.
#[test]
fn heldout_mesher_figures_are_the_committed_evaluations() {
    let results = prose("docs/RESULTS.md");
    let readme = prose("README.md");
    let (_, sets, acc) = heldout_evaluation("psb-quad-scale075-heldout.json", "psb-quad-scale075");
    assert_eq!(sets.len(), 12);
    for (seed, row) in acc.iter().enumerate() {
        assert_says(
            &results,
            "docs/RESULTS.md",
            &format!("| chosen config, seed {seed} | {} |", cells(row)),
        );
    }
    assert_mean_row(&results, "**mean of 3 seeds**", &column_means(&acc), true);
    let of = |name: &str| mesher_mean(&sets, &acc, name);
    for phrase in [
        format!(
            "meshers kept out of every decision: {}% (qem-tri3-3k) and {}% (qem-pair4-1k)",
            of("qem-tri3-3k"),
            of("qem-pair4-1k")
        ),
        format!(
            "{}% on psb-tri's own triangles paired and split 1->4",
            of("orig-pair4")
        ),
        format!(
            "{}% on psb-tri's own triangles split 1->3 with no decimation",
            of("orig-tri3")
        ),
        format!(
            "{}% / {}% on the two shaped like an independent check's meshers",
            of("qem-pair4"),
            of("qem-tri3")
        ),
    ] {
        assert_says(&readme, "README.md", &phrase);
    }

    // The config before (no scaling of the training variants) and the one before it (label
    // smoothing 0.1).
    let (unscaled, unscaled_acc) = earlier_config_rows(
        &results,
        &sets,
        "psb-quad-r8ls02",
        "`augment.scale = false` (the config before, `psb-quad-r8ls02-s*`)",
        "`augment.scale = false`",
    );
    let (ls01, ls01_acc) = earlier_config_rows(
        &results,
        &sets,
        "psb-quad-refine8",
        "`label_smoothing = 0.1` (two configs before, `psb-quad-refine8-s*`)",
        "`label_smoothing = 0.1`",
    );

    // The one before that (`canonical_refine = 2`).
    let (v, sets, acc) = heldout_evaluation("psb-quad-quadric-heldout.json", "psb-quad-quadric");
    assert_eq!(sets.len(), 10);
    // psb-tri's own triangles (`orig-tri3`, `orig-pair4`), scored after the config was
    // chosen, with fine inputs simplified to the canonical size first (4) and without (0).
    let fine = |factor: &str, mesher: &str| -> Vec<f64> {
        (0..3)
            .map(|seed| {
                v["fine"]["canonical_presimplify"][factor]["accuracy"][mesher][seed.to_string()]
                    .as_f64()
                    .expect("a fine-mesher accuracy per seed")
            })
            .collect()
    };
    let (tri3, pair4) = (fine("4", "orig-tri3"), fine("4", "orig-pair4"));
    for (seed, row) in acc.iter().enumerate() {
        assert_says(
            &results,
            "docs/RESULTS.md",
            &format!(
                "| `canonical_refine = 2` (three configs before, `psb-quad-quadric-s*`), seed {seed} | {} | {} |",
                cells(row),
                cells(&[tri3[seed], pair4[seed]])
            ),
        );
    }
    let mut before = column_means(&acc);
    before.extend([mean(&tri3), mean(&pair4)]);
    assert_mean_row(
        &results,
        "`canonical_refine = 2`, mean of 3 seeds",
        &before,
        false,
    );
    let rows = [
        (
            "0",
            "orig-tri3",
            "| chosen config (`psb-quad-quadric-s*`), the canonical step as it was then (`canonical_presimplify = 0`) | ",
        ),
        (
            "0",
            "orig-tri3",
            "| the Catmull-Clark step of the input itself, as before (`canonical_presimplify = 0`) | ",
        ),
        (
            "4",
            "orig-tri3",
            "| **chosen config, fine inputs simplified to 1,800 edges first (the default now: \"Fine inputs\" below)** | ",
        ),
        (
            "4",
            "orig-tri3",
            "| **simplified to 1,800 edges, then the canonical step (chosen, the default)** | ",
        ),
        (
            "0",
            "orig-pair4",
            "| `canonical_presimplify = 0` (the step before) | ",
        ),
        ("4", "orig-pair4", "| **4 (the default)** | "),
    ];
    for (factor, mesher, row) in rows {
        let acc = fine(factor, mesher);
        let m = pct(mean(&acc));
        let m = if factor == "4" {
            format!("**{m}%**")
        } else {
            format!("{m}%")
        };
        assert_says(
            &results,
            "docs/RESULTS.md",
            &format!("{row}{} | {m} |", cells(&acc)),
        );
    }
    for phrase in [
        format!(
            "(orig-tri3, 16,000-334,000 edges; with `canonical_refine = 2` {}%, and {}% before an input",
            pct(mean(&tri3)),
            pct(mean(&fine("0", "orig-tri3")))
        ),
        format!(
            "(qem-pair4-1k) (without the scaling {}% / {}%; with label smoothing 0.1 {}% / {}%; with `canonical_refine = 2` {}% / {}%)",
            mesher_mean(&unscaled, &unscaled_acc, "qem-tri3-3k"),
            mesher_mean(&unscaled, &unscaled_acc, "qem-pair4-1k"),
            mesher_mean(&ls01, &ls01_acc, "qem-tri3-3k"),
            mesher_mean(&ls01, &ls01_acc, "qem-pair4-1k"),
            mesher_mean(&sets, &acc, "qem-tri3-3k"),
            mesher_mean(&sets, &acc, "qem-pair4-1k")
        ),
        format!(
            "no decimation; with `canonical_refine = 2` {}%)",
            pct(mean(&pair4))
        ),
    ] {
        assert_says(&readme, "README.md", &phrase);
    }
}

/// An earlier psb-quad config's held-out evaluation (`docs/results/<runs>-heldout.json`, the same
/// sets as the committed one's): RESULTS' per-seed rows `| <label>, seed S | ... |` and its mean
/// row `| <short>, mean of 3 seeds | ... |`; returns its sets and rows.
fn earlier_config_rows(
    results: &str,
    sets: &[String],
    runs: &str,
    label: &str,
    short: &str,
) -> (Vec<String>, Vec<Vec<f64>>) {
    let (_, earlier, acc) = heldout_evaluation(&format!("{runs}-heldout.json"), runs);
    assert_eq!(earlier, sets);
    for (seed, row) in acc.iter().enumerate() {
        assert_says(
            results,
            "docs/RESULTS.md",
            &format!("| {label}, seed {seed} | {} |", cells(row)),
        );
    }
    assert_mean_row(
        results,
        &format!("{short}, mean of 3 seeds"),
        &column_means(&acc),
        false,
    );
    (earlier, acc)
}

/// The mean over the seeds of `name`'s column in a held-out evaluation, as the documents
/// write it.
fn mesher_mean(sets: &[String], acc: &[Vec<f64>], name: &str) -> String {
    let k = sets.iter().position(|s| s == name).expect("a mesher");
    pct(mean(&acc.iter().map(|r| r[k]).collect::<Vec<_>>()))
}

/// SHREC'11 split 16, pairing alone (`configs/shrec11-pair.toml`): README's row and RESULTS'
/// section give the mean and the per-seed final-epoch one-pass figures of
/// `docs/results/shrec11-pair-s{0,1,2}.json`.
#[test]
fn shrec11_figures_are_the_committed_summaries() {
    let one: Vec<f64> = (0..3)
        .map(|seed| {
            let s = summary(&format!("shrec11-pair-s{seed}.json"));
            assert_eq!(s.seed, seed);
            assert_eq!(s.classes.len(), 30);
            s.test_acc
        })
        .collect();
    let (mean, seeds) = (pct(mean(&one)), per_seed(&one));
    let phrase = format!("{mean}% ({seeds}, mean of 3 seeds, final epoch, one pass)");
    assert_says(&prose("README.md"), "README.md", &phrase);
    assert_says(&prose("docs/RESULTS.md"), "docs/RESULTS.md", &phrase);
}

/// SHREC'11 split 16 with canonical re-tessellation: README's row and RESULTS' section give the
/// mean and per-seed final-epoch one-pass figures of `docs/results/<prefix>-s{0,..}.json`,
/// runs of `configs/<config>.toml`; `seeds` says which seeds (`"mean of 3 seeds"`).
fn shrec11_split16_figures(prefix: &str, config: &str, count: u64, seeds: &str) {
    let one: Vec<f64> = (0..count)
        .map(|seed| {
            let s = summary(&format!("{prefix}-s{seed}.json"));
            assert_eq!((s.seed, s.classes.len()), (seed, 30));
            assert!(
                s.command
                    .as_deref()
                    .is_some_and(|c| c.contains(&format!("configs/{config}.toml")))
            );
            s.test_acc
        })
        .collect();
    let (mean, each) = (pct(mean(&one)), per_seed(&one));
    let phrase = format!("{mean}% on split 16 ({each}, {seeds}, final epoch, one pass");
    assert_says(&prose("README.md"), "README.md", &phrase);
    assert_says(&prose("docs/RESULTS.md"), "docs/RESULTS.md", &phrase);
}

/// The config before (the paper's 7 and the radial channels, the geometric priority in the
/// canonical step): `shrec11-pair-canon-s*`.
#[test]
fn shrec11_canonical_figures_are_the_committed_summaries() {
    shrec11_split16_figures("shrec11-pair-canon", "shrec11-pair", 3, "mean of 3 seeds");
}

/// The committed config (the surface and ball channels, the quadric error in the canonical
/// step, one split before the simplification): `shrec11-pair-quadric-s*`.
#[test]
fn shrec11_quadric_figures_are_the_committed_summaries() {
    shrec11_split16_figures("shrec11-pair-quadric", "shrec11-pair", 3, "mean of 3 seeds");
}

/// The config for a day (psb-quad's canonical step, refined to 8 times the canonical edges):
/// `shrec11-pair-refine8-s*`.
#[test]
fn shrec11_refine8_figures_are_the_committed_summaries() {
    shrec11_split16_figures("shrec11-pair-refine8", "shrec11-pair", 3, "mean of 3 seeds");
}

/// The pair-then-split config (`configs/shrec11-pair-split.toml`).
#[test]
fn shrec11_pair_split_figures_are_the_committed_summaries() {
    shrec11_split16_figures(
        "shrec11-pair-split",
        "shrec11-pair-split",
        3,
        "mean of 3 seeds",
    );
}

/// SHREC'11 split 10 with canonical re-tessellation (`configs/shrec11-pair.toml` on each of
/// the three drawn splits): README's row and RESULTS' section give the mean and the per-draw
/// final-epoch one-pass figures of `docs/results/<prefix>-10-d<draw>-s<seed>.json`, over the
/// seeds committed for every draw (seeds 0, 1, ... in order; each draw's figure is the mean
/// over them).
fn shrec11_split10_figures(prefix: &str) {
    let name = |draw: usize, seed: usize| format!("{prefix}-10-d{draw}-s{seed}.json");
    let seeds = (0..3)
        .take_while(|&seed| {
            (0..3).all(|d| repo().join("docs/results").join(name(d, seed)).exists())
        })
        .count();
    assert!(seeds > 0, "no committed split-10 summaries");
    let per_draw: Vec<f64> = (0..3)
        .map(|draw| {
            let runs: Vec<f64> = (0..seeds)
                .map(|seed| {
                    let s = summary(&name(draw, seed));
                    assert_eq!((s.seed, s.classes.len()), (seed as u64, 30));
                    let command = s.command.as_deref().unwrap_or_default();
                    assert!(
                        command.contains("configs/shrec11-pair.toml")
                            && command.contains(&format!("pair-split10-d{draw} ")),
                        "draw {draw}, seed {seed}: the committed config on its own split"
                    );
                    s.test_acc
                })
                .collect();
            mean(&runs)
        })
        .collect();
    let (mean, draws) = (pct(mean(&per_draw)), per_seed(&per_draw));
    let each = match seeds {
        1 => "seed 0 each".to_owned(),
        k => format!("mean of seeds 0-{} each", k - 1),
    };
    let phrase =
        format!("{mean}% on split 10 ({draws} over draws 0, 1, 2, {each}, final epoch, one pass");
    assert_says(&prose("README.md"), "README.md", &phrase);
    assert_says(&prose("docs/RESULTS.md"), "docs/RESULTS.md", &phrase);
}

/// The config before: `shrec11-pair-canon-10-*`.
#[test]
fn shrec11_split10_canonical_figures_are_the_committed_summaries() {
    shrec11_split10_figures("shrec11-pair-canon");
}

/// The config for a day (refined to 8 times the canonical edges):
/// `shrec11-pair-refine8-10-*`.
#[test]
fn shrec11_split10_refine8_figures_are_the_committed_summaries() {
    shrec11_split10_figures("shrec11-pair-refine8");
}

/// The committed config: `shrec11-pair-quadric-10-*`.
#[test]
fn shrec11_split10_quadric_figures_are_the_committed_summaries() {
    shrec11_split10_figures("shrec11-pair-quadric");
}

/// COSEG (segmentation, `configs/coseg-<set>.toml`): README's row of each set and RESULTS'
/// table give the mean, over the seeds committed as `docs/results/coseg-<set>-s<seed>.json`
/// (seeds 0, 1, ... in order), of the final epoch's face accuracy on the original triangles
/// (plain and area-weighted), MeshCNN's edge accuracy against the soft labels, the face
/// accuracy and the mean IoU on the quads; with more than one seed, README also gives the
/// per-seed triangle figures.
#[test]
fn coseg_figures_are_the_committed_summaries() {
    let readme = prose("README.md");
    let results = prose("docs/RESULTS.md");
    for (set, labels) in [("aliens", 4), ("chairs", 3), ("vases", 4)] {
        let runs: Vec<SummaryFile> = (0..3)
            .map(|seed| format!("coseg-{set}-s{seed}.json"))
            .take_while(|name| repo().join("docs/results").join(name).exists())
            .map(|name| summary(&name))
            .collect();
        assert!(!runs.is_empty(), "{set}: no committed summary");
        for (seed, s) in runs.iter().enumerate() {
            assert_eq!((s.seed, s.classes.len()), (seed as u64, labels), "{set}");
            assert!(
                s.command
                    .as_deref()
                    .is_some_and(|c| c.contains(&format!("configs/coseg-{set}.toml"))),
                "{set}: the committed config's run"
            );
        }
        let faces: Vec<&quadmesh_train::FaceSummary> = runs
            .iter()
            .map(|s| s.faces.as_ref().expect("a segmentation summary"))
            .collect();
        let each = |get: fn(&quadmesh_train::FaceSummary) -> Option<f64>| -> Vec<f64> {
            faces.iter().map(|f| get(f).expect("the figure")).collect()
        };
        let tri_each = each(|f| f.tri_acc);
        let [tri, area, soft, face, iou] = [
            tri_each.clone(),
            each(|f| f.tri_area_acc),
            each(|f| f.soft_edge_acc),
            each(|f| Some(f.face_acc)),
            each(|f| f.mean_iou),
        ]
        .map(|v| pct(mean(&v)));
        assert_says(
            &readme,
            "README.md",
            &format!(
                "COSEG {set}: {tri}% face accuracy on the original triangles (area-weighted \
                 {area}%), {soft}% MeshCNN edge accuracy against the soft labels, mean IoU {iou}%"
            ),
        );
        if runs.len() > 1 {
            assert_says(
                &readme,
                "README.md",
                &format!(
                    "mean of {} seeds, final epoch (triangles {})",
                    runs.len(),
                    per_seed(&tri_each)
                ),
            );
        }
        assert_says(
            &results,
            "docs/RESULTS.md",
            &format!(
                "| {set} | {labels} | **{tri}%** | {area}% | **{soft}%** | {face}% | {iou}% |"
            ),
        );
    }
}
