//! The report: targets, roofline, criterion table and `docs/benchmarks.json`, from the
//! criterion results, the scaling runs and the epoch timing.

use std::fmt::Write as _;

use super::criterion::BenchResult;
use super::scaling::elog_exponent;
use super::{PSB_LARGE, PSB_QUAD, RunInfo};

/// The nn bench's matrix-product ceiling (the step bench measures the same product as
/// `train_step_ceiling/...`, which is preferred).
const NN_CEILING: &str = "mesh_conv_8x2000_64to128/matmul_ceiling";

/// The original's measured figures (docs/REFERENCE.md, this kind of machine).
const ORIGINAL_POOL_S: f64 = 9.3;
const ORIGINAL_STEP_S: f64 = 11.3;

/// One row of the targets table: target, measured, status, source.
type Target = (String, String, String, String);

/// Results arranged for the tables.
pub struct Report<'a> {
    results: &'a [BenchResult],
    pub(super) scaling: Vec<serde_json::Value>,
    pub(super) epoch: Option<serde_json::Value>,
    /// Forward FLOPs per mesh of the counted network ([`super::flops`]).
    forward_flops: f64,
}

impl<'a> Report<'a> {
    /// Arranges the results; `forward_flops` is the network's count per mesh.
    pub fn new(
        results: &'a [BenchResult],
        scaling: &[serde_json::Value],
        epoch: Option<serde_json::Value>,
        forward_flops: f64,
    ) -> Self {
        Self {
            results,
            scaling: scaling.to_vec(),
            epoch,
            forward_flops,
        }
    }

    /// The criterion results.
    pub fn results(&self) -> &[BenchResult] {
        self.results
    }

    /// `docs/benchmarks.json`.
    pub fn json(&self, info: &RunInfo) -> String {
        let items: Vec<serde_json::Value> = self
            .results
            .iter()
            .map(|r| {
                serde_json::json!({
                    "id": r.id,
                    "median_ns": r.median_ns,
                    "mad_ns": r.mad_ns,
                    "ci_ns": [r.ci_ns.0, r.ci_ns.1],
                    "elements": r.elements,
                })
            })
            .collect();
        let v = serde_json::json!({
            "command": "cargo xtask bench",
            "criterion_command": info.criterion_command,
            "scaling_command": info.scaling_command,
            "cores": cores(),
            "seconds": {"criterion_build": info.build_s, "criterion": info.criterion_s, "total": info.total_s},
            "results": items,
            "targets": self.targets_json(),
            "roofline": self.roofline_json(),
            "epoch": self.epoch,
            "scaling": {"runs": self.scaling, "fits": self.fits_json()},
        });
        serde_json::to_string_pretty(&v).unwrap_or_default()
    }

    /// The tables of the generated section of `docs/BENCHMARKS.md`, under a line on the run.
    pub fn tables(&self, info: &RunInfo) -> String {
        let mut tables = String::new();
        writeln!(
            tables,
            "Run: {} (criterion part {:.0} s of which building the benches {:.0} s, whole run {:.0} s{}).\n",
            if info.collected_only {
                "collected only"
            } else {
                "measured"
            },
            info.criterion_s,
            info.build_s,
            info.total_s,
            if info.collected_only {
                ", timings of an earlier run"
            } else {
                ""
            }
        )
        .ok();
        tables.push_str("### Targets\n\n");
        tables.push_str(&self.targets_table());
        tables.push_str("\n### Roofline\n\n");
        tables.push_str(&self.roofline_table());
        tables.push_str("\n### Scaling (one process per size, single thread)\n\n");
        write!(tables, "Command: `{}`", info.scaling_command).ok();
        if info.psb_large {
            write!(tables, " and `--psb {PSB_LARGE} --method pair`").ok();
        }
        tables.push_str(".\n\n");
        tables.push_str(&self.scaling_table());
        tables.push_str("\n### Pooling: sequential against batched independent sets\n\n");
        tables.push_str(&self.pooling_table());
        tables.push_str("\n### Criterion results\n\n");
        tables.push_str(&to_markdown_table(self.results));
        tables
    }

    fn find(&self, id: &str) -> Option<&BenchResult> {
        self.results.iter().find(|r| r.id == id)
    }

    fn find_prefix(&self, prefix: &str) -> Option<&BenchResult> {
        self.results.iter().find(|r| r.id.starts_with(prefix))
    }

    /// Matrix-product ceiling, GFLOP/s: the one the step bench measures in its own process
    /// seconds before the step, else the nn bench's (same product, same run).
    fn ceiling(&self) -> Option<(f64, &BenchResult)> {
        let r = self
            .find_prefix("train_step_ceiling/")
            .or_else(|| self.find(NN_CEILING))?;
        Some((r.elements? / r.median_ns, r))
    }

