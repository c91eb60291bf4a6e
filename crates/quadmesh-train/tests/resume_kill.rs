//! Interrupted training: a tiny run in a child process is killed with a real
//! SIGKILL at seeded random points, resumed with `--resume` to the end, and
//! must then equal an uninterrupted run with the same seed exactly: every
//! epoch's losses, accuracies and learning rate in `metrics.jsonl` (wall-time
//! columns aside), the best epoch, and the final weights bit for bit.
//!
//! The child is this test binary itself, run with `--exact child_train` and
//! the run described in environment variables, so the kill hits a real
//! process at a random moment: mid-batch, mid-evaluation or mid-checkpoint.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use quadmesh_train::{TrainArgs, default_device, load_model, train};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPOCHS: usize = 6;
const KILLS: usize = 5;
const ENV_CONFIG: &str = "QUADMESH_KILL_TEST_CONFIG";
const ENV_OUT: &str = "QUADMESH_KILL_TEST_OUT";
const ENV_RESUME: &str = "QUADMESH_KILL_TEST_RESUME";

/// The child process: trains as the environment says. Without the
/// environment (a normal test run) it does nothing.
#[test]
fn child_train() {
    let (Some(config), Some(out)) = (std::env::var_os(ENV_CONFIG), std::env::var_os(ENV_OUT))
    else {
        return;
    };
    let resume = std::env::var_os(ENV_RESUME).is_some();
    let args = TrainArgs {
        config: (!resume).then(|| PathBuf::from(config)),
        out: Some(PathBuf::from(out)),
        resume,
        ..TrainArgs::default()
    };
    if let Err(e) = args
        .resolve()
        .and_then(|config| train(&config, args.resume, &default_device()))
    {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Starts the child training into `out` (a fresh run, or `--resume`).
fn spawn(config: &Path, out: &Path, resume: bool) -> Child {
    let mut cmd = Command::new(std::env::current_exe().expect("test binary"));
    cmd.args(["--exact", "child_train", "--nocapture", "--test-threads=1"])
        .env(ENV_CONFIG, config)
        .env(ENV_OUT, out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if resume {
        cmd.env(ENV_RESUME, "1");
    }
    cmd.spawn().expect("spawn the child training")
}

fn finish(child: Child, what: &str) {
    let o = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{what} failed: {:?}\n{err}", o.status);
    assert!(!err.contains("panicked"), "{what}: {err}");
}

/// A tiny config: 2 levels of 8 channels, 2 variants, batch 4, a checkpoint
/// every epoch (2 kept), evaluation every epoch.
fn tiny_config(dir: &Path, root: &Path) -> PathBuf {
    let mut c = common::tiny_config(root, &dir.join("cache"), EPOCHS);
    c.seed = 7;
    c.optim.niter = 3;
    c.optim.niter_decay = 3;
    c.run.export_pooled = 2;
    let path = dir.join("tiny.toml");
    std::fs::write(&path, c.to_toml()).expect("write config");
    path
}

/// The epoch of `checkpoints/latest`, 0 before the first checkpoint.
fn latest_epoch(out: &Path) -> usize {
    std::fs::read_to_string(out.join("checkpoints/latest"))
        .ok()
        .and_then(|s| s.trim().strip_prefix("epoch-")?.parse().ok())
        .unwrap_or(0)
}

fn weights(run: &Path) -> Vec<u32> {
    let (net, _) = load_model(&run.join("last"), &default_device()).expect("last/ loads");
    net.parameter_values().iter().map(|x| x.to_bits()).collect()
}

#[test]
fn killed_and_resumed_runs_equal_an_uninterrupted_run() {
    let dir = common::temp_dir("resume-kill");
    let root = dir.join("data");
    common::tiny_dataset(&root);
    let config = tiny_config(&dir, &root);

    // The uninterrupted reference, in a child process as well.
    let reference = dir.join("reference");
    let mut child = spawn(&config, &reference, false);
    // The wall time between checkpoints (an epoch with its evaluation and
    // writes) sets the scale of the random delays.
    let mut seen: Vec<Instant> = Vec::new();
    while child.try_wait().expect("try_wait").is_none() {
        if latest_epoch(&reference) > seen.len() {
            seen.push(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    finish(child, "reference run");
    let per_epoch = match (seen.first(), seen.last()) {
        (Some(a), Some(b)) if seen.len() > 1 => (*b - *a) / (seen.len() as u32 - 1),
        _ => Duration::from_millis(50),
    };
    let want = common::without_times(common::read_metrics(&reference));
    assert_eq!(want.len(), EPOCHS);
    let want_weights = weights(&reference);

    // Five runs, each killed after a seeded random checkpoint plus a random
    // delay of up to 1.5 epochs; the last is killed twice (a second time in
    // its resumed part) before it is resumed to the end.
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0fc4);
    let max_delay = (per_epoch.as_millis() as u64 * 3 / 2).max(2);
    let mut interrupted = 0;
    for k in 0..KILLS {
        let out = dir.join(format!("killed{k}"));
        let mut child = spawn(&config, &out, false);
        if k + 1 == KILLS {
            let delay = rng.random_range(0..max_delay);
            interrupted += usize::from(kill_after(&mut child, &out, 1, delay));
            child = spawn(&config, &out, true);
        }
        let after = if k == 0 {
            1
        } else {
            rng.random_range(1..EPOCHS - 1)
        };
        let delay = rng.random_range(0..max_delay);
        let was_running = kill_after(&mut child, &out, after, delay);
        interrupted += usize::from(was_running);
        eprintln!(
            "kill {k}: after checkpoint {after} + {delay} ms: latest checkpoint epoch {}, \
             {} metric rows, still running: {was_running}",
            latest_epoch(&out),
            std::fs::read_to_string(out.join("metrics.jsonl"))
                .map(|s| s.lines().count())
                .unwrap_or(0)
        );
        finish(spawn(&config, &out, true), "resumed run");
        assert_eq!(
            common::without_times(common::read_metrics(&out)),
            want,
            "kill {k}: metrics differ"
        );
        assert_eq!(
            weights(&out),
            want_weights,
            "kill {k}: final weights differ"
        );
        let a = std::fs::read_to_string(out.join("confusion.csv")).expect("confusion");
        let b = std::fs::read_to_string(reference.join("confusion.csv")).expect("confusion");
        assert_eq!(a, b, "kill {k}: confusion differs");
    }
    // A kill that comes after the child finished still checks that resuming a
    // finished run changes nothing; most must hit a running child.
    assert!(
        interrupted > KILLS / 2,
        "only {interrupted} of {} kills hit a running child",
        KILLS + 1
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Waits until `out` holds checkpoint `after` (or the child ended), sleeps
/// `delay_ms`, then sends SIGKILL. Returns whether the child was still
/// running when killed.
fn kill_after(child: &mut Child, out: &Path, after: usize, delay_ms: u64) -> bool {
    let deadline = Instant::now() + Duration::from_secs(120);
    while latest_epoch(out) < after {
        if child.try_wait().expect("try_wait").is_some() {
            panic!("the child ended before checkpoint {after}");
        }
        assert!(Instant::now() < deadline, "no checkpoint {after} in 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(delay_ms));
    let running = child.try_wait().expect("try_wait").is_none();
    // `Child::kill` is SIGKILL on Unix: no destructor, no flush, no cleanup.
    let _ = child.kill();
    let status = child.wait().expect("wait");
    if running {
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            assert_eq!(
                status.signal(),
                Some(9),
                "not killed by SIGKILL: {status:?}"
            );
        }
    }
    running
}
