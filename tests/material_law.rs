//! Facet-level checks of the laws (spec §10 item 3): elastic boundary, fracture energies, unloading
//! rules, symmetry, history sizes per effect combination and the path-switch bookkeeping.

use ldpm::material::history::talk_history_bytes;
use ldpm::material::point::{PointRecord, run_path};
use ldpm::material::spec::LawVisitor;
use ldpm::material::transition::{Path, Segment};
use ldpm::material::{
    BranchFlags, Cusatis2011, CusatisParams, Effects, FacetGeom, FacetLaw, FacetStrain, LawSpec,
    Off, On, TalkLaw, TalkOptions, TalkParams, VolumetricStrain,
};
use std::f64::consts::FRAC_PI_2;

type Talk = TalkLaw<On, On, On>;

fn talk(set: &str) -> Talk {
    Talk::new(TalkParams::builtin(set).unwrap(), TalkOptions::default()).unwrap()
}

fn geom(le: f64) -> FacetGeom {
    FacetGeom {
        length: le,
        area: 1.0,
        diameters: [0.0, 0.0],
    }
}

fn strain(n: f64, m: f64, l: f64) -> FacetStrain<f64> {
    FacetStrain { n, m, l, v: 0.0 }
}

/// Monotone path along `dir` (unit strain direction): `n1` steps up to `x1`, then `n2` steps to `x2`.
fn two_stage(dir: [f64; 3], x1: f64, n1: usize, x2: f64, n2: usize) -> Vec<FacetStrain<f64>> {
    let mut v = Vec::with_capacity(n1 + n2);
    for k in 1..=n1 {
        let x = x1 * k as f64 / n1 as f64;
        v.push(strain(dir[0] * x, dir[1] * x, dir[2] * x));
    }
    for k in 1..=n2 {
        let x = x1 + (x2 - x1) * k as f64 / n2 as f64;
        v.push(strain(dir[0] * x, dir[1] * x, dir[2] * x));
    }
    v
}

fn last(r: &[PointRecord]) -> &PointRecord {
    r.last().unwrap()
}

#[test]
fn talk_elastic_boundary_end_points_and_ellipse() {
    for set in TalkParams::BUILTIN_NAMES {
        let law = talk(set);
        let p = *law.params();
        // a short element: no snap-back guard, the strengths are the table's
        let c = law.prepare(&geom(1.0)).unwrap();
        assert!(!c.brittle_t && !c.brittle_s, "{set}");
        let tol = 1e-12 * p.sigma_c0; // round-off of the closed form
        assert!((law.sigma0(&c, FRAC_PI_2) - p.sigma_t).abs() < tol, "{set}");
        assert!(
            (law.sigma0(&c, 0.0) - p.sigma_s() / p.alpha.sqrt()).abs() < tol,
            "{set}"
        );
        assert!(
            (law.sigma0(&c, -FRAC_PI_2) - p.sigma_c0).abs() < tol,
            "{set}"
        );
        // in between, (σN, σT) = σ0 (sin ω, √α cos ω) lies on σT² = σs²/(σt σc)(σt − σN)(σN + σc)
        for i in 1..40 {
            let w = -FRAC_PI_2 + std::f64::consts::PI * i as f64 / 40.0;
            let s0 = law.sigma0(&c, w);
            let (sn, st) = (s0 * w.sin(), s0 * p.alpha.sqrt() * w.cos());
            let rhs = p.sigma_s().powi(2) / (p.sigma_t * p.sigma_c0)
                * (p.sigma_t - sn)
                * (sn + p.sigma_c0);
            assert!(
                (st * st - rhs).abs() < 1e-10 * p.sigma_s().powi(2),
                "{set} ω = {w}: {} vs {rhs}",
                st * st
            );
        }
    }
}

