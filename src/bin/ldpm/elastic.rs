//! `ldpm elastic [SCENE]`: uniaxial elastic compression of a lattice; prints the apparent E and ν next
//! to the literature relation (spec §2.5). With a scene (a prism specimen), the particle lattice of the
//! scene is generated; without one, the built-in scene `examples/scenes/elastic_cube.toml` (a 50 mm
//! particle cube) is used, and `--block` selects a jittered structured box lattice instead.
//!
//! The size of a `--block` lattice, $(n+1)^3$ nodes, is estimated before it is built and refused
//! above the scene's `[limits] max_memory_gb` (the built-in cube's with `--block`; `--set` changes
//! it). Bad options and scenes exit with 2.

use crate::InputError;
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, ElasticParams};
use ldpm::model::Model;
use ldpm::uniaxial::{lattice_estimate, uniaxial_compression};

/// The default scene: a 50 mm particle cube.
const BUILTIN: &str = include_str!("../../../examples/scenes/elastic_cube.toml");

#[derive(clap::Args)]
pub struct Args {
    /// Scene whose (prism) specimen is meshed; default: the built-in 50 mm cube.
    scene: Option<std::path::PathBuf>,
    /// Use a jittered structured box lattice (see --cells, --size, --jitter, --seed) instead of a scene.
    #[arg(long, conflicts_with = "scene")]
    block: bool,
    /// With --block: cells per side of the box lattice (nodes = (n+1)^3).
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
    /// Normal facet modulus E0, MPa (default: the scene's elastic [material], else the talk's
    /// three-point-bending set, 57180 MPa).
    #[arg(long)]
    e0: Option<f64>,
    /// Shear-normal coupling α (default: the scene's, else 0.25).
    #[arg(long)]
    alpha: Option<f64>,
    /// Override a key of the scene (or, with --block, of the built-in cube), e.g.
    /// `--set limits.max_memory_gb=64` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let bad = |m: String| anyhow::Error::new(InputError(m));
    let mut law = Elastic::new(57_180.0, 0.25)?;
    let (scene, name) = match &a.scene {
        Some(path) => crate::input::scene(path, &a.set)?,
        None => (
            ldpm::scene::Scene::parse_with(BUILTIN, "builtin:elastic_cube", &a.set)?,
            "builtin:elastic_cube".to_string(),
        ),
    };
    let tess = if a.block {
        if !(a.size.is_finite() && a.size > 0.0 && a.size <= 1e5) {
            return Err(bad(format!("--size {}: must be in (0, 1e5] mm", a.size)));
        }
        let nodes = (a.cells as f64 + 1.0).powi(3);
        // The uniaxial test solves by conjugate gradients: no factorization.
        ldpm::limits::SizeEstimate::of_nodes(nodes, 0.0, false)
            .check(scene.limits.max_memory_gb)
            .map_err(|r| bad(format!("--cells {}: {r}", a.cells)))?;
        block_lattice([a.cells; 3], [a.size; 3], a.jitter, a.seed)
            .map_err(|e| bad(format!("--block: {e}")))?
    } else {
        if scene.specimen.shape != ldpm::scene::Shape::Prism {
            return Err(bad(format!(
                "{name}: key `specimen.shape`: must be \"prism\" for the uniaxial test"
            )));
        }
        if let Some(m) = &scene.material {
            match m
                .resolve()
                .map_err(|e| bad(format!("{name}: key `material`: {e}")))?
            {
                ldpm::material::LawSpec::Elastic(e) => law = e,
                _ => {
                    return Err(bad(format!(
                        "{name}: key `material.law`: must be \"elastic\" for the elastic test"
                    )));
                }
            }
        }
        let (_, tess, _) = crate::input::mesh_of(&scene, &name, scene.seed)?;
        println!("scene {name}: seed {}", scene.seed);
        tess
    };
    let (nodes, tets, facets) = (tess.n_nodes(), tess.n_tets(), tess.n_facets());
    let (e0, alpha) = (a.e0.unwrap_or(law.e0), a.alpha.unwrap_or(law.alpha));
    ElasticParams { e0, alpha }.validate().map_err(|e| {
        let flag = if matches!(&e, ldpm::MaterialError::BadParameter { name: "alpha", .. }) {
            "--alpha"
        } else {
            "--e0"
        };
        bad(format!("{flag}: {e}"))
    })?;
    let law = Elastic::new(e0, alpha)?;
    let model = Model::new(tess, law)?;
    let r = uniaxial_compression(&model, 1e-4, 1e-10, 50_000)?;
    let (e_lit, nu_lit) = lattice_estimate(law.e0, law.alpha);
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
