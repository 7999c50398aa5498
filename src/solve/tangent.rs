//! Tangent policies: full Newton, modified Newton (spec §5.5, last sentence), or Newton with a
//! lagged factorization as the preconditioner of a Krylov solve on the exact tangent.
//!
//! - [`TangentPolicy::Full`]: $K_T$ is re-assembled and re-factorized at every iterate (quadratic
//!   convergence where the residual is smooth, one factorization per iteration).
//! - [`TangentPolicy::Modified`]: the factorization of the increment's first tangent is reused for
//!   up to `max_reuse` corrections, and refreshed earlier as soon as convergence slows, i.e. when
//!   the residual ratio $\|R_i\|/\|R_{i-1}\|$ exceeds `slow_ratio`. The tangent is always refreshed
//!   at the start of an increment, so the predictor and the sign rule see the tangent of the
//!   committed state.
//! - [`TangentPolicy::Krylov`] (inexact Newton with a lagged preconditioner; PROPOSAL, the spec
//!   names only full and modified Newton): $K_T(u_i)$ is assembled at every iterate as in full
//!   Newton, but every system $K_T\,x=b$ — the correction $K_T\delta u=-R$ and, for the bordered
//!   solves, $K_T\delta\bar u=\hat q$ — is solved by right-preconditioned GMRES
//!   ([`crate::linalg::gmres`]) with $M=L_kU_k$, the last LU factorization (of an earlier tangent
//!   $K_T(u_k)$), to $\|b-K_Tx\|_2\le$ `tolerance` $\|b\|_2$. $K_T$ is factorized again only when
//!   (a) no factorization exists yet, (b) GMRES needs more than `max_iterations` iterations (the
//!   lagged factors no longer approximate the tangent: the new factorization serves this solve
//!   and the following ones), or, at the next assembly, (c) a GMRES solve needed more than half
//!   of `max_iterations`, or (d) the Newton contraction is poor,
//!   $\|R_i\|/\|R_{i-1}\|>$ `slow_ratio` (the `Iterations` rule only, see below). Because the Newton step is that of the
//!   exact tangent up to the relative residual `tolerance`, the iterates stay close to full
//!   Newton's (the forcing term $\eta=$ `tolerance` caps the per-iteration gain at $1/\eta$), and the
//!   converged state satisfies the same residual test: the same equilibrium to the Newton
//!   tolerance (checked in `tests/solve_krylov.rs`). $\delta\bar u$ starts from its previous
//!   value (one extra product, no extra solve). The determinant sign is that of the last
//!   factorization; a stepper that needs it ([`crate::solve::SignRule::DeterminantSign`]) asks
//!   for a factorization at the start of each increment.
//!
//! **When to refactorize** ([`KrylovRefactor`]). The rule above (`Iterations`, the default) counts
//! GMRES iterations against the fixed `max_iterations`, which was chosen where one factorization
//! costs about ten GMRES iterations. That ratio grows with the mesh: nested dissection of a 3D
//! lattice gives $O(N^2)$ factorization flops against $O(N^{4/3})$ for a substitution with the
//! factors (measured with single-precision factors on the notched beams of
//! `examples/increment_scaling.rs`: 27 iterations' worth at 14k unknowns, 49 at 47k). The `Cost`
//! rule (PROPOSAL) prices a factorization from the solver's symbolic counts ([`FactorWork`]) as
//! $$c_{eq}=\frac{F}{\kappa\,(S+P+2nm)}$$
//! GMRES iterations, $F$ its flops, $S=2\,\mathrm{nnz}(L+U)$ and $P=2\,\mathrm{nnz}(K_T)$ the flops of a
//! substitution and of a product, $2nm$ the mean Gram–Schmidt work ($m$ = `max_iterations`, the
//! restart length), and $\kappa=$ [`DENSE_OVER_SPARSE`] the speed of the factorization's dense kernels
//! over the memory-bound sparse kernels (6.7 on the 100 mm cube's tangent, 24k unknowns: 13.6
//! against 2.0 GFLOP/s; the same in single precision, where both run at twice the rate; the
//! formula gives 33 for the 14k-unknown beam above). A factorization and the $j$ GMRES solves
//! that use it cost $c_{eq}+\sum_{i\le j}k_i$ iterations, $k_i$ those of solve $i$; the average per
//! solve falls while the solves stay cheap and rises once they cost more than the average, so
//! the rule refactorizes at the next assembly when the last solve's $k_j$ reaches
//! $(c_{eq}+\sum_{i\le j}k_i)/j$ (the renewal rule: the cycle that minimizes the average cost per
//! solve when the counts rise after each factorization), and also, as `Iterations` does, when
//! $k_j>m/2$ (the next solve would likely exceed the cap and waste $m$ iterations before its
//! factorization). A solve that does not converge in $m$ iterations refactorizes at once. A poor
//! Newton contraction does *not* ask for a factorization under this rule, unlike under
//! `Iterations`: every GMRES solve meets the forcing tolerance on the exact tangent, so the
//! Newton step is the same whatever factors precondition it, and a poor contraction is the
//! nonlinearity's (facets entering their transitions), which a new factorization does not
//! change; it would only pay through cheaper solves, which the renewal rule already weighs. (With
//! the trigger, increment 4 of the D = 270 mm notched beam of `examples/increment_scaling.rs`,
//! about 50k nodes, took 16 factorizations over its attempts and 25 of the run's first 33
//! minutes.) With the cost rule $m$
//! defaults to [`COST_RULE_RESTART`] (30) instead of 10, so that a dear factorization is kept
//! through solves of up to 15 iterations. The decision uses counts only, never clocks, so a run
//! is the same on every machine. Where the problem has no counts ([`StaticProblem::factor_work`]
//! is `None`: a direct LU other than the multifrontal one) the rule is `Iterations`.
//!
//! The lagged factors may be stored in single precision (`[solver] factor_precision =
//! "single"`, [`crate::linalg::FaerLuOptions::single`]; PROPOSAL): a preconditioner need not be
//! exact, GMRES on the double-precision tangent sets the accuracy of each step, and the factors
//! in `f32` halve the bytes a triangular solve reads and run the factorization's dense kernels
//! at the single-precision rate. Measured on the d0 = 4 mm beam (13,819 unknowns,
//! `paper/results/linear/three_point_bending_d0_4.md`): the same GMRES iteration count as with
//! double-precision factors (the lag, not the rounding, limits the preconditioner), about 0.11 s
//! against 0.19 s per factorization, and the same curve (peak within 2e-8). Full and modified
//! Newton solve directly with the factors and keep double precision (the scene refuses
//! `"single"` there).
//!
//! With modified Newton the reference load $\hat q$ and the bordered solution $\delta\bar u=K_T^{-1}\hat q$
//! are those of the reused factorization (they are consistent with it), so a reuse costs one
//! residual evaluation and one solve.
//!
//! Counts ([`PhaseTimes`]): `factorizations`, `solves` (linear systems solved: a direct solve or
//! one GMRES solve) and `krylov_iterations` (GMRES iterations, each one product with $K_T$ and one
//! triangular solve with the lagged factors). GMRES time is part of the `solve` time.

