//! Fill-reducing orderings of the sparse LU (spec §6.6): every ordering and factorization variant
//! solves like the dense LU, the determinant sign agrees with the dense LU, the orderings are valid
//! node-aligned permutations, nested dissection fills less than COLAMD on a lattice tangent, the
//! threaded factorization equals the sequential one, and what a refactorization allocates.

use ldpm::assembly::{Residual, SparsityPattern, System};
use ldpm::boundary::{bottom_face_nodes, fixed_nodes_map};
use ldpm::jacobian::state::scaled_state;
use ldpm::jacobian::{ElementAd, JacobianBackend};
use ldpm::lattice::block_lattice;
use ldpm::linalg::ordering::{dof_ordering, inverse_permutation, node_graph};
use ldpm::linalg::{
    DenseLu, FaerLu, FaerLuOptions, LinearSolveError, LinearSolver, LuKind, LuOrdering,
    relative_residual,
};
use ldpm::material::Elastic;
use ldpm::model::Model;

#[path = "support/alloc.rs"]
mod alloc;
use alloc::count_allocs;

const ORDERINGS: [LuOrdering; 3] = [
    LuOrdering::Colamd,
    LuOrdering::Amd,
    LuOrdering::NestedDissection,
];
const KINDS: [LuKind; 4] = [
    LuKind::Auto,
    LuKind::Simplicial,
    LuKind::Supernodal,
    LuKind::Multifrontal,
];

/// Elastic tangent of a fixed-bottom lattice at a random state (structurally symmetric, rotational
/// DOFs, some DOFs removed by the support), made unsymmetric in value as a damaged tangent is.
fn tangent(cells: [usize; 3]) -> (SparsityPattern, Vec<f64>) {
    let tess = block_lattice(
        cells,
        [
            10.0 * cells[0] as f64,
            10.0 * cells[1] as f64,
            10.0 * cells[2] as f64,
        ],
        0.15,
        4,
    )
    .unwrap();
    let dofs = fixed_nodes_map(tess.n_nodes(), &bottom_face_nodes(&tess.mesh));
    let sys = System::new(
        Model::new(tess, Elastic::new(40_000.0, 0.25).unwrap()).unwrap(),
        dofs,
    )
    .unwrap();
    let u = scaled_state(&sys, 3, 0.5);
    let mut v = vec![0.0; sys.pattern().nnz()];
    let el = ElementAd::default();
    el.jacobian_into(
        &mut el.prepare(&sys).unwrap(),
        &sys,
        &u,
        0.0,
        &sys.model.initial_history(),
        &mut v,
    )
    .unwrap();
    let p = sys.pattern().clone();
    let cols = p.slot_cols();
    let v = v
        .iter()
        .enumerate()
        .map(|(k, &x)| x * (1.0 + 0.1 * ((k + cols[k] as usize) as f64 * 0.7).sin()))
        .collect();
    (p, v)
}

fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
        .collect()
}

fn solve(p: &SparsityPattern, v: &[f64], opts: FaerLuOptions) -> (FaerLu, Vec<f64>) {
    let mut lu = FaerLu::new(opts);
    lu.analyze(p).unwrap();
    lu.factorize(v).unwrap();
    let mut x = rhs(p.n());
    lu.solve_in_place(&mut x).unwrap();
    (lu, x)
}

/// 1-norm condition number of the dense matrix from its explicit inverse (columns solved by the
/// dense LU).
fn condition_1(p: &SparsityPattern, v: &[f64], dense: &mut DenseLu) -> f64 {
    let n = p.n();
    let mut a1 = 0.0f64;
    for j in 0..n {
        a1 = a1.max(
            v[p.col_ptr()[j]..p.col_ptr()[j + 1]]
                .iter()
                .map(|x| x.abs())
                .sum(),
        );
    }
    let mut inv1 = 0.0f64;
    let mut e = vec![0.0; n];
    for j in 0..n {
        e.fill(0.0);
        e[j] = 1.0;
        // columns of A⁻¹ from A x = e_j; their 1-norms give ‖A⁻¹‖₁
        dense.solve_in_place(&mut e).unwrap();
        inv1 = inv1.max(e.iter().map(|x| x.abs()).sum());
    }
    a1 * inv1
}