    /// Criterion's training-step bench (quadmesh-train `benches/train_step.rs`,
    /// ids `train_step/...`, per batch of 8), when it exists.
    fn step(&self) -> Option<&BenchResult> {
        self.find_prefix("train_step/")
    }

    pub(super) fn roofline_json(&self) -> serde_json::Value {
        let fwd = self.forward_flops;
        serde_json::json!({
            "ceiling_gflops": self.ceiling().map(|c| c.0),
            "ceiling_bench": self.ceiling().map(|c| format!("{} ([16000 x 448] x [448 x 128], flex, all cores)", c.1.id)),
            "forward_flops_per_mesh": fwd,
            "train_step_flops_per_mesh": 3.0 * fwd,
            "train_step_ms_per_mesh": self.step().map(|s| ms(s.median_ns) / 8.0),
        })
    }

    pub fn roofline_table(&self) -> String {
        let fwd = self.forward_flops;
        let mut s = String::from("| quantity | value |\n|---|---|\n");
        match self.ceiling() {
            Some((g, r)) => writeln!(
                s,
                "| matrix-product ceiling (fp32, {} cores, `{}`) | {g:.1} GFLOP/s (median {}, MAD {}) |",
                cores(),
                r.id,
                human(r.median_ns),
                human(r.mad_ns)
            ),
            None => writeln!(s, "| matrix-product ceiling | not measured (nn bench missing) |"),
        }
        .ok();
        // The same product in the nn bench, minutes earlier: how much the machine drifted.
        if let (Some((_, used)), Some(nn)) = (self.ceiling(), self.find(NN_CEILING))
            && used.id != nn.id
            && let Some(e) = nn.elements
        {
            writeln!(
                s,
                "| the same product in the nn bench, earlier in the run (`{}`) | {:.1} GFLOP/s (median {}, MAD {}) |",
                nn.id,
                e / nn.median_ns,
                human(nn.median_ns),
                human(nn.mad_ns)
            )
            .ok();
        }
        writeln!(
            s,
            "| network forward FLOPs per 2,000-edge mesh (analytic, matrix products) | {:.3} GFLOP |",
            fwd / 1e9
        )
        .ok();
        writeln!(
            s,
            "| training step FLOPs per mesh (3x forward) | {:.3} GFLOP |",
            3.0 * fwd / 1e9
        )
        .ok();
        if let Some((g, _)) = self.ceiling() {
            writeln!(
                s,
                "| step time per mesh at 100% / 40% of the ceiling | {:.0} ms / {:.0} ms |",
                3.0 * fwd / (g * 1e6),
                3.0 * fwd / (0.4 * g * 1e6)
            )
            .ok();
            writeln!(
                s,
                "| epoch of 304 meshes at 40% of the ceiling (steps only) | {:.0} s |",
                304.0 * 3.0 * fwd / (0.4 * g * 1e9)
            )
            .ok();
        }
        s
    }

    fn targets(&self) -> Vec<Target> {
        let mut t = vec![
            self.pool_target(),
            self.features_target(),
            self.step_target(),
            match &self.epoch {
                Some(e) => epoch_target(e),
                None => (
                    "One epoch of psb-quad (304 training meshes) < 2 min".into(),
                    format!("not measured: needs `{PSB_QUAD}` (see the roofline's 40% estimate)"),
                    "pending".into(),
                    "-".into(),
                ),
            },
            self.simplify_target(),
        ];
        t.extend(self.scaling_target());
        t
    }

    fn pool_target(&self) -> Target {
        match self.find("pool_mesh/cube_sphere_2028_to_1100") {
            Some(r) => (
                "MeshPool 2,028 -> 1,100 edges, one thread: <= 2 ms (>= 4,000x the original 9.3 s)"
                    .into(),
                format!(
                    "{} (MAD {}), {:.0}x the original",
                    human(r.median_ns),
                    human(r.mad_ns),
                    ORIGINAL_POOL_S * 1e9 / r.median_ns
                ),
                status(r.median_ns <= 2e6),
                format!("criterion `{}`", r.id),
            ),
            None => missing("MeshPool 2,028 -> 1,100 <= 2 ms"),
        }
    }

    fn features_target(&self) -> Target {
        match self.find("compute_into/cube_sphere_2028_edges") {
            Some(r) => (
                "Features + stencil, 2,028-edge mesh: <= 0.2 ms".into(),
                format!("{} (MAD {})", human(r.median_ns), human(r.mad_ns)),
                status(r.median_ns <= 0.2e6),
                format!("criterion `{}`", r.id),
            ),
            None => missing("Features + stencil <= 0.2 ms"),
        }
    }

