//! Interrupted runs lose nothing: checkpoints and bit-identical resume (static, implicit and
//! explicit), SIGTERM, SIGINT and SIGKILL of the `ldpm` binary, refusal of a changed scene, and
//! identical outputs with one and two threads.
//!
//! Every comparison of `response.csv` is byte for byte: the file is written in shortest round-trip
//! form, so equal bytes mean equal `f64` values in every row, and anything less than an exact
//! continuation of the state (a history, a step size, a sign-rule direction off by one ulp) shows.

use ldpm::io::response::read_response;
use ldpm::run::{Checkpoint, Hooks, Quiet, Status};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const STATIC: &str = "three_point_bending_quick";
const EXPLICIT: &str = "three_point_bending_explicit_quick";

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn command(args: &[&str], threads: usize) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ldpm"));
    c.args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Runs the binary to its end; returns the exit code and stderr.
fn run_bin(args: &[&str], threads: usize) -> (i32, String) {
    let o = command(args, threads).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap()
}

/// An uninterrupted run of a built-in scene by the binary with `threads` threads (computed once
/// per scene and thread count): its directory.
fn reference(scene: &'static str, threads: usize) -> PathBuf {
    static DIRS: OnceLock<std::sync::Mutex<Vec<(String, PathBuf)>>> = OnceLock::new();
    let key = format!("{scene}-{threads}");
    let dirs = DIRS.get_or_init(Default::default);
    if let Some((_, d)) = dirs.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return d.clone();
    }
    let d = tmp(&format!("ref-{key}"));
    let (code, err) = run_bin(
        &["run", scene, "--out", d.to_str().unwrap(), "--quiet"],
        threads,
    );
    assert_eq!(code, 0, "{scene}: {err}");
    dirs.lock().unwrap().push((key, d.clone()));
    d
}

fn setup(scene: &str, set: &[&str]) -> Setup {
    let text = ldpm::scene::builtin::get(scene).unwrap();
    let source = format!("builtin:{scene}");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Setup::new(Scene::parse_with(text, &source, &set).unwrap(), &source).unwrap()
}

/// Asks the run to stop once it has reported `after` increments (explicit: output rows).
struct StopAfter {
    after: usize,
    seen: usize,
}

impl Hooks for StopAfter {
    fn increment(&mut self, _k: usize, _lambda: f64, _control: f64, _load: f64) {
        self.seen += 1;
    }
    fn stop_requested(&self) -> bool {
        self.seen >= self.after
    }
}

