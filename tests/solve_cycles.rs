//! Unloading–reloading under displacement control, the path switch options A and B (spec §4.3),
//! and exact restoration of the committed state after failed attempts (spec §5.7).
//!
//! Chain: ground — softening spring (`SmoothSoftening`) — node 1 — stiff bar ($k_b=1000$ N/mm) —
//! node 2, whose displacement is prescribed ($\lambda$ = end displacement). With $|g'|\le ke^{-2}<k_b$
//! the end displacement $u=\delta+g(\delta)/k_b$ grows with the opening, so displacement control is
//! stable through the softening branch. Expected response: on the envelope the load is $g(\delta)$;
//! after a reversal the spring unloads along its secant $P=s\,\delta$, $s=g(\delta_m)/\delta_m$ ($\delta_m$ the
//! largest opening), reloads along the same line and rejoins the envelope at $\delta_m$.

mod common;

use common::chain::{Bc, Chain, Kind};
use common::laws::SmoothSoftening;
use ldpm::solve::*;

const LAW: SmoothSoftening = SmoothSoftening {
    k: 1000.0,
    dc: 0.01,
};

fn chain(kb: f64, force: bool) -> Chain<SmoothSoftening> {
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
        vec![(0, 1, Kind::Spring(0)), (1, 2, Kind::Bar(kb))],
        vec![LAW],
        vec![Bc::Fixed(0.0), Bc::Free, end],
        vec![0.0, 0.0, if force { 1.0 } else { 0.0 }],
        2,
    )
}

/// (opening, load, switched, ‖committed out-of-balance‖) per converged increment.
struct Trace(Vec<(f64, f64, usize, f64)>);

impl Observer<Chain<SmoothSoftening>> for Trace {
    fn on_increment(&mut self, r: &IncrementRecord, s: &SolverState, p: &Chain<SmoothSoftening>) {
        let d = s.u[p.unknown_of(1).unwrap()];
        let r0 = s.residual.iter().map(|x| x * x).sum::<f64>().sqrt();
        self.0.push((d, r.load, r.switched, r0));
    }
}

fn cycle(switch: PathSwitch) -> Vec<(f64, f64, usize, f64)> {
    let mut p = chain(1000.0, false);
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.001,
        path_switch: switch,
        adaptive: false,
        ..Default::default()
    });
    let mut trace = Trace(Vec::new());
    // Load past the peak (δ ≈ 2 δ_c), unload to u = 0.004, reload to u = 0.045.
    for target in [0.023, 0.004, 0.045] {
        let d = Driver::new(DriverOptions {
            termination: Termination {
                target_control: Some(target),
                max_increments: 1000,
                ..Default::default()
            },
            ..Default::default()
        });
        st.size = 0.001f64.copysign(target - st.measures.control);
        let rep = d.run(&mut p, &mut dc, &mut st, &mut [&mut trace]);
        assert_eq!(rep.stop, StopReason::TargetReached, "to {target}");
    }
    trace.0
}

#[test]
fn unloading_reloading_cycle_returns_along_the_unloading_branch_and_rejoins_the_envelope() {
    let peak = LAW.peak();
    // Force tolerance: residual tolerance 1e-4 of the force scale, 1e-3·peak with margin.
    let tol = 1e-3 * peak;
    for switch in [PathSwitch::A, PathSwitch::B { max_passes: 3 }] {
        let t = cycle(switch);
        let rev = t.windows(2).position(|w| w[1].0 < w[0].0).unwrap() + 1;
        let dm = t[rev - 1].0;
        let s = LAW.curve(dm).0 / dm;
        assert!(
            dm > 1.8 * LAW.dc,
            "reversal at δ = {dm} is not on the softening branch"
        );
        // Envelope up to the reversal.
        for &(d, load, sw, _) in &t[..rev] {
            assert!((load - LAW.curve(d).0).abs() < tol);
            assert_eq!(sw, 0);
        }
        // One switch LIM → UR at the reversal, one UR → LIM where the envelope is rejoined.
        assert_eq!(t[rev].2, 1, "{switch:?}: no switch at the reversal");
        let rejoin = rev + 1 + t[rev + 1..].iter().position(|p| p.2 == 1).unwrap();
        assert_eq!(t.iter().map(|p| p.2).sum::<usize>(), 2, "{switch:?}");
        // Unloading and reloading along the secant through the origin and (δ_m, g(δ_m)). With
        // option A the first point after the reversal still carries the limit-curve force (the
        // out-of-balance goes into the next increment), with option B the increment is re-solved
        // with the new flag and every point is on the secant.
        let first = if switch == PathSwitch::A {
            rev + 1
        } else {
            rev
        };
        for &(d, load, _, _) in &t[first..rejoin] {
            assert!(
                d <= dm + 1e-9,
                "{switch:?}: reloading passed δ_m before the switch"
            );
            assert!(
                (load - s * d).abs() < tol,
                "{switch:?}: ({d}, {load}) off the secant"
            );
        }
        let min_d = t[rev..rejoin]
            .iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min);
        assert!(min_d < 0.3 * dm, "did not unload: min δ {min_d}");
        // Rejoined: on the envelope again beyond δ_m (first point after the switch excepted for A).
        let after = if switch == PathSwitch::A {
            rejoin + 1
        } else {
            rejoin
        };
        for &(d, load, _, _) in &t[after..] {
            assert!(d >= dm - 1e-9);
            assert!(
                (load - LAW.curve(d).0).abs() < tol,
                "{switch:?}: ({d}, {load}) off the envelope"
            );
        }
        assert!(t.last().unwrap().0 > 1.5 * dm);
        // The carried out-of-balance: present after the switches with A, removed with B.
        let r_switch = t[rev].3.max(t[rejoin].3);
        if switch == PathSwitch::A {
            assert!(
                r_switch > tol,
                "{switch:?}: no out-of-balance after a switch"
            );
        } else {
            assert!(r_switch < tol, "{switch:?}: out-of-balance {r_switch} left");
        }
    }
}

