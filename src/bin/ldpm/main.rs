//! The `ldpm` command line. Each subcommand lives in its own file of this directory; `anyhow` is used
//! only here.

use clap::{Parser, Subcommand};

mod elastic;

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
    /// Uniaxial elastic compression of a built-in box lattice: apparent E and ν.
    Elastic(elastic::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Elastic(a) => elastic::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(1)
        }
    }
}
