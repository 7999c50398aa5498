//! Cusatis et al. 2011 (spec Law A, §3.2), evaluated as the reference ABAQUS VUMAT and its public ports
//! (jax-ldpm `constitutive.py`, Chrono `ChMaterialVECT.cpp`) evaluate it: the literature reference law,
//! with its own incremental unloading rules and no transition curve or path flags (those are the
//! talk's changes, in [`TalkLaw`](super::TalkLaw)).
//!
//! Effects as in [`effects`](super::effects): `Cusatis2011<Fracture, Compression, Friction>`.
//!
//! **Tension and shear**, $\epsilon_N>0$ (`fracture`): boundary $\sigma_0(\omega)$, the parabola of
//! [`parabola_sigma0`] through $(\sigma_t,0)$ and $(0,\sigma_s)$ in $(\sigma_N,\sigma_T)$; $l_t$ given,
//! $H_t=2E_0/(l_t/l_e-1)$, $H_s=r_sE_0$, $H_0(\omega)=H_s/\alpha+(H_t-H_s/\alpha)(2\omega/\pi)^{n_t}$,
//! $\sigma_{bt}=\sigma_0\exp(-H_0\langle\epsilon_{max}-\epsilon_0\rangle/\sigma_0)$, $\epsilon_0=\sigma_0/E_0$, with
//! $\epsilon_{max}=\sqrt{\epsilon_{N,max}^2+\alpha\epsilon_{T,max}^2}$ including the current strain,
//! $\sigma_{bt}=0$ if $\epsilon<k_t(\epsilon_{max}-\sigma_{bt}/E_0)$, and
//! $\sigma=\min(\max(\sigma^c+E_0(\epsilon-\epsilon^c),0),\sigma_{bt})$ from the last converged tension state;
//! radial recovery (§3.1).
//!
//! **Snap-back guard** ([`snap_back_guard`], $\chi=0.99$): for $l_e\ge\chi l_t$, $H_t=2E_0/(1/\chi-1)$ and
//! $\sigma_t\leftarrow\sigma_t\sqrt{\chi l_t/l_e}$, which keeps $G_t$ in pure tension. The shear strength is
//! set by [`GuardShear`] (parameter `guard_shear`): by default ([`GuardShear::Unscaled`], the reference's)
//! $\sigma_s=r_{st}\sigma_t$ with the *unscaled* $\sigma_t$, so the parabola runs from the reduced
//! $(\sigma_t\sqrt{\chi l_t/l_e},0)$ to the full $(0,\sigma_s)$; with [`GuardShear::Scaled`] $\sigma_s$ is scaled
//! by the same factor, in the tension boundary and in the compressive cohesion below, so that every
//! mode dissipates what it would in an element of length $\chi l_t$ and the boundary keeps its shape.
//!
//! **Compression**, $\epsilon_N\le0$. Normal (`compression`): $\epsilon_D=\epsilon_N-\epsilon_V$,
//! $\epsilon_{DV}=\epsilon_V+\beta\epsilon_D$, $\epsilon_{c0}=\sigma_{c0}/E_0$, $\epsilon_{c1}=\kappa_{c0}\epsilon_{c0}$,
//! $\epsilon_{V0}=\kappa_{c3}\epsilon_{c0}$, $r_{DV}=-|\epsilon_D|/(\epsilon_V-\epsilon_{V0})$ ($\epsilon_V\le0$) or
//! $|\epsilon_D|/\epsilon_{V0}$, $H_c=(H_{c0}-H_{c1})/(1+\kappa_{c2}\langle r_{DV}-\kappa_{c1}\rangle)+H_{c1}$,
//! $\sigma_{bc}$ piecewise (plateau, linear hardening, exponential beyond $\epsilon_{c1}$), unloading modulus
//! $E_0$ or $E_d$, $\sigma_N=\min(\max(\sigma_N^c+E_{Nc}(\epsilon_N-\epsilon_N^c),-\sigma_{bc}),0)$.
//!
//! Shear (`fracture`): elastic predictor $\sigma^{tr}_{M,L}=\sigma^c_{M,L}+\alpha E_0(\epsilon_{M,L}-\epsilon^c_{M,L})$
//! and radial return to $\sigma_{bs}$. The cohesive part is damaged by the same maximum effective
//! strain as the tension side,
//! $$\sigma_{sd}=\sigma_s\exp\!\Big(-\frac{H_s}{\sigma_s}\Big\langle\frac{\epsilon_{max}}{\sqrt\alpha}-\frac{\sigma_s}{\alpha E_0}\Big\rangle\Big),
//! \qquad \epsilon_{max}=\sqrt{\epsilon_{N,max}^2+\alpha\epsilon_{T,max}^2}$$
//! ($\epsilon_{T,max}$ including the current $\epsilon_T$; $\sigma_{sd}=\sigma_s$ for $r_s=0$). With `friction`
//! $\sigma_{bs}=\sigma_{sd}+(\mu_0-\mu_\infty)\sigma_{N0}-\mu_\infty\sigma_N-(\mu_0-\mu_\infty)\sigma_{N0}e^{\sigma_N/\sigma_{N0}}$
//! (current $\sigma_N$), without it $\sigma_{bs}=\sigma_{sd}$. At $\omega\to0^+$ the tension side gives
//! $\sigma_T=\sqrt\alpha\,\sigma_{bt}$ with $\sigma_0\to\sigma_s/\sqrt\alpha$, $H_0\to H_s/\alpha$ and
//! $\epsilon_{max}-\epsilon_0=\sqrt\alpha(\epsilon_{max}/\sqrt\alpha-\sigma_s/(\alpha E_0))$: the same
//! $\sigma_{sd}$, so on the boundary the shear stress is continuous across $\epsilon_N=0$ at fixed damage.
//! Sheared to separation at $\epsilon_N=0$ a facet dissipates, per unit area,
//! $G_s=l_e\big(\sigma_s^2/(2\alpha E_0)+\sigma_s^2/H_s\big)$: $H_s$ is not regularized by $l_e$ (the
//! reference's choice), so this $G_s$ grows with the element length.
//!
//! History: the tension state (maxima, last converged effective strain and stress), updated at
//! tension commits; the compressive normal state, updated at compression commits; the shear stress and
//! strain, updated at every commit.
//!
//! **Where this law departs from the reference**, and why:
//! 1. *Two normal histories.* The reference carries one state $(\epsilon^c,\sigma^c)$ for both sides. Its
//!    first compressive increment after tension, from $(\epsilon_p>0,\sigma_p\ge0)$, gives
//!    $\sigma_N=\sigma_p+E_0(\epsilon_N-\epsilon_p)$, an offset $\sigma_p-E_0\epsilon_p$ that depends on where the
//!    last tensile step fell and stays through the compressive excursion; back in tension its trial
//!    starts from the compressive state read as an effective stress, $|\sigma_N^c|+E_0(\epsilon-|\epsilon_N^c|)$.
//!    Here the compressive normal stress continues from the last compression commit (from zero on a
//!    first crossing: $\sigma_N=E_0\epsilon_N$ whatever the steps), and the tension trial from the last
//!    tension commit, so on a tension–compression–tension path the crack reopens along its last
//!    tensile unloading line — through the point where it reached zero stress, or, when the last tensile
//!    commit sat on the zero-stress clamp, through that commit's strain (the clamp moves the anchor as
//!    it does within the tension side of the reference). Both readings agree in the limit of small
//!    steps across $\epsilon_N=0$ (the last commit on either side then tends to zero strain and stress);
//!    with finite steps ours keeps the compressive response independent of where the steps fall
//!    (`tension_compression_tension_keeps_two_normal_histories` in `tests/material_cusatis2011.rs`
//!    prints both: −17.20 MPa here at $\epsilon_N=-5\epsilon_0$ for 8 and 37 steps per leg, −20.64 and
//!    −17.85 MPa with one state).
//!    The shear state is shared, as in the reference. Off the boundary (unloaded shear) the two sides
//!    can differ across $\epsilon_N=0$ for this reason.
//! 2. *The power* $(2\omega/\pi)^{n_t}$ ($n_t<1$, infinite slope at $\omega=0$) is [`PowC1`]: exact for
//!    $2\omega/\pi\ge$ [`POW_C1_BELOW`] ($\omega\ge0.009°$), the $C^1$ quadratic below, which lies between 0
//!    and the power, so $H_0$ differs from the reference's by at most $(H_t-H_s/\alpha)\,10^{-4n_t}$
//!    (2.5 % of $H_t$ for $n_t=0.4$) and only below 0.009°. Without it the tangent is infinite at
//!    $\omega=0$ and dual numbers give NaN there.
//! 3. *The boundary near* $\cos\omega=0$: the rationalized parabola needs no cut-off; jax-ldpm sets
//!    $\sigma_0=\sigma_t$ for $\cos\omega\le10^{-3}$ (the VUMAT for $\le10^{-15}$), a relative difference below
//!    $\alpha\cos^2\omega/r_{st}^2\le4\cdot10^{-8}$ for the built-in sets.
//! 4. *Not implemented*: deletion of facets with $\epsilon_V>0.2$ (jax-ldpm, VUMAT), rate effects
//!    ($F_{dyn}=1$ there too), the crack-opening and energy diagnostics of the state vector.
//! 5. *Protocol*: the stress is a pure function of the committed history (spec §3.4); the reference
//!    updates its state at every call, which is the same for an explicit step and for the converged
//!    increment of a static one.
//! 6. Ties at branch thresholds ($\epsilon=k_t(\ldots)$, $-\sigma_N^c=\sigma_{c0}$) are decided with the
//!    opposite strictness in places; effective strains below [`TINY_STRAIN`](super::effective::TINY_STRAIN)
//!    use $\sigma=D\epsilon$. Neither changes a value above round-off.
//!
//! Chrono's `ChMaterialVECT` (as read in the public repository) differs from the VUMAT itself: no
//! snap-back guard (negative $H_t$ for $l_e>l_t$), no cohesive damage in compression, and the friction
//! cap evaluated with the previous step's $\sigma_N$. With $r_s=0$, $l_e<l_t$ and small steps it
//! agrees with this law.

