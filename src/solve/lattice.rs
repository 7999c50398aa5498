//! The LDPM lattice as a [`StaticProblem`]: a [`System`] (model, DOF map with supports, prescribed
//! pattern and platen ties, reference load), a [`JacobianBackend`], a [`LinearSolver`] and the
//! committed facet histories.
//!
//! - Unknowns $u_r$ (free DOFs, then 6 per platen master); $u=\bar u+\lambda\hat u+Tu_r$ (spec §2.6).
//! - Residual $R=T^Tf_{int}(u)-\lambda q_r$ at the committed histories ([`System`]'s
//!   `residual_into`, f64).
//! - Tangent $K_r=T^TK_TT$ through the backend into the CSC values of the fixed pattern, factorized by
//!   the solver (symbolic analysis once, in [`LatticeProblem::new`]).
//! - Effective reference load $\hat q=-\partial R/\partial\lambda=q_r-T^T K\hat u$: the product $K\hat u$ is
//!   one forward-mode directional derivative of $f_{int}$ in the direction $\hat u$
//!   (`num_dual::Dual64`, seeds $u+\varepsilon\hat u$), evaluated only on the tets that touch a DOF
//!   with $\hat u\ne0$ — the other tets contribute nothing — with the same per-tet kernel
//!   (`Model::tet_forces`) the residual uses. Pure force loading has $\hat u=0$ and $\hat q=q_r$.
//! - Arc-length weights (spec §5.3): 1 for translations, $\bar l^2$ for rotations ($\bar l$ the mean
//!   element length), for free and master unknowns alike.
//! - Load measure: $\lambda\sum_r|q_r|$ (applied force) plus $\sum_d\hat u_d f_{int,d}/\max_d|\hat u_d|$
//!   (the reaction resultant along the prescribed pattern). Control displacement: a weighted sum of
//!   full DOFs and unknowns ([`Control`]); by default the load-weighted displacement of the loaded
//!   unknowns, or the largest pattern amplitude $\lambda\max|\hat u|$.
//! - Energy of an increment (dissipation-controlled arc-length, [`super::dissipation`]): the
//!   committed facet strains are kept from the last commit (from $u=0,\lambda=0$ before the first);
//!   $\Delta D$ and its two directional derivatives come from one `DualSVec64<2>` pass over all tets.
//!   The committed strains are not part of the snapshot: only `commit` changes them, and the
//!   steppers commit last in a successful attempt.
//! - Local path measure ([`LatticeProblem::set_local_measure`]): a weighted sum of full DOFs and
//!   unknowns, e.g. the crack-mouth opening $\bar u_x(\text{right set})-\bar u_x(\text{left set})$; its
//!   gradient on the unknowns is $T^Ta$ (plus the weights on unknowns) and in $\lambda$ $a^T\hat u$.
//! - Commit: `Model::update_histories` (law update with the path switch) into the trial histories,
//!   then a swap; option B's flag adoption uses `FacetLaw::with_flags_of`.
//! - Tangent product $K_rx$ (the Krylov policy's GMRES): the CSC product, or with
//!   [`Parallelism::Rayon`] rows in parallel on a row view of the pattern built at the first
//!   product ([`RowSlots`]), which sums every row in the same order: the same vector bit for bit.

use super::SolveError;
use super::dissipation::{EnergyIncrement, tet_energy_increment};
use super::problem::{DeterminantSign, FactorWork, Measures, StaticProblem};
use crate::assembly::{Residual, ResidualScratch, RowSlots, System};
use crate::jacobian::{JacobianBackend, JacobianError};
use crate::linalg::{AnySolver, DenseLu, FactorCounts, FaerLu, LinearSolveError, LinearSolver};
use crate::material::{FacetLaw, FacetStrain};
use crate::model::Parallelism;
use crate::scalar::re;
use nalgebra::SVector;
use num_dual::{Derivative, Dual64, DualSVec64};

/// A linear solver that may report the sign of the determinant of its last factorization and the
/// size and work of its factors.
pub trait FactorReport {
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        None
    }
    /// nnz(L+U) and the flops of one numeric factorization, where the solver knows them.
    fn factor_counts(&self) -> Option<FactorCounts> {
        None
    }
}

impl FactorReport for FaerLu {
    /// Available with `LuKind::Simplicial` (the variant that keeps its factors); `None` otherwise.
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        FaerLu::determinant_sign(self).map(|(sign, negative)| DeterminantSign {
            sign,
            negative_pivots: Some(negative),
        })
    }
    /// Available with `LuKind::Multifrontal` (from its supernode sizes); `None` otherwise.
    fn factor_counts(&self) -> Option<FactorCounts> {
        self.multifrontal_counts()
    }
}

