//! One conformance suite for every Jacobian backend (spec §6, §10 item 7): on elastic, damaged and
//! transition states, the AD backends agree with `element_ad` to 1e-10 and `fd` to 1e-4
//! (column-scaled maximum difference, `ldpm::jacobian::max_rel_diff`).
//!
//! Tolerances. AD is exact up to round-off: each entry is a sum of ≲ 100 facet contributions whose
//! magnitudes are bounded by the largest entry of its column, so the accumulated error is a few
//! hundred ulps, ≪ 1e-10. Forward differences have truncation error ~ h·|R''|/|R'| with
//! h = √ε·max(|u_j|, u_typ) ≈ 1.5e-8·|u|, and round-off ~ ε·|R|/h ≈ 1e-8 relative; on a softening
//! exponential the curvature factor is at most ~10² here, so 1e-4 leaves a margin (a facet within h
//! of a branch kink would break this, which the random states make improbable).

use ldpm::assembly::{Residual, System};
use ldpm::boundary::{bottom_face_nodes, fixed_nodes_map};
use ldpm::jacobian::state::scaled_state;
use ldpm::jacobian::{
    ColoredAd, ColoringOptions, ElementAd, ElementMode, FiniteDiff, ForwardAd, JacobianBackend,
    Order, Scheme, max_rel_diff,
};
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, FacetLaw};
use ldpm::model::Model;

fn system<L: FacetLaw>(law: L, cells: [usize; 3], seed: u64) -> System<L> {
    let tess = block_lattice(
        cells,
        [
            10.0 * cells[0] as f64,
            10.0 * cells[1] as f64,
            10.0 * cells[2] as f64,
        ],
        0.15,
        seed,
    )
    .unwrap();
    let fixed = bottom_face_nodes(&tess.mesh);
    let dofs = fixed_nodes_map(tess.n_nodes(), &fixed);
    System::new(Model::new(tess, law).unwrap(), dofs).unwrap()
}

/// A named state: (name, reduced unknowns, committed histories).
type State<H> = (&'static str, Vec<f64>, Vec<H>);

fn states<L: FacetLaw>(sys: &System<L>) -> Vec<State<L::History>> {
    let m = &sys.model;
    let virgin = m.initial_history();
    // Elastic: largest facet at half its elastic limit.
    let elastic = scaled_state(sys, 11, 0.5);
    // Transition: largest facet just beyond its limit (where the transition curve acts).
    let transition = scaled_state(sys, 12, 1.05);
    // Damaged: commit the histories of a state 3× beyond the limit, then evaluate while unloading.
    let loaded = scaled_state(sys, 13, 3.0);
    let mut u = vec![0.0; sys.dofs.n_full()];
    sys.expand_into(&loaded, 0.0, &mut u);
    let mut committed = virgin.clone();
    m.update_histories(&u, &virgin, &mut committed);
    if std::mem::size_of::<L::History>() > 0 {
        // The committed state really carries damage (histories moved away from virgin).
        let moved = committed
            .iter()
            .zip(&virgin)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            moved > 0,
            "{}: no facet history changed at 3× the elastic limit",
            m.law.name()
        );
    }
    let unloading: Vec<f64> = loaded.iter().map(|x| 0.6 * x).collect();
    vec![
        ("elastic", elastic, virgin.clone()),
        ("transition", transition, virgin),
        ("damaged", unloading, committed),
    ]
}

fn jac<R: Residual, B: JacobianBackend<R>>(
    b: &B,
    sys: &R,
    u: &[f64],
    h: &[R::History],
) -> (Vec<f64>, ldpm::jacobian::EvalCounts) {
    let mut prep = b.prepare(sys).unwrap();
    let mut v = vec![f64::NAN; sys.pattern().nnz()];
    let c = b.jacobian_into(&mut prep, sys, u, 0.0, h, &mut v).unwrap();
    // A second call on the same prepared scratch must give the same values (no stale seeds).
    let mut v2 = vec![f64::NAN; sys.pattern().nnz()];
    b.jacobian_into(&mut prep, sys, u, 0.0, h, &mut v2).unwrap();
    assert_eq!(v, v2, "{}: repeated evaluation differs", b.name());
    (v, c)
}

