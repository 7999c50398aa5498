//! A static run (spec §5): the [`Setup`] becomes a [`LatticeProblem`] with the scene's Jacobian
//! backend and linear solver, an arc-length or displacement-control stepper, the [`Driver`] and an
//! observer that writes the outputs of [`super`] at every converged increment.
//!
//! First step: an elastic estimate. At the initial state the tangent $K_0$ gives the control rate
//! $c'=\partial c/\partial\lambda$ of the linear response $u=\lambda K_0^{-1}\hat q$ (one factorization,
//! one solve); the first increment is $\Delta\lambda_1=s_0\,c_{target}/c'$ with $s_0$ = `[solver]
//! initial_step` (default 0.02), as a load factor for arc-length (whose $\Delta l$ follows from it) and
//! as $\Delta\lambda$ for displacement control.
//!
//! Unloading–reloading cycles (displacement control): the run visits `target`, then every value of
//! `cycles` in turn, reversing the sign of $\Delta\lambda$ at each turn; a control that reads
//! prescribed DOFs only lands on each goal exactly (the step that would pass it is shortened).
//! The arc-length stepper does not take cycles: unloading from a damaged state leaves the traced
//! equilibrium path, which the arc-length (and load control from the softening tangent) follows
//! onwards instead; the explicit solver's loading is a velocity ramp. Both are refused at the scene.

use super::checkpoint::{self, Cadence, Checkpoint, CheckpointError};
use super::fields::FacetFields;
use super::guard::{self, NonFinite};
use super::outputs::{Outputs, measure_values};
use super::{Begun, Hooks, RunError, Status, Summary, begin, fail_early};
use crate::assembly::System;
use crate::jacobian::ForwardAd;
use crate::jacobian::{AnyBackend, ColoredAd, ColoringOptions, ElementAd, ElementMode, FiniteDiff};
use crate::linalg::{AnySolver, DenseLu, FaerLu, FaerLuOptions, LuKind, LuOrdering};
use crate::material::FacetLaw;
use crate::material::words;
use crate::scene::build::Setup;
use crate::scene::tables::{
    ColoringName, DualsName, ElementAccessName, ElementModeName, FactorPrecisionName, JacobianName,
    KrylovRefactorName, LinearName, LuKindName, OrderingName, PathConstraintName, PathSwitchName,
    SignRuleName, SolverTable, StepperName, TangentName,
};
use crate::solve::lattice::{Control, ControlDof, LatticeProblem};
use crate::solve::{
    ArcLength, ArcLengthOptions, AttemptFailure, COST_RULE_RESTART, Convergence,
    DisplacementControl, DisplacementControlOptions, Driver, DriverOptions, ImplicitDynamics,
    IncrementRecord, Inertial, InitialStep, KrylovOptions, KrylovRefactor, NewmarkOptions,
    Observer, PathConstraint, PathSwitch, RunReport, SignRule, SolveError, SolverState,
    StaticProblem, Stepper, StopReason, TangentPolicy, Termination,
};
use std::path::Path;

/// The problem type of a static run.
pub type Problem<L> = LatticeProblem<L, AnyBackend, AnySolver>;

/// The Jacobian backend a `[solver]` table names.
pub fn backend(s: &SolverTable) -> AnyBackend {
    let dynamic = s.duals == Some(DualsName::Dynamic);
    let coloring = match s.coloring.unwrap_or_default() {
        ColoringName::LargestFirst => ColoringOptions::default(),
        ColoringName::Best => ColoringOptions::best(),
    };
    match s.jacobian.unwrap_or_default() {
        JacobianName::Fd => AnyBackend::Fd(FiniteDiff::default()),
        JacobianName::Ad if dynamic => AnyBackend::AdDynamic(ForwardAd),
        JacobianName::Ad => AnyBackend::Ad(ForwardAd),
        JacobianName::ColoredAd if dynamic => AnyBackend::ColoredAdDynamic(ColoredAd { coloring }),
        JacobianName::ColoredAd => AnyBackend::ColoredAd(ColoredAd { coloring }),
        JacobianName::ElementAd => AnyBackend::ElementAd(ElementAd {
            mode: match s.element_mode.unwrap_or_default() {
                ElementModeName::Law => ElementMode::Law,
                ElementModeName::Tet => ElementMode::Tet,
            },
        }),
    }
}

