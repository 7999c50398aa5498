//! Facet constitutive laws (spec §3, §4).
//!
//! A law maps the facet strain $(\epsilon_N,\epsilon_M,\epsilon_L)$ — plus the volumetric strain
//! $\epsilon_V$ of the facet's tetrahedron where the compression effect needs it — to the facet
//! traction $(\sigma_N,\sigma_M,\sigma_L)$, given the last **committed** history of that facet.
//!
//! Protocol (spec §3.4): [`FacetLaw::stress`] is a pure function of (strain, committed history) and is
//! called at every residual evaluation, with `f64` or dual numbers; it never writes history.
//! [`FacetLaw::update`] computes, for a converged strain, the trial history (and applies the path
//! switch of spec §4.3); the solver keeps committed and trial histories as two values of the same
//! type and commits by swapping.
//!
//! Per-facet constants that depend only on geometry (for example the softening moduli regularized by
//! the element length) are computed once by [`FacetLaw::prepare`] ("structure once, values many").

pub mod elastic;

pub use elastic::Elastic;

use crate::error::MaterialError;
use crate::scalar::Scalar;
use std::fmt::Debug;

/// Strain seen by a facet: normal, two tangential components and the tet's volumetric strain.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FacetStrain<T> {
    pub n: T,
    pub m: T,
    pub l: T,
    /// Volumetric strain of the facet's tetrahedron, $\epsilon_V=(V-V_0)/(3V_0)$ (zero when the law
    /// does not use it).
    pub v: T,
}

/// Geometric data of a facet that laws may use at setup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetGeom {
    /// Element length $l_e$ (node to node), mm.
    pub length: f64,
    /// Projected facet area $A_k$, mm².
    pub area: f64,
    /// Diameters of the two particles of the element, mm.
    pub diameters: [f64; 2],
}

/// What [`FacetLaw::update`] returns for a converged strain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update<H> {
    /// Stress at the converged strain (f64).
    pub stress: [f64; 3],
    /// History to commit.
    pub history: H,
    /// Whether a branch flag changed (adaptive path switch, spec §4.3).
    pub switched: bool,
}

/// A facet constitutive law.
pub trait FacetLaw: Send + Sync + Debug {
    /// Per-facet constants computed once from the geometry.
    type Consts: Copy + Debug + Send + Sync;
    /// Per-facet history (a small named `Copy` struct; `()` for history-free laws).
    type History: Copy + Debug + Default + PartialEq + Send + Sync;
    /// Whether the stress depends on the volumetric strain $\epsilon_V$ (compression effect). When
    /// false the kinematics does not compute $\epsilon_V$ and the facet strain's `v` is zero.
    const USES_VOLUMETRIC: bool;

    /// Short name used in logs and outputs.
    fn name(&self) -> &'static str;

    /// Per-facet constants; errors name the offending parameter.
    fn prepare(&self, geom: &FacetGeom) -> Result<Self::Consts, MaterialError>;

    /// Initial (virgin) history of a facet.
    fn initial_history(&self, _c: &Self::Consts) -> Self::History {
        Self::History::default()
    }

    /// Traction for the given strain, at the committed history. Pure; generic over the scalar so
    /// that AD differentiates exactly this code.
    fn stress<T: Scalar>(
        &self,
        c: &Self::Consts,
        e: &FacetStrain<T>,
        committed: &Self::History,
    ) -> [T; 3];

    /// Trial history at a converged strain, with the path switch applied.
    fn update(
        &self,
        c: &Self::Consts,
        e: &FacetStrain<f64>,
        committed: &Self::History,
    ) -> Update<Self::History>;

    /// Elastic moduli $(E_N, E_T, E_T)$ of the facet (used for stable time steps and scaling).
    fn elastic_moduli(&self, c: &Self::Consts) -> [f64; 3];
}
