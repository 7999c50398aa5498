//! Apparent elastic constants of jittered box lattices of growing size, against the literature relation
//! of spec §2.5. Run: `cargo run --release --example elastic_cube`.

use ldpm::lattice::block_lattice;
use ldpm::material::Elastic;
use ldpm::model::Model;
use ldpm::uniaxial::{lattice_estimate, uniaxial_compression};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (e0, alpha) = (57_180.0, 0.25);
    let (e_lit, nu_lit) = lattice_estimate(e0, alpha);
    println!("E0 = {e0} MPa, alpha = {alpha}: literature E = {e_lit:.0} MPa, nu = {nu_lit:.3}");
    println!("cells  nodes  facets   E (MPa)   nu     E/E_lit  CG its  seconds");
    for n in [4, 6, 8, 10] {
        let t0 = std::time::Instant::now();
        let tess = block_lattice([n, n, n], [100.0; 3], 0.2, 1)?;
        let (nodes, facets) = (tess.n_nodes(), tess.n_facets());
        let model = Model::new(tess, Elastic::new(e0, alpha)?)?;
        let r = uniaxial_compression(&model, 1e-4, 1e-10, 20_000)?;
        println!(
            "{n:>5} {nodes:>6} {facets:>7} {:>9.0} {:>6.3} {:>8.3} {:>7} {:>8.2}",
            r.youngs_modulus,
            r.poisson_ratio,
            r.youngs_modulus / e_lit,
            r.iterations,
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