fn conformance<L: FacetLaw>(law: L) {
    let sys = system(law, [3, 3, 3], 5);
    let p = sys.pattern();
    let n = sys.n_unknowns();
    for (name, u, h) in states(&sys) {
        let (reference, ce) = jac(
            &ElementAd {
                mode: ElementMode::Tet,
            },
            &sys,
            &u,
            &h,
        );
        // 24 directions in 4 kernel evaluations of 6 per tet.
        assert_eq!(ce.element_evaluations, 4 * sys.model.n_tets());
        assert!(reference.iter().any(|&v| v != 0.0));
        let check = |what: &str, v: &[f64], tol: f64| {
            let d = max_rel_diff(p, v, &reference);
            eprintln!("{} {name}: {what}: {d:.1e}", sys.model.law.name());
            assert!(
                d <= tol,
                "{name}: {what} differs from element_ad by {d:e} (tolerance {tol:e})"
            );
        };
        let (v, _) = jac(
            &ElementAd {
                mode: ElementMode::Law,
            },
            &sys,
            &u,
            &h,
        );
        check("element_ad law-level", &v, 1e-10);
        let (v, c) = jac(&ForwardAd::<1>, &sys, &u, &h);
        check("ad K=1", &v, 1e-10);
        assert_eq!(c.passes, n);
        let (v, c) = jac(&ForwardAd::<8>, &sys, &u, &h);
        check("ad K=8", &v, 1e-10);
        assert_eq!(c.passes, n.div_ceil(8));
        for (scheme, order) in [
            (Scheme::Columns, Order::LargestFirst),
            (Scheme::Multi, Order::SmallestLast),
            (Scheme::Blocks, Order::Dsatur),
        ] {
            let b = ColoredAd::<8> {
                coloring: ColoringOptions {
                    scheme,
                    order,
                    recolor_passes: 4,
                    tabu_iterations: 2000,
                },
            };
            let (v, c) = jac(&b, &sys, &u, &h);
            check(&format!("colored_ad {scheme:?}/{order:?}"), &v, 1e-10);
            assert_eq!(c.passes, c.colors.div_ceil(8));
            assert!(c.colors >= p.max_row_nnz() && c.colors < n);
        }
        let (v, c) = jac(&FiniteDiff::default(), &sys, &u, &h);
        check("fd", &v, 1e-4);
        assert_eq!(c.residual_evaluations, n + 1);
    }
}

