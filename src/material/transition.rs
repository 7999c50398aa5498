//! One branch of the talk's law in magnitudes: unloading–reloading line, exponential limit curve, the
//! trigonometric transition curve between them (spec §4.2) and the path flags with their switch rules
//! (spec §4.3).
//!
//! A branch maps a strain magnitude $x\ge0$ to a stress magnitude $y\ge0$ (tension: effective strain and
//! stress; compression: $-\epsilon_N,-\sigma_N$; shear: $\epsilon_T,\sigma_T$), so one increasing-strain
//! construction serves every branch.
//!
//! **Limit curve** $y_b(x)=y_0\exp\!\big(k\,(\max(x,x_f)-x_0)/y_0\big)$: softening ($k=-H\le0$, flat below
//! the floor $x_f$) or hardening ($k=+H\ge0$, no floor). The exponent is capped (§3.5).
//!
//! **Unloading–reloading line** through the committed anchor $(x^c,y^c)$ with slope $E_{ur}$:
//! $y_{u-r}(x)=\max\big(y^c+E_{ur}(x-x^c),0\big)$.
//!
//! **Intersection** (§4.2, PROPOSAL followed): $x_{int}$ where the line meets the limit seen by the
//! facet. Softening, with the cap $y_{cap}=y_b(x_f)$, $x_f=\max(x_{max}^c,x_0)$: if the line reaches the cap
//! at $x_1=x^c+(y_{cap}-y^c)/E_{ur}\le x_f$ then $x_{int}=x_1$, $y_{int}=y_{cap}$; otherwise the root of
//! $y_{u-r}=y_b$ beyond $x_f$ (Newton from $x_f$, monotone because the line increases and the curve is
//! convex and decreasing). Hardening: the first root of $y_{u-r}=y_b$ (Newton from the left, monotone on
//! the concave difference); no root means the line stays below the curve. Newton runs on real parts and
//! one final step in the scalar type gives the exact derivative of $x_{int}$ (implicit function theorem).
//! $E_{int}=k\,y_b(\max(x_{int},x_f))/y_0$ is the slope of the limit curve just beyond the floor; using it
//! also when the line meets the flat cap keeps $E_{int}$ continuous in the strain.
//!
//! **Transition curve** (talk; §4.2): with $t=(x-x_s)/(x_{int}-x_s)$, $w=\tfrac12(1-\cos\pi t)$,
//! $$y=\begin{cases}y_{u-r}(x)&x\le x_s\\ (1-w)\,y_{u-r}(x)+w\,\big(y_{int}+E_{int}(x-x_{int})\big)&x_s<x<x_{int}\\
//! \max\big(y_{int}+E_{int}(x-x_{int}),0\big)&x\ge x_{int}\end{cases}$$
//! $C^1$ at $x_s$ and $x_{int}$. Width: $x_s=x_{int}-\beta\,y_{int}/(E_{ur}+|E_{int}|)$. The spec's proposal
//! divides by $E_{ur}$ only; the added $|E_{int}|$ changes nothing for mild softening and bounds the
//! overshoot above $y_{int}$ by about $0.26\,\beta\,y_{int}$ when the softening is steep (snap-back guard,
//! $|E_{int}|\approx200E$), where the proposal's width would overshoot by several times $y_{int}$.
//! $\beta=0$ recovers the kinked law. The clamp of the line at zero stress is kept as a kink (Lipschitz).
//! The blend is symmetric about the kink it removes: a facet that unloads from the limit curve starts
//! on the transition curve too, slightly above its elastic unloading line over the first
//! $\beta y_{int}/(E_{ur}+|E_{int}|)$ of strain. Unloading through it gives back the area between the
//! blend and the line — a fraction of order $\beta^2$ of the elastic energy at the unloading point, e.g.
//! 0.07 % of the energy dissipated so far in a three-point-bending facet — so the dissipated energy
//! reported by the material-point driver dips by that much: the price of a $C^1$ law.
//!
//! **Paths** (§4.3): `UnloadReload` evaluates the transition curve above; `Limit` evaluates the limit
//! curve holonomically, $y=\min(E_{ur}x,\ y_b(x+d))$ with the floor at $x_0$ (no history cap), so a facet
//! that starts to unload inside an increment retraces the curve smoothly. The damage offset
//! $d=\max(0,x^c_{max}-x^c)$, frozen during the increment, is the gap between the history's damage
//! strain (the spec's $\epsilon_{max}$ from the component maxima $\epsilon_{N,max},\epsilon_{T,max}$) and the
//! anchor's strain. It is zero on a proportional path, where the two coincide. Under a
//! non-proportional path they part — the effective strain can grow on the limit path while the
//! normal strain falls and the shear rises, so $\epsilon<\epsilon_{max}$ — and without the offset the
//! holonomic curve would give the facet the strength of its *current* effective strain, above
//! $\sigma_b(\epsilon_{max})$: a damaged facet would heal. The same happens in option B's re-solve, whose
//! limit flag starts from an unloading–reloading anchor below $\epsilon_{max}$. With the offset the
//! committed limit point lies on $\sigma_b(\epsilon_{max})$ and the curve stays smooth (one shifted
//! argument) inside the increment. A deviation from the spec's literal holonomic rule (§4.3,
//! $\epsilon_{max}=\epsilon$), which heals in this case. At a committed increment
//! ([`commit`]): `UnloadReload` with $x>\max(x_{int},x_f)$ switches to `Limit` (anchor ← current point on
//! the curve); `Limit` with $x<x^c$ (it unloaded) switches to `UnloadReload` keeping the anchor at the
//! last point on the curve, so the new line is the true elastic unloading line; otherwise `Limit` moves
//! its anchor to the current point and `UnloadReload` keeps its history unchanged. Requiring
//! $x>x_f$ as well as $x>x_{int}$ keeps a facet that met the flat cap early from healing on the
//! holonomic limit curve.
//!
//! **Unloading inside the iterations** (option, [`LimitUnloading::Iterations`](super::LimitUnloading);
//! not the talk's rule): a `Limit` branch below its anchor, $x<x^c$, is evaluated as `UnloadReload`
//! with the same anchor — the value the commit would give it. The anchor lies on the limit curve,
//! so the line meets the limit at the anchor ($x_{int}=x^c$, $y_{int}=y^c$, $E_{int}$ the curve's slope
//! there) and the transition curve ends there with value $y^c$ and slope $E_{int}$: the two pieces
//! join $C^1$. A facet that unloads inside an increment then no longer climbs back up its
//! softening curve.

