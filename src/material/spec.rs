//! Run-time choice of a law and its effects by name, dispatching into monomorphised laws
//! ("enums at the edges, generics inside").
//!
//! A scene's `[material]` table deserializes into [`MaterialSpec`] (unknown keys are errors):
//!
//! ```toml
//! [material]
//! law = "talk"                      # "talk" | "cusatis2011" | "elastic"
//! params = "three_point_bending"    # a built-in set, or an inline table of parameters
//! effects = ["fracture", "compression", "friction"]   # optional; default: all
//! transition_width = 0.1            # optional, talk only (spec §4.2 β)
//! limit_unloading = "commit"        # optional, talk only: "commit" (§4.3) | "iterations"
//! snap_back_chi = 0.99              # optional, talk only: snap-back guard factor χ in (0, 1)
//! ```
//!
//! [`MaterialSpec::resolve`] validates it into a [`LawSpec`], and [`LawSpec::visit`] calls a
//! [`LawVisitor`] with the concrete law type, e.g. `TalkLaw<On, Off, On>`, so everything the visitor
//! does (build a model, run a solver, a benchmark) is compiled for exactly that effect combination.
//!
//! ```
//! use ldpm::material::{FacetLaw, FacetGeom, LawVisitor, MaterialSpec};
//! struct HistoryBytes;
//! impl LawVisitor for HistoryBytes {
//!     type Output = usize;
//!     fn visit<L: FacetLaw + 'static>(self, _law: L) -> usize { std::mem::size_of::<L::History>() }
//! }
//! let spec: MaterialSpec = toml::from_str(r#"law = "talk"
//! params = "three_point_bending"
//! effects = ["fracture"]"#).unwrap();
//! assert_eq!(spec.resolve().unwrap().visit(HistoryBytes).unwrap(), 40);
//! ```

use super::effects::{Effects, Off, On};
use super::params::{CusatisParams, ElasticParams, LimitUnloading, TalkOptions, TalkParams};
use super::{Cusatis2011, Elastic, FacetLaw, TalkLaw};
use crate::error::MaterialError;
use serde::{Deserialize, Serialize};

/// Names of the laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LawName {
    /// The talk's law (spec Law B) with the continuity changes.
    Talk,
    /// Cusatis et al. 2011 (spec Law A).
    Cusatis2011,
    /// Linear elasticity.
    Elastic,
}

impl LawName {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Talk => "talk",
            Self::Cusatis2011 => "cusatis2011",
            Self::Elastic => "elastic",
        }
    }
}

/// Where the parameters come from: a built-in set by name or an inline table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamsSource {
    Builtin(String),
    Inline(toml::Table),
}

/// The `[material]` table of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub law: LawName,
    pub params: ParamsSource,
    #[serde(default)]
    pub effects: Option<Vec<String>>,
    #[serde(default)]
    pub transition_width: Option<f64>,
    #[serde(default)]
    pub limit_unloading: Option<LimitUnloading>,
    #[serde(default)]
    pub snap_back_chi: Option<f64>,
}

