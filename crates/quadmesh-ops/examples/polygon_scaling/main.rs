//! Scaling of `convert` on meshes with one huge polygon.
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example polygon_scaling -- \
//!     --sizes 10000,20000,40000,80000 --target-edges 2000
//! ```
//!
//! Two shapes per corner count `n`:
//!
//! - `disc`: one planar regular `n`-gon (a disc with one boundary loop);
//! - `cap`: a closed cylinder of `n` quads around, whose top is one
//!   non-planar `n`-gon (its rim waves up and down) and whose bottom is one
//!   planar `n`-gon;
//! - `ring` (on request): one planar `n`-gon inside a ring of `n` quads, so
//!   that the large face has no side on the boundary.
//!
//! For each, [`quadrangulate`] (pairing) and then [`convert`] with the
//! target (which quadrangulates again) are timed in on-CPU time of the
//! thread (`CLOCK_THREAD_CPUTIME_ID`: both run on this one thread, and the
//! time does not count other processes sharing the cores), and the ratio of
//! `convert`'s time to the previous size's is printed, with the largest
//! vertex valence after quadrangulation. One line per run, then a Markdown
//! table. `--reps k` repeats each timing and keeps the smallest.

use quadmesh_core::Mesh;
use quadmesh_ops::quadrangulate::{ConvertOptions, Method, convert, quadrangulate};

mod shapes;
use shapes::{cap, disc, ringed_disc};

/// Seconds this thread has run on a CPU.
fn cpu_secs() -> f64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

fn max_valence(m: &Mesh) -> usize {
    m.vertices().map(|v| m.valence(v)).max().unwrap_or(0)
}

fn main() {
    let mut sizes = vec![10_000usize, 20_000, 40_000, 80_000];
    let mut target = 2000usize;
    let mut shapes = vec!["disc".to_string(), "cap".to_string()];
    let mut reps = 1usize;
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let v = it.next().unwrap_or_else(|| panic!("{k} needs a value"));
        match k.as_str() {
            "--sizes" => {
                sizes = v
                    .split(',')
                    .map(|s| s.parse().expect("--sizes: comma-separated integers"))
                    .collect()
            }
            "--target-edges" => target = v.parse().expect("--target-edges: an integer"),
            "--shapes" => shapes = v.split(',').map(str::to_string).collect(),
            "--reps" => reps = v.parse().expect("--reps: an integer"),
            other => panic!("unknown argument {other}"),
        }
    }
    let mut rows = Vec::new();
    for shape in &shapes {
        let mut prev: Option<f64> = None;
        for &n in &sizes {
            let mesh = match shape.as_str() {
                "disc" => disc(n),
                "cap" => cap(n),
                "ring" => ringed_disc(n),
                other => panic!("unknown shape {other}: disc, cap or ring"),
            };
            let opts = ConvertOptions {
                method: Method::Pair,
                target_edges: Some(target),
                quadric: 0.0,
            };
            let (mut tq, mut tc) = (f64::INFINITY, f64::INFINITY);
            let mut last = None;
            for _ in 0..reps.max(1) {
                let t0 = cpu_secs();
                let quad = quadrangulate(&mesh, Method::Pair).map(|(m, _)| m);
                tq = tq.min(cpu_secs() - t0);
                let t1 = cpu_secs();
                let res = convert(&mesh, &opts);
                tc = tc.min(cpu_secs() - t1);
                last = Some((quad, res));
            }
            let Some((quad, res)) = last else { continue };
            let quad = quad.expect("quadrangulation");
            let valence = max_valence(&quad);
            let (edges, status) = match &res {
                Ok((m, r)) => (
                    format!("{} (max valence {})", m.num_edges(), max_valence(m)),
                    r.simplify
                        .as_ref()
                        .map_or("-".into(), |s| format!("{:?}", s.status)),
                ),
                Err(e) => ("-".into(), format!("error: {e}")),
            };
            let ratio = prev.map_or("-".into(), |p| format!("{:.2}", tc / p));
            prev = Some(tc);
            println!(
                "{shape} n={n} quads={} max_valence={valence} quadrangulate={tq:.3}s \
                 convert={tc:.3}s ratio={ratio} edges={edges} status={status}",
                quad.num_faces()
            );
            rows.push(format!(
                "| {shape} | {n} | {} | {valence} | {tq:.3} | {tc:.3} | {ratio} | {edges} |",
                quad.num_faces()
            ));
        }
    }
    println!(
        "\n| shape | corners | quads | max valence | quadrangulate (s) | convert (s) | \
         ratio per doubling | edges out |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
}
