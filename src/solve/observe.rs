//! What a run reports: one [`IncrementRecord`] per converged increment, sent to [`Observer`]s as
//! the run goes (so a run that stops early has already delivered everything it converged), plus the
//! failed attempts that led to cut-backs or retries.
//!
//! Times are wall-clock seconds split by phase: residual evaluations, Jacobian assembly (including
//! the reference load $\hat q$), factorizations, triangular solves, and commits (history update with
//! the path switch).

use super::SolveError;
use super::convergence::IterationNorms;
use super::sign::SignChoice;
use super::state::SolverState;
use std::io::Write;
use std::time::Instant;

/// Wall-clock time and call counts per phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    pub residual: f64,
    pub jacobian: f64,
    pub factorization: f64,
    pub solve: f64,
    pub commit: f64,
    pub residuals: usize,
    pub jacobians: usize,
    pub factorizations: usize,
    pub solves: usize,
    pub commits: usize,
    /// GMRES iterations of the Krylov tangent policy (each one product with $K_T$ and one
    /// triangular solve with the lagged factorization; their time is in `solve`).
    pub krylov_iterations: usize,
}

impl PhaseTimes {
    /// Sum of the phase times.
    pub fn total(&self) -> f64 {
        self.residual + self.jacobian + self.factorization + self.solve + self.commit
    }

    /// `self - earlier`, phase by phase.
    pub fn since(&self, earlier: &PhaseTimes) -> PhaseTimes {
        PhaseTimes {
            residual: self.residual - earlier.residual,
            jacobian: self.jacobian - earlier.jacobian,
            factorization: self.factorization - earlier.factorization,
            solve: self.solve - earlier.solve,
            commit: self.commit - earlier.commit,
            residuals: self.residuals - earlier.residuals,
            jacobians: self.jacobians - earlier.jacobians,
            factorizations: self.factorizations - earlier.factorizations,
            solves: self.solves - earlier.solves,
            commits: self.commits - earlier.commits,
            krylov_iterations: self.krylov_iterations - earlier.krylov_iterations,
        }
    }
}

/// Runs `f`, adding its wall time to `slot` and one to `count`.
#[inline]
pub(crate) fn timed<R>(slot: &mut f64, count: &mut usize, f: impl FnOnce() -> R) -> R {
    let t = Instant::now();
    let r = f();
    *slot += t.elapsed().as_secs_f64();
    *count += 1;
    r
}

/// One converged increment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IncrementRecord {
    /// 1-based increment number.
    pub increment: usize,
    /// Load factor after the increment.
    pub lambda: f64,
    /// $\Delta\lambda$ of the increment.
    pub dlambda: f64,
    /// Load (problem's measure) at the converged state.
    pub load: f64,
    /// Control displacement at the converged state.
    pub control: f64,
    /// Reactions on the constrained DOFs at the converged state.
    pub reactions: Vec<f64>,
    /// Iterations of the accepted attempt (residual evaluations after the predictor).
    pub iterations: usize,
    /// Iterations over all attempts of this increment, failed ones included.
    pub total_iterations: usize,
    /// Step-size cuts before the accepted attempt.
    pub cutbacks: usize,
    /// Opposite-sign retries before the accepted attempt.
    pub retries: usize,
    /// Step size of the accepted attempt ($\Delta l$ or $\Delta\lambda$).
    pub size: f64,
    /// Norms at convergence.
    pub norms: IterationNorms,
    /// Facets whose branch flag switched at the commit (all passes of option B).
    pub switched: usize,
    /// Commit passes (1 for option A; up to 1 + 3 for option B).
    pub switch_passes: usize,
    /// The sign decision of the predictor (arc-length only).
    pub sign: Option<SignChoice>,
    /// Time split of this increment (failed attempts included).
    pub times: PhaseTimes,
    /// Energy dissipated in the increment, when the stepper computes it (dissipation constraint).
    pub dissipated: Option<f64>,
    /// The stepper's own state after the increment ([`super::Stepper::state_words`]).
    pub stepper_state: Vec<f64>,
}

/// A failed attempt at an increment (followed by a retry or a cut-back).
#[derive(Clone, Debug, PartialEq)]
pub struct AttemptFailure {
    /// The increment being attempted (1-based).
    pub increment: usize,
    /// Cuts applied so far in this increment.
    pub cut: usize,
    /// Variant of the attempt (arc-length: 0 = chosen sign, 1 = opposite sign).
    pub variant: usize,
    /// Step size of the attempt.
    pub size: f64,
    /// Why it failed.
    pub error: SolveError,
}

/// Receives a run's events. Called after the committed state has been restored (failures) or
/// accepted (increments).
pub trait Observer<P: ?Sized> {
    /// Before every attempt, with the committed state it starts from.
    fn on_attempt_start(&mut self, _state: &SolverState, _problem: &P) {}
    /// After a failed attempt, once the committed state has been restored.
    fn on_attempt_failed(&mut self, _failure: &AttemptFailure, _state: &SolverState, _problem: &P) {
    }
    /// After every converged and committed increment.
    fn on_increment(&mut self, record: &IncrementRecord, state: &SolverState, problem: &P);
    /// Whether the run should stop (asked before every increment and after every failed
    /// attempt); the run then ends with `StopReason::Interrupted`.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Keeps every record and failure in memory.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    pub records: Vec<IncrementRecord>,
    pub failures: Vec<AttemptFailure>,
}

impl Recorder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Peak load over the records.
    pub fn peak_load(&self) -> f64 {
        self.records
            .iter()
            .map(|r| r.load)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

impl<P: ?Sized> Observer<P> for Recorder {
    fn on_attempt_failed(&mut self, f: &AttemptFailure, _s: &SolverState, _p: &P) {
        self.failures.push(f.clone());
    }
    fn on_increment(&mut self, r: &IncrementRecord, _s: &SolverState, _p: &P) {
        self.records.push(r.clone());
    }
}

/// Writes one CSV line per converged increment (header first). Write errors are kept and
/// reported by [`CsvObserver::finish`].
pub struct CsvObserver<W: Write> {
    out: W,
    header: bool,
    error: Option<std::io::Error>,
}

impl<W: Write> CsvObserver<W> {
    pub fn new(out: W) -> Self {
        Self {
            out,
            header: false,
            error: None,
        }
    }

    /// Flushes and returns the writer, or the first write error.
    pub fn finish(mut self) -> std::io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }

    fn write(&mut self, r: &IncrementRecord) -> std::io::Result<()> {
        if !self.header {
            writeln!(
                self.out,
                "increment,lambda,load,control,iterations,cutbacks,retries,size,residual,switched,\
                 t_residual,t_jacobian,t_factorization,t_solve,t_commit"
            )?;
            self.header = true;
        }
        let t = &r.times;
        writeln!(
            self.out,
            "{},{:e},{:e},{:e},{},{},{},{:e},{:e},{},{:e},{:e},{:e},{:e},{:e}",
            r.increment,
            r.lambda,
            r.load,
            r.control,
            r.iterations,
            r.cutbacks,
            r.retries,
            r.size,
            r.norms.residual,
            r.switched,
            t.residual,
            t.jacobian,
            t.factorization,
            t.solve,
            t.commit
        )
    }
}

impl<P: ?Sized, W: Write> Observer<P> for CsvObserver<W> {
    fn on_increment(&mut self, r: &IncrementRecord, _s: &SolverState, _p: &P) {
        if self.error.is_none()
            && let Err(e) = self.write(r)
        {
            self.error = Some(e);
        }
    }
}
