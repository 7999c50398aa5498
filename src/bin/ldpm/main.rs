//! The `ldpm` command line. Each subcommand lives in its own file of this directory; `anyhow` is used
//! only here.
//!
//! Exit codes: 0 success, 2 bad input (usage, files, parameters — the message names the field),
//! 1 any other failure.

use clap::{Parser, Subcommand};

mod material;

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
    /// Drive one facet of a constitutive law along a strain path (no mesh needed).
    Material(material::MaterialArgs),
}

/// Marks an error caused by bad user input (exit code 2).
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
        Command::Material(args) => material::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.chain().any(|c| c.is::<InputError>());
            std::process::ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