/// Energy per unit area dissipated to full separation along a pure mode. Steps: 2000 up to the peak
/// (resolving the transition zone, 10 % of the elastic branch wide) and 6000 over 30 decay lengths
/// of the exponential softening (stress e⁻³⁰ of the peak at the end): the trapezoid error is then
/// ~(1/200)²/12 ≈ 2e-6 relative and the truncated tail e⁻³⁰ — both far below the 0.5 % tolerance.
fn dissipated_to_separation<L: FacetLaw>(
    law: &L,
    le: f64,
    dir: [f64; 3],
    x_peak: f64,
    decay: f64,
) -> (f64, f64) {
    let path = two_stage(dir, x_peak, 2000, x_peak + 30.0 * decay, 6000);
    let r = run_path(law, le, &path).unwrap();
    let peak = r.iter().map(|p| p.sigma_eff).fold(0.0, f64::max);
    (last(&r).dissipated, last(&r).sigma_eff / peak)
}

#[test]
fn talk_pure_tension_dissipates_g_t_with_and_without_snap_back_guard() {
    // three-point bending: l_t = 453 mm ≫ l_e = 5; biaxial: l_t = 11.1 mm < l_e = 20 (guard active)
    for (set, le, brittle) in [
        ("three_point_bending", 5.0, false),
        ("biaxial", 20.0, true),
        ("tensile_splitting", 12.0, false),
    ] {
        let law = talk(set);
        let p = *law.params();
        let c = law.prepare(&geom(le)).unwrap();
        assert_eq!(c.brittle_t, brittle, "{set}");
        let e = p.e0;
        let (d, residual) =
            dissipated_to_separation(&law, le, [1.0, 0.0, 0.0], c.sigma_t / e, c.sigma_t / c.k_t);
        assert!(residual < 1e-10, "{set}: not separated ({residual})");
        let rel = (d - p.g_t).abs() / p.g_t;
        println!(
            "talk {set} l_e = {le}: dissipated {d:.6} N/mm, G_t {}, relative error {rel:.2e}",
            p.g_t
        );
        // 0.5 %: the transition curve adds ≤ 0.15 β² of the elastic energy (≈ 0.05 % at most) and the
        // discretization error is ~1e-5 (see dissipated_to_separation)
        assert!(
            rel < 5e-3,
            "{set} l_e = {le}: dissipated {d} vs G_t {} ({rel:.2e})",
            p.g_t
        );
    }
}

