//! The increment loop: cut-backs, retries, termination and observers (spec §5.7, §5.9).
//!
//! For every increment the driver copies the committed state (the problem's
//! [`StaticProblem::save`] and the [`SolverState`]) and asks the [`Stepper`] for an attempt at the
//! current step size. A failed attempt is followed by [`StaticProblem::restore`] and a copy back of
//! the solver state — so the committed state after a cut-back is bit-identical to the one before
//! the failed attempt — then by the stepper's next variant (arc-length: the opposite predictor sign,
//! spec §5.4 step 4) and, when all variants failed, by a cut of the step size
//! ($\times$`factor`, default $1/2$, at most `max_cuts` = 8 times, spec §5.7). When the cuts are
//! exhausted the run stops with the stepper's diagnostic (displacement control:
//! [`SolveError::NoEquilibrium`]).
//!
//! Termination: a target control displacement (reached when the control passes it, in the
//! direction from the starting value), a load drop to a fraction of the peak load after the peak,
//! or the increment cap. The run returns a [`RunReport`] in every case; a failure is a
//! [`StopReason::Failed`] that says at which increment and why, and the observers have seen every
//! converged increment before it. An observer may ask the run to stop
//! ([`Observer::stop_requested`], asked before every increment and after every failed attempt):
//! the run then ends with [`StopReason::Interrupted`] at the last converged increment.
//!
//! Every [`IncrementRecord`] carries the stepper's own state after the increment
//! ([`Stepper::state_words`]), so an observer can checkpoint the run exactly.

use super::SolveError;
use super::convergence::IterationNorms;
use super::observe::{AttemptFailure, IncrementRecord, Observer, PhaseTimes};
use super::problem::{Measures, StaticProblem};
use super::sign::SignChoice;
use super::state::SolverState;
use std::time::Instant;

/// What a successful attempt reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Iterations (residual evaluations after the predictor), all commit passes included.
    pub iterations: usize,
    /// $\Delta\lambda$ of the increment.
    pub dlambda: f64,
    /// Norms at convergence.
    pub norms: IterationNorms,
    /// Switched facets over all commit passes.
    pub switched: usize,
    /// Commit passes.
    pub switch_passes: usize,
    /// Sign decision (arc-length).
    pub sign: Option<SignChoice>,
    /// Measures at the converged state (before the path switch changes stored stresses).
    pub measures: Measures,
    /// Reactions at the converged state.
    pub reactions: Vec<f64>,
    /// Energy dissipated in the increment, when the stepper computes it.
    pub dissipated: Option<f64>,
}

/// A method that advances one increment from the committed state.
pub trait Stepper<P: StaticProblem> {
    /// Short name for reports.
    fn name(&self) -> &'static str;

    /// Checks the options; errors name the field.
    fn validate(&self) -> Result<(), SolveError>;

    /// Sizes the work vectors for `n` unknowns and reads constant problem data (weights, load
    /// pattern). Called once per run, before any attempt.
    fn prepare(&mut self, p: &P);

    /// The first step size, when the state has none yet (`state.size == 0`).
    fn initial_size(
        &mut self,
        p: &mut P,
        state: &SolverState,
        times: &mut PhaseTimes,
    ) -> Result<f64, SolveError>;

    /// Number of variants tried at one step size before cutting it.
    fn variants(&self) -> usize {
        1
    }

    /// One attempt at an increment of size `size`. On success the problem has committed and
    /// `state` holds the new committed state; on failure both may be dirty (the driver restores).
    fn attempt(
        &mut self,
        p: &mut P,
        state: &mut SolverState,
        size: f64,
        variant: usize,
        times: &mut PhaseTimes,
    ) -> Result<StepReport, SolveError>;

    /// Step size for the next increment after a success at `size` with `iterations`.
    fn next_size(&self, size: f64, iterations: usize) -> f64;

    /// Smallest admissible step size magnitude.
    fn min_size(&self) -> f64;

