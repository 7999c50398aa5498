//! Whole runs from a scene: the static steppers (arc-length, displacement control) and the
//! explicit central-difference solver on the same [`Setup`], with the same outputs:
//!
//! - `response.csv`: one row per converged increment (explicit: per output step), flushed as it is
//!   written, so a run that stops keeps every row it converged;
//! - `summary.json`: scene, seed, version, status ([`Status`]: `completed`, `stopped` with the
//!   reason, `failed` with the error, `interrupted`), counts, peak load and its control displacement, wall seconds per phase, peak
//!   resident memory; written atomically (temporary file, then rename) at the end of every run;
//! - `response.png` / `response.svg`: the curve the experiment is read by;
//! - `facets.pvd` / `nodes.pvd` with `vtu/*.vtu` pieces every `[output] vtu_every` increments;
//! - `checkpoint.bin`: the state to continue from ([`checkpoint`]), every `[output]
//!   checkpoint_every` increments or `checkpoint_seconds` of wall time, replaced atomically.
//!
//! [`resume`] continues a run from its checkpoint: `response.csv` keeps the rows up to the
//! checkpoint and the run computes the rest exactly as the uninterrupted run does (the file ends
//! byte-identical to the uninterrupted run's); the VTU series continues.
//!
//! A run stops early, with every output flushed and a checkpoint written, when
//! [`Hooks::stop_requested`] says so (the CLI's SIGINT/SIGTERM handler): status `interrupted`. A
//! NaN or infinity ends it with status `failed` and the place it arose ([`guard`]); a solver that
//! cannot continue ends it with status `stopped` and the reason. [`Status`] is the one place these
//! semantics and the exit codes of `ldpm run` are defined.
//!
//! The library prints nothing: progress goes to a [`Hooks`] implementation (the CLI's progress bar).
//! Only the effects the scene names are compiled into the run: the law is dispatched once
//! ([`crate::material::LawVisitor`]) into the monomorphised law of exactly those effects.

pub mod checkpoint;
pub mod explicit;
pub mod fields;
pub mod guard;
pub mod outputs;
pub mod statics;

pub use checkpoint::{Checkpoint, CheckpointError};

use crate::error::SceneError;
use crate::material::{FacetLaw, LawVisitor};
use crate::scene::build::{MeshStats, Setup};
use crate::scene::tables::StepperName;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What a run reports while it goes.
pub trait Hooks {
    /// Before the first increment; `target` is the control target.
    fn started(&mut self, _what: &str, _target: f64) {}
    /// After each converged increment (explicit: each output row).
    fn increment(&mut self, _increment: usize, _lambda: f64, _control: f64, _load: f64) {}
    /// A line of information (cut-backs, warnings).
    fn message(&mut self, _text: &str) {}
    /// Whether the run should stop now (asked before every static increment and after every
    /// explicit step; keep it cheap). The run then ends with status `interrupted` after writing a
    /// checkpoint.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Hooks that ignore everything.
pub struct Quiet;
impl Hooks for Quiet {}

/// How a run ended: `summary.json`'s `status`, with `reason` for every status but a plain
/// `completed`, and the exit code of `ldpm run` ([`Status::exit_code`]). In every case
/// `response.csv` holds one row per converged increment (explicit: output row) up to the last one,
/// and `summary.json`, the plots, the VTU series and the checkpoint are complete files.
///
/// | status | when | exit |
/// |---|---|---|
/// | `completed` | the control reached its target, or the scene's stop criterion (`[solver] load_drop`) ended the run (`reason` says so) | 0 |
/// | `stopped` | the solver could not continue: an increment did not converge after every cut-back (iteration cap, residual grew, no real root of the arc-length constraint, jump, reversal), no equilibrium at the next prescribed load factor, no converged time step (implicit dynamics), an arc-length path that returned through the unloaded state (control across zero against the target), a singular tangent, the explicit step above the critical step of the hardened tangent, or the increment / step cap before the target; `reason` names it | 3 |
/// | `failed` | a non-finite value (the guard names facet, node, phase and increment in `non_finite`) or an internal error (solver set-up, a control that does not respond to the loading) | 1 |
/// | `interrupted` | SIGINT / SIGTERM ([`Hooks::stop_requested`]): the increment in progress is finished or abandoned, a checkpoint holds the last state (`ldpm run --resume`) | 130 / 143 (128 + the signal) |
///
/// Bad input (scene, flags, a checkpoint of another scene) never starts a run: `ldpm run` exits
/// with 2 and writes nothing.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Completed,
    /// The solver could not continue; `reason` says why.
    Stopped,
    /// A non-finite value or an internal error.
    Failed,
    /// Stopped on request ([`Hooks::stop_requested`]); a checkpoint holds the last state.
    Interrupted,
}