/// The dense LU's solution of `A x = b` as the reference: the factorized dense LU, the solution,
/// the 1-norm condition estimate of `A` and $\|x\|_\infty$.
fn dense_reference(p: &SparsityPattern, v: &[f64], b: &[f64]) -> (DenseLu, Vec<f64>, f64, f64) {
    let mut dense = DenseLu::new();
    dense.analyze(p).unwrap();
    dense.factorize(v).unwrap();
    let mut xd = b.to_vec();
    dense.solve_in_place(&mut xd).unwrap();
    let kappa = condition_1(p, v, &mut dense);
    let xd_max = xd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (dense, xd, kappa, xd_max)
}

#[test]
fn every_ordering_and_kind_matches_the_dense_lu() {
    let (p, v) = tangent([3, 3, 2]);
    let b = rhs(p.n());
    let (_, xd, kappa, xd_max) = dense_reference(&p, &v, &b);
    // Two backward-stable solves differ by at most ~ κ·ε·(growth, n-dependent constant) relative to
    // ‖x‖; 100·κ·ε leaves room for the constant of a few hundred unknowns.
    let tol = 100.0 * kappa * f64::EPSILON;
    assert!(
        tol < 1e-3,
        "the test tangent is too ill-conditioned: κ₁ = {kappa:e}"
    );
    for ordering in ORDERINGS {
        for kind in KINDS {
            let (_, x) = solve(
                &p,
                &v,
                FaerLuOptions {
                    ordering,
                    kind,
                    ..Default::default()
                },
            );
            let err = x
                .iter()
                .zip(&xd)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / xd_max;
            assert!(
                err < tol,
                "{ordering:?}/{kind:?}: ‖x − x_dense‖∞/‖x‖∞ = {err:e} > {tol:e} (κ₁ = {kappa:e})"
            );
            // backward stability, κ-free: residual at round-off
            let rr = relative_residual(&p, &v, &x, &b);
            assert!(
                rr < 1e-10,
                "{ordering:?}/{kind:?}: relative residual {rr:e}"
            );
        }
    }
}

/// Shifted tangents A − s·I cross eigenvalues, so both determinant signs occur; the simplicial
/// variant (factors kept) reports the dense LU's sign under every ordering.
#[test]
fn determinant_sign_matches_dense_lu_for_every_ordering() {
    let (p, v) = tangent([3, 3, 2]);
    let diag: Vec<usize> = (0..p.n()).map(|i| p.slot(i, i).unwrap()).collect();
    let mean = diag.iter().map(|&k| v[k]).sum::<f64>() / p.n() as f64;
    let mut seen = [false; 2];
    for frac in [0.0, 0.05, 0.2, 0.5, 0.8, 1.1, 1.7, 2.5] {
        let mut a = v.clone();
        for &k in &diag {
            a[k] -= frac * mean;
        }
        let mut dense = DenseLu::new();
        dense.analyze(&p).unwrap();
        if dense.factorize(&a).is_err() {
            continue; // a shift that lands on an eigenvalue
        }
        let (sd, _) = dense.determinant_sign().unwrap();
        seen[(sd < 0) as usize] = true;
        for ordering in ORDERINGS {
            for kind in [LuKind::Simplicial, LuKind::Multifrontal] {
                // restricted pivoting may refuse a shifted (strongly indefinite) matrix; it must
                // then say so (no fallback), never report a wrong sign; the simplicial fallback
                // then reports the dense LU's sign
                for fallback in [None, Some(LuKind::Simplicial)] {
                    let mut lu = FaerLu::new(FaerLuOptions {
                        ordering,
                        kind,
                        fallback,
                        ..Default::default()
                    });
                    lu.analyze(&p).unwrap();
                    match lu.factorize(&a) {
                        Ok(()) => {}
                        Err(LinearSolveError::Unstable { .. })
                            if kind == LuKind::Multifrontal && fallback.is_none() =>
                        {
                            eprintln!("{ordering:?}/{kind:?}: shift {frac}: unstable, refused");
                            continue;
                        }
                        Err(e) => panic!("{ordering:?}/{kind:?}, shift {frac}: {e}"),
                    }
                    let (ss, _) = lu.determinant_sign().unwrap();
                    assert_eq!(
                        ss,
                        sd,
                        "{ordering:?}/{kind:?}, shift {frac}, fallback {fallback:?} (used: {})",
                        lu.used_fallback()
                    );
                }
            }
        }
    }
    assert!(seen[0] && seen[1], "both signs must occur: {seen:?}");
    // the supernodal factors are not exposed by faer: no sign
    let (lu, _) = solve(
        &p,
        &v,
        FaerLuOptions {
            ordering: LuOrdering::NestedDissection,
            kind: LuKind::Supernodal,
            ..Default::default()
        },
    );
    assert_eq!(lu.determinant_sign(), None);
}

