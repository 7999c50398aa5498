//! The solver's view of a static problem (spec §5.1).
//!
//! A [`StaticProblem`] owns everything physical: the residual
//! $$R(u,\lambda)=f_{int}\big(u,\ \bar u_p+\lambda\hat u_p\big)-\lambda q$$
//! on its unknowns $u$, the committed material state that $R$ reads, the tangent
//! $K_T=\partial R/\partial u$ (through whatever Jacobian backend and linear solver it holds) and the
//! **effective reference load** $\hat q=-\partial R/\partial\lambda=q-K_{fp}\hat u_p$ at the point of the
//! last assembly. The steppers only see vectors of length [`StaticProblem::n_unknowns`].
//!
//! Protocol:
//! - [`StaticProblem::residual_into`] is pure with respect to the material state: it evaluates at the
//!   committed histories and never writes them (spec §3.4).
//! - [`StaticProblem::assemble`] computes $K_T$ and $\hat q$ at $(u,\lambda)$; [`StaticProblem::factorize`]
//!   factors the last assembled $K_T$; [`StaticProblem::solve_in_place`] applies $K_T^{-1}$. They are
//!   separate so that the solver can time them separately and modified Newton can reuse a
//!   factorization.
//! - [`StaticProblem::commit`] accepts a converged $(u,\lambda)$: trial histories are computed and
//!   swapped in, with the adaptive path switch of spec §4.3; it returns the number of switched
//!   facets (option A of §4.3: the out-of-balance of the switched facets is carried forward).
//! - [`StaticProblem::adopt_flags`] serves option B: at a converged $(u,\lambda)$ it computes the trial
//!   histories and gives the *committed* (start-of-increment) history of every switched facet the
//!   new branch flags (`FacetLaw::with_flags_of`), nothing else; the increment is then re-solved
//!   from the same start with these flags.
//! - [`StaticProblem::save`] / [`StaticProblem::restore`] copy the whole committed material state, so a
//!   cut-back restores it bit for bit.
//!
//! How $\hat q$ is obtained is the problem's business; for the lattice it is one forward-mode
//! directional derivative of the residual in $\lambda$ (see [`crate::solve::lattice`]).

use super::SolveError;
use super::dissipation::EnergyIncrement;

/// Sign information of the last factorization, for the classical determinant-sign rule
/// (spec §5.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeterminantSign {
    /// $\mathrm{sign}(\det K_T)\in\{-1,+1\}$.
    pub sign: i8,
    /// Number of negative pivots $u_{kk}$ of the LU factorization, when known. With row pivoting this
    /// is *not* the number of negative eigenvalues (LU does not preserve inertia); only `sign` is
    /// used by the determinant rule.
    pub negative_pivots: Option<usize>,
}

/// Work of one factorization and of the two sparse kernels of a Krylov iteration, in flops, from
/// the linear solver's symbolic counts: what the cost rule of the Krylov tangent policy
/// ([`super::KrylovRefactor::Cost`]) weighs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FactorWork {
    /// One numeric factorization (from the supernode sizes of the analysed ordering).
    pub factor_flops: f64,
    /// One forward and back substitution with the factors: $2\,\mathrm{nnz}(L+U)$.
    pub solve_flops: f64,
    /// One product with the tangent: $2\,\mathrm{nnz}(K_T)$.
    pub product_flops: f64,
}

/// Scalar measures of a state that the driver reports and terminates on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measures {
    /// The load conjugate to the control: for force loading $\lambda\,|q|$-like, for displacement
    /// loading the reaction resultant along the pattern.
    pub load: f64,
    /// The control displacement (e.g. the load-point deflection).
    pub control: f64,
}

/// A static equilibrium problem as the steppers see it. See the module documentation.
pub trait StaticProblem {
    /// A copy of the full committed material state (histories, flags, anything `commit` changes).
    type Snapshot: Clone + std::fmt::Debug + PartialEq;

    /// Number of unknowns (length of every vector the solver passes).
    fn n_unknowns(&self) -> usize;

    /// $R(u,\lambda)$ into `out` at the committed state. Never writes history. Allocation-free.
    fn residual_into(&mut self, u: &[f64], lambda: f64, out: &mut [f64]) -> Result<(), SolveError>;

    /// $\|f_{int,p}\|_2$ (norm of the reactions on the constrained DOFs) at the last residual
    /// evaluation; enters the residual tolerance scale (spec §5.6). Zero if there are none.
    fn reaction_norm(&self) -> f64;

