//! Material parameter sets: typed, serde-deserializable (unknown keys rejected), validated with errors
//! that name the parameter, and the built-in sets (spec §3.2 table, §8.1 table).
//!
//! Keys are the symbols of the talk's table (`shared/reference/talk-parameters.csv`, embedded here as
//! `talk-parameters.csv`): `E0`, `alpha`, `sigma_t`, `G_t`, … Units: MPa, mm, N/mm.
//!
//! **Talk (Law B)** built-in sets: `unconfined_compression`, `biaxial`, `tensile_splitting`,
//! `three_point_bending` — the four columns of the talk's table, read from the embedded CSV. Derived
//! values (spec §3.3, §8.1): $\sigma_s=(\sigma_s/\sigma_t)\,\sigma_t$, $H_{c0}=(H_{c0}/E_0)\,E_0$,
//! $l_t=2E_0G_t/\sigma_t^2$, $l_s=2\alpha E_0G_s/\sigma_s^2$ (e.g. three-point bending: $\sigma_s$ = 8.58 MPa,
//! $l_t$ = 453 mm, $l_s$ = 272 mm).
//!
//! **Cusatis 2011 (Law A)** built-in sets: `chrono_benchmark` — the verified Chrono / multi-code
//! benchmark ("Appendix A") defaults of spec §3.2 ($E_0$ = 60273 MPa, α = 0.25, $\sigma_t$ = 3.44 MPa,
//! $l_t$ = 500 mm, $\sigma_s/\sigma_t$ = 2.6, $n_t$ = 0.4, $\sigma_{c0}$ = 150 MPa, $H_{c0}/E_0$ = 0.4,
//! $H_{c1}/E_0$ = 0.1, $\kappa_{c0..3}$ = 4, 1, 5, 0.1, $\mu_0,\mu_\infty,\sigma_{N0}$ = 0.4, 0, 600 MPa,
//! $E_d/E_0$ = 1, β = $k_t$ = $r_s$ = 0); derived $G_t=l_t\sigma_t^2/(2E_0)$ = 0.0491 N/mm, $\sigma_s$ = 8.944 MPa.
//! `chrono_demo` — the second Chrono demo set of §3.2 ($H_{c0}$ = 9900 and $H_{c1}$ = 3000 MPa given as
//! ratios 0.33 and 0.1 of $E_0$ = 30000 MPa; σs = 7.5 MPa as the ratio 2.5).
//! Law A also takes the option `guard_shear = "unscaled" | "scaled"` ([`GuardShear`], default
//! `"unscaled"`, the reference's): what the snap-back guard does to the shear strength.

use crate::error::MaterialError;
use serde::{Deserialize, Serialize};

const TALK_CSV: &str = include_str!("talk-parameters.csv");

fn check(name: &'static str, v: f64, ok: bool, reason: &'static str) -> Result<(), MaterialError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(MaterialError::BadParameter {
            name,
            value: v,
            reason,
        })
    }
}

