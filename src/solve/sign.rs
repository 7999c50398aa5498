//! The sign of the first load-factor increment of an arc-length step (spec §5.4).
//!
//! The predictor is $\delta\lambda_{k,1}=s_k\,\Delta l/\sqrt{\delta\bar u^TW\delta\bar u+\psi^2\hat q^T\hat q}$
//! with $\delta\bar u=K_T^{-1}\hat q$ at the committed state; the rules below choose $s_k\in\{-1,+1\}$.
//!
//! **Collaborative criterion** (the talk's #1 and #2, combined as spec §5.4 PROPOSAL):
//! - #1, from the loaded DOFs $l$ ($q^l\ne0$): $s^{(1)}=\mathrm{sign}\big(\sum_l q^l\,\delta\bar u^l\big)$ — do the
//!   loaded points move with the load (keep loading) or against it (past a limit point)? The
//!   coherence is $\kappa=|\sum_l q^l\delta\bar u^l|/\sum_l|q^l\delta\bar u^l|$. For pure
//!   displacement-pattern loading ($q=0$) the terms are those of the secant rule on the free DOFs,
//!   $\Delta u_{k-1,i}W_i\,\delta\bar u_i$ (spec §5.4: "secant rule on the free DOFs, then #2").
//! - #2: $s^{(2)}=\mathrm{sign}(\Delta\lambda_{k-1})$.
//! - Combination: $k=1$: $+1$. If $s^{(1)}=s^{(2)}$: $s^{(1)}$. If they differ and $\kappa\ge\kappa_{min}$
//!   ($0.5$): $s^{(1)}$ (a genuine limit point); otherwise $s^{(2)}$ (noise from facet softening).
//!   An undefined #1 ($\sum_l|q^l\delta\bar u^l|=0$) falls back to #2.
//! - Secant confirmation (`confirm_with_secant`; on in [`SignRule::default`], off in
//!   [`SignRule::collaborative`] = the spec's rule as written): a coherent #1 that contradicts #2 is
//!   followed only if the secant rule agrees with it. Reason: under force loading #1 also flips at a
//!   *turning point* of the loaded displacement (a snap-back, where $q^T\delta\bar u$ passes through
//!   zero rather than through infinity), and there the correct continuation keeps the previous sign.
//!   With a single loaded DOF ($\kappa=1$) the spec's rule then follows #1 and retraces the path
//!   (test `spec_collaborative_rule_turns_back_at_force_snap_back`); the secant rule tells a limit
//!   point from a turning point because the path does not fold back on itself at either. Under
//!   displacement-pattern loading #1 already is the secant rule, so both variants coincide.
//!
//! **Classical rules**, selectable for comparison:
//! - determinant sign: $s_k=\mathrm{sign}(\det K_T)$ (even/odd number of negative pivots);
//! - secant path: $s_k=\mathrm{sign}(\Delta u_{k-1}^TW\delta\bar u)$ (first increment $+1$).
//!
//! If an increment fails, the driver retries once with $-s_k$ before cutting $\Delta l$ (spec §5.4,
//! step 4); that is not part of the rule.

use super::problem::DeterminantSign;
use super::{SolveError, wdot};

/// How the sign of the first load-factor increment is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SignRule {
    /// The talk's collaborative criterion (see the module documentation).
    Collaborative {
        kappa_min: f64,
        confirm_with_secant: bool,
    },
    /// Sign of $\det K_T$.
    DeterminantSign,
    /// Sign of $\Delta u_{k-1}^TW\delta\bar u$.
    SecantPath,
}

impl Default for SignRule {
    /// The collaborative criterion with $\kappa_{min}=0.5$ and secant confirmation.
    fn default() -> Self {
        SignRule::Collaborative {
            kappa_min: 0.5,
            confirm_with_secant: true,
        }
    }
}

impl SignRule {
    /// The spec's collaborative rule as written, $\kappa_{min}=0.5$, no secant confirmation.
    pub fn collaborative() -> Self {
        SignRule::Collaborative {
            kappa_min: 0.5,
            confirm_with_secant: false,
        }
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            SignRule::Collaborative {
                confirm_with_secant: false,
                ..
            } => "collaborative",
            SignRule::Collaborative { .. } => "collaborative+secant",
            SignRule::DeterminantSign => "determinant",
            SignRule::SecantPath => "secant",
        }
    }

    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), SolveError> {
        if let SignRule::Collaborative { kappa_min, .. } = *self
            && !(0.0..=1.0).contains(&kappa_min)
        {
            return Err(SolveError::BadOption {
                name: "kappa_min",
                value: kappa_min,
                reason: "must be in [0, 1]",
            });
        }
        Ok(())
    }
}

