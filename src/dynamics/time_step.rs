//! Stable time step of the central-difference scheme (spec §7.3), mass scaling, and a power
//! iteration for the true $\omega_{max}$.
//!
//! The undamped scheme is stable iff $\Delta t\le2/\omega_{max}$ with $\omega^2_{max}$ the largest
//! eigenvalue of $K_r\phi=\omega^2M_r\phi$ ($K_r=T^TKT$, $M_r=T^TMT$, $K$ the elastic stiffness of
//! spec §2.4 with $D=\mathrm{diag}(E_N,E_T,E_T)$ of each facet). Two rigorous upper bounds of
//! $\omega^2_{max}$ are computed; both may be used, their minimum is again an upper bound.
//!
//! **Constraints.** Every $u_r$ gives a full vector $u=Tu_r$ that vanishes on the fixed and prescribed
//! DOFs, and $u_r^TK_ru_r/u_r^TM_ru_r=u^TKu/u^TMu$. So $\omega^2_{max}$ is at most the largest Rayleigh
//! quotient over full vectors vanishing on the fixed/prescribed DOFs only — the problem in which the
//! tied DOFs are free (a rigid platen can only lower the frequencies). Both bounds work on these
//! *active* DOFs $a$ (free or tied), with the principal blocks $K_{aa}$ and $M_{aa}$.
//!
//! **Gershgorin with mass blocks.** $M_{aa}^{-1}K_{aa}$ has the eigenvalues $\omega^2$, and with
//! $M_{aa}=\mathrm{diag}(A_i)$ (the active part $A_i$ of each node block) its rows of node $i$ are
//! $A_i^{-1}K_{i\cdot}$. Gershgorin's theorem applied to that (non-symmetric) matrix gives
//! $$\omega^2_{max}\le g=\max_i g_i,\qquad g_i=\max_{r\in i}\sum_c\big|(A_i^{-1}K_{i\cdot})_{rc}\big| ,$$
//! which for diagonal masses is the spec's $\max_r\sum_c|K_{rc}|/M_{rr}$. $K$ is assembled exactly per
//! node pair (6×6 blocks summed over the element's facets) before taking absolute values. Scaling the
//! mass of node $i$ by $s_i$ divides $g_i$ by $s_i$ exactly, which makes mass scaling simple
//! ([`mass_scaling_factors`]).
//!
//! **Element bound** (LDPMLab's per-tet eigenproblem, made rigorous). Both matrices are sums over the
//! tetrahedra: $K=\sum_tK_t$ (the tet's facets) and $M=\sum_tM_t$ with $M_t$ the mass of the parts of
//! the cells inside tet $t$ (sub-tets $(x_i,T,F,E)$ of its facets, spec §1.8, lumped and scaled like
//! the node blocks). Then
//! $$\frac{u^TKu}{u^TMu}=\frac{\sum_tu^TK_tu}{\sum_tu^TM_tu}\le\max_t\lambda_{max}(K_t,M_t)$$
//! (a ratio of sums of non-negative terms is at most the largest ratio). $\lambda_{max}(K_t,M_t)$ is the
//! largest eigenvalue of $L_t^{-1}K_tL_t^{-T}$, $M_t=L_tL_t^T$, on the tet's active DOFs (24 at most).
//! If facets were removed (a notch), $\sum_tM_t$ is smaller than $M$ and the bound only grows.
//! The element bound is usually much tighter than Gershgorin (on the jittered test lattices about
//! 1.9× the true $\omega^2_{max}$ against 4.5–8.6× for Gershgorin, which the full mass blocks'
//! off-diagonal coupling loosens) but costs a small symmetric eigenproblem per tet at setup.
//!
//! **Mass scaling** to a target step: with $\omega^2_{target}=(2f_s/\Delta t_{target})^2$ every node gets
//! $s_i=\max(1,e_i/\omega^2_{target})$ with $e_i=\max_{t\ni i}\lambda_{max}(K_t,M_t)$ (or $g_i$ if only
//! Gershgorin is computed). Since $M'_t\succeq(\min_{i\in t}s_i)M_t$, each tet's eigenvalue drops to
//! $\lambda_t/\min_{i\in t}s_i\le\omega^2_{target}$, so the bound after scaling meets the target
//! (likewise $g_i/s_i$ for Gershgorin).
//!
//! **Time step**: $\Delta t=f_s\cdot2/\sqrt{\omega^2_{bound}}$ with the safety factor $f_s=0.8$ by default
//! (spec §7.3): the bound already covers the linear elastic spectrum; the margin covers stiffening
//! that the elastic bound does not see (compressive hardening moduli above $E_0$ at large strain,
//! rounding) and keeps the highest modes away from the neutral-stability limit where the
//! energy error $(\omega\Delta t)^2/(4-(\omega\Delta t)^2)$ of the scheme grows without bound.
//!
//! **Stiffening beyond the elastic moduli** (compressive hardening). The talk's law hardens
//! exponentially in compression, $\sigma_b=\bar\sigma_c\exp(H_c(-\epsilon_N-\bar\sigma_c/E)/\bar\sigma_c)$,
//! so its tangent $H_c\sigma_b/\bar\sigma_c$ exceeds $E$ once $\sigma_b>\bar\sigma_c E/H_c$ and has no
//! upper bound: the largest tangent the law can reach is set by the strain the run reaches, not by
//! the parameters. Two safeguards, both built on the same domination argument: if every facet's
//! symmetric tangent satisfies $D^{sym}_k\preceq r_kD^{el}_k$ then $K_t^{sym}\preceq(\max_{k\in t}r_k)K_t$
//! and the element bound becomes $\omega^2\le\max_t\rho_t\lambda_{max}(K_t,M_t)$, $\rho_t=\max_{k\in t}r_k$
//! (Gershgorin: $g\max_kr_k$). The facet ratio is
//! $$r_k=\max\Big(1,\ \lambda_{max}\big(S\,\tfrac12(D_t+D_t^T)\,S\big)\Big),\qquad S=\mathrm{diag}(E_N,E_T,E_T)^{-1/2},$$
//! with $D_t=\partial\sigma/\partial(\epsilon_N,\epsilon_M,\epsilon_L)$ by forward AD of the law at the current
//! strain and committed history ([`facet_tangent_ratio`]). The floor 1 keeps the elastic bound: an
//! unloading facet returns to its elastic moduli. The coupling $\partial\sigma_N/\partial\epsilon_V$ through
//! $H_c(r_{DV})$ is left out (it vanishes where $H_c=H_{c0}$, i.e. $r_{DV}\le\kappa_{c1}$, the case of
//! confined compression), and the symmetric part stands for the non-symmetric tangent — an estimate
//! of the linearized scheme's limit rather than a proof, hence checked at run time:
//! - a step chosen for a stiffening ratio $r$ given up front ([`ExplicitOptions::stiffening`]):
//!   $\Delta t=f_s\cdot2/\sqrt{r\,\omega^2_{bound}}$;
//! - a check every $N$ steps ([`ExplicitOptions::tangent_check`]) of the current
//!   $\omega^2_{tan}=\min(\max_t\rho_t\lambda_t,\ g\max_kr_k)$ against the step: once
//!   $\Delta t\,\omega_{tan}>2$ the run stops with [`DynamicsError::TangentStep`] (naming the step,
//!   the limit and the stiffest facet) instead of diverging.
//!
//! [`ExplicitOptions::stiffening`]: super::ExplicitOptions::stiffening
//! [`ExplicitOptions::tangent_check`]: super::ExplicitOptions::tangent_check

