//! What every part of `paper` shares: the output folders, running a built-in scene with
//! overrides through the composition root, reading its response, and writing tables.

use std::path::{Path, PathBuf};

use anyhow::Context;
use ldpm::run::{Hooks, Summary};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;

/// Where a part writes and how large it runs.
pub struct Ctx {
    /// `--quick`: every part at a size that runs in a few minutes.
    pub quick: bool,
    /// `--smoke` (implies `--quick`): the quick scenes cut to a short pre-peak target and the
    /// fewest rows' increments, for the test of the harness (`tests/paper_quick.rs`); the
    /// numbers mean little.
    pub smoke: bool,
    /// Results root: `paper/results` (full) or `paper/results/quick` (quick), unless `--out`.
    pub results: PathBuf,
    /// Scratch for run directories: `target/paper[/quick]`.
    pub work: PathBuf,
    /// Extra arguments after the part's name (child processes read theirs here).
    pub args: Vec<String>,
    /// `--jobs N`: how many runs of the accuracy or validation part go at once, one thread each
    /// (default 1).
    /// Its cost measure is the CPU time of each run's own thread, so concurrent runs do not add to
    /// each other's cost, apart from sharing the caches and the memory bus.
    pub jobs: usize,
    /// `--resume`: the accuracy and validation parts keep the runs of an earlier, cut-off study
    /// whose record (`RECORD` in the run's work folder, or its copy under the part's results,
    /// [`Ctx::archive_dir`]) was made with the same scene and overrides, and make only the others.
    /// Each kept run's times are those it was measured with.
    pub resume: bool,
}

impl Ctx {
    pub fn new(quick: bool, out: Option<PathBuf>, args: Vec<String>) -> anyhow::Result<Self> {
        Self::with_smoke(quick, false, out, args)
    }

    /// [`Ctx::new`] with the `--smoke` size (which implies `--quick`).
    pub fn with_smoke(
        quick: bool,
        smoke: bool,
        out: Option<PathBuf>,
        args: Vec<String>,
    ) -> anyhow::Result<Self> {
        let quick = quick || smoke;
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let sub = if smoke {
            "smoke"
        } else if quick {
            "quick"
        } else {
            ""
        };
        let results = out.unwrap_or_else(|| root.join("paper/results").join(sub));
        let work = root.join("target/paper").join(sub);
        Ok(Ctx {
            quick,
            smoke,
            results,
            work,
            args,
            jobs: 1,
            resume: false,
        })
    }

    /// The folder of one part's results (created).
    pub fn part_dir(&self, part: &str) -> anyhow::Result<PathBuf> {
        let d = self.results.join(part);
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        Ok(d)
    }

    /// Where the record of run `name` of `part` is kept with the part's results
    /// (`<results>/<part>/runs/<name>/`, committed with them): the work folder under `target/` is
    /// scratch that a new machine or a clean clone does not have, so a study made in pieces over
    /// several sittings goes on from these copies ([`archive`], [`restore`]). They are also the
    /// raw figures behind each row of the part's tables.
    pub fn archive_dir(&self, part: &str, name: &str) -> PathBuf {
        self.results.join(part).join("runs").join(name)
    }
}

/// Copies those of `files` that exist in `from` into `to` (created).
fn copy_files(from: &Path, to: &Path, files: &[&str]) -> anyhow::Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for f in files {
        let (a, b) = (from.join(f), to.join(f));
        if a.is_file() {
            std::fs::copy(&a, &b)
                .with_context(|| format!("copying {} to {}", a.display(), b.display()))?;
        }
    }
    Ok(())
}

/// Copies `files` of a finished run from its work folder `work` to its archive folder (created);
/// a file the run did not write is skipped.
pub fn archive(work: &Path, archive: &Path, files: &[&str]) -> anyhow::Result<()> {
    copy_files(work, archive, files)
}

/// Before a run is looked up under `--resume`: when its work folder `work` holds no record and
/// its archive does, copies the archived `files` into `work` (created), so that the run is read
/// back as if it had been made on this machine. A work folder with a record of its own is left
/// as it is (its record is the newer, or the same).
pub fn restore(archive: &Path, work: &Path, files: &[&str]) -> anyhow::Result<()> {
    if work.join(RECORD).is_file() || !archive.join(RECORD).is_file() {
        return Ok(());
    }
    copy_files(archive, work, files)
}

