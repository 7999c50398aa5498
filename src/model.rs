//! The LDPM model: tessellation + facet law, and the internal force vector $f_{int}(u)$ assembled over
//! tetrahedra (spec §2.3, §2.4, §6.3).
//!
//! DOF layout (spec §0): node-major, 6 per node, global index $6i+c$ for $c\in(u_x,u_y,u_z,\theta_x,
//! \theta_y,\theta_z)$. The natural element is the tetrahedron (4 nodes, 24 DOFs, up to 12 facets),
//! because a facet's stress may depend on the volumetric strain of its tet (spec §2.4). The per-tet
//! facet loop ([`Model::visit_tet_facets`], module [`tet`]) is the one kernel of the crate: the forces
//! [`Model::tet_forces`] (generic over the scalar: `f64` gives forces, dual numbers the element
//! tangent), the law-level element tangent, the fused explicit update
//! [`Model::tet_update_in_place`] and the history update [`Model::update_histories`] all run it,
//! and the global assembly
//! [`Model::internal_forces_into`] (serial) or [`Model::internal_forces_par_into`] (rayon,
//! bit-identical to the serial sum) runs it for every tet.
//!
//! History is read-only here: residual evaluations use the committed facet histories; trial histories
//! come from [`Model::update_histories`] at converged states (spec §3.4).

mod copies;
pub mod tet;

use crate::error::ModelError;
use crate::kinematics::{FacetKin, facet_strain, volume_gradient, volumetric_strain};
use crate::material::{FacetGeom, FacetLaw, FacetStrain};
use crate::scalar::{Scalar, zero};
use crate::tessellation::Tessellation;
pub use tet::{NodeTets, Parallelism, TetFacet, add_facet_forces, node_block};

/// A tessellated lattice with its facet law.
#[derive(Debug)]
pub struct Model<L: FacetLaw> {
    pub tess: Tessellation,
    pub law: L,
    /// Per-facet law constants (from [`FacetLaw::prepare`]).
    pub consts: Vec<L::Consts>,
    /// Per tet: $\partial V/\partial x_v/(3V_0)$ (empty when the law ignores $\epsilon_V$).
    pub vol_grad: Vec<[[f64; 3]; 4]>,
    /// Node → tet incidence for the deterministic parallel scatter ([`NodeTets`]).
    pub node_tets: NodeTets,
    /// Per facet: the packed geometry the per-tet loop reads ([`FacetKin`], from `tess.facets`).
    pub kin: Vec<FacetKin>,
}

