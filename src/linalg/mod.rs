//! Linear solvers for the tangent systems $K_T\,\delta u = b$ (spec §6.6).
//!
//! The pattern is fixed for a whole run, so the solver is split as the pattern is: [`LinearSolver::analyze`]
//! once (fill-reducing ordering and symbolic factorization), [`LinearSolver::factorize`] every
//! iteration (numeric values only), [`LinearSolver::solve_in_place`] one or more times per
//! factorization (the bordered arc-length solve needs two). The tangent is non-symmetric and may be
//! indefinite on softening branches, hence LU with pivoting: partial (faer's LU) or restricted to the
//! supernode blocks of the symmetric structure (the multifrontal LU, with a backward-error check).
//!
//! Orderings ([`ordering`]): COLAMD, AMD and METIS nested dissection of the node graph. Nested
//! dissection with [`LuKind::Multifrontal`] is the fast combination on large 3D tangents; all
//! orderings and kinds give the dense LU's solution to round-off (`tests/linalg_ordering.rs`).
//!
//! A singular or non-finite matrix is an error value ([`LinearSolveError`]), never a panic, so the
//! cut-back logic can match on it.

pub mod any;
pub mod dense_lu;
pub mod faer_lu;
pub mod gmres;
pub mod matrix_market;
pub mod multifrontal;
pub mod ordering;
pub mod pcg;

pub use any::AnySolver;
pub use dense_lu::DenseLu;
pub use faer_lu::{FaerLu, FaerLuOptions, LuKind};
pub use gmres::{Gmres, GmresOptions, GmresReport, KrylovOperator};
pub use matrix_market::{read_matrix_market, write_matrix_market};
pub use ordering::{FactorCounts, LuOrdering};
pub use pcg::{PcgReport, pcg};

use crate::assembly::SparsityPattern;
use thiserror::Error;

/// Errors of the linear solvers.
#[derive(Debug, Error, PartialEq)]
pub enum LinearSolveError {
    /// No usable pivot: the matrix is (numerically) singular.
    #[error("singular matrix: no usable pivot at elimination step {step}")]
    Singular { step: usize },
    /// The factorization completed but the reciprocal condition estimate is at or below the
    /// threshold: the solution would carry no correct digit.
    #[error("numerically singular matrix: reciprocal condition estimate {rcond:e}")]
    NearlySingular { rcond: f64 },
    /// The restricted-pivoting factorization ([`LuKind::Multifrontal`]) solved the probe with a
    /// backward error above `FaerLuOptions::max_backward_error`: pivots outside a supernode's
    /// block would have been needed; use a kind with partial pivoting.
    #[error("unstable restricted-pivoting LU: probe backward error {backward_error:e}")]
    Unstable { backward_error: f64 },
    /// A matrix or right-hand-side entry is NaN or infinite.
    #[error("non-finite {what} at index {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// `factorize` before `analyze`, or `solve_in_place` before `factorize`.
    #[error(
        "conjugate gradients did not converge in {iterations} iterations (relative residual {residual:e})"
    )]
    NotConverged { iterations: usize, residual: f64 },
    #[error("solver used out of order: {0}")]
    Order(&'static str),
    /// An error reported by the sparse backend (e.g. out of memory).
    #[error("sparse LU backend: {0}")]
    Backend(String),
}

/// Analyze once, factorize every iteration, solve in place.
pub trait LinearSolver {
    /// Symbolic analysis of the (fixed) pattern.
    fn analyze(&mut self, pattern: &SparsityPattern) -> Result<(), LinearSolveError>;
    /// Numeric factorization of the matrix with CSC `values` in the analysed pattern.
    fn factorize(&mut self, values: &[f64]) -> Result<(), LinearSolveError>;
    /// Overwrites `rhs` with $A^{-1}$ `rhs`.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError>;
}

impl LinearSolveError {
    /// Whether the error says the matrix is (numerically) singular.
    pub fn is_singular(&self) -> bool {
        matches!(self, Self::Singular { .. } | Self::NearlySingular { .. })
    }
}

/// Index of the first non-finite entry, as an error.
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), LinearSolveError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(LinearSolveError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// $\|Ax-b\|_2/\|b\|_2$ for a CSC matrix.
pub fn relative_residual(p: &SparsityPattern, values: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut ax = vec![0.0; p.n()];
    p.mul_vec(values, x, &mut ax);
    let num: f64 = ax
        .iter()
        .zip(b)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|b| b * b).sum::<f64>().sqrt();
    if den > 0.0 { num / den } else { num }
}
