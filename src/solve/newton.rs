//! Displacement (load-factor) control with Newton iterations (spec §5.8).
//!
//! Each increment prescribes $\Delta\lambda$ (for displacement-pattern loading: the boundary moves by
//! $\Delta\lambda\,\hat u_p$; for force loading this is load control) and solves $R(u,\lambda+\Delta\lambda)=0$ for
//! $u$. Predictor on the tangent of the committed state:
//! $\Delta u_1=\Delta\lambda\,\delta\bar u+\delta u_R$ with $\delta\bar u=K_T^{-1}\hat q$, $\delta u_R=-K_T^{-1}R_0$ — the
//! spec's first-iteration right-hand side $-R-K_{fp}\Delta u_p$ (plus $q\Delta\lambda$ for force loading).
//! Corrections $K_T\delta u=-R$ with the [`TangentPolicy`] (full or modified Newton) and the tests of
//! [`Convergence`].
//!
//! Displacement control is cheap and robust until a limit or snap-back point of the prescribed
//! quantity: beyond it there is no equilibrium near the current state at the next prescribed
//! value. The attempt then fails (no convergence, divergence, or — if Newton wanders off to a
//! distant branch — the *jump guard*: a converged increment with
//! $\|\Delta u\|_W>f_{jump}\|\Delta u_1\|_W$, default $f_{jump}=10$, is rejected, because along a
//! continuous path the converged increment tends to its tangent predictor as the step shrinks).
//! After the driver's cut-backs the run stops with [`SolveError::NoEquilibrium`] naming the
//! prescribed load factor that could not be reached — never a wrong answer.
//!
//! The step is signed (a negative $\Delta\lambda$ unloads, for prescribed cycles) and adapts like the
//! arc length: $|\Delta\lambda_{k+1}|=|\Delta\lambda_k|\min(g_{max},(N_d/N_k)^{1/2})$ clamped to
//! $[r_{min},r_{max}]|\Delta\lambda_0|$ (`adaptive = false`: constant). Path switch as in
//! [`super::arc_length`] (options A and B).

use super::arc_length::PathSwitch;
use super::convergence::{Convergence, DivergenceMonitor, IterationNorms, trial_residual};
use super::driver::{StepReport, Stepper};
use super::observe::{PhaseTimes, timed};
use super::problem::StaticProblem;
use super::state::SolverState;
use super::tangent::{Tangent, TangentPolicy};
use super::{Failure, SolveError, energy_scale, norm2, wdot};

/// Displacement-control options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplacementControlOptions {
    /// First $\Delta\lambda$ (signed).
    pub dlambda: f64,
    /// Adapt $|\Delta\lambda|$ to the iteration count.
    pub adaptive: bool,
    /// $|\Delta\lambda_{min}|/|\Delta\lambda_0|$.
    pub min_ratio: f64,
    /// $|\Delta\lambda_{max}|/|\Delta\lambda_0|$.
    pub max_ratio: f64,
    pub desired_iterations: usize,
    pub max_growth: f64,
    pub tangent: TangentPolicy,
    pub convergence: Convergence,
    pub path_switch: PathSwitch,
    /// Jump guard factor $f_{jump}$ (`None`: off).
    pub jump_factor: Option<f64>,
    /// A load factor the steps land on instead of passing it (a target or the turn of a cycle):
    /// an increment that would step over it is shortened to end on it exactly. The driver's
    /// adaptive size is not changed by the shortening.
    pub lambda_stop: Option<f64>,
    /// An increment that would end short of `lambda_stop` by at most this fraction of its length
    /// takes the rest too (at most that much longer than the driver asked), instead of leaving a
    /// remainder step orders of magnitude below the others. 0 (the default): only a step over the
    /// stop is changed. Implicit dynamics sets it ([`super::implicit::LANDING_SLACK`]).
    pub landing_slack: f64,
}

impl Default for DisplacementControlOptions {
    fn default() -> Self {
        Self {
            dlambda: 0.01,
            adaptive: true,
            min_ratio: 1.0 / 4096.0,
            max_ratio: 4.0,
            desired_iterations: 6,
            max_growth: 2.0,
            tangent: TangentPolicy::Full,
            convergence: Convergence::default(),
            path_switch: PathSwitch::A,
            jump_factor: Some(10.0),
            lambda_stop: None,
            landing_slack: 0.0,
        }
    }
}

/// The displacement-control stepper. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct DisplacementControl {
    pub options: DisplacementControlOptions,
    d0: f64,
    w: Vec<f64>,
    tan: Tangent,
    du: Vec<f64>,
    ut: Vec<f64>,
    r: Vec<f64>,
    corr: Vec<f64>,
    reactions: Vec<f64>,
}

