//! Snap-back of a softening spring in series with an elastic bar (spec §10 item 6).
//!
//! Node 0 is fixed, the spring ("facet", law `SmoothSoftening`, $g(\delta)=k\delta e^{-\delta/\delta_c}$)
//! joins nodes 0 and 1, the bar (stiffness $k_b$) nodes 1 and 2; node 2 is loaded.
//!
//! Analytic equilibrium path, parameterized by the spring opening $\delta=x_1$ (the spring keeps
//! opening along the whole path, so it stays on its limit curve): bar force = spring force = load
//! $P=g(\delta)$, end displacement $u=x_2=\delta+g(\delta)/k_b$. Hence $du/d\delta=1+g'(\delta)/k_b$, which is
//! negative — a snap-back, load and end displacement both decreasing — where $g'(\delta)<-k_b$. The
//! steepest softening slope is $-ke^{-2}\approx-135$ N/mm, so with $k_b=50$ N/mm the path snaps back
//! between the two roots $\delta_1<\delta_2$ of $g'(\delta)=-k_b$, from $u^*=u(\delta_1)$ down to
//! $u_{min}=u(\delta_2)$.

mod common;

use common::chain::{Bc, Chain, Kind};
use common::laws::SmoothSoftening;
use ldpm::solve::*;

const LAW: SmoothSoftening = SmoothSoftening {
    k: 1000.0,
    dc: 0.01,
};
const KB: f64 = 50.0;

fn series(force: bool) -> Chain<SmoothSoftening> {
    let end = if force {
        Bc::Free
    } else {
        Bc::Prescribed {
            value: 0.0,
            pattern: 1.0,
        }
    };
    Chain::new(
        3,
        vec![(0, 1, Kind::Spring(0)), (1, 2, Kind::Bar(KB))],
        vec![LAW],
        vec![Bc::Fixed(0.0), Bc::Free, end],
        vec![0.0, 0.0, if force { 1.0 } else { 0.0 }],
        2,
    )
}

/// End displacement on the analytic path.
fn u_of(delta: f64) -> f64 {
    delta + LAW.curve(delta).0 / KB
}

/// Root of $g'(\delta)=-k_b$ by bisection in `[a, b]`.
fn turning(mut a: f64, mut b: f64) -> f64 {
    let f = |d: f64| LAW.curve(d).1 + KB;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(a) * f(m) <= 0.0 { b = m } else { a = m }
    }
    0.5 * (a + b)
}

struct Path {
    report: RunReport,
    /// Largest arc length used (the runs cap Δl at Δl_0).
    dl: f64,
    /// (spring opening x1, end displacement x2, load factor λ, load) per converged increment.
    points: Vec<(f64, f64, f64, f64)>,
}

/// Observer keeping the node displacements of every converged increment.
struct Nodes(Vec<(f64, f64, f64, f64)>);

impl Observer<Chain<SmoothSoftening>> for Nodes {
    fn on_increment(&mut self, r: &IncrementRecord, s: &SolverState, p: &Chain<SmoothSoftening>) {
        let x1 = s.u[p.unknown_of(1).unwrap()];
        self.0.push((x1, r.control, r.lambda, r.load));
    }
}

fn trace(force: bool, rule: SignRule) -> Path {
    trace_with(force, rule, ReversalCheck::Energy { eta: 1e-3 })
}

fn trace_with(force: bool, rule: SignRule, reversal: ReversalCheck) -> Path {
    let mut p = series(force);
    let mut st = SolverState::initial(&mut p).unwrap();
    // First step: 10 % of the peak load (force) or of the peak-load end displacement (pattern),
    // the low end of spec §5.7; Δl capped at the first step so that the snap-back, a feature about
    // 0.04 mm long in (x1, x2), takes several increments.
    let first = if force { 0.1 * LAW.peak() } else { 0.1 * 0.08 };
    let mut al = ArcLength::new(ArcLengthOptions {
        sign_rule: rule,
        initial: InitialStep::LoadFactor(first),
        max_ratio: 1.0,
        reversal,
        ..Default::default()
    });
    let d = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.05),
            max_increments: 200,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut nodes = Nodes(Vec::new());
    let report = d.run(&mut p, &mut al, &mut st, &mut [&mut nodes]);
    Path {
        report,
        dl: al.initial_length(),
        points: nodes.0,
    }
}

