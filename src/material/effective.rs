//! Effective strain, coupling angle and the numerical safeguards shared by the facet laws
//! (spec §3.1 and §3.5).
//!
//! $$\epsilon_T=\sqrt{\epsilon_M^2+\epsilon_L^2},\qquad \epsilon=\sqrt{\epsilon_N^2+\alpha\epsilon_T^2},\qquad
//! \omega=\operatorname{atan2}(\epsilon_N,\sqrt\alpha\,\epsilon_T)\in[-\pi/2,\pi/2],$$
//! with $\sin\omega=\epsilon_N/\epsilon$ and $\cos^2\omega=\alpha\epsilon_T^2/\epsilon^2$ (no square root of
//! $\epsilon_T$ is needed for these two).
//!
//! Safeguards (§3.5), all decided on real parts so every scalar type takes the same branch:
//! - [`safe_sqrt`] returns an exact zero (value and derivatives) at $x\le$ [`SQRT_FLOOR`]:
//!   $\partial\sqrt x/\partial x$ is infinite at 0, and $\epsilon_T=0$ is an ordinary state (pure tension).
//! - [`angle`] computes $\omega$ with `atan` of a ratio bounded by 1, never `atan2`: num-dual's `atan2`
//!   differentiates $y/x$, which is infinite at $\epsilon_T=0$.
//! - [`reg_pow`] replaces $x^n$ ($n<1$, infinite slope at 0) by its chord below [`POW_LINEAR_BELOW`]:
//!   finite values and derivatives, and a bounded Lipschitz constant of the stress near $\omega=0$
//!   (the talk's law).
//! - [`PowC1`] is exact down to [`POW_C1_BELOW`] and uses the $C^1$ quadratic
//!   $p(x)=x\,x_0^{n-1}\big((2-n)+(n-1)x/x_0\big)$ below it: $p(x_0)=x_0^n$, $p'(x_0)=nx_0^{n-1}$, $p(0)=0$,
//!   slope at most $(2-n)x_0^{n-1}$, and $0<p(x)\le x^n$ on $(0,x_0)$ (so $|p-x^n|\le x_0^n$) — Cusatis 2011,
//!   where the power is the reference's and only its infinite slope at 0 is removed.
//! - [`exp_capped`] caps the exponent at [`EXP_ARG_MAX`] so that the exponential hardening laws stay
//!   finite for any strain.
//! - Below [`TINY_STRAIN`] of effective strain the laws use the elastic formula $\sigma=D\epsilon$.

use super::FacetStrain;
use crate::scalar::{Scalar, lift, re, zero};
use std::f64::consts::FRAC_PI_2;

/// Effective strains below this use $\sigma=D\epsilon$ (spec §3.5). At such strains every law is in its
/// elastic range or on a zero-stress clamp, so the difference is below round-off of the stress.
pub const TINY_STRAIN: f64 = 1e-20;

/// Largest exponent passed to `exp` by the laws ($e^{500}\approx10^{217}$ stays finite after
/// multiplication by any modulus).
pub const EXP_ARG_MAX: f64 = 500.0;

/// Below this base, $x^n$ ($0<n<1$) is replaced by the chord $x\,x_0^{\,n-1}$ (see [`reg_pow`]).
/// For $\omega=\tfrac\pi2x$ this is $\omega<0.9°$.
pub const POW_LINEAR_BELOW: f64 = 0.01;

/// Below this base, [`PowC1`] replaces $x^n$ ($0<n<1$) by a $C^1$ quadratic; for $x=2\omega/\pi$ this is
/// $\omega<0.009°$, so the power is exact for $\omega\ge0.009°$.
pub const POW_C1_BELOW: f64 = 1e-4;

/// Below this, [`safe_sqrt`] returns zero: the dual derivative of $\sqrt x$ is computed with $1/x$,
/// which overflows for subnormal $x$. ($\sqrt{10^{-290}}=10^{-145}$: any stress it scales is far below
/// round-off.)
pub const SQRT_FLOOR: f64 = 1e-290;