/// A finished run: its summary and its `response.csv`.
pub struct Outcome {
    pub summary: Summary,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub dir: PathBuf,
}

impl Outcome {
    /// One column of the response by name.
    pub fn column(&self, name: &str) -> anyhow::Result<Vec<f64>> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .with_context(|| format!("{}: no column '{name}'", self.dir.display()))?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// One run of a part: its folder name under the work directory, built-in scene and overrides.
pub struct Job {
    pub name: String,
    pub scene: &'static str,
    pub set: Vec<String>,
    /// How soon it starts under `--jobs`: higher first (ties in the order of the list). A part
    /// gives its slowest runs the highest values, slowest highest, so that the longest run is
    /// not left to start last and the rest fill the other threads around it (longest first).
    pub priority: u32,
}

/// Runs `run` on every job, `at_once` of them at a time, each on a worker thread of its own (the
/// main thread's 8 MB stack), in the order of their `priority`; returns the results in the
/// order of `jobs`. A run whose cost is the CPU time of its thread (`thread_cpu`) is
/// measured on the thread that runs it, so concurrent runs do not add to each other's cost (apart
/// from sharing caches and the memory bus).
pub fn run_parallel<R: Send>(
    jobs: &[Job],
    at_once: usize,
    run: impl Fn(&Job) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    // Stable: equal priorities keep the order of the list.
    order.sort_by_key(|&j| std::cmp::Reverse(jobs[j].priority));
    let next = AtomicUsize::new(0);
    let done: Vec<Mutex<Option<anyhow::Result<R>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| -> anyhow::Result<()> {
        for w in 0..at_once.clamp(1, jobs.len().max(1)) {
            std::thread::Builder::new()
                .name(format!("paper-{w}"))
                .stack_size(8 << 20)
                .spawn_scoped(s, || {
                    loop {
                        let k = next.fetch_add(1, Ordering::SeqCst);
                        let Some(&j) = order.get(k) else { break };
                        let r = run(&jobs[j]);
                        *done[j].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    }
                })
                .context("starting a worker thread")?;
        }
        Ok(())
    })?;
    done.into_iter()
        .enumerate()
        .map(|(j, m)| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .with_context(|| format!("job {j} did not report"))?
        })
        .collect()
}

/// The record of a finished run of the accuracy or validation part: `measured.tsv` in the run's
/// work folder, one `key<TAB>value` line per field after the scene, the overrides and the machine
/// it was made with. Written as soon as the run ends, so that a study cut off later keeps it;
/// `--resume` reads it back instead of making the run again.
pub const RECORD: &str = "measured.tsv";

/// A record's value on one line: tabs and line breaks become spaces.
fn one_line(v: &str) -> String {
    v.replace(['\t', '\n', '\r'], " ")
}

/// Writes the record of a run made with `scene` and `set` into `dir`.
pub fn write_record(
    dir: &Path,
    scene: &str,
    set: &[String],
    fields: &[(&str, String)],
) -> anyhow::Result<()> {
    let mut s = format!(
        "scene\t{scene}\nset\t{}\nmachine\t{}\nlibrary\t{}\n",
        one_line(&set.join(" ")),
        one_line(&machine()),
        one_line(&library_commit())
    );
    for (k, v) in fields {
        s.push_str(&format!("{k}\t{}\n", one_line(v)));
    }
    let path = dir.join(RECORD);
    std::fs::write(&path, s).with_context(|| format!("writing {}", path.display()))
}

/// The fields of the record in `dir` if it exists and was made with this scene and these
/// overrides (else `None`: the run is made again). A record from another machine is used and
/// said so, since its times were measured there.
pub fn read_record(
    dir: &Path,
    scene: &str,
    set: &[String],
) -> Option<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(dir.join(RECORD)).ok()?;
    let map: std::collections::HashMap<String, String> = text
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let same = map.get("scene").map(String::as_str) == Some(scene)
        && map.get("set") == Some(&one_line(&set.join(" ")));
    if !same {
        return None;
    }
    if map.get("machine") != Some(&machine()) {
        println!(
            "  note: {} was measured on {}",
            dir.display(),
            map.get("machine")
                .map_or("an unrecorded machine", String::as_str)
        );
    }
    let library = library_commit();
    if map.get("library") != Some(&library) {
        println!(
            "  note: {} was made by the library at {} (this build: {library})",
            dir.display(),
            map.get("library")
                .map_or("an unrecorded commit", String::as_str),
        );
    }
    Some(map)
}

