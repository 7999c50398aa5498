//! The tables of a scene that make it a whole experiment: `[experiment]`, `[[supports]]`,
//! `[[platens]]`, `[loading]`, `[solver]` and `[output]` (see [`super`] for an example).
//!
//! Every table rejects unknown keys; ranges are checked by the tables' `check` methods and
//! [`check_loading`] (the scene adds the checks that need the specimen, [`super::Scene`]), which
//! name the table and key of the first bad value.
//!
//! **Ranges.** Every numeric key has a range derived from what the code does with it:
//!
//! | key | range | why |
//! |---|---|---|
//! | `tolerance`, `correction_tolerance`, `krylov_tolerance` | [1e-14, 1) | relative to the load and to the step; below ~100 ulps of f64 (ε = 2.2e-16) the rounding of the facet-force sums reaches the tolerance and Newton cannot meet it; ≥ 1 would accept an unchecked predictor |
//! | `max_iterations` | 1 … [`MAX_ITERATIONS`] | full Newton converges in < 10 iterations, modified Newton in tens; beyond, every failing increment costs this many factorizations before a cut-back |
//! | `krylov_max_iterations` | 1 … [`MAX_KRYLOV_ITERATIONS`] | also the GMRES restart length: the flexible GMRES keeps about 2 (m + 1) vectors of the unknowns |
//! | `max_increments` | 1 … [`MAX_INCREMENTS`] | one `response.csv` row and one step-size decision each; the shipped scenes need < 2000 |
//! | `threads` | 1 … [`MAX_THREADS`] | results do not depend on it; rayon starts one thread (with its stack) per unit |
//! | `initial_step` | [1e-6, 1] of the target | below, reaching the target needs more than [`MAX_INCREMENTS`] / `max_step_ratio` increments |
//! | `max_step_ratio` | [1, 1e4] | 10⁴ × a first step of ≥ 1e-4 of the target spans the whole run: larger ratios limit nothing |
//! | `load_drop` | [0, 1) | a fraction of the peak load |
//! | `velocity` | (0, [`MAX_VELOCITY`]] mm/s | above the P-wave speed of any concrete (√(E/ρ) ≈ 4–5 km/s) the loading is an impact, not a test; the slow end is bounded by the step estimate (`[limits] max_explicit_steps`) |
//! | `duration` | > 0 s | the velocity it implies (target / duration) must meet the `velocity` range; the step estimate bounds it above |
//! | `damping` | [0, 2/Δt] 1/s | checked by the run once Δt is known: above 2/Δt the factor 1 − ζΔt/2 of the central difference turns negative |
//! | `mass_scaling` | [1, [`MAX_MASS_SCALING`]] | the limiting cells' masses grow as m²: at 100 they weigh 10⁴ times their mass and their inertia, not the material, sets the response |
//! | `safety` | (0, 1] | a fraction of the stable step; small values are bounded by the step estimate |
//! | `density` | [1e-10, 2.5e-8] t/mm³ | 0.1 to 25 g/cm³: lighter than any foam concrete to denser than any solid |
//! | `ramp_steps` | ≤ `[limits] max_explicit_steps` | steps of the velocity ramp, counted in the step estimate |
//! | `newmark_gamma` | [0.5, 1] (implicit) | with β = (γ + ½)²/4 the Newmark rule is unconditionally stable for γ ≥ ½; beyond 1 its first-order damping swamps the response |
//! | forces, displacements, `control.scale`, `ratio`, `stress_per_load`, `strain_per_control` | nonzero, magnitude in [1e-100, 1e100] | scales of the load pattern and of the columns: λ and the squared norms of the arc-length constraint (|q̂|² summed over up to 10⁹ DOFs) stay normal f64 |
//! | `target`, `cycles` | magnitude in [1e-12, 1] × `control.scale` × the specimen's largest dimension | checked by the scene: a control displacement beyond the specimen's size is outside the small-displacement kinematics, one below 10⁻¹² of it below the rounding of the coordinates |
//! | `explicit_every` | ≥ 1 | a row every N steps |
//! | `vtu_every`, `checkpoint_every` | ≥ 0 (0 = none) | cadences; any value is safe |
//! | `checkpoint_seconds` | > 0, finite | checked once per increment or row, so a small value costs one checkpoint per increment at most |

use crate::boundary::{Dof, Region, Tie};
use serde::{Deserialize, Serialize};

/// `[experiment]`: a preset that derives supports, platens and loading from the specimen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentTable {
    pub preset: Preset,
    /// Target of the control displacement, mm (default per preset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Compression presets: `"bonded"` (default) or `"sliding"` (normal-only ties) platens.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platens: Option<PlatenKind>,
    /// Biaxial: the stress ratio `[σ1, σ2]` (x and y; negative = compression), default `[-1, 0]`.
    #[serde(
        default,
        deserialize_with = "crate::io::fixed::exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub ratio: Option<[f64; 2]>,
    /// Unloading–reloading: control values visited in turn after `target`, mm (static steppers).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cycles: Vec<f64>,
}

