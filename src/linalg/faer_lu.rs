//! Sparse LU on faer 0.24 with symbolic reuse (spec §6.6).
//!
//! `analyze` computes the COLAMD column ordering and the symbolic structure
//! (`faer::sparse::linalg::lu::factorize_symbolic_lu`) once and sizes one scratch buffer
//! ([`MemBuffer`]) for both numeric factorization and solves. `factorize` runs only
//! `SymbolicLu::factorize_numeric_lu` into a persistent `NumericLu` (row pivoting: partial, largest
//! magnitude). With `reuse_symbolic = false` the symbolic analysis is redone at every factorization
//! (the "no symbolic reuse" arm of the ablation).
//!
//! Allocation: faer's *simplicial* numeric LU writes into the `NumericLu` vectors, which keep their
//! capacity, so a refactorization of a matrix with the same fill allocates nothing. Its
//! *supernodal* numeric LU (chosen by faer for larger 3D problems) builds per-supernode work lists
//! on every call and does allocate; [`LuKind`] selects the variant.
//!
//! Determinant sign (for the classical arc-length sign rule, spec §5.4): with [`LuKind::Simplicial`]
//! the factorization runs faer's low-level simplicial LU and keeps its factors, so
//! $\mathrm{sign}\det A=\mathrm{sign}(P_r)\,\mathrm{sign}(Q)\prod_j\mathrm{sign}(u_{jj})$ (from $P_rAQ=LU$, $L$ unit
//! lower triangular) is available through [`FaerLu::determinant_sign`]. faer's high-level
//! `NumericLu` (used for `Auto` and `Supernodal`) does not expose $U$, so those variants report `None`.
//!
//! Singularity: faer reports a structurally missing pivot; a numerically zero pivot yields
//! infinities or, after round-off, a tiny pivot. After each factorization one probe solve
//! $Ax=b$ with a preallocated pseudo-random $b\in[1,2]^n$ gives the condition estimate
//! $\hat\kappa=\|A\|_1\|x\|_\infty/\|b\|_\infty\le\kappa_1(A)$ (up to a factor $n$); a non-finite $x$ or
//! $1/\hat\kappa\le$ `singular_rcond` (default $\varepsilon_{mach}$: no correct digit left in a
//! double-precision solution) is reported as [`LinearSolveError::Singular`] or
//! [`LinearSolveError::NearlySingular`]. The probe costs one
//! solve (a few per cent of a numeric factorization).

use super::{LinearSolveError, LinearSolver, check_finite};
use crate::assembly::SparsityPattern;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::lu::simplicial::{self, SimplicialLu};
use faer::sparse::linalg::lu::{LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::linalg::{LuError, SupernodalThreshold};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// Simplicial, supernodal or faer's automatic choice (by estimated flops per nonzero).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LuKind {
    #[default]
    Auto,
    Simplicial,
    Supernodal,
}

/// Options of [`FaerLu`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaerLuOptions {
    /// Reuse the symbolic analysis across factorizations (false: redo it each time).
    pub reuse_symbolic: bool,
    pub kind: LuKind,
    /// Threads for the numeric factorization (1: sequential).
    pub threads: usize,
    /// Probe solve after each factorization to report numerically singular matrices.
    pub check_singular: bool,
    /// Reciprocal condition estimate at or below which the matrix counts as singular.
    pub singular_rcond: f64,
}

impl Default for FaerLuOptions {
    fn default() -> Self {
        Self {
            reuse_symbolic: true,
            kind: LuKind::Auto,
            threads: 1,
            check_singular: true,
            singular_rcond: f64::EPSILON,
        }
    }
}

/// faer sparse LU behind [`LinearSolver`].
pub struct FaerLu {
    opts: FaerLuOptions,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    mem: MemBuffer,
    mem_req: StackReq,
    probe: Vec<f64>,
    probe_rhs: Vec<f64>,
    factored: bool,
    /// Low-level simplicial factors (kind = Simplicial): LU, row permutation, its inverse.
    simp: SimplicialLu<usize, f64>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    /// Parity of the column ordering (+1/−1), scratch for the row parity, last determinant sign.
    col_parity: i8,
    visited: Vec<bool>,
    det: Option<(i8, usize)>,
}

