//! The committed solver state: everything a stepper needs to start the next increment, as one value.
//!
//! Together with the problem's [`StaticProblem::Snapshot`](super::StaticProblem) (material
//! histories and flags) it is the full state of a static run: the driver copies both before every
//! attempt and restores both after a failed one, so a cut-back leaves them bit-identical
//! (`==` holds on every field).

use super::problem::{Measures, StaticProblem};
use super::{SolveError, check_finite};

/// Committed state of a static run.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState {
    /// Unknowns $u$ at the last converged increment.
    pub u: Vec<f64>,
    /// Load factor $\lambda$ at the last converged increment.
    pub lambda: f64,
    /// $R(u,\lambda)$ at the committed material state. Zero up to the tolerance after a plain
    /// commit; the out-of-balance left by a path switch with option A (spec §4.3).
    pub residual: Vec<f64>,
    /// Step size for the next increment: $\Delta l$ (arc-length) or $\Delta\lambda$ (displacement
    /// control). Zero means "not chosen yet" (the stepper picks its initial step).
    pub size: f64,
    /// Number of converged increments.
    pub increment: usize,
    /// $\Delta u$ of the last converged increment (zero before the first).
    pub last_du: Vec<f64>,
    /// $\Delta\lambda$ of the last converged increment (zero before the first).
    pub last_dlambda: f64,
    /// Measures (load, control displacement) at the last converged increment.
    pub measures: Measures,
    /// Largest load seen so far, $\max_k$ load$_k$.
    pub peak_load: f64,
    /// $\|f_{int,p}\|_2$ at the committed state (scale of the residual tolerance).
    pub reaction_norm: f64,
}

impl SolverState {
    /// Zero state for `n` unknowns at $\lambda=0$ (residual zero).
    pub fn zeros(n: usize) -> Self {
        Self {
            u: vec![0.0; n],
            lambda: 0.0,
            residual: vec![0.0; n],
            size: 0.0,
            increment: 0,
            last_du: vec![0.0; n],
            last_dlambda: 0.0,
            measures: Measures::default(),
            peak_load: 0.0,
            reaction_norm: 0.0,
        }
    }

    /// State at $u=0$, $\lambda=0$ with the residual evaluated by the problem (nonzero if the
    /// supports prescribe nonzero values).
    pub fn initial<P: StaticProblem>(p: &mut P) -> Result<Self, SolveError> {
        let mut s = Self::zeros(p.n_unknowns());
        s.evaluate_residual(p)?;
        s.measures = p.measures();
        Ok(s)
    }

    /// Re-evaluates [`Self::residual`] at the committed $(u,\lambda)$ and material state.
    pub fn evaluate_residual<P: StaticProblem>(&mut self, p: &mut P) -> Result<(), SolveError> {
        p.residual_into(&self.u, self.lambda, &mut self.residual)?;
        self.reaction_norm = p.reaction_norm();
        check_finite("committed residual", &self.residual)
    }

    /// The state as `f64` words (for checkpoints): eight scalars (λ, step size, increment count,
    /// last Δλ, load, control, peak load, reaction norm), then $u$, the residual and the last
    /// $\Delta u$. Every value comes back bit for bit through [`SolverState::read_words`].
    pub fn write_words(&self, out: &mut Vec<f64>) {
        out.extend([
            self.lambda,
            self.size,
            self.increment as f64,
            self.last_dlambda,
            self.measures.load,
            self.measures.control,
            self.peak_load,
            self.reaction_norm,
        ]);
        out.extend_from_slice(&self.u);
        out.extend_from_slice(&self.residual);
        out.extend_from_slice(&self.last_du);
    }

    /// Overwrites the state from [`SolverState::write_words`]'s words, for the same number of
    /// unknowns as `self` has. `Err` names what does not fit.
    pub fn read_words(&mut self, w: &[f64]) -> Result<(), String> {
        let n = self.u.len();
        if w.len() != 8 + 3 * n {
            return Err(format!(
                "{} words for a state of {n} unknowns ({} expected)",
                w.len(),
                8 + 3 * n
            ));
        }
        let inc = w[2];
        if !(inc >= 0.0 && inc.fract() == 0.0 && inc < 9e15) {
            return Err(format!("increment count {inc} is not a count"));
        }
        self.lambda = w[0];
        self.size = w[1];
        self.increment = inc as usize;
        self.last_dlambda = w[3];
        self.measures = Measures {
            load: w[4],
            control: w[5],
        };
        self.peak_load = w[6];
        self.reaction_norm = w[7];
        let (u, rest) = w[8..].split_at(n);
        let (r, du) = rest.split_at(n);
        self.u.copy_from_slice(u);
        self.residual.copy_from_slice(r);
        self.last_du.copy_from_slice(du);
        Ok(())
    }

    /// Copies `other` into `self` reusing the allocations.
    pub fn copy_from(&mut self, other: &Self) {
        self.clone_from(other);
    }
}
