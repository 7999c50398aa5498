//! The per-tet facet loop: the one kernel every force, tangent and history pass runs (spec §2.2–2.4,
//! §3.2, §6.3).
//!
//! For tet $t$ with local DOFs $q_e\in\mathbb R^{24}$ (4 nodes × 6, node-major, the order of
//! [`Model::tet_dofs`]) the kernel computes the volumetric strain once,
//! $$\epsilon_V=\frac1{3V_0}\sum_{v=0}^{3}\frac{\partial V}{\partial x_v}\cdot u_v
//! \qquad(\text{zero when the law ignores it}),$$
//! then visits each facet $k$ of the tet with its strain
//! $\epsilon_k=(\epsilon_N,\epsilon_M,\epsilon_L,\epsilon_V)$, $\epsilon_{N,M,L}=P_k\lbrack u_C\rbrack/l_e$ (spec §2.2), and
//! its geometry. What is done per facet is the caller's closure: accumulate the resisting forces
//! $F_i=-A_k[t;r_i\times t]$, $F_j=A_k[t;r_j\times t]$ (spec §2.3, [`add_facet_forces`]); build the
//! law-level tangent; or update the history (the explicit return mapping). The closure is a generic
//! parameter, so each use is monomorphised and inlined: the loop costs the same as a hand-written one.
//!
//! The kernel is generic over `T: Scalar`: `f64` gives forces and histories, dual numbers give
//! element tangents (tet-mode element AD) and directional derivatives, all from the same code.
//!
//! Global assembly $f_{int}=\sum_e T_e^T F_e$ runs the kernel per tet. Serially each tet's 24 forces
//! are added into the global vector in tet order. In parallel ([`Model::internal_forces_par_into`])
//! every tet writes its 24 forces into its own buffer, then every node sums the buffers of the tets
//! that contain it in increasing tet order ([`NodeTets`]): each DOF receives exactly the additions of
//! the serial loop in the same order, so the parallel result is bit-identical to the serial one for
//! any number of threads.

use super::Model;
use crate::kinematics::{FacetKin, facet_forces, facet_strain};
use crate::material::{FacetLaw, FacetStrain};
use crate::scalar::{Scalar, zero};
use crate::tessellation::Facet;
use rayon::prelude::*;

/// How the tet loops run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parallelism {
    /// One thread.
    #[default]
    Serial,
    /// rayon's current pool (deterministic: the serial result for any thread count).
    Rayon,
}

/// Tets (or nodes) per rayon task.
pub const PAR_CHUNK: usize = 64;

/// One facet as the per-tet loop hands it to its closure.
#[derive(Clone, Copy, Debug)]
pub struct TetFacet<'a, T> {
    /// Global facet index (into the facets, law constants and histories).
    pub k: usize,
    /// Position among the facets of its tet (0..12), for per-tet buffers.
    pub slot: usize,
    /// The facet's frozen geometry.
    pub facet: &'a Facet,
    /// The part of it the kinematics reads, packed ([`FacetKin`]).
    pub kin: &'a FacetKin,
    /// $(\epsilon_N,\epsilon_M,\epsilon_L)$ of the facet and $\epsilon_V$ of its tet.
    pub strain: FacetStrain<T>,
}

/// The 6 DOFs of local node `v` in a tet's 24-vector.
#[inline(always)]
pub fn node_block<T: Scalar>(q: &[T; 24], v: u8) -> [T; 6] {
    let o = 6 * v as usize;
    [q[o], q[o + 1], q[o + 2], q[o + 3], q[o + 4], q[o + 5]]
}

/// Adds the resisting forces of facet `f` under the stresses `s` to the tet's 24-vector `out`.
#[inline(always)]
pub fn add_facet_forces<T: Scalar>(f: &FacetKin, s: &[T; 3], out: &mut [T; 24]) {
    let (fi, fj) = facet_forces(f, s);
    let (oa, ob) = (6 * f.local[0] as usize, 6 * f.local[1] as usize);
    for c in 0..6 {
        out[oa + c] += fi[c];
        out[ob + c] += fj[c];
    }
}

