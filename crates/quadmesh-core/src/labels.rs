//! Segmentation labels in MeshCNN's formats, with MeshCNN's edge numbering.
//!
//! MeshCNN's segmentation sets (COSEG, the human body set) label the **edges** of a
//! triangle mesh: `<id>.eseg` holds one hard label per edge (one integer a line, labels
//! starting at 1), `<id>.seseg` one row of soft labels per edge (a column per label, 1
//! where that label is acceptable for the edge). Both are read here, plain or gzip (by
//! the gzip magic bytes, whatever the name), through the same streaming reader and the
//! same [`ReadLimits`] as the mesh files, and checked against the mesh: every problem is
//! a [`LabelError`] naming the file and the line.
//!
//! ## MeshCNN's edge numbering ([`MeshcnnEdges`])
//! The rows of those files follow MeshCNN's edge order, which is a property of the
//! **file**, not of a half-edge structure: walking the faces in file order, a face is
//! dropped when its area is exactly zero (the cross product of `p1 - p0` and `p2 - p1`,
//! as MeshCNN computes it, is zero) or when one of its directed edges `(v0, v1)`,
//! `(v1, v2)`, `(v2, v0)` was already taken by an earlier kept face; the kept faces then
//! number their undirected edges in order of first occurrence, taking `(v0, v1)`,
//! `(v1, v2)`, `(v2, v0)` of each face. [`MeshcnnEdges::of_soup`] does exactly this on the
//! [`PolygonSoup`] as read ([`crate::read_soup`]), so the numbering does not depend on how
//! [`crate::Mesh`] orders its edges or repairs orientation.
//!
//! ## Edge labels to face labels ([`MeshcnnEdges::face_labels`])
//! A triangle takes the label that at least two of its three edges carry (the majority).
//! When its three edges carry three different labels, it takes the **smallest** of them:
//! a rule that depends on nothing but the labels (not on coordinates, vertex order or
//! file order, so it is reproducible from the label files alone). Faces that MeshCNN
//! dropped have no edges of their own; they take the same rule over those of their edges
//! that kept faces numbered, and are an error ([`LabelError::UnlabelledFace`]) when none
//! was. Soft face labels ([`MeshcnnEdges::soft_face_labels`]) are the mean of the face's
//! edge rows.
//!
//! Labels are returned **0-based** (`label - first`, see [`LabelRange`]), the convention of
//! the rest of the workspace; [`write_label_file`] adds `first` back.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::build::PolygonSoup;
use crate::error::{MeshError, Source};
use crate::io::{LineReader, ReadLimits, open_lines, str_reader, write_atomic};
use crate::mesh::Mesh;
use crate::quality::face_area;

/// The labels a label file may hold: `first..first + count`. MeshCNN's files start at 1
/// ([`LabelRange::meshcnn`]). Readers return `label - first`, so labels in memory are
/// `0..count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LabelRange {
    /// The smallest label a file may hold.
    pub first: u32,
    /// How many labels there are.
    pub count: u32,
}

impl LabelRange {
    /// `count` labels starting at 1, as in MeshCNN's `.eseg` files.
    pub fn meshcnn(count: u32) -> Self {
        LabelRange { first: 1, count }
    }
    /// The largest label a file may hold (`first + count - 1`; `first - 1` when `count`
    /// is 0, so that no label is in range).
    pub fn last(&self) -> i64 {
        i64::from(self.first) + i64::from(self.count) - 1
    }
}

