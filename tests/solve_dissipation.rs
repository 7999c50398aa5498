//! Dissipation-controlled and local (CMOD) path following on LDPM lattices: the brittle notched beam
//! through its snap-backs to the tail, and the energy bookkeeping the constraint is built on.

mod common;

use common::specimens::{BEAM, Problem, notched_beam, talk_law, talk_law_with, tension_block};
use ldpm::material::{Elastic, FacetLaw, LimitUnloading, TalkOptions};
use ldpm::solve::lattice::{Control, ControlDof};
use ldpm::solve::*;

/// The beam's G_t that makes every facet brittle (l_t = 2 mm, below every element length), as in
/// `tests/solve_lattice.rs`.
fn brittle_g_t() -> f64 {
    let params = ldpm::material::TalkParams::builtin("three_point_bending").unwrap();
    params.sigma_t * params.sigma_t * 2.0 / (2.0 * params.e0)
}

/// Crack-mouth opening: mean u_x of the bottom nodes right of the notch within 1.5 cells minus the
/// mean of those left of it.
fn cmod<L: FacetLaw>(p: &Problem<L>) -> Control {
    let h = BEAM.length / 12.0;
    let xn = 0.5 * BEAM.length;
    let nodes = &p.sys.model.tess.mesh.nodes;
    let side = |right: bool| -> Vec<usize> {
        (0..nodes.len())
            .filter(|&i| {
                let x = nodes[i].x;
                x[2] < 1e-9 && (x[0] - xn).abs() < 1.5 * h && (x[0] > xn) == right
            })
            .collect()
    };
    let (r, l) = (side(true), side(false));
    assert!(!r.is_empty() && !l.is_empty());
    let mut c = Vec::new();
    for &i in &r {
        c.push((ControlDof::Full(6 * i), 1.0 / r.len() as f64));
    }
    for &i in &l {
        c.push((ControlDof::Full(6 * i), -1.0 / l.len() as f64));
    }
    Control(c)
}

fn value(c: &Control, u: &[f64]) -> f64 {
    c.0.iter()
        .map(|&(d, w)| match d {
            ControlDof::Full(d) => w * u[d],
            ControlDof::Unknown(_) => unreachable!(),
        })
        .sum()
}

/// Load, CMOD and ΔD per converged increment.
struct Path {
    cmod: Control,
    points: Vec<(f64, f64, Option<f64>)>,
}

impl<L: FacetLaw> Observer<Problem<L>> for Path {
    fn on_increment(&mut self, r: &IncrementRecord, _s: &SolverState, p: &Problem<L>) {
        self.points.push((
            r.load,
            value(&self.cmod, p.full_displacements()),
            r.dissipated,
        ));
    }
}

/// The snap-back guard factor that bounds every facet's softening modulus by $2E/(1/\chi-1)=E/2$
/// (the default 0.99 gives 198 E: a nearly vertical drop).
const MILD_GUARD: f64 = 0.2;

/// Increment cap of the beam runs (they take 57–73 increments, measured).
const BEAM_MAX_INCREMENTS: usize = 400;

fn brittle_beam_run(
    constraint: PathConstraint,
    limit_unloading: LimitUnloading,
    snap_back_chi: f64,
) -> (RunReport, Vec<(f64, f64, Option<f64>)>) {
    let options = TalkOptions {
        limit_unloading,
        snap_back_chi,
        ..Default::default()
    };
    let (mut p, uz) = notched_beam(5, talk_law_with(Some(brittle_g_t()), options));
    p.set_control(Control(vec![(ControlDof::Unknown(uz), -1.0)]))
        .unwrap();
    let c = cmod(&p);
    p.set_local_measure(&c).unwrap();
    let mut st = SolverState::initial(&mut p).unwrap();
    // A 2 N load step on the initial tangent (for the local constraint: its CMOD change).
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(2.0),
        max_ratio: 4.0,
        constraint,
        ..Default::default()
    });
    let mut path = Path {
        cmod: c,
        points: Vec::new(),
    };
    let rep = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.1),
            max_increments: BEAM_MAX_INCREMENTS,
            ..Default::default()
        },
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut path]);
    eprintln!(
        "{constraint:?}, {limit_unloading:?}, chi {snap_back_chi}: {:?}, {} increments, {} iterations, {} cut-backs, {} failed attempts, peak {:.2} N, {:.2} s",
        rep.stop,
        rep.increments,
        rep.iterations,
        rep.cutbacks,
        rep.failed_attempts,
        rep.peak_load,
        rep.wall
    );
    (rep, path.points)
}

