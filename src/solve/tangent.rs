//! Tangent policies: full Newton or modified Newton (spec §5.5, last sentence).
//!
//! - [`TangentPolicy::Full`]: $K_T$ is re-assembled and re-factorized at every iterate (quadratic
//!   convergence where the residual is smooth, one factorization per iteration).
//! - [`TangentPolicy::Modified`]: the factorization of the increment's first tangent is reused for
//!   up to `max_reuse` corrections, and refreshed earlier as soon as convergence slows, i.e. when
//!   the residual ratio $\|R_i\|/\|R_{i-1}\|$ exceeds `slow_ratio`. The tangent is always refreshed
//!   at the start of an increment, so the predictor and the sign rule see the tangent of the
//!   committed state.
//!
//! With modified Newton the reference load $\hat q$ and the bordered solution $\delta\bar u=K_T^{-1}\hat q$
//! are those of the reused factorization (they are consistent with it), so a reuse costs one
//! residual evaluation and one solve.

use super::observe::{PhaseTimes, timed};
use super::problem::{DeterminantSign, StaticProblem};
use super::{SolveError, check_finite};

/// Full or modified Newton.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TangentPolicy {
    /// Re-assemble and re-factorize at every iteration.
    #[default]
    Full,
    /// Reuse one factorization for up to `max_reuse` corrections or until the residual ratio
    /// exceeds `slow_ratio`.
    Modified { max_reuse: usize, slow_ratio: f64 },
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

    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), SolveError> {
        if let TangentPolicy::Modified {
            max_reuse,
            slow_ratio,
        } = *self
        {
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
        Ok(())
    }

    /// Whether the tangent must be refreshed before the next correction, given how many
    /// corrections the current factorization has already produced and the last two residual norms.
    #[inline]
    pub fn refresh(&self, uses: usize, r: f64, r_prev: Option<f64>) -> bool {
        match *self {
            TangentPolicy::Full => true,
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
        }
    }
}

/// The current factorization's companions: $\hat q$, $\delta\bar u=K_T^{-1}\hat q$, the determinant
/// sign and how many corrections it has produced. Work vectors are sized once.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tangent {
    pub qhat: Vec<f64>,
    pub du_bar: Vec<f64>,
    pub det: Option<DeterminantSign>,
    pub uses: usize,
}

impl Tangent {
    pub fn resize(&mut self, n: usize) {
        self.qhat.resize(n, 0.0);
        self.du_bar.resize(n, 0.0);
        self.det = None;
        self.uses = 0;
    }

    /// Assembles and factorizes $K_T(u,\lambda)$, copies $\hat q$ and solves $\delta\bar u$.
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
        timed(&mut times.factorization, &mut times.factorizations, || {
            p.factorize()
        })
        .map_err(|e| e.located(increment, iteration))?;
        self.det = p.determinant_sign();
        self.du_bar.copy_from_slice(&self.qhat);
        self.solve(p, None, times)?;
        self.uses = 0;
        Ok(())
    }

    /// Solves with the current factorization: `rhs` if given, else $\delta\bar u$ in place.
    pub fn solve<P: StaticProblem>(
        &mut self,
        p: &mut P,
        rhs: Option<&mut [f64]>,
        times: &mut PhaseTimes,
    ) -> Result<(), SolveError> {
        let (what, v) = match rhs {
            Some(r) => ("tangent solve", r),
            None => ("bordered solve (K^-1 q_hat)", self.du_bar.as_mut_slice()),
        };
        timed(&mut times.solve, &mut times.solves, || p.solve_in_place(v))?;
        check_finite(what, v)
    }
}
