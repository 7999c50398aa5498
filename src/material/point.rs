//! Material-point driver: one facet driven along a prescribed strain path, each point one committed
//! increment (the `ldpm material` command).
//!
//! For increment $k$ the driver calls [`FacetLaw::update`] at the prescribed strain with the committed
//! history of increment $k-1$ and commits the result (option A of §4.3; with the strain prescribed,
//! option B would re-evaluate the same strain with the new flags and give the same committed state).
//! It records the committed stress and the energies per unit facet area (N/mm):
//! $$W_k=W_{k-1}+l_e\sum_{i\in\{N,M,L\}}\tfrac12(\sigma_i^{k}+\sigma_i^{k-1})(\epsilon_i^{k}-\epsilon_i^{k-1}),
//! \qquad D_k=W_k-l_e\Big(\frac{\sigma_N^2}{2E_N}+\frac{\sigma_M^2+\sigma_L^2}{2E_T}\Big)_k,$$
//! the trapezoidal work of the facet traction ($\delta W=l_eA\,\sigma\cdot\delta\epsilon$ per unit area) minus
//! the elastic energy recoverable by unloading with the elastic moduli: the dissipated energy. At full
//! separation ($\sigma=0$) $D=W$; in pure tension to full separation it is the fracture energy $G_t$.
//! The path starts from the virgin state at zero strain.

use super::effective::effective_report;
use super::{BranchFlags, FacetGeom, FacetLaw, FacetStrain};
use crate::error::MaterialError;

/// One committed increment of a material-point run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointRecord {
    pub strain: FacetStrain<f64>,
    pub stress: [f64; 3],
    /// Effective strain $\epsilon$.
    pub eps_eff: f64,
    /// Effective stress $\sqrt{\sigma_N^2+\sigma_T^2/\alpha}$.
    pub sigma_eff: f64,
    /// Coupling angle ω (rad).
    pub omega: f64,
    /// Work per unit facet area so far (N/mm).
    pub work: f64,
    /// Dissipated energy per unit facet area so far (N/mm).
    pub dissipated: f64,
    /// Branch flags after the increment.
    pub flags: BranchFlags,
    /// Whether a path flag switched at this increment.
    pub switched: bool,
}

/// Run `law` for a facet of element length `length` (mm) along `path`. The volumetric strain of the
/// path is passed only to laws that use it. Errors: bad length or a non-finite strain (naming the row,
/// 1-based) or a non-finite stress.
pub fn run_path<L: FacetLaw>(
    law: &L,
    length: f64,
    path: &[FacetStrain<f64>],
) -> Result<Vec<PointRecord>, MaterialError> {
    let geom = FacetGeom {
        length,
        area: 1.0,
        diameters: [0.0, 0.0],
    };
    let c = law.prepare(&geom)?;
    let [en, et, _] = law.elastic_moduli(&c);
    let alpha = et / en;
    let mut hist = law.initial_history(&c);
    let mut prev_e = FacetStrain::<f64>::default();
    let mut prev_s = [0.0; 3];
    let mut work = 0.0;
    let mut out = Vec::with_capacity(path.len());
    for (row, e) in path.iter().enumerate() {
        if ![e.n, e.m, e.l, e.v].iter().all(|x| x.is_finite()) {
            return Err(MaterialError::Invalid(format!(
                "path row {}: non-finite strain",
                row + 1
            )));
        }
        let e = FacetStrain {
            v: if L::USES_VOLUMETRIC { e.v } else { 0.0 },
            ..*e
        };
        let up = law.update(&c, &e, &hist);
        let s = up.stress;
        if !s.iter().all(|x| x.is_finite()) {
            return Err(MaterialError::Invalid(format!(
                "path row {}: non-finite stress {s:?}",
                row + 1
            )));
        }
        let de = [e.n - prev_e.n, e.m - prev_e.m, e.l - prev_e.l];
        work += length
            * (0..3)
                .map(|i| 0.5 * (s[i] + prev_s[i]) * de[i])
                .sum::<f64>();
        let recoverable =
            length * (s[0] * s[0] / (2.0 * en) + (s[1] * s[1] + s[2] * s[2]) / (2.0 * et));
        let (eps_eff, omega, sigma_eff) = effective_report(&e, &s, alpha);
        hist = up.history;
        out.push(PointRecord {
            strain: e,
            stress: s,
            eps_eff,
            sigma_eff,
            omega,
            work,
            dissipated: work - recoverable,
            flags: law.flags(&hist),
            switched: up.switched,
        });
        prev_e = e;
        prev_s = s;
    }
    Ok(out)
}

/// A monotone path from zero to `end` in `n` equal steps (test and example helper).
pub fn linear_path(end: FacetStrain<f64>, n: usize) -> Vec<FacetStrain<f64>> {
    (1..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            FacetStrain {
                n: end.n * t,
                m: end.m * t,
                l: end.l * t,
                v: end.v * t,
            }
        })
        .collect()
}