use super::boundary::parabola_sigma0;
use super::effective::{
    Effective, POW_C1_BELOW, PowC1, abs_re, elastic_stress, exp_capped, safe_sqrt,
};
use super::effects::{On, Toggle};
use super::params::{CusatisParams, GuardShear};
use super::regularize::{SNAP_BACK_CHI, check_length, snap_back_guard};
use super::{FacetGeom, FacetLaw, FacetStrain, Update};
use crate::error::MaterialError;
use crate::scalar::{Scalar, lift, max_re, min_re, re, zero};
use std::f64::consts::FRAC_2_PI;
use std::marker::PhantomData;

/// Cusatis et al. 2011 with effects `Fr` (fracture), `Co` (compression), `Fc` (friction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cusatis2011<Fr: Toggle = On, Co: Toggle = On, Fc: Toggle = On> {
    params: CusatisParams,
    alpha: f64,
    sqrt_alpha: f64,
    /// $(2\omega/\pi)^{n_t}$, regularized below [`POW_C1_BELOW`].
    pow: PowC1,
    _fx: PhantomData<(Fr, Co, Fc)>,
}

/// Per-facet constants of Law A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CusatisConsts {
    pub length: f64,
    /// Tensile strength after the snap-back guard.
    pub sigma_t: f64,
    /// Shear strength: $r_{st}$ times the unscaled or the scaled $\sigma_t$ ([`GuardShear`]).
    pub sigma_s: f64,
    /// Tensile softening modulus $H_t$.
    pub h_t: f64,
    /// Whether the snap-back guard is active.
    pub brittle: bool,
}

