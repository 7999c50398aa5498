//! Energy accounting of an explicit run (spec §7.4).
//!
//! Multiplying $M\ddot u+\zeta M\dot u+f_{int}=f_{ext}+r$ ($r$ the reactions on the constrained DOFs) by
//! $\dot u$ and integrating from $0$ to $t$ gives the balance
//! $$E_{kin}(t)+W_{int}(t)+W_{damp}(t)=E_{kin}(0)+W_{ext}(t),$$
//! with
//! - $E_{kin}=\tfrac12\dot u^TM\dot u$ over all DOFs (prescribed ones move with $\dot\lambda\hat u$),
//!   at step $n$ with the central velocity $\dot u^n=(u^{n+1}-u^{n-1})/2\Delta t$;
//! - $W_{int}=\int f_{int}\cdot du$, trapezoidal: $W^{n}_{int}=W^{n-1}_{int}+\tfrac12(f^{n-1}_{int}+f^n_{int})
//!   \cdot(u^n-u^{n-1})$. Because the kinematics is linear, $f_{int}\cdot du=\sum_kl_eA_k\,\sigma_k\cdot
//!   d\epsilon_k$, so this is the facet-wise trapezoidal work of the spec; for an elastic lattice it is
//!   exactly the strain energy change $\tfrac12u^TKu\,\big|_{u^0}^{u^n}$;
//! - $W_{ext}=\int(f_{ext}\cdot du+r\cdot du)$; ties do no work ($T^Tr=0$), fixed DOFs do not move and
//!   the prescribed ones move with $\hat u\,d\lambda$, so $r\cdot du=P\,d\lambda$ with the load
//!   $P=\hat u^Tr$ conjugate to $\lambda$; trapezoidal in $\lambda$;
//! - $W_{damp}=\int\zeta\dot u^TM\dot u\,dt=\int2\zeta E_{kin}\,dt$, trapezoidal in time.
//!
//! The energy error is $e=E_{kin}+W_{int}+W_{damp}-E_{kin}(0)-W_{ext}$ and its relative value
//! $|e|/\max(W_{ext},|W_{int}|,E_{kin},E_{kin}(0),W_{damp})$. For the central-difference scheme it is
//! $O(\Delta t^2)$ and does not drift: for an undamped linear system a mode of frequency $\omega$
//! contributes a relative fluctuation between 0 and $x/(4-x)$, $x=(\omega\Delta t)^2$.

/// The energies at one output step (N·mm).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// $E_{kin}$.
    pub kinetic: f64,
    /// $E_{kin}(0)$.
    pub initial_kinetic: f64,
    /// $W_{int}$ since the start.
    pub internal: f64,
    /// $W_{ext}$ since the start (reactions and applied forces).
    pub external: f64,
    /// Energy dissipated by the mass-proportional damping.
    pub damping: f64,
}

impl Energies {
    /// Balance error $e$ (N·mm).
    pub fn error(&self) -> f64 {
        self.kinetic + self.internal + self.damping - self.initial_kinetic - self.external
    }

    /// $|e|$ relative to the largest energy term (0 when everything is zero).
    pub fn relative_error(&self) -> f64 {
        let scale = self
            .external
            .abs()
            .max(self.internal.abs())
            .max(self.kinetic)
            .max(self.initial_kinetic)
            .max(self.damping);
        if scale > 0.0 {
            self.error().abs() / scale
        } else {
            0.0
        }
    }

    /// $E_{kin}/W_{ext}$, the quasi-static indicator of spec §7.4 (infinite if no external work).
    pub fn kinetic_ratio(&self) -> f64 {
        if self.external > 0.0 {
            self.kinetic / self.external
        } else {
            f64::INFINITY
        }
    }
}

/// Running trapezoidal sums; one [`EnergyAccount::advance`] per completed step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyAccount {
    e: Energies,
    prev_load: f64,
    prev_lambda: f64,
    prev_kinetic: f64,
    started: bool,
}

/// The increments one step contributes, computed by the stepper.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepWork {
    /// $\tfrac12(f^{n-1}_{int}+f^n_{int})\cdot(u^n-u^{n-1})$ (ignored at the first step).
    pub internal: f64,
    /// $f_{ext}\cdot(u^n-u^{n-1})$ of the applied forces (ignored at the first step).
    pub applied: f64,
    /// $E_{kin}$ at step n.
    pub kinetic: f64,
    /// Load $P^n$ and control $\lambda^n$.
    pub load: f64,
    pub lambda: f64,
}

impl EnergyAccount {
    /// Adds step n with time step `dt` and damping `zeta`.
    #[inline]
    pub fn advance(&mut self, w: &StepWork, dt: f64, zeta: f64) {
        if !self.started {
            self.started = true;
            self.e.initial_kinetic = w.kinetic;
        } else {
            self.e.internal += w.internal;
            self.e.external +=
                w.applied + 0.5 * (self.prev_load + w.load) * (w.lambda - self.prev_lambda);
            self.e.damping += zeta * (self.prev_kinetic + w.kinetic) * dt;
        }
        self.e.kinetic = w.kinetic;
        self.prev_load = w.load;
        self.prev_lambda = w.lambda;
        self.prev_kinetic = w.kinetic;
    }

    pub fn energies(&self) -> Energies {
        self.e
    }

    /// The sums as [`EnergyAccount::WORDS`] `f64` words (for checkpoints).
    pub fn write_words(&self, out: &mut Vec<f64>) {
        let e = &self.e;
        out.extend([
            e.kinetic,
            e.initial_kinetic,
            e.internal,
            e.external,
            e.damping,
            self.prev_load,
            self.prev_lambda,
            self.prev_kinetic,
            self.started as u8 as f64,
        ]);
    }

    /// Number of words of [`EnergyAccount::write_words`].
    pub const WORDS: usize = 9;

    /// Reads [`EnergyAccount::write_words`]'s words back.
    pub fn read_words(w: &[f64]) -> Result<Self, String> {
        if w.len() != Self::WORDS {
            return Err(format!(
                "energy account: {} words, expected {}",
                w.len(),
                Self::WORDS
            ));
        }
        let started = match w[8] {
            0.0 => false,
            1.0 => true,
            x => {
                return Err(format!(
                    "energy account: started flag {x} is neither 0 nor 1"
                ));
            }
        };
        Ok(Self {
            e: Energies {
                kinetic: w[0],
                initial_kinetic: w[1],
                internal: w[2],
                external: w[3],
                damping: w[4],
            },
            prev_load: w[5],
            prev_lambda: w[6],
            prev_kinetic: w[7],
            started,
        })
    }
}

/// $\tfrac12(f_0+f_1)\cdot(u_1-u_0)$ without temporaries.
#[inline]
pub fn trapezoid(f0: &[f64], f1: &[f64], u0: &[f64], u1: &[f64]) -> f64 {
    let mut s = 0.0;
    for k in 0..f0.len() {
        s += (f0[k] + f1[k]) * (u1[k] - u0[k]);
    }
    0.5 * s
}
