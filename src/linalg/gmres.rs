//! Restarted, right-preconditioned (flexible) GMRES for $Ax=b$ with $A$ given as a product and the
//! preconditioner $M^{-1}$ as an in-place solve (for the static solver: the exact current tangent
//! and the LU factorization of an earlier one, [`crate::solve::TangentPolicy::Krylov`]).
//!
//! One cycle of GMRES($m$) from $x_0$ (Saad, *Iterative Methods for Sparse Linear Systems*, §9.4):
//! $r_0=b-Ax_0$, $\beta=\|r_0\|_2$, $v_1=r_0/\beta$; for $j=1..m$:
//! $z_j=M^{-1}v_j$, $w=Az_j$, modified Gram–Schmidt $h_{ij}=w^Tv_i$, $w\mathrel{-}=h_{ij}v_i$
//! ($i\le j$), $h_{j+1,j}=\|w\|_2$, $v_{j+1}=w/h_{j+1,j}$. Givens rotations reduce the
//! $(j+1)\times j$ Hessenberg matrix $\bar H_j$ to upper triangular form; the rotated right-hand side
//! $g=Q_j\beta e_1$ gives the residual norm $\|b-Ax_j\|_2=|g_{j+1}|$ without forming $x_j$. At the end
//! of the cycle $y=\arg\min\|\beta e_1-\bar H_jy\|$ by back substitution and
//! $x=x_0+\sum_j y_jz_j$. The $z_j$ are kept (flexible variant) so that the update costs no further
//! preconditioner solve; memory $2m+1$ vectors of length $n$.
//!
//! Stopping: $\|b-Ax\|_2\le$ `tolerance` $\|b\|_2$ (right preconditioning minimizes the *true*
//! residual, so the test is on the system itself, not on a preconditioned one), or `max_iterations`
//! products in total (then the caller decides — the static solver refactorizes). $b=0$ gives $x=0$.
//! A zero $h_{j+1,j}$ (lucky breakdown) ends the cycle with the exact solution in the subspace.
//!
//! Allocation: [`Gmres::resize`] sizes every buffer; [`Gmres::solve`] allocates nothing.

/// $y=Ax$ and $v\leftarrow M^{-1}v$, with the caller's error type.
pub trait KrylovOperator {
    type Error;
    /// $y=Ax$ (overwrites `y`).
    fn apply(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), Self::Error>;
    /// $v\leftarrow M^{-1}v$.
    fn precondition(&mut self, v: &mut [f64]) -> Result<(), Self::Error>;
}

/// Options of [`Gmres`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresOptions {
    /// Krylov dimension $m$ of one cycle.
    pub restart: usize,
    /// Largest total number of iterations (products with $A$ inside cycles).
    pub max_iterations: usize,
    /// Relative residual $\|b-Ax\|_2/\|b\|_2$ to reach.
    pub tolerance: f64,
}

/// Outcome of [`Gmres::solve`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GmresReport {
    /// Iterations used (each one product with $A$ and one preconditioner solve).
    pub iterations: usize,
    /// $\|b-Ax\|_2/\|b\|_2$ from the rotated right-hand side (exact in exact arithmetic).
    pub relative_residual: f64,
    /// Whether `tolerance` was reached within `max_iterations` with finite values.
    pub converged: bool,
}

