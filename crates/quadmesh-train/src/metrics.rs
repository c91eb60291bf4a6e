//! Per-epoch metrics, the confusion matrix (paper table 3) and the face metrics of a
//! segmenter.
//!
//! # Face metrics of a segmenter
//! The segmenter predicts per edge; its prediction for a **face** of the quad mesh is the
//! label of the largest mean class probability over the face's edges (the softmax of each
//! edge's logits, averaged over the face's 4 edges; ties go to the smaller label):
//! [`face_predictions`]. A face's true label is its `.fseg` label, or with `.eseg` labels
//! the majority label of its edges ([`crate::dataset::face_labels_from_edges`]). Over the
//! test split, [`FaceMetrics`] counts the face confusion matrix (faces, not area), the
//! face accuracy plain and area-weighted (each face weighted by its area, the length of its
//! vector area), and per label the intersection over union
//! `IoU = right / (right + wrongly predicted as it + wrongly predicted as another)` on face
//! counts, with its mean over the labels that occur in the truth or the prediction
//! ([`Confusion::iou`], [`Confusion::mean_iou`]). It also keeps every test mesh's per-face
//! prediction ([`MeshFaces`]), for figures and for metrics on other meshes (for example
//! the triangle mesh a quad mesh was converted from).

use std::path::PathBuf;

use quadmesh_core::{FaceId, Mesh};
use serde::{Deserialize, Serialize};

/// What one epoch measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// 1-based epoch.
    pub epoch: usize,
    /// Learning rate used in this epoch.
    pub lr: f64,
    /// Mean training cross-entropy over the epoch's batches (weighted by samples).
    pub train_loss: f64,
    /// Training accuracy (meshes for classification, edges for segmentation), in 0..=1.
    pub train_acc: f64,
    /// Test loss, when evaluated this epoch.
    pub test_loss: Option<f64>,
    /// Test accuracy, when evaluated this epoch.
    pub test_acc: Option<f64>,
    /// Wall-clock seconds of the epoch's training pass.
    pub train_seconds: f64,
    /// Wall-clock seconds of the evaluation (0 when not evaluated).
    pub eval_seconds: f64,
    /// Segmentation, when evaluated: test face accuracy (see the module docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_face_acc: Option<f64>,
    /// Segmentation, when evaluated: test face accuracy weighted by face area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_face_area_acc: Option<f64>,
    /// Segmentation, when evaluated: mean of the per-label face IoU.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_mean_iou: Option<f64>,
    /// Segmentation, when evaluated: per label its face IoU (`None` for a label in neither
    /// the truth nor the prediction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_iou: Option<Vec<Option<f64>>>,
    /// Segmentation on converted meshes, when evaluated: face accuracy on the original
    /// triangles (each takes its covering quad's prediction; [`crate::transfer`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_tri_acc: Option<f64>,
    /// The same weighted by triangle area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_tri_area_acc: Option<f64>,
    /// MeshCNN's edge accuracy against the soft labels of the original triangle meshes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_soft_edge_acc: Option<f64>,
}

impl EpochMetrics {
    /// CSV header matching [`EpochMetrics::csv_row`].
    pub const CSV_HEADER: &'static str =
        "epoch,lr,train_loss,train_acc,test_loss,test_acc,train_seconds,eval_seconds";

    /// One CSV row (empty cells when not evaluated).
    #[must_use]
    pub fn csv_row(&self) -> String {
        let opt = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
        format!(
            "{},{:.6e},{:.6},{:.6},{},{},{:.3},{:.3}",
            self.epoch,
            self.lr,
            self.train_loss,
            self.train_acc,
            opt(self.test_loss),
            opt(self.test_acc),
            self.train_seconds,
            self.eval_seconds
        )
    }

    /// [`EpochMetrics::CSV_HEADER`] followed, for a segmentation run of `parts` labels, by
    /// `test_face_acc,test_face_area_acc,test_mean_iou,test_iou_0,...` (one IoU column per
    /// label) and `test_tri_acc,test_tri_area_acc,test_soft_edge_acc` (empty without
    /// original triangles), the columns of [`EpochMetrics::csv_row_parts`].
    #[must_use]
    pub fn csv_header(parts: Option<usize>) -> String {
        let mut s = Self::CSV_HEADER.to_owned();
        if let Some(n) = parts {
            s.push_str(",test_face_acc,test_face_area_acc,test_mean_iou");
            for k in 0..n {
                s.push_str(&format!(",test_iou_{k}"));
            }
            s.push_str(",test_tri_acc,test_tri_area_acc,test_soft_edge_acc");
        }
        s
    }

