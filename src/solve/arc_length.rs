//! Arc-length stepper (spec §5.2–5.7, §4.3).
//!
//! **Bordered solve** (§5.2), one factorization of $K_T$ per iteration:
//! $K_T\delta u_R=-R$, $K_T\delta\bar u=\hat q$, $\delta u=\delta u_R+\delta\lambda\,\delta\bar u$.
//!
//! **Constraint** (§5.3) and **corrector** (§5.5): see [`super::constraint`].
//!
//! **Predictor** (§5.4): at the committed state, $\delta\lambda_1=s\,\Delta l/\sqrt{a_1}$,
//! $a_1=\delta\bar u^TW\delta\bar u+\psi^2\hat q^T\hat q$, $\Delta u=\delta\lambda_1\delta\bar u$; the sign $s$ comes from
//! the [`SignRule`] (collaborative by default). If the committed state carries an out-of-balance
//! $R_0$ (path switch, option A, or the convergence tolerance), $\delta u_{R0}=-K_T^{-1}R_0$ is added to the
//! predictor, $\Delta u=\delta u_{R0}+\delta\lambda_1\delta\bar u$, and by default (`recentre`) the constraint is
//! centred on the linearly equilibrated point $u_c+\delta u_{R0}$:
//! $(\Delta u-\delta u_{R0})^TW(\Delta u-\delta u_{R0})+\psi^2\Delta\lambda^2\hat q^T\hat q=\Delta l^2$. Reason: after a path
//! switch in which many facets change branch (typically at the peak), $\|\delta u_{R0}\|_W$ can exceed
//! $\Delta l$; the constraint centred on $u_c$ then has no real root and cutting $\Delta l$ makes it
//! worse, so the run dies although equilibrium is one Newton step away. Centred, the predictor
//! always satisfies the constraint and the whole $\Delta l$ is spent along the path. Without
//! `recentre`, $\delta\lambda_1$ is the root of sign $s$ of $a_1x^2+2\,\delta\bar u^TW\delta u_{R0}\,x+\delta u_{R0}^TW\delta u_{R0}-\Delta l^2=0$
//! (spec §5.4; the simple formula if that root does not exist). A large carried out-of-balance is
//! first removed at fixed λ: see [`recentre`].
//!
//! **No retrace**: a converged increment that turns back onto the traced path is rejected
//! ([`ReversalCheck`](super::ReversalCheck), see [`super::constraint`]).
//!
//! **Convergence** (§5.6): [`Convergence`](super::Convergence). **Step size** (§5.7):
//! $\Delta l_{k+1}=\Delta l_k\min\big(g_{max},(N_d/N_k)^{1/2}\big)$ with $N_d=6$ desired iterations and the
//! growth cap $g_{max}=2$, clamped to $[r_{min},r_{max}]\,\Delta l_0$; the first $\Delta l$ is given or comes
//! from a load-factor step on the initial tangent ([`InitialStep`]).
//!
//! **Path switch** (§4.3): after convergence the problem commits (flags switch); with
//! [`PathSwitch::A`] (the spec's default) the out-of-balance is carried into the next increment; with
//! [`PathSwitch::B`] the committed histories first take the new branch flags
//! ([`StaticProblem::adopt_flags`]) and the same increment is re-solved from the same start (same
//! constraint, fresh tangent, warm start from the converged increment) until no flag changes, at
//! most `max_passes` re-solves, and only then committed. **Default here: B** (a deviation from the
//! spec's default A, on evidence): in the 216-node tension test (`tests/solve_lattice.rs`) about
//! 1600 facets switch in one increment past the peak; with A the out-of-balance left at the
//! committed point has no equilibrium nearby at fixed λ, neither the linearly nor the nonlinearly
//! re-centred constraint has a real root, and the run stops at increment 12 after all cut-backs;
//! with B, which removes the out-of-balance on the arc-length constraint with λ free, the same run
//! reaches 5 % of the peak load with no failed attempt.
//!
//! **Path constraints** ([`PathConstraint`], scene key `constraint`). Besides the all-DOF
//! constraint above, two scalar constraints $g(\Delta u,\Delta\lambda)=0$ close the same bordered
//! solve: with $a=\nabla g\cdot(\delta u_R,0)$ and $b=\nabla g\cdot(\delta\bar u,1)$ the linearized
//! constraint $g+a+b\,\delta\lambda=0$ gives $\delta\lambda=-(g+a)/b$ (no quadratic, no sign rule). The
//! predictor is this correction at the committed state. A scalar constraint is met to 1 % of its step.
//! - Dissipation (Gutiérrez 2004; Verhoosel, Remmers, Gutiérrez 2009):
//!   $g=\Delta D(u,\lambda)-\Delta\tau$, with $\Delta D$ the energy dissipated since the committed state
//!   from the law's own bookkeeping — external (internal-force) work minus the elastic energy
//!   recoverable with the **elastic unloading slope** the talk's law unloads with, not the secant
//!   to the origin that the reversal check and Gutiérrez's closed form assume, summed over the
//!   facets that dissipate (a facet reversing on its limit path counts zero, as the law's unloading
//!   line gives; see [`super::dissipation`]); $a$, $b$ are two forward-mode directional derivatives
//!   ([`StaticProblem::energy_increment`]). Switching: the run starts on the all-DOF constraint and
//!   switches after the first increment that dissipates more than `on` of its work ($\Delta\tau$ =
//!   its $\Delta D$, then adapted like $\Delta l$). At every later increment the dissipation rate along
//!   the tangent load step is checked at the committed state: below `off` times the work rate no
//!   facet is on its limit path, the dissipation is flat to first order and the structure must
//!   first reload elastically, so that increment is an all-DOF step with the loading sign (its own
//!   $\Delta l$ carried over between such steps). The same reloading step is the second variant after a
//!   failed dissipation attempt — the mechanism being traced may have less energy left than
//!   $\Delta\tau$. The first reloading step after a dissipation-controlled increment takes the
//!   loading sign, and is rejected ([`Failure::Reversal`]) if it converges with the load falling:
//!   the corrector then found the sphere's other intersection with the path, the elastic
//!   unloading branch (on the brittle beam with guard factor 0.25 that step went from 30.1 to
//!   22.5 N with $\Delta D<0$, and every later step unloaded); later ones in a row take the
//!   sign rule, so that they pass the limit point where the next facets reach their strength (on
//!   the transition curve the load peaks before any flag switches, with no dissipation to control
//!   yet). A reloading step that dissipates more than
//!   `jump` times the last $\Delta\tau$ snapped through a branch and is rejected before its commit
//!   (cut back). Reloading steps leave $\Delta\tau_0$, the reference of the $\Delta\tau$ range, at the
//!   first switch's value, and the next dissipation increment tries the last $\Delta\tau$. A dissipation increment that reverses the load or converges farther than `jump`
//!   times its predictor is rejected ([`Failure::Jump`]): the constraint was met by another
//!   mechanism. No reversal check runs on scalar constraints: $\Delta\tau>0$ fixes the direction.
//! - Local ([`PathConstraint::Local`]): $g=a_u^T\Delta u+a_\lambda\Delta\lambda-\Delta l$ for a linear
//!   measure set on the problem ([`StaticProblem::local_measure`]; for the lattice
//!   [`LatticeProblem::set_local_measure`](super::lattice::LatticeProblem::set_local_measure), e.g. the
//!   crack-mouth opening of two node sets).
//!
//! **Hard cases covered by tests** (the start of the hard-case table):
//!
//! | case | test | result |
//! |---|---|---|
//! | 216-node tension block, talk law, dissipation control | `tests/solve_dissipation.rs` `tension_block_under_dissipation_control_dissipates_in_every_increment` | converges to 5 % of the peak (135 increments, no cut-back); $\Delta D>0$ in every increment after the switch; no load step above 10 % of the peak |
//! | brittle notched beam ($l_e\ge l_t$ everywhere), guard factor $\chi=0.2$ (softening modulus $E/2$), dissipation control | same file, `brittle_notched_beam_dissipation_control_reaches_the_tail` | converges to < 10 % of the peak (72 increments, no failed attempt); $\Delta D>0$ and the CMOD growing in every increment from the switch on |
//! | the same, CMOD control | same file, `brittle_notched_beam_cmod_control_reaches_the_tail` | converges to < 10 % of the peak (57 increments) |
//! | the same beam with the default guard ($\chi=0.99$, $198E$), dissipation or CMOD control | same file, `…_with_the_default_guard_reaches_the_tail` (both ignored) | fails: dissipation control traces the first snap-backs to the peak (45.5 N), then converges onto the elastic unloading branch or crawls; CMOD control diverges just past the peak (docs/hard-cases.md) |
//! | brittle notched beam, all-DOF arc-length | `tests/solve_lattice.rs` `notched_beam_with_brittle_facets_converges_through_the_peak` | converges to 70 % of the peak |
//!
//! Nothing is allocated per iteration: all work vectors are sized in [`Stepper::prepare`].