/// The four experiments of the talk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    ThreePointBending,
    UnconfinedCompression,
    Biaxial,
    TensileSplitting,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::ThreePointBending => "three_point_bending",
            Preset::UnconfinedCompression => "unconfined_compression",
            Preset::Biaxial => "biaxial",
            Preset::TensileSplitting => "tensile_splitting",
        }
    }
}

/// Platen friction of the compression presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlatenKind {
    Bonded,
    Sliding,
}

/// `[[supports]]`: DOFs of a node set held at zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportTable {
    pub name: String,
    pub region: Region,
    pub fix: Vec<Dof>,
}

/// `[[platens]]`: a rigid platen (master node) tied to a node set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatenTable {
    pub name: String,
    pub region: Region,
    pub tie: Tie,
    /// Axis of the platen normal (needed by `tie = "normal"`; default: the region's face axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<crate::boundary::Axis>,
    /// Master position (default: centroid of the tied nodes).
    #[serde(
        default,
        deserialize_with = "crate::io::fixed::exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub master: Option<[f64; 3]>,
    /// Master DOFs held at zero (those no tie reaches are held anyway).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fix: Vec<Dof>,
}

/// A force $\lambda\cdot$`value` (N) on a DOF of a platen master.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceTable {
    pub platen: String,
    pub dof: Dof,
    pub value: f64,
}

/// A prescribed displacement $\lambda\cdot$`value` (mm) on a DOF of a node set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplacementTable {
    pub name: String,
    pub region: Region,
    pub dof: Dof,
    pub value: f64,
}

/// What the control displacement measures: a platen DOF, the mean displacement of a node set, or
/// the crack-mouth opening (`measure = "cmod"`, from `[loading.cmod]`); times `scale`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlTable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platen: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<Region>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measure: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<Dof>,
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}
fn is_one(x: &f64) -> bool {
    *x == 1.0
}

/// Crack-mouth opening: mean displacement `dof` of `b` minus that of `a`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmodTable {
    pub a: Region,
    pub b: Region,
    pub dof: Dof,
}

/// `[loading]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingTable {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub forces: Vec<ForceTable>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub displacements: Vec<DisplacementTable>,
    pub control: ControlTable,
    /// Control target, mm.
    pub target: f64,
    /// Unloading–reloading: control values visited after `target`, in order (each reversal changes
    /// the direction of loading).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cycles: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cmod: Option<CmodTable>,
    /// Nominal stress = load × `stress_per_load` (1/mm²), nominal strain = control ×
    /// `strain_per_control` (1/mm), columns of `response.csv` when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress_per_load: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain_per_control: Option<f64>,
    /// Which curve `response.png` shows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plot: Option<PlotKind>,
}

/// The curve an experiment is read by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// Load against control displacement (and against CMOD where defined).
    LoadDisplacement,
    /// Nominal stress against nominal strain.
    StressStrain,
    /// Nominal stress against control displacement.
    StressDisplacement,
}

/// Steppers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepperName {
    #[default]
    ArcLength,
    Displacement,
    Explicit,
    /// Implicit dynamics (Newmark) on the static machinery, [`crate::solve::implicit`].
    Implicit,
}

impl StepperName {
    pub fn name(self) -> &'static str {
        match self {
            StepperName::ArcLength => "arc_length",
            StepperName::Displacement => "displacement",
            StepperName::Explicit => "explicit",
            StepperName::Implicit => "implicit",
        }
    }
}

/// Jacobian backends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianName {
    Fd,
    Ad,
    ColoredAd,
    #[default]
    ElementAd,
}

/// Element-AD modes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementModeName {
    /// Law-level tangent $B^TD_tB$ (exact while kinematics are linear; the default).
    #[default]
    Law,
    /// 24-direction AD of the tet kernel (the check).
    Tet,
}

/// Column colorings of `colored_ad`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColoringName {
    /// The talk's greedy largest-first.
    #[default]
    LargestFirst,
    /// DSATUR on node blocks + tabu (reaches the lower bound on the meshes measured).
    Best,
}

/// Dual numbers of `ad` and `colored_ad` (`[solver] duals`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DualsName {
    /// `DualSVec64<K>`: derivatives on the stack (the default).
    #[default]
    Static,
    /// Every operation on heap-allocated `DualDVec64` (the ablation's slow arm).
    Dynamic,
}

/// How the residual's tet loop reads element data (`[solver] element_access`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementAccessName {
    /// Borrowed views (the default).
    #[default]
    Views,
    /// Fresh heap copies of each element sub-slice (the ablation's slow arm).
    Copies,
}

/// Linear solvers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearName {
    #[default]
    FaerLu,
    DenseLu,
}

/// Fill-reducing orderings of the sparse LU. Default: nested dissection (with the multifrontal LU
/// 3.6× less factorization time than COLAMD with faer's LU on `three_point_bending_small`, same
/// response); COLAMD stays selectable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrderingName {
    Colamd,
    Amd,
    #[default]
    NestedDissection,
}