use crate::scalar::{Scalar, lift, max_re, min_re, re, zero};

use super::effective::EXP_ARG_MAX;

/// Path flag of one branch (spec §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum Path {
    /// Virgin elastic or unloading–reloading (transition curve).
    #[default]
    UnloadReload = 0,
    /// On the limit curve.
    Limit = 1,
}

/// Committed state of one branch: its path flag and the anchor of its unloading–reloading line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Anchor {
    pub path: Path,
    /// Strain magnitude of the anchor.
    pub x: f64,
    /// Stress magnitude of the anchor.
    pub y: f64,
}

/// Exponential limit curve $y_0\exp(k(\max(x,x_f)-x_0)/y_0)$ in the scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExpCurve<T> {
    pub y0: T,
    pub k: T,
    pub x0: T,
    /// Floor $x_f$ below which the curve is flat (softening); `None` for hardening.
    pub floor: Option<T>,
}

impl<T: Scalar> ExpCurve<T> {
    /// Value $y_b(x)$.
    #[inline]
    pub fn value(&self, x: T) -> T {
        let xe = match self.floor {
            Some(f) => max_re(x, f),
            None => x,
        };
        let a = self.k * (xe - self.x0) / self.y0;
        if re(a) > EXP_ARG_MAX {
            self.y0 * lift::<T>(EXP_ARG_MAX).exp()
        } else {
            self.y0 * a.exp()
        }
    }

