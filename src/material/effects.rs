//! Effects as components of a facet law (architecture: "simulate only the effects a scene calls for").
//!
//! A law is generic over one switch per effect, each [`On`] or [`Off`]:
//! `TalkLaw<Fracture, Compression, Friction>`. An effect that is off is the zero-sized [`Off`]: its
//! branch is an `if E::ON` on a constant, so the compiler removes its code from that law's kernels, and
//! its history slot is `()`, so it is not stored ([`Toggle::Slot`]).
//!
//! The three material effects (spec §3.2, §3.3):
//! - `fracture` — tension–shear softening ($\epsilon_N\ge0$) with the element-length regularization and the
//!   snap-back guard, and the shear limit it continues into compression (so that the shear response is
//!   continuous across $\epsilon_N=0$). Off: the tension side and all shear are linear elastic.
//! - `compression` — the compressive normal limit (pore collapse, hardening) with its volumetric coupling
//!   $\epsilon_V$. Off: compression is linear elastic in the normal direction and the kinematics need not
//!   compute $\epsilon_V$ (`FacetLaw::USES_VOLUMETRIC` is false).
//! - `friction` — the confinement dependence of the compressive shear limit: the talk's law uses the
//!   elastic boundary $\tau_0(\omega)$ and the exponent $n_c$; Cusatis 2011 uses the friction law
//!   $(\mu_0,\mu_\infty,\sigma_{N0})$. Off: the compressive shear limit is that of pure shear (talk:
//!   $\sigma_s$ with modulus $K_s$; Cusatis 2011: the cohesion $\sigma_s$, damaged with $H_s=r_sE_0$, perfectly
//!   plastic for $r_s=0$). `friction` modifies the
//!   limit of the `fracture` shear branch, so it has no history of its own and requires `fracture`.
//!
//! [`Effects`] is the run-time set a scene names; `LawSpec` (see `spec`) turns it into one of the
//! monomorphised laws.

use super::words::Words;
use crate::error::MaterialError;
use std::fmt::Debug;

/// What a history slot may hold: a small named `Copy` struct or `()`, storable as words
/// ([`Words`], for checkpoints).
pub trait Part: Copy + Debug + Default + PartialEq + Send + Sync + Words + 'static {}
impl<T: Copy + Debug + Default + PartialEq + Send + Sync + Words + 'static> Part for T {}

/// Compile-time switch of one effect.
pub trait Toggle: Copy + Debug + Default + PartialEq + Send + Sync + 'static {
    /// Whether the effect is simulated.
    const ON: bool;
    /// Storage of the effect's history part `H`: `H` when on, `()` when off.
    type Slot<H: Part>: Part;
    /// The stored part, or the virgin `H::default()` when off.
    fn get<H: Part>(s: &Self::Slot<H>) -> H;
    /// Store a part (dropped when off).
    fn put<H: Part>(h: H) -> Self::Slot<H>;
}

/// The effect is simulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct On;

/// The effect is not simulated: no code, no history.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Off;

impl Toggle for On {
    const ON: bool = true;
    type Slot<H: Part> = H;
    #[inline(always)]
    fn get<H: Part>(s: &H) -> H {
        *s
    }
    #[inline(always)]
    fn put<H: Part>(h: H) -> H {
        h
    }
}

impl Toggle for Off {
    const ON: bool = false;
    type Slot<H: Part> = ();
    #[inline(always)]
    fn get<H: Part>(_s: &()) -> H {
        H::default()
    }
    #[inline(always)]
    fn put<H: Part>(_h: H) {}
}

/// Run-time choice of the material effects (the `effects` list of a scene's `[material]` table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Effects {
    pub fracture: bool,
    pub compression: bool,
    pub friction: bool,
}

impl Default for Effects {
    /// All effects on (the complete law).
    fn default() -> Self {
        Self::ALL
    }
}

impl Effects {
    /// Every material effect.
    pub const ALL: Self = Self {
        fracture: true,
        compression: true,
        friction: true,
    };
    /// No effect: the law reduces to linear elasticity and stores no history.
    pub const NONE: Self = Self {
        fracture: false,
        compression: false,
        friction: false,
    };
    /// Names accepted in an `effects` list.
    pub const NAMES: [&'static str; 3] = ["fracture", "compression", "friction"];

    /// Parse a list of effect names; unknown or repeated names are errors naming the entry, and
    /// `friction` requires `fracture`.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, MaterialError> {
        let mut fx = Self::NONE;
        for name in names {
            let flag = match name.as_ref() {
                "fracture" => &mut fx.fracture,
                "compression" => &mut fx.compression,
                "friction" => &mut fx.friction,
                other => {
                    return Err(MaterialError::Invalid(format!(
                        "effects: unknown effect `{other}` (expected one of fracture, compression, friction)"
                    )));
                }
            };
            if *flag {
                return Err(MaterialError::Invalid(format!(
                    "effects: `{}` listed twice",
                    name.as_ref()
                )));
            }
            *flag = true;
        }
        fx.validate()?;
        Ok(fx)
    }

    /// `friction` modifies the shear limit of `fracture` and cannot be used without it.
    pub fn validate(&self) -> Result<(), MaterialError> {
        if self.friction && !self.fracture {
            return Err(MaterialError::Invalid(
                "effects: `friction` requires `fracture` (it is the confinement dependence of the fracture shear limit)"
                    .into(),
            ));
        }
        Ok(())
    }

    /// The names of the effects that are on, in canonical order.
    pub fn names(&self) -> Vec<&'static str> {
        let on = [self.fracture, self.compression, self.friction];
        Self::NAMES
            .iter()
            .zip(on)
            .filter(|(_, o)| *o)
            .map(|(n, _)| *n)
            .collect()
    }

    /// Every valid combination (friction only with fracture), for tests and benches.
    pub fn all_combinations() -> Vec<Self> {
        let mut v = Vec::new();
        for bits in 0..8u8 {
            let fx = Self {
                fracture: bits & 1 != 0,
                compression: bits & 2 != 0,
                friction: bits & 4 != 0,
            };
            if fx.validate().is_ok() {
                v.push(fx);
            }
        }
        v
    }
}

impl std::fmt::Display for Effects {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names = self.names();
        if names.is_empty() {
            f.write_str("elastic-only")
        } else {
            f.write_str(&names.join("+"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_effects() {
        assert_eq!(
            Effects::from_names(&["fracture", "friction"])
                .unwrap()
                .names(),
            vec!["fracture", "friction"]
        );
        assert!(Effects::from_names(&["friction"]).is_err());
        let e = Effects::from_names(&["fracture", "plasticity"]).unwrap_err();
        assert!(e.to_string().contains("plasticity"));
        assert_eq!(Effects::all_combinations().len(), 6);
    }
}