mod options;
pub mod recentre;

pub use options::{ArcLengthOptions, InitialStep, PathConstraint, PathSwitch};

use super::constraint::{ComplexRootPolicy, Dots};
use super::convergence::{DivergenceMonitor, IterationNorms, trial_residual};
use super::driver::{StepReport, Stepper};
use super::observe::{PhaseTimes, timed};
use super::problem::StaticProblem;
use super::sign::{self, SignInputs};
use super::sign::{SignChoice, SignRule};
use super::state::SolverState;
use super::tangent::Tangent;
use super::{Failure, SolveError, energy_scale, norm2, wdot};

/// The arc-length stepper. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct ArcLength {
    pub options: ArcLengthOptions,
    dl0: f64,
    w: Vec<f64>,
    q: Vec<f64>,
    tan: Tangent,
    du: Vec<f64>,
    /// Centre of the constraint relative to the committed point: $-K_T^{-1}R_0$ (recentred) or 0.
    centre: Vec<f64>,
    dlam: f64,
    ut: Vec<f64>,
    r: Vec<f64>,
    du_r: Vec<f64>,
    corr: Vec<f64>,
    reactions: Vec<f64>,
    /// The constraint in use for the next increment.
    mode: Mode,
    /// Reference size of the dissipation mode ($\Delta\tau$ at the last switch).
    tau0: f64,
    /// Size for the next increment after a switch of constraint (units of the new mode).
    switch_size: Option<f64>,
    /// $\Delta D$ of the last converged increment, when computed.
    last_dissipated: Option<f64>,
    /// Value of the scalar constraint $g$ at the last correction.
    constraint_value: f64,
    zeros: Vec<f64>,
    /// The arc length of the next step on the displacement constraint.
    dl_disp: f64,
    /// The last $\Delta\tau$ of a dissipation-controlled increment.
    tau_last: f64,
    /// The attempt in progress is the elastic reloading step of the dissipation mode.
    reloading: bool,
    /// The last converged increment was such a reloading step.
    reloaded: bool,
}

