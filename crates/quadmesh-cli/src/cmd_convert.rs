//! `quadmesh convert IN OUT [--target-edges N] [--method split|pair]`:
//! polygon meshes to simplified pure-quad meshes.
//!
//! `IN` is a mesh file (`.obj`, `.off`, optionally `.gz`) or a data set
//! folder (`<class>/<id>.off.gz` or `<class>/{train,test}/*.obj`); `OUT` is
//! then a mesh file or the output folder (`<OUT>/<class>/{train,test}/<id>.obj`,
//! converted in parallel). One line per mesh: V/E/F before and after,
//! genus, minimum corner angle, share of non-convex quads, time. Any failure
//! prints one line naming the file and makes the exit status non-zero.

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use quadmesh_ops::quadrangulate::{
    ConvertError, ConvertJob, ConvertOptions, FileReport, Method, convert_file, convert_tree,
};
use quadmesh_ops::simplify::SimplifyStatus;

const USAGE: &str = "usage: quadmesh convert IN OUT [--target-edges N] [--method split|pair]";

/// A command-line mistake.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ArgsError {
    /// `IN` or `OUT` is missing.
    MissingPath,
    /// A third positional argument.
    UnexpectedArgument(String),
    /// An option without its value.
    MissingValue(&'static str),
    /// `--target-edges` is not a positive integer.
    BadTarget(String),
    /// `--method` is neither `split` nor `pair`.
    BadMethod(String),
    /// An unknown option.
    UnknownOption(String),
}

impl fmt::Display for ArgsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgsError::MissingPath => write!(f, "missing IN or OUT; {USAGE}"),
            ArgsError::UnexpectedArgument(a) => write!(f, "unexpected argument `{a}`; {USAGE}"),
            ArgsError::MissingValue(o) => write!(f, "{o} needs a value; {USAGE}"),
            ArgsError::BadTarget(v) => {
                write!(f, "--target-edges `{v}` is not a positive integer")
            }
            ArgsError::BadMethod(v) => write!(f, "--method `{v}`: expected split or pair"),
            ArgsError::UnknownOption(o) => write!(f, "unknown option `{o}`; {USAGE}"),
        }
    }
}

impl std::error::Error for ArgsError {}

/// Parsed arguments of `quadmesh convert`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConvertArgs {
    /// Input file or folder.
    pub input: PathBuf,
    /// Output file or folder.
    pub output: PathBuf,
    /// Method and target.
    pub options: ConvertOptions,
}

/// Parse the arguments that follow `convert`.
pub fn parse_args(args: &[String]) -> Result<ConvertArgs, ArgsError> {
    let mut paths = Vec::new();
    let mut options = ConvertOptions::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--target-edges" => {
                let v = it.next().ok_or(ArgsError::MissingValue("--target-edges"))?;
                let n = v
                    .parse::<usize>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| ArgsError::BadTarget(v.clone()))?;
                options.target_edges = Some(n);
            }
            "--method" => {
                let v = it.next().ok_or(ArgsError::MissingValue("--method"))?;
                options.method =
                    Method::from_name(v).ok_or_else(|| ArgsError::BadMethod(v.clone()))?;
            }
            o if o.starts_with("--") => return Err(ArgsError::UnknownOption(o.to_string())),
            p if paths.len() < 2 => paths.push(PathBuf::from(p)),
            p => return Err(ArgsError::UnexpectedArgument(p.to_string())),
        }
    }
    let (Some(output), Some(input)) = (paths.pop(), paths.pop()) else {
        return Err(ArgsError::MissingPath);
    };
    Ok(ConvertArgs {
        input,
        output,
        options,
    })
}

fn status(r: &FileReport) -> &'static str {
    match r.report.simplify.as_ref().map(|s| s.status) {
        None => "",
        Some(SimplifyStatus::AtTarget) | Some(SimplifyStatus::OneAbove) => "",
        Some(SimplifyStatus::TargetNotReached { .. }) => " [target not reached]",
    }
}