/// Checks a traced path against the analytic one.
fn check_analytic(path: &Path) {
    let peak = LAW.peak();
    let (d1, d2) = (
        turning(LAW.dc, 2.0 * LAW.dc),
        turning(2.0 * LAW.dc, 10.0 * LAW.dc),
    );
    let (u_star, u_min) = (u_of(d1), u_of(d2));
    assert!(path.report.ok(), "run failed: {:?}", path.report.error());
    assert!(matches!(path.report.stop, StopReason::LoadDropped { .. }));
    let mut snapback = 0;
    let mut max_u: f64 = 0.0;
    let mut min_u_after = f64::INFINITY;
    for w in path.points.windows(2) {
        let ((a1, a2, _, pa), (b1, b2, _, pb)) = (w[0], w[1]);
        // The spring opens monotonically: no increment retraces the path.
        assert!(
            b1 > a1,
            "spring closed from {a1} to {b1}: the path turned back"
        );
        if b2 < a2 && pb < pa {
            snapback += 1;
        }
    }
    for &(x1, x2, _, load) in &path.points {
        // On the analytic path: load = g(δ), u = δ + g(δ)/k_b. The residual tolerance is
        // η_R = 1e-4 of the force scale (≤ peak), so force errors stay below 1e-4·peak; 1e-3·peak
        // (and 1e-3·peak/k_b in displacement) leaves room for the reaction-based load measure.
        assert!(
            (load - LAW.curve(x1).0).abs() < 1e-3 * peak,
            "load {load} vs g({x1})"
        );
        assert!(
            (x2 - u_of(x1)).abs() < 1e-3 * peak / KB,
            "u {x2} vs u({x1})"
        );
        max_u = max_u.max(x2);
        if x1 > d1 {
            min_u_after = min_u_after.min(x2);
        }
    }
    // The snap-back is traced, not jumped: several increments with load and displacement both
    // decreasing; the largest end displacement is within one arc length of u* and the smallest one
    // after it within one arc length of u_min (consecutive points are at most Δl apart in the
    // W-norm, which bounds |Δx2|), and neither lies beyond the analytic extremum by more than the
    // equilibrium tolerance `tol_u`.
    assert!(snapback >= 4, "only {snapback} snap-back increments");
    let tol_u = 1e-3 * peak / KB;
    let dl = path.dl;
    assert!(
        max_u <= u_star + tol_u && max_u > u_star - dl,
        "max u {max_u} vs u* {u_star}, Δl {dl}"
    );
    assert!(
        min_u_after >= u_min - tol_u && min_u_after < u_min + dl,
        "min u {min_u_after} vs u_min {u_min}, Δl {dl}"
    );
    // The run ends on the softening tail below 5 % of the peak.
    let last = path.points.last().unwrap();
    assert!(last.3 < 0.05 * peak && last.0 > d2);
}

#[test]
fn arc_length_traces_snap_back_under_displacement_pattern_loading() {
    // λ is the end displacement; the collaborative rule uses the secant terms then #2 (spec §5.4).
    let path = trace(false, SignRule::collaborative());
    check_analytic(&path);
}

#[test]
fn arc_length_traces_snap_back_under_force_loading() {
    // Default rule: collaborative with secant confirmation.
    let path = trace(true, SignRule::default());
    check_analytic(&path);
    assert_eq!(path.report.cutbacks, 0);
}

