//! Options of the arc-length stepper (defaults: spec PROPOSAL values, except the path switch — see
//! [`super`]).

use super::super::SolveError;
use super::super::constraint::{ComplexRootPolicy, ReversalCheck};
use super::super::convergence::Convergence;
use super::super::sign::SignRule;
use super::super::tangent::TangentPolicy;

/// How the first arc length is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialStep {
    /// $\Delta l_0$ given directly.
    Length(f64),
    /// $\Delta l_0=|\Delta\lambda_0|\sqrt{a_1}$ on the initial tangent: the arc length of a load-factor
    /// step $\Delta\lambda_0$ (e.g. 10–20 % of the expected peak, spec §5.7).
    LoadFactor(f64),
}

/// Bookkeeping of the adaptive path switch at converged increments (spec §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PathSwitch {
    /// Carry the out-of-balance into the next increment.
    #[default]
    A,
    /// Re-solve the increment with the new flags until no flag changes (at most `max_passes`
    /// re-solves; spec: 3), then commit.
    B { max_passes: usize },
}

/// Arc-length options (defaults: spec PROPOSAL values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcLengthOptions {
    /// $\psi$: 0 cylindrical, 1 spherical.
    pub psi: f64,
    pub initial: InitialStep,
    /// $\Delta l_{min}/\Delta l_0$.
    pub min_ratio: f64,
    /// $\Delta l_{max}/\Delta l_0$.
    pub max_ratio: f64,
    /// $N_d$.
    pub desired_iterations: usize,
    /// Largest step growth per increment.
    pub max_growth: f64,
    pub sign_rule: SignRule,
    /// Retry a failed increment once with the opposite predictor sign before cutting.
    pub retry_opposite: bool,
    pub tangent: TangentPolicy,
    pub convergence: Convergence,
    pub complex_roots: ComplexRootPolicy,
    pub path_switch: PathSwitch,
    /// Centre the constraint on the linearly equilibrated committed point (see the module docs).
    pub recentre: bool,
    /// Rejection of increments that retrace the path (see the module docs).
    pub reversal: ReversalCheck,
}

impl Default for ArcLengthOptions {
    fn default() -> Self {
        Self {
            psi: 0.0,
            initial: InitialStep::LoadFactor(0.1),
            min_ratio: 1.0 / 4096.0,
            max_ratio: 4.0,
            desired_iterations: 6,
            max_growth: 2.0,
            sign_rule: SignRule::default(),
            retry_opposite: true,
            tangent: TangentPolicy::Full,
            convergence: Convergence::default(),
            complex_roots: ComplexRootPolicy::Cut,
            path_switch: PathSwitch::B { max_passes: 3 },
            recentre: true,
            reversal: ReversalCheck::Energy { eta: 1e-3 },
        }
    }
}

impl ArcLengthOptions {
    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), SolveError> {
        let o = self;
        let bad = |name, value: f64, reason| {
            Err(SolveError::BadOption {
                name,
                value,
                reason,
            })
        };
        if !(o.psi >= 0.0 && o.psi.is_finite()) {
            return bad("psi", o.psi, "must be finite and >= 0");
        }
        match o.initial {
            InitialStep::Length(l) if !(l > 0.0 && l.is_finite()) => {
                return bad("initial length", l, "must be finite and > 0");
            }
            InitialStep::LoadFactor(d) if !(d != 0.0 && d.is_finite()) => {
                return bad("initial load factor", d, "must be finite and nonzero");
            }
            _ => {}
        }
        if !(o.min_ratio > 0.0 && o.min_ratio <= 1.0) {
            return bad("min_ratio", o.min_ratio, "must be in (0, 1]");
        }
        if !(o.max_ratio >= 1.0 && o.max_ratio.is_finite()) {
            return bad("max_ratio", o.max_ratio, "must be finite and >= 1");
        }
        if o.desired_iterations == 0 {
            return bad("desired_iterations", 0.0, "must be >= 1");
        }
        if !(o.max_growth >= 1.0 && o.max_growth.is_finite()) {
            return bad("max_growth", o.max_growth, "must be finite and >= 1");
        }
        if let PathSwitch::B { max_passes: 0 } = o.path_switch {
            return bad("path_switch.max_passes", 0.0, "must be >= 1");
        }
        o.sign_rule.validate()?;
        o.tangent.validate()?;
        o.convergence.validate()
    }
}
