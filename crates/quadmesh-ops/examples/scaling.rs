//! Scaling of the topology pipeline with mesh size, one mesh per process.
//!
//! ```text
//! cargo run --release -p quadmesh-ops --example scaling -- --edges 20000
//! cargo run --release -p quadmesh-ops --example scaling -- \
//!     --psb ../shared/datasets/psb-tri/Bust/305.off.gz --method pair
//! ```
//!
//! Builds one mesh (a jittered cube-sphere with about `--edges` edges, or a
//! quadrangulated triangle mesh from `--psb`), then times, single-threaded:
//!
//! - `features`: [`quadmesh_features::compute_into`] (7 features + stencil);
//! - `pool_half`: [`pool_mesh`] to half the edges, priorities = the squared
//!   L2 norm of each edge's feature row (MeshPool's key);
//! - `pool_half_parallel`: the batched independent-set pooling of
//!   [`quadmesh_ops::pool_parallel`] on the rayon pool, same priorities;
//! - `simplify_2k`: [`simplify`] with [`GeometricPriority`] to 2,000 edges.
//!
//! Each phase is repeated (at least `--min-reps`, until `--min-secs` of wall
//! time) on a fresh clone; the median wall time and the median on-CPU time of
//! the thread and of the process (`CLOCK_THREAD_CPUTIME_ID`,
//! `CLOCK_PROCESS_CPUTIME_ID`: what the code costs while other processes
//! share the cores) are reported. Memory: the process
//! peak resident set (`VmHWM`) is reset through `/proc/self/clear_refs`
//! before each phase and read after it, so each phase's peak is its own
//! (clones and inputs included). One process per size keeps the peaks
//! separate. Prints one JSON object on stdout.

use std::hint::black_box;
use std::time::Instant;

use quadmesh_core::Mesh;
use quadmesh_core::testing::cube_sphere;
use quadmesh_features::{EdgeData, NUM_FEATURES, compute_into};
use quadmesh_ops::pool_parallel::{BatchOptions, ParallelPoolScratch, pool_mesh_batched};
use quadmesh_ops::quadrangulate::{Method, quadrangulate, read_polygon_mesh};
use quadmesh_ops::{GeometricPriority, PoolScratch, SimplifyOptions, pool_mesh, simplify};

