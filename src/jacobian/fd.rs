//! Forward finite differences (spec §6.1, the talk's "FD" baseline):
//! $$J_{:,j}\approx\frac{R(u+h_je_j)-R(u)}{h_j},\qquad h_j=\sqrt{\varepsilon_{mach}}\,\max(|u_j|,u_{typ}),$$
//! one f64 residual evaluation per column plus one at $u$. The truncation error is $O(h_j\,|R''|)$ and
//! the round-off error $O(\varepsilon_{mach}|R|/h_j)$, so about half of the 16 digits survive in smooth
//! regions, and none across a kink of the law (a secant across a branch change is not a derivative).
//! Entries of the residual difference outside the pattern are ignored (the pattern probe test shows
//! there are none).

use super::{EvalCounts, JacobianBackend, JacobianError, check_dims, check_finite};
use crate::assembly::{Residual, ResidualScratch};

/// Forward-difference Jacobian.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FiniteDiff {
    /// Typical size of an unknown in the step rule; `None`: $\|u\|_\infty$ of the state (1 if zero).
    pub u_typ: Option<f64>,
}

/// Scratch of [`FiniteDiff`].
#[derive(Debug)]
pub struct FdPrepared {
    u: Vec<f64>,
    r0: Vec<f64>,
    r1: Vec<f64>,
    scratch: ResidualScratch<f64>,
}

impl<R: Residual> JacobianBackend<R> for FiniteDiff {
    type Prepared = FdPrepared;

    fn name(&self) -> &'static str {
        "fd"
    }

    fn prepare(&self, sys: &R) -> Result<FdPrepared, JacobianError> {
        let n = sys.n_unknowns();
        Ok(FdPrepared {
            u: vec![0.0; n],
            r0: vec![0.0; n],
            r1: vec![0.0; n],
            scratch: sys.scratch(),
        })
    }

    fn jacobian_into(
        &self,
        prep: &mut FdPrepared,
        sys: &R,
        u: &[f64],
        lambda: f64,
        committed: &[R::History],
        values: &mut [f64],
    ) -> Result<EvalCounts, JacobianError> {
        check_dims(sys, u, values)?;
        let p = sys.pattern();
        let u_typ = self.u_typ.unwrap_or_else(|| {
            let m = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if m > 0.0 { m } else { 1.0 }
        });
        let sqrt_eps = f64::EPSILON.sqrt();
        prep.u.copy_from_slice(u);
        sys.residual_into(&prep.u, lambda, committed, &mut prep.scratch, &mut prep.r0);
        for j in 0..sys.n_unknowns() {
            let h0 = sqrt_eps * u[j].abs().max(u_typ);
            // Make the step exactly representable so that (u+h)−u = h.
            let h = (u[j] + h0) - u[j];
            prep.u[j] = u[j] + h;
            sys.residual_into(&prep.u, lambda, committed, &mut prep.scratch, &mut prep.r1);
            prep.u[j] = u[j];
            for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                let r = p.row_idx()[k];
                values[k] = (prep.r1[r] - prep.r0[r]) / h;
            }
        }
        check_finite(values)?;
        let n = sys.n_unknowns();
        Ok(EvalCounts {
            residual_evaluations: n + 1,
            passes: n + 1,
            colors: n,
            directions_per_pass: 0,
            element_evaluations: 0,
        })
    }
}
