//! Reading criterion's results: `target/criterion/<group>/<function>/new/{estimates,benchmark}.json`.

use std::path::Path;

/// One criterion result.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    /// `group/function` id.
    pub id: String,
    /// Median time per iteration, nanoseconds.
    pub median_ns: f64,
    /// Median absolute deviation, nanoseconds.
    pub mad_ns: f64,
    /// Lower and upper bound of the 95% confidence interval of the median.
    pub ci_ns: (f64, f64),
    /// Throughput elements per iteration, if the bench declared them.
    pub elements: Option<f64>,
}

/// Walks `dir` (`target/criterion`) for every `new/` folder (skipping criterion's `report/`
/// and `base/` folders), sorted by id; a missing `dir` has no results. A `new/` folder whose
/// two files are missing or unreadable is left out.
///
/// # Errors
/// A folder that cannot be listed.
pub fn collect(dir: &Path) -> std::io::Result<Vec<BenchResult>> {
    let mut out = Vec::new();
    if !dir.exists() {
        return Ok(out);
    }
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d)? {
            let p = entry?.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "report" || n == "base") {
                    continue;
                }
                if p.file_name().is_some_and(|n| n == "new") {
                    if let Some(r) = read_result(&p) {
                        out.push(r);
                    }
                } else {
                    stack.push(p);
                }
            }
        }
    }
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

fn read_result(new_dir: &Path) -> Option<BenchResult> {
    let read = |name: &str| std::fs::read_to_string(new_dir.join(name)).ok();
    parse_result(&read("estimates.json")?, &read("benchmark.json")?)
}

