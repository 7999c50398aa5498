//! An explicit run (spec §7): the [`Setup`]'s DOF map drives the prescribed displacements with
//! $\lambda(t)$ (velocity ramp), the central-difference stepper advances, and every output step
//! becomes a row of `response.csv` with the same measure columns as a static run plus time and
//! energies.
//!
//! Rates: $\lambda$ moves at $v_\lambda=v_c/c'$ where $v_c$ is `[solver] velocity` (mm/s of the
//! control displacement; default: the target in `duration`, 0.01 s) and $c'=\partial c/\partial\lambda$
//! the control rate of the prescribed pattern (the control is linear in the displacements and the
//! pattern moves the controlled DOFs directly). The run ends when the control reaches its target.
//!
//! Mass scaling: `mass_scaling = m` (> 1) scales the masses of the cells that limit the step so
//! that $\Delta t$ becomes $m$ times the unscaled stable step; the added mass fraction is in the
//! summary's reason-free fields of `dt` and the log.

use super::checkpoint::{self, Cadence, Checkpoint, CheckpointError};
use super::fields::FacetFields;
use super::guard::{self, NonFinite};
use super::outputs::{Outputs, measure_values};
use super::{Begun, Hooks, RunError, Status, Summary, begin, fail_early};
use crate::dynamics::{
    CentralDifference, ExplicitOptions, Observer, OutputRecord, RunReport, Termination, TimeStep,
    VelocityRamp,
};
use crate::error::DynamicsError;
use crate::material::FacetLaw;
use crate::scene::build::Setup;
use std::path::Path;
use std::time::Instant;

/// Runs the setup with law `law` explicitly.
pub fn run<L: FacetLaw + 'static>(
    setup: &Setup,
    law: L,
    out: &Path,
    hooks: &mut dyn Hooks,
) -> Result<Summary, RunError> {
    run_from(setup, law, out, hooks, None)
}

fn section_err(c: &Checkpoint, section: &str, reason: String) -> CheckpointError {
    CheckpointError::Section {
        path: c.path().to_path_buf(),
        section: section.into(),
        reason,
    }
}