    /// [`EpochMetrics::csv_row`] with, for `parts = Some(n)`, the `n + 3` face columns of
    /// [`EpochMetrics::csv_header`] (empty cells when not evaluated).
    #[must_use]
    pub fn csv_row_parts(&self, parts: Option<usize>) -> String {
        let mut s = self.csv_row();
        if let Some(n) = parts {
            let opt = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
            for v in [
                self.test_face_acc,
                self.test_face_area_acc,
                self.test_mean_iou,
            ] {
                s.push(',');
                s.push_str(&opt(v));
            }
            for k in 0..n {
                s.push(',');
                let iou = self
                    .test_iou
                    .as_ref()
                    .and_then(|v| v.get(k).copied().flatten());
                s.push_str(&opt(iou));
            }
            for v in [
                self.test_tri_acc,
                self.test_tri_area_acc,
                self.test_soft_edge_acc,
            ] {
                s.push(',');
                s.push_str(&opt(v));
            }
        }
        s
    }

    /// Sets the original-triangle figures of `t`.
    pub fn set_triangles(&mut self, t: &crate::transfer::TriangleMetrics) {
        self.test_tri_acc = t.face_accuracy();
        self.test_tri_area_acc = t.face_area_accuracy();
        self.test_soft_edge_acc = t.edge_accuracy();
    }

    /// Sets the face figures of `faces` (a segmentation evaluation).
    pub fn set_faces(&mut self, faces: &FaceMetrics) {
        self.test_face_acc = Some(faces.accuracy());
        self.test_face_area_acc = Some(faces.area_accuracy());
        self.test_mean_iou = faces.confusion.mean_iou();
        self.test_iou = Some(faces.confusion.iou());
    }
}

/// A confusion matrix: `counts[true][predicted]`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confusion {
    /// Class names.
    pub classes: Vec<String>,
    /// `counts[t][p]`: samples of true class `t` predicted as `p`.
    pub counts: Vec<Vec<u64>>,
}

impl Confusion {
    /// An all-zero matrix.
    #[must_use]
    pub fn new(classes: Vec<String>) -> Self {
        let n = classes.len();
        Self {
            classes,
            counts: vec![vec![0; n]; n],
        }
    }

    /// Counts one sample (out-of-range classes are ignored).
    pub fn add(&mut self, truth: usize, predicted: usize) {
        if let Some(row) = self.counts.get_mut(truth)
            && let Some(c) = row.get_mut(predicted)
        {
            *c += 1;
        }
    }

    /// Samples counted.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Overall accuracy (0 when empty).
    #[must_use]
    pub fn accuracy(&self) -> f64 {
        let right: u64 = (0..self.counts.len()).map(|i| self.counts[i][i]).sum();
        right as f64 / self.total().max(1) as f64
    }

    /// Per class its intersection over union, `counts[k][k] / (row k + column k -
    /// counts[k][k])`; `None` for a class that is neither true nor predicted for any sample.
    #[must_use]
    pub fn iou(&self) -> Vec<Option<f64>> {
        (0..self.counts.len())
            .map(|k| {
                let right = self.counts[k][k];
                let truth: u64 = self.counts[k].iter().sum();
                let predicted: u64 = self.counts.iter().map(|row| row[k]).sum();
                let union = truth + predicted - right;
                (union > 0).then(|| right as f64 / union as f64)
            })
            .collect()
    }

    /// The mean of [`Confusion::iou`] over the classes it is defined for (`None` when empty).
    #[must_use]
    pub fn mean_iou(&self) -> Option<f64> {
        let defined: Vec<f64> = self.iou().into_iter().flatten().collect();
        (!defined.is_empty()).then(|| defined.iter().sum::<f64>() / defined.len() as f64)
    }

