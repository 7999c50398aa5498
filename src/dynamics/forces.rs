//! Internal forces and the explicit constitutive update of one step, serial or parallel.
//!
//! Two schemes ([`UpdateScheme`]):
//! - [`UpdateScheme::Separate`] (default): $f_{int}$ at $u^n$ with the committed histories
//!   ([`Model::internal_forces_into`]), then the trial histories at $u^n$
//!   ([`Model::update_histories`]), committed by a swap — the protocol the static solvers use;
//! - [`UpdateScheme::Fused`]: one pass per tet that gathers its DOFs and $\epsilon_V$ once and calls
//!   [`FacetLaw::update`] per facet; the returned stress, which lies on the path of the new history,
//!   gives the forces (the explicit return mapping: stress and history updated together). Both
//!   schemes give the same stress unless a branch switches at that step (see [`Update`](crate::material::Update)); the fused
//!   pass evaluates each facet law once instead of twice.
//!
//! Serial loops run the model's own methods. Parallel (rayon): every tet's 24 forces are computed independently into a per-tet buffer and
//! then scattered in tet order by one thread, and every facet's trial history is computed
//! independently; no reduction depends on the thread count, so the result is bit-identical for any
//! number of threads. A law without history (`History` of size zero, the elastic law) skips the
//! update.

use crate::kinematics::{facet_forces, facet_strain};
use crate::material::{FacetLaw, FacetStrain};
use crate::model::Model;
use rayon::prelude::*;

/// How forces and histories are computed each step (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpdateScheme {
    /// Forces at the committed history, then [`Model::update_histories`].
    #[default]
    Separate,
    /// One [`FacetLaw::update`] per facet gives both the stress and the history.
    Fused,
}

/// How the facet and tet loops run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parallelism {
    /// One thread.
    #[default]
    Serial,
    /// rayon's current pool (deterministic: same result for any thread count).
    Rayon,
}

/// Tets (or facets) per rayon task.
const CHUNK: usize = 64;

/// Buffers of the force evaluation, allocated once.
#[derive(Clone, Debug)]
pub struct ForceScratch<H> {
    tet: Vec<[f64; 24]>,
    /// Fused parallel pass: per-tet trial histories and switch counts, copied out in tet order.
    tet_hist: Vec<[H; 12]>,
    tet_switched: Vec<u8>,
}

impl<H: Copy + Default> ForceScratch<H> {
    pub fn new<L: FacetLaw<History = H>>(
        model: &Model<L>,
        par: Parallelism,
        scheme: UpdateScheme,
    ) -> Self {
        let nt = model.n_tets();
        let rayon = par == Parallelism::Rayon;
        let fused = rayon && scheme == UpdateScheme::Fused;
        Self {
            tet: if rayon {
                vec![[0.0; 24]; nt]
            } else {
                Vec::new()
            },
            tet_hist: if fused {
                vec![[H::default(); 12]; nt]
            } else {
                Vec::new()
            },
            tet_switched: if fused { vec![0; nt] } else { Vec::new() },
        }
    }
}

#[inline(always)]
fn node_block(q: &[f64; 24], v: u8) -> [f64; 6] {
    let o = 6 * v as usize;
    [q[o], q[o + 1], q[o + 2], q[o + 3], q[o + 4], q[o + 5]]
}

/// Fused kernel of tet `t`: forces into `fe`, trial histories of its facets into `hist_out`
/// (in facet order); returns the number of switched facets.
#[inline]
fn fused_tet<L: FacetLaw>(
    model: &Model<L>,
    t: usize,
    u: &[f64],
    committed: &[L::History],
    fe: &mut [f64; 24],
    hist_out: &mut [L::History],
) -> usize {
    let q = model.gather(t, u);
    let ev = model.tet_volumetric_strain(t, &q);
    *fe = [0.0; 24];
    let mut switched = 0;
    for (slot, k) in model.tess.tet_facets(t).enumerate() {
        let f = &model.tess.facets[k];
        let (a, b) = (f.local[0], f.local[1]);
        let e = facet_strain(f, &node_block(&q, a), &node_block(&q, b));
        let strain = FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
            v: ev,
        };
        let up = model.law.update(&model.consts[k], &strain, &committed[k]);
        hist_out[slot] = up.history;
        switched += up.switched as usize;
        let (fi, fj) = facet_forces(f, &up.stress);
        let (oa, ob) = (6 * a as usize, 6 * b as usize);
        for c in 0..6 {
            fe[oa + c] += fi[c];
            fe[ob + c] += fj[c];
        }
    }
    switched
}

