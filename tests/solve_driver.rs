//! Driver behaviour: termination criteria, reports and records, option validation, and a linear
//! problem solved exactly (the predictor is exact, one residual evaluation per increment).

mod common;

use common::chain::{Bc, Chain, Kind};
use common::laws::SmoothSoftening;
use ldpm::solve::*;

const LAW: SmoothSoftening = SmoothSoftening {
    k: 1000.0,
    dc: 0.01,
};

/// ground — bar k1 — node 1 — bar k2 — node 2 (loaded or prescribed): linear.
fn bars(force: bool) -> Chain<SmoothSoftening> {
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
        vec![(0, 1, Kind::Bar(300.0)), (1, 2, Kind::Bar(600.0))],
        vec![],
        vec![Bc::Fixed(0.0), Bc::Free, end],
        vec![0.0, 0.0, if force { 1.0 } else { 0.0 }],
        2,
    )
}

fn spring_bar() -> Chain<SmoothSoftening> {
    Chain::new(
        3,
        vec![(0, 1, Kind::Spring(0)), (1, 2, Kind::Bar(1000.0))],
        vec![LAW],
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
    )
}

fn driver(t: Termination) -> Driver {
    Driver::new(DriverOptions {
        termination: t,
        ..Default::default()
    })
}

#[test]
fn linear_problem_is_exact_and_reaches_the_target() {
    // Series stiffness 300·600/900 = 200 N/mm: u_end = λ/200 under force loading.
    let mut p = bars(true);
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(10.0),
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = driver(Termination {
        target_control: Some(0.5),
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut rec]);
    assert_eq!(rep.stop, StopReason::TargetReached);
    assert!(st.measures.control >= 0.5);
    for r in &rec.records {
        // Linear: the predictor is exact, converged at the first residual evaluation; the load is
        // 200·u to rounding (relative 1e-12).
        assert_eq!(r.iterations, 1);
        assert!((r.load - 200.0 * r.control).abs() < 1e-12 * r.load.abs().max(1.0));
        assert!(r.norms.residual <= 1e-4 * r.norms.residual_scale);
        assert_eq!(r.times.factorizations, 1);
        assert_eq!(r.reactions.len(), 1);
        // Reaction at the fixed node balances the load: f_int,0 = -λ.
        assert!((r.reactions[0] + r.lambda).abs() < 1e-9 * r.lambda);
    }
    // Steps double (N_d = 6, N_k = 1: growth capped at 2) up to Δl_max = 4 Δl_0.
    let sizes: Vec<f64> = rec.records.iter().map(|r| r.size).collect();
    assert!((sizes[1] / sizes[0] - 2.0).abs() < 1e-12);
    assert!(
        sizes
            .iter()
            .all(|&s| s <= 4.0 * al.initial_length() * (1.0 + 1e-12))
    );
    assert_eq!(rep.increments, rec.records.len());
    assert_eq!(rep.iterations, rec.records.len());
    assert_eq!(rep.times.factorizations, rec.records.len() + 1); // + the initial-step tangent
}

#[test]
fn displacement_control_linear_reaction() {
    let mut p = bars(false);
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.1,
        adaptive: false,
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = driver(Termination {
        max_increments: 5,
        ..Default::default()
    })
    .run(&mut p, &mut dc, &mut st, &mut [&mut rec]);
    assert_eq!(rep.stop, StopReason::MaxIncrements);
    assert_eq!(rec.records.len(), 5);
    for (k, r) in rec.records.iter().enumerate() {
        let u = 0.1 * (k + 1) as f64;
        assert!((r.lambda - u).abs() < 1e-14);
        assert!((r.load - 200.0 * u).abs() < 1e-9);
        assert_eq!(r.iterations, 1);
    }
}

#[test]
fn load_drop_termination_and_csv_records() {
    let mut p = spring_bar();
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: 0.002,
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let mut csv = observe::CsvObserver::new(Vec::new());
    let rep = driver(Termination {
        load_drop: Some(0.3),
        max_increments: 500,
        ..Default::default()
    })
    .run(&mut p, &mut dc, &mut st, &mut [&mut rec, &mut csv]);
    let peak = LAW.peak();
    match rep.stop {
        StopReason::LoadDropped { load, peak: pk } => {
            assert!(load <= 0.3 * pk);
            // The recorded peak is the envelope's maximum to within the sampling of the path.
            assert!(pk <= peak * (1.0 + 1e-4) && pk > 0.99 * peak);
        }
        ref s => panic!("{s:?}"),
    }
    assert!((rep.peak_load - rec.peak_load()).abs() == 0.0);
    let text = String::from_utf8(csv.finish().unwrap()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), rec.records.len() + 1);
    assert!(lines[0].starts_with("increment,lambda,load,control"));
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    assert_eq!(last[0].parse::<usize>().unwrap(), rep.increments);
    let load: f64 = last[2].parse().unwrap();
    assert_eq!(load, rec.records.last().unwrap().load);
    // Time split: every phase was timed and counted.
    let t = rep.times;
    assert!(t.residuals > 0 && t.jacobians > 0 && t.factorizations > 0 && t.solves > 0);
    assert_eq!(t.commits, rep.increments);
    let summed: usize = rec.records.iter().map(|r| r.times.residuals).sum();
    assert_eq!(summed, t.residuals);
}

