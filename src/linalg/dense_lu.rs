//! Dense LU with partial pivoting for tiny systems and tests: $PA=LU$ by row-oriented Gaussian
//! elimination, pivot = largest $|a_{ik}|$ in column $k$. A pivot with
//! $|u_{kk}|\le n\,\varepsilon_{mach}\max_{ij}|a_{ij}|$ is treated as zero (singular matrix error).

use super::{LinearSolveError, LinearSolver, check_finite};
use crate::assembly::SparsityPattern;

/// Dense LU (column-major storage of the factors).
#[derive(Clone, Debug, Default)]
pub struct DenseLu {
    n: usize,
    pattern: Option<SparsityPattern>,
    lu: Vec<f64>,
    perm: Vec<usize>,
    /// Row interchanges of the last factorization (parity of the permutation).
    swaps: usize,
    factored: bool,
    /// Solve scratch (sized in `analyze`: a solve allocates nothing).
    y: Vec<f64>,
}

impl DenseLu {
    pub fn new() -> Self {
        Self::default()
    }

    /// Sign of $\det A$ and the number of negative pivots $u_{kk}<0$ of the last successful
    /// factorization ($\det A=(-1)^{\text{swaps}}\prod_k u_{kk}$); `None` before one.
    pub fn determinant_sign(&self) -> Option<(i8, usize)> {
        if !self.factored {
            return None;
        }
        let n = self.n;
        let negative = (0..n).filter(|&k| self.lu[k * n + k] < 0.0).count();
        let sign = if (negative + self.swaps) % 2 == 0 {
            1
        } else {
            -1
        };
        Some((sign, negative))
    }

    #[inline]
    fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.lu[i * self.n + j]
    }
}

impl LinearSolver for DenseLu {
    fn analyze(&mut self, pattern: &SparsityPattern) -> Result<(), LinearSolveError> {
        self.n = pattern.n();
        self.pattern = Some(pattern.clone());
        self.lu = vec![0.0; self.n * self.n];
        self.perm = (0..self.n).collect();
        self.y = vec![0.0; self.n];
        self.factored = false;
        Ok(())
    }

    fn factorize(&mut self, values: &[f64]) -> Result<(), LinearSolveError> {
        self.factored = false;
        let p = self
            .pattern
            .as_ref()
            .ok_or(LinearSolveError::Order("factorize before analyze"))?;
        if values.len() != p.nnz() {
            return Err(LinearSolveError::Dimension {
                what: "matrix values",
                expected: p.nnz(),
                got: values.len(),
            });
        }
        check_finite("matrix value", values)?;
        let n = self.n;
        self.lu.fill(0.0);
        for j in 0..n {
            for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                self.lu[p.row_idx()[k] * n + j] = values[k];
            }
        }
        let amax = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tiny = n as f64 * f64::EPSILON * amax;
        self.swaps = 0;
        for (i, pi) in self.perm.iter_mut().enumerate() {
            *pi = i;
        }
        for k in 0..n {
            let (piv, pval) = (k..n)
                .map(|i| (i, self.lu[i * n + k].abs()))
                .fold((k, -1.0), |a, b| if b.1 > a.1 { b } else { a });
            if !(pval > tiny) {
                return Err(LinearSolveError::Singular { step: k });
            }
            if piv != k {
                for j in 0..n {
                    self.lu.swap(k * n + j, piv * n + j);
                }
                self.perm.swap(k, piv);
                self.swaps += 1;
            }
            let d = self.lu[k * n + k];
            for i in k + 1..n {
                let l = self.lu[i * n + k] / d;
                *self.at(i, k) = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        let u = self.lu[k * n + j];
                        *self.at(i, j) -= l * u;
                    }
                }
            }
        }
        self.factored = true;
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        if !self.factored {
            return Err(LinearSolveError::Order(
                "solve before a successful factorize",
            ));
        }
        let n = self.n;
        if rhs.len() != n {
            return Err(LinearSolveError::Dimension {
                what: "right-hand side",
                expected: n,
                got: rhs.len(),
            });
        }
        check_finite("right-hand side", rhs)?;
        let mut y = std::mem::take(&mut self.y);
        for (y, &p) in y.iter_mut().zip(&self.perm) {
            *y = rhs[p];
        }
        for i in 0..n {
            let s: f64 = (0..i).map(|j| self.lu[i * n + j] * y[j]).sum();
            y[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| self.lu[i * n + j] * y[j]).sum();
            y[i] = (y[i] - s) / self.lu[i * n + i];
        }
        rhs.copy_from_slice(&y);
        self.y = y;
        Ok(())
    }
}