    /// The same curve with another floor.
    #[inline]
    pub fn with_floor(mut self, floor: Option<T>) -> Self {
        self.floor = floor;
        self
    }

    /// Real-part copy of the curve parameters (for the Newton iterations).
    #[inline]
    fn real(&self) -> (f64, f64, f64) {
        (re(self.y0), re(self.k), re(self.x0))
    }
}

/// The transition data of an unloading–reloading branch.
#[derive(Clone, Copy, Debug)]
pub struct Transition<T> {
    pub x_start: T,
    pub x_int: T,
    pub y_int: T,
    pub e_int: T,
}

/// Value and slope of $g(x)=\ell(x)-y_b(x)$ in f64 (no floor: used beyond it).
#[inline]
fn g_real(x: f64, ly: f64, lx: f64, e: f64, (y0, k, x0): (f64, f64, f64)) -> (f64, f64) {
    let a = k * (x - x0) / y0;
    let (yb, dyb) = if a > EXP_ARG_MAX {
        (y0 * EXP_ARG_MAX.exp(), 0.0)
    } else {
        (y0 * a.exp(), k * a.exp())
    };
    (ly + e * (x - lx) - yb, e - dyb)
}

/// Newton iterations on the real parts, monotone from a start where $g\le0$, $g'>0$ on the concave
/// difference. Returns `None` if the slope becomes non-positive before the root (no intersection).
fn newton_real(mut x: f64, ly: f64, lx: f64, e: f64, c: (f64, f64, f64)) -> Option<f64> {
    for _ in 0..80 {
        let (g, gp) = g_real(x, ly, lx, e, c);
        if g >= 0.0 {
            return Some(x);
        }
        if gp.is_nan() || gp <= 0.0 {
            return None;
        }
        let dx = -g / gp;
        x += dx;
        if dx <= 1e-15 * x.abs().max(1e-300) {
            return Some(x);
        }
    }
    Some(x)
}

/// Intersection of the line through `anchor` (slope `e`) with the limit seen by the facet, and the
/// transition data with width `beta`. `None`: the line never meets the limit (hardening only).
pub fn transition<T: Scalar>(
    anchor: &Anchor,
    e: f64,
    curve: &ExpCurve<T>,
    beta: f64,
) -> Option<Transition<T>> {
    let (lx, ly) = (anchor.x, anchor.y);
    let line = |x: T| lift::<T>(ly) + (x - lx) * e;
    let (x_int, y_int, e_int) = match curve.floor {
        Some(xf) => {
            let cap = curve.value(xf);
            let x1 = lift::<T>(lx) + (cap - ly) / e;
            if re(x1) <= re(xf) {
                (x1, cap, curve.k * cap / curve.y0)
            } else {
                let xr = newton_real(re(xf), ly, lx, e, curve.real())?;
                let (x_int, y_int) = ift_step(xr, e, &line, curve);
                (x_int, y_int, curve.k * curve.value(x_int) / curve.y0)
            }
        }
        None => {
            let c = curve.real();
            let (g_a, gp_a) = g_real(lx, ly, lx, e, c);
            // usual starts: the anchor itself (unloaded from the limit curve: the root is there) or
            // the onset x0 of the curve (virgin line through the origin: E x0 = y0 exactly)
            let (g_0, gp_0) = g_real(c.2, ly, lx, e, c);
            // any point with g ≤ 0 < g' lies left of the first root of the concave g: take the
            // largest such candidate, else the zero of the line (where g = −y_b < 0)
            let ok_a = g_a <= 0.0 && gp_a > 0.0;
            let ok_0 = g_0 <= 0.0 && gp_0 > 0.0;
            let start = match (ok_a, ok_0) {
                (true, true) => lx.max(c.2),
                (true, false) => lx,
                (false, true) => c.2,
                (false, false) => lx - ly / e,
            };
            let xr = newton_real(start, ly, lx, e, c)?;
            let (x_int, y_int) = ift_step(xr, e, &line, curve);
            (x_int, y_int, curve.k * curve.value(x_int) / curve.y0)
        }
    };
    let x_start = x_int - y_int * beta / (abs_re(e_int) + e);
    Some(Transition {
        x_start,
        x_int,
        y_int,
        e_int,
    })
}