use super::mass::{NodalMass, ReducedMass, cholesky};
use crate::assembly::DofMap;
use crate::error::DynamicsError;
use crate::kinematics::facet_stiffness;
use crate::material::{FacetLaw, FacetStrain};
use crate::model::Model;
use crate::tessellation::Cell;
use nalgebra::DMatrix;
use nalgebra::Matrix3;
use num_dual::DualSVec64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Which upper bounds of $\omega^2_{max}$ to compute.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundMethod {
    /// Node-wise Gershgorin only (cheapest).
    Gershgorin,
    /// Both; the smaller one is used.
    #[default]
    Both,
}

/// Upper bounds of $\omega^2_{max}$ and the critical time step they give.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyBound {
    /// Gershgorin bound $g=\max_ig_i$, 1/s².
    pub gershgorin: f64,
    /// Per node $g_i$ (0 for nodes without active DOFs).
    pub node_gershgorin: Vec<f64>,
    /// Element bound $\max_t\lambda_{max}(K_t,M_t)$, if computed.
    pub element: Option<f64>,
    /// Per node $e_i=\max_{t\ni i}\lambda_{max}(K_t,M_t)$, if computed.
    pub node_element: Option<Vec<f64>>,
    /// Per tet $\lambda_{max}(K_t,M_t)$, if computed.
    pub tet_element: Option<Vec<f64>>,
}

