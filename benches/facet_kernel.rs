//! Facet and tet kernels in f64 versus static dual numbers (the cost of exact derivatives).
//! Run: `cargo bench --bench facet_kernel`.

use divan::black_box;
use ldpm::kinematics::{FacetKin, facet_forces, facet_strain};
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, FacetLaw, FacetStrain};
use ldpm::model::Model;
use ldpm::scalar::{Scalar, zero};
use num_dual::DualSVec64;

fn main() {
    divan::main();
}

fn setup() -> Model<Elastic> {
    Model::new(
        block_lattice([2, 2, 2], [20.0; 3], 0.2, 1).unwrap(),
        Elastic::new(40_000.0, 0.25).unwrap(),
    )
    .unwrap()
}

#[inline(always)]
fn facet_kernel<T: Scalar>(f: &FacetKin, law: &Elastic, q: &[T; 12]) -> ([T; 6], [T; 6]) {
    let qi = [q[0], q[1], q[2], q[3], q[4], q[5]];
    let qj = [q[6], q[7], q[8], q[9], q[10], q[11]];
    let e = facet_strain(f, &qi, &qj);
    let s = law.stress(
        &(),
        &FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
            v: zero(),
        },
        &(),
    );
    facet_forces(f, &s)
}

/// One facet: strain, elastic stress, forces.
#[divan::bench]
fn facet_f64(b: divan::Bencher) {
    let m = setup();
    let f = m.kin[5];
    let q: [f64; 12] = std::array::from_fn(|k| 1e-4 * k as f64);
    b.bench(|| facet_kernel(black_box(&f), &m.law, black_box(&q)));
}

/// One facet with 12 derivative directions (its full 12×12 stiffness in one pass).
#[divan::bench]
fn facet_dual12(b: divan::Bencher) {
    let m = setup();
    let f = m.kin[5];
    let q: [DualSVec64<12>; 12] =
        std::array::from_fn(|k| DualSVec64::from_re(1e-4 * k as f64).derivative(k));
    b.bench(|| facet_kernel(black_box(&f), &m.law, black_box(&q)));
}

/// One tet (12 facets) in f64.
#[divan::bench]
fn tet_f64(b: divan::Bencher) {
    let m = setup();
    let h = m.initial_history();
    let q: [f64; 24] = std::array::from_fn(|k| 1e-4 * k as f64);
    let mut out = [0.0; 24];
    b.bench_local(|| m.tet_forces(black_box(3), black_box(&q), &h, &mut out));
}

/// One tet with 24 derivative directions (the element tangent in one pass).
#[divan::bench]
fn tet_dual24(b: divan::Bencher) {
    let m = setup();
    let h = m.initial_history();
    let q: [DualSVec64<24>; 24] =
        std::array::from_fn(|k| DualSVec64::from_re(1e-4 * k as f64).derivative(k));
    let mut out = [DualSVec64::<24>::from_re(0.0); 24];
    b.bench_local(|| m.tet_forces(black_box(3), black_box(&q), &h, &mut out));
}