/// Runs the setup with law `law` explicitly, from the start or from the checkpoint `resume`.
pub fn run_from<L: FacetLaw + 'static>(
    setup: &Setup,
    law: L,
    out: &Path,
    hooks: &mut dyn Hooks,
    resume: Option<&Checkpoint>,
) -> Result<Summary, RunError> {
    let s = &setup.scene.solver;
    let t_start = Instant::now();
    let model = super::new_model(setup, law)?;
    let map = &setup.dofs;
    // Control rate of the pattern: control(û, u_r = 0).
    let zeros = vec![0.0; map.n_reduced()];
    let mut u_hat = vec![0.0; map.n_full()];
    map.expand_into(&zeros, 1.0, &mut u_hat);
    let rate = setup.control_of(&u_hat, &zeros);
    let rate_ok = rate.is_finite() && rate != 0.0;
    let target = setup.tables.loading.target;
    let v_control = s
        .velocity
        .unwrap_or_else(|| target.abs() / s.duration.unwrap_or(0.01));
    let lambda_target = target / rate;
    let mut opts = ExplicitOptions {
        density: s.density.unwrap_or(2.4e-9),
        damping: s.damping.unwrap_or(0.0),
        time_step: TimeStep::Auto {
            safety: s.safety.unwrap_or(crate::dynamics::DEFAULT_SAFETY),
        },
        control: VelocityRamp {
            velocity: (v_control / rate.abs()).copysign(lambda_target),
            ramp_steps: s.ramp_steps.unwrap_or(500),
        },
        parallelism: super::parallelism(s),
        ..Default::default()
    };
    let mut cd = rate_ok.then(|| {
        let cd = CentralDifference::new(&model, map, &opts);
        match (cd, s.mass_scaling) {
            (Ok(cd), Some(m)) if m > 1.0 => {
                opts.mass_scaling = Some(m * cd.dt());
                drop(cd);
                CentralDifference::new(&model, map, &opts)
            }
            (r, _) => r,
        }
    });
    if let Some(Ok(cd)) = &cd {
        preflight(setup, cd.dt(), lambda_target, &opts, v_control)?;
    }
    let Begun {
        mut summary,
        mut outputs,
    } = begin(
        setup,
        model.law.name(),
        out,
        &[
            "step",
            "time",
            "switched",
            "dissipated",
            "kinetic",
            "internal",
            "external",
            "damping",
            "balance_error",
        ],
        resume,
    )?;
    let fail = |summary: &mut Summary, outputs: &mut Outputs, reason: String| {
        fail_early(setup, summary, outputs, t_start, reason)
    };
    let cd = match cd.as_mut() {
        None => {
            fail(
                &mut summary,
                &mut outputs,
                "the control does not follow the prescribed displacements (rate 0): control a \
                 prescribed node set"
                    .into(),
            )?;
            return Ok(summary);
        }
        Some(Ok(cd)) => cd,
        Some(Err(e)) => {
            let reason = format!("setting up the explicit solver: {e}");
            fail(&mut summary, &mut outputs, reason)?;
            return Ok(summary);
        }
    };
    let info = cd.step_info().clone();
    summary.dt = Some(info.dt);
    hooks.message(&format!(
        "Δt = {:.4e} s ({:.2} × the bound's critical step), added mass {:.2} %, v = {v_control:.4} mm/s",
        info.dt,
        info.ratio(),
        100.0 * info.added_mass_fraction
    ));
    let expected_steps = (lambda_target.abs() / opts.control.velocity.abs() / info.dt) as usize;
    let every = setup
        .scene
        .output
        .explicit_every
        .unwrap_or((expected_steps / 400).max(1));
    let termination = Termination {
        target_control: Some(lambda_target),
        max_steps: (4 * expected_steps).max(10_000),
        ..Default::default()
    };
    hooks.started("explicit", target);
    let t_loop = Instant::now();
    let mut obs = ExplicitObserver {
        setup,
        outputs,
        fields: FacetFields::new(&model),
        hooks,
        error: None,
        peak: (f64::NEG_INFINITY, 0.0),
        row: 0,
        reactions: vec![0.0; map.n_full()],
        cadence: Cadence::new(&setup.scene.output),
        words: Vec::new(),
    };
    if let Some(c) = resume {
        obs.row = c.rows()?;
        let w = c.words_n("counters", 3)?;
        obs.peak = (w[1], w[2]);
        obs.fields
            .read_words(c.words("fields")?)
            .map_err(|r| section_err(c, "fields", r))?;
        cd.restore_state_words(c.words("explicit")?)
            .map_err(|e| section_err(c, "explicit", e.to_string()))?;
    }
    // A resumed state may already meet a criterion (its checkpoint was the last output row).
    let last = cd.record();
    let direction = lambda_target.signum();
    let done = if cd.steps() > 0 && last.control * direction >= lambda_target * direction {
        Some(crate::dynamics::StopReason::TargetControl)
    } else if cd.steps() >= termination.max_steps {
        Some(crate::dynamics::StopReason::MaxSteps)
    } else {
        None
    };
    let result = match done {
        Some(stop) => Ok(RunReport {
            stop,
            steps: 0,
            dt: cd.dt(),
            peak_load: obs.peak.0,
            max_relative_energy_error: last.energies.relative_error(),
            last,
            wall: 0.0,
        }),
        None => {
            let left = Termination {
                max_steps: termination.max_steps - cd.steps(),
                ..termination
            };
            crate::dynamics::run(cd, &left, every, &mut obs)
        }
    };
    let interrupted =
        matches!(&result, Ok(r) if r.stop == crate::dynamics::StopReason::Interrupted);
    if interrupted {
        let c = obs.checkpoint(cd);
        if let Err(e) = c.write(obs.outputs.dir()) {
            obs.error.get_or_insert(e);
        }
    }
    let ExplicitObserver {
        mut outputs,
        fields,
        error,
        peak,
        row,
        ..
    } = obs;
    if let Some(e) = error {
        return Err(e);
    }
    summary.wall_seconds.stepping = t_loop.elapsed().as_secs_f64();
    summary.steps = Some(cd.steps());
    summary.increments = row;
    summary.peak_load = peak.0.max(0.0);
    summary.peak_control = peak.1;
    summary.final_control = setup.control_of(cd.displacements(), cd.unknowns());
    summary.dissipated = fields.total_dissipated();
    match result {
        Ok(rep) => {
            use crate::dynamics::StopReason as S;
            match rep.stop {
                S::TargetControl => {}
                S::Interrupted => {
                    summary.status = Status::Interrupted;
                    summary.reason = Some(format!(
                        "interrupted at step {} (a checkpoint holds it: resume with --resume)",
                        cd.steps()
                    ));
                }
                S::EndTime => {
                    summary.status = Status::Stopped;
                    summary.reason = Some(format!(
                        "the end time was reached before the target ({} steps)",
                        cd.steps()
                    ));
                }
                S::MaxSteps => {
                    summary.status = Status::Stopped;
                    summary.reason = Some(format!(
                        "the step cap of {} steps (the larger of 4 × the estimate of \
                         {expected_steps} and 10 000) was reached before the target",
                        termination.max_steps
                    ));
                }
            }
        }
        Err(e) => {
            summary.status = Status::of_dynamics_error(&e);
            if let DynamicsError::NonFinite { what, step, .. } = &e {
                let nf = NonFinite {
                    what: what.to_string(),
                    phase: "step".into(),
                    increment: *step,
                    explicit: true,
                    node: None,
                    facet: None,
                    facet_tet: None,
                    facet_nodes: None,
                    facet_quantity: None,
                };
                // Step n read u^n (still the current displacements: the failed step did not
                // rotate) and wrote the histories of step n.
                let nf = guard::locate(cd.model(), cd.displacements(), cd.histories(), nf);
                summary.reason = Some(format!("{e}; {nf}"));
                summary.non_finite = Some(nf);
            } else {
                summary.reason = Some(e.to_string());
            }
        }
    }
    outputs.snapshot(
        row,
        cd.time(),
        &cd.model().tess,
        cd.displacements(),
        &fields,
        true,
    )?;
    summary.wall_seconds.total =
        t_start.elapsed().as_secs_f64() + setup.mesh.seconds + setup.seconds;
    outputs.finish(setup, &mut summary)?;
    Ok(summary)
}