/// Physical ranges of the law inputs, `(low, high, reason)`, both ends included. Each spans what
/// the calibrations of concrete in the literature report with an order of magnitude or more to
/// spare on either side, so that a value outside is a typing slip or a unit mistake, not a material:
/// - facet modulus $E_0$: concretes have $E$ = 5–80 GPa (lightweight to ultra-high performance) and
///   $E_0\approx 1.5E$ (spec §2.5), so [1e3, 1e6] MPa;
/// - tensile strength $\sigma_t$ 1–15 MPa (Cusatis 2011: 2–5 MPa for normal concretes; UHPC ~10) →
///   [0.05, 200] MPa; compressive yield $\sigma_{c0}$ 20–300 MPa → [1, 5000] MPa;
/// - fracture energies: $G_t$ of facets 0.001–0.1 N/mm (the talk's sets 0.001–0.04) → [1e-5, 10];
///   $G_s$ 0.01–1 N/mm (the talk's 0.7) → [1e-5, 1000]; Law A's $l_t=2E_0G_t/\sigma_t^2$ 100–500 mm
///   → [0.1, 1e6] mm;
/// - strength ratio $\sigma_s/\sigma_t$ 2–10 → [0.1, 100]; exponents $n_t$, $n_c$ 0.1–2.2 → (0, 20];
///   the κ parameters 0.1–5 → [0, 100]; hardening and densification ratios 0–1 → [0, 10];
///   friction $\mu_0$ 0.2–0.5 → [0, 10]; $\sigma_{N0}$ 600 MPa → (0, 1e5] MPa;
/// - element length $l_e$ (see [`super::regularize::check_length`]): facets join particle centres
///   1–100 mm apart → [1e-3, 1e4] mm.
pub mod ranges {
    pub type Range = (f64, f64, &'static str);
    pub const E0: Range = (
        1e3,
        1e6,
        "must be in [1e3, 1e6] MPa (concretes: E0 ≈ 1.5 E, 8e3 to 1.2e5)",
    );
    pub const SIGMA_T: Range = (
        0.05,
        200.0,
        "must be in [0.05, 200] MPa (concretes: 1 to 15)",
    );
    pub const SIGMA_C0: Range = (
        1.0,
        5000.0,
        "must be in [1, 5000] MPa (concretes: 20 to 300)",
    );
    pub const G_T: Range = (
        1e-5,
        10.0,
        "must be in [1e-5, 10] N/mm (concrete facets: 0.001 to 0.1)",
    );
    pub const G_S: Range = (
        1e-5,
        1000.0,
        "must be in [1e-5, 1000] N/mm (concrete facets: 0.01 to 1)",
    );
    pub const L_T: Range = (0.1, 1e6, "must be in [0.1, 1e6] mm (concretes: 100 to 500)");
    pub const SIGMA_S_OVER_SIGMA_T: Range =
        (0.1, 100.0, "must be in [0.1, 100] (concretes: 2 to 10)");
    pub const EXPONENT: Range = (1e-6, 20.0, "must be in (0, 20] (calibrations: 0.1 to 2.2)");
    pub const KAPPA: Range = (0.0, 100.0, "must be in [0, 100] (calibrations: 0.1 to 5)");
    pub const MODULUS_RATIO: Range = (0.0, 10.0, "must be in [0, 10] (calibrations: 0 to 1)");
    pub const FRICTION: Range = (0.0, 10.0, "must be in [0, 10] (calibrations: 0.2 to 0.5)");
    pub const SIGMA_N0: Range = (1e-6, 1e5, "must be in (0, 1e5] MPa (calibrations: 600)");
    pub const LENGTH: Range = (
        1e-3,
        1e4,
        "must be in [1e-3, 1e4] mm (facets join particle centres 1 to 100 mm apart)",
    );
}

fn in_range(name: &'static str, v: f64, r: ranges::Range) -> Result<(), MaterialError> {
    check(name, v, v >= r.0 && v <= r.1, r.2)
}

/// [`in_range`] when `physical`; otherwise only the domain of the formulas: finite, and positive
/// (non-negative where the range starts at 0). The library's law constructors check the domain
/// only, so a law can be built in any consistent units (m, Pa, … — tested by the unit-scaling hard
/// case); scenes and parameter files, which are in N, mm and MPa, check the physical ranges.
fn rng(physical: bool, name: &'static str, v: f64, r: ranges::Range) -> Result<(), MaterialError> {
    if physical {
        in_range(name, v, r)
    } else if r.0 > 0.0 {
        check(
            name,
            v,
            v.is_finite() && v > 0.0,
            "must be finite and positive",
        )
    } else {
        check(
            name,
            v,
            v.is_finite() && v >= 0.0,
            "must be finite and non-negative",
        )
    }
}

fn from_toml<P: for<'de> Deserialize<'de>>(text: &str, what: &str) -> Result<P, MaterialError> {
    toml::from_str(text).map_err(|e| MaterialError::Invalid(format!("{what} parameters: {e}")))
}

/// Parameters of the talk's law (spec Law B, §3.3); the rows of the talk's table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TalkParams {
    /// Normal modulus $E_0$ (MPa); element modulus $E=E_0$ (one modulus for aggregate and matrix).
    #[serde(rename = "E0")]
    pub e0: f64,
    /// Shear–normal coupling α.
    pub alpha: f64,
    /// Tensile strength $\sigma_t$ (MPa).
    pub sigma_t: f64,
    /// Tensile fracture energy $G_t$ (N/mm).
    #[serde(rename = "G_t")]
    pub g_t: f64,
    /// Exponent $n_t$ of the ω-dependence of the tension–shear softening modulus.
    pub n_t: f64,
    /// Shear strength ratio $\sigma_s/\sigma_t$.
    pub sigma_s_over_sigma_t: f64,
    /// Shear fracture energy $G_s$ (N/mm).
    #[serde(rename = "G_s")]
    pub g_s: f64,
    /// Compressive yield stress $\sigma_{c0}$ (MPa, positive).
    pub sigma_c0: f64,
    /// Initial compressive hardening modulus ratio $H_{c0}/E_0$.
    #[serde(rename = "H_c0_over_E0")]
    pub h_c0_over_e0: f64,
    /// Deviatoric threshold $\kappa_{c1}$.
    pub kappa_c1: f64,
    /// Deviatoric damage parameter $\kappa_{c2}$.
    pub kappa_c2: f64,
    /// Exponent $n_c$ of the ω-dependence of the compressive shear softening.
    pub n_c: f64,
}

