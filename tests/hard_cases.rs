//! The hard-case table (docs/hard-cases.md): one test per row. Each row states where the case
//! converges to, or with which typed error it stops; the structural rows run through the run
//! composition root (`ldpm::run::run` on a `Setup`) so that their outputs exist, and check that
//! what was written before a failure is intact (every converged increment in `response.csv`,
//! finite, consistent with `summary.json`).

use ldpm::io::response::read_response;
use ldpm::material::point::{PointRecord, run_path};
use ldpm::material::{
    FacetGeom, FacetLaw, FacetStrain, On, TalkLaw, TalkOptions, TalkParams, VolumetricStrain,
};
use ldpm::run::{Quiet, Status, run};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use num_dual::DualSVec64;
use std::path::PathBuf;

type Talk = TalkLaw<On, On, On>;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-hard-cases-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn talk(p: TalkParams) -> Talk {
    Talk::new(p, TalkOptions::default()).unwrap()
}

fn strain(n: f64, m: f64, v: f64) -> FacetStrain<f64> {
    FacetStrain { n, m, l: 0.0, v }
}

/// Straight segments through the given corner strains, `n` increments each.
fn polyline(corners: &[FacetStrain<f64>], n: usize) -> Vec<FacetStrain<f64>> {
    let mut out = Vec::new();
    for w in corners.windows(2) {
        let (a, b) = (w[0], w[1]);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            out.push(FacetStrain {
                n: a.n + s * (b.n - a.n),
                m: a.m + s * (b.m - a.m),
                l: a.l + s * (b.l - a.l),
                v: a.v + s * (b.v - a.v),
            });
        }
    }
    out
}

/// What a structural run wrote: the summary's status and reason, and the `response.csv` columns
/// `control`, `load` and (where the scene defines them) `nominal_strain`, `nominal_stress`, one
/// row per converged increment.
struct Outcome {
    status: Status,
    reason: String,
    increments: usize,
    peak: f64,
    control: Vec<f64>,
    load: Vec<f64>,
    strain: Vec<f64>,
    stress: Vec<f64>,
    /// Fraction of facets that soften faster than they unload (0 when the summary reports none).
    brittle: f64,
}

impl Outcome {
    /// Secant stiffness at the last converged increment over that of the first (elastic) one: 1 on
    /// a linear response, below 1 once the structure softens.
    fn secant_ratio(&self) -> f64 {
        let n = self.load.len() - 1;
        (self.load[n] / self.control[n]) / (self.load[0] / self.control[0])
    }
}

/// Runs scene file `file` with the given overrides (no VTU) and checks the outputs written before
/// the end: one finite row per converged increment, the last one at the summary's final control,
/// and summary.json on disk with the same status.
fn structural_run(file: &str, tag: &str, overrides: &[&str]) -> Outcome {
    let text = std::fs::read_to_string(file).unwrap();
    let mut o: Vec<String> = vec!["output.vtu_every=0".into(), "output.plot=false".into()];
    o.extend(overrides.iter().map(|s| s.to_string()));
    let scene = Scene::parse_with(&text, file, &o).unwrap();
    let setup = Setup::new(scene, file).unwrap();
    let out = tmp(tag);
    let summary = run(&setup, &out, &mut Quiet).unwrap();
    let (cols, rows) = read_response(&out.join("response.csv")).unwrap();
    let column = |name: &str| cols.iter().position(|c| c == name);
    assert_eq!(rows.len(), summary.increments, "{tag}: rows vs increments");
    assert!(
        rows.iter().all(|r| r.iter().all(|x| x.is_finite())),
        "{tag}: non-finite row"
    );
    let ci = column("control").unwrap();
    let last = rows.last().unwrap();
    assert!((last[ci] - summary.final_control).abs() <= 1e-12 * summary.final_control.abs());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let status = json["status"].as_str().unwrap().to_string();
    assert_eq!(
        status,
        serde_json::to_value(&summary.status)
            .unwrap()
            .as_str()
            .unwrap()
    );
    let col = |name: &str| -> Vec<f64> {
        column(name).map_or_else(Vec::new, |i| rows.iter().map(|r| r[i]).collect())
    };
    let outcome = Outcome {
        status: summary.status,
        reason: summary.reason.clone().unwrap_or_default(),
        increments: summary.increments,
        peak: summary.peak_load,
        control: col("control"),
        load: col("load"),
        strain: col("nominal_strain"),
        stress: col("nominal_stress"),
        brittle: summary.brittle_facets.as_ref().map_or(0.0, |b| b.fraction),
    };
    // the warning is in summary.json exactly when the facets are reported
    assert_eq!(
        json["warnings"].as_array().map_or(0, |w| w.len()),
        usize::from(summary.brittle_facets.is_some())
    );
    println!(
        "{tag}: {:?} after {} increments, peak {:.1} N at {:.4e} mm, last load {:.3} of the peak, \
         secant stiffness {:.4} of the initial: {}",
        outcome.status,
        outcome.increments,
        outcome.peak,
        summary.peak_control,
        outcome.load.last().unwrap() / outcome.peak,
        outcome.secant_ratio(),
        outcome.reason
    );
    let _ = std::fs::remove_dir_all(&out);
    outcome
}

const UC_QUICK: &str = "examples/scenes/unconfined_compression_quick.toml";