/// A failed multifrontal factorization is redone by the partial-pivoting fallback: the solve
/// then matches the dense LU to round-off, the next stable factorization is the multifrontal one
/// again, and without a fallback the error is returned. The matrix: the tangent with the diagonal
/// block of the first eliminated DOFs (whole nodes, enough to cover the first leaf supernode) set
/// to zero: nonsingular through their coupling to the other DOFs (the dense LU factors it), but
/// the leaf's block has no pivot, which only pivoting outside the block finds.
#[test]
fn unstable_multifrontal_falls_back_to_partial_pivoting() {
    let (p, v) = tangent([3, 3, 2]);
    let mut unstable = 0;
    for ordering in ORDERINGS {
        let opts = FaerLuOptions {
            ordering,
            kind: LuKind::Multifrontal,
            ..Default::default()
        };
        let mut bare = FaerLu::new(FaerLuOptions {
            fallback: None,
            ..opts
        });
        bare.analyze(&p).unwrap();
        // the smallest leading block (whole nodes) whose zeroing the multifrontal LU cannot
        // pivot around while the matrix stays nonsingular
        let mut found = None;
        for k in [6, 12, 18, 24, 36, 48] {
            let first: Vec<usize> = bare.column_ordering()[..k].to_vec();
            let mut a = v.clone();
            for &j in &first {
                for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                    if first.contains(&p.row_idx()[s]) {
                        a[s] = 0.0;
                    }
                }
            }
            let mut dense = DenseLu::new();
            dense.analyze(&p).unwrap();
            if dense.factorize(&a).is_err() {
                continue;
            }
            let r = bare.factorize(&a);
            eprintln!("{ordering:?}: zero leading {k}×{k} block: without fallback {r:?}");
            if matches!(
                r,
                Err(LinearSolveError::Unstable { .. } | LinearSolveError::Singular { .. })
            ) {
                found = Some((a, dense.determinant_sign().unwrap().0));
                break;
            }
        }
        let Some((a, sd)) = found else {
            continue;
        };
        unstable += 1;
        for fallback in [LuKind::Auto, LuKind::Simplicial] {
            let mut lu = FaerLu::new(FaerLuOptions {
                fallback: Some(fallback),
                ..opts
            });
            lu.analyze(&p).unwrap();
            lu.factorize(&a).unwrap();
            assert!(lu.used_fallback() && lu.fallbacks() == 1);
            // the simplicial fallback keeps the determinant sign, faer's COLAMD LU has none
            match fallback {
                LuKind::Simplicial => assert_eq!(lu.determinant_sign().unwrap().0, sd),
                _ => assert_eq!(lu.determinant_sign(), None),
            }
            let b = rhs(p.n());
            let mut x = b.clone();
            lu.solve_in_place(&mut x).unwrap();
            // partial pivoting is backward stable: residual at round-off
            let rr = relative_residual(&p, &a, &x, &b);
            assert!(rr < 1e-10, "{ordering:?}/{fallback:?}: {rr:e}");
            // back to the multifrontal LU on a matrix it factors stably
            lu.factorize(&v).unwrap();
            assert!(!lu.used_fallback(), "{ordering:?}: still on the fallback");
            let mut y = b.clone();
            lu.solve_in_place(&mut y).unwrap();
            let rr = relative_residual(&p, &v, &y, &b);
            assert!(rr < 1e-10, "{ordering:?}: {rr:e}");
        }
    }
    assert!(
        unstable > 0,
        "no ordering made the multifrontal LU unstable"
    );
}