impl DisplacementControl {
    pub fn new(options: DisplacementControlOptions) -> Self {
        Self {
            options,
            ..Self::default()
        }
    }

    /// Newton iterations at fixed $\lambda_t$ from the current $\Delta u$.
    fn iterate<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &SolverState,
        lt: f64,
        times: &mut PhaseTimes,
        k: usize,
        e0: f64,
        mut refresh: bool,
    ) -> Result<(usize, IterationNorms), SolveError> {
        let conv = self.options.convergence;
        let mut mon = DivergenceMonitor::default();
        let mut r_prev = None;
        let mut rn = 0.0;
        for it in 1..=conv.max_iterations {
            rn = trial_residual(
                p,
                &st.u,
                &self.du,
                lt,
                &mut self.ut,
                &mut self.r,
                times,
                &mut mon,
                &conv,
                (k, it),
            )?;
            let scale = conv.residual_scale(lt.abs() * norm2(&self.tan.qhat), p.reaction_norm());
            let res_ok = conv.residual_ok(rn, scale);
            if !res_ok && (refresh || self.tan.wants_refresh(rn, r_prev)) {
                self.tan.refresh(p, &self.ut, lt, times, k, it)?;
                refresh = false;
            }
            for (c, r) in self.corr.iter_mut().zip(&self.r) {
                *c = -r;
            }
            self.tan.solve(p, Some(&mut self.corr), times)?;
            let norms =
                IterationNorms::of_iteration(rn, scale, &self.w, &self.corr, &self.du, &self.r, e0);
            if res_ok && conv.correction_ok(&norms) {
                return Ok((it, norms));
            }
            for i in 0..self.du.len() {
                self.du[i] += self.corr[i];
            }
            self.tan.uses += 1;
            r_prev = Some(rn);
        }
        Err(SolveError::NotConverged {
            increment: k,
            iterations: conv.max_iterations,
            residual: rn,
            reason: Failure::MaxIterations,
        })
    }
}

impl DisplacementControl {
    /// The step an attempt of size `dlambda` from `lambda` takes and the load factor it ends
    /// at: shortened to land on `lambda_stop` exactly instead of stepping over it, or lengthened
    /// onto it when it would end short of it by at most `landing_slack` of its length.
    pub fn landing_step(&self, lambda: f64, dlambda: f64) -> (f64, f64) {
        match self.options.lambda_stop {
            Some(l)
                if (l - lambda) * dlambda > 0.0
                    && (lambda + dlambda - l) * dlambda
                        > -self.options.landing_slack * dlambda * dlambda =>
            {
                (l - lambda, l)
            }
            _ => (dlambda, lambda + dlambda),
        }
    }
}

