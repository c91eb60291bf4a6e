//! Seeded re-splits of a data set: the "split 10" of the SHREC'11 literature (a random 10
//! train / 10 test re-split of each class's meshes) for any data set in the
//! `<class>/{train,test}` layout.
//!
//! # The draw
//! For each class, in the sorted order of [`Dataset::classes`], every mesh of both splits
//! is listed by file name (then by source split, train first), and the list is shuffled by
//! a Fisher-Yates shuffle driven by `ChaCha8Rng::seed_from_u64(mix(seed, class index))`;
//! the first `train` meshes of the shuffled list are the new train split, the rest the new
//! test split. The draw depends only on the seed, the class names and the file names, never
//! on the order the file system lists them in, so the same seed gives the same split on
//! every machine.
//!
//! # The output
//! `<out>/<class>/{train,test}/<file>` as symbolic links to the source files (or copies),
//! label files (`.fseg`, `.eseg`) beside each mesh linked or copied with it, and
//! `<out>/split.tsv`: one line per mesh, `class`, `split`, `file`, `source` (tab-separated,
//! sorted by class, split, file), so a split can be checked and cited.

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::dataset::{Dataset, label_paths};
use crate::error::{Split, TrainError};
use crate::mix;
use crate::prep::write_atomic;

/// How to re-split.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResplitOptions {
    /// Meshes per class in the new train split; the rest of each class are test.
    pub train: usize,
    /// The seed of the draw.
    pub seed: u64,
    /// Copy the files instead of linking them.
    pub copy: bool,
}

/// What a re-split wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResplitReport {
    /// Classes.
    pub classes: usize,
    /// Meshes in the new train split.
    pub train: usize,
    /// Meshes in the new test split.
    pub test: usize,
}

/// One mesh of the new split.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Placed {
    class: String,
    split: Split,
    name: String,
    source: PathBuf,
}

/// Re-splits the data set at `src` into the new folder `out` as the module docs say.
///
/// # Errors
/// The errors of [`Dataset::scan`]; [`TrainError::ResplitTooFew`] for a class with no
/// more than `train` meshes; [`TrainError::ResplitCollision`] for two meshes of one class
/// with one file name; [`TrainError::OutNotEmpty`] for an `out` that holds anything;
/// [`TrainError::Read`], [`TrainError::Write`].
pub fn resplit(
    src: &Path,
    out: &Path,
    options: &ResplitOptions,
) -> Result<ResplitReport, TrainError> {
    let ds = Dataset::scan(src, 0)?;
    if std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_some()) {
        return Err(TrainError::OutNotEmpty {
            path: out.to_owned(),
        });
    }
    let placed = draw(&ds, options)?;
    for p in &placed {
        let dir = out.join(&p.class).join(p.split.dir());
        std::fs::create_dir_all(&dir).map_err(TrainError::write(&dir))?;
        place(&p.source, &dir.join(&p.name), options.copy)?;
        let (eseg, fseg) = label_paths(&p.source);
        for label in [eseg, fseg] {
            if let Some(name) = label.file_name().filter(|_| label.is_file()) {
                place(&label, &dir.join(name), options.copy)?;
            }
        }
    }
    let mut lines = String::from("class\tsplit\tfile\tsource\n");
    for p in &placed {
        lines.push_str(&format!(
            "{}\t{}\t{}\t{}\n",
            p.class,
            p.split.dir(),
            p.name,
            p.source.display()
        ));
    }
    write_atomic(&out.join("split.tsv"), lines.as_bytes())?;
    let train = placed.iter().filter(|p| p.split == Split::Train).count();
    Ok(ResplitReport {
        classes: ds.classes.len(),
        train,
        test: placed.len() - train,
    })
}

/// The new split of every mesh of `ds`, sorted by class, split and file name.
fn draw(ds: &Dataset, options: &ResplitOptions) -> Result<Vec<Placed>, TrainError> {
    let mut placed = Vec::new();
    for (ci, class) in ds.classes.iter().enumerate() {
        let mut pool: Vec<(String, Split, PathBuf)> = ds
            .train
            .iter()
            .chain(&ds.test)
            .filter(|e| e.class == ci)
            .map(|e| {
                let name = e
                    .path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                (name, e.split, e.path.clone())
            })
            .collect();
        pool.sort_by(|a, b| {
            (&a.0, a.1 == Split::Test, &a.2).cmp(&(&b.0, b.1 == Split::Test, &b.2))
        });
        if let Some(w) = pool.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(TrainError::ResplitCollision {
                class: class.clone(),
                first: w[0].2.clone(),
                second: w[1].2.clone(),
            });
        }
        if pool.len() <= options.train {
            return Err(TrainError::ResplitTooFew {
                class: class.clone(),
                found: pool.len(),
                train: options.train,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(mix(options.seed, ci as u64));
        pool.shuffle(&mut rng);
        for (k, (name, _, source)) in pool.into_iter().enumerate() {
            let split = if k < options.train {
                Split::Train
            } else {
                Split::Test
            };
            placed.push(Placed {
                class: class.clone(),
                split,
                name,
                source,
            });
        }
    }
    placed.sort_by(|a, b| {
        (&a.class, a.split == Split::Test, &a.name).cmp(&(
            &b.class,
            b.split == Split::Test,
            &b.name,
        ))
    });
    Ok(placed)
}

/// Links `dst` to `src` (absolute), or copies it.
fn place(src: &Path, dst: &Path, copy: bool) -> Result<(), TrainError> {
    if copy {
        std::fs::copy(src, dst)
            .map(|_| ())
            .map_err(TrainError::write(dst))
    } else {
        let target = std::fs::canonicalize(src).map_err(TrainError::read(src))?;
        link(&target, dst)
    }
}

#[cfg(unix)]
fn link(target: &Path, dst: &Path) -> Result<(), TrainError> {
    std::os::unix::fs::symlink(target, dst).map_err(TrainError::write(dst))
}

#[cfg(not(unix))]
fn link(target: &Path, dst: &Path) -> Result<(), TrainError> {
    std::fs::copy(target, dst)
        .map(|_| ())
        .map_err(TrainError::write(dst))
}
