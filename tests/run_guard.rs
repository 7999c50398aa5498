//! The non-finite guard: a law that returns NaN once a facet's normal strain passes a threshold
//! stops a static and an explicit run at the first NaN, with status `failed`, the place it arose
//! (phase, increment or step, facet with its tet and nodes) in the summary, and the outputs up to
//! the last converged increment (explicit: output row) kept.

use ldpm::FacetStrain;
use ldpm::material::{FacetGeom, FacetLaw, Update, Words};
use ldpm::run::{Quiet, Status};
use ldpm::scalar::{lift, re};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::path::PathBuf;

/// Linear elastic, except that the stress is NaN where the normal strain exceeds `eps_bad`.
#[derive(Clone, Copy, Debug)]
struct Poisoned {
    e0: f64,
    alpha: f64,
    eps_bad: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Peak(f64);

impl Words for Peak {
    const WORDS: usize = 1;
    fn write_words(&self, out: &mut Vec<f64>) {
        out.push(self.0);
    }
    fn read_words(w: &[f64]) -> Result<Self, String> {
        Ok(Peak(w[0]))
    }
}

impl FacetLaw for Poisoned {
    type Consts = ();
    type History = Peak;
    const USES_VOLUMETRIC: bool = false;
    fn name(&self) -> &'static str {
        "test_poisoned"
    }
    fn prepare(&self, _g: &FacetGeom) -> Result<(), ldpm::MaterialError> {
        Ok(())
    }
    fn stress<T: ldpm::Scalar>(&self, _c: &(), e: &FacetStrain<T>, _h: &Peak) -> [T; 3] {
        let et = self.alpha * self.e0;
        let s = [e.n * self.e0, e.m * et, e.l * et];
        if re(e.n) > self.eps_bad {
            s.map(|x| x * lift::<T>(f64::NAN))
        } else {
            s
        }
    }
    fn update(&self, c: &(), e: &FacetStrain<f64>, h: &Peak) -> Update<Peak> {
        Update {
            stress: self.stress(c, e, h),
            history: Peak(h.0.max(e.n)),
            switched: false,
        }
    }
    fn elastic_moduli(&self, _c: &()) -> [f64; 3] {
        [self.e0, self.alpha * self.e0, self.alpha * self.e0]
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-guard-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn setup(scene: &str) -> Setup {
    let text = ldpm::scene::builtin::get(scene).unwrap();
    Setup::new(Scene::parse(text, scene).unwrap(), scene).unwrap()
}

#[test]
fn a_nan_of_the_law_stops_a_static_run_where_it_arose() {
    let s = setup("three_point_bending_quick");
    let dir = tmp("static");
    // Poison at a strain the elastic beam reaches a few increments in: the elastic limit strain of
    // concrete in tension is about 1e-4; the beam at 0.05 mm deflection passes it.
    let law = Poisoned {
        e0: 60_000.0,
        alpha: 0.25,
        eps_bad: 2e-5,
    };
    let sum = ldpm::run::statics::run(&s, law, &dir, &mut Quiet).unwrap();
    assert_eq!(sum.status, Status::Failed, "{:?}", sum.reason);
    let nf = sum.non_finite.as_ref().expect("the guard located the NaN");
    let reason = sum.reason.as_deref().unwrap();
    assert!(reason.contains("non-finite"), "{reason}");
    assert!(
        nf.increment >= 2,
        "the first increments are below the poison: {nf:?}"
    );
    assert_eq!(nf.phase, "residual", "{nf:?}");
    assert_eq!(nf.facet_quantity, Some("stress"), "{nf:?}");
    let k = nf.facet.unwrap();
    let f = &s.tess.facets[k];
    assert_eq!(nf.facet_tet, Some(f.tet as usize));
    assert_eq!(nf.facet_nodes, Some((f.i as usize, f.j as usize)));
    assert!(reason.contains(&format!("facet {k}")), "{reason}");
    // The run stopped at the first NaN: no cut-backs were tried after it, every converged
    // increment before it is kept, and the summary says so.
    assert_eq!(sum.increments, nf.increment - 1);
    let (_, rows) = ldpm::io::response::read_response(&dir.join("response.csv")).unwrap();
    assert_eq!(rows.len(), sum.increments);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "failed");
    assert_eq!(json["non_finite"]["facet"], k);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_nan_of_the_law_stops_an_explicit_run_where_it_arose() {
    let s = setup("three_point_bending_explicit_quick");
    let dir = tmp("explicit");
    let law = Poisoned {
        e0: 60_000.0,
        alpha: 0.25,
        eps_bad: 2e-5,
    };
    let sum = ldpm::run::explicit::run(&s, law, &dir, &mut Quiet).unwrap();
    assert_eq!(sum.status, Status::Failed, "{:?}", sum.reason);
    let nf = sum.non_finite.as_ref().expect("the guard located the NaN");
    assert!(nf.explicit && nf.phase == "step", "{nf:?}");
    assert!(nf.increment > 0, "{nf:?}");
    assert!(nf.facet.is_some(), "{nf:?}");
    let reason = sum.reason.as_deref().unwrap();
    assert!(
        reason.contains(&format!("facet {}", nf.facet.unwrap())),
        "{reason}"
    );
    let (_, rows) = ldpm::io::response::read_response(&dir.join("response.csv")).unwrap();
    assert_eq!(rows.len(), sum.increments);
    assert!(
        rows.iter().flatten().all(|x| x.is_finite()),
        "no NaN row written"
    );
    let _ = std::fs::remove_dir_all(dir);
}
