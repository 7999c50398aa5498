//! Facet fields of a run for its outputs: strain, stress, crack opening, damage and dissipated
//! energy per facet, from the displacements and the committed histories (the law's own stress
//! function, so every law is covered).
//!
//! Per facet $k$ with volume $l_eA_k$ (spec §2.3), elastic moduli $D=\mathrm{diag}(E_N,E_T,E_T)$:
//! - work $W_k=l_eA_k\int\sigma\cdot d\epsilon$, by the trapezoidal rule between updates;
//! - recoverable energy $U_k=\tfrac12 l_eA_k\,\sigma\cdot D^{-1}\sigma$ — the talk's law and Law A
//!   unload with the elastic slope, so this is what an unloading to zero stress returns;
//! - dissipated energy $W_k-U_k$ (≥ 0 up to the integration error of the trapezoid);
//! - crack opening $w_k=l_e\,|\epsilon-D^{-1}\sigma|$ (the inelastic part of the strain times the
//!   element length, spec §3.4);
//! - damage $1-\sigma_{eff}/(E_N\epsilon_{eff})$ clamped to $\[0,1\]$, with
//!   $\epsilon_{eff}=\sqrt{\epsilon_N^2+\alpha\epsilon_T^2}$, $\sigma_{eff}=\sqrt{\sigma_N^2+\sigma_T^2/\alpha}$,
//!   $\alpha=E_T/E_N$ (0 for a facet at rest).
//!
//! The trapezoid is exact for paths linear between updates; a static run updates at every converged
//! increment, an explicit run at every output row (its total internal work comes from its own
//! step-by-step energy account).

use crate::material::FacetLaw;
use crate::model::Model;

/// Per-facet fields, updated in place.
#[derive(Clone, Debug)]
pub struct FacetFields {
    pub strain: Vec<[f64; 3]>,
    pub stress: Vec<[f64; 3]>,
    pub work: Vec<f64>,
    pub dissipated: Vec<f64>,
    pub opening: Vec<f64>,
    pub damage: Vec<f64>,
    volume: Vec<f64>,
    moduli: Vec<[f64; 3]>,
}

impl FacetFields {
    /// Fields at rest for a model.
    pub fn new<L: FacetLaw>(model: &Model<L>) -> Self {
        let n = model.n_facets();
        Self {
            strain: vec![[0.0; 3]; n],
            stress: vec![[0.0; 3]; n],
            work: vec![0.0; n],
            dissipated: vec![0.0; n],
            opening: vec![0.0; n],
            damage: vec![0.0; n],
            volume: model
                .tess
                .facets
                .iter()
                .map(|f| f.length * f.area)
                .collect(),
            moduli: model
                .consts
                .iter()
                .map(|c| model.law.elastic_moduli(c))
                .collect(),
        }
    }

    /// Updates every field at full displacement `u` with the committed histories `hist`.
    pub fn update<L: FacetLaw>(&mut self, model: &Model<L>, u: &[f64], hist: &[L::History]) {
        // Tet by tet: one gather and one volumetric strain per tet (the strains are those of
        // `Model::facet_strain`, bit for bit).
        for t in 0..model.n_tets() {
            let q = model.gather(t, u);
            model.visit_tet_facets(t, &q, |tf| {
                let k = tf.k;
                let s = model.law.stress(&model.consts[k], &tf.strain, &hist[k]);
                self.record(
                    k,
                    [tf.strain.n, tf.strain.m, tf.strain.l],
                    s,
                    tf.facet.length,
                );
            });
        }
    }

    /// The fields of facet `k` at strain `e` and stress `s` (element length `le`).
    #[inline]
    fn record(&mut self, k: usize, e: [f64; 3], s: [f64; 3], le: f64) {
        let (e0, s0) = (self.strain[k], self.stress[k]);
        let dw: f64 = (0..3).map(|c| 0.5 * (s0[c] + s[c]) * (e[c] - e0[c])).sum();
        let v = self.volume[k];
        self.work[k] += v * dw;
        let d = self.moduli[k];
        let elastic: f64 = (0..3).map(|c| 0.5 * s[c] * s[c] / d[c]).sum();
        self.dissipated[k] = self.work[k] - v * elastic;
        let inel: f64 = (0..3).map(|c| (e[c] - s[c] / d[c]).powi(2)).sum();
        self.opening[k] = le * inel.sqrt();
        let alpha = d[1] / d[0];
        let eps = (e[0] * e[0] + alpha * (e[1] * e[1] + e[2] * e[2])).sqrt();
        let sig = (s[0] * s[0] + (s[1] * s[1] + s[2] * s[2]) / alpha).sqrt();
        self.damage[k] = if eps > 1e-14 {
            (1.0 - sig / (d[0] * eps)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.strain[k] = e;
        self.stress[k] = s;
    }

    /// The evolving fields as `f64` words (for checkpoints): per facet strain (3), stress (3),
    /// work, dissipated energy, opening and damage.
    pub fn write_words(&self, out: &mut Vec<f64>) {
        out.reserve(10 * self.work.len());
        for k in 0..self.work.len() {
            out.extend_from_slice(&self.strain[k]);
            out.extend_from_slice(&self.stress[k]);
            out.extend([
                self.work[k],
                self.dissipated[k],
                self.opening[k],
                self.damage[k],
            ]);
        }
    }

    /// Reads [`FacetFields::write_words`]'s words back (same number of facets).
    pub fn read_words(&mut self, w: &[f64]) -> Result<(), String> {
        let n = self.work.len();
        if w.len() != 10 * n {
            return Err(format!("{} words for the fields of {n} facets", w.len()));
        }
        for (k, c) in w.chunks_exact(10).enumerate() {
            self.strain[k] = [c[0], c[1], c[2]];
            self.stress[k] = [c[3], c[4], c[5]];
            self.work[k] = c[6];
            self.dissipated[k] = c[7];
            self.opening[k] = c[8];
            self.damage[k] = c[9];
        }
        Ok(())
    }

    /// $\sum_k (W_k-U_k)$, N·mm.
    pub fn total_dissipated(&self) -> f64 {
        self.dissipated.iter().sum()
    }

    /// The fields in the form the VTU series writes.
    pub fn as_series(&self) -> crate::io::series::FacetFields<'_> {
        crate::io::series::FacetFields {
            opening: &self.opening,
            damage: &self.damage,
            stress: &self.stress,
            dissipated: &self.dissipated,
        }
    }
}