/// Variants of the sparse LU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LuKindName {
    /// faer's choice (simplicial or supernodal, partial pivoting).
    Auto,
    Simplicial,
    Supernodal,
    /// Multifrontal LU with pivoting inside supernodes (for symmetric orderings; the default,
    /// with faer's partial-pivoting LU as the fallback of an unstable factorization).
    #[default]
    Multifrontal,
}

/// Tangent policies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentName {
    #[default]
    Full,
    Modified,
    /// GMRES on the exact tangent preconditioned by a lagged factorization.
    Krylov,
}

/// Precision of the stored LU factors (`[solver] factor_precision`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FactorPrecisionName {
    /// `f64` factors: the direct solves are exact to double-precision round-off.
    #[default]
    Double,
    /// `f32` factors, a preconditioner only (`tangent = "krylov"`): half the memory traffic per
    /// solve and single-precision dense kernels in the factorization; GMRES on the exact
    /// tangent restores double precision.
    Single,
}

/// When the Krylov tangent policy replaces its lagged factors (`[solver] krylov_refactor`; see
/// [`crate::solve::KrylovRefactor`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KrylovRefactorName {
    /// GMRES iterations against `krylov_max_iterations`.
    #[default]
    Iterations,
    /// Excess GMRES iterations against the factorization's flops (multifrontal LU).
    Cost,
}

/// Sign rules of the arc-length predictor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SignRuleName {
    /// The talk's collaborative criterion with the secant confirmation (default).
    #[default]
    CollaborativeSecant,
    /// The talk's rule as written.
    Collaborative,
    Determinant,
    Secant,
}

/// Path constraint of the arc-length (`[solver] path_constraint`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathConstraintName {
    /// All-DOF cylindrical constraint (default).
    #[default]
    Displacement,
    /// Dissipated energy with automatic switching from and back to the displacement constraint.
    Dissipation,
    /// The crack-mouth opening of `[loading.cmod]` (mean displacement of node set `b` minus that of
    /// `a`) advances by the arc length: the local constraint.
    Cmod,
}

/// Path-switch options (spec §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PathSwitchName {
    A,
    #[default]
    B,
}

/// `[solver]`; every key has a default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverTable {
    #[serde(default)]
    pub stepper: StepperName,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jacobian: Option<JacobianName>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_mode: Option<ElementModeName>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coloring: Option<ColoringName>,
    /// `ad` / `colored_ad`: static (default) or dynamic dual numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duals: Option<DualsName>,
    /// Views (default) or copies of element data in the residual.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_access: Option<ElementAccessName>,
    /// `faer_lu`: reuse the symbolic analysis across factorizations (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symbolic_reuse: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<LinearName>,
    /// Fill-reducing ordering of `faer_lu` (default nested_dissection).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ordering: Option<OrderingName>,
    /// Variant of `faer_lu` (default multifrontal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lu: Option<LuKindName>,
    /// Threads of the numeric factorization, of the facet loops (residual, explicit passes), and
    /// of the Krylov policy's tangent products and multifrontal solves (two subtrees at once);
    /// the results do not depend on it. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangent: Option<TangentName>,
    /// `tangent = "krylov"`: GMRES iterations before a refactorization, also the restart length
    /// (default 10; 30 with `krylov_refactor = "cost"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub krylov_max_iterations: Option<usize>,
    /// `tangent = "krylov"` with the multifrontal LU: precision of the lagged factors that
    /// precondition GMRES (default double).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor_precision: Option<FactorPrecisionName>,
    /// `tangent = "krylov"`: relative residual of each linear solve (default 1e-4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub krylov_tolerance: Option<f64>,
    /// `tangent = "krylov"`: the refactorization rule (default `"iterations"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub krylov_refactor: Option<KrylovRefactorName>,
    /// Relative residual tolerance $\eta_R$ (spec §5.6), default 1e-4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Relative correction tolerance $\eta_u$, default 1e-4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correction_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// First increment as a fraction of the control target (elastic estimate), default 0.02.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_step: Option<f64>,
    /// Largest step over the first one, default 8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step_ratio: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_increments: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sign_rule: Option<SignRuleName>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_switch: Option<PathSwitchName>,
    /// Arc-length path constraint (default displacement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_constraint: Option<PathConstraintName>,
    /// Stop when the load falls to this fraction of the peak after the peak.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_drop: Option<f64>,
    /// Explicit: velocity of the control displacement, mm/s (default: reach the target in the
    /// time `duration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<f64>,
    /// Explicit: loading time to the target, s, when `velocity` is not given (default 0.01 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Explicit: mass-proportional damping ζ of C = ζM, 1/s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Explicit: mass scaling to reach this multiple of the stable step (≥ 1; default 1 = none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_scaling: Option<f64>,
    /// Explicit: safety factor on the stable step, default 0.8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<f64>,
    /// Explicit: density, t/mm³ (default 2.4e-9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Explicit: steps of the velocity ramp, default 500.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_steps: Option<usize>,
    /// Implicit: Newmark γ in [0.5, 1] with β = (γ + 1/2)²/4 (default 0.5, the trapezoidal rule;
    /// above 0.5 dissipative in the high frequencies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub newmark_gamma: Option<f64>,
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputTable {
    /// A VTU snapshot every N converged increments (explicit: output rows); 0 = none.
    #[serde(default = "default_vtu_every")]
    pub vtu_every: usize,
    /// Write VTU arrays as ASCII (default: base64).
    #[serde(default)]
    pub vtu_ascii: bool,
    /// Write `response.png` / `response.svg`.
    #[serde(default = "yes")]
    pub plot: bool,
    /// Explicit: one `response.csv` row every N steps (default: about 400 rows per run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explicit_every: Option<usize>,
    /// A checkpoint every N converged increments (explicit: output rows); 0 = none by count
    /// (default `run::checkpoint::DEFAULT_EVERY`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<usize>,
    /// A checkpoint at least every this many wall seconds (default
    /// `run::checkpoint::DEFAULT_SECONDS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_seconds: Option<f64>,
}

