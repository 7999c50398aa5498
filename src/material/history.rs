//! Named per-facet histories (spec §3.4) and the branch flags they carry (spec §4.3).
//!
//! A history is a small `Copy` struct; the solver keeps a committed and a trial value of the same
//! type and commits by swapping. Each effect contributes one part, stored only when the effect is on
//! ([`Toggle::Slot`](super::effects::Toggle)): the talk's law with every effect stores 64 bytes per
//! facet, with no effect 0 bytes.

use super::effects::{Off, On, Toggle};
use super::transition::{Anchor, Path};

/// Branch flags of a facet, one bit per branch on its limit path (spec §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BranchFlags(pub u8);

impl BranchFlags {
    /// No branch on its limit path (or a law without flags).
    pub const NONE: Self = Self(0);
    /// Tension–shear branch (`fracture`) on its limit path.
    pub const FRACTURE_LIMIT: u8 = 1;
    /// Compressive normal branch (`compression`) on its limit path.
    pub const COMPRESSION_LIMIT: u8 = 2;

    /// Whether the tension–shear branch is on its limit path.
    pub fn fracture_limit(self) -> bool {
        self.0 & Self::FRACTURE_LIMIT != 0
    }
    /// Whether the compressive normal branch is on its limit path.
    pub fn compression_limit(self) -> bool {
        self.0 & Self::COMPRESSION_LIMIT != 0
    }
}

/// History of the tension–shear branch of the talk's law (effect `fracture`).
///
/// The anchor is stored in effective quantities $(\epsilon,\sigma)$ of the tension side; the compressive
/// shear branch reads it mapped to shear quantities $(\epsilon/\sqrt\alpha,\ \sqrt\alpha\,\sigma)$ — the
/// mapping under which both sides coincide at $\epsilon_N=0$ — so both sides share one damage state and
/// the shear stress is continuous across $\epsilon_N=0$.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TensionShear {
    /// Path flag and the anchor of the unloading–reloading line.
    pub anchor: Anchor,
    /// Largest normal strain reached on the limit path, $\epsilon_{N,max}\ge0$.
    pub eps_n_max: f64,
    /// Largest total shear strain reached on the limit path, $\epsilon_{T,max}$.
    pub eps_t_max: f64,
}

impl TensionShear {
    /// $\epsilon_{max}=\sqrt{\epsilon_{N,max}^2+\alpha\epsilon_{T,max}^2}$.
    #[inline]
    pub fn eps_max(&self, alpha: f64) -> f64 {
        (self.eps_n_max * self.eps_n_max + alpha * self.eps_t_max * self.eps_t_max).sqrt()
    }
}

/// History of the compressive normal branch of the talk's law (effect `compression`), in magnitudes
/// $(-\epsilon_N,-\sigma_N)$.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompressionNormal {
    pub anchor: Anchor,
}

/// History of the talk's law for a combination of effects (friction has no history of its own).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TalkHistory<Fr: Toggle, Co: Toggle> {
    pub fracture: Fr::Slot<TensionShear>,
    pub compression: Co::Slot<CompressionNormal>,
}

impl<Fr: Toggle, Co: Toggle> TalkHistory<Fr, Co> {
    /// The tension–shear part (virgin when `fracture` is off).
    #[inline]
    pub fn tension_shear(&self) -> TensionShear {
        Fr::get(&self.fracture)
    }
    /// The compressive normal part (virgin when `compression` is off).
    #[inline]
    pub fn compression_normal(&self) -> CompressionNormal {
        Co::get(&self.compression)
    }
    /// Assemble from parts (parts of effects that are off are dropped).
    #[inline]
    pub fn from_parts(ts: TensionShear, cn: CompressionNormal) -> Self {
        Self {
            fracture: Fr::put(ts),
            compression: Co::put(cn),
        }
    }
    /// Branch flags.
    pub fn flags(&self) -> BranchFlags {
        let mut b = 0;
        if Fr::ON && self.tension_shear().anchor.path == Path::Limit {
            b |= BranchFlags::FRACTURE_LIMIT;
        }
        if Co::ON && self.compression_normal().anchor.path == Path::Limit {
            b |= BranchFlags::COMPRESSION_LIMIT;
        }
        BranchFlags(b)
    }
}

/// Bytes of history per facet of the talk's law for each effect combination (fracture, compression);
/// friction stores nothing.
pub const fn talk_history_bytes(fracture: bool, compression: bool) -> usize {
    match (fracture, compression) {
        (false, false) => size_of::<TalkHistory<Off, Off>>(),
        (true, false) => size_of::<TalkHistory<On, Off>>(),
        (false, true) => size_of::<TalkHistory<Off, On>>(),
        (true, true) => size_of::<TalkHistory<On, On>>(),
    }
}