#[test]
fn orderings_are_node_aligned_permutations() {
    let (p, _) = tangent([3, 3, 3]);
    let g = node_graph(p.n(), p.col_ptr(), p.row_idx());
    // every block is one node's free DOFs: at most 6, and whole nodes for the interior (the
    // fixed-bottom nodes have no free DOF at all)
    assert!(g.n_blocks() < p.n());
    for b in 0..g.n_blocks() {
        let len = g.block_ptr[b + 1] - g.block_ptr[b];
        assert!((1..=6).contains(&len), "block {b} has {len} DOFs");
    }
    let six = (0..g.n_blocks())
        .filter(|&b| g.block_ptr[b + 1] - g.block_ptr[b] == 6)
        .count();
    assert_eq!(six, g.n_blocks(), "every free node keeps its 6 DOFs here");
    for ordering in [LuOrdering::Amd, LuOrdering::NestedDissection] {
        let fwd = dof_ordering(ordering, p.n(), p.col_ptr(), p.row_idx())
            .unwrap()
            .unwrap();
        assert_eq!(fwd.len(), p.n());
        inverse_permutation(&fwd).unwrap();
        // blocks stay contiguous and in their internal order
        for b in 0..g.n_blocks() {
            let first = g.block_ptr[b];
            let pos = fwd.iter().position(|&d| d == first).unwrap();
            for (k, d) in (first..g.block_ptr[b + 1]).enumerate() {
                assert_eq!(fwd[pos + k], d, "{ordering:?}: block {b} split");
            }
        }
        // the solver reports the ordering it used
        let mut lu = FaerLu::new(FaerLuOptions {
            ordering,
            ..Default::default()
        });
        lu.analyze(&p).unwrap();
        assert_eq!(lu.column_ordering(), &fwd[..]);
    }
    assert!(
        dof_ordering(LuOrdering::Colamd, p.n(), p.col_ptr(), p.row_idx())
            .unwrap()
            .is_none()
    );
    assert!(inverse_permutation(&[0, 2, 2]).is_err());
    assert!(inverse_permutation(&[0, 3, 1]).is_err());
}

/// Measured facts on a 6×6×5-cell lattice (about 1,100 free DOFs). The symmetric-structure fill
/// under nested dissection (what an LU with diagonal pivots on $QAQ^\top$ has) is below the actual
/// fill of the pivoted COLAMD LU. faer's LU pivots by largest magnitude, which leaves the symmetric
/// structure: its actual fill under AMD or nested dissection exceeds COLAMD's on this tangent
/// (printed, not asserted: that is the reason the faster ordering needs a factorization with
/// restricted pivoting, see the module docs of `linalg::ordering`). Every actual fill is within
/// the George–Ng bound.
#[test]
fn nested_dissection_symmetric_fill_is_below_colamd() {
    let (p, v) = tangent([6, 6, 5]);
    let mut actual = Vec::new();
    let mut symmetric = Vec::new();
    for ordering in ORDERINGS {
        let (lu, _) = solve(
            &p,
            &v,
            FaerLuOptions {
                ordering,
                kind: LuKind::Simplicial,
                ..Default::default()
            },
        );
        let nnz = lu.factor_nnz().unwrap() as f64;
        let bound = lu.factor_bound().unwrap();
        let sym = lu.symmetric_factor_counts().unwrap();
        // the AᵀA Cholesky bound contains L and Uᵀ (George–Ng)
        assert!(
            nnz <= bound.nnz_lu,
            "{ordering:?}: {nnz} > {}",
            bound.nnz_lu
        );
        let a = p.nnz() as f64;
        eprintln!(
            "{ordering:?}: pivoted nnz(L+U)/nnz(A) = {:.2}, AᵀA bound {:.2}, symmetric structure {:.2} ({:.3e} flops)",
            nnz / a,
            bound.nnz_lu / a,
            sym.nnz_lu / a,
            sym.flops
        );
        actual.push(nnz);
        symmetric.push(sym.nnz_lu);
        // the multifrontal LU stores the symmetric structure (the postorder does not change the
        // fill) plus the explicit zeros of relaxed supernodes: at most half of a merged block of
        // ≤ 16 columns, 5 % of a larger one, so never more than twice the structure
        let mut mf = FaerLu::new(FaerLuOptions {
            ordering,
            kind: LuKind::Multifrontal,
            ..Default::default()
        });
        mf.analyze(&p).unwrap();
        let c = mf.multifrontal_counts().unwrap();
        assert!(
            c.nnz_lu >= sym.nnz_lu && c.nnz_lu <= 2.0 * sym.nnz_lu,
            "{ordering:?}: stored {} vs structure {}",
            c.nnz_lu,
            sym.nnz_lu
        );
        eprintln!(
            "{ordering:?}: multifrontal stores {:.2}·nnz(A), {:.3e} flops",
            c.nnz_lu / a,
            c.flops
        );
    }
    assert!(
        symmetric[2] <= actual[0],
        "nested dissection symmetric fill {} > COLAMD pivoted fill {}",
        symmetric[2],
        actual[0]
    );
}

