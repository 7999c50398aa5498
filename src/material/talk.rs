//! The talk's facet law (spec Law B, §3.3) with the material-response-continuity changes of §4.
//!
//! Effects ([`effects`](super::effects)) are the type parameters `TalkLaw<Fracture, Compression,
//! Friction>`, each [`On`] or [`Off`](super::Off).
//!
//! **Elastic boundary** $\sigma_0(\omega)$: the talk's ellipse ([`Ellipse`]). Element modulus $E=E_0$
//! (aggregate and matrix share one modulus, §3.3).
//!
//! **Regularization** (§3.3): $l_t=2EG_t/\sigma_t^2$, $K_t=2E/(l_t/l_e-1)$; $l_s=2\alpha EG_s/\sigma_s^2$,
//! $K_s=2\alpha E/(l_s/l_e-1)$. **Snap-back guard** (the spec's PROPOSAL, Law A's rule): if
//! $l_e\ge\chi l_t$ ($\chi=0.99$) then $K_t=2E/(1/\chi-1)$ and $\sigma_t\leftarrow\sigma_t\sqrt{\chi l_t/l_e}$, which
//! keeps $l_e(\sigma_t^2/2E+\sigma_t^2/K_t)=G_t$; likewise for shear with $l_s$, $K_s$, $\sigma_s$, $G_s$.
//!
//! **Tension–shear**, $\epsilon_N\ge0$ (effect `fracture`), in effective quantities: limit curve
//! $\sigma_b=\sigma_0\exp(-H\langle\epsilon_{max}-\epsilon_0\rangle/\sigma_0)$, $\epsilon_0=\sigma_0/E$, with
//! $$H(\omega)=\frac{K_s}{\alpha}+\Big(K_t-\frac{K_s}{\alpha}\Big)\Big(\frac{2\omega}{\pi}\Big)^{n_t}.$$
//! The spec writes $K_s$ for the pure-shear end; $K_s$ is a modulus of $\sigma_T$ against $\epsilon_T$,
//! and on the effective curve at $\omega=0$ ($\epsilon=\sqrt\alpha\epsilon_T$, $\sigma=\sigma_T/\sqrt\alpha$) it
//! reads $K_s/\alpha$ — as in Law A's $H_s/\alpha$. With $K_s/\alpha$ pure shear dissipates exactly $G_s$ and
//! the tension side meets the compressive shear branch at $\omega=0$ with the same peak $\sigma_s$ and
//! modulus $K_s$. Radial recovery: $\sigma_N=\sigma\epsilon_N/\epsilon$, $\sigma_{M,L}=\alpha\sigma\epsilon_{M,L}/\epsilon$.
//!
//! **Compression**, $\epsilon_N<0$. Normal (effect `compression`), in magnitudes: limit
//! $\bar\sigma_c\exp(H_c(-\epsilon_N-\bar\sigma_c/E)/\bar\sigma_c)$ with
//! $H_c=H_{c0}/(1+\kappa_{c2}\langle r_{DV}-\kappa_{c1}\rangle)$, $r_{DV}=\epsilon_D/\epsilon_V$,
//! $\epsilon_D=\epsilon_N-\epsilon_V$, and $H_c=0$ (perfectly plastic) for $\epsilon_V\ge0$; written as
//! $H_{c0}\epsilon_V/(\epsilon_V+\kappa_{c2}(\epsilon_D-\kappa_{c1}\epsilon_V))$ so that nothing is divided by
//! $\epsilon_V\to0$. The kinematics supplies the per-tet mean $(V-V_0)/(3V_0)$ (spec PROPOSAL); the law reads
//! it in the convention of [`TalkOptions::volumetric_strain`](super::params::VolumetricStrain): by
//! default $(V-V_0)/V_0$ (three times the mean), the definition the talk's $\kappa_{c1},\kappa_{c2}$ were
//! calibrated with — a deviation from the spec's per-tet PROPOSAL for this law, because with the
//! mean strain the calibrated $\kappa_c$ act at a third of the intended volumetric strain. Shear (effect `fracture`): limit
//! $\tau_0\exp(-H_T\langle\epsilon_{T,max}-\tau_0/(\alpha E)\rangle/\tau_0)$; with `friction`,
//! $\tau_0=\sigma_0(\omega)\sqrt\alpha\cos\omega$ and $H_T=K_s(1-(2|\omega|/\pi)^{n_c})$ (spec §3.3); without it the
//! pure-shear values $\tau_0=\sigma_s$, $H_T=K_s$. Its history is the tension–shear history read in shear
//! quantities ([`TensionShear`]), and its $\epsilon_{T,max}$ is $\epsilon_{max}/\sqrt\alpha$, so the two sides
//! agree at $\epsilon_N=0$ for every history. $\sigma_{M,L}=\sigma_T\epsilon_{M,L}/\epsilon_T$.
//!
//! **Continuity** (§4): every branch (tension effective stress, compressive normal stress,
//! compressive shear stress) is evaluated by [`transition`](super::transition) with its path flag frozen
//! during iterations: the trigonometric transition curve on the unloading–reloading path, the
//! holonomic limit curve on the limit path. [`FacetLaw::update`] applies the adaptive path switch at
//! a converged increment (§4.3, option A by default; [`FacetLaw::with_flags_of`] serves option B).
//! The history maxima $\epsilon_{N,max},\epsilon_{T,max}$ move only on the limit path, so committing an
//! unloading–reloading state without a switch leaves the history unchanged. The limit path carries
//! the damage offset $\epsilon_{max}-\epsilon^c$ of the anchor (tension; divided by $\sqrt\alpha$ in shear),
//! so that a non-proportional path or option B's re-solve cannot lift a facet above
//! $\sigma_b(\epsilon_{max})$ (see [`transition`](super::transition)).
//!
//! **Safeguards** (§3.5): see [`effective`](super::effective); $(2\omega/\pi)^{n}$ uses the regularized
//! power (chord below $0.01$).