/// Tension state of Law A.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TensionA {
    pub eps_n_max: f64,
    pub eps_t_max: f64,
    /// Last converged effective strain on the tension side.
    pub eps: f64,
    /// Last converged effective stress on the tension side.
    pub sig: f64,
    /// Last converged shear stresses $\sigma_M,\sigma_L$.
    pub sig_ml: [f64; 2],
    /// Last converged shear strains $\epsilon_M,\epsilon_L$.
    pub eps_ml: [f64; 2],
}

/// Compressive normal state of Law A.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompressionA {
    pub eps_n: f64,
    pub sig_n: f64,
}

/// History of Law A.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CusatisHistory<Fr: Toggle, Co: Toggle> {
    pub fracture: Fr::Slot<TensionA>,
    pub compression: Co::Slot<CompressionA>,
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> Cusatis2011<Fr, Co, Fc> {
    /// Validating constructor.
    pub fn new(params: CusatisParams) -> Result<Self, MaterialError> {
        params.validate_domain()?;
        Ok(Self {
            params,
            alpha: params.alpha,
            sqrt_alpha: params.alpha.sqrt(),
            pow: PowC1::new(params.n_t, POW_C1_BELOW),
            _fx: PhantomData,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CusatisParams {
        &self.params
    }

    /// Effective tension stress.
    #[inline]
    fn tension<T: Scalar>(&self, c: &CusatisConsts, k: &Effective<T>, en: T, t: &TensionA) -> T {
        let p = &self.params;
        let e0 = p.e0;
        let s0 = parabola_sigma0(c.sigma_t, c.sigma_s / c.sigma_t, self.alpha, k.sin, k.cos2);
        let eps0 = s0 / e0;
        let hs_a = p.r_s * e0 / self.alpha;
        let w = k.omega * FRAC_2_PI;
        let pw = if re(w) >= 1.0 {
            lift(1.0)
        } else {
            self.pow.eval(w)
        };
        let h0 = pw * (c.h_t - hs_a) + hs_a;
        let nmax = max_re(lift::<T>(t.eps_n_max), en);
        let tmax = max_re(lift::<T>(t.eps_t_max), k.et);
        let emax = safe_sqrt(nmax * nmax + tmax * tmax * self.alpha);
        let over = max_re(emax - eps0, zero());
        let mut sbt = s0 * exp_capped(-h0 * over / s0);
        if p.k_t > 0.0 && re(k.eps) < p.k_t * re(emax - sbt / e0) {
            sbt = zero();
        }
        let trial = max_re(lift::<T>(t.sig) + (k.eps - t.eps) * e0, zero());
        min_re(trial, sbt)
    }

    /// Compressive normal stress (negative).
    #[inline]
    fn compression<T: Scalar>(&self, e: &FacetStrain<T>, cs: &CompressionA) -> T {
        let p = &self.params;
        let e0 = p.e0;
        let ed = e.n - e.v;
        let edv = e.v + ed * p.beta;
        let ec0 = p.sigma_c0 / e0;
        let ec1 = p.kappa_c0 * ec0;
        let ev0 = p.kappa_c3 * ec0;
        let ad = abs_re(ed);
        let r_dv = if re(e.v) <= 0.0 {
            -ad / (e.v - ev0)
        } else {
            ad / ev0
        };
        let (hc0, hc1) = (p.h_c0_over_e0 * e0, p.h_c1_over_e0 * e0);
        let hc = (max_re(r_dv - p.kappa_c1, zero()) * p.kappa_c2 + 1.0).recip() * (hc0 - hc1) + hc1;
        let sc1 = hc * (ec1 - ec0) + p.sigma_c0;
        let m = -edv;
        let sbc = if re(m) <= 0.0 {
            lift(p.sigma_c0)
        } else if re(m) <= ec1 {
            max_re(m - ec0, zero()) * hc + p.sigma_c0
        } else {
            sc1 * exp_capped((m - ec1) * hc / sc1)
        };
        let enc = if -cs.sig_n < p.sigma_c0 {
            e0
        } else {
            p.e_d_over_e0 * e0
        };
        let trial = lift::<T>(cs.sig_n) + (e.n - cs.eps_n) * enc;
        min_re(max_re(trial, -sbc), zero())
    }

    /// Damaged cohesion $\sigma_{sd}$ of the compressive shear boundary ($\epsilon_N\le0$, so the current
    /// normal strain does not raise $\epsilon_{N,max}$).
    #[inline]
    fn cohesion<T: Scalar>(&self, c: &CusatisConsts, e: &FacetStrain<T>, t: &TensionA) -> T {
        let p = &self.params;
        let ss = c.sigma_s;
        if p.r_s == 0.0 {
            return lift(ss);
        }
        let et = safe_sqrt(e.m * e.m + e.l * e.l);
        let tmax = max_re(lift::<T>(t.eps_t_max), et);
        let emax = safe_sqrt(tmax * tmax * self.alpha + t.eps_n_max * t.eps_n_max);
        let over = max_re(
            emax * self.sqrt_alpha.recip() - ss / (self.alpha * p.e0),
            zero(),
        );
        exp_capped(-over * (p.r_s * p.e0 / ss)) * ss
    }

    /// Compressive shear stresses by radial return.
    #[inline]
    fn shear<T: Scalar>(
        &self,
        c: &CusatisConsts,
        e: &FacetStrain<T>,
        sn: T,
        t: &TensionA,
    ) -> [T; 2] {
        let p = &self.params;
        let et = self.alpha * p.e0;
        let tm = lift::<T>(t.sig_ml[0]) + (e.m - t.eps_ml[0]) * et;
        let tl = lift::<T>(t.sig_ml[1]) + (e.l - t.eps_ml[1]) * et;
        let ttr = safe_sqrt(tm * tm + tl * tl);
        let ssd = self.cohesion(c, e, t);
        let sbs = if Fc::ON {
            let d = (p.mu_0 - p.mu_inf) * p.sigma_n0;
            -sn * p.mu_inf - exp_capped(sn / p.sigma_n0) * d + (ssd + d)
        } else {
            ssd
        };
        if re(ttr) > re(sbs) {
            let f = sbs / ttr;
            [tm * f, tl * f]
        } else {
            [tm, tl]
        }
    }
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> FacetLaw for Cusatis2011<Fr, Co, Fc> {
    type Consts = CusatisConsts;
    type History = CusatisHistory<Fr, Co>;
    const USES_VOLUMETRIC: bool = Co::ON;

    fn name(&self) -> &'static str {
        "cusatis2011"
    }

    fn prepare(&self, geom: &FacetGeom) -> Result<CusatisConsts, MaterialError> {
        let le = check_length(geom.length)?;
        let p = &self.params;
        let (sigma_t, h_t, brittle) =
            snap_back_guard(le, p.l_t, 2.0 * p.e0, p.sigma_t, SNAP_BACK_CHI);
        let sigma_s = p.sigma_s_over_sigma_t
            * match p.guard_shear {
                GuardShear::Unscaled => p.sigma_t,
                GuardShear::Scaled => sigma_t,
            };
        Ok(CusatisConsts {
            length: le,
            sigma_t,
            sigma_s,
            h_t,
            brittle,
        })
    }

    #[inline]
    fn stress<T: Scalar>(
        &self,
        c: &CusatisConsts,
        e: &FacetStrain<T>,
        h: &Self::History,
    ) -> [T; 3] {
        let e0 = self.params.e0;
        let et = self.alpha * e0;
        if re(e.n) > 0.0 {
            if !Fr::ON {
                return elastic_stress(e, e0, et);
            }
            let Some(k) = Effective::new(e, self.alpha, self.sqrt_alpha) else {
                return elastic_stress(e, e0, et);
            };
            let y = self.tension(c, &k, e.n, &Fr::get(&h.fracture));
            let r = y / k.eps;
            let ra = r * self.alpha;
            [e.n * r, e.m * ra, e.l * ra]
        } else {
            let sn = if Co::ON {
                self.compression(e, &Co::get(&h.compression))
            } else {
                e.n * e0
            };
            let [sm, sl] = if Fr::ON {
                self.shear(c, e, sn, &Fr::get(&h.fracture))
            } else {
                [e.m * et, e.l * et]
            };
            [sn, sm, sl]
        }
    }

    fn update(
        &self,
        c: &CusatisConsts,
        e: &FacetStrain<f64>,
        h: &Self::History,
    ) -> Update<Self::History> {
        let s = self.stress(c, e, h);
        let mut t: TensionA = Fr::get(&h.fracture);
        let mut cs: CompressionA = Co::get(&h.compression);
        let et = (e.m * e.m + e.l * e.l).sqrt();
        if e.n > 0.0 {
            t.eps_n_max = t.eps_n_max.max(e.n);
            t.eps = (e.n * e.n + self.alpha * et * et).sqrt();
            t.sig = (s[0] * s[0] + (s[1] * s[1] + s[2] * s[2]) / self.alpha).sqrt();
        } else {
            cs = CompressionA {
                eps_n: e.n,
                sig_n: s[0],
            };
        }
        t.eps_t_max = t.eps_t_max.max(et);
        t.sig_ml = [s[1], s[2]];
        t.eps_ml = [e.m, e.l];
        let history = CusatisHistory {
            fracture: Fr::put(t),
            compression: Co::put(cs),
        };
        Update {
            stress: s,
            history,
            switched: false,
        }
    }

    fn elastic_moduli(&self, _c: &CusatisConsts) -> [f64; 3] {
        let e0 = self.params.e0;
        [e0, self.alpha * e0, self.alpha * e0]
    }

    fn softening_ratio(&self, c: &CusatisConsts) -> Option<f64> {
        let e0 = self.params.e0;
        Fr::ON.then(|| c.h_t.max(self.params.r_s * e0 / self.alpha) / e0)
    }
}