use super::observe::{PhaseTimes, timed};
use super::problem::{DeterminantSign, FactorWork, StaticProblem};
use super::{SolveError, check_finite};
use crate::linalg::{Gmres, GmresOptions, KrylovOperator};
use std::time::Instant;

/// Full, modified, or lagged-factorization Krylov Newton.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TangentPolicy {
    /// Re-assemble and re-factorize at every iteration.
    #[default]
    Full,
    /// Reuse one factorization for up to `max_reuse` corrections or until the residual ratio
    /// exceeds `slow_ratio`.
    Modified { max_reuse: usize, slow_ratio: f64 },
    /// Re-assemble at every iteration; solve with GMRES preconditioned by the last factorization;
    /// refactorize when GMRES needs more than `max_iterations` iterations or the residual ratio
    /// exceeds `slow_ratio`.
    Krylov(KrylovOptions),
}

/// Options of [`TangentPolicy::Krylov`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KrylovOptions {
    /// GMRES iterations after which the tangent is refactorized (also the restart length).
    pub max_iterations: usize,
    /// Relative residual $\|b-K_Tx\|_2/\|b\|_2$ of each linear solve (the forcing term).
    pub tolerance: f64,
    /// Refactorize at the next assembly when $\|R_i\|/\|R_{i-1}\|$ exceeds this (the
    /// `Iterations` rule, and the cost rule without counts; module docs).
    pub slow_ratio: f64,
    /// When the lagged factors are replaced (module docs, *When to refactorize*).
    pub refactor: KrylovRefactor,
}

/// The refactorization rule of the Krylov policy (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum KrylovRefactor {
    /// A solve that needs more than half of `max_iterations` asks for a factorization at the next
    /// assembly; one that needs more than `max_iterations` refactorizes at once.
    #[default]
    Iterations,
    /// The renewal rule: a solve dearer than the average cost per solve of the current factorization
    /// (its flops priced in GMRES iterations) asks for a new one; also the half-cap trigger of
    /// `Iterations`.
    Cost,
}