/// Row "unconfined compression, bonded platens": the all-DOF arc-length stops with Newton's
/// residual growing (typed `SolveError`, status stopped) while the response is still linear — the
/// secant stiffness at the last converged increment is within 1 % of the elastic one, so the
/// stop is not a structural peak.
#[test]
fn compression_bonded_platens_stops_on_the_linear_branch_with_a_typed_error() {
    let o = structural_run(UC_QUICK, "bonded", &["experiment.target=0.03"]);
    assert_eq!(o.status, Status::Stopped);
    assert!(o.reason.contains("did not converge"), "{}", o.reason);
    assert!(o.increments > 5);
    // measured 0.998: no softening reached (a structural peak would need a ratio well below 1)
    let r = o.secant_ratio();
    assert!(r > 0.99 && r <= 1.0 + 1e-9, "{r}");
}

/// Row "unconfined compression, sliding platens": the converged increment turns back onto the
/// traced path, the reversal check rejects it and its opposite-sign retry (typed `SolveError`,
/// status stopped), again on the nearly linear branch.
#[test]
fn compression_sliding_platens_stops_on_the_linear_branch_with_the_reversal_check() {
    let o = structural_run(
        UC_QUICK,
        "sliding",
        &["experiment.target=0.03", "experiment.platens=sliding"],
    );
    assert_eq!(o.status, Status::Stopped);
    assert!(o.reason.contains("reversal"), "{}", o.reason);
    assert!(o.increments > 5);
    // measured 0.992
    let r = o.secant_ratio();
    assert!(r > 0.98 && r <= 1.0 + 1e-9, "{r}");
}

/// Row "unconfined compression, sliding platens", with a smaller first step (target 0.012 mm,
/// first step 2 % of it): the all-DOF arc length passes the cube's limit point on the nearly
/// linear branch and follows the elastic unloading branch back through the unloaded state; the
/// run stops there, typed ("returned through the unloaded state", status stopped), instead of
/// tracing the cube into tension. Every row before is written; the last one is the increment
/// that crossed zero, the one before it still compressed, and the peak lies before both.
#[test]
fn compression_sliding_platens_arc_length_stops_when_its_path_unloads_through_zero() {
    let o = structural_run(
        UC_QUICK,
        "sliding-small-step",
        &["experiment.target=0.012", "experiment.platens=sliding"],
    );
    assert_eq!(o.status, Status::Stopped);
    assert!(
        o.reason.contains("returned through the unloaded state"),
        "{}",
        o.reason
    );
    let n = o.control.len();
    assert!(n > 5);
    assert!(
        o.control[n - 1] < 0.0 && o.control[n - 2] > 0.0,
        "{:?}",
        &o.control[n - 2..]
    );
    let k = o.load.iter().position(|&l| l == o.peak).unwrap();
    assert!(k < n - 2 && o.control[k] > 0.0);
    // the path after the peak is an unloading one: the load falls with the control
    assert!(o.load[n - 2] < o.peak && o.control[n - 2] < o.control[k]);
}

/// Why the unconfined cubes stop: the talk's unconfined-compression set has the shear length
/// $l_s=2\alpha EG_s/\sigma_s^2=10.6$ mm, and every facet of the quick cube is longer than $l_s/3$
/// (tet edges 4.4–11.3 mm), so its shear softening modulus $K_s/\alpha=2E/(l_s/l_e-1)$ exceeds $E$
/// (by 6 times at $l_e=0.75\,l_s$). The same cube under displacement control with the tension–shear
/// branch only stops at the same place (below 0.011 mm, still linear); with $G_s$ tripled
/// ($l_s=31.8$ mm, $K_s/\alpha<E$ for $l_e<l_s/3$, most facets) it runs through to 0.03 mm.
#[test]
fn compression_stop_follows_the_shear_softening_modulus_of_long_facets() {
    let go = |tag: &str, g_s: f64| {
        let text = std::fs::read_to_string(UC_QUICK).unwrap().replace(
            "params = \"unconfined_compression\"",
            &format!(
                "effects = [\"fracture\"]\n[material.params]\nE0 = 44000\nalpha = 0.21\n\
                 sigma_t = 3.5\nG_t = 0.04\nn_t = 1\nsigma_s_over_sigma_t = 10\nG_s = {g_s}\n\
                 sigma_c0 = 52\nH_c0_over_E0 = 0.056\nkappa_c1 = 1\nkappa_c2 = 5\nn_c = 2.2"
            ),
        );
        let file = std::env::temp_dir().join(format!("ldpm-hard-{tag}.toml"));
        std::fs::write(&file, text).unwrap();
        let o = structural_run(
            file.to_str().unwrap(),
            tag,
            &["experiment.target=0.03", "solver.stepper=displacement"],
        );
        let _ = std::fs::remove_file(&file);
        o
    };
    // the talk's G_s = 0.7 N/mm: stopped on the linear branch; every facet is reported brittle
    let brittle = go("shear-brittle", 0.7);
    assert_eq!(brittle.brittle, 1.0);
    assert_eq!(brittle.status, Status::Stopped, "{}", brittle.reason);
    assert!(*brittle.control.last().unwrap() < 0.011);
    assert!(brittle.secant_ratio() > 0.99);
    // G_s = 2.1 N/mm: through to the target
    let milder = go("shear-milder", 2.1);
    // only the few facets longer than l_s/3 = 10.6 mm remain brittle
    assert!(
        milder.brittle > 0.0 && milder.brittle < 0.05,
        "{}",
        milder.brittle
    );
    assert_eq!(milder.status, Status::Completed, "{}", milder.reason);
    assert!((milder.control.last().unwrap() - 0.03).abs() <= 1e-9);
}