/// The last commit that changed the library (`src/`, `Cargo.toml`, `Cargo.lock`), with `+dirty`
/// when those files differ from it, or `unknown` without git: recorded with each run, so that a
/// record kept by `--resume` across a change of the solver is said so. (The `paper` harness's own
/// files are left out: they do not change what a run computes.) Read once, when the program
/// starts (`main` asks first): the tree it was built from, not one edited while a long study runs.
pub fn library_commit() -> String {
    static AT_START: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    AT_START.get_or_init(library_commit_now).clone()
}

fn library_commit_now() -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let git = |args: &[&str]| -> Option<String> {
        let o = std::process::Command::new("git")
            .arg("-C")
            .arg(root)
            .args(args)
            .output()
            .ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let paths = ["src", "Cargo.toml", "Cargo.lock"];
    let Some(commit) = git(&[&["log", "-1", "--format=%h", "--"][..], &paths[..]].concat())
        .filter(|c| !c.is_empty())
    else {
        return "unknown".into();
    };
    let dirty = git(&[&["status", "--porcelain", "--"][..], &paths[..]].concat())
        .is_some_and(|s| !s.is_empty());
    if dirty {
        format!("{commit}+dirty")
    } else {
        commit
    }
}

/// A record's field `key` parsed as `T` (`None` when absent or malformed).
pub fn field<T: std::str::FromStr>(
    map: &std::collections::HashMap<String, String>,
    key: &str,
) -> Option<T> {
    map.get(key)?.parse().ok()
}

/// CPU time of the calling thread, s (Linux; `None` elsewhere).
pub fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The cost of a measured run so far, one line per converged increment (explicit: output row):
/// `increment<TAB>cpu_s<TAB>wall_s`, appended as the run goes, in the run's folder. With the
/// run's checkpoint it lets `--resume` continue a run that was cut off in the middle: the run
/// goes on from its checkpoint (which computes exactly what the uninterrupted run computes,
/// `ldpm::run::checkpoint`), and its cost is the cost up to the checkpoint's increment, read
/// here, plus that of the rest. The work done after the checkpoint and lost with the cut is
/// counted once, in the part that redoes it.
pub const PROGRESS: &str = "progress.tsv";

/// A measured run: its outcome, its cost (this thread's CPU seconds and wall seconds, from the
/// scene's parsing to the run's end, summed over the pieces of a resumed run) and, for a resumed run,
/// the increment it went on from.
pub struct Timed {
    pub out: Outcome,
    pub cpu: f64,
    pub wall: f64,
    pub resumed_from: Option<usize>,
}

/// Hooks that append the run's cost to its progress file after every converged increment.
struct Progress {
    file: std::fs::File,
    cpu0: f64,
    t0: std::time::Instant,
    /// Cost of the pieces before this one (CPU, wall).
    before: (f64, f64),
}

impl Progress {
    fn now(&self) -> (f64, f64) {
        (
            self.before.0 + thread_cpu().unwrap_or(f64::NAN) - self.cpu0,
            self.before.1 + self.t0.elapsed().as_secs_f64(),
        )
    }
}

impl Hooks for Progress {
    fn increment(&mut self, increment: usize, _lambda: f64, _control: f64, _load: f64) {
        use std::io::Write as _;
        let (cpu, wall) = self.now();
        // A progress line that cannot be written only loses the option to resume from here.
        let _ = writeln!(self.file, "{increment}\t{cpu:e}\t{wall:e}");
    }
}