#[test]
fn threaded_factorization_matches_sequential() {
    let (p, v) = tangent([5, 5, 4]);
    let mut dense = DenseLu::new();
    dense.analyze(&p).unwrap();
    dense.factorize(&v).unwrap();
    let kappa = condition_1(&p, &v, &mut dense);
    for ordering in ORDERINGS {
        let opts = FaerLuOptions {
            ordering,
            kind: LuKind::Supernodal,
            ..Default::default()
        };
        let (_, x1) = solve(&p, &v, opts);
        let (_, x2) = solve(&p, &v, FaerLuOptions { threads: 2, ..opts });
        let diff = x1
            .iter()
            .zip(&x2)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let xmax = x1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        eprintln!(
            "{ordering:?}: 1 vs 2 threads, max |Δx|/‖x‖∞ = {:e} (κ₁ = {kappa:e})",
            diff / xmax
        );
        // Not bitwise in general: with threads faer's supernodal LU may sum the updates into a
        // supernode in another order. Both solves are backward stable with the same pivots, so
        // they differ by round-off amplified by at most κ: 100·κ·ε as in the dense comparison.
        assert!(
            diff / xmax < 100.0 * kappa * f64::EPSILON,
            "{ordering:?}: 1 and 2 threads differ by {:e}",
            diff / xmax
        );
        // the multifrontal LU: fronts in a fixed order, faer's dense kernels split over output
        // blocks only, so the factors and the solution are bitwise equal
        let mfo = FaerLuOptions {
            kind: LuKind::Multifrontal,
            ..opts
        };
        let (_, y1) = solve(&p, &v, mfo);
        let (_, y2) = solve(&p, &v, FaerLuOptions { threads: 2, ..mfo });
        assert_eq!(y1, y2, "{ordering:?}: multifrontal, 1 and 2 threads differ");
    }
}

#[test]
fn refactorization_allocations() {
    let (p, v) = tangent([4, 3, 3]);
    let v2: Vec<f64> = v.iter().map(|x| 2.5 * x).collect();
    for ordering in ORDERINGS {
        // simplicial: nothing at all after the first factorization (same fill)
        let mut lu = FaerLu::new(FaerLuOptions {
            ordering,
            kind: LuKind::Simplicial,
            ..Default::default()
        });
        lu.analyze(&p).unwrap();
        lu.factorize(&v).unwrap();
        let (r, n) = count_allocs(|| lu.factorize(&v2));
        r.unwrap();
        assert_eq!(
            n, 0,
            "{ordering:?}: simplicial refactorization allocated {n} times"
        );
        let mut x = rhs(p.n());
        let (r, n) = count_allocs(|| lu.solve_in_place(&mut x));
        r.unwrap();
        assert_eq!(n, 0, "{ordering:?}: solve allocated {n} times");
        // supernodal: faer's numeric LU builds per-supernode work lists on each call; reported
        let mut sn = FaerLu::new(FaerLuOptions {
            ordering,
            kind: LuKind::Supernodal,
            ..Default::default()
        });
        sn.analyze(&p).unwrap();
        sn.factorize(&v).unwrap();
        let (r, n) = count_allocs(|| sn.factorize(&v2));
        r.unwrap();
        eprintln!("{ordering:?}: supernodal refactorization: {n} allocations");
    }
}