#[test]
fn spec_collaborative_rule_turns_back_at_force_snap_back() {
    // Recorded behaviour of the spec §5.4 rule without secant confirmation: with one loaded DOF the
    // coherence is κ = 1, so the rule follows #1, which flips at the turning point of the loaded
    // displacement (q·K⁻¹q passes through zero, not infinity): the predictor points back up the
    // path. Without the reversal check the spring closes again and the run never reaches the tail;
    // with it (the default) each wrong turn is rejected and rescued by the opposite-sign retry.
    // The default rule (secant confirmation) needs no retry at all (test above).
    let raw = trace_with(true, SignRule::collaborative(), ReversalCheck::Off);
    // Wrong turn after the peak: the load rises again although the spring keeps softening (the
    // predictor went back up; after the commit the spring is on its unloading–reloading line, off
    // the envelope) or the spring closes; the run does not reach the softening tail.
    let peak = LAW.peak();
    let ipeak = raw
        .points
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.3.total_cmp(&b.1.3))
        .unwrap()
        .0;
    let wrong = raw.points[ipeak..].windows(2).any(|w| w[1].0 < w[0].0)
        || raw
            .points
            .iter()
            .any(|p| (p.3 - LAW.curve(p.0).0).abs() > 1e-3 * peak);
    assert!(wrong, "expected the spec rule to turn back");
    assert!(
        !matches!(raw.report.stop, StopReason::LoadDropped { .. }),
        "the spec rule unexpectedly reached the softening tail: {:?}",
        raw.report.stop
    );
    let guarded = trace(true, SignRule::collaborative());
    check_analytic(&guarded);
    assert!(guarded.report.retries > 0);
    assert_eq!(trace(true, SignRule::default()).report.retries, 0);
}

