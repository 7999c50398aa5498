//! `ldpm mesh SCENE --out DIR`: generates the particle mesh of a scene's specimen and writes
//! `mesh.json`, `nodes.csv`, `tets.csv`, `facets.vtu` and `nodes.vtu`; with `--format workbench`,
//! `mesh.json` and the Chrono Workbench family `NAME-data-*.dat` + `NAME-para-mesh.000.vtk`
//! ([`ldpm::io::workbench`]).
//!
//! The files are written into a staging directory and moved into `--out` at the end, so a failing
//! command leaves no output; bad input (the scene, `--set`, `--name`, an `--out` that is a file)
//! exits with 2.

use anyhow::Context;
use ldpm::io::vtu::{self, Encoding};
use ldpm::io::workbench;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML) with [specimen] and [particles].
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set particles.d0=6` (repeatable; validated like the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Override the scene's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the VTU arrays as ASCII instead of base64 binary.
    #[arg(long)]
    pub ascii: bool,
    /// Output format: `default` (CSV + VTU) or `workbench` (the Chrono Workbench LDPM data files,
    /// read by Project Chrono, OAS and jax-ldpm).
    #[arg(long, value_enum, default_value_t = Format::Default)]
    pub format: Format,
    /// File name stem of the Workbench files (`NAME-data-nodes.dat`, …).
    #[arg(long, default_value = "LDPMgeo000")]
    pub name: String,
    /// Workbench files without their `//` comment headers (for numpy-based readers such as
    /// jax-ldpm's).
    #[arg(long)]
    pub no_headers: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Default,
    Workbench,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    if a.format == Format::Workbench && (a.name.is_empty() || a.name.contains(['/', '\\'])) {
        return Err(crate::InputError(format!(
            "--name `{}`: must be a non-empty file name stem",
            a.name
        ))
        .into());
    }
    let (scene, source) = crate::input::scene(&a.scene, &a.set)?;
    let seed = a.seed.unwrap_or(scene.seed);
    let t_tess = Instant::now();
    let (g, tess, notch_removed) = crate::input::mesh_of(&scene, &source, seed)?;
    let seconds_tessellation = t_tess.elapsed().as_secs_f64();
    for w in &g.stats.warnings {
        eprintln!("warning: {w}");
    }
    let staged = crate::input::stage(&a.out)?;
    let dir = staged.path().to_path_buf();
    let t_write = Instant::now();
    match a.format {
        Format::Default => {
            g.mesh.write_csv(&dir)?;
            let enc = if a.ascii {
                Encoding::Ascii
            } else {
                Encoding::Base64
            };
            let fv = dir.join("facets.vtu");
            vtu::write_facets(&fv, &tess, enc)
                .with_context(|| format!("writing {}", a.out.join("facets.vtu").display()))?;
            let nv = dir.join("nodes.vtu");
            vtu::write_nodes(&nv, &g.mesh, enc)
                .with_context(|| format!("writing {}", a.out.join("nodes.vtu").display()))?;
        }
        Format::Workbench => {
            let opts = workbench::WriteOptions {
                headers: !a.no_headers,
            };
            workbench::write(&dir.join(&a.name), &tess, &opts)?;
        }
    }
    let seconds_write = t_write.elapsed().as_secs_f64();
    let s = &g.stats;
    let report = serde_json::json!({
        "shape": s.shape,
        "seed": seed,
        "format": match a.format {
            Format::Default => "default",
            Format::Workbench => "workbench",
        },
        "particles": s.particles,
        "boundary_nodes": s.boundary_nodes,
        "nodes": s.nodes,
        "tets": s.tets,
        "facets": tess.n_facets(),
        "notch_facets_removed": notch_removed,
        "specimen_volume": s.specimen_volume,
        "specimen_volume_analytic": s.specimen_volume_analytic,
        "cell_volume_sum": tess.cell_volume_sum(),
        "facet_pyramid_volume": tess.facet_pyramid_volume(),
        "aggregate_fraction_target": s.aggregate_fraction_target,
        "aggregate_fraction_achieved": s.aggregate_fraction_achieved,
        "min_facet_area": tess.min_facet_area(),
        "seconds": t0.elapsed().as_secs_f64(),
        "seconds_tessellation": seconds_tessellation,
        "seconds_write": seconds_write,
        "generation": s,
    });
    let mj = dir.join("mesh.json");
    std::fs::write(&mj, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("writing {}", a.out.join("mesh.json").display()))?;
    staged
        .commit()
        .with_context(|| format!("moving the files into {}", a.out.display()))?;
    println!(
        "{}: {} particles + {} boundary nodes, {} tets, {} facets{}; aggregate fraction {:.4} (target {:.4}); {:.2} s → {}",
        s.shape,
        s.particles,
        s.boundary_nodes,
        s.tets,
        tess.n_facets(),
        if notch_removed > 0 {
            format!(" ({notch_removed} cut by the notch)")
        } else {
            String::new()
        },
        s.aggregate_fraction_achieved,
        s.aggregate_fraction_target,
        t0.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
