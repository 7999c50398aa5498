//! `ldpm elastic`: uniaxial elastic compression of a built-in jittered box lattice; prints the apparent
//! E and ν next to the literature relation (spec §2.5).

use anyhow::Context;
use ldpm::lattice::block_lattice;
use ldpm::material::Elastic;
use ldpm::model::Model;
use ldpm::uniaxial::{lattice_estimate, uniaxial_compression};

#[derive(clap::Args)]
pub struct Args {
    /// Cells per side of the box lattice (nodes = (n+1)^3).
    #[arg(long, default_value_t = 6)]
    cells: usize,
    /// Side of the cube, mm.
    #[arg(long, default_value_t = 100.0)]
    size: f64,
    /// Interior node jitter as a fraction of the cell size (0 to 0.2).
    #[arg(long, default_value_t = 0.2)]
    jitter: f64,
    /// Seed of the jitter.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Normal facet modulus E0, MPa (default: the talk's three-point-bending set).
    #[arg(long, default_value_t = 57_180.0)]
    e0: f64,
    /// Shear-normal coupling α.
    #[arg(long, default_value_t = 0.25)]
    alpha: f64,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let tess = block_lattice([a.cells; 3], [a.size; 3], a.jitter, a.seed)
        .context("building the lattice")?;
    let (nodes, tets, facets) = (tess.n_nodes(), tess.n_tets(), tess.n_facets());
    let model = Model::new(tess, Elastic::new(a.e0, a.alpha)?)?;
    let r = uniaxial_compression(&model, 1e-4, 1e-10, 50_000)?;
    let (e_lit, nu_lit) = lattice_estimate(a.e0, a.alpha);
    println!(
        "lattice: {nodes} nodes, {tets} tets, {facets} facets ({} DOFs)",
        6 * nodes
    );
    println!("uniaxial compression, strain 1e-4, frictionless platens");
    println!(
        "  E  = {:.0} MPa   (literature relation E0(2+3a)/(4+a) = {e_lit:.0} MPa)",
        r.youngs_modulus
    );
    println!(
        "  nu = {:.4}       (literature relation (1-a)/(4+a) = {nu_lit:.4})",
        r.poisson_ratio
    );
    println!(
        "  conjugate gradients: {} iterations, relative residual {:.1e}",
        r.iterations, r.relative_residual
    );
    println!("  {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}