/// The linear solver a `[solver]` table names.
pub fn linear_solver(s: &SolverTable) -> AnySolver {
    match s.linear.unwrap_or_default() {
        LinearName::FaerLu => AnySolver::Faer(Box::new(FaerLu::new(FaerLuOptions {
            threads: s.threads.unwrap_or(1),
            reuse_symbolic: s.symbolic_reuse.unwrap_or(true),
            ordering: match s.ordering.unwrap_or_default() {
                OrderingName::Colamd => LuOrdering::Colamd,
                OrderingName::Amd => LuOrdering::Amd,
                OrderingName::NestedDissection => LuOrdering::NestedDissection,
            },
            kind: match s.lu.unwrap_or_default() {
                LuKindName::Auto => LuKind::Auto,
                LuKindName::Simplicial => LuKind::Simplicial,
                LuKindName::Supernodal => LuKind::Supernodal,
                LuKindName::Multifrontal => LuKind::Multifrontal,
            },
            single: s.factor_precision == Some(FactorPrecisionName::Single),
            ..Default::default()
        }))),
        LinearName::DenseLu => AnySolver::Dense(DenseLu::new()),
    }
}

fn convergence(s: &SolverTable) -> Convergence {
    let mut c = Convergence::default();
    if let Some(t) = s.tolerance {
        c.eta_r = t;
    }
    if let Some(t) = s.correction_tolerance {
        c.eta_u = t;
    }
    if let Some(m) = s.max_iterations {
        c.max_iterations = m;
    }
    c
}

fn tangent(s: &SolverTable) -> TangentPolicy {
    match s.tangent.unwrap_or_default() {
        TangentName::Full => TangentPolicy::Full,
        TangentName::Modified => TangentPolicy::modified(),
        TangentName::Krylov => {
            let mut k = KrylovOptions::default();
            if s.krylov_refactor == Some(KrylovRefactorName::Cost) {
                k.refactor = KrylovRefactor::Cost;
                k.max_iterations = COST_RULE_RESTART;
            }
            if let Some(m) = s.krylov_max_iterations {
                k.max_iterations = m;
            }
            if let Some(t) = s.krylov_tolerance {
                k.tolerance = t;
            }
            TangentPolicy::Krylov(k)
        }
    }
}

fn path_switch(s: &SolverTable) -> PathSwitch {
    match s.path_switch.unwrap_or_default() {
        PathSwitchName::A => PathSwitch::A,
        PathSwitchName::B => PathSwitch::B { max_passes: 3 },
    }
}

/// The control rate $\partial c/\partial\lambda$ of the elastic response at the initial state.
pub fn elastic_control_rate<P: StaticProblem>(p: &mut P, u0: &[f64]) -> Result<f64, SolveError> {
    p.assemble(u0, 0.0)?;
    p.factorize()?;
    let mut du = p.reference_load().to_vec();
    p.solve_in_place(&mut du)?;
    let mut r = vec![0.0; du.len()];
    p.residual_into(&du, 1.0, &mut r)?;
    let rate = p.measures().control;
    p.residual_into(u0, 0.0, &mut r)?;
    Ok(rate)
}

struct RunObserver<'a, L: FacetLaw> {
    setup: &'a Setup,
    outputs: Outputs,
    fields: FacetFields,
    hooks: &'a mut dyn Hooks,
    error: Option<RunError>,
    peak: (f64, f64),
    /// Sums over the converged increments (restored ones included).
    iterations: usize,
    cutbacks: usize,
    /// The loading segment (unloading–reloading cycles) and its direction.
    segment: usize,
    direction: f64,
    /// The stepper's state after the last converged increment.
    stepper_state: Vec<f64>,
    cadence: Cadence,
    non_finite: Option<NonFinite>,
    /// Implicit dynamics: $\dot\lambda$ (the rows get time and kinetic energy).
    implicit_rate: Option<f64>,
    _law: std::marker::PhantomData<L>,
}

