//! Sparse LU with symbolic reuse (spec §6.6): faer 0.24's LU with partial pivoting, or the
//! multifrontal LU on the symmetric structure ([`super::multifrontal`]).
//!
//! `analyze` computes the column ordering ([`LuOrdering`]: faer's COLAMD, or AMD / METIS nested
//! dissection of the node graph, [`super::ordering`]) and the symbolic structure once and sizes
//! one scratch buffer ([`MemBuffer`]) for numeric factorization and solves. `factorize` runs only
//! the numeric factorization into persistent storage. With `reuse_symbolic = false` ordering and
//! symbolic analysis are redone at every factorization (the "no symbolic reuse" arm of the
//! ablation).
//!
//! Variants ([`LuKind`]):
//! - `Auto`, `Supernodal` with COLAMD: faer's `SymbolicLu`/`NumericLu` (row pivoting: partial,
//!   largest magnitude), as before.
//! - `Auto`, `Supernodal` with AMD or nested dissection: faer's low-level supernodal LU
//!   (`factorize_supernodal_symbolic_lu` from the column elimination tree and column counts of
//!   $AQ$, `factorize_supernodal_numeric_lu` with a persistent $A^\top$ filled through a slot map).
//!   Partial pivoting picks rows off the diagonal, so the symmetric ordering does not carry over
//!   to the factors: on LDPM tangents the fill is *larger* than with COLAMD (measured in
//!   `tests/linalg_ordering.rs` and `examples/lu_orderings.rs`). Kept for the ablation.
//! - `Simplicial` (any ordering): faer's low-level simplicial LU with the factors kept.
//! - `Multifrontal` (any ordering, applied symmetrically): static symmetric structure, pivoting
//!   inside each supernode's block, the fast choice with nested dissection.
//!
//! Allocation: the simplicial and the multifrontal numeric LU write into storage sized once, so a
//! refactorization of a matrix with the same fill allocates nothing. faer's *supernodal* numeric
//! LU builds per-supernode work lists on every call and allocates (a few tens of allocations per
//! factorization on the test lattices, counted in `tests/linalg_ordering.rs`).
//!
//! Determinant sign (for the classical arc-length sign rule, spec §5.4): with `Simplicial`,
//! $\mathrm{sign}\det A=\mathrm{sign}(P_r)\,\mathrm{sign}(Q)\prod_j\mathrm{sign}(u_{jj})$ (from $P_rAQ=LU$,
//! $L$ unit lower triangular); with `Multifrontal`, $\det A=\det(QAQ^\top)$ and the sign is the
//! product of the block pivot parities and the pivot signs. Both are available through
//! [`FaerLu::determinant_sign`]. faer's `Auto`/`Supernodal` factors are private, so those report
//! `None`.
//!
//! Threads: `threads > 1` runs faer's numeric kernels on `Par::rayon`. The multifrontal LU gives
//! bitwise the same factors for every thread count (fronts in a fixed order; faer's dense kernels
//! split over output blocks; see [`super::multifrontal`], *Threads*). The nested-dissection
//! ordering is the same whatever else runs in the process (METIS calls are serialized, see
//! [`super::ordering::nested_dissection_blocks`]). faer's supernodal LU with AMD/nested
//! dissection is not bitwise thread-independent (differences at round-off, a few ε·κ); with
//! COLAMD it was on the test lattices, which is observed, not guaranteed.
//!
//! Singularity: faer reports a structurally missing pivot; a numerically zero pivot yields
//! infinities or, after round-off, a tiny pivot. After each factorization one probe solve
//! $Ax=b$ with a preallocated pseudo-random $b\in\[1,2\]^n$ gives the condition estimate
//! $\hat\kappa=\|A\|_1\|x\|_\infty/\|b\|_\infty\le\kappa_1(A)$ (up to a factor $n$); a non-finite $x$ or
//! $1/\hat\kappa\le$ `singular_rcond` (default $\varepsilon_{mach}$: no correct digit left in a
//! double-precision solution) is reported as [`LinearSolveError::Singular`] or
//! [`LinearSolveError::NearlySingular`]. For `Multifrontal` the probe's backward error
//! $\|Ax-b\|_\infty/(\|A\|_\infty\|x\|_\infty+\|b\|_\infty)$ must also stay below
//! `max_backward_error`, else [`LinearSolveError::Unstable`] (restricted pivoting was not enough).
//! The probe costs one solve and one product with $A$ (a few per cent of a numeric
//! factorization).
//!
//! Fallback (`FaerLuOptions::fallback`): a multifrontal factorization that is unstable, or
//! singular or nearly so (with pivots restricted to a block, a zero pivot does not mean that $A$
//! is singular), is redone by a second, partial-pivoting LU of the same matrix, whose verdict
//! then stands (a singular $A$ costs one extra factorization), analysed on first use and kept (its later
//! refactorizations reuse that analysis), which then serves the solves until the next
//! factorization; the next factorization tries the multifrontal LU again. `Auto` (the default)
//! is faer's COLAMD LU — the fastest partial-pivoting variant on these tangents, but without a
//! determinant sign for that factorization; `Simplicial` keeps the ordering and the sign (slower
//! on large tangents); `None` returns the error. [`FaerLu::fallbacks`] counts them.

