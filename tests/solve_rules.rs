//! Sign rules of the arc-length predictor (spec §5.4): the determinant-sign rule against the
//! collaborative criterion, and the combination logic of the criterion.
//!
//! Two identical branches share the load pattern $q=(1,1)$: loaded node $a_b$ — bar ($k_b$) — node
//! $m_b$ — softening spring — ground, $b=1,2$. The branches are independent and identical, so both
//! springs soften together (the computation is exactly symmetric). Per branch the tangent of
//! $(a,m)$ is $\begin{bmatrix}k_b&-k_b\\-k_b&k_b+k_f\end{bmatrix}$ with determinant $k_bk_f$, negative once the
//! spring softens ($k_f<0$): the global determinant $(k_bk_f)^2$ is *positive* on the descending
//! branch, so the determinant rule asks to load further — a wrong turn. The loaded points' response
//! $q^TK_T^{-1}q=2(k_b+k_f)/(k_bk_f)<0$ (no snap-back: $|k_f|\le ke^{-2}<k_b$) says "past a limit
//! point" coherently ($\kappa=1$), so the collaborative criterion goes on.

mod common;

use common::chain::{Bc, Chain, Kind};
use common::laws::SmoothSoftening;
use ldpm::solve::sign::{SignInputs, choose};
use ldpm::solve::*;

const LAW: SmoothSoftening = SmoothSoftening {
    k: 1000.0,
    dc: 0.01,
};
const KB: f64 = 1000.0;

fn two_branches() -> Chain<SmoothSoftening> {
    // Nodes: 0 ground, 1 = a1, 2 = m1, 3 = a2, 4 = m2.
    Chain::new(
        5,
        vec![
            (2, 1, Kind::Bar(KB)),
            (0, 2, Kind::Spring(0)),
            (4, 3, Kind::Bar(KB)),
            (0, 4, Kind::Spring(1)),
        ],
        vec![LAW, LAW],
        vec![Bc::Fixed(0.0), Bc::Free, Bc::Free, Bc::Free, Bc::Free],
        vec![0.0, 1.0, 0.0, 1.0, 0.0],
        1,
    )
}

struct Openings(Vec<(f64, f64, f64, usize)>);

impl Observer<Chain<SmoothSoftening>> for Openings {
    fn on_increment(&mut self, r: &IncrementRecord, s: &SolverState, p: &Chain<SmoothSoftening>) {
        let m1 = s.u[p.unknown_of(2).unwrap()];
        self.0.push((m1, r.lambda, r.dlambda, r.switched));
    }
}

fn run(rule: SignRule, reversal: ReversalCheck) -> (RunReport, Vec<(f64, f64, f64, usize)>) {
    let mut p = two_branches();
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        sign_rule: rule,
        initial: InitialStep::LoadFactor(0.1 * LAW.peak()),
        max_ratio: 1.0,
        reversal,
        ..Default::default()
    });
    let d = Driver::new(DriverOptions {
        termination: Termination {
            load_drop: Some(0.05),
            max_increments: 150,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut obs = Openings(Vec::new());
    let rep = d.run(&mut p, &mut al, &mut st, &mut [&mut obs]);
    (rep, obs.0)
}

#[test]
fn determinant_rule_turns_back_where_collaborative_goes_on() {
    let peak = LAW.peak();
    // Collaborative criterion (default variant and the spec's as written): monotonic opening of
    // both springs down to 5 % of the peak, every point on the limit curve λ = g(m1).
    for rule in [SignRule::default(), SignRule::collaborative()] {
        let (rep, pts) = run(rule, ReversalCheck::Off);
        assert!(
            matches!(rep.stop, StopReason::LoadDropped { .. }),
            "{}: {:?}",
            rule.name(),
            rep.stop
        );
        assert!(
            pts.windows(2).all(|w| w[1].0 > w[0].0),
            "{}: a spring closed",
            rule.name()
        );
        assert!(
            pts.iter().all(|p| p.3 == 0),
            "{}: a flag switched",
            rule.name()
        );
        for &(m1, lambda, _, _) in &pts {
            // Residual tolerance 1e-4 of the force scale; 1e-3·peak leaves a margin.
            assert!((lambda - LAW.curve(m1).0).abs() < 1e-3 * peak);
        }
        assert_eq!(rep.retries, 0);
    }
    // Determinant rule on the same problem: after the peak sign(det K_T) = +1 although the load
    // must fall, so the predictor points back up the path. Recorded behaviour without the reversal
    // check: after the peak, converged increments during which the springs close (the predictor
    // went back up the path; the commit switches the springs to unloading–reloading and the next
    // increments unload and reload them — a sawtooth around the envelope), and the run does not
    // reach the softening tail.
    let (rep, pts) = run(SignRule::DeterminantSign, ReversalCheck::Off);
    let ipeak = pts
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap()
        .0;
    let turned_back = pts.windows(2).skip(ipeak).any(|w| w[1].0 < w[0].0);
    assert!(
        turned_back,
        "determinant rule did not turn back: {:?}",
        rep.stop
    );
    assert!(pts.iter().any(|p| p.3 > 0), "no unloading switch recorded");
    let min_after_peak = pts[ipeak..]
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        !matches!(rep.stop, StopReason::LoadDropped { .. }) && min_after_peak > 0.05 * peak,
        "determinant rule reached the tail: {:?}",
        rep.stop
    );
    // With the default reversal check (negative released energy) every wrong turn is rejected and
    // the opposite-sign retry goes on: the tail is reached, but only through retries — one per
    // post-peak increment — where the collaborative criterion needs none.
    let (rep, pts) = run(
        SignRule::DeterminantSign,
        ReversalCheck::Energy { eta: 1e-3 },
    );
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "{:?}",
        rep.stop
    );
    assert!(pts.windows(2).all(|w| w[1].0 > w[0].0));
    assert!(rep.retries > 5, "retries: {}", rep.retries);
    let (rep, _) = run(SignRule::default(), ReversalCheck::Energy { eta: 1e-3 });
    assert_eq!(rep.retries, 0);
}