/// Where a cut-off run in `dir` can go on from: its checkpoint (of this setup's scene, past
/// increment 0), the cost up to the checkpoint's increment, and the progress lines up to it.
fn resume_point(
    setup: &Setup,
    dir: &Path,
) -> Option<(ldpm::run::Checkpoint, usize, (f64, f64), String)> {
    let ckpt = ldpm::run::Checkpoint::read(dir).ok()?;
    ckpt.check_scene(&setup.scene).ok()?;
    let k = ckpt.rows().ok()?;
    if k == 0 {
        return None;
    }
    let text = std::fs::read_to_string(dir.join(PROGRESS)).ok()?;
    let (mut kept, mut at) = (String::new(), None);
    for line in text.lines() {
        let mut f = line.split('\t');
        let (Some(i), Some(c), Some(w)) = (f.next(), f.next(), f.next()) else {
            continue;
        };
        let (Ok(i), Ok(c), Ok(w)) = (i.parse::<usize>(), c.parse::<f64>(), w.parse::<f64>()) else {
            continue;
        };
        if i <= k {
            kept.push_str(line);
            kept.push('\n');
        }
        if i == k {
            at = Some((c, w));
        }
    }
    Some((ckpt, k, at?, kept))
}

/// Runs built-in scene `name` with overrides into `dir`, measuring its cost ([`Timed`]) and
/// writing its [`PROGRESS`]. With `resume`, a run cut off in `dir` with a checkpoint of the same
/// scene and its progress up to that checkpoint goes on from there; otherwise `dir` is replaced.
pub fn run_scene_timed(
    name: &str,
    set: &[String],
    dir: &Path,
    resume: bool,
) -> anyhow::Result<Timed> {
    let (cpu0, t0) = (thread_cpu().unwrap_or(f64::NAN), std::time::Instant::now());
    let text =
        ldpm::scene::builtin::get(name).with_context(|| format!("no built-in scene '{name}'"))?;
    let scene = Scene::parse_with(text, name, set)?;
    let setup = Setup::new(scene, name)?;
    let progress = dir.join(PROGRESS);
    let from = if resume {
        resume_point(&setup, dir)
    } else {
        None
    };
    let (summary, (cpu, wall), resumed_from) = match from {
        Some((ckpt, k, before, kept)) => {
            // The setup above is the same as the first piece's, whose cost is in `before`.
            std::fs::write(&progress, kept)
                .with_context(|| format!("writing {}", progress.display()))?;
            let file = std::fs::OpenOptions::new()
                .append(true)
                .open(&progress)
                .with_context(|| format!("opening {}", progress.display()))?;
            let mut hooks = Progress {
                file,
                cpu0: thread_cpu().unwrap_or(f64::NAN),
                t0: std::time::Instant::now(),
                before,
            };
            let s = ldpm::run::resume(&setup, dir, &ckpt, &mut hooks)?;
            (s, hooks.now(), Some(k))
        }
        None => {
            if dir.exists() {
                std::fs::remove_dir_all(dir)
                    .with_context(|| format!("clearing {}", dir.display()))?;
            }
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let file = std::fs::File::create(&progress)
                .with_context(|| format!("creating {}", progress.display()))?;
            let mut hooks = Progress {
                file,
                cpu0,
                t0,
                before: (0.0, 0.0),
            };
            let s = ldpm::run::run(&setup, dir, &mut hooks)?;
            (s, hooks.now(), None)
        }
    };
    let (columns, rows) = ldpm::io::response::read_response(&dir.join("response.csv"))?;
    Ok(Timed {
        out: Outcome {
            summary,
            columns,
            rows,
            dir: dir.to_path_buf(),
        },
        cpu,
        wall,
        resumed_from,
    })
}

/// The machine a table was measured on: CPU model, core count, OS (for the README).
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores, {}", std::env::consts::OS)
}

/// Writes a table as CSV (cells quoted where they need it) and as a Markdown table (same rows;
/// cells as given).
pub fn write_table(
    csv: &Path,
    md: &Path,
    header: &[&str],
    rows: &[Vec<String>],
) -> anyhow::Result<()> {
    // RFC 4180: a cell with a comma, quote or line break is quoted, quotes doubled.
    let field = |x: &str| {
        if x.contains([',', '"', '\n']) {
            format!("\"{}\"", x.replace('"', "\"\""))
        } else {
            x.to_string()
        }
    };
    let line = |cells: &[&str]| cells.iter().map(|x| field(x)).collect::<Vec<_>>().join(",");
    let mut c = line(header);
    c.push('\n');
    let mut m = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        c.push_str(&line(&r.iter().map(String::as_str).collect::<Vec<_>>()));
        c.push('\n');
        m.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    std::fs::write(csv, c).with_context(|| format!("writing {}", csv.display()))?;
    std::fs::write(md, m).with_context(|| format!("writing {}", md.display()))?;
    Ok(())
}

