//! `quadmesh convert` on MeshCNN's segmentation layout (COSEG as shipped:
//! `{train,test}/<id>.obj` beside `seg/<id>.eseg` and `sseg/<id>.seseg`), on a labelled
//! single file and on a labelled set without classes; `quadmesh train --task segmentation`
//! on the result. Every input is made here: small triangulated tori whose edge labels follow
//! MeshCNN's numbering (quadmesh-core's `MeshcnnEdges`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use quadmesh_core::Source;
use quadmesh_core::labels::{MeshcnnEdges, write_label_file};

const LABELS: u32 = 3;

fn quadmesh(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadmesh"))
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .expect("run quadmesh")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

struct Dir(PathBuf);

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp_dir(tag: &str) -> Dir {
    let d = std::env::temp_dir().join(format!("quadmesh-coseg-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    Dir(d)
}

/// A torus of `n x m` quads, each cut into two triangles, as OBJ text; and the label of
/// each triangle by design: three bands around the big circle, and (with `island`) one
/// triangle of the third label inside the first band, an odd region.
fn torus(n: usize, m: usize, island: bool) -> (String, Vec<u32>) {
    let (big, small) = (2.0 + 0.05 * n as f64, 0.7);
    let angle = |k: usize, of: usize| std::f64::consts::TAU * k as f64 / of as f64;
    let mut s: String = (0..n * m)
        .map(|k| {
            let (u, v) = (angle(k / m, n), angle(k % m, m));
            let r = big + small * v.cos();
            format!("v {} {} {}\n", r * u.cos(), r * u.sin(), small * v.sin())
        })
        .collect();
    let mut labels = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let id = |a: usize, b: usize| (a % n) * m + (b % m) + 1;
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            s += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
            let band = (3 * i / n) as u32;
            labels.push(if island && i == 1 && j == 1 { 2 } else { band });
            labels.push(band);
        }
    }
    (s, labels)
}

/// One labelled mesh in MeshCNN's layout under `set`: `split/<id>.obj`, `seg/<id>.eseg`
/// (1-based edge labels in MeshCNN's order: each edge takes the label of its first face),
/// `sseg/<id>.seseg` (one-hot rows). Returns the triangles' face labels that MeshCNN's
/// majority rule gives back from those edge labels (what the conversion must carry).
fn meshcnn_mesh(set: &Path, split: &str, id: &str, n: usize, island: bool) -> Vec<u32> {
    let (obj, faces) = torus(n, 6, island);
    for d in [split, "seg", "sseg"] {
        std::fs::create_dir_all(set.join(d)).expect("mkdir");
    }
    std::fs::write(set.join(split).join(format!("{id}.obj")), &obj).expect("write obj");
    let soup = quadmesh_core::parse_obj(&obj, &Source::file(format!("{id}.obj"))).expect("soup");
    let edges = MeshcnnEdges::of_soup(&soup).expect("MeshCNN edges");
    let edge_labels: Vec<u32> = (0..edges.num_edges())
        .map(|e| {
            let f = edges.edge_faces(e)[0].expect("an edge has a face");
            faces[f]
        })
        .collect();
    write_label_file(set.join("seg").join(format!("{id}.eseg")), &edge_labels, 1).expect("eseg");
    let mut soft = String::new();
    for &l in &edge_labels {
        let row: Vec<&str> = (0..LABELS)
            .map(|k| if k == l { "1" } else { "0" })
            .collect();
        soft += &row.join(" ");
        soft.push('\n');
    }
    std::fs::write(set.join("sseg").join(format!("{id}.seseg")), soft).expect("seseg");
    edges.face_labels(&edge_labels).expect("face labels")
}

/// A tiny MeshCNN-layout set: 3 train and 1 test meshes; returns (split, id, face labels).
fn meshcnn_set(set: &Path) -> Vec<(&'static str, &'static str, Vec<u32>)> {
    [
        ("train", "1", 9, true),
        ("train", "2", 12, false),
        ("train", "10", 9, false),
        ("test", "3", 12, true),
    ]
    .into_iter()
    .map(|(split, id, n, island)| (split, id, meshcnn_mesh(set, split, id, n, island)))
    .collect()
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(str::to_owned)
        .collect()
}

fn numbers(path: &Path) -> Vec<u32> {
    lines(path)
        .iter()
        .map(|l| {
            l.trim()
                .parse()
                .unwrap_or_else(|_| panic!("{}: `{l}`", path.display()))
        })
        .collect()
}

fn face_count(obj: &Path) -> usize {
    lines(obj).iter().filter(|l| l.starts_with("f ")).count()
}

/// The label files of a converted mesh `OUT/<split>/<id>.obj` agree with it and with the
/// input's face labels: one `.fseg` label per quad, in range; one `.cover` line per input
/// triangle, naming a quad that carries the triangle's label.
fn check_output(out: &Path, split: &str, id: &str, input_labels: &[u32]) {
    let obj = out.join(split).join(format!("{id}.obj"));
    let quads = face_count(&obj);
    let fseg = numbers(&obj.with_extension("fseg"));
    assert_eq!(fseg.len(), quads, "{}: one label per quad", obj.display());
    assert!(
        fseg.iter().all(|&l| l < LABELS),
        "{}: labels in range",
        obj.display()
    );
    let cover = numbers(&obj.with_extension("cover"));
    assert_eq!(
        cover.len(),
        input_labels.len(),
        "{}: one line per triangle",
        obj.display()
    );
    for (t, (&q, &label)) in cover.iter().zip(input_labels).enumerate() {
        assert!(
            (q as usize) < quads,
            "{}: triangle {t} -> quad {q}",
            obj.display()
        );
        assert_eq!(
            fseg[q as usize],
            label,
            "{}: triangle {t}'s quad {q}",
            obj.display()
        );
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(obj.with_extension("source.json")).expect("json"),
    )
    .expect("source.json parses");
    let mesh = json["mesh"].as_str().expect("mesh path");
    assert!(mesh.ends_with(&format!("{split}/{id}.obj")), "{json}");
    for (key, file) in [
        ("labels", format!("seg/{id}.eseg")),
        ("soft_labels", format!("sseg/{id}.seseg")),
    ] {
        let path = json[key]
            .as_str()
            .unwrap_or_else(|| panic!("{key}: {json}"));
        assert!(path.ends_with(&file), "{key}: {json}");
    }
    assert_eq!(json["input_faces"], input_labels.len());
    assert_eq!(json["output_faces"], quads);
    assert_eq!(json["first_label"], 1);
    assert_eq!(json["num_labels"], LABELS);
}

/// A tiny config (1 epoch, 2 levels of 8 channels; valid for both tasks) with its cache
/// under `dir`.
fn tiny_config(dir: &Path) -> PathBuf {
    let text = format!(
        "seed = 1\nepochs = 1\n\n[data]\ncache_dir = {:?}\n\n[augment]\nnum_aug = 1\n\n\
         [model]\nchannels = [8, 8]\npool_targets = [80, 60]\nnorm_groups = 4\n\n\
         [optim]\nbatch_size = 2\n\n[run]\nprogress = false\nverbose = false\nexport_pooled = 0\n",
        dir.join("cache").display().to_string()
    );
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).expect("write config");
    path
}