impl TalkParams {
    /// Names of the built-in sets (the columns of the talk's table).
    pub const BUILTIN_NAMES: [&'static str; 4] = [
        "unconfined_compression",
        "biaxial",
        "tensile_splitting",
        "three_point_bending",
    ];

    /// A built-in set by name.
    pub fn builtin(name: &str) -> Result<Self, MaterialError> {
        let mut rdr = csv::Reader::from_reader(TALK_CSV.as_bytes());
        let header = rdr
            .headers()
            .map_err(|e| MaterialError::Invalid(format!("embedded table: {e}")))?
            .clone();
        let col = header
            .iter()
            .position(|h| h == name)
            .filter(|_| Self::BUILTIN_NAMES.contains(&name))
            .ok_or_else(|| {
                MaterialError::Invalid(format!(
                    "params: unknown built-in talk parameter set `{name}` (expected one of {})",
                    Self::BUILTIN_NAMES.join(", ")
                ))
            })?;
        let mut table = toml::Table::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| MaterialError::Invalid(format!("embedded table: {e}")))?;
            let v: f64 = rec[col]
                .parse()
                .map_err(|_| MaterialError::Invalid(format!("embedded table: {}", &rec[0])))?;
            table.insert(rec[0].to_string(), toml::Value::Float(v));
        }
        let p: Self = toml::Value::Table(table)
            .try_into()
            .map_err(|e| MaterialError::Invalid(format!("embedded table: {e}")))?;
        p.validate()?;
        Ok(p)
    }

    /// Parse a TOML table of parameters (unknown keys are errors) and validate it.
    pub fn from_toml_str(text: &str) -> Result<Self, MaterialError> {
        let p: Self = from_toml(text, "talk")?;
        p.validate()?;
        Ok(p)
    }

    /// Check every parameter; the error names the first offending one. Besides the domain of the
    /// formulas, each parameter must lie in the physical range of any concrete ([`ranges`]).
    pub fn validate(&self) -> Result<(), MaterialError> {
        self.check_inputs(true)
    }

    /// The domain of the formulas only (finite, positive), in any consistent units; what the law
    /// constructors check (see [`validate`](Self::validate) for the physical ranges).
    pub fn validate_domain(&self) -> Result<(), MaterialError> {
        self.check_inputs(false)
    }

    fn check_inputs(&self, physical: bool) -> Result<(), MaterialError> {
        use ranges::*;
        rng(physical, "E0", self.e0, E0)?;
        check(
            "alpha",
            self.alpha,
            self.alpha > 0.0 && self.alpha <= 1.0,
            "must be in (0, 1]",
        )?;
        rng(physical, "sigma_t", self.sigma_t, SIGMA_T)?;
        rng(physical, "G_t", self.g_t, G_T)?;
        rng(physical, "n_t", self.n_t, EXPONENT)?;
        rng(
            physical,
            "sigma_s_over_sigma_t",
            self.sigma_s_over_sigma_t,
            SIGMA_S_OVER_SIGMA_T,
        )?;
        rng(physical, "G_s", self.g_s, G_S)?;
        rng(physical, "sigma_c0", self.sigma_c0, SIGMA_C0)?;
        check(
            "H_c0_over_E0",
            self.h_c0_over_e0,
            (0.0..1.0).contains(&self.h_c0_over_e0),
            "must be in [0, 1) (hardening slower than elastic loading)",
        )?;
        rng(physical, "kappa_c1", self.kappa_c1, KAPPA)?;
        rng(physical, "kappa_c2", self.kappa_c2, KAPPA)?;
        rng(physical, "n_c", self.n_c, EXPONENT)?;
        Ok(())
    }

    /// Shear strength $\sigma_s$ (MPa).
    pub fn sigma_s(&self) -> f64 {
        self.sigma_s_over_sigma_t * self.sigma_t
    }
    /// Tensile characteristic length $l_t=2E_0G_t/\sigma_t^2$ (mm).
    pub fn l_t(&self) -> f64 {
        2.0 * self.e0 * self.g_t / (self.sigma_t * self.sigma_t)
    }
    /// Shear characteristic length $l_s=2\alpha E_0G_s/\sigma_s^2$ (mm).
    pub fn l_s(&self) -> f64 {
        2.0 * self.alpha * self.e0 * self.g_s / (self.sigma_s() * self.sigma_s())
    }
    /// Initial compressive hardening modulus $H_{c0}$ (MPa).
    pub fn h_c0(&self) -> f64 {
        self.h_c0_over_e0 * self.e0
    }
}