/// Whether `part` names a child-process entry point (one measured row in a fresh process, so that
/// peak RSS and bytes allocated belong to that row alone).
pub fn is_child(part: &str) -> bool {
    part.starts_with("row-")
}

/// Runs a child-process entry point: `row-ablation <row>` or `row-explicit <setting>`.
pub fn child(ctx: &Ctx, part: &str) -> anyhow::Result<()> {
    match part {
        "row-ablation" => crate::ablation::child(ctx),
        "row-explicit" => crate::explicit::child(ctx),
        _ => anyhow::bail!("child entry point '{part}' does not exist"),
    }
}

// ---------------------------------------------------------------------------------------------
// Measured rows in child processes.

/// Counts the bytes every allocation of this process requests (the `paper` binary's global
/// allocator): `bytes_allocated` of a row is the difference across its run.
pub struct Counting;

static ALLOCATED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
static ALLOCATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

// SAFETY: forwards every call to the system allocator unchanged; the counters are atomics.
#[allow(unsafe_code)]
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        use std::sync::atomic::Ordering::Relaxed;
        ALLOCATED.fetch_add(layout.size() as u64, Relaxed);
        ALLOCATIONS.fetch_add(1, Relaxed);
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new: usize) -> *mut u8 {
        use std::sync::atomic::Ordering::Relaxed;
        ALLOCATED.fetch_add(new as u64, Relaxed);
        ALLOCATIONS.fetch_add(1, Relaxed);
        unsafe { std::alloc::System.realloc(ptr, layout, new) }
    }
}

/// (bytes, allocations) requested so far by this process.
pub fn allocated() -> (u64, u64) {
    use std::sync::atomic::Ordering::Relaxed;
    (ALLOCATED.load(Relaxed), ALLOCATIONS.load(Relaxed))
}

/// What a child process measured for one run (one JSON line on its stdout).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    /// Run status (`completed`, `stopped`, `failed`).
    pub status: String,
    /// Why it stopped (empty when completed).
    pub reason: String,
    /// Wall seconds of the whole run (mesh, setup, solver, outputs).
    pub wall: f64,
    /// Wall seconds of mesh + setup (not scaled when a row is extrapolated).
    pub setup: f64,
    /// Wall seconds in Jacobian evaluations, and their number.
    pub jacobian_seconds: f64,
    pub jacobians: usize,
    pub factorization_seconds: f64,
    /// Bytes and allocations requested during the run (counting allocator): everything, and the
    /// part requested while building the setup (mesh, tessellation, constraints).
    pub bytes_allocated: u64,
    #[serde(default)]
    pub setup_bytes: u64,
    pub allocations: u64,
    /// Peak resident set size of the child process, bytes.
    pub peak_rss: u64,
    pub unknowns: usize,
    pub increments: usize,
    pub iterations: usize,
    /// Explicit: steps and time step.
    pub steps: usize,
    pub dt: f64,
    pub peak_load: f64,
    pub peak_control: f64,
    pub final_control: f64,
    /// The response: (control, load) per row of `response.csv`.
    pub control: Vec<f64>,
    pub load: Vec<f64>,
}

/// Runs built-in scene `name` with overrides `set` into `dir` in this process and measures it.
pub fn measure_scene(name: &str, set: &[String], dir: &Path) -> anyhow::Result<Measured> {
    let text =
        ldpm::scene::builtin::get(name).with_context(|| format!("no built-in scene '{name}'"))?;
    measure_text(text, name, set, dir)
}