/// One Newton step in the scalar type at the real root `xr`: exact first derivatives of the root by
/// the implicit function theorem. Returns $(x_{int}, y_{u-r}(x_{int}))$.
#[inline]
fn ift_step<T: Scalar>(xr: f64, e: f64, line: &impl Fn(T) -> T, curve: &ExpCurve<T>) -> (T, T) {
    let x = lift::<T>(xr);
    let c = curve.with_floor(None);
    let g = line(x) - c.value(x);
    // the slope of g does not depend on the anchor
    let (_, gp) = g_real(xr, 0.0, 0.0, e, c.real());
    let x_int = x - g / gp;
    (x_int, line(x_int))
}

#[inline(always)]
fn abs_re<T: Scalar>(x: T) -> T {
    if re(x) < 0.0 { -x } else { x }
}

/// Stress magnitude on the unloading–reloading path: the transition curve of the module docs.
#[inline]
pub fn ur_value<T: Scalar>(x: T, anchor: &Anchor, e: f64, tr: Option<&Transition<T>>) -> T {
    let y_line = lift::<T>(anchor.y) + (x - anchor.x) * e;
    let Some(tr) = tr else {
        return max_re(y_line, zero());
    };
    let xr = re(x);
    if xr <= re(tr.x_start) {
        max_re(y_line, zero())
    } else if xr < re(tr.x_int) {
        let t = (x - tr.x_start) / (tr.x_int - tr.x_start);
        let w = (lift::<T>(1.0) - (t * std::f64::consts::PI).cos()) * 0.5;
        let y_tan = tr.y_int + tr.e_int * (x - tr.x_int);
        y_line * (lift::<T>(1.0) - w) + y_tan * w
    } else {
        max_re(tr.y_int + tr.e_int * (x - tr.x_int), zero())
    }
}

/// Stress magnitude on the limit path: $\min(E_{ur}x,\ y_b(x))$ with the curve's own floor.
#[inline]
pub fn lim_value<T: Scalar>(x: T, e: f64, curve: &ExpCurve<T>) -> T {
    min_re(x * e, curve.value(x))
}

/// Strain beyond which an unloading–reloading facet switches to the limit path at commit.
#[inline]
pub fn switch_point<T: Scalar>(tr: Option<&Transition<T>>, curve: &ExpCurve<T>) -> f64 {
    match tr {
        None => f64::INFINITY,
        Some(tr) => match curve.floor {
            Some(f) => re(tr.x_int).max(re(f)),
            None => re(tr.x_int),
        },
    }
}

/// Relative tolerance of the "it unloaded" test of a limit-path facet.
pub const UNLOAD_TOL: f64 = 1e-12;

/// The path switch of one branch at a committed strain magnitude `x` (spec §4.3). `switch_at` is
/// [`switch_point`] of the unloading–reloading evaluation and `y_lim` the limit-path stress at `x`.
/// Returns whether the flag changed.
#[inline]
pub fn commit(a: &mut Anchor, x: f64, switch_at: f64, y_lim: f64) -> bool {
    match a.path {
        Path::UnloadReload => {
            if x > switch_at {
                *a = Anchor {
                    path: Path::Limit,
                    x,
                    y: y_lim,
                };
                true
            } else {
                false
            }
        }
        Path::Limit => {
            if x < a.x - UNLOAD_TOL * a.x.abs() {
                a.path = Path::UnloadReload;
                true
            } else {
                *a = Anchor {
                    path: Path::Limit,
                    x,
                    y: y_lim,
                };
                false
            }
        }
    }
}

