//! Rigid-particle kinematics of a facet: displacement jump, facet strains, internal forces, the B
//! operator and the analytic elastic facet stiffness (spec §2.1–2.4). Generic over [`Scalar`].
//!
//! Each node carries $Q_p=[u_p;\theta_p]$. The displacement of the facet centroid seen from node $p$ is
//! $u_p+\theta_p\times r_p$ with $r_p=x_C-x_p$, so the jump is
//! $$\[u_C\]=u_j+\theta_j\times r_j-u_i-\theta_i\times r_i,$$
//! and the facet strains are $\epsilon=(n^T,m^T,l^T)\[u_C\]/l_e$ (spec §2.2). A rigid motion of the pair
//! gives $\[u_C\]=0$ exactly (same $u$, same $\theta$: $\theta\times(r_j-r_i)=\theta\times(x_i-x_j)$ cancels
//! with the translation difference of a rigid rotation).
//!
//! Virtual work $\delta W=l_eA_k\,\sigma\cdot\delta\epsilon$ gives the resisting forces (spec §2.3), with
//! the traction $t=\sigma_Nn+\sigma_Mm+\sigma_Ll$:
//! $$F_i=-A_k\,[\,t;\ r_i\times t\,],\qquad F_j=+A_k\,[\,t;\ r_j\times t\,].$$
//!
//! The tet's volumetric strain (spec §3.2, Chrono's 1/3 convention) is linearized consistently with the
//! small-displacement kinematics: $\epsilon_V=\frac{1}{3V_0}\sum_v \frac{\partial V}{\partial x_v}\cdot u_v$.

use crate::scalar::{Scalar, zero};
use crate::tessellation::Facet;

/// The part of a [`Facet`] the strain and force kernels read, packed (144 bytes against the
/// facet's 248: no owner ids, centroid or triangle vertices), so that the per-tet loop streams
/// only what it uses. Built once per facet by the model ([`crate::model::Model::kin`]); every
/// value is the facet's own (or, for $1/l_e$, computed from it exactly as the kernels did), so
/// the kernels give the same bits from either.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetKin {
    /// Rows $n, m, l$ of the facet frame.
    pub frame: [[f64; 3]; 3],
    /// Lever arms $r_i=x_C-x_i$ and $r_j=x_C-x_j$.
    pub ri: [f64; 3],
    pub rj: [f64; 3],
    /// $1/l_e$.
    pub inv_length: f64,
    /// Projected area $A_k$.
    pub area: f64,
    /// Position of nodes i and j among the tet's vertices (0..4).
    pub local: [u8; 2],
}

impl From<&Facet> for FacetKin {
    fn from(f: &Facet) -> Self {
        Self {
            frame: f.frame,
            ri: f.ri,
            rj: f.rj,
            inv_length: 1.0 / f.length,
            area: f.area,
            local: f.local,
        }
    }
}

/// Cross product in the scalar type.
#[inline(always)]
pub fn cross<T: Scalar>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// $\theta\times r$ with a constant lever arm.
#[inline(always)]
fn cross_const<T: Scalar>(th: &[T; 3], r: &[f64; 3]) -> [T; 3] {
    [
        th[1] * r[2] - th[2] * r[1],
        th[2] * r[0] - th[0] * r[2],
        th[0] * r[1] - th[1] * r[0],
    ]
}

/// Displacement jump $\[u_C\]$ at the facet centroid; `qi`, `qj` are the 6 DOFs of nodes i and j.
#[inline]
pub fn jump<T: Scalar>(f: &FacetKin, qi: &[T; 6], qj: &[T; 6]) -> [T; 3] {
    let ti = cross_const(&[qi[3], qi[4], qi[5]], &f.ri);
    let tj = cross_const(&[qj[3], qj[4], qj[5]], &f.rj);
    [
        qj[0] + tj[0] - qi[0] - ti[0],
        qj[1] + tj[1] - qi[1] - ti[1],
        qj[2] + tj[2] - qi[2] - ti[2],
    ]
}

/// Facet strains $(\epsilon_N,\epsilon_M,\epsilon_L)=P\[u_C\]/l_e$.
#[inline]
pub fn facet_strain<T: Scalar>(f: &FacetKin, qi: &[T; 6], qj: &[T; 6]) -> [T; 3] {
    let d = jump(f, qi, qj);
    let inv = f.inv_length;
    f.frame
        .map(|row| (d[0] * row[0] + d[1] * row[1] + d[2] * row[2]) * inv)
}