/// Exit code of `ldpm run` for a run that stopped ([`Status::Stopped`]).
pub const EXIT_STOPPED: u8 = 3;
/// Exit code of `ldpm run` for a run that failed ([`Status::Failed`]).
pub const EXIT_FAILED: u8 = 1;

impl Status {
    /// The name `summary.json` uses.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Stopped => "stopped",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
        }
    }

    /// The exit code of `ldpm run` (the table above); `signal` is the number of the signal that
    /// interrupted the run (SIGINT 2, SIGTERM 15; 0 when the stop was requested otherwise).
    pub fn exit_code(&self, signal: u8) -> u8 {
        match self {
            Status::Completed => 0,
            Status::Stopped => EXIT_STOPPED,
            Status::Failed => EXIT_FAILED,
            Status::Interrupted if signal > 0 => 128u8.saturating_add(signal),
            Status::Interrupted => EXIT_FAILED,
        }
    }

    /// The status of a static run ended by `e`: a non-finite value, a problem (internal) error or
    /// a bad option fails it; every other error means the solver could not continue.
    pub fn of_solve_error(e: &crate::solve::SolveError) -> Self {
        use crate::solve::SolveError as E;
        match e {
            E::NonFinite { .. } | E::Problem { .. } | E::BadOption { .. } => Status::Failed,
            E::NotConverged { .. }
            | E::NoEquilibrium { .. }
            | E::NoTimeStep { .. }
            | E::Singular { .. } => Status::Stopped,
        }
    }

    /// The status of an explicit run ended by `e`: the step above the critical step of the
    /// current tangent stops it; a non-finite state or any other error fails it.
    pub fn of_dynamics_error(e: &crate::error::DynamicsError) -> Self {
        use crate::error::DynamicsError as E;
        match e {
            E::TangentStep { .. } => Status::Stopped,
            E::NonFinite { .. } | E::Model(_) | E::BadParameter { .. } | E::SingularMass { .. } => {
                Status::Failed
            }
        }
    }
}

/// Wall seconds per phase.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Phases {
    pub mesh: f64,
    pub setup: f64,
    pub residual: f64,
    pub jacobian: f64,
    pub factorization: f64,
    pub solve: f64,
    pub commit: f64,
    /// Explicit: the stepping loop.
    pub stepping: f64,
    pub output: f64,
    pub total: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub seed: u64,
    pub version: &'static str,
    pub status: Status,
    /// Why the run stopped, failed or was interrupted, or the scene criterion that completed it
    /// (absent when it reached its target).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub stepper: &'static str,
    pub law: &'static str,
    /// The effects compiled into this run's law.
    pub effects: Vec<&'static str>,
    pub mesh: MeshStats,
    /// Checks of an imported mesh and the comparison of its facets with ours (`[mesh]` scenes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_import: Option<crate::io::workbench::ImportReport>,
    pub unknowns: usize,
    pub increments: usize,
    pub iterations: usize,
    pub cutbacks: usize,
    /// Explicit: steps and time step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    pub peak_load: f64,
    pub peak_control: f64,
    pub final_control: f64,
    pub dissipated: f64,
    pub wall_seconds: Phases,
    /// Peak resident set size of the process, bytes (Linux `VmHWM`; absent elsewhere).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_bytes: Option<u64>,
    /// Bytes allocated, where a counting allocator measured them (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bytes_allocated: Option<u64>,
    /// Outputs written.
    pub files: Vec<String>,
    /// Where a non-finite value stopped the run (status `failed`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub non_finite: Option<guard::NonFinite>,
    /// The increment (explicit: output row) of the checkpoint this run was resumed from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resumed_from: Option<usize>,
    /// Static runs: facets that soften faster than they unload ([`BrittleFacets`]); absent when
    /// there are none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brittle_facets: Option<BrittleFacets>,
    /// What the run warned about before it started (also sent to [`Hooks::message`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// The facets whose steepest softening modulus exceeds their elastic unloading modulus
