//! Internal forces and the explicit constitutive update of one step, serial or parallel.
//!
//! Serial: [`Model::internal_forces_into`] and [`Model::update_histories`] as the static solvers use
//! them. Parallel (rayon): every tet's 24 forces are computed independently into a per-tet buffer and
//! then scattered in tet order by one thread, and every facet's trial history is computed
//! independently; no reduction depends on the thread count, so the result is bit-identical for any
//! number of threads. A law without history (`History` of size zero, the elastic law) skips the
//! update.

use crate::material::FacetLaw;
use crate::model::Model;
use rayon::prelude::*;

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
pub struct ForceScratch {
    tet: Vec<[f64; 24]>,
}

impl ForceScratch {
    pub fn new<L: FacetLaw>(model: &Model<L>, par: Parallelism) -> Self {
        Self {
            tet: match par {
                Parallelism::Serial => Vec::new(),
                Parallelism::Rayon => vec![[0.0; 24]; model.n_tets()],
            },
        }
    }
}

/// $f_{int}(u)$ at the committed histories into `out` (full vector, overwritten).
pub fn internal_forces<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    hist: &[L::History],
    par: Parallelism,
    scratch: &mut ForceScratch,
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