#[test]
fn snap_back_guard_factor_bounds_the_softening_modulus_and_keeps_g_t() {
    // Three-point-bending set with G_t lowered so that l_t = 2 mm, element 6 mm: guarded for every
    // χ. The guard gives K_t = 2E/(1/χ − 1) and σ_t √(χ l_t/l_e), exactly; the energy to separation
    // stays G_t (tolerance as in the test above).
    let mut p = TalkParams::builtin("three_point_bending").unwrap();
    p.g_t = p.sigma_t * p.sigma_t * 2.0 / (2.0 * p.e0);
    let le = 6.0;
    for chi in [0.2, 0.5, 0.99] {
        let law = Talk::new(
            p,
            TalkOptions {
                snap_back_chi: chi,
                ..Default::default()
            },
        )
        .unwrap();
        let c = law.prepare(&geom(le)).unwrap();
        assert!(c.brittle_t, "chi {chi}");
        let k = 2.0 * p.e0 / (1.0 / chi - 1.0);
        assert!((c.k_t - k).abs() <= 1e-12 * k, "chi {chi}: K_t {}", c.k_t);
        let s = p.sigma_t * (chi * 2.0 / le).sqrt();
        assert!(
            (c.sigma_t - s).abs() <= 1e-12 * s,
            "chi {chi}: sigma_t {}",
            c.sigma_t
        );
        let (d, residual) = dissipated_to_separation(
            &law,
            le,
            [1.0, 0.0, 0.0],
            c.sigma_t / p.e0,
            c.sigma_t / c.k_t,
        );
        assert!(residual < 1e-10, "chi {chi}: not separated ({residual})");
        assert!(
            (d - p.g_t).abs() < 5e-3 * p.g_t,
            "chi {chi}: {d} vs {}",
            p.g_t
        );
    }
    // Outside (0, 1) the option is refused by name.
    for chi in [0.0, 1.0, -0.5, f64::NAN] {
        let err = Talk::new(
            p,
            TalkOptions {
                snap_back_chi: chi,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("snap_back_chi"), "{err}");
    }
}

#[test]
fn talk_pure_shear_dissipates_g_s_with_and_without_snap_back_guard() {
    // unconfined compression set: l_s = 10.6 mm; l_e = 5 (regular) and 20 (guard)
    for (le, brittle) in [(5.0, false), (20.0, true)] {
        let law = talk("unconfined_compression");
        let p = *law.params();
        let c = law.prepare(&geom(le)).unwrap();
        assert_eq!(c.brittle_s, brittle);
        let et = p.alpha * p.e0;
        for dir in [[0.0, 1.0, 0.0], [0.0, -0.6, 0.8]] {
            let (d, residual) =
                dissipated_to_separation(&law, le, dir, c.sigma_s / et, c.sigma_s / c.k_s);
            assert!(residual < 1e-10);
            let rel = (d - p.g_s).abs() / p.g_s;
            println!(
                "talk shear {dir:?} l_e = {le}: dissipated {d:.6} N/mm, G_s {}, relative error {rel:.2e}",
                p.g_s
            );
            assert!(
                rel < 5e-3,
                "l_e = {le}: dissipated {d} vs G_s {} ({rel:.2e})",
                p.g_s
            );
        }
    }
}

#[test]
fn cusatis_pure_tension_dissipates_g_t_with_and_without_snap_back_guard() {
    let p = CusatisParams::builtin("chrono_benchmark").unwrap();
    let law = Cusatis2011::<On, On, On>::new(p).unwrap();
    for (le, brittle) in [(10.0, false), (600.0, true)] {
        let c = law.prepare(&geom(le)).unwrap();
        assert_eq!(c.brittle, brittle);
        let (d, residual) = dissipated_to_separation(
            &law,
            le,
            [1.0, 0.0, 0.0],
            c.sigma_t / p.e0,
            c.sigma_t / c.h_t,
        );
        assert!(residual < 1e-10);
        let rel = (d - p.g_t()).abs() / p.g_t();
        println!(
            "cusatis2011 l_e = {le}: dissipated {d:.6} N/mm, G_t {:.6}, relative error {rel:.2e}",
            p.g_t()
        );
        assert!(rel < 5e-3, "l_e = {le}: {d} vs {} ({rel:.2e})", p.g_t());
    }
}

#[test]
fn talk_tension_unloading_reloading_follows_the_elastic_line() {
    let law = talk("three_point_bending");
    let p = *law.params();
    let le = 5.0;
    let c = law.prepare(&geom(le)).unwrap();
    let (e, st) = (p.e0, c.sigma_t);
    let eps0 = st / e;
    let limit = |x: f64| st * (-c.k_t * (x - eps0) / st).exp();
    let h0 = law.initial_history(&c);
    // load to 3 ε0 on the softening curve in 60 increments
    let mut h = h0;
    for k in 1..=60 {
        h = law
            .update(&c, &strain(3.0 * eps0 * k as f64 / 60.0, 0.0, 0.0), &h)
            .history;
    }
    let x1 = 3.0 * eps0;
    assert_eq!(law.flags(&h), BranchFlags(BranchFlags::FRACTURE_LIMIT));
    let s1 = law.stress(&c, &strain(x1, 0.0, 0.0), &h)[0];
    assert!((s1 - limit(x1)).abs() < 1e-12 * st, "{s1} vs {}", limit(x1));
    // unload to 2.9 ε0: flag switches to unloading–reloading, the stress is on the line of slope E
    let x2 = 2.9 * eps0;
    let up = law.update(&c, &strain(x2, 0.0, 0.0), &h);
    assert!(up.switched);
    assert_eq!(law.flags(&up.history), BranchFlags::NONE);
    let line = s1 - e * (x1 - x2);
    assert!(line > 0.0);
    assert!(
        (up.stress[0] - line).abs() < 1e-10 * st,
        "{} vs {line}",
        up.stress[0]
    );
    let h = up.history;
    // further unloading below the zero crossing of the line: zero stress (residual opening)
    let x_zero = x1 - s1 / e;
    assert_eq!(law.stress(&c, &strain(0.5 * x_zero, 0.0, 0.0), &h)[0], 0.0);
    // reloading: the line up to the transition, which ends on the limit point (x1, σ_b(x1))
    let seg = |x: f64| law.segments(&c, &strain(x, 0.0, 0.0), &h)[0].unwrap();
    assert_eq!(seg(x2), Segment::Line);
    assert_eq!(seg(x1 * (1.0 - 1e-4)), Segment::Blend);
    assert_eq!(seg(x1 * (1.0 + 1e-4)), Segment::Tangent);
    assert!((law.stress(&c, &strain(x1, 0.0, 0.0), &h)[0] - s1).abs() < 1e-12 * st);
    // the blend lies between the line and the tangent of the limit curve (spec §4.2 error bound)
    let x = x1 - 0.02 * s1 / e;
    let s = law.stress(&c, &strain(x, 0.0, 0.0), &h)[0];
    let tangent = s1 - c.k_t * s1 / st * (x - x1);
    assert!(s > s1 - e * (x1 - x) && s < tangent, "{s}");
    // committing beyond the intersection returns to the limit path, at σ_b of the current strain
    let x3 = 3.05 * eps0;
    let up = law.update(&c, &strain(x3, 0.0, 0.0), &h);
    assert!(up.switched);
    assert!((up.stress[0] - limit(x3)).abs() < 1e-12 * st);
}

#[test]
fn talk_compression_unloads_with_the_elastic_modulus() {
    // The hand values below read εV as the per-tet mean strain.
    let law = Talk::new(
        TalkParams::builtin("three_point_bending").unwrap(),
        TalkOptions {
            volumetric_strain: VolumetricStrain::PerTetMean,
            ..Default::default()
        },
    )
    .unwrap();
    let p = *law.params();
    let c = law.prepare(&geom(5.0)).unwrap();
    let (e, sc) = (p.e0, p.sigma_c0);
    let ec = sc / e;
    // volumetric strain εV = εN / 3 (hydrostatic-like): r_DV = 2, H_c = H_c0 / (1 + κc2 (2 − κc1))
    let hc = p.h_c0() / (1.0 + p.kappa_c2 * (2.0 - p.kappa_c1));
    let at = |x: f64| FacetStrain {
        n: -x,
        m: 0.0,
        l: 0.0,
        v: -x / 3.0,
    };
    let limit = |x: f64| sc * (hc * (x - ec) / sc).exp();
    let mut h = law.initial_history(&c);
    for k in 1..=50 {
        h = law.update(&c, &at(3.0 * ec * k as f64 / 50.0), &h).history;
    }
    assert!(law.flags(&h).compression_limit());
    let x1 = 3.0 * ec;
    let s1 = -law.stress(&c, &at(x1), &h)[0];
    assert!((s1 - limit(x1)).abs() < 1e-10 * sc, "{s1} vs {}", limit(x1));
    let x2 = 2.8 * ec; // below the transition zone (width ≈ 0.11 εc here)
    let up = law.update(&c, &at(x2), &h);
    assert!(up.switched);
    assert!((-up.stress[0] - (s1 - e * (x1 - x2))).abs() < 1e-9 * sc);
    // expanding volume (εV ≥ 0): perfectly plastic at σc0
    let mut h = law.initial_history(&c);
    for k in 1..=50 {
        h = law
            .update(
                &c,
                &FacetStrain {
                    n: -3.0 * ec * k as f64 / 50.0,
                    m: 0.0,
                    l: 0.0,
                    v: 1e-4,
                },
                &h,
            )
            .history;
    }
    let s = law.stress(
        &c,
        &FacetStrain {
            n: -3.0 * ec,
            m: 0.0,
            l: 0.0,
            v: 1e-4,
        },
        &h,
    )[0];
    assert!((s + sc).abs() < 1e-12 * sc, "{s}");
}

#[test]
fn talk_compressive_shear_unloads_with_the_shear_modulus_and_meets_the_tension_side() {
    let law = talk("unconfined_compression");
    let p = *law.params();
    let c = law.prepare(&geom(5.0)).unwrap();
    let et = p.alpha * p.e0;
    let g0 = c.sigma_s / et;
    // shear with a tiny compressive normal strain, past the peak
    let at = |x: f64, n: f64| strain(n, 0.6 * x, 0.8 * x);
    let mut h = law.initial_history(&c);
    for k in 1..=80 {
        h = law
            .update(&c, &at(2.0 * g0 * k as f64 / 80.0, -1e-9), &h)
            .history;
    }
    assert!(law.flags(&h).fracture_limit());
    let tau = |s: [f64; 3]| (s[1] * s[1] + s[2] * s[2]).sqrt();
    let s1 = tau(law.stress(&c, &at(2.0 * g0, -1e-9), &h));
    let x2 = 1.9 * g0;
    let up = law.update(&c, &at(x2, -1e-9), &h);
    assert!(up.switched);
    assert!((tau(up.stress) - (s1 - et * 0.1 * g0)).abs() < 1e-6 * c.sigma_s);
    // the same history seen from the tension side: equal shear stress across εN = 0
    let h = up.history;
    let minus = law.stress(&c, &at(x2, -1e-14), &h);
    let plus = law.stress(&c, &at(x2, 1e-14), &h);
    for i in 0..3 {
        assert!(
            (minus[i] - plus[i]).abs() < 1e-9 * c.sigma_s,
            "{minus:?} {plus:?}"
        );
    }
}

#[test]
fn cusatis_unloading_rules() {
    let p = CusatisParams::builtin("chrono_benchmark").unwrap();
    let law = Cusatis2011::<On, On, On>::new(p).unwrap();
    let c = law.prepare(&geom(10.0)).unwrap();
    let e = p.e0;
    let eps0 = c.sigma_t / e;
    let mut h = law.initial_history(&c);
    for k in 1..=40 {
        h = law
            .update(&c, &strain(2.0 * eps0 * k as f64 / 40.0, 0.0, 0.0), &h)
            .history;
    }
    let s1 = law.stress(&c, &strain(2.0 * eps0, 0.0, 0.0), &h)[0];
    let sb = c.sigma_t * (-c.h_t * eps0 / c.sigma_t).exp();
    assert!((s1 - sb).abs() < 1e-12 * c.sigma_t);
    let s2 = law.stress(&c, &strain(1.98 * eps0, 0.0, 0.0), &h)[0];
    assert!((s2 - (s1 - e * 0.02 * eps0)).abs() < 1e-10 * c.sigma_t);
    // compression: elastic up to σc0 (plateau for εDV ≤ 0 … here εV = 0, β = 0: εDV = 0 → σbc = σc0)
    let ec = p.sigma_c0 / e;
    let mut h = law.initial_history(&c);
    for k in 1..=40 {
        h = law
            .update(&c, &strain(-2.0 * ec * k as f64 / 40.0, 0.0, 0.0), &h)
            .history;
    }
    let s = law.stress(&c, &strain(-2.0 * ec, 0.0, 0.0), &h)[0];
    assert!((s + p.sigma_c0).abs() < 1e-9 * p.sigma_c0, "{s}");
    let s = law.stress(&c, &strain(-1.9 * ec, 0.0, 0.0), &h)[0];
    assert!(
        (s - (-p.sigma_c0 + e * 0.1 * ec)).abs() < 1e-9 * p.sigma_c0,
        "{s}"
    );
    // compressive shear: elastic predictor from the last converged shear state, friction cap
    let sn_strain = -0.5 * ec;
    let mut h = law.initial_history(&c);
    for k in 1..=40 {
        h = law
            .update(&c, &strain(sn_strain, 0.0, 0.01 * k as f64 / 40.0), &h)
            .history;
    }
    let s = law.stress(&c, &strain(sn_strain, 0.0, 0.01), &h);
    let sn = s[0];
    let d = (p.mu_0 - p.mu_inf) * p.sigma_n0;
    let sbs = p.sigma_s() + d - p.mu_inf * sn - d * (sn / p.sigma_n0).exp();
    assert!((s[2] - sbs).abs() < 1e-9 * sbs, "{s:?} {sbs}");
    let s_un = law.stress(&c, &strain(sn_strain, 0.0, 0.0099), &h);
    assert!((s_un[2] - (sbs - p.alpha * e * 1e-4)).abs() < 1e-9 * sbs);
}

/// Mirror the shear strains of a path and check the stresses mirror: σN even, σM, σL odd.
fn check_shear_odd<L: FacetLaw>(law: &L, le: f64, path: &[FacetStrain<f64>]) {
    let mirrored: Vec<_> = path
        .iter()
        .map(|e| FacetStrain {
            m: -e.m,
            l: -e.l,
            ..*e
        })
        .collect();
    let a = run_path(law, le, path).unwrap();
    let b = run_path(law, le, &mirrored).unwrap();
    for (x, y) in a.iter().zip(&b) {
        let scale = 1e-14 * (1.0 + x.sigma_eff);
        assert!(
            (x.stress[0] - y.stress[0]).abs() <= scale,
            "{} {}",
            law.name(),
            x.stress[0] - y.stress[0]
        );
        assert!((x.stress[1] + y.stress[1]).abs() <= scale);
        assert!((x.stress[2] + y.stress[2]).abs() <= scale);
        assert!((x.dissipated - y.dissipated).abs() <= 1e-12 * (1.0 + x.dissipated.abs()));
    }
}

#[test]
fn shear_is_odd_in_the_tangential_strains() {
    // a load–unload path through tension, shear and compression
    let pts = [
        [0.0, 0.0, 0.0],
        [2e-4, 1e-4, -5e-5],
        [1e-4, 3e-4, 1e-4],
        [-1e-3, 4e-4, 2e-4],
        [-3e-3, -1e-4, 5e-4],
        [5e-4, 2e-4, -1e-4],
    ];
    let mut path = Vec::new();
    for w in pts.windows(2) {
        for k in 1..=30 {
            let t = k as f64 / 30.0;
            let e: Vec<f64> = (0..3).map(|i| w[0][i] + t * (w[1][i] - w[0][i])).collect();
            path.push(FacetStrain {
                n: e[0],
                m: e[1],
                l: e[2],
                v: e[0] / 3.0,
            });
        }
    }
    check_shear_odd(&talk("three_point_bending"), 5.0, &path);
    check_shear_odd(
        &TalkLaw::<On, Off, Off>::new(
            TalkParams::builtin("biaxial").unwrap(),
            TalkOptions::default(),
        )
        .unwrap(),
        20.0,
        &path,
    );
    check_shear_odd(
        &Cusatis2011::<On, On, On>::new(CusatisParams::builtin("chrono_benchmark").unwrap())
            .unwrap(),
        10.0,
        &path,
    );
}

struct Bytes;
impl LawVisitor for Bytes {
    type Output = (usize, bool);
    fn visit<L: FacetLaw + 'static>(self, _law: L) -> (usize, bool) {
        (std::mem::size_of::<L::History>(), L::USES_VOLUMETRIC)
    }
}

