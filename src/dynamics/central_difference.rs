//! The central-difference stepper (spec §7.1–7.2).
//!
//! Unknowns $u_r$ of a [`DofMap`]: $u=\bar u+\lambda(t)\hat u+Tu_r$. With $C=\zeta M$ the equations of
//! motion $T^T(M\ddot u+\zeta M\dot u+f_{int}(u)-f_{ext})=0$ read
//! $$M_r(\ddot u_r+\zeta\dot u_r)=g_r,\qquad g_r=f_{ext,r}-T^Tf_{int}(u)-\hat m\,(\ddot\lambda+\zeta\dot\lambda),
//! \quad M_r=T^TMT,\ \hat m=T^TM\hat u,$$
//! the last term being the inertia and damping of the prescribed motion felt by the unknowns
//! through the off-diagonal parts of the cell mass blocks and the ties. Central differences
//! $\ddot u^n=(u^{n+1}-2u^n+u^{n-1})/\Delta t^2$, $\dot u^n=(u^{n+1}-u^{n-1})/2\Delta t$ give
//! $$\big(1+\tfrac{\zeta\Delta t}2\big)u_r^{n+1}=2u_r^n-\big(1-\tfrac{\zeta\Delta t}2\big)u_r^{n-1}+\Delta t^2M_r^{-1}g_r^n,$$
//! which is spec §7.2's damped update multiplied by $M_r^{-1}$ (and $u^{n+1}=2u^n-u^{n-1}+\Delta t^2
//! M^{-1}(f_{ext}-f_{int})$ for $\zeta=0$). Start-up: $u_r^{-1}=u_r^0-\Delta t\,v_r^0+\tfrac12\Delta t^2a_r^0$,
//! $a_r^0=M_r^{-1}g_r^0-\zeta v_r^0$.
//!
//! **Control.** The prescribed DOFs follow the pattern $\hat u$ scaled by $\lambda(t)$, the
//! displacement of the loaded points, whose velocity ramps linearly from 0 to the target velocity $v$
//! over the first $n_{ramp}$ steps (LDPMLab: 500), $t_r=n_{ramp}\Delta t$:
//! $\lambda=vt^2/2t_r$ for $t\le t_r$ (also used for $t=-\Delta t$ by the start-up), $v(t-t_r/2)$ after.
//!
//! **Reactions** at the constrained DOFs include inertia and damping (spec §7.2):
//! $r^n=M\ddot u^n+\zeta M\dot u^n+f^n_{int}$ on the full vector (the mass blocks couple a node's
//! prescribed and free components). The load is $P^n=\hat u^Tr^n$, the force conjugate to $\lambda$.
//!
//! **Constitutive updates are explicit**: by default one fused pass per step gives, facet by facet,
//! the history at $u^n$ and the stress on its path (the return mapping), whose forces are
//! $f^n_{int}$; each history is committed where it is stored
//! ([`FacetLaw::update_in_place`]: one buffer, and a facet still elastic is not written at
//! all), so step $n+1$ sees the history of step $n$.
//! Optionally the forces are evaluated at the committed histories first and the trial histories
//! computed in a second pass into a second buffer, committed by a swap
//! ([`UpdateScheme::Separate`]). The trial buffer is scratch (every entry is written before it is
//! read), so checkpoints hold the committed histories only.
//!
//! **Time step**: [`TimeStep::Auto`] takes $f_s\cdot2/\sqrt{r\,\omega^2_{bound}}$ from
//! [`frequency_bound`] (safety $f_s=0.8$, stiffening ratio $r\ge1$ of the tangent the run is expected
//! to reach, default 1); optional mass scaling brings the bound to a requested step and reports the
//! added mass. With [`ExplicitOptions::tangent_check`] $=N>0$ the bound of the current tangent
//! ([`time_step`](super::time_step) module docs) is recomputed every $N$ steps and a step above its
//! critical value stops the run with [`DynamicsError::TangentStep`]; the largest ratio met is
//! reported ([`CentralDifference::max_tangent_ratio`]).
//!
//! Every buffer is allocated in [`CentralDifference::new`]; [`CentralDifference::step`] allocates
//! nothing.

