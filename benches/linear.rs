//! Sparse LU of element-AD tangents (spec §6.6): symbolic analysis, numeric factorization with and
//! without symbolic reuse, and one solve, on lattices of ~1k/4k/10k nodes (benches/common/mod.rs).
//! Run: `cargo bench --bench linear`.

use divan::{Bencher, black_box};
use ldpm::assembly::Residual;
use ldpm::jacobian::{ElementAd, ElementMode, JacobianBackend};
use ldpm::linalg::{FaerLu, FaerLuOptions, LinearSolver};

mod common;
use common::{SIZES, case};

fn main() {
    divan::main();
}

fn tangent(cells: usize) -> (&'static ldpm::assembly::SparsityPattern, Vec<f64>) {
    let c = case(cells);
    let el = ElementAd {
        mode: ElementMode::Law,
    };
    let mut v = vec![0.0; c.sys.pattern().nnz()];
    el.jacobian_into(
        &mut el.prepare(&c.sys).unwrap(),
        &c.sys,
        &c.u,
        0.0,
        &c.hist,
        &mut v,
    )
    .unwrap();
    (c.sys.pattern(), v)
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn symbolic(b: Bencher, cells: usize) {
    let (p, _) = tangent(cells);
    b.bench_local(|| {
        let mut lu = FaerLu::new(FaerLuOptions::default());
        lu.analyze(black_box(p)).unwrap();
        lu
    });
}

fn numeric(b: Bencher, cells: usize, reuse_symbolic: bool) {
    let (p, v) = tangent(cells);
    let mut lu = FaerLu::new(FaerLuOptions {
        reuse_symbolic,
        check_singular: false,
        ..Default::default()
    });
    lu.analyze(p).unwrap();
    lu.factorize(&v).unwrap();
    b.bench_local(|| lu.factorize(black_box(&v)).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn numeric_reused_symbolic(b: Bencher, cells: usize) {
    numeric(b, cells, true);
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn numeric_symbolic_redone(b: Bencher, cells: usize) {
    numeric(b, cells, false);
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn numeric_with_singularity_probe(b: Bencher, cells: usize) {
    let (p, v) = tangent(cells);
    let mut lu = FaerLu::new(FaerLuOptions::default());
    lu.analyze(p).unwrap();
    b.bench_local(|| lu.factorize(black_box(&v)).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn solve(b: Bencher, cells: usize) {
    let (p, v) = tangent(cells);
    let mut lu = FaerLu::new(FaerLuOptions::default());
    lu.analyze(p).unwrap();
    lu.factorize(&v).unwrap();
    let rhs: Vec<f64> = (0..p.n()).map(|i| 1.0 + (i % 7) as f64).collect();
    let mut x = rhs.clone();
    b.bench_local(|| {
        x.copy_from_slice(&rhs);
        lu.solve_in_place(black_box(&mut x)).unwrap()
    });
}