/// For every node, the (tet, local vertex) pairs of the tets that contain it, in increasing tet
/// order: the deterministic scatter of per-tet buffers (module docs).
#[derive(Clone, Debug, Default)]
pub struct NodeTets {
    ptr: Vec<u32>,
    /// `4·t + v`: tet `t`, local vertex `v`.
    entries: Vec<u32>,
}

impl NodeTets {
    /// Incidence of the tets `tets` on `n_nodes` nodes.
    pub fn new(tets: &[[u32; 4]], n_nodes: usize) -> Self {
        let mut ptr = vec![0u32; n_nodes + 1];
        for tet in tets {
            for &v in tet {
                ptr[v as usize + 1] += 1;
            }
        }
        for i in 0..n_nodes {
            ptr[i + 1] += ptr[i];
        }
        let mut fill = ptr.clone();
        let mut entries = vec![0u32; 4 * tets.len()];
        for (t, tet) in tets.iter().enumerate() {
            for (v, &n) in tet.iter().enumerate() {
                let p = &mut fill[n as usize];
                entries[*p as usize] = (4 * t + v) as u32;
                *p += 1;
            }
        }
        Self { ptr, entries }
    }

    /// The `4·t + v` entries of node `i`, in increasing tet order.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.entries[self.ptr[i] as usize..self.ptr[i + 1] as usize]
    }

    /// $out_{6i+c}=\sum_{(t,v)\ni i}$ `tet[t][6v+c]` in tet order, nodes in parallel (rayon's pool).
    pub fn scatter_par<T: Scalar>(&self, tet: &[[T; 24]], out: &mut [T]) {
        out.par_chunks_mut(6)
            .with_min_len(PAR_CHUNK)
            .enumerate()
            .for_each(|(i, o)| {
                let mut acc = [zero::<T>(); 6];
                for &e in self.of(i) {
                    let (t, v) = ((e / 4) as usize, 6 * (e % 4) as usize);
                    let fe = &tet[t];
                    for c in 0..6 {
                        acc[c] += fe[v + c];
                    }
                }
                o.copy_from_slice(&acc);
            });
    }
}

/// Runs `f(t, facets, item)` for every tet `t` on rayon's current pool, where `facets` is the
/// slice of `per_facet` holding tet `t`'s facets (`ptr` = [`Tessellation::tet_facet_ptr`]; facets
/// are stored tet-major) and `item` is `per_tet[t]`; returns the sum of the results. The tets are
/// split recursively into disjoint ranges, so no buffer is needed and every write has one owner;
/// an integer sum does not depend on the split, so the result is the same for any thread count.
///
/// [`Tessellation::tet_facet_ptr`]: crate::tessellation::Tessellation::tet_facet_ptr
pub fn par_tets<A: Send, B: Send>(
    ptr: &[u32],
    per_facet: &mut [A],
    per_tet: &mut [B],
    f: &(impl Fn(usize, &mut [A], &mut B) -> usize + Sync),
) -> usize {
    assert_eq!(ptr.len(), per_tet.len() + 1, "per-tet length");
    assert_eq!(
        per_facet.len(),
        ptr[per_tet.len()] as usize,
        "per-facet length"
    );
    par_tets_from(ptr, 0, per_facet, per_tet, f)
}

fn par_tets_from<A: Send, B: Send>(
    ptr: &[u32],
    t0: usize,
    per_facet: &mut [A],
    per_tet: &mut [B],
    f: &(impl Fn(usize, &mut [A], &mut B) -> usize + Sync),
) -> usize {
    let n = per_tet.len();
    let off = ptr[t0] as usize;
    if n <= PAR_CHUNK {
        let mut sum = 0;
        for (i, item) in per_tet.iter_mut().enumerate() {
            let t = t0 + i;
            let r = ptr[t] as usize - off..ptr[t + 1] as usize - off;
            sum += f(t, &mut per_facet[r], item);
        }
        return sum;
    }
    let mid = n / 2;
    let (fa, fb) = per_facet.split_at_mut(ptr[t0 + mid] as usize - off);
    let (ta, tb) = per_tet.split_at_mut(mid);
    let (a, b) = rayon::join(
        || par_tets_from(ptr, t0, fa, ta, f),
        || par_tets_from(ptr, t0 + mid, fb, tb, f),
    );
    a + b
}