/// $\sqrt{x}$ for $x>$ [`SQRT_FLOOR`], exact zero otherwise (value and derivatives).
#[inline(always)]
pub fn safe_sqrt<T: Scalar>(x: T) -> T {
    if re(x) > SQRT_FLOOR { x.sqrt() } else { zero() }
}

/// $|x|$ decided on the real part.
#[inline(always)]
pub fn abs_re<T: Scalar>(x: T) -> T {
    if re(x) < 0.0 { -x } else { x }
}

/// $e^{x}$ with the exponent capped at [`EXP_ARG_MAX`].
#[inline(always)]
pub fn exp_capped<T: Scalar>(x: T) -> T {
    if re(x) > EXP_ARG_MAX {
        lift::<T>(EXP_ARG_MAX).exp()
    } else {
        x.exp()
    }
}

/// $\operatorname{atan2}(y, x)$ for $x\ge0$, through `atan` of a ratio of magnitude $\le1$, so that dual
/// derivatives are finite also at $x=0$ or $y=0$. Returns 0 for $x=y=0$.
#[inline]
pub fn angle<T: Scalar>(y: T, x: T) -> T {
    let (ay, ax) = (re(y).abs(), re(x));
    if ay == 0.0 && ax == 0.0 {
        return zero();
    }
    if ay <= ax {
        (y / x).atan()
    } else {
        let half_pi = lift::<T>(FRAC_PI_2);
        let a = (x / abs_re(y)).atan();
        if re(y) > 0.0 {
            half_pi - a
        } else {
            a - half_pi
        }
    }
}

/// Regularized power $x^n$ for $0\le x\le1$, $n>0$: exactly $x^n$ for $x\ge x_0$ = [`POW_LINEAR_BELOW`],
/// the chord $x\,x_0^{\,n-1}$ below (continuous at $x_0$, zero at 0). For $n\ge1$ the power itself has a
/// bounded slope, and it is used unchanged.
#[inline]
pub fn reg_pow<T: Scalar>(x: T, n: f64) -> T {
    let xr = re(x);
    if n == 1.0 {
        // x^1 = x exactly (what `powf` returns, at the cost of a log and an exp)
        if xr <= 0.0 { zero() } else { x }
    } else if n >= 1.0 {
        if xr <= 0.0 { zero() } else { x.powf(n) }
    } else if xr >= POW_LINEAR_BELOW {
        x.powf(n)
    } else if xr <= 0.0 {
        zero()
    } else {
        x * POW_LINEAR_BELOW.powf(n - 1.0)
    }
}

/// $x^n$ for $0\le x\le1$, $n>0$, exact for $x\ge x_0$ and $C^1$-regularized below (module docs).
///
/// Below $x_0$ it is $p(x)=ax+bx^2$ with $a=(2-n)x_0^{n-1}$, $b=(n-1)x_0^{n-2}$: value and slope match the
/// power at $x_0$, $p(0)=0$, and $p'$ decreases from $a$ to $nx_0^{n-1}$. With $g(t)=t^n-(2-n)t-(n-1)t^2$
/// ($t=x/x_0$), $g(0)=g(1)=g'(1)=0$ and $g''$ changes sign once (negative, then positive), so $g\ge0$:
/// $0<p(x)\le x^n$. For $n\ge1$ the power has a bounded slope and is used unchanged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowC1 {
    n: f64,
    x0: f64,
    a: f64,
    b: f64,
}

impl PowC1 {
    /// The regularized power $x^n$ with the quadratic below `x0` (> 0).
    pub fn new(n: f64, x0: f64) -> Self {
        Self {
            n,
            x0,
            a: (2.0 - n) * x0.powf(n - 1.0),
            b: (n - 1.0) * x0.powf(n - 2.0),
        }
    }

