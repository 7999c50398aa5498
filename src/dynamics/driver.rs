//! The run loop of the explicit solver: steps until a termination criterion holds and hands every
//! output step to an [`Observer`] as the run goes (a run that fails has already delivered what it
//! computed). A non-finite state ends the run with the error of [`CentralDifference::step`]; an
//! observer may end it after any step ([`Observer::stop_requested`]). `max_steps` counts the steps
//! of this call (a resumed stepper passes the steps it has left).

use super::central_difference::{CentralDifference, OutputRecord};
use crate::error::DynamicsError;
use crate::material::FacetLaw;
use std::time::Instant;

/// When a run stops (at least one of the first two, and always after `max_steps`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Termination {
    /// Stop at the first step whose control displacement reaches this value (its sign included).
    pub target_control: Option<f64>,
    /// Stop at the first step with $t_n\ge$ `end_time`, s.
    pub end_time: Option<f64>,
    /// Hard limit on the number of steps.
    pub max_steps: usize,
}

impl Default for Termination {
    fn default() -> Self {
        Self {
            target_control: None,
            end_time: None,
            max_steps: 10_000_000,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    TargetControl,
    EndTime,
    MaxSteps,
    /// The observer asked to stop ([`Observer::stop_requested`]).
    Interrupted,
}

/// Summary of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunReport {
    pub stop: StopReason,
    /// Steps taken in this run.
    pub steps: usize,
    pub dt: f64,
    /// Largest load $P$ (in the direction of the control velocity: largest $\mathrm{sign}(v)P$).
    pub peak_load: f64,
    /// Largest relative energy error over the steps. The first steps of a run from rest usually
    /// set it (all energy terms are tiny there); the last record's error describes the run.
    pub max_relative_energy_error: f64,
    /// The last record (also delivered to the observer).
    pub last: OutputRecord,
    /// Wall time of the run, s.
    pub wall: f64,
}

/// Receives output steps, with read access to the stepper (displacements, histories, reactions).
pub trait Observer<L: FacetLaw> {
    fn on_output(&mut self, record: &OutputRecord, stepper: &CentralDifference<'_, L>);
    /// Whether the run should stop now (asked after every step; one call per step, keep it
    /// cheap). The run then ends with [`StopReason::Interrupted`] after the completed step.
    fn stop_requested(&self) -> bool {
        false
    }
}

impl<L: FacetLaw, F: FnMut(&OutputRecord)> Observer<L> for F {
    fn on_output(&mut self, record: &OutputRecord, _stepper: &CentralDifference<'_, L>) {
        self(record)
    }
}

/// An observer that ignores everything.
pub struct Silent;

impl<L: FacetLaw> Observer<L> for Silent {
    fn on_output(&mut self, _record: &OutputRecord, _stepper: &CentralDifference<'_, L>) {}
}

/// Runs `stepper` until `termination`, calling `observer` every `output_every` steps and at the
/// last step.
pub fn run<L: FacetLaw, O: Observer<L> + ?Sized>(
    stepper: &mut CentralDifference<'_, L>,
    termination: &Termination,
    output_every: usize,
    observer: &mut O,
) -> Result<RunReport, DynamicsError> {
    if output_every == 0 {
        return Err(DynamicsError::BadParameter {
            name: "output_every",
            value: 0.0,
            reason: "must be ≥ 1".into(),
        });
    }
    if termination.target_control.is_none()
        && termination.end_time.is_none()
        && termination.max_steps == usize::MAX
    {
        return Err(DynamicsError::BadParameter {
            name: "termination",
            value: f64::INFINITY,
            reason: "needs a target control, an end time or a finite max_steps".into(),
        });
    }
    let velocity = stepper.control_at(1.0) - stepper.control_at(0.0);
    let direction = if velocity < 0.0 { -1.0 } else { 1.0 };
    if let Some(target) = termination.target_control
        && !(target.is_finite()
            && velocity != 0.0
            && (target - stepper.record().control) * velocity > 0.0)
    {
        return Err(DynamicsError::BadParameter {
            name: "target_control",
            value: target,
            reason: "the control velocity does not move towards it".into(),
        });
    }
    let start = Instant::now();
    let mut peak = f64::NEG_INFINITY;
    let mut max_err: f64 = 0.0;
    let mut steps = 0;
    let stop = loop {
        stepper.step()?;
        steps += 1;
        let mut rec = stepper.record();
        rec.wall = start.elapsed().as_secs_f64();
        peak = peak.max(direction * rec.load);
        max_err = max_err.max(rec.energies.relative_error());
        let stop = if termination
            .target_control
            .is_some_and(|x| rec.control * direction >= x * direction)
        {
            Some(StopReason::TargetControl)
        } else if termination.end_time.is_some_and(|t| rec.time >= t) {
            Some(StopReason::EndTime)
        } else if steps >= termination.max_steps {
            Some(StopReason::MaxSteps)
        } else {
            None
        };
        if stop.is_some() || rec.step % output_every == 0 {
            observer.on_output(&rec, stepper);
        }
        let stop = stop.or_else(|| observer.stop_requested().then_some(StopReason::Interrupted));
        if let Some(s) = stop {
            break (s, rec);
        }
    };
    Ok(RunReport {
        stop: stop.0,
        steps,
        dt: stepper.dt(),
        peak_load: direction * peak,
        max_relative_energy_error: max_err,
        last: stop.1,
        wall: start.elapsed().as_secs_f64(),
    })
}