    fn step_target(&self) -> Target {
        let fwd = self.forward_flops;
        match (self.step(), self.ceiling()) {
            (Some(r), Some((g, _))) => {
                let per_mesh_ms = ms(r.median_ns) / 8.0;
                let achieved = 3.0 * fwd / (per_mesh_ms * 1e6);
                (
                    "Training step, batch 8 x 2,000 edges, both cores: >= 40% of the ceiling".into(),
                    format!(
                        "{per_mesh_ms:.0} ms per mesh ({:.0}x the original 11.3 s), {achieved:.1} GFLOP/s = {:.0}% of {g:.0}",
                        ORIGINAL_STEP_S * 1e3 / per_mesh_ms,
                        100.0 * achieved / g
                    ),
                    status(achieved >= 0.4 * g),
                    format!("criterion `{}`", r.id),
                )
            }
            _ => (
                "Training step, batch 8 x 2,000 edges: >= 40% of the ceiling".into(),
                "not measured: no `train_step/*` criterion result (quadmesh-train's step bench has not landed)".into(),
                "pending".into(),
                "-".into(),
            ),
        }
    }

    fn simplify_target(&self) -> Target {
        let big = self.find("large/simplify/torus_100352_to_2000");
        let gen100 = self.generated_at(100_000.0);
        match (big, gen100) {
            (Some(r), g) => {
                let extra = g
                    .map(|g| {
                        format!(
                            "; jittered cube-sphere {} edges: {:.0} ms wall, {:.0} ms CPU",
                            g["edges"],
                            g["simplify_2k"]["wall_ms"].as_f64().unwrap_or(f64::NAN),
                            g["simplify_2k"]["thread_cpu_ms"]
                                .as_f64()
                                .unwrap_or(f64::NAN)
                        )
                    })
                    .unwrap_or_default();
                (
                    "Simplifier, 100k-edge quad mesh -> 2k edges: < 1 s".into(),
                    format!("{} (MAD {}){extra}", human(r.median_ns), human(r.mad_ns)),
                    status(r.median_ns < 1e9),
                    format!("criterion `{}` + scaling run", r.id),
                )
            }
            (None, Some(g)) => {
                let w = g["simplify_2k"]["wall_ms"].as_f64().unwrap_or(f64::NAN);
                (
                    "Simplifier, 100k-edge quad mesh -> 2k edges: < 1 s".into(),
                    format!("{w:.0} ms wall ({} edges)", g["edges"]),
                    status(w < 1000.0),
                    "scaling run".into(),
                )
            }
            _ => missing("Simplifier 100k -> 2k < 1 s"),
        }
    }

    /// The scaling target, when the generated runs span more than one size.
    fn scaling_target(&self) -> Option<Target> {
        let fits = self.fits();
        let (lo, hi) = self.generated_edge_range();
        if hi <= lo {
            return None;
        }
        let bound = elog_exponent(lo, hi);
        let worst_t = fits
            .iter()
            .filter_map(|f| f.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let worst_m = fits
            .iter()
            .filter_map(|f| f.3)
            .fold(f64::NEG_INFINITY, f64::max);
        let list = fits
            .iter()
            .filter(|f| f.1.is_some())
            .map(|f| format!("{} {:.2}", f.0, f.1.unwrap_or(f64::NAN)))
            .collect::<Vec<_>>()
            .join(", ");
        Some((
            format!(
                "Scaling {lo:.0} -> {hi:.0} edges: time no worse than E log E (exponent <= {bound:.2}), memory linear (<= 1.05)"
            ),
            format!("time exponents (CPU): {list}; worst memory exponent {worst_m:.2}"),
            format!(
                "time {}, memory {}",
                status(worst_t <= bound + 0.05),
                status(worst_m <= 1.05)
            ),
            "scaling runs".into(),
        ))
    }

    pub(super) fn targets_json(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.targets()
                .into_iter()
                .map(|(t, m, s, src)| serde_json::json!({"target": t, "measured": m, "status": s, "source": src}))
                .collect(),
        )
    }

    pub fn targets_table(&self) -> String {
        let mut s =
            String::from("| target | measured (median) | status | source |\n|---|---|---|---|\n");
        for (t, m, st, src) in self.targets() {
            writeln!(s, "| {t} | {m} | {st} | {src} |").ok();
        }
        s
    }
}