#[test]
fn displacement_control_stops_with_no_equilibrium_at_snap_back() {
    let mut p = series(false);
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.004,
        ..Default::default()
    });
    let d = Driver::new(DriverOptions {
        termination: Termination {
            target_control: Some(0.12),
            max_increments: 500,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = d.run(&mut p, &mut dc, &mut st, &mut [&mut rec]);
    let u_star = u_of(turning(LAW.dc, 2.0 * LAW.dc));
    match rep.error() {
        Some(SolveError::NoEquilibrium {
            at_control,
            last_converged,
            ..
        }) => {
            // Stops at the snap-back point: the last converged end displacement is before u*, within
            // the last successful step (≤ 2 % of u*), and the failed prescribed value is past it.
            assert!(
                *last_converged <= u_star && *last_converged > 0.98 * u_star,
                "{last_converged} vs {u_star}"
            );
            assert!(*at_control > u_star, "{at_control} vs {u_star}");
            let msg = rep.error().unwrap().to_string();
            assert!(
                msg.contains("no equilibrium at the next prescribed load factor"),
                "{msg}"
            );
        }
        other => panic!("expected NoEquilibrium, got {other:?} ({:?})", rep.stop),
    }
    // Every converged point is on the ascending branch of the analytic path (δ < δ1), none jumped.
    let d1 = turning(LAW.dc, 2.0 * LAW.dc);
    for r in &rec.records {
        assert!(r.control <= u_star);
        assert!((r.load - LAW.curve(r.control - r.load / KB).0).abs() < 1e-3 * LAW.peak());
        assert!(r.control - r.load / KB < d1);
    }
    assert_eq!(st.lambda, rec.records.last().unwrap().lambda);
}

#[test]
fn modified_newton_and_spherical_constraint_trace_the_analytic_path() {
    // Spherical constraint under force loading with ψ = 0.02 mm/N, so that ψ²Δλ²q̂ᵀq̂ is of the
    // order of Δuᵀ W Δu (initial flexibility |K⁻¹q| ≈ 1/k + 1/k_b = 0.021 mm/N); ψ = 1 would mix N² and
    // mm² and make the load term dominate.
    for (tangent, psi, force) in [
        (TangentPolicy::modified(), 0.0, false),
        (TangentPolicy::Full, 0.02, true),
    ] {
        let mut p = series(force);
        let mut st = SolverState::initial(&mut p).unwrap();
        let first = if force { 0.1 * LAW.peak() } else { 0.1 * 0.08 };
        let mut al = ArcLength::new(ArcLengthOptions {
            initial: InitialStep::LoadFactor(first),
            max_ratio: 1.0,
            tangent,
            psi,
            ..Default::default()
        });
        let d = Driver::new(DriverOptions {
            termination: Termination {
                load_drop: Some(0.05),
                max_increments: 300,
                ..Default::default()
            },
            ..Default::default()
        });
        let mut nodes = Nodes(Vec::new());
        let report = d.run(&mut p, &mut al, &mut st, &mut [&mut nodes]);
        let t = report.times;
        if let TangentPolicy::Modified { .. } = tangent {
            // Modified Newton reuses factorizations: fewer than one per iteration.
            assert!(
                t.factorizations < report.increments + report.total_iterations,
                "{t:?}"
            );
        }
        check_analytic(&Path {
            report,
            dl: al.initial_length(),
            points: nodes.0,
        });
    }
}

/// The same snap-back with the talk's law (spec Law B with the transition curve and path flags) at a
/// single facet point: $l=10$ mm, $A=100$ mm², three-point-bending parameters ($E_0=57180$ MPa,
/// $\sigma_t=2.62$ MPa, $G_t=0.0272$ N/mm: $l_t=2E_0G_t/\sigma_t^2=453$ mm, $K_t=2E_0/(l_t/l-1)$). In pure
/// tension the limit curve is $\sigma_b=\sigma_t\exp(-K_t(\epsilon-\epsilon_0)/\sigma_t)$, $\epsilon_0=\sigma_t/E_0$, so
/// $P(\delta)=A\sigma_b(\delta/l)$ with initial slope $-AK_t/l\approx-2.6\cdot10^4$ N/mm. With the bar
/// $k_b=5000$ N/mm the path snaps back right after the peak, down to the turning point where
/// $dP/d\delta=-k_b$, i.e. $\sigma_b^*=k_b\sigma_tl/(AK_t)$, $u_{min}=\delta^*+P^*/k_b$; below it $u$ grows again.
#[test]
fn arc_length_traces_snap_back_of_a_talk_law_facet() {
    use common::laws::FacetSpring;
    use ldpm::material::{FacetLaw, TalkLaw, TalkOptions, TalkParams};
    let params = TalkParams::builtin("three_point_bending").unwrap();
    let law: TalkLaw = TalkLaw::new(params, TalkOptions::default()).unwrap();
    let (l, a, kb) = (10.0, 100.0, 5000.0);
    let spring = FacetSpring::new(law, l, a);
    let (e, st_, gt) = (params.e0, params.sigma_t, params.g_t);
    let lt = 2.0 * e * gt / (st_ * st_);
    let kt = 2.0 * e / (lt / l - 1.0);
    let eps0 = st_ / e;
    let p_t = a * st_;
    let limit = |d: f64| a * st_ * (-kt * (d / l - eps0) / st_).exp();
    let sb_star = kb * st_ * l / (a * kt);
    let d_star = l * (eps0 + st_ / kt * (st_ / sb_star).ln());
    let u_min = d_star + a * sb_star / kb;

    let mut p = Chain::new(
        3,
        vec![(0, 1, Kind::Spring(0)), (1, 2, Kind::Bar(kb))],
        vec![spring],
        vec![Bc::Fixed(0.0), Bc::Free, Bc::Free],
        vec![0.0, 0.0, 1.0],
        2,
    );
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.1 * p_t),
        max_ratio: 1.0,
        ..Default::default()
    });
    let d = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.05),
            max_increments: 400,
            ..Default::default()
        },
        ..Default::default()
    });
    /// (opening, end displacement, load, limit flag during the increment).
    struct Obs(Vec<(f64, f64, f64, bool)>, bool);
    impl Observer<Chain<FacetSpring<TalkLaw>>> for Obs {
        fn on_increment(
            &mut self,
            r: &IncrementRecord,
            s: &SolverState,
            p: &Chain<FacetSpring<TalkLaw>>,
        ) {
            let x1 = s.u[p.unknown_of(1).unwrap()];
            self.0.push((x1, r.control, r.load, self.1));
            self.1 = p.laws[0].law.flags(&p.hist[0]).fracture_limit();
        }
    }
    let mut obs = Obs(Vec::new(), false);
    let rep = d.run(&mut p, &mut al, &mut st, &mut [&mut obs]);
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "{:?}",
        rep.stop
    );
    let pts = &obs.0;
    assert!(
        pts.windows(2).all(|w| w[1].0 > w[0].0),
        "the facet closed: the path turned back"
    );
    let snapback = pts
        .windows(2)
        .filter(|w| w[1].1 < w[0].1 && w[1].2 < w[0].2)
        .count();
    assert!(snapback >= 4, "only {snapback} snap-back increments");
    // Force tolerance: 1e-4 of the force scale from the residual test, 1e-3·P_t with margin.
    let tol = 1e-3 * p_t;
    let (mut elastic, mut on_limit) = (0, 0);
    for &(x1, _, load, lim) in pts {
        if x1 / l < 0.85 * eps0 {
            // Below the transition (which covers the top β_tr = 10 % of the elastic line).
            assert!(
                (load - a * e * x1 / l).abs() < tol,
                "elastic point ({x1}, {load})"
            );
            elastic += 1;
        }
        if lim {
            assert!(
                (load - limit(x1)).abs() < tol,
                "limit point ({x1}, {load}) vs {}",
                limit(x1)
            );
            on_limit += 1;
        }
    }
    assert!(
        elastic >= 3 && on_limit >= 5,
        "{elastic} elastic, {on_limit} limit points"
    );
    // The end of the snap-back: the smallest end displacement after the peak is within one arc
    // length of the analytic u_min and not below it beyond the equilibrium tolerance.
    let ipeak = pts
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.2.total_cmp(&b.1.2))
        .unwrap()
        .0;
    let umin = pts[ipeak..]
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    let dl = al.initial_length();
    assert!(
        umin >= u_min - tol / kb && umin < u_min + dl,
        "u_min {umin} vs {u_min} (Δl {dl})"
    );
    // The peak is the law's strength (the transition curve rounds it off by < 1 %).
    let peak = pts[ipeak].2;
    assert!(
        peak <= p_t * (1.0 + 1e-3) && peak > 0.99 * p_t,
        "peak {peak} vs {p_t}"
    );
}

