//! Time per Jacobian for each backend, next to one f64 residual evaluation (spec §6), on lattices of
//! ~1k/4k/10k nodes (arg = cells per side; see benches/common.rs). `fd` and `ad` are benched per
//! pass (one f64 residual, one 8-direction dual residual): a full Jacobian costs (n+1) resp.
//! ⌈n/8⌉ of them. Counts (colors, passes) are printed by `examples/jacobian_speed.rs`.
//! Run: `cargo bench --bench jacobian`.

use divan::{Bencher, black_box};
use ldpm::assembly::Residual;
use ldpm::jacobian::{
    ColoredAd, ColoringOptions, ElementAd, ElementMode, JacobianBackend, Order, Scheme,
};
use num_dual::DualSVec64;

mod common;
use common::{SIZES, case};

fn main() {
    divan::main();
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn residual_f64(b: Bencher, cells: usize) {
    let c = case(cells);
    let mut s = c.sys.scratch::<f64>();
    let mut r = vec![0.0; c.sys.n_unknowns()];
    b.bench_local(|| {
        c.sys
            .residual_into(black_box(&c.u), 0.0, &c.hist, &mut s, &mut r)
    });
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn ad_one_pass_k8(b: Bencher, cells: usize) {
    let c = case(cells);
    let n = c.sys.n_unknowns();
    let mut u: Vec<DualSVec64<8>> = c.u.iter().map(|&x| DualSVec64::from_re(x)).collect();
    for k in 0..8 {
        u[n / 2 + k] = u[n / 2 + k].derivative(k);
    }
    let mut s = c.sys.scratch::<DualSVec64<8>>();
    let mut r = vec![DualSVec64::<8>::from_re(0.0); n];
    b.bench_local(|| {
        c.sys.residual_into(
            black_box(&u),
            DualSVec64::from_re(0.0),
            &c.hist,
            &mut s,
            &mut r,
        )
    });
}

fn bench_backend<B: JacobianBackend<ldpm::assembly::System<common::Law>>>(
    b: Bencher,
    cells: usize,
    backend: B,
) {
    let c = case(cells);
    let mut prep = backend.prepare(&c.sys).unwrap();
    let mut v = vec![0.0; c.sys.pattern().nnz()];
    b.bench_local(|| {
        backend
            .jacobian_into(&mut prep, &c.sys, black_box(&c.u), 0.0, &c.hist, &mut v)
            .unwrap()
    });
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn element_ad_law(b: Bencher, cells: usize) {
    bench_backend(
        b,
        cells,
        ElementAd {
            mode: ElementMode::Law,
        },
    );
}

#[divan::bench(args = SIZES, sample_count = 3)]
fn element_ad_tet(b: Bencher, cells: usize) {
    bench_backend(
        b,
        cells,
        ElementAd {
            mode: ElementMode::Tet,
        },
    );
}

#[divan::bench(args = SIZES, sample_count = 2)]
fn colored_ad_k16_largest_first(b: Bencher, cells: usize) {
    bench_backend(
        b,
        cells,
        ColoredAd::<16> {
            coloring: ColoringOptions::default(),
        },
    );
}

#[divan::bench(args = SIZES, sample_count = 2)]
fn colored_ad_k16_blocks_dsatur_tabu(b: Bencher, cells: usize) {
    let coloring = ColoringOptions {
        scheme: Scheme::Blocks,
        order: Order::Dsatur,
        recolor_passes: 0,
        tabu_iterations: 200_000,
    };
    bench_backend(b, cells, ColoredAd::<16> { coloring });
}

#[divan::bench(args = SIZES, sample_count = 2)]
fn colored_ad_k8_largest_first(b: Bencher, cells: usize) {
    bench_backend(
        b,
        cells,
        ColoredAd::<8> {
            coloring: ColoringOptions::default(),
        },
    );
}

#[divan::bench(args = SIZES, sample_count = 2)]
fn colored_ad_k8_blocks_dsatur_tabu(b: Bencher, cells: usize) {
    bench_backend(
        b,
        cells,
        ColoredAd::<8> {
            coloring: ColoringOptions::best(),
        },
    );
}
