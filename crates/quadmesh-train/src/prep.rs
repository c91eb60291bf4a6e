//! Preprocessing: augmented variants, stencils and edge features, cached on disk.
//!
//! Each mesh file becomes a [`Prepared`] list of variants. Variant `k` of a training mesh is
//! the mesh augmented with an RNG seeded by `(seed, content hash, k)`, so it does not depend
//! on the order or the thread in which meshes are processed; a test mesh has one variant,
//! the mesh itself. Every variant is rebuilt from its positions and quads, so its edge order
//! is the canonical one of [`Mesh::from_quads`], and then gets its `E x 6` stencil and its
//! `E x 7` raw (unnormalised) features from [`quadmesh_features::compute`] and, for
//! segmentation, its per-edge labels.
//!
//! # Cache
//! The variants of one mesh are stored in `<cache_dir>/<key>.qmc`, where `key` is a 64-bit
//! FNV-1a hash of [`CACHE_VERSION`], the bytes of the mesh file and of its label file, the
//! augmentation settings, the number of variants and the seed, and then of the settings added
//! since that do not seed the variants (`entry_key`). A second run with the same
//! data and settings reads the cache instead of recomputing. Files are written to a
//! temporary name and renamed, so a killed run never leaves a torn entry; an unreadable entry
//! is recomputed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glam::DVec3;
use indicatif::{ProgressBar, ProgressStyle};
use quadmesh_core::{EdgeId, Mesh, read_mesh};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::augment::augment;
use crate::config::{AugmentConfig, Task};
use crate::dataset::{MeshEntry, SegLabels, label_paths, read_labels};
use crate::error::TrainError;

/// Version of the feature definitions; bump to invalidate caches. It is part of the cache key,
/// and so of each training mesh's augmentation seed; the layout of an entry is `MAGIC`'s.
pub const CACHE_VERSION: u32 = 2;

/// Edge features per edge.
pub const FEATURES: usize = quadmesh_features::NUM_FEATURES;

use quadmesh_features::NormAccumulator;
pub use quadmesh_features::NormStats;

/// Neighbours per edge in a stencil.
pub const STENCIL: usize = quadmesh_features::STENCIL_WIDTH;

/// One preprocessed variant of a mesh.
#[derive(Clone, Debug)]
pub struct Variant {
    /// The (augmented) mesh, compact, edges in canonical order.
    pub mesh: Mesh,
    /// Raw edge features, `E x 7` row-major.
    pub features: Vec<f32>,
    /// Neighbour stencil `(a, b, c, d, f, g)` per edge, `E x 6`, `-1` for none.
    pub stencil: Vec<i32>,
    /// Per-edge labels (segmentation), empty for classification.
    pub labels: Vec<u32>,
    /// Per-face labels (segmentation; the truth of the face metrics), one per face of
    /// `mesh` ([`crate::dataset::face_labels`]), empty for classification.
    pub face_labels: Vec<u32>,
    /// The mesh's ball channels (`E x 6`, [`quadmesh_features::ball`]), computed the first time
    /// a batch asks for them and kept: they weigh every edge against every face, so a run
    /// that reads them pays once per variant, not once per epoch. Not part of the disk cache.
    pub ball: OnceLock<Vec<f32>>,
}

impl Variant {
    /// A variant of `mesh` with its raw features, stencil and labels (no ball channels yet).
    #[must_use]
    pub fn new(
        mesh: Mesh,
        features: Vec<f32>,
        stencil: Vec<i32>,
        labels: Vec<u32>,
        face_labels: Vec<u32>,
    ) -> Self {
        Variant {
            mesh,
            features,
            stencil,
            labels,
            face_labels,
            ball: OnceLock::new(),
        }
    }

    /// Number of edges.
    #[must_use]
    pub fn num_edges(&self) -> usize {
        self.stencil.len() / STENCIL
    }

    /// The ball channels of the variant's mesh (computed on the first call).
    #[must_use]
    pub fn ball_channels(&self) -> &[f32] {
        self.ball
            .get_or_init(|| quadmesh_features::ball(&self.mesh))
    }
}