/// Which volumetric strain the compressive normal branch reads (spec §3.3 compression, §13 item 8).
/// The kinematics always supplies the per-tet mean strain $\epsilon_V=(V-V_0)/(3V_0)$ (spec PROPOSAL,
/// so that the element stays a tetrahedron); the law rescales it. Intended scene key (`[material]`):
/// `volumetric_strain = "relative" | "per_tet_mean"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumetricStrain {
    /// $\epsilon_V=(V-V_0)/V_0$, three times the per-tet mean: the definition the talk's code used
    /// (LDPMLab's, without the 1/3) and with which the talk's $\kappa_{c1},\kappa_{c2}$ were
    /// calibrated. Default, because every built-in talk parameter set comes from that calibration.
    #[default]
    Relative,
    /// $\epsilon_V=(V-V_0)/(3V_0)$, the per-tet mean strain (Chrono's and Law A's definition).
    PerTetMean,
}

impl VolumetricStrain {
    /// Factor from the per-tet mean strain to this convention.
    #[inline]
    pub fn factor(self) -> f64 {
        match self {
            VolumetricStrain::Relative => 3.0,
            VolumetricStrain::PerTetMean => 1.0,
        }
    }
}

/// When a facet on its limit path may leave it for its unloading–reloading branch (spec §4.3).
///
/// `Commit` is the talk's adaptive path switch: the flag is frozen during the iterations and the
/// limit path is evaluated holonomically, so a facet whose strain falls inside an increment climbs
/// back up its softening curve ("heals") until the converged point switches it. `Iterations` lets
/// such a facet unload inside the iterations: below its committed anchor $x^c$ it is evaluated on
/// the unloading–reloading branch that the commit would give it (the same anchor, the transition
/// curve of [`crate::material::transition`]), at and above $x^c$ on the limit curve. The two pieces
/// join with the same value and slope at $x^c$ — the transition curve ends at its intersection
/// $x_{int}=x^c$ with the limit curve's slope $E_{int}$ — so the stress stays $C^1$ in the strain, and
/// the converged state is the one the commit keeps. It removes the healing equilibria that
/// dissipation-controlled path following can otherwise converge to (docs/hard-cases.md). A
/// deviation from the talk, selectable; the default stays the talk's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitUnloading {
    /// Only at converged points (the talk's rule, §4.3).
    #[default]
    Commit,
    /// Inside the iterations too (irreversible within an increment).
    Iterations,
}