impl<L: FacetLaw> RunObserver<'_, L> {
    /// The checkpoint of the committed state.
    fn checkpoint(&self, state: &SolverState, p: &Problem<L>) -> Checkpoint {
        let mut c = checkpoint::header(self.setup, "static");
        c.put_words(
            "counters",
            vec![
                state.increment as f64,
                self.iterations as f64,
                self.cutbacks as f64,
                self.segment as f64,
                self.direction,
                self.peak.0,
                self.peak.1,
            ],
        );
        let mut w = Vec::new();
        state.write_words(&mut w);
        c.put_words("state", w);
        c.put_words("stepper", self.stepper_state.clone());
        let mut w = Vec::new();
        words::write_all(p.histories(), &mut w);
        c.put_words("histories", w);
        let mut w = Vec::new();
        self.fields.write_words(&mut w);
        c.put_words("fields", w);
        c
    }

    /// Restores the observer's part of a checkpoint.
    fn restore(&mut self, c: &Checkpoint) -> Result<(), CheckpointError> {
        self.iterations = c.count("counters", 1)?;
        self.cutbacks = c.count("counters", 2)?;
        self.segment = c.count("counters", 3)?;
        let w = c.words_n("counters", 7)?;
        (self.direction, self.peak) = (w[4], (w[5], w[6]));
        self.stepper_state = c.words("stepper")?.to_vec();
        self.fields
            .read_words(c.words("fields")?)
            .map_err(|reason| section_err(c, "fields", reason))
    }
}

fn section_err(c: &Checkpoint, section: &str, reason: String) -> CheckpointError {
    CheckpointError::Section {
        path: c.path().to_path_buf(),
        section: section.into(),
        reason,
    }
}

impl<L: FacetLaw> Observer<Problem<L>> for RunObserver<'_, L> {
    fn on_attempt_failed(&mut self, f: &AttemptFailure, _s: &SolverState, p: &Problem<L>) {
        self.hooks.message(&format!(
            "increment {}: attempt failed (cut {}, variant {}, step {:.3e}): {}",
            f.increment, f.cut, f.variant, f.size, f.error
        ));
        if let SolveError::NonFinite { what, .. } = &f.error
            && self.non_finite.is_none()
        {
            let nf = NonFinite {
                what: what.to_string(),
                phase: guard::static_phase(what).into(),
                increment: f.increment,
                explicit: false,
                node: None,
                facet: None,
                facet_tet: None,
                facet_nodes: None,
                facet_quantity: None,
            };
            // The failed evaluation read the scratch displacements and the committed histories.
            self.non_finite = Some(guard::locate(
                &p.sys.model,
                p.full_displacements(),
                p.histories(),
                nf,
            ));
        }
    }

    fn on_increment(&mut self, r: &IncrementRecord, state: &SolverState, p: &Problem<L>) {
        if self.error.is_some() {
            return;
        }
        let model = &p.sys.model;
        let (u, f) = (p.full_displacements(), p.full_forces());
        self.fields.update(model, u, p.histories());
        if r.load > self.peak.0 {
            self.peak = (r.load, r.control);
        }
        self.iterations += r.iterations;
        self.cutbacks += r.cutbacks;
        self.stepper_state.clone_from(&r.stepper_state);
        let mut v = measure_values(self.setup, r.increment, r.lambda, r.load, r.control, u, f);
        v.extend([
            r.iterations as f64,
            r.norms.residual,
            r.switched as f64,
            self.fields.total_dissipated(),
            r.times.factorizations as f64,
            r.times.solves as f64,
            r.times.krylov_iterations as f64,
            r.times.jacobians as f64,
        ]);
        if let Some(rate) = self.implicit_rate {
            v.extend([r.lambda / rate, p.kinetic_energy()]);
        }
        let res = self.outputs.row(v).and_then(|_| {
            self.outputs
                .snapshot(r.increment, r.lambda, &model.tess, u, &self.fields, false)
        });
        // The row goes first: a checkpoint never holds more rows than the file.
        let res = res.and_then(|_| {
            if self.cadence.due(r.increment) {
                self.checkpoint(state, p).write(self.outputs.dir())
            } else {
                Ok(())
            }
        });
        if let Err(e) = res {
            self.error = Some(e);
        }
        self.hooks
            .increment(r.increment, r.lambda, r.control, r.load);
    }

    fn stop_requested(&self) -> bool {
        self.non_finite.is_some() || self.error.is_some() || self.hooks.stop_requested()
    }
}

/// $\partial c/\partial\lambda$ when the control reads prescribed DOFs only ($c=\lambda\sum_d w_d\hat u_d$
/// exactly, so a displacement-controlled run can land on a target); `None` when it reads an unknown.
fn prescribed_rate(setup: &Setup) -> Option<f64> {
    let prescribed = setup
        .control
        .0
        .iter()
        .all(|&(d, _)| matches!(d, ControlDof::Full(d) if setup.dofs.row(d).next().is_none()));
    if !prescribed {
        // a control on unknowns (force loading) has no rate; `control_of` would need them
        return None;
    }
    let rate = setup.control_of(setup.dofs.u_hat(), &[]);
    (rate != 0.0 && rate.is_finite()).then_some(rate)
}