/// One result from the texts of criterion's `estimates.json` and `benchmark.json`: the id
/// (`full_id`) and the median's point estimate are required; the MAD and the median's
/// confidence bounds read as 0 when absent; the throughput is `Elements` or else `Bytes`.
pub fn parse_result(estimates: &str, benchmark: &str) -> Option<BenchResult> {
    let est: serde_json::Value = serde_json::from_str(estimates).ok()?;
    let bench: serde_json::Value = serde_json::from_str(benchmark).ok()?;
    let median = &est["median"];
    let elements = bench["throughput"]["Elements"]
        .as_f64()
        .or_else(|| bench["throughput"]["Bytes"].as_f64());
    Some(BenchResult {
        id: bench["full_id"].as_str()?.to_string(),
        median_ns: median["point_estimate"].as_f64()?,
        mad_ns: est["median_abs_dev"]["point_estimate"]
            .as_f64()
            .unwrap_or(0.0),
        ci_ns: (
            median["confidence_interval"]["lower_bound"]
                .as_f64()
                .unwrap_or(0.0),
            median["confidence_interval"]["upper_bound"]
                .as_f64()
                .unwrap_or(0.0),
        ),
        elements,
    })
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::bench::testing::TempDir;

    /// An `estimates.json` as criterion 0.5 writes it (trimmed to the fields it always has).
    pub(in crate::bench) fn estimates(median: f64, lo: f64, hi: f64, mad: f64) -> String {
        let est = |p: f64, lo: f64, hi: f64| {
            format!(
                r#"{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":{lo},"upper_bound":{hi}}},"point_estimate":{p},"standard_error":12.5}}"#
            )
        };
        format!(
            r#"{{"mean":{},"median":{},"median_abs_dev":{},"slope":null,"std_dev":{}}}"#,
            est(median * 1.01, lo, hi),
            est(median, lo, hi),
            est(mad, mad * 0.5, mad * 1.5),
            est(mad * 2.0, mad, mad * 3.0)
        )
    }

    /// A `benchmark.json`; `throughput` is criterion's JSON for it (`null` for none).
    pub(in crate::bench) fn benchmark(group: &str, function: &str, throughput: &str) -> String {
        format!(
            r#"{{"group_id":"{group}","function_id":"{function}","value_str":null,"throughput":{throughput},"full_id":"{group}/{function}","directory_name":"{group}/{function}","title":"{group}/{function}"}}"#
        )
    }

    /// Writes one result where criterion puts it under `criterion`, in `new/` and `base/`.
    pub(in crate::bench) fn write_result(
        criterion: &Path,
        (group, function): (&str, &str),
        estimates: &str,
        benchmark: &str,
    ) {
        for sub in ["new", "base"] {
            let d = criterion.join(group).join(function).join(sub);
            std::fs::create_dir_all(&d).expect("create result folder");
            std::fs::write(d.join("estimates.json"), estimates).expect("write estimates");
            std::fs::write(d.join("benchmark.json"), benchmark).expect("write benchmark");
        }
    }

    #[test]
    fn parses_criterion_estimates_and_throughput() {
        let r = parse_result(
            &estimates(1.5e6, 1.4e6, 1.6e6, 1e4),
            &benchmark(
                "pool_mesh",
                "cube_sphere_2028_to_1100",
                r#"{"Elements":2028}"#,
            ),
        )
        .expect("a complete result");
        assert_eq!(
            r,
            BenchResult {
                id: "pool_mesh/cube_sphere_2028_to_1100".into(),
                median_ns: 1.5e6,
                mad_ns: 1e4,
                ci_ns: (1.4e6, 1.6e6),
                elements: Some(2028.0),
            }
        );
        let bytes = parse_result(
            &estimates(10.0, 9.0, 11.0, 1.0),
            &benchmark("g", "f", r#"{"Bytes":4096}"#),
        );
        assert_eq!(bytes.and_then(|r| r.elements), Some(4096.0));
        let none = parse_result(
            &estimates(10.0, 9.0, 11.0, 1.0),
            &benchmark("g", "f", "null"),
        );
        assert_eq!(none.map(|r| r.elements), Some(None));
    }

    #[test]
    fn optional_fields_default_and_required_ones_reject() {
        let bare = r#"{"median":{"point_estimate":42.0}}"#;
        let r = parse_result(bare, &benchmark("g", "f", "null")).expect("median suffices");
        assert_eq!((r.median_ns, r.mad_ns, r.ci_ns), (42.0, 0.0, (0.0, 0.0)));
        assert!(
            parse_result(
                r#"{"mean":{"point_estimate":1.0}}"#,
                &benchmark("g", "f", "null")
            )
            .is_none()
        );
        assert!(parse_result(bare, r#"{"group_id":"g"}"#).is_none());
        assert!(parse_result("{not json", &benchmark("g", "f", "null")).is_none());
    }

    #[test]
    fn collect_walks_new_folders_sorted_and_skips_base_and_report() {
        let tmp = TempDir::new("collect");
        let crit = tmp.path().join("criterion");
        write_result(
            &crit,
            ("zeta", "last"),
            &estimates(3.0, 2.0, 4.0, 0.5),
            &benchmark("zeta", "last", "null"),
        );
        write_result(
            &crit,
            ("alpha", "first"),
            &estimates(1.0, 0.5, 1.5, 0.1),
            &benchmark("alpha", "first", r#"{"Elements":8}"#),
        );
        // criterion's HTML report folders hold no estimates
        std::fs::create_dir_all(crit.join("report")).expect("report folder");
        std::fs::create_dir_all(crit.join("alpha").join("report")).expect("report folder");
        // an interrupted run: `new/` without its files
        std::fs::create_dir_all(crit.join("broken").join("f").join("new")).expect("empty new");
        let got = collect(&crit).expect("walk");
        let ids: Vec<&str> = got.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, ["alpha/first", "zeta/last"]);
        assert_eq!(got[0].elements, Some(8.0));
        assert_eq!(got[1].median_ns, 3.0);
        assert!(
            collect(&tmp.path().join("absent"))
                .expect("no folder")
                .is_empty()
        );
    }
}