impl<L: FacetLaw> Model<L> {
    /// The per-tet facet loop (module docs): $\epsilon_V$ of tet `t` once, then `visit` for each of
    /// its facets with the facet's strain, in facet order.
    #[inline(always)]
    pub fn visit_tet_facets<T: Scalar>(
        &self,
        t: usize,
        q: &[T; 24],
        mut visit: impl FnMut(TetFacet<'_, T>),
    ) {
        let ev = self.tet_volumetric_strain(t, q);
        let first = self.tess.tet_facet_ptr[t] as usize;
        for k in self.tess.tet_facets(t) {
            let g = &self.kin[k];
            let e = facet_strain(g, &node_block(q, g.local[0]), &node_block(q, g.local[1]));
            visit(TetFacet {
                k,
                slot: k - first,
                facet: &self.tess.facets[k],
                kin: g,
                strain: FacetStrain {
                    n: e[0],
                    m: e[1],
                    l: e[2],
                    v: ev,
                },
            });
        }
    }

    /// Internal forces of tet `t`'s facets for the local DOFs `q` (order of [`Self::tet_dofs`]);
    /// `hist` holds the committed histories of all facets. `out` is overwritten.
    #[inline]
    pub fn tet_forces<T: Scalar>(
        &self,
        t: usize,
        q: &[T; 24],
        hist: &[L::History],
        out: &mut [T; 24],
    ) {
        *out = [zero(); 24];
        self.visit_tet_facets(t, q, |tf| {
            let s = self.law.stress(&self.consts[tf.k], &tf.strain, &hist[tf.k]);
            add_facet_forces(tf.kin, &s, out);
        });
    }

    /// Fused force-and-history kernel of tet `t` (the explicit return mapping): one
    /// [`FacetLaw::update_in_place`] per facet commits the facet's history where it is stored
    /// (`hist`: the tet's slice of all histories, indexed by the facet's slot in the tet) and
    /// gives the stress whose forces go into `fe` (overwritten). Returns the number of facets
    /// whose branch flag switched.
    #[inline]
    pub fn tet_update_in_place(
        &self,
        t: usize,
        q: &[f64; 24],
        hist: &mut [L::History],
        fe: &mut [f64; 24],
    ) -> usize {
        *fe = [0.0; 24];
        let mut switched = 0;
        self.visit_tet_facets(t, q, |tf| {
            let (stress, sw) =
                self.law
                    .update_in_place(&self.consts[tf.k], &tf.strain, &mut hist[tf.slot]);
            switched += sw as usize;
            add_facet_forces(tf.kin, &stress, fe);
        });
        switched
    }

    /// Trial histories of tet `t`'s facets at its local DOFs `q` (into `hist_out`, by slot),
    /// without forces. Returns the number of switched facets.
    #[inline]
    pub fn tet_histories(
        &self,
        t: usize,
        q: &[f64; 24],
        committed: &[L::History],
        hist_out: &mut [L::History],
    ) -> usize {
        let mut switched = 0;
        self.visit_tet_facets(t, q, |tf| {
            let up = self
                .law
                .update(&self.consts[tf.k], &tf.strain, &committed[tf.k]);
            hist_out[tf.slot] = up.history;
            switched += up.switched as usize;
        });
        switched
    }

    /// $f_{int}(u)$ with the tets evaluated in parallel on rayon's current pool into `tet` (one
    /// buffer per tet, length [`Self::n_tets`]) and scattered per node in tet order: bit-identical to
    /// [`Self::internal_forces_into`] for any thread count (module docs). Allocates nothing.
    pub fn internal_forces_par_into<T: Scalar>(
        &self,
        u: &[T],
        hist: &[L::History],
        tet: &mut [[T; 24]],
        out: &mut [T],
    ) {
        assert_eq!(u.len(), self.n_dofs(), "displacement vector length");
        assert_eq!(out.len(), self.n_dofs(), "force vector length");
        assert_eq!(hist.len(), self.n_facets(), "history length");
        assert_eq!(tet.len(), self.n_tets(), "per-tet buffer length");
        tet.par_iter_mut()
            .with_min_len(PAR_CHUNK)
            .enumerate()
            .for_each(|(t, fe)| {
                let q = self.gather(t, u);
                self.tet_forces(t, &q, hist, fe);
            });
        self.node_tets.scatter_par(tet, out);
    }
}