impl FrequencyBound {
    /// The bound used: the smaller of the computed ones.
    pub fn omega2(&self) -> f64 {
        self.element
            .map_or(self.gershgorin, |e| e.min(self.gershgorin))
    }

    /// $\omega_{max}$ bound, 1/s.
    pub fn omega(&self) -> f64 {
        self.omega2().sqrt()
    }

    /// Critical step $2/\omega_{bound}$ (s); the true critical step is at least this.
    pub fn critical_step(&self) -> f64 {
        2.0 / self.omega()
    }

    /// Bound of $\omega^2$ for the current tangent, given the facet ratios $r_k\ge1$ of
    /// [`facet_tangent_ratio`] (module docs): $\min(\max_t\rho_t\lambda_t,\ g\max_kr_k)$. Returns the
    /// bound and the facet with the largest ratio.
    pub fn tangent_omega2<L: FacetLaw>(&self, model: &Model<L>, ratios: &[f64]) -> (f64, usize) {
        let (mut kmax, mut rmax) = (0, 1.0);
        for (k, &r) in ratios.iter().enumerate() {
            if r > rmax {
                (kmax, rmax) = (k, r);
            }
        }
        let mut w2 = self.gershgorin * rmax;
        if let Some(tets) = &self.tet_element {
            let mut e: f64 = 0.0;
            for (t, &l) in tets.iter().enumerate() {
                let rho = ratios[model.tess.tet_facets(t)]
                    .iter()
                    .fold(1.0, |a: f64, &b| a.max(b));
                e = e.max(rho * l);
            }
            w2 = w2.min(e);
        }
        (w2, kmax)
    }
}

/// Stiffening ratio $r_k$ of facet `k` at the full displacement `u` and the committed histories
/// `hist` (module docs): the largest eigenvalue, at least 1, of the symmetric tangent scaled by the
/// elastic moduli. Allocates nothing.
pub fn facet_tangent_ratio<L: FacetLaw>(
    model: &Model<L>,
    k: usize,
    u: &[f64],
    hist: &[L::History],
) -> f64 {
    type D3 = DualSVec64<3>;
    let e = model.facet_strain(k, u);
    let seed = |x: f64, i: usize| D3::from_re(x).derivative(i);
    let strain = FacetStrain {
        n: seed(e.n, 0),
        m: seed(e.m, 1),
        l: seed(e.l, 2),
        v: D3::from_re(e.v),
    };
    let c = &model.consts[k];
    let s = model.law.stress(c, &strain, &hist[k]);
    let el = model.law.elastic_moduli(c);
    let d = |i: usize, j: usize| -> f64 {
        let g = s[i]
            .eps
            .unwrap_generic(nalgebra::Const::<3>, nalgebra::Const::<1>);
        g[j]
    };
    let a = Matrix3::from_fn(|i, j| 0.5 * (d(i, j) + d(j, i)) / (el[i] * el[j]).sqrt());
    let lmax = a.symmetric_eigenvalues().max();
    if lmax.is_finite() {
        lmax.max(1.0)
    } else {
        f64::INFINITY
    }
}

