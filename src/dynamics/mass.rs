//! Nodal masses (spec §1.8) and the reduced mass operator $M_r=T^TMT$ of a [`DofMap`].
//!
//! **Node blocks.** The cell of node $i$ moves rigidly with $\dot u_i+\dot\theta_i\times r$, so its kinetic
//! energy is $\tfrac12\dot Q_i^TM_i\dot Q_i$ with the 6×6 block of spec §1.8,
//! $$M_i=\begin{bmatrix}m_iI&-\[S_i\]_\times\\ \[S_i\]_\times&J_i\end{bmatrix}$$
//! (from [`Tessellation::mass_blocks`]). The global mass $M=\mathrm{diag}(M_1,\dots,M_N)$ is block
//! diagonal. [`MassLumping::Block`] (default) keeps the full blocks: they are exact for the rigid cell
//! and inverting a 6×6 per node once at setup is cheap. [`MassLumping::Diagonal`] keeps
//! $(m_i,m_i,m_i,J_{xx},J_{yy},J_{zz})$ as LDPMLab does; it drops the coupling $S_i$ between
//! translation and rotation of a cell whose centroid is off the node.
//!
//! **Mass scaling** multiplies whole node blocks, $M_i\leftarrow s_iM_i$ with $s_i\ge1$
//! ([`NodalMass::scale_nodes`]); the added mass is reported as $\sum_i(s_i-1)m_i/\sum_im_i$.
//!
//! **Reduced mass.** With the DOF map $u=\bar u+\lambda\hat u+Tu_r$ the equations of motion of the
//! unknowns are $T^T(M\ddot u+C\dot u+f_{int}-f_{ext})=0$, i.e.
//! $$M_r\ddot u_r=T^T(f_{ext}-f_{int})-\hat m\,\ddot\lambda-\ldots,\qquad M_r=T^TMT,\quad \hat m=T^TM\hat u .$$
//! $M_r$ is exact (no further lumping). Its structure: every node $i$ contributes
//! $T_i^TM_iT_i$ with $T_i$ the 6 rows of $T$ of its DOFs, $T_i=P_i+Q_i$, where $P_i$ selects the
//! node's own free unknowns and $Q_i$ holds the tie coefficients on the platen masters' unknowns. So
//! $$M_r=\begin{bmatrix}\mathrm{diag}(A_i)&B\\B^T&C\end{bmatrix},\quad A_i=P_i^TM_iP_i,\ B_i=P_i^TM_iQ_i,\
//! C=\textstyle\sum_iQ_i^TM_iQ_i,$$
//! an arrowhead matrix: free blocks $A_i$ (up to 6×6) couple only to the masters. [`ReducedMass`]
//! solves $M_ra=f$ exactly by block elimination: $z_i=A_i^{-1}f_i$, Schur complement
//! $S=C-\sum_iB_i^TA_i^{-1}B_i$ (6 per master, factored once by Cholesky),
//! $a_M=S^{-1}(f_M-\sum_iB_i^Tz_i)$, $a_i=z_i-A_i^{-1}B_ia_M$. Without ties this is one small
//! block solve per node. Everything is factored at setup; a solve allocates nothing.

use crate::assembly::DofMap;
use crate::error::{DofName, DynamicsError};
use crate::tessellation::Tessellation;
use nalgebra::DMatrix;

/// How the 6×6 cell mass blocks are used.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassLumping {
    /// Full rigid-cell blocks (spec §1.8).
    #[default]
    Block,
    /// Diagonal of the blocks: $(m,m,m,J_{xx},J_{yy},J_{zz})$ (LDPMLab).
    Diagonal,
}

/// The node-block mass matrix $M=\mathrm{diag}(M_i)$ (after lumping and mass scaling).
#[derive(Clone, Debug, PartialEq)]
pub struct NodalMass {
    blocks: Vec<[[f64; 6]; 6]>,
    /// Translational masses before scaling.
    base_mass: Vec<f64>,
    /// Scale factors $s_i$ applied so far.
    scale: Vec<f64>,
    lumping: MassLumping,
    density: f64,
}