#[test]
fn meshcnn_layout_converts_with_labels_and_trains() {
    let d = temp_dir("layout");
    let set = d.0.join("coseg_tiny");
    let meshes = meshcnn_set(&set);
    let out = d.0.join("out");
    let o = quadmesh(&[
        &"convert",
        &set,
        &out,
        &"--num-labels",
        &"3",
        &"--target-edges",
        &"150",
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("converted 4 meshes, 0 failed"), "{stdout}");
    assert!(stdout.contains("labels (MeshCNN edges"), "{stdout}");
    // The split is kept, nothing else is written at the top.
    let mut top: Vec<String> = std::fs::read_dir(&out)
        .expect("out")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(top, ["test", "train"]);
    for (split, id, labels) in &meshes {
        check_output(&out, split, id, labels);
    }
    // --target-edges is honoured: test/3 (12 x 6 quads, 216 triangle edges, an odd label
    // region, so split 1 -> 4 to 864 edges) is simplified to about 150.
    let edges = face_count(&out.join("test/3.obj")) * 2;
    assert!(edges <= 200, "simplified to {edges} edges");

    // Training reads the set without classes.
    let run = d.0.join("run");
    let o = quadmesh(&[
        &"train",
        &"--task",
        &"segmentation",
        &"--config",
        &tiny_config(&d.0),
        &"--data",
        &out,
        &"--out",
        &run,
        &"--epochs",
        &"4",
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "train: {stdout}\n{stderr}");
    assert!(run.join("last/model.json").is_file(), "a model was written");
    assert!(stdout.contains("face accuracy"), "{stdout}");
    // Every evaluated epoch is also scored on the original triangles, and `best/` is the
    // epoch of the best triangle face accuracy.
    let epochs: Vec<serde_json::Value> = std::fs::read_to_string(run.join("metrics.jsonl"))
        .expect("metrics.jsonl")
        .lines()
        .map(|l| serde_json::from_str(l).expect("json line"))
        .collect();
    assert!(!epochs.is_empty());
    let tri: Vec<f64> = epochs
        .iter()
        .map(|e| {
            e["test_tri_acc"]
                .as_f64()
                .expect("test_tri_acc every epoch")
        })
        .collect();
    assert!(epochs.iter().all(|e| e["test_soft_edge_acc"].is_f64()));
    assert!(tri.iter().all(|a| (0.0..=1.0).contains(a)));
    let csv = std::fs::read_to_string(run.join("metrics.csv")).expect("metrics.csv");
    assert!(
        csv.lines()
            .next()
            .expect("header")
            .ends_with(",test_tri_acc,test_tri_area_acc,test_soft_edge_acc")
    );
    // summary.json carries the final epoch's triangle figures.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("summary.json")).expect("summary.json"),
    )
    .expect("json");
    let last = epochs.last().expect("an epoch");
    for (key, metric) in [
        ("tri_acc", "test_tri_acc"),
        ("tri_area_acc", "test_tri_area_acc"),
        ("soft_edge_acc", "test_soft_edge_acc"),
    ] {
        assert_eq!(summary["faces"][key], last[metric], "{key}");
        assert!(summary["faces"][key].is_f64(), "{key}");
    }
    let best: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("best/model.json")).expect("best/model.json"),
    )
    .expect("json");
    let best_epoch = best["epoch"].as_u64().expect("epoch") as usize;
    let top = tri.iter().copied().fold(f64::MIN, f64::max);
    assert_eq!(tri[best_epoch - 1], top, "best/ is the best triangle epoch");

    // The quad labels carried back to the original triangles: the truth itself scores
    // 100% on the triangles and on MeshCNN's soft-labelled edges; one label everywhere
    // scores less; `eval` prints the figures.
    for (split, id, _) in &meshes {
        let quad = out.join(split).join(format!("{id}.obj"));
        let truth = numbers(&quad.with_extension("fseg"));
        let mut right = quadmesh_train::transfer::TriangleMetrics::default();
        assert!(right.add(&quad, &truth).expect("scores"));
        assert_eq!(right.face_accuracy(), Some(1.0), "{split}/{id}");
        assert_eq!(right.edge_accuracy(), Some(1.0), "{split}/{id}");
        assert_eq!(right.faces, lines(&quad.with_extension("cover")).len());
        let mut zero = quadmesh_train::transfer::TriangleMetrics::default();
        zero.add(&quad, &vec![0; truth.len()]).expect("scores");
        assert!(zero.face_accuracy().expect("faces") < 1.0, "{split}/{id}");
    }
    let o = quadmesh(&[&"eval", &run, &out]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "eval: {stdout}\n{stderr}");
    assert!(
        stdout.contains("original triangles of 1 test mesh ("),
        "{stdout}"
    );
    assert!(
        stdout.contains("edge accuracy against the soft labels "),
        "{stdout}"
    );

    // Classification needs classes: one line saying so.
    let o = quadmesh(&[
        &"train",
        &"--config",
        &tiny_config(&d.0),
        &"--data",
        &out,
        &"--out",
        &d.0.join("run-cls"),
    ]);
    let (_, stderr) = text(&o);
    assert!(!o.status.success());
    let errors: Vec<&str> = stderr.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains("without classes") && errors[0].contains(&*out.to_string_lossy()),
        "{stderr}"
    );

    // Converted again (split), the set without classes keeps its labels (`.fseg` beside).
    let again = d.0.join("again");
    let o = quadmesh(&[&"convert", &out, &again, &"--method", &"split"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("labels (faces"), "{stdout}");
    for (split, id, _) in &meshes {
        let before = numbers(&out.join(split).join(format!("{id}.fseg")));
        let obj = again.join(split).join(format!("{id}.obj"));
        let after = numbers(&obj.with_extension("fseg"));
        assert_eq!(after.len(), face_count(&obj));
        let cover = numbers(&obj.with_extension("cover"));
        assert_eq!(cover.len(), before.len());
        for (f, &q) in cover.iter().enumerate() {
            assert_eq!(after[q as usize], before[f], "{split}/{id}: face {f}");
        }
    }
}