use super::multifrontal::{FactorScalar, Multifrontal};
use super::ordering::{self, FactorCounts, LuOrdering};
use super::{LinearSolveError, LinearSolver, check_finite};
use crate::assembly::SparsityPattern;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::simplicial::EliminationTreeRef;
use faer::sparse::linalg::lu::simplicial::{self, SimplicialLu};
use faer::sparse::linalg::lu::supernodal::{self, SupernodalLu, SymbolicSupernodalLu};
use faer::sparse::linalg::lu::{LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::linalg::qr;
use faer::sparse::linalg::{LuError, SupernodalThreshold};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// faer's simplicial, supernodal or automatic choice (by estimated flops per nonzero), all with
/// partial pivoting; or the multifrontal LU on the symmetric structure with pivoting restricted to
/// each supernode's block ([`super::multifrontal`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LuKind {
    #[default]
    Auto,
    Simplicial,
    Supernodal,
    Multifrontal,
}

/// Options of [`FaerLu`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaerLuOptions {
    /// Reuse the symbolic analysis across factorizations (false: redo it each time).
    pub reuse_symbolic: bool,
    pub kind: LuKind,
    /// Fill-reducing column ordering.
    pub ordering: LuOrdering,
    /// Threads for the numeric factorization (1: sequential).
    pub threads: usize,
    /// Probe solve after each factorization to report numerically singular matrices.
    pub check_singular: bool,
    /// Reciprocal condition estimate at or below which the matrix counts as singular.
    pub singular_rcond: f64,
    /// Largest accepted backward error $\|Ax-b\|_\infty/(\|A\|_\infty\|x\|_\infty+\|b\|_\infty)$
    /// of the probe solve for the restricted-pivoting [`LuKind::Multifrontal`]; above it the
    /// factorization is reported as [`LinearSolveError::Unstable`].
    pub max_backward_error: f64,
    /// [`LuKind::Multifrontal`] only: store the factors in single precision (`f32`), for a
    /// preconditioner (`tangent = "krylov"`): the solves are then accurate to single precision
    /// only, and the probe's thresholds (`singular_rcond`, `max_backward_error`) are scaled by
    /// $\varepsilon_{32}/\varepsilon_{64}$.
    pub single: bool,
    /// What a [`LuKind::Multifrontal`] factorization that is [`LinearSolveError::Unstable`] (or
    /// singular: restricted pivoting may miss the pivot) is redone with (partial pivoting): `Some(LuKind::Simplicial)` on the same ordering (keeps the
    /// determinant sign), `Some(LuKind::Auto | LuKind::Supernodal)` faer's COLAMD LU (faster, no
    /// determinant sign), `None` to return the error.
    pub fallback: Option<LuKind>,
}