/// All variants of one mesh file.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The file and its class.
    pub entry: MeshEntry,
    /// Variant 0 is the unaugmented mesh for test meshes; training meshes have `num_aug`
    /// augmented variants.
    pub variants: Vec<Variant>,
}

/// What [`prepare_all`] needs to know.
#[derive(Clone, Debug)]
pub struct PrepSettings {
    /// Augmentation settings (used for training meshes only).
    pub augment: AugmentConfig,
    /// Variants per training mesh.
    pub num_aug: usize,
    /// Seed of the augmentation.
    pub seed: u64,
    /// Whether to read segmentation labels.
    pub task: Task,
    /// The model's canonical re-tessellation (train and test meshes alike), if any.
    pub canonical: Option<crate::augment::Canonical>,
    /// Cache folder; `None` disables the cache.
    pub cache_dir: Option<PathBuf>,
    /// Show a progress bar.
    pub progress: bool,
}

/// 64-bit FNV-1a.
#[derive(Clone, Copy, Debug)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    /// Feeds a length-prefixed byte string (so that concatenations differ).
    pub fn write_chunk(&mut self, bytes: &[u8]) {
        self.write(&(bytes.len() as u64).to_le_bytes());
        self.write(bytes);
    }
    /// The hash.
    #[must_use]
    pub fn finish(self) -> u64 {
        self.0
    }
}

/// Rebuilds `mesh` from its live positions and faces so that its ids are compact and its
/// edges in canonical order; per-edge labels follow their edges by endpoints.
fn canonical(mesh: &Mesh, edge_labels: Option<&[u32]>) -> Result<(Mesh, Vec<u32>), TrainError> {
    let mut new_of = vec![u32::MAX; mesh.vertex_capacity()];
    let mut positions = Vec::with_capacity(mesh.num_vertices());
    for v in mesh.vertices() {
        new_of[v.index()] = positions.len() as u32;
        positions.push(mesh.position(v));
    }
    let mut quads = Vec::with_capacity(mesh.num_faces());
    for f in mesh.faces() {
        let c: Vec<u32> = mesh.face_vertices(f).map(|v| new_of[v.index()]).collect();
        if let [a, b, c, d] = c[..] {
            quads.push([a, b, c, d]);
        }
    }
    let rebuilt = Mesh::from_quads(&positions, &quads)?;
    let labels = match edge_labels {
        None => Vec::new(),
        Some(labels) => {
            let mut out = vec![0; rebuilt.num_edges()];
            for e in mesh.edges() {
                let [a, b] = mesh.edge_vertices(e);
                let (a, b) = (new_of[a.index()], new_of[b.index()]);
                if let (Some(va), Some(vb)) =
                    (rebuilt.vertex(a as usize), rebuilt.vertex(b as usize))
                    && let Some(h) = rebuilt.find_halfedge(va, vb)
                    && let Some(&l) = labels.get(e.index())
                {
                    out[h.edge().index()] = l;
                }
            }
            out
        }
    };
    Ok((rebuilt, labels))
}

/// How [`make_variants`] turns one mesh into variants.
#[derive(Clone, Copy, Debug)]
pub struct VariantPlan<'a> {
    /// The augmentation (`None`: one plain variant).
    pub augment: Option<&'a AugmentConfig>,
    /// Variants to make when augmenting.
    pub count: usize,
    /// Seed of the augmentation; variant `k` draws from its own stream.
    pub seed: u64,
    /// The model's canonical re-tessellation ([`crate::config::ModelConfig::canonical`]):
    /// every variant goes through it after its augmentation
    /// ([`crate::augment::canonicalise`]); `None`: variants are read as they are.
    pub canonical: Option<crate::augment::Canonical>,
    /// The mesh's file, named in errors.
    pub path: &'a Path,
}

impl<'a> VariantPlan<'a> {
    /// One plain variant of the mesh at `path`, canonicalised if `canonical` is set.
    #[must_use]
    pub fn plain(path: &'a Path, canonical: Option<crate::augment::Canonical>) -> Self {
        VariantPlan {
            augment: None,
            count: 1,
            seed: 0,
            canonical,
            path,
        }
    }
}