fn line(path: &Path, r: &FileReport) -> String {
    let c = &r.report;
    let [v0, e0, f0] = c.input_counts;
    let [v1, e1, f1] = c.quad_counts;
    let [v, e, f] = c.counts;
    let pairing = match &c.quadrangulation.pairing {
        Some(p) => format!(
            " ({} pairs, {} by augmentation, {} unpaired{}, mean pair quality {:.2})",
            p.pairs,
            p.pairs.saturating_sub(p.greedy_pairs),
            p.unpaired_triangles,
            if c.quadrangulation.split_applied {
                ", split"
            } else {
                ""
            },
            p.mean_pair_quality
        ),
        None => String::new(),
    };
    format!(
        "{}: in V/E/F {v0}/{e0}/{f0} -> quads {v1}/{e1}/{f1}{pairing} -> out {v}/{e}/{f}, \
         genus {}, min angle {:.1} deg, non-convex {:.1}%, {:.2} s{}",
        path.display(),
        c.genus,
        c.min_corner_angle_deg,
        100.0 * c.non_convex_share,
        r.elapsed.as_secs_f64(),
        status(r),
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn summary(reports: &[&FileReport], failures: usize, wall: Duration) {
    let times: Vec<f64> = reports.iter().map(|r| r.elapsed.as_secs_f64()).collect();
    let edges: Vec<usize> = reports.iter().map(|r| r.report.counts[1]).collect();
    let angles: Vec<f64> = reports
        .iter()
        .map(|r| r.report.min_corner_angle_deg)
        .collect();
    let nonconvex: Vec<f64> = reports.iter().map(|r| r.report.non_convex_share).collect();
    let max_t = times.iter().copied().fold(0.0, f64::max);
    println!(
        "converted {} meshes, {failures} failed, in {:.1} s; per mesh: median {:.2} s, max {:.2} s",
        reports.len(),
        wall.as_secs_f64(),
        median(times.clone()),
        max_t
    );
    if !reports.is_empty() {
        println!(
            "edges: min {}, median {}, max {}; min corner angle (deg): min {:.1}, median {:.1}; \
             non-convex share: median {:.1}%, max {:.1}%",
            edges.iter().min().copied().unwrap_or(0),
            median(edges.iter().map(|&e| e as f64).collect()),
            edges.iter().max().copied().unwrap_or(0),
            angles.iter().copied().fold(f64::INFINITY, f64::min),
            median(angles),
            100.0 * median(nonconvex.clone()),
            100.0 * nonconvex.iter().copied().fold(0.0, f64::max),
        );
    }
}

/// Run `quadmesh convert` with the arguments that follow `convert`.
pub fn run(args: &[String]) -> ExitCode {
    let args = match parse_args(args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if args.input.is_dir() {
        let on_done = |job: &ConvertJob, r: &Result<FileReport, ConvertError>| match r {
            Ok(rep) => println!("{}", line(&job.input, rep)),
            Err(e) => eprintln!("error: {e}"),
        };
        match convert_tree(&args.input, &args.output, &args.options, &on_done) {
            Ok(tree) => {
                let ok: Vec<&FileReport> = tree
                    .results
                    .iter()
                    .filter_map(|r| r.as_ref().ok())
                    .collect();
                summary(&ok, tree.failures(), tree.elapsed);
                if tree.failures() == 0 {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        }
    } else {
        match convert_file(&args.input, Some(&args.output), &args.options) {
            Ok(rep) => {
                println!("{}", line(&args.input, &rep));
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(args: &[&str], expected: Result<(&str, &str, Method, Option<usize>), ArgsError>) {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let got = parse_args(&args);
        match (got, expected) {
            (Ok(a), Ok((i, o, m, t))) => {
                assert_eq!(a.input, PathBuf::from(i));
                assert_eq!(a.output, PathBuf::from(o));
                assert_eq!((a.options.method, a.options.target_edges), (m, t));
            }
            (Err(e), Err(x)) => assert_eq!(e, x),
            (g, x) => panic!("{args:?}: got {g:?}, expected {x:?}"),
        }
    }

    #[test]
    fn parse_cases() {
        check(
            &["a.off", "b.obj"],
            Ok(("a.off", "b.obj", Method::Pair, None)),
        );
        check(
            &["a", "--target-edges", "1800", "b", "--method", "split"],
            Ok(("a", "b", Method::Split, Some(1800))),
        );
        check(&["a"], Err(ArgsError::MissingPath));
        check(
            &["a", "b", "c"],
            Err(ArgsError::UnexpectedArgument("c".into())),
        );
        check(
            &["a", "b", "--target-edges"],
            Err(ArgsError::MissingValue("--target-edges")),
        );
        check(
            &["a", "b", "--target-edges", "0"],
            Err(ArgsError::BadTarget("0".into())),
        );
        check(
            &["a", "b", "--method", "x"],
            Err(ArgsError::BadMethod("x".into())),
        );
        check(
            &["a", "b", "--fast"],
            Err(ArgsError::UnknownOption("--fast".into())),
        );
    }
}
