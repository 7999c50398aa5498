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