/// A small damage law used only to exercise the backends on nonlinear, history-dependent and
/// (optionally) volumetric responses: effective strain $\epsilon=\sqrt{\epsilon_N^2+\alpha\epsilon_T^2}$,
/// $\kappa=\max(\kappa^c,\epsilon)$, damage $\omega=1-(\epsilon_0/\kappa)\,e^{-(\kappa-\epsilon_0)/\epsilon_f}$
/// beyond $\epsilon_0$, $\sigma=(1-\omega)D\epsilon$, plus $\sigma_N \mathrel{+}= E_V\epsilon_V^2/\epsilon_0$ when
/// `VOL` (a smooth volumetric coupling).
#[derive(Clone, Copy, Debug)]
struct Damage<const VOL: bool> {
    e0: f64,
    alpha: f64,
    eps0: f64,
    epsf: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Kappa(f64);

impl ldpm::material::Words for Kappa {
    const WORDS: usize = 1;
    fn write_words(&self, out: &mut Vec<f64>) {
        out.push(self.0);
    }
    fn read_words(w: &[f64]) -> Result<Self, String> {
        Ok(Kappa(w[0]))
    }
}

impl<const VOL: bool> FacetLaw for Damage<VOL> {
    type Consts = ();
    type History = Kappa;
    const USES_VOLUMETRIC: bool = VOL;
    fn name(&self) -> &'static str {
        "test_damage"
    }
    fn prepare(&self, _g: &ldpm::material::FacetGeom) -> Result<(), ldpm::MaterialError> {
        Ok(())
    }
    fn stress<T: ldpm::Scalar>(&self, _c: &(), e: &ldpm::FacetStrain<T>, h: &Kappa) -> [T; 3] {
        use ldpm::scalar::{lift, max_re, re};
        let et = self.alpha * self.e0;
        let mut s = [e.n * self.e0, e.m * et, e.l * et];
        let eff2 = e.n * e.n + (e.m * e.m + e.l * e.l) * self.alpha;
        if re(eff2) > (1e-6 * self.eps0).powi(2) {
            let eff = eff2.sqrt();
            let kappa = max_re(eff, lift::<T>(h.0));
            if re(kappa) > self.eps0 {
                let keep = (-(kappa - self.eps0) / self.epsf).exp() * self.eps0 / kappa;
                s = s.map(|x| x * keep);
            }
        }
        if VOL {
            s[0] += e.v * e.v * (0.3 * self.e0 / self.eps0);
        }
        s
    }
    fn update(
        &self,
        c: &(),
        e: &ldpm::FacetStrain<f64>,
        h: &Kappa,
    ) -> ldpm::material::Update<Kappa> {
        let eff = (e.n * e.n + self.alpha * (e.m * e.m + e.l * e.l)).sqrt();
        ldpm::material::Update {
            stress: self.stress(c, e, h),
            history: Kappa(h.0.max(eff)),
            switched: false,
        }
    }
    fn elastic_moduli(&self, _c: &()) -> [f64; 3] {
        [self.e0, self.alpha * self.e0, self.alpha * self.e0]
    }
}

fn damage<const VOL: bool>() -> Damage<VOL> {
    Damage {
        e0: 40_000.0,
        alpha: 0.25,
        eps0: 1e-4,
        epsf: 5e-4,
    }
}

#[test]
fn all_backends_agree_damage_law() {
    conformance(damage::<false>());
}

#[test]
fn all_backends_agree_damage_law_with_volumetric_coupling() {
    conformance(damage::<true>());
}

#[test]
fn states_cover_elastic_and_softening_facets() {
    // The "transition"/"damaged" states are only meaningful if facets are beyond their limit.
    let sys = system(damage::<false>(), [3, 3, 3], 5);
    let u = scaled_state(&sys, 13, 3.0);
    let mut full = vec![0.0; sys.dofs.n_full()];
    sys.expand_into(&u, 0.0, &mut full);
    let (mut below, mut beyond, mut max) = (0, 0, 0.0f64);
    for k in 0..sys.model.n_facets() {
        let e = sys.model.facet_strain(k, &full);
        let r = ldpm::jacobian::state::effective_strain(&e, 0.25) / 1e-4;
        max = max.max(r);
        if r <= 1.0 { below += 1 } else { beyond += 1 }
    }
    // The bisection finds ε₀ = 1e-4 to 1e-6 relative; the largest ratio is the requested 3.
    assert!((max - 3.0).abs() < 1e-5, "largest ratio {max}");
    assert!(
        below > 0 && beyond > 0,
        "{below} elastic, {beyond} softening facets"
    );
}

fn talk<Co: ldpm::material::Toggle>()
-> ldpm::material::TalkLaw<ldpm::material::On, Co, ldpm::material::On> {
    use ldpm::material::{TalkLaw, TalkOptions, TalkParams};
    TalkLaw::new(
        TalkParams::builtin("three_point_bending").unwrap(),
        TalkOptions::default(),
    )
    .unwrap()
}