#[test]
fn history_bytes_per_effect_combination() {
    // talk: tension–shear part 40 bytes (anchor with flag 24, two maxima 16), compressive normal part
    // 24 bytes (anchor with flag); friction has no history. Cusatis 2011: tension + shear state 64,
    // compressive normal state 16.
    let talk_p = TalkParams::builtin("three_point_bending").unwrap();
    let cus_p = CusatisParams::builtin("chrono_benchmark").unwrap();
    println!("history bytes per facet (fracture, compression, friction):");
    for fx in Effects::all_combinations() {
        let t = LawSpec::talk(talk_p, fx, TalkOptions::default())
            .unwrap()
            .visit(Bytes)
            .unwrap();
        let c = LawSpec::cusatis2011(cus_p, fx)
            .unwrap()
            .visit(Bytes)
            .unwrap();
        println!(
            "  {fx:<28} talk {:>3} B   cusatis2011 {:>3} B   uses εV: {}",
            t.0, c.0, t.1
        );
        let expect_t = if fx.fracture { 40 } else { 0 } + if fx.compression { 24 } else { 0 };
        let expect_c = if fx.fracture { 64 } else { 0 } + if fx.compression { 16 } else { 0 };
        assert_eq!(t, (expect_t, fx.compression), "{fx}");
        assert_eq!(c, (expect_c, fx.compression), "{fx}");
        assert_eq!(talk_history_bytes(fx.fracture, fx.compression), expect_t);
    }
    assert_eq!(
        std::mem::size_of::<<TalkLaw<Off, Off, Off> as FacetLaw>::History>(),
        0
    );
    assert_eq!(
        std::mem::size_of::<<ldpm::material::Elastic as FacetLaw>::History>(),
        0
    );
}