/// No increment from the first one that dissipates (ΔD above the rounding of an elastic step, as in
/// the tension-block test) moves the load by 10 % of the peak or more: the snap-backs are traced,
/// not jumped (the elastic steps before are load steps of up to 8 N).
fn assert_continuous_after_cracking(pts: &[(f64, f64, Option<f64>)], peak: f64) {
    let first = pts
        .iter()
        .position(|p| p.2.is_some_and(|d| d > 1e-12))
        .expect("nothing dissipated");
    for w in pts[first..].windows(2) {
        assert!(
            (w[1].0 - w[0].0).abs() < 0.1 * peak,
            "jump {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
}

/// The run ended by its load-drop termination (not by a failure or the increment cap).
fn assert_load_dropped(rep: &RunReport) {
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "stopped: {:?}",
        rep.stop
    );
}

/// Every increment from the first that dissipates on has $\Delta D>0$ (no elastic unloading step,
/// no healing) and, with `opening`, opens the crack mouth (CMOD non-decreasing, to the rounding of
/// the solve: 1e-9 of the CMOD, far below the 1e-5 by which an unloading step closes it).
fn assert_dissipating(pts: &[(f64, f64, Option<f64>)], opening: bool) {
    let first = pts
        .iter()
        .position(|p| p.2.is_some_and(|d| d > 1e-12))
        .expect("nothing dissipated");
    for (i, w) in pts[first..].windows(2).enumerate() {
        assert!(
            w[1].2.is_some_and(|d| d > 0.0),
            "increment {} dissipates nothing: {:?}",
            first + i + 2,
            w[1]
        );
        assert!(
            !opening || w[1].1 >= w[0].1 - 1e-9 * w[0].1.abs(),
            "increment {} closes the crack mouth: {:?} -> {:?}",
            first + i + 2,
            w[0],
            w[1]
        );
    }
}

/// The dissipation constraint with reloading steps rejected once they dissipate more than 1.5
/// times the last $\Delta\tau$ (the default is 10).
fn tight_jump() -> PathConstraint {
    match PathConstraint::dissipation() {
        PathConstraint::Dissipation { on, off, .. } => {
            PathConstraint::Dissipation { on, off, jump: 1.5 }
        }
        c => c,
    }
}

/// The target of the dissipation constraint: the brittle beam (every element longer than
/// $l_t=2$ mm, every facet under the snap-back guard) to < 10 % of the peak, with positive
/// dissipation in every increment, the crack mouth opening in every increment and a continuous
/// load–CMOD curve (no increment moves the load by 10 % of the peak or more: a brittle facet's
/// snap-back traced, not jumped over). With the guard factor 0.2 (softening modulus E/2 in every
/// facet) and the default options (the talk's path switch, `jump` 10): measured 72 increments,
/// no failed attempt, peak 30.0 N, the load down to 2.8 N with the CMOD growing from 3.0e-4 to
/// 4.6e-3 mm. With the default guard (0.99, 198 E) it does not get there: the ignored test below.
#[test]
fn brittle_notched_beam_dissipation_control_reaches_the_tail() {
    let (rep, pts) = brittle_beam_run(
        PathConstraint::dissipation(),
        LimitUnloading::Commit,
        MILD_GUARD,
    );
    assert_load_dropped(&rep);
    assert_continuous_after_cracking(&pts, rep.peak_load);
    assert_dissipating(&pts, true);
}

/// A reloading step after a dissipation-controlled stretch takes the loading sign; when its
/// corrector lands on the sphere's other intersection with the path — the elastic unloading
/// branch, the load falling — it is rejected and cut back. Guard factor 0.25 (softening modulus
/// 2E/3), in-iteration unloading and `jump` 1.5: at increment 13 a dissipation attempt fails, and
/// without the rejection its reloading fallback unloaded from 30.1 to 22.5 N (ΔD < 0), after
/// which every step unloaded elastically to the load drop (measured). With it the run goes on
/// dissipating to below 10 % of the peak (60 increments, 12 failed attempts, measured); the crack
/// mouth closes slightly in a few of them (by 2e-4 of its opening at increment 20, while other
/// facets crack), so only the dissipation is asserted here.
#[test]
fn brittle_beam_reloading_step_that_unloads_is_rejected() {
    let (rep, pts) = brittle_beam_run(tight_jump(), LimitUnloading::Iterations, 0.25);
    assert_load_dropped(&rep);
    assert_dissipating(&pts, false);
}

/// The same beam with the default guard (χ = 0.99: every facet softens with 198 E, a nearly
/// vertical drop). Run with the settings that get furthest: in-iteration unloading and reloading
/// steps rejected above 1.5 Δτ. Not reached: the dissipation is in increments 7–14 (to 45.5 N);
/// after that every dissipation attempt is rejected or fails, the accepted reloading steps
/// dissipate next to nothing (|ΔD| ≤ 3e-5 N·mm, often negative), the load creeps to 45.74 N, and
/// from increment 37 the crack mouth closes while the load falls: elastic unloading to 2.6 N,
/// where the load drop ends the run (docs/hard-cases.md, "What the brittle beam shows"). The
/// guard factors in between behave erratically (docs/hard-cases.md, the χ scan).
#[test]
#[ignore = "known failing: with the default snap-back guard the brittle beam does not reach 10 % of the peak continuously"]
fn brittle_notched_beam_with_the_default_guard_reaches_the_tail() {
    let (rep, pts) = brittle_beam_run(
        tight_jump(),
        LimitUnloading::Iterations,
        ldpm::material::regularize::SNAP_BACK_CHI,
    );
    assert_load_dropped(&rep);
    assert_continuous_after_cracking(&pts, rep.peak_load);
    assert_dissipating(&pts, true);
}

/// The local (CMOD) constraint on the brittle beam with the mild guard: to below 10 % of the peak
/// (measured: 57 increments, one failed attempt, peak 29.9 N); from the peak on the load–CMOD
/// curve is continuous (load steps below 10 % of the peak) and the mouth opens in every increment
/// (the constraint's own step is a CMOD increment; before the peak its steps move the load by up
/// to 5.4 N).
#[test]
fn brittle_notched_beam_cmod_control_reaches_the_tail() {
    let (rep, pts) = brittle_beam_run(PathConstraint::Local, LimitUnloading::Commit, MILD_GUARD);
    assert_load_dropped(&rep);
    let first = pts.iter().position(|p| p.0 == rep.peak_load).unwrap();
    for w in pts[first..].windows(2) {
        assert!(
            (w[1].0 - w[0].0).abs() < 0.1 * rep.peak_load && w[1].1 > w[0].1,
            "jump or closing {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
}

/// CMOD control with the default guard: not through the snap-backs (the corrector diverges just
/// past the peak, where a facet away from the mouth breaks).
#[test]
#[ignore = "known failing: CMOD control diverges past the peak of the brittle beam with the default guard"]
fn brittle_notched_beam_cmod_control_with_the_default_guard_reaches_the_tail() {
    let (rep, _pts) = brittle_beam_run(
        PathConstraint::Local,
        LimitUnloading::Commit,
        ldpm::material::regularize::SNAP_BACK_CHI,
    );
    assert_load_dropped(&rep);
}

/// Peak-region grip displacement of the 15 mm block: H σ_t / E_0.
const U_PEAK_15: f64 = 15.0 * 2.62 / 57180.0;

#[test]
fn elastic_increment_dissipates_nothing_and_work_is_the_trapezoid() {
    // Elastic law: σ = Eε exactly, so ΔD = ΔW − ΔΨ vanishes identically for any increment; only
    // rounding remains (1e-12 of ΔW: a few hundred facet terms of relative rounding 1e-16).
    let mut p = tension_block(
        [3, 3, 3],
        [15.0; 3],
        3,
        Elastic::new(57180.0, 0.25).unwrap(),
    );
    let n = p.n_unknowns();
    let u: Vec<f64> = (0..n)
        .map(|i| 1e-4 * ((i * 7919 % 13) as f64 / 13.0 - 0.3))
        .collect();
    let lambda = 2e-3;
    let z = vec![0.0; n];
    let e = p
        .energy_increment(&u, lambda, [(&u, 0.0), (&z, 1.0)])
        .unwrap()
        .unwrap();
    assert!(e.work > 0.0);
    assert!(e.dissipated.abs() < 1e-12 * e.work, "{e:?}");
    // From u = 0: ΔW = ½ f_int(u)ᵀΔu_full = ½ (T^T f_int)ᵀ u + ½ λ ûᵀ f_int (the reaction work);
    // the directional derivative of ΔW along (u, λ) is then 2 ΔW (ΔW is quadratic).
    assert!((e.d_work[0] + lambda * e.d_work[1] - 2.0 * e.work).abs() < 1e-9 * e.work);
    assert!(e.d_dissipated.iter().all(|d| d.abs() < 1e-9 * e.work));
}

#[test]
fn dissipation_derivatives_match_central_differences_past_the_peak() {
    // Talk law, small tension block driven past its peak by arc-length, then a trial increment
    // from the committed softened state: the AD directional derivatives of ΔD against central
    // differences (step 1e-6 of the increment; the law is C¹ with the transition curve, so the
    // difference error is O(h²) of the second derivative — 1e-5 relative, with rounding of ΔD's
    // cancellation on top).
    let mut p = tension_block([3, 3, 3], [15.0; 3], 3, talk_law(None));
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.2 * U_PEAK_15),
        ..Default::default()
    });
    let rep = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.8),
            max_increments: 100,
            ..Default::default()
        },
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut []);
    assert_load_dropped(&rep);
    let n = p.n_unknowns();
    // A trial increment along the last one (the softening direction).
    let du: Vec<f64> = st.last_du.iter().map(|d| 0.5 * d).collect();
    let dlam = 0.5 * st.last_dlambda;
    let u: Vec<f64> = st.u.iter().zip(&du).map(|(a, b)| a + b).collect();
    let lam = st.lambda + dlam;
    let dir: Vec<f64> = (0..n)
        .map(|i| du[i] * (1.0 + 0.3 * ((i * 31 % 7) as f64 / 7.0)))
        .collect();
    let z = vec![0.0; n];
    let e = p
        .energy_increment(&u, lam, [(&dir, 0.0), (&z, 1.0)])
        .unwrap()
        .unwrap();
    assert!(
        e.dissipated > 0.0,
        "softening increment must dissipate: {e:?}"
    );
    let h = 1e-6;
    let at = |p: &mut Problem<_>, s: f64, l: f64| {
        let us: Vec<f64> = (0..n).map(|i| u[i] + s * dir[i]).collect();
        p.energy_increment(&us, lam + l, [(&z, 0.0), (&z, 0.0)])
            .unwrap()
            .unwrap()
            .dissipated
    };
    let fd_u = (at(&mut p, h, 0.0) - at(&mut p, -h, 0.0)) / (2.0 * h);
    let hl = h * dlam.abs();
    let fd_l = (at(&mut p, 0.0, hl) - at(&mut p, 0.0, -hl)) / (2.0 * hl);
    let scale_u = e.d_dissipated[0].abs().max(1e-30);
    assert!(
        (e.d_dissipated[0] - fd_u).abs() < 1e-4 * scale_u,
        "AD {} vs FD {fd_u}",
        e.d_dissipated[0]
    );
    assert!(
        (e.d_dissipated[1] - fd_l).abs() < 1e-4 * e.d_dissipated[1].abs().max(fd_l.abs()),
        "AD {} vs FD {fd_l}",
        e.d_dissipated[1]
    );
}