use super::energy::{Energies, EnergyAccount, StepWork, trapezoid};
use super::forces::{
    ForceScratch, Parallelism, UpdateScheme, fused_forces_and_histories, internal_forces,
    update_histories,
};
use super::mass::{MassLumping, NodalMass, ReducedMass, reduced_dof_name};
use super::time_step::{
    BoundMethod, FrequencyBound, frequency_bound, mass_scaling_factors, tangent_ratios_into,
};
use crate::assembly::DofMap;
use crate::error::{DynamicsError, ModelError};
use crate::material::FacetLaw;
use crate::model::Model;

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeStep {
    /// $\Delta t=$ `safety` $\cdot2/\omega_{bound}$ (or the mass-scaling target if one is set).
    Auto { safety: f64 },
    /// A given step (s), used as is — it may exceed the stable limit (see [`StepInfo::ratio`]).
    Fixed(f64),
}

impl Default for TimeStep {
    fn default() -> Self {
        Self::Auto {
            safety: DEFAULT_SAFETY,
        }
    }
}

/// Safety factor on the bound's critical step (spec §7.3).
pub const DEFAULT_SAFETY: f64 = 0.8;

/// Velocity history of the control displacement $\lambda$: linear ramp from 0 to `velocity` over
/// `ramp_steps` steps, then constant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityRamp {
    /// Target velocity of the loaded points, mm/s (0: no prescribed motion).
    pub velocity: f64,
    /// Steps of the linear ramp (LDPMLab: 500; 0 = a velocity jump at t = 0).
    pub ramp_steps: usize,
}

impl Default for VelocityRamp {
    fn default() -> Self {
        Self {
            velocity: 0.0,
            ramp_steps: 500,
        }
    }
}

/// Options of the explicit solver.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExplicitOptions {
    /// Density, t/mm³ (default 2.4e-9 = 2400 kg/m³).
    pub density: f64,
    pub lumping: MassLumping,
    pub bound: BoundMethod,
    pub time_step: TimeStep,
    /// Target time step (s) for mass scaling; `None` = no scaling.
    pub mass_scaling: Option<f64>,
    /// Mass-proportional damping $\zeta$ of $C=\zeta M$, 1/s (modal damping ratio $\zeta/2\omega$).
    pub damping: f64,
    pub control: VelocityRamp,
    pub parallelism: Parallelism,
    /// One fused force-and-history pass (default) or separate force and history passes.
    pub update: UpdateScheme,
    /// Stiffening ratio $r\ge1$ of the tangent over the elastic moduli that the automatic step
    /// covers: $\Delta t=f_s\cdot2/\sqrt{r\,\omega^2_{bound}}$ (compressive hardening; default 1).
    #[serde(default = "one")]
    pub stiffening: f64,
    /// Check the step against the bound of the current tangent every this many steps (0: never).
    #[serde(default)]
    pub tangent_check: usize,
}

fn one() -> f64 {
    1.0
}

impl Default for ExplicitOptions {
    fn default() -> Self {
        Self {
            density: 2.4e-9,
            lumping: MassLumping::Block,
            bound: BoundMethod::Both,
            time_step: TimeStep::default(),
            mass_scaling: None,
            damping: 0.0,
            control: VelocityRamp::default(),
            parallelism: Parallelism::Serial,
            update: UpdateScheme::Fused,
            stiffening: 1.0,
            tangent_check: 0,
        }
    }
}