fn no_energy() -> SolveError {
    SolveError::Problem {
        reason:
            "the dissipation constraint needs the problem's energy bookkeeping (energy_increment)"
                .into(),
    }
}

fn no_local() -> SolveError {
    SolveError::Problem {
        reason: "the local constraint needs a local measure set on the problem (local_measure)"
            .into(),
    }
}

/// The constraint in use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// All-DOF arc length (quadratic constraint).
    #[default]
    Displacement,
    /// Dissipated energy.
    Dissipation,
    /// Local linear measure.
    Local,
}

impl ArcLength {
    pub fn new(options: ArcLengthOptions) -> Self {
        Self {
            options,
            ..Self::default()
        }
    }

    /// Reference arc length $\Delta l_0$ (0 before the first attempt).
    pub fn initial_length(&self) -> f64 {
        self.dl0
    }

    /// The constraint the next increment uses.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// $\Delta D$ of the last converged increment (dissipation constraint only).
    pub fn last_dissipated(&self) -> Option<f64> {
        self.last_dissipated
    }

    /// Whether the increment in progress started in the dissipation mode (a dissipation-controlled
    /// increment or an elastic reloading step).
    fn mode0_dissipation(&self) -> bool {
        self.mode == Mode::Dissipation || self.reloading
    }

    /// Reference size of the current mode for the step-size clamps.
    fn reference(&self) -> f64 {
        if self.mode == Mode::Dissipation {
            self.tau0
        } else {
            self.dl0
        }
    }

    /// The scalar constraint $g(\Delta u,\Delta\lambda)=0$ (dissipation or local) at the current
    /// iterate `ut`, `lt`, with its derivatives along $(\delta u_R,0)$ and $(\delta\bar u,1)$:
    /// returns $(g, a, b)$.
    fn scalar_constraint<P: StaticProblem>(
        &mut self,
        p: &mut P,
        lt: f64,
        dl: f64,
    ) -> Result<(f64, f64, f64), SolveError> {
        match self.mode {
            Mode::Dissipation => {
                let e = p
                    .energy_increment(&self.ut, lt, [(&self.du_r, 0.0), (&self.tan.du_bar, 1.0)])?
                    .ok_or_else(no_energy)?;
                Ok((e.dissipated - dl, e.d_dissipated[0], e.d_dissipated[1]))
            }
            Mode::Local => {
                let (a, al) = p.local_measure().ok_or_else(no_local)?;
                let g =
                    a.iter().zip(&self.du).map(|(a, d)| a * d).sum::<f64>() + al * self.dlam - dl;
                let da = a.iter().zip(&self.du_r).map(|(a, d)| a * d).sum::<f64>();
                let db = a
                    .iter()
                    .zip(&self.tan.du_bar)
                    .map(|(a, d)| a * d)
                    .sum::<f64>()
                    + al;
                Ok((g, da, db))
            }
            Mode::Displacement => unreachable!("the displacement constraint is quadratic"),
        }
    }