/// Everything that can be wrong with a label file or with labels given for a mesh. Every
/// variant about a file names it, and the line where one is known.
#[derive(Debug, thiserror::Error)]
pub enum LabelError {
    /// The file could not be read as text: I/O, not a regular file, broken gzip, binary
    /// data, a read limit (the message names the variable that raises it).
    #[error(transparent)]
    Read(#[from] MeshError),
    /// The file holds no label at all.
    #[error("{}: empty label file (expected {expected} rows, one per edge)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// The rows the mesh needs.
        expected: usize,
    },
    /// The file holds more or fewer rows than the mesh has edges.
    #[error("{at}{found} label rows, but the mesh has {expected} edges{}", extra_note(at.line))]
    Count {
        /// The file, and the line of the first row too many (none when rows are missing).
        at: Source,
        /// The mesh's edge count (MeshCNN's numbering).
        expected: usize,
        /// The rows found.
        found: usize,
    },
    /// A label outside the [`LabelRange`].
    #[error("{at}label {label} is out of range (labels are {first}..={last})")]
    OutOfRange {
        /// File and line.
        at: Source,
        /// The label read (saturated to `i64`).
        label: i64,
        /// The smallest label allowed.
        first: u32,
        /// The largest label allowed.
        last: i64,
    },
    /// A token of a hard label file that is not an integer (`3` and `3.0` are).
    #[error("{at}`{token}` is not an integer label")]
    NotInteger {
        /// File and line.
        at: Source,
        /// The token (at most 40 characters).
        token: String,
    },
    /// A token of a soft label file that is not a number from 0 to 1.
    #[error("{at}`{token}` is not a soft label (a number from 0 to 1)")]
    NotSoftValue {
        /// File and line.
        at: Source,
        /// The token (at most 40 characters).
        token: String,
    },
    /// A row with another number of columns than expected (1 for a hard label file; the
    /// first row's width, or the width asked for, for a soft label file).
    #[error("{at}row has {found} columns, expected {expected}")]
    Width {
        /// File and line.
        at: Source,
        /// Columns expected.
        expected: usize,
        /// Columns found.
        found: usize,
    },
    /// A face of the mesh file that is not a triangle (MeshCNN's numbering is defined on
    /// triangle meshes).
    #[error("{at}face {face} has {corners} corners; MeshCNN's edge order needs triangles")]
    NotTriangle {
        /// The mesh file and the face's line.
        at: Source,
        /// The face (0-based, file order).
        face: usize,
        /// Its corner count.
        corners: usize,
    },
    /// A face corner that names no vertex, or soup offsets that do not fit its corners.
    #[error("{at}face {face} is malformed (a corner names no vertex, or bad offsets)")]
    BadFace {
        /// The mesh file and the face's line.
        at: Source,
        /// The face (0-based, file order).
        face: usize,
    },
    /// A face that MeshCNN dropped and none of whose edges a kept face numbered, so no
    /// edge label reaches it.
    #[error(
        "{at}face {face} has no labelled edge (MeshCNN drops it and no kept face shares an edge)"
    )]
    UnlabelledFace {
        /// The mesh file and the face's line.
        at: Source,
        /// The face (0-based, file order).
        face: usize,
    },
    /// Labels given in memory whose count does not match what they label.
    #[error("{found} labels given for {expected} {what}")]
    Length {
        /// What is labelled (`"edges"`, `"faces"`).
        what: &'static str,
        /// Elements.
        expected: usize,
        /// Labels given.
        found: usize,
    },
}

fn extra_note(line: Option<usize>) -> &'static str {
    if line.is_some() {
        " (this is the first row too many)"
    } else {
        ""
    }
}

/// Why MeshCNN drops a face (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DropReason {
    /// Its area is exactly zero.
    ZeroArea,
    /// One of its directed edges was already taken by an earlier kept face.
    RepeatedDirectedEdge {
        /// The earlier kept face (0-based, file order).
        first: usize,
    },
}

/// A face MeshCNN's numbering leaves out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DroppedFace {
    /// The face (0-based, file order).
    pub face: usize,
    /// Why.
    pub reason: DropReason,
}

const NONE: u32 = u32::MAX;