#[test]
fn bad_options_are_reported_by_name() {
    let mut p = spring_bar();
    let mut st = SolverState::initial(&mut p).unwrap();
    let cases: Vec<(ArcLengthOptions, &str)> = vec![
        (
            ArcLengthOptions {
                psi: -1.0,
                ..Default::default()
            },
            "psi",
        ),
        (
            ArcLengthOptions {
                initial: InitialStep::Length(0.0),
                ..Default::default()
            },
            "initial length",
        ),
        (
            ArcLengthOptions {
                sign_rule: SignRule::Collaborative {
                    kappa_min: 1.5,
                    confirm_with_secant: false,
                },
                ..Default::default()
            },
            "kappa_min",
        ),
        (
            ArcLengthOptions {
                convergence: Convergence {
                    eta_r: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "eta_r",
        ),
        (
            ArcLengthOptions {
                tangent: TangentPolicy::Modified {
                    max_reuse: 0,
                    slow_ratio: 0.5,
                },
                ..Default::default()
            },
            "max_reuse",
        ),
    ];
    for (o, name) in cases {
        let rep = Driver::default().run(&mut p, &mut ArcLength::new(o), &mut st, &mut []);
        match rep.error() {
            Some(SolveError::BadOption { name: n, .. }) => assert_eq!(*n, name),
            e => panic!("{name}: {e:?}"),
        }
        assert!(rep.error().unwrap().to_string().contains(name));
        assert_eq!(rep.increments, 0);
    }
    let rep = Driver::new(DriverOptions {
        cutback: CutBack {
            factor: 1.5,
            max_cuts: 8,
        },
        ..Default::default()
    })
    .run(&mut p, &mut ArcLength::default(), &mut st, &mut []);
    assert!(matches!(
        rep.error(),
        Some(SolveError::BadOption {
            name: "cutback.factor",
            ..
        })
    ));
    // The determinant rule on a problem without determinant information is a fatal error, not a
    // cut-back loop.
    struct NoDet(Chain<SmoothSoftening>);
    impl StaticProblem for NoDet {
        type Snapshot = Vec<common::laws::SpringHistory>;
        fn n_unknowns(&self) -> usize {
            self.0.n_unknowns()
        }
        fn residual_into(&mut self, u: &[f64], l: f64, o: &mut [f64]) -> Result<(), SolveError> {
            self.0.residual_into(u, l, o)
        }
        fn reaction_norm(&self) -> f64 {
            self.0.reaction_norm()
        }
        fn assemble(&mut self, u: &[f64], l: f64) -> Result<(), SolveError> {
            self.0.assemble(u, l)
        }
        fn factorize(&mut self) -> Result<(), SolveError> {
            self.0.factorize()
        }
        fn solve_in_place(&mut self, r: &mut [f64]) -> Result<(), SolveError> {
            self.0.solve_in_place(r)
        }
        fn reference_load(&self) -> &[f64] {
            self.0.reference_load()
        }
        fn load_pattern(&self) -> &[f64] {
            self.0.load_pattern()
        }
        fn weights(&self) -> &[f64] {
            self.0.weights()
        }
        fn measures(&self) -> Measures {
            self.0.measures()
        }
        fn commit(&mut self, u: &[f64], l: f64) -> Result<usize, SolveError> {
            self.0.commit(u, l)
        }
        fn new_snapshot(&self) -> Self::Snapshot {
            self.0.new_snapshot()
        }
        fn save(&self, s: &mut Self::Snapshot) {
            self.0.save(s)
        }
        fn restore(&mut self, s: &Self::Snapshot) {
            self.0.restore(s)
        }
    }
    let mut q = NoDet(spring_bar());
    let mut st = SolverState::initial(&mut q).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        sign_rule: SignRule::DeterminantSign,
        initial: InitialStep::Length(0.001),
        ..Default::default()
    });
    let rep = Driver::default().run(&mut q, &mut al, &mut st, &mut []);
    assert!(matches!(rep.error(), Some(SolveError::Problem { .. })));
    assert_eq!(rep.failed_attempts, 1);
}