#[test]
fn displacement_control_stops_at_talk_law_snap_back() {
    use common::laws::FacetSpring;
    use ldpm::material::{TalkLaw, TalkOptions, TalkParams};
    let params = TalkParams::builtin("three_point_bending").unwrap();
    let law: TalkLaw = TalkLaw::new(params, TalkOptions::default()).unwrap();
    let (l, a, kb) = (10.0, 100.0, 5000.0);
    let p_t = a * params.sigma_t;
    // The path snaps back right after the peak: the largest end displacement on it is at most the
    // elastic value at the peak load, δ_0 + P_t/k_b.
    let u_peak = l * params.sigma_t / params.e0 + p_t / kb;
    let mut p = Chain::new(
        3,
        vec![(0, 1, Kind::Spring(0)), (1, 2, Kind::Bar(kb))],
        vec![FacetSpring::new(law, l, a)],
        vec![
            Bc::Fixed(0.0),
            Bc::Free,
            Bc::Prescribed {
                value: 0.0,
                pattern: 1.0,
            },
        ],
        vec![0.0; 3],
        2,
    );
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.05 * u_peak,
        ..Default::default()
    });
    let d = Driver::new(DriverOptions {
        termination: Termination {
            target_control: Some(2.0 * u_peak),
            max_increments: 500,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = d.run(&mut p, &mut dc, &mut st, &mut [&mut rec]);
    match rep.error() {
        Some(SolveError::NoEquilibrium {
            at_control,
            last_converged,
            ..
        }) => {
            assert!(*last_converged <= u_peak && *last_converged > 0.95 * u_peak);
            assert!(at_control > last_converged);
        }
        other => panic!("expected NoEquilibrium, got {other:?}"),
    }
    // Nothing converged beyond the peak load: the run never jumped to the far branch.
    assert!(rec.records.windows(2).all(|w| w[1].load >= w[0].load));
}
