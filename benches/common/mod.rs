//! Shared setup of the Jacobian and LU benches: jittered box lattices of about 1k, 4k and 10k
//! nodes (9, 15, 21 cells per side), bottom face fixed, elastic law, state scaled to 3× the
//! reference strain (see `ldpm::jacobian::state`). Built once per size and cached.

use ldpm::assembly::System;
use ldpm::jacobian::state::{bottom_face_nodes, fixed_nodes_map, scaled_state};
use ldpm::lattice::block_lattice;
use ldpm::material::Elastic;
use ldpm::model::Model;
use std::sync::OnceLock;

pub const SIZES: [usize; 3] = [9, 15, 21];

pub struct Case {
    pub sys: System<Elastic>,
    pub u: Vec<f64>,
    pub hist: Vec<()>,
}

fn build(cells: usize) -> Case {
    let tess = block_lattice([cells; 3], [10.0 * cells as f64; 3], 0.2, 1).unwrap();
    let dofs = fixed_nodes_map(tess.n_nodes(), &bottom_face_nodes(&tess.mesh));
    let sys = System::new(
        Model::new(tess, Elastic::new(40_000.0, 0.25).unwrap()).unwrap(),
        dofs,
    )
    .unwrap();
    let u = scaled_state(&sys, 1, 3.0);
    let hist = sys.model.initial_history();
    Case { sys, u, hist }
}

pub fn case(cells: usize) -> &'static Case {
    static CASES: [OnceLock<Case>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let i = SIZES
        .iter()
        .position(|&c| c == cells)
        .expect("a bench size");
    CASES[i].get_or_init(|| build(cells))
}