/// Options of the talk's law that are not material parameters (spec §4.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TalkOptions {
    /// Width β of the transition curve as a fraction of the stress at the intersection (default 0.1;
    /// 0 gives the kinked law without transition).
    pub transition_width: f64,
    /// Volumetric-strain convention of the compression branch (default: the calibration's).
    #[serde(default)]
    pub volumetric_strain: VolumetricStrain,
    /// When a limit-path facet may unload (default: at converged points, the talk's rule).
    #[serde(default)]
    pub limit_unloading: LimitUnloading,
    /// Snap-back guard factor χ in (0, 1) (default 0.99): facets with $l_e\ge\chi l_t$ (or
    /// $\chi l_s$) soften with $2E/(1/\chi-1)$ and a strength lowered to keep $G$
    /// ([`crate::material::regularize`]).
    #[serde(default = "default_chi")]
    pub snap_back_chi: f64,
}

fn default_chi() -> f64 {
    super::regularize::SNAP_BACK_CHI
}

impl Default for TalkOptions {
    fn default() -> Self {
        Self {
            transition_width: 0.1,
            volumetric_strain: VolumetricStrain::default(),
            limit_unloading: LimitUnloading::default(),
            snap_back_chi: default_chi(),
        }
    }
}

impl TalkOptions {
    pub fn validate(&self) -> Result<(), MaterialError> {
        check(
            "transition_width",
            self.transition_width,
            (0.0..1.0).contains(&self.transition_width),
            "must be in [0, 1)",
        )?;
        check(
            "snap_back_chi",
            self.snap_back_chi,
            self.snap_back_chi > 0.0 && self.snap_back_chi < 1.0,
            "must be in (0, 1): the guard's softening modulus 2E/(1/chi - 1) is finite and positive only there",
        )
    }
}

/// Parameters of Cusatis et al. 2011 (spec Law A, §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CusatisParams {
    /// Normal modulus $E_0$ (MPa).
    #[serde(rename = "E0")]
    pub e0: f64,
    /// Shear–normal coupling α.
    pub alpha: f64,
    /// Tensile strength $\sigma_t$ (MPa).
    pub sigma_t: f64,
    /// Tensile characteristic length $l_t=2E_0G_t/\sigma_t^2$ (mm).
    pub l_t: f64,
    /// Shear strength ratio $r_{st}=\sigma_s/\sigma_t$.
    pub sigma_s_over_sigma_t: f64,
    /// Softening exponent $n_t$.
    pub n_t: f64,
    /// Compressive yield stress $\sigma_{c0}$ (MPa).
    pub sigma_c0: f64,
    /// Initial hardening modulus ratio $H_{c0}/E_0$.
    #[serde(rename = "H_c0_over_E0")]
    pub h_c0_over_e0: f64,
    /// Final hardening modulus ratio $H_{c1}/E_0$.
    #[serde(rename = "H_c1_over_E0")]
    pub h_c1_over_e0: f64,
    /// Transitional strain ratio $\kappa_{c0}$ ($\epsilon_{c1}=\kappa_{c0}\epsilon_{c0}$).
    pub kappa_c0: f64,
    /// Deviatoric threshold $\kappa_{c1}$.
    pub kappa_c1: f64,
    /// Deviatoric damage parameter $\kappa_{c2}$.
    pub kappa_c2: f64,
    /// Volumetric strain parameter $\kappa_{c3}$ ($\epsilon_{V0}=\kappa_{c3}\epsilon_{c0}$).
    pub kappa_c3: f64,
    /// Initial friction coefficient $\mu_0$.
    pub mu_0: f64,
    /// Asymptotic friction coefficient $\mu_\infty$.
    pub mu_inf: f64,
    /// Transitional normal stress $\sigma_{N0}$ (MPa).
    #[serde(rename = "sigma_N0")]
    pub sigma_n0: f64,
    /// Densification ratio $E_d/E_0$.
    #[serde(rename = "E_d_over_E0")]
    pub e_d_over_e0: f64,
    /// Volumetric–deviatoric coupling β.
    pub beta: f64,
    /// Tensile unloading parameter $k_t$.
    pub k_t: f64,
    /// Shear softening ratio $r_s$ ($H_s=r_sE_0$).
    pub r_s: f64,
    /// What the snap-back guard does to $\sigma_s$ (an option, not a material parameter; default: the
    /// reference's [`GuardShear::Unscaled`]).
    #[serde(default)]
    pub guard_shear: GuardShear,
}