/// MeshCNN's edge numbering of a triangle soup (see the [module docs](self)): the unique
/// edges in MeshCNN's order, each face's three edge numbers, each edge's faces, the
/// dropped faces and MeshCNN's edge areas.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshcnnEdges {
    /// Unique edges as soup vertex pairs, smaller index first, in MeshCNN's order.
    edges: Vec<[u32; 2]>,
    /// Per soup face: the numbers of its edges `(v0, v1)`, `(v1, v2)`, `(v2, v0)`;
    /// `NONE` for an edge no kept face numbered (only in dropped faces).
    face_edges: Vec<[u32; 3]>,
    /// Per soup face: kept by MeshCNN.
    kept: Vec<bool>,
    /// Per edge: its kept faces in file order (`NONE` when only one).
    edge_faces: Vec<[u32; 2]>,
    /// Per soup face: area (half the cross product's length).
    areas: Vec<f64>,
    dropped: Vec<DroppedFace>,
    path: Option<PathBuf>,
    face_lines: Vec<u32>,
}

fn key(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

impl MeshcnnEdges {
    /// Number the edges of `soup` as MeshCNN does (time and memory linear in its size).
    ///
    /// # Errors
    /// [`LabelError::NotTriangle`] for a face of another arity, [`LabelError::BadFace`] for
    /// a corner out of range or malformed offsets; both name the file and the face's line.
    pub fn of_soup(soup: &PolygonSoup) -> Result<MeshcnnEdges, LabelError> {
        use std::collections::HashMap;
        let nf = soup.num_faces();
        let at = |i: usize| Source {
            path: soup.path.clone(),
            line: soup.face_lines.get(i).map(|&l| l as usize),
        };
        let mut directed: HashMap<u64, u32> = HashMap::with_capacity(3 * nf);
        let mut undirected: HashMap<u64, u32> = HashMap::with_capacity(3 * nf / 2 + 1);
        let mut out = MeshcnnEdges {
            edges: Vec::with_capacity(3 * nf / 2 + 1),
            face_edges: vec![[NONE; 3]; nf],
            kept: vec![false; nf],
            edge_faces: Vec::with_capacity(3 * nf / 2 + 1),
            areas: vec![0.0; nf],
            dropped: Vec::new(),
            path: soup.path.clone(),
            face_lines: soup.face_lines.clone(),
        };
        for i in 0..nf {
            let (a, b) = (soup.offsets[i] as usize, soup.offsets[i + 1] as usize);
            if a > b || b > soup.corners.len() {
                return Err(LabelError::BadFace { at: at(i), face: i });
            }
            let f = &soup.corners[a..b];
            if f.len() != 3 {
                return Err(LabelError::NotTriangle {
                    at: at(i),
                    face: i,
                    corners: f.len(),
                });
            }
            let pos = |v: u32| soup.positions.get(v as usize).copied();
            let (Some(p0), Some(p1), Some(p2)) = (pos(f[0]), pos(f[1]), pos(f[2])) else {
                return Err(LabelError::BadFace { at: at(i), face: i });
            };
            let p = [p0, p1, p2];
            let cross = (p[1] - p[0]).cross(p[2] - p[1]);
            out.areas[i] = 0.5 * cross.length();
            if cross.length_squared() == 0.0 {
                out.dropped.push(DroppedFace {
                    face: i,
                    reason: DropReason::ZeroArea,
                });
                continue;
            }
            let sides = [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])];
            if let Some(&first) = sides.iter().find_map(|&(u, v)| directed.get(&key(u, v))) {
                out.dropped.push(DroppedFace {
                    face: i,
                    reason: DropReason::RepeatedDirectedEdge {
                        first: first as usize,
                    },
                });
                continue;
            }
            out.kept[i] = true;
            for (k, &(u, v)) in sides.iter().enumerate() {
                directed.insert(key(u, v), i as u32);
                let k2 = key(u.min(v), u.max(v));
                let e = *undirected.entry(k2).or_insert_with(|| {
                    out.edges.push([u.min(v), u.max(v)]);
                    out.edge_faces.push([NONE; 2]);
                    (out.edges.len() - 1) as u32
                });
                out.face_edges[i][k] = e;
                let slot = &mut out.edge_faces[e as usize];
                if slot[0] == NONE {
                    slot[0] = i as u32;
                } else {
                    slot[1] = i as u32;
                }
            }
        }
        // Dropped faces: the numbers of those of their edges that kept faces numbered.
        for d in &out.dropped {
            let f = soup.face(d.face);
            for k in 0..3 {
                let (u, v) = (f[k], f[(k + 1) % 3]);
                if let Some(&e) = undirected.get(&key(u.min(v), u.max(v))) {
                    out.face_edges[d.face][k] = e;
                }
            }
        }
        Ok(out)
    }

    /// The number of edges: the rows a label file of this mesh must have.
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }
    /// The faces of the soup (kept and dropped).
    pub fn num_faces(&self) -> usize {
        self.kept.len()
    }
    /// The edges in MeshCNN's order, as soup vertex pairs (smaller index first).
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }
    /// The edge numbers of soup face `face`'s sides `(v0, v1)`, `(v1, v2)`, `(v2, v0)`;
    /// `None` for a side that no kept face numbered (only in a dropped face).
    ///
    /// # Panics
    /// If `face >= num_faces()`.
    pub fn face_edges(&self, face: usize) -> [Option<usize>; 3] {
        self.face_edges[face].map(|e| (e != NONE).then_some(e as usize))
    }
    /// Whether MeshCNN keeps soup face `face`.
    ///
    /// # Panics
    /// If `face >= num_faces()`.
    pub fn is_kept(&self, face: usize) -> bool {
        self.kept[face]
    }
    /// The kept faces on edge `edge`, in file order (the second is `None` on a boundary
    /// edge). MeshCNN's per-edge prediction of a face-labelling network can be read from
    /// these.
    ///
    /// # Panics
    /// If `edge >= num_edges()`.
    pub fn edge_faces(&self, edge: usize) -> [Option<usize>; 2] {
        self.edge_faces[edge].map(|f| (f != NONE).then_some(f as usize))
    }
    /// The faces MeshCNN drops, in file order.
    pub fn dropped_faces(&self) -> &[DroppedFace] {
        &self.dropped
    }
    /// MeshCNN's edge areas, the weights of its edge accuracy: each kept face gives a
    /// third of its area to each of its edges, and the sums are divided by the total area
    /// of the kept faces (so they add up to 1; all 0 when that total is 0).
    pub fn edge_areas(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.edges.len()];
        let mut total = 0.0;
        for (i, fe) in self.face_edges.iter().enumerate() {
            if !self.kept[i] {
                continue;
            }
            total += self.areas[i];
            for &e in fe {
                out[e as usize] += self.areas[i] / 3.0;
            }
        }
        if total > 0.0 {
            for a in &mut out {
                *a /= total;
            }
        }
        out
    }

    fn face_at(&self, face: usize) -> Source {
        Source {
            path: self.path.clone(),
            line: self.face_lines.get(face).map(|&l| l as usize),
        }
    }

    /// One label per soup face (file order) from one label per edge (MeshCNN's order):
    /// the majority of the face's edge labels, the smallest on a tie (see the
    /// [module docs](self)).
    ///
    /// # Errors
    /// [`LabelError::Length`] when `edge_labels` does not hold one label per edge;
    /// [`LabelError::UnlabelledFace`] for a dropped face none of whose edges is numbered.
    pub fn face_labels(&self, edge_labels: &[u32]) -> Result<Vec<u32>, LabelError> {
        if edge_labels.len() != self.edges.len() {
            return Err(LabelError::Length {
                what: "edges",
                expected: self.edges.len(),
                found: edge_labels.len(),
            });
        }
        let mut out = Vec::with_capacity(self.face_edges.len());
        for (i, fe) in self.face_edges.iter().enumerate() {
            let mut got = [0u32; 3];
            let mut n = 0;
            for &e in fe {
                if e != NONE {
                    got[n] = edge_labels[e as usize];
                    n += 1;
                }
            }
            let Some(label) = majority(&got[..n]) else {
                return Err(LabelError::UnlabelledFace {
                    at: self.face_at(i),
                    face: i,
                });
            };
            out.push(label);
        }
        Ok(out)
    }

    /// Soft labels per soup face: the mean of the rows of its numbered edges (same width
    /// as `soft`).
    ///
    /// # Errors
    /// [`LabelError::Length`] when `soft` does not hold one row per edge;
    /// [`LabelError::UnlabelledFace`] as for [`MeshcnnEdges::face_labels`].
    pub fn soft_face_labels(&self, soft: &SoftLabels) -> Result<SoftLabels, LabelError> {
        if soft.len() != self.edges.len() {
            return Err(LabelError::Length {
                what: "edges",
                expected: self.edges.len(),
                found: soft.len(),
            });
        }
        let w = soft.width();
        let mut values = Vec::with_capacity(self.face_edges.len() * w);
        for (i, fe) in self.face_edges.iter().enumerate() {
            let rows: Vec<usize> = fe
                .iter()
                .filter(|&&e| e != NONE)
                .map(|&e| e as usize)
                .collect();
            if rows.is_empty() {
                return Err(LabelError::UnlabelledFace {
                    at: self.face_at(i),
                    face: i,
                });
            }
            for c in 0..w {
                let sum: f32 = rows.iter().map(|&r| soft.row(r)[c]).sum();
                values.push(sum / rows.len() as f32);
            }
        }
        Ok(SoftLabels { width: w, values })
    }
}