/// [`measure_scene`] for a scene given as text.
pub fn measure_text(
    text: &str,
    name: &str,
    set: &[String],
    dir: &Path,
) -> anyhow::Result<Measured> {
    let (b0, a0) = allocated();
    let scene = Scene::parse_with(text, name, set)?;
    let setup = Setup::new(scene, name)?;
    let (bs, _) = allocated();
    if dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("clearing {}", dir.display()))?;
    }
    let summary = ldpm::run::run(&setup, dir, &mut ldpm::run::Quiet)?;
    let (b1, a1) = allocated();
    let (columns, rows) = ldpm::io::response::read_response(&dir.join("response.csv"))?;
    let o = Outcome {
        summary,
        columns,
        rows,
        dir: dir.to_path_buf(),
    };
    let s = &o.summary;
    let col = |n: &str| o.column(n).unwrap_or_default();
    let jacobians = col("jacobians").iter().sum::<f64>() as usize;
    Ok(Measured {
        status: s.status.name().into(),
        reason: s.reason.clone().unwrap_or_default(),
        wall: s.wall_seconds.total,
        setup: s.wall_seconds.mesh + s.wall_seconds.setup,
        jacobian_seconds: s.wall_seconds.jacobian,
        jacobians,
        factorization_seconds: s.wall_seconds.factorization,
        bytes_allocated: b1 - b0,
        setup_bytes: bs - b0,
        allocations: a1 - a0,
        peak_rss: ldpm::run::peak_rss_bytes().unwrap_or(0),
        unknowns: s.unknowns,
        increments: s.increments,
        iterations: s.iterations,
        steps: s.steps.unwrap_or(0),
        dt: s.dt.unwrap_or(0.0),
        peak_load: s.peak_load,
        peak_control: s.peak_control,
        final_control: s.final_control,
        control: o.column("control")?,
        load: o.column("load")?,
    })
}

/// Runs `paper <part> <args…>` in a fresh process (so that peak RSS and bytes allocated belong to
/// that run alone) and reads the [`Measured`] line it prints last.
pub fn run_child(ctx: &Ctx, part: &str, args: &[String]) -> anyhow::Result<Measured> {
    let exe = std::env::current_exe().context("locating the paper binary")?;
    let mut cmd = std::process::Command::new(exe);
    cmd.arg(part).args(args);
    if ctx.smoke {
        cmd.arg("--smoke");
    } else if ctx.quick {
        cmd.arg("--quick");
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("starting child '{part}'"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        anyhow::bail!(
            "child '{part} {}' failed ({}): {text}",
            args.join(" "),
            out.status
        );
    }
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .with_context(|| format!("child '{part}' printed no result"))?;
    serde_json::from_str(line).with_context(|| format!("child '{part}': reading its result"))
}

/// Prints a child's result as its last stdout line.
pub fn print_measured(m: &Measured) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string(m)?);
    Ok(())
}

/// Piecewise-linear interpolation of `y(x)` at `at` (`x` non-decreasing); `None` outside.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if x.is_empty() || at < x[0] || at > x[x.len() - 1] {
        return None;
    }
    let k = x.partition_point(|&v| v < at);
    if k == 0 {
        return Some(y[0]);
    }
    let (x0, x1, y0, y1) = (x[k - 1], x[k], y[k - 1], y[k]);
    if x1 == x0 {
        return Some(y1);
    }
    Some(y0 + (y1 - y0) * (at - x0) / (x1 - x0))
}

/// The curve `(x, y)` with `x` made non-decreasing: a point whose `x` falls behind the largest
/// seen so far (a snap-back of the control) is dropped, so the curve can be interpolated in `x`.
pub fn monotone(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut top = f64::NEG_INFINITY;
    for (&a, &b) in x.iter().zip(y) {
        if a >= top {
            top = a;
            xs.push(a);
            ys.push(b);
        }
    }
    (xs, ys)
}

