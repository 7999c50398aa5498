//! Derivatives of the facet laws: the forward-AD tangent (num-dual, the same generic code) equals
//! central finite differences of the f64 stress at random states in every branch and segment,
//! including inside the transition zone; and values and dual derivatives are finite for any finite
//! strain up to |ε| = 1, tiny strains and ε = 0 exactly (spec §3.5).

use ldpm::material::spec::LawVisitor;
use ldpm::material::transition::Segment;
use ldpm::material::{
    CusatisParams, Effects, FacetGeom, FacetLaw, FacetStrain, LawSpec, On, TalkLaw, TalkOptions,
    TalkParams,
};
use nalgebra::{Const, U1};
use num_dual::DualSVec64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

type D4 = DualSVec64<4>;

fn dual_strain(e: &FacetStrain<f64>) -> FacetStrain<D4> {
    FacetStrain {
        n: D4::from_re(e.n).derivative(0),
        m: D4::from_re(e.m).derivative(1),
        l: D4::from_re(e.l).derivative(2),
        v: D4::from_re(e.v).derivative(3),
    }
}

fn grad(y: &D4) -> [f64; 4] {
    let g = y.eps.unwrap_generic(Const::<4>, U1);
    [g[0], g[1], g[2], g[3]]
}

fn comp(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if rng.random::<f64>() < 0.1 {
        return 0.0;
    }
    let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
    s * 10f64.powf(rng.random_range(lo..hi))
}

