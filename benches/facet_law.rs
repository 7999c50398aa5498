//! Stress evaluations per second of every law and effect combination, in f64, `DualSVec64<3>`
//! (derivatives with respect to the three facet strains) and `DualSVec64<12>` (with respect to the 12
//! DOFs of a facet's two nodes, the element-AD case).
//!
//! Each iteration evaluates `stress` on 1024 prepared states — random reachable histories (20
//! committed increments per leg of a random path) and random strains spanning the elastic range,
//! transition zones, softening and compressive yield — so the figure averages over branches. The
//! throughput column (items/s) is evaluations per second.
//!
//! Run: `cargo bench --bench facet_law`.

use divan::counter::ItemsCount;
use ldpm::material::{
    Cusatis2011, CusatisParams, Elastic, FacetGeom, FacetLaw, FacetStrain, Off, On, TalkLaw,
    TalkOptions, TalkParams, Toggle,
};
use num_dual::{Derivative, DualSVec64};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 1024;

fn main() {
    divan::main();
}

trait Make: FacetLaw + Sized + 'static {
    fn make() -> Self;
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> Make for TalkLaw<Fr, Co, Fc> {
    fn make() -> Self {
        TalkLaw::new(
            TalkParams::builtin("three_point_bending").unwrap(),
            TalkOptions::default(),
        )
        .unwrap()
    }
}

impl<Fr: Toggle, Co: Toggle, Fc: Toggle> Make for Cusatis2011<Fr, Co, Fc> {
    fn make() -> Self {
        Cusatis2011::new(CusatisParams::builtin("chrono_benchmark").unwrap()).unwrap()
    }
}

impl Make for Elastic {
    fn make() -> Self {
        Elastic::new(57180.0, 0.25).unwrap()
    }
}

fn comp(rng: &mut ChaCha8Rng) -> f64 {
    let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
    s * 10f64.powf(rng.random_range(-5.5..-2.5))
}

fn strain(rng: &mut ChaCha8Rng) -> FacetStrain<f64> {
    FacetStrain {
        n: comp(rng),
        m: comp(rng),
        l: comp(rng),
        v: comp(rng) / 3.0,
    }
}

struct States<L: FacetLaw> {
    law: L,
    consts: L::Consts,
    strains: Vec<FacetStrain<f64>>,
    hist: Vec<L::History>,
}

fn states<L: Make>() -> States<L> {
    let law = L::make();
    let consts = law
        .prepare(&FacetGeom {
            length: 6.0,
            area: 10.0,
            diameters: [4.0, 5.0],
        })
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut strains, mut hist) = (Vec::with_capacity(N), Vec::with_capacity(N));
    for _ in 0..N {
        let mut h = law.initial_history(&consts);
        let mut prev = FacetStrain::default();
        for _ in 0..rng.random_range(0..3) {
            let p = strain(&mut rng);
            for k in 1..=20 {
                let t = k as f64 / 20.0;
                let e = FacetStrain {
                    n: prev.n + t * (p.n - prev.n),
                    m: prev.m + t * (p.m - prev.m),
                    l: prev.l + t * (p.l - prev.l),
                    v: prev.v + t * (p.v - prev.v),
                };
                h = law.update(&consts, &e, &h).history;
            }
            prev = p;
        }
        strains.push(strain(&mut rng));
        hist.push(h);
    }
    States {
        law,
        consts,
        strains,
        hist,
    }
}

/// A strain component as a dual over `D` inputs with a dense random gradient (as a B-matrix row).
fn seed<const D: usize>(x: f64, rng: &mut ChaCha8Rng) -> DualSVec64<D> {
    let g = nalgebra::SVector::<f64, D>::from_fn(|_, _| rng.random_range(-1.0..1.0));
    DualSVec64::new(x, Derivative::some(g))
}

fn dual_strains<const D: usize>(s: &[FacetStrain<f64>]) -> Vec<FacetStrain<DualSVec64<D>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    s.iter()
        .map(|e| FacetStrain {
            n: seed(e.n, &mut rng),
            m: seed(e.m, &mut rng),
            l: seed(e.l, &mut rng),
            v: seed(e.v, &mut rng),
        })
        .collect()
}

fn run_f64<L: Make>(b: divan::Bencher) {
    let s = states::<L>();
    b.counter(ItemsCount::new(N)).bench_local(|| {
        let mut acc = 0.0;
        for (e, h) in s.strains.iter().zip(&s.hist) {
            let y = s.law.stress(&s.consts, divan::black_box(e), h);
            acc += y[0] + y[1] + y[2];
        }
        acc
    });
}

fn run_dual<L: Make, const D: usize>(b: divan::Bencher) {
    let s = states::<L>();
    let strains = dual_strains::<D>(&s.strains);
    b.counter(ItemsCount::new(N)).bench_local(|| {
        let mut acc = DualSVec64::<D>::from_re(0.0);
        for (e, h) in strains.iter().zip(&s.hist) {
            let y = s.law.stress(&s.consts, divan::black_box(e), h);
            acc += y[0] + y[1] + y[2];
        }
        acc
    });
}

fn run_dual3<L: Make>(b: divan::Bencher) {
    run_dual::<L, 3>(b);
}

fn run_dual12<L: Make>(b: divan::Bencher) {
    run_dual::<L, 12>(b);
}

/// One benchmark per law and effect combination (type parameters: fracture, compression, friction).
macro_rules! law_bench {
    ($name:ident, $run:ident) => {
        #[divan::bench(
                    types = [
                        Elastic,
                        TalkLaw<Off, Off, Off>,
                        TalkLaw<On, Off, Off>,
                        TalkLaw<Off, On, Off>,
                        TalkLaw<On, On, Off>,
                        TalkLaw<On, Off, On>,
                        TalkLaw<On, On, On>,
                        Cusatis2011<Off, Off, Off>,
                        Cusatis2011<On, Off, Off>,
                        Cusatis2011<Off, On, Off>,
                        Cusatis2011<On, On, Off>,
                        Cusatis2011<On, Off, On>,
                        Cusatis2011<On, On, On>
                    ],
                    max_time = 1
                )]
        fn $name<L: Make>(b: divan::Bencher) {
            $run::<L>(b);
        }
    };
}

law_bench!(stress_f64, run_f64);
law_bench!(stress_dual3, run_dual3);
law_bench!(stress_dual12, run_dual12);
