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
//! `[particles]` also takes `boundary_spacing` (default 1.1·d0), `max_trials` (10⁵, at most
//! [`MAX_TRIALS`]), and with a mix
//! `cement_density` (3150) and `water_density` (1000, kg/m³); `air` defaults to 0.
//!
//! Every table rejects unknown keys; a key that does not apply to the chosen shape is an error too.
//! Errors name the file, the line and the key.
//!
//! A scene that is a whole experiment adds either a preset,
//!
//! ```toml
//! [experiment]
//! preset = "three_point_bending"   # unconfined_compression | biaxial | tensile_splitting
//! target = 0.15                    # control displacement, mm (default per preset)
//! ```
//!
//! or the generic tables a preset stands for ([`crate::experiments`], `ldpm scene expand`):
//! `[[supports]]` (node set by region, DOFs held), `[[platens]]` (rigid platens, bonded or
//! normal-only ties), `[loading]` (forces on platens and/or prescribed displacements, the control
//! displacement and its target, CMOD, nominal stress and strain factors, unloading–reloading
//! cycles); and, with defaults, `[solver]` (stepper, Jacobian backend, linear solver, tolerances,
//! step sizes, tangent policy, sign rule, path switch; explicit: velocity, damping, mass scaling,
//! safety factor; implicit: the static keys of its Newton increments with velocity, damping,
//! density and Newmark γ) and `[output]` (VTU cadence, plots). See [`tables`].
//!
//! `[mesh] workbench = "DIR/name"` runs on an existing Chrono Workbench mesh (see
//! [`crate::io::workbench`]) instead of generating particles: `[specimen]` still describes the shape
//! (presets read its dimensions) and `[particles] d0` the generation size (boundary nodes are
//! re-tessellated with diameter $1.1\,d_0$, the Workbench convention, unless `boundary_diameter` is
//! given); `summary.json` reports the file's checks and the comparison of its facets with ours.
//! `[mesh] nodes = "m/nodes.csv"`, `tets = "m/tets.csv"` runs on the CSV files of `ldpm mesh`
//! instead ([`tables::MeshTable`]).
//!
//! [`build`] is the composition root: scene → mesh → model → constraints → problem → stepper →
//! driver → observers.

pub mod build;
pub mod builtin;
pub mod tables;

use crate::error::{GeometryError, SceneError};
use crate::experiments::RunTables;
use crate::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen};
use crate::material::MaterialSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;
use tables::{ExperimentTable, LoadingTable, OutputTable, PlatenTable, SolverTable, SupportTable};

/// Largest `[particles] max_trials`: with [`crate::geometry::packing::MAX_FAILURES`] skipped
/// particles before placement stops, a packing that cannot be completed costs up to
/// 10 × 10⁷ = 10⁸ draws (tens of seconds); the default is 10⁵.
pub const MAX_TRIALS: u64 = 10_000_000;
/// A scene file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Seed of every random choice (geometry); default 0.
    #[serde(default)]
    pub seed: u64,
    pub specimen: SpecimenTable,
    pub particles: ParticlesTable,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSpec>,
    /// A preset of the talk's experiments (supports, platens and loading derived from the specimen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<ExperimentTable>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<SupportTable>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub platens: Vec<PlatenTable>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loading: Option<LoadingTable>,
    #[serde(default)]
    pub solver: SolverTable,
    #[serde(default)]
    pub output: OutputTable,
    /// An existing mesh to run on (Chrono Workbench files) instead of generated particles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<tables::MeshTable>,
    /// Resource limits checked before any large allocation ([`crate::limits`]).
    #[serde(default, skip_serializing_if = "LimitsTable::is_default")]
    pub limits: LimitsTable,
}

/// `[limits]`: `max_memory_gb`, the largest estimated memory a scene may need
/// ([`crate::limits::SizeEstimate`]; default [`crate::limits::DEFAULT_MAX_MEMORY_GB`]), and
/// `max_explicit_steps`, the largest estimated step count of an explicit run
/// ([`crate::limits::explicit_steps`]; default [`crate::limits::DEFAULT_MAX_EXPLICIT_STEPS`]).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimitsTable {
    #[serde(default = "default_max_memory_gb")]
    pub max_memory_gb: f64,
    #[serde(default = "default_max_explicit_steps")]
    pub max_explicit_steps: u64,
}