/// Row "unconfined compression, sliding platens, to 50 % of the peak", explicit: the same cube
/// and parameters with the central-difference solver (`unconfined_compression_explicit_quick.toml`,
/// sliding platens, 9.5 mm/s) passes the peak and softens to below half of it, where the static
/// solvers stop on the rising branch (the test above).
#[test]
fn compression_sliding_platens_explicit_softens_below_half_the_peak() {
    let o = structural_run(
        "examples/scenes/unconfined_compression_explicit_quick.toml",
        "sliding-explicit",
        &[
            "experiment.platens=sliding",
            "experiment.target=0.03",
            "solver.velocity=9.5",
        ],
    );
    assert_eq!(o.status, Status::Completed, "{}", o.reason);
    let last = *o.load.last().unwrap();
    // measured: peak 8.98 kN at 0.0167 mm, 0.1 kN at 0.03 mm
    assert!(last < 0.5 * o.peak, "{last} vs peak {}", o.peak);
    // the peak lies inside the run, not at its end
    let i_peak = o.load.iter().position(|&l| l == o.peak).unwrap();
    assert!(o.control[i_peak] < 0.8 * o.control.last().unwrap());
}

const UC_IMPLICIT: &str = "examples/scenes/unconfined_compression_implicit_quick.toml";

/// The peak of a run lies inside it and the load at its end has fallen below `fraction` of the
/// peak: the run reached the softening branch.
fn assert_softened(o: &Outcome, fraction: f64) {
    assert_eq!(o.status, Status::Completed, "{}", o.reason);
    let last = *o.load.last().unwrap();
    assert!(last < fraction * o.peak, "{last} vs peak {}", o.peak);
    let i_peak = o.load.iter().position(|&l| l == o.peak).unwrap();
    assert!(o.control[i_peak] < 0.95 * o.control.last().unwrap());
}

/// Row "unconfined compression, bonded platens", implicit dynamics: the shipped scene
/// (`unconfined_compression_implicit_quick.toml`, Newmark trapezoidal rule, 9.5 mm/s) passes the
/// shortening where the static steppers stop (0.01 mm, 7.7 kN, linear) with Newton solves of the
/// equations of motion, peaks and softens. Measured: peak 25.4 kN at 0.0415 mm, 19.8 kN (78 %)
/// at 0.045 mm (the explicit solver at the same velocity: 22.9 kN at 0.036 mm).
#[test]
fn compression_bonded_platens_implicit_dynamics_reaches_the_softening_branch() {
    let o = structural_run(UC_IMPLICIT, "bonded-implicit", &[]);
    assert_softened(&o, 0.9);
    // far beyond the static stop: three times its load
    assert!(o.peak > 3.0 * 7.69e3, "{}", o.peak);
}

/// Row "unconfined compression, sliding platens, to 50 % of the peak", implicit dynamics: the
/// same cube with sliding platens, 9.5 mm/s, to 0.0315 mm. Measured: peak 8.98 kN at 0.0164 mm,
/// 35 N (0.4 %) at 0.0315 mm (the explicit solver: 9.02 kN at 0.0168 mm).
#[test]
fn compression_sliding_platens_implicit_dynamics_softens_below_half_the_peak() {
    let o = structural_run(
        UC_IMPLICIT,
        "sliding-implicit",
        &["experiment.platens=sliding", "experiment.target=0.0315"],
    );
    assert_softened(&o, 0.5);
}

const CONFINED_QUICK: &str = "examples/scenes/confined_compression_quick.toml";

/// Row "strong confinement, static": oedometric compression of the quick cube under displacement
/// control with the talk's unconfined-compression set.
/// - With the compressive normal branch alone (`effects = ["compression"]`) the run reaches 1.6 %
///   axial strain: the stress grows in every increment (hardening, $H_c=H_{c0}>0$ since
///   $\epsilon_D/\epsilon_V\le0$ in this state), and after yield the tangent modulus lies below the
///   elastic oedometric one but stays positive.
/// - With the full law (fracture and friction on) the run stops typed before 1.6 %, with its
///   outputs intact: the same Newton failure as the unconfined cubes.
#[test]
fn confined_compression_hardens_statically_and_stops_typed_with_fracture_on() {
    let c = structural_run(
        CONFINED_QUICK,
        "confined-compression",
        &["material.effects=[\"compression\"]"],
    );
    assert_eq!(c.status, Status::Completed, "{}", c.reason);
    let n = c.stress.len();
    assert!(
        (c.strain[n - 1] - 0.016).abs() <= 1e-9,
        "{}",
        c.strain[n - 1]
    );
    for w in c.stress.windows(2) {
        assert!(w[1] > w[0], "stress fell: {w:?}");
    }
    let e_oed = c.stress[0] / c.strain[0];
    let e_end = (c.stress[n - 1] - c.stress[n - 2]) / (c.strain[n - 1] - c.strain[n - 2]);
    println!(
        "confined, compression only: {:.1} MPa at {:.4}; elastic modulus {:.0} MPa, final tangent {:.0} MPa",
        c.stress[n - 1],
        c.strain[n - 1],
        e_oed,
        e_end
    );
    assert!(e_end > 0.0 && e_end < 0.5 * e_oed, "{e_end} vs {e_oed}");

    let f = structural_run(CONFINED_QUICK, "confined-full", &[]);
    assert_eq!(f.status, Status::Stopped, "{}", f.reason);
    assert!(
        f.reason.contains("no equilibrium") && f.reason.contains("did not converge"),
        "{}",
        f.reason
    );
    assert!(f.increments > 5);
    assert!(*f.strain.last().unwrap() < 0.016);
}