/// ([`FacetLaw::softening_ratio`] above 1): elements about as long as a characteristic length of
/// the law. Each such facet snaps back locally when it cracks, where a static stepper can stop
/// (docs/hard-cases.md, "What the compression failures show").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BrittleFacets {
    /// How many facets.
    pub count: usize,
    /// Their fraction of all facets.
    pub fraction: f64,
    /// The largest softening ratio of the model.
    pub max_ratio: f64,
}

impl BrittleFacets {
    /// The brittle facets of `model`; `None` when the law reports no softening or no facet has a
    /// ratio above 1.
    pub fn of<L: FacetLaw>(model: &crate::model::Model<L>) -> Option<Self> {
        let (mut count, mut max_ratio) = (0, 0.0f64);
        for c in &model.consts {
            let r = model.law.softening_ratio(c)?;
            if r > 1.0 {
                count += 1;
            }
            max_ratio = max_ratio.max(r);
        }
        (count > 0).then(|| Self {
            count,
            fraction: count as f64 / model.consts.len().max(1) as f64,
            max_ratio,
        })
    }

    /// The warning a static run gives for them.
    pub fn warning(&self) -> String {
        format!(
            "{} facets ({:.1} %) soften faster than they unload (softening modulus up to {:.1} times \
             the elastic one: elements about as long as the law's l_t = 2EG_t/sigma_t^2 or \
             l_s = 2 alpha E G_s/sigma_s^2); a static stepper can stop at their local snap-backs \
             (docs/hard-cases.md); shorter elements (a smaller d0) reduce them, [material] \
             snap_back_chi below its default 0.99 caps every facet's softening modulus at \
             2E/(1/chi - 1) (at a strength lowered to keep G), stepper = \"explicit\" follows them",
            self.count,
            100.0 * self.fraction,
            self.max_ratio
        )
    }
}

/// Errors that end a run before or outside the solver (bad input, output I/O). Solver failures are
/// not errors: they end with status `stopped` or `failed` in the summary ([`Status`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("model: {0}")]
    Model(String),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The facet loops' parallelism for `[solver] threads`: rayon's current pool above one thread.
/// The residual and the explicit passes give the serial result bit for bit on any number of
/// threads ([`crate::model::tet`]), so `threads` changes the wall time only. The pool is the
/// caller's: the CLI sizes rayon's global pool to `threads`.
pub fn parallelism(s: &crate::scene::tables::SolverTable) -> crate::model::tet::Parallelism {
    if s.threads.unwrap_or(1) > 1 {
        crate::model::tet::Parallelism::Rayon
    } else {
        crate::model::tet::Parallelism::Serial
    }
}

/// Peak resident set size (Linux), bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Runs a setup into `out` (created if missing, once the run's own input checks have passed:
/// a run refused by them, e.g. an explicit run above `[limits] max_explicit_steps`, creates
/// nothing).
pub fn run(setup: &Setup, out: &Path, hooks: &mut dyn Hooks) -> Result<Summary, RunError> {
    setup
        .law
        .visit(WithLaw {
            setup,
            out,
            hooks,
            resume: None,
        })
        .map_err(|e| RunError::Model(e.to_string()))?
}

/// Continues the run in `dir` from its checkpoint `ckpt` (read by [`Checkpoint::read`]), which
/// must belong to `setup`'s scene ([`Checkpoint::check_scene`] is checked here too). A checkpoint
/// of increment 0 (written before the first increment) starts the run again.
pub fn resume(
    setup: &Setup,
    dir: &Path,
    ckpt: &Checkpoint,
    hooks: &mut dyn Hooks,
) -> Result<Summary, RunError> {
    ckpt.check_scene(&setup.scene)?;
    let kind = ckpt.text("kind")?;
    let expected = checkpoint_kind(setup);
    if kind != expected {
        return Err(CheckpointError::Kind {
            path: ckpt.path().to_path_buf(),
            found: kind.into(),
            expected: expected.into(),
        }
        .into());
    }
    if ckpt.rows()? == 0 {
        return run(setup, dir, hooks);
    }
    setup
        .law
        .visit(WithLaw {
            setup,
            out: dir,
            hooks,
            resume: Some(ckpt),
        })
        .map_err(|e| RunError::Model(e.to_string()))?
}