/// The facet ratios of [`facet_tangent_ratio`] for every facet into `out` (length: facets).
pub fn tangent_ratios_into<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    hist: &[L::History],
    out: &mut [f64],
) {
    for (k, r) in out.iter_mut().enumerate() {
        *r = facet_tangent_ratio(model, k, u, hist);
    }
}

/// Whether full DOF `d` is active (free or tied, not fixed or prescribed).
#[inline]
fn active(map: &DofMap, d: usize) -> bool {
    map.row(d).next().is_some()
}

/// Elastic facet stiffnesses of the model (spec §2.4) with the law's elastic moduli.
fn elastic_facet_stiffness<L: FacetLaw>(model: &Model<L>, k: usize) -> [[f64; 12]; 12] {
    let [en, em, el] = model.law.elastic_moduli(&model.consts[k]);
    let d = [[en, 0.0, 0.0], [0.0, em, 0.0], [0.0, 0.0, el]];
    facet_stiffness(&model.tess.facets[k], &d)
}

/// The active local components of node `i` and the inverse of the active part of its mass block.
fn active_inverse(
    mass: &NodalMass,
    map: &DofMap,
    i: usize,
) -> Result<(Vec<usize>, Vec<f64>), DynamicsError> {
    let comps: Vec<usize> = (0..6).filter(|&c| active(map, 6 * i + c)).collect();
    let k = comps.len();
    let m = mass.block(i);
    let a: Vec<f64> = (0..k * k).map(|x| m[comps[x / k]][comps[x % k]]).collect();
    let l = cholesky(&a, k).map_err(|p| DynamicsError::SingularMass {
        what: format!("node {i}"),
        reason: format!(
            "active block not positive definite at component {}",
            comps[p]
        ),
    })?;
    let mut inv = vec![0.0; k * k];
    for j in 0..k {
        let mut col = vec![0.0; k];
        col[j] = 1.0;
        super::mass::cholesky_solve_in_place(&l, k, &mut col);
        for r in 0..k {
            inv[r * k + j] = col[r];
        }
    }
    Ok((comps, inv))
}

/// Computes the upper bounds of $\omega^2_{max}$ of the elastic lattice (see the module docs).
pub fn frequency_bound<L: FacetLaw>(
    model: &Model<L>,
    mass: &NodalMass,
    map: &DofMap,
    method: BoundMethod,
) -> Result<FrequencyBound, DynamicsError> {
    let n_nodes = model.n_nodes();
    // exact node-pair blocks of K
    // ordered map: the row sums are accumulated in a fixed order, so Δt is bit-reproducible
    let mut blocks: BTreeMap<(u32, u32), [[f64; 6]; 6]> = BTreeMap::new();
    for (k, f) in model.tess.facets.iter().enumerate() {
        let kk = elastic_facet_stiffness(model, k);
        for (p, np) in [(0usize, f.i), (1, f.j)] {
            for (q, nq) in [(0usize, f.i), (1, f.j)] {
                let b = blocks.entry((np, nq)).or_insert([[0.0; 6]; 6]);
                for r in 0..6 {
                    for c in 0..6 {
                        b[r][c] += kk[6 * p + r][6 * q + c];
                    }
                }
            }
        }
    }
    let mut rowsum = vec![0.0; 6 * n_nodes];
    let mut inverses: Vec<Option<(Vec<usize>, Vec<f64>)>> = vec![None; n_nodes];
    for i in 0..n_nodes {
        if (0..6).any(|c| active(map, 6 * i + c)) {
            inverses[i] = Some(active_inverse(mass, map, i)?);
        }
    }
    for (&(i, j), b) in &blocks {
        let Some((comps, inv)) = &inverses[i as usize] else {
            continue;
        };
        let k = comps.len();
        let cols: Vec<usize> = (0..6)
            .filter(|&c| active(map, 6 * j as usize + c))
            .collect();
        for p in 0..k {
            let mut s = 0.0;
            for &c in &cols {
                let v: f64 = (0..k).map(|q| inv[p * k + q] * b[comps[q]][c]).sum();
                s += v.abs();
            }
            rowsum[6 * i as usize + comps[p]] += s;
        }
    }
    let node_gershgorin: Vec<f64> = (0..n_nodes)
        .map(|i| {
            rowsum[6 * i..6 * i + 6]
                .iter()
                .fold(0.0, |a: f64, &b| a.max(b))
        })
        .collect();
    let gershgorin = node_gershgorin.iter().fold(0.0, |a: f64, &b| a.max(b));
    let (element, node_element, tet_element) = match method {
        BoundMethod::Gershgorin => (None, None, None),
        BoundMethod::Both => {
            let per_tet = element_eigenvalues(model, mass, map)?;
            let mut per_node = vec![0.0; n_nodes];
            for (t, &l) in per_tet.iter().enumerate() {
                for &v in &model.tess.mesh.tets[t] {
                    let e: &mut f64 = &mut per_node[v as usize];
                    *e = e.max(l);
                }
            }
            (
                Some(per_tet.iter().fold(0.0, |a: f64, &b| a.max(b))),
                Some(per_node),
                Some(per_tet),
            )
        }
    };
    Ok(FrequencyBound {
        gershgorin,
        node_gershgorin,
        element,
        node_element,
        tet_element,
    })
}

