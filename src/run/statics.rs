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
//! `cycles` in turn, reversing the sign of $\Delta\lambda$ at each turn.

use super::fields::FacetFields;
use super::outputs::{Outputs, measure_values};
use super::{Begun, Hooks, RunError, Status, Summary, begin, fail_early};
use crate::assembly::System;
use crate::jacobian::ForwardAd;
use crate::jacobian::{AnyBackend, ColoredAd, ColoringOptions, ElementAd, ElementMode, FiniteDiff};
use crate::linalg::{AnySolver, DenseLu, FaerLu, FaerLuOptions, LuKind, LuOrdering};
use crate::material::FacetLaw;
use crate::scene::build::Setup;
use crate::scene::tables::{
    ColoringName, ElementModeName, JacobianName, LinearName, LuKindName, OrderingName,
    PathSwitchName, SignRuleName, SolverTable, StepperName, TangentName,
};
use crate::solve::lattice::LatticeProblem;
use crate::solve::{
    ArcLength, ArcLengthOptions, AttemptFailure, Convergence, DisplacementControl,
    DisplacementControlOptions, Driver, DriverOptions, IncrementRecord, InitialStep, KrylovOptions,
    Observer, PathSwitch, RunReport, SignRule, SolveError, SolverState, StaticProblem, StopReason,
    TangentPolicy, Termination,
};
use std::path::Path;

/// The problem type of a static run.
pub type Problem<L> = LatticeProblem<L, AnyBackend, AnySolver>;

/// The Jacobian backend a `[solver]` table names.
pub fn backend(s: &SolverTable) -> AnyBackend {
    match s.jacobian.unwrap_or_default() {
        JacobianName::Fd => AnyBackend::Fd(FiniteDiff::default()),
        JacobianName::Ad => AnyBackend::Ad(ForwardAd),
        JacobianName::ColoredAd => AnyBackend::ColoredAd(ColoredAd {
            coloring: match s.coloring.unwrap_or_default() {
                ColoringName::LargestFirst => ColoringOptions::default(),
                ColoringName::Best => ColoringOptions::best(),
            },
        }),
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
    _law: std::marker::PhantomData<L>,
}

impl<L: FacetLaw> Observer<Problem<L>> for RunObserver<'_, L> {
    fn on_attempt_failed(&mut self, f: &AttemptFailure, _s: &SolverState, _p: &Problem<L>) {
        self.hooks.message(&format!(
            "increment {}: attempt failed (cut {}, variant {}, step {:.3e}): {}",
            f.increment, f.cut, f.variant, f.size, f.error
        ));
    }

    fn on_increment(&mut self, r: &IncrementRecord, _s: &SolverState, p: &Problem<L>) {
        if self.error.is_some() {
            return;
        }
        let model = &p.sys.model;
        let (u, f) = (p.full_displacements(), p.full_forces());
        self.fields.update(model, u, p.histories());
        if r.load > self.peak.0 {
            self.peak = (r.load, r.control);
        }
        let mut v = measure_values(self.setup, r.increment, r.lambda, r.load, r.control, u, f);
        v.extend([
            r.iterations as f64,
            r.norms.residual,
            r.switched as f64,
            self.fields.total_dissipated(),
            r.times.factorizations as f64,
            r.times.solves as f64,
            r.times.krylov_iterations as f64,
        ]);
        let res = self.outputs.row(v).and_then(|_| {
            self.outputs
                .snapshot(r.increment, r.lambda, &model.tess, u, &self.fields, false)
        });
        if let Err(e) = res {
            self.error = Some(e);
        }
        self.hooks
            .increment(r.increment, r.lambda, r.control, r.load);
    }
}