fn default_max_memory_gb() -> f64 {
    crate::limits::DEFAULT_MAX_MEMORY_GB
}

fn default_max_explicit_steps() -> u64 {
    crate::limits::DEFAULT_MAX_EXPLICIT_STEPS
}

impl Default for LimitsTable {
    fn default() -> Self {
        Self {
            max_memory_gb: default_max_memory_gb(),
            max_explicit_steps: default_max_explicit_steps(),
        }
    }
}

impl LimitsTable {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Specimen shape names.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpecimenTable {
    pub shape: Shape,
    #[serde(
        default,
        deserialize_with = "crate::io::fixed::exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub size: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bearing_strip_width: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub span: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub notch_depth: Option<f64>,
}

/// `[particles]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticlesTable {
    pub d0: f64,
    pub da: f64,
    #[serde(default = "classical_fuller")]
    pub fuller_n: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aggregate_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cement: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub water_cement: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub air: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cement_density: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub water_density: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundary_spacing: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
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
        let text = crate::io::bounded::read_to_string(path, crate::io::bounded::Limit::Scene)
            .map_err(|e| SceneError::Io {
                file: file.clone(),
                source: e.into(),
            })?;
        Self::parse(&text, &file)
    }

    /// Reads a scene file and applies `--set key=value` overrides (see [`Scene::parse_with`]).
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Self, SceneError> {
        let file = path.display().to_string();
        let text = crate::io::bounded::read_to_string(path, crate::io::bounded::Limit::Scene)
            .map_err(|e| SceneError::Io {
                file: file.clone(),
                source: e.into(),
            })?;
        Self::parse_with(&text, &file, overrides)
    }

    /// Parses scene text, then applies overrides `table.key=value` (dotted paths; a numeric
    /// segment indexes an array of tables, e.g. `supports.0.fix=["uz"]`). A value is read as a TOML
    /// value, or as a string when it is not one (`solver.jacobian=colored_ad`). The result is
    /// validated exactly like a file; an error names the override at fault.
    pub fn parse_with(text: &str, file: &str, overrides: &[String]) -> Result<Self, SceneError> {
        if overrides.is_empty() {
            return Self::parse(text, file);
        }
        // The file alone is validated except for its size, which an override may change (the
        // limit itself, or the particle size); the result of the overrides is checked in full.
        Self::parse_checked(text, file, false)?;
        let base: toml::Table = toml::from_str(text).map_err(|e| SceneError::Parse {
            file: file.into(),
            line: e.span().map_or(1, |s| line_of(text, s.start)),
            message: e.message().trim().to_string(),
        })?;
        let reparse = |t: &toml::Table| -> Result<Self, String> {
            let text = toml::to_string(t).map_err(|e| e.to_string())?;
            Self::parse(&text, file).map_err(|e| match e {
                SceneError::Invalid { key, reason, .. } => format!("key `{key}`: {reason}"),
                SceneError::Parse { message, .. } => message,
                e => e.to_string(),
            })
        };
        let mut all = base.clone();
        for o in overrides {
            apply_override(&mut all, o).map_err(|reason| SceneError::Override {
                set: o.clone(),
                reason,
            })?;
        }
        match reparse(&all) {
            Ok(s) => Ok(s),
            Err(reason) => {
                // Name the first override that fails on its own for the same reason, else all
                // of them (an override that is wrong only without the others, such as a key
                // that needs another override, is not to blame).
                for o in overrides {
                    let mut one = base.clone();
                    if apply_override(&mut one, o).is_ok()
                        && let Err(r) = reparse(&one)
                        && r == reason
                    {
                        return Err(SceneError::Override {
                            set: o.clone(),
                            reason: r,
                        });
                    }
                }
                Err(SceneError::Override {
                    set: overrides.join(" "),
                    reason,
                })
            }
        }
    }

    /// Parses and validates scene text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, SceneError> {
        Self::parse_checked(text, file, true)
    }

    fn parse_checked(text: &str, file: &str, size: bool) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| line_of(text, s.start));
            let mut message = e.message().trim().to_string();
            // Quote the offending line, which names the key (the parser's message does not).
            if let Some(l) = text.lines().nth(line - 1).map(str::trim)
                && !l.is_empty()
                && e.span().is_some()
            {
                let l: String = l.chars().take(120).collect();
                message = format!("{message}, at `{l}`");
            }
            SceneError::Parse {
                file: file.into(),
                line,
                message,
            }
        })?;
        if let Err(k) = scene.check(size) {
            return Err(SceneError::Invalid {
                file: file.into(),
                line: key_line(text, k.table, &k.key),
                key: format!("{}.{}", k.table, k.key),
                reason: k.reason,
            });
        }
        Ok(scene)
    }

    fn check(&self, size: bool) -> Result<(), KeyError> {
        let spec = self.specimen_spec()?;
        spec.validate().map_err(|e| geometry_key(e, "specimen"))?;
        let p = &self.particles;
        let fuller =
            Fuller::new(p.d0, p.da, p.fuller_n).map_err(|e| geometry_key(e, "particles"))?;
        let va = self
            .aggregate()?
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
        if let Some(t) = p.max_trials
            && t > MAX_TRIALS
        {
            return Err(key_err(
                "particles",
                "max_trials",
                format!(
                    "{t} is above {MAX_TRIALS}: a packing that cannot be completed spends up to \
                     {} × max_trials draws before it stops (a fraction of a microsecond each), so \
                     a larger value turns a failed packing into a run of hours",
                    crate::geometry::packing::MAX_FAILURES
                ),
            ));
        }
        crate::limits::check_limit(self.limits.max_memory_gb)
            .map_err(|r| key_err("limits", "max_memory_gb", r))?;
        if self.limits.max_explicit_steps == 0 {
            return Err(key_err("limits", "max_explicit_steps", "must be ≥ 1"));
        }
        let h = p.boundary_spacing.unwrap_or(1.1 * p.d0);
        if size {
            let explicit = self.solver.stepper == tables::StepperName::Explicit;
            crate::limits::SizeEstimate::of_specimen(&spec, &fuller, va, h, !explicit)
                .check(self.limits.max_memory_gb)
                .map_err(|r| key_err("limits", "max_memory_gb", r))?;
        }
        self.check_run_tables()?;
        self.check_thickness(&spec, h)?;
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

    /// The specimen must be at least two boundary spacings across in every direction (the boundary
    /// nodes of opposite faces would otherwise be closer than the spacing). Checked on the exact
    /// dimensions, before any polygon is built; the key is the dimension at fault.
    fn check_thickness(&self, spec: &Specimen, h: f64) -> Result<(), KeyError> {
        let dims: Vec<(&str, f64)> = match *spec {
            Specimen::Prism { size } | Specimen::Plate { size } => {
                vec![("size", size[0].min(size[1]).min(size[2]))]
            }
            Specimen::Cylinder { diameter, height } => {
                vec![("diameter", diameter), ("height", height)]
            }
            Specimen::Disc {
                diameter,
                thickness,
                ..
            } => vec![("diameter", diameter), ("thickness", thickness)],
            Specimen::NotchedBeam {
                depth,
                thickness,
                length,
                ..
            } => vec![
                ("depth", depth),
                ("thickness", thickness),
                ("length", length),
            ],
        };
        for (k, v) in dims {
            if v < 2.0 * h {
                let given = self.specimen.thickness.is_some() || k != "thickness";
                let what = if given { k } else { "thickness" };
                return Err(key_err(
                    "specimen",
                    what,
                    format!(
                        "{v} mm: the specimen must be at least two boundary spacings ({h} mm = \
                         particles.boundary_spacing, default 1.1·d0) across"
                    ),
                ));
            }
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
        spec.max_memory_gb = self.limits.max_memory_gb;
        Ok(spec)
    }
}

impl Scene {
    fn check_run_tables(&self) -> Result<(), KeyError> {
        let map = |(t, k, r): tables::KeyProblem| KeyError {
            table: t,
            key: k,
            reason: r,
        };
        self.solver.check().map_err(map)?;
        self.output.check().map_err(map)?;
        if let Some(m) = &self.mesh {
            m.check().map_err(map)?;
        }
        if let Some(e) = &self.experiment {
            e.check().map_err(map)?;
            if !e.cycles.is_empty() && self.solver.stepper != tables::StepperName::Displacement {
                return Err(key_err(
                    "experiment",
                    "cycles",
                    tables::CYCLES_NEED_DISPLACEMENT,
                ));
            }
            if !self.supports.is_empty() || !self.platens.is_empty() || self.loading.is_some() {
                let k = if !self.supports.is_empty() {
                    "supports"
                } else if !self.platens.is_empty() {
                    "platens"
                } else {
                    "loading"
                };
                return Err(key_err(
                    "experiment",
                    "preset",
                    format!(
                        "a preset derives supports, platens and loading: remove [{k}] or the \
                         [experiment] table"
                    ),
                ));
            }
            self.run_tables().map_err(|(k, r)| {
                let (t, key) = k.split_once('.').unwrap_or(("experiment", &k));
                KeyError {
                    table: if t == "specimen" {
                        "specimen"
                    } else {
                        "experiment"
                    },
                    key: key.to_string(),
                    reason: r,
                }
            })?;
        } else if let Some(l) = &self.loading {
            tables::check_loading(l, &self.platens, &self.supports, self.solver.stepper)
                .map_err(map)?;
        }
        self.check_control_ranges()
    }

    /// The ranges that need the specimen or the resolved loading (see [`tables`]): the target and
    /// the cycle turns within [1e-12, 1] × |control.scale| × the specimen's largest dimension; the
    /// explicit velocity implied by `duration` and the ramp within their bounds.
    fn check_control_ranges(&self) -> Result<(), KeyError> {
        let Ok(t) = self.run_tables() else {
            return Ok(());
        };
        let spec = self.specimen_spec()?;
        let size = largest_dimension(&spec);
        let scale = t.loading.control.scale.abs();
        let table = if self.experiment.is_some() {
            "experiment"
        } else {
            "loading"
        };
        let (lo, hi) = (1e-12 * scale * size, scale * size);
        let values = std::iter::once(("target", t.loading.target))
            .chain(t.loading.cycles.iter().map(|&c| ("cycles", c)));
        for (key, v) in values {
            if !(v.abs() >= lo && v.abs() <= hi) {
                return Err(key_err(
                    table,
                    key,
                    format!(
                        "{} mm: a control displacement's magnitude must be in [{}, {}] mm, 1e-12 \
                         to 1 × |control.scale| × the specimen's largest dimension ({} mm): \
                         beyond it the small-displacement kinematics do not hold, below it the \
                         displacement is under the rounding of the coordinates",
                        tables::num(v),
                        tables::num(lo),
                        tables::num(hi),
                        tables::num(size)
                    ),
                ));
            }
        }
        let s = &self.solver;
        if matches!(
            s.stepper,
            tables::StepperName::Explicit | tables::StepperName::Implicit
        ) {
            if s.velocity.is_none() {
                let d = s.duration.unwrap_or(0.01);
                let v = t.loading.target.abs() / d;
                if !(v <= tables::MAX_VELOCITY) {
                    return Err(key_err(
                        "solver",
                        "duration",
                        format!(
                            "{} s to the target {} mm is a velocity of {} mm/s, above {:e} mm/s \
                             (faster than the wave speed of any concrete: an impact)",
                            tables::num(d),
                            tables::num(t.loading.target),
                            tables::num(v),
                            tables::MAX_VELOCITY
                        ),
                    ));
                }
            }
            if let Some(r) = s.ramp_steps
                && r as u64 > self.limits.max_explicit_steps
            {
                return Err(key_err(
                    "solver",
                    "ramp_steps",
                    format!(
                        "{r} steps of ramp exceed [limits] max_explicit_steps = {} (raise it \
                         with `--set limits.max_explicit_steps=…`)",
                        self.limits.max_explicit_steps
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The supports, platens and loading of the run: the preset's expansion, or the scene's own
    /// tables. `Err((key, reason))` when the scene defines none or the preset does not fit.
    pub fn run_tables(&self) -> Result<RunTables, (String, String)> {
        if let Some(e) = &self.experiment {
            let specimen = self
                .specimen_spec()
                .map_err(|k| (format!("{}.{}", k.table, k.key), k.reason))?;
            let spec = self
                .geometry_spec()
                .map_err(|e| ("particles".to_string(), e.to_string()))?;
            let h = spec.spacing();
            let bounds = specimen.solid(h).bounds();
            return crate::experiments::expand(e, &specimen, h, bounds, self.solver.stepper);
        }
        match &self.loading {
            Some(l) => Ok(RunTables {
                supports: self.supports.clone(),
                platens: self.platens.clone(),
                loading: l.clone(),
            }),
            None => Err((
                "loading".into(),
                "the scene has neither [experiment] nor [loading]: nothing to run".into(),
            )),
        }
    }

    /// The scene with its preset written out as generic tables (`ldpm scene expand`).
    pub fn expanded(&self) -> Result<Scene, (String, String)> {
        let t = self.run_tables()?;
        let mut s = self.clone();
        s.experiment = None;
        s.supports = t.supports;
        s.platens = t.platens;
        s.loading = Some(t.loading);
        Ok(s)
    }

    /// The scene as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialize the scene: {e}\n"))
    }
}

/// Applies one `path=value` override to a TOML table.
fn apply_override(t: &mut toml::Table, o: &str) -> Result<(), String> {
    let (path, value) = o
        .split_once('=')
        .ok_or_else(|| "expected key=value".to_string())?;
    let path = path.trim();
    if path.is_empty() {
        return Err("empty key".into());
    }
    let value = value.trim();
    let v: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    };
    let segs: Vec<&str> = path.split('.').collect();
    let mut cur = toml::Value::Table(std::mem::take(t));
    let r = set_path(&mut cur, &segs, v, path);
    if let toml::Value::Table(tt) = cur {
        *t = tt;
    }
    r
}

fn set_path(
    cur: &mut toml::Value,
    segs: &[&str],
    v: toml::Value,
    full: &str,
) -> Result<(), String> {
    let (head, rest) = segs.split_first().ok_or("empty key")?;
    if head.is_empty() {
        return Err(format!("`{full}`: empty key segment"));
    }
    let next: &mut toml::Value = match cur {
        toml::Value::Table(t) => {
            if rest.is_empty() {
                t.insert((*head).to_string(), v);
                return Ok(());
            }
            t.entry((*head).to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        }
        toml::Value::Array(a) => {
            let i: usize = head
                .parse()
                .map_err(|_| format!("`{full}`: `{head}` indexes an array: give a number"))?;
            let n = a.len();
            let slot = a
                .get_mut(i)
                .ok_or_else(|| format!("`{full}`: index {i} out of range (the array has {n})"))?;
            if rest.is_empty() {
                *slot = v;
                return Ok(());
            }
            slot
        }
        _ => return Err(format!("`{full}`: `{head}` is not inside a table")),
    };
    set_path(next, rest, v, full)
}

/// The largest outer dimension of a specimen, mm.
fn largest_dimension(s: &Specimen) -> f64 {
    match *s {
        Specimen::Prism { size } | Specimen::Plate { size } => size[0].max(size[1]).max(size[2]),
        Specimen::Cylinder { diameter, height } => diameter.max(height),
        Specimen::Disc {
            diameter,
            thickness,
            ..
        } => diameter.max(thickness),
        Specimen::NotchedBeam {
            depth,
            thickness,
            length,
            ..
        } => depth.max(thickness).max(length),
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
