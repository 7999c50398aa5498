//! A smooth 1-D softening spring with unloading–reloading and the path-switch flags of spec §4.3,
//! the test's own law for mesh-free solver tests.
//!
//! Limit curve (virgin loading, flag `LIM`): $g(\delta)=k\,\delta\,e^{-\delta/\delta_c}$ for $\delta\ge0$,
//! $k\delta$ in compression — $C^1$ at 0, peak $k\delta_c/e$ at $\delta_c$, steepest softening slope
//! $-k e^{-2}$ at $2\delta_c$, force $\to0$. Unloading–reloading (flag `UR`): the secant
//! $s\,\delta$, $s=g(\delta_m)/\delta_m$, through the origin and the largest opening $\delta_m$ reached,
//! extended linearly beyond $\delta_m$ (flags are frozen within an increment). Path switch at
//! commits: `LIM` and $\delta<\delta_m-\text{tol}$ → `UR`; `UR` and $\delta>\delta_m$ → `LIM` with
//! $\delta_m\leftarrow\delta$.

use super::chain::SpringLaw;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothSoftening {
    pub k: f64,
    pub dc: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringHistory {
    pub dmax: f64,
    pub lim: bool,
}

impl SmoothSoftening {
    /// Limit curve and its slope.
    pub fn curve(&self, d: f64) -> (f64, f64) {
        if d < 0.0 {
            (self.k * d, self.k)
        } else {
            let e = (-d / self.dc).exp();
            (self.k * d * e, self.k * e * (1.0 - d / self.dc))
        }
    }

    pub fn peak(&self) -> f64 {
        self.k * self.dc / std::f64::consts::E
    }

    fn tol(&self) -> f64 {
        1e-9 * self.dc
    }
}

impl SpringLaw for SmoothSoftening {
    type H = SpringHistory;

    fn initial(&self) -> SpringHistory {
        SpringHistory {
            dmax: 0.0,
            lim: true,
        }
    }

    fn force(&self, d: f64, h: &SpringHistory) -> (f64, f64) {
        if h.lim || h.dmax <= 0.0 {
            self.curve(d)
        } else {
            let s = self.curve(h.dmax).0 / h.dmax;
            (s * d, s)
        }
    }

    fn update(&self, d: f64, h: &SpringHistory) -> (SpringHistory, bool) {
        if h.lim {
            if h.dmax > 0.0 && d < h.dmax - self.tol() {
                (
                    SpringHistory {
                        dmax: h.dmax,
                        lim: false,
                    },
                    true,
                )
            } else {
                (
                    SpringHistory {
                        dmax: h.dmax.max(d),
                        lim: true,
                    },
                    false,
                )
            }
        } else if d > h.dmax {
            (SpringHistory { dmax: d, lim: true }, true)
        } else {
            (*h, false)
        }
    }

    fn with_flags_of(&self, h: &SpringHistory, trial: &SpringHistory) -> SpringHistory {
        SpringHistory {
            dmax: h.dmax,
            lim: trial.lim,
        }
    }
}

/// One facet point of a [`FacetLaw`] as a spring: opening $\delta$ → normal strain $\delta/l$, force
/// $A\,\sigma_N$, tangent by one forward-mode derivative of the same `stress` code. Histories,
/// updates and the path switch are the law's own.
#[derive(Clone, Debug)]
pub struct FacetSpring<L: ldpm::material::FacetLaw> {
    pub law: L,
    pub consts: L::Consts,
    pub length: f64,
    pub area: f64,
}

impl<L: ldpm::material::FacetLaw> FacetSpring<L> {
    pub fn new(law: L, length: f64, area: f64) -> Self {
        let consts = law
            .prepare(&ldpm::material::FacetGeom {
                length,
                area,
                diameters: [0.0, 0.0],
            })
            .expect("valid facet geometry");
        Self {
            law,
            consts,
            length,
            area,
        }
    }

    fn strain(&self, d: f64) -> ldpm::material::FacetStrain<f64> {
        ldpm::material::FacetStrain {
            n: d / self.length,
            m: 0.0,
            l: 0.0,
            v: 0.0,
        }
    }
}

impl<L: ldpm::material::FacetLaw> SpringLaw for FacetSpring<L> {
    type H = L::History;

    fn initial(&self) -> L::History {
        self.law.initial_history(&self.consts)
    }

    fn force(&self, d: f64, h: &L::History) -> (f64, f64) {
        use num_dual::Dual64;
        let e = ldpm::material::FacetStrain {
            n: Dual64::new(d / self.length, 1.0 / self.length),
            m: Dual64::from(0.0),
            l: Dual64::from(0.0),
            v: Dual64::from(0.0),
        };
        let s = self.law.stress(&self.consts, &e, h)[0];
        (self.area * s.re, self.area * s.eps)
    }

    fn update(&self, d: f64, h: &L::History) -> (L::History, bool) {
        let u = self.law.update(&self.consts, &self.strain(d), h);
        (u.history, u.switched)
    }

    fn with_flags_of(&self, h: &L::History, trial: &L::History) -> L::History {
        self.law.with_flags_of(h, trial)
    }
}