impl NodalMass {
    /// Cell masses of the tessellation for the density `rho` (t/mm³).
    pub fn new(tess: &Tessellation, rho: f64, lumping: MassLumping) -> Result<Self, DynamicsError> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(DynamicsError::BadParameter {
                name: "density",
                value: rho,
                reason: "must be finite and > 0".into(),
            });
        }
        let mut blocks = tess.mass_blocks(rho);
        if lumping == MassLumping::Diagonal {
            for b in &mut blocks {
                *b = lump(b);
            }
        }
        let base_mass = blocks.iter().map(|b| b[0][0]).collect();
        let scale = vec![1.0; blocks.len()];
        Ok(Self {
            blocks,
            base_mass,
            scale,
            lumping,
            density: rho,
        })
    }

    /// The density the blocks were computed with, t/mm³.
    pub fn density(&self) -> f64 {
        self.density
    }

    pub fn lumping(&self) -> MassLumping {
        self.lumping
    }

    pub fn n_nodes(&self) -> usize {
        self.blocks.len()
    }

    /// The block of node `i`.
    #[inline]
    pub fn block(&self, i: usize) -> &[[f64; 6]; 6] {
        &self.blocks[i]
    }

    pub fn blocks(&self) -> &[[[f64; 6]; 6]] {
        &self.blocks
    }

    /// Mass scale factors $s_i$ (1 where no mass was added).
    pub fn scale_factors(&self) -> &[f64] {
        &self.scale
    }

    /// Multiplies the block of node `i` by `s[i]` (≥ 1; factors compound with earlier ones).
    pub fn scale_nodes(&mut self, s: &[f64]) -> Result<(), DynamicsError> {
        assert_eq!(s.len(), self.blocks.len(), "one scale factor per node");
        if let Some((i, &v)) = s
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 1.0))
        {
            return Err(DynamicsError::BadParameter {
                name: "mass scale factor",
                value: v,
                reason: format!("node {i}: must be finite and ≥ 1"),
            });
        }
        for ((b, sc), &f) in self.blocks.iter_mut().zip(&mut self.scale).zip(s) {
            if f != 1.0 {
                b.iter_mut().flatten().for_each(|x| *x *= f);
                *sc *= f;
            }
        }
        Ok(())
    }

    /// Total translational mass before scaling, t.
    pub fn base_total_mass(&self) -> f64 {
        self.base_mass.iter().sum()
    }

    /// Total translational mass (after scaling), t.
    pub fn total_mass(&self) -> f64 {
        self.blocks.iter().map(|b| b[0][0]).sum()
    }

    /// Mass added by scaling as a fraction of the physical mass, $\sum(s_i-1)m_i/\sum m_i$.
    pub fn added_mass_fraction(&self) -> f64 {
        let base = self.base_total_mass();
        (self.total_mass() - base) / base
    }

    /// $Mv$ for a full DOF vector (`out` overwritten).
    #[inline]
    pub fn mul_into(&self, v: &[f64], out: &mut [f64]) {
        debug_assert_eq!(v.len(), 6 * self.blocks.len());
        for (i, b) in self.blocks.iter().enumerate() {
            let vi = &v[6 * i..6 * i + 6];
            for r in 0..6 {
                out[6 * i + r] = (0..6).map(|c| b[r][c] * vi[c]).sum();
            }
        }
    }

    /// $v^TMw$ for full DOF vectors.
    #[inline]
    pub fn inner(&self, v: &[f64], w: &[f64]) -> f64 {
        let mut s = 0.0;
        for (i, b) in self.blocks.iter().enumerate() {
            let (vi, wi) = (&v[6 * i..6 * i + 6], &w[6 * i..6 * i + 6]);
            for r in 0..6 {
                if vi[r] != 0.0 {
                    s += vi[r] * (0..6).map(|c| b[r][c] * wi[c]).sum::<f64>();
                }
            }
        }
        s
    }

    /// Kinetic energy $\tfrac12v^TMv$ of a full velocity vector.
    #[inline]
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        0.5 * self.inner(v, v)
    }
}

/// The diagonal of a block.
fn lump(b: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let mut d = [[0.0; 6]; 6];
    for k in 0..6 {
        d[k][k] = b[k][k];
    }
    d
}

/// Cholesky factor (lower, row-major n×n) of a symmetric positive definite matrix, or the index of
/// the first non-positive pivot.
pub(crate) fn cholesky(a: &[f64], n: usize) -> Result<Vec<f64>, usize> {
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        // relative pivot test: a block that lost (nearly) all its mass in one direction is singular
        if !(d > 1e-13 * a[j * n + j].abs().max(f64::MIN_POSITIVE)) || !d.is_finite() {
            return Err(j);
        }
        let d = d.sqrt();
        l[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / d;
        }
    }
    Ok(l)
}

/// In-place $x\leftarrow (LL^T)^{-1}x$ for a row-major lower factor `l` (n×n).
#[inline]
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