    /// The run's error when all cut-backs failed; `last_size` is the smallest size tried.
    fn exhausted(&self, _state: &SolverState, _last_size: f64, last: SolveError) -> SolveError {
        last
    }

    /// The stepper's own state carried from one increment to the next (step-size references,
    /// constraint mode), appended to `out` as `f64` words, for checkpoints. Together with the
    /// [`SolverState`] and the problem's snapshot it determines every later increment. Default:
    /// none.
    fn state_words(&self, _out: &mut Vec<f64>) {}

    /// Restores what [`Stepper::state_words`] wrote (after [`Stepper::prepare`] would have run on
    /// a fresh stepper). Errors name what does not fit.
    fn restore_state_words(&mut self, w: &[f64]) -> Result<(), SolveError> {
        if w.is_empty() {
            Ok(())
        } else {
            Err(SolveError::Problem {
                reason: format!(
                    "{} stepper state words for a stepper that keeps none",
                    w.len()
                ),
            })
        }
    }
}

/// When to stop a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Termination {
    /// Stop when the control displacement reaches this value.
    pub target_control: Option<f64>,
    /// Stop when, after the peak, the load falls to this fraction of the peak load.
    pub load_drop: Option<f64>,
    /// Stop after this many converged increments (counted over the state's lifetime).
    pub max_increments: usize,
    /// Stop ([`StopReason::Unloaded`]) when the control has crossed zero against the sign of
    /// `target_control`: the traced path has returned through the unloaded state. For path
    /// following (arc-length) from rest towards a target, where that crossing is the elastic
    /// unloading branch taken after a limit point (the specimen unloaded and then loaded the
    /// other way), not a continuation of the softening; never set for prescribed steps.
    pub stop_through_zero: bool,
}

impl Default for Termination {
    fn default() -> Self {
        Self {
            target_control: None,
            load_drop: None,
            max_increments: 1000,
            stop_through_zero: false,
        }
    }
}

/// Step-size cuts after failed attempts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CutBack {
    /// Factor applied to the step size at each cut.
    pub factor: f64,
    /// Cuts allowed per increment.
    pub max_cuts: usize,
}

impl Default for CutBack {
    fn default() -> Self {
        Self {
            factor: 0.5,
            max_cuts: 8,
        }
    }
}

/// Driver options.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriverOptions {
    pub termination: Termination,
    pub cutback: CutBack,
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    /// The control displacement reached the target.
    TargetReached,
    /// The load fell to the requested fraction of the peak.
    LoadDropped { load: f64, peak: f64 },
    /// The control crossed zero against the target's sign ([`Termination::stop_through_zero`]):
    /// the path returned through the unloaded state. `control` and `load` are those of the
    /// increment that crossed (reported, then the run stopped).
    Unloaded { control: f64, load: f64 },
    /// The increment cap was reached.
    MaxIncrements,
    /// The run failed; every converged increment before was reported.
    Failed(SolveError),
    /// An observer asked the run to stop ([`Observer::stop_requested`]: a signal, a non-finite
    /// value found by a guard); the state is the last converged increment.
    Interrupted,
}

/// Summary of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    pub stop: StopReason,
    /// Increments converged in this run.
    pub increments: usize,
    /// Iterations of the accepted attempts.
    pub iterations: usize,
    /// Iterations of all attempts, failed ones included.
    pub total_iterations: usize,
    /// Step-size cuts.
    pub cutbacks: usize,
    /// Successful opposite-sign retries.
    pub retries: usize,
    /// Failed attempts.
    pub failed_attempts: usize,
    /// Peak load over the state's lifetime.
    pub peak_load: f64,
    /// Measures of the last committed state.
    pub last: Measures,
    /// Time per phase.
    pub times: PhaseTimes,
    /// Wall time of the run, s.
    pub wall: f64,
}

impl RunReport {
    /// The failure, if the run failed.
    pub fn error(&self) -> Option<&SolveError> {
        match &self.stop {
            StopReason::Failed(e) => Some(e),
            _ => None,
        }
    }

    /// Whether the run stopped for a reason other than a failure.
    pub fn ok(&self) -> bool {
        self.error().is_none()
    }
}