/// The most frequent of `labels`, the smallest of equally frequent ones; `None` for no
/// labels. For a triangle's three edges: the label two of them carry, else the smallest.
pub fn majority(labels: &[u32]) -> Option<u32> {
    let mut best: Option<(usize, u32)> = None;
    for &l in labels {
        let n = labels.iter().filter(|&&m| m == l).count();
        best = match best {
            Some((bn, bl)) if bn > n || (bn == n && bl <= l) => Some((bn, bl)),
            _ => Some((n, l)),
        };
    }
    best.map(|(_, l)| l)
}

/// Soft labels: one row per element (edge or face), one column per label (0-based).
#[derive(Clone, Debug, PartialEq)]
pub struct SoftLabels {
    width: usize,
    values: Vec<f32>,
}

impl SoftLabels {
    /// Rows of `width` values, concatenated. `None` when `width` is 0 or does not divide
    /// `values.len()`.
    pub fn new(width: usize, values: Vec<f32>) -> Option<SoftLabels> {
        (width > 0 && values.len().is_multiple_of(width)).then_some(SoftLabels { width, values })
    }
    /// Columns per row.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Rows.
    pub fn len(&self) -> usize {
        self.values.len() / self.width
    }
    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Row `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.values[i * self.width..(i + 1) * self.width]
    }
    /// The value of 0-based label `label` in row `i` (MeshCNN's credit for predicting it:
    /// 1 when acceptable); 0 for a label past the last column.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn value(&self, i: usize, label: u32) -> f32 {
        self.row(i).get(label as usize).copied().unwrap_or(0.0)
    }
    /// All values, row after row.
    pub fn values(&self) -> &[f32] {
        &self.values
    }
}

/// A hard label token: an integer, or a number with no fractional part (`3.0`,
/// `3.000000e+00`: what numpy's `savetxt` writes); saturated to `i64`.
fn parse_integer(token: &str) -> Option<i64> {
    if let Ok(v) = token.parse::<i64>() {
        return Some(v);
    }
    let v = token.parse::<f64>().ok()?;
    (v.is_finite() && v.fract() == 0.0).then_some(v as i64)
}

fn short(token: &str) -> String {
    token.chars().take(40).collect()
}

/// Parse a hard label file: one integer label a line (blank lines are skipped), exactly
/// `expected` of them, each in `range`; returns them 0-based (`label - range.first`).
/// `lines` is the text; `at` names the file in errors.
fn eseg_lines(
    lines: &mut LineReader<'_>,
    at: &Source,
    expected: usize,
    range: LabelRange,
) -> Result<Result<Vec<u32>, LabelError>, MeshError> {
    let mut out = Vec::with_capacity(expected.min(1 << 24));
    let mut found = 0usize;
    let mut first_extra = None;
    while let Some(l) = lines.advance()? {
        let text = lines.text();
        let mut tok = text.split_ascii_whitespace();
        let Some(t) = tok.next() else {
            continue;
        };
        let here = || at.at_line(Some(l));
        if tok.next().is_some() {
            let found = text.split_ascii_whitespace().count();
            return Ok(Err(LabelError::Width {
                at: here(),
                expected: 1,
                found,
            }));
        }
        let Some(v) = parse_integer(t) else {
            return Ok(Err(LabelError::NotInteger {
                at: here(),
                token: short(t),
            }));
        };
        if v < i64::from(range.first) || v > range.last() {
            return Ok(Err(LabelError::OutOfRange {
                at: here(),
                label: v,
                first: range.first,
                last: range.last(),
            }));
        }
        found += 1;
        if found <= expected {
            out.push((v - i64::from(range.first)) as u32);
        } else if first_extra.is_none() {
            first_extra = Some(l);
        }
    }
    Ok(check_count(at, expected, found, first_extra).map(|()| out))
}

fn check_count(
    at: &Source,
    expected: usize,
    found: usize,
    first_extra: Option<usize>,
) -> Result<(), LabelError> {
    if found == 0 {
        return Err(LabelError::Empty {
            path: at.path.clone().unwrap_or_default(),
            expected,
        });
    }
    if found != expected {
        return Err(LabelError::Count {
            at: at.at_line(first_extra),
            expected,
            found,
        });
    }
    Ok(())
}

/// Parse a soft label file: one row per edge, whitespace-separated numbers from 0 to 1,
/// every row `width` wide (`None`: as wide as the first row).
fn seseg_lines(
    lines: &mut LineReader<'_>,
    at: &Source,
    expected: usize,
    width: Option<usize>,
) -> Result<Result<SoftLabels, LabelError>, MeshError> {
    let mut values: Vec<f32> = Vec::new();
    let mut width = width;
    let mut found = 0usize;
    let mut first_extra = None;
    while let Some(l) = lines.advance()? {
        let text = lines.text();
        let here = || at.at_line(Some(l));
        let n = text.split_ascii_whitespace().count();
        if n == 0 {
            continue;
        }
        let w = *width.get_or_insert(n);
        if n != w {
            return Ok(Err(LabelError::Width {
                at: here(),
                expected: w,
                found: n,
            }));
        }
        found += 1;
        if found == 1 {
            values.reserve(expected.min(1 << 24) * w);
        }
        for t in text.split_ascii_whitespace() {
            let v = t.parse::<f32>().ok().filter(|v| (0.0..=1.0).contains(v));
            let Some(v) = v else {
                return Ok(Err(LabelError::NotSoftValue {
                    at: here(),
                    token: short(t),
                }));
            };
            if found <= expected {
                values.push(v);
            }
        }
        if found > expected && first_extra.is_none() {
            first_extra = Some(l);
        }
    }
    Ok(
        check_count(at, expected, found, first_extra).map(|()| SoftLabels {
            width: width.unwrap_or(1),
            values,
        }),
    )
}

/// Run a label parser over a file, plain or gzip, with the limits of
/// [`ReadLimits::current`].
fn read_with<T>(
    path: &Path,
    parse: impl FnOnce(&mut LineReader<'_>, &Source) -> Result<Result<T, LabelError>, MeshError>,
) -> Result<T, LabelError> {
    let limits = ReadLimits::current()?;
    let at = Source::file(path);
    let (mut reader, _) = open_lines(path, &at, &limits)?;
    let parsed = parse(&mut reader, &at);
    reader.finish(parsed)?
}

/// Run a label parser over text in memory, with the default [`ReadLimits`].
fn parse_with<T>(
    text: &str,
    at: &Source,
    parse: impl FnOnce(&mut LineReader<'_>) -> Result<Result<T, LabelError>, MeshError>,
) -> Result<T, LabelError> {
    let limits = ReadLimits::default();
    let mut reader = str_reader(text, at, &limits);
    let parsed = parse(&mut reader);
    reader.finish(parsed)?
}

/// Read a hard label file (`.eseg`, plain or gzip): one integer label a line, exactly
/// `expected` lines (the mesh's [`MeshcnnEdges::num_edges`]), each in `range`. Returns
/// the labels 0-based (`label - range.first`). Blank lines are skipped; a label may be
/// written `3` or `3.0`.
///
/// # Errors
/// [`LabelError::Read`] (I/O, gzip, not text, limits), [`LabelError::Empty`],
/// [`LabelError::Width`] (more than one value on a line), [`LabelError::NotInteger`],
/// [`LabelError::OutOfRange`], [`LabelError::Count`]; each names the file and, but for
/// an empty file or missing rows, the line.
pub fn read_eseg(
    path: impl AsRef<Path>,
    expected: usize,
    range: LabelRange,
) -> Result<Vec<u32>, LabelError> {
    read_with(path.as_ref(), |r, at| eseg_lines(r, at, expected, range))
}

/// [`read_eseg`] on text in memory (`at` names the file in errors).
///
/// # Errors
/// As [`read_eseg`].
pub fn parse_eseg(
    text: &str,
    at: &Source,
    expected: usize,
    range: LabelRange,
) -> Result<Vec<u32>, LabelError> {
    parse_with(text, at, |r| eseg_lines(r, at, expected, range))
}

/// Read a soft label file (`.seseg`, plain or gzip, e.g. `.seseg.gz`): one row per edge,
/// `expected` rows, each of `width` whitespace-separated numbers from 0 to 1 (`None`: as
/// many as the first row has). Column `k` is 0-based label `k`. Blank lines are skipped.
///
/// # Errors
/// [`LabelError::Read`], [`LabelError::Empty`], [`LabelError::Width`],
/// [`LabelError::NotSoftValue`], [`LabelError::Count`], naming the file and line.
pub fn read_seseg(
    path: impl AsRef<Path>,
    expected: usize,
    width: Option<usize>,
) -> Result<SoftLabels, LabelError> {
    read_with(path.as_ref(), |r, at| seseg_lines(r, at, expected, width))
}

/// [`read_seseg`] on text in memory (`at` names the file in errors).
///
/// # Errors
/// As [`read_seseg`].
pub fn parse_seseg(
    text: &str,
    at: &Source,
    expected: usize,
    width: Option<usize>,
) -> Result<SoftLabels, LabelError> {
    parse_with(text, at, |r| seseg_lines(r, at, expected, width))
}

/// Write 0-based labels one a line as `label + first` (`first = 1` gives MeshCNN's
/// convention, 0 the workspace's `.fseg`), atomically ([`write_atomic`]); gzip when the
/// name ends in `.gz`.
///
/// # Errors
/// [`MeshError::Write`] naming the file.
pub fn write_label_file(
    path: impl AsRef<Path>,
    labels: &[u32],
    first: u32,
) -> Result<(), MeshError> {
    let path = path.as_ref();
    let err = |source| MeshError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut text = Vec::with_capacity(labels.len() * 2);
    for &l in labels {
        writeln!(text, "{}", u64::from(l) + u64::from(first)).map_err(err)?;
    }
    let gz = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".gz"));
    let bytes = if gz {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(&text).map_err(err)?;
        enc.finish().map_err(err)?
    } else {
        text
    };
    write_atomic(path, &bytes).map_err(err)
}

/// The area of each label's faces: entry `k` is the total [`face_area`] of the faces
/// labelled `k` (`face_labels` holds one label per face in [`Mesh::faces`] order); the
/// vector is as long as the largest label plus one. Divide by the sum for area shares.
///
/// # Errors
/// [`LabelError::Length`] when `face_labels` does not hold one label per face.
pub fn label_areas(mesh: &Mesh, face_labels: &[u32]) -> Result<Vec<f64>, LabelError> {
    if face_labels.len() != mesh.num_faces() {
        return Err(LabelError::Length {
            what: "faces",
            expected: mesh.num_faces(),
            found: face_labels.len(),
        });
    }
    let n = face_labels.iter().max().map_or(0, |&m| m as usize + 1);
    let mut out = vec![0.0; n];
    for (f, &l) in mesh.faces().zip(face_labels) {
        out[l as usize] += face_area(mesh, f);
    }
    Ok(out)
}