#[test]
fn path_switch_option_b_reaches_a_fixed_point_in_one_pass() {
    // Option B re-solves the increment from the committed state with the trial flags. At the same
    // strain, the re-flagged history must reproduce the committed stress and switch no further.
    let law = talk("three_point_bending");
    let c = law.prepare(&geom(5.0)).unwrap();
    let eps0 = c.sigma_t / law.params().e0;
    let h0 = law.initial_history(&c);
    let e = strain(1.3 * eps0, 0.2 * eps0, 0.0); // past the peak in one increment
    let up = law.update(&c, &e, &h0);
    assert!(up.switched);
    assert_eq!(up.history.tension_shear().anchor.path, Path::Limit);
    let converged = law.stress(&c, &e, &h0);
    assert!(
        converged != up.stress,
        "option A leaves an out-of-balance here"
    );
    let reflagged = law.with_flags_of(&h0, &up.history);
    assert_eq!(law.stress(&c, &e, &reflagged), up.stress);
    let again = law.update(&c, &e, &reflagged);
    assert!(!again.switched);
    assert_eq!(again.history, up.history);
    // an unloading–reloading commit without a switch leaves the history unchanged
    let small = strain(0.5 * eps0, 0.0, 0.0);
    let up = law.update(&c, &small, &h0);
    assert!(!up.switched);
    assert_eq!(up.history, h0);
}

