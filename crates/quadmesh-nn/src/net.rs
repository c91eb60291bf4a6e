//! The shape of a QuadMeshCNN network, shared by the classifier and the segmenter, as a
//! serialisable config that training configurations nest (`[model]` of a TOML config).

use burn::nn::Initializer;
use burn::serde::{Deserialize, Serialize};

use crate::classifier::{MeshClassifierConfig, Readout};
use crate::segmenter::MeshSegmenterConfig;

/// What a network looks like, without what the data decides (the number of classes, the
/// input channels): the levels' channels and pool targets, the head, the group norms and
/// the initialisation. Missing keys take the paper's values (table 2) when read, so a
/// configuration file names only what it changes. It builds both networks:
/// [`MeshNetConfig::classifier`] and [`MeshNetConfig::segmenter`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(crate = "burn::serde", default)]
pub struct MeshNetConfig {
    /// Output channels of each level.
    pub channels: Vec<usize>,
    /// Target edges after each level's pooling (classification: one per level;
    /// segmentation: the first `levels - 1` entries are used, so one config serves both).
    pub pool_targets: Vec<usize>,
    /// Hidden width of the classifier's fully connected head.
    pub fc_hidden: usize,
    /// Groups of the group norms.
    pub norm_groups: usize,
    /// Standard deviation of the normal weight initialisation.
    pub init_std: f64,
    /// Classification: dropout probability on the head's two fully connected inputs while
    /// training (0: none, the paper's network).
    pub dropout: f64,
    /// Classification: what the head reads (`last`, the paper's; `levels`; `levels_max`).
    #[serde(with = "readout_spelling")]
    pub readout: Readout,
}

impl Default for MeshNetConfig {
    fn default() -> Self {
        Self {
            channels: vec![64, 128, 256, 256],
            pool_targets: vec![1100, 900, 600, 400],
            fc_hidden: 100,
            norm_groups: 16,
            init_std: 0.02,
            dropout: 0.0,
            readout: Readout::Last,
        }
    }
}

impl MeshNetConfig {
    /// The weight initialiser: `N(0, init_std)`.
    #[must_use]
    pub fn initializer(&self) -> Initializer {
        Initializer::Normal {
            mean: 0.0,
            std: self.init_std,
        }
    }

    /// The classifier of this shape reading `input_channels` per edge, for `num_classes`
    /// classes.
    #[must_use]
    pub fn classifier(&self, input_channels: usize, num_classes: usize) -> MeshClassifierConfig {
        MeshClassifierConfig::new(num_classes)
            .with_input_channels(input_channels)
            .with_channels(self.channels.clone())
            .with_pool_targets(self.pool_targets.clone())
            .with_fc_hidden(self.fc_hidden)
            .with_norm_groups(self.norm_groups)
            .with_dropout(self.dropout)
            .with_readout(self.readout)
            .with_initializer(self.initializer())
    }

    /// The segmenter of this shape (the first `levels - 1` pool targets) reading
    /// `input_channels` per edge, for `num_parts` parts.
    #[must_use]
    pub fn segmenter(&self, input_channels: usize, num_parts: usize) -> MeshSegmenterConfig {
        let levels = self.channels.len();
        let targets = self.pool_targets.len().min(levels.saturating_sub(1));
        MeshSegmenterConfig::new(num_parts)
            .with_input_channels(input_channels)
            .with_channels(self.channels.clone())
            .with_pool_targets(self.pool_targets[..targets].to_vec())
            .with_norm_groups(self.norm_groups)
            .with_initializer(self.initializer())
    }
}

/// The spelling of [`Readout`] in configuration files: `last`, `levels`, `levels_max`.
pub mod readout_spelling {
    use burn::serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    use crate::classifier::Readout;

    const NAMES: [&str; 3] = ["last", "levels", "levels_max"];

    /// The spelling of `readout`.
    #[must_use]
    pub fn name(readout: Readout) -> &'static str {
        match readout {
            Readout::Last => NAMES[0],
            Readout::Levels => NAMES[1],
            Readout::LevelsMax => NAMES[2],
        }
    }

    /// Writes the spelling.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(readout: &Readout, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(name(*readout))
    }

    /// Reads the spelling.
    ///
    /// # Errors
    /// An unknown variant, naming the three spellings.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Readout, D::Error> {
        let text = String::deserialize(d)?;
        [Readout::Last, Readout::Levels, Readout::LevelsMax]
            .into_iter()
            .find(|r| name(*r) == text)
            .ok_or_else(|| D::Error::unknown_variant(&text, &NAMES))
    }
}
