//! Aggregate sizes from the Fuller sieve curve (spec §1.2).
//!
//! Sieve curve (cumulative volume fraction passing): $F(d)=(d/d_a)^{n_F}$. Particles smaller than
//! $d_0$ belong to the mortar, so the simulated aggregate volume is
//! $$V_{a0}=\left[1-(d_0/d_a)^{n_F}\right] v_a V,$$
//! with $v_a$ the aggregate volume fraction, given directly or from the mix,
//! $v_a = 1 - c/\rho_c - (w/c)\,c/\rho_w - v_{air}$.
//!
//! The number density consistent with $F$ on $\[d_0,d_a\]$ is $f(d)\propto d^{-(q+1)}$, $q=3-n_F$, with
//! cumulative $P(d)=\dfrac{1-(d_0/d)^q}{1-(d_0/d_a)^q}$, sampled by inversion
//! $d=d_0\,[1-r\,(1-(d_0/d_a)^q)]^{-1/q}$, $r\sim U(0,1)$. Diameters are drawn and their volumes
//! $\pi d^3/6$ accumulated until the next one would exceed $V_{a0}$ (that one is dropped); the list is
//! returned largest first. Expected count $N\approx V_{a0}/(\pi\,\mathbb E[d^3]/6)$ with
//! $\mathbb E[d^3]=\dfrac{q\,d_0^{\,q}\,(d_a^{\,n_F}-d_0^{\,n_F})}{n_F\,(1-(d_0/d_a)^q)}$.
//!
//! Powers are evaluated with the pure-Rust `libm` (not the platform's C library), so the same seed
//! gives bit-identical diameters on every platform.

use crate::error::GeometryError;
use rand::RngCore;

/// Uniform draw in [0, 1) from the top 53 bits of a 64-bit output (portable, platform independent).
#[inline]
pub fn unit(rng: &mut impl RngCore) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The Fuller sieve curve truncated to $[d_0, d_a]$.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fuller {
    /// Minimum simulated diameter $d_0$, mm.
    pub d0: f64,
    /// Maximum aggregate diameter $d_a$, mm.
    pub da: f64,
    /// Fuller exponent $n_F$.
    pub n: f64,
}

impl Fuller {
    /// Validated constructor: $0<d_0<d_a$, $0.1\le n_F\le 1.5$.
    pub fn new(d0: f64, da: f64, n: f64) -> Result<Self, GeometryError> {
        let bad = |name, value, reason: &str| GeometryError::BadParameter {
            name,
            value,
            reason: reason.into(),
        };
        if !(d0.is_finite() && d0 > 0.0) {
            return Err(bad("d0", d0, "must be finite and > 0"));
        }
        // da = d0 would leave no simulated share of the sieve curve, 1 − (d0/da)^n = 0, and the
        // achieved aggregate fraction would be 0/0.
        if !(da.is_finite() && da > d0) {
            return Err(bad(
                "da",
                da,
                "must be finite and > d0 (the simulated sizes [d0, da] must not be empty)",
            ));
        }
        // The formulas hold for 0 < n < 3; the sieve curves of concrete aggregates have n from about
        // 0.3 to 0.7 (Fuller–Thompson 0.5, Talbot's curves 0.3–0.6), so [0.1, 1.5] leaves room for
        // any grading and refuses values that only a typing slip produces (n → 0 simulates no
        // aggregate at all).
        if !(n.is_finite() && (0.1..=1.5).contains(&n)) {
            return Err(bad(
                "fuller_n",
                n,
                "must lie in [0.1, 1.5] (concrete sieve curves: 0.3 to 0.7)",
            ));
        }
        Ok(Self { d0, da, n })
    }

    fn q(&self) -> f64 {
        3.0 - self.n
    }

    /// Sieve curve $F(d)=(d/d_a)^{n_F}$ (volume fraction passing).
    pub fn passing(&self, d: f64) -> f64 {
        libm::pow(d / self.da, self.n)
    }

    /// Fraction of the aggregate volume that is simulated, $1-(d_0/d_a)^{n_F}$.
    pub fn simulated_share(&self) -> f64 {
        1.0 - self.passing(self.d0)
    }

    /// Number cumulative distribution $P(d)$ on $[d_0, d_a]$.
    pub fn number_cdf(&self, d: f64) -> f64 {
        if self.da == self.d0 {
            return if d >= self.da { 1.0 } else { 0.0 };
        }
        let q = self.q();
        let d = d.clamp(self.d0, self.da);
        (1.0 - libm::pow(self.d0 / d, q)) / (1.0 - libm::pow(self.d0 / self.da, q))
    }

    /// Volume fraction of the simulated particles finer than d: $(F(d)-F(d_0))/(1-F(d_0))$.
    pub fn volume_cdf(&self, d: f64) -> f64 {
        if self.da == self.d0 {
            return if d >= self.da { 1.0 } else { 0.0 };
        }
        let d = d.clamp(self.d0, self.da);
        (self.passing(d) - self.passing(self.d0)) / self.simulated_share()
    }

    /// Inverse of [`Self::number_cdf`].
    pub fn diameter(&self, r: f64) -> f64 {
        if self.da == self.d0 {
            return self.d0;
        }
        let q = self.q();
        self.d0 * libm::pow(1.0 - r * (1.0 - libm::pow(self.d0 / self.da, q)), -1.0 / q)
    }