/// Inverse of a small SPD matrix through its Cholesky factor.
fn spd_inverse(a: &[f64], n: usize) -> Result<Vec<f64>, usize> {
    let l = cholesky(a, n)?;
    let mut inv = vec![0.0; n * n];
    let mut col = vec![0.0; n];
    for j in 0..n {
        col.iter_mut().for_each(|c| *c = 0.0);
        col[j] = 1.0;
        cholesky_solve_in_place(&l, n, &mut col);
        for i in 0..n {
            inv[i * n + j] = col[i];
        }
    }
    Ok(inv)
}

/// The free unknowns of one node and the inverse of their mass block $A_i^{-1}$ (k×k, stride 6).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Leaf {
    idx: [u32; 6],
    k: u8,
    inv: [f64; 36],
    /// Index into `ReducedMass::couplings`, or `u32::MAX` for a node without ties.
    coupling: u32,
}

/// The exact inverse of $M_r=T^TMT$ by block elimination (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ReducedMass {
    n_reduced: usize,
    n_free: usize,
    leaves: Vec<Leaf>,
    /// Per tied node: $A_i^{-1}B_i$, k × nm row-major.
    couplings: Vec<Vec<f64>>,
    /// Cholesky factor of the masters' Schur complement $S$ (nm × nm).
    schur: Vec<f64>,
    n_master_dofs: usize,
}

/// The human name of reduced unknown `r` of `map`.
pub fn reduced_dof_name(map: &DofMap, r: usize) -> DofName {
    match map.full_of_reduced(r) {
        Some(d) => DofName::Node {
            node: d / 6,
            component: d % 6,
        },
        None => {
            let (master, component) = map.master_of_reduced(r).unwrap_or((usize::MAX, 0));
            DofName::Master { master, component }
        }
    }
}

impl ReducedMass {
    /// Factors $M_r=T^TMT$ for the map. Errors name the node or master whose mass is singular.
    pub fn new(mass: &NodalMass, map: &DofMap) -> Result<Self, DynamicsError> {
        let n_nodes = mass.n_nodes();
        if map.n_full() != 6 * n_nodes {
            return Err(crate::error::ModelError::Dimension {
                what: "DOF map (full DOFs)",
                expected: 6 * n_nodes,
                got: map.n_full(),
            }
            .into());
        }
        let n_free = map.n_free();
        let nm = map.n_reduced() - n_free;
        let mut leaves = Vec::with_capacity(n_nodes);
        let mut couplings = Vec::new();
        let mut c_mat = vec![0.0; nm * nm];
        for i in 0..n_nodes {
            let m = mass.block(i);
            // P_i: own free unknowns (local component, reduced index); Q_i: 6 × nm tie coefficients
            let mut own: Vec<(usize, usize)> = Vec::with_capacity(6);
            let mut q = vec![0.0; if nm > 0 { 6 * nm } else { 0 }];
            let mut tied = false;
            for c in 0..6 {
                for (col, coef) in map.row(6 * i + c) {
                    if col < n_free {
                        own.push((c, col));
                    } else {
                        q[c * nm + (col - n_free)] += coef;
                        tied = true;
                    }
                }
            }
            let k = own.len();
            let mut a = vec![0.0; k * k];
            for (p, &(cp, _)) in own.iter().enumerate() {
                for (s, &(cs, _)) in own.iter().enumerate() {
                    a[p * k + s] = m[cp][cs];
                }
            }
            let inv = if k > 0 {
                spd_inverse(&a, k).map_err(|p| DynamicsError::SingularMass {
                    what: format!("node {i}"),
                    reason: format!(
                        "the block of its free DOFs is not positive definite (pivot {p}, \
                         component {}); does the node belong to a cell of positive volume?",
                        own[p].0
                    ),
                })?
            } else {
                Vec::new()
            };
            let mut leaf = Leaf {
                idx: [0; 6],
                k: k as u8,
                inv: [0.0; 36],
                coupling: u32::MAX,
            };
            for (p, &(_, r)) in own.iter().enumerate() {
                leaf.idx[p] = r as u32;
                for s in 0..k {
                    leaf.inv[p * 6 + s] = inv[p * k + s];
                }
            }
            if tied {
                // M_i Q_i (6 × nm)
                let mut mq = vec![0.0; 6 * nm];
                for r in 0..6 {
                    for col in 0..nm {
                        mq[r * nm + col] = (0..6).map(|c| m[r][c] * q[c * nm + col]).sum();
                    }
                }
                // C += Q^T M Q
                for a_ in 0..nm {
                    for b_ in 0..nm {
                        c_mat[a_ * nm + b_] += (0..6)
                            .map(|c| q[c * nm + a_] * mq[c * nm + b_])
                            .sum::<f64>();
                    }
                }
                if k > 0 {
                    // B = P^T M Q (k × nm); A^{-1}B; S -= B^T A^{-1} B
                    let b: Vec<f64> = (0..k * nm)
                        .map(|x| mq[own[x / nm].0 * nm + x % nm])
                        .collect();
                    let mut aib = vec![0.0; k * nm];
                    for p in 0..k {
                        for col in 0..nm {
                            aib[p * nm + col] =
                                (0..k).map(|s| inv[p * k + s] * b[s * nm + col]).sum();
                        }
                    }
                    for a_ in 0..nm {
                        for b_ in 0..nm {
                            c_mat[a_ * nm + b_] -= (0..k)
                                .map(|p| b[p * nm + a_] * aib[p * nm + b_])
                                .sum::<f64>();
                        }
                    }
                    leaf.coupling = couplings.len() as u32;
                    couplings.push(aib);
                }
            }
            leaves.push(leaf);
        }
        let schur = if nm > 0 {
            cholesky(&c_mat, nm).map_err(|p| DynamicsError::SingularMass {
                what: format!("master {}", p / 6),
                reason: format!(
                    "component {} carries no mass (no tied DOF moves with it); fix that DOF",
                    p % 6
                ),
            })?
        } else {
            Vec::new()
        };
        Ok(Self {
            n_reduced: map.n_reduced(),
            n_free,
            leaves,
            couplings,
            schur,
            n_master_dofs: nm,
        })
    }

