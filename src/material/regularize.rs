//! Element-length regularization shared by the softening laws (spec §3.2, §3.3).
//!
//! A softening branch with characteristic length $l_c=2EG/\sigma^2$ softens with the modulus
//! $H=\frac{2E}{l_c/l_e-1}$ (for the shear branch $2\alpha E$ in place of $2E$), so that the energy per
//! unit facet area $l_e(\sigma^2/2E+\sigma^2/H)$ equals $G$. For $l_e\ge\chi l_c$ ($\chi=0.99$ by
//! default) this would snap back; the guard then uses $H=\frac{2E}{1/\chi-1}$ and the reduced
//! strength $\sigma\sqrt{\chi l_c/l_e}$, which keeps the dissipated energy at $G$ (the
//! jax-ldpm/ABAQUS rule).
//!
//! **The factor χ.** It bounds the softening modulus of every facet: $H\le2E/(1/\chi-1)$, i.e.
//! $198E$ at the default $0.99$ (a nearly vertical drop: the facet loses its strength over a
//! strain of $\sigma/198E$), $2E$ at $0.5$, $\tfrac23E$ at $0.25$. The energy per facet is $G$ for any χ; a
//! smaller χ moves more facets under the guard and lowers their strength by $\sqrt{\chi l_c/l_e}$.
//! The talk's law takes χ from [`TalkOptions::snap_back_chi`](super::TalkOptions) (scene key
//! `[material] snap_back_chi`); Law A keeps [`SNAP_BACK_CHI`].

use crate::error::MaterialError;

/// Default snap-back guard factor χ.
pub const SNAP_BACK_CHI: f64 = 0.99;

/// Regularized `(strength, softening modulus, brittle)` of a branch with characteristic length
/// `l_char`, numerator `modulus` ($2E$ or $2\alpha E$) and peak `strength`, for element length `le`
/// and guard factor `chi` in (0, 1).
pub fn snap_back_guard(
    le: f64,
    l_char: f64,
    modulus: f64,
    strength: f64,
    chi: f64,
) -> (f64, f64, bool) {
    if le >= chi * l_char {
        (
            strength * (chi * l_char / le).sqrt(),
            modulus / (1.0 / chi - 1.0),
            true,
        )
    } else {
        (strength, modulus / (l_char / le - 1.0), false)
    }
}

/// The element length a law is prepared with must be finite and within the physical range
/// [`super::params::ranges::LENGTH`]: facets join particle centres, 1–100 mm apart in concretes, and
/// a length far outside makes the regularized strength meaningless (at $l_e=10^{308}$ mm the guard
/// scales $\sigma_t$ by $\sqrt{\chi l_t/l_e}\approx 10^{-153}$, a law that is cracked from the start).
pub fn check_length(le: f64) -> Result<f64, MaterialError> {
    let (lo, hi, reason) = super::params::ranges::LENGTH;
    if le.is_finite() && le >= lo && le <= hi {
        Ok(le)
    } else {
        Err(MaterialError::BadParameter {
            name: "length",
            value: le,
            reason,
        })
    }
}