/// Fused pass: $f_{int}$ into `out` and the trial histories into `trial` with one law update per
/// facet (module docs); returns the number of switched facets.
pub fn fused_forces_and_histories<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    committed: &[L::History],
    trial: &mut [L::History],
    par: Parallelism,
    scratch: &mut ForceScratch<L::History>,
    out: &mut [f64],
) -> usize {
    out.fill(0.0);
    let mut switched = 0;
    match par {
        Parallelism::Serial => {
            let mut fe = [0.0; 24];
            for t in 0..model.n_tets() {
                let r = model.tess.tet_facets(t);
                switched += fused_tet(model, t, u, committed, &mut fe, &mut trial[r]);
                let dofs = model.tet_dofs(t);
                for k in 0..24 {
                    out[dofs[k]] += fe[k];
                }
            }
        }
        Parallelism::Rayon => {
            let ForceScratch {
                tet,
                tet_hist,
                tet_switched,
            } = scratch;
            tet.par_iter_mut()
                .zip(tet_hist.par_iter_mut())
                .zip(tet_switched.par_iter_mut())
                .with_min_len(CHUNK)
                .enumerate()
                .for_each(|(t, ((fe, h), s))| {
                    *s = fused_tet(model, t, u, committed, fe, h) as u8;
                });
            for t in 0..model.n_tets() {
                let r = model.tess.tet_facets(t);
                let len = r.len();
                trial[r].copy_from_slice(&tet_hist[t][..len]);
                switched += tet_switched[t] as usize;
                let dofs = model.tet_dofs(t);
                for k in 0..24 {
                    out[dofs[k]] += tet[t][k];
                }
            }
        }
    }
    switched
}

/// $f_{int}(u)$ at the committed histories into `out` (full vector, overwritten).
pub fn internal_forces<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    hist: &[L::History],
    par: Parallelism,
    scratch: &mut ForceScratch<L::History>,
    out: &mut [f64],
) {
    match par {
        Parallelism::Serial => model.internal_forces_into(u, hist, out),
        Parallelism::Rayon => {
            scratch
                .tet
                .par_iter_mut()
                .with_min_len(CHUNK)
                .enumerate()
                .for_each(|(t, fe)| {
                    let q = model.gather(t, u);
                    model.tet_forces(t, &q, hist, fe);
                });
            out.fill(0.0);
            for (t, fe) in scratch.tet.iter().enumerate() {
                let dofs = model.tet_dofs(t);
                for k in 0..24 {
                    out[dofs[k]] += fe[k];
                }
            }
        }
    }
}

/// Trial histories at `u` from `committed` (the explicit update of every step); returns the number
/// of facets whose branch flag switched. No-op for laws without history.
pub fn update_histories<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    committed: &[L::History],
    trial: &mut [L::History],
    par: Parallelism,
) -> usize {
    if std::mem::size_of::<L::History>() == 0 {
        return 0;
    }
    match par {
        Parallelism::Serial => model.update_histories(u, committed, trial),
        Parallelism::Rayon => trial
            .par_iter_mut()
            .with_min_len(CHUNK)
            .enumerate()
            .map(|(k, h)| {
                let e = model.facet_strain(k, u);
                let up = model.law.update(&model.consts[k], &e, &committed[k]);
                *h = up.history;
                up.switched as usize
            })
            .sum(),
    }
}