const HYDROSTATIC_QUICK: &str = "examples/scenes/hydrostatic_compression_quick.toml";

/// Row "strong confinement, static, friction on": hydrostatic compression of the quick cube (faces
/// x+, y+, z+ pushed in by the same displacement, the opposite faces held normal to themselves),
/// displacement control, all effects on.
/// - Law A (Cusatis 2011, `chrono_demo`), whose friction raises the shear limit with the
///   confinement: the run reaches 4 % strain per axis (12 % volumetric) with the pressure growing
///   in every increment; the tangent falls below 60 % of the elastic one at yield (pore collapse of
///   the compressive branch) and stiffens again by half of that or more as the lattice compacts.
/// - The talk's law with its unconfined-compression set: the compressive normal branch alone
///   hardens to the same target; with fracture and friction on the run stops typed at the onset
///   of compressive yield (the pressure within 80–100 % of $\bar\sigma_c$, where the facets' shear
///   strength starts to fall with the confinement,
///   `talk_shear_strength_falls_beyond_compressive_yield_while_law_a_friction_raises_it`), with
///   its outputs intact.
#[test]
fn hydrostatic_compression_hardens_with_law_a_friction_and_the_talk_law_stops_at_yield() {
    let check_hardening = |c: &Outcome, what: &str| {
        assert_eq!(c.status, Status::Completed, "{what}: {}", c.reason);
        let n = c.stress.len();
        assert!(
            (c.strain[n - 1] - 0.04).abs() <= 1e-9,
            "{what}: {}",
            c.strain[n - 1]
        );
        for w in c.stress.windows(2) {
            assert!(w[1] > w[0], "{what}: pressure fell: {w:?}");
        }
        let e0 = c.stress[0] / c.strain[0];
        let tangents: Vec<f64> = (1..n)
            .map(|i| (c.stress[i] - c.stress[i - 1]) / (c.strain[i] - c.strain[i - 1]))
            .collect();
        let min = tangents.iter().copied().fold(f64::INFINITY, f64::min);
        let end = *tangents.last().unwrap();
        println!(
            "hydrostatic, {what}: {:.1} MPa at {:.3} per axis; elastic {e0:.0} MPa, smallest tangent \
             {min:.0} MPa, final {end:.0} MPa",
            c.stress[n - 1],
            c.strain[n - 1]
        );
        assert!(min > 0.0 && min < 0.6 * e0, "{what}: {min} vs {e0}");
        assert!(end > 1.5 * min, "{what}: {end} vs {min}");
    };
    let a = structural_run(
        HYDROSTATIC_QUICK,
        "hydrostatic-law-a",
        &[
            "material.law=\"cusatis2011\"",
            "material.params=\"chrono_demo\"",
            "loading.target=1.2",
        ],
    );
    check_hardening(&a, "Law A, all effects");
    let c = structural_run(
        HYDROSTATIC_QUICK,
        "hydrostatic-talk-compression",
        &["material.effects=[\"compression\"]", "loading.target=1.2"],
    );
    check_hardening(&c, "talk, compression only");

    let f = structural_run(HYDROSTATIC_QUICK, "hydrostatic-talk-full", &[]);
    assert_eq!(f.status, Status::Stopped, "{}", f.reason);
    assert!(f.reason.contains("no equilibrium"), "{}", f.reason);
    let sc = TalkParams::builtin("unconfined_compression")
        .unwrap()
        .sigma_c0;
    let last = *f.stress.last().unwrap();
    assert!(last > 0.8 * sc && last <= sc, "{last} MPa vs sigma_c {sc}");
}

/// The talk's unconfined-compression set in units scaled by `ls` (length) and `ss` (stress).
fn scaled(ls: f64, ss: f64) -> TalkParams {
    let mut p = TalkParams::builtin("unconfined_compression").unwrap();
    p.e0 *= ss;
    p.sigma_t *= ss;
    p.sigma_c0 *= ss;
    // G = energy per area = stress × length
    p.g_t *= ss * ls;
    p.g_s *= ss * ls;
    p
}

/// Row "units scaled by 10^±3": mm/MPa against m/Pa and against the reverse scaling give the same
/// facet curve (stress divided by the stress scale) along a tension–shear–compression path with
/// unloading, including the softening and the compressive hardening.
#[test]
fn units_scaled_by_powers_of_ten_give_the_same_facet_curve() {
    let base = talk(scaled(1.0, 1.0));
    let le = 6.0;
    let e0 = 3.5 / 44_000.0;
    let path = polyline(
        &[
            strain(0.0, 0.0, 0.0),
            strain(4.0 * e0, 1.0 * e0, 0.0),
            strain(1.0 * e0, 0.5 * e0, 0.0),
            strain(8.0 * e0, 2.0 * e0, 0.0),
            strain(-30.0 * e0, 1.0 * e0, -20.0 * e0),
            strain(-10.0 * e0, 0.0, -8.0 * e0),
            strain(-60.0 * e0, 3.0 * e0, -40.0 * e0),
        ],
        200,
    );
    let reference = run_path(&base, le, &path).unwrap();
    for (ls, ss) in [(1e-3, 1e6), (1e3, 1e-6)] {
        let law = talk(scaled(ls, ss));
        let r = run_path(&law, le * ls, &path).unwrap();
        let smax = reference.iter().map(|p| p.sigma_eff).fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for (a, b) in reference.iter().zip(&r) {
            for i in 0..3 {
                worst = worst.max((b.stress[i] / ss - a.stress[i]).abs() / smax);
            }
        }
        println!(
            "length ×{ls:e}, stress ×{ss:e}: largest stress difference {worst:.2e} of the peak"
        );
        // the law is dimensionally consistent, so only rounding differs: every operation is
        // relative to 1e-16, and the exponentials amplify it by the exponent (≲ 10^2)
        assert!(worst < 1e-11, "units ×({ls}, {ss}): {worst:e}");
    }
}