#[test]
fn parameters_are_validated_on_construction() {
    let mut p = TalkParams::builtin("three_point_bending").unwrap();
    p.g_t = -1.0;
    let e = Talk::new(p, TalkOptions::default()).unwrap_err();
    assert!(e.to_string().contains("G_t"), "{e}");
    let e = Talk::new(
        TalkParams::builtin("biaxial").unwrap(),
        TalkOptions {
            transition_width: 1.5,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("transition_width"), "{e}");
    let e = talk("biaxial").prepare(&geom(0.0)).unwrap_err();
    assert!(e.to_string().contains("length"), "{e}");
    let mut q = CusatisParams::builtin("chrono_benchmark").unwrap();
    q.kappa_c3 = 0.0;
    assert!(
        Cusatis2011::<On, On, On>::new(q)
            .unwrap_err()
            .to_string()
            .contains("kappa_c3")
    );
}

#[test]
fn material_table_of_a_scene_selects_law_and_effects_by_name() {
    use ldpm::material::{LawName, MaterialSpec};
    let spec: MaterialSpec = toml::from_str(
        r#"law = "talk"
params = "biaxial"
effects = ["fracture", "friction"]
transition_width = 0.2"#,
    )
    .unwrap();
    let law = spec.resolve().unwrap();
    assert_eq!(law.name(), LawName::Talk);
    assert_eq!(
        law.effects(),
        Effects {
            fracture: true,
            compression: false,
            friction: true
        }
    );
    assert_eq!(law.visit(Bytes).unwrap(), (40, false));
    // inline parameters, unknown keys and misplaced options are errors naming the key
    let inline: MaterialSpec = toml::from_str(
        r#"law = "elastic"
params = { E0 = 30000.0, alpha = 0.2 }"#,
    )
    .unwrap();
    assert_eq!(inline.resolve().unwrap().visit(Bytes).unwrap(), (0, false));
    let typo = toml::from_str::<MaterialSpec>("law = \"talk\"\nparams = \"biaxial\"\neffect = []");
    assert!(typo.unwrap_err().to_string().contains("effect"));
    let bad: MaterialSpec = toml::from_str(
        r#"law = "cusatis2011"
params = "chrono_benchmark"
transition_width = 0.1"#,
    )
    .unwrap();
    assert!(
        bad.resolve()
            .unwrap_err()
            .to_string()
            .contains("transition_width")
    );
    for (law, chi) in [
        ("cusatis2011\"\nparams = \"chrono_benchmark", "0.5"),
        ("talk\"\nparams = \"biaxial", "1.0"),
    ] {
        let bad: MaterialSpec =
            toml::from_str(&format!("law = \"{law}\"\nsnap_back_chi = {chi}")).unwrap();
        let e = bad.resolve().unwrap_err().to_string();
        assert!(e.contains("snap_back_chi"), "{e}");
    }
    let mild: MaterialSpec =
        toml::from_str("law = \"talk\"\nparams = \"biaxial\"\nsnap_back_chi = 0.25").unwrap();
    assert!(mild.resolve().is_ok());
    let bad: MaterialSpec = toml::from_str(
        r#"law = "talk"
params = "biaxial"
effects = ["compression", "friction"]"#,
    )
    .unwrap();
    assert!(bad.resolve().unwrap_err().to_string().contains("friction"));
    let bad: MaterialSpec = toml::from_str(
        r#"law = "talk"
params = { E0 = 30000.0, alpha = 0.2 }"#,
    )
    .unwrap();
    assert!(
        bad.resolve()
            .unwrap_err()
            .to_string()
            .contains("missing field")
    );
}

#[test]
fn volumetric_strain_conventions_against_hand_computed_hardening() {
    // The kinematics supplies the per-tet mean strain v = (V − V0)/(3 V0). Take v = −x/9 on a facet
    // compressed to εN = −x: by hand, εV = −x/9 (per-tet mean) or −x/3 (relative, 3 v), so
    // r_DV = (εN − εV)/εV = 8 or 2 and H_c = H_c0 / (1 + κc2 ⟨r_DV − κc1⟩); on the virgin limit path
    // σ = σc exp(H_c (x − εc)/σc). Tolerance: the monotonic path is on the limit curve exactly (the
    // law evaluates it holonomically), so only rounding remains — 1e-10 of σc.
    let p = TalkParams::builtin("three_point_bending").unwrap();
    let (e, sc) = (p.e0, p.sigma_c0);
    let ec = sc / e;
    let at = |x: f64| FacetStrain {
        n: -x,
        m: 0.0,
        l: 0.0,
        v: -x / 9.0,
    };
    let x1 = 3.0 * ec;
    let mut got = Vec::new();
    for (conv, ev_over_x) in [
        (VolumetricStrain::PerTetMean, 1.0 / 9.0),
        (VolumetricStrain::Relative, 1.0 / 3.0),
    ] {
        let law = Talk::new(
            p,
            TalkOptions {
                volumetric_strain: conv,
                ..Default::default()
            },
        )
        .unwrap();
        let c = law.prepare(&geom(5.0)).unwrap();
        let r_dv = (1.0 - ev_over_x) / ev_over_x;
        let hc = p.h_c0() / (1.0 + p.kappa_c2 * (r_dv - p.kappa_c1).max(0.0));
        let mut h = law.initial_history(&c);
        for k in 1..=50 {
            h = law.update(&c, &at(x1 * k as f64 / 50.0), &h).history;
        }
        let s1 = -law.stress(&c, &at(x1), &h)[0];
        let expect = sc * (hc * (x1 - ec) / sc).exp();
        assert!(
            (s1 - expect).abs() < 1e-10 * sc,
            "{conv:?}: {s1} vs {expect}"
        );
        got.push(s1);
    }
    // The conventions differ here (r_DV = 8 against 2 on either side of κc1).
    assert!(p.kappa_c1 < 2.0 && p.kappa_c2 > 0.0);
    assert!((got[0] - got[1]).abs() > 1e-3 * sc);
    // The built-in talk sets default to the convention they were calibrated with.
    assert_eq!(
        TalkOptions::default().volumetric_strain,
        VolumetricStrain::Relative
    );
}