fn default_vtu_every() -> usize {
    10
}
fn yes() -> bool {
    true
}

impl Default for OutputTable {
    fn default() -> Self {
        Self {
            vtu_every: default_vtu_every(),
            vtu_ascii: false,
            plot: true,
            explicit_every: None,
            checkpoint_every: None,
            checkpoint_seconds: None,
        }
    }
}

/// A bad value in a run table: (table, key, reason).
pub type KeyProblem = (&'static str, String, String);

/// Largest `[solver] max_iterations` (see the module docs for every bound).
pub const MAX_ITERATIONS: usize = 1000;
/// Largest `[solver] krylov_max_iterations`.
pub const MAX_KRYLOV_ITERATIONS: usize = 1000;
/// Largest `[solver] max_increments`.
pub const MAX_INCREMENTS: usize = 1_000_000;
/// Largest `[solver] threads`.
pub const MAX_THREADS: usize = 1024;
/// Largest explicit control velocity, mm/s.
pub const MAX_VELOCITY: f64 = 1e7;
/// Largest `[solver] mass_scaling`.
pub const MAX_MASS_SCALING: f64 = 100.0;
/// Smallest relative tolerance.
pub const MIN_TOLERANCE: f64 = 1e-14;
/// Magnitude range of pattern scales (forces, displacements, control scale, ratios, column factors).
pub const SCALE_RANGE: (f64, f64) = (1e-100, 1e100);

/// A number for messages: plain between 1e-4 and 1e7, otherwise in exponent form (never the
/// 309 digits of 1e308).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `v` in `[lo, hi]` (and finite); `what` ends the reason (units, meaning).
fn within(
    table: &'static str,
    key: &str,
    v: Option<f64>,
    lo: f64,
    hi: f64,
    what: &str,
) -> Result<(), KeyProblem> {
    match v {
        Some(x) if !(x.is_finite() && x >= lo && x <= hi) => Err((
            table,
            key.into(),
            format!("{} must be in [{}, {}]{what}", num(x), num(lo), num(hi)),
        )),
        _ => Ok(()),
    }
}

/// A count in `1..=hi`.
fn count_at_most(
    table: &'static str,
    key: &str,
    v: Option<usize>,
    hi: usize,
    what: &str,
) -> Result<(), KeyProblem> {
    count(table, key, v)?;
    match v {
        Some(n) if n > hi => Err((table, key.into(), format!("{n} must be at most {hi}{what}"))),
        _ => Ok(()),
    }
}

/// A nonzero scale whose magnitude is in [`SCALE_RANGE`].
pub(crate) fn scale(table: &'static str, key: &str, x: f64) -> Result<(), KeyProblem> {
    let (lo, hi) = SCALE_RANGE;
    if x.is_finite() && x.abs() >= lo && x.abs() <= hi {
        Ok(())
    } else {
        Err((
            table,
            key.into(),
            format!(
                "{} must be finite and nonzero with magnitude in [{lo:e}, {hi:e}] (a scale of \
                 the load pattern or of a column: beyond, λ or the squared norms leave f64's range)",
                num(x)
            ),
        ))
    }
}

fn positive(table: &'static str, key: &str, v: Option<f64>) -> Result<(), KeyProblem> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err((
            table,
            key.into(),
            format!("{} must be finite and > 0", num(x)),
        )),
        _ => Ok(()),
    }
}

fn count(table: &'static str, key: &str, v: Option<usize>) -> Result<(), KeyProblem> {
    match v {
        Some(0) => Err((table, key.into(), "must be ≥ 1".into())),
        _ => Ok(()),
    }
}