    /// $\mathbb E[d^3]$ under the number density.
    pub fn mean_d3(&self) -> f64 {
        if self.da == self.d0 {
            return self.d0.powi(3);
        }
        let (q, n) = (self.q(), self.n);
        q * libm::pow(self.d0, q) * (libm::pow(self.da, n) - libm::pow(self.d0, n))
            / (n * (1.0 - libm::pow(self.d0 / self.da, q)))
    }

    /// Simulated aggregate volume $V_{a0}$ for aggregate fraction `va` and specimen volume `v`.
    pub fn simulated_volume(&self, va: f64, v: f64) -> f64 {
        self.simulated_share() * va * v
    }

    /// Expected number of particles for the simulated volume `va0`.
    pub fn expected_count(&self, va0: f64) -> f64 {
        va0 / (std::f64::consts::PI * self.mean_d3() / 6.0)
    }

    /// Draws diameters until their volume would exceed `va0`; largest first.
    pub fn sample(&self, va0: f64, rng: &mut impl RngCore) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.expected_count(va0).ceil() as usize + 16);
        let mut acc = 0.0;
        loop {
            let d = self.diameter(unit(rng));
            let v = std::f64::consts::PI * d * d * d / 6.0;
            if acc + v > va0 {
                break;
            }
            acc += v;
            out.push(d);
        }
        out.sort_by(|a, b| b.total_cmp(a));
        out
    }
}

/// How the aggregate volume fraction $v_a$ is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AggregateVolume {
    /// $v_a$ directly.
    Fraction(f64),
    /// From the mix: cement content c (kg/m³), water-to-cement ratio, entrapped air fraction, and the
    /// cement and water densities (kg/m³; 3150 and 1000 by default).
    Mix {
        cement: f64,
        water_cement: f64,
        air: f64,
        cement_density: f64,
        water_density: f64,
    },
}

impl AggregateVolume {
    /// $v_a$, validated to lie in (0, 1).
    pub fn fraction(&self) -> Result<f64, GeometryError> {
        let bad = |name, value, reason: &str| GeometryError::BadParameter {
            name,
            value,
            reason: reason.into(),
        };
        match *self {
            AggregateVolume::Fraction(v) => {
                if !(v.is_finite() && v > 0.0 && v < 1.0) {
                    return Err(bad("aggregate_fraction", v, "must lie in (0, 1)"));
                }
                Ok(v)
            }
            AggregateVolume::Mix {
                cement,
                water_cement,
                air,
                cement_density,
                water_density,
            } => {
                if !(cement.is_finite() && cement > 0.0) {
                    return Err(bad("cement", cement, "must be > 0 (kg/m³)"));
                }
                if !(water_cement.is_finite() && water_cement > 0.0) {
                    return Err(bad("water_cement", water_cement, "must be > 0"));
                }
                if !(air.is_finite() && (0.0..1.0).contains(&air)) {
                    return Err(bad("air", air, "must lie in [0, 1)"));
                }
                if !(cement_density.is_finite() && cement_density > 0.0) {
                    return Err(bad("cement_density", cement_density, "must be > 0 (kg/m³)"));
                }
                if !(water_density.is_finite() && water_density > 0.0) {
                    return Err(bad("water_density", water_density, "must be > 0 (kg/m³)"));
                }
                let va =
                    1.0 - cement / cement_density - water_cement * cement / water_density - air;
                if !(va > 0.0 && va < 1.0) {
                    return Err(bad(
                        "cement",
                        cement,
                        &format!("the mix leaves an aggregate fraction {va:.4} outside (0, 1)"),
                    ));
                }
                Ok(va)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expected_count_matches_the_spec_examples() {
        // Spec §1.2: 100 mm cube, d0 = 4, da = 8, nF = 0.5, va = 0.7 → ≈ 2430 particles; LDPMLab
        // default 200×200×70, d0 = 10, da = 15, nF = 0.45, va = 0.734 → ≈ 370.
        let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
        let n = f.expected_count(f.simulated_volume(0.7, 1e6));
        assert!((n - 2430.0).abs() < 10.0, "{n}");
        let f = Fuller::new(10.0, 15.0, 0.45).unwrap();
        let n = f.expected_count(f.simulated_volume(0.734, 200.0 * 200.0 * 70.0));
        assert!((n - 370.0).abs() < 5.0, "{n}");
    }

    #[test]
    fn inversion_and_cdf_agree() {
        let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
        for r in [0.0, 0.1, 0.5, 0.9, 0.999] {
            assert!((f.number_cdf(f.diameter(r)) - r).abs() < 1e-14);
        }
        assert!((f.diameter(1.0) - 8.0).abs() < 1e-12);
        assert_eq!(f.volume_cdf(8.0), 1.0);
    }

    #[test]
    fn mix_fraction() {
        // c = 400 kg/m³, w/c = 0.5, 3 % air: 1 − 400/3150 − 200/1000 − 0.03 = 0.64302…
        let m = AggregateVolume::Mix {
            cement: 400.0,
            water_cement: 0.5,
            air: 0.03,
            cement_density: 3150.0,
            water_density: 1000.0,
        };
        assert!((m.fraction().unwrap() - (1.0 - 400.0 / 3150.0 - 0.2 - 0.03)).abs() < 1e-15);
        let bad = AggregateVolume::Mix {
            cement: 2000.0,
            water_cement: 0.5,
            air: 0.0,
            cement_density: 3150.0,
            water_density: 1000.0,
        };
        assert!(bad.fraction().is_err());
    }
}
