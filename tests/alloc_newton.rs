//! "Nothing allocates in Newton iterations": a small lattice runs through a few increments under
//! displacement control and arc-length with each tangent policy (full, modified, Krylov) and the
//! multifrontal LU (nested dissection, the static default candidate) and the simplicial LU; a
//! counting global allocator (per thread) records the count at every residual evaluation, which
//! opens each iteration. Between two residual evaluations of the same increment, after the first
//! iteration, no allocation may happen — refactorizations and GMRES solves included, with double-
//! and (for the Krylov policy, with either refactorization rule) single-precision factors.

mod common;

#[path = "support/alloc.rs"]
mod alloc;

use alloc::{allocations_so_far, count_allocs};
use common::specimens::{talk_law, tension_block};
use ldpm::assembly::Residual;
use ldpm::linalg::{FaerLu, FaerLuOptions, LinearSolver, LuKind, LuOrdering};
use ldpm::solve::*;

/// A problem that notes the allocation count at each residual evaluation and each commit.
struct Probe<P> {
    p: P,
    /// (allocations so far, true for a commit) per event; capacity reserved up front.
    events: Vec<(usize, bool)>,
}

impl<P: StaticProblem> StaticProblem for Probe<P> {
    type Snapshot = P::Snapshot;
    fn n_unknowns(&self) -> usize {
        self.p.n_unknowns()
    }
    fn residual_into(&mut self, u: &[f64], lambda: f64, out: &mut [f64]) -> Result<(), SolveError> {
        assert!(self.events.len() < self.events.capacity(), "event log full");
        self.events.push((allocations_so_far(), false));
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
        self.p.factor_work()
    }
    fn measures(&self) -> Measures {
        self.p.measures()
    }
    fn reactions_into(&self, out: &mut Vec<f64>) {
        self.p.reactions_into(out)
    }
    fn commit(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        assert!(self.events.len() < self.events.capacity(), "event log full");
        self.events.push((allocations_so_far(), true));
        self.p.commit(u, lambda)
    }
    fn adopt_flags(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        self.p.adopt_flags(u, lambda)
    }
    fn energy_increment(
        &mut self,
        u: &[f64],
        lambda: f64,
        dirs: [(&[f64], f64); 2],
    ) -> Result<Option<EnergyIncrement>, SolveError> {
        self.p.energy_increment(u, lambda, dirs)
    }
    fn local_measure(&self) -> Option<(&[f64], f64)> {
        self.p.local_measure()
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

/// Peak-region top displacement of the 25 mm block, as in `tests/solve_lattice.rs`.
const U_PEAK: f64 = 25.0 * 2.62 / 57180.0;

/// Allocations between consecutive residual evaluations of one increment, per increment (the
/// gaps from the second iteration on; the first gap and the increment boundaries excluded).
fn iteration_gaps(events: &[(usize, bool)]) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for inc in events.split(|e| e.1) {
        // the evaluation at the committed state follows a commit: it opens no iteration
        let its: Vec<usize> = inc.iter().skip(1).map(|e| e.0).collect();
        out.push(its.windows(2).skip(1).map(|w| w[1] - w[0]).collect());
    }
    out
}

fn run(
    kind: LuKind,
    single: bool,
    tangent: TangentPolicy,
    arc: bool,
) -> (usize, Vec<Vec<usize>>, RunReport) {
    let mut p = tension_block([3, 3, 3], [25.0; 3], 11, talk_law(None));
    p.solver = FaerLu::new(FaerLuOptions {
        kind,
        ordering: LuOrdering::NestedDissection,
        single,
        ..Default::default()
    });
    p.solver.analyze(p.sys.pattern()).unwrap();
    let mut probe = Probe {
        p,
        events: Vec::with_capacity(10_000),
    };
    let mut st = SolverState::initial(&mut probe).unwrap();
    let conv = Convergence {
        eta_r: 1e-8,
        eta_u: 1e-8,
        ..Default::default()
    };
    let driver = Driver::new(DriverOptions {
        termination: Termination {
            max_increments: 8,
            ..Default::default()
        },
        ..Default::default()
    });
    let (rep, total) = count_allocs(|| {
        if arc {
            let mut s = ArcLength::new(ArcLengthOptions {
                initial: InitialStep::LoadFactor(0.4 * U_PEAK),
                tangent,
                convergence: conv,
                ..Default::default()
            });
            driver.run(&mut probe, &mut s, &mut st, &mut [])
        } else {
            let mut s = DisplacementControl::new(DisplacementControlOptions {
                dlambda: 0.4 * U_PEAK,
                tangent,
                convergence: conv,
                ..Default::default()
            });
            driver.run(&mut probe, &mut s, &mut st, &mut [])
        }
    });
    // the counter counts: the increments' reports (reactions, records) do allocate
    assert!(total > 0, "no allocation counted in the whole run");
    let gaps = iteration_gaps(&probe.events);
    (probe.events.len(), gaps, rep)
}

#[test]
fn newton_iterations_after_the_first_allocate_nothing() {
    let policies = [
        TangentPolicy::Full,
        TangentPolicy::modified(),
        TangentPolicy::krylov(),
    ];
    // (LU kind, single-precision factors, policies): single-precision factors only as the Krylov
    // policy's preconditioner, as the scene allows
    // the cost rule of refactorization needs the multifrontal LU's counts
    let cost = TangentPolicy::Krylov(KrylovOptions {
        refactor: KrylovRefactor::Cost,
        max_iterations: COST_RULE_RESTART,
        ..Default::default()
    });
    let cases: [(LuKind, bool, &[TangentPolicy]); 3] = [
        (LuKind::Multifrontal, false, &policies),
        (LuKind::Simplicial, false, &policies),
        (LuKind::Multifrontal, true, &[TangentPolicy::krylov(), cost]),
    ];
    for (kind, single, tangents) in cases {
        for &tangent in tangents {
            for arc in [false, true] {
                let (events, gaps, rep) = run(kind, single, tangent, arc);
                let what = format!(
                    "{kind:?}{}/{}/{}",
                    if single { " (f32 factors)" } else { "" },
                    tangent.name(),
                    if arc { "arc-length" } else { "displacement" }
                );
                eprintln!(
                    "{what}: {:?}, {} increments, {} iterations, {} factorizations, {} Krylov iterations, {events} events, gaps {gaps:?}",
                    rep.stop,
                    rep.increments,
                    rep.iterations,
                    rep.times.factorizations,
                    rep.times.krylov_iterations
                );
                assert_eq!(rep.stop, StopReason::MaxIncrements, "{what}");
                let counted: usize = gaps.iter().map(|g| g.len()).sum();
                assert!(counted > 0, "{what}: no iteration after the first");
                for (i, g) in gaps.iter().enumerate() {
                    assert!(
                        g.iter().all(|&a| a == 0),
                        "{what}: increment {}: allocations per iteration {g:?}",
                        i + 1
                    );
                }
            }
        }
    }
}
