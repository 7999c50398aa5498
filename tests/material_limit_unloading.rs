//! `[material] limit_unloading`: a facet on its limit path that unloads inside the iterations of an
//! increment. With `"commit"` (the talk's rule) it is evaluated holonomically and climbs back up its
//! softening curve; with `"iterations"` it follows the unloading–reloading branch the commit would
//! give it, joined to the limit curve with the same value and slope at the anchor.

use ldpm::material::{
    FacetGeom, FacetLaw, FacetStrain, LawSpec, LimitUnloading, MaterialSpec, Off, On, TalkLaw,
    TalkOptions, TalkParams,
};
use num_dual::Dual64;

type Fracture = TalkLaw<On, Off, Off>;

fn law(u: LimitUnloading) -> Fracture {
    let p = TalkParams::builtin("three_point_bending").unwrap();
    TalkLaw::new(
        p,
        TalkOptions {
            limit_unloading: u,
            ..Default::default()
        },
    )
    .unwrap()
}

fn tension(n: f64) -> FacetStrain<f64> {
    FacetStrain {
        n,
        m: 0.0,
        l: 0.0,
        v: 0.0,
    }
}

/// A 5 mm facet pulled in pure tension to `x` times its peak strain in 200 committed increments:
/// its consts and committed history (on the limit path), and the peak strain.
fn softened(
    l: &Fracture,
    x: f64,
) -> (
    <Fracture as FacetLaw>::Consts,
    <Fracture as FacetLaw>::History,
    f64,
) {
    let c = l
        .prepare(&FacetGeom {
            length: 5.0,
            area: 1.0,
            diameters: [0.0, 0.0],
        })
        .unwrap();
    let p = TalkParams::builtin("three_point_bending").unwrap();
    let x0 = p.sigma_t / p.e0;
    let mut h = l.initial_history(&c);
    for k in 1..=200 {
        h = l
            .update(&c, &tension(x * x0 * k as f64 / 200.0), &h)
            .history;
    }
    assert!(l.flags(&h).fracture_limit(), "not on the limit path");
    (c, h, x0)
}

#[test]
fn an_unloading_limit_facet_heals_only_under_the_commit_rule() {
    let (lc, li) = (law(LimitUnloading::Commit), law(LimitUnloading::Iterations));
    let (c, h, x0) = softened(&lc, 3.0);
    let xc = 3.0 * x0;
    let sc = lc.stress(&c, &tension(xc), &h)[0];
    // both rules agree at and beyond the anchor (the limit curve), bit for bit
    for x in [xc, 1.01 * xc, 1.5 * xc] {
        assert_eq!(
            lc.stress(&c, &tension(x), &h),
            li.stress(&c, &tension(x), &h)
        );
    }
    // 5 % below the anchor: the talk's rule climbs back up the softening curve, the other
    // unloads, and its stress there is the one the commit keeps (the same branch, anchor and
    // transition curve), to round-off
    let x = 0.95 * xc;
    let heal = lc.stress(&c, &tension(x), &h)[0];
    let unload = li.stress(&c, &tension(x), &h)[0];
    assert!(heal > sc, "commit rule: {heal} ≤ {sc}");
    assert!(unload < sc, "iterations rule: {unload} ≥ {sc}");
    let committed = lc.update(&c, &tension(x), &h);
    assert!(committed.switched);
    assert!(
        (committed.stress[0] - unload).abs() <= 1e-14 * sc,
        "{} vs {unload}",
        committed.stress[0]
    );
    // far below the anchor, off the transition curve: the elastic unloading line of slope E
    let p = TalkParams::builtin("three_point_bending").unwrap();
    let x = 0.5 * xc;
    let line = sc - p.e0 * (xc - x);
    let s = li.stress(&c, &tension(x), &h)[0];
    assert!((s - line.max(0.0)).abs() <= 1e-12 * sc, "{s} vs {line}");
}

#[test]
fn the_two_pieces_join_with_the_same_value_and_slope_at_the_anchor() {
    let li = law(LimitUnloading::Iterations);
    let (c, h, x0) = softened(&li, 3.0);
    let xc = 3.0 * x0;
    let d = |x: f64| li.stress(&c, &tension_dual(x), &h)[0];
    let (below, above) = (d(xc * (1.0 - 1e-12)), d(xc));
    // value: continuous (the blend ends at the anchor with the anchor's stress); slope: the
    // transition curve ends with the limit curve's slope E_int, so the AD slopes on the two sides
    // agree to the change of the slope over 1e-12 of the strain (a few 1e-9 of it here)
    assert!(
        (below.re - above.re).abs() <= 1e-9 * above.re,
        "{below} {above}"
    );
    assert!(above.eps < 0.0, "softening slope {}", above.eps);
    assert!(
        (below.eps - above.eps).abs() <= 1e-6 * above.eps.abs(),
        "slopes {} {}",
        below.eps,
        above.eps
    );
    // and AD matches central differences below the anchor (the new piece is differentiated
    // exactly): step 1e-7 of the strain, inside the transition curve
    let x = xc * (1.0 - 2e-4);
    let h_fd = 1e-7 * xc;
    let f = |x: f64| li.stress(&c, &tension(x), &h)[0];
    let fd = (f(x + h_fd) - f(x - h_fd)) / (2.0 * h_fd);
    let ad = d(x).eps;
    assert!((ad - fd).abs() <= 1e-5 * ad.abs(), "AD {ad} FD {fd}");
}

fn tension_dual(x: f64) -> FacetStrain<Dual64> {
    FacetStrain {
        n: Dual64::new(x, 1.0),
        m: Dual64::from(0.0),
        l: Dual64::from(0.0),
        v: Dual64::from(0.0),
    }
}

#[test]
fn the_scene_key_selects_the_rule_and_is_refused_for_other_laws() {
    let spec: MaterialSpec = toml::from_str(
        r#"law = "talk"
params = "three_point_bending"
limit_unloading = "iterations""#,
    )
    .unwrap();
    match spec.resolve().unwrap() {
        LawSpec::Talk { options, .. } => {
            assert_eq!(options.limit_unloading, LimitUnloading::Iterations)
        }
        other => panic!("{other:?}"),
    }
    let bad: MaterialSpec = toml::from_str(
        r#"law = "cusatis2011"
params = "chrono_benchmark"
limit_unloading = "iterations""#,
    )
    .unwrap();
    let e = bad.resolve().unwrap_err().to_string();
    assert!(e.contains("limit_unloading"), "{e}");
    assert!(
        toml::from_str::<MaterialSpec>(
            r#"law = "talk"
params = "three_point_bending"
limit_unloading = "sometimes""#
        )
        .is_err()
    );
}