#[test]
fn tension_block_under_dissipation_control_dissipates_in_every_increment() {
    // The 216-node tension block of `tests/solve_lattice.rs` with the dissipation constraint: the
    // switch happens, and every increment after it dissipates (ΔD > 0) down to 5 % of the peak.
    let mut p = tension_block([5, 5, 5], [25.0; 3], 11, talk_law(None));
    let u_peak = 25.0 * 2.62 / 57180.0;
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.15 * u_peak),
        max_ratio: 32.0,
        constraint: PathConstraint::dissipation(),
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.05),
            max_increments: 600,
            ..Default::default()
        },
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut rec]);
    eprintln!(
        "tension, dissipation control: {:?}, {} increments, {} iterations, {} cut-backs, {:.2} s",
        rep.stop, rep.increments, rep.iterations, rep.cutbacks, rep.wall
    );
    assert_load_dropped(&rep);
    let r = &rec.records;
    // Elastic increments dissipate nothing up to rounding (1e-12 of the increment's energy scale
    // P·Δv would be ~1e-10 N·mm here; the values are ~1e-19); the first increment with a
    // noticeable ΔD switches the constraint.
    let first = r
        .iter()
        .position(|x| x.dissipated.unwrap() > 1e-12)
        .expect("nothing dissipated");
    let peak = rep.peak_load;
    let ipeak = r.iter().position(|x| x.load == peak).unwrap();
    assert!(first <= ipeak, "dissipation control must start by the peak");
    for x in &r[first..] {
        assert!(
            x.dissipated.unwrap() > 0.0,
            "increment {} heals",
            x.increment
        );
    }
    // Continuity: after the switch no increment moves the load by more than 10 % of the peak
    // (the path is traced, not jumped; the largest step, in the tail where the last ligament
    // facets fail, is about 8 %).
    for w in r[first..].windows(2) {
        assert!(
            (w[1].load - w[0].load).abs() < 0.1 * peak,
            "jump at increment {}",
            w[1].increment
        );
    }
}