    /// Row-normalised fractions: `rates[t][p]` = share of class `t` predicted as `p`.
    #[must_use]
    pub fn rates(&self) -> Vec<Vec<f64>> {
        self.counts
            .iter()
            .map(|row| {
                let n = row.iter().sum::<u64>().max(1) as f64;
                row.iter().map(|&c| c as f64 / n).collect()
            })
            .collect()
    }

    /// CSV: header `true\predicted,<classes>`, then per true class its percentages (as the
    /// paper's table 3), then a block of raw counts.
    #[must_use]
    pub fn to_csv(&self) -> String {
        let mut s = format!("true\\predicted,{}\n", self.classes.join(","));
        for (name, row) in self.classes.iter().zip(self.rates()) {
            let cells: Vec<String> = row.iter().map(|r| format!("{:.1}", 100.0 * r)).collect();
            s.push_str(&format!("{name},{}\n", cells.join(",")));
        }
        s.push_str(&format!("\ncounts,{}\n", self.classes.join(",")));
        for (name, row) in self.classes.iter().zip(&self.counts) {
            let cells: Vec<String> = row.iter().map(u64::to_string).collect();
            s.push_str(&format!("{name},{}\n", cells.join(",")));
        }
        s
    }

    /// A text table like the paper's table 3 (percent of each true class per predicted class).
    #[must_use]
    pub fn to_table(&self) -> String {
        let w = self
            .classes
            .iter()
            .map(String::len)
            .max()
            .unwrap_or(0)
            .max(7);
        let mut s = format!("{:>w$} |", "true\\pred");
        for c in &self.classes {
            s.push_str(&format!(" {c:>w$}"));
        }
        s.push_str(&format!(" | {:>6}\n", "n"));
        s.push_str(&"-".repeat(s.len().saturating_sub(1)));
        s.push('\n');
        for ((name, row), counts) in self.classes.iter().zip(self.rates()).zip(&self.counts) {
            s.push_str(&format!("{name:>w$} |"));
            for r in row {
                s.push_str(&format!(" {:>w$}", format!("{:.0}%", 100.0 * r)));
            }
            s.push_str(&format!(" | {:>6}\n", counts.iter().sum::<u64>()));
        }
        s.push_str(&format!(
            "accuracy {:.2}% over {} samples\n",
            100.0 * self.accuracy(),
            self.total()
        ));
        s
    }
}

/// One test mesh's faces: its true and its predicted label per face, in the face order of
/// the mesh file (the order of a `.fseg` file).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshFaces {
    /// The mesh file.
    pub path: PathBuf,
    /// True label per face.
    pub truth: Vec<u32>,
    /// Predicted label per face ([`face_predictions`]).
    pub predicted: Vec<u32>,
}

/// The face metrics of a segmenter on a set of meshes (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct FaceMetrics {
    /// Face confusion matrix (counts of faces).
    pub confusion: Confusion,
    /// Total area of the rightly predicted faces.
    pub area_right: f64,
    /// Total area of the faces.
    pub area_total: f64,
    /// Every mesh's faces, in the order they were added (the test split's order).
    pub meshes: Vec<MeshFaces>,
}

impl FaceMetrics {
    /// Nothing counted yet, for the labels `classes`.
    #[must_use]
    pub fn new(classes: Vec<String>) -> Self {
        Self {
            confusion: Confusion::new(classes),
            area_right: 0.0,
            area_total: 0.0,
            meshes: Vec::new(),
        }
    }

    /// Counts the faces of `mesh` (compact, faces `0..F`): `truth` and `predicted` hold one
    /// label per face.
    pub fn add(&mut self, path: PathBuf, mesh: &Mesh, truth: Vec<u32>, predicted: Vec<u32>) {
        for (f, (&t, &p)) in mesh.faces().zip(truth.iter().zip(&predicted)) {
            self.confusion.add(t as usize, p as usize);
            let area = face_area(mesh, f);
            self.area_total += area;
            if t == p {
                self.area_right += area;
            }
        }
        self.meshes.push(MeshFaces {
            path,
            truth,
            predicted,
        });
    }

    /// Face accuracy (0 when empty).
    #[must_use]
    pub fn accuracy(&self) -> f64 {
        self.confusion.accuracy()
    }

    /// Area-weighted face accuracy (0 when the faces have no area).
    #[must_use]
    pub fn area_accuracy(&self) -> f64 {
        if self.area_total > 0.0 {
            self.area_right / self.area_total
        } else {
            0.0
        }
    }

