//! Restarted flexible GMRES (`linalg::gmres`): solves like the dense LU, one iteration with the
//! exact preconditioner, restarts, the iteration cap reported as non-convergence, $b=0$, and no
//! allocation in a solve.

#[path = "support/alloc.rs"]
mod alloc;

use alloc::count_allocs;
use ldpm::assembly::SparsityPattern;
use ldpm::linalg::{DenseLu, Gmres, GmresOptions, KrylovOperator, LinearSolveError, LinearSolver};

/// A non-symmetric, diagonally weighted test matrix: $a_{ii}=4+i/n$, off-diagonal entries in
/// $[-1,1]$ on a band of half-width 3 plus one far coupling per column (pseudo-random).
fn matrix(n: usize) -> (SparsityPattern, Vec<f64>) {
    let mut a = vec![vec![0.0; n]; n];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = 4.0 + i as f64 / n as f64;
        for d in 1..=3usize {
            if i + d < n {
                row[i + d] = (((i * 31 + d * 17) % 97) as f64 / 48.5) - 1.0;
            }
            if i >= d {
                row[i - d] = (((i * 13 + d * 7) % 89) as f64 / 44.5) - 1.0;
            }
        }
        row[(i * 37 + 11) % n] += 0.5;
    }
    SparsityPattern::from_dense(&a).unwrap()
}

/// $A$ with the preconditioner $M^{-1}$ = the dense LU of `m` (or the identity).
struct Op<'a> {
    p: &'a SparsityPattern,
    v: &'a [f64],
    m: Option<DenseLu>,
}

impl KrylovOperator for Op<'_> {
    type Error = LinearSolveError;
    fn apply(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), LinearSolveError> {
        self.p.mul_vec(self.v, x, y);
        Ok(())
    }
    fn precondition(&mut self, v: &mut [f64]) -> Result<(), LinearSolveError> {
        match &mut self.m {
            Some(lu) => lu.solve_in_place(v),
            None => Ok(()),
        }
    }
}

fn lu(p: &SparsityPattern, v: &[f64]) -> DenseLu {
    let mut d = DenseLu::new();
    d.analyze(p).unwrap();
    d.factorize(v).unwrap();
    d
}

fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
        .collect()
}

fn rel_residual(p: &SparsityPattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
    ldpm::linalg::relative_residual(p, v, x, b)
}

#[test]
fn unpreconditioned_with_restarts_matches_the_dense_lu() {
    let n = 80;
    let (p, v) = matrix(n);
    let b = rhs(n);
    let mut xd = b.clone();
    lu(&p, &v).solve_in_place(&mut xd).unwrap();
    for restart in [5, 20, 80] {
        let mut g = Gmres::default();
        g.resize(n, restart);
        let mut x = vec![0.0; n];
        let opts = GmresOptions {
            restart,
            max_iterations: 2000,
            tolerance: 1e-12,
        };
        let rep = g
            .solve(
                &mut Op {
                    p: &p,
                    v: &v,
                    m: None,
                },
                &b,
                &mut x,
                &opts,
            )
            .unwrap();
        assert!(rep.converged, "restart {restart}: {rep:?}");
        // the estimate is the true residual (flexible GMRES, right preconditioning) up to
        // round-off accumulated over the restarts
        let rr = rel_residual(&p, &v, &x, &b);
        assert!(rr <= 1e-11, "restart {restart}: true residual {rr:e}");
        // κ of this diagonally weighted matrix is O(10): 1e-12 residual gives ~1e-10 in x
        let err = x
            .iter()
            .zip(&xd)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(err <= 1e-9, "restart {restart}: ‖x − x_dense‖∞ = {err:e}");
        eprintln!("restart {restart}: {} iterations", rep.iterations);
    }
}

#[test]
fn exact_preconditioner_converges_in_one_iteration_and_a_nearby_one_in_a_few() {
    let n = 60;
    let (p, v) = matrix(n);
    let b = rhs(n);
    let mut g = Gmres::default();
    g.resize(n, 10);
    let opts = GmresOptions {
        restart: 10,
        max_iterations: 10,
        tolerance: 1e-10,
    };
    let mut x = vec![0.0; n];
    let rep = g
        .solve(
            &mut Op {
                p: &p,
                v: &v,
                m: Some(lu(&p, &v)),
            },
            &b,
            &mut x,
            &opts,
        )
        .unwrap();
    assert!(rep.converged && rep.iterations == 1, "{rep:?}");
    // A lagged factorization: M = A with two columns changed (a rank-2 update of A M⁻¹ − I),
    // which GMRES resolves in rank + 1 = 3 iterations in exact arithmetic.
    let mut w = v.clone();
    for j in [5usize, 40] {
        for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            w[k] *= 1.3;
        }
    }
    let mut x = vec![0.0; n];
    let rep = g
        .solve(
            &mut Op {
                p: &p,
                v: &v,
                m: Some(lu(&p, &w)),
            },
            &b,
            &mut x,
            &opts,
        )
        .unwrap();
    assert!(rep.converged && rep.iterations <= 3, "{rep:?}");
    assert!(rel_residual(&p, &v, &x, &b) <= 1e-9);
}

#[test]
fn the_cap_is_reported_and_zero_rhs_gives_zero() {
    let n = 80;
    let (p, v) = matrix(n);
    let b = rhs(n);
    let mut g = Gmres::default();
    g.resize(n, 4);
    let opts = GmresOptions {
        restart: 4,
        max_iterations: 6,
        tolerance: 1e-14,
    };
    let mut x = vec![0.0; n];
    let rep = g
        .solve(
            &mut Op {
                p: &p,
                v: &v,
                m: None,
            },
            &b,
            &mut x,
            &opts,
        )
        .unwrap();
    assert!(!rep.converged && rep.iterations == 6, "{rep:?}");
    // the last iterate is still an improvement over x = 0
    assert!(rep.relative_residual < 1.0);
    let rr = rel_residual(&p, &v, &x, &b);
    assert!(
        rr < 1.0 && (rr - rep.relative_residual).abs() < 1e-8,
        "{rr} vs {rep:?}"
    );
    let mut x = vec![1.0; n];
    let rep = g
        .solve(
            &mut Op {
                p: &p,
                v: &v,
                m: None,
            },
            &vec![0.0; n],
            &mut x,
            &opts,
        )
        .unwrap();
    assert!(rep.converged && rep.iterations == 0 && x.iter().all(|&v| v == 0.0));
}

#[test]
fn a_solve_allocates_nothing_after_resize() {
    let n = 80;
    let (p, v) = matrix(n);
    let b = rhs(n);
    let mut g = Gmres::default();
    g.resize(n, 8);
    let mut op = Op {
        p: &p,
        v: &v,
        m: Some(lu(&p, &v[..].iter().map(|x| x * 1.01).collect::<Vec<_>>())),
    };
    let mut x = vec![0.0; n];
    let opts = GmresOptions {
        restart: 8,
        max_iterations: 40,
        tolerance: 1e-12,
    };
    let (rep, allocs) = count_allocs(|| g.solve(&mut op, &b, &mut x, &opts).unwrap());
    assert!(rep.converged);
    assert_eq!(allocs, 0);
}