impl SolverTable {
    /// Range checks (types are checked by the parser).
    pub fn check(&self) -> Result<(), KeyProblem> {
        const T: &str = "solver";
        for (k, v) in [
            ("tolerance", self.tolerance),
            ("correction_tolerance", self.correction_tolerance),
            ("krylov_tolerance", self.krylov_tolerance),
        ] {
            if let Some(t) = v
                && !(MIN_TOLERANCE..1.0).contains(&t)
            {
                return Err((
                    T,
                    k.into(),
                    format!(
                        "{} must be in [{MIN_TOLERANCE:e}, 1) (a relative tolerance: below, the \
                         rounding of the force sums reaches it)",
                        num(t)
                    ),
                ));
            }
        }
        count_at_most(
            T,
            "max_iterations",
            self.max_iterations,
            MAX_ITERATIONS,
            " (Newton iterations per attempt)",
        )?;
        count_at_most(
            T,
            "max_increments",
            self.max_increments,
            MAX_INCREMENTS,
            " (one response.csv row each)",
        )?;
        count_at_most(
            T,
            "threads",
            self.threads,
            MAX_THREADS,
            " (results do not depend on it)",
        )?;
        count_at_most(
            T,
            "krylov_max_iterations",
            self.krylov_max_iterations,
            MAX_KRYLOV_ITERATIONS,
            " (also the GMRES restart length: its basis holds that many vectors)",
        )?;
        if self.tangent != Some(TangentName::Krylov) {
            let given = [
                (
                    "krylov_max_iterations",
                    self.krylov_max_iterations.is_some(),
                ),
                ("krylov_tolerance", self.krylov_tolerance.is_some()),
                ("krylov_refactor", self.krylov_refactor.is_some()),
            ];
            if let Some((k, _)) = given.iter().find(|(_, set)| *set) {
                return Err((
                    T,
                    (*k).into(),
                    "applies only to tangent = \"krylov\"".into(),
                ));
            }
        }
        if self.factor_precision == Some(FactorPrecisionName::Single) {
            if self.tangent != Some(TangentName::Krylov) {
                return Err((
                    T,
                    "factor_precision".into(),
                    "\"single\" applies only to tangent = \"krylov\" (single-precision factors \
                     are a preconditioner; a direct solve with them would be accurate to about \
                     7 digits)"
                        .into(),
                ));
            }
            if self.linear.unwrap_or_default() != LinearName::FaerLu
                || self.lu.unwrap_or_default() != LuKindName::Multifrontal
            {
                return Err((
                    T,
                    "factor_precision".into(),
                    "\"single\" needs linear = \"faer_lu\" with lu = \"multifrontal\"".into(),
                ));
            }
        }
        within(
            T,
            "initial_step",
            self.initial_step,
            1e-6,
            1.0,
            " (a fraction of the target)",
        )?;
        within(
            T,
            "max_step_ratio",
            self.max_step_ratio,
            1.0,
            1e4,
            " (the largest step over the first one)",
        )?;
        if let Some(f) = self.load_drop
            && !(0.0..1.0).contains(&f)
        {
            return Err((T, "load_drop".into(), format!("{f} must be in [0, 1)")));
        }
        if let Some(v) = self.velocity
            && !(v.is_finite() && v > 0.0 && v <= MAX_VELOCITY)
        {
            return Err((
                T,
                "velocity".into(),
                format!(
                    "{} must be in (0, {MAX_VELOCITY:e}] mm/s (above the wave speed of any \
                     concrete the loading is an impact)",
                    num(v)
                ),
            ));
        }
        positive(T, "duration", self.duration)?;
        within(
            T,
            "density",
            self.density,
            1e-10,
            2.5e-8,
            " t/mm³ (0.1 to 25 g/cm³)",
        )?;
        if let Some(z) = self.damping
            && !(z.is_finite() && z >= 0.0)
        {
            return Err((T, "damping".into(), format!("{z} must be finite and ≥ 0")));
        }
        within(
            T,
            "mass_scaling",
            self.mass_scaling,
            1.0,
            MAX_MASS_SCALING,
            " (the scaled cells' masses grow as its square)",
        )?;
        if let Some(s) = self.safety
            && !(s.is_finite() && s > 0.0 && s <= 1.0)
        {
            return Err((T, "safety".into(), format!("{s} must be in (0, 1]")));
        }
        if let Some(g) = self.newmark_gamma
            && !(g.is_finite() && (0.5..=1.0).contains(&g))
        {
            return Err((
                T,
                "newmark_gamma".into(),
                format!("{g} must be in [0.5, 1]"),
            ));
        }
        use StepperName::{ArcLength as A, Displacement as D, Explicit as X, Implicit as I};
        // The steppers each key applies to: the Newton solves of the static steppers and of the
        // implicit one's time steps, the dynamics of the explicit and implicit ones.
        const NEWTON: &[StepperName] = &[A, D, I];
        const DYNAMIC: &[StepperName] = &[X, I];
        let keys: [(&str, bool, &[StepperName]); 28] = [
            ("duals", self.duals.is_some(), NEWTON),
            ("element_access", self.element_access.is_some(), NEWTON),
            ("symbolic_reuse", self.symbolic_reuse.is_some(), NEWTON),
            ("ordering", self.ordering.is_some(), NEWTON),
            ("lu", self.lu.is_some(), NEWTON),
            ("jacobian", self.jacobian.is_some(), NEWTON),
            ("element_mode", self.element_mode.is_some(), NEWTON),
            ("coloring", self.coloring.is_some(), NEWTON),
            ("linear", self.linear.is_some(), NEWTON),
            ("tangent", self.tangent.is_some(), NEWTON),
            (
                "krylov_max_iterations",
                self.krylov_max_iterations.is_some(),
                NEWTON,
            ),
            ("krylov_tolerance", self.krylov_tolerance.is_some(), NEWTON),
            ("krylov_refactor", self.krylov_refactor.is_some(), NEWTON),
            ("factor_precision", self.factor_precision.is_some(), NEWTON),
            ("tolerance", self.tolerance.is_some(), NEWTON),
            (
                "correction_tolerance",
                self.correction_tolerance.is_some(),
                NEWTON,
            ),
            ("max_iterations", self.max_iterations.is_some(), NEWTON),
            ("sign_rule", self.sign_rule.is_some(), &[A]),
            ("path_switch", self.path_switch.is_some(), NEWTON),
            ("path_constraint", self.path_constraint.is_some(), &[A]),
            ("velocity", self.velocity.is_some(), DYNAMIC),
            ("duration", self.duration.is_some(), DYNAMIC),
            ("damping", self.damping.is_some(), DYNAMIC),
            ("density", self.density.is_some(), DYNAMIC),
            ("mass_scaling", self.mass_scaling.is_some(), &[X]),
            ("safety", self.safety.is_some(), &[X]),
            ("ramp_steps", self.ramp_steps.is_some(), &[X]),
            ("newmark_gamma", self.newmark_gamma.is_some(), &[I]),
        ];
        if let Some((k, _, to)) = keys
            .iter()
            .find(|(_, given, to)| *given && !to.contains(&self.stepper))
        {
            let names: Vec<String> = to.iter().map(|s| format!("\"{}\"", s.name())).collect();
            return Err((
                T,
                (*k).into(),
                format!(
                    "applies only to stepper = {} (stepper = \"{}\")",
                    names.join(" or "),
                    self.stepper.name()
                ),
            ));
        }
        if self.element_mode.is_some()
            && self.jacobian.unwrap_or_default() != JacobianName::ElementAd
        {
            return Err((
                T,
                "element_mode".into(),
                "applies only to jacobian = \"element_ad\"".into(),
            ));
        }
        if self.duals.is_some()
            && !matches!(
                self.jacobian,
                Some(JacobianName::Ad | JacobianName::ColoredAd)
            )
        {
            return Err((
                T,
                "duals".into(),
                "applies only to jacobian = \"ad\" or \"colored_ad\"".into(),
            ));
        }
        if (self.ordering.is_some() || self.lu.is_some() || self.symbolic_reuse.is_some())
            && self.linear.unwrap_or_default() != LinearName::FaerLu
        {
            return Err((
                T,
                if self.ordering.is_some() {
                    "ordering"
                } else if self.lu.is_some() {
                    "lu"
                } else {
                    "symbolic_reuse"
                }
                .into(),
                "applies only to linear = \"faer_lu\"".into(),
            ));
        }
        if self.coloring.is_some() && self.jacobian != Some(JacobianName::ColoredAd) {
            return Err((
                T,
                "coloring".into(),
                "applies only to jacobian = \"colored_ad\"".into(),
            ));
        }
        Ok(())
    }
}