/// Writes a horizontal bar chart as SVG: one bar per `(label, value)`, values on a log scale when
/// `log` (then every value must be > 0), with the value printed after each bar.
pub fn write_bar_svg(
    path: &Path,
    title: &str,
    axis: &str,
    bars: &[(String, f64)],
    log: bool,
) -> anyhow::Result<()> {
    let (w, left, right, row, top) = (900.0, 260.0, 120.0, 26.0, 50.0);
    let h = top + row * bars.len() as f64 + 40.0;
    let vals: Vec<f64> = bars.iter().map(|b| b.1).filter(|v| v.is_finite()).collect();
    let vmax = vals.iter().cloned().fold(f64::MIN, f64::max).max(1e-300);
    let vmin = vals.iter().cloned().fold(f64::MAX, f64::min);
    let lo = if log {
        10f64.powf((vmin.max(1e-300)).log10().floor())
    } else {
        0.0
    };
    let scale = |v: f64| -> f64 {
        let span = w - left - right;
        if log {
            span * ((v / lo).log10() / (vmax / lo).log10().max(1e-12))
        } else {
            span * v / vmax
        }
    };
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
         font-family=\"DejaVu Sans, sans-serif\" font-size=\"13\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"24\" font-size=\"16\" text-anchor=\"middle\">{}</text>\n",
        w / 2.0,
        esc(title)
    );
    for (i, (label, v)) in bars.iter().enumerate() {
        let y = top + row * i as f64;
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n",
            left - 8.0,
            y + row * 0.65,
            esc(label)
        ));
        if v.is_finite() && (!log || *v > 0.0) {
            let bw = scale(*v).max(1.0);
            s.push_str(&format!(
                "<rect x=\"{left}\" y=\"{}\" width=\"{bw:.1}\" height=\"{}\" fill=\"#4c72b0\"/>\n\
                 <text x=\"{}\" y=\"{}\">{}</text>\n",
                y + 3.0,
                row - 6.0,
                left + bw + 6.0,
                y + row * 0.65,
                sig(*v, 3)
            ));
        } else {
            s.push_str(&format!(
                "<text x=\"{}\" y=\"{}\" fill=\"#888\">not run</text>\n",
                left + 6.0,
                y + row * 0.65
            ));
        }
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n</svg>\n",
        left + (w - left - right) / 2.0,
        h - 12.0,
        esc(&format!("{axis}{}", if log { " (log scale)" } else { "" }))
    ));
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

/// `v` with `n` significant digits (plain notation for table cells).
pub fn sig(v: f64, n: usize) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let d = (n as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.d$}")
}