/// $\kappa$ of the cost rule: flops per second of a factorization's dense kernels over those of a
/// sparse substitution or product (module docs; 6.7 measured on the 100 mm cube's tangent, rounded
/// up, which leans towards keeping the factors).
pub const DENSE_OVER_SPARSE: f64 = 8.0;

/// Cap of $c_{eq}$ (a factorization worth more iterations than this is priced at this).
pub const MAX_ITERATION_EQUIVALENT: f64 = 1.0e4;

/// `max_iterations` (restart length and cap) of the cost rule when the scene does not set it:
/// on the 47k-unknown notched beam (`examples/increment_scaling.rs`) 30 gave fewer factorizations
/// and less time per increment than 10, with either rule.
pub const COST_RULE_RESTART: usize = 30;

/// The factorization's worth in GMRES iterations, $c_{eq}$ (module docs), for `n` unknowns and
/// restart length `m`.
pub fn iteration_equivalent(w: &FactorWork, n: usize, m: usize) -> f64 {
    let per_iteration = w.solve_flops + w.product_flops + 2.0 * n as f64 * m as f64;
    if per_iteration > 0.0 {
        (w.factor_flops / (DENSE_OVER_SPARSE * per_iteration)).min(MAX_ITERATION_EQUIVALENT)
    } else {
        0.0
    }
}

impl Default for KrylovOptions {
    /// 10 iterations: on the 3D tangents measured (three-point bending, 6 mm particles) one
    /// refactorization costs about as much as 10 GMRES iterations with the multifrontal factors
    /// (the factorization runs at dense-kernel speed, the triangular solves at memory speed);
    /// tolerance $10^{-4}$ (four digits per Newton step, as many as the default Newton
    /// tolerances ask for in total, so a correction costs at most one extra Newton iteration over
    /// full Newton); a refactorization when an iteration removes less than 10 % of the residual.
    fn default() -> Self {
        Self {
            max_iterations: 10,
            tolerance: 1e-4,
            slow_ratio: 0.9,
            refactor: KrylovRefactor::Iterations,
        }
    }
}

impl TangentPolicy {
    /// Modified Newton with the defaults used in examples: up to 6 reuses, refresh when
    /// $\|R_i\|/\|R_{i-1}\|>0.5$.
    pub fn modified() -> Self {
        TangentPolicy::Modified {
            max_reuse: 6,
            slow_ratio: 0.5,
        }
    }

    /// The lagged-factorization Krylov policy with [`KrylovOptions::default`].
    pub fn krylov() -> Self {
        TangentPolicy::Krylov(KrylovOptions::default())
    }

    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), SolveError> {
        match *self {
            TangentPolicy::Full => {}
            TangentPolicy::Modified {
                max_reuse,
                slow_ratio,
            } => {
                if max_reuse == 0 {
                    return Err(SolveError::BadOption {
                        name: "max_reuse",
                        value: 0.0,
                        reason: "must be >= 1",
                    });
                }
                if !(slow_ratio > 0.0 && slow_ratio.is_finite()) {
                    return Err(SolveError::BadOption {
                        name: "slow_ratio",
                        value: slow_ratio,
                        reason: "must be finite and > 0",
                    });
                }
            }
            TangentPolicy::Krylov(k) => {
                if k.max_iterations == 0 {
                    return Err(SolveError::BadOption {
                        name: "krylov.max_iterations",
                        value: 0.0,
                        reason: "must be >= 1",
                    });
                }
                if !(k.tolerance > 0.0 && k.tolerance < 1.0) {
                    return Err(SolveError::BadOption {
                        name: "krylov.tolerance",
                        value: k.tolerance,
                        reason: "must be in (0, 1)",
                    });
                }
                if !(k.slow_ratio > 0.0 && k.slow_ratio.is_finite()) {
                    return Err(SolveError::BadOption {
                        name: "krylov.slow_ratio",
                        value: k.slow_ratio,
                        reason: "must be finite and > 0",
                    });
                }
            }
        }
        Ok(())
    }

    /// Whether the tangent must be refreshed (re-assembled) before the next correction, given how
    /// many corrections the current factorization has already produced and the last two residual
    /// norms.
    #[inline]
    pub fn refresh(&self, uses: usize, r: f64, r_prev: Option<f64>) -> bool {
        match *self {
            TangentPolicy::Full | TangentPolicy::Krylov(_) => true,
            TangentPolicy::Modified {
                max_reuse,
                slow_ratio,
            } => uses >= max_reuse || r_prev.is_some_and(|p| p > 0.0 && r / p > slow_ratio),
        }
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            TangentPolicy::Full => "full-newton",
            TangentPolicy::Modified { .. } => "modified-newton",
            TangentPolicy::Krylov(_) => "krylov-newton",
        }
    }
}

