//! The scaling runs (one process per size): fitted exponents and the scaling and pooling
//! tables.

use std::fmt::Write as _;

use super::report::Report;

/// Least-squares slope of log(y) on log(x).
pub fn loglog_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The exponent `E log E` has between the smallest and largest size.
pub(super) fn elog_exponent(e0: f64, e1: f64) -> f64 {
    ((e1 * e1.ln()) / (e0 * e0.ln())).ln() / (e1 / e0).ln()
}

const PHASES: [&str; 3] = ["features", "pool_half", "simplify_2k"];

/// A fitted phase: name, time exponent on thread CPU, on wall, memory exponent.
pub(super) type Fit = (String, Option<f64>, Option<f64>, Option<f64>);

impl Report<'_> {
    fn generated(&self) -> Vec<&serde_json::Value> {
        self.scaling
            .iter()
            .filter(|r| {
                r["source"]
                    .as_str()
                    .is_some_and(|s| s.starts_with("cube_sphere"))
            })
            .collect()
    }

    /// Smallest and largest edge count of the generated scaling runs (`(inf, 0)` if none).
    pub(super) fn generated_edge_range(&self) -> (f64, f64) {
        self.generated()
            .iter()
            .filter_map(|r| r["edges"].as_f64())
            .fold((f64::INFINITY, 0.0), |(lo, hi), e| (lo.min(e), hi.max(e)))
    }

    pub(super) fn generated_at(&self, edges: f64) -> Option<&serde_json::Value> {
        self.generated()
            .into_iter()
            .min_by(|a, b| {
                let d =
                    |r: &serde_json::Value| (r["edges"].as_f64().unwrap_or(0.0) / edges).ln().abs();
                d(a).total_cmp(&d(b))
            })
            .filter(|r| {
                let ratio = r["edges"].as_f64().unwrap_or(0.0) / edges;
                (0.8..1.25).contains(&ratio)
            })
    }

    pub(super) fn fits(&self) -> Vec<Fit> {
        // (phase, time exponent on thread CPU, on wall, peak-memory exponent)
        let g = self.generated();
        let mut out = Vec::new();
        for ph in PHASES {
            // simplification to 2k edges is only a measurement above 10x the target
            let rows: Vec<&&serde_json::Value> = g
                .iter()
                .filter(|r| ph != "simplify_2k" || r["edges"].as_f64().unwrap_or(0.0) >= 10_000.0)
                .collect();
            let pts = |key: &str| -> Vec<(f64, f64)> {
                rows.iter()
                    .map(|r| {
                        (
                            r["edges"].as_f64().unwrap_or(0.0),
                            r[ph][key].as_f64().unwrap_or(0.0),
                        )
                    })
                    .collect()
            };
            let mem: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| {
                    (
                        r["edges"].as_f64().unwrap_or(0.0),
                        r[ph]["peak_rss_kib"].as_f64().unwrap_or(0.0)
                            - r["rss_start_kib"].as_f64().unwrap_or(0.0),
                    )
                })
                .collect();
            out.push((
                ph.to_string(),
                loglog_slope(&pts("thread_cpu_ms")),
                loglog_slope(&pts("wall_ms")),
                loglog_slope(&mem),
            ));
        }
        let mesh: Vec<(f64, f64)> = g
            .iter()
            .map(|r| {
                (
                    r["edges"].as_f64().unwrap_or(0.0),
                    r["mesh_rss_kib"].as_f64().unwrap_or(0.0)
                        - r["rss_start_kib"].as_f64().unwrap_or(0.0),
                )
            })
            .collect();
        out.push((
            "mesh + features resident".into(),
            None,
            None,
            loglog_slope(&mesh),
        ));
        out
    }

    pub(super) fn fits_json(&self) -> serde_json::Value {
        let (lo, hi) = self.generated_edge_range();
        serde_json::json!({
            "method": "least-squares slope of log(time or memory) on log(edges) over the generated sizes (simplify: sizes >= 10,000 edges); memory = phase peak VmHWM - VmRSS at process start",
            "elog_e_exponent": if hi > lo { Some(elog_exponent(lo, hi)) } else { None },
            "phases": self.fits().iter().map(|(p, c, w, m)| serde_json::json!({
                "phase": p, "time_exponent_cpu": c, "time_exponent_wall": w, "memory_exponent": m,
            })).collect::<Vec<_>>(),
        })
    }

    pub fn scaling_table(&self) -> String {
        let mut s = String::from(
            "| mesh | edges | features | pool to half | simplify to 2k | peak RSS (features / pool / simplify) | mesh + features resident |\n|---|---|---|---|---|---|---|\n",
        );
        let cell = |r: &serde_json::Value, ph: &str| {
            let p = &r[ph];
            format!(
                "{:.3} ms ({:.3} CPU; {}-{}, n={})",
                p["wall_ms"].as_f64().unwrap_or(f64::NAN),
                p["thread_cpu_ms"].as_f64().unwrap_or(f64::NAN),
                short(p["wall_min_ms"].as_f64().unwrap_or(f64::NAN)),
                short(p["wall_max_ms"].as_f64().unwrap_or(f64::NAN)),
                p["reps"]
            )
        };
        let mib = |r: &serde_json::Value, ph: &str| {
            r[ph]["peak_rss_kib"].as_f64().unwrap_or(f64::NAN) / 1024.0
        };
        for r in &self.scaling {
            writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.1} / {:.1} / {:.1} MiB | {:.1} MiB |",
                r["source"].as_str().unwrap_or("?"),
                r["edges"],
                cell(r, "features"),
                cell(r, "pool_half"),
                cell(r, "simplify_2k"),
                mib(r, "features"),
                mib(r, "pool_half"),
                mib(r, "simplify_2k"),
                (r["mesh_rss_kib"].as_f64().unwrap_or(f64::NAN)
                    - r["rss_start_kib"].as_f64().unwrap_or(f64::NAN))
                    / 1024.0
            )
            .ok();
        }
        s.push_str("\nTimes: median wall (median thread CPU; wall min-max, repetitions). Peak RSS: the process's VmHWM, reset before each phase.\n\n");
        s.push_str("| phase | time exponent (CPU) | time exponent (wall) | memory exponent |\n|---|---|---|---|\n");
        for (p, c, w, m) in self.fits() {
            let f = |x: Option<f64>| x.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into());
            writeln!(s, "| {p} | {} | {} | {} |", f(c), f(w), f(m)).ok();
        }
        let (lo, hi) = self.generated_edge_range();
        if hi > lo {
            writeln!(
                s,
                "\nFitted over the generated cube-spheres (simplify: sizes >= 10,000 edges); memory = phase peak minus the process's RSS at start. E log E corresponds to exponent {:.2} over {lo:.0}-{hi:.0} edges.",
                elog_exponent(lo, hi)
            )
            .ok();
        }
        s
    }

    pub fn pooling_table(&self) -> String {
        let mut s = String::from(
            "| mesh | edges | sequential (`pool_mesh`) | batched, 1 thread | batched, rayon | rounds | batched rayon / sequential (wall) |\n|---|---|---|---|---|---|---|\n",
        );
        for r in &self.scaling {
            let w = |ph: &str| r[ph]["wall_ms"].as_f64().unwrap_or(f64::NAN);
            let c = |ph: &str| r[ph]["thread_cpu_ms"].as_f64().unwrap_or(f64::NAN);
            let pc = |ph: &str| r[ph]["process_cpu_ms"].as_f64().unwrap_or(f64::NAN);
            writeln!(
                s,
                "| {} | {} | {:.3} ms | {:.3} ms | {:.3} ms (main thread CPU {:.3}, process CPU {:.3}) | {} | {:.2} |",
                r["source"].as_str().unwrap_or("?"),
                r["edges"],
                w("pool_half"),
                w("pool_half_batched_1thread"),
                w("pool_half_parallel"),
                c("pool_half_parallel"),
                pc("pool_half_parallel"),
                r["pool_half_parallel"]["rounds"],
                w("pool_half_parallel") / w("pool_half")
            )
            .ok();
        }
        s
    }
}

fn short(ms: f64) -> String {
    if ms >= 100.0 {
        format!("{ms:.0}")
    } else if ms >= 1.0 {
        format!("{ms:.2}")
    } else {
        format!("{ms:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loglog_slope_recovers_exponents() {
        let pts: Vec<(f64, f64)> = [1e3, 1e4, 1e5].iter().map(|&x| (x, 3.0 * x * x)).collect();
        assert!((loglog_slope(&pts).unwrap_or(0.0) - 2.0).abs() < 1e-9);
        assert!(loglog_slope(&pts[..1]).is_none());
        let e = elog_exponent(2e3, 2e5);
        assert!(e > 1.0 && e < 1.2);
    }
}
