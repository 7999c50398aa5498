//! Removing a carried out-of-balance before the arc-length step (path switch option A).
//!
//! When $\|R_0\|$ exceeds the residual tolerance at the committed state (a path switch with
//! option A), the constraint's centre is not the linear correction $\delta u_{R0}=-K_T^{-1}R_0$ but
//! the result of fixed-$\lambda$ Newton iterations from it: the out-of-balance is removed at the start
//! of the next increment, as option A prescribes, and the tangent, $\delta\bar u$ and the sign rule
//! are then evaluated at the equilibrated point. If those iterations fail (no equilibrium near the
//! committed point at fixed λ, e.g. when the switch moved a limit point) the linear centre is used.

use super::super::SolveError;
use super::super::convergence::DivergenceMonitor;
use super::super::observe::{PhaseTimes, timed};
use super::super::problem::StaticProblem;
use super::super::state::SolverState;
use super::super::{Failure, check_finite, norm2};
use super::ArcLength;

impl ArcLength {
    /// Fixed-λ Newton iterations from $u_c+\delta u_{R0}$ until the residual test holds; leaves the
    /// equilibration displacement in `centre` and the tangent refreshed at the equilibrated point.
    /// Returns the residual evaluations used.
    pub(super) fn equilibrate<P: StaticProblem>(
        &mut self,
        p: &mut P,
        st: &SolverState,
        times: &mut PhaseTimes,
        k: usize,
    ) -> Result<usize, SolveError> {
        let conv = self.options.convergence;
        let mut mon = DivergenceMonitor::default();
        let mut r_prev = None;
        let mut rn = 0.0;
        self.centre.copy_from_slice(&self.du_r);
        self.tan.uses = 1;
        for it in 1..=conv.max_iterations {
            for i in 0..self.ut.len() {
                self.ut[i] = st.u[i] + self.centre[i];
            }
            timed(&mut times.residual, &mut times.residuals, || {
                p.residual_into(&self.ut, st.lambda, &mut self.r)
            })?;
            check_finite("residual", &self.r)?;
            rn = norm2(&self.r);
            if mon.record(rn, conv.divergence_window) {
                return Err(SolveError::NotConverged {
                    increment: k,
                    iterations: it,
                    residual: rn,
                    reason: Failure::Diverged,
                });
            }
            let scale =
                conv.residual_scale(st.lambda.abs() * norm2(&self.tan.qhat), p.reaction_norm());
            let done = conv.residual_ok(rn, scale);
            if done || self.tan.wants_refresh(rn, r_prev) {
                self.tan.refresh(p, &self.ut, st.lambda, times, k, it)?;
            }
            if done {
                return Ok(it);
            }
            for (c, r) in self.corr.iter_mut().zip(&self.r) {
                *c = -r;
            }
            self.tan.solve(p, Some(&mut self.corr), times)?;
            for i in 0..self.centre.len() {
                self.centre[i] += self.corr[i];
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
