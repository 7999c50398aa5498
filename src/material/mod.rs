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
//!
//! Laws: [`Elastic`] (§3.1), [`TalkLaw`] (the talk's law, spec Law B, §3.3, with the continuity changes
//! of §4) and [`Cusatis2011`] (spec Law A, §3.2, the literature reference). The effects a scene calls
//! for are type parameters ([`effects`]); [`LawSpec`] picks a law and its effects by name at run time
//! and dispatches into the monomorphised law ([`LawVisitor`]). [`point`] drives one facet along a
//! strain path (the `ldpm material` command).
//!
//! **Path switch** (§4.3). Laws with branch flags ([`FacetLaw::flags`]) switch them only in
//! [`FacetLaw::update`], which reports `switched`. A solver uses it in one of two ways
//! ([`crate::solve::PathSwitch`]):
//! - option A ([`PathSwitch::A`](crate::solve::PathSwitch::A), the default of the library's
//!   [`DisplacementControlOptions`](crate::solve::DisplacementControlOptions)): commit the trial
//!   histories as they are; the difference between `stress(e, committed)` (the converged stress)
//!   and `stress(e, trial)` is an out-of-balance force that the first iteration of the next
//!   increment removes;
//! - option B ([`PathSwitch::B`](crate::solve::PathSwitch::B), the default of the arc-length
//!   stepper, with at most 3 re-solves): if any facet switched, re-solve the same increment from the
//!   same committed state with the new flags — the committed histories for the re-solve are
//!   `with_flags_of(committed, trial)` per facet — and repeat until no facet switches, then commit.
//!
//! A scene picks one for either stepper with `[solver] path_switch = "A" | "B"` (default B).

pub mod boundary;
pub mod cusatis2011;
pub mod effective;
pub mod effects;
pub mod elastic;
pub mod history;
pub mod params;
pub mod point;
pub mod regularize;
pub mod spec;
pub mod talk;
pub mod transition;
pub mod words;

pub use cusatis2011::Cusatis2011;
pub use effects::{Effects, Off, On, Toggle};
pub use elastic::Elastic;
pub use history::{BranchFlags, TalkHistory};
pub use params::{
    CusatisParams, ElasticParams, GuardShear, LimitUnloading, TalkOptions, TalkParams,
    VolumetricStrain,
};
pub use spec::{LawName, LawSpec, LawVisitor, MaterialSpec};
pub use talk::TalkLaw;
pub use words::Words;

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
    /// Stress at the converged strain on the committed path: `stress(e, &history)`. It equals the
    /// converged stress `stress(e, committed)` unless `switched`; the difference is the out-of-balance
    /// of option A (spec §4.3).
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
    /// Per-facet history (a small named `Copy` struct; `()` for history-free laws), storable as
    /// words for checkpoints ([`Words`]).
    type History: Copy + Debug + Default + PartialEq + Send + Sync + Words;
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

    /// [`Self::update`] committed into `h` in place: the explicit solver's return mapping, which
    /// needs no second history buffer. Returns the stress and whether a branch switched; the
    /// stress and the history left in `h` are exactly those of [`Self::update`]. A law whose common
    /// case leaves the history unchanged overrides it to skip the write (the talk's law: every
    /// facet still elastic).
    #[inline]
    fn update_in_place(
        &self,
        c: &Self::Consts,
        e: &FacetStrain<f64>,
        h: &mut Self::History,
    ) -> ([f64; 3], bool) {
        let up = self.update(c, e, h);
        *h = up.history;
        (up.stress, up.switched)
    }

    /// Elastic moduli $(E_N, E_T, E_T)$ of the facet (used for stable time steps and scaling).
    fn elastic_moduli(&self, c: &Self::Consts) -> [f64; 3];

    /// The steepest softening of the facet's limit curves over its elastic unloading modulus, in
    /// effective quantities: $\max(K_t,K_s/\alpha)/E$ for the talk's law, $\max(H_t,H_s/\alpha)/E_0$ for
    /// Cusatis 2011; `None` for a law (or effect combination) without softening. Above 1 the facet
    /// softens faster than it unloads: a facet of length $l_e$ close to the characteristic length
    /// $l=2EG/\sigma^2$ of a branch ($K=2E/(l/l_e-1)$) snaps back locally as soon as it cracks, which a
    /// static stepper cannot follow with a global control (docs/hard-cases.md).
    fn softening_ratio(&self, _c: &Self::Consts) -> Option<f64> {
        None
    }

    /// Branch flags of a history (which branches are on their limit path). Laws without path flags
    /// return [`BranchFlags::NONE`].
    fn flags(&self, _h: &Self::History) -> BranchFlags {
        BranchFlags::NONE
    }

    /// Option B of the path switch (§4.3): the start-of-increment history `committed` carrying the
    /// branch flags of `trial` (the result of [`FacetLaw::update`]), to re-solve the increment with.
    fn with_flags_of(&self, committed: &Self::History, _trial: &Self::History) -> Self::History {
        *committed
    }
}