/// The stepper columns of a static run's `response.csv`.
const STATIC_COLUMNS: [&str; 8] = [
    "iterations",
    "residual",
    "switched",
    "dissipated",
    "factorizations",
    "solves",
    "krylov_iterations",
    "jacobians",
];

/// The implicit run's: the static ones, then time (s) and kinetic energy (N·mm).
const IMPLICIT_COLUMNS: [&str; 10] = [
    "iterations",
    "residual",
    "switched",
    "dissipated",
    "factorizations",
    "solves",
    "krylov_iterations",
    "jacobians",
    "time",
    "kinetic_energy",
];

/// Runs the setup with law `law` statically.
pub fn run<L: FacetLaw + 'static>(
    setup: &Setup,
    law: L,
    out: &Path,
    hooks: &mut dyn Hooks,
) -> Result<Summary, RunError> {
    run_from(setup, law, out, hooks, None)
}

/// Why a segment of the loading is over at the committed state, by the driver's own criteria
/// (target passed in the segment's direction, load drop after the peak).
fn ended(
    state: &SolverState,
    goal: f64,
    direction: f64,
    load_drop: Option<f64>,
) -> Option<StopReason> {
    if state.increment > 0
        && crate::solve::driver::target_passed(state.measures.control, goal, direction)
    {
        return Some(StopReason::TargetReached);
    }
    crate::solve::driver::load_dropped(state, load_drop)
}

/// The stepper's state: restored from the checkpoint, or the fresh stepper's.
fn sync_stepper<P: StaticProblem, S: Stepper<P>>(
    stepper: &mut S,
    obs_state: &mut Vec<f64>,
    resume: Option<&Checkpoint>,
) -> Result<(), RunError> {
    match resume {
        Some(c) => stepper
            .restore_state_words(obs_state)
            .map_err(|e| section_err(c, "stepper", e.to_string()).into()),
        None => {
            obs_state.clear();
            stepper.state_words(obs_state);
            Ok(())
        }
    }
}

/// A run of one loading segment to `termination`'s target (the arc-length and the implicit
/// stepper's runs): the stepper's state synchronized with the checkpoint, nothing to do when a
/// resumed run had already ended, otherwise the driver. Returns why the segment ended.
fn one_segment<L: FacetLaw, S: Stepper<Problem<L>>>(
    p: &mut Problem<L>,
    stepper: &mut S,
    state: &mut SolverState,
    obs: &mut RunObserver<'_, L>,
    resume: Option<&Checkpoint>,
    termination: Termination,
    reports: &mut Vec<RunReport>,
) -> Result<StopReason, RunError> {
    sync_stepper::<Problem<L>, _>(stepper, &mut obs.stepper_state, resume)?;
    let target = termination.target_control.unwrap_or(f64::INFINITY);
    if let Some(r) =
        ended(state, target, obs.direction, termination.load_drop).filter(|_| resume.is_some())
    {
        return Ok(r);
    }
    let driver = Driver::new(DriverOptions {
        termination,
        ..Default::default()
    });
    let rep = driver.run(p, stepper, state, &mut [obs]);
    let stop = rep.stop.clone();
    reports.push(rep);
    Ok(stop)
}