use super::boundary::Ellipse;
use super::effective::{Effective, elastic_stress};
use super::effects::{On, Toggle};
use super::history::{BranchFlags, CompressionNormal, TalkHistory, TensionShear};
use super::params::{TalkOptions, TalkParams};
use super::transition::{Anchor, Branch, ExpCurve, Path, Segment, commit};
use super::{FacetGeom, FacetLaw, FacetStrain, Update};
use crate::error::MaterialError;
use crate::scalar::{Scalar, lift, max_re, re, zero};
use std::f64::consts::FRAC_2_PI;
use std::marker::PhantomData;

pub use super::regularize::SNAP_BACK_CHI;
use super::regularize::{check_length, snap_back_guard};

/// Shear strains below this use the shear slope at zero (no division by $\epsilon_T$).
const SHEAR_TINY: f64 = 1e-150;

/// The talk's law with effects `Fr` (fracture), `Co` (compression), `Fc` (friction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TalkLaw<Fr: Toggle = On, Co: Toggle = On, Fc: Toggle = On> {
    params: TalkParams,
    options: TalkOptions,
    alpha: f64,
    sqrt_alpha: f64,
    e: f64,
    sigma_c: f64,
    h_c0: f64,
    _fx: PhantomData<(Fr, Co, Fc)>,
}

