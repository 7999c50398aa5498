//! Path switch of the talk's law under a non-proportional strain path (spec §3.3, §4.3): a facet
//! damaged in tension, unloaded, then reloaded with shear must never carry more than the strength
//! its damage allows, $\sigma_b(\epsilon_{max})=\sigma_0(\omega)\exp(-H(\omega)\langle\epsilon_{max}-\epsilon_0\rangle/\sigma_0)$
//! with $\epsilon_{max}=\sqrt{\epsilon_{N,max}^2+\alpha\epsilon_{T,max}^2}$ from the component maxima — neither in the
//! re-solve of option B (history `with_flags_of(committed, trial)`) nor in what it commits.

use ldpm::material::transition::Path;
use ldpm::material::{FacetGeom, FacetLaw, FacetStrain, On, TalkLaw, TalkOptions, TalkParams};
use std::f64::consts::FRAC_2_PI;

type Talk = TalkLaw<On, On, On>;
type H = <Talk as FacetLaw>::History;

fn strain(n: f64, m: f64) -> FacetStrain<f64> {
    FacetStrain {
        n,
        m,
        l: 0.0,
        v: 0.0,
    }
}

struct Case {
    law: Talk,
    c: <Talk as FacetLaw>::Consts,
    eps0: f64,
}

impl Case {
    fn new() -> Self {
        let law = Talk::new(
            TalkParams::builtin("biaxial").unwrap(),
            TalkOptions::default(),
        )
        .unwrap();
        let c = law
            .prepare(&FacetGeom {
                length: 5.0,
                area: 1.0,
                diameters: [0.0, 0.0],
            })
            .unwrap();
        let eps0 = c.sigma_t / law.params().e0;
        Self { law, c, eps0 }
    }

    /// Commits a straight path from the strain of `h` to `to` in `n` increments (option A).
    fn walk(&self, h: &mut H, from: FacetStrain<f64>, to: FacetStrain<f64>, n: usize) {
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let e = strain(from.n + s * (to.n - from.n), from.m + s * (to.m - from.m));
            *h = self.law.update(&self.c, &e, h).history;
        }
    }

    /// Effective stress $\sqrt{\sigma_N^2+\sigma_T^2/\alpha}$.
    fn effective(&self, s: [f64; 3]) -> f64 {
        let a = self.law.params().alpha;
        (s[0] * s[0] + (s[1] * s[1] + s[2] * s[2]) / a).sqrt()
    }

    /// Spec §3.3 strength at strain `e` of a facet whose largest effective strain is `eps_max`
    /// (hand-written from the spec, independent of the law's code).
    fn strength(&self, e: &FacetStrain<f64>, eps_max: f64) -> f64 {
        let p = self.law.params();
        let a = p.alpha;
        let et = (e.m * e.m + e.l * e.l).sqrt();
        let omega = e.n.atan2(a.sqrt() * et);
        let s0 = self.law.sigma0(&self.c, omega);
        let ks_a = self.c.k_s / a;
        let h = ks_a + (self.c.k_t - ks_a) * (omega * FRAC_2_PI).powf(p.n_t);
        let x0 = s0 / p.e0;
        s0 * (-h * (eps_max - x0).max(0.0) / s0).exp()
    }

    fn eps_max(&self, h: &H) -> f64 {
        h.tension_shear().eps_max(self.law.params().alpha)
    }
}