    pub fn n_reduced(&self) -> usize {
        self.n_reduced
    }

    /// $a=M_r^{-1}f$ (reduced vectors; `a` overwritten). Allocates nothing.
    pub fn solve_into(&self, f: &[f64], a: &mut [f64]) {
        debug_assert_eq!(f.len(), self.n_reduced);
        debug_assert_eq!(a.len(), self.n_reduced);
        for leaf in &self.leaves {
            let k = leaf.k as usize;
            for p in 0..k {
                let row = &leaf.inv[6 * p..6 * p + k];
                a[leaf.idx[p] as usize] = (0..k).map(|s| row[s] * f[leaf.idx[s] as usize]).sum();
            }
        }
        let nm = self.n_master_dofs;
        if nm == 0 {
            return;
        }
        let n_free = self.n_free;
        // g = f_M − Σ_i (A_i^{-1}B_i)^T f_i, then a_M = S^{-1} g
        a[n_free..].copy_from_slice(&f[n_free..]);
        for leaf in self.leaves.iter().filter(|l| l.coupling != u32::MAX) {
            let aib = &self.couplings[leaf.coupling as usize];
            for p in 0..leaf.k as usize {
                let fp = f[leaf.idx[p] as usize];
                for col in 0..nm {
                    a[n_free + col] -= aib[p * nm + col] * fp;
                }
            }
        }
        let (free, masters) = a.split_at_mut(n_free);
        cholesky_solve_in_place(&self.schur, nm, masters);
        for leaf in self.leaves.iter().filter(|l| l.coupling != u32::MAX) {
            let aib = &self.couplings[leaf.coupling as usize];
            for p in 0..leaf.k as usize {
                free[leaf.idx[p] as usize] -= (0..nm)
                    .map(|col| aib[p * nm + col] * masters[col])
                    .sum::<f64>();
            }
        }
    }
}

/// The nonzeros of the reduced mass $T^TMT$ as `(row, column, value)`, sorted by column, then row
/// (each node block $T_i^TM_iT_i$ summed in; an entry appears once).
pub fn reduced_mass_entries(mass: &NodalMass, map: &DofMap) -> Vec<(usize, usize, f64)> {
    let mut acc = std::collections::BTreeMap::<(usize, usize), f64>::new();
    for i in 0..mass.n_nodes() {
        let m = mass.block(i);
        for a in 0..6 {
            for (ra, ca) in map.row(6 * i + a) {
                for b in 0..6 {
                    for (rb, cb) in map.row(6 * i + b) {
                        *acc.entry((rb, ra)).or_insert(0.0) += ca * m[a][b] * cb;
                    }
                }
            }
        }
    }
    acc.into_iter().map(|((c, r), v)| (r, c, v)).collect()
}

/// The dense reduced mass $T^TMT$ (for tests and small checks).
pub fn dense_reduced_mass(mass: &NodalMass, map: &DofMap) -> DMatrix<f64> {
    let nr = map.n_reduced();
    let mut out = DMatrix::zeros(nr, nr);
    for (r, c, v) in reduced_mass_entries(mass, map) {
        out[(r, c)] = v;
    }
    out
}
