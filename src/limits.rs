//! Size estimates made before any large allocation, and the memory limit that refuses a problem too
//! large for the machine with a message instead of an aborted allocation or a run of hours.
//!
//! The limit is one scene key, `[limits] max_memory_gb` (default [`DEFAULT_MAX_MEMORY_GB`]); every
//! command that reads a scene takes `--set limits.max_memory_gb=…` to raise it for one invocation.
//!
//! **Counts** (spec §1.2–1.4). For a specimen of volume $V$ and surface $A$, sieve $(d_0,d_a,n_F)$,
//! aggregate fraction $v_a$ and boundary spacing $h$:
//! - particles $N_p=V_{a0}/(\pi\,\mathbb E[d^3]/6)$ with $V_{a0}=[1-(d_0/d_a)^{n_F}]\,v_aV$ (the expected
//!   count of the sieve sampling, [`crate::geometry::Fuller::expected_count`]);
//! - boundary nodes $N_b=0.62\,A/h^2$: the random sequential addition with exclusion distance $h$
//!   saturates at about $0.62/h^2$ per unit area (measured: the D = 200 mm beam of
//!   `three_point_bending_d200.toml`, 11 887 boundary nodes for $A/h^2$ = 19 111);
//! - nodes $N=N_p+N_b$, tets $6N$ (a Delaunay tetrahedralization of points in a box has about 6.5 tets
//!   per interior point, fewer near the surface; measured 5.1 on the same beam), facets $12\times$
//!   tets, DOFs $6N$.
//!
//! **Memory**, an upper-side estimate from peak resident sizes of this program:
//! $M = 64\,\text{MB} + 40\,\text{kB}\cdot N + M_{LU}$, where 40 kB per node covers the mesh, the
//! tessellation (12 facets per tet, about 6 tets per node), facet histories, the tangent pattern and
//! values and the output buffers (measured: `ldpm mesh` of the D = 200 beam peaks at 0.88 GB for 28 911
//! nodes, 30 kB per node; `ldpm run three_point_bending_small`, 881 nodes, at 0.15 GB), and, for the
//! static solvers that factorize the tangent, $M_{LU}=16\cdot 30\,n^{4/3}$ bytes for $n$ DOFs: the
//! factors of a 3D mesh ordered by nested dissection hold $O(n^{4/3})$ entries (George 1973), with the
//! constant 30 fitted on the multifrontal factors of the lattice tangents, stored as values and
//! indices. These are estimates, not bounds: they exist to refuse problems that are orders of
//! magnitude too large before the allocator aborts, so they err on the large side.
//!
//! **Explicit steps.** An explicit run moves the load factor from 0 to $\lambda_t$ at the rate
//! $v_\lambda$ after a ramp of $n_r$ steps at (on average) half that rate, so it takes
//! $N=|\lambda_t|/(|v_\lambda|\,\Delta t)+n_r/2$ steps of the stable $\Delta t$
//! ([`explicit_steps`]). A run above `[limits] max_explicit_steps` (default
//! [`DEFAULT_MAX_EXPLICIT_STEPS`]) is refused before its outputs are created, with the estimate and
//! the override. Measured: `three_point_bending_explicit_quick` takes 1443 steps
//! (Δt = 8.4e-7 s, 0.001 s of loading), the full-size explicit scenes about ten times that; 10⁷
//! steps is a thousand times the largest shipped scene, hours to days of wall time on the
//! small beam.
//!
//! **Imported meshes.** A Chrono Workbench family is sized from its files before they are parsed
//! ([`crate::io::workbench`]): the counts come from the files' line counts (one node, tet or facet
//! per line, bounded by the file lengths), and the estimate above of those nodes is checked against
//! `max_memory_gb`.

use crate::geometry::{Fuller, Specimen};

/// Default memory limit, GB: within the memory of a workstation; every shipped scene estimates below
/// it (the largest, the D = 200 mm beam, at about 6 GB).
pub const DEFAULT_MAX_MEMORY_GB: f64 = 16.0;

/// The scene key of the limit.
pub const KEY: &str = "limits.max_memory_gb";

/// Default largest estimated step count of an explicit run (see the module docs).
pub const DEFAULT_MAX_EXPLICIT_STEPS: u64 = 10_000_000;

/// The scene key of the step limit.
pub const STEPS_KEY: &str = "limits.max_explicit_steps";

/// Estimated steps of an explicit run: travel $|\lambda_t|$ of the load factor at the rate
/// $v_\lambda$ with step `dt`, after a ramp of `ramp_steps` (module docs). A real: an absurd
/// input gives a huge or infinite count (a zero rate or step gives infinity), never an overflow.
pub fn explicit_steps(lambda_travel: f64, lambda_rate: f64, dt: f64, ramp_steps: usize) -> f64 {
    let n = lambda_travel.abs() / (lambda_rate.abs() * dt) + 0.5 * ramp_steps as f64;
    if n.is_nan() { f64::INFINITY } else { n }
}