/// Preprocesses one loaded mesh into the variants of `plan` (`plan.augment = None`: one
/// plain variant). `labels` are the mesh's segmentation labels, if any.
///
/// # Errors
/// [`TrainError::Mesh`] if a variant cannot be rebuilt (never expected: augmentation keeps
/// meshes valid); [`TrainError::Canonicalise`] when a variant cannot be re-tessellated to the
/// canonical edge count.
pub fn make_variants(
    mesh: &Mesh,
    labels: Option<&SegLabels>,
    plan: &VariantPlan<'_>,
) -> Result<Vec<Variant>, TrainError> {
    let count = if plan.augment.is_some() {
        plan.count.max(1)
    } else {
        1
    };
    // Labels belong to the original edges and faces: never re-tessellate a labelled mesh
    // (the configuration refuses re-tessellation for segmentation).
    let kept;
    let augment_cfg = match plan.augment {
        Some(cfg) if labels.is_some() && cfg.retess => {
            kept = AugmentConfig {
                retess: false,
                ..cfg.clone()
            };
            Some(&kept)
        }
        other => other,
    };
    let retessellate = plan.canonical.filter(|_| labels.is_none());
    let seed = plan.seed;
    (0..count)
        .map(|k| {
            let mut m = mesh.clone();
            let edge_labels: Option<Vec<u32>> = labels.map(|l| match l {
                SegLabels::Edges(e) => e.clone(),
                SegLabels::Faces(_) => Vec::new(),
            });
            if let Some(cfg) = augment_cfg {
                let mut rng = ChaCha8Rng::seed_from_u64(
                    seed ^ (k as u64).wrapping_mul(quadmesh_core::rng::GOLDEN_GAMMA),
                );
                augment(&mut m, cfg, &mut rng);
            }
            if let Some(c) = retessellate {
                m = crate::augment::canonicalise(&m, c, plan.path)?;
            }
            let (m, mut edge) = canonical(&m, edge_labels.as_deref().filter(|l| !l.is_empty()))?;
            if let Some(SegLabels::Faces(f)) = labels {
                edge = crate::dataset::edge_labels_from_faces(&m, f);
            }
            let face_labels = labels
                .map(|l| crate::dataset::face_labels(&m, l, &edge))
                .unwrap_or_default();
            let data = quadmesh_features::compute(&m);
            Ok(Variant::new(
                m,
                data.features,
                data.stencil,
                edge,
                face_labels,
            ))
        })
        .collect()
}

fn cache_key(mesh_bytes: &[u8], label_bytes: &[u8], settings: &PrepSettings, train: bool) -> u64 {
    let mut h = Fnv64::default();
    h.write(&CACHE_VERSION.to_le_bytes());
    h.write_chunk(mesh_bytes);
    h.write_chunk(label_bytes);
    h.write(&[
        u8::from(train),
        u8::from(settings.task == Task::Segmentation),
    ]);
    // Absent when off, so that the keys of runs without it are unchanged.
    if let Some(c) = settings.canonical {
        h.write(b"canonical");
        h.write(&(c.edges as u64).to_le_bytes());
        // Absent when off, so that the keys of the first canonical runs are unchanged.
        if c.smooth {
            h.write(b"smooth");
        }
        if c.limit {
            h.write(b"limit");
        }
        if c.quadric != 0.0 {
            h.write(b"quadric");
            h.write(&c.quadric.to_bits().to_le_bytes());
        }
    }
    if train {
        let aug = serde_json::to_vec(&settings.augment).unwrap_or_default();
        h.write_chunk(&aug);
        h.write(&(settings.num_aug as u64).to_le_bytes());
        h.write(&settings.seed.to_le_bytes());
    }
    h.finish()
}