/// The checks of an explicit run that need its stable step `dt`, made before any output exists
/// (a refused run creates nothing; the CLI exits with 2): the step estimate against `[limits]
/// max_explicit_steps` ([`crate::limits::explicit_steps`]) and the damping against 2/Δt (above,
/// the factor 1 − ζΔt/2 of the central difference turns negative).
fn preflight(
    setup: &Setup,
    dt: f64,
    lambda_target: f64,
    opts: &ExplicitOptions,
    v_control: f64,
) -> Result<(), RunError> {
    let err = |key: &str, reason: String| {
        RunError::Scene(crate::error::SceneError::Build {
            file: setup.source.clone(),
            key: key.into(),
            reason,
        })
    };
    let steps = crate::limits::explicit_steps(
        lambda_target,
        opts.control.velocity,
        dt,
        opts.control.ramp_steps,
    );
    crate::limits::check_explicit_steps(
        steps,
        dt,
        v_control,
        setup.scene.limits.max_explicit_steps,
    )
    .map_err(|r| err(crate::limits::STEPS_KEY, r))?;
    if opts.damping * dt > 2.0 {
        return Err(err(
            "solver.damping",
            format!(
                "{} 1/s is above 2/Δt = {:e} 1/s for the stable step Δt = {dt:e} s: the central \
                 difference cannot represent that damping",
                opts.damping,
                2.0 / dt
            ),
        ));
    }
    Ok(())
}

struct ExplicitObserver<'a> {
    setup: &'a Setup,
    outputs: Outputs,
    fields: FacetFields,
    hooks: &'a mut dyn Hooks,
    error: Option<RunError>,
    peak: (f64, f64),
    row: usize,
    reactions: Vec<f64>,
    cadence: Cadence,
    /// Scratch of the checkpoint's solver state.
    words: Vec<f64>,
}

impl ExplicitObserver<'_> {
    /// The checkpoint of the solver's current state.
    fn checkpoint<L: FacetLaw>(&mut self, cd: &CentralDifference<'_, L>) -> Checkpoint {
        let mut c = checkpoint::header(self.setup, "explicit");
        c.put_words("counters", vec![self.row as f64, self.peak.0, self.peak.1]);
        self.words.clear();
        cd.state_words(&mut self.words);
        c.put_words("explicit", self.words.clone());
        let mut w = Vec::new();
        self.fields.write_words(&mut w);
        c.put_words("fields", w);
        c
    }
}

impl<L: FacetLaw> Observer<L> for ExplicitObserver<'_> {
    fn on_output(&mut self, r: &OutputRecord, cd: &CentralDifference<'_, L>) {
        if self.error.is_some() {
            return;
        }
        self.row += 1;
        let setup = self.setup;
        let u = cd.displacements();
        self.fields.update(cd.model(), u, cd.histories());
        cd.reactions_into(&mut self.reactions);
        let control = setup.control_of(u, cd.unknowns());
        if r.load > self.peak.0 {
            self.peak = (r.load, control);
        }
        let e = &r.energies;
        let mut v = measure_values(
            setup,
            self.row,
            r.control,
            r.load,
            control,
            u,
            &self.reactions,
        );
        v.extend([
            r.step as f64,
            r.time,
            r.switched as f64,
            self.fields.total_dissipated(),
            e.kinetic,
            e.internal,
            e.external,
            e.damping,
            e.error(),
        ]);
        let res = self.outputs.row(v).and_then(|_| {
            self.outputs
                .snapshot(self.row, r.time, &cd.model().tess, u, &self.fields, false)
        });
        // The row goes first: a checkpoint never holds more rows than the file.
        let res = res.and_then(|_| {
            if self.cadence.due(self.row) {
                let c = self.checkpoint(cd);
                c.write(self.outputs.dir())
            } else {
                Ok(())
            }
        });
        if let Err(err) = res {
            self.error = Some(err);
        }
        self.hooks.increment(self.row, r.control, control, r.load);
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some() || self.hooks.stop_requested()
    }
}