/// Shear strength of Law A in elements with $l_e\ge\chi l_t$, where the snap-back guard scales $\sigma_t$
/// by $\sqrt{\chi l_t/l_e}$ (spec §3.2; see [`Cusatis2011`](super::Cusatis2011)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GuardShear {
    /// $\sigma_s=r_{st}\sigma_t$ with the unscaled $\sigma_t$, as the reference VUMAT and jax-ldpm: the
    /// tension boundary runs from $(\sigma_t\sqrt{\chi l_t/l_e},0)$ to $(0,\sigma_s)$.
    #[default]
    Unscaled,
    /// $\sigma_s$ scaled by the same $\sqrt{\chi l_t/l_e}$, in the tension boundary and in the compressive
    /// shear strength: the boundary keeps its shape and the energy dissipated at every ω is that of an
    /// element of length $\chi l_t$ (with the reference's choice, shear-dominated modes dissipate in
    /// proportion to $l_e$ in these elements).
    Scaled,
}

impl CusatisParams {
    /// Names of the built-in sets.
    pub const BUILTIN_NAMES: [&'static str; 2] = ["chrono_benchmark", "chrono_demo"];

    /// A built-in set by name.
    pub fn builtin(name: &str) -> Result<Self, MaterialError> {
        let base = Self {
            e0: 60273.0,
            alpha: 0.25,
            sigma_t: 3.44,
            l_t: 500.0,
            sigma_s_over_sigma_t: 2.6,
            n_t: 0.4,
            sigma_c0: 150.0,
            h_c0_over_e0: 0.4,
            h_c1_over_e0: 0.1,
            kappa_c0: 4.0,
            kappa_c1: 1.0,
            kappa_c2: 5.0,
            kappa_c3: 0.1,
            mu_0: 0.4,
            mu_inf: 0.0,
            sigma_n0: 600.0,
            e_d_over_e0: 1.0,
            beta: 0.0,
            k_t: 0.0,
            r_s: 0.0,
            guard_shear: GuardShear::Unscaled,
        };
        match name {
            "chrono_benchmark" => Ok(base),
            "chrono_demo" => Ok(Self {
                e0: 30000.0,
                alpha: 0.2,
                sigma_t: 3.0,
                l_t: 250.0,
                sigma_s_over_sigma_t: 2.5,
                n_t: 0.2,
                sigma_c0: 120.0,
                h_c0_over_e0: 9900.0 / 30000.0,
                h_c1_over_e0: 3000.0 / 30000.0,
                kappa_c0: 3.0,
                kappa_c1: 0.5,
                kappa_c2: 5.0,
                kappa_c3: 0.1,
                ..base
            }),
            other => Err(MaterialError::Invalid(format!(
                "params: unknown built-in cusatis2011 parameter set `{other}` (expected one of {})",
                Self::BUILTIN_NAMES.join(", ")
            ))),
        }
    }

    /// Parse a TOML table of parameters (unknown keys are errors) and validate it.
    pub fn from_toml_str(text: &str) -> Result<Self, MaterialError> {
        let p: Self = from_toml(text, "cusatis2011")?;
        p.validate()?;
        Ok(p)
    }

    /// Check every parameter; the error names the first offending one. Besides the domain of the
    /// formulas, each parameter must lie in the physical range of any concrete ([`ranges`]).
    pub fn validate(&self) -> Result<(), MaterialError> {
        self.check_inputs(true)
    }

    /// The domain of the formulas only (finite, positive), in any consistent units; what the law
    /// constructors check (see [`validate`](Self::validate) for the physical ranges).
    pub fn validate_domain(&self) -> Result<(), MaterialError> {
        self.check_inputs(false)
    }

    fn check_inputs(&self, physical: bool) -> Result<(), MaterialError> {
        use ranges::*;
        rng(physical, "E0", self.e0, E0)?;
        check(
            "alpha",
            self.alpha,
            self.alpha > 0.0 && self.alpha <= 1.0,
            "must be in (0, 1]",
        )?;
        rng(physical, "sigma_t", self.sigma_t, SIGMA_T)?;
        rng(physical, "l_t", self.l_t, L_T)?;
        rng(
            physical,
            "sigma_s_over_sigma_t",
            self.sigma_s_over_sigma_t,
            SIGMA_S_OVER_SIGMA_T,
        )?;
        rng(physical, "n_t", self.n_t, EXPONENT)?;
        rng(physical, "sigma_c0", self.sigma_c0, SIGMA_C0)?;
        rng(physical, "H_c0_over_E0", self.h_c0_over_e0, MODULUS_RATIO)?;
        rng(physical, "H_c1_over_E0", self.h_c1_over_e0, MODULUS_RATIO)?;
        check(
            "kappa_c0",
            self.kappa_c0,
            (1.0..=KAPPA.1).contains(&self.kappa_c0),
            "must be in [1, 100]",
        )?;
        rng(physical, "kappa_c1", self.kappa_c1, KAPPA)?;
        rng(physical, "kappa_c2", self.kappa_c2, KAPPA)?;
        check(
            "kappa_c3",
            self.kappa_c3,
            self.kappa_c3 > 0.0 && self.kappa_c3 <= KAPPA.1,
            "must be in (0, 100]",
        )?;
        rng(physical, "mu_0", self.mu_0, FRICTION)?;
        check(
            "mu_inf",
            self.mu_inf,
            self.mu_inf >= 0.0 && self.mu_inf <= self.mu_0,
            "must be in [0, mu_0]",
        )?;
        rng(physical, "sigma_N0", self.sigma_n0, SIGMA_N0)?;
        check(
            "E_d_over_E0",
            self.e_d_over_e0,
            self.e_d_over_e0 > 0.0 && self.e_d_over_e0 <= MODULUS_RATIO.1,
            "must be in (0, 10]",
        )?;
        check(
            "beta",
            self.beta,
            (0.0..=1.0).contains(&self.beta),
            "must be in [0, 1]",
        )?;
        check(
            "k_t",
            self.k_t,
            (0.0..=1.0).contains(&self.k_t),
            "must be in [0, 1]",
        )?;
        rng(physical, "r_s", self.r_s, MODULUS_RATIO)?;
        Ok(())
    }

    /// Shear strength $\sigma_s$ (MPa).
    pub fn sigma_s(&self) -> f64 {
        self.sigma_s_over_sigma_t * self.sigma_t
    }
    /// Tensile fracture energy $G_t=l_t\sigma_t^2/(2E_0)$ (N/mm).
    pub fn g_t(&self) -> f64 {
        self.l_t * self.sigma_t * self.sigma_t / (2.0 * self.e0)
    }
}

/// Parameters of the elastic law (spec §3.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticParams {
    #[serde(rename = "E0")]
    pub e0: f64,
    pub alpha: f64,
}