    /// Computes the correction $\delta u$ (into `corr`) and $\delta\lambda$ for the residual in `r`.
    fn correction<P: StaticProblem>(
        &mut self,
        p: &mut P,
        dl: f64,
        times: &mut PhaseTimes,
        k: usize,
        it: usize,
        st_lambda: f64,
    ) -> Result<f64, SolveError> {
        for (d, r) in self.du_r.iter_mut().zip(&self.r) {
            *d = -r;
        }
        self.tan.solve(p, Some(&mut self.du_r), times)?;
        if self.mode != Mode::Displacement {
            // Linearized scalar constraint: g + a + δλ b = 0.
            let lt = st_lambda + self.dlam;
            let (g, a, b) = self.scalar_constraint(p, lt, dl)?;
            if !(b != 0.0 && b.is_finite() && a.is_finite()) {
                return Err(SolveError::singular(
                    "the path constraint has no load-factor gradient along K_T^-1 q_hat",
                )
                .located(k, it));
            }
            self.constraint_value = g;
            let x = -(g + a) / b;
            for i in 0..self.corr.len() {
                self.corr[i] = self.du_r[i] + x * self.tan.du_bar[i];
            }
            return Ok(x);
        }
        let psi2 = self.options.psi * self.options.psi;
        let qq = if psi2 > 0.0 {
            self.tan.qhat.iter().map(|x| x * x).sum::<f64>()
        } else {
            0.0
        };
        let o = Dots::sweep(
            &self.tan.du_bar,
            &self.du,
            &self.centre,
            &self.du_r,
            &self.w,
        );
        let complex = || SolveError::NotConverged {
            increment: k,
            iterations: it,
            residual: norm2(&self.r),
            reason: Failure::ComplexRoots,
        };
        if !(o.bb + psi2 * qq > 0.0 && (o.bb + psi2 * qq).is_finite()) {
            return Err(
                SolveError::singular("K_T^-1 q_hat vanishes in the arc-length norm").located(k, it),
            );
        }
        let x = match o.min_angle_root(self.dlam, psi2, qq, dl) {
            Some(x) => x,
            None => match self.options.complex_roots {
                ComplexRootPolicy::Cut => return Err(complex()),
                ComplexRootPolicy::Linearized => {
                    o.linearized(self.dlam, psi2, qq).ok_or_else(complex)?
                }
            },
        };
        for i in 0..self.corr.len() {
            self.corr[i] = self.du_r[i] + x * self.tan.du_bar[i];
        }
        Ok(x)
    }