/// $\lambda_{max}(K_t,M_t)$ of every tet (module docs; 0 for a tet without active DOFs).
fn element_eigenvalues<L: FacetLaw>(
    model: &Model<L>,
    mass: &NodalMass,
    map: &DofMap,
) -> Result<Vec<f64>, DynamicsError> {
    let tess = &model.tess;
    let rho_of = |i: usize| mass.density() * mass.scale_factors()[i];
    let diagonal = mass.lumping() == super::mass::MassLumping::Diagonal;
    let mut out = vec![0.0; model.n_tets()];
    for t in 0..model.n_tets() {
        let tet = tess.mesh.tets[t];
        let mut cells = [Cell::default(); 4];
        let mut touched = [false; 4];
        for k in tess.tet_facets(t) {
            let f = &tess.facets[k];
            for &a in &f.local {
                let a = a as usize;
                let x = tess.mesh.nodes[tet[a] as usize].x;
                cells[a].add_subtet(&x, &f.vertices);
                touched[a] = true;
            }
        }
        // active local DOFs of the touched nodes
        let dofs: Vec<usize> = (0..24)
            .filter(|&l| touched[l / 6] && active(map, 6 * tet[l / 6] as usize + l % 6))
            .collect();
        let n = dofs.len();
        if n == 0 {
            continue;
        }
        let mut mblk = [[[0.0; 6]; 6]; 4];
        for a in 0..4 {
            if touched[a] {
                let mut b = cells[a].mass_block(rho_of(tet[a] as usize));
                if diagonal {
                    for r in 0..6 {
                        for c in 0..6 {
                            if r != c {
                                b[r][c] = 0.0;
                            }
                        }
                    }
                }
                mblk[a] = b;
            }
        }
        let mut kt = [[0.0; 24]; 24];
        for k in tess.tet_facets(t) {
            let f = &tess.facets[k];
            let kk = elastic_facet_stiffness(model, k);
            let (a, b) = (6 * f.local[0] as usize, 6 * f.local[1] as usize);
            for r in 0..12 {
                let gr = if r < 6 { a + r } else { b + r - 6 };
                for c in 0..12 {
                    let gc = if c < 6 { a + c } else { b + c - 6 };
                    kt[gr][gc] += kk[r][c];
                }
            }
        }
        let mm: Vec<f64> = (0..n * n)
            .map(|x| {
                let (p, q) = (dofs[x / n], dofs[x % n]);
                if p / 6 == q / 6 {
                    mblk[p / 6][p % 6][q % 6]
                } else {
                    0.0
                }
            })
            .collect();
        let l = cholesky(&mm, n).map_err(|p| DynamicsError::SingularMass {
            what: format!("the cells inside tet {t}"),
            reason: format!("not positive definite at local DOF {}", dofs[p]),
        })?;
        // C = L^{-1} K L^{-T}
        let l = DMatrix::from_row_slice(n, n, &l);
        let k = DMatrix::from_fn(n, n, |r, c| kt[dofs[r]][dofs[c]]);
        let y = l
            .solve_lower_triangular(&k)
            .expect("Cholesky factor has a positive diagonal");
        let c = l
            .solve_lower_triangular(&y.transpose())
            .expect("Cholesky factor has a positive diagonal");
        let c = 0.5 * (&c + c.transpose());
        out[t] = c.symmetric_eigenvalues().max();
    }
    Ok(out)
}