impl ElasticParams {
    /// The elastic constants of any built-in set (talk or Cusatis 2011).
    pub fn builtin(name: &str) -> Result<Self, MaterialError> {
        if let Ok(p) = TalkParams::builtin(name) {
            return Ok(Self {
                e0: p.e0,
                alpha: p.alpha,
            });
        }
        if let Ok(p) = CusatisParams::builtin(name) {
            return Ok(Self {
                e0: p.e0,
                alpha: p.alpha,
            });
        }
        Err(MaterialError::Invalid(format!(
            "params: unknown built-in parameter set `{name}` (expected one of {}, {})",
            TalkParams::BUILTIN_NAMES.join(", "),
            CusatisParams::BUILTIN_NAMES.join(", ")
        )))
    }

    /// Parse a TOML table `E0 = …, alpha = …` and validate it.
    pub fn from_toml_str(text: &str) -> Result<Self, MaterialError> {
        let p: Self = from_toml(text, "elastic")?;
        p.validate()?;
        Ok(p)
    }

    /// The physical range of [`ranges::E0`] and α in (0, 1].
    pub fn validate(&self) -> Result<(), MaterialError> {
        self.check_inputs(true)
    }

    /// The domain of the formulas only (finite, positive), in any consistent units; what the law
    /// constructors check (see [`validate`](Self::validate) for the physical ranges).
    pub fn validate_domain(&self) -> Result<(), MaterialError> {
        self.check_inputs(false)
    }