impl OutputTable {
    pub fn check(&self) -> Result<(), KeyProblem> {
        count("output", "explicit_every", self.explicit_every)?;
        positive("output", "checkpoint_seconds", self.checkpoint_seconds)
    }
}

impl ExperimentTable {
    pub fn check(&self) -> Result<(), KeyProblem> {
        const T: &str = "experiment";
        positive(T, "target", self.target)?;
        if let Some(x) = self.cycles.iter().find(|x| !x.is_finite()) {
            return Err((T, "cycles".into(), format!("{x} must be finite")));
        }
        if self.platens.is_some() && self.preset != Preset::UnconfinedCompression {
            return Err((
                T,
                "platens".into(),
                "applies only to preset = \"unconfined_compression\"".into(),
            ));
        }
        if let Some(r) = self.ratio {
            if self.preset != Preset::Biaxial {
                return Err((
                    T,
                    "ratio".into(),
                    "applies only to preset = \"biaxial\"".into(),
                ));
            }
            if !(r.iter().all(|x| x.is_finite()) && r.iter().any(|x| *x != 0.0)) {
                return Err((
                    T,
                    "ratio".into(),
                    format!("[{}, {}] must be finite and not both zero", r[0], r[1]),
                ));
            }
            for x in r.iter().filter(|x| **x != 0.0) {
                scale(T, "ratio", *x)?;
            }
        }
        Ok(())
    }
}