/// Node scale factors $s_i=\max(1,e_i/\omega^2_{target})$ (element indicators; Gershgorin's $g_i$ if
/// the element bound was not computed) that bring the bound down to
/// $\omega^2_{target}=(2f_s/\Delta t_{target})^2$, so that $\Delta t_{target}$ is stable with the safety
/// factor $f_s$ (module docs).
pub fn mass_scaling_factors(bound: &FrequencyBound, target_step: f64, safety: f64) -> Vec<f64> {
    let w2 = (2.0 * safety / target_step).powi(2);
    bound
        .node_element
        .as_ref()
        .unwrap_or(&bound.node_gershgorin)
        .iter()
        .map(|&g| (g / w2).max(1.0))
        .collect()
}

/// Result of [`max_frequency_power`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerIteration {
    /// Rayleigh-quotient estimate of $\omega^2_{max}$ (a lower bound that converges to it), 1/s².
    pub omega2: f64,
    pub iterations: usize,
    /// Relative change of the estimate over the last iteration.
    pub change: f64,
}

/// Power iteration on $M_r^{-1}K_r$, matrix-free: $K_rv=T^Tf_{int}(Tv)$ with the model's internal
/// forces at history `hist`, which must be a linear function near zero (the elastic law, or any law
/// in its elastic range: the iterates are scaled to $\max|Tv|=10^{-9}$ mm). The Rayleigh quotient
/// $v^TK_rv/v^TM_rv$ increases monotonically to $\omega^2_{max}$; stops when its relative change is
/// below `tol`. The start vector is seeded (`seed`).
pub fn max_frequency_power<L: FacetLaw>(
    model: &Model<L>,
    hist: &[L::History],
    mass: &NodalMass,
    reduced: &ReducedMass,
    map: &DofMap,
    tol: f64,
    max_iter: usize,
    seed: u64,
) -> PowerIteration {
    let (n, nr) = (model.n_dofs(), map.n_reduced());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x: Vec<f64> = (0..nr).map(|_| rng.random::<f64>() - 0.5).collect();
    let mut u = vec![0.0; n];
    let mut f = vec![0.0; n];
    let mut kr = vec![0.0; nr];
    let mut est = 0.0;
    let mut change = f64::INFINITY;
    let mut it = 0;
    while it < max_iter {
        expand_homogeneous(map, &x, &mut u);
        let s = 1e-9
            / u.iter()
                .fold(0.0, |a: f64, &b| a.max(b.abs()))
                .max(f64::MIN_POSITIVE);
        u.iter_mut().for_each(|v| *v *= s);
        x.iter_mut().for_each(|v| *v *= s);
        model.internal_forces_into(&u, hist, &mut f);
        map.restrict_into(&f, &mut kr);
        let num: f64 = x.iter().zip(&kr).map(|(a, b)| a * b).sum();
        let den = mass.inner(&u, &u);
        let new = num / den;
        change = ((new - est) / new).abs();
        est = new;
        it += 1;
        if change < tol {
            break;
        }
        reduced.solve_into(&kr, &mut x);
    }
    PowerIteration {
        omega2: est,
        iterations: it,
        change,
    }
}

/// $u=Tu_r$ (the homogeneous part of the expansion: no $\bar u$, no $\lambda\hat u$).
pub fn expand_homogeneous(map: &DofMap, u_r: &[f64], u: &mut [f64]) {
    for (d, ud) in u.iter_mut().enumerate() {
        *ud = map.row(d).map(|(c, v)| v * u_r[c]).sum();
    }
}