/// Interrupts a library run after `after` increments, resumes it from its checkpoint, and
/// compares with an uninterrupted library run of the same setup.
fn interrupt_and_resume(scene: &str, set: &[&str], after: usize, tag: &str) {
    let s = setup(scene, set);
    let full = tmp(&format!("{tag}-full"));
    let done = ldpm::run::run(&s, &full, &mut Quiet).unwrap();
    assert_eq!(done.status, Status::Completed, "{:?}", done.reason);
    assert!(
        done.increments > after + 2,
        "{scene}: {} increments, too few to interrupt after {after}",
        done.increments
    );

    let dir = tmp(&format!("{tag}-cut"));
    let cut = ldpm::run::run(&s, &dir, &mut StopAfter { after, seen: 0 }).unwrap();
    assert_eq!(cut.status, Status::Interrupted, "{:?}", cut.reason);
    assert_eq!(cut.increments, after);
    let (_, rows) = read_response(&dir.join("response.csv")).unwrap();
    assert_eq!(rows.len(), after);
    assert_eq!(summary(&dir)["status"], "interrupted");

    let ckpt = Checkpoint::read(&dir).unwrap();
    let resumed = ldpm::run::resume(&s, &dir, &ckpt, &mut Quiet).unwrap();
    assert_eq!(resumed.status, Status::Completed, "{:?}", resumed.reason);
    assert_eq!(resumed.resumed_from, Some(after));
    assert_eq!(resumed.increments, done.increments);
    assert_eq!(resumed.iterations, done.iterations);
    assert_eq!(resumed.cutbacks, done.cutbacks);
    assert_eq!(resumed.steps, done.steps);
    assert_eq!(
        read(&dir.join("response.csv")),
        read(&full.join("response.csv")),
        "{scene}: resumed response differs from the uninterrupted one"
    );
    // The series continues: it ends with the same last step as the uninterrupted run's.
    let last_piece = |d: &Path| {
        let pvd = String::from_utf8(read(&d.join("facets.pvd"))).unwrap();
        let file = pvd
            .rsplit("file=\"")
            .next()
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        read(&d.join(file))
    };
    assert_eq!(
        last_piece(&dir),
        last_piece(&full),
        "{scene}: last VTU piece"
    );
    for d in [full, dir] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_static_run_interrupted_and_resumed_equals_the_uninterrupted_one() {
    // Checkpoints every 3 increments besides the one written at the interruption.
    interrupt_and_resume(STATIC, &["output.checkpoint_every=3"], 7, "static");
}

#[test]
fn an_explicit_run_interrupted_and_resumed_equals_the_uninterrupted_one() {
    // Half the quick scene's target keeps the test short; the interruption falls before the peak.
    interrupt_and_resume(
        EXPLICIT,
        &["experiment.target=0.01", "output.checkpoint_every=25"],
        90,
        "explicit",
    );
}

#[test]
fn an_implicit_run_interrupted_and_resumed_equals_the_uninterrupted_one() {
    // The quick cube past the static stop (0.01 mm): the interruption falls among the cut-backs
    // and small steps there, so the velocity, the acceleration and the step size must all come
    // back exactly.
    interrupt_and_resume(
        "unconfined_compression_implicit_quick",
        &["experiment.target=0.0105", "output.checkpoint_every=4"],
        9,
        "implicit",
    );
}

/// Waits until `dir/response.csv` holds at least `rows` rows or the child ends.
fn wait_rows(child: &mut Child, dir: &Path, rows: usize) {
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            return;
        }
        if let Ok((_, r)) = read_response(&dir.join("response.csv"))
            && r.len() >= rows
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no {rows} rows in {} after 120 s", dir.display());
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig}");
}

#[test]
fn sigterm_ends_a_run_interrupted_and_resume_completes_it_identically() {
    signal_ends_a_run_interrupted_and_resume_completes_it_identically("-TERM", 143);
}

/// Ctrl-C at a terminal: the same handling as SIGTERM, exit 128 + 2.
#[test]
fn sigint_ends_a_run_interrupted_and_resume_completes_it_identically() {
    signal_ends_a_run_interrupted_and_resume_completes_it_identically("-INT", 130);
}