/// Runs the setup with law `law` statically, from the start or from the checkpoint `resume`.
pub fn run_from<L: FacetLaw + 'static>(
    setup: &Setup,
    law: L,
    out: &Path,
    hooks: &mut dyn Hooks,
    resume: Option<&Checkpoint>,
) -> Result<Summary, RunError> {
    let s = &setup.scene.solver;
    let t_start = std::time::Instant::now();
    let model = super::new_model(setup, law)?;
    let Begun {
        mut summary,
        mut outputs,
    } = begin(
        setup,
        model.law.name(),
        out,
        if s.stepper == StepperName::Implicit {
            &IMPLICIT_COLUMNS[..]
        } else {
            &STATIC_COLUMNS[..]
        },
        resume,
    )?;
    summary.brittle_facets = super::BrittleFacets::of(&model);
    if let Some(b) = &summary.brittle_facets {
        let w = b.warning();
        hooks.message(&format!("warning: {w}"));
        summary.warnings.push(w);
    }
    let fail = |summary: &mut Summary, outputs: &mut Outputs, reason: String| {
        fail_early(setup, summary, outputs, t_start, reason)
    };
    let mut sys =
        System::new(model, setup.dofs.clone()).map_err(|e| RunError::Model(e.to_string()))?;
    sys.set_load_reduced(&setup.load)
        .map_err(|e| RunError::Model(e.to_string()))?;
    sys.set_parallelism(super::parallelism(s));
    if s.element_access == Some(ElementAccessName::Copies) {
        sys.set_element_access(crate::assembly::ElementAccess::Copies);
    }
    let mut p = match LatticeProblem::new(sys, backend(s), linear_solver(s)) {
        Ok(p) => p,
        Err(e) => {
            fail(
                &mut summary,
                &mut outputs,
                format!("setting up the solver: {e}"),
            )?;
            return Ok(summary);
        }
    };
    if let Err(e) = p.set_control(setup.control.clone()) {
        fail(&mut summary, &mut outputs, e.to_string())?;
        return Ok(summary);
    }
    // `path_constraint = "cmod"`: the local constraint reads the CMOD (Setup::new checked that
    // [loading.cmod] exists).
    if s.path_constraint == Some(PathConstraintName::Cmod)
        && let Some(cm) = &setup.cmod
    {
        let c = Control(
            cm.weights
                .iter()
                .map(|&(d, w)| (ControlDof::Full(d), w))
                .collect(),
        );
        if let Err(e) = p.set_local_measure(&c) {
            fail(&mut summary, &mut outputs, e.to_string())?;
            return Ok(summary);
        }
    }
    // A resumed run computes the elastic estimate too: the first step size derives from it.
    let prepared = SolverState::initial(&mut p).and_then(|st| {
        let rate = elastic_control_rate(&mut p, &st.u)?;
        Ok((st, rate))
    });
    let (mut state, rate) = match prepared {
        Ok(x) => x,
        Err(e) => {
            fail(&mut summary, &mut outputs, format!("initial state: {e}"))?;
            return Ok(summary);
        }
    };
    let target = setup.tables.loading.target;
    if !(rate.is_finite() && rate != 0.0) {
        let reason = format!(
            "the control does not respond to the loading (elastic rate {rate:e}): check the \
             control DOF and the loaded DOFs"
        );
        fail(&mut summary, &mut outputs, reason)?;
        return Ok(summary);
    }
    let dlambda0 = s.initial_step.unwrap_or(0.02) * target / rate;
    let max_ratio = s.max_step_ratio.unwrap_or(8.0);
    // A path-following run from rest stops when its path comes back through the unloaded state.
    let termination = |t: f64| Termination {
        target_control: Some(t),
        max_increments: s.max_increments.unwrap_or(2000),
        load_drop: s.load_drop,
        stop_through_zero: s.stepper == StepperName::ArcLength,
    };
    // Implicit dynamics: λ moves at v_c / c' with c' the control rate of the prescribed pattern
    // (the explicit run's rate, without its ramp: the start is quasi-static, see
    // solve::implicit), and the problem gets the cell masses.
    // (λ̇, λ at the target) of an implicit run.
    let mut implicit = None;
    if s.stepper == StepperName::Implicit {
        let Some(prate) = prescribed_rate(setup) else {
            let reason = "stepper = \"implicit\": the control does not follow the prescribed \
                          displacements: control a platen or a prescribed region"
                .to_string();
            fail(&mut summary, &mut outputs, reason)?;
            return Ok(summary);
        };
        let v_control = s
            .velocity
            .unwrap_or_else(|| target.abs() / s.duration.unwrap_or(0.01));
        let masses = crate::dynamics::NodalMass::new(
            &p.sys.model.tess,
            s.density.unwrap_or(2.4e-9),
            crate::dynamics::MassLumping::Block,
        )
        .map_err(|e| e.to_string())
        .and_then(|m| p.set_mass(&m).map_err(|e| e.to_string()));
        if let Err(e) = masses {
            fail(&mut summary, &mut outputs, format!("the masses: {e}"))?;
            return Ok(summary);
        }
        let lambda_target = target / prate;
        implicit = Some((
            (v_control / prate.abs()).copysign(lambda_target),
            lambda_target,
        ));
    }
    let fields = FacetFields::new(&p.sys.model);
    let mut obs = RunObserver::<L> {
        setup,
        outputs,
        fields,
        hooks,
        error: None,
        peak: (f64::NEG_INFINITY, 0.0),
        iterations: 0,
        cutbacks: 0,
        segment: 0,
        direction: if target >= state.measures.control {
            1.0
        } else {
            -1.0
        },
        stepper_state: Vec::new(),
        cadence: Cadence::new(&setup.scene.output),
        non_finite: None,
        implicit_rate: implicit.map(|(rate, _)| rate),
        _law: std::marker::PhantomData,
    };
    let (done_iterations, done_cutbacks) = match resume {
        Some(c) => {
            obs.restore(c)?;
            state
                .read_words(c.words("state")?)
                .map_err(|r| section_err(c, "state", r))?;
            let mut h = p.new_snapshot();
            words::read_all(c.words("histories")?, &mut h)
                .map_err(|r| section_err(c, "histories", r))?;
            p.restore(&h);
            // The problem's last evaluation at the committed state, as after a converged
            // increment (the residual itself is the restored one).
            let mut r = vec![0.0; state.u.len()];
            p.residual_into(&state.u, state.lambda, &mut r)
                .map_err(|e| section_err(c, "state", e.to_string()))?;
            (obs.iterations, obs.cutbacks)
        }
        None => (0, 0),
    };
    obs.hooks.started(s.stepper.name(), target);
    let mut reports: Vec<RunReport> = Vec::new();
    let mut stop = StopReason::TargetReached;
    let resumed_segment = resume.map(|_| obs.segment);
    match s.stepper {
        StepperName::ArcLength => {
            let mut stepper = ArcLength::new(ArcLengthOptions {
                initial: InitialStep::LoadFactor(dlambda0),
                max_ratio,
                tangent: tangent(s),
                convergence: convergence(s),
                path_switch: path_switch(s),
                constraint: match s.path_constraint.unwrap_or_default() {
                    PathConstraintName::Displacement => PathConstraint::Displacement,
                    PathConstraintName::Dissipation => PathConstraint::dissipation(),
                    PathConstraintName::Cmod => PathConstraint::Local,
                },
                sign_rule: match s.sign_rule.unwrap_or_default() {
                    SignRuleName::CollaborativeSecant => SignRule::default(),
                    SignRuleName::Collaborative => SignRule::collaborative(),
                    SignRuleName::Determinant => SignRule::DeterminantSign,
                    SignRuleName::Secant => SignRule::SecantPath,
                },
                ..Default::default()
            });
            stop = one_segment(
                &mut p,
                &mut stepper,
                &mut state,
                &mut obs,
                resume,
                termination(target),
                &mut reports,
            )?;
        }
        StepperName::Implicit => {
            let (lambda_rate, lambda_target) =
                implicit.expect("set up above for the implicit stepper");
            let mut stepper = ImplicitDynamics::new(
                NewmarkOptions {
                    gamma: s.newmark_gamma.unwrap_or(0.5),
                    lambda_rate,
                    damping: s.damping.unwrap_or(0.0),
                },
                DisplacementControl::new(DisplacementControlOptions {
                    dlambda: s.initial_step.unwrap_or(0.02) * lambda_target,
                    max_ratio,
                    tangent: tangent(s),
                    convergence: convergence(s),
                    path_switch: path_switch(s),
                    lambda_stop: Some(lambda_target),
                    ..Default::default()
                }),
            );
            stop = one_segment(
                &mut p,
                &mut stepper,
                &mut state,
                &mut obs,
                resume,
                termination(target),
                &mut reports,
            )?;
        }
        StepperName::Displacement | StepperName::Explicit => {
            let mut stepper = DisplacementControl::new(DisplacementControlOptions {
                dlambda: dlambda0,
                max_ratio,
                tangent: tangent(s),
                convergence: convergence(s),
                path_switch: path_switch(s),
                ..Default::default()
            });
            sync_stepper::<Problem<L>, _>(&mut stepper, &mut obs.stepper_state, resume)?;
            let mut goals = vec![target];
            goals.extend(&setup.tables.loading.cycles);
            let first = resumed_segment.unwrap_or(0);
            let exact_rate = prescribed_rate(setup);
            for (k, &goal) in goals.iter().enumerate().skip(first) {
                // A control that is a prescribed displacement lands on each goal exactly.
                stepper.options.lambda_stop = exact_rate.map(|r| goal / r);
                if resumed_segment == Some(k) {
                    // Resumed inside this segment: its direction and step sign are restored.
                    match ended(&state, goal, obs.direction, s.load_drop) {
                        Some(StopReason::TargetReached) => continue,
                        Some(r) => {
                            stop = r;
                            break;
                        }
                        None => {}
                    }
                } else {
                    if k > 0 {
                        // Reverse when the goal lies behind the current control.
                        let ahead = (goal - state.measures.control) * rate * state.size.signum();
                        if ahead < 0.0 {
                            state.size = -state.size;
                        }
                    }
                    obs.segment = k;
                    obs.direction = if goal >= state.measures.control {
                        1.0
                    } else {
                        -1.0
                    };
                }
                let driver = Driver::new(DriverOptions {
                    termination: termination(goal),
                    ..Default::default()
                });
                let rep = driver.run(&mut p, &mut stepper, &mut state, &mut [&mut obs]);
                stop = rep.stop.clone();
                reports.push(rep);
                if !matches!(stop, StopReason::TargetReached) {
                    break;
                }
            }
        }
    }
    let interrupted_state =
        matches!(stop, StopReason::Interrupted).then(|| obs.checkpoint(&state, &p));
    let RunObserver {
        outputs: mut out_files,
        fields,
        error,
        peak,
        non_finite,
        ..
    } = obs;
    if let Some(e) = error {
        return Err(e);
    }
    summary.iterations = done_iterations;
    summary.cutbacks = done_cutbacks;
    for r in &reports {
        summary.iterations += r.iterations;
        summary.cutbacks += r.cutbacks;
        let w = &mut summary.wall_seconds;
        w.residual += r.times.residual;
        w.jacobian += r.times.jacobian;
        w.factorization += r.times.factorization;
        w.solve += r.times.solve;
        w.commit += r.times.commit;
    }
    summary.increments = state.increment;
    summary.peak_load = peak.0.max(0.0);
    summary.peak_control = peak.1;
    summary.final_control = state.measures.control;
    summary.dissipated = fields.total_dissipated();
    let (status, reason) = match &stop {
        StopReason::TargetReached => (Status::Completed, None),
        // The scene's stop criterion ends a run as completed; the reason says so.
        StopReason::LoadDropped { load, peak } => (
            Status::Completed,
            Some(format!(
                "[solver] load_drop: the load fell to {load:.4e} N, below load_drop × the peak \
                 {peak:.4e} N"
            )),
        ),
        // The path came back through the unloaded state: not the softening of the specimen.
        StopReason::Unloaded { control, load } => (
            Status::Stopped,
            Some(format!(
                "the traced path returned through the unloaded state at increment {}: control \
                 {control:.4e} mm against the target's sign, load {load:.4e} N (after its limit \
                 point the arc length followed the elastic unloading branch, not a softening one)",
                state.increment
            )),
        ),
        // A cap, not a criterion: the run did not get to its target.
        StopReason::MaxIncrements => (
            Status::Stopped,
            Some(format!(
                "[solver] max_increments = {} reached before the target (raise it to go on)",
                s.max_increments.unwrap_or(2000)
            )),
        ),
        StopReason::Failed(e) => (Status::of_solve_error(e), Some(e.to_string())),
        StopReason::Interrupted => match &non_finite {
            Some(nf) => (Status::Failed, Some(nf.to_string())),
            None => (
                Status::Interrupted,
                Some(format!(
                    "interrupted at increment {} (a checkpoint holds it: resume with --resume)",
                    state.increment
                )),
            ),
        },
    };
    if status == Status::Interrupted
        && let Some(c) = &interrupted_state
    {
        c.write(out)?;
    }
    summary.non_finite = non_finite;
    // The last converged state always closes the series (also when the last increment was not
    // due): the committed unknowns, not the scratch of the last (possibly failed) attempt.
    if state.increment > 0 {
        let mut u = vec![0.0; setup.dofs.n_full()];
        setup.dofs.expand_into(&state.u, state.lambda, &mut u);
        out_files.snapshot(
            state.increment,
            state.lambda,
            &p.sys.model.tess,
            &u,
            &fields,
            true,
        )?;
    }
    summary.status = status;
    summary.reason = reason;
    summary.wall_seconds.total =
        t_start.elapsed().as_secs_f64() + setup.mesh.seconds + setup.seconds;
    out_files.finish(setup, &mut summary)?;
    Ok(summary)
}