    /// Largest slope $\max_x p'(x)$ below $x_0$: $(2-n)x_0^{n-1}$ (for $n\ge1$: $n$, the slope at 1).
    pub fn max_slope(&self) -> f64 {
        if self.n >= 1.0 { self.n } else { self.a }
    }

    /// Value at $x$ (0 for $x\le0$).
    #[inline]
    pub fn eval<T: Scalar>(&self, x: T) -> T {
        let xr = re(x);
        if xr <= 0.0 {
            zero()
        } else if self.n >= 1.0 || xr >= self.x0 {
            x.powf(self.n)
        } else {
            x * (x * self.b + self.a)
        }
    }
}

/// The §3.1 quantities of one strain state.
#[derive(Clone, Copy, Debug)]
pub struct Effective<T> {
    /// $\epsilon_T^2=\epsilon_M^2+\epsilon_L^2$.
    pub et2: T,
    /// $\epsilon_T$ (exact zero with zero derivative at $\epsilon_T=0$).
    pub et: T,
    /// Effective strain $\epsilon$.
    pub eps: T,
    /// $\sin\omega=\epsilon_N/\epsilon$.
    pub sin: T,
    /// $\cos^2\omega=\alpha\epsilon_T^2/\epsilon^2$.
    pub cos2: T,
    /// Coupling angle $\omega$.
    pub omega: T,
}

impl<T: Scalar> Effective<T> {
    /// Effective quantities, or `None` when $\epsilon<$ [`TINY_STRAIN`] (use the elastic formula).
    #[inline]
    pub fn new(e: &FacetStrain<T>, alpha: f64, sqrt_alpha: f64) -> Option<Self> {
        Some(Lengths::new(e, alpha)?.effective(e, alpha, sqrt_alpha))
    }
}

/// The first stage of [`Effective`]: $\epsilon_T^2$, $\epsilon_T$ and $\epsilon$ (no angle), for the cheap
/// checks of the laws' fast paths. [`Lengths::effective`] completes it with the same operations
/// as [`Effective::new`], so both give bit-identical results.
#[derive(Clone, Copy, Debug)]
pub struct Lengths<T> {
    /// $\epsilon_T^2=\epsilon_M^2+\epsilon_L^2$.
    pub et2: T,
    /// $\epsilon_T$ (exact zero with zero derivative at $\epsilon_T=0$).
    pub et: T,
    /// Effective strain $\epsilon$.
    pub eps: T,
}

impl<T: Scalar> Lengths<T> {
    /// $\epsilon_T^2$ and $\epsilon$, or `None` when $\epsilon<$ [`TINY_STRAIN`].
    #[inline]
    pub fn new(e: &FacetStrain<T>, alpha: f64) -> Option<Self> {
        let (et2, eps2) = Self::squares(e, alpha)?;
        Some(Self::from_squares(et2, eps2))
    }

    /// $(\epsilon_T^2,\ \epsilon^2)$, or `None` when $\epsilon<$ [`TINY_STRAIN`]: the first half of
    /// [`Self::new`], for a caller that may not need the square roots.
    #[inline(always)]
    pub fn squares(e: &FacetStrain<T>, alpha: f64) -> Option<(T, T)> {
        let et2 = e.m * e.m + e.l * e.l;
        let eps2 = e.n * e.n + et2 * alpha;
        if re(eps2) < TINY_STRAIN * TINY_STRAIN {
            return None;
        }
        Some((et2, eps2))
    }

    /// The lengths from the squares of [`Self::squares`] (the second half of [`Self::new`]).
    #[inline(always)]
    pub fn from_squares(et2: T, eps2: T) -> Self {
        Self {
            et2,
            et: safe_sqrt(et2),
            eps: eps2.sqrt(),
        }
    }

