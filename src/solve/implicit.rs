//! Implicit dynamics: the Newmark family on the static machinery (an extension beyond the talk;
//! see "Why" below).
//!
//! Equations of motion of the unknowns $u$ (reduced DOFs, [`StaticProblem`]'s vectors), with the
//! prescribed pattern moving at a constant rate $\dot\lambda$, $\lambda(t)=\dot\lambda\,t$ (so
//! $\ddot\lambda=0$: the pattern adds no inertial force to the unknowns' equations):
//! $$M_r\ddot u+\zeta\big(M_r\dot u+\dot\lambda\,\hat m\big)+R(u,\lambda)=0,$$
//! with $R$ the static residual, $M_r=T^TMT$ the reduced mass and $\hat m=T^TM\hat u$
//! (`dynamics::mass`, as in the explicit solver), and $C=\zeta M$ mass-proportional damping of the
//! absolute velocity (`[solver] damping`, the explicit solver's ζ). With
//! $z=M_r^{-1}\hat m$ ([`Inertial::pattern_drag`]) the damping force is $\zeta M_r(\dot u+\dot\lambda z)$.
//!
//! Newmark (β, γ) over a step $\Delta t=\Delta\lambda/\dot\lambda$:
//! $$\tilde u=u_n+\Delta t\,v_n+\Delta t^2(\tfrac12-\beta)a_n,\qquad \tilde v=v_n+\Delta t(1-\gamma)a_n,$$
//! $$a_{n+1}=\frac{u_{n+1}-\tilde u}{\beta\Delta t^2},\qquad v_{n+1}=\tilde v+\gamma\Delta t\,a_{n+1}.$$
//! Inserted in the equation of motion, $u_{n+1}$ solves the *static-like* problem
//! $$R(u,\lambda_{n+1})+M_r\big(k\,(u-\tilde u)+b\big)=0,\qquad
//! k=\frac{1+\zeta\gamma\Delta t}{\beta\Delta t^2},\quad b=\zeta(\tilde v+\dot\lambda z),$$
//! whose tangent is $K_T+kM_r$. The problem adds these terms ([`Inertial::set_inertia`]); the
//! increment itself is one [`DisplacementControl`] attempt (its predictor, Newton iterations,
//! convergence tests, jump guard and path switch at the converged point). The driver's cut-backs
//! halve $\Delta\lambda$ and so $\Delta t$; the step adapts to the iteration count like the static
//! one. The velocity and acceleration are the stepper's state (they are its
//! [`Stepper::state_words`], so checkpoints resume exactly).
//!
//! Parameters: $\gamma\in[\tfrac12,1]$ (`[solver] newmark_gamma`) with $\beta=(\gamma+\tfrac12)^2/4$,
//! unconditionally stable for linear systems. The default $\gamma=\tfrac12$ is the trapezoidal
//! rule: second order, no numerical dissipation, like the explicit central differences it is
//! compared with. $\gamma>\tfrac12$ damps the high frequencies (first order), which also damps
//! the fast motion of a failing specimen: on the bonded quick cube at 9.5 mm/s, $\gamma=0.6$ kept
//! the load rising to 30.9 kN at 0.06 mm where $\gamma=\tfrac12$ peaks at 25.2–25.4 kN at
//! 0.041 mm and softens, and the explicit solver peaks at 22.9 kN at 0.036 mm
//! (`docs/hard-cases.md`).
//!
//! Start: the unknowns move with the elastic quasi-static rate $v_0=\dot\lambda\,K_0^{-1}\hat q$
//! (computed with the initial tangent in [`Stepper::initial_size`]) and
//! $a_0=-\zeta(v_0+\dot\lambda z)-M_r^{-1}R_0$, the acceleration the equation of motion gives there
//! ($R_0$ the initial out-of-balance, zero unless supports prescribe values; without damping
//! $a_0=-M_r^{-1}R_0$): the run starts without the impact a platen suddenly moving at $\dot\lambda$
//! against a specimen at rest would give.
//!
//! What the outputs measure: the load is the problem's static one (the reaction $f_{int}$ on the
//! prescribed pattern), without the inertial and damping forces of the prescribed DOFs' own
//! masses; [`Inertial::kinetic_energy`] counts the unknowns' motion $\tfrac12v^TM_rv$ only. The
//! explicit solver's load and kinetic energy include both, so at the same velocity the two differ by
//! these terms (small in quasi-static loading: the platen masses move at constant speed).
//!
//! After a run the problem keeps the last step's inertial terms; `set_inertia(0.0, ..)` switches
//! them off before static use.
//!
//! Why. A static stepper follows a sequence of equilibria; where facets soften faster than their
//! surroundings can unload (local snap-backs, `docs/hard-cases.md`), there is no equilibrium near
//! the last one at the next value of any global control, and the static run stops. With inertia
//! the step has a solution for $\Delta t$ small enough ($kM_r$ dominates the negative
//! stiffness; the cut-backs reached it in every case measured), and the local snap-back becomes
//! what it physically is: a fast event whose kinetic energy the cracking, the damping and (for
//! $\gamma>\tfrac12$) the integrator dissipate. At low $\dot\lambda$ the response tends to the
//! quasi-static one (checked against displacement control in `tests/implicit_dynamics.rs`).
//! Implicit solvers are among those the 2026 multi-code LDPM comparison benchmarks (spec §9); the
//! talk itself compares its static solver with the explicit one only.