/// The problem seen as the GMRES operator: $K_T$ (last assembly) and the last factorization.
struct Lagged<'a, P: StaticProblem>(&'a mut P);

impl<P: StaticProblem> KrylovOperator for Lagged<'_, P> {
    type Error = SolveError;
    fn apply(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), SolveError> {
        self.0.tangent_mul(x, y)
    }
    fn precondition(&mut self, v: &mut [f64]) -> Result<(), SolveError> {
        self.0.solve_in_place(v)
    }
}

/// The current factorization's companions: $\hat q$, $\delta\bar u=K_T^{-1}\hat q$, the determinant
/// sign and how many corrections it has produced; for the Krylov policy the GMRES work space and
/// the state of the lagged factorization. Work vectors are sized once.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tangent {
    pub qhat: Vec<f64>,
    pub du_bar: Vec<f64>,
    pub det: Option<DeterminantSign>,
    pub uses: usize,
    policy: TangentPolicy,
    /// A factorization (of this or an earlier tangent) is available.
    factored: bool,
    /// The factorization is of the last assembled tangent.
    current: bool,
    /// Factorize at the next assembly (poor contraction).
    force: bool,
    /// Factorize at every increment start (the determinant-sign rule needs the current sign).
    exact_sign: bool,
    gmres: Gmres,
    rhs: Vec<f64>,
    /// (increment, iteration) of the last refresh, to locate errors of later solves.
    at: (usize, usize),
    /// Cost rule: the last factorization's worth in GMRES iterations ($c_{eq}$; `None` under the
    /// iteration rule or without counts).
    equivalent: Option<f64>,
    /// Cost rule: GMRES iterations since the last factorization.
    cycle_iterations: usize,
    /// Cost rule: GMRES solves since the last factorization.
    cycle_solves: usize,
}

impl Tangent {
    /// Sizes the work vectors for `n` unknowns and the policy's needs.
    pub fn prepare(&mut self, n: usize, policy: TangentPolicy) {
        self.qhat.resize(n, 0.0);
        self.du_bar.resize(n, 0.0);
        self.det = None;
        self.uses = 0;
        self.policy = policy;
        self.factored = false;
        self.current = false;
        self.force = false;
        self.equivalent = None;
        self.cycle_iterations = 0;
        self.cycle_solves = 0;
        if let TangentPolicy::Krylov(k) = policy {
            self.gmres.resize(n, k.max_iterations);
            self.rhs.resize(n, 0.0);
        } else {
            self.gmres.resize(0, 1);
        }
    }

    /// With the Krylov policy: factorize at every increment start so that [`Tangent::det`] is the
    /// current tangent's (the determinant-sign rule).
    pub fn set_exact_sign(&mut self, on: bool) {
        self.exact_sign = on;
    }

    /// Whether the tangent must be refreshed before the next correction (see
    /// [`TangentPolicy::refresh`]); with the Krylov policy a poor contraction also asks for a
    /// factorization at that refresh.
    pub fn wants_refresh(&mut self, r: f64, r_prev: Option<f64>) -> bool {
        // not under the cost rule with counts (`equivalent`): the step is the exact tangent's
        // whatever the factors are (module docs, *When to refactorize*)
        if let TangentPolicy::Krylov(k) = self.policy
            && self.equivalent.is_none()
            && r_prev.is_some_and(|p| p > 0.0 && r / p > k.slow_ratio)
        {
            self.force = true;
        }
        self.policy.refresh(self.uses, r, r_prev)
    }

    fn factorize<P: StaticProblem>(
        &mut self,
        p: &mut P,
        times: &mut PhaseTimes,
        increment: usize,
        iteration: usize,
    ) -> Result<(), SolveError> {
        self.factored = false;
        self.current = false;
        timed(&mut times.factorization, &mut times.factorizations, || {
            p.factorize()
        })
        .map_err(|e| e.located(increment, iteration))?;
        self.det = p.determinant_sign();
        self.factored = true;
        self.current = true;
        self.force = false;
        self.cycle_iterations = 0;
        self.cycle_solves = 0;
        if let TangentPolicy::Krylov(k) = self.policy
            && k.refactor == KrylovRefactor::Cost
            && self.equivalent.is_none()
        {
            // the pattern and ordering are fixed: the counts of the first factorization hold
            self.equivalent = p
                .factor_work()
                .map(|w| iteration_equivalent(&w, p.n_unknowns(), k.max_iterations));
        }
        Ok(())
    }