struct Args {
    edges: usize,
    psb: Option<String>,
    method: Method,
    min_reps: usize,
    max_reps: usize,
    min_secs: f64,
    simplify_target: usize,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        edges: 2000,
        psb: None,
        method: Method::Pair,
        min_reps: 3,
        max_reps: 200,
        min_secs: 0.5,
        simplify_target: 2000,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or_else(|| format!("{k} needs a value"));
        match k.as_str() {
            "--edges" => a.edges = val()?.parse().map_err(|e| format!("--edges: {e}"))?,
            "--psb" => a.psb = Some(val()?),
            "--method" => {
                let v = val()?;
                a.method = Method::from_name(&v).ok_or(format!("--method {v}: pair or split"))?;
            }
            "--min-reps" => a.min_reps = val()?.parse().map_err(|e| format!("--min-reps: {e}"))?,
            "--max-reps" => a.max_reps = val()?.parse().map_err(|e| format!("--max-reps: {e}"))?,
            "--min-secs" => a.min_secs = val()?.parse().map_err(|e| format!("--min-secs: {e}"))?,
            "--simplify-target" => {
                a.simplify_target = val()?
                    .parse()
                    .map_err(|e| format!("--simplify-target: {e}"))?
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(a)
}

/// Nanoseconds this thread has run on a CPU (`CLOCK_THREAD_CPUTIME_ID`, through libc so that valgrind can run it).
fn on_cpu_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Nanoseconds the whole process (all threads) has run on a CPU.
fn process_cpu_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

fn status_kib(key: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn reset_peak() {
    // "5" resets VmHWM to the current RSS (Linux >= 4.0)
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

struct Phase {
    name: &'static str,
    wall: Vec<f64>,
    cpu: Vec<f64>,
    proc_cpu: Vec<f64>,
    peak_kib: u64,
    base_kib: u64,
    detail: String,
}

impl Phase {
    fn json(&mut self) -> String {
        let w = median(&mut self.wall);
        let c = median(&mut self.cpu);
        let p = median(&mut self.proc_cpu);
        let (lo, hi) = (
            self.wall.first().copied().unwrap_or(f64::NAN),
            self.wall.last().copied().unwrap_or(f64::NAN),
        );
        format!(
            "\"{}\":{{\"reps\":{},\"wall_ms\":{w:.6},\"wall_min_ms\":{lo:.6},\"wall_max_ms\":{hi:.6},\"thread_cpu_ms\":{c:.6},\"process_cpu_ms\":{p:.6},\"peak_rss_kib\":{},\"rss_before_kib\":{},{}}}",
            self.name,
            self.wall.len(),
            self.peak_kib,
            self.base_kib,
            self.detail
        )
    }
}

/// Run `body` on a fresh `setup()` value until the repetition rules are met.
fn phase<T>(
    name: &'static str,
    a: &Args,
    mut setup: impl FnMut() -> T,
    mut body: impl FnMut(&mut T) -> String,
) -> Phase {
    let mut ph = Phase {
        name,
        wall: Vec::new(),
        cpu: Vec::new(),
        proc_cpu: Vec::new(),
        peak_kib: 0,
        base_kib: 0,
        detail: String::new(),
    };
    let start = Instant::now();
    let mut first = true;
    while ph.wall.len() < a.max_reps
        && (ph.wall.len() < a.min_reps || start.elapsed().as_secs_f64() < a.min_secs)
    {
        let mut input = setup();
        if first {
            ph.base_kib = status_kib("VmRSS:");
            reset_peak();
        }
        let (t, c, p) = (Instant::now(), on_cpu_ns(), process_cpu_ns());
        let d = body(black_box(&mut input));
        ph.wall.push(t.elapsed().as_secs_f64() * 1e3);
        ph.cpu.push((on_cpu_ns() - c) as f64 / 1e6);
        ph.proc_cpu.push((process_cpu_ns() - p) as f64 / 1e6);
        if first {
            ph.peak_kib = status_kib("VmHWM:");
            ph.detail = d;
            first = false;
        }
        drop(input);
    }
    ph
}

fn lcg_units(n: usize, mut s: u64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn build(a: &Args) -> Result<(Mesh, String), String> {
    if let Some(p) = &a.psb {
        let (tri, _) = read_polygon_mesh(p).map_err(|e| format!("{p}: {e}"))?;
        let (mut q, _) = quadrangulate(&tri, a.method).map_err(|e| format!("{p}: {e}"))?;
        q.compact();
        return Ok((q, format!("{} ({})", p, a.method.name())));
    }
    // cube-sphere with 12 n^2 edges, jittered by 20% of the shortest edge
    let n = ((a.edges as f64 / 12.0).sqrt().round() as usize).max(2);
    let mut spec = cube_sphere(n, true);
    let units = lcg_units(3 * spec.positions.len(), 17);
    spec.jitter(0.2, &units);
    Ok((spec.mesh(), format!("cube_sphere({n}) jittered 0.2")))
}

fn main() -> std::process::ExitCode {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let rss_start = status_kib("VmRSS:");
    let (mesh, source) = match build(&a) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let e0 = mesh.num_edges();
    let mut data = EdgeData::default();
    compute_into(&mesh, &mut data);
    let prio: Vec<f32> = data
        .features
        .chunks_exact(NUM_FEATURES)
        .map(|r| r.iter().map(|x| x * x).sum())
        .collect();

    let mut phases = Vec::new();
    phases.push(phase("features", &a, EdgeData::default, |out| {
        compute_into(&mesh, out);
        format!("\"rows\":{}", out.num_edges)
    }));
    let half = e0 / 2;
    let mut scratch = PoolScratch::new();
    phases.push(phase(
        "pool_half",
        &a,
        || mesh.clone(),
        |m| {
            let o = pool_mesh(m, &prio, half, &mut scratch).expect("compact mesh");
            format!("\"edges_out\":{},\"target\":{half}", o.edges_out)
        },
    ));
    let mut pscratch = ParallelPoolScratch::new();
    let parallel = BatchOptions::default();
    let serial = BatchOptions {
        parallel: false,
        ..parallel
    };
    phases.push(phase(
        "pool_half_batched_1thread",
        &a,
        || mesh.clone(),
        |m| {
            let (o, st) =
                pool_mesh_batched(m, &prio, half, &serial, &mut pscratch).expect("compact mesh");
            format!(
                "\"edges_out\":{},\"target\":{half},\"rounds\":{}",
                o.edges_out, st.rounds
            )
        },
    ));
    phases.push(phase(
        "pool_half_parallel",
        &a,
        || mesh.clone(),
        |m| {
            let (o, st) =
                pool_mesh_batched(m, &prio, half, &parallel, &mut pscratch).expect("compact mesh");
            format!(
                "\"edges_out\":{},\"target\":{half},\"rounds\":{},\"threads\":{}",
                o.edges_out,
                st.rounds,
                rayon::current_num_threads()
            )
        },
    ));
    let target = a.simplify_target;
    phases.push(phase(
        "simplify_2k",
        &a,
        || mesh.clone(),
        |m| {
            let o = simplify(
                m,
                &mut GeometricPriority::default(),
                target,
                &SimplifyOptions::default(),
            )
            .expect("valid mesh");
            format!("\"edges_out\":{},\"target\":{target}", o.edges)
        },
    ));
    let body: Vec<String> = phases.iter_mut().map(Phase::json).collect();
    println!(
        "{{\"source\":\"{}\",\"vertices\":{},\"edges\":{e0},\"faces\":{},\"rss_start_kib\":{rss_start},\"mesh_rss_kib\":{},{}}}",
        source.replace('\\', "/").replace('"', "'"),
        mesh.num_vertices(),
        mesh.num_faces(),
        status_kib("VmRSS:"),
        body.join(",")
    );
    std::process::ExitCode::SUCCESS
}