/// `Err(reason)` when `steps` exceeds `max_steps`; the reason gives the estimate, its parts and the
/// override.
pub fn check_explicit_steps(
    steps: f64,
    dt: f64,
    velocity: f64,
    max_steps: u64,
) -> Result<(), String> {
    if steps <= max_steps as f64 {
        return Ok(());
    }
    Err(format!(
        "the explicit run is estimated at {} steps (Δt = {dt:e} s at a control velocity of \
         {velocity:e} mm/s), above the limit of {max_steps} steps; raise [solver] velocity or \
         mass_scaling, lower the target, or raise the limit with `[limits] max_explicit_steps = …` \
         or `--set {STEPS_KEY}=…`",
        count(steps)
    ))
}

/// Estimated size of a problem (counts as reals: an absurd input gives a huge or infinite count, never
/// an overflow).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SizeEstimate {
    pub particles: f64,
    pub boundary_nodes: f64,
    pub nodes: f64,
    pub tets: f64,
    pub facets: f64,
    pub dofs: f64,
    /// Estimated peak memory, bytes.
    pub memory_bytes: f64,
}

/// Fixed memory of the program, bytes (binary, thread stacks, tables).
const BASE_BYTES: f64 = 64e6;
/// Memory per node, bytes (see the module docs).
const BYTES_PER_NODE: f64 = 40e3;
/// Boundary nodes per unit of $A/h^2$.
const BOUNDARY_DENSITY: f64 = 0.62;
/// Tets per node.
const TETS_PER_NODE: f64 = 6.0;
/// Constant of the factor size $30\,n^{4/3}$ entries.
const LU_FILL: f64 = 30.0;

impl SizeEstimate {
    /// Estimate for `nodes` nodes of which `boundary` on the surface; `factorized` adds the LU factors
    /// of the tangent (static solvers).
    pub fn of_nodes(particles: f64, boundary: f64, factorized: bool) -> Self {
        let nodes = particles + boundary;
        let tets = TETS_PER_NODE * nodes;
        let dofs = 6.0 * nodes;
        let lu = if factorized {
            16.0 * LU_FILL * dofs.powf(4.0 / 3.0)
        } else {
            0.0
        };
        Self {
            particles,
            boundary_nodes: boundary,
            nodes,
            tets,
            facets: 12.0 * tets,
            dofs,
            memory_bytes: BASE_BYTES + BYTES_PER_NODE * nodes + lu,
        }
    }

    /// Estimate of a generated specimen (see the module docs for the counts).
    pub fn of_specimen(
        specimen: &Specimen,
        fuller: &Fuller,
        aggregate_fraction: f64,
        spacing: f64,
        factorized: bool,
    ) -> Self {
        let v = specimen.analytic_volume();
        let particles = fuller.expected_count(fuller.simulated_volume(aggregate_fraction, v));
        let boundary = BOUNDARY_DENSITY * surface_area(specimen) / (spacing * spacing);
        let sanitize = |x: f64| {
            if x.is_nan() {
                f64::INFINITY
            } else {
                x.max(0.0)
            }
        };
        Self::of_nodes(sanitize(particles), sanitize(boundary), factorized)
    }

    /// Estimated memory, GB.
    pub fn memory_gb(&self) -> f64 {
        self.memory_bytes / 1e9
    }

    /// `Err(reason)` when the estimate exceeds `max_memory_gb`; the reason gives the estimate and
    /// the override.
    pub fn check(&self, max_memory_gb: f64) -> Result<(), String> {
        self.exceeds(
            max_memory_gb,
            &format!(
                "{} particles + {} boundary nodes = {} nodes",
                count(self.particles),
                count(self.boundary_nodes),
                count(self.nodes)
            ),
            "coarsen the particles (d0) or the specimen",
        )
    }

    /// [`Self::check`] for a mesh read from files, whose node count is the files' and not an
    /// estimate from particle sizes: the remedy is a coarser mesh.
    pub fn check_imported(&self, max_memory_gb: f64) -> Result<(), String> {
        self.exceeds(
            max_memory_gb,
            &format!("{} nodes (from the files)", count(self.nodes)),
            "use a coarser mesh",
        )
    }

    fn exceeds(&self, max_memory_gb: f64, nodes: &str, remedy: &str) -> Result<(), String> {
        if self.memory_gb() <= max_memory_gb {
            return Ok(());
        }
        Err(format!(
            "the problem is estimated at {nodes}, {} tets, {} facets, {} DOFs and {} GB of memory, \
             above the limit of {max_memory_gb} GB; {remedy}, or raise the limit with `[limits] \
             max_memory_gb = …` or `--set {KEY}=…`",
            count(self.tets),
            count(self.facets),
            count(self.dofs),
            gb(self.memory_gb()),
        ))
    }
}

/// Checks a memory limit value itself.
pub fn check_limit(max_memory_gb: f64) -> Result<(), String> {
    if max_memory_gb.is_finite() && max_memory_gb > 0.0 {
        Ok(())
    } else {
        Err(format!("{max_memory_gb} must be finite and > 0 (GB)"))
    }
}