impl Default for FaerLuOptions {
    fn default() -> Self {
        Self {
            reuse_symbolic: true,
            kind: LuKind::Auto,
            ordering: LuOrdering::Colamd,
            threads: 1,
            check_singular: true,
            singular_rcond: f64::EPSILON,
            // a backward-stable LU reaches a few hundred ε; 1e-10 flags pivot growth of ~1e5
            max_backward_error: 1e-10,
            single: false,
            fallback: Some(LuKind::Auto),
        }
    }
}

/// Which factorization the analysis chose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    /// faer's `SymbolicLu`/`NumericLu` (COLAMD, `Auto` or `Supernodal`).
    HighLevel,
    /// Low-level simplicial LU with the kept factors (any ordering).
    Simplicial,
    /// Low-level supernodal LU with a given column ordering (AMD, nested dissection).
    Supernodal,
    /// Multifrontal LU on the symmetric structure (restricted pivoting).
    Multifrontal,
}

/// The multifrontal factors in double or single precision ([`FaerLuOptions::single`]).
enum Mf {
    Double(Multifrontal<f64>),
    Single(Multifrontal<f32>),
}

impl Mf {
    fn fwd(&self) -> &[usize] {
        match self {
            Mf::Double(m) => &m.fwd,
            Mf::Single(m) => &m.fwd,
        }
    }
    fn counts(&self) -> (usize, f64) {
        match self {
            Mf::Double(m) => (m.nnz_lu, m.flops),
            Mf::Single(m) => (m.nnz_lu, m.flops),
        }
    }
    fn factorize(&mut self, values: &[f64], par: Par) -> Result<(i8, usize), LinearSolveError> {
        match self {
            Mf::Double(m) => m.factorize(values, par),
            Mf::Single(m) => m.factorize(values, par),
        }
    }
    fn solve_splits(&self) -> bool {
        match self {
            Mf::Double(m) => m.solve_splits(),
            Mf::Single(m) => m.solve_splits(),
        }
    }
    fn solve_in_place(&mut self, rhs: &mut [f64], par: Par) {
        match self {
            Mf::Double(m) => m.solve_in_place_par(rhs, par),
            Mf::Single(m) => m.solve_in_place_par(rhs, par),
        }
    }
    /// $\varepsilon$ of the stored factors over $\varepsilon_{64}$ (the scale of the probe's
    /// thresholds).
    fn eps_ratio(&self) -> f64 {
        match self {
            Mf::Double(_) => 1.0,
            Mf::Single(_) => <f32 as FactorScalar>::EPS / f64::EPSILON,
        }
    }
}

/// faer sparse LU behind [`LinearSolver`].
pub struct FaerLu {
    opts: FaerLuOptions,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    path: Path,
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    /// Column ordering (forward, inverse) of every path.
    col_fwd: Vec<usize>,
    col_inv: Vec<usize>,
    /// Low-level supernodal structure and factors, and $A^\top$ (pattern, slot of each entry in
    /// $A$'s values, values) which the supernodal LU reads next to $A$.
    sn_symbolic: Option<SymbolicSupernodalLu<usize>>,
    sn: SupernodalLu<usize, f64>,
    at_ptr: Vec<usize>,
    at_idx: Vec<usize>,
    at_slot: Vec<usize>,
    at_val: Vec<f64>,
    mf: Option<Mf>,
    /// Scratch for the probe's residual.
    resid: Vec<f64>,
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
    /// The partial-pivoting LU that takes over an unstable multifrontal factorization (analysed on
    /// first use), and whether it holds the current factors.
    fallback: Option<Box<FaerLu>>,
    on_fallback: bool,
    fallbacks: usize,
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
            .field("path", &self.path)
            .field("factored", &self.factored)
            .finish()
    }
}

fn backend(e: impl std::fmt::Debug) -> LinearSolveError {
    LinearSolveError::Backend(format!("{e:?}"))
}

/// Column elimination tree of $AQ$ (the elimination tree of $Q^\top A^\top A Q$), the column counts
/// $c_j$ of the Cholesky factor of $Q^\top A^\top A Q$ (diagonal included) and, per row of $A$, the
/// first column of $AQ$ it appears in (faer's `min_col`).
struct AtaStructure {
    etree: Vec<isize>,
    col_counts: Vec<usize>,
    min_col: Vec<usize>,
}