    /// Corrector iterations from the current $(\Delta u,\Delta\lambda)$ until convergence.
    fn iterate<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &SolverState,
        dl: f64,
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
            let lt = st.lambda + self.dlam;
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
            let x = self.correction(p, dl, times, k, it, st.lambda)?;
            let norms =
                IterationNorms::of_iteration(rn, scale, &self.w, &self.corr, &self.du, &self.r, e0);
            // Scalar constraints are met to 1 % of the step: they only parametrize the path, and
            // Newton on the bordered system meets them quadratically anyway.
            let constraint_ok =
                self.mode == Mode::Displacement || self.constraint_value.abs() <= 1e-2 * dl.abs();
            if res_ok && conv.correction_ok(&norms) && constraint_ok {
                return Ok((it, norms));
            }
            for i in 0..self.du.len() {
                self.du[i] += self.corr[i];
            }
            self.dlam += x;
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

impl ArcLength {
    /// Option B re-solves, the commit, the new committed state, the constraint switch and the
    /// report, after the corrector converged.
    #[allow(clippy::too_many_arguments)]
    fn finish<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &mut SolverState,
        dl: f64,
        times: &mut PhaseTimes,
        k: usize,
        e0: f64,
        mut iterations: usize,
        mut norms: IterationNorms,
        choice: Option<SignChoice>,
    ) -> Result<StepReport, SolveError> {
        let mut switched = 0;
        let mut passes = 1;
        if let PathSwitch::B { max_passes } = self.options.path_switch {
            // Option B: re-solve the increment from the same start with the new flags until no
            // flag changes (at most `max_passes` re-solves), then commit.
            loop {
                let lt = st.lambda + self.dlam;
                let s = timed(&mut times.commit, &mut times.commits, || {
                    p.adopt_flags(&self.ut, lt)
                })?;
                switched += s;
                if s == 0 || passes > max_passes {
                    break;
                }
                let (it, n) = self.iterate(p, st, dl, times, k, e0, true)?;
                iterations += it;
                norms = n;
                passes += 1;
            }
        }
        let measures = p.measures();
        p.reactions_into(&mut self.reactions);
        // Energy of the increment (before the commit moves the committed strains).
        let energy = match self.options.constraint {
            PathConstraint::Dissipation { .. } => {
                let lt = st.lambda + self.dlam;
                p.energy_increment(&self.ut, lt, [(&self.zeros, 0.0), (&self.zeros, 0.0)])?
            }
            _ => None,
        };
        if let (true, PathConstraint::Dissipation { jump, .. }, Some(e)) =
            (self.reloading, self.options.constraint, energy)
            && e.dissipated > jump * self.tau_last
        {
            // More than `jump` times the last Δτ dissipated in one elastic reloading step: it
            // passed the next limit point and snapped through the branch that dissipation
            // control is there to trace. Rejected before the commit; the cut-backs shorten it
            // until it stops near that point.
            return Err(SolveError::NotConverged {
                increment: k,
                iterations,
                residual: norms.residual,
                reason: Failure::Jump,
            });
        }
        let dissipated = energy.map(|e| e.dissipated);
        self.last_dissipated = dissipated;
        if let Some(d) = dissipated
            && self.mode0_dissipation()
        {
            // The reference of the Δτ range grows with the largest ΔD converged so far and never
            // shrinks.
            self.tau0 = self.tau0.max(d);
        }
        let lt = st.lambda + self.dlam;
        switched += timed(&mut times.commit, &mut times.commits, || {
            p.commit(&self.ut, lt)
        })?;
        // The new committed state and its out-of-balance (nonzero after a switch: option A).
        st.u.copy_from_slice(&self.ut);
        st.lambda += self.dlam;
        st.last_du.copy_from_slice(&self.du);
        st.last_dlambda = self.dlam;
        st.increment = k;
        st.measures = measures;
        timed(&mut times.residual, &mut times.residuals, || {
            st.evaluate_residual(p)
        })?;
        if let (PathConstraint::Dissipation { on, .. }, Some(e)) = (self.options.constraint, energy)
            && self.mode == Mode::Displacement
            && !self.reloading
            && e.dissipated > 0.0
            && e.dissipated > on * e.work.abs()
        {
            // Dissipation started: the next increments dissipate Δτ, starting with this one's ΔD.
            self.mode = Mode::Dissipation;
            self.tau0 = e.dissipated;
            self.tau_last = e.dissipated;
            self.switch_size = Some(e.dissipated);
        }
        Ok(StepReport {
            iterations,
            dlambda: self.dlam,
            norms,
            switched,
            switch_passes: passes,
            sign: choice,
            dissipated,
            measures,
            reactions: self.reactions.clone(),
        })
    }

    /// An increment on a scalar constraint (dissipation or local): the predictor is the first
    /// bordered correction at the committed state ($\Delta u=0$, $\Delta\lambda=0$, where the residual
    /// is the carried out-of-balance), then the corrector. The constraint fixes the direction, so
    /// there is no sign rule and no reversal check.
    fn attempt_scalar<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &mut SolverState,
        dl: f64,
        times: &mut PhaseTimes,
        k: usize,
    ) -> Result<StepReport, SolveError> {
        self.centre.fill(0.0);
        self.du.fill(0.0);
        self.dlam = 0.0;
        self.ut.copy_from_slice(&st.u);
        self.r.copy_from_slice(&st.residual);
        let x = self.correction(p, dl, times, k, 0, st.lambda)?;
        self.du.copy_from_slice(&self.corr);
        self.dlam = x;
        let e0 = energy_scale(&self.du, &self.tan.qhat, &st.residual, x);
        let predictor = wdot(&self.w, &self.du, &self.du).sqrt();
        self.tan.uses = 1;
        let (iterations, norms) = self.iterate(p, st, dl, times, k, e0, false)?;
        let jump = match self.options.constraint {
            PathConstraint::Dissipation { jump, .. } => jump,
            _ => f64::INFINITY,
        };
        if st.lambda * (st.lambda + self.dlam) < 0.0
            || wdot(&self.w, &self.du, &self.du).sqrt() > jump * predictor
        {
            // The load reversed, or the increment converged far from its predictor: the
            // constraint was met by another mechanism (e.g. cracking on the opposite face under
            // reversed load, or a distant branch), not by continuing the traced one.
            return Err(SolveError::NotConverged {
                increment: k,
                iterations,
                residual: norms.residual,
                reason: Failure::Jump,
            });
        }
        self.finish(p, st, dl, times, k, e0, iterations, norms, None)
    }
}

