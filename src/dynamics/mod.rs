//! Explicit dynamic central-difference solver (spec §7), the baseline the static solver is compared
//! with, on the same [`Model`](crate::model::Model) and the same boundary conditions
//! ([`DofMap`](crate::assembly::DofMap): $u=\bar u+\lambda\hat u+Tu_r$).
//!
//! Equations (spec §7.1): $M\ddot u+\zeta M\dot u+f_{int}(u)=f_{ext}+r$, with $M$ the block-diagonal
//! rigid-cell mass of spec §1.8 ([`mass`]), mass-proportional damping $C=\zeta M$ and reactions $r$ on
//! the constrained DOFs. Time integration ([`central_difference`], spec §7.2):
//! $$\big(1+\tfrac{\zeta\Delta t}2\big)u_r^{n+1}=2u_r^n-\big(1-\tfrac{\zeta\Delta t}2\big)u_r^{n-1}
//! +\Delta t^2M_r^{-1}\big(f_{ext,r}-T^Tf_{int}(u^n)-\hat m(\ddot\lambda+\zeta\dot\lambda)\big),$$
//! with the prescribed DOFs following $\lambda(t)$, a linearly ramped velocity history. The stable step
//! ([`time_step`], spec §7.3) is $\Delta t\le2/\omega_{max}$; $\omega^2_{max}$ is bounded from above by
//! Gershgorin on $M^{-1}K$ with the mass blocks and by the per-tet generalized eigenvalues, and the
//! step is $0.8\cdot2/\omega_{bound}$. Energies ([`energy`], spec §7.4): $E_{kin}$, $W_{int}$, $W_{ext}$,
//! $W_{damp}$ and the balance error per output step. [`driver::run`] loops and reports to observers.
//!
//! Choices and why:
//! - full 6×6 mass blocks by default (exact kinetic energy of the rigid cells; one small inverse per
//!   node at setup), diagonal lumping as an option ([`MassLumping`]);
//! - the reduced mass $T^TMT$ is used exactly, platen ties included, by block elimination;
//! - constitutive updates are explicit (history committed at every step), as in LDPMLab;
//! - the stable-step bound is rigorous for the elastic lattice (both bounds are proved upper bounds),
//!   so the safety factor only covers what the elastic bound does not see;
//! - parallel loops write per-tet buffers scattered in a fixed order: results do not depend on the
//!   number of threads ([`Parallelism`]).
//!
//! ```
//! use ldpm::assembly::DofMapBuilder;
//! use ldpm::dynamics::{CentralDifference, ExplicitOptions, Termination, run};
//! use ldpm::{lattice, material::Elastic, model::Model};
//! let tess = lattice::block_lattice([2, 2, 2], [10.0; 3], 0.1, 1).unwrap();
//! let model = Model::new(tess, Elastic::new(40_000.0, 0.25).unwrap()).unwrap();
//! let map = DofMapBuilder::new(model.n_dofs()).build().unwrap();
//! let mut cd = CentralDifference::new(&model, &map, &ExplicitOptions::default()).unwrap();
//! let term = Termination { max_steps: 10, ..Default::default() };
//! let report = run(&mut cd, &term, 5, &mut |_r: &_| {}).unwrap();
//! assert_eq!(report.steps, 10);
//! assert_eq!(report.last.energies.kinetic, 0.0); // at rest, no load: nothing moves
//! ```

pub mod central_difference;
pub mod driver;
pub mod energy;
pub mod forces;
pub mod mass;
pub mod time_step;

pub use central_difference::{
    CentralDifference, DEFAULT_SAFETY, ExplicitOptions, OutputRecord, StepInfo, TimeStep,
    VelocityRamp,
};
pub use driver::{Observer, RunReport, Silent, StopReason, Termination, run};
pub use energy::{Energies, EnergyAccount};
pub use forces::{Parallelism, UpdateScheme};
pub use mass::{MassLumping, NodalMass, ReducedMass};
pub use time_step::{
    BoundMethod, FrequencyBound, PowerIteration, frequency_bound, mass_scaling_factors,
    max_frequency_power,
};