    /// The figures for `summary.json`.
    #[must_use]
    pub fn summary(&self) -> FaceSummary {
        FaceSummary {
            face_acc: self.accuracy(),
            face_area_acc: self.area_accuracy(),
            mean_iou: self.confusion.mean_iou(),
            iou: self.confusion.iou(),
            tri_acc: None,
            tri_area_acc: None,
            soft_edge_acc: None,
        }
    }

    /// A text report: the face confusion table, then the face accuracy plain and
    /// area-weighted, then each label's IoU and their mean.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut s = self.confusion.to_table();
        s.push_str(&format!(
            "face accuracy {:.2}% (area-weighted {:.2}%) over {} faces of {} meshes\nIoU:",
            100.0 * self.accuracy(),
            100.0 * self.area_accuracy(),
            self.confusion.total(),
            self.meshes.len()
        ));
        for (name, iou) in self.confusion.classes.iter().zip(self.confusion.iou()) {
            match iou {
                Some(v) => s.push_str(&format!(" {name} {:.2}%", 100.0 * v)),
                None => s.push_str(&format!(" {name} -")),
            }
        }
        match self.confusion.mean_iou() {
            Some(v) => s.push_str(&format!(", mean {:.2}%\n", 100.0 * v)),
            None => s.push_str(", mean -\n"),
        }
        s
    }
}

/// The face figures of a segmentation run in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceSummary {
    /// Test face accuracy, 0..=1.
    pub face_acc: f64,
    /// Test face accuracy weighted by face area, 0..=1.
    pub face_area_acc: f64,
    /// Mean per-label face IoU.
    pub mean_iou: Option<f64>,
    /// Per label its face IoU (`None`: the label is in neither truth nor prediction).
    pub iou: Vec<Option<f64>>,
    /// Meshes converted from labelled triangle meshes: the final epoch's face accuracy on
    /// the original triangles ([`EpochMetrics::test_tri_acc`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tri_acc: Option<f64>,
    /// The same weighted by triangle area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tri_area_acc: Option<f64>,
    /// MeshCNN's edge accuracy against the soft labels of the original triangle meshes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soft_edge_acc: Option<f64>,
}

/// The area of face `f`: half the length of its vector area (the sum of `p_i x p_(i+1)`
/// over its corners; for a quad, half the cross product of its diagonals).
#[must_use]
pub fn face_area(mesh: &Mesh, f: FaceId) -> f64 {
    0.5 * face_vector_area(mesh, f).length()
}

/// Twice the vector area of face `f` (its normal times twice its area).
#[must_use]
pub fn face_vector_area(mesh: &Mesh, f: FaceId) -> glam::DVec3 {
    let corners: Vec<glam::DVec3> = mesh.face_vertices(f).map(|v| mesh.position(v)).collect();
    let mut sum = glam::DVec3::ZERO;
    for (k, &a) in corners.iter().enumerate() {
        sum += a.cross(corners[(k + 1) % corners.len()]);
    }
    sum
}

/// The predicted label of every face of `mesh` (compact, edges `0..E` in the order of the
/// rows of `edge_probabilities`, which holds `classes` class probabilities per edge,
/// row-major): the label of the largest mean probability over the face's edges, the
/// smaller label on a tie.
#[must_use]
pub fn face_predictions(mesh: &Mesh, edge_probabilities: &[f32], classes: usize) -> Vec<u32> {
    let mut mean = vec![0.0f64; classes];
    mesh.faces()
        .map(|f| {
            mean.fill(0.0);
            for h in mesh.face_halfedges(f) {
                let e = h.edge().index();
                if let Some(row) = edge_probabilities.get(e * classes..(e + 1) * classes) {
                    for (m, &p) in mean.iter_mut().zip(row) {
                        *m += f64::from(p);
                    }
                }
            }
            first_argmax(&mean) as u32
        })
        .collect()
}

/// The index of the largest value (the first of equals; 0 when empty).
fn first_argmax(row: &[f64]) -> usize {
    let mut best = 0;
    for (k, &v) in row.iter().enumerate() {
        if v > row[best] {
            best = k;
        }
    }
    best
}
