//! Internal forces and the explicit constitutive update of one step, serial or parallel.
//!
//! Two schemes ([`UpdateScheme`]):
//! - [`UpdateScheme::Separate`]: $f_{int}$ at $u^n$ with the committed histories
//!   ([`Model::internal_forces_into`]), then the trial histories at $u^n$
//!   ([`Model::update_histories`]), committed by a swap — the protocol the static solvers use;
//! - [`UpdateScheme::Fused`] (default): one pass per tet that gathers its DOFs and $\epsilon_V$
//!   once and calls [`FacetLaw::update_in_place`] per facet; the returned stress, which lies on
//!   the path of the new history, gives the forces (the explicit return mapping: stress and
//!   history updated together, the history where it is stored). Both schemes give the same
//!   stress unless a branch switches at that step (see [`Update`](crate::material::Update)); the
//!   fused pass evaluates each facet law once instead of twice, which halves the cost of a step
//!   (the law evaluation is ≈ 90 % of it; `examples/explicit_tension.rs`), and it reads and
//!   writes one history buffer instead of two.
//!
//! Every pass runs the model's per-tet facet loop (`model::tet`): the force kernel
//! [`Model::tet_forces`], the fused kernel [`Model::tet_update_in_place`] or the history kernel
//! [`Model::tet_histories`]. Parallel (rayon): the tets are split into disjoint ranges, each tet
//! writes its 24 forces into its own buffer and its facets' histories (trial, or committed in
//! place) into their own slots; every node then sums the buffers of its tets in increasing tet
//! order, which is exactly the order of the serial loop. The parallel result is therefore
//! bit-identical to the serial one for any number of threads. A law without history (`History`
//! of size zero, the elastic law) skips the update.

use crate::material::FacetLaw;
use crate::model::Model;
pub use crate::model::tet::Parallelism;
use crate::model::tet::par_tets;

/// How forces and histories are computed each step (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpdateScheme {
    /// Forces at the committed history, then [`Model::update_histories`].
    Separate,
    /// One [`FacetLaw::update`] per facet gives both the stress and the history.
    #[default]
    Fused,
}

/// Buffers of the force evaluation, allocated once.
#[derive(Clone, Debug)]
pub struct ForceScratch<H> {
    /// Parallel passes: the 24 forces of every tet, scattered per node in tet order.
    tet: Vec<[f64; 24]>,
    _history: std::marker::PhantomData<H>,
}

impl<H: Copy + Default> ForceScratch<H> {
    pub fn new<L: FacetLaw<History = H>>(
        model: &Model<L>,
        par: Parallelism,
        _scheme: UpdateScheme,
    ) -> Self {
        Self {
            tet: if par == Parallelism::Rayon {
                vec![[0.0; 24]; model.n_tets()]
            } else {
                Vec::new()
            },
            _history: std::marker::PhantomData,
        }
    }
}

/// Adds the 24 tet forces `fe` of tet `t` into the full vector `out`.
#[inline(always)]
fn scatter_tet<L: FacetLaw>(model: &Model<L>, t: usize, fe: &[f64; 24], out: &mut [f64]) {
    let dofs = model.tet_dofs(t);
    for k in 0..24 {
        out[dofs[k]] += fe[k];
    }
}

/// Fused pass: $f_{int}$ into `out` and the histories committed in place in `hist` with one law
/// update per facet (module docs); returns the number of switched facets.
pub fn fused_forces_and_histories<L: FacetLaw>(
    model: &Model<L>,
    u: &[f64],
    hist: &mut [L::History],
    par: Parallelism,
    scratch: &mut ForceScratch<L::History>,
    out: &mut [f64],
) -> usize {
    match par {
        Parallelism::Serial => {
            out.fill(0.0);
            let mut switched = 0;
            let mut fe = [0.0; 24];
            for t in 0..model.n_tets() {
                let q = model.gather(t, u);
                let h = &mut hist[model.tess.tet_facets(t)];
                switched += model.tet_update_in_place(t, &q, h, &mut fe);
                scatter_tet(model, t, &fe, out);
            }
            switched
        }
        Parallelism::Rayon => {
            let switched = par_tets(
                &model.tess.tet_facet_ptr,
                hist,
                &mut scratch.tet,
                &|t, h, fe| {
                    let q = model.gather(t, u);
                    model.tet_update_in_place(t, &q, h, fe)
                },
            );
            model.node_tets.scatter_par(&scratch.tet, out);
            switched
        }
    }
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
        Parallelism::Rayon => model.internal_forces_par_into(u, hist, &mut scratch.tet, out),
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
    scratch: &mut ForceScratch<L::History>,
) -> usize {
    if std::mem::size_of::<L::History>() == 0 {
        return 0;
    }
    match par {
        Parallelism::Serial => model.update_histories(u, committed, trial),
        Parallelism::Rayon => par_tets(
            &model.tess.tet_facet_ptr,
            trial,
            &mut scratch.tet,
            &|t, h, _| {
                let q = model.gather(t, u);
                model.tet_histories(t, &q, committed, h)
            },
        ),
    }
}
