//! The LDPM geometry generator (spec §1.1–1.5, §1.9): Fuller particle sizes, boundary nodes, seeded
//! larger-first placement, Delaunay tetrahedralization, and the notch of bending beams.
//!
//! Pipeline of [`generate`]:
//! 1. aggregate fraction $v_a$ (given or from the mix) and simulated volume
//!    $V_{a0}=[1-(d_0/d_a)^{n_F}]\,v_aV$ with $V$ the meshed volume ([`sieve`]);
//! 2. diameters drawn from the Fuller number density until $V_{a0}$ is filled, largest first;
//! 3. boundary nodes on the surface ([`boundary`]), zero diameter;
//! 4. particles placed larger first without overlap ([`packing`]);
//! 5. all nodes renumbered along a Hilbert curve (neighbouring nodes get neighbouring ids), then
//!    Delaunay-tetrahedralized ([`crate::tessellation::delaunay`]); the hull is the specimen because
//!    every hull vertex of the convex solid is a boundary node; the tets are then sorted along the
//!    same curve by their vertex centroids, so the per-tet loops (residual, tangent, explicit step)
//!    walk the node arrays nearly in order.
//!
//! Randomness comes from one ChaCha8 generator seeded with the scene seed, with separate streams for
//! the sizes (1), the boundary nodes (2) and the placement (3): the same seed gives the same mesh on
//! every platform. The notch (spec §1.5) is applied after the tessellation by [`notch_facets`].

pub mod boundary;
pub mod grid;
pub mod packing;
pub mod sieve;
pub mod specimen;

pub use sieve::{AggregateVolume, Fuller};
pub use specimen::{Notch, Solid, Specimen};

use crate::error::GeometryError;
use crate::mesh::{Node, TetMesh};
use crate::tessellation::delaunay::{self, DelaunayOptions};
use crate::tessellation::{Facet, Tessellation, TessellationOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Everything [`generate`] needs.
#[derive(Clone, Debug, PartialEq)]
pub struct GeometrySpec {
    pub specimen: Specimen,
    /// Sieve curve ($d_0$, $d_a$, $n_F$).
    pub fuller: Fuller,
    /// Aggregate volume fraction or mix.
    pub aggregate: AggregateVolume,
    /// Boundary node spacing $h$; `None` = $1.1\,d_0$ (LDPMLab).
    pub boundary_spacing: Option<f64>,
    /// Draws per particle before placement stops.
    pub max_trials: u64,
    /// Largest estimated memory, GB ([`crate::limits`]); [`generate`] refuses a larger specimen
    /// before drawing a particle.
    pub max_memory_gb: f64,
}

impl GeometrySpec {
    /// A spec with the defaults for spacing and trials.
    pub fn new(specimen: Specimen, fuller: Fuller, aggregate: AggregateVolume) -> Self {
        Self {
            specimen,
            fuller,
            aggregate,
            boundary_spacing: None,
            max_trials: 100_000,
            max_memory_gb: crate::limits::DEFAULT_MAX_MEMORY_GB,
        }
    }

    /// Boundary node spacing in use.
    pub fn spacing(&self) -> f64 {
        self.boundary_spacing.unwrap_or(1.1 * self.fuller.d0)
    }
}

/// Figures of a generated mesh (written to `mesh.json` by `ldpm mesh`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct GenerationStats {
    pub shape: String,
    pub seed: u64,
    pub particles: usize,
    pub particles_requested: usize,
    pub boundary_nodes: usize,
    pub nodes: usize,
    pub tets: usize,
    /// Volume of the meshed (polyhedral) solid, mm³.
    pub specimen_volume: f64,
    /// Volume of the exact curved shape, mm³ (equal to `specimen_volume` for boxes).
    pub specimen_volume_analytic: f64,
    /// Sum of the tet volumes.
    pub tet_volume_sum: f64,
    /// Largest distance between a polygon side and the circle it replaces, mm (0 for boxes).
    pub max_chord_deviation: f64,
    pub boundary_spacing: f64,
    /// Aggregate fraction $v_a$ asked for (given or from the mix).
    pub aggregate_fraction_target: f64,
    /// Achieved $v_a$: placed particle volume / ($[1-(d_0/d_a)^{n_F}]\,V$).
    pub aggregate_fraction_achieved: f64,
    /// Placed particle volume / specimen volume.
    pub particle_volume_fraction: f64,
    /// Whether every drawn particle was placed.
    pub placement_complete: bool,
    pub placement_trials: u64,
    /// Tets below $10^{-10}$ × the mean volume (spec §1.5).
    pub slivers: usize,
    pub min_tet_volume: f64,
    pub hull_faces: usize,
    pub seconds_sizes: f64,
    pub seconds_boundary: f64,
    pub seconds_packing: f64,
    pub seconds_delaunay: f64,
    pub warnings: Vec<String>,
}