use super::driver::{StepReport, Stepper};
use super::newton::DisplacementControl;
use super::observe::PhaseTimes;
use super::problem::StaticProblem;
use super::state::SolverState;
use super::{SolveError, check_finite};

/// A static problem that can add the inertial terms of one implicit time step.
pub trait Inertial: StaticProblem {
    /// From now on, the residual is $R(u,\lambda)+M_r(k(u-\tilde u)+b)$ and the assembled tangent
    /// $K_T+kM_r$. `k = 0` switches the terms off.
    fn set_inertia(&mut self, k: f64, u_tilde: &[f64], b: &[f64]) -> Result<(), SolveError>;

    /// $y=M_rx$. Allocation-free.
    fn mass_mul(&self, x: &[f64], y: &mut [f64]);

    /// $x=M_r^{-1}f$. Allocation-free.
    fn mass_solve(&self, f: &[f64], x: &mut [f64]);

    /// $z=M_r^{-1}T^TM\hat u$: with it the damping force of the absolute motion on the unknowns
    /// is $\zeta M_r(v+\dot\lambda z)$ (zero where the pattern moves no mass the unknowns share).
    fn pattern_drag(&self) -> &[f64];

    /// Records the committed velocity of the unknowns (for [`Inertial::kinetic_energy`] and the
    /// outputs).
    fn set_velocity(&mut self, v: &[f64]);

    /// $\tfrac12v^TM_rv$ of the last recorded velocity.
    fn kinetic_energy(&self) -> f64;
}

/// Options of the implicit stepper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewmarkOptions {
    /// γ ≥ 1/2; β = (γ + 1/2)²/4.
    pub gamma: f64,
    /// Rate of the load factor, $\dot\lambda$ per second (nonzero; its sign is the loading
    /// direction and must match the steps').
    pub lambda_rate: f64,
    /// Mass-proportional damping ζ (1/s), ≥ 0.
    pub damping: f64,
}

impl NewmarkOptions {
    /// β of the unconditionally stable member for this γ.
    pub fn beta(&self) -> f64 {
        let g = self.gamma + 0.5;
        0.25 * g * g
    }
}

/// The implicit-dynamics stepper. See the module documentation.
#[derive(Clone, Debug)]
pub struct ImplicitDynamics {
    pub options: NewmarkOptions,
    /// The increment solver (its `dlambda` is the first step).
    pub inner: DisplacementControl,
    v: Vec<f64>,
    a: Vec<f64>,
    u_tilde: Vec<f64>,
    v_tilde: Vec<f64>,
    b: Vec<f64>,
    /// $z$ of [`Inertial::pattern_drag`], read at `prepare`.
    drag: Vec<f64>,
    /// Whether `v` holds the state (set by `initial_size` or a restore).
    started: bool,
}

impl ImplicitDynamics {
    /// The stepper; the inner stepper's `landing_slack` is raised to at least
    /// [`LANDING_SLACK`].
    pub fn new(options: NewmarkOptions, mut inner: DisplacementControl) -> Self {
        let slack = &mut inner.options.landing_slack;
        *slack = slack.max(LANDING_SLACK);
        Self {
            options,
            inner,
            v: Vec::new(),
            a: Vec::new(),
            u_tilde: Vec::new(),
            v_tilde: Vec::new(),
            b: Vec::new(),
            drag: Vec::new(),
            started: false,
        }
    }