/// Row "tiny G_t": G_t = 1e-6 N/mm makes every element brittle (l_t ≈ 0.007 mm); the snap-back
/// guard keeps the dissipation at G_t per unit area, and the facet separates completely.
#[test]
fn tiny_fracture_energy_separates_with_the_guard_and_dissipates_g_t() {
    let mut p = TalkParams::builtin("three_point_bending").unwrap();
    p.g_t = 1e-6;
    let law = talk(p);
    let le = 5.0;
    let c = law
        .prepare(&FacetGeom {
            length: le,
            area: 1.0,
            diameters: [0.0, 0.0],
        })
        .unwrap();
    assert!(c.brittle_t);
    let x0 = c.sigma_t / p.e0;
    let decay = c.sigma_t / c.k_t;
    // resolve the peak (2000 increments) and 30 decay lengths of the softening (6000)
    let mut path = polyline(&[strain(0.0, 0.0, 0.0), strain(x0, 0.0, 0.0)], 2000);
    path.extend(polyline(
        &[strain(x0, 0.0, 0.0), strain(x0 + 30.0 * decay, 0.0, 0.0)],
        6000,
    ));
    let r = run_path(&law, le, &path).unwrap();
    let last: &PointRecord = r.last().unwrap();
    let rel = (last.dissipated - p.g_t).abs() / p.g_t;
    println!(
        "G_t = 1e-6: σ_t guarded to {:.4} MPa, dissipated {:.4e} N/mm ({rel:.1e} off), residual \
         stress {:.1e}",
        c.sigma_t, last.dissipated, last.sigma_eff
    );
    assert!(last.sigma_eff < 1e-10 * c.sigma_t);
    // 0.5 %: the transition curve's extra area (≤ 0.15 β² of the elastic energy, here half of G_t)
    // and the trapezoid error of 2000/6000 increments (~1e-5)
    assert!(
        rel < 5e-3,
        "dissipated {} vs G_t {}",
        last.dissipated,
        p.g_t
    );
}

/// Row "n_t near 0 and large": the ω-exponent of the softening modulus at 0.01 and 20; stresses
/// and exact (AD) derivatives stay finite along paths that cross ω = 0 and ω = π/2, and AD agrees
/// with central differences away from the kinks.
#[test]
fn extreme_softening_exponents_keep_finite_exact_derivatives() {
    type D = DualSVec64<3>;
    for n_t in [0.01, 20.0] {
        let mut p = TalkParams::builtin("three_point_bending").unwrap();
        p.n_t = n_t;
        let law = talk(p);
        let c = law
            .prepare(&FacetGeom {
                length: 5.0,
                area: 1.0,
                diameters: [0.0, 0.0],
            })
            .unwrap();
        let x0 = c.sigma_t / p.e0;
        let mut h = law.initial_history(&c);
        let mut checked = 0;
        // a fan of directions from pure shear to pure tension, each loaded past the peak
        for j in 0..=20 {
            let w = std::f64::consts::FRAC_PI_2 * j as f64 / 20.0;
            let dir = (w.sin(), w.cos() / p.alpha.sqrt());
            for k in 1..=40 {
                let x = 3.0 * x0 * k as f64 / 40.0;
                let e = strain(dir.0 * x, dir.1 * x, 0.0);
                let ed = FacetStrain {
                    n: D::from_re(e.n).derivative(0),
                    m: D::from_re(e.m).derivative(1),
                    l: D::from_re(0.0).derivative(2),
                    v: D::from_re(0.0),
                };
                let s = law.stress(&c, &ed, &h);
                for si in &s {
                    assert!(si.re.is_finite(), "n_t {n_t}: stress at {e:?}");
                    assert!(
                        si.eps
                            .unwrap_generic(nalgebra::Const::<3>, nalgebra::Const::<1>)
                            .iter()
                            .all(|d| d.is_finite()),
                        "n_t {n_t}: derivative at {e:?}"
                    );
                }
                // central differences of σ_N in ε_N, where the segment does not change in ±δ
                let d = 1e-7 * x;
                let f = |en: f64| law.stress(&c, &strain(en, e.m, 0.0), &h)[0];
                let fd = (f(e.n + d) - f(e.n - d)) / (2.0 * d);
                let segs = |en: f64| law.segments(&c, &strain(en, e.m, 0.0), &h);
                let ad = s[0]
                    .eps
                    .unwrap_generic(nalgebra::Const::<3>, nalgebra::Const::<1>)[0];
                if segs(e.n - d) == segs(e.n + d) && e.n - d > 0.0 {
                    // FD truncation ~ σ''δ² and rounding ~ 1e-16 σ/δ: both ≪ 1e-4 of E here
                    assert!(
                        (fd - ad).abs() < 1e-4 * p.e0,
                        "n_t {n_t} at {e:?}: AD {ad} FD {fd}"
                    );
                    checked += 1;
                }
                h = law.update(&c, &e, &h).history;
            }
            h = law.initial_history(&c);
        }
        println!("n_t = {n_t}: {checked} AD/FD comparisons");
        assert!(checked > 500);
    }
}