/// Megabytes (10^6 bytes) as a table cell.
pub fn mb(bytes: f64) -> String {
    sig(bytes / 1e6, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ldpm-paper-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A run cut off after a checkpoint goes on from it to the same curve, and its cost is the
    /// cost up to the checkpoint plus the rest.
    #[test]
    fn a_cut_off_run_goes_on_from_its_checkpoint_to_the_same_curve() {
        let dir = scratch("resume");
        let base = |every: usize| {
            vec![
                "experiment.target=0.02".to_string(),
                "output.vtu_every=0".into(),
                "output.plot=false".into(),
                format!("output.checkpoint_every={every}"),
            ]
        };
        // A cadence that leaves increments after the last checkpoint, so that the resumed piece
        // has work to do (the checkpoint is written every `every` increments, not at the end).
        let mut done = None;
        for every in [3, 4, 5, 7] {
            let t =
                run_scene_timed("three_point_bending_quick", &base(every), &dir, false).unwrap();
            let n = t.out.summary.increments;
            assert!(
                n > 3,
                "the quick beam to 0.02 mm takes more than 3 increments ({n})"
            );
            assert!(t.resumed_from.is_none() && t.cpu > 0.0 && t.wall > 0.0);
            if n % every != 0 {
                done = Some((every, n, t));
                break;
            }
        }
        let (every, n, whole) = done.expect("one of the cadences leaves a tail");
        let lines = std::fs::read_to_string(dir.join(PROGRESS)).unwrap();
        assert_eq!(
            lines.lines().count(),
            n,
            "one progress line per converged increment"
        );
        let k = n / every * every;
        let at_k: Vec<f64> = lines
            .lines()
            .nth(k - 1)
            .unwrap()
            .split('\t')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(at_k[0] as usize, k);
        // The cut: the outputs after the checkpoint are as a killed run leaves them (it left a
        // later progress line too, which the resumed run drops).
        let resumed =
            run_scene_timed("three_point_bending_quick", &base(every), &dir, true).unwrap();
        assert_eq!(resumed.resumed_from, Some(k));
        assert_eq!(resumed.out.summary.increments, n);
        assert_eq!(resumed.out.summary.status, whole.out.summary.status);
        // the checkpoint computes exactly what the uninterrupted run computes
        assert_eq!(resumed.out.rows, whole.out.rows);
        // the cost: the first piece's up to increment k, then this piece's (positive)
        assert!(resumed.cpu > at_k[1] && resumed.wall > at_k[2]);
        let again = std::fs::read_to_string(dir.join(PROGRESS)).unwrap();
        let ks: Vec<usize> = again
            .lines()
            .map(|l| l.split('\t').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(
            ks,
            (1..=n).collect::<Vec<_>>(),
            "progress: each increment once"
        );
        // Without `resume` the folder is replaced and the run made again from the start.
        let fresh =
            run_scene_timed("three_point_bending_quick", &base(every), &dir, false).unwrap();
        assert!(fresh.resumed_from.is_none());
        assert_eq!(fresh.out.rows, whole.out.rows);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_archived_record_is_restored_into_a_clean_work_folder_and_never_over_a_newer_one() {
        let root = scratch("archive");
        let (work, kept) = (root.join("work"), root.join("results/runs/r"));
        std::fs::create_dir_all(&work).unwrap();
        let set = vec!["particles.d0=6".to_string()];
        write_record(
            &work,
            "three_point_bending_quick",
            &set,
            &[("cpu", "1e0".into())],
        )
        .unwrap();
        std::fs::write(work.join("response.csv"), "control,load\n0,0\n").unwrap();
        archive(&work, &kept, &[RECORD, "response.csv", "not-written.csv"]).unwrap();
        assert!(kept.join(RECORD).is_file() && kept.join("response.csv").is_file());
        assert!(!kept.join("not-written.csv").exists());

        // a new machine: no work folder at all
        std::fs::remove_dir_all(&work).unwrap();
        restore(&kept, &work, &[RECORD, "response.csv"]).unwrap();
        let m = read_record(&work, "three_point_bending_quick", &set).expect("restored");
        assert_eq!(field::<f64>(&m, "cpu"), Some(1.0));
        assert_eq!(
            std::fs::read_to_string(work.join("response.csv")).unwrap(),
            "control,load\n0,0\n"
        );

        // a work folder with a record of its own keeps it
        write_record(
            &work,
            "three_point_bending_quick",
            &set,
            &[("cpu", "2e0".into())],
        )
        .unwrap();
        restore(&kept, &work, &[RECORD]).unwrap();
        let m = read_record(&work, "three_point_bending_quick", &set).unwrap();
        assert_eq!(field::<f64>(&m, "cpu"), Some(2.0));

        // nothing archived: nothing restored
        let empty = root.join("work2");
        restore(&root.join("results/runs/none"), &empty, &[RECORD]).unwrap();
        assert!(!empty.exists());
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_record_is_read_back_only_for_the_inputs_it_was_made_with() {
        let dir = scratch("record");
        let set = vec!["particles.d0=6".to_string(), "solver.tolerance=1e-4".into()];
        let fields = [
            ("status", "stopped".to_string()),
            (
                "reason",
                "did not converge\tat increment 3\n(residual grew)".into(),
            ),
            ("cpu", format!("{:e}", 12.345678901234567)),
        ];
        write_record(&dir, "three_point_bending_quick", &set, &fields).unwrap();
        let m = read_record(&dir, "three_point_bending_quick", &set).expect("same inputs");
        assert_eq!(m["status"], "stopped");
        // what made it: the machine, and the library's commit (`unknown` without git)
        assert_eq!(m["machine"], machine());
        assert_eq!(m["library"], library_commit());
        assert!(!m["library"].is_empty());
        // tabs and line breaks in a value become spaces: one field per line
        assert_eq!(
            m["reason"],
            "did not converge at increment 3 (residual grew)"
        );
        // `{:e}` prints the shortest representation that reads back to the same f64
        assert_eq!(field::<f64>(&m, "cpu"), Some(12.345678901234567));
        assert_eq!(field::<usize>(&m, "status"), None);
        // another scene, another override, or one override fewer: made again
        assert!(read_record(&dir, "three_point_bending_small", &set).is_none());
        let other = vec!["particles.d0=5".to_string(), "solver.tolerance=1e-4".into()];
        assert!(read_record(&dir, "three_point_bending_quick", &other).is_none());
        assert!(read_record(&dir, "three_point_bending_quick", &set[..1]).is_none());
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(read_record(&dir, "three_point_bending_quick", &set).is_none());
    }
}