fn ata_structure(
    a: SymbolicSparseColMatRef<'_, usize>,
    at: SymbolicSparseColMatRef<'_, usize>,
    perm: PermRef<'_, usize>,
) -> Result<AtaStructure, LinearSolveError> {
    let n = a.ncols();
    let mut etree = vec![0usize; n];
    let mut post = vec![0usize; n];
    let mut col_counts = vec![0usize; n];
    let mut min_col = vec![0usize; n];
    let req = StackReq::any_of(&[
        qr::col_etree_scratch::<usize>(n, n),
        qr::postorder_scratch::<usize>(n),
        qr::column_counts_aat_scratch::<usize>(n, n),
    ]);
    let mut mem = MemBuffer::try_new(req).map_err(backend)?;
    let et = qr::col_etree(a, Some(perm), &mut etree, MemStack::new(&mut mem));
    qr::postorder(&mut post, et, MemStack::new(&mut mem));
    qr::column_counts_ata(
        &mut col_counts,
        &mut min_col,
        at,
        Some(perm),
        et,
        &post,
        MemStack::new(&mut mem),
    );
    Ok(AtaStructure {
        etree: etree.into_iter().map(|x| x as isize).collect(),
        col_counts,
        min_col,
    })
}

/// [`FactorCounts`] from Cholesky column counts $c_j$ (diagonal included).
fn counts_from_columns(col_counts: &[usize]) -> FactorCounts {
    let mut out = FactorCounts {
        nnz_lu: 0.0,
        flops: 0.0,
    };
    for &c in col_counts {
        let c = c as f64;
        out.nnz_lu += 2.0 * c - 1.0;
        out.flops += (c - 1.0) + 2.0 * (c - 1.0) * (c - 1.0);
    }
    out
}

impl FaerLu {
    pub fn new(opts: FaerLuOptions) -> Self {
        Self {
            opts,
            n: 0,
            col_ptr: vec![0],
            row_idx: Vec::new(),
            path: Path::HighLevel,
            symbolic: None,
            numeric: NumericLu::new(),
            col_fwd: Vec::new(),
            col_inv: Vec::new(),
            sn_symbolic: None,
            sn: SupernodalLu::new(),
            at_ptr: vec![0],
            at_idx: Vec::new(),
            at_slot: Vec::new(),
            at_val: Vec::new(),
            mf: None,
            resid: Vec::new(),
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
            fallback: None,
            on_fallback: false,
            fallbacks: 0,
        }
    }

    /// Factorizations that the fallback LU redid (unstable multifrontal factorizations).
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// Whether the last successful factorization is the fallback's.
    pub fn used_fallback(&self) -> bool {
        self.factored && self.on_fallback
    }

    /// Redoes an unstable multifrontal factorization with the fallback LU.
    fn factorize_fallback(&mut self, values: &[f64], kind: LuKind) -> Result<(), LinearSolveError> {
        if self.fallback.is_none() {
            let (ordering, kind) = match kind {
                LuKind::Simplicial => (self.opts.ordering, LuKind::Simplicial),
                // faer's COLAMD path: the fastest partial-pivoting LU measured on these tangents
                _ => (LuOrdering::Colamd, LuKind::Auto),
            };
            let mut lu = FaerLu::new(FaerLuOptions {
                kind,
                ordering,
                fallback: None,
                ..self.opts
            });
            let pattern = SparsityPattern::new(self.n, self.col_ptr.clone(), self.row_idx.clone())
                .map_err(backend)?;
            lu.analyze(&pattern)?;
            self.fallback = Some(Box::new(lu));
        }
        let lu = self.fallback.as_mut().expect("created above");
        lu.factorize(values)?;
        self.det = lu.det;
        self.on_fallback = true;
        self.fallbacks += 1;
        self.factored = true;
        Ok(())
    }

    /// Whether the low-level simplicial path (factors kept, determinant sign known) is used.
    fn keeps_factors(&self) -> bool {
        self.path == Path::Simplicial
    }