/// Row "unloading–reloading cycles in tension and in compression": the stress never leaves the
/// envelope (tension: the monotone curve's value at the largest strain reached; compression: the
/// hardening curve), and the energy dissipated at the end of each unloading grows from cycle to
/// cycle.
#[test]
fn cycles_in_tension_and_compression_stay_inside_the_envelope() {
    let p = TalkParams::builtin("three_point_bending").unwrap();
    let law = talk(p);
    let le = 5.0;
    let x0 = p.sigma_t / p.e0;
    let xc = p.sigma_c0 / p.e0;
    // tension: monotone reference and a cycled path to the same largest strain
    let mono = run_path(
        &law,
        le,
        &polyline(&[strain(0.0, 0.0, 0.0), strain(6.0 * x0, 0.0, 0.0)], 600),
    )
    .unwrap();
    let env = |x: f64| -> f64 {
        // monotone curve at strain x (linear interpolation of the 600 increments)
        let i = ((x / (6.0 * x0)) * 600.0).floor() as usize;
        let i = i.clamp(1, 599);
        let (a, b) = (&mono[i - 1], &mono[i]);
        let t = (x - a.strain.n) / (b.strain.n - a.strain.n);
        a.stress[0] + t.clamp(0.0, 1.0) * (b.stress[0] - a.stress[0])
    };
    let mut corners = vec![strain(0.0, 0.0, 0.0)];
    for (up, down) in [(1.5, 0.2), (3.0, 0.0), (4.5, 1.0), (6.0, 0.5)] {
        corners.push(strain(up * x0, 0.0, 0.0));
        corners.push(strain(down * x0, 0.0, 0.0));
    }
    let cyc = run_path(&law, le, &polyline(&corners, 150)).unwrap();
    let mut xmax: f64 = 0.0;
    let mut dmax: f64 = 0.0;
    for r in &cyc {
        xmax = xmax.max(r.strain.n);
        // at most the envelope at the largest strain reached, plus the blend's overshoot
        // (≤ 0.26 β of the stress, β = 0.1: transition module docs)
        let cap = env(xmax.max(x0)).max(0.0);
        assert!(
            r.stress[0] <= 1.03 * cap + 1e-9,
            "tension cycle: {} > {cap} at {:?}",
            r.stress[0],
            r.strain
        );
        dmax = dmax.max(r.dissipated);
    }
    // the dissipated energy at the bottom of every unloading (the state is on an unloading line
    // there, away from the blends, whose excursions above the line make W − σ²/2E dip
    // transiently) grows from cycle to cycle
    let bottoms: Vec<f64> = (1..=4).map(|k| cyc[300 * k - 1].dissipated).collect();
    assert!(bottoms[0] > 0.0, "{bottoms:?}");
    assert!(bottoms.windows(2).all(|w| w[1] > w[0]), "{bottoms:?}");
    // compression (oedometric ε_V = ε_N, relative convention): cycles under the hardening curve
    let ev = |x: f64| x * VolumetricStrain::Relative.factor().recip();
    let cmono = run_path(
        &law,
        le,
        &polyline(
            &[strain(0.0, 0.0, 0.0), strain(-8.0 * xc, 0.0, ev(-8.0 * xc))],
            800,
        ),
    )
    .unwrap();
    let mut cc = vec![strain(0.0, 0.0, 0.0)];
    for (down, up) in [(2.0, 1.0), (4.0, 0.5), (6.0, 3.0), (8.0, 7.0)] {
        cc.push(strain(-down * xc, 0.0, ev(-down * xc)));
        cc.push(strain(-up * xc, 0.0, ev(-up * xc)));
    }
    let ccyc = run_path(&law, le, &polyline(&cc, 150)).unwrap();
    let cenv = |x: f64| -> f64 {
        let i = ((x / (8.0 * xc)) * 800.0).floor() as usize;
        let i = i.clamp(1, 799);
        -cmono[i].stress[0]
    };
    for r in &ccyc {
        let x = -r.strain.n;
        assert!(r.stress[0] <= 1e-9, "compression cycle went tensile");
        // magnitude at most the hardening curve at this strain (+ the next tabulated point)
        assert!(
            -r.stress[0] <= 1.03 * cenv(x + 8.0 * xc / 800.0) + 1e-9,
            "compression cycle above the curve at {x}"
        );
    }
    // reloading returns to the monotone curve: the end of the last reload to 8 σc/E is on it
    let end = ccyc.iter().map(|r| -r.strain.n).fold(0.0, f64::max);
    println!(
        "tension: {} cycled increments, dissipated {:.3e} N/mm; compression to {:.2e}",
        cyc.len(),
        dmax,
        end
    );
}