impl<P: StaticProblem> Stepper<P> for ArcLength {
    fn name(&self) -> &'static str {
        "arc-length"
    }

    fn validate(&self) -> Result<(), SolveError> {
        self.options.validate()
    }

    fn prepare(&mut self, p: &P) {
        let n = p.n_unknowns();
        self.w.clear();
        self.w.extend_from_slice(p.weights());
        self.q.clear();
        self.q.extend_from_slice(p.load_pattern());
        self.tan.prepare(n, self.options.tangent);
        self.tan
            .set_exact_sign(self.options.sign_rule == SignRule::DeterminantSign);
        for v in [
            &mut self.du,
            &mut self.centre,
            &mut self.ut,
            &mut self.r,
            &mut self.du_r,
            &mut self.corr,
            &mut self.zeros,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        if self.dl0 == 0.0 {
            self.mode = match self.options.constraint {
                PathConstraint::Local => Mode::Local,
                _ => Mode::Displacement,
            };
        }
    }

    fn initial_size(
        &mut self,
        p: &mut P,
        st: &SolverState,
        times: &mut PhaseTimes,
    ) -> Result<f64, SolveError> {
        let dl = match self.options.initial {
            InitialStep::Length(l) => l,
            InitialStep::LoadFactor(d) if self.mode == Mode::Local => {
                // The local measure's change over a load-factor step on the initial tangent.
                self.tan
                    .refresh(p, &st.u, st.lambda, times, st.increment + 1, 0)?;
                let (a, al) = p.local_measure().ok_or_else(no_local)?;
                let b = a
                    .iter()
                    .zip(&self.tan.du_bar)
                    .map(|(a, d)| a * d)
                    .sum::<f64>()
                    + al;
                d.abs() * b.abs()
            }
            InitialStep::LoadFactor(d) => {
                self.tan
                    .refresh(p, &st.u, st.lambda, times, st.increment + 1, 0)?;
                let psi2 = self.options.psi * self.options.psi;
                let qq: f64 = self.tan.qhat.iter().map(|x| x * x).sum();
                let a1 = wdot(&self.w, &self.tan.du_bar, &self.tan.du_bar) + psi2 * qq;
                d.abs() * a1.sqrt()
            }
        };
        if !(dl > 0.0 && dl.is_finite()) {
            return Err(SolveError::BadOption {
                name: "initial arc length",
                value: dl,
                reason: "came out non-positive or non-finite (zero reference load?)",
            });
        }
        self.dl0 = dl;
        Ok(dl)
    }

    fn variants(&self) -> usize {
        if self.mode == Mode::Dissipation
            || (self.options.retry_opposite && self.mode == Mode::Displacement)
        {
            2
        } else {
            1
        }
    }

    fn attempt(
        &mut self,
        p: &mut P,
        st: &mut SolverState,
        dl: f64,
        variant: usize,
        times: &mut PhaseTimes,
    ) -> Result<StepReport, SolveError> {
        if self.dl0 == 0.0 {
            self.dl0 = dl;
        }
        if self.dl_disp == 0.0 {
            self.dl_disp = self.dl0;
        }
        let k = st.increment + 1;
        self.tan.refresh(p, &st.u, st.lambda, times, k, 0)?;
        self.switch_size = None;
        let mode0 = self.mode;
        let mut dl = dl;
        let mut fallback = false;
        if let (Mode::Dissipation, PathConstraint::Dissipation { off, .. }) =
            (self.mode, self.options.constraint)
        {
            // Would this increment dissipate too little? At the committed state the dissipation
            // rate along the tangent load step, against the work rate: with no facet on its limit
            // path the dissipation is flat to first order (the structure must first reload
            // elastically), and the linearized constraint has no load-factor gradient.
            let e = p
                .energy_increment(
                    &st.u,
                    st.lambda,
                    [(&self.zeros, 0.0), (&self.tan.du_bar, 1.0)],
                )?
                .ok_or_else(no_energy)?;
            let flat = e.d_dissipated[1].abs() <= off * e.d_work[1].abs();
            // Variant 1 (after a failed variant 0): when dissipation control failed — the
            // dissipation left on the traced mechanism is smaller than Δτ, so the constraint is
            // only met on another one — the elastic reloading step; after a failed reloading
            // step, the dissipation-controlled one.
            if flat != (variant == 1) {
                fallback = true;
                self.mode = Mode::Displacement;
                // The cut-backs of this increment scale the displacement step alike.
                let ratio = if st.size > 0.0 { dl / st.size } else { 1.0 };
                dl = self.dl_disp * ratio;
            }
        }
        self.reloading = fallback;
        let r = if self.mode == Mode::Displacement {
            let v = if mode0 == Mode::Dissipation {
                0
            } else {
                variant
            };
            // The first reloading step after a dissipation-controlled one takes the loading
            // sign; the following ones the sign rule, which carries them through the limit point
            // where the next facets reach their strength (on the transition curve, before any
            // flag switches, the load peaks with no dissipation yet).
            self.attempt_displacement(p, st, dl, v, times, k, fallback && !self.reloaded)
        } else {
            self.attempt_scalar(p, st, dl, times, k)
        };
        self.reloading = false;
        if r.is_ok() {
            self.reloaded = fallback;
        }
        match &r {
            Err(_) => self.mode = mode0,
            Ok(rep) if fallback => {
                // The elastic reloading step: its Δl adapts for the next one, and the next
                // increment tries the last Δτ again (the reference Δτ₀ stays that of the first
                // switch, so a reloading step that barely starts to dissipate does not shrink the
                // range of Δτ).
                self.dl_disp = self.adapt(dl, rep.iterations, self.dl0);
                self.mode = Mode::Dissipation;
                self.switch_size = Some(self.tau_last);
            }
            Ok(_) if mode0 == Mode::Displacement => self.dl_disp = dl,
            Ok(_) if mode0 == Mode::Dissipation => self.tau_last = dl,
            Ok(_) => {}
        }
        r
    }

    fn next_size(&self, dl: f64, iterations: usize) -> f64 {
        if let Some(s) = self.switch_size {
            return s;
        }
        self.adapt(dl, iterations, self.reference())
    }

    fn min_size(&self) -> f64 {
        self.reference() * self.options.min_ratio
    }

    /// Ten words: $\Delta l_0$, the mode (0 all-DOF, 1 dissipation, 2 local), $\Delta\tau_0$, the
    /// switch size (flag, value), the last $\Delta D$ (flag, value), the all-DOF $\Delta l$, the last
    /// $\Delta\tau$ and whether the last increment was an elastic reloading step (the value of the
    /// scalar constraint is per iteration and not kept).
    fn state_words(&self, out: &mut Vec<f64>) {
        let opt = |x: Option<f64>| [x.is_some() as u8 as f64, x.unwrap_or(0.0)];
        out.push(self.dl0);
        out.push(match self.mode {
            Mode::Displacement => 0.0,
            Mode::Dissipation => 1.0,
            Mode::Local => 2.0,
        });
        out.push(self.tau0);
        out.extend(opt(self.switch_size));
        out.extend(opt(self.last_dissipated));
        out.extend([self.dl_disp, self.tau_last, self.reloaded as u8 as f64]);
    }

    fn restore_state_words(&mut self, w: &[f64]) -> Result<(), SolveError> {
        let bad = |reason: String| SolveError::Problem {
            reason: format!("arc-length state: {reason}"),
        };
        if w.len() != 10 {
            return Err(bad(format!("{} words, expected 10", w.len())));
        }
        let opt = |flag: f64, x: f64| match flag {
            0.0 => Ok(None),
            1.0 => Ok(Some(x)),
            f => Err(bad(format!("option flag {f} is neither 0 nor 1"))),
        };
        self.dl0 = w[0];
        self.mode = match w[1] {
            0.0 => Mode::Displacement,
            1.0 => Mode::Dissipation,
            2.0 => Mode::Local,
            m => return Err(bad(format!("mode {m} is not 0, 1 or 2"))),
        };
        self.tau0 = w[2];
        self.switch_size = opt(w[3], w[4])?;
        self.last_dissipated = opt(w[5], w[6])?;
        self.dl_disp = w[7];
        self.tau_last = w[8];
        self.reloaded = match w[9] {
            0.0 => false,
            1.0 => true,
            f => return Err(bad(format!("reloading flag {f} is neither 0 nor 1"))),
        };
        Ok(())
    }
}

