//! Static equilibrium solvers (spec §5, §4.3): arc-length with the talk's collaborative sign
//! criterion, displacement control, full and modified Newton, cut-backs, and a driver with
//! observers.
//!
//! The problem is $R(u,\lambda)=f_{int}(u,\bar u_p+\lambda\hat u_p)-\lambda q=0$ on the unknowns $u$
//! (spec §5.1), seen through the [`StaticProblem`] trait. Linearization:
//! $R+K_T\,\delta u-\hat q\,\delta\lambda=0$ with $K_T=\partial R/\partial u$ and the effective
//! reference load $\hat q=-\partial R/\partial\lambda=q-K_{fp}\hat u_p$.
//!
//! Steppers ([`Stepper`]) advance one increment from the committed state:
//! - [`ArcLength`] (spec §5.2–5.7): bordered solve $K_T\delta u_R=-R$, $K_T\delta\bar u=\hat q$ with
//!   one factorization; constraint $\Delta u^TW\Delta u+\psi^2\Delta\lambda^2\hat q^T\hat q=\Delta l^2$
//!   (cylindrical $\psi=0$ by default); predictor sign from a [`SignRule`]; quadratic corrector with
//!   the minimum-angle root; adaptive $\Delta l$.
//!   Alternatively ([`PathConstraint`]) the dissipated energy with automatic switching (Gutiérrez;
//!   Verhoosel et al.), or a local measure such as the crack-mouth opening
//!   ([`dissipation`], [`arc_length`]).
//! - [`DisplacementControl`] (spec §5.8): fixed $\Delta\lambda$ per increment, Newton on $u$.
//!
//! Both use a [`TangentPolicy`]: full Newton (re-assemble every iteration), modified Newton (reuse
//! the factorization for up to $N$ iterations or until convergence slows), or Krylov Newton (exact
//! tangent every iteration, GMRES preconditioned by a lagged factorization, see [`tangent`]). Convergence follows spec
//! §5.6 ([`Convergence`]). The [`Driver`] owns the increment loop: cut-backs that restore the
//! committed state exactly (problem snapshot and [`SolverState`] copy), retries with the opposite
//! predictor sign before cutting (arc-length), termination (target control displacement, load drop
//! to a fraction of the peak, increment cap) and [`Observer`]s that receive every converged
//! increment with its iteration counts, norms, switched facets and time split.
//!
//! The adaptive path switch (spec §4.3) runs at converged increments through
//! [`StaticProblem::commit`]; option A carries the resulting out-of-balance into the next
//! increment (where it is removed at fixed λ before the arc-length step), option B re-solves the
//! same increment with the new flags ([`StaticProblem::adopt_flags`]) until no flag changes
//! ([`PathSwitch`]; the arc-length default is B, see [`arc_length`] for the evidence).
//! Arc-length increments that converge back onto the path already traced (negative released
//! energy) are rejected ([`ReversalCheck`], [`constraint`]).
//!
//! [`lattice::LatticeProblem`] is the LDPM lattice as a [`StaticProblem`]: a
//! [`System`](crate::assembly::System) (model, DOF map with supports, prescribed pattern and platen
//! ties, reference load), a Jacobian backend, a linear solver and the committed histories; $\hat q$
//! comes from one forward-mode directional derivative.
//!
//! Errors are values ([`SolveError`]); a failed run returns a [`RunReport`] that says where and why
//! it stopped, after the observers saw every converged increment.

pub mod arc_length;
pub mod constraint;
pub mod convergence;
pub mod dissipation;
pub mod driver;
pub mod implicit;
pub mod lattice;
pub mod newton;
pub mod observe;
pub mod problem;
pub mod sign;
pub mod state;
pub mod tangent;

pub use arc_length::{ArcLength, ArcLengthOptions, InitialStep, PathConstraint, PathSwitch};
pub use constraint::{ComplexRootPolicy, ReversalCheck};
pub use convergence::{Convergence, IterationNorms};
pub use dissipation::EnergyIncrement;
pub use driver::{
    CutBack, Driver, DriverOptions, RunReport, StepReport, Stepper, StopReason, Termination,
};
pub use implicit::{ImplicitDynamics, Inertial, LANDING_SLACK, NewmarkOptions};
pub use newton::{DisplacementControl, DisplacementControlOptions};
pub use observe::{AttemptFailure, CsvObserver, IncrementRecord, Observer, PhaseTimes, Recorder};
pub use problem::{DeterminantSign, FactorWork, Measures, StaticProblem};
pub use sign::{SignChoice, SignRule};
pub use state::SolverState;
pub use tangent::{
    COST_RULE_RESTART, DENSE_OVER_SPARSE, KrylovOptions, KrylovRefactor, MAX_ITERATION_EQUIVALENT,
    TangentPolicy, iteration_equivalent,
};

use thiserror::Error;