/// [`StopReason::LoadDropped`] when the load of `state` has fallen to `load_drop` × the peak.
pub fn load_dropped(state: &SolverState, load_drop: Option<f64>) -> Option<StopReason> {
    let f = load_drop?;
    let (load, peak) = (state.measures.load, state.peak_load);
    (peak > 0.0 && load < peak && load <= f * peak)
        .then_some(StopReason::LoadDropped { load, peak })
}

/// [`StopReason::Unloaded`] when `stop_through_zero` is set and the control of `state` lies on the
/// other side of zero from `target` (strictly: the unloaded state itself does not count).
pub fn unloaded(
    state: &SolverState,
    target: Option<f64>,
    stop_through_zero: bool,
) -> Option<StopReason> {
    let t = target.filter(|_| stop_through_zero)?;
    let (control, load) = (state.measures.control, state.measures.load);
    (control * t < 0.0).then_some(StopReason::Unloaded { control, load })
}

/// Whether `control`, travelling in `direction` (±1), has reached `target`: it passed it, or lies
/// within 1e-12 of it relative (the rounding of a control computed from a load factor that landed
/// on the target exactly).
pub fn target_passed(control: f64, target: f64, direction: f64) -> bool {
    (control - target) * direction >= -1e-12 * target.abs()
}

/// Runs steppers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Driver {
    pub options: DriverOptions,
}

fn fatal(e: &SolveError) -> bool {
    matches!(e, SolveError::Problem { .. } | SolveError::BadOption { .. })
}

impl Driver {
    pub fn new(options: DriverOptions) -> Self {
        Self { options }
    }

    fn validate(&self) -> Result<(), SolveError> {
        let c = &self.options.cutback;
        if !(c.factor > 0.0 && c.factor < 1.0) {
            return Err(SolveError::BadOption {
                name: "cutback.factor",
                value: c.factor,
                reason: "must be in (0, 1)",
            });
        }
        if let Some(f) = self.options.termination.load_drop
            && !(0.0..1.0).contains(&f)
        {
            return Err(SolveError::BadOption {
                name: "termination.load_drop",
                value: f,
                reason: "must be in [0, 1)",
            });
        }
        Ok(())
    }