impl FactorReport for AnySolver {
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        AnySolver::determinant_sign(self).map(|(sign, negative)| DeterminantSign {
            sign,
            negative_pivots: Some(negative),
        })
    }
    fn factor_counts(&self) -> Option<FactorCounts> {
        match self {
            AnySolver::Faer(s) => s.multifrontal_counts(),
            AnySolver::Dense(_) => None,
        }
    }
}

impl FactorReport for DenseLu {
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        DenseLu::determinant_sign(self).map(|(sign, negative)| DeterminantSign {
            sign,
            negative_pivots: Some(negative),
        })
    }
}

/// One term of a control displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlDof {
    /// A full DOF (6 per node, index $6i+c$).
    Full(usize),
    /// An unknown (e.g. a platen master DOF).
    Unknown(usize),
}

/// Control displacement $\sum_k w_k\,u_{d_k}$.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Control(pub Vec<(ControlDof, f64)>);

fn linsolve(e: LinearSolveError) -> SolveError {
    match e {
        e if e.is_singular() => SolveError::singular(e.to_string()),
        LinearSolveError::NonFinite { what, index } => SolveError::NonFinite { what, index },
        e => SolveError::Problem {
            reason: e.to_string(),
        },
    }
}

fn jacobian(e: JacobianError) -> SolveError {
    match e {
        JacobianError::NonFinite { what, index } => SolveError::NonFinite { what, index },
        e => SolveError::Problem {
            reason: e.to_string(),
        },
    }
}

/// The lattice problem. See the module documentation.
pub struct LatticeProblem<L: FacetLaw, B: JacobianBackend<System<L>>, S: LinearSolver> {
    pub sys: System<L>,
    pub backend: B,
    prep: B::Prepared,
    pub solver: S,
    values: Vec<f64>,
    committed: Vec<L::History>,
    trial: Vec<L::History>,
    scratch: ResidualScratch<f64>,
    qhat: Vec<f64>,
    w: Vec<f64>,
    /// Full DOFs without unknowns (supports and prescribed DOFs).
    constrained: Vec<usize>,
    /// Tets touching a DOF with $\hat u\ne0$.
    pattern_tets: Vec<usize>,
    ku_full: Vec<f64>,
    ku_r: Vec<f64>,
    u_hat_max: f64,
    load_sum: f64,
    control: Control,
    measures: Measures,
    reaction_norm: f64,
    /// Facet strains at the last commit.
    eps_c: Vec<FacetStrain<f64>>,
    dual_r: Vec<DualSVec64<2>>,
    dual_full: Vec<DualSVec64<2>>,
    /// Gradient of the local path measure on the unknowns and in λ.
    local: Option<(Vec<f64>, f64)>,
    /// The tangent's pattern by rows, for the parallel product (built at its first use).
    rows: Option<RowSlots>,
    /// Implicit dynamics: the reduced mass in the pattern and the current step's terms.
    inertia: Option<Box<InertiaTerms>>,
}

/// The reduced mass $M_r$ on the tangent's pattern and the inertial terms of one implicit step,
/// $M_r(k(u-\tilde u)+b)$ in the residual and $kM_r$ in the tangent
/// ([`super::implicit::Inertial`]).
#[derive(Clone, Debug)]
struct InertiaTerms {
    rows: Vec<usize>,
    cols: Vec<usize>,
    slots: Vec<usize>,
    vals: Vec<f64>,
    k: f64,
    u_tilde: Vec<f64>,
    b: Vec<f64>,
    w: Vec<f64>,
    kinetic: f64,
    /// $M_r^{-1}$ by block elimination.
    inverse: crate::dynamics::ReducedMass,
    /// $z=M_r^{-1}T^TM\hat u$.
    drag: Vec<f64>,
}

impl InertiaTerms {
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for i in 0..self.vals.len() {
            y[self.rows[i]] += self.vals[i] * x[self.cols[i]];
        }
    }
}