fn inputs<'a>(
    du_bar: &'a [f64],
    load: &'a [f64],
    last_du: &'a [f64],
    last_dl: f64,
) -> SignInputs<'a> {
    SignInputs {
        first: false,
        du_bar,
        load,
        w: &[1.0, 1.0, 1.0],
        last_du,
        last_dlambda: last_dl,
        det: None,
    }
}

#[test]
fn collaborative_combination_follows_spec_rule() {
    let rule = SignRule::collaborative();
    let q = [1.0, 1.0, 0.0];
    let prev = [1.0, 1.0, 1.0];
    // First increment: +1 whatever δū says.
    let mut x = inputs(&[-1.0, -1.0, 0.0], &q, &prev, 0.0);
    x.first = true;
    assert_eq!(choose(rule, &x).unwrap().sign, 1.0);
    // #1 and #2 agree.
    let c = choose(rule, &inputs(&[1.0, 2.0, 0.0], &q, &prev, 0.3)).unwrap();
    assert_eq!((c.sign, c.s1, c.s2, c.kappa), (1.0, Some(1), Some(1), 1.0));
    // Coherent flip (κ = 1 ≥ 0.5): a limit point, follow #1.
    let c = choose(rule, &inputs(&[-1.0, -2.0, 5.0], &q, &prev, 0.3)).unwrap();
    assert_eq!((c.sign, c.s1), (-1.0, Some(-1)));
    // Incoherent flip: Σ = -1 + 0.6 = -0.4, Σ|·| = 1.6, κ = 0.25 < 0.5 → keep #2.
    let c = choose(rule, &inputs(&[-1.0, 0.6, 0.0], &q, &prev, 0.3)).unwrap();
    assert!((c.kappa - 0.25).abs() < 1e-15);
    assert_eq!((c.sign, c.s1, c.s2), (1.0, Some(-1), Some(1)));
    // Mixed load signs: q = (1, -1); δū = (-1, 1) moves both loaded points against their loads.
    let c = choose(
        rule,
        &inputs(&[-1.0, 1.0, 0.0], &[1.0, -1.0, 0.0], &prev, 0.3),
    )
    .unwrap();
    assert_eq!((c.sign, c.kappa), (-1.0, 1.0));
    // #1 undefined (loaded points do not move): fall back to #2.
    let c = choose(rule, &inputs(&[0.0, 0.0, 3.0], &q, &prev, -0.3)).unwrap();
    assert_eq!((c.sign, c.s1), (-1.0, None));
    // Displacement-pattern loading (q = 0): #1 uses the secant terms Δu_{k-1,i} W_i δū_i.
    let c = choose(rule, &inputs(&[-1.0, -1.0, 0.5], &[0.0; 3], &prev, 0.3)).unwrap();
    assert_eq!((c.sign, c.s1), (-1.0, Some(-1)));
    assert!((c.kappa - 1.5 / 2.5).abs() < 1e-15);
    // Secant confirmation: a coherent #1 flip against a secant that keeps #2 (snap-back) keeps #2.
    let confirmed = SignRule::default();
    let x = inputs(
        &[-1.0, 2.0, -0.5],
        &[0.0, 1.0, 0.0],
        &[1.0, -0.1, 0.0],
        -0.3,
    );
    let spec = choose(rule, &x).unwrap();
    let conf = choose(confirmed, &x).unwrap();
    assert_eq!(
        (spec.s1, spec.s2, spec.secant),
        (Some(1), Some(-1), Some(-1))
    );
    assert_eq!((spec.sign, conf.sign), (1.0, -1.0));
    // Determinant rule needs the solver's determinant sign.
    let e = choose(
        SignRule::DeterminantSign,
        &inputs(&[1.0; 3], &q, &prev, 0.3),
    );
    assert!(matches!(e, Err(SolveError::Problem { .. })));
    let mut x = inputs(&[1.0; 3], &q, &prev, 0.3);
    x.det = Some(DeterminantSign {
        sign: -1,
        negative_pivots: Some(3),
    });
    assert_eq!(choose(SignRule::DeterminantSign, &x).unwrap().sign, -1.0);
    // Secant path rule.
    let c = choose(
        SignRule::SecantPath,
        &inputs(&[-1.0, -1.0, 0.5], &q, &prev, 0.3),
    )
    .unwrap();
    assert_eq!(c.sign, -1.0);
}