/// The name of a mesh's cache entry: its [`cache_key`], which also seeds its variants, and the
/// settings added after it that do not seed them (so that every earlier run keeps its
/// numbers), so that an entry made without them is not read with them: the canonical step's
/// `presimplify` (absent when off), `refine` (absent at its default) and `coarse` (absent when
/// off).
fn entry_key(key: u64, settings: &PrepSettings) -> u64 {
    let Some(c) = settings.canonical else {
        return key;
    };
    let default_refine = c.refine == crate::config::DEFAULT_CANONICAL_REFINE;
    if c.presimplify == 0 && default_refine && c.coarse == 0.0 {
        return key;
    }
    let mut h = Fnv64::default();
    h.write(&key.to_le_bytes());
    if c.presimplify > 0 {
        h.write(b"presimplify");
        h.write(&(c.presimplify as u64).to_le_bytes());
    }
    // Absent at the default, so that the entries of earlier runs keep their names.
    if !default_refine {
        h.write(b"refine");
        h.write(&c.refine.to_bits().to_le_bytes());
    }
    if c.coarse > 0.0 {
        h.write(b"coarse");
        h.write(&c.coarse.to_bits().to_le_bytes());
    }
    h.finish()
}

/// Preprocesses every entry (in parallel, with a progress bar), reading and writing the cache.
///
/// # Errors
/// The first failing mesh's [`TrainError`] (e.g. a mesh that is not pure quad), in entry
/// order.
pub fn prepare_all(
    entries: &[MeshEntry],
    settings: &PrepSettings,
    what: &str,
) -> Result<Vec<Prepared>, TrainError> {
    let bar = progress_bar(entries.len() as u64, what, settings.progress);
    if let Some(dir) = &settings.cache_dir {
        std::fs::create_dir_all(dir).map_err(TrainError::write(dir))?;
    }
    let out: Vec<Result<Prepared, TrainError>> = entries
        .par_iter()
        .map(|entry| {
            let r = prepare_one(entry, settings);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    out.into_iter().collect()
}

/// A progress bar with rate and ETA (hidden when `show` is false).
pub(crate) fn progress_bar(len: u64, what: &str, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>12} [{bar:30}] {pos}/{len} {per_sec} ETA {eta} {prefix}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}

fn prepare_one(entry: &MeshEntry, settings: &PrepSettings) -> Result<Prepared, TrainError> {
    let train = entry.split == crate::error::Split::Train;
    let mesh_bytes = std::fs::read(&entry.path).map_err(TrainError::read(&entry.path))?;
    let (eseg, fseg) = label_paths(&entry.path);
    let label_bytes = if settings.task == Task::Segmentation {
        let p = if fseg.is_file() { &fseg } else { &eseg };
        std::fs::read(p).unwrap_or_default()
    } else {
        Vec::new()
    };
    let key = cache_key(&mesh_bytes, &label_bytes, settings, train);
    let file_key = entry_key(key, settings);
    let cache_path = settings
        .cache_dir
        .as_ref()
        .map(|d| d.join(format!("{file_key:016x}.qmc")));
    if let Some(p) = &cache_path
        && let Ok(bytes) = std::fs::read(p)
        && let Some(variants) = decode(&bytes)
    {
        return Ok(Prepared {
            entry: entry.clone(),
            variants,
        });
    }
    let mesh = read_mesh(&entry.path)?;
    let labels = if settings.task == Task::Segmentation {
        Some(read_labels(&entry.path, &mesh)?)
    } else {
        None
    };
    let seed = settings.seed ^ key;
    let plan = VariantPlan {
        augment: train.then_some(&settings.augment),
        count: settings.num_aug,
        seed,
        canonical: settings.canonical,
        path: &entry.path,
    };
    let variants = make_variants(&mesh, labels.as_ref(), &plan)?;
    if let Some(p) = &cache_path {
        // A cache that cannot be written only costs time on the next run.
        let _ = write_atomic(p, &encode(&variants));
    }
    Ok(Prepared {
        entry: entry.clone(),
        variants,
    })
}

/// Writes `bytes` to `path` atomically ([`quadmesh_core::write_atomic`]).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    quadmesh_core::write_atomic(path, bytes).map_err(TrainError::write(path))
}

/// The layout of a cache entry (`QMC2`: with per-face labels). Not part of the key: an entry
/// of another layout does not decode and is recomputed.
const MAGIC: &[u8; 4] = b"QMC2";