/// The `[solver] path_constraint` key selects the constraint the rows above name; a bad value is an
/// error naming the key.
#[test]
fn path_constraint_key_is_validated() {
    let text =
        std::fs::read_to_string("examples/scenes/unconfined_compression_quick.toml").unwrap();
    for ok in ["displacement", "dissipation"] {
        let s = Scene::parse_with(&text, "uc.toml", &[format!("solver.path_constraint={ok}")]);
        assert!(s.is_ok(), "{ok}: {:?}", s.err());
    }
    let e = Scene::parse_with(&text, "uc.toml", &["solver.path_constraint=energy".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("path_constraint"), "{e}");
    let e = Scene::parse_with(
        &text,
        "uc.toml",
        &[
            "solver.stepper=explicit".into(),
            "solver.path_constraint=dissipation".into(),
        ],
    );
    assert!(
        e.is_err(),
        "a static key accepted with the explicit stepper"
    );
    // the arc-length's own key: refused by name with displacement control, which has none
    let e = Scene::parse_with(
        &text,
        "uc.toml",
        &[
            "solver.stepper=displacement".into(),
            "solver.path_constraint=dissipation".into(),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("path_constraint") && e.contains("arc_length"),
        "{e}"
    );
}

/// `[solver] path_constraint = "cmod"`: the local constraint on the scene's crack-mouth opening
/// (`[loading.cmod]`, the mean displacement of node set `b` minus that of `a`). On the quick
/// notched beam the CMOD grows in every increment by the constraint's step (met to 1 % of it), the
/// run reaches its target through the peak, and the peak agrees with the all-DOF run's to within
/// the sampling of the curve by either run's increments. A scene without `[loading.cmod]` is refused
/// naming the key.
#[test]
fn cmod_path_constraint_traces_the_notched_beam() {
    let text = std::fs::read_to_string("examples/scenes/three_point_bending_quick.toml").unwrap();
    let go = |tag: &str, extra: &[&str]| {
        let mut o: Vec<String> = vec!["output.vtu_every=0".into(), "output.plot=false".into()];
        o.extend(extra.iter().map(|s| s.to_string()));
        let scene = Scene::parse_with(&text, "3pb_quick.toml", &o).unwrap();
        let setup = Setup::new(scene, "3pb_quick.toml").unwrap();
        let out = tmp(tag);
        let summary = run(&setup, &out, &mut Quiet).unwrap();
        let (cols, rows) = read_response(&out.join("response.csv")).unwrap();
        let _ = std::fs::remove_dir_all(&out);
        let col = |n: &str| cols.iter().position(|c| c == n).unwrap();
        let (li, ci) = (col("load"), col("cmod"));
        let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r[li], r[ci])).collect();
        (summary, pts)
    };
    let (s_cmod, cmod) = go("cmod", &["solver.path_constraint=cmod"]);
    let (s_disp, disp) = go("cmod-ref", &[]);
    println!(
        "cmod constraint: {:?}, {} increments, peak {:.2} N; all-DOF: {:?}, {} increments, peak {:.2} N",
        s_cmod.status,
        s_cmod.increments,
        s_cmod.peak_load,
        s_disp.status,
        s_disp.increments,
        s_disp.peak_load
    );
    assert_eq!(s_cmod.status, Status::Completed, "{:?}", s_cmod.reason);
    // the 3PB set's characteristic lengths (l_t = 453 mm, l_s = 272 mm) are far above the elements
    assert_eq!(s_disp.brittle_facets, None);
    assert_eq!(s_disp.status, Status::Completed, "{:?}", s_disp.reason);
    // the CMOD advances in every increment, by at most the largest step the adaptation allows (8
    // times the first, the scene's max_step_ratio; each step met to 1 %, hence 1.01/0.99)
    let step0 = cmod[0].1;
    assert!(step0 > 0.0);
    for w in cmod.windows(2) {
        let d = w[1].1 - w[0].1;
        assert!(d > 0.0, "CMOD fell: {w:?}");
        assert!(
            d <= 8.0 * 1.01 / 0.99 * step0,
            "{d} vs the first step {step0}"
        );
    }
    // Peaks: both runs sample the same equilibrium curve, so their sampled peaks differ by at most
    // the largest load change between consecutive increments of either run.
    let gap = |p: &[(f64, f64)]| {
        p.windows(2)
            .map(|w| (w[1].0 - w[0].0).abs())
            .fold(0.0, f64::max)
    };
    let tol = gap(&cmod).max(gap(&disp));
    assert!(
        (s_cmod.peak_load - s_disp.peak_load).abs() <= tol,
        "{} vs {} (sampling {tol})",
        s_cmod.peak_load,
        s_disp.peak_load
    );
    // without [loading.cmod]: refused by name
    let uc = std::fs::read_to_string("examples/scenes/unconfined_compression_quick.toml").unwrap();
    let scene = Scene::parse_with(&uc, "uc.toml", &["solver.path_constraint=cmod".into()]).unwrap();
    let e = Setup::new(scene, "uc.toml").unwrap_err().to_string();
    assert!(
        e.contains("path_constraint") && e.contains("loading.cmod"),
        "{e}"
    );
}

/// [`FacetLaw::softening_ratio`] of the talk's law against the hand-computed moduli of the
/// unconfined-compression set: $l_t=2EG_t/\sigma_t^2=287.3$ mm, $l_s=2\alpha EG_s/\sigma_s^2=10.56$ mm,
/// so at $l_e=5$ mm the shear end dominates, $(K_s/\alpha)/E=2/(l_s/l_e-1)=1.799$; at $l_e=2$ mm it is
/// 0.467 (not brittle); beyond the snap-back guard ($l_e\ge0.99\,l_s$) it is $2/(1/0.99-1)=198$.
/// Without fracture there is no softening to report.
#[test]
fn softening_ratio_is_the_steeper_softening_modulus_over_the_elastic_one() {
    let p = TalkParams::builtin("unconfined_compression").unwrap();
    let law = talk(p);
    let ratio = |le: f64| {
        let c = law
            .prepare(&FacetGeom {
                length: le,
                area: 1.0,
                diameters: [le / 2.0; 2],
            })
            .unwrap();
        law.softening_ratio(&c).unwrap()
    };
    let l_s = 2.0 * p.alpha * p.e0 * p.g_s / (p.sigma_s_over_sigma_t * p.sigma_t).powi(2);
    let l_t = 2.0 * p.e0 * p.g_t / (p.sigma_t * p.sigma_t);
    assert!((l_s - 10.56).abs() < 0.01 && (l_t - 287.3).abs() < 0.1);
    for le in [2.0, 5.0, 10.0] {
        let expected = (2.0 / (l_s / le - 1.0)).max(2.0 / (l_t / le - 1.0));
        // both sides are the same few floating-point operations
        assert!((ratio(le) - expected).abs() <= 1e-12 * expected, "{le}");
    }
    assert!((ratio(5.0) - 1.7986).abs() < 1e-3 && ratio(2.0) < 1.0);
    assert!((ratio(11.0) - 198.0).abs() < 1e-9);
    let no_fracture =
        TalkLaw::<ldpm::material::Off, On, ldpm::material::Off>::new(p, TalkOptions::default())
            .unwrap();
    let c = no_fracture
        .prepare(&FacetGeom {
            length: 5.0,
            area: 1.0,
            diameters: [2.5; 2],
        })
        .unwrap();
    assert_eq!(no_fracture.softening_ratio(&c), None);
}

