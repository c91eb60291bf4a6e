//! A segmenter's quad predictions carried back to the original triangle meshes that
//! `quadmesh convert` made the quad meshes from, and scored there as the literature scores
//! COSEG.
//!
//! A converted labelled mesh `<id>.obj` lies beside `<id>.cover` (one line per original
//! triangle, in file order: the 0-based index of the quad that covers it) and
//! `<id>.source.json` (the absolute paths of the original mesh, its label file and its soft
//! label file, the label format and range; written by the conversion, docs/LABELS.md).
//! For each such test mesh:
//! - every original triangle takes the label predicted for its covering quad, and is right
//!   when that is its own label (the triangle's label from the original labels: MeshCNN's
//!   `.eseg` by the majority of its edges, or a `.fseg`); counted plainly and weighted by
//!   the triangle's area;
//! - with a soft label file (MeshCNN's `.seseg`), every edge of the original mesh in
//!   MeshCNN's numbering takes the predicted label of its first face (in file order), and
//!   is right when that label is acceptable for it (MeshCNN's edge accuracy against the soft
//!   labels).
//!
//! Test meshes without `<id>.source.json` are left out; with none, there is no figure.

use std::path::{Path, PathBuf};

use quadmesh_core::labels::{LabelRange, MeshcnnEdges, read_eseg, read_seseg};
use serde::Deserialize;

use crate::error::TrainError;
use crate::run_dir::read_json;

/// `<id>.source.json`.
#[derive(Debug, Deserialize)]
struct SourceFile {
    mesh: PathBuf,
    labels: PathBuf,
    #[serde(default)]
    soft_labels: Option<PathBuf>,
    label_format: String,
    #[serde(default)]
    first_label: u32,
    #[serde(default)]
    num_labels: Option<u32>,
}

/// Scores on the original triangle meshes (module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMetrics {
    /// Test meshes scored (those with a `source.json`).
    pub meshes: usize,
    /// Original triangles.
    pub faces: usize,
    /// Triangles whose covering quad's predicted label is their own.
    pub faces_right: usize,
    /// Total area of the triangles.
    pub area: f64,
    /// Area of the rightly predicted triangles.
    pub area_right: f64,
    /// Edges with soft labels (MeshCNN's numbering).
    pub edges: usize,
    /// Edges whose predicted label is acceptable by the soft labels.
    pub edges_right: usize,
}

impl TriangleMetrics {
    /// Triangle face accuracy, 0..=1 (`None` without triangles).
    #[must_use]
    pub fn face_accuracy(&self) -> Option<f64> {
        (self.faces > 0).then(|| self.faces_right as f64 / self.faces as f64)
    }

    /// Area-weighted triangle face accuracy, 0..=1.
    #[must_use]
    pub fn face_area_accuracy(&self) -> Option<f64> {
        (self.area > 0.0).then(|| self.area_right / self.area)
    }

    /// MeshCNN's edge accuracy against the soft labels, 0..=1 (`None` without soft labels).
    #[must_use]
    pub fn edge_accuracy(&self) -> Option<f64> {
        (self.edges > 0).then(|| self.edges_right as f64 / self.edges as f64)
    }

