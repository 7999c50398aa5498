//! The per-tet kernel in parallel: the rayon residual assembly gives the serial residual bit for bit on
//! pools of 1 and 2 threads (f64 and dual scalars), and the history pass of the kernel equals the
//! facet-by-facet law update. The lattice has facets removed (a cut), so tets carry different
//! numbers of facets and the tet ranges handed to the threads are uneven.

use ldpm::assembly::{Residual, System};
use ldpm::boundary::{bottom_face_nodes, fixed_nodes_map};
use ldpm::jacobian::state::scaled_state;
use ldpm::lattice::block_lattice;
use ldpm::material::{FacetLaw, On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::{Model, Parallelism};
use num_dual::Dual64;

type Law = TalkLaw<On, On, On>;

fn system() -> System<Law> {
    let mut tess = block_lattice([5, 4, 6], [50.0, 40.0, 60.0], 0.15, 7).unwrap();
    // a cut through the middle: facets whose centroid lies in a thin slab are removed
    tess.retain_facets(|f| !(f.centroid[2] > 29.0 && f.centroid[2] < 31.0 && f.centroid[0] < 30.0));
    let law = Law::new(
        TalkParams::builtin("three_point_bending").unwrap(),
        TalkOptions::default(),
    )
    .unwrap();
    let fixed = bottom_face_nodes(&tess.mesh);
    let dofs = fixed_nodes_map(tess.n_nodes(), &fixed);
    System::new(Model::new(tess, law).unwrap(), dofs).unwrap()
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

/// Damaged committed histories (a state 3× beyond the elastic limit) and an unloading state.
fn state(sys: &System<Law>) -> (Vec<f64>, Vec<<Law as FacetLaw>::History>) {
    let m = &sys.model;
    let virgin = m.initial_history();
    let loaded = scaled_state(sys, 3, 3.0);
    let mut u = vec![0.0; sys.dofs.n_full()];
    sys.expand_into(&loaded, 0.0, &mut u);
    let mut committed = virgin.clone();
    m.update_histories(&u, &virgin, &mut committed);
    assert!(
        committed.iter().zip(&virgin).any(|(c, v)| c != v),
        "the committed state should carry damage"
    );
    (scaled_state(sys, 4, 2.0), committed)
}

#[test]
fn cut_lattice_has_uneven_tets() {
    let sys = system();
    let t = &sys.model.tess;
    let counts: Vec<usize> = (0..t.n_tets()).map(|k| t.tet_facets(k).len()).collect();
    assert!(counts.contains(&12) && counts.iter().any(|&c| c < 12));
}

#[test]
fn parallel_residual_is_the_serial_residual_bit_for_bit() {
    let mut sys = system();
    let (u, hist) = state(&sys);
    let n = sys.n_unknowns();
    let mut serial = vec![0.0; n];
    let mut s = sys.scratch::<f64>();
    sys.residual_into(&u, 0.3, &hist, &mut s, &mut serial);
    assert!(serial.iter().any(|&r| r != 0.0));
    sys.set_parallelism(Parallelism::Rayon);
    for threads in [1, 2] {
        let mut sp = sys.scratch::<f64>();
        let mut r = vec![f64::NAN; n];
        pool(threads).install(|| sys.residual_into(&u, 0.3, &hist, &mut sp, &mut r));
        let differing = r
            .iter()
            .zip(&serial)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(differing, 0, "{threads} threads: components differ");
    }
}

#[test]
fn parallel_dual_residual_is_the_serial_one_bit_for_bit() {
    let mut sys = system();
    let (u, hist) = state(&sys);
    let n = sys.n_unknowns();
    // one direction: a derivative of the residual along a fixed pattern
    let ud: Vec<Dual64> = u
        .iter()
        .enumerate()
        .map(|(k, &x)| Dual64::new(x, ((k % 7) as f64 - 3.0) * 1e-3))
        .collect();
    let zero = Dual64::from(0.0);
    let mut serial = vec![zero; n];
    let mut s = sys.scratch::<Dual64>();
    sys.residual_into(&ud, zero, &hist, &mut s, &mut serial);
    sys.set_parallelism(Parallelism::Rayon);
    for threads in [1, 2] {
        let mut sp = sys.scratch::<Dual64>();
        let mut r = vec![zero; n];
        pool(threads).install(|| sys.residual_into(&ud, zero, &hist, &mut sp, &mut r));
        for (a, b) in r.iter().zip(&serial) {
            assert_eq!(a.re.to_bits(), b.re.to_bits(), "{threads} threads: value");
            assert_eq!(
                a.eps.to_bits(),
                b.eps.to_bits(),
                "{threads} threads: derivative"
            );
        }
    }
}

#[test]
fn history_pass_of_the_kernel_is_the_facet_by_facet_update() {
    let sys = system();
    let (u_r, committed) = state(&sys);
    let m = &sys.model;
    let mut u = vec![0.0; sys.dofs.n_full()];
    sys.expand_into(&u_r, 0.0, &mut u);
    let mut trial = m.initial_history();
    let switched = m.update_histories(&u, &committed, &mut trial);
    let mut expected_switched = 0;
    for k in 0..m.n_facets() {
        let up = m
            .law
            .update(&m.consts[k], &m.facet_strain(k, &u), &committed[k]);
        assert_eq!(trial[k], up.history, "facet {k}");
        expected_switched += up.switched as usize;
    }
    assert_eq!(switched, expected_switched);
}