#[test]
fn all_backends_agree_talk_law() {
    // All effects: fracture, compression (volumetric coupling to the tet's 12 translations), friction.
    conformance(talk::<ldpm::material::On>());
}

#[test]
fn all_backends_agree_talk_law_without_compression() {
    // No volumetric coupling: the law-level path uses 3 directions.
    conformance(talk::<ldpm::material::Off>());
}

#[test]
fn all_backends_agree_cusatis_law() {
    use ldpm::material::{Cusatis2011, CusatisParams, On};
    let law: Cusatis2011<On, On, On> =
        Cusatis2011::new(CusatisParams::builtin("chrono_benchmark").unwrap()).unwrap();
    conformance(law);
}

#[test]
fn all_backends_agree_elastic_law() {
    conformance(Elastic::new(40_000.0, 0.25).unwrap());
}

#[test]
fn element_tangent_matches_analytic_elastic_stiffness() {
    // For the elastic law the reduced tangent is the analytic Σ l_e A_k Bᵀ D B (spec §2.4),
    // assembled here independently of the slot map through dense DOF indexing.
    let sys = system(Elastic::new(40_000.0, 0.25).unwrap(), [2, 2, 2], 9);
    let m = &sys.model;
    let n_full = m.n_dofs();
    let mut k_full = vec![vec![0.0; n_full]; n_full];
    let d = [
        [40_000.0, 0.0, 0.0],
        [0.0, 10_000.0, 0.0],
        [0.0, 0.0, 10_000.0],
    ];
    for f in &m.tess.facets {
        let kf = ldpm::kinematics::facet_stiffness(f, &d);
        let dofs: Vec<usize> = (0..12)
            .map(|a| {
                if a < 6 {
                    6 * f.i as usize + a
                } else {
                    6 * f.j as usize + a - 6
                }
            })
            .collect();
        for a in 0..12 {
            for b in 0..12 {
                k_full[dofs[a]][dofs[b]] += kf[a][b];
            }
        }
    }
    let u = vec![0.0; sys.n_unknowns()];
    let (v, _) = jac(&ElementAd::default(), &sys, &u, &m.initial_history());
    let dense = sys.pattern().to_dense(&v);
    let scale = k_full.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
    for r in 0..sys.n_unknowns() {
        for s in 0..sys.n_unknowns() {
            let (dr, ds) = (
                sys.dofs.full_of_reduced(r).unwrap(),
                sys.dofs.full_of_reduced(s).unwrap(),
            );
            // Round-off of sums of ~50 terms of size ≤ scale.
            assert!(
                (dense[r][s] - k_full[dr][ds]).abs() <= 1e-12 * scale,
                "entry ({r},{s})"
            );
        }
    }
}

#[test]
fn numeric_elastic_limit_is_the_talk_laws_boundary() {
    // The state scaling finds the elastic limit by bisection on the law itself; for the talk's law
    // in tension–shear it must be the elastic boundary ε₀ = σ₀(ω)/E (spec §3.3), ω = atan(ε_N/(√α ε_T)).
    let sys = system(talk::<ldpm::material::On>(), [2, 2, 2], 5);
    let m = &sys.model;
    let alpha = 0.25f64;
    let e = 57_180.0;
    for k in [0usize, 7, 30] {
        for omega in [1.5f64, 0.9, 0.4, 0.1] {
            let (en, et) = (omega.sin(), omega.cos() / alpha.sqrt());
            let s = ldpm::FacetStrain {
                n: en * 1e-4,
                m: et * 1e-4,
                l: 0.0,
                v: 0.0,
            };
            let lim = ldpm::jacobian::state::elastic_limit_along(m, k, &s).unwrap();
            let want = m.law.sigma0(&m.consts[k], omega) / e;
            // Bisection to 1e-6 relative.
            assert!(
                (lim / want - 1.0).abs() < 2e-6,
                "facet {k}, ω = {omega}: {lim:e} vs {want:e}"
            );
        }
    }
}