/// Why cycles are refused with the arc-length and the explicit stepper (see [`crate::run::statics`]).
pub const CYCLES_NEED_DISPLACEMENT: &str = "unloading–reloading cycles need stepper = \"displacement\": \
     unloading from a damaged state leaves the path the arc-length follows, and the explicit and \
     implicit loadings are a constant velocity";

/// Checks `[loading]` against the platens, supports and stepper of the scene: names resolve,
/// values are finite, the control is well defined, the stepper can drive this loading.
pub fn check_loading(
    l: &LoadingTable,
    platens: &[PlatenTable],
    supports: &[SupportTable],
    stepper: StepperName,
) -> Result<(), KeyProblem> {
    let err = |t: &'static str, k: &str, r: String| Err((t, k.to_string(), r));
    for f in &l.forces {
        scale("loading", "forces.value", f.value)?;
    }
    for d in &l.displacements {
        scale("loading", "displacements.value", d.value)?;
    }
    scale("loading", "control.scale", l.control.scale)?;
    let mut names = std::collections::BTreeSet::new();
    for (t, n) in supports
        .iter()
        .map(|s| ("supports", &s.name))
        .chain(platens.iter().map(|p| ("platens", &p.name)))
        .chain(l.displacements.iter().map(|d| ("loading", &d.name)))
    {
        if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return err(t, "name", format!("`{n}`: use letters, digits and _"));
        }
        if !names.insert(n.clone()) {
            return err(t, "name", format!("`{n}` is used twice"));
        }
    }
    for s in supports {
        if s.fix.is_empty() {
            return err(
                "supports",
                "fix",
                format!("support `{}` fixes nothing", s.name),
            );
        }
        s.region
            .validate(&format!("supports.{}.region", s.name))
            .or_else(|e| err("supports", "region", e.to_string()))?;
    }
    for p in platens {
        p.region
            .validate(&format!("platens.{}.region", p.name))
            .or_else(|e| err("platens", "region", e.to_string()))?;
        if p.tie == Tie::Normal && p.normal.is_none() && p.region.face.is_none() {
            return err(
                "platens",
                "normal",
                format!(
                    "platen `{}`: tie = \"normal\" needs `normal` or a face region",
                    p.name
                ),
            );
        }
        if let Some(m) = p.master
            && !m.iter().all(|x| x.is_finite())
        {
            return err("platens", "master", format!("{m:?} must be finite"));
        }
    }
    if l.forces.is_empty() && l.displacements.is_empty() {
        return err(
            "loading",
            "forces",
            "give at least one of [[loading.forces]] or [[loading.displacements]]".into(),
        );
    }
    for f in &l.forces {
        if !platens.iter().any(|p| p.name == f.platen) {
            return err(
                "loading",
                "forces.platen",
                format!("no platen named `{}`", f.platen),
            );
        }
        if !(f.value.is_finite() && f.value != 0.0) {
            return err(
                "loading",
                "forces.value",
                format!("{} must be finite and nonzero", f.value),
            );
        }
    }
    for d in &l.displacements {
        d.region
            .validate(&format!("loading.displacements.{}.region", d.name))
            .or_else(|e| err("loading", "displacements.region", e.to_string()))?;
        if !(d.value.is_finite() && d.value != 0.0) {
            return err(
                "loading",
                "displacements.value",
                format!("{} must be finite and nonzero", d.value),
            );
        }
    }
    if matches!(stepper, StepperName::Explicit | StepperName::Implicit) && !l.forces.is_empty() {
        return err(
            "loading",
            "forces",
            format!(
                "stepper = \"{}\" drives prescribed displacements at a velocity; forces on \
                 platens are not supported there (use [[loading.displacements]])",
                stepper.name()
            ),
        );
    }
    let c = &l.control;
    let given = [c.platen.is_some(), c.region.is_some(), c.measure.is_some()]
        .iter()
        .filter(|x| **x)
        .count();
    if given != 1 {
        return err(
            "loading",
            "control",
            "give exactly one of platen, region, measure".into(),
        );
    }
    if !(c.scale.is_finite() && c.scale != 0.0) {
        return err(
            "loading",
            "control.scale",
            format!("{} must be finite and nonzero", c.scale),
        );
    }
    if let Some(p) = &c.platen
        && !platens.iter().any(|q| &q.name == p)
    {
        return err(
            "loading",
            "control.platen",
            format!("no platen named `{p}`"),
        );
    }
    if c.measure.is_none() && c.dof.is_none() {
        return err(
            "loading",
            "control.dof",
            "is required with control.platen or control.region".into(),
        );
    }
    if let Some(m) = &c.measure {
        if m != "cmod" {
            return err(
                "loading",
                "control.measure",
                format!("`{m}`: the only measure is \"cmod\""),
            );
        }
        if l.cmod.is_none() {
            return err(
                "loading",
                "control.measure",
                "measure = \"cmod\" needs [loading.cmod]".into(),
            );
        }
        if c.dof.is_some() {
            return err(
                "loading",
                "control.dof",
                "does not apply to measure = \"cmod\" (the CMOD has its own dof)".into(),
            );
        }
    }
    if let Some(r) = &c.region {
        r.validate("loading.control.region")
            .or_else(|e| err("loading", "control.region", e.to_string()))?;
    }
    if let Some(cm) = &l.cmod {
        cm.a.validate("loading.cmod.a")
            .or_else(|e| err("loading", "cmod.a", e.to_string()))?;
        cm.b.validate("loading.cmod.b")
            .or_else(|e| err("loading", "cmod.b", e.to_string()))?;
    }
    if !(l.target.is_finite() && l.target != 0.0) {
        return err(
            "loading",
            "target",
            format!("{} must be finite and nonzero", l.target),
        );
    }
    if let Some(x) = l.cycles.iter().find(|x| !x.is_finite()) {
        return err("loading", "cycles", format!("{x} must be finite"));
    }
    if !l.cycles.is_empty() && stepper != StepperName::Displacement {
        return err("loading", "cycles", CYCLES_NEED_DISPLACEMENT.into());
    }
    for (k, v) in [
        ("stress_per_load", l.stress_per_load),
        ("strain_per_control", l.strain_per_control),
    ] {
        positive("loading", k, v)?;
        if let Some(x) = v {
            scale("loading", k, x)?;
        }
    }
    Ok(())
}