    /// Assembles $K_T(u,\lambda)$ and $\hat q(u,\lambda)$.
    fn assemble(&mut self, u: &[f64], lambda: f64) -> Result<(), SolveError>;

    /// Factorizes the last assembled $K_T$. `Err(SolveError::Singular)` for a singular matrix.
    fn factorize(&mut self) -> Result<(), SolveError>;

    /// Overwrites `rhs` with $K_T^{-1}$`rhs` using the last factorization.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError>;

    /// $y=K_Tx$ with the last *assembled* tangent, which after an [`StaticProblem::assemble`]
    /// without [`StaticProblem::factorize`] differs from the factorized one (the Krylov tangent
    /// policy, [`super::TangentPolicy::Krylov`], relies on both being kept). Allocation-free.
    /// Problems without the product keep the default, an error.
    fn tangent_mul(&mut self, _x: &[f64], _y: &mut [f64]) -> Result<(), SolveError> {
        Err(SolveError::Problem {
            reason: "this problem has no tangent product K_T x (needed by tangent = krylov)".into(),
        })
    }

    /// Effective reference load $\hat q=-\partial R/\partial\lambda$ at the last assembly.
    fn reference_load(&self) -> &[f64];

    /// External load pattern $q$ on the unknowns (zero entries where nothing is applied; all zero for
    /// pure displacement-pattern loading). Its nonzeros are the "loaded DOFs" of the collaborative
    /// criterion (spec §5.4).
    fn load_pattern(&self) -> &[f64];

    /// Diagonal weights $W$ of the arc-length norm (spec §5.3): 1 for translations, $\bar l^2$ for
    /// rotations, 0 for DOFs excluded from the constraint.
    fn weights(&self) -> &[f64];

    /// Sign of $\det K_T$ of the last factorization, if the linear solver can tell.
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        None
    }

    /// The work counts of the linear solver's factorization and solves, where it knows them (the
    /// multifrontal LU does, from its symbolic analysis). `None`: the Krylov cost rule falls back
    /// to the iteration rule.
    fn factor_work(&self) -> Option<FactorWork> {
        None
    }

    /// Load and control displacement at the last residual evaluation.
    fn measures(&self) -> Measures;

    /// Reactions $f_{int,p}$ on the constrained DOFs at the last residual evaluation (overwrites
    /// `out`, resizing it to the number of constrained DOFs).
    fn reactions_into(&self, out: &mut Vec<f64>) {
        out.clear();
    }

    /// Accepts the converged state $(u,\lambda)$: computes the trial histories, applies the path
    /// switch (spec §4.3) and makes them the committed state. Returns the number of facets whose
    /// branch flag switched.
    fn commit(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError>;

    /// Option B of the path switch: gives the committed histories the branch flags the trial
    /// histories at $(u,\lambda)$ would have, without committing anything else; returns the number of
    /// facets whose flag changed. Problems without branch flags keep the default (no change, 0),
    /// for which option B reduces to option A.
    fn adopt_flags(&mut self, _u: &[f64], _lambda: f64) -> Result<usize, SolveError> {
        Ok(0)
    }

    /// Work and dissipated energy of the increment from the committed state to $(u,\lambda)$, and the
    /// directional derivatives of the dissipated energy in the two directions `dirs` =
    /// $[(\delta u_1,\delta\lambda_1),(\delta u_2,\delta\lambda_2)]$ (see [`super::dissipation`]). Serves the
    /// dissipation-controlled constraint; `None` when the problem keeps no energy bookkeeping.
    /// Allocation-free.
    fn energy_increment(
        &mut self,
        _u: &[f64],
        _lambda: f64,
        _dirs: [(&[f64], f64); 2],
    ) -> Result<Option<EnergyIncrement>, SolveError> {
        Ok(None)
    }

    /// Gradient $(a_u, a_\lambda)$ of the linear local path measure $c=a_u^Tu+a_\lambda\lambda+c_0$ (e.g. a
    /// crack-mouth opening) that the local constraint controls; `None` if none is set.
    fn local_measure(&self) -> Option<(&[f64], f64)> {
        None
    }

    /// A snapshot buffer sized for this problem.
    fn new_snapshot(&self) -> Self::Snapshot;

    /// Copies the committed state into `snap` (no allocation once `snap` is sized).
    fn save(&self, snap: &mut Self::Snapshot);

    /// Restores the committed state from `snap`, bit for bit.
    fn restore(&mut self, snap: &Self::Snapshot);
}
