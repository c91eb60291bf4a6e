//! Per-epoch metrics and the confusion matrix (paper table 3).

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