/// One branch ready to evaluate: its committed anchor, unloading–reloading slope, limit curve (floor
/// at $x_0$ for softening, none for hardening) and the floor of the limit seen on the
/// unloading–reloading path (the history cap $x_f$; `None` for hardening).
#[derive(Clone, Copy, Debug)]
pub struct Branch<T> {
    pub anchor: Anchor,
    pub e: f64,
    pub lim: ExpCurve<T>,
    pub ur_floor: Option<T>,
    pub beta: f64,
    /// Damage offset of the limit path, $d=\max(0,x_{max}^c-x^c)\ge0$ (module docs; 0 for hardening).
    pub lim_shift: f64,
    /// Whether a limit-path branch below its anchor is evaluated on its unloading–reloading path
    /// ([`LimitUnloading::Iterations`](super::params::LimitUnloading)).
    pub unload_in_iterations: bool,
}

/// Outcome of [`Branch::commit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Committed {
    /// Path after the switch rules.
    pub path: Path,
    /// New anchor `(x, y)` when it moved (limit path); `None`: keep the committed coordinates.
    pub moved: Option<(f64, f64)>,
    /// Whether the path flag changed.
    pub switched: bool,
}

impl<T: Scalar> Branch<T> {
    /// The transition data of the unloading–reloading path (`None`: the line never meets the limit).
    #[inline]
    pub fn transition(&self) -> Option<Transition<T>> {
        let ur = self.lim.with_floor(self.ur_floor);
        transition(&self.anchor, self.e, &ur, self.beta)
    }

    /// Stress magnitude at strain magnitude `x` for the frozen path flag.
    #[inline]
    pub fn value(&self, x: T) -> T {
        match self.anchor.path {
            Path::UnloadReload => ur_value(x, &self.anchor, self.e, self.transition().as_ref()),
            Path::Limit if self.unload_in_iterations && re(x) < self.anchor.x => {
                ur_value(x, &self.anchor, self.e, self.transition().as_ref())
            }
            Path::Limit => self.lim_shifted(x),
        }
    }

    /// The limit path with the damage offset: $\min(E_{ur}x,\ y_b(x+d))$.
    #[inline]
    fn lim_shifted(&self, x: T) -> T {
        if self.lim_shift > 0.0 {
            min_re(x * self.e, self.lim.value(x + lift::<T>(self.lim_shift)))
        } else {
            lim_value(x, self.e, &self.lim)
        }
    }
}

/// Which part of a branch a strain falls on (diagnostics).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Segment {
    /// Unloading–reloading line (including its zero-stress clamp), before the transition.
    Line,
    /// Inside the transition curve $x_s<x<x_{int}$.
    Blend,
    /// Beyond the intersection on the unloading–reloading path (tangent line).
    Tangent,
    /// On the limit path.
    Limit,
}

impl Branch<f64> {
    /// `after.value(x)`, where `after` is this branch rebuilt on the history that the commit `r` of
    /// this branch at the same `x` left: when the commit moved the anchor onto the limit path,
    /// the anchor's stress is returned if `after` would compute it by the same operations (the
    /// limit path at `x` with the same damage offset, which is no offset after a switch), saving
    /// a second evaluation of the limit curve; otherwise `after.value(x)`. Bit-identical to it.
    #[inline]
    pub fn value_after_commit(&self, r: &Committed, after: &Branch<f64>, x: f64) -> f64 {
        if let Some((xa, ya)) = r.moved {
            let used = if self.anchor.path == Path::Limit {
                self.lim_shift
            } else {
                0.0
            };
            if xa == x
                && after.anchor.path == Path::Limit
                && !(after.unload_in_iterations && x < after.anchor.x)
                && after.lim_shift == used
                && after.e == self.e
                && after.lim == self.lim
            {
                return ya;
            }
        }
        after.value(x)
    }

    /// The segment of the branch at strain magnitude `x`.
    pub fn segment(&self, x: f64) -> Segment {
        if self.anchor.path == Path::Limit {
            return Segment::Limit;
        }
        let ur = self.lim.with_floor(self.ur_floor);
        match transition(&self.anchor, self.e, &ur, self.beta) {
            None => Segment::Line,
            Some(tr) if x <= tr.x_start => Segment::Line,
            Some(tr) if x < tr.x_int => Segment::Blend,
            Some(_) => Segment::Tangent,
        }
    }