/// Per-facet constants of the talk's law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TalkConsts {
    /// Element length $l_e$ (mm).
    pub length: f64,
    /// Tensile strength after the snap-back guard.
    pub sigma_t: f64,
    /// Shear strength after the snap-back guard.
    pub sigma_s: f64,
    /// Tensile softening modulus $K_t$.
    pub k_t: f64,
    /// Shear softening modulus $K_s$.
    pub k_s: f64,
    /// Elastic boundary with the guarded strengths.
    pub ellipse: Ellipse,
    /// Whether the tensile snap-back guard is active ($l_e\ge\chi l_t$).
    pub brittle_t: bool,
    /// Whether the shear snap-back guard is active ($l_e\ge\chi l_s$).
    pub brittle_s: bool,
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> TalkLaw<Fr, Co, Fc> {
    /// Validating constructor.
    pub fn new(params: TalkParams, options: TalkOptions) -> Result<Self, MaterialError> {
        params.validate_domain()?;
        options.validate()?;
        Ok(Self {
            params,
            options,
            alpha: params.alpha,
            sqrt_alpha: params.alpha.sqrt(),
            e: params.e0,
            sigma_c: params.sigma_c0,
            h_c0: params.h_c0(),
            _fx: PhantomData,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TalkParams {
        &self.params
    }

    /// The options (transition width).
    pub fn options(&self) -> &TalkOptions {
        &self.options
    }

    /// Elastic boundary $\sigma_0(\omega)$ of a facet, in f64 (for reports and tests).
    pub fn sigma0(&self, c: &TalkConsts, omega: f64) -> f64 {
        let (s, co) = omega.sin_cos();
        c.ellipse.sigma0(s, co * co)
    }

    /// The segment each active, simulated branch is on at strain `e` (diagnostics and tests):
    /// `[tension, compressive normal, compressive shear]`, `None` where the branch is inactive at this
    /// strain or its effect is off.
    pub fn segments(
        &self,
        c: &TalkConsts,
        e: &FacetStrain<f64>,
        h: &TalkHistory<Fr, Co>,
    ) -> [Option<Segment>; 3] {
        let Some(k) = Effective::new(e, self.alpha, self.sqrt_alpha) else {
            return [None; 3];
        };
        if e.n >= 0.0 {
            [
                Fr::ON.then(|| {
                    self.tension_branch(c, &k, &h.tension_shear())
                        .segment(k.eps)
                }),
                None,
                None,
            ]
        } else {
            [
                None,
                Co::ON.then(|| {
                    self.compression_branch(e, &h.compression_normal())
                        .segment(-e.n)
                }),
                (Fr::ON && k.et > SHEAR_TINY)
                    .then(|| self.shear_branch(c, &k, &h.tension_shear()).segment(k.et)),
            ]
        }
    }

    /// Tension–shear branch in effective quantities.
    #[inline]
    fn tension_branch<T: Scalar>(
        &self,
        c: &TalkConsts,
        k: &Effective<T>,
        ts: &TensionShear,
    ) -> Branch<T> {
        let s0 = c.ellipse.sigma0(k.sin, k.cos2);
        let x0 = s0 / self.e;
        let ks_a = c.k_s / self.alpha;
        let h = reg01(k.omega * FRAC_2_PI, self.params.n_t) * (c.k_t - ks_a) + ks_a;
        let lim = ExpCurve {
            y0: s0,
            k: -h,
            x0,
            floor: Some(x0),
        };
        let xm = max_re(lift::<T>(ts.eps_max(self.alpha)), x0);
        Branch {
            anchor: ts.anchor,
            e: self.e,
            lim,
            ur_floor: Some(xm),
            beta: self.options.transition_width,
            lim_shift: (ts.eps_max(self.alpha) - ts.anchor.x).max(0.0),
        }
    }

    /// Compressive shear branch in shear quantities (anchor mapped from the tension–shear history).
    #[inline]
    fn shear_branch<T: Scalar>(
        &self,
        c: &TalkConsts,
        k: &Effective<T>,
        ts: &TensionShear,
    ) -> Branch<T> {
        let et_mod = self.alpha * self.e;
        let (tau0, h) = if Fc::ON {
            let s0 = c.ellipse.sigma0(k.sin, k.cos2);
            let cos = k.et * self.sqrt_alpha / k.eps;
            let w = -k.omega * FRAC_2_PI;
            (
                s0 * cos * self.sqrt_alpha,
                (lift::<T>(1.0) - reg01(w, self.params.n_c)) * c.k_s,
            )
        } else {
            (lift::<T>(c.sigma_s), lift::<T>(c.k_s))
        };
        let x0 = tau0 / et_mod;
        let lim = ExpCurve {
            y0: tau0,
            k: -h,
            x0,
            floor: Some(x0),
        };
        let xm = max_re(lift::<T>(ts.eps_max(self.alpha) / self.sqrt_alpha), x0);
        let anchor = Anchor {
            path: ts.anchor.path,
            x: ts.anchor.x / self.sqrt_alpha,
            y: ts.anchor.y * self.sqrt_alpha,
        };
        Branch {
            anchor,
            e: et_mod,
            lim,
            ur_floor: Some(xm),
            beta: self.options.transition_width,
            lim_shift: ((ts.eps_max(self.alpha) - ts.anchor.x) / self.sqrt_alpha).max(0.0),
        }
    }

    /// Compressive normal branch in magnitudes.
    #[inline]
    fn compression_branch<T: Scalar>(
        &self,
        e: &FacetStrain<T>,
        cn: &CompressionNormal,
    ) -> Branch<T> {
        let ev = e.v * lift::<T>(self.options.volumetric_strain.factor());
        let h = self.hardening_modulus(e.n, ev);
        let lim = ExpCurve {
            y0: lift::<T>(self.sigma_c),
            k: h,
            x0: lift::<T>(self.sigma_c / self.e),
            floor: None,
        };
        Branch {
            anchor: cn.anchor,
            e: self.e,
            lim,
            ur_floor: None,
            beta: self.options.transition_width,
            lim_shift: 0.0,
        }
    }

    /// $H_c=H_{c0}/(1+\kappa_{c2}\langle\epsilon_D/\epsilon_V-\kappa_{c1}\rangle)$ for $\epsilon_V<0$, else 0.
    #[inline]
    fn hardening_modulus<T: Scalar>(&self, en: T, ev: T) -> T {
        let (n, v) = (re(en), re(ev));
        // εV ≥ 0 (and εV → 0⁻ within round-off of εN): perfectly plastic; H_c → 0 continuously there.
        if v >= -1e-12 * n.abs() || n.abs() < super::effective::TINY_STRAIN {
            return zero();
        }
        let ed = en - ev;
        let (k1, k2) = (self.params.kappa_c1, self.params.kappa_c2);
        if re(ed) / v <= k1 {
            lift(self.h_c0)
        } else {
            ev * self.h_c0 / (ev + (ed - ev * k1) * k2)
        }
    }

    /// $\sigma_{M,L}$ on the compression side.
    #[inline]
    fn compressive_shear<T: Scalar>(
        &self,
        c: &TalkConsts,
        k: &Effective<T>,
        e: &FacetStrain<T>,
        ts: &TensionShear,
    ) -> [T; 2] {
        let et_mod = self.alpha * self.e;
        if re(k.et) <= SHEAR_TINY {
            // slope of the shear branch at ε_T = 0⁺: zero inside a residual-strain clamp, else αE
            let a = &ts.anchor;
            let r0 = if a.path == Path::UnloadReload && a.y < self.e * a.x * (1.0 - 1e-12) {
                0.0
            } else {
                et_mod
            };
            return [e.m * r0, e.l * r0];
        }
        let y = self.shear_branch(c, k, ts).value(k.et);
        let r = y / k.et;
        [e.m * r, e.l * r]
    }
}

/// Regularized $(x)^n$ for $x=2|\omega|/\pi$ clamped to $[0,1]$.
#[inline]
fn reg01<T: Scalar>(x: T, n: f64) -> T {
    let xr = re(x);
    if xr >= 1.0 {
        lift(1.0)
    } else if xr <= 0.0 {
        zero()
    } else {
        super::effective::reg_pow(x, n)
    }
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> FacetLaw for TalkLaw<Fr, Co, Fc> {
    type Consts = TalkConsts;
    type History = TalkHistory<Fr, Co>;
    const USES_VOLUMETRIC: bool = Co::ON;

    fn name(&self) -> &'static str {
        "talk"
    }

    fn prepare(&self, geom: &FacetGeom) -> Result<TalkConsts, MaterialError> {
        let le = check_length(geom.length)?;
        let p = &self.params;
        let (sigma_t, k_t, brittle_t) = snap_back_guard(le, p.l_t(), 2.0 * self.e, p.sigma_t);
        let (sigma_s, k_s, brittle_s) =
            snap_back_guard(le, p.l_s(), 2.0 * self.alpha * self.e, p.sigma_s());
        Ok(TalkConsts {
            length: le,
            sigma_t,
            sigma_s,
            k_t,
            k_s,
            ellipse: Ellipse::new(sigma_t, sigma_s, self.sigma_c, self.alpha),
            brittle_t,
            brittle_s,
        })
    }

    #[inline]
    fn stress<T: Scalar>(&self, c: &TalkConsts, e: &FacetStrain<T>, h: &Self::History) -> [T; 3] {
        let et_mod = self.alpha * self.e;
        if !Fr::ON && !Co::ON {
            return elastic_stress(e, self.e, et_mod);
        }
        if re(e.n) >= 0.0 {
            if !Fr::ON {
                return elastic_stress(e, self.e, et_mod);
            }
            let Some(k) = Effective::new(e, self.alpha, self.sqrt_alpha) else {
                return elastic_stress(e, self.e, et_mod);
            };
            let y = self.tension_branch(c, &k, &h.tension_shear()).value(k.eps);
            let r = y / k.eps;
            let ra = r * self.alpha;
            [e.n * r, e.m * ra, e.l * ra]
        } else {
            let sn = if Co::ON {
                -self
                    .compression_branch(e, &h.compression_normal())
                    .value(-e.n)
            } else {
                e.n * self.e
            };
            let [sm, sl] = if Fr::ON {
                match Effective::new(e, self.alpha, self.sqrt_alpha) {
                    Some(k) => self.compressive_shear(c, &k, e, &h.tension_shear()),
                    None => [e.m * et_mod, e.l * et_mod],
                }
            } else {
                [e.m * et_mod, e.l * et_mod]
            };
            [sn, sm, sl]
        }
    }

    fn update(
        &self,
        c: &TalkConsts,
        e: &FacetStrain<f64>,
        h: &Self::History,
    ) -> Update<Self::History> {
        let mut ts = h.tension_shear();
        let mut cn = h.compression_normal();
        let mut switched = false;
        // a branch that is not active at this strain has unloaded (magnitude 0)
        let unload = |a: &mut Anchor| commit(a, 0.0, f64::INFINITY, 0.0);
        match Effective::new(e, self.alpha, self.sqrt_alpha) {
            None => {
                if Fr::ON {
                    switched |= unload(&mut ts.anchor);
                }
                if Co::ON {
                    switched |= unload(&mut cn.anchor);
                }
            }
            Some(k) if e.n >= 0.0 => {
                if Fr::ON {
                    let r = self.tension_branch(c, &k, &ts).commit(k.eps);
                    ts.anchor.path = r.path;
                    if let Some((x, y)) = r.moved {
                        ts.anchor.x = x;
                        ts.anchor.y = y;
                        ts.eps_n_max = ts.eps_n_max.max(e.n);
                        ts.eps_t_max = ts.eps_t_max.max(k.et);
                    }
                    switched |= r.switched;
                }
                if Co::ON {
                    switched |= unload(&mut cn.anchor);
                }
            }
            Some(k) => {
                if Co::ON {
                    let r = self.compression_branch(e, &cn).commit(-e.n);
                    cn.anchor.path = r.path;
                    if let Some((x, y)) = r.moved {
                        cn.anchor.x = x;
                        cn.anchor.y = y;
                    }
                    switched |= r.switched;
                }
                if Fr::ON {
                    if k.et <= SHEAR_TINY {
                        switched |= unload(&mut ts.anchor);
                    } else {
                        let r = self.shear_branch(c, &k, &ts).commit(k.et);
                        ts.anchor.path = r.path;
                        if let Some((x, y)) = r.moved {
                            ts.anchor.x = x * self.sqrt_alpha;
                            ts.anchor.y = y / self.sqrt_alpha;
                            ts.eps_t_max = ts.eps_t_max.max(k.et);
                        }
                        switched |= r.switched;
                    }
                }
            }
        }
        let history = TalkHistory::from_parts(ts, cn);
        Update {
            stress: self.stress(c, e, &history),
            history,
            switched,
        }
    }

    fn elastic_moduli(&self, _c: &TalkConsts) -> [f64; 3] {
        let et = self.alpha * self.e;
        [self.e, et, et]
    }

    fn flags(&self, h: &Self::History) -> BranchFlags {
        h.flags()
    }

    fn with_flags_of(&self, committed: &Self::History, trial: &Self::History) -> Self::History {
        let mut ts = committed.tension_shear();
        let mut cn = committed.compression_normal();
        ts.anchor.path = trial.tension_shear().anchor.path;
        cn.anchor.path = trial.compression_normal().anchor.path;
        TalkHistory::from_parts(ts, cn)
    }
}