    /// Assembles $K_T(u,\lambda)$, copies $\hat q$, factorizes (Krylov policy: only when due) and
    /// solves $\delta\bar u$. `iteration` 0 is the start of an increment.
    pub fn refresh<P: StaticProblem>(
        &mut self,
        p: &mut P,
        u: &[f64],
        lambda: f64,
        times: &mut PhaseTimes,
        increment: usize,
        iteration: usize,
    ) -> Result<(), SolveError> {
        timed(&mut times.jacobian, &mut times.jacobians, || {
            p.assemble(u, lambda)
        })?;
        self.qhat.copy_from_slice(p.reference_load());
        check_finite("reference load", &self.qhat)?;
        self.uses = 0;
        self.at = (increment, iteration);
        let lag = matches!(self.policy, TangentPolicy::Krylov(_))
            && self.factored
            && !self.force
            && !(self.exact_sign && iteration == 0);
        if lag {
            self.current = false;
            // δū from its previous value: the lagged factors' solution of the previous q̂
            self.rhs.copy_from_slice(&self.qhat);
            let mut x = std::mem::take(&mut self.du_bar);
            let r = self.krylov(p, &mut x, times, increment, iteration);
            self.du_bar = x;
            return r.and_then(|()| check_finite("bordered solve (K^-1 q_hat)", &self.du_bar));
        }
        self.factorize(p, times, increment, iteration)?;
        self.du_bar.copy_from_slice(&self.qhat);
        self.solve(p, None, times)
    }

    /// GMRES on $K_T x=$ `self.rhs` from the guess in `x`; on too many iterations, a
    /// factorization of $K_T$ and a direct solve.
    fn krylov<P: StaticProblem>(
        &mut self,
        p: &mut P,
        x: &mut [f64],
        times: &mut PhaseTimes,
        increment: usize,
        iteration: usize,
    ) -> Result<(), SolveError> {
        let TangentPolicy::Krylov(k) = self.policy else {
            unreachable!("krylov solve under another policy")
        };
        let opts = GmresOptions {
            restart: k.max_iterations,
            max_iterations: k.max_iterations,
            tolerance: k.tolerance,
        };
        let t = Instant::now();
        let rep = self.gmres.solve(&mut Lagged(p), &self.rhs, x, &opts);
        times.solve += t.elapsed().as_secs_f64();
        times.solves += 1;
        let rep = rep?;
        times.krylov_iterations += rep.iterations;
        if rep.converged {
            // more than half the cap: the next solve would likely exceed it
            if 2 * rep.iterations > k.max_iterations {
                self.force = true;
            }
            // the cost rule: this solve cost at least the cycle's average per solve
            if let Some(c) = self.equivalent {
                self.cycle_iterations += rep.iterations;
                self.cycle_solves += 1;
                let average = (c + self.cycle_iterations as f64) / self.cycle_solves as f64;
                if rep.iterations as f64 >= average {
                    self.force = true;
                }
            }
            return Ok(());
        }
        // the lagged factors no longer precondition well: factorize the current tangent
        self.factorize(p, times, increment, iteration)?;
        x.copy_from_slice(&self.rhs);
        timed(&mut times.solve, &mut times.solves, || p.solve_in_place(x))
    }

    /// Solves with the current tangent: `rhs` if given, else $\delta\bar u$ in place (direct with
    /// the factorization, or GMRES from zero when it is lagged).
    pub fn solve<P: StaticProblem>(
        &mut self,
        p: &mut P,
        rhs: Option<&mut [f64]>,
        times: &mut PhaseTimes,
    ) -> Result<(), SolveError> {
        let lagged =
            matches!(self.policy, TangentPolicy::Krylov(_)) && self.factored && !self.current;
        let (k, it) = self.at;
        match rhs {
            Some(v) => {
                if lagged {
                    self.rhs.copy_from_slice(v);
                    v.fill(0.0);
                    self.krylov(p, v, times, k, it)?;
                } else {
                    timed(&mut times.solve, &mut times.solves, || p.solve_in_place(v))?;
                }
                check_finite("tangent solve", v)
            }
            None => {
                let mut v = std::mem::take(&mut self.du_bar);
                let r = if lagged {
                    self.rhs.copy_from_slice(&v);
                    v.fill(0.0);
                    self.krylov(p, &mut v, times, k, it)
                } else {
                    timed(&mut times.solve, &mut times.solves, || {
                        p.solve_in_place(&mut v)
                    })
                };
                self.du_bar = v;
                r?;
                check_finite("bordered solve (K^-1 q_hat)", &self.du_bar)
            }
        }
    }
}
