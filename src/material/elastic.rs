//! Linear elastic facet law (spec §3.1): $\sigma_N=E_0\epsilon_N$, $\sigma_{M,L}=\alpha E_0\epsilon_{M,L}$.
//! History-free: an elastic run stores no history at all (`History = ()`).

use super::{FacetGeom, FacetLaw, FacetStrain, Update};
use crate::error::MaterialError;
use crate::scalar::Scalar;

/// Elastic lattice law with normal modulus `e0` (MPa) and shear–normal coupling `alpha`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    pub e0: f64,
    pub alpha: f64,
}

impl Elastic {
    /// Validating constructor: `e0 > 0`, `0 ≤ alpha ≤ 1`.
    pub fn new(e0: f64, alpha: f64) -> Result<Self, MaterialError> {
        if !(e0.is_finite() && e0 > 0.0) {
            return Err(MaterialError::BadParameter {
                name: "E0",
                value: e0,
                reason: "must be finite and > 0",
            });
        }
        if !(alpha.is_finite() && (0.0..=1.0).contains(&alpha)) {
            return Err(MaterialError::BadParameter {
                name: "alpha",
                value: alpha,
                reason: "must be in [0, 1]",
            });
        }
        Ok(Self { e0, alpha })
    }
}

impl FacetLaw for Elastic {
    type Consts = ();
    type History = ();
    const USES_VOLUMETRIC: bool = false;

    fn name(&self) -> &'static str {
        "elastic"
    }

    fn prepare(&self, _geom: &FacetGeom) -> Result<(), MaterialError> {
        Ok(())
    }

    #[inline]
    fn stress<T: Scalar>(&self, _c: &(), e: &FacetStrain<T>, _h: &()) -> [T; 3] {
        let et = self.alpha * self.e0;
        [e.n * self.e0, e.m * et, e.l * et]
    }

    fn update(&self, c: &(), e: &FacetStrain<f64>, h: &()) -> Update<()> {
        Update {
            stress: self.stress(c, e, h),
            history: (),
            switched: false,
        }
    }

    fn elastic_moduli(&self, _c: &()) -> [f64; 3] {
        let et = self.alpha * self.e0;
        [self.e0, et, et]
    }
}