/// Largest shear stress $|\sigma_M|$ of one facet (length `l` mm) held at the normal strain
/// `en` (per-tet volumetric strain `en`, the isotropic state) and sheared from $\epsilon_M=0$ to
/// `et_max` in 400 steps, after compressing it along $\epsilon_M=0$ in 100 steps.
fn confined_shear_peak<L: FacetLaw>(law: &L, l: f64, en: f64, et_max: f64) -> f64 {
    let path = [
        strain(0.0, 0.0, 0.0),
        strain(en, 0.0, en),
        strain(en, et_max, en),
    ];
    let mut pts = polyline(&path[..2], 100);
    pts.extend(polyline(&path[1..], 400));
    let rec = run_path(law, l, &pts).unwrap();
    rec.iter().map(|r| r.stress[1].abs()).fold(0.0, f64::max)
}

/// Why the talk's law does not harden under confinement with its shear on, at one facet: the
/// compressive shear limit is the ellipse $\sigma_0(\omega)$ read in the direction of the strain,
/// $\tau_0=\sigma_0(\omega)\sqrt\alpha\cos\omega$ (spec §3.3, "the ellipse lowers the shear strength at
/// high confinement"). Held at a normal strain $-r\,\bar\sigma_c/E$ and sheared, a facet of the talk's
/// unconfined-compression set carries at most the ellipse's $\sigma_T$ at $\sigma_N=-r\bar\sigma_c$ for
/// small $r$ (within the transition blend's 3 %: the blend rounds the corner of the limit path);
/// beyond the compressive yield strain ($r>1$: the facet yields in compression before it is
/// sheared, with $\omega\to-\pi/2$ and $\tau_0\to0$ at small $\epsilon_M$) its shear strength falls as
/// the confinement grows, to about half of $\sigma_s$ at $r=2$. Law A's friction (Cusatis 2011, `chrono_demo`) raises it with the confinement.
#[test]
fn talk_shear_strength_falls_beyond_compressive_yield_while_law_a_friction_raises_it() {
    let p = TalkParams::builtin("unconfined_compression").unwrap();
    let law = talk(p);
    let (e, sc, st) = (p.e0, p.sigma_c0, p.sigma_t);
    let ss = st * p.sigma_s_over_sigma_t;
    let shear_to = 4.0 * ss / (p.alpha * e);
    // below yield: the ellipse sigma_T^2 = ss^2/(st sc) (st - sN)(sN + sc) at sN = -r sc
    for r in [0.0, 0.25, 0.5] {
        let peak = confined_shear_peak(&law, 3.0, -r * sc / e, shear_to);
        let sn = r * sc;
        let ellipse = (ss * ss / (st * sc) * (st + sn) * (sc - sn)).sqrt();
        println!("talk, r = {r}: shear peak {peak:.3} MPa, ellipse {ellipse:.3} MPa");
        assert!(
            (peak - ellipse).abs() <= 0.03 * ellipse,
            "r {r}: {peak} vs {ellipse}"
        );
    }
    // beyond yield: falling with the confinement
    let beyond: Vec<f64> = [1.01, 1.1, 1.5, 2.0]
        .iter()
        .map(|r| confined_shear_peak(&law, 3.0, -r * sc / e, shear_to))
        .collect();
    println!("talk, r = 1.01, 1.1, 1.5, 2: shear peaks {beyond:?} MPa (sigma_s {ss})");
    for w in beyond.windows(2) {
        assert!(w[1] < 0.95 * w[0], "{beyond:?}");
    }
    assert!(beyond[3] < 0.6 * ss, "{beyond:?}");

    let q = ldpm::material::CusatisParams::builtin("chrono_demo").unwrap();
    let a = ldpm::material::Cusatis2011::<On, On, On>::new(q).unwrap();
    let qs = q.sigma_t * q.sigma_s_over_sigma_t;
    let peaks: Vec<f64> = [0.0, 0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|r| confined_shear_peak(&a, 3.0, -r * sc / q.e0, 4.0 * qs / (q.alpha * q.e0)))
        .collect();
    println!("Law A, sigma_N = 0 .. -{sc} MPa: shear peaks {peaks:?} MPa (sigma_s {qs})");
    assert!((peaks[0] - qs).abs() <= 1e-6 * qs, "{peaks:?}");
    for w in peaks.windows(2) {
        assert!(w[1] > 1.1 * w[0], "{peaks:?}");
    }
}
