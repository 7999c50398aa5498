//! `ldpm run [SCENE] --out DIR [--set key=value ...] [--quiet]`: a whole experiment from a scene
//! file or a built-in scene (`ldpm scenes`), through the composition root
//! (`ldpm::scene::build::Setup`) and `ldpm::run::run`. With no scene it runs the built-in
//! `three_point_bending_small` into `./ldpm-out`.
//!
//! Exit codes: 0 when the run completed or stopped by a criterion of the scene (summary status
//! `completed` / `stopped`), 1 when the solver failed (status `failed`: the outputs up to the last
//! converged increment are kept), 2 for bad input (nothing is written then).

use crate::progress::Progress;
use anyhow::Context;
use ldpm::run::{Hooks, RunError, Status};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file, or the name of a built-in scene (see `ldpm scenes`); default:
    /// three_point_bending_small.
    pub scene: Option<String>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "ldpm-out")]
    pub out: PathBuf,
    /// Override a scene key, e.g. `--set solver.jacobian=colored_ad` (repeatable; validated like
    /// the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Continue an interrupted run from the last checkpoint in DIR.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// No progress output (errors only).
    #[arg(long)]
    pub quiet: bool,
}

/// Reads a scene given by path or built-in name; returns it with the name errors use.
pub fn load_scene(arg: Option<&str>, set: &[String]) -> anyhow::Result<(Scene, String)> {
    let name = arg.unwrap_or(ldpm::scene::builtin::DEFAULT);
    let path = Path::new(name);
    if path.exists() {
        return Ok((Scene::load_with(path, set)?, path.display().to_string()));
    }
    match ldpm::scene::builtin::get(name) {
        Some(text) => {
            let source = format!("builtin:{name}");
            Ok((Scene::parse_with(text, &source, set)?, source))
        }
        None => Err(crate::InputError(format!(
            "{name}: no such scene file, and no built-in scene of that name (see `ldpm scenes`)"
        ))
        .into()),
    }
}

struct Reporter(Progress);

impl Hooks for Reporter {
    fn started(&mut self, what: &str, _target: f64) {
        self.0.message(&format!("running: {what}"));
    }
    fn increment(&mut self, increment: usize, lambda: f64, control: f64, load: f64) {
        self.0.update(increment, lambda, control, load);
    }
    fn message(&mut self, text: &str) {
        self.0.message(text);
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if a.resume.is_some() {
        return Err(crate::InputError(
            "--resume: this run writes no checkpoints to resume from".into(),
        )
        .into());
    }
    if a.out.exists() && !a.out.is_dir() {
        return Err(crate::InputError(format!(
            "--out {}: exists and is not a directory",
            a.out.display()
        ))
        .into());
    }
    let (scene, source) = load_scene(a.scene.as_deref(), &a.set)?;
    let target = scene.run_tables().ok().map(|t| t.loading.target);
    let setup = Setup::new(scene, &source)?;
    let mut reporter = Reporter(Progress::new(a.quiet, target, &source));
    reporter.0.message(&format!(
        "{} nodes, {} tets, {} facets, {} unknowns; law {} ({}); stepper {}",
        setup.mesh.nodes,
        setup.mesh.tets,
        setup.mesh.facets,
        setup.dofs.n_reduced(),
        setup.law.name().as_str(),
        setup.law.effects(),
        setup.scene.solver.stepper.name()
    ));
    let summary = match ldpm::run::run(&setup, &a.out, &mut reporter) {
        Ok(s) => s,
        Err(RunError::Scene(e)) => return Err(e.into()),
        Err(RunError::Model(m)) => return Err(crate::InputError(format!("{source}: {m}")).into()),
        Err(e) => return Err(e).with_context(|| format!("writing {}", a.out.display())),
    };
    let line = format!(
        "{}: {} increments, {} iterations, {} cut-backs; peak load {:.4e} N at control {:.4e} mm; \
         {:.2} s; outputs in {}",
        match summary.status {
            Status::Completed => "completed",
            Status::Stopped => "stopped",
            Status::Failed => "failed",
        },
        summary.increments,
        summary.iterations,
        summary.cutbacks,
        summary.peak_load,
        summary.peak_control,
        summary.wall_seconds.total,
        a.out.display()
    );
    reporter.0.finish(&line);
    if a.quiet && summary.status != Status::Completed {
        eprintln!("{line}");
    }
    match summary.status {
        Status::Failed => Err(anyhow::anyhow!(
            "the run failed: {} (outputs up to the last converged increment are in {})",
            summary.reason.unwrap_or_default(),
            a.out.display()
        )),
        Status::Stopped => {
            eprintln!("stopped: {}", summary.reason.unwrap_or_default());
            Ok(())
        }
        Status::Completed => Ok(()),
    }
}