fn random_strain(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> FacetStrain<f64> {
    FacetStrain {
        n: comp(rng, lo, hi),
        m: comp(rng, lo, hi),
        l: comp(rng, lo, hi),
        v: comp(rng, lo, hi),
    }
}

/// A state for the AD/FD comparison: ε_N = 0 and ε_V = 0 are kinks of the laws (tension/compression
/// switch; H_c ∝ ε_V for ε_V < 0, 0 for ε_V ≥ 0), where one-sided derivatives differ and AD returns the
/// selected branch's; those two components are never exactly zero here. ε_M = ε_L = 0 is kept (the
/// stress is differentiable there and both AD and FD give the symmetric value).
fn smooth_state(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> FacetStrain<f64> {
    let mut e = random_strain(rng, lo, hi);
    while e.n == 0.0 {
        e.n = comp(rng, lo, hi);
    }
    while e.v == 0.0 {
        e.v = comp(rng, lo, hi);
    }
    e
}

/// A reachable history: 20 committed increments per leg along a random polyline of up to 4 legs.
fn random_history<L: FacetLaw>(
    law: &L,
    c: &L::Consts,
    rng: &mut ChaCha8Rng,
    lo: f64,
    hi: f64,
) -> L::History {
    let mut h = law.initial_history(c);
    let mut prev = FacetStrain::default();
    for _ in 0..rng.random_range(0..5) {
        let p = random_strain(rng, lo, hi);
        for k in 1..=20 {
            let t = k as f64 / 20.0;
            let e = FacetStrain {
                n: prev.n + t * (p.n - prev.n),
                m: prev.m + t * (p.m - prev.m),
                l: prev.l + t * (p.l - prev.l),
                v: if L::USES_VOLUMETRIC {
                    prev.v + t * (p.v - prev.v)
                } else {
                    0.0
                },
            };
            h = law.update(c, &e, &h).history;
        }
        prev = p;
    }
    h
}

/// Max |AD − FD| over the 3×4 tangent, relative to max(|tangent|, E). Central differences with the
/// step h = 1e-8 max(|ε|, |σ|/E, 1e-6) (the |σ|/E term keeps h large enough where a large stress
/// meets a small strain, e.g. plastic shear after reversal): the narrowest feature, the transition zone of a snap-back-guarded
/// facet (≈ 0.1 ε0 E/(E + 198E) ≈ 5e-4 ε0 wide, at |ε| ≈ ε0), is ≥ 5e4 steps wide, so truncation is
/// ~(h/w)² < 1e-9; round-off is ≈ 2e-16 |σ| / h ≈ 2e-16 E / 1e-8 = 2e-8 E, far below 1e-6 E.
fn ad_fd_error<L: FacetLaw>(law: &L, c: &L::Consts, h: &L::History, e: &FacetStrain<f64>) -> f64 {
    let sd = law.stress(c, &dual_strain(e), h);
    let s0 = law.stress(c, e, h);
    let e_mod = law.elastic_moduli(c)[0];
    let s_norm = (s0[0] * s0[0] + s0[1] * s0[1] + s0[2] * s0[2]).sqrt();
    let step = 1e-8
        * (e.n * e.n + e.m * e.m + e.l * e.l + e.v * e.v)
            .sqrt()
            .max(s_norm / e_mod)
            .max(1e-6);
    let mut err: f64 = 0.0;
    let mut scale = law.elastic_moduli(c)[0];
    for j in 0..4 {
        let mut ep = *e;
        let mut em = *e;
        match j {
            0 => (ep.n, em.n) = (e.n + step, e.n - step),
            1 => (ep.m, em.m) = (e.m + step, e.m - step),
            2 => (ep.l, em.l) = (e.l + step, e.l - step),
            _ => (ep.v, em.v) = (e.v + step, e.v - step),
        }
        let (sp, sm) = (law.stress(c, &ep, h), law.stress(c, &em, h));
        for i in 0..3 {
            // the same code; num-dual's powf differs from f64's in the last bits, and cancellations in
            // the transition data amplify that to ~1e-14 MPa
            assert!(
                (sd[i].re - s0[i]).abs() <= 1e-12 * s0[i].abs().max(1.0),
                "dual and f64 values differ: {} vs {} at {e:?}",
                sd[i].re,
                s0[i]
            );
            let fd = (sp[i] - sm[i]) / (2.0 * step);
            let ad = grad(&sd[i])[j];
            scale = scale.max(ad.abs());
            err = err.max((ad - fd).abs());
        }
    }
    err / scale
}

/// Sample states along rays from random histories, classify them by branch segment, and compare AD
/// with FD on up to `per` states of every (branch, segment) pair.
struct AdFd<'a> {
    seed: u64,
    le: f64,
    per: usize,
    counts: &'a mut HashMap<(usize, Segment), usize>,
    worst: &'a mut f64,
}

impl AdFd<'_> {
    fn run<L: FacetLaw>(
        &mut self,
        law: &L,
        classify: impl Fn(&L::Consts, &FacetStrain<f64>, &L::History) -> [Option<Segment>; 3],
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let c = law
            .prepare(&FacetGeom {
                length: self.le,
                area: 1.0,
                diameters: [0.0; 2],
            })
            .unwrap();
        let mut local: HashMap<(usize, Segment), usize> = HashMap::new();
        for _ in 0..40 {
            let h = random_history(law, &c, &mut rng, -5.5, -2.3);
            for _ in 0..3 {
                let d = smooth_state(&mut rng, -1.0, 0.0);
                for k in 0..160 {
                    let t = 10f64.powf(-6.0 + 4.0 * (k as f64 + rng.random::<f64>()) / 160.0);
                    let e = FacetStrain {
                        n: d.n * t,
                        m: d.m * t,
                        l: d.l * t,
                        v: d.v * t,
                    };
                    let segs = classify(&c, &e, &h);
                    for (b, s) in segs.iter().enumerate() {
                        let Some(s) = s else { continue };
                        let n = local.entry((b, *s)).or_default();
                        if *n >= self.per {
                            continue;
                        }
                        *n += 1;
                        *self.counts.entry((b, *s)).or_default() += 1;
                        let err = ad_fd_error(law, &c, &h, &e);
                        *self.worst = self.worst.max(err);
                        assert!(
                            err < 1e-6,
                            "{} branch {b} {s:?} at {e:?}: AD − FD = {err:e}",
                            law.name()
                        );
                    }
                    if segs.iter().all(Option::is_none) && rng.random::<f64>() < 0.05 {
                        let err = ad_fd_error(law, &c, &h, &e);
                        assert!(err < 1e-6, "{} at {e:?}: AD − FD = {err:e}", law.name());
                    }
                }
            }
        }
    }
}

#[test]
fn talk_ad_tangent_equals_finite_differences_in_every_segment() {
    let mut counts = HashMap::new();
    let mut worst: f64 = 0.0;
    for (i, set) in TalkParams::BUILTIN_NAMES.iter().enumerate() {
        let p = TalkParams::builtin(set).unwrap();
        for (j, le) in [4.0, 9.0, 22.0].into_iter().enumerate() {
            let law = TalkLaw::<On, On, On>::new(p, TalkOptions::default()).unwrap();
            let mut t = AdFd {
                seed: (i * 10 + j) as u64,
                le,
                per: 6,
                counts: &mut counts,
                worst: &mut worst,
            };
            t.run(&law, |c, e, h| law.segments(c, e, h));
            let law =
                TalkLaw::<On, On, ldpm::material::Off>::new(p, TalkOptions::default()).unwrap();
            let mut t = AdFd {
                seed: (i * 10 + j + 100) as u64,
                le,
                per: 3,
                counts: &mut counts,
                worst: &mut worst,
            };
            t.run(&law, |c, e, h| law.segments(c, e, h));
        }
    }
    println!("AD vs FD, worst relative difference {worst:.2e}; samples per (branch, segment):");
    let names = ["tension", "compression", "shear"];
    for (b, name) in names.iter().enumerate() {
        for s in [
            Segment::Line,
            Segment::Blend,
            Segment::Tangent,
            Segment::Limit,
        ] {
            let n = counts.get(&(b, s)).copied().unwrap_or(0);
            println!("  {name:<12} {s:?}: {n}");
            assert!(n >= 10, "too few samples of {name} {s:?}: {n}");
        }
    }
}