#[test]
fn one_labelled_file_is_converted_with_its_labels() {
    let d = temp_dir("file");
    let set = d.0.join("set");
    let labels = meshcnn_mesh(&set, "train", "7", 9, true);
    // Found in ../seg/ by itself.
    let out = d.0.join("a.obj");
    let o = quadmesh(&[
        &"convert",
        &set.join("train/7.obj"),
        &out,
        &"--num-labels",
        &"3",
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let fseg = numbers(&d.0.join("a.fseg"));
    assert_eq!(fseg.len(), face_count(&out));
    let cover = numbers(&d.0.join("a.cover"));
    assert_eq!(cover.len(), labels.len());
    assert!(
        cover
            .iter()
            .zip(&labels)
            .all(|(&q, &l)| fseg[q as usize] == l)
    );
    // --labels with a .fseg for a mesh elsewhere.
    let plain = d.0.join("plain.obj");
    std::fs::copy(set.join("train/7.obj"), &plain).expect("copy");
    let given = d.0.join("given.fseg");
    write_label_file(&given, &labels, 0).expect("fseg");
    let out = d.0.join("b.obj");
    let o = quadmesh(&[&"convert", &plain, &out, &"--labels", &given]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert_eq!(numbers(&d.0.join("b.fseg")).len(), face_count(&out));
    // Without labels anywhere: the plain conversion, no label files.
    let o = quadmesh(&[&"convert", &plain, &d.0.join("c.obj")]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(!d.0.join("c.fseg").exists());
    // --labels with a folder: a usage error.
    let o = quadmesh(&[&"convert", &set, &d.0.join("f"), &"--labels", &given]);
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert!(text(&o).1.contains("is for one mesh"), "{:?}", text(&o));
    // A --labels file of another kind, and one of the wrong length.
    let o = quadmesh(&[&"convert", &plain, &d.0.join("d.obj"), &"--labels", &plain]);
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    write_label_file(&given, &labels[1..], 0).expect("fseg");
    let o = quadmesh(&[&"convert", &plain, &d.0.join("e.obj"), &"--labels", &given]);
    let (_, stderr) = text(&o);
    assert!(!o.status.success());
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("given.fseg") && stderr.contains("faces"),
        "{stderr}"
    );
    assert!(!d.0.join("e.obj").exists() && !d.0.join("e.fseg").exists());
}

/// Each bad label file is one error line naming the mesh and the label file (and its line
/// where there is one); the other meshes still convert; the exit status is non-zero.
#[test]
fn bad_label_files_are_one_line_each() {
    let d = temp_dir("bad");
    let eseg_text = |set: &Path| std::fs::read_to_string(set.join("seg/2.eseg")).expect("eseg");
    type Spoil = fn(&Path, &str);
    let cases: [(&str, Spoil, &str); 6] = [
        (
            "missing",
            |set, _| std::fs::remove_file(set.join("seg/2.eseg")).expect("rm"),
            "no segmentation labels",
        ),
        (
            "missing soft",
            |set, _| std::fs::remove_file(set.join("sseg/2.seseg")).expect("rm"),
            "2.seseg",
        ),
        (
            "one row too many",
            |set, t| std::fs::write(set.join("seg/2.eseg"), format!("{t}1\n")).expect("w"),
            "label rows, but the mesh has",
        ),
        (
            "one row too few",
            |set, t| {
                let cut = t.trim_end().rfind('\n').expect("lines");
                std::fs::write(set.join("seg/2.eseg"), &t[..=cut]).expect("w")
            },
            "label rows, but the mesh has",
        ),
        (
            "out of range",
            |set, t| std::fs::write(set.join("seg/2.eseg"), t.replacen('1', "4", 1)).expect("w"),
            "out of range",
        ),
        (
            "not an integer",
            |set, t| std::fs::write(set.join("seg/2.eseg"), t.replacen('1', "x", 1)).expect("w"),
            "not an integer",
        ),
    ];
    for (k, (what, spoil, problem)) in cases.into_iter().enumerate() {
        let set = d.0.join(format!("set{k}"));
        meshcnn_set(&set);
        let text_before = eseg_text(&set);
        spoil(&set, &text_before);
        let out = d.0.join(format!("out{k}"));
        let o = quadmesh(&[&"convert", &set, &out, &"--num-labels", &"3"]);
        let (stdout, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{what}: {stdout}\n{stderr}");
        let errors: Vec<&str> = stderr.lines().collect();
        assert_eq!(errors.len(), 1, "{what}: {stderr}");
        let line = errors[0];
        assert!(
            line.starts_with("error: ") && line.contains("train/2.obj"),
            "{what}: {line}"
        );
        assert!(line.contains(problem), "{what}: {line}");
        if what != "missing soft" {
            assert!(line.contains("2.eseg"), "{what}: {line}");
        }
        if matches!(what, "one row too many" | "out of range" | "not an integer") {
            assert!(
                line.contains("2.eseg:"),
                "{what}: the line is named: {line}"
            );
        }
        assert!(
            stdout.contains("converted 3 meshes, 1 failed"),
            "{what}: {stdout}"
        );
        assert!(
            !out.join("train/2.obj").exists(),
            "{what}: nothing written for the bad mesh"
        );
        assert!(
            out.join("train/10.fseg").is_file() && out.join("test/3.cover").is_file(),
            "{what}"
        );
    }
    // A labelled set without classes in which one mesh lacks its labels.
    let set = d.0.join("plain");
    for (split, id) in [("train", "a"), ("train", "b"), ("test", "c")] {
        let (obj, labels) = torus(9, 6, false);
        std::fs::create_dir_all(set.join(split)).expect("mkdir");
        std::fs::write(set.join(split).join(format!("{id}.obj")), obj).expect("obj");
        if id != "b" {
            write_label_file(set.join(split).join(format!("{id}.fseg")), &labels, 0).expect("fseg");
        }
    }
    let o = quadmesh(&[&"convert", &set, &d.0.join("plain-out")]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("train/b.obj") && stderr.contains("b.fseg"),
        "{stderr}"
    );
    assert!(d.0.join("plain-out/train/a.fseg").is_file());
}
