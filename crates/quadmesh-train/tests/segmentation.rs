//! What a segmentation user sees: the face rules (a face's prediction from the per-edge
//! output, a face's truth from `.eseg` labels), the face metrics (accuracy plain and
//! area-weighted, IoU, the face confusion matrix) in `eval`, the metrics files and
//! `summary.json`, and the picture of test meshes in the run folder.

mod common;

use std::io::Read as _;

use quadmesh_core::testing::grid;
use quadmesh_train::dataset::{SegLabels, face_labels_from_edges, read_labels};
use quadmesh_train::metrics::{face_area, face_predictions};
use quadmesh_train::plot::{Image, label_colour};
use quadmesh_train::prep::{PrepSettings, VariantPlan, make_variants, prepare_all};
use quadmesh_train::render::{BACKGROUND, FRAME, TILE};
use quadmesh_train::{
    Confusion, EpochMetrics, EvalOptions, FaceMetrics, SummaryFile, Task, TrainConfig,
    default_device, eval_with, predict, train,
};

/// A face's prediction is the argmax of its edges' mean probabilities, the smaller label on
/// a tie; a face's truth from edge labels is their majority, the smaller label on a tie.
#[test]
fn face_rules_resolve_ties_to_the_smaller_label() {
    let mesh = grid(2, 1).mesh();
    assert_eq!((mesh.num_faces(), mesh.num_edges()), (2, 7));
    // Every edge undecided: both faces tie, so both take label 0.
    let mut probs = vec![0.5f32; 2 * mesh.num_edges()];
    assert_eq!(face_predictions(&mesh, &probs, 2), [0, 0]);
    // One edge of face 0 only (not the shared one) leaning to 1 decides face 0 alone.
    let shared = |e: usize| {
        let e = mesh.edge(e).expect("edge");
        mesh.edge_faces(e).iter().flatten().count() == 2
    };
    let face0: Vec<usize> = mesh
        .face_halfedges(mesh.face(0).expect("face 0"))
        .map(|h| h.edge().index())
        .collect();
    let own = *face0
        .iter()
        .find(|&&e| !shared(e))
        .expect("a boundary edge");
    probs[2 * own] = 0.2;
    probs[2 * own + 1] = 0.8;
    assert_eq!(face_predictions(&mesh, &probs, 2), [1, 0]);

    // Majority of edge labels; 2 against 2 goes to the smaller label.
    let mut edges = vec![2u32; mesh.num_edges()];
    assert_eq!(face_labels_from_edges(&mesh, &edges), [2, 2]);
    for &e in face0.iter().take(2) {
        edges[e] = 1;
    }
    let labels = face_labels_from_edges(&mesh, &edges);
    assert_eq!(labels[0], 1, "two 1s and two 2s: the smaller label");
    edges[face0[2]] = 3;
    assert_eq!(
        face_labels_from_edges(&mesh, &edges)[0],
        1,
        "1, 1, 3, 2: the majority"
    );
}

/// The face metrics of hand-made predictions: plain and area-weighted accuracy, IoU and its
/// mean (a label in neither truth nor prediction has none).
#[test]
fn face_metrics_weigh_by_area_and_give_iou_per_label() {
    let mut spec = grid(2, 1);
    for p in &mut spec.positions {
        if p.x > 1.5 {
            p.x = 4.0; // face 1 is 3 times face 0
        }
    }
    let mesh = spec.mesh();
    let areas: Vec<f64> = mesh.faces().map(|f| face_area(&mesh, f)).collect();
    assert!((areas[0] - 1.0).abs() < 1e-12 && (areas[1] - 3.0).abs() < 1e-12);
    let classes = vec!["a".to_owned(), "b".to_owned(), "c".to_owned()];
    let mut faces = FaceMetrics::new(classes.clone());
    faces.add("m.obj".into(), &mesh, vec![0, 1], vec![0, 0]);
    assert_eq!(faces.accuracy(), 0.5);
    assert!((faces.area_accuracy() - 0.25).abs() < 1e-12);
    // Label 0: 1 right, 1 wrongly predicted as it: 1/2; label 1: 0/1; label 2 absent.
    assert_eq!(faces.confusion.iou(), [Some(0.5), Some(0.0), None]);
    assert_eq!(faces.confusion.mean_iou(), Some(0.25));
    assert_eq!(faces.meshes[0].predicted, [0, 0]);
    let text = faces.to_text();
    assert!(
        text.contains("face accuracy 50.00% (area-weighted 25.00%) over 2 faces of 1 meshes"),
        "{text}"
    );
    assert!(
        text.contains("IoU: a 50.00% b 0.00% c -, mean 25.00%"),
        "{text}"
    );
    assert_eq!(Confusion::new(classes).mean_iou(), None);
}