#[test]
fn option_b_resolve_does_not_heal_a_damaged_facet_under_a_non_proportional_path() {
    let k = Case::new();
    let e0 = k.eps0;
    let a = k.law.params().alpha;
    let mut h = k.law.initial_history(&k.c);
    let q = 1.0 / a.sqrt();
    // 1. tension to 3 ε0, then the non-proportional limit path of the second test (ε = 3.54 ε0,
    // ε_max = 3.84 ε0), 2. unload proportionally to 40 %
    k.walk(&mut h, strain(0.0, 0.0), strain(3.0 * e0, 0.0), 60);
    k.walk(
        &mut h,
        strain(3.0 * e0, 0.0),
        strain(3.0 * e0, 1.5 * e0 * q),
        20,
    );
    let top = strain(2.6 * e0, 2.4 * e0 * q);
    k.walk(&mut h, strain(3.0 * e0, 1.5 * e0 * q), top, 20);
    assert_eq!(h.tension_shear().anchor.path, Path::Limit);
    k.walk(&mut h, top, strain(0.4 * top.n, 0.4 * top.m), 10);
    let committed = h;
    assert_eq!(committed.tension_shear().anchor.path, Path::UnloadReload);
    let xm = k.eps_max(&committed);
    let xa = committed.tension_shear().anchor.x;
    println!("anchor at {:.3} ε0, ε_max {:.3} ε0", xa / e0, xm / e0);
    assert!(xa < xm);

    // 3. first pass of the next increment: reload with some shear past ε_max → the trial switches
    let e1 = strain(2.6 * e0, 3.0 * e0 * q);
    assert!((e1.n * e1.n + a * e1.m * e1.m).sqrt() > xm);
    let first = k.law.update(&k.c, &e1, &committed);
    assert!(first.switched);
    assert_eq!(first.history.tension_shear().anchor.path, Path::Limit);

    // 4. option B re-solves from `committed` with the new flag; the strain it converges to has moved
    // (its neighbours redistribute) to a point between the anchor and the damage strain:
    // ε = 3.64 ε0, above the anchor's 3.54 ε0, below ε_max = 3.84 ε0
    let rb = k.law.with_flags_of(&committed, &first.history);
    let e2 = strain(2.6 * e0, 2.55 * e0 * q);
    let x2 = (e2.n * e2.n + a * e2.m * e2.m).sqrt();
    assert!(xa < x2 && x2 < xm, "{} {} {}", xa / e0, x2 / e0, xm / e0);
    let cap = k.strength(&e2, xm);
    // the transition blend may overshoot the cap by at most ≈ 0.26 β of it (transition module docs,
    // β = 0.1), so 3 % is the most a correct state can carry above σ_b(ε_max)
    let tol = 1.03;
    let a_stress = k.effective(k.law.stress(&k.c, &e2, &committed));
    assert!(
        a_stress <= tol * cap,
        "option A's unloading–reloading path: {a_stress} > cap {cap}"
    );
    // what option B commits: the converged re-solved state, with its stress on the committed path
    let up = k.law.update(&k.c, &e2, &rb);
    let committed_stress = k.effective(up.stress);
    let ts = up.history.tension_shear();
    println!(
        "cap {cap:.4} MPa; option A {a_stress:.4}; option B commits path {:?}, anchor ({:.3e}, \
         {:.4}), stress {committed_stress:.4}",
        ts.anchor.path, ts.anchor.x, ts.anchor.y
    );
    assert!(
        committed_stress <= tol * cap,
        "option B commits a healed stress {committed_stress} > damaged strength {cap}"
    );
    // the committed anchor of the unloading–reloading line lies on or below the damaged strength
    // of its own point (never on the virgin curve)
    assert!(
        ts.anchor.y <= tol * cap.max(k.strength(&e2, k.eps_max(&up.history))),
        "anchor {:?} above the damaged strength",
        ts.anchor
    );
    // a further pass from the committed state with the new flags switches no more (option B's
    // fixed point); its stress and the committed one differ only by the change of the damage
    // strain: the frozen x + d of the pass against ε_max of the updated maxima, here 3.944 against
    // 3.937 ε0, i.e. H·0.007 ε0 — well under 1 % of the stress
    let rb2 = k.law.with_flags_of(&committed, &up.history);
    let again = k.law.update(&k.c, &e2, &rb2);
    assert!(
        !again.switched,
        "option B does not reach a fixed point at the re-solved strain"
    );
    let pass = k.effective(k.law.stress(&k.c, &e2, &rb2));
    let kept = k.effective(again.stress);
    assert!((pass / kept - 1.0).abs() < 1e-2, "{pass} vs {kept}");
}

#[test]
fn limit_path_commit_under_a_non_proportional_path_stays_on_the_damaged_curve() {
    // On the limit path the effective strain can grow while staying below ε_max of the component
    // maxima (normal strain falls, shear rises). The committed stress must respect ε_max.
    let k = Case::new();
    let e0 = k.eps0;
    let a = k.law.params().alpha;
    let mut h = k.law.initial_history(&k.c);
    let q = 1.0 / a.sqrt();
    k.walk(&mut h, strain(0.0, 0.0), strain(3.0 * e0, 0.0), 60);
    // add shear at constant εN (ε 3 → 3.35 ε0), then let εN fall while the shear rises faster
    // (ε 3.35 → 3.54 ε0, increasing all the way, while ε_max of the maxima reaches 3.84 ε0)
    k.walk(
        &mut h,
        strain(3.0 * e0, 0.0),
        strain(3.0 * e0, 1.5 * e0 * q),
        20,
    );
    let to = strain(2.6 * e0, 2.4 * e0 * q);
    k.walk(&mut h, strain(3.0 * e0, 1.5 * e0 * q), to, 20);
    assert_eq!(h.tension_shear().anchor.path, Path::Limit);
    let xm = k.eps_max(&h);
    let cap = k.strength(&to, xm);
    let s = k.effective(k.law.stress(&k.c, &to, &h));
    println!(
        "ε_max {:.3} ε0, cap {cap:.4}, committed stress {s:.4}, path {:?}",
        xm / e0,
        h.tension_shear().anchor.path
    );
    // same blend allowance as above
    assert!(s <= 1.03 * cap, "healed: {s} > damaged strength {cap}");
}
