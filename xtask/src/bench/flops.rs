//! The analytic FLOP count of the classifier that a training config describes (the roofline
//! table and the training-step target).
//!
//! Counted: the matrix products. Per level a residual block of two MeshConvs, `C_in -> C_out`
//! and `C_out -> C_out`, each one product of the `[E, S C_in]` stencil stack with an
//! `[S C_in, C_out]` weight (`2 E S C_in C_out` FLOPs) at the level's input edge count `E`,
//! where `S = 1 + stencil width` (the edge, three neighbour sums, three absolute
//! differences); then the head's two FCs, `readout -> fc_hidden -> classes`. Norms, gathers
//! and pooling averages are left out (memory-bound and small). A training step costs 3x
//! forward (forward, grad-input and grad-weight products).

use std::path::Path;

use quadmesh_train::config::ModelConfig;
use quadmesh_train::{Readout, Task, TrainConfig};

use super::error::BenchError;

/// The config whose network is counted, relative to the workspace root (the network that
/// `quadmesh-train`'s step bench and the epoch timing train).
pub const NETWORK_CONFIG: &str = "configs/paper.toml";
/// Input edges per mesh of the count (the step bench's meshes have about 2,000).
pub const INPUT_EDGES: usize = 2000;
/// Classes of the counted head (psb-quad's 19).
pub const CLASSES: usize = 19;

/// The shapes of a classifier's matrix products.
#[derive(Debug, Clone, PartialEq)]
pub struct FlopModel {
    /// Channels per input edge (`model.features`).
    pub input_channels: usize,
    /// Per level: output channels and the edge count the level pools to.
    pub levels: Vec<(usize, usize)>,
    /// Rows of the stencil stack per input channel: 1 + the stencil width.
    pub stack: usize,
    /// Inputs of the head's first FC (`model.readout` over the levels' channels).
    pub readout: usize,
    /// Hidden width of the head.
    pub fc_hidden: usize,
}

impl FlopModel {
    /// The classifier of the config file at `path` (read by [`TrainConfig::load`]).
    ///
    /// # Errors
    /// [`BenchError::Config`] for a config that does not load, [`BenchError::NotClassifier`]
    /// for a segmentation config.
    pub fn load(path: &Path) -> Result<Self, BenchError> {
        let config = TrainConfig::load(path).map_err(BenchError::Config)?;
        if config.task != Task::Classification {
            return Err(BenchError::NotClassifier {
                path: path.to_path_buf(),
            });
        }
        Ok(Self::from_model(&config.model))
    }

    /// The classifier of a config's model section.
    pub fn from_model(model: &ModelConfig) -> Self {
        let input_channels = model.features.channels();
        let net = &model.net;
        let last = net.channels.last().copied().unwrap_or(input_channels);
        let levels_sum = net.channels.iter().sum::<usize>() + last;
        let readout = match net.readout {
            Readout::Last => last,
            Readout::Levels => levels_sum,
            Readout::LevelsMax => 2 * levels_sum,
        };
        Self {
            input_channels,
            levels: net
                .channels
                .iter()
                .copied()
                .zip(net.pool_targets.iter().copied())
                .collect(),
            stack: 1 + quadmesh_train::prep::STENCIL,
            readout,
            fc_hidden: net.fc_hidden,
        }
    }

    /// Forward FLOPs per mesh of `input_edges` edges with a head of `classes` outputs.
    pub fn forward_flops(&self, input_edges: usize, classes: usize) -> f64 {
        let s = self.stack;
        let mut edges = input_edges;
        let mut cin = self.input_channels;
        let mut f = 0.0;
        for &(cout, target) in &self.levels {
            let e = edges as f64;
            f += 2.0 * e * (s * cin * cout) as f64 + 2.0 * e * (s * cout * cout) as f64;
            edges = target;
            cin = cout;
        }
        f + 2.0 * (self.readout * self.fc_hidden + self.fc_hidden * classes) as f64
    }