impl<L, B, S> LatticeProblem<L, B, S>
where
    L: FacetLaw,
    B: JacobianBackend<System<L>>,
    S: LinearSolver + FactorReport,
{
    /// Prepares the backend, analyses the pattern and sizes every work vector.
    pub fn new(sys: System<L>, backend: B, mut solver: S) -> Result<Self, SolveError> {
        let prep = backend.prepare(&sys).map_err(jacobian)?;
        solver.analyze(sys.pattern()).map_err(linsolve)?;
        let n = sys.n_unknowns();
        let dofs = &sys.dofs;
        let nf = dofs.n_full();
        let model = &sys.model;
        let lbar = model.tess.facets.iter().map(|f| f.length).sum::<f64>()
            / model.n_facets().max(1) as f64;
        let w = (0..n)
            .map(|r| {
                if dofs.component_of_reduced(r) < 3 {
                    1.0
                } else {
                    lbar * lbar
                }
            })
            .collect();
        let constrained: Vec<usize> = (0..nf).filter(|&d| dofs.row(d).next().is_none()).collect();
        let u_hat = dofs.u_hat();
        let pattern_tets = (0..model.n_tets())
            .filter(|&t| model.tet_dofs(t).iter().any(|&d| u_hat[d] != 0.0))
            .collect();
        let u_hat_max = u_hat.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let load_sum = sys.load().iter().map(|q| q.abs()).sum();
        let control = if load_sum > 0.0 {
            Control(
                sys.load()
                    .iter()
                    .enumerate()
                    .filter(|(_, q)| **q != 0.0)
                    .map(|(r, q)| (ControlDof::Unknown(r), q / load_sum))
                    .collect(),
            )
        } else {
            Control(Vec::new())
        };
        let committed = model.initial_history();
        let mut u0 = vec![0.0; nf];
        sys.dofs.expand_into(&vec![0.0; n], 0.0, &mut u0);
        let mut eps_c = vec![FacetStrain::default(); model.n_facets()];
        model.facet_strains_into(&u0, &mut eps_c);
        Ok(Self {
            eps_c,
            dual_r: vec![DualSVec64::from_re(0.0); n],
            dual_full: vec![DualSVec64::from_re(0.0); nf],
            local: None,
            rows: None,
            inertia: None,
            values: vec![0.0; sys.pattern().nnz()],
            trial: committed.clone(),
            committed,
            scratch: sys.scratch(),
            qhat: sys.load().to_vec(),
            w,
            constrained,
            pattern_tets,
            ku_full: vec![0.0; nf],
            ku_r: vec![0.0; n],
            u_hat_max,
            load_sum,
            control,
            measures: Measures::default(),
            reaction_norm: 0.0,
            prep,
            sys,
            backend,
            solver,
        })
    }

    /// Sets the control displacement (see [`Control`]); an empty control means
    /// $\lambda\max|\hat u|$.
    pub fn set_control(&mut self, c: Control) -> Result<(), SolveError> {
        for &(d, _) in &c.0 {
            let ok = match d {
                ControlDof::Full(d) => d < self.sys.dofs.n_full(),
                ControlDof::Unknown(r) => r < self.sys.n_unknowns(),
            };
            if !ok {
                return Err(SolveError::Problem {
                    reason: format!("control DOF {d:?} out of range"),
                });
            }
        }
        self.control = c;
        Ok(())
    }

    /// Sets the local path measure $c=\sum_kw_ku_{d_k}$ that [`PathConstraint::Local`] controls (see
    /// [`Control`]; e.g. $+1/n$ on the $u_x$ of the $n$ nodes of one notch lip and $-1/n$ on the other's
    /// for the crack-mouth opening). Errors name the out-of-range DOF.
    ///
    /// [`PathConstraint::Local`]: super::PathConstraint::Local
    pub fn set_local_measure(&mut self, c: &Control) -> Result<(), SolveError> {
        let n = self.sys.n_unknowns();
        let nf = self.sys.dofs.n_full();
        let mut full = vec![0.0; nf];
        let mut a = vec![0.0; n];
        for &(d, w) in &c.0 {
            match d {
                ControlDof::Full(d) if d < nf => full[d] += w,
                ControlDof::Unknown(r) if r < n => a[r] += w,
                d => {
                    return Err(SolveError::Problem {
                        reason: format!("local measure DOF {d:?} out of range"),
                    });
                }
            }
        }
        let mut tf = vec![0.0; n];
        self.sys.dofs.restrict_into(&full, &mut tf);
        for (a, t) in a.iter_mut().zip(&tf) {
            *a += t;
        }
        let a_lambda = full
            .iter()
            .zip(self.sys.dofs.u_hat())
            .map(|(a, u)| a * u)
            .sum();
        self.local = Some((a, a_lambda));
        Ok(())
    }

    /// Gives the problem the masses of implicit dynamics ([`super::implicit`]): the reduced mass
    /// $M_r=T^TMT$ of `mass` on this DOF map, placed in the tangent's pattern (every entry of a
    /// node block lies in it, since the node's DOFs meet in each of its tets). The inertial terms
    /// stay off until [`super::implicit::Inertial::set_inertia`] sets them.
    pub fn set_mass(&mut self, mass: &crate::dynamics::NodalMass) -> Result<(), SolveError> {
        let entries = crate::dynamics::mass::reduced_mass_entries(mass, &self.sys.dofs);
        let pattern = self.sys.pattern();
        let n = self.sys.n_unknowns();
        let dofs = &self.sys.dofs;
        let inverse =
            crate::dynamics::ReducedMass::new(mass, dofs).map_err(|e| SolveError::Problem {
                reason: format!("the reduced mass: {e}"),
            })?;
        let mut mu = vec![0.0; dofs.n_full()];
        mass.mul_into(dofs.u_hat(), &mut mu);
        let mut m_hat = vec![0.0; n];
        dofs.restrict_into(&mu, &mut m_hat);
        let mut drag = vec![0.0; n];
        inverse.solve_into(&m_hat, &mut drag);
        let mut t = InertiaTerms {
            rows: Vec::with_capacity(entries.len()),
            cols: Vec::with_capacity(entries.len()),
            slots: Vec::with_capacity(entries.len()),
            vals: Vec::with_capacity(entries.len()),
            k: 0.0,
            u_tilde: vec![0.0; n],
            b: vec![0.0; n],
            w: vec![0.0; n],
            kinetic: 0.0,
            inverse,
            drag,
        };
        for (r, c, v) in entries {
            let slot = pattern.slot(r, c).ok_or_else(|| SolveError::Problem {
                reason: format!(
                    "the mass entry ({}, {}) lies outside the tangent's pattern",
                    crate::dynamics::mass::reduced_dof_name(&self.sys.dofs, r),
                    crate::dynamics::mass::reduced_dof_name(&self.sys.dofs, c)
                ),
            })?;
            t.rows.push(r);
            t.cols.push(c);
            t.slots.push(slot);
            t.vals.push(v);
        }
        self.inertia = Some(Box::new(t));
        Ok(())
    }

    /// Committed facet histories.
    pub fn histories(&self) -> &[L::History] {
        &self.committed
    }

    /// Full displacement vector of the last residual evaluation.
    pub fn full_displacements(&self) -> &[f64] {
        &self.scratch.u
    }

    /// Full internal forces of the last residual evaluation.
    pub fn full_forces(&self) -> &[f64] {
        &self.scratch.f
    }
}