    fn check_inputs(&self, physical: bool) -> Result<(), MaterialError> {
        rng(physical, "E0", self.e0, ranges::E0)?;
        check(
            "alpha",
            self.alpha,
            self.alpha > 0.0 && self.alpha <= 1.0,
            "must be in (0, 1]",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_talk_sets_match_the_table() {
        let p = TalkParams::builtin("three_point_bending").unwrap();
        assert_eq!(
            (p.e0, p.alpha, p.sigma_t, p.g_t, p.n_t),
            (57180.0, 0.25, 2.62, 0.0272, 0.2)
        );
        assert_eq!((p.sigma_c0, p.h_c0_over_e0, p.n_c), (120.0, 0.4, 1.0));
        // derived values of spec §8.1 (rounded there to 3 significant digits)
        assert!((p.sigma_s() - 8.58).abs() < 0.005);
        assert!((p.l_t() - 453.0).abs() < 0.5);
        assert!((p.l_s() - 272.0).abs() < 0.5);
        let b = TalkParams::builtin("biaxial").unwrap();
        assert!((b.l_t() - 11.1).abs() < 0.05);
        let u = TalkParams::builtin("unconfined_compression").unwrap();
        assert!((u.l_s() - 10.6).abs() < 0.05);
        assert!(TalkParams::builtin("calibrated_in_talk").is_err());
        assert!(
            TalkParams::builtin("nope")
                .unwrap_err()
                .to_string()
                .contains("nope")
        );
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut p = TalkParams::builtin("biaxial").unwrap();
        p.alpha = 1.5;
        match p.validate() {
            Err(MaterialError::BadParameter { name, .. }) => assert_eq!(name, "alpha"),
            other => panic!("{other:?}"),
        }
        let e = TalkParams::from_toml_str("E0 = 1.0\nalpha = 0.2\nsigma_tt = 1.0").unwrap_err();
        assert!(e.to_string().contains("sigma_tt"), "{e}");
        let c = CusatisParams::builtin("chrono_benchmark").unwrap();
        assert!((c.g_t() - 0.0491).abs() < 1e-4);
        assert!((c.sigma_s() - 8.944).abs() < 1e-3);
        c.validate().unwrap();
        CusatisParams::builtin("chrono_demo")
            .unwrap()
            .validate()
            .unwrap();
    }
}