/// Why an attempt at an increment failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The iteration cap was reached.
    MaxIterations,
    /// $\|R\|$ grew for the configured number of consecutive iterations.
    Diverged,
    /// The arc-length quadratic had no real root (spec §5.5) and the policy is to cut.
    ComplexRoots,
    /// A displacement-controlled increment converged to a state far from its predictor (a jump to
    /// another branch, not a quasi-static continuation).
    Jump,
    /// An arc-length increment converged back onto the path already traced (negative released
    /// energy, or $\Delta u_k^TW\Delta u_{k-1}<0$; see [`ReversalCheck`]).
    Reversal,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Failure::MaxIterations => "iteration cap reached",
            Failure::Diverged => "residual grew in consecutive iterations",
            Failure::ComplexRoots => "arc-length constraint has no real root",
            Failure::Jump => "converged far from the predictor (jump to another branch)",
            Failure::Reversal => "converged back onto the traced path (reversal)",
        })
    }
}

/// Errors of the static solvers. Numerical failure is a value the cut-back logic matches on.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SolveError {
    /// An increment did not converge (after all cut-backs and retries when returned by a run).
    #[error(
        "increment {increment} did not converge after {iterations} iterations (residual {residual:e}): {reason}"
    )]
    NotConverged {
        increment: usize,
        iterations: usize,
        residual: f64,
        reason: Failure,
    },
    /// Displacement control found no equilibrium at the next prescribed load factor (a limit or
    /// snap-back point; arc-length is needed beyond it). `at_control` is the prescribed load factor
    /// $\lambda$ (the scale of the displacement pattern, or of the forces under load control) of the
    /// smallest step that failed, `last_converged` the one of the last converged increment.
    #[error(
        "no equilibrium at the next prescribed load factor: increment {increment}, λ = {at_control:e} \
         (last converged λ = {last_converged:e}); smallest step failed: {cause}"
    )]
    NoEquilibrium {
        increment: usize,
        at_control: f64,
        last_converged: f64,
        cause: Box<SolveError>,
    },
    /// Implicit dynamics found no converged time step: even the smallest step failed. `time_step`
    /// is that step (s), `time` the time of the last converged step (s).
    #[error(
        "no converged time step: step {increment}, smallest Δt = {time_step:e} s from t = {time:e} s; \
         smallest step failed: {cause}"
    )]
    NoTimeStep {
        increment: usize,
        time_step: f64,
        time: f64,
        cause: Box<SolveError>,
    },
    /// The tangent could not be factorized.
    #[error("singular tangent at increment {increment}, iteration {iteration}: {detail}")]
    Singular {
        increment: usize,
        iteration: usize,
        detail: String,
    },
    /// NaN or infinity in a solver quantity.
    #[error("non-finite {what} at index {index}")]
    NonFinite { what: &'static str, index: usize },
    /// The problem reported an error (dimension mismatch, backend failure).
    #[error("problem: {reason}")]
    Problem { reason: String },
    /// Bad solver options (names the field and the reason).
    #[error("solver option `{name}` = {value}: {reason}")]
    BadOption {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
}

impl SolveError {
    /// A singular-matrix error without location (the stepper fills in increment and iteration).
    pub fn singular(detail: impl Into<String>) -> Self {
        SolveError::Singular {
            increment: 0,
            iteration: 0,
            detail: detail.into(),
        }
    }

    /// Fills in the location of a [`SolveError::Singular`] raised by a problem.
    pub(crate) fn located(self, increment: usize, iteration: usize) -> Self {
        match self {
            SolveError::Singular { detail, .. } => SolveError::Singular {
                increment,
                iteration,
                detail,
            },
            e => e,
        }
    }
}

/// Index of the first non-finite entry of `v`, as an error naming `what`.
#[inline]
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SolveError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SolveError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// $x^TWy$.
#[inline]
pub(crate) fn wdot(w: &[f64], x: &[f64], y: &[f64]) -> f64 {
    w.iter().zip(x).zip(y).map(|((w, x), y)| w * x * y).sum()
}

/// $\|x\|_2$.
#[inline]
/// Scale $e_0=\|\Delta u_1\|\,\|\Delta\lambda\,\hat q-R_0\|$ of the energy convergence test for a
/// first iterate $\Delta u_1$ taken with load step $\Delta\lambda$ from the residual $R_0$.
pub(crate) fn energy_scale(du: &[f64], qhat: &[f64], r0: &[f64], dlambda: f64) -> f64 {
    let rhs = qhat
        .iter()
        .zip(r0)
        .map(|(q, r)| (dlambda * q - r) * (dlambda * q - r))
        .sum::<f64>()
        .sqrt();
    norm2(du) * rhs
}

pub(crate) fn norm2(x: &[f64]) -> f64 {
    x.iter().map(|x| x * x).sum::<f64>().sqrt()
}
