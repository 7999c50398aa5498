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
    // path and the spring closes again. The same run with secant confirmation goes on (above).
    let path = trace(true, SignRule::collaborative());
    let turned_back = path.points.windows(2).any(|w| w[1].0 < w[0].0);
    assert!(turned_back, "expected the spec rule to retrace the path");
    let min_load = path
        .points
        .iter()
        .map(|p| p.3)
        .fold(f64::INFINITY, f64::min);
    assert!(
        !matches!(path.report.stop, StopReason::LoadDropped { .. }) || min_load > 0.05 * LAW.peak(),
        "the spec rule unexpectedly reached the softening tail"
    );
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
                msg.contains("no equilibrium at the next prescribed displacement"),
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