/// Runs the setup with law `law` statically.
pub fn run<L: FacetLaw + 'static>(
    setup: &Setup,
    law: L,
    out: &Path,
    hooks: &mut dyn Hooks,
) -> Result<Summary, RunError> {
    let s = &setup.scene.solver;
    let Begun {
        model,
        mut summary,
        mut outputs,
        start: t_start,
    } = begin(
        setup,
        law,
        out,
        &[
            "iterations",
            "residual",
            "switched",
            "dissipated",
            "factorizations",
            "solves",
            "krylov_iterations",
        ],
    )?;
    let fail = |summary: &mut Summary, outputs: &mut Outputs, reason: String| {
        fail_early(setup, summary, outputs, t_start, reason)
    };
    let mut sys =
        System::new(model, setup.dofs.clone()).map_err(|e| RunError::Model(e.to_string()))?;
    sys.set_load_reduced(&setup.load)
        .map_err(|e| RunError::Model(e.to_string()))?;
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
    let termination = |t: f64| Termination {
        target_control: Some(t),
        max_increments: s.max_increments.unwrap_or(2000),
        load_drop: s.load_drop,
    };
    let fields = FacetFields::new(&p.sys.model);
    let mut obs = RunObserver::<L> {
        setup,
        outputs,
        fields,
        hooks,
        error: None,
        peak: (f64::NEG_INFINITY, 0.0),
        _law: std::marker::PhantomData,
    };
    obs.hooks.started(s.stepper.name(), target);
    let mut reports: Vec<RunReport> = Vec::new();
    match s.stepper {
        StepperName::ArcLength => {
            let mut stepper = ArcLength::new(ArcLengthOptions {
                initial: InitialStep::LoadFactor(dlambda0),
                max_ratio,
                tangent: tangent(s),
                convergence: convergence(s),
                path_switch: path_switch(s),
                sign_rule: match s.sign_rule.unwrap_or_default() {
                    SignRuleName::CollaborativeSecant => SignRule::default(),
                    SignRuleName::Collaborative => SignRule::collaborative(),
                    SignRuleName::Determinant => SignRule::DeterminantSign,
                    SignRuleName::Secant => SignRule::SecantPath,
                },
                ..Default::default()
            });
            let driver = Driver::new(DriverOptions {
                termination: termination(target),
                ..Default::default()
            });
            reports.push(driver.run(&mut p, &mut stepper, &mut state, &mut [&mut obs]));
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
            let mut goals = vec![target];
            goals.extend(&setup.tables.loading.cycles);
            for (k, &goal) in goals.iter().enumerate() {
                if k > 0 {
                    // Reverse when the goal lies behind the current control.
                    let ahead = (goal - state.measures.control) * rate * state.size.signum();
                    if ahead < 0.0 {
                        state.size = -state.size;
                    }
                }
                let driver = Driver::new(DriverOptions {
                    termination: termination(goal),
                    ..Default::default()
                });
                let rep = driver.run(&mut p, &mut stepper, &mut state, &mut [&mut obs]);
                let stop = rep.stop.clone();
                reports.push(rep);
                if !matches!(stop, StopReason::TargetReached) {
                    break;
                }
            }
        }
    }
    let RunObserver {
        outputs: mut out_files,
        fields,
        error,
        peak,
        ..
    } = obs;
    if let Some(e) = error {
        return Err(e);
    }
    for r in &reports {
        summary.increments += r.increments;
        summary.iterations += r.iterations;
        summary.cutbacks += r.cutbacks;
        let w = &mut summary.wall_seconds;
        w.residual += r.times.residual;
        w.jacobian += r.times.jacobian;
        w.factorization += r.times.factorization;
        w.solve += r.times.solve;
        w.commit += r.times.commit;
    }
    let last = reports.last().expect("at least one segment ran");
    summary.peak_load = peak.0.max(0.0);
    summary.peak_control = peak.1;
    summary.final_control = last.last.control;
    summary.dissipated = fields.total_dissipated();
    let (status, reason) = match &last.stop {
        StopReason::TargetReached => (Status::Completed, None),
        StopReason::LoadDropped { load, peak } => (
            Status::Stopped,
            Some(format!(
                "the load fell to {load:.4e} N, below load_drop × the peak {peak:.4e} N"
            )),
        ),
        StopReason::MaxIncrements => (
            Status::Stopped,
            Some(format!(
                "max_increments = {} reached before the target",
                s.max_increments.unwrap_or(2000)
            )),
        ),
        StopReason::Failed(e) => (Status::Failed, Some(e.to_string())),
    };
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