/// Parity (+1 even, −1 odd) of a permutation given by its forward array; `visited` is scratch.
fn parity(fwd: &[usize], visited: &mut [bool]) -> i8 {
    visited.fill(false);
    let mut odd = false;
    for start in 0..fwd.len() {
        if visited[start] {
            continue;
        }
        let mut len = 0usize;
        let mut i = start;
        while !visited[i] {
            visited[i] = true;
            i = fwd[i];
            len += 1;
        }
        // a cycle of length L is L−1 transpositions
        if len % 2 == 0 {
            odd = !odd;
        }
    }
    if odd { -1 } else { 1 }
}

impl std::fmt::Debug for FaerLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaerLu")
            .field("opts", &self.opts)
            .field("n", &self.n)
            .field("nnz", &self.row_idx.len())
            .field("factored", &self.factored)
            .finish()
    }
}

fn backend(e: impl std::fmt::Debug) -> LinearSolveError {
    LinearSolveError::Backend(format!("{e:?}"))
}

impl FaerLu {
    pub fn new(opts: FaerLuOptions) -> Self {
        Self {
            opts,
            n: 0,
            col_ptr: vec![0],
            row_idx: Vec::new(),
            symbolic: None,
            numeric: NumericLu::new(),
            mem: MemBuffer::new(StackReq::empty()),
            mem_req: StackReq::empty(),
            probe: Vec::new(),
            probe_rhs: Vec::new(),
            factored: false,
            simp: SimplicialLu::new(),
            row_fwd: Vec::new(),
            row_inv: Vec::new(),
            col_parity: 1,
            visited: Vec::new(),
            det: None,
        }
    }

    /// Whether the low-level simplicial path (factors kept, determinant sign known) is used.
    fn keeps_factors(&self) -> bool {
        self.opts.kind == LuKind::Simplicial
    }

    /// Sign of $\det A$ and the number of negative pivots $u_{jj}<0$ of the last successful
    /// factorization; `None` before one or when the factors are not kept (kind ≠ Simplicial).
    /// A zero pivot gives sign 0.
    pub fn determinant_sign(&self) -> Option<(i8, usize)> {
        if self.factored { self.det } else { None }
    }

    pub fn options(&self) -> &FaerLuOptions {
        &self.opts
    }

    fn par(&self) -> Par {
        if self.opts.threads <= 1 {
            Par::Seq
        } else {
            Par::rayon(self.opts.threads)
        }
    }

    fn symbolic_ref(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }

    /// Symbolic factorization and scratch sizing (the buffer only grows).
    fn run_symbolic(&mut self) -> Result<(), LinearSolveError> {
        let threshold = match self.opts.kind {
            LuKind::Auto => SupernodalThreshold::AUTO,
            LuKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
            LuKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
        };
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let sym = factorize_symbolic_lu(self.symbolic_ref(), params).map_err(backend)?;
        let par = self.par();
        let n = self.n;
        let req = StackReq::any_of(&[
            sym.factorize_numeric_lu_scratch::<f64>(par, Default::default()),
            sym.solve_in_place_scratch::<f64>(1, par),
            simplicial::factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
            simplicial::solve_in_place_scratch::<usize, f64>(n, 1, par),
        ]);
        self.visited.resize(n, false);
        self.col_parity = parity(sym.col_perm().arrays().0, &mut self.visited);
        if req.unaligned_bytes_required() > self.mem_req.unaligned_bytes_required() {
            self.mem = MemBuffer::try_new(req).map_err(backend)?;
            self.mem_req = req;
        }
        self.symbolic = Some(sym);
        Ok(())
    }

    fn solve_raw(&mut self, rhs: &mut [f64]) {
        let par = self.par();
        let sym = self.symbolic.as_ref().expect("factored");
        let mat = MatMut::from_column_major_slice_mut(rhs, self.n, 1);
        if self.keeps_factors() {
            let rp = PermRef::new_checked(&self.row_fwd, &self.row_inv, self.n);
            self.simp.solve_in_place_with_conj(
                rp,
                sym.col_perm(),
                Conj::No,
                mat,
                par,
                MemStack::new(&mut self.mem),
            );
            return;
        }
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(sym, &self.numeric);
        lu.solve_in_place_with_conj(Conj::No, mat, par, MemStack::new(&mut self.mem));
    }
}

