//! The lagged-factorization Krylov tangent policy (`TangentPolicy::Krylov`) against full Newton on
//! the lattice set-ups of `tests/solve_lattice.rs`: the same equilibria under displacement control,
//! the same tension curve and bending peak under arc-length, and the same curve of the
//! three-point-bending quick scene under `ldpm run`; with fewer factorizations.

mod common;

use common::specimens::{notched_beam, talk_law, tension_block};
use ldpm::io::response::read_response;
use ldpm::solve::*;
use std::path::PathBuf;
use std::process::Command;

/// Peak-region top displacement of the 25 mm block: $H\sigma_t/E_0$ ≈ 1.15e-3 mm.
const U_PEAK: f64 = 25.0 * 2.62 / 57180.0;

fn driver(t: Termination) -> Driver {
    Driver::new(DriverOptions {
        termination: t,
        ..Default::default()
    })
}

/// Load at control `x` on a piecewise-linear (control, load) path (monotone control).
fn interp(path: &[(f64, f64)], x: f64) -> f64 {
    let k = path.partition_point(|p| p.0 < x).clamp(1, path.len() - 1);
    let (a, b) = (path[k - 1], path[k]);
    a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
}

/// 24 fixed displacement steps of 0.25 U_PEAK with tight Newton tolerances (1e-9), recorded.
fn pull_in_fixed_steps<P: StaticProblem>(
    p: &mut P,
    tangent: TangentPolicy,
) -> (RunReport, Recorder) {
    let mut st = SolverState::initial(p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.25 * U_PEAK,
        adaptive: false,
        tangent,
        convergence: Convergence {
            eta_r: 1e-9,
            eta_u: 1e-9,
            max_iterations: 40,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = driver(Termination {
        max_increments: 24,
        ..Default::default()
    })
    .run(p, &mut dc, &mut st, &mut [&mut rec]);
    (rep, rec)
}

/// Two fixed-step pulls reached the same equilibria: the same steps, loads within 1e-6 of `peak`
/// and the same switched counts. Both states satisfy ‖R‖ ≤ 1e-9 of the load scale and the same
/// committed path: the loads agree to that order; 1e-6 of the peak leaves three orders for the
/// history differences that 1e-9-level state differences propagate through 24 commits.
fn same_equilibria(a: &Recorder, b: &Recorder, peak: f64) {
    assert_eq!(a.records.len(), b.records.len());
    for (a, b) in a.records.iter().zip(&b.records) {
        assert_eq!(a.lambda, b.lambda, "increment {}", a.increment);
        assert!(
            (a.load - b.load).abs() <= 1e-6 * peak,
            "increment {}: load {} vs {}",
            a.increment,
            a.load,
            b.load
        );
        assert_eq!(a.switched, b.switched, "increment {}", a.increment);
    }
}

#[test]
fn displacement_control_reaches_the_full_newton_equilibria() {
    // Tension block pulled in fixed steps of 0.25 U_PEAK far into the nonlinear range; tight
    // Newton tolerances so that both policies stop close to the same equilibrium.
    let run = |tangent: TangentPolicy| {
        let mut p = tension_block([4, 4, 4], [25.0; 3], 11, talk_law(None));
        pull_in_fixed_steps(&mut p, tangent)
    };
    let (full, rf) = run(TangentPolicy::Full);
    let (kry, rk) = run(TangentPolicy::krylov());
    eprintln!(
        "dc full: {:?} {} it, {} fact; krylov: {:?} {} it, {} fact, {} solves, {} krylov it",
        full.stop,
        full.iterations,
        full.times.factorizations,
        kry.stop,
        kry.iterations,
        kry.times.factorizations,
        kry.times.solves,
        kry.times.krylov_iterations
    );
    assert_eq!(full.stop, StopReason::MaxIncrements);
    assert_eq!(kry.stop, StopReason::MaxIncrements);
    let peak = full.peak_load;
    // Deep in the nonlinear range (where the tangent changes most): the last step's load increase
    // is below 10 % of the first (elastic) one.
    let loads: Vec<f64> = rf.records.iter().map(|r| r.load).collect();
    let n = loads.len();
    assert!(
        loads[n - 1] - loads[n - 2] < 0.1 * loads[0],
        "still nearly elastic: {loads:?}"
    );
    same_equilibria(&rf, &rk, peak);
    // The point of the policy: factorizations only when the lagged ones stop preconditioning.
    assert!(kry.times.krylov_iterations > 0);
    assert!(
        kry.times.factorizations < full.times.factorizations,
        "{} factorizations (krylov) vs {} (full)",
        kry.times.factorizations,
        full.times.factorizations
    );
}

/// A problem that reports chosen factorization counts, so that the cost rule's factorization worth
/// $c_{eq}$ is set by the test (the counts change no arithmetic of the problem).
struct Priced<P> {
    p: P,
    work: FactorWork,
}

impl<P: StaticProblem> StaticProblem for Priced<P> {
    type Snapshot = P::Snapshot;
    fn n_unknowns(&self) -> usize {
        self.p.n_unknowns()
    }
    fn residual_into(&mut self, u: &[f64], lambda: f64, out: &mut [f64]) -> Result<(), SolveError> {
        self.p.residual_into(u, lambda, out)
    }
    fn reaction_norm(&self) -> f64 {
        self.p.reaction_norm()
    }
    fn assemble(&mut self, u: &[f64], lambda: f64) -> Result<(), SolveError> {
        self.p.assemble(u, lambda)
    }
    fn factorize(&mut self) -> Result<(), SolveError> {
        self.p.factorize()
    }
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        self.p.solve_in_place(rhs)
    }
    fn tangent_mul(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), SolveError> {
        self.p.tangent_mul(x, y)
    }
    fn reference_load(&self) -> &[f64] {
        self.p.reference_load()
    }
    fn load_pattern(&self) -> &[f64] {
        self.p.load_pattern()
    }
    fn weights(&self) -> &[f64] {
        self.p.weights()
    }
    fn determinant_sign(&self) -> Option<DeterminantSign> {
        self.p.determinant_sign()
    }
    fn factor_work(&self) -> Option<FactorWork> {
        Some(self.work)
    }
    fn measures(&self) -> Measures {
        self.p.measures()
    }
    fn reactions_into(&self, out: &mut Vec<f64>) {
        self.p.reactions_into(out)
    }
    fn commit(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        self.p.commit(u, lambda)
    }
    fn adopt_flags(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        self.p.adopt_flags(u, lambda)
    }
    fn new_snapshot(&self) -> Self::Snapshot {
        self.p.new_snapshot()
    }
    fn save(&self, snap: &mut Self::Snapshot) {
        self.p.save(snap)
    }
    fn restore(&mut self, snap: &Self::Snapshot) {
        self.p.restore(snap)
    }
}

/// Counts whose factorization is worth `c` GMRES iterations of restart length `m` on `n` unknowns.
fn work_worth(c: f64, n: usize, m: usize) -> FactorWork {
    let (solve, product) = (1.0e6, 2.0e5);
    let per = solve + product + 2.0 * n as f64 * m as f64;
    FactorWork {
        factor_flops: c * DENSE_OVER_SPARSE * per,
        solve_flops: solve,
        product_flops: product,
    }
}

#[test]
fn iteration_equivalent_prices_a_factorization() {
    let (n, m) = (1000, 10);
    for c in [0.5, 10.0, 250.0] {
        let got = iteration_equivalent(&work_worth(c, n, m), n, m);
        assert!((got - c).abs() <= 1e-12 * c, "{got} vs {c}");
    }
    let huge = iteration_equivalent(&work_worth(1e9, n, m), n, m);
    assert_eq!(huge, MAX_ITERATION_EQUIVALENT);
    let none = FactorWork {
        factor_flops: 1.0,
        solve_flops: 0.0,
        product_flops: 0.0,
    };
    assert_eq!(iteration_equivalent(&none, 0, m), 0.0);
}

#[test]
fn cost_rule_reaches_the_same_equilibria_and_prices_refactorizations() {
    // The displacement-control set-up above (24 fixed steps deep into the nonlinear range, tight
    // tolerances), under the Krylov policy with the iteration rule and with the cost rule at a
    // cheap (c_eq = 0.5) and an expensive (c_eq = 200) factorization.
    let run_with = |refactor: KrylovRefactor, worth: f64, slow_ratio: f64| {
        let inner = tension_block([4, 4, 4], [25.0; 3], 11, talk_law(None));
        let n = inner.n_unknowns();
        let k = KrylovOptions {
            refactor,
            slow_ratio,
            ..Default::default()
        };
        let mut p = Priced {
            work: work_worth(worth, n, k.max_iterations),
            p: inner,
        };
        pull_in_fixed_steps(&mut p, TangentPolicy::Krylov(k))
    };
    let run = |refactor, worth| run_with(refactor, worth, KrylovOptions::default().slow_ratio);
    let (it, rit) = run(KrylovRefactor::Iterations, 0.0);
    let (cheap, rcheap) = run(KrylovRefactor::Cost, 0.5);
    let (dear, rdear) = run(KrylovRefactor::Cost, 200.0);
    for (name, r) in [
        ("iterations", &it),
        ("cost 0.5", &cheap),
        ("cost 200", &dear),
    ] {
        eprintln!(
            "{name}: {:?}, {} it, {} fact, {} solves, {} krylov it",
            r.stop, r.iterations, r.times.factorizations, r.times.solves, r.times.krylov_iterations
        );
        assert_eq!(r.stop, StopReason::MaxIncrements, "{name}");
    }
    let peak = it.peak_load;
    same_equilibria(&rit, &rcheap, peak);
    same_equilibria(&rit, &rdear, peak);
    // The renewal trigger fires when a solve costs the cycle's average: with a cheap factorization
    // as soon as the counts rise, so more often than the half-cap trigger alone (the iteration
    // rule); with a dear one (200 iterations' worth against a cap of 10) never before it.
    assert!(
        cheap.times.factorizations > it.times.factorizations,
        "{} (c_eq 0.5) vs {} (iteration rule)",
        cheap.times.factorizations,
        it.times.factorizations
    );
    assert_eq!(dear.times.factorizations, it.times.factorizations);
    assert_eq!(dear.times.krylov_iterations, it.times.krylov_iterations);
    // Every contraction "poor" (slow_ratio 1e-9): the iteration rule then refactorizes at every
    // assembly after a first iteration; the cost rule ignores the contraction (the GMRES step is
    // the exact tangent's whatever the factors), so its run is the one above, count for count.
    let (it_slow, rit_slow) = run_with(KrylovRefactor::Iterations, 0.0, 1e-9);
    let (dear_slow, rdear_slow) = run_with(KrylovRefactor::Cost, 200.0, 1e-9);
    eprintln!(
        "slow_ratio 1e-9: iterations rule {} fact, cost 200 {} fact",
        it_slow.times.factorizations, dear_slow.times.factorizations
    );
    same_equilibria(&rit, &rit_slow, peak);
    same_equilibria(&rit, &rdear_slow, peak);
    assert!(
        it_slow.times.factorizations > it.times.factorizations,
        "the contraction trigger did not fire: {} vs {}",
        it_slow.times.factorizations,
        it.times.factorizations
    );
    assert_eq!(dear_slow.times.factorizations, dear.times.factorizations);
    assert_eq!(
        dear_slow.times.krylov_iterations,
        dear.times.krylov_iterations
    );
}

#[test]
fn arc_length_tension_traces_the_full_newton_curve() {
    // The set-up of `lattice_in_tension_reaches_5_percent_of_the_peak` (216 nodes), stopped at 40 %
    // of the peak on the softening branch.
    let run = |tangent: TangentPolicy| {
        let mut p = tension_block([5, 5, 5], [25.0; 3], 11, talk_law(None));
        let mut st = SolverState::initial(&mut p).unwrap();
        let mut al = ArcLength::new(ArcLengthOptions {
            initial: InitialStep::LoadFactor(0.15 * U_PEAK),
            max_ratio: 32.0,
            tangent,
            ..Default::default()
        });
        let mut rec = Recorder::new();
        let rep = driver(Termination {
            load_drop: Some(0.4),
            max_increments: 600,
            ..Default::default()
        })
        .run(&mut p, &mut al, &mut st, &mut [&mut rec]);
        (rep, rec)
    };
    let (full, rf) = run(TangentPolicy::Full);
    let (kry, rk) = run(TangentPolicy::krylov());
    eprintln!(
        "tension full: {:?} {} incr {} it {} fact peak {:.3}; krylov: {:?} {} incr {} it {} fact {} krylov it peak {:.3}",
        full.stop,
        full.increments,
        full.iterations,
        full.times.factorizations,
        full.peak_load,
        kry.stop,
        kry.increments,
        kry.iterations,
        kry.times.factorizations,
        kry.times.krylov_iterations,
        kry.peak_load
    );
    assert!(matches!(full.stop, StopReason::LoadDropped { .. }));
    assert!(
        matches!(kry.stop, StopReason::LoadDropped { .. }),
        "{:?}",
        kry.stop
    );
    // Peak within 0.5 % (the criterion for "the same curve"); the step sequences may differ
    // where an iteration count differs, and the peak is sampled at the increments.
    let rel = (kry.peak_load - full.peak_load).abs() / full.peak_load;
    assert!(rel <= 5e-3, "peak {} vs {}", kry.peak_load, full.peak_load);
    // The pre-peak curves agree at every Krylov increment within 0.5 % of the peak (linear
    // interpolation between increments of the full-Newton path is exact on the elastic part and
    // within a fraction of the curvature elsewhere).
    let fpath: Vec<(f64, f64)> = rf.records.iter().map(|r| (r.control, r.load)).collect();
    let ipk = rf
        .records
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.load.total_cmp(&b.1.load))
        .unwrap()
        .0;
    let cpeak = rf.records[ipk].control;
    for r in rk.records.iter().filter(|r| r.control < cpeak) {
        let l = interp(&fpath[..=ipk], r.control);
        assert!(
            (r.load - l).abs() <= 5e-3 * full.peak_load,
            "control {}: load {} (krylov) vs {l} (full)",
            r.control,
            r.load
        );
    }
    assert!(kry.times.factorizations < full.times.factorizations);
}