impl ExplicitOptions {
    fn validate(&self) -> Result<(), DynamicsError> {
        let bad = |name, value: f64, reason: &str| {
            Err(DynamicsError::BadParameter {
                name,
                value,
                reason: reason.into(),
            })
        };
        match self.time_step {
            TimeStep::Auto { safety } if !(safety > 0.0 && safety <= 1.0) => {
                return bad("safety", safety, "must be in (0, 1]");
            }
            TimeStep::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => {
                return bad("time_step", dt, "must be finite and > 0");
            }
            _ => {}
        }
        if let Some(dt) = self.mass_scaling
            && !(dt.is_finite() && dt > 0.0)
        {
            return bad(
                "mass_scaling",
                dt,
                "target time step must be finite and > 0",
            );
        }
        if !(self.stiffening.is_finite() && self.stiffening >= 1.0) {
            return bad("stiffening", self.stiffening, "must be finite and ≥ 1");
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return bad("damping", self.damping, "must be finite and ≥ 0");
        }
        if !self.control.velocity.is_finite() {
            return bad("velocity", self.control.velocity, "must be finite");
        }
        Ok(())
    }
}

/// The time step and what it rests on.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInfo {
    /// Step used, s.
    pub dt: f64,
    /// Bounds of $\omega^2_{max}$ (after mass scaling).
    pub bound: FrequencyBound,
    /// Safety factor (1 for a fixed step).
    pub safety: f64,
    /// Mass added by scaling, fraction of the physical mass.
    pub added_mass_fraction: f64,
    /// Nodes whose mass was scaled.
    pub scaled_nodes: usize,
    /// Stiffening ratio the automatic step covers ([`ExplicitOptions::stiffening`]).
    pub stiffening: f64,
}

impl StepInfo {
    /// $\Delta t$ over the bound's critical step $2/\omega_{bound}$ (≤ 1 is guaranteed stable for
    /// the elastic lattice).
    pub fn ratio(&self) -> f64 {
        self.dt / self.bound.critical_step()
    }
}

/// The state at one completed step, what observers receive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OutputRecord {
    /// Step number n (0-based) and time $t_n=n\Delta t$, s.
    pub step: usize,
    pub time: f64,
    /// Control displacement $\lambda^n$, mm.
    pub control: f64,
    /// Load $P^n=\hat u^Tr^n$, N (reaction conjugate to $\lambda$, inertia included).
    pub load: f64,
    pub energies: Energies,
    /// Facets whose branch flag switched at this step's commit.
    pub switched: usize,
    /// Wall time since the run started, s (set by the driver).
    pub wall: f64,
}

/// The explicit central-difference solver on a model and a DOF map.
#[derive(Debug)]
pub struct CentralDifference<'a, L: FacetLaw> {
    model: &'a Model<L>,
    map: &'a DofMap,
    mass: NodalMass,
    reduced: ReducedMass,
    info: StepInfo,
    zeta: f64,
    velocity: f64,
    ramp_time: f64,
    par: Parallelism,
    scheme: UpdateScheme,
    /// $\hat m=T^TM\hat u$ and the applied forces $f_{ext,r}$ (reduced).
    m_hat: Vec<f64>,
    f_ext: Vec<f64>,
    /// Constrained DOFs with $\hat u_d\ne0$ and their pattern value.
    pattern: Vec<(usize, f64)>,
    /// Nodes having a constrained DOF (for reactions).
    constrained_nodes: Vec<usize>,
    step: usize,
    // reduced: previous, current, next (rotated every step)
    ur: [Vec<f64>; 3],
    // full: previous, current, next
    u: [Vec<f64>; 3],
    f_int: Vec<f64>,
    f_int_prev: Vec<f64>,
    g: Vec<f64>,
    acc: Vec<f64>,
    v0: Vec<f64>,
    committed: Vec<L::History>,
    trial: Vec<L::History>,
    scratch: ForceScratch<L::History>,
    energy: EnergyAccount,
    last: OutputRecord,
    /// Tangent check: every this many steps (0: off), facet ratios, largest ratio met.
    check_every: usize,
    ratios: Vec<f64>,
    max_ratio: f64,
}

const PREV: usize = 0;
const CUR: usize = 1;
const NEXT: usize = 2;