    /// nnz(L+U) and flops of one numeric factorization of the multifrontal LU (from its supernode
    /// sizes); `None` for the other kinds.
    pub fn multifrontal_counts(&self) -> Option<FactorCounts> {
        self.mf.as_ref().map(|m| {
            let (nnz_lu, flops) = m.counts();
            FactorCounts {
                nnz_lu: nnz_lu as f64,
                flops,
            }
        })
    }

    /// Sign of $\det A$ and the number of negative pivots $u_{jj}<0$ of the last successful
    /// factorization; `None` before one or for faer's `Auto`/`Supernodal` (factors not exposed).
    /// A zero pivot gives sign 0.
    pub fn determinant_sign(&self) -> Option<(i8, usize)> {
        if self.factored { self.det } else { None }
    }

    pub fn options(&self) -> &FaerLuOptions {
        &self.opts
    }

    /// The column ordering of the last analysis (forward array: original column at each position).
    pub fn column_ordering(&self) -> &[usize] {
        &self.col_fwd
    }

    /// Size and work bound of the factors from the analysed column ordering $Q$: the column counts
    /// of the Cholesky factor of $Q^\top A^\top A Q$, which contains the structure of $L$ and of $U^\top$
    /// for every row pivoting (George–Ng). `None` before `analyze`.
    pub fn factor_bound(&self) -> Option<FactorCounts> {
        if self.col_fwd.len() != self.n || self.n == 0 {
            return None;
        }
        let (at_ptr, at_idx) = self.transpose_pattern();
        let a = self.symbolic_ref();
        let at = SymbolicSparseColMatRef::new_checked(self.n, self.n, &at_ptr, None, &at_idx);
        let perm = PermRef::new_checked(&self.col_fwd, &self.col_inv, self.n);
        ata_structure(a, at, perm)
            .ok()
            .map(|s| counts_from_columns(&s.col_counts))
    }

    /// Factor size and work of the symmetric-structure LU ($QAQ^\top$, diagonal pivots) under the
    /// analysed ordering (see [`ordering::symmetric_counts`]). `None` before `analyze`.
    pub fn symmetric_factor_counts(&self) -> Option<FactorCounts> {
        (self.col_fwd.len() == self.n && self.n > 0).then(|| {
            ordering::symmetric_counts(self.n, &self.col_ptr, &self.row_idx, &self.col_fwd)
        })
    }

    /// Whether a solve runs on two threads: the multifrontal LU with `threads > 1` and factors
    /// whose supernodal tree splits into two even subtrees (see [`super::multifrontal`],
    /// *Threads*; the same solution bit for bit as one thread).
    pub fn solve_on_two_threads(&self) -> bool {
        self.opts.threads > 1
            && self.path == Path::Multifrontal
            && self.mf.as_ref().is_some_and(Mf::solve_splits)
    }

    /// $\mathrm{nnz}(L)+\mathrm{nnz}(U)$ of the kept simplicial factors (the diagonal counted
    /// once); `None` unless kind = Simplicial and factored.
    pub fn factor_nnz(&self) -> Option<usize> {
        (self.factored && self.keeps_factors()).then(|| {
            let l = self.simp.l_factor_unsorted().compute_nnz();
            let u = self.simp.u_factor_unsorted().compute_nnz();
            // L is unit lower triangular with its diagonal stored: count it once
            l + u - self.n
        })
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

    /// CSC pattern of $A^\top$ (rows sorted).
    fn transpose_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (ptr, idx, _) = transpose_with_slots(self.n, &self.col_ptr, &self.row_idx);
        (ptr, idx)
    }