fn encode(variants: &[Variant]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&CACHE_VERSION.to_le_bytes());
    let u = |b: &mut Vec<u8>, v: usize| b.extend_from_slice(&(v as u32).to_le_bytes());
    u(&mut b, variants.len());
    for v in variants {
        let m = &v.mesh;
        u(&mut b, m.num_vertices());
        for p in m.positions() {
            for c in p.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        let faces = m.face_corner_lists();
        u(&mut b, faces.len());
        for f in &faces {
            for &c in f {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        u(&mut b, v.features.len());
        for x in &v.features {
            b.extend_from_slice(&x.to_le_bytes());
        }
        u(&mut b, v.stencil.len());
        for x in &v.stencil {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for labels in [&v.labels, &v.face_labels] {
            u(&mut b, labels.len());
            for x in labels {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    b
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.0.split_first_chunk::<N>()?;
        self.0 = rest;
        Some(*head)
    }
    fn len(&mut self) -> Option<usize> {
        let n = u32::from_le_bytes(self.take()?) as usize;
        // Guard allocations against a corrupt count.
        (n <= self.0.len()).then_some(n)
    }
}

fn decode(bytes: &[u8]) -> Option<Vec<Variant>> {
    let mut r = Reader(bytes);
    if &r.take::<4>()? != MAGIC || u32::from_le_bytes(r.take()?) != CACHE_VERSION {
        return None;
    }
    let n = r.len()?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let nv = r.len()?;
        let mut positions = Vec::with_capacity(nv);
        for _ in 0..nv {
            let c = [0; 3].map(|_| r.take::<8>().map(f64::from_le_bytes));
            positions.push(DVec3::new(c[0]?, c[1]?, c[2]?));
        }
        let nf = r.len()?;
        let mut quads = Vec::with_capacity(nf);
        for _ in 0..nf {
            let c = [0; 4].map(|_| r.take::<4>().map(u32::from_le_bytes));
            quads.push([c[0]?, c[1]?, c[2]?, c[3]?]);
        }
        let nfeat = r.len()?;
        let features = (0..nfeat)
            .map(|_| r.take::<4>().map(f32::from_le_bytes))
            .collect::<Option<Vec<_>>>()?;
        let ns = r.len()?;
        let stencil = (0..ns)
            .map(|_| r.take::<4>().map(i32::from_le_bytes))
            .collect::<Option<Vec<_>>>()?;
        let mut labels = [Vec::new(), Vec::new()];
        for list in &mut labels {
            let nl = r.len()?;
            *list = (0..nl)
                .map(|_| r.take::<4>().map(u32::from_le_bytes))
                .collect::<Option<Vec<_>>>()?;
        }
        let [labels, face_labels] = labels;
        let mesh = Mesh::from_quads(&positions, &quads).ok()?;
        if features.len() != mesh.num_edges() * FEATURES
            || stencil.len() != mesh.num_edges() * STENCIL
            || !(face_labels.is_empty() || face_labels.len() == mesh.num_faces())
        {
            return None;
        }
        out.push(Variant::new(mesh, features, stencil, labels, face_labels));
    }
    r.0.is_empty().then_some(out)
}

/// Per-channel mean and standard deviation of the edge features of every variant of `data`
/// (every row is a real edge: nothing is padded), accumulated with
/// [`quadmesh_features::NormAccumulator`]; the statistics a model is trained and saved with.
///
/// # Errors
/// [`TrainError::Stats`] when `data` has no edges or a feature is not finite.
pub fn feature_stats(data: &[Prepared]) -> Result<NormStats, TrainError> {
    let mut acc = NormAccumulator::new();
    for v in data.iter().flat_map(|p| &p.variants) {
        acc.add_rows(&v.features)?;
    }
    Ok(acc.finish()?)
}

/// Helper for tests and tools: the raw feature row of edge `e`.
#[must_use]
pub fn feature_row(features: &[f32], e: EdgeId) -> &[f32] {
    &features[e.index() * FEATURES..(e.index() + 1) * FEATURES]
}