impl<L, B, S> StaticProblem for LatticeProblem<L, B, S>
where
    L: FacetLaw,
    B: JacobianBackend<System<L>>,
    S: LinearSolver + FactorReport,
{
    type Snapshot = Vec<L::History>;

    fn n_unknowns(&self) -> usize {
        self.sys.n_unknowns()
    }

    fn residual_into(&mut self, u: &[f64], lambda: f64, out: &mut [f64]) -> Result<(), SolveError> {
        self.sys
            .residual_into(u, lambda, &self.committed, &mut self.scratch, out);
        let (uf, f) = (&self.scratch.u, &self.scratch.f);
        let u_hat = self.sys.dofs.u_hat();
        let mut rn = 0.0;
        let mut pattern_reaction = 0.0;
        for &d in &self.constrained {
            rn += f[d] * f[d];
            pattern_reaction += u_hat[d] * f[d];
        }
        self.reaction_norm = rn.sqrt();
        let mut load = lambda * self.load_sum;
        if self.u_hat_max > 0.0 {
            load += pattern_reaction / self.u_hat_max;
        }
        let control = if self.control.0.is_empty() {
            lambda * self.u_hat_max
        } else {
            self.control
                .0
                .iter()
                .map(|&(d, w)| {
                    w * match d {
                        ControlDof::Full(d) => uf[d],
                        ControlDof::Unknown(r) => u[r],
                    }
                })
                .sum()
        };
        self.measures = Measures { load, control };
        if let Some(m) = self.inertia.as_deref_mut()
            && m.k != 0.0
        {
            for i in 0..u.len() {
                m.w[i] = m.k * (u[i] - m.u_tilde[i]) + m.b[i];
            }
            for i in 0..m.vals.len() {
                out[m.rows[i]] += m.vals[i] * m.w[m.cols[i]];
            }
        }
        Ok(())
    }

    fn reaction_norm(&self) -> f64 {
        self.reaction_norm
    }

    fn assemble(&mut self, u: &[f64], lambda: f64) -> Result<(), SolveError> {
        self.backend
            .jacobian_into(
                &mut self.prep,
                &self.sys,
                u,
                lambda,
                &self.committed,
                &mut self.values,
            )
            .map_err(jacobian)?;
        if let Some(m) = self.inertia.as_deref()
            && m.k != 0.0
        {
            for i in 0..m.vals.len() {
                self.values[m.slots[i]] += m.k * m.vals[i];
            }
        }
        self.qhat.copy_from_slice(self.sys.load());
        if self.pattern_tets.is_empty() {
            return Ok(());
        }
        // K û by one directional derivative on the tets touching the pattern.
        let model = &self.sys.model;
        let uf = &mut self.scratch.u;
        self.sys.dofs.expand_into(u, lambda, uf);
        let u_hat = self.sys.dofs.u_hat();
        self.ku_full.fill(0.0);
        let mut fe = [Dual64::from(0.0); 24];
        for &t in &self.pattern_tets {
            let dofs = model.tet_dofs(t);
            let q: [Dual64; 24] = std::array::from_fn(|k| Dual64::new(uf[dofs[k]], u_hat[dofs[k]]));
            model.tet_forces(t, &q, &self.committed, &mut fe);
            for k in 0..24 {
                self.ku_full[dofs[k]] += fe[k].eps;
            }
        }
        self.sys.dofs.restrict_into(&self.ku_full, &mut self.ku_r);
        for (q, k) in self.qhat.iter_mut().zip(&self.ku_r) {
            *q -= k;
        }
        Ok(())
    }

    fn factorize(&mut self) -> Result<(), SolveError> {
        self.solver.factorize(&self.values).map_err(linsolve)
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        self.solver.solve_in_place(rhs).map_err(linsolve)
    }

    /// The product with the CSC values of the last assembly (the solver keeps its own factors).
    fn tangent_mul(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), SolveError> {
        let n = self.sys.n_unknowns();
        if x.len() != n || y.len() != n {
            return Err(SolveError::Problem {
                reason: format!("tangent_mul: vectors must have {n} entries"),
            });
        }
        if self.sys.parallelism() == Parallelism::Rayon {
            let pattern = self.sys.pattern();
            let rows = self.rows.get_or_insert_with(|| pattern.row_slots());
            rows.mul_vec_par(&self.values, x, y);
        } else {
            self.sys.pattern().mul_vec(&self.values, x, y);
        }
        Ok(())
    }

    fn reference_load(&self) -> &[f64] {
        &self.qhat
    }

    fn load_pattern(&self) -> &[f64] {
        self.sys.load()
    }

    fn weights(&self) -> &[f64] {
        &self.w
    }

    fn determinant_sign(&self) -> Option<DeterminantSign> {
        self.solver.determinant_sign()
    }

    fn factor_work(&self) -> Option<FactorWork> {
        self.solver.factor_counts().map(|c| FactorWork {
            factor_flops: c.flops,
            solve_flops: 2.0 * c.nnz_lu,
            product_flops: 2.0 * self.values.len() as f64,
        })
    }

    fn measures(&self) -> Measures {
        self.measures
    }

    fn reactions_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.constrained.iter().map(|&d| self.scratch.f[d]));
    }

    fn commit(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        let uf = &mut self.scratch.u;
        self.sys.dofs.expand_into(u, lambda, uf);
        let model = &self.sys.model;
        let switched = model.update_histories(uf, &self.committed, &mut self.trial);
        std::mem::swap(&mut self.committed, &mut self.trial);
        model.facet_strains_into(uf, &mut self.eps_c);
        Ok(switched)
    }

    fn energy_increment(
        &mut self,
        u: &[f64],
        lambda: f64,
        dirs: [(&[f64], f64); 2],
    ) -> Result<Option<EnergyIncrement>, SolveError> {
        let n = self.sys.n_unknowns();
        if dirs[0].0.len() != n || dirs[1].0.len() != n || u.len() != n {
            return Err(SolveError::Problem {
                reason: format!("energy_increment: vectors must have {n} entries"),
            });
        }
        for (i, d) in self.dual_r.iter_mut().enumerate() {
            *d = DualSVec64::new(
                u[i],
                Derivative::some(SVector::from([dirs[0].0[i], dirs[1].0[i]])),
            );
        }
        let lam = DualSVec64::new(
            lambda,
            Derivative::some(SVector::from([dirs[0].1, dirs[1].1])),
        );
        self.sys
            .dofs
            .expand_into(&self.dual_r, lam, &mut self.dual_full);
        let model = &self.sys.model;
        let (mut w, mut d) = (DualSVec64::<2>::from_re(0.0), DualSVec64::<2>::from_re(0.0));
        for t in 0..model.n_tets() {
            let q = model.gather(t, &self.dual_full);
            let (wt, dt) = tet_energy_increment(model, t, &q, &self.eps_c, &self.committed);
            w += wt;
            d += dt;
        }
        let g = d.eps.unwrap_generic(nalgebra::Const::<2>, nalgebra::U1);
        let gw = w.eps.unwrap_generic(nalgebra::Const::<2>, nalgebra::U1);
        let out = EnergyIncrement {
            work: re(w),
            dissipated: re(d),
            d_dissipated: [g[0], g[1]],
            d_work: [gw[0], gw[1]],
        };
        if !(out.work.is_finite() && out.dissipated.is_finite() && g.iter().all(|x| x.is_finite()))
        {
            return Err(SolveError::NonFinite {
                what: "increment energy",
                index: 0,
            });
        }
        Ok(Some(out))
    }

    fn local_measure(&self) -> Option<(&[f64], f64)> {
        self.local.as_ref().map(|(a, l)| (a.as_slice(), *l))
    }

    fn adopt_flags(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        let uf = &mut self.scratch.u;
        self.sys.dofs.expand_into(u, lambda, uf);
        let model = &self.sys.model;
        model.update_histories(uf, &self.committed, &mut self.trial);
        let law = &model.law;
        let mut switched = 0;
        for (c, t) in self.committed.iter_mut().zip(&self.trial) {
            if law.flags(c) != law.flags(t) {
                *c = law.with_flags_of(c, t);
                switched += 1;
            }
        }
        Ok(switched)
    }

    fn new_snapshot(&self) -> Self::Snapshot {
        self.committed.clone()
    }

    fn save(&self, snap: &mut Self::Snapshot) {
        snap.clone_from(&self.committed);
    }

    fn restore(&mut self, snap: &Self::Snapshot) {
        self.committed.clone_from(snap);
    }
}

