//! Writing the dataset to disk.
//!
//! Layout under the output folder:
//!
//! ```text
//! parts.txt                               "<id> <name>" per part, id order
//! manifest.tsv                            one row per mesh (no timings)
//! <class>/{train,test}/<class>_<nn>.obj   the mesh (written by write_mesh)
//! <class>/{train,test}/<class>_<nn>.eseg  one part id per line per edge
//! <class>/{train,test}/<class>_<nn>.fseg  one part id per line per face
//! ```
//!
//! Edge and face order are those of the mesh as [`read_mesh`] loads the OBJ
//! file; every file is re-read after writing and compared with the
//! generated mesh.

use std::path::{Path, PathBuf};
use std::time::Instant;

use quadmesh_core::{read_mesh, write_mesh};
use rayon::prelude::*;

use crate::error::ZooError;
use crate::generate::{Creature, ZooOptions, generate_instance};
use crate::parts::{Class, Part};

/// Figures of one class of a generated dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassReport {
    /// The class.
    pub class: Class,
    /// Meshes written.
    pub meshes: usize,
    /// Of which in the training split.
    pub train: usize,
    /// Fewest edges of a mesh.
    pub min_edges: usize,
    /// Most edges of a mesh.
    pub max_edges: usize,
    /// Body plans drawn in all (equals `meshes` when none was rejected).
    pub attempts: u32,
    /// Generation time summed over the class's meshes (seconds of wall
    /// time per mesh; meshes run in parallel).
    pub seconds: f64,
}

/// What [`generate_dataset`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetReport {
    /// Per-class figures, in class order.
    pub classes: Vec<ClassReport>,
    /// Files written.
    pub files: usize,
    /// Bytes written.
    pub bytes: u64,
    /// Wall time of the whole run, in seconds.
    pub seconds: f64,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ZooError + '_ {
    move |source| ZooError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_file(path: &Path, text: &str) -> Result<u64, ZooError> {
    std::fs::write(path, text).map_err(io_err(path))?;
    Ok(text.len() as u64)
}

/// One label per line.
pub fn labels_text(parts: &[Part]) -> String {
    let mut s = String::with_capacity(3 * parts.len());
    for p in parts {
        s.push_str(&p.id().to_string());
        s.push('\n');
    }
    s
}

/// Base file name of an instance, without extension: `<class>_<nn>`.
pub fn instance_name(class: Class, index: u32) -> String {
    format!("{}_{:02}", class.name(), index)
}

/// Write `creature` as `<dir>/<class>_<nn>.{obj,eseg,fseg}`, re-read the
/// mesh and check it is the generated one. Returns the OBJ path and the
/// bytes written.
pub fn write_creature(dir: &Path, creature: &Creature) -> Result<(PathBuf, u64), ZooError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let base = dir.join(instance_name(creature.class, creature.index));
    let obj = base.with_extension("obj");
    write_mesh(&creature.mesh, &obj).map_err(|source| ZooError::Mesh {
        path: obj.clone(),
        source,
    })?;
    let back = read_mesh(&obj).map_err(|source| ZooError::Mesh {
        path: obj.clone(),
        source,
    })?;
    if back != creature.mesh
        || back.num_edges() != creature.edge_parts.len()
        || back.num_faces() != creature.face_parts.len()
    {
        return Err(ZooError::ReloadMismatch { path: obj });
    }
    let mut bytes = std::fs::metadata(&obj).map_err(io_err(&obj))?.len();
    bytes += write_file(
        &base.with_extension("eseg"),
        &labels_text(&creature.edge_parts),
    )?;
    bytes += write_file(
        &base.with_extension("fseg"),
        &labels_text(&creature.face_parts),
    )?;
    Ok((obj, bytes))
}

/// Generate every instance of `opts` (in parallel; each is independent and
/// deterministic) and write the dataset under `out`. Existing files of the
/// same names are overwritten; nothing else is removed.
pub fn generate_dataset(out: &Path, opts: &ZooOptions) -> Result<DatasetReport, ZooError> {
    let start = Instant::now();
    let jobs: Vec<(Class, u32)> = opts
        .classes
        .iter()
        .flat_map(|&c| (0..opts.per_class).map(move |i| (c, i)))
        .collect();
    let results: Vec<Result<(Creature, f64), ZooError>> = jobs
        .par_iter()
        .map(|&(class, index)| {
            let t = Instant::now();
            generate_instance(class, index, opts.seed, opts).map(|c| (c, t.elapsed().as_secs_f64()))
        })
        .collect();
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let mut files = 0;
    let mut bytes = 0;
    let mut classes: Vec<ClassReport> = opts
        .classes
        .iter()
        .map(|&class| ClassReport {
            class,
            meshes: 0,
            train: 0,
            min_edges: usize::MAX,
            max_edges: 0,
            attempts: 0,
            seconds: 0.0,
        })
        .collect();
    let mut manifest =
        String::from("class\tsplit\tfile\tvertices\tedges\tfaces\tgenus\traw_faces\tattempts\n");
    for (k, res) in results.into_iter().enumerate() {
        let (creature, secs) = res?;
        let split = opts.split(creature.index);
        let dir = out.join(creature.class.name()).join(split.dir());
        let (_, b) = write_creature(&dir, &creature)?;
        files += 3;
        bytes += b;
        let m = &creature.mesh;
        manifest.push_str(&format!(
            "{}\t{}\t{}/{}/{}.obj\t{}\t{}\t{}\t{}\t{}\t{}\n",
            creature.class,
            split.dir(),
            creature.class,
            split.dir(),
            instance_name(creature.class, creature.index),
            m.num_vertices(),
            m.num_edges(),
            m.num_faces(),
            m.genus(),
            creature.raw_faces,
            creature.attempts
        ));
        let r = &mut classes[k / opts.per_class.max(1) as usize];
        r.meshes += 1;
        r.train += usize::from(split == quadmesh_core::Split::Train);
        r.min_edges = r.min_edges.min(m.num_edges());
        r.max_edges = r.max_edges.max(m.num_edges());
        r.attempts += creature.attempts;
        r.seconds += secs;
    }
    let mut parts = String::new();
    for p in Part::ALL {
        parts.push_str(&format!("{} {}\n", p.id(), p.name()));
    }
    bytes += write_file(&out.join("parts.txt"), &parts)?;
    bytes += write_file(&out.join("manifest.tsv"), &manifest)?;
    files += 2;
    for r in &mut classes {
        if r.meshes == 0 {
            r.min_edges = 0;
        }
    }
    Ok(DatasetReport {
        classes,
        files,
        bytes,
        seconds: start.elapsed().as_secs_f64(),
    })
}