    /// Ordering, symbolic factorization and scratch sizing (the buffer only grows).
    fn run_symbolic(&mut self) -> Result<(), LinearSolveError> {
        let n = self.n;
        let par = self.par();
        let custom = ordering::dof_ordering(self.opts.ordering, n, &self.col_ptr, &self.row_idx)?;
        self.symbolic = None;
        self.sn_symbolic = None;
        self.mf = None;
        if self.opts.kind == LuKind::Multifrontal {
            // COLAMD (on AᵀA) applied symmetrically is allowed too, for the ablation
            let order = match custom {
                Some(f) => f,
                None => {
                    let sym =
                        factorize_symbolic_lu(self.symbolic_ref(), LuSymbolicParams::default())
                            .map_err(backend)?;
                    sym.col_perm().arrays().0.to_vec()
                }
            };
            let mf = if self.opts.single {
                Mf::Single(Multifrontal::analyze(
                    n,
                    &self.col_ptr,
                    &self.row_idx,
                    &order,
                )?)
            } else {
                Mf::Double(Multifrontal::analyze(
                    n,
                    &self.col_ptr,
                    &self.row_idx,
                    &order,
                )?)
            };
            self.col_fwd = mf.fwd().to_vec();
            self.col_inv = ordering::inverse_permutation(&self.col_fwd)?;
            self.mf = Some(mf);
            self.path = Path::Multifrontal;
            self.resid.resize(n, 0.0);
            return Ok(());
        }
        let mut reqs = vec![
            simplicial::factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
            simplicial::solve_in_place_scratch::<usize, f64>(n, 1, par),
        ];
        match custom {
            None => {
                let threshold = match self.opts.kind {
                    // (Multifrontal returned above)
                    LuKind::Auto | LuKind::Multifrontal => SupernodalThreshold::AUTO,
                    LuKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                    LuKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
                };
                let params = LuSymbolicParams {
                    supernodal_flop_ratio_threshold: threshold,
                    ..Default::default()
                };
                let sym = factorize_symbolic_lu(self.symbolic_ref(), params).map_err(backend)?;
                let (f, i) = sym.col_perm().arrays();
                self.col_fwd.clear();
                self.col_fwd.extend_from_slice(f);
                self.col_inv.clear();
                self.col_inv.extend_from_slice(i);
                if self.opts.kind == LuKind::Simplicial {
                    self.path = Path::Simplicial;
                } else {
                    reqs.push(sym.factorize_numeric_lu_scratch::<f64>(par, Default::default()));
                    reqs.push(sym.solve_in_place_scratch::<f64>(1, par));
                    self.path = Path::HighLevel;
                    self.symbolic = Some(sym);
                }
            }
            Some(fwd) => {
                self.col_inv = ordering::inverse_permutation(&fwd)?;
                self.col_fwd = fwd;
                let (at_ptr, at_idx, at_slot) =
                    transpose_with_slots(n, &self.col_ptr, &self.row_idx);
                let a =
                    SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
                let at = SymbolicSparseColMatRef::new_checked(n, n, &at_ptr, None, &at_idx);
                let perm = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
                let s = ata_structure(a, at, perm)?;
                let supernodal = match self.opts.kind {
                    LuKind::Simplicial => false,
                    LuKind::Supernodal | LuKind::Multifrontal => true,
                    // faer's own rule: supernodal when the flops per factor entry are large
                    LuKind::Auto => {
                        let c = counts_from_columns(&s.col_counts);
                        c.flops / c.nnz_lu.max(1.0) > SUPERNODAL_FLOPS_PER_ENTRY
                    }
                };
                if supernodal {
                    let mut mem =
                        MemBuffer::try_new(supernodal::factorize_supernodal_symbolic_lu_scratch::<
                            usize,
                        >(n, n))
                        .map_err(backend)?;
                    // SAFETY: `s.etree` is the column elimination tree just computed by faer for this
                    // pattern and ordering (parent index or −1 per column).
                    #[allow(unsafe_code)] // audited: see the SAFETY note; lib.rs denies unsafe code
                    let et = unsafe { EliminationTreeRef::<usize>::from_inner(&s.etree) };
                    let sym = supernodal::factorize_supernodal_symbolic_lu(
                        a,
                        Some(perm),
                        &s.min_col,
                        et,
                        &s.col_counts,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .map_err(backend)?;
                    reqs.push(supernodal::factorize_supernodal_numeric_lu_scratch::<
                        usize,
                        f64,
                    >(&sym, Default::default()));
                    reqs.push(supernodal::solve_in_place_scratch::<usize, f64>(n, 1, par));
                    self.sn_symbolic = Some(sym);
                    self.at_val.clear();
                    self.at_val.resize(at_idx.len(), 0.0);
                    self.at_ptr = at_ptr;
                    self.at_idx = at_idx;
                    self.at_slot = at_slot;
                    self.path = Path::Supernodal;
                } else {
                    self.path = Path::Simplicial;
                }
            }
        }
        let req = StackReq::any_of(&reqs);
        self.visited.resize(n, false);
        self.col_parity = parity(&self.col_fwd, &mut self.visited);
        if req.unaligned_bytes_required() > self.mem_req.unaligned_bytes_required() {
            self.mem = MemBuffer::try_new(req).map_err(backend)?;
            self.mem_req = req;
        }
        Ok(())
    }

    /// $\|Ax-b\|_\infty/(\|A\|_\infty\|x\|_\infty+\|b\|_\infty)$ of the probe ($x$ = `probe`,
    /// $b$ = `probe_rhs`), allocation-free.
    fn probe_backward_error(&mut self, values: &[f64]) -> f64 {
        let r = &mut self.resid;
        r.copy_from_slice(&self.probe_rhs);
        r.iter_mut().for_each(|x| *x = -*x);
        let mut row_abs = std::mem::take(&mut self.at_val);
        row_abs.clear();
        row_abs.resize(self.n, 0.0);
        for j in 0..self.n {
            let xj = self.probe[j];
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[k];
                r[i] += values[k] * xj;
                row_abs[i] += values[k].abs();
            }
        }
        let a_inf = row_abs.iter().fold(0.0f64, |m, x| m.max(*x));
        self.at_val = row_abs;
        let rmax = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let xmax = self.probe.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let bmax = self.probe_rhs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        rmax / (a_inf * xmax + bmax)
    }