/// `[mesh]`: run on an existing mesh instead of generating particles: either a Chrono Workbench
/// family (`workbench = "DIR/name"`) or the node/tet CSV files `ldpm mesh` writes
/// (`nodes = "m/nodes.csv"`, `tets = "m/tets.csv"`), paths relative to the scene file's directory.
/// A CSV mesh is validated by [`crate::mesh::TetMesh::read_csv`] (ids, finite coordinates,
/// positive diameters, and the topology checks of [`crate::mesh_check`]: duplicate nodes or tets,
/// non-manifold faces, overlapping tets), sized from its line counts against `[limits]
/// max_memory_gb` before it is read, and tessellated like a generated mesh (the node diameters as
/// written, the specimen's notch cut).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshTable {
    /// Prefix `DIR/name` of a Chrono Workbench LDPM family (`name-data-nodes.dat`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workbench: Option<String>,
    /// `nodes.csv` (`id,x,y,z,diameter,is_boundary`), with `tets`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<String>,
    /// `tets.csv` (`n0,n1,n2,n3`), with `nodes`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tets: Option<String>,
    /// `"retessellate"` (default: our tessellation of the file's tets) or `"as_written"` (the
    /// file's facets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facets: Option<WorkbenchFacets>,
    /// Diameter given to boundary nodes for the re-tessellation, mm (default: 1.1 × particles.d0,
    /// the Workbench convention; 0 reproduces a mesh tessellated by this program).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary_diameter: Option<f64>,
}

/// Facet source of an imported mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorkbenchFacets {
    #[default]
    Retessellate,
    AsWritten,
}

impl MeshTable {
    pub fn check(&self) -> Result<(), KeyProblem> {
        let csv = self.nodes.is_some() || self.tets.is_some();
        match (&self.workbench, csv) {
            (Some(_), true) => {
                return Err((
                    "mesh",
                    if self.nodes.is_some() {
                        "nodes"
                    } else {
                        "tets"
                    }
                    .into(),
                    "give either workbench or the CSV files (nodes, tets), not both".into(),
                ));
            }
            (None, false) => {
                return Err((
                    "mesh",
                    "workbench".into(),
                    "give workbench = \"DIR/name\" or the CSV files nodes = …, tets = …".into(),
                ));
            }
            (Some(w), false) if w.trim().is_empty() => {
                return Err((
                    "mesh",
                    "workbench".into(),
                    "must name a file prefix DIR/name".into(),
                ));
            }
            _ => {}
        }
        if csv {
            for (k, v) in [("nodes", &self.nodes), ("tets", &self.tets)] {
                match v {
                    None => {
                        return Err((
                            "mesh",
                            k.into(),
                            "is required with the other CSV file".into(),
                        ));
                    }
                    Some(p) if p.trim().is_empty() => {
                        return Err(("mesh", k.into(), "must name a CSV file".into()));
                    }
                    _ => {}
                }
            }
            for (k, given) in [
                ("facets", self.facets.is_some()),
                ("boundary_diameter", self.boundary_diameter.is_some()),
            ] {
                if given {
                    return Err((
                        "mesh",
                        k.into(),
                        "applies only to workbench meshes (a CSV mesh keeps its node diameters)"
                            .into(),
                    ));
                }
            }
        }
        if let Some(d) = self.boundary_diameter {
            if !(d.is_finite() && d >= 0.0) {
                return Err((
                    "mesh",
                    "boundary_diameter".into(),
                    format!("{d} must be finite and ≥ 0"),
                ));
            }
            if self.facets == Some(WorkbenchFacets::AsWritten) {
                return Err((
                    "mesh",
                    "boundary_diameter".into(),
                    "applies only to facets = \"retessellate\"".into(),
                ));
            }
        }
        Ok(())
    }
}