/// A generated specimen mesh.
#[derive(Clone, Debug)]
pub struct Generated {
    pub mesh: TetMesh,
    pub specimen: Specimen,
    pub solid: Solid,
    pub stats: GenerationStats,
}

/// Generates the nodes and the Delaunay tets of a specimen (deterministic in `seed`).
pub fn generate(spec: &GeometrySpec, seed: u64) -> Result<Generated, GeometryError> {
    spec.specimen.validate()?;
    let f = Fuller::new(spec.fuller.d0, spec.fuller.da, spec.fuller.n)?;
    let va = spec.aggregate.fraction()?;
    let h = spec.spacing();
    if !(h.is_finite() && h > 0.0) {
        return Err(GeometryError::BadParameter {
            name: "boundary_spacing",
            value: h,
            reason: "must be finite and > 0".into(),
        });
    }
    if spec.max_trials == 0 {
        return Err(GeometryError::BadParameter {
            name: "max_trials",
            value: 0.0,
            reason: "must be ≥ 1".into(),
        });
    }
    crate::limits::SizeEstimate::of_specimen(&spec.specimen, &f, va, h, false)
        .check(spec.max_memory_gb)
        .map_err(|reason| GeometryError::BadParameter {
            name: "max_memory_gb",
            value: spec.max_memory_gb,
            reason,
        })?;
    let solid = spec.specimen.solid(h);
    let (lo, hi) = solid.bounds();
    let min_extent = (0..3).map(|k| hi[k] - lo[k]).fold(f64::INFINITY, f64::min);
    if min_extent < 2.0 * h {
        return Err(GeometryError::Invalid(format!(
            "the specimen ({min_extent} mm across) must be at least two boundary spacings ({h} mm) thick"
        )));
    }
    let volume = solid.volume();
    let mut stats = GenerationStats {
        shape: spec.specimen.shape_name().into(),
        seed,
        specimen_volume: volume,
        specimen_volume_analytic: spec.specimen.analytic_volume(),
        boundary_spacing: h,
        aggregate_fraction_target: va,
        ..Default::default()
    };
    if let Specimen::Cylinder { diameter, .. } | Specimen::Disc { diameter, .. } = spec.specimen {
        stats.max_chord_deviation = solid.chord_deviation(0.5 * diameter);
    }

    let t = Instant::now();
    let stream = |s: u64| {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        r.set_stream(s);
        r
    };
    let mut rng = stream(1);
    let va0 = f.simulated_volume(va, volume);
    let diameters = f.sample(va0, &mut rng);
    stats.particles_requested = diameters.len();
    stats.seconds_sizes = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut rng = stream(2);
    let bnodes = boundary::boundary_nodes(&solid, h, &mut rng);
    stats.boundary_nodes = bnodes.len();
    stats.seconds_boundary = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut rng = stream(3);
    let rules = packing::PackingRules {
        d0: f.d0,
        da: f.da,
        max_trials: spec.max_trials,
    };
    let pack = packing::place(&solid, &bnodes, &diameters, &rules, &mut rng);
    stats.seconds_packing = t.elapsed().as_secs_f64();
    stats.particles = pack.centres.len();
    stats.placement_trials = pack.trials;
    stats.placement_complete = pack.unplaced == 0;
    let placed: f64 = pack
        .diameters
        .iter()
        .map(|d| std::f64::consts::PI * d * d * d / 6.0)
        .sum();
    stats.particle_volume_fraction = placed / volume;
    stats.aggregate_fraction_achieved = placed / (f.simulated_share() * volume);
    if pack.unplaced > 0 {
        stats.warnings.push(format!(
            "{} of {} particles could not be placed ({} draws each{}): aggregate fraction {:.4} of {:.4} achieved",
            pack.unplaced,
            diameters.len(),
            spec.max_trials,
            if pack.stopped {
                format!("; placement stopped after {} failures", packing::MAX_FAILURES)
            } else {
                String::new()
            },
            stats.aggregate_fraction_achieved,
            va
        ));
    }

    let t = Instant::now();
    let mut nodes: Vec<Node> = pack
        .centres
        .iter()
        .zip(&pack.diameters)
        .map(|(x, &d)| Node {
            x: *x,
            diameter: d,
            is_boundary: false,
        })
        .chain(bnodes.iter().map(|x| Node {
            x: *x,
            diameter: 0.0,
            is_boundary: true,
        }))
        .collect();
    let xs: Vec<[f64; 3]> = nodes.iter().map(|n| n.x).collect();
    let order = delaunay::hilbert::hilbert_order(&xs);
    nodes = order.iter().map(|&i| nodes[i as usize]).collect();
    let xs: Vec<[f64; 3]> = nodes.iter().map(|n| n.x).collect();
    let del = delaunay::tetrahedralize(
        &xs,
        &DelaunayOptions {
            seed,
            ..Default::default()
        },
    )?;
    stats.seconds_delaunay = t.elapsed().as_secs_f64();
    stats.slivers = del.slivers.len();
    stats.min_tet_volume = del.min_volume;
    stats.hull_faces = del.hull_faces;
    if !del.slivers.is_empty() {
        stats.warnings.push(format!(
            "{} sliver tets (volume below 1e-10 of the mean {:e} mm³), smallest {:e} mm³",
            del.slivers.len(),
            del.mean_volume,
            del.min_volume
        ));
    }
    // Tets along the nodes' curve (once, at setup): the per-tet loops then read nearby nodes.
    let tets = delaunay::hilbert::tet_order(&xs, &del.tets)
        .into_iter()
        .map(|t| del.tets[t as usize])
        .collect();
    let mesh = TetMesh::new(nodes, tets)?;
    stats.nodes = mesh.n_nodes();
    stats.tets = mesh.tets.len();
    stats.tet_volume_sum = mesh.volume();
    Ok(Generated {
        mesh,
        specimen: spec.specimen.clone(),
        solid,
        stats,
    })
}

/// Removes the facets whose lattice element crosses the notch (spec §1.5); returns how many.
pub fn notch_facets(tess: &mut Tessellation, notch: &Notch) -> usize {
    let xs: Vec<[f64; 3]> = tess.mesh.nodes.iter().map(|n| n.x).collect();
    let before = tess.n_facets();
    tess.retain_facets(|f: &Facet| !notch.cuts(&xs[f.i as usize], &xs[f.j as usize]));
    before - tess.n_facets()
}

impl Generated {
    /// Tessellates the mesh (boundary nodes with radius 0, spec §1.3) and cuts the notch, if any.
    /// Returns the tessellation and the number of facets removed by the notch.
    pub fn tessellate(&self) -> Result<(Tessellation, usize), GeometryError> {
        let mut tess = Tessellation::new(self.mesh.clone(), &TessellationOptions::default())?;
        let removed = match self.specimen.notch() {
            Some(n) => notch_facets(&mut tess, &n),
            None => 0,
        };
        Ok((tess, removed))
    }
}