struct Plain(u64);
impl LawVisitor for Plain {
    type Output = f64;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(self.0);
        let c = law
            .prepare(&FacetGeom {
                length: 8.0,
                area: 1.0,
                diameters: [0.0; 2],
            })
            .unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..150 {
            let h = random_history(&law, &c, &mut rng, -5.5, -2.3);
            let e = smooth_state(&mut rng, -5.5, -2.3);
            let err = ad_fd_error(&law, &c, &h, &e);
            assert!(err < 1e-6, "{} at {e:?}: AD − FD = {err:e}", law.name());
            worst = worst.max(err);
        }
        worst
    }
}

#[test]
fn every_law_and_effect_combination_ad_equals_fd() {
    let tp = TalkParams::builtin("tensile_splitting").unwrap();
    let cp = CusatisParams::builtin("chrono_benchmark").unwrap();
    let mut specs = vec![LawSpec::Elastic(
        ldpm::material::Elastic::new(30000.0, 0.25).unwrap(),
    )];
    for fx in Effects::all_combinations() {
        specs.push(LawSpec::talk(tp, fx, TalkOptions::default()).unwrap());
        specs.push(LawSpec::cusatis2011(cp, fx).unwrap());
    }
    for (k, s) in specs.iter().enumerate() {
        let w = s.visit(Plain(k as u64)).unwrap();
        println!(
            "{} ({}): worst AD − FD {w:.2e}",
            s.name().as_str(),
            s.effects()
        );
    }
}

struct Finite(u64);
impl LawVisitor for Finite {
    type Output = usize;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> usize {
        let mut rng = ChaCha8Rng::seed_from_u64(self.0);
        let mut checked = 0;
        for le in [1.0, 8.0, 40.0, 800.0] {
            let c = law
                .prepare(&FacetGeom {
                    length: le,
                    area: 1.0,
                    diameters: [0.0; 2],
                })
                .unwrap();
            for i in 0..60 {
                // histories from ordinary and from extreme paths (strains up to 1)
                let hi = if i % 3 == 0 { 0.0 } else { -2.3 };
                let h = random_history(&law, &c, &mut rng, -6.0, hi);
                let mut states = vec![FacetStrain::default()];
                for _ in 0..20 {
                    states.push(random_strain(&mut rng, -300.0, 0.0));
                }
                for e in states {
                    let s = law.stress(&c, &e, &h);
                    let sd = law.stress(&c, &dual_strain(&e), &h);
                    let up = law.update(&c, &e, &h);
                    for i in 0..3 {
                        assert!(
                            s[i].is_finite() && up.stress[i].is_finite(),
                            "{}: σ = {s:?} at {e:?}",
                            law.name()
                        );
                        let g = grad(&sd[i]);
                        assert!(
                            sd[i].re.is_finite() && g.iter().all(|x| x.is_finite()),
                            "{}: dual {:?} at {e:?} (history {h:?})",
                            law.name(),
                            sd[i]
                        );
                    }
                    checked += 1;
                }
            }
        }
        checked
    }
}

#[test]
fn values_and_dual_derivatives_are_finite_everywhere() {
    let mut specs = vec![LawSpec::Elastic(
        ldpm::material::Elastic::new(30000.0, 0.25).unwrap(),
    )];
    for set in TalkParams::BUILTIN_NAMES {
        for fx in Effects::all_combinations() {
            specs.push(
                LawSpec::talk(
                    TalkParams::builtin(set).unwrap(),
                    fx,
                    TalkOptions::default(),
                )
                .unwrap(),
            );
        }
    }
    for set in CusatisParams::BUILTIN_NAMES {
        for fx in Effects::all_combinations() {
            specs.push(LawSpec::cusatis2011(CusatisParams::builtin(set).unwrap(), fx).unwrap());
        }
    }
    let mut total = 0;
    for (k, s) in specs.iter().enumerate() {
        total += s.visit(Finite(1000 + k as u64)).unwrap();
    }
    assert!(total > 100_000);
}
