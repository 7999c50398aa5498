//! The "copies" arm of the views-versus-copies ablation (the talk's `@views` step, spec §6.3).
//!
//! The default assembly ([`Model::internal_forces_into`]) gathers a tet's 24 local DOFs into a
//! stack array and hands the kernels *borrowed* views of it: the two node blocks of each facet
//! are read in place and the facet forces are added straight into the tet's force array. Before
//! the talk's `@views` step, the element code took slices by indexing, which allocates a fresh
//! array for each sub-slice. [`Model::internal_forces_copied_into`] does the same here: per tet
//! a fresh `Vec` of its DOF indices and one of its DOF values ($u[\mathrm{dofs}]$), per facet
//! fresh `Vec`s of the two node blocks and of the two nodal force blocks, and a fresh `Vec` of
//! the tet's forces. The arithmetic is that of the default path, in the same order (the same
//! [`facet_strain`], [`FacetLaw::stress`] and [`facet_forces`], forces summed facet by facet and
//! tet by tet), so the result is bit-identical; only the memory traffic differs. Selected by
//! `[solver] element_access = "copies"` ([`crate::assembly::ElementAccess`]); it is slower by
//! design and exists to be measured.

use super::Model;
use crate::kinematics::{facet_forces, facet_strain};
use crate::material::{FacetLaw, FacetStrain};
use crate::scalar::{Scalar, zero};

/// A fixed-size view of a slice whose length is known by construction.
#[inline(always)]
fn fixed<T, const N: usize>(v: &[T]) -> &[T; N] {
    v.try_into()
        .expect("sub-slice length fixed by construction")
}

impl<L: FacetLaw> Model<L> {
    /// $f_{int}(u)$ over all tets into `out` (overwritten), copying every element sub-slice into a
    /// fresh heap vector (module docs). Bit-identical to [`Self::internal_forces_into`].
    pub fn internal_forces_copied_into<T: Scalar>(
        &self,
        u: &[T],
        hist: &[L::History],
        out: &mut [T],
    ) {
        assert_eq!(u.len(), self.n_dofs(), "displacement vector length");
        assert_eq!(out.len(), self.n_dofs(), "force vector length");
        assert_eq!(hist.len(), self.n_facets(), "history length");
        out.fill(zero());
        for t in 0..self.n_tets() {
            let dofs: Vec<usize> = self.tet_dofs(t).to_vec();
            let q: Vec<T> = dofs.iter().map(|&d| u[d]).collect();
            let ev = self.tet_volumetric_strain(t, fixed::<T, 24>(&q));
            let mut fe: Vec<T> = vec![zero(); 24];
            for k in self.tess.tet_facets(t) {
                let f = &self.tess.facets[k];
                let (oa, ob) = (6 * f.local[0] as usize, 6 * f.local[1] as usize);
                let qi: Vec<T> = q[oa..oa + 6].to_vec();
                let qj: Vec<T> = q[ob..ob + 6].to_vec();
                let e = facet_strain(&self.kin[k], fixed::<T, 6>(&qi), fixed::<T, 6>(&qj));
                let strain = FacetStrain {
                    n: e[0],
                    m: e[1],
                    l: e[2],
                    v: ev,
                };
                let s: Vec<T> = self.law.stress(&self.consts[k], &strain, &hist[k]).to_vec();
                let (fi, fj) = facet_forces(&self.kin[k], fixed::<T, 3>(&s));
                let (fi, fj): (Vec<T>, Vec<T>) = (fi.to_vec(), fj.to_vec());
                for c in 0..6 {
                    fe[oa + c] += fi[c];
                    fe[ob + c] += fj[c];
                }
            }
            for k in 0..24 {
                out[dofs[k]] += fe[k];
            }
        }
    }
}