/// Single-precision multifrontal factors (`FaerLuOptions::single`, the `factor_precision =
/// "single"` preconditioner): the solve agrees with the dense double-precision LU to
/// single-precision accuracy, the determinant sign is the dense LU's, and, used as the
/// preconditioner of GMRES on the double-precision matrix, it gives the solution to
/// double-precision round-off.
#[test]
fn single_precision_factors_precondition_to_double_precision() {
    let (p, v) = tangent([3, 3, 2]);
    let n = p.n();
    let b = rhs(n);
    let (dense, xd, kappa, xd_max) = dense_reference(&p, &v, &b);
    let (mut lu, x) = solve(
        &p,
        &v,
        FaerLuOptions {
            ordering: LuOrdering::NestedDissection,
            kind: LuKind::Multifrontal,
            single: true,
            fallback: None,
            ..Default::default()
        },
    );
    assert!(!lu.used_fallback());
    let err = x
        .iter()
        .zip(&xd)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / xd_max;
    // A backward-stable solve in single precision: forward error up to ~κ·ε₃₂ (times a small
    // growth constant); 100·κ·ε₃₂ as in the double-precision test. It must also be far from
    // double-precision accuracy (the factors really are single): above 1e3·ε₆₄.
    let tol = 100.0 * kappa * f32::EPSILON as f64;
    assert!(
        err < tol && err > 1e3 * f64::EPSILON,
        "‖x − x_dense‖∞/‖x‖∞ = {err:e}, bound {tol:e} (κ₁ = {kappa:e})"
    );
    // the sign of det A (the pivot count depends on the pivot order, the sign does not)
    let (sd, _) = dense.determinant_sign().unwrap();
    assert_eq!(lu.determinant_sign().map(|d| d.0), Some(sd));
    // GMRES on A (double) right-preconditioned by the single factors
    struct Op<'a>(&'a SparsityPattern, &'a [f64], &'a mut FaerLu);
    impl ldpm::linalg::KrylovOperator for Op<'_> {
        type Error = LinearSolveError;
        fn apply(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), LinearSolveError> {
            self.0.mul_vec(self.1, x, y);
            Ok(())
        }
        fn precondition(&mut self, x: &mut [f64]) -> Result<(), LinearSolveError> {
            self.2.solve_in_place(x)
        }
    }
    let mut g = ldpm::linalg::Gmres::default();
    g.resize(n, 20);
    let mut xg = vec![0.0; n];
    let rep = g
        .solve(
            &mut Op(&p, &v, &mut lu),
            &b,
            &mut xg,
            &ldpm::linalg::GmresOptions {
                restart: 20,
                max_iterations: 20,
                tolerance: 1e-13,
            },
        )
        .unwrap();
    let rr = relative_residual(&p, &v, &xg, &b);
    // each iteration gains about log10(1/(κ·ε₃₂)) digits: a handful reach 1e-13
    assert!(rep.converged && rep.iterations <= 8, "{rep:?}");
    assert!(rr < 1e-12, "relative residual {rr:e}");
}

#[test]
fn two_thread_solve_and_product_match_one_thread_bitwise() {
    // 10 × 10 × 8 cells: large enough for the two-subtree split of the solve (panels above
    // `SPLIT_MIN_ENTRIES`), which the test asserts so that it cannot pass on one thread only
    let (p, v) = tangent([10, 10, 8]);
    for single in [false, true] {
        let opts = FaerLuOptions {
            ordering: LuOrdering::NestedDissection,
            kind: LuKind::Multifrontal,
            single,
            ..Default::default()
        };
        let (mut lu1, x1) = solve(&p, &v, opts);
        let (mut lu2, x2) = solve(&p, &v, FaerLuOptions { threads: 2, ..opts });
        assert!(!lu1.solve_on_two_threads());
        assert!(
            lu2.solve_on_two_threads(),
            "single = {single}: the supernodal tree did not split"
        );
        // the split replays the second subtree's updates in the one-thread order: equal bits
        assert_eq!(x1, x2, "single = {single}: 1 and 2 threads differ");
        // again with the log and the buffers reused, on another right-hand side
        let b: Vec<f64> = (0..p.n()).map(|i| (i as f64 * 0.37).cos()).collect();
        let (mut y1, mut y2) = (b.clone(), b);
        lu1.solve_in_place(&mut y1).unwrap();
        lu2.solve_in_place(&mut y2).unwrap();
        assert_eq!(
            y1, y2,
            "single = {single}: second solve, 1 and 2 threads differ"
        );
    }
    // the tangent product by rows (the Krylov policy's, with threads) against the CSC product
    let rows = p.row_slots();
    let x: Vec<f64> = (0..p.n()).map(|i| (i as f64 * 0.11).sin()).collect();
    let (mut y1, mut y2) = (vec![0.0; p.n()], vec![f64::NAN; p.n()]);
    p.mul_vec(&v, &x, &mut y1);
    rows.mul_vec_par(&v, &x, &mut y2);
    assert_eq!(y1, y2, "row-parallel product differs from the CSC product");
}