    fn solve_raw(&mut self, rhs: &mut [f64]) {
        let par = self.par();
        let n = self.n;
        if self.path == Path::Multifrontal {
            self.mf.as_mut().expect("analysed").solve_in_place(rhs, par);
            return;
        }
        let mat = MatMut::from_column_major_slice_mut(rhs, n, 1);
        let cp = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
        match self.path {
            Path::Multifrontal => unreachable!("handled above"),
            Path::Simplicial => {
                let rp = PermRef::new_checked(&self.row_fwd, &self.row_inv, n);
                self.simp.solve_in_place_with_conj(
                    rp,
                    cp,
                    Conj::No,
                    mat,
                    par,
                    MemStack::new(&mut self.mem),
                );
            }
            Path::Supernodal => {
                let rp = PermRef::new_checked(&self.row_fwd, &self.row_inv, n);
                self.sn.solve_in_place_with_conj(
                    rp,
                    cp,
                    Conj::No,
                    mat,
                    par,
                    MemStack::new(&mut self.mem),
                );
            }
            Path::HighLevel => {
                let sym = self.symbolic.as_ref().expect("factored");
                let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(sym, &self.numeric);
                lu.solve_in_place_with_conj(Conj::No, mat, par, MemStack::new(&mut self.mem));
            }
        }
    }
}

/// faer's supernodal selection rule (`LU_SUPERNODAL_RATIO_FACTOR` × the default threshold 1):
/// supernodal when flops / factor entries exceed this.
const SUPERNODAL_FLOPS_PER_ENTRY: f64 = 40.0;

