//! Elastic boundaries $\sigma_0(\omega)$: the effective stress at the onset of damage as a function of the
//! coupling angle, written with $s=\sin\omega$ and $c^2=\cos^2\omega$ (spec §3.2, §3.3).
//!
//! **Talk's law (Law B)**, with $\bar\sigma_c=\sigma_{c0}>0$ and $q=\alpha\sigma_t\bar\sigma_c/\sigma_s^2$:
//! $$\sigma_0(\omega)=\frac{s(\sigma_t-\bar\sigma_c)+\sqrt{s^2(\sigma_t-\bar\sigma_c)^2+4\sigma_t\bar\sigma_c\,(s^2+q\,c^2)}}{2\,(s^2+q\,c^2)},$$
//! the talk's formula with $\sigma_c=-\bar\sigma_c$ (spec §13 item 2). In $(\sigma_N,\sigma_T)=(\sigma_0s,\ \sigma_0\sqrt\alpha\,c)$
//! it is the ellipse $\sigma_T^2=\frac{\sigma_s^2}{\sigma_t\bar\sigma_c}(\sigma_t-\sigma_N)(\sigma_N+\bar\sigma_c)$ through
//! $(\sigma_t,0)$, $(0,\sigma_s)$, $(-\bar\sigma_c,0)$: $\sigma_0(\pi/2)=\sigma_t$, $\sigma_0(0)=\sigma_s/\sqrt\alpha$,
//! $\sigma_0(-\pi/2)=\bar\sigma_c$. The denominator is at least $\min(1,q)>0$ and the discriminant at least
//! $4\sigma_t\bar\sigma_c\min(1,q)$, so value and derivatives are finite for every ω.
//!
//! **Cusatis 2011 (Law A)**, tension side $s\ge0$, $r_{st}=\sigma_s/\sigma_t$:
//! $$\sigma_0(\omega)=\sigma_t\frac{-s+\sqrt{s^2+4\alpha c^2/r_{st}^2}}{2\alpha c^2/r_{st}^2}
//! =\frac{2\sigma_t}{s+\sqrt{s^2+4\alpha c^2/r_{st}^2}},$$
//! the second (rationalized) form having no $0/0$ at $c\to0$; the parabola $\sigma_T^2=\sigma_s^2(1-\sigma_N/\sigma_t)$.

use crate::scalar::Scalar;

/// Constants of the talk's ellipse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    pub sigma_t: f64,
    pub sigma_c: f64,
    /// $q=\alpha\sigma_t\bar\sigma_c/\sigma_s^2$.
    pub q: f64,
}

impl Ellipse {
    pub fn new(sigma_t: f64, sigma_s: f64, sigma_c: f64, alpha: f64) -> Self {
        Self {
            sigma_t,
            sigma_c,
            q: alpha * sigma_t * sigma_c / (sigma_s * sigma_s),
        }
    }

    /// $\sigma_0$ from $s=\sin\omega$ and $c^2=\cos^2\omega$.
    #[inline]
    pub fn sigma0<T: Scalar>(&self, s: T, c2: T) -> T {
        let d = self.sigma_t - self.sigma_c;
        let den = s * s + c2 * self.q;
        let disc = s * s * (d * d) + den * (4.0 * self.sigma_t * self.sigma_c);
        (s * d + disc.sqrt()) / (den * 2.0)
    }
}

/// Law A's tension-side boundary from $s\ge0$ and $c^2$.
#[inline]
pub fn parabola_sigma0<T: Scalar>(sigma_t: f64, r_st: f64, alpha: f64, s: T, c2: T) -> T {
    let b = 4.0 * alpha / (r_st * r_st);
    let root = (s * s + c2 * b).sqrt();
    (s + root).recip() * (2.0 * sigma_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_end_points() {
        let (st, r, a) = (3.0, 2.6, 0.25);
        assert!((parabola_sigma0(st, r, a, 1.0, 0.0) - st).abs() < 1e-14);
        assert!((parabola_sigma0(st, r, a, 0.0, 1.0) - st * r / a.sqrt()).abs() < 1e-12);
        // on the parabola sigma_T^2 = sigma_s^2 (1 - sigma_N / sigma_t)
        let w: f64 = 0.7;
        let s0 = parabola_sigma0(st, r, a, w.sin(), w.cos() * w.cos());
        let (sn, stt) = (s0 * w.sin(), s0 * a.sqrt() * w.cos());
        assert!((stt * stt - (st * r).powi(2) * (1.0 - sn / st)).abs() < 1e-10);
    }
}