#[test]
fn nested_dissection_is_the_same_when_orderings_run_at_once() {
    // METIS keeps its random generator in process-wide state: orderings computed on several
    // threads at once must still be the one computed alone (the run's reproducibility, and
    // every comparison in this file, rest on it)
    let (p, _) = tangent([8, 8, 6]);
    let alone = dof_ordering(
        LuOrdering::NestedDissection,
        p.n(),
        p.col_ptr(),
        p.row_idx(),
    )
    .unwrap()
    .unwrap();
    let p = &p;
    let at_once: Vec<Vec<usize>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(move || {
                    (0..6)
                        .map(|_| {
                            dof_ordering(
                                LuOrdering::NestedDissection,
                                p.n(),
                                p.col_ptr(),
                                p.row_idx(),
                            )
                            .unwrap()
                            .unwrap()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    for (k, fwd) in at_once.iter().enumerate() {
        assert_eq!(fwd, &alone, "ordering {k} computed beside others differs");
    }
}

#[test]
fn front_with_one_row_below_its_block_matches_on_two_threads() {
    // Two dense 600 × 600 blocks coupled only through one last unknown (an arrow): the ordering
    // eliminates the arrow last, so one block is a supernode of 600 columns with exactly one row
    // below it — the front whose triangular solves have a single right-hand side. On threads,
    // faer's matrix–vector product splits such a solve's inner sums (module docs of
    // `ldpm::linalg::multifrontal`, *Threads*); the front must stay on one thread for the bits
    // to agree. (With that front on two threads this test fails: measured.)
    const B: usize = 600;
    let n = 2 * B + 1;
    let hash = |i: usize, j: usize| ((i * 7919 + j * 104_729) % 1_000) as f64 / 500.0 - 1.0;
    let mut col_ptr = vec![0usize];
    let (mut row_idx, mut vals) = (Vec::new(), Vec::new());
    for j in 0..n {
        if j < 2 * B {
            let b0 = (j / B) * B;
            for i in b0..b0 + B {
                row_idx.push(i);
                vals.push(if i == j { 2.0 * B as f64 } else { hash(i, j) });
            }
            row_idx.push(2 * B);
            vals.push(hash(j, n));
        } else {
            for i in 0..n {
                row_idx.push(i);
                // the block rows' couplings as large as the blocks' diagonals: U12 (the solve
                // with one right-hand side) then weighs in every entry of the solution
                vals.push(if i == j {
                    4.0 * B as f64
                } else {
                    B as f64 * hash(n, i)
                });
            }
        }
        col_ptr.push(row_idx.len());
    }
    let p = SparsityPattern::new(n, col_ptr, row_idx).unwrap();
    for ordering in [LuOrdering::Amd, LuOrdering::NestedDissection] {
        let opts = FaerLuOptions {
            ordering,
            kind: LuKind::Multifrontal,
            ..Default::default()
        };
        let (lu1, x1) = solve(&p, &vals, opts);
        let (_, x2) = solve(&p, &vals, FaerLuOptions { threads: 2, ..opts });
        assert!(
            !lu1.used_fallback(),
            "{ordering:?}: the multifrontal LU was not used"
        );
        let rr = relative_residual(&p, &vals, &x1, &rhs(n));
        assert!(rr < 1e-13, "{ordering:?}: relative residual {rr:e}");
        let differ = x1.iter().zip(&x2).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ, 0,
            "{ordering:?}: 1 and 2 threads differ in {differ} of {n} entries"
        );
    }
}