impl<'a, L: FacetLaw> CentralDifference<'a, L> {
    /// Sets the solver up: masses, bounds, time step, optional mass scaling, every buffer. The state
    /// starts at rest at $u_r=0$, $\lambda=0$ with virgin histories.
    pub fn new(
        model: &'a Model<L>,
        map: &'a DofMap,
        options: &ExplicitOptions,
    ) -> Result<Self, DynamicsError> {
        options.validate()?;
        let n = model.n_dofs();
        if map.n_full() != n {
            return Err(ModelError::Dimension {
                what: "DOF map (full DOFs)",
                expected: n,
                got: map.n_full(),
            }
            .into());
        }
        let mut mass = NodalMass::new(&model.tess, options.density, options.lumping)?;
        let mut bound = frequency_bound(model, &mass, map, options.bound)?;
        let mut scaled_nodes = 0;
        let safety = match options.time_step {
            TimeStep::Auto { safety } => safety,
            TimeStep::Fixed(_) => 1.0,
        };
        let stiff = options.stiffening;
        if let Some(target) = options.mass_scaling {
            // scaling for ω² ≤ r·bound: the target step as seen by the elastic bound is Δt·√r
            let s = mass_scaling_factors(&bound, target * stiff.sqrt(), safety);
            scaled_nodes = s.iter().filter(|&&x| x > 1.0).count();
            if scaled_nodes > 0 {
                mass.scale_nodes(&s)?;
                bound = frequency_bound(model, &mass, map, options.bound)?;
            }
        }
        let dt = match (options.time_step, options.mass_scaling) {
            (TimeStep::Fixed(dt), _) => dt,
            (TimeStep::Auto { .. }, Some(target)) => target,
            (TimeStep::Auto { safety }, None) => safety * bound.critical_step() / stiff.sqrt(),
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DynamicsError::BadParameter {
                name: "time_step",
                value: dt,
                reason: "the stable-step bound is not finite (no stiffness on the free DOFs?)"
                    .into(),
            });
        }
        let reduced = ReducedMass::new(&mass, map)?;
        let nr = map.n_reduced();
        let mut mu = vec![0.0; n];
        mass.mul_into(map.u_hat(), &mut mu);
        let mut m_hat = vec![0.0; nr];
        map.restrict_into(&mu, &mut m_hat);
        let pattern: Vec<(usize, f64)> = map
            .u_hat()
            .iter()
            .enumerate()
            .filter(|&(_, &h)| h != 0.0)
            .map(|(d, &h)| (d, h))
            .collect();
        let constrained_nodes: Vec<usize> = (0..model.n_nodes())
            .filter(|&i| (0..6).any(|c| map.row(6 * i + c).next().is_none()))
            .collect();
        let committed = model.initial_history();
        // scratch of the separate scheme only (module docs)
        let trial = if options.update == UpdateScheme::Separate {
            committed.clone()
        } else {
            Vec::new()
        };
        let mut u0 = vec![0.0; n];
        map.expand_into(&vec![0.0; nr], 0.0, &mut u0);
        let info = StepInfo {
            dt,
            bound,
            safety,
            added_mass_fraction: mass.added_mass_fraction(),
            scaled_nodes,
            stiffening: stiff,
        };
        Ok(Self {
            model,
            map,
            reduced,
            info,
            zeta: options.damping,
            velocity: options.control.velocity,
            ramp_time: options.control.ramp_steps as f64 * dt,
            par: options.parallelism,
            scheme: options.update,
            m_hat,
            f_ext: vec![0.0; nr],
            pattern,
            constrained_nodes,
            step: 0,
            ur: [vec![0.0; nr], vec![0.0; nr], vec![0.0; nr]],
            u: [u0.clone(), u0, vec![0.0; n]],
            f_int: vec![0.0; n],
            f_int_prev: vec![0.0; n],
            g: vec![0.0; nr],
            acc: vec![0.0; nr],
            v0: vec![0.0; nr],
            committed,
            trial,
            scratch: ForceScratch::new(model, options.parallelism, options.update),
            energy: EnergyAccount::default(),
            last: OutputRecord::default(),
            check_every: options.tangent_check,
            ratios: if options.tangent_check > 0 {
                vec![1.0; model.n_facets()]
            } else {
                Vec::new()
            },
            max_ratio: 1.0,
            mass,
        })
    }

    fn not_started(&self, what: &'static str) -> Result<(), DynamicsError> {
        if self.step > 0 {
            return Err(DynamicsError::BadParameter {
                name: what,
                value: self.step as f64,
                reason: "can only be set before the first step".into(),
            });
        }
        Ok(())
    }

    fn check_len(what: &'static str, v: &[f64], n: usize) -> Result<(), DynamicsError> {
        if v.len() != n {
            return Err(ModelError::Dimension {
                what,
                expected: n,
                got: v.len(),
            }
            .into());
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite { what, index }.into());
        }
        Ok(())
    }

    /// Initial displacement and velocity of the unknowns (before the first step).
    pub fn set_initial_state(&mut self, u0_r: &[f64], v0_r: &[f64]) -> Result<(), DynamicsError> {
        self.not_started("initial state")?;
        let nr = self.map.n_reduced();
        Self::check_len("initial displacement", u0_r, nr)?;
        Self::check_len("initial velocity", v0_r, nr)?;
        self.ur[CUR].copy_from_slice(u0_r);
        self.v0.copy_from_slice(v0_r);
        let lam = self.control_at(0.0);
        self.map.expand_into(&self.ur[CUR], lam, &mut self.u[CUR]);
        Ok(())
    }

    /// Constant applied forces on the unknowns (reduced vector, e.g. a load on a platen master).
    pub fn set_applied_forces(&mut self, f_ext_r: &[f64]) -> Result<(), DynamicsError> {
        self.not_started("applied forces")?;
        Self::check_len("applied forces", f_ext_r, self.map.n_reduced())?;
        self.f_ext.copy_from_slice(f_ext_r);
        Ok(())
    }

    /// $\lambda(t)$ of the velocity ramp.
    pub fn control_at(&self, t: f64) -> f64 {
        let (v, tr) = (self.velocity, self.ramp_time);
        if tr > 0.0 && t <= tr {
            0.5 * v * t * t / tr
        } else if tr > 0.0 {
            v * (t - 0.5 * tr)
        } else {
            v * t.max(0.0)
        }
    }

    /// Advances from $t_n$ to $t_{n+1}$ and completes the record of step n ([`Self::record`]).
    /// Allocates nothing. A non-finite displacement is an error naming the step and the DOF.
    pub fn step(&mut self) -> Result<(), DynamicsError> {
        let (dt, zeta, n) = (self.info.dt, self.zeta, self.step);
        let t = n as f64 * dt;
        let (lam_p, lam, lam_n) = (
            self.control_at(t - dt),
            self.control_at(t),
            self.control_at(t + dt),
        );
        let lam_acc = (lam_n - 2.0 * lam + lam_p) / (dt * dt);
        let lam_vel = (lam_n - lam_p) / (2.0 * dt);

        // forces at u^n with the history of step n−1, then the explicit commit at u^n (or both
        // from one law update per facet)
        let switched = match self.scheme {
            UpdateScheme::Separate => {
                internal_forces(
                    self.model,
                    &self.u[CUR],
                    &self.committed,
                    self.par,
                    &mut self.scratch,
                    &mut self.f_int,
                );
                let switched = update_histories(
                    self.model,
                    &self.u[CUR],
                    &self.committed,
                    &mut self.trial,
                    self.par,
                    &mut self.scratch,
                );
                std::mem::swap(&mut self.committed, &mut self.trial);
                switched
            }
            UpdateScheme::Fused => fused_forces_and_histories(
                self.model,
                &self.u[CUR],
                &mut self.committed,
                self.par,
                &mut self.scratch,
                &mut self.f_int,
            ),
        };
        if self.check_every > 0 && n % self.check_every == 0 {
            self.check_tangent(n, t)?;
        }

        // g_r = f_ext − Tᵀ f_int − m̂ (λ̈ + ζ λ̇);  a = M_r⁻¹ g_r
        self.map.restrict_into(&self.f_int, &mut self.g);
        let c = lam_acc + zeta * lam_vel;
        for ((g, &fe), &mh) in self.g.iter_mut().zip(&self.f_ext).zip(&self.m_hat) {
            *g = fe - *g - mh * c;
        }
        self.reduced.solve_into(&self.g, &mut self.acc);

        if n == 0 {
            // start-up: u^{-1} = u^0 − Δt v^0 + ½Δt² (a^0 − ζ v^0)
            let [prev, cur, _] = &mut self.ur;
            for k in 0..prev.len() {
                let a0 = self.acc[k] - zeta * self.v0[k];
                prev[k] = cur[k] - dt * self.v0[k] + 0.5 * dt * dt * a0;
            }
            let [prev, _, _] = &self.ur;
            self.map.expand_into(prev, lam_p, &mut self.u[PREV]);
        }

        let (cp, cn) = (1.0 - 0.5 * zeta * dt, 1.0 / (1.0 + 0.5 * zeta * dt));
        {
            let [prev, cur, next] = &mut self.ur;
            for k in 0..next.len() {
                next[k] = (2.0 * cur[k] - cp * prev[k] + dt * dt * self.acc[k]) * cn;
            }
            if let Some(r) = next.iter().position(|x| !x.is_finite()) {
                return Err(DynamicsError::NonFinite {
                    what: "displacement",
                    step: n,
                    time: t + dt,
                    dof: reduced_dof_name(self.map, r),
                });
            }
        }
        {
            let [_, _, next] = &self.ur;
            self.map.expand_into(next, lam_n, &mut self.u[NEXT]);
        }

        // load, kinetic energy and work at step n
        let load = self.pattern_load(dt, zeta);
        let kinetic = self.kinetic_energy_central(dt);
        let (internal, applied) = if n > 0 {
            let [prev, cur, _] = &self.ur;
            let applied: f64 = (0..cur.len())
                .map(|k| self.f_ext[k] * (cur[k] - prev[k]))
                .sum();
            (
                trapezoid(&self.f_int_prev, &self.f_int, &self.u[PREV], &self.u[CUR]),
                applied,
            )
        } else {
            (0.0, 0.0)
        };
        self.energy.advance(
            &StepWork {
                internal,
                applied,
                kinetic,
                load,
                lambda: lam,
            },
            dt,
            zeta,
        );
        self.last = OutputRecord {
            step: n,
            time: t,
            control: lam,
            load,
            energies: self.energy.energies(),
            switched,
            wall: 0.0,
        };

        // rotate: (prev, cur, next) ← (cur, next, prev)
        self.ur.rotate_left(1);
        self.u.rotate_left(1);
        std::mem::swap(&mut self.f_int, &mut self.f_int_prev);
        self.step += 1;
        Ok(())
    }

    /// The tangent check at step `n` (state $u^n$, histories committed at $u^n$).
    fn check_tangent(&mut self, n: usize, t: f64) -> Result<(), DynamicsError> {
        tangent_ratios_into(self.model, &self.u[CUR], &self.committed, &mut self.ratios);
        let (w2, facet) = self.info.bound.tangent_omega2(self.model, &self.ratios);
        let ratio = self.ratios[facet];
        self.max_ratio = self.max_ratio.max(ratio);
        let limit = 2.0 / w2.sqrt();
        if self.info.dt > limit {
            return Err(DynamicsError::TangentStep {
                step: n,
                time: t,
                dt: self.info.dt,
                limit,
                facet,
                ratio,
            });
        }
        Ok(())
    }

    /// Largest facet stiffening ratio $r_k$ met by the tangent checks (1 when none ran).
    pub fn max_tangent_ratio(&self) -> f64 {
        self.max_ratio
    }

    /// $\hat u^Tr^n$ with $r=M\ddot u+\zeta M\dot u+f_{int}$ at the pattern DOFs (buffers before rotation).
    fn pattern_load(&self, dt: f64, zeta: f64) -> f64 {
        let [p, c, nx] = &self.u;
        let mut load = 0.0;
        for &(d, h) in &self.pattern {
            let (i, r) = (d / 6, d % 6);
            let m = self.mass.block(i);
            let mut inertia = 0.0;
            for k in 0..6 {
                let j = 6 * i + k;
                let acc = (nx[j] - 2.0 * c[j] + p[j]) / (dt * dt);
                let vel = (nx[j] - p[j]) / (2.0 * dt);
                inertia += m[r][k] * (acc + zeta * vel);
            }
            load += h * (inertia + self.f_int[d]);
        }
        load
    }

    /// $\tfrac12\dot u^TM\dot u$ with $\dot u=(u^{n+1}-u^{n-1})/2\Delta t$ (buffers before rotation).
    fn kinetic_energy_central(&self, dt: f64) -> f64 {
        let [p, _, nx] = &self.u;
        let s = 0.5 / dt;
        let mut e = 0.0;
        for i in 0..self.mass.n_nodes() {
            let m = self.mass.block(i);
            let v: [f64; 6] = std::array::from_fn(|k| (nx[6 * i + k] - p[6 * i + k]) * s);
            for r in 0..6 {
                if v[r] != 0.0 {
                    e += v[r] * (0..6).map(|k| m[r][k] * v[k]).sum::<f64>();
                }
            }
        }
        0.5 * e
    }

    /// Reactions $r^n=M\ddot u^n+\zeta M\dot u^n+f^n_{int}$ of the last completed step on the
    /// constrained (fixed and prescribed) DOFs; `out` is a full vector, zero elsewhere.
    pub fn reactions_into(&self, out: &mut [f64]) {
        assert_eq!(out.len(), self.model.n_dofs(), "reaction vector length");
        out.fill(0.0);
        if self.step == 0 {
            return;
        }
        // after the rotation: u^{n-1} in NEXT, u^n in PREV, u^{n+1} in CUR; f^n_int in f_int_prev
        let (um, u0, up) = (&self.u[NEXT], &self.u[PREV], &self.u[CUR]);
        let (dt, zeta) = (self.info.dt, self.zeta);
        for &i in &self.constrained_nodes {
            let m = self.mass.block(i);
            for r in 0..6 {
                let d = 6 * i + r;
                if self.map.row(d).next().is_some() {
                    continue;
                }
                let mut inertia = 0.0;
                for k in 0..6 {
                    let j = 6 * i + k;
                    let acc = (up[j] - 2.0 * u0[j] + um[j]) / (dt * dt);
                    let vel = (up[j] - um[j]) / (2.0 * dt);
                    inertia += m[r][k] * (acc + zeta * vel);
                }
                out[d] = inertia + self.f_int_prev[d];
            }
        }
    }

    /// The record of the last completed step.
    pub fn record(&self) -> OutputRecord {
        self.last
    }

    /// Steps completed.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// Time of the current state $t_{n+1}$ (the next one to be evaluated), s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.info.dt
    }

    pub fn dt(&self) -> f64 {
        self.info.dt
    }

    pub fn step_info(&self) -> &StepInfo {
        &self.info
    }

    pub fn mass(&self) -> &NodalMass {
        &self.mass
    }

    pub fn reduced_mass(&self) -> &ReducedMass {
        &self.reduced
    }

    pub fn model(&self) -> &Model<L> {
        self.model
    }

    pub fn map(&self) -> &DofMap {
        self.map
    }

    /// Full displacements at the current time [`Self::time`].
    pub fn displacements(&self) -> &[f64] {
        &self.u[CUR]
    }

    /// Full displacements one step earlier (the state of [`Self::record`]).
    pub fn previous_displacements(&self) -> &[f64] {
        &self.u[PREV]
    }

    /// Reduced unknowns at the current time.
    pub fn unknowns(&self) -> &[f64] {
        &self.ur[CUR]
    }

    /// Committed facet histories (of the last completed step).
    pub fn histories(&self) -> &[L::History] {
        &self.committed
    }

    /// The whole evolving state as `f64` words, for checkpoints: the step index, the three
    /// levels of reduced and full displacements, the internal forces of the last two steps, the
    /// initial velocity, the energy accumulators, the last record and the committed histories
    /// ([`crate::material::Words`]; the trial buffer is scratch, module docs). A solver built the
    /// same way (same model, map and options) and given these words by
    /// [`Self::restore_state_words`] continues bit for bit as this one would.
    pub fn state_words(&self, out: &mut Vec<f64>) {
        let r = &self.last;
        out.extend([
            self.step as f64,
            self.ur[0].len() as f64,
            self.u[0].len() as f64,
            self.committed.len() as f64,
        ]);
        for v in self.ur.iter().chain(&self.u) {
            out.extend_from_slice(v);
        }
        out.extend_from_slice(&self.f_int);
        out.extend_from_slice(&self.f_int_prev);
        out.extend_from_slice(&self.v0);
        self.energy.write_words(out);
        let e = &r.energies;
        out.extend([
            r.step as f64,
            r.time,
            r.control,
            r.load,
            r.switched as f64,
            e.kinetic,
            e.initial_kinetic,
            e.internal,
            e.external,
            e.damping,
        ]);
        crate::material::words::write_all(&self.committed, out);
    }

    /// Restores the state written by [`Self::state_words`]. Errors (naming the mismatch) when the
    /// words do not fit this solver's sizes.
    pub fn restore_state_words(&mut self, w: &[f64]) -> Result<(), DynamicsError> {
        use crate::material::Words;
        let bad = |reason: String| DynamicsError::BadParameter {
            name: "checkpoint state",
            value: w.len() as f64,
            reason,
        };
        let count = |x: f64| {
            (x >= 0.0 && x.fract() == 0.0 && x < 9e15)
                .then_some(x as usize)
                .ok_or_else(|| bad(format!("{x} is not a count")))
        };
        if w.len() < 4 {
            return Err(bad("no header".into()));
        }
        let (nr, nf, nk) = (self.ur[0].len(), self.u[0].len(), self.committed.len());
        let sizes = [count(w[1])?, count(w[2])?, count(w[3])?];
        if sizes != [nr, nf, nk] {
            return Err(bad(format!(
                "sizes (reduced, full, facets) {sizes:?}, this solver has {:?}",
                [nr, nf, nk]
            )));
        }
        let hw = <L::History as Words>::WORDS;
        let total = 4 + 3 * nr + 3 * nf + 2 * nf + nr + EnergyAccount::WORDS + 10 + nk * hw;
        if w.len() != total {
            return Err(bad(format!("{} words, expected {total}", w.len())));
        }
        let step = count(w[0])?;
        let mut at = 4;
        let mut take = |n: usize| {
            let s = &w[at..at + n];
            at += n;
            s
        };
        for v in self.ur.iter_mut() {
            v.copy_from_slice(take(nr));
        }
        for v in self.u.iter_mut() {
            v.copy_from_slice(take(nf));
        }
        self.f_int.copy_from_slice(take(nf));
        self.f_int_prev.copy_from_slice(take(nf));
        self.v0.copy_from_slice(take(nr));
        self.energy = EnergyAccount::read_words(take(EnergyAccount::WORDS)).map_err(bad)?;
        let r = take(10);
        let last = OutputRecord {
            step: count(r[0])?,
            time: r[1],
            control: r[2],
            load: r[3],
            switched: count(r[4])?,
            energies: Energies {
                kinetic: r[5],
                initial_kinetic: r[6],
                internal: r[7],
                external: r[8],
                damping: r[9],
            },
            wall: 0.0,
        };
        let committed = take(nk * hw);
        crate::material::words::read_all(committed, &mut self.committed).map_err(bad)?;
        self.last = last;
        self.step = step;
        Ok(())
    }
}