impl<L, B, S> super::implicit::Inertial for LatticeProblem<L, B, S>
where
    L: FacetLaw,
    B: JacobianBackend<System<L>>,
    S: LinearSolver + FactorReport,
{
    fn set_inertia(&mut self, k: f64, u_tilde: &[f64], b: &[f64]) -> Result<(), SolveError> {
        let n = self.sys.n_unknowns();
        let m = self
            .inertia
            .as_deref_mut()
            .ok_or_else(|| SolveError::Problem {
                reason: "implicit dynamics needs the masses (LatticeProblem::set_mass)".into(),
            })?;
        if u_tilde.len() != n || b.len() != n {
            return Err(SolveError::Problem {
                reason: format!("set_inertia: vectors must have {n} entries"),
            });
        }
        if !(k.is_finite() && k >= 0.0) {
            return Err(SolveError::Problem {
                reason: format!("set_inertia: k = {k:e} must be finite and >= 0"),
            });
        }
        m.k = k;
        m.u_tilde.copy_from_slice(u_tilde);
        m.b.copy_from_slice(b);
        Ok(())
    }

    fn mass_mul(&self, x: &[f64], y: &mut [f64]) {
        match self.inertia.as_deref() {
            Some(m) => m.mul(x, y),
            None => y.fill(0.0),
        }
    }

    fn mass_solve(&self, f: &[f64], x: &mut [f64]) {
        match self.inertia.as_deref() {
            Some(m) => m.inverse.solve_into(f, x),
            None => x.fill(0.0),
        }
    }

    fn pattern_drag(&self) -> &[f64] {
        self.inertia.as_deref().map_or(&[], |m| &m.drag)
    }

    fn set_velocity(&mut self, v: &[f64]) {
        if let Some(m) = self.inertia.as_deref_mut() {
            let mut e = 0.0;
            for i in 0..m.vals.len() {
                e += v[m.rows[i]] * m.vals[i] * v[m.cols[i]];
            }
            m.kinetic = 0.5 * e;
        }
    }

    fn kinetic_energy(&self) -> f64 {
        self.inertia.as_deref().map_or(0.0, |m| m.kinetic)
    }
}