/// Internal (resisting) forces of the facet on nodes i and j for the facet stresses `sigma`.
#[inline]
pub fn facet_forces<T: Scalar>(f: &FacetKin, sigma: &[T; 3]) -> ([T; 6], [T; 6]) {
    let [n, m, l] = &f.frame;
    let a = f.area;
    let t: [T; 3] =
        std::array::from_fn(|c| (sigma[0] * n[c] + sigma[1] * m[c] + sigma[2] * l[c]) * a);
    // r × t = −(t × r)
    let mi = cross_const(&t, &f.ri);
    let mj = cross_const(&t, &f.rj);
    let fi = [-t[0], -t[1], -t[2], mi[0], mi[1], mi[2]];
    let fj = [t[0], t[1], t[2], -mj[0], -mj[1], -mj[2]];
    (fi, fj)
}

/// The facet B operator (3×12): $\epsilon=B\,\[Q_i;Q_j\]$ with $B=[-B^i,\ B^j]$,
/// $B^p=\frac1{l_e}[\,v^T,\ (r_p\times v)^T]$ for the rows $v=n,m,l$ (spec §2.2).
pub fn b_matrix(f: &Facet) -> [[f64; 12]; 3] {
    let mut b = [[0.0; 12]; 3];
    let inv = 1.0 / f.length;
    for (row, v) in f.frame.iter().enumerate() {
        let ci = cross(&f.ri, v);
        let cj = cross(&f.rj, v);
        for c in 0..3 {
            b[row][c] = -v[c] * inv;
            b[row][3 + c] = -ci[c] * inv;
            b[row][6 + c] = v[c] * inv;
            b[row][9 + c] = cj[c] * inv;
        }
    }
    b
}

/// Facet stiffness $K=l_eA_k\,B^TDB$ (12×12) for a 3×3 material tangent `d` ($\partial\sigma/\partial\epsilon$,
/// possibly non-symmetric). With $D=\mathrm{diag}(E_0,\alpha E_0,\alpha E_0)$ it is the analytic elastic
/// stiffness of spec §2.4.
pub fn facet_stiffness(f: &Facet, d: &[[f64; 3]; 3]) -> [[f64; 12]; 12] {
    let b = b_matrix(f);
    let w = f.length * f.area;
    let mut db = [[0.0; 12]; 3];
    for r in 0..3 {
        for c in 0..12 {
            db[r][c] = (0..3).map(|s| d[r][s] * b[s][c]).sum();
        }
    }
    let mut k = [[0.0; 12]; 12];
    for (r, kr) in k.iter_mut().enumerate() {
        for (c, kc) in kr.iter_mut().enumerate() {
            *kc = w * (0..3).map(|s| b[s][r] * db[s][c]).sum::<f64>();
        }
    }
    k
}

/// Gradient of the tet volume with respect to its four vertex positions, $\partial V/\partial x_v$.
pub fn volume_gradient(x: &[[f64; 3]; 4]) -> [[f64; 3]; 4] {
    let e = |a: usize, b: usize| [x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]];
    let (b, c, d) = (e(0, 1), e(0, 2), e(0, 3));
    let g1 = cross(&c, &d).map(|v| v / 6.0);
    let g2 = cross(&d, &b).map(|v| v / 6.0);
    let g3 = cross(&b, &c).map(|v| v / 6.0);
    let g0 = std::array::from_fn(|k| -(g1[k] + g2[k] + g3[k]));
    [g0, g1, g2, g3]
}

/// Linearized volumetric strain $\epsilon_V$ of a tet from its 24 local DOFs, given
/// `grad_over_3v0` $=\partial V/\partial x_v/(3V_0)$.
#[inline]
pub fn volumetric_strain<T: Scalar>(grad_over_3v0: &[[f64; 3]; 4], q: &[T; 24]) -> T {
    let mut ev = zero::<T>();
    for (v, g) in grad_over_3v0.iter().enumerate() {
        ev += q[6 * v] * g[0] + q[6 * v + 1] * g[1] + q[6 * v + 2] * g[2];
    }
    ev
}