    /// Scores the quad mesh `quad_path`'s per-face prediction `predicted` (one label per
    /// quad, in its file's face order) on its original triangles. Returns false, counting
    /// nothing, when the mesh has no `source.json`.
    ///
    /// # Errors
    /// As [`TriangleTruth::load`].
    pub fn add(&mut self, quad_path: &Path, predicted: &[u32]) -> Result<bool, TrainError> {
        match TriangleTruth::load(quad_path, predicted.len())? {
            Some(truth) => {
                self.score(&truth, predicted);
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// Scores `predicted` (one label per quad of the mesh `truth` was loaded for) on its
    /// original triangles.
    pub fn score(&mut self, truth: &TriangleTruth, predicted: &[u32]) {
        let label_of = |t: usize| {
            predicted
                .get(truth.cover[t] as usize)
                .copied()
                .unwrap_or(u32::MAX)
        };
        for (t, (&want, &area)) in truth.labels.iter().zip(&truth.areas).enumerate() {
            self.faces += 1;
            self.area += area;
            if label_of(t) == want {
                self.faces_right += 1;
                self.area_right += area;
            }
        }
        if let Some((soft, first_face)) = &truth.soft {
            for (e, &t) in first_face.iter().enumerate() {
                let Some(t) = t else { continue };
                self.edges += 1;
                if soft.value(e, label_of(t)) > 0.0 {
                    self.edges_right += 1;
                }
            }
        }
        self.meshes += 1;
    }
}

/// What scoring a converted test mesh on its original triangles needs, read once (training
/// scores every evaluated epoch with it): per original triangle its label, area and
/// covering quad, and with soft labels each MeshCNN edge's soft row and first face.
#[derive(Clone, Debug)]
pub struct TriangleTruth {
    labels: Vec<u32>,
    areas: Vec<f64>,
    cover: Vec<u32>,
    soft: Option<(quadmesh_core::labels::SoftLabels, Vec<Option<usize>>)>,
}

impl TriangleTruth {
    /// The original triangles of the converted quad mesh `quad_path` (of `quads` faces), or
    /// `None` when it has no `source.json`.
    ///
    /// # Errors
    /// A sidecar, cover file, original mesh or label file that cannot be read or does not
    /// match (each error names its file).
    pub fn load(quad_path: &Path, quads: usize) -> Result<Option<Self>, TrainError> {
        let json = quad_path.with_extension("source.json");
        if !json.is_file() {
            return Ok(None);
        }
        let source: SourceFile = read_json(&json)?;
        let soup = quadmesh_core::read_soup(&source.mesh)?;
        let faces = soup.offsets.len().saturating_sub(1);
        let edges = MeshcnnEdges::of_soup(&soup).map_err(label_err(&source.mesh))?;
        let mut labels = match source.label_format.as_str() {
            "meshcnn-eseg" => {
                let range = LabelRange {
                    first: source.first_label,
                    count: source.num_labels.unwrap_or(crate::dataset::MAX_LABEL + 1),
                };
                let hard = read_eseg(&source.labels, edges.num_edges(), range)
                    .map_err(label_err(&source.labels))?;
                edges
                    .face_labels(&hard)
                    .map_err(label_err(&source.labels))?
            }
            _ => read_eseg(
                &source.labels,
                faces,
                LabelRange {
                    first: 0,
                    count: crate::dataset::MAX_LABEL + 1,
                },
            )
            .map_err(label_err(&source.labels))?,
        };
        labels.truncate(faces);
        let cover_path = quad_path.with_extension("cover");
        let cover = read_eseg(
            &cover_path,
            faces,
            LabelRange {
                first: 0,
                count: u32::try_from(quads).unwrap_or(u32::MAX),
            },
        )
        .map_err(label_err(&cover_path))?;
        let areas = (0..labels.len()).map(|t| triangle_area(&soup, t)).collect();
        let soft = match &source.soft_labels {
            Some(soft_path) => {
                let soft =
                    read_seseg(soft_path, edges.num_edges(), None).map_err(label_err(soft_path))?;
                let first = (0..edges.num_edges())
                    .map(|e| edges.edge_faces(e).into_iter().flatten().next())
                    .collect();
                Some((soft, first))
            }
            None => None,
        };
        Ok(Some(TriangleTruth {
            labels,
            areas,
            cover,
            soft,
        }))
    }
}

/// A label error as [`TrainError::Labels`], its one line naming `path`.
fn label_err(path: &Path) -> impl FnOnce(quadmesh_core::labels::LabelError) -> TrainError + '_ {
    move |e| {
        let text = e.to_string();
        let shown = path.display().to_string();
        TrainError::Labels {
            path: path.to_owned(),
            message: if text.contains(&shown) {
                text
            } else {
                format!("{shown}: {text}")
            },
        }
    }
}

/// Area of face `t` of the soup (a fan from its first corner).
fn triangle_area(soup: &quadmesh_core::PolygonSoup, t: usize) -> f64 {
    let (a, b) = (soup.offsets[t] as usize, soup.offsets[t + 1] as usize);
    let p = |k: usize| soup.positions[soup.corners[k] as usize];
    (a + 1..b.saturating_sub(1))
        .map(|k| 0.5 * (p(k) - p(a)).cross(p(k + 1) - p(a)).length())
        .sum()
}