fn count(x: f64) -> String {
    if x < 1e7 {
        format!("{:.0}", x)
    } else {
        format!("{x:.2e}")
    }
}

fn gb(x: f64) -> String {
    if x < 1e4 {
        format!("{x:.2}")
    } else {
        format!("{x:.2e}")
    }
}

/// Surface area of the exact shape, mm².
pub fn surface_area(s: &Specimen) -> f64 {
    use std::f64::consts::PI;
    match *s {
        Specimen::Prism { size } | Specimen::Plate { size } => {
            2.0 * (size[0] * size[1] + size[1] * size[2] + size[2] * size[0])
        }
        Specimen::NotchedBeam {
            depth,
            thickness,
            length,
            ..
        } => 2.0 * (length * thickness + thickness * depth + depth * length),
        Specimen::Cylinder { diameter, height } => {
            PI * diameter * height + 0.5 * PI * diameter * diameter
        }
        Specimen::Disc {
            diameter,
            thickness,
            ..
        } => PI * diameter * thickness + 0.5 * PI * diameter * diameter,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The counts of the D = 200 mm beam (d0 = 4, da = 8, v_a = 0.7, h = 4.4): measured 17 024
    /// particles and 11 887 boundary nodes (`ldpm mesh three_point_bending_d200.toml`). The
    /// particle count is the expectation of the sampling (the realization differs by placement
    /// losses and sampling noise, a few per cent); the boundary density is calibrated on this beam,
    /// so only rounding of the 0.62 separates them.
    #[test]
    fn counts_of_the_d200_beam() {
        let s = Specimen::NotchedBeam {
            depth: 200.0,
            thickness: 50.0,
            length: 700.0,
            span: 500.0,
            notch_depth: 100.0,
        };
        let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
        let e = SizeEstimate::of_specimen(&s, &f, 0.7, 4.4, true);
        assert!((e.particles / 17_024.0 - 1.0).abs() < 0.05, "{e:?}");
        assert!((e.boundary_nodes / 11_887.0 - 1.0).abs() < 0.01, "{e:?}");
        assert!(e.check(DEFAULT_MAX_MEMORY_GB).is_ok(), "{e:?}");
    }

    #[test]
    fn absurd_sizes_are_refused_naming_the_key() {
        let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
        let s = Specimen::Prism { size: [1e308; 3] };
        let e = SizeEstimate::of_specimen(&s, &f, 0.7, 4.4, false);
        let msg = e.check(DEFAULT_MAX_MEMORY_GB).unwrap_err();
        assert!(msg.contains(KEY) && msg.contains("max_memory_gb"), "{msg}");
        let tiny = Fuller::new(1e-6, 8.0, 0.5).unwrap();
        let s = Specimen::Prism { size: [30.0; 3] };
        assert!(
            SizeEstimate::of_specimen(&s, &tiny, 0.7, 4.4, false)
                .check(DEFAULT_MAX_MEMORY_GB)
                .is_err()
        );
        assert!(check_limit(-1.0).is_err() && check_limit(f64::NAN).is_err());
    }

    #[test]
    fn explicit_step_estimates_name_the_override() {
        // 0.15 mm at 15 mm/s with Δt = 1e-6 s: 1e4 steps, plus half the 500-step ramp.
        let n = explicit_steps(0.15, 15.0, 1e-6, 500);
        assert!((n - 10_250.0).abs() < 1e-6, "{n}");
        assert!(check_explicit_steps(n, 1e-6, 15.0, DEFAULT_MAX_EXPLICIT_STEPS).is_ok());
        let huge = explicit_steps(1e308, 15.0, 1e-6, 500);
        let msg = check_explicit_steps(huge, 1e-6, 15.0, DEFAULT_MAX_EXPLICIT_STEPS).unwrap_err();
        assert!(msg.contains(STEPS_KEY) && msg.contains("steps"), "{msg}");
        assert_eq!(explicit_steps(1.0, 0.0, 1e-6, 0), f64::INFINITY);
        assert_eq!(explicit_steps(0.0, 0.0, 0.0, 0), f64::INFINITY);
        assert!(check_explicit_steps(f64::INFINITY, 1e-6, 0.0, u64::MAX).is_err());
    }

    #[test]
    fn imported_meshes_are_refused_with_their_own_remedy() {
        // 10⁵ nodes with factors: about 4 GB, above 1 GB.
        let e = SizeEstimate::of_nodes(1e5, 0.0, true);
        let generated = e.check(1.0).unwrap_err();
        let imported = e.check_imported(1.0).unwrap_err();
        assert!(generated.contains("particles (d0)"), "{generated}");
        assert!(
            imported.contains("100000 nodes (from the files)"),
            "{imported}"
        );
        assert!(imported.contains("coarser mesh"), "{imported}");
        assert!(!imported.contains("d0") && !imported.contains("boundary nodes"));
        assert!(imported.contains(KEY), "{imported}");
        assert!(e.check_imported(1e3).is_ok());
    }
}