    /// The path switch at a converged strain magnitude `x` (rules of the module docs).
    pub fn commit(&self, x: f64) -> Committed {
        self.commit_and_value(x).0
    }

    /// [`Self::commit`], and the stress magnitude at `x` on the committed path when the branch's
    /// history is unchanged by it (it stays on its unloading–reloading path): `value(x)` computed from
    /// the same transition, so the caller need not rebuild the branch. `None` when the anchor moved or
    /// the flag switched; the value then needs the new history.
    #[inline]
    pub fn commit_and_value(&self, x: f64) -> (Committed, Option<f64>) {
        let mut a = self.anchor;
        let (switched, value) = match self.anchor.path {
            Path::UnloadReload => {
                let ur = self.lim.with_floor(self.ur_floor);
                let tr = transition(&self.anchor, self.e, &ur, self.beta);
                // a switch happens beyond the history cap, where the holonomic curve is the
                // damaged one; its stress is needed only then
                let switch_at = switch_point(tr.as_ref(), &ur);
                if x > switch_at {
                    let switched = commit(&mut a, x, switch_at, lim_value(x, self.e, &self.lim));
                    (switched, None)
                } else {
                    (false, Some(ur_value(x, &self.anchor, self.e, tr.as_ref())))
                }
            }
            Path::Limit => (commit(&mut a, x, f64::INFINITY, self.lim_shifted(x)), None),
        };
        let moved = (a.path == Path::Limit).then_some((a.x, a.y));
        (
            Committed {
                path: a.path,
                moved,
                switched,
            },
            value,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn soft(y0: f64, h: f64, e: f64, floor: f64) -> ExpCurve<f64> {
        ExpCurve {
            y0,
            k: -h,
            x0: y0 / e,
            floor: Some(floor),
        }
    }

    #[test]
    fn virgin_softening_intersection_is_the_peak() {
        let (e, y0, h) = (1.0e4, 3.0, 500.0);
        let c = soft(y0, h, e, y0 / e);
        let tr = transition(&Anchor::default(), e, &c, 0.1).unwrap();
        assert_eq!(tr.x_int, y0 / e);
        assert_eq!(tr.y_int, y0);
        assert!((tr.e_int + h).abs() < 1e-12 * h);
        // C1 at both ends of the blend: one-sided slopes agree to FD accuracy
        for xc in [tr.x_start, tr.x_int] {
            let d = 1e-9 * xc;
            let f = |x: f64| ur_value(x, &Anchor::default(), e, Some(&tr));
            let left = (f(xc) - f(xc - d)) / d;
            let right = (f(xc + d) - f(xc)) / d;
            assert!((left - right).abs() < 1e-4 * e, "{left} {right}");
        }
    }

    #[test]
    fn newton_root_beyond_the_floor() {
        // anchor below the curve at the floor: the line meets the decreasing curve later
        let (e, y0, h) = (1.0e4, 3.0, 500.0);
        let c = soft(y0, h, e, y0 / e);
        let a = Anchor {
            path: Path::UnloadReload,
            x: 4e-4,
            y: 0.5,
        };
        let tr = transition(&a, e, &c, 0.1).unwrap();
        let line = 0.5 + e * (tr.x_int - 4e-4);
        assert!(
            (line - c.value(tr.x_int)).abs() < 1e-12,
            "{line} {}",
            c.value(tr.x_int)
        );
        assert!(tr.x_int > y0 / e);
    }

    #[test]
    fn hardening_virgin_root_is_the_yield_point() {
        let (e, y0, h) = (5.0e4, 120.0, 2.0e4);
        let c = ExpCurve {
            y0,
            k: h,
            x0: y0 / e,
            floor: None,
        };
        let tr = transition(&Anchor::default(), e, &c, 0.1).unwrap();
        assert!((tr.x_int - y0 / e).abs() < 1e-15);
        assert!((tr.e_int - h).abs() < 1e-9 * h);
    }
}