/// What the rule saw and chose (reported per increment).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SignChoice {
    /// The chosen sign, $\pm1$.
    pub sign: f64,
    /// #1 (loaded DOFs, or secant terms under displacement loading); `None` if undefined.
    pub s1: Option<i8>,
    /// #2, the sign of the previous $\Delta\lambda$; `None` before the first increment.
    pub s2: Option<i8>,
    /// Coherence $\kappa$ of #1 (0 if undefined).
    pub kappa: f64,
    /// Secant-path sign, when a previous increment exists.
    pub secant: Option<i8>,
    /// $\mathrm{sign}(\det K_T)$ when the problem reports it.
    pub det: Option<i8>,
}

/// Inputs of a sign decision at the committed state.
#[derive(Clone, Copy, Debug)]
pub struct SignInputs<'a> {
    /// Whether this is the first increment of the run's history.
    pub first: bool,
    /// $\delta\bar u=K_T^{-1}\hat q$.
    pub du_bar: &'a [f64],
    /// Load pattern $q$ on the unknowns.
    pub load: &'a [f64],
    /// Arc-length weights $W$.
    pub w: &'a [f64],
    /// $\Delta u$ of the previous increment.
    pub last_du: &'a [f64],
    /// $\Delta\lambda$ of the previous increment (0 before the first).
    pub last_dlambda: f64,
    /// Determinant sign of the committed tangent.
    pub det: Option<DeterminantSign>,
}

#[inline]
fn sgn(x: f64) -> Option<i8> {
    if x > 0.0 {
        Some(1)
    } else if x < 0.0 {
        Some(-1)
    } else {
        None
    }
}

/// Signed sum and absolute sum of $a_i b_i$ (optionally weighted), skipping zero $a_i$.
fn coherent_sum(a: &[f64], b: &[f64], w: Option<&[f64]>) -> (f64, f64) {
    let (mut s, mut abs) = (0.0, 0.0);
    for i in 0..a.len() {
        if a[i] != 0.0 {
            let t = a[i] * b[i] * w.map_or(1.0, |w| w[i]);
            s += t;
            abs += t.abs();
        }
    }
    (s, abs)
}

/// Applies `rule` (see the module documentation).
pub fn choose(rule: SignRule, x: &SignInputs<'_>) -> Result<SignChoice, SolveError> {
    let first = x.first;
    let secant = if first {
        None
    } else {
        sgn(wdot(x.w, x.last_du, x.du_bar))
    };
    let det = x.det.map(|d| d.sign);
    let s2 = sgn(x.last_dlambda);
    let loaded = x.load.iter().any(|&q| q != 0.0);
    let (sum, abs) = if loaded {
        coherent_sum(x.load, x.du_bar, None)
    } else if first {
        (0.0, 0.0)
    } else {
        coherent_sum(x.last_du, x.du_bar, Some(x.w))
    };
    let s1 = if abs > 0.0 { sgn(sum) } else { None };
    let kappa = if abs > 0.0 { sum.abs() / abs } else { 0.0 };
    let mut c = SignChoice {
        sign: 1.0,
        s1,
        s2,
        kappa,
        secant,
        det,
    };
    let s: i8 = match rule {
        SignRule::DeterminantSign => det.ok_or_else(|| SolveError::Problem {
            reason: "the determinant-sign rule needs a linear solver that reports sign(det K) (DenseLu, or FaerLu with kind = Simplicial)"
                .into(),
        })?,
        SignRule::SecantPath => secant.or(s2).unwrap_or(1),
        SignRule::Collaborative {
            kappa_min,
            confirm_with_secant,
        } => {
            if first {
                1
            } else {
                match (s1, s2) {
                    (Some(a), Some(b)) if a == b => a,
                    (Some(a), Some(b)) => {
                        let confirmed = !confirm_with_secant || secant == Some(a);
                        if kappa >= kappa_min && confirmed {
                            a
                        } else {
                            b
                        }
                    }
                    (None, Some(b)) => b,
                    (Some(a), None) => a,
                    (None, None) => 1,
                }
            }
        }
    };
    c.sign = s as f64;
    Ok(c)
}
