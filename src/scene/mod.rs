//! Scene files (TOML): what an experiment is made of. This module reads the tables the geometry
//! needs — `seed`, `[specimen]`, `[particles]` — and keeps `[material]` for the laws.
//!
//! ```toml
//! seed = 7
//! [specimen]
//! shape = "prism"              # prism (alias cube) | plate | cylinder | disc | notched_beam
//! size = [100.0, 100.0, 100.0] # mm
//! [particles]
//! d0 = 4.0
//! da = 8.0
//! fuller_n = 0.5
//! aggregate_fraction = 0.7     # or cement (kg/m³), water_cement, air
//! [material]
//! law = "talk"
//! params = "three_point_bending"
//! ```
//!
//! Keys per shape (mm): `prism`/`plate`: `size = [Lx, Ly, Lz]`; `cylinder`: `diameter`, `height`;
//! `disc`: `diameter`, `thickness`, optional `bearing_strip_width`; `notched_beam`: `depth`, optional
//! `thickness` (50), `length` (3.5·depth), `span` (2.5·depth), `notch_depth` (0.5·depth).
//! `[particles]` also takes `boundary_spacing` (default 1.1·d0), `max_trials` (10⁵), and with a mix
//! `cement_density` (3150) and `water_density` (1000, kg/m³); `air` defaults to 0.
//!
//! Every table rejects unknown keys; a key that does not apply to the chosen shape is an error too.
//! Errors name the file, the line and the key. Tables that later stages add (\[loading\], \[solver\],
//! \[supports\], \[output\]) are not read yet and are therefore rejected as unknown.

use crate::error::{GeometryError, SceneError};
use crate::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen};
use crate::material::MaterialSpec;
use serde::Deserialize;
use std::path::Path;

/// A scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Seed of every random choice (geometry); default 0.
    #[serde(default)]
    pub seed: u64,
    pub specimen: SpecimenTable,
    pub particles: ParticlesTable,
    pub material: Option<MaterialSpec>,
}

/// Specimen shape names.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    #[serde(alias = "cube")]
    Prism,
    Plate,
    Cylinder,
    Disc,
    NotchedBeam,
}

/// `[specimen]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpecimenTable {
    pub shape: Shape,
    pub size: Option<[f64; 3]>,
    pub diameter: Option<f64>,
    pub height: Option<f64>,
    pub thickness: Option<f64>,
    pub bearing_strip_width: Option<f64>,
    pub depth: Option<f64>,
    pub length: Option<f64>,
    pub span: Option<f64>,
    pub notch_depth: Option<f64>,
}

/// `[particles]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticlesTable {
    pub d0: f64,
    pub da: f64,
    #[serde(default = "classical_fuller")]
    pub fuller_n: f64,
    pub aggregate_fraction: Option<f64>,
    pub cement: Option<f64>,
    pub water_cement: Option<f64>,
    pub air: Option<f64>,
    pub cement_density: Option<f64>,
    pub water_density: Option<f64>,
    pub boundary_spacing: Option<f64>,
    pub max_trials: Option<u64>,
}

fn classical_fuller() -> f64 {
    0.5
}

/// A validation failure before it is located in the file: table, key, reason.
struct KeyError {
    table: &'static str,
    key: String,
    reason: String,
}