fn signal_ends_a_run_interrupted_and_resume_completes_it_identically(sig: &str, exit: i32) {
    let dir = tmp(&format!("signal{sig}"));
    let d = dir.to_str().unwrap();
    // No periodic checkpoint: the resume starts from the one the interruption writes.
    let mut child = command(
        &[
            "run",
            STATIC,
            "--out",
            d,
            "--quiet",
            "--set",
            "output.checkpoint_every=0",
        ],
        1,
    )
    .spawn()
    .unwrap();
    wait_rows(&mut child, &dir, 3);
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(exit), "{sig}: {err}");
    let s = summary(&dir);
    assert_eq!(s["status"], "interrupted", "{s}");
    let k = s["increments"].as_u64().unwrap() as usize;
    assert!(k >= 3, "{k} increments");
    let (_, rows) = read_response(&dir.join("response.csv")).unwrap();
    assert_eq!(
        rows.len(),
        k,
        "every converged increment is in response.csv"
    );
    assert_eq!(Checkpoint::read(&dir).unwrap().rows().unwrap(), k);

    let (code, err) = run_bin(&["run", "--resume", d, "--quiet"], 1);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary(&dir)["status"], "completed");
    assert_eq!(summary(&dir)["resumed_from"], k);
    let r = reference(STATIC, 1);
    assert_eq!(
        read(&dir.join("response.csv")),
        read(&r.join("response.csv"))
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The complete lines of a response file.
fn complete_lines(bytes: &[u8]) -> Vec<&[u8]> {
    let mut v: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
    if v.last().is_some_and(|l| !l.ends_with(b"\n")) {
        v.pop();
    }
    v
}

/// What a killed run must leave: a response that is a prefix of the uninterrupted one (a torn
/// last line at most), a summary, checkpoint and `.pvd` files that read whole.
fn check_left_files(dir: &Path, reference: &[u8], kill: usize) {
    let Ok(bytes) = std::fs::read(dir.join("response.csv")) else {
        return; // killed before the file was created
    };
    let lines = complete_lines(&bytes);
    let want = complete_lines(reference);
    assert!(lines.len() <= want.len(), "kill {kill}: too many rows");
    assert_eq!(lines, want[..lines.len()], "kill {kill}: rows differ");
    if let Ok(s) = std::fs::read(dir.join("summary.json")) {
        serde_json::from_slice::<serde_json::Value>(&s)
            .unwrap_or_else(|e| panic!("kill {kill}: summary.json: {e}"));
    }
    if dir.join("checkpoint.bin").exists() {
        let c = Checkpoint::read(dir).unwrap_or_else(|e| panic!("kill {kill}: {e}"));
        let rows = c.rows().unwrap();
        assert!(
            rows < lines.len().max(1),
            "kill {kill}: checkpoint of {rows} rows, file {}",
            lines.len() - 1
        );
    }
    if dir.join("facets.pvd").exists() {
        ldpm::io::series::VtuSeries::resume(dir, ldpm::io::vtu::Encoding::Base64)
            .unwrap_or_else(|e| panic!("kill {kill}: VTU series: {e}"));
    }
}

#[test]
fn sigkill_at_random_moments_leaves_files_that_resume_continues_exactly() {
    let reference = read(&reference(STATIC, 1).join("response.csv"));
    let dir = tmp("sigkill");
    let d = dir.to_str().unwrap();
    let fresh = [
        "run",
        STATIC,
        "--out",
        d,
        "--quiet",
        "--set",
        "output.checkpoint_every=2",
    ];
    let resume = ["run", "--resume", d, "--quiet"];
    // Seeded: the same delays on every run of the test.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20_261_215);
    let (mut kills, mut resumes, mut finished) = (0, 0, 0);
    while kills < 10 {
        // A run killed before it wrote its first checkpoint is started again.
        let args: &[&str] = if dir.join("checkpoint.bin").exists() {
            resumes += 1;
            &resume
        } else {
            &fresh
        };
        let mut child = command(args, 1).spawn().unwrap();
        let delay = Duration::from_millis(rng.random_range(20..900));
        let t = Instant::now();
        while t.elapsed() < delay && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_millis(2));
        }
        if child.try_wait().unwrap().is_some() {
            // Finished first: start the chain again from nothing.
            finished += 1;
            let _ = std::fs::remove_dir_all(&dir);
            continue;
        }
        signal(&child, "-KILL");
        child.wait().unwrap();
        kills += 1;
        check_left_files(&dir, &reference, kills);
    }
    let args: &[&str] = if dir.join("checkpoint.bin").exists() {
        &resume
    } else {
        &fresh
    };
    let (code, err) = run_bin(args, 1);
    assert_eq!(code, 0, "{err}");
    assert_eq!(read(&dir.join("response.csv")), reference);
    assert!(resumes > 0, "no kill left a checkpoint to resume from");
    eprintln!("10 kills, {resumes} resumes, {finished} runs finished before their kill");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn resuming_with_a_changed_scene_is_refused() {
    let dir = tmp("changed");
    let d = dir.to_str().unwrap();
    let s = setup(STATIC, &[]);
    ldpm::run::run(&s, &dir, &mut StopAfter { after: 2, seen: 0 }).unwrap();
    let before = read(&dir.join("response.csv"));
    for (scene, set) in [
        (STATIC, "solver.tolerance=1e-7"),
        ("tensile_splitting_quick", "output.plot=true"),
    ] {
        let (code, err) = run_bin(&["run", scene, "--resume", d, "--set", set, "--quiet"], 1);
        assert_eq!(code, 2, "{scene} {set}: {err}");
        assert!(err.contains("scene differs"), "{err}");
        assert_eq!(
            read(&dir.join("response.csv")),
            before,
            "nothing was touched"
        );
    }
    // Without a scene the stored one runs; an override of it is a change too.
    let (code, err) = run_bin(&["run", "--resume", d, "--set", "seed=8", "--quiet"], 1);
    assert_eq!(code, 2, "{err}");
    // The checkpoint cadence may change.
    let (code, err) = run_bin(
        &[
            "run",
            STATIC,
            "--resume",
            d,
            "--set",
            "output.checkpoint_every=5",
            "--quiet",
        ],
        1,
    );
    assert_eq!(code, 0, "{err}");
    // No checkpoint at all: a clear refusal too.
    let empty = tmp("no-checkpoint");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, err) = run_bin(&["run", "--resume", empty.to_str().unwrap()], 1);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("checkpoint.bin"), "{err}");
    for d in [dir, empty] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `summary.json` without what depends on the machine's load (wall times, memory).