/// Fault injection: the first residual evaluation after every third commit fails, so some
/// attempts fail *after* the problem committed inside them (option B passes, or the evaluation of
/// the carried out-of-balance) — the restore has to undo that commit.
struct Inject {
    inner: Chain<SmoothSoftening>,
    pending: bool,
    injected: usize,
}

impl StaticProblem for Inject {
    type Snapshot = Vec<common::laws::SpringHistory>;
    fn n_unknowns(&self) -> usize {
        self.inner.n_unknowns()
    }
    fn residual_into(&mut self, u: &[f64], l: f64, out: &mut [f64]) -> Result<(), SolveError> {
        if self.pending {
            self.pending = false;
            self.injected += 1;
            return Err(SolveError::NonFinite {
                what: "injected fault",
                index: 0,
            });
        }
        self.inner.residual_into(u, l, out)
    }
    fn reaction_norm(&self) -> f64 {
        self.inner.reaction_norm()
    }
    fn assemble(&mut self, u: &[f64], l: f64) -> Result<(), SolveError> {
        self.inner.assemble(u, l)
    }
    fn factorize(&mut self) -> Result<(), SolveError> {
        self.inner.factorize()
    }
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        self.inner.solve_in_place(rhs)
    }
    fn reference_load(&self) -> &[f64] {
        self.inner.reference_load()
    }
    fn load_pattern(&self) -> &[f64] {
        self.inner.load_pattern()
    }
    fn weights(&self) -> &[f64] {
        self.inner.weights()
    }
    fn measures(&self) -> Measures {
        self.inner.measures()
    }
    fn commit(&mut self, u: &[f64], l: f64) -> Result<usize, SolveError> {
        let s = self.inner.commit(u, l)?;
        self.pending = self.inner.commits % 3 == 0;
        Ok(s)
    }
    fn adopt_flags(&mut self, u: &[f64], l: f64) -> Result<usize, SolveError> {
        let s = self.inner.adopt_flags(u, l)?;
        if s > 0 {
            self.pending = true;
        }
        Ok(s)
    }
    fn new_snapshot(&self) -> Self::Snapshot {
        self.inner.new_snapshot()
    }
    fn save(&self, snap: &mut Self::Snapshot) {
        self.inner.save(snap)
    }
    fn restore(&mut self, snap: &Self::Snapshot) {
        self.inner.restore(snap)
    }
}

/// Saves the committed state at every attempt start and checks it after every failure.
struct Restored {
    saved: Option<(SolverState, Vec<common::laws::SpringHistory>, usize)>,
    failures: usize,
    after_commit: usize,
}

impl Observer<Inject> for Restored {
    fn on_attempt_start(&mut self, s: &SolverState, p: &Inject) {
        let p = &p.inner;
        self.saved = Some((s.clone(), p.hist.clone(), p.commits));
    }
    fn on_attempt_failed(&mut self, _f: &AttemptFailure, s: &SolverState, p: &Inject) {
        let p = &p.inner;
        let (st, hist, commits) = self.saved.as_ref().unwrap();
        // Bit-identical: `==` on every f64 of the state and of the histories.
        assert!(s == st, "solver state changed by a failed attempt");
        assert!(&p.hist == hist, "histories changed by a failed attempt");
        self.failures += 1;
        if p.commits > *commits {
            self.after_commit += 1;
        }
    }
    fn on_increment(&mut self, _r: &IncrementRecord, _s: &SolverState, _p: &Inject) {}
}

#[test]
fn committed_state_after_a_cut_back_is_bit_identical() {
    // Force-loaded snap-back (k_b = 50) with a deliberately large first step and a 4-iteration cap,
    // so attempts fail and are cut; with option B and the injected faults, some failures follow a
    // commit inside the attempt, which the restore must undo.
    let mut p = Inject {
        inner: chain(50.0, true),
        pending: false,
        injected: 0,
    };
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.4 * LAW.peak()),
        path_switch: PathSwitch::B { max_passes: 3 },
        retry_opposite: false,
        convergence: Convergence {
            max_iterations: 4,
            ..Default::default()
        },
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
    let mut obs = Restored {
        saved: None,
        failures: 0,
        after_commit: 0,
    };
    let mut rec = Recorder::new();
    let rep = d.run(&mut p, &mut al, &mut st, &mut [&mut obs, &mut rec]);
    assert!(obs.failures > 0, "no failed attempt to check");
    assert_eq!(obs.failures, rep.failed_attempts);
    assert!(rep.cutbacks > 0);
    assert!(
        obs.after_commit > 0 && p.injected > 0,
        "no failure after an in-attempt commit"
    );
    // The run itself recovered from every failure and went on to the softening tail.
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "{:?}",
        rep.stop
    );
}