fn key_err(table: &'static str, key: &str, reason: impl Into<String>) -> KeyError {
    KeyError {
        table,
        key: key.into(),
        reason: reason.into(),
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and validates scene text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| line_of(text, s.start));
            SceneError::Parse {
                file: file.into(),
                line,
                message: e.message().trim().to_string(),
            }
        })?;
        if let Err(k) = scene.check() {
            return Err(SceneError::Invalid {
                file: file.into(),
                line: key_line(text, k.table, &k.key),
                key: format!("{}.{}", k.table, k.key),
                reason: k.reason,
            });
        }
        Ok(scene)
    }

    fn check(&self) -> Result<(), KeyError> {
        let spec = self.specimen_spec()?;
        spec.validate().map_err(|e| geometry_key(e, "specimen"))?;
        let p = &self.particles;
        Fuller::new(p.d0, p.da, p.fuller_n).map_err(|e| geometry_key(e, "particles"))?;
        self.aggregate()?
            .fraction()
            .map_err(|e| geometry_key(e, "particles"))?;
        if let Some(h) = p.boundary_spacing
            && !(h.is_finite() && h > 0.0)
        {
            return Err(key_err(
                "particles",
                "boundary_spacing",
                format!("{h} must be finite and > 0 (mm)"),
            ));
        }
        if p.max_trials == Some(0) {
            return Err(key_err("particles", "max_trials", "must be ≥ 1"));
        }
        if let Some(m) = &self.material
            && let Err(e) = m.resolve()
        {
            let key = match &e {
                crate::error::MaterialError::BadParameter { name, .. } => name.to_string(),
                crate::error::MaterialError::Invalid(msg) => msg
                    .split(':')
                    .next()
                    .unwrap_or("material")
                    .trim()
                    .to_string(),
            };
            return Err(key_err("material", &key, e.to_string()));
        }
        Ok(())
    }

    fn specimen_spec(&self) -> Result<Specimen, KeyError> {
        let s = &self.specimen;
        let given: [(&str, bool); 9] = [
            ("size", s.size.is_some()),
            ("diameter", s.diameter.is_some()),
            ("height", s.height.is_some()),
            ("thickness", s.thickness.is_some()),
            ("bearing_strip_width", s.bearing_strip_width.is_some()),
            ("depth", s.depth.is_some()),
            ("length", s.length.is_some()),
            ("span", s.span.is_some()),
            ("notch_depth", s.notch_depth.is_some()),
        ];
        let (name, allowed): (&str, &[&str]) = match s.shape {
            Shape::Prism => ("prism", &["size"]),
            Shape::Plate => ("plate", &["size"]),
            Shape::Cylinder => ("cylinder", &["diameter", "height"]),
            Shape::Disc => ("disc", &["diameter", "thickness", "bearing_strip_width"]),
            Shape::NotchedBeam => (
                "notched_beam",
                &["depth", "thickness", "length", "span", "notch_depth"],
            ),
        };
        for (k, present) in given {
            if present && !allowed.contains(&k) {
                return Err(key_err(
                    "specimen",
                    k,
                    format!(
                        "does not apply to shape = \"{name}\" (it takes {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let need = |k: &str, v: Option<f64>| {
            v.ok_or_else(|| key_err("specimen", k, format!("is required for shape = \"{name}\"")))
        };
        Ok(match s.shape {
            Shape::Prism | Shape::Plate => {
                let size = s.size.ok_or_else(|| {
                    key_err(
                        "specimen",
                        "size",
                        format!("is required for shape = \"{name}\""),
                    )
                })?;
                if s.shape == Shape::Prism {
                    Specimen::Prism { size }
                } else {
                    Specimen::Plate { size }
                }
            }
            Shape::Cylinder => Specimen::Cylinder {
                diameter: need("diameter", s.diameter)?,
                height: need("height", s.height)?,
            },
            Shape::Disc => Specimen::Disc {
                diameter: need("diameter", s.diameter)?,
                thickness: need("thickness", s.thickness)?,
                bearing_strip_width: s.bearing_strip_width,
            },
            Shape::NotchedBeam => {
                let depth = need("depth", s.depth)?;
                Specimen::NotchedBeam {
                    depth,
                    thickness: s.thickness.unwrap_or(50.0),
                    length: s.length.unwrap_or(3.5 * depth),
                    span: s.span.unwrap_or(2.5 * depth),
                    notch_depth: s.notch_depth.unwrap_or(0.5 * depth),
                }
            }
        })
    }

    fn aggregate(&self) -> Result<AggregateVolume, KeyError> {
        let p = &self.particles;
        let mix = p.cement.is_some() || p.water_cement.is_some() || p.air.is_some();
        match (p.aggregate_fraction, mix) {
            (Some(_), true) => {
                let k = if p.cement.is_some() {
                    "cement"
                } else if p.water_cement.is_some() {
                    "water_cement"
                } else {
                    "air"
                };
                Err(key_err(
                    "particles",
                    k,
                    "give either aggregate_fraction or the mix (cement, water_cement, air), not both",
                ))
            }
            (Some(v), false) => {
                for (k, given) in [
                    ("cement_density", p.cement_density.is_some()),
                    ("water_density", p.water_density.is_some()),
                ] {
                    if given {
                        return Err(key_err(
                            "particles",
                            k,
                            "applies only with a mix (cement, water_cement)",
                        ));
                    }
                }
                Ok(AggregateVolume::Fraction(v))
            }
            (None, true) => Ok(AggregateVolume::Mix {
                cement: p.cement.ok_or_else(|| {
                    key_err("particles", "cement", "is required with water_cement/air")
                })?,
                water_cement: p.water_cement.ok_or_else(|| {
                    key_err("particles", "water_cement", "is required with cement")
                })?,
                air: p.air.unwrap_or(0.0),
                cement_density: p.cement_density.unwrap_or(3150.0),
                water_density: p.water_density.unwrap_or(1000.0),
            }),
            (None, false) => Err(key_err(
                "particles",
                "aggregate_fraction",
                "is required (or give the mix: cement, water_cement, air)",
            )),
        }
    }

    /// The geometry of the scene (valid for a scene returned by [`Scene::load`] / [`Scene::parse`]).
    pub fn geometry_spec(&self) -> Result<GeometrySpec, GeometryError> {
        let map =
            |k: KeyError| GeometryError::Invalid(format!("{}.{}: {}", k.table, k.key, k.reason));
        let specimen = self.specimen_spec().map_err(map)?;
        let p = &self.particles;
        let fuller = Fuller::new(p.d0, p.da, p.fuller_n)?;
        let mut spec = GeometrySpec::new(specimen, fuller, self.aggregate().map_err(map)?);
        spec.boundary_spacing = p.boundary_spacing;
        if let Some(t) = p.max_trials {
            spec.max_trials = t;
        }
        Ok(spec)
    }
}

/// Maps a geometry parameter error to the scene key it came from.
fn geometry_key(e: GeometryError, table: &'static str) -> KeyError {
    match e {
        GeometryError::BadParameter {
            name,
            value,
            reason,
        } => key_err(table, name, format!("{value}: {reason}")),
        other => key_err(table, "?", other.to_string()),
    }
}

/// 1-based line of byte offset `pos`.
fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// Line where `key` is set inside `[table]` (plain `key = …` lines), or the table header's line when
/// the key is absent.
fn key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut header = None;
    for (n, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if let Some(rest) = l.strip_prefix('[') {
            current = rest.split(']').next().unwrap_or("").trim().to_string();
            if current == table {
                header = Some(n + 1);
            }
            continue;
        }
        if current == table
            && let Some(rest) = l.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Some(n + 1);
        }
    }
    header
}