/// The epoch target from the epoch timing's record (`target/epoch.json`).
fn epoch_target(e: &serde_json::Value) -> Target {
    let secs: Vec<f64> = e["train_seconds"]
        .as_array()
        .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
        .unwrap_or_default();
    let med = median(&secs);
    let (lo, hi) = (
        secs.iter().copied().fold(f64::INFINITY, f64::min),
        secs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    (
        format!(
            "One epoch of psb-quad ({} training meshes), paper network: < 2 min",
            e["train_meshes"]
        ),
        format!(
            "{med:.1} s per epoch ({}, {lo:.1}-{hi:.1} s; {:.0} ms per mesh); test evaluation {:.1} s; preprocessing {:.1} s, not in the epoch; whole process {:.0} s wall, {:.0} s CPU",
            match secs.len() {
                1 => format!(
                    "one epoch of {} steps",
                    e["train_meshes"].as_f64().map_or(0.0, |m| (m / 8.0).ceil())
                ),
                n => format!("median of {n} epochs"),
            },
            1e3 * med / e["train_meshes"].as_f64().unwrap_or(f64::NAN),
            e["eval_seconds"].as_f64().unwrap_or(f64::NAN),
            e["prep_seconds"].as_f64().unwrap_or(f64::NAN),
            e["wall_seconds"].as_f64().unwrap_or(f64::NAN),
            e["cpu_seconds"].as_f64().unwrap_or(f64::NAN),
        ),
        status(med < 120.0),
        format!("`{}`", e["command"].as_str().unwrap_or("?")),
    )
}

pub(super) fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn ms(ns: f64) -> f64 {
    ns / 1e6
}

fn human(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.2} s", ns / 1e9)
    } else if ns >= 1e6 {
        format!("{:.2} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.1} µs", ns / 1e3)
    } else {
        format!("{ns:.0} ns")
    }
}

fn status(ok: bool) -> String {
    if ok { "met".into() } else { "MISSED".into() }
}

fn missing(target: &str) -> Target {
    (
        target.into(),
        "not measured in this run".into(),
        "pending".into(),
        "-".into(),
    )
}

pub fn to_markdown_table(results: &[BenchResult]) -> String {
    let mut s = String::from(
        "| benchmark | median | MAD | 95% CI of median | rate |\n|---|---|---|---|---|\n",
    );
    for r in results {
        let rate = r
            .elements
            .map(|e| format!("{:.1} G/s", e / r.median_ns))
            .unwrap_or_default();
        writeln!(
            s,
            "| `{}` | {} | {} | {} - {} | {} |",
            r.id,
            human(r.median_ns),
            human(r.mad_ns),
            human(r.ci_ns.0),
            human(r.ci_ns.1),
            rate
        )
        .ok();
    }
    s
}

pub(super) fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(id: &str, median_ns: f64, elements: Option<f64>) -> BenchResult {
        BenchResult {
            id: id.into(),
            median_ns,
            mad_ns: 1e4,
            ci_ns: (0.9 * median_ns, 1.1 * median_ns),
            elements,
        }
    }

    #[test]
    fn criterion_table_rows_give_times_and_rates() {
        let t = to_markdown_table(&[result("g/f", 1.5e6, Some(3e6))]);
        assert!(
            t.ends_with("| `g/f` | 1.50 ms | 10.0 µs | 1.35 ms - 1.65 ms | 2.0 G/s |\n"),
            "{t}"
        );
    }

    #[test]
    fn the_step_target_and_roofline_use_the_given_flop_count() {
        // ceiling: 1e9 FLOP in 1e7 ns = 100 GFLOP/s; step: 8 meshes in 80 ms = 10 ms per mesh,
        // so 3 * fwd / 1e7 FLOP/ns: fwd 1e8 gives 30 GFLOP/s (30%, missed), 2e8 gives 60 (met)
        let results = [
            result("train_step/paper_8x2000_edges", 8e7, None),
            result("train_step_ceiling/matmul", 1e7, Some(1e9)),
        ];
        let row = |fwd: f64| {
            let report = Report::new(&results, &[], None, fwd);
            let (target, measured, status, _) = report.step_target();
            assert!(target.starts_with("Training step"), "{target}");
            (measured, status, report.roofline_table())
        };
        let (m30, s30, table30) = row(1e8);
        assert!(m30.contains("30.0 GFLOP/s = 30% of 100"), "{m30}");
        assert_eq!(s30, "MISSED");
        assert!(
            table30.contains("(analytic, matrix products) | 0.100 GFLOP |"),
            "{table30}"
        );
        assert!(table30.contains("| training step FLOPs per mesh (3x forward) | 0.300 GFLOP |"));
        let (m60, s60, _) = row(2e8);
        assert!(m60.contains("60.0 GFLOP/s = 60% of 100"), "{m60}");
        assert_eq!(s60, "met");
    }
}