/// `static` or `explicit`: the kind of checkpoint a setup's run writes.
pub(crate) fn checkpoint_kind(setup: &Setup) -> &'static str {
    match setup.scene.solver.stepper {
        StepperName::Explicit => "explicit",
        _ => "static",
    }
}

struct WithLaw<'a> {
    setup: &'a Setup,
    out: &'a Path,
    hooks: &'a mut dyn Hooks,
    resume: Option<&'a Checkpoint>,
}

impl LawVisitor for WithLaw<'_> {
    type Output = Result<Summary, RunError>;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> Self::Output {
        match self.setup.scene.solver.stepper {
            StepperName::Explicit => {
                explicit::run_from(self.setup, law, self.out, self.hooks, self.resume)
            }
            _ => statics::run_from(self.setup, law, self.out, self.hooks, self.resume),
        }
    }
}

/// What every run starts with: the summary and the outputs with the measure columns followed by
/// the stepper's own `columns`.
pub(crate) struct Begun {
    pub summary: Summary,
    pub outputs: outputs::Outputs,
}

/// The model of the scene's law.
pub(crate) fn new_model<L: FacetLaw>(
    setup: &Setup,
    law: L,
) -> Result<crate::model::Model<L>, RunError> {
    crate::model::Model::new(setup.tess.clone(), law).map_err(|e| RunError::Model(e.to_string()))
}

/// Creates `out` and the outputs of a run of the law `law_name`. With `resume`, the outputs are
/// reopened keeping the rows of the checkpoint and the summary notes the checkpoint; otherwise
/// they are created and a checkpoint of increment 0 is written.
pub(crate) fn begin(
    setup: &Setup,
    law_name: &'static str,
    out: &Path,
    columns: &[&str],
    resume: Option<&Checkpoint>,
) -> Result<Begun, RunError> {
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let mut summary = base_summary(setup, law_name);
    let mut all = outputs::measure_columns(setup);
    all.extend(columns.iter().map(|c| c.to_string()));
    let outputs = match resume {
        Some(c) => {
            let rows = c.rows()?;
            summary.resumed_from = Some(rows);
            outputs::Outputs::reopen(out, all, setup, rows)?
        }
        None => {
            let o = outputs::Outputs::create(out, all, setup)?;
            let mut c = checkpoint::header(setup, checkpoint_kind(setup));
            c.put_words("counters", vec![0.0]);
            c.write(out)?;
            o
        }
    };
    Ok(Begun { summary, outputs })
}

/// Ends a run that could not start its stepper: status `failed` with `reason`, outputs closed.
pub(crate) fn fail_early(
    setup: &Setup,
    summary: &mut Summary,
    outputs: &mut outputs::Outputs,
    start: std::time::Instant,
    reason: String,
) -> Result<(), RunError> {
    summary.status = Status::Failed;
    summary.reason = Some(reason);
    summary.wall_seconds.total = start.elapsed().as_secs_f64();
    outputs.finish(setup, summary)
}

/// The summary fields every run fills the same way.
pub(crate) fn base_summary(setup: &Setup, law_name: &'static str) -> Summary {
    let effects = setup.law.effects();
    Summary {
        scene: setup.source.clone(),
        seed: setup.scene.seed,
        version: env!("CARGO_PKG_VERSION"),
        status: Status::Completed,
        reason: None,
        stepper: setup.scene.solver.stepper.name(),
        law: law_name,
        effects: effects.names(),
        mesh: setup.mesh.clone(),
        mesh_import: setup.mesh_import.clone(),
        unknowns: setup.dofs.n_reduced(),
        increments: 0,
        iterations: 0,
        cutbacks: 0,
        steps: None,
        dt: None,
        peak_load: 0.0,
        peak_control: 0.0,
        final_control: 0.0,
        dissipated: 0.0,
        wall_seconds: Phases {
            mesh: setup.mesh.seconds,
            setup: setup.seconds,
            ..Default::default()
        },
        peak_rss_bytes: None,
        bytes_allocated: None,
        files: Vec::new(),
        non_finite: None,
        resumed_from: None,
        brittle_facets: None,
        warnings: Vec::new(),
    }
}