    /// [`Self::forward_flops`] of the bench's meshes ([`INPUT_EDGES`], [`CLASSES`]).
    pub fn bench_forward_flops(&self) -> f64 {
        self.forward_flops(INPUT_EDGES, CLASSES)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::testing::TempDir;

    fn tiny(pool: usize, extra: &str) -> FlopModel {
        let text = format!(
            "[model]\nchannels = [4]\npool_targets = [{pool}]\nfc_hidden = 3\nnorm_groups = 2\n{extra}"
        );
        let config = TrainConfig::from_toml(&text, Path::new("tiny.toml")).expect("tiny config");
        FlopModel::from_model(&config.model)
    }

    #[test]
    fn one_level_network_matches_a_hand_count() {
        // 1 level, 7 paper features in, 4 channels out, FC 3, 2 classes, 10 input edges;
        // stack S = 1 + 6 = 7 rows per input channel.
        //   conv0 7 -> 4:  2 * 10 * (7 * 7) * 4 = 3920
        //   conv1 4 -> 4:  2 * 10 * (7 * 4) * 4 = 2240
        //   fc1 (readout "last" = 4 inputs) 4 -> 3: 2 * 4 * 3 = 24
        //   fc2 3 -> 2:    2 * 3 * 2 = 12
        //   total 3920 + 2240 + 24 + 12 = 6196
        let m = tiny(5, "");
        assert_eq!(m.stack, 7);
        assert_eq!(m.forward_flops(10, 2), 6196.0);
        // the only level's pool target comes after its convolutions: no effect
        assert_eq!(tiny(1, "").forward_flops(10, 2), 6196.0);
        // readout "levels": the level's mean before pooling and the pooled mean, 4 + 4 = 8
        // inputs, fc1 2 * 8 * 3 = 48: 6196 - 24 + 48 = 6220
        assert_eq!(tiny(5, "readout = \"levels\"").forward_flops(10, 2), 6220.0);
        // "levels_max": each mean and its maximum, 16 inputs, fc1 96: 6196 - 24 + 96 = 6268
        assert_eq!(
            tiny(5, "readout = \"levels_max\"").forward_flops(10, 2),
            6268.0
        );
        // "radial" features: 9 inputs, conv0 2 * 10 * (7 * 9) * 4 = 5040:
        // 5040 + 2240 + 24 + 12 = 7316
        assert_eq!(
            tiny(5, "features = \"radial\"").forward_flops(10, 2),
            7316.0
        );
    }

    #[test]
    fn second_level_runs_at_the_first_pool_target() {
        // levels 7 -> 4 (pool to 5 edges) -> 8 (pool to 2), 10 input edges, FC 3, 2 classes:
        //   level 0 at 10 edges: 3920 + 2240 = 6160
        //   level 1 at 5 edges:  2 * 5 * (7 * 4) * 8 + 2 * 5 * (7 * 8) * 8 = 2240 + 4480 = 6720
        //   head: 2 * 8 * 3 + 2 * 3 * 2 = 48 + 12 = 60
        let text =
            "[model]\nchannels = [4, 8]\npool_targets = [5, 2]\nfc_hidden = 3\nnorm_groups = 2\n";
        let config = TrainConfig::from_toml(text, Path::new("two.toml")).expect("two-level config");
        assert_eq!(
            FlopModel::from_model(&config.model).forward_flops(10, 2),
            6160.0 + 6720.0 + 60.0
        );
    }

    #[test]
    fn the_paper_config_is_the_counted_network() {
        // level sums: 2000*(7*64+64*64), 1100*(64*128+128*128), 900*(128*256+256*256), 600*(256*256*2)
        let want = 14.0 * (2000.0 * 4544.0 + 1100.0 * 24576.0 + 900.0 * 98304.0 + 600.0 * 131072.0)
            + 2.0 * (256.0 * 100.0 + 100.0 * 19.0);
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let m = FlopModel::load(&root.join(NETWORK_CONFIG)).expect("configs/paper.toml loads");
        assert_eq!(m.bench_forward_flops(), want);
    }

    #[test]
    fn the_count_follows_the_config_file() {
        let tmp = TempDir::new("flops");
        let path = tmp.path().join("net.toml");
        let write = |text: &str| std::fs::write(&path, text).expect("write config");
        write("[model]\nchannels = [4]\npool_targets = [5]\nfc_hidden = 3\nnorm_groups = 2\n");
        let small = FlopModel::load(&path).expect("loads").forward_flops(10, 2);
        write("[model]\nchannels = [8]\npool_targets = [5]\nfc_hidden = 3\nnorm_groups = 2\n");
        let wide = FlopModel::load(&path).expect("loads").forward_flops(10, 2);
        // 8 channels: 2*10*49*8 + 2*10*56*8 + 2*8*3 + 2*3*2 = 7840 + 8960 + 48 + 12
        assert_eq!((small, wide), (6196.0, 16860.0));
        write(
            "task = \"segmentation\"\n[model]\nchannels = [4, 4]\npool_targets = [5]\nnorm_groups = 2\n",
        );
        let seg = FlopModel::load(&path);
        assert!(
            matches!(seg, Err(BenchError::NotClassifier { .. })),
            "{seg:?}"
        );
        write("[model]\nchannels = \"wide\"\n");
        assert!(matches!(FlopModel::load(&path), Err(BenchError::Config(_))));
        let absent = FlopModel::load(&tmp.path().join("absent.toml"));
        assert!(matches!(absent, Err(BenchError::Config(_))));
    }
}