impl MaterialSpec {
    /// Validate into a [`LawSpec`]; errors name the offending key or parameter.
    pub fn resolve(&self) -> Result<LawSpec, MaterialError> {
        let effects = match &self.effects {
            Some(names) => Effects::from_names(names)?,
            None => Effects::ALL,
        };
        // Options of the talk law only: (key, given, what the other laws lack).
        let talk_only = [
            (
                "transition_width",
                self.transition_width.is_some(),
                "a transition curve",
            ),
            (
                "limit_unloading",
                self.limit_unloading.is_some(),
                "path flags",
            ),
            (
                "snap_back_chi",
                self.snap_back_chi.is_some(),
                "a per-scene snap-back guard factor",
            ),
        ];
        if self.law != LawName::Talk
            && let Some((key, _, what)) = talk_only.iter().find(|o| o.1)
        {
            return Err(MaterialError::Invalid(format!(
                "{key}: only the talk law has {what} (law = \"{}\")",
                self.law.as_str()
            )));
        }
        let inline = |t: &toml::Table| {
            toml::to_string(t).map_err(|e| MaterialError::Invalid(format!("params: {e}")))
        };
        match self.law {
            LawName::Talk => {
                let params = match &self.params {
                    ParamsSource::Builtin(n) => TalkParams::builtin(n)?,
                    ParamsSource::Inline(t) => TalkParams::from_toml_str(&inline(t)?)?,
                };
                let mut options = TalkOptions::default();
                if let Some(b) = self.transition_width {
                    options.transition_width = b;
                }
                if let Some(u) = self.limit_unloading {
                    options.limit_unloading = u;
                }
                if let Some(chi) = self.snap_back_chi {
                    options.snap_back_chi = chi;
                }
                LawSpec::talk(params, effects, options)
            }
            LawName::Cusatis2011 => {
                let params = match &self.params {
                    ParamsSource::Builtin(n) => CusatisParams::builtin(n)?,
                    ParamsSource::Inline(t) => CusatisParams::from_toml_str(&inline(t)?)?,
                };
                LawSpec::cusatis2011(params, effects)
            }
            LawName::Elastic => {
                if self.effects.as_ref().is_some_and(|v| !v.is_empty()) {
                    return Err(MaterialError::Invalid(
                        "effects: the elastic law has no effects".into(),
                    ));
                }
                let p = match &self.params {
                    ParamsSource::Builtin(n) => ElasticParams::builtin(n)?,
                    ParamsSource::Inline(t) => ElasticParams::from_toml_str(&inline(t)?)?,
                };
                Ok(LawSpec::Elastic(Elastic::new(p.e0, p.alpha)?))
            }
        }
    }
}

/// A validated choice of law, parameters and effects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawSpec {
    Elastic(Elastic),
    Talk {
        params: TalkParams,
        effects: Effects,
        options: TalkOptions,
    },
    Cusatis2011 {
        params: CusatisParams,
        effects: Effects,
    },
}

/// Something to do with a concrete law type.
pub trait LawVisitor {
    type Output;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> Self::Output;
}

macro_rules! with_effects {
    ($fx:expr, $ctor:ident, $v:expr, $($arg:expr),*) => {{
        let fx: Effects = $fx;
        match (fx.fracture, fx.compression, fx.friction) {
            (false, false, _) => $v.visit($ctor::<Off, Off, Off>::new($($arg),*)?),
            (false, true, _) => $v.visit($ctor::<Off, On, Off>::new($($arg),*)?),
            (true, false, false) => $v.visit($ctor::<On, Off, Off>::new($($arg),*)?),
            (true, true, false) => $v.visit($ctor::<On, On, Off>::new($($arg),*)?),
            (true, false, true) => $v.visit($ctor::<On, Off, On>::new($($arg),*)?),
            (true, true, true) => $v.visit($ctor::<On, On, On>::new($($arg),*)?),
        }
    }};
}

impl LawSpec {
    /// The talk's law (validated).
    pub fn talk(
        params: TalkParams,
        effects: Effects,
        options: TalkOptions,
    ) -> Result<Self, MaterialError> {
        params.validate()?;
        options.validate()?;
        effects.validate()?;
        Ok(Self::Talk {
            params,
            effects,
            options,
        })
    }

    /// Cusatis 2011 (validated).
    pub fn cusatis2011(params: CusatisParams, effects: Effects) -> Result<Self, MaterialError> {
        params.validate()?;
        effects.validate()?;
        Ok(Self::Cusatis2011 { params, effects })
    }

    /// The law's name.
    pub fn name(&self) -> LawName {
        match self {
            Self::Elastic(_) => LawName::Elastic,
            Self::Talk { .. } => LawName::Talk,
            Self::Cusatis2011 { .. } => LawName::Cusatis2011,
        }
    }

    /// The effects (none for the elastic law).
    pub fn effects(&self) -> Effects {
        match self {
            Self::Elastic(_) => Effects::NONE,
            Self::Talk { effects, .. } | Self::Cusatis2011 { effects, .. } => *effects,
        }
    }

    /// Call `v` with the monomorphised law.
    pub fn visit<V: LawVisitor>(&self, v: V) -> Result<V::Output, MaterialError> {
        Ok(match *self {
            Self::Elastic(law) => v.visit(law),
            Self::Talk {
                params,
                effects,
                options,
            } => with_effects!(effects, TalkLaw, v, params, options),
            Self::Cusatis2011 { params, effects } => with_effects!(effects, Cusatis2011, v, params),
        })
    }
}
