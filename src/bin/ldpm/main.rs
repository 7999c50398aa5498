//! The `ldpm` command line. Each subcommand lives in its own file of this directory; `anyhow` is used
//! only here.

use clap::{Parser, Subcommand};

mod elastic;
mod input;
mod jacobian;
mod material;
mod mesh;
mod progress;
mod run;
mod scenes;

#[derive(Parser)]
#[command(
    name = "ldpm",
    version,
    about = "Lattice Discrete Particle Model: static and explicit solvers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a whole experiment from a scene (static or explicit): response.csv, summary.json, plots,
    /// VTU series. With no scene: the built-in three_point_bending_small into ./ldpm-out.
    Run(run::Args),
    /// List the built-in scenes.
    Scenes,
    /// Work with scene files (`ldpm scene expand SCENE`).
    #[command(subcommand)]
    Scene(scenes::SceneCommand),
    /// Uniaxial elastic compression of a built-in box lattice: apparent E and ν.
    Elastic(elastic::Args),
    /// Generate the particle mesh of a scene's specimen (nodes, tets, facets).
    Mesh(mesh::Args),
    /// Drive one facet of a constitutive law along a strain path (no mesh needed).
    Material(material::MaterialArgs),
    /// Evaluate the tangent of a scene's specimen with one Jacobian backend (fd, ad, colored_ad,
    /// element_ad) at a reproducible state; optionally factorize and solve.
    Jacobian(jacobian::Args),
}

/// Marks an error caused by bad command-line input (a path file, a parameter): exit code 2.
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Scenes => scenes::list(),
        Command::Scene(c) => scenes::run(c),
        Command::Elastic(a) => elastic::run(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Material(a) => material::run(&a),
        Command::Jacobian(a) => jacobian::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Bad input files (scenes, paths, parameters) exit with 2, failures of a run with 1.
            let bad_input = e.chain().any(|c| {
                c.is::<InputError>()
                    || c.is::<ldpm::error::SceneError>()
                    || c.is::<ldpm::error::GeometryError>()
                    || c.is::<ldpm::error::MeshError>()
                    || c.is::<ldpm::error::MaterialError>()
                    || c.is::<ldpm::io::workbench::WorkbenchError>()
            });
            std::process::ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