    /// Runs `stepper` on `p` from the committed `state` until a termination criterion holds or an
    /// increment fails for good. `state` is left at the last converged increment.
    pub fn run<P: StaticProblem, S: Stepper<P>>(
        &self,
        p: &mut P,
        stepper: &mut S,
        state: &mut SolverState,
        observers: &mut [&mut dyn Observer<P>],
    ) -> RunReport {
        let start = Instant::now();
        let mut rep = RunReport {
            stop: StopReason::MaxIncrements,
            increments: 0,
            iterations: 0,
            total_iterations: 0,
            cutbacks: 0,
            retries: 0,
            failed_attempts: 0,
            peak_load: state.peak_load,
            last: state.measures,
            times: PhaseTimes::default(),
            wall: 0.0,
        };
        let finish = |mut rep: RunReport, stop: StopReason, st: &SolverState| {
            rep.stop = stop;
            rep.peak_load = st.peak_load;
            rep.last = st.measures;
            rep.wall = start.elapsed().as_secs_f64();
            rep
        };
        if let Err(e) = self.validate().and_then(|_| stepper.validate()) {
            return finish(rep, StopReason::Failed(e), state);
        }
        if state.u.len() != p.n_unknowns() {
            let e = SolveError::Problem {
                reason: format!(
                    "state has {} unknowns, the problem {}",
                    state.u.len(),
                    p.n_unknowns()
                ),
            };
            return finish(rep, StopReason::Failed(e), state);
        }
        stepper.prepare(p);
        let term = self.options.termination;
        let cut = self.options.cutback;
        let direction = term.target_control.map(|t| {
            if t >= state.measures.control {
                1.0
            } else {
                -1.0
            }
        });
        let reached = |m: &Measures| match (term.target_control, direction) {
            (Some(t), Some(d)) => target_passed(m.control, t, d),
            _ => false,
        };
        if state.increment > 0 && reached(&state.measures) {
            return finish(rep, StopReason::TargetReached, state);
        }
        if state.size == 0.0 {
            match stepper.initial_size(p, state, &mut rep.times) {
                Ok(s) => state.size = s,
                Err(e) => return finish(rep, StopReason::Failed(e), state),
            }
        }
        let mut snap = p.new_snapshot();
        let mut saved = state.clone();
        let stop = |obs: &mut [&mut dyn Observer<P>]| obs.iter().any(|o| o.stop_requested());
        while state.increment < term.max_increments {
            if stop(observers) {
                return finish(rep, StopReason::Interrupted, state);
            }
            p.save(&mut snap);
            saved.copy_from(state);
            let t0 = rep.times;
            let mut size = state.size;
            let (mut cuts, mut retries, mut total_it) = (0, 0, 0);
            let report = 'sizes: loop {
                let mut last_err = None;
                for variant in 0..stepper.variants() {
                    for o in observers.iter_mut() {
                        o.on_attempt_start(state, p);
                    }
                    match stepper.attempt(p, state, size, variant, &mut rep.times) {
                        Ok(r) => {
                            retries += variant;
                            break 'sizes r;
                        }
                        Err(e) => {
                            p.restore(&snap);
                            state.copy_from(&saved);
                            rep.failed_attempts += 1;
                            if let SolveError::NotConverged { iterations, .. } = e {
                                total_it += iterations;
                            }
                            let f = AttemptFailure {
                                increment: state.increment + 1,
                                cut: cuts,
                                variant,
                                size,
                                error: e.clone(),
                            };
                            for o in observers.iter_mut() {
                                o.on_attempt_failed(&f, state, p);
                            }
                            if fatal(&e) {
                                rep.total_iterations += total_it;
                                return finish(rep, StopReason::Failed(e), state);
                            }
                            if stop(observers) {
                                rep.total_iterations += total_it;
                                rep.cutbacks += cuts;
                                return finish(rep, StopReason::Interrupted, state);
                            }
                            last_err = Some(e);
                        }
                    }
                }
                let e = last_err.expect("at least one variant was tried");
                if cuts >= cut.max_cuts || (size * cut.factor).abs() < stepper.min_size() {
                    rep.total_iterations += total_it;
                    rep.cutbacks += cuts;
                    let e = stepper.exhausted(state, size, e);
                    return finish(rep, StopReason::Failed(e), state);
                }
                cuts += 1;
                size *= cut.factor;
            };
            total_it += report.iterations;
            state.size = stepper.next_size(size, report.iterations);
            let mut stepper_state = Vec::new();
            stepper.state_words(&mut stepper_state);
            state.peak_load = state.peak_load.max(report.measures.load);
            rep.increments += 1;
            rep.iterations += report.iterations;
            rep.total_iterations += total_it;
            rep.cutbacks += cuts;
            rep.retries += retries;
            let record = IncrementRecord {
                increment: state.increment,
                lambda: state.lambda,
                dlambda: report.dlambda,
                load: report.measures.load,
                control: report.measures.control,
                reactions: report.reactions,
                iterations: report.iterations,
                total_iterations: total_it,
                cutbacks: cuts,
                retries,
                size,
                norms: report.norms,
                switched: report.switched,
                switch_passes: report.switch_passes,
                sign: report.sign,
                dissipated: report.dissipated,
                times: rep.times.since(&t0),
                stepper_state,
            };
            for o in observers.iter_mut() {
                o.on_increment(&record, state, p);
            }
            if reached(&state.measures) {
                return finish(rep, StopReason::TargetReached, state);
            }
            if let Some(stop) = load_dropped(state, term.load_drop) {
                return finish(rep, stop, state);
            }
            if let Some(stop) = unloaded(state, term.target_control, term.stop_through_zero) {
                return finish(rep, stop, state);
            }
        }
        finish(rep, StopReason::MaxIncrements, state)
    }
}