#[test]
fn arc_length_bending_peak_matches_full_newton() {
    // The notched beam of `notched_beam_with_brittle_facets_converges_through_the_peak` with the
    // default fracture energy (quasi-brittle, no snap-back at the peak) to 80 % of the peak.
    let run = |tangent: TangentPolicy| {
        let (mut p, uz) = notched_beam(5, talk_law(None));
        p.set_control(lattice::Control(vec![(
            lattice::ControlDof::Unknown(uz),
            -1.0,
        )]))
        .unwrap();
        let mut st = SolverState::initial(&mut p).unwrap();
        let mut al = ArcLength::new(ArcLengthOptions {
            initial: InitialStep::LoadFactor(2.0),
            max_ratio: 4.0,
            tangent,
            ..Default::default()
        });
        driver(Termination {
            load_drop: Some(0.8),
            max_increments: 400,
            ..Default::default()
        })
        .run(&mut p, &mut al, &mut st, &mut [])
    };
    let full = run(TangentPolicy::Full);
    let kry = run(TangentPolicy::krylov());
    eprintln!(
        "bending full: {:?} {} incr {} it {} fact peak {:.3}; krylov: {:?} {} incr {} it {} fact {} krylov it peak {:.3}",
        full.stop,
        full.increments,
        full.iterations,
        full.times.factorizations,
        full.peak_load,
        kry.stop,
        kry.increments,
        kry.iterations,
        kry.times.factorizations,
        kry.times.krylov_iterations,
        kry.peak_load
    );
    assert!(matches!(full.stop, StopReason::LoadDropped { .. }));
    assert!(
        matches!(kry.stop, StopReason::LoadDropped { .. }),
        "{:?}",
        kry.stop
    );
    // The criterion: peak within 0.5 %.
    let rel = (kry.peak_load - full.peak_load).abs() / full.peak_load;
    assert!(rel <= 5e-3, "peak {} vs {}", kry.peak_load, full.peak_load);
    assert!(kry.times.factorizations < full.times.factorizations);
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-krylov-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs the three-point-bending quick scene with overrides; returns (column names, rows).
fn quick(tag: &str, sets: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = tmp(tag);
    let mut args = vec![
        "run",
        "three_point_bending_quick",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "output.vtu_every=0",
        "--set",
        "output.plot=false",
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{tag}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = read_response(&out.join("response.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    r
}

#[test]
fn three_point_bending_quick_scene_same_curve_under_krylov() {
    same_curve_as_full_newton("krylov", &["solver.tangent=krylov"]);
}

/// The lagged factors in single precision: GMRES on the double-precision tangent still gives
/// full Newton's curve (same criteria as with double-precision factors).
/// The cost rule of refactorization (the scene's multifrontal LU gives the counts).
#[test]
fn three_point_bending_quick_scene_same_curve_under_the_cost_rule() {
    same_curve_as_full_newton(
        "krylov-cost",
        &[
            "solver.tangent=krylov",
            "solver.factor_precision=single",
            "solver.krylov_refactor=cost",
        ],
    );
}

#[test]
fn three_point_bending_quick_scene_same_curve_under_single_precision_factors() {
    same_curve_as_full_newton(
        "krylov-single",
        &["solver.tangent=krylov", "solver.factor_precision=single"],
    );
}

fn same_curve_as_full_newton(tag: &str, sets: &[&str]) {
    let (cols, full) = quick(&format!("full-{tag}"), &[]);
    let (cols_k, kry) = quick(tag, sets);
    assert_eq!(cols, cols_k);
    let col = |name: &str| cols.iter().position(|c| c == name).unwrap();
    let (li, ci, fi, ki) = (
        col("load"),
        col("control"),
        col("factorizations"),
        col("krylov_iterations"),
    );
    let peak = |rows: &[Vec<f64>]| rows.iter().map(|r| r[li]).fold(f64::MIN, f64::max);
    let sum = |rows: &[Vec<f64>], i: usize| rows.iter().map(|r| r[i]).sum::<f64>();
    let (pf, pk) = (peak(&full), peak(&kry));
    eprintln!(
        "3pb quick: full {} rows peak {pf:.3} N, {} factorizations; {tag} {} rows peak {pk:.3} N, {} factorizations, {} krylov iterations",
        full.len(),
        sum(&full, fi),
        kry.len(),
        sum(&kry, fi),
        sum(&kry, ki)
    );
    // The criterion for the same curve: peak within 0.5 %.
    assert!((pk - pf).abs() <= 5e-3 * pf, "peak {pk} vs {pf}");
    // Pre-peak loads at the Krylov run's controls on the full run's path, within 0.5 % of the peak.
    let fpath: Vec<(f64, f64)> = full.iter().map(|r| (r[ci], r[li])).collect();
    let ipk = full
        .iter()
        .enumerate()
        .max_by(|a, b| a.1[li].total_cmp(&b.1[li]))
        .unwrap()
        .0;
    if ipk >= 1 {
        for r in kry.iter().filter(|r| r[ci] < fpath[ipk].0) {
            let l = interp(&fpath[..=ipk], r[ci]);
            assert!(
                (r[li] - l).abs() <= 5e-3 * pf,
                "control {}: {} vs {l}",
                r[ci],
                r[li]
            );
        }
    }
    assert_eq!(sum(&full, ki), 0.0, "full Newton runs no Krylov iteration");
    assert!(sum(&kry, ki) > 0.0);
    assert!(sum(&kry, fi) < sum(&full, fi));
}

#[test]
fn krylov_keys_are_range_checked_and_named() {
    for (sets, needle) in [
        (
            &["solver.krylov_tolerance=0.5"][..],
            "applies only to tangent = \"krylov\"",
        ),
        (
            &["solver.tangent=krylov", "solver.krylov_tolerance=2"][..],
            "must be in [1e-14, 1)",
        ),
        (
            &["solver.tangent=krylov", "solver.krylov_max_iterations=0"][..],
            "must be ≥ 1",
        ),
        (
            &["solver.krylov_refactor=cost"][..],
            "applies only to tangent = \"krylov\"",
        ),
        (
            &["solver.tangent=krylov", "solver.krylov_refactor=often"][..],
            "unknown variant",
        ),
        (
            &["solver.factor_precision=single"][..],
            "\"single\" applies only to tangent = \"krylov\"",
        ),
        (
            &[
                "solver.tangent=krylov",
                "solver.lu=auto",
                "solver.factor_precision=single",
            ][..],
            "needs linear = \"faer_lu\" with lu = \"multifrontal\"",
        ),
    ] {
        let out = tmp("bad");
        let mut args = vec![
            "run",
            "three_point_bending_quick",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{sets:?}: {err}");
        let key = sets.last().unwrap().split('=').next().unwrap();
        assert!(err.contains(key) && err.contains(needle), "{sets:?}: {err}");
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        TangentPolicy::Krylov(KrylovOptions {
            tolerance: 0.0,
            ..Default::default()
        })
        .validate()
        .is_err()
    );
}