/// Work space of GMRES($m$) for systems of size $n$. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct Gmres {
    n: usize,
    m: usize,
    /// Orthonormal basis $v_1..v_{m+1}$, column by column.
    v: Vec<f64>,
    /// Preconditioned directions $z_j=M^{-1}v_j$.
    z: Vec<f64>,
    /// Hessenberg matrix, column-major $(m+1)\times m$, triangularized in place.
    h: Vec<f64>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Gmres {
    /// Sizes the buffers for $n$ unknowns and Krylov dimension `restart` (at least 1).
    pub fn resize(&mut self, n: usize, restart: usize) {
        let m = restart.max(1);
        self.n = n;
        self.m = m;
        self.v.clear();
        self.v.resize((m + 1) * n, 0.0);
        self.z.clear();
        self.z.resize(m * n, 0.0);
        self.h.clear();
        self.h.resize((m + 1) * m, 0.0);
        for b in [&mut self.cs, &mut self.sn, &mut self.y] {
            b.clear();
            b.resize(m, 0.0);
        }
        self.g.clear();
        self.g.resize(m + 1, 0.0);
        self.r.clear();
        self.r.resize(n, 0.0);
    }

    /// Number of unknowns the buffers are sized for.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the buffers are sized for zero unknowns.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Solves $Ax=b$ from the initial guess in `x` (overwritten with the result). `opts.restart`
    /// is capped at the size given to [`Gmres::resize`]. An error of the operator is returned as
    /// is; non-convergence is a report with `converged = false` (and `x` the last iterate).
    pub fn solve<O: KrylovOperator>(
        &mut self,
        op: &mut O,
        b: &[f64],
        x: &mut [f64],
        opts: &GmresOptions,
    ) -> Result<GmresReport, O::Error> {
        let n = self.n;
        assert!(
            b.len() == n && x.len() == n,
            "GMRES work space sized for {n} unknowns, got b {} and x {}",
            b.len(),
            x.len()
        );
        let m = opts.restart.clamp(1, self.m);
        let bnorm = dot(b, b).sqrt();
        if bnorm == 0.0 {
            x.fill(0.0);
            return Ok(GmresReport {
                iterations: 0,
                relative_residual: 0.0,
                converged: true,
            });
        }
        let target = opts.tolerance * bnorm;
        let mut total = 0usize;
        let mut zero_start = x.iter().all(|&v| v == 0.0);
        loop {
            // r = b − A x
            if zero_start {
                self.r.copy_from_slice(b);
                zero_start = false;
            } else {
                op.apply(x, &mut self.r)?;
                for (r, b) in self.r.iter_mut().zip(b) {
                    *r = b - *r;
                }
            }
            let beta = dot(&self.r, &self.r).sqrt();
            let rel = beta / bnorm;
            if !rel.is_finite() {
                return Ok(GmresReport {
                    iterations: total,
                    relative_residual: rel,
                    converged: false,
                });
            }
            if beta <= target || total >= opts.max_iterations {
                return Ok(GmresReport {
                    iterations: total,
                    relative_residual: rel,
                    converged: beta <= target,
                });
            }
            self.g.fill(0.0);
            self.g[0] = beta;
            for (v, r) in self.v[..n].iter_mut().zip(&self.r) {
                *v = r / beta;
            }
            let mut cols = 0usize;
            let mut resid = beta;
            for j in 0..m {
                // z_j = M⁻¹ v_j, w = A z_j (w stored as v_{j+1})
                {
                    let (head, tail) = self.v.split_at_mut((j + 1) * n);
                    let zj = &mut self.z[j * n..(j + 1) * n];
                    zj.copy_from_slice(&head[j * n..]);
                    op.precondition(zj)?;
                    op.apply(zj, &mut tail[..n])?;
                }
                let hcol = &mut self.h[j * (self.m + 1)..(j + 1) * (self.m + 1)];
                for (i, h) in hcol.iter_mut().enumerate().take(j + 1) {
                    let (head, tail) = self.v.split_at_mut((j + 1) * n);
                    let vi = &head[i * n..(i + 1) * n];
                    let w = &mut tail[..n];
                    let hij = dot(w, vi);
                    *h = hij;
                    for (w, v) in w.iter_mut().zip(vi) {
                        *w -= hij * v;
                    }
                }
                let wn = {
                    let w = &self.v[(j + 1) * n..(j + 2) * n];
                    dot(w, w).sqrt()
                };
                hcol[j + 1] = wn;
                if wn > 0.0 {
                    for w in &mut self.v[(j + 1) * n..(j + 2) * n] {
                        *w /= wn;
                    }
                }
                // previous rotations on the new column, then the one that zeroes h_{j+1,j}
                for i in 0..j {
                    let (c, s) = (self.cs[i], self.sn[i]);
                    let (a, b) = (hcol[i], hcol[i + 1]);
                    hcol[i] = c * a + s * b;
                    hcol[i + 1] = -s * a + c * b;
                }
                let (a, b) = (hcol[j], hcol[j + 1]);
                let rho = a.hypot(b);
                let (c, s) = if rho > 0.0 {
                    (a / rho, b / rho)
                } else {
                    (1.0, 0.0)
                };
                self.cs[j] = c;
                self.sn[j] = s;
                hcol[j] = rho;
                hcol[j + 1] = 0.0;
                let gj = self.g[j];
                self.g[j] = c * gj;
                self.g[j + 1] = -s * gj;
                resid = self.g[j + 1].abs();
                total += 1;
                cols = j + 1;
                if !resid.is_finite()
                    || resid <= target
                    || wn == 0.0
                    || total >= opts.max_iterations
                {
                    break;
                }
            }
            // back substitution H y = g on the first `cols` columns; x += Σ y_j z_j
            let ld = self.m + 1;
            for i in (0..cols).rev() {
                let mut s = self.g[i];
                for k in i + 1..cols {
                    s -= self.h[k * ld + i] * self.y[k];
                }
                let d = self.h[i * ld + i];
                self.y[i] = if d != 0.0 { s / d } else { 0.0 };
            }
            for k in 0..cols {
                let yk = self.y[k];
                for (x, z) in x.iter_mut().zip(&self.z[k * n..(k + 1) * n]) {
                    *x += yk * z;
                }
            }
            if !resid.is_finite() {
                return Ok(GmresReport {
                    iterations: total,
                    relative_residual: resid / bnorm,
                    converged: false,
                });
            }
            if resid <= target {
                return Ok(GmresReport {
                    iterations: total,
                    relative_residual: resid / bnorm,
                    converged: true,
                });
            }
            // restart (or report the cap at the top of the loop with the true residual)
        }
    }
}