    /// Committed velocity of the unknowns.
    pub fn velocity(&self) -> &[f64] {
        &self.v
    }

    /// Committed acceleration of the unknowns.
    pub fn acceleration(&self) -> &[f64] {
        &self.a
    }

    /// Time of load factor `lambda`: $t=\lambda/\dot\lambda$.
    pub fn time_of(&self, lambda: f64) -> f64 {
        lambda / self.options.lambda_rate
    }
}

/// Largest remainder to the stop, as a fraction of the step, that a time step absorbs (the
/// inner stepper's `landing_slack`, [`DisplacementControl::landing_step`]): otherwise the next
/// step would be that remainder, a time step orders of magnitude below the others, whose
/// acceleration $(u-\tilde u)/(\beta\Delta t^2)$ is mostly rounding. A step is then at most 1 %
/// longer than the driver asked for.
pub const LANDING_SLACK: f64 = 0.01;

impl<P: Inertial> Stepper<P> for ImplicitDynamics {
    fn name(&self) -> &'static str {
        "implicit"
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
        if !(o.gamma.is_finite() && (0.5..=1.0).contains(&o.gamma)) {
            return bad("newmark_gamma", o.gamma, "must be in [0.5, 1]");
        }
        if !(o.lambda_rate.is_finite() && o.lambda_rate != 0.0) {
            return bad("lambda_rate", o.lambda_rate, "must be finite and nonzero");
        }
        if !(o.damping.is_finite() && o.damping >= 0.0) {
            return bad("damping", o.damping, "must be finite and >= 0");
        }
        if self.inner.options.dlambda * o.lambda_rate <= 0.0 {
            return bad(
                "dlambda",
                self.inner.options.dlambda,
                "must move the load factor in the direction of its rate (time runs forward)",
            );
        }
        <DisplacementControl as Stepper<P>>::validate(&self.inner)
    }

    fn prepare(&mut self, p: &P) {
        <DisplacementControl as Stepper<P>>::prepare(&mut self.inner, p);
        let n = p.n_unknowns();
        for v in [&mut self.u_tilde, &mut self.v_tilde, &mut self.b] {
            v.resize(n, 0.0);
        }
        // A restored state keeps its length (checked at the first attempt).
        if !self.started {
            self.v.resize(n, 0.0);
            self.a.resize(n, 0.0);
        }
        self.drag.clear();
        self.drag.extend_from_slice(p.pattern_drag());
    }

    /// The inner first step, and the quasi-static start $v_0=\dot\lambda K_0^{-1}\hat q$,
    /// $a_0=-\zeta v_0$.
    fn initial_size(
        &mut self,
        p: &mut P,
        state: &SolverState,
        times: &mut PhaseTimes,
    ) -> Result<f64, SolveError> {
        p.set_inertia(0.0, &self.u_tilde, &self.b)?;
        p.assemble(&state.u, state.lambda)?;
        p.factorize()?;
        self.v.copy_from_slice(p.reference_load());
        p.solve_in_place(&mut self.v)?;
        for v in &mut self.v {
            *v *= self.options.lambda_rate;
        }
        check_finite("initial velocity", &self.v)?;
        // The acceleration the equation of motion gives at the start:
        // M_r a_0 = −R_0 − ζ M_r (v_0 + λ̇ z).
        p.mass_solve(&state.residual, &mut self.a);
        let (zeta, rate) = (self.options.damping, self.options.lambda_rate);
        for i in 0..self.a.len() {
            self.a[i] = -self.a[i] - zeta * (self.v[i] + rate * self.drag[i]);
        }
        check_finite("initial acceleration", &self.a)?;
        self.started = true;
        p.set_velocity(&self.v);
        self.inner.initial_size(p, state, times)
    }

    fn attempt(
        &mut self,
        p: &mut P,
        state: &mut SolverState,
        size: f64,
        variant: usize,
        times: &mut PhaseTimes,
    ) -> Result<StepReport, SolveError> {
        if !self.started {
            return Err(SolveError::Problem {
                reason: "implicit dynamics: no initial velocity (initial_size was not run and \
                         no checkpoint restored one)"
                    .into(),
            });
        }
        if self.v.len() != state.u.len() || self.drag.len() != state.u.len() {
            return Err(SolveError::Problem {
                reason: format!(
                    "implicit dynamics: a velocity of {} entries for {} unknowns",
                    self.v.len(),
                    state.u.len()
                ),
            });
        }
        let o = self.options;
        // The step the inner attempt will take (it may shorten or lengthen it onto its stop).
        let (dlambda, _) = self.inner.landing_step(state.lambda, size);
        let dt = dlambda / o.lambda_rate;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SolveError::Problem {
                reason: format!(
                    "implicit dynamics: the step Δλ = {dlambda:e} gives the time step {dt:e} \
                     (must be > 0: the load factor moves with its rate)"
                ),
            });
        }
        let beta = o.beta();
        let k = (1.0 + o.damping * o.gamma * dt) / (beta * dt * dt);
        for i in 0..self.v.len() {
            self.u_tilde[i] = state.u[i] + dt * self.v[i] + dt * dt * (0.5 - beta) * self.a[i];
            self.v_tilde[i] = self.v[i] + dt * (1.0 - o.gamma) * self.a[i];
            self.b[i] = o.damping * (self.v_tilde[i] + o.lambda_rate * self.drag[i]);
        }
        p.set_inertia(k, &self.u_tilde, &self.b)?;
        // The predictor's out-of-balance at the start of the step includes the inertial terms.
        state.evaluate_residual(p)?;
        let report = self.inner.attempt(p, state, size, variant, times)?;
        // The new acceleration into `b` and velocity into `v_tilde` (scratch by now), committed
        // only when finite.
        for i in 0..self.v.len() {
            let a = (state.u[i] - self.u_tilde[i]) / (beta * dt * dt);
            self.b[i] = a;
            self.v_tilde[i] += o.gamma * dt * a;
        }
        check_finite("acceleration", &self.b)?;
        check_finite("velocity", &self.v_tilde)?;
        self.a.copy_from_slice(&self.b);
        self.v.copy_from_slice(&self.v_tilde);
        p.set_velocity(&self.v);
        Ok(report)
    }

    fn next_size(&self, size: f64, iterations: usize) -> f64 {
        <DisplacementControl as Stepper<P>>::next_size(&self.inner, size, iterations)
    }

    fn min_size(&self) -> f64 {
        <DisplacementControl as Stepper<P>>::min_size(&self.inner)
    }

    /// The smallest time step failed: [`SolveError::NoTimeStep`] with that step in seconds (a
    /// dynamic step has no "next prescribed load factor" without a solution, only a step too long
    /// for Newton).
    fn exhausted(&self, state: &SolverState, last_size: f64, last: SolveError) -> SolveError {
        // the step that attempt took, landing included
        let (dlambda, _) = self.inner.landing_step(state.lambda, last_size);
        SolveError::NoTimeStep {
            increment: state.increment + 1,
            time_step: dlambda / self.options.lambda_rate,
            time: self.time_of(state.lambda),
            cause: Box::new(last),
        }
    }

    /// The inner stepper's words, then $v$ and $a$.
    fn state_words(&self, out: &mut Vec<f64>) {
        let mut inner = Vec::new();
        <DisplacementControl as Stepper<P>>::state_words(&self.inner, &mut inner);
        out.push(inner.len() as f64);
        out.extend(inner);
        out.extend(&self.v);
        out.extend(&self.a);
    }

    /// Also before [`Stepper::prepare`]: the vectors take their length from the words.
    fn restore_state_words(&mut self, w: &[f64]) -> Result<(), SolveError> {
        let bad = |why: String| SolveError::Problem {
            reason: format!("implicit stepper state: {why}"),
        };
        let ni = *w
            .first()
            .filter(|x| x.fract() == 0.0 && **x >= 0.0 && **x < w.len() as f64)
            .ok_or_else(|| bad("no inner word count".into()))? as usize;
        let rest = w.len() - 1 - ni;
        let n = rest / 2;
        if rest % 2 != 0 || (!self.u_tilde.is_empty() && n != self.u_tilde.len()) {
            return Err(bad(format!(
                "{rest} words of velocity and acceleration, expected {} (two of the problem's \
                 unknowns)",
                2 * self.u_tilde.len()
            )));
        }
        self.v.resize(n, 0.0);
        self.a.resize(n, 0.0);
        <DisplacementControl as Stepper<P>>::restore_state_words(&mut self.inner, &w[1..1 + ni])?;
        self.v.copy_from_slice(&w[1 + ni..1 + ni + n]);
        self.a.copy_from_slice(&w[1 + ni + n..]);
        self.started = true;
        Ok(())
    }
}