impl<P: StaticProblem> Stepper<P> for DisplacementControl {
    fn name(&self) -> &'static str {
        "displacement-control"
    }

    fn validate(&self) -> Result<(), SolveError> {
        let o = &self.options;
        let bad = |name, value: f64, reason| {
            Err(SolveError::BadOption {
                name,
                value,
                reason,
            })
        };
        if !(o.dlambda != 0.0 && o.dlambda.is_finite()) {
            return bad("dlambda", o.dlambda, "must be finite and nonzero");
        }
        if !(o.min_ratio > 0.0 && o.min_ratio <= 1.0) {
            return bad("min_ratio", o.min_ratio, "must be in (0, 1]");
        }
        if !(o.max_ratio >= 1.0 && o.max_ratio.is_finite()) {
            return bad("max_ratio", o.max_ratio, "must be finite and >= 1");
        }
        if o.desired_iterations == 0 {
            return bad("desired_iterations", 0.0, "must be >= 1");
        }
        if !(o.max_growth >= 1.0 && o.max_growth.is_finite()) {
            return bad("max_growth", o.max_growth, "must be finite and >= 1");
        }
        if let Some(f) = o.jump_factor
            && (f.is_nan() || f <= 1.0)
        {
            return bad("jump_factor", f, "must be > 1");
        }
        if let PathSwitch::B { max_passes: 0 } = o.path_switch {
            return bad("path_switch.max_passes", 0.0, "must be >= 1");
        }
        if !(0.0..1.0).contains(&o.landing_slack) {
            return bad("landing_slack", o.landing_slack, "must be in [0, 1)");
        }
        o.tangent.validate()?;
        o.convergence.validate()
    }

    fn prepare(&mut self, p: &P) {
        let n = p.n_unknowns();
        self.w.clear();
        self.w.extend_from_slice(p.weights());
        self.tan.prepare(n, self.options.tangent);
        for v in [&mut self.du, &mut self.ut, &mut self.r, &mut self.corr] {
            v.clear();
            v.resize(n, 0.0);
        }
    }

    fn initial_size(
        &mut self,
        _p: &mut P,
        _st: &SolverState,
        _times: &mut PhaseTimes,
    ) -> Result<f64, SolveError> {
        self.d0 = self.options.dlambda.abs();
        Ok(self.options.dlambda)
    }

    fn attempt(
        &mut self,
        p: &mut P,
        st: &mut SolverState,
        dlambda: f64,
        _variant: usize,
        times: &mut PhaseTimes,
    ) -> Result<StepReport, SolveError> {
        if self.d0 == 0.0 {
            self.d0 = dlambda.abs();
        }
        let (dlambda, lt) = self.landing_step(st.lambda, dlambda);
        let k = st.increment + 1;
        self.tan.refresh(p, &st.u, st.lambda, times, k, 0)?;
        let has_r0 = st.residual.iter().any(|&x| x != 0.0);
        for (c, r) in self.corr.iter_mut().zip(&st.residual) {
            *c = -r;
        }
        if has_r0 {
            self.tan.solve(p, Some(&mut self.corr), times)?;
        }
        for i in 0..self.du.len() {
            self.du[i] = dlambda * self.tan.du_bar[i] + self.corr[i];
        }
        let predictor = wdot(&self.w, &self.du, &self.du).sqrt();
        let e0 = energy_scale(&self.du, &self.tan.qhat, &st.residual, dlambda);
        self.tan.uses = 1;
        let (mut iterations, mut norms) = self.iterate(p, st, lt, times, k, e0, false)?;
        let jump = |du: &[f64], w: &[f64]| {
            self.options
                .jump_factor
                .is_some_and(|f| wdot(w, du, du).sqrt() > f * predictor)
        };
        if jump(&self.du, &self.w) {
            return Err(SolveError::NotConverged {
                increment: k,
                iterations,
                residual: norms.residual,
                reason: Failure::Jump,
            });
        }
        let mut switched = 0;
        let mut passes = 1;
        if let PathSwitch::B { max_passes } = self.options.path_switch {
            // Option B: re-solve the increment with the new flags until no flag changes.
            loop {
                let s = timed(&mut times.commit, &mut times.commits, || {
                    p.adopt_flags(&self.ut, lt)
                })?;
                switched += s;
                if s == 0 || passes > max_passes {
                    break;
                }
                let (it, n) = self.iterate(p, st, lt, times, k, e0, true)?;
                iterations += it;
                norms = n;
                passes += 1;
            }
        }
        let measures = p.measures();
        p.reactions_into(&mut self.reactions);
        switched += timed(&mut times.commit, &mut times.commits, || {
            p.commit(&self.ut, lt)
        })?;
        st.u.copy_from_slice(&self.ut);
        st.lambda = lt;
        st.last_du.copy_from_slice(&self.du);
        st.last_dlambda = dlambda;
        st.increment = k;
        st.measures = measures;
        timed(&mut times.residual, &mut times.residuals, || {
            st.evaluate_residual(p)
        })?;
        Ok(StepReport {
            iterations,
            dlambda,
            norms,
            switched,
            switch_passes: passes,
            sign: None,
            measures,
            reactions: self.reactions.clone(),
            dissipated: None,
        })
    }

    fn next_size(&self, dlambda: f64, iterations: usize) -> f64 {
        let o = &self.options;
        if !o.adaptive {
            return dlambda;
        }
        let g = (o.desired_iterations as f64 / iterations.max(1) as f64).sqrt();
        let mag = (dlambda.abs() * g.min(o.max_growth))
            .clamp(self.d0 * o.min_ratio, self.d0 * o.max_ratio);
        mag.copysign(dlambda)
    }

    fn min_size(&self) -> f64 {
        self.d0 * self.options.min_ratio
    }

    /// One word: the reference $|\Delta\lambda_0|$ of the step-size clamps.
    fn state_words(&self, out: &mut Vec<f64>) {
        out.push(self.d0);
    }

    fn restore_state_words(&mut self, w: &[f64]) -> Result<(), SolveError> {
        match w {
            [d0] => {
                self.d0 = *d0;
                Ok(())
            }
            _ => Err(SolveError::Problem {
                reason: format!("displacement-control state: {} words, expected 1", w.len()),
            }),
        }
    }

    fn exhausted(&self, st: &SolverState, last_size: f64, last: SolveError) -> SolveError {
        SolveError::NoEquilibrium {
            increment: st.increment + 1,
            at_control: st.lambda + last_size,
            last_converged: st.lambda,
            cause: Box::new(last),
        }
    }
}