/// `.eseg` labels give each variant the majority face labels, `.fseg` labels are kept as
/// they are, and both survive the preprocessing cache.
#[test]
fn variants_carry_face_labels_through_the_cache() {
    let (dir, root, _) = common::tiny_run("seg-face-labels", 1);
    // Replace one mesh's face labels by edge labels.
    let eseg_mesh = root.join("ring/train/m1.obj");
    let mesh = quadmesh_core::read_mesh(&eseg_mesh).expect("mesh");
    let edge_labels: Vec<u32> = (0..mesh.num_edges() as u32).map(|e| e % 3).collect();
    std::fs::remove_file(eseg_mesh.with_extension("fseg")).expect("rm fseg");
    let text: Vec<String> = edge_labels.iter().map(u32::to_string).collect();
    std::fs::write(eseg_mesh.with_extension("eseg"), text.join("\n")).expect("eseg");
    let labels = read_labels(&eseg_mesh, &mesh).expect("labels");
    let v = make_variants(
        &mesh,
        Some(&labels),
        &VariantPlan::plain(std::path::Path::new("labelled"), None),
    )
    .expect("variant");
    assert_eq!(
        v[0].face_labels,
        face_labels_from_edges(&v[0].mesh, &v[0].labels)
    );
    assert_eq!(v[0].face_labels.len(), mesh.num_faces());

    let ds = quadmesh_train::dataset::Dataset::scan(&root, 0).expect("scan");
    let settings = PrepSettings {
        augment: TrainConfig::quick().augment,
        num_aug: 2,
        seed: 3,
        task: Task::Segmentation,
        canonical: None,
        cache_dir: Some(dir.join("cache")),
        progress: false,
    };
    let fresh = prepare_all(&ds.train, &settings, "prep").expect("prep");
    let cached = prepare_all(&ds.train, &settings, "prep").expect("prep from the cache");
    for (a, b) in fresh.iter().zip(&cached) {
        let mesh = quadmesh_core::read_mesh(&a.entry.path).expect("mesh");
        let truth = match read_labels(&a.entry.path, &mesh).expect("labels") {
            SegLabels::Faces(f) => f,
            SegLabels::Edges(_) => {
                face_labels_from_edges(&a.variants[0].mesh, &a.variants[0].labels)
            }
        };
        for (va, vb) in a.variants.iter().zip(&b.variants) {
            assert_eq!(va.face_labels, vb.face_labels, "{}", a.entry.path.display());
            assert_eq!(va.face_labels.len(), va.mesh.num_faces());
        }
        if a.entry.path != eseg_mesh {
            // Augmentation keeps face ids: every variant keeps the file's face labels.
            assert!(a.variants.iter().all(|v| v.face_labels == truth));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// An RGB PNG as this crate writes it (8-bit RGB, filter 0 on every row).
fn decode_png(bytes: &[u8]) -> Image {
    let mut i = 8;
    let (mut width, mut height, mut idat) = (0, 0, Vec::new());
    while i + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[i..i + 4].try_into().expect("len")) as usize;
        let data = &bytes[i + 8..i + 8 + len];
        match &bytes[i + 4..i + 8] {
            b"IHDR" => {
                width = u32::from_be_bytes(data[..4].try_into().expect("w")) as usize;
                height = u32::from_be_bytes(data[4..8].try_into().expect("h")) as usize;
                assert_eq!(&data[8..10], [8, 2], "8-bit RGB");
            }
            b"IDAT" => idat.extend_from_slice(data),
            _ => {}
        }
        i += 12 + len;
    }
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&idat[..])
        .read_to_end(&mut raw)
        .expect("zlib");
    assert_eq!(raw.len(), height * (1 + 3 * width));
    let mut rgb = Vec::with_capacity(3 * width * height);
    for row in raw.chunks_exact(1 + 3 * width) {
        assert_eq!(row[0], 0, "filter none");
        rgb.extend_from_slice(&row[1..]);
    }
    Image { width, height, rgb }
}