impl ArcLength {
    /// $\Delta l_{k+1}=\Delta l_k\min(g_{max},(N_d/N_k)^{1/2})$ clamped to the reference's range.
    fn adapt(&self, dl: f64, iterations: usize, reference: f64) -> f64 {
        let o = &self.options;
        let g = (o.desired_iterations as f64 / iterations.max(1) as f64).sqrt();
        let next = dl * g.min(o.max_growth);
        next.clamp(reference * o.min_ratio, reference * o.max_ratio)
    }

    /// An increment on the all-DOF constraint; `forced`: the loading sign (+1) instead of the sign
    /// rule (the elastic reloading after a dissipation-controlled stretch, where the tangent is
    /// that of unloading facets and the load must grow for any facet to reach its limit again).
    #[allow(clippy::too_many_arguments)]
    fn attempt_displacement<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &mut SolverState,
        dl: f64,
        variant: usize,
        times: &mut PhaseTimes,
        k: usize,
        forced: bool,
    ) -> Result<StepReport, SolveError> {
        // The carried out-of-balance: one linear correction, or — when it exceeds the residual
        // tolerance and the constraint is recentred — a fixed-λ Newton equilibration first.
        let has_r0 = st.residual.iter().any(|&x| x != 0.0);
        for (d, r) in self.du_r.iter_mut().zip(&st.residual) {
            *d = -r;
        }
        if has_r0 {
            self.tan.solve(p, Some(&mut self.du_r), times)?;
        }
        let conv = self.options.convergence;
        let scale0 = conv.residual_scale(st.lambda.abs() * norm2(&self.tan.qhat), st.reaction_norm);
        let mut pre_iterations = 0;
        if !has_r0 || !self.options.recentre {
            self.centre.fill(0.0);
        } else if conv.residual_ok(norm2(&st.residual), scale0) {
            self.centre.copy_from_slice(&self.du_r);
        } else {
            match self.equilibrate(p, st, times, k) {
                Ok(it) => pre_iterations = it,
                Err(SolveError::Problem { reason }) => return Err(SolveError::Problem { reason }),
                Err(_) => {
                    // No equilibrium found at fixed λ (e.g. the switch moved a limit point): fall
                    // back to the linear centre on the committed tangent.
                    self.tan.refresh(p, &st.u, st.lambda, times, k, 0)?;
                    self.du_r
                        .iter_mut()
                        .zip(&st.residual)
                        .for_each(|(d, r)| *d = -r);
                    self.tan.solve(p, Some(&mut self.du_r), times)?;
                    self.centre.copy_from_slice(&self.du_r);
                }
            }
        }
        let choice = sign::choose(
            self.options.sign_rule,
            &SignInputs {
                first: st.increment == 0,
                du_bar: &self.tan.du_bar,
                load: &self.q,
                w: &self.w,
                last_du: &st.last_du,
                last_dlambda: st.last_dlambda,
                det: self.tan.det,
            },
        )?;
        let s = match (forced, variant) {
            (true, _) => 1.0,
            (false, 1) => -choice.sign,
            (false, _) => choice.sign,
        };
        let psi2 = self.options.psi * self.options.psi;
        let qq: f64 = self.tan.qhat.iter().map(|x| x * x).sum();
        let a1 = wdot(&self.w, &self.tan.du_bar, &self.tan.du_bar) + psi2 * qq;
        if !(a1 > 0.0 && a1.is_finite()) {
            return Err(
                SolveError::singular("K_T^-1 q_hat vanishes in the arc-length norm").located(k, 0),
            );
        }
        let simple = s * dl / a1.sqrt();
        let x = if !has_r0 || self.options.recentre {
            // Centred on u_c + centre: the whole arc length goes along the path.
            simple
        } else {
            let bd = wdot(&self.w, &self.tan.du_bar, &self.du_r);
            let dd = wdot(&self.w, &self.du_r, &self.du_r);
            let disc = bd * bd - a1 * (dd - dl * dl);
            if disc >= 0.0 {
                let (hi, lo) = ((-bd + disc.sqrt()) / a1, (-bd - disc.sqrt()) / a1);
                match (s > 0.0, hi > 0.0, lo < 0.0) {
                    (true, true, _) => hi,
                    (false, _, true) => lo,
                    _ => simple,
                }
            } else {
                simple
            }
        };
        let base = if self.options.recentre {
            &self.centre
        } else {
            &self.du_r
        };
        for i in 0..self.du.len() {
            self.du[i] = base[i] + x * self.tan.du_bar[i];
        }
        self.dlam = x;
        let e0 = energy_scale(&self.du, &self.tan.qhat, &st.residual, x);
        self.tan.uses = 1;
        let (mut iterations, norms) = self.iterate(p, st, dl, times, k, e0, false)?;
        iterations += pre_iterations;
        let reversed = st.increment > 0
            && (self.options.reversal.reversed(
                &self.w,
                &self.du,
                &st.last_du,
                &st.measures,
                &p.measures(),
            ) || (variant == 1
                && self.options.reversal.retraces(
                    &st.measures,
                    &p.measures(),
                    st.last_dlambda,
                    self.dlam,
                )));
        // A reloading step taken with the loading sign must load: converged onto the other
        // intersection of the sphere with the path (the elastic unloading branch), it did not.
        let unloaded = forced && self.dlam * st.lambda.signum() < 0.0;
        if reversed || unloaded {
            return Err(SolveError::NotConverged {
                increment: k,
                iterations,
                residual: norms.residual,
                reason: Failure::Reversal,
            });
        }
        self.finish(p, st, dl, times, k, e0, iterations, norms, Some(choice))
    }
}