fn summary_without_times(dir: &Path) -> serde_json::Value {
    let mut s = summary(dir);
    let o = s.as_object_mut().unwrap();
    for k in ["wall_seconds", "peak_rss_bytes", "bytes_allocated"] {
        o.remove(k);
    }
    if let Some(m) = o.get_mut("mesh").and_then(|m| m.as_object_mut()) {
        m.remove("seconds");
    }
    s
}

#[test]
fn one_and_two_threads_give_identical_outputs() {
    for scene in [STATIC, EXPLICIT] {
        let (one, two) = (reference(scene, 1), reference(scene, 2));
        assert_eq!(
            read(&one.join("response.csv")),
            read(&two.join("response.csv")),
            "{scene}: response.csv"
        );
        assert_eq!(
            summary_without_times(&one),
            summary_without_times(&two),
            "{scene}: summary.json"
        );
        // `[solver] threads = 2`: the residual / explicit facet loops and the factorization run
        // on rayon's pool, and still give the serial result bit for bit.
        let par = tmp(&format!("threads2-{scene}"));
        let (code, err) = run_bin(
            &[
                "run",
                scene,
                "--out",
                par.to_str().unwrap(),
                "--quiet",
                "--set",
                "solver.threads=2",
            ],
            2,
        );
        assert_eq!(code, 0, "{scene}: {err}");
        assert_eq!(
            read(&one.join("response.csv")),
            read(&par.join("response.csv")),
            "{scene}: response.csv with solver.threads = 2"
        );
    }
}

#[test]
fn krylov_policy_gives_identical_outputs_on_one_and_two_threads() {
    // With `threads = 2` the Krylov policy's tangent product runs by rows in parallel and the
    // lagged factors' solve on two subtrees (where the tree splits); both keep the one-thread
    // order of every sum, so the run is the same bit for bit.
    let mut csv = Vec::new();
    for threads in [1usize, 2] {
        let d = tmp(&format!("krylov-threads{threads}"));
        let t = format!("solver.threads={threads}");
        let (code, err) = run_bin(
            &[
                "run",
                STATIC,
                "--out",
                d.to_str().unwrap(),
                "--quiet",
                "--set",
                "solver.tangent=\"krylov\"",
                "--set",
                "solver.factor_precision=\"single\"",
                "--set",
                &t,
            ],
            threads,
        );
        assert_eq!(code, 0, "threads = {threads}: {err}");
        csv.push(read(&d.join("response.csv")));
    }
    assert_eq!(
        csv[0], csv[1],
        "Krylov policy: response.csv, 1 and 2 threads"
    );
}