/// Whether `px` is the colour `c` shaded by a factor in `[0.3, 1]` (to rounding).
fn shade_of(px: &[u8], c: [u8; 3]) -> bool {
    let k = (0..3).max_by_key(|&k| c[k]).unwrap_or(0);
    let s = f64::from(px[k]) / f64::from(c[k].max(1));
    (0.29..=1.001).contains(&s)
        && (0..3).all(|k| (f64::from(px[k]) - s * f64::from(c[k])).abs() <= 1.5)
}

/// The pixels of tile `(row, col)` of a segmentation sheet.
fn tile(img: &Image, row: usize, col: usize) -> Vec<&[u8]> {
    (row * TILE..(row + 1) * TILE)
        .flat_map(|y| {
            let start = 3 * (y * img.width + col * TILE);
            img.rgb[start..start + 3 * TILE].chunks_exact(3)
        })
        .collect()
}

/// A tiny segmentation run: every epoch's face figures in `metrics.jsonl` and
/// `metrics.csv`, the final ones in the summary, `summary.json` and `confusion-faces.txt`;
/// `eval` gives the same face metrics and `predict` the same per-face labels; the truth of
/// each test mesh is its `.fseg` file; `plots/segmentation.png` shows 4 test meshes in
/// label colours, truth on the right.
#[test]
fn a_segmentation_run_reports_face_metrics_and_draws_its_test_meshes() {
    let (dir, root, mut config) = common::tiny_run("seg-faces", 2);
    config.task = Task::Segmentation;
    let device = default_device();
    let summary = train(&config, false, &device).expect("train");
    let faces = summary.faces.as_ref().expect("face metrics");
    assert_eq!(faces.meshes.len(), 4, "every test mesh");
    let (mut right, mut total) = (0, 0);
    for m in &faces.meshes {
        let mesh = quadmesh_core::read_mesh(&m.path).expect("mesh");
        let SegLabels::Faces(truth) = read_labels(&m.path, &mesh).expect("labels") else {
            panic!("fseg expected");
        };
        assert_eq!(m.truth, truth, "the truth is the label file");
        assert_eq!(m.predicted.len(), mesh.num_faces());
        right += m
            .truth
            .iter()
            .zip(&m.predicted)
            .filter(|(t, p)| t == p)
            .count();
        total += m.truth.len();
    }
    assert_eq!(faces.confusion.total(), total as u64);
    assert_eq!(faces.accuracy(), right as f64 / total as f64);
    assert!(faces.area_accuracy() > 0.0 && faces.area_accuracy() <= 1.0);
    let line = summary.final_line().expect("line");
    assert!(
        line.contains(", face accuracy ") && line.contains("mean IoU"),
        "{line}"
    );

    // The metrics files: the face figures of every evaluated epoch.
    let out = &config.run.out;
    let history = common::read_metrics(out);
    assert_eq!(history.len(), 2);
    for m in &history {
        assert!(m.test_face_acc.is_some() && m.test_face_area_acc.is_some());
        assert_eq!(m.test_iou.as_ref().map(Vec::len), Some(2));
    }
    let last = history.last().expect("last epoch");
    // (JSON keeps 17 significant digits: equal to the last bit or so.)
    let near = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-12,
        (a, b) => a == b,
    };
    assert!(near(last.test_face_acc, Some(faces.accuracy())));
    assert!(near(last.test_face_area_acc, Some(faces.area_accuracy())));
    assert!(near(last.test_mean_iou, faces.confusion.mean_iou()));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).expect("csv");
    let header = csv.lines().next().expect("header");
    assert!(
        header.ends_with(
            ",test_face_acc,test_face_area_acc,test_mean_iou,test_iou_0,test_iou_1,\
             test_tri_acc,test_tri_area_acc,test_soft_edge_acc"
        ),
        "{header}"
    );
    for row in csv.lines().skip(1) {
        assert_eq!(row.split(',').count(), header.split(',').count(), "{row}");
    }
    let file: SummaryFile = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json")).expect("summary.json"),
    )
    .expect("summary parses");
    let (saved, want) = (file.faces.expect("faces in summary.json"), faces.summary());
    assert!(near(Some(saved.face_acc), Some(want.face_acc)));
    assert!(near(Some(saved.face_area_acc), Some(want.face_area_acc)));
    assert!(near(saved.mean_iou, want.mean_iou));
    assert_eq!(saved.iou.len(), want.iou.len());
    for (a, b) in saved.iou.iter().zip(&want.iou) {
        assert!(near(*a, *b));
    }
    let text = std::fs::read_to_string(out.join("confusion-faces.txt")).expect("faces txt");
    assert!(
        text.contains("face accuracy") && text.contains("IoU:"),
        "{text}"
    );

    // eval and predict of the final model agree with the run's figures.
    let report =
        eval_with(&out.join("last"), &root, &EvalOptions::default(), &device).expect("eval");
    let again = report.faces.as_ref().expect("eval's face metrics");
    assert_eq!(again.confusion, faces.confusion);
    assert_eq!(again.meshes, faces.meshes);
    let first = &faces.meshes[0];
    let (_, preds) = predict(
        &out.join("last"),
        std::slice::from_ref(&first.path),
        &device,
    )
    .expect("predict");
    assert_eq!(preds[0].face_labels, first.predicted);

    // The picture: 4 rows of predicted | truth, only background, frame and shaded label
    // colours; each truth tile shows both labels.
    let png = std::fs::read(out.join("plots/segmentation.png")).expect("png");
    let img = decode_png(&png);
    assert_eq!((img.width, img.height), (2 * TILE, 4 * TILE));
    let colours = [label_colour(0), label_colour(1)];
    for px in img.rgb.chunks_exact(3) {
        assert!(
            px == BACKGROUND || px == FRAME || colours.iter().any(|&c| shade_of(px, c)),
            "pixel {px:?} is no label colour"
        );
    }
    for row in 0..4 {
        let truth = tile(&img, row, 1);
        for (k, &c) in colours.iter().enumerate() {
            let n = truth.iter().filter(|px| shade_of(px, c)).count();
            assert!(n > 100, "row {row}: {n} pixels of label {k} in the truth");
        }
        let predicted = tile(&img, row, 0);
        assert!(
            predicted
                .iter()
                .any(|px| colours.iter().any(|&c| shade_of(px, c)))
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A classification run's files have no face figures (their format is unchanged).
#[test]
fn a_classification_run_has_no_face_figures() {
    let (dir, _, config) = common::tiny_run("seg-cls", 1);
    let summary = train(&config, false, &default_device()).expect("train");
    assert!(summary.faces.is_none());
    let out = &config.run.out;
    let jsonl = std::fs::read_to_string(out.join("metrics.jsonl")).expect("jsonl");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).expect("csv");
    let json = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(
        !jsonl.contains("face") && !json.contains("face"),
        "{jsonl}\n{json}"
    );
    assert_eq!(csv.lines().next(), Some(EpochMetrics::CSV_HEADER));
    assert!(!out.join("plots/segmentation.png").exists());
    assert!(!out.join("confusion-faces.txt").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