    /// The complete [`Effective`] quantities.
    #[inline]
    pub fn effective(&self, e: &FacetStrain<T>, alpha: f64, sqrt_alpha: f64) -> Effective<T> {
        let (et2, et, eps) = (self.et2, self.et, self.eps);
        let inv = eps.recip();
        Effective {
            et2,
            et,
            eps,
            sin: e.n * inv,
            cos2: et2 * alpha * inv * inv,
            omega: angle(e.n, et * sqrt_alpha),
        }
    }
}

/// Linear elastic facet stress $(E\epsilon_N,\alpha E\epsilon_M,\alpha E\epsilon_L)$.
#[inline(always)]
pub fn elastic_stress<T: Scalar>(e: &FacetStrain<T>, en: f64, et: f64) -> [T; 3] {
    [e.n * en, e.m * et, e.l * et]
}

/// Effective strain, coupling angle and effective stress of an f64 state (for outputs):
/// $(\epsilon,\ \omega,\ \sigma=\sqrt{\sigma_N^2+\sigma_T^2/\alpha})$.
pub fn effective_report(e: &FacetStrain<f64>, s: &[f64; 3], alpha: f64) -> (f64, f64, f64) {
    let et = (e.m * e.m + e.l * e.l).sqrt();
    let eps = (e.n * e.n + alpha * et * et).sqrt();
    let omega = e.n.atan2(alpha.sqrt() * et);
    let sig = (s[0] * s[0] + (s[1] * s[1] + s[2] * s[2]) / alpha).sqrt();
    (eps, omega, sig)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::DualSVec64;

    #[test]
    fn angle_matches_atan2_and_has_finite_derivatives() {
        for &(y, x) in &[
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.3, 0.7),
            (-0.9, 0.2),
            (2.0, 1.0),
        ] {
            assert!((angle(y, x) - f64::atan2(y, x)).abs() < 1e-15);
            let yd = DualSVec64::<2>::from_re(y).derivative(0);
            let xd = DualSVec64::<2>::from_re(x).derivative(1);
            let w = angle(yd, xd);
            let d = w.eps.unwrap_generic(nalgebra::Const::<2>, nalgebra::U1);
            assert!(d.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn pow_c1_matches_value_and_slope_at_x0() {
        for n in [0.2, 0.4, 0.7] {
            let p = PowC1::new(n, POW_C1_BELOW);
            let x0 = POW_C1_BELOW;
            // the quadratic at x0 against the power: equal up to the round-off of a + b x0
            let q = x0 * (x0 * p.b + p.a);
            assert!((q - x0.powf(n)).abs() < 1e-14 * x0.powf(n));
            let below = DualSVec64::<1>::from_re(x0 * (1.0 - 1e-13)).derivative(0);
            let above = DualSVec64::<1>::from_re(x0).derivative(0);
            let (d_lo, d_hi) = (
                p.eval(below)
                    .eps
                    .unwrap_generic(nalgebra::Const::<1>, nalgebra::U1)[0],
                p.eval(above)
                    .eps
                    .unwrap_generic(nalgebra::Const::<1>, nalgebra::U1)[0],
            );
            // slope continuity: the slope changes by |p''| x0 1e-13 ≈ 1e-13 of p' across the gap
            assert!((d_lo - d_hi).abs() < 1e-10 * d_hi, "{n}: {d_lo} vs {d_hi}");
            assert_eq!(p.eval(0.0), 0.0);
            assert_eq!(p.eval(1.0), 1.0);
        }
    }

    #[test]
    fn reg_pow_is_continuous_at_the_chord_end() {
        for n in [0.1, 0.2, 0.7] {
            let a = reg_pow(POW_LINEAR_BELOW * (1.0 - 1e-12), n);
            let b = reg_pow(POW_LINEAR_BELOW * (1.0 + 1e-12), n);
            assert!((a - b).abs() < 1e-10);
            assert_eq!(reg_pow(1.0, n), 1.0);
            assert_eq!(reg_pow(0.0, n), 0.0);
        }
    }
}