impl LinearSolver for FaerLu {
    fn analyze(&mut self, pattern: &SparsityPattern) -> Result<(), LinearSolveError> {
        self.n = pattern.n();
        self.col_ptr.clear();
        self.col_ptr.extend_from_slice(pattern.col_ptr());
        self.row_idx.clear();
        self.row_idx.extend_from_slice(pattern.row_idx());
        self.probe = vec![1.0; self.n];
        self.probe_rhs = (0..self.n)
            .map(|i| 1.0 + ((i as f64 * 0.618_033_988_749_895).fract()))
            .collect();
        self.factored = false;
        self.run_symbolic()
    }

    fn factorize(&mut self, values: &[f64]) -> Result<(), LinearSolveError> {
        self.factored = false;
        if self.symbolic.is_none() {
            return Err(LinearSolveError::Order("factorize before analyze"));
        }
        if values.len() != self.row_idx.len() {
            return Err(LinearSolveError::Dimension {
                what: "matrix values",
                expected: self.row_idx.len(),
                got: values.len(),
            });
        }
        check_finite("matrix value", values)?;
        if !self.opts.reuse_symbolic {
            self.run_symbolic()?;
        }
        let par = self.par();
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(
                self.n,
                self.n,
                &self.col_ptr,
                None,
                &self.row_idx,
            ),
            values,
        );
        let sym = self.symbolic.as_ref().expect("analysed");
        let result = if self.keeps_factors() {
            self.row_fwd.resize(self.n, 0);
            self.row_inv.resize(self.n, 0);
            simplicial::factorize_simplicial_numeric_lu(
                &mut self.row_fwd,
                &mut self.row_inv,
                &mut self.simp,
                a,
                sym.col_perm(),
                MemStack::new(&mut self.mem),
            )
        } else {
            sym.factorize_numeric_lu(
                &mut self.numeric,
                a,
                par,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .map(|_| ())
        };
        self.det = None;
        match result {
            Ok(()) => {}
            Err(LuError::SymbolicSingular { index }) => {
                return Err(LinearSolveError::Singular { step: index });
            }
            Err(e) => return Err(backend(e)),
        }
        if self.keeps_factors() {
            let u = self.simp.u_factor_unsorted();
            let (mut negative, mut zero) = (0usize, false);
            for j in 0..self.n {
                let rows = u.symbolic().row_idx_of_col_raw(j);
                let vals = u.val_of_col(j);
                let d = rows
                    .iter()
                    .zip(vals)
                    .find(|(r, _)| **r == j)
                    .map_or(0.0, |(_, v)| *v);
                zero |= d == 0.0;
                negative += (d < 0.0) as usize;
            }
            let rp = parity(&self.row_fwd, &mut self.visited);
            let sign = if zero {
                0
            } else {
                let s = rp * self.col_parity;
                if negative % 2 == 0 { s } else { -s }
            };
            self.det = Some((sign, negative));
        }
        if self.opts.check_singular && self.n > 0 {
            let mut probe = std::mem::take(&mut self.probe);
            probe.copy_from_slice(&self.probe_rhs);
            self.solve_raw(&mut probe);
            let bad = probe.iter().position(|x| !x.is_finite());
            let xmax = probe.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            self.probe = probe;
            if let Some(step) = bad {
                return Err(LinearSolveError::Singular { step });
            }
            // ‖A‖₁: largest column sum of |a_ij|; ‖b‖∞ ≤ 2.
            let mut a1 = 0.0f64;
            for j in 0..self.n {
                a1 = a1.max(
                    values[self.col_ptr[j]..self.col_ptr[j + 1]]
                        .iter()
                        .map(|v| v.abs())
                        .sum(),
                );
            }
            let bmax = self.probe_rhs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let kappa = a1 * xmax / bmax;
            if !(1.0 / kappa > self.opts.singular_rcond) {
                return Err(LinearSolveError::NearlySingular { rcond: 1.0 / kappa });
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
        if rhs.len() != self.n {
            return Err(LinearSolveError::Dimension {
                what: "right-hand side",
                expected: self.n,
                got: rhs.len(),
            });
        }
        check_finite("right-hand side", rhs)?;
        self.solve_raw(rhs);
        if let Some(step) = rhs.iter().position(|x| !x.is_finite()) {
            return Err(LinearSolveError::Singular { step });
        }
        Ok(())
    }
}