impl<L: FacetLaw> Model<L> {
    /// Builds the model: prepares the law constants of every facet (errors name the parameter) and the
    /// volumetric-strain operators when the law needs them.
    pub fn new(tess: Tessellation, law: L) -> Result<Self, ModelError> {
        let nodes = &tess.mesh.nodes;
        let consts = tess
            .facets
            .iter()
            .map(|f| {
                law.prepare(&FacetGeom {
                    length: f.length,
                    area: f.area,
                    diameters: [nodes[f.i as usize].diameter, nodes[f.j as usize].diameter],
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let vol_grad = if L::USES_VOLUMETRIC {
            tess.mesh
                .tets
                .iter()
                .zip(&tess.tet_volume)
                .map(|(t, &v0)| {
                    let x = t.map(|v| nodes[v as usize].x);
                    volume_gradient(&x).map(|g| g.map(|c| c / (3.0 * v0)))
                })
                .collect()
        } else {
            Vec::new()
        };
        let node_tets = NodeTets::new(&tess.mesh.tets, tess.n_nodes());
        let kin = tess.facets.iter().map(FacetKin::from).collect();
        Ok(Self {
            tess,
            law,
            consts,
            vol_grad,
            node_tets,
            kin,
        })
    }

    pub fn n_nodes(&self) -> usize {
        self.tess.n_nodes()
    }

    /// Number of DOFs, $6\times$ nodes.
    pub fn n_dofs(&self) -> usize {
        6 * self.tess.n_nodes()
    }

    pub fn n_tets(&self) -> usize {
        self.tess.n_tets()
    }

    pub fn n_facets(&self) -> usize {
        self.tess.n_facets()
    }

    /// Global DOFs of the 4 nodes of tet `t`, node-major.
    #[inline]
    pub fn tet_dofs(&self, t: usize) -> [usize; 24] {
        let tet = &self.tess.mesh.tets[t];
        std::array::from_fn(|k| 6 * tet[k / 6] as usize + k % 6)
    }

    /// Virgin histories, one per facet.
    pub fn initial_history(&self) -> Vec<L::History> {
        self.consts
            .iter()
            .map(|c| self.law.initial_history(c))
            .collect()
    }

    /// Volumetric strain of tet `t` for its local DOFs (zero if the law does not use it).
    #[inline]
    pub fn tet_volumetric_strain<T: Scalar>(&self, t: usize, q: &[T; 24]) -> T {
        if L::USES_VOLUMETRIC {
            volumetric_strain(&self.vol_grad[t], q)
        } else {
            zero()
        }
    }

    /// Gathers the 24 local DOFs of tet `t` from a full vector.
    #[inline]
    pub fn gather<T: Scalar>(&self, t: usize, u: &[T]) -> [T; 24] {
        let dofs = self.tet_dofs(t);
        std::array::from_fn(|k| u[dofs[k]])
    }

    /// $f_{int}(u)$ over all tets into `out` (full DOF vector, overwritten).
    pub fn internal_forces_into<T: Scalar>(&self, u: &[T], hist: &[L::History], out: &mut [T]) {
        assert_eq!(u.len(), self.n_dofs(), "displacement vector length");
        assert_eq!(out.len(), self.n_dofs(), "force vector length");
        assert_eq!(hist.len(), self.n_facets(), "history length");
        out.fill(zero());
        let mut fe = [zero::<T>(); 24];
        for t in 0..self.n_tets() {
            let q = self.gather(t, u);
            self.tet_forces(t, &q, hist, &mut fe);
            let dofs = self.tet_dofs(t);
            for k in 0..24 {
                out[dofs[k]] += fe[k];
            }
        }
    }

    /// Checked variant of [`Self::internal_forces_into`]: dimension errors are values.
    pub fn try_internal_forces_into<T: Scalar>(
        &self,
        u: &[T],
        hist: &[L::History],
        out: &mut [T],
    ) -> Result<(), ModelError> {
        let n = self.n_dofs();
        for (what, got, expected) in [
            ("displacements", u.len(), n),
            ("forces", out.len(), n),
            ("histories", hist.len(), self.n_facets()),
        ] {
            if got != expected {
                return Err(ModelError::Dimension {
                    what,
                    expected,
                    got,
                });
            }
        }
        self.internal_forces_into(u, hist, out);
        Ok(())
    }

    /// Facet strain (f64) of facet `k` for the full displacement `u`, including $\epsilon_V$.
    pub fn facet_strain(&self, k: usize, u: &[f64]) -> FacetStrain<f64> {
        let (f, g) = (&self.tess.facets[k], &self.kin[k]);
        let q = self.gather(f.tet as usize, u);
        let e = facet_strain(g, &node_block(&q, g.local[0]), &node_block(&q, g.local[1]));
        FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
            v: self.tet_volumetric_strain(f.tet as usize, &q),
        }
    }

    /// The strain of every facet at the full displacement `u` into `out` (one per facet), tet by tet:
    /// one gather and one volumetric strain per tet instead of per facet. The values are those of
    /// [`Self::facet_strain`], bit for bit.
    pub fn facet_strains_into(&self, u: &[f64], out: &mut [FacetStrain<f64>]) {
        assert_eq!(out.len(), self.n_facets(), "facet strain buffer length");
        for t in 0..self.n_tets() {
            let q = self.gather(t, u);
            self.visit_tet_facets(t, &q, |tf| out[tf.k] = tf.strain);
        }
    }

    /// Trial histories at the converged displacement `u` (law update with the path switch of spec
    /// §4.3), tet by tet through the per-tet kernel. Returns the number of facets whose branch flag
    /// switched.
    pub fn update_histories(
        &self,
        u: &[f64],
        committed: &[L::History],
        trial: &mut [L::History],
    ) -> usize {
        let mut switched = 0;
        for t in 0..self.n_tets() {
            let q = self.gather(t, u);
            switched += self.tet_histories(t, &q, committed, &mut trial[self.tess.tet_facets(t)]);
        }
        switched
    }
}