/// CSC pattern of $A^\top$ (rows sorted) and, per entry, its slot in $A$'s values.
fn transpose_with_slots(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut ptr = vec![0usize; n + 1];
    for &i in row_idx {
        ptr[i + 1] += 1;
    }
    for i in 0..n {
        ptr[i + 1] += ptr[i];
    }
    let mut next = ptr[..n].to_vec();
    let mut idx = vec![0usize; row_idx.len()];
    let mut slot = vec![0usize; row_idx.len()];
    for j in 0..n {
        for k in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[k];
            idx[next[i]] = j;
            slot[next[i]] = k;
            next[i] += 1;
        }
    }
    (ptr, idx, slot)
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
        self.row_fwd.resize(self.n, 0);
        self.row_inv.resize(self.n, 0);
        self.run_symbolic()
    }

    fn factorize(&mut self, values: &[f64]) -> Result<(), LinearSolveError> {
        self.on_fallback = false;
        match self.factorize_own(values) {
            // restricted pivoting: a zero or tiny pivot inside a block says nothing about A
            Err(
                LinearSolveError::Unstable { .. }
                | LinearSolveError::Singular { .. }
                | LinearSolveError::NearlySingular { .. },
            ) if self.path == Path::Multifrontal && self.opts.fallback.is_some() => {
                let kind = self.opts.fallback.expect("checked");
                self.factorize_fallback(values, kind)
            }
            r => r,
        }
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
        if self.on_fallback {
            self.fallback.as_mut().expect("factored").solve_raw(rhs);
        } else {
            self.solve_raw(rhs);
        }
        if let Some(step) = rhs.iter().position(|x| !x.is_finite()) {
            return Err(LinearSolveError::Singular { step });
        }
        Ok(())
    }
}

impl FaerLu {
    /// The factorization of the analysed kind and path (no fallback).
    fn factorize_own(&mut self, values: &[f64]) -> Result<(), LinearSolveError> {
        self.factored = false;
        if self.col_fwd.len() != self.n || (self.n > 0 && self.row_fwd.len() != self.n) {
            return Err(LinearSolveError::Order("factorize before analyze"));
        }
        if self.symbolic.is_none()
            && self.sn_symbolic.is_none()
            && self.mf.is_none()
            && self.path != Path::Simplicial
        {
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
        let n = self.n;
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
            values,
        );
        let cp = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
        self.det = None;
        let result = match self.path {
            Path::Multifrontal => {
                match self.mf.as_mut().expect("analysed").factorize(values, par) {
                    Ok(d) => {
                        self.det = Some(d);
                        Ok(())
                    }
                    Err(e) => return Err(e),
                }
            }
            Path::Simplicial => simplicial::factorize_simplicial_numeric_lu(
                &mut self.row_fwd,
                &mut self.row_inv,
                &mut self.simp,
                a,
                cp,
                MemStack::new(&mut self.mem),
            ),
            Path::Supernodal => {
                for (v, &k) in self.at_val.iter_mut().zip(&self.at_slot) {
                    *v = values[k];
                }
                let at = SparseColMatRef::new(
                    SymbolicSparseColMatRef::new_checked(n, n, &self.at_ptr, None, &self.at_idx),
                    &self.at_val[..],
                );
                supernodal::factorize_supernodal_numeric_lu(
                    &mut self.row_fwd,
                    &mut self.row_inv,
                    &mut self.sn,
                    a,
                    at,
                    cp,
                    self.sn_symbolic.as_ref().expect("analysed"),
                    par,
                    MemStack::new(&mut self.mem),
                    Default::default(),
                )
            }
            Path::HighLevel => self
                .symbolic
                .as_ref()
                .expect("analysed")
                .factorize_numeric_lu(
                    &mut self.numeric,
                    a,
                    par,
                    MemStack::new(&mut self.mem),
                    Default::default(),
                )
                .map(|_| ()),
        };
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
            if self.path == Path::Multifrontal {
                // restricted pivoting: check the backward error of the probe solve, against a
                // threshold scaled to the ε of the stored factors. The condition test above
                // stays that of A in double precision: it asks whether A is singular, and its
                // 1-norm estimate mixes the units of forces and moments (about 1e7 on an
                // elastic beam), to which the LU's accuracy is blind.
                let scale = self.mf.as_ref().map_or(1.0, Mf::eps_ratio);
                let be = self.probe_backward_error(values);
                if !(be <= self.opts.max_backward_error * scale) {
                    return Err(LinearSolveError::Unstable { backward_error: be });
                }
            }
        }
        self.factored = true;
        Ok(())
    }
}
