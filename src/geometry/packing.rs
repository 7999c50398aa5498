//! Larger-first random placement of the particles (spec §1.4).
//!
//! For each diameter, largest first, centres are drawn uniformly in the solid until one is accepted:
//! 1. no overlap with placed particles, $|x-x_k|\ge 1.1\,(r+r_k)$ (LDPMLab's multiplicative rule);
//! 2. off the surface nodes, $|x-x_b| \ge r + 0.55\,d_0$ for every boundary node $x_b$ (Chrono rule);
//! 3. inside with a gap to the surface, distance to every face plane $\ge 1.1\,r$ (PROPOSAL: the
//!    factor of rule 1 applied to the surface), so no particle touches or crosses the surface.
//!
//! Neighbours are found through a hash grid of cell side $1.1\,d_a$, which bounds both interaction
//! distances (27 cells per test). A particle gets at most `max_trials` draws; one that cannot be
//! placed is skipped (the smaller ones after it may still fit), and after [`MAX_FAILURES`] skipped
//! particles placement stops; the caller reports the achieved volume fraction (never a hang: the
//! work is bounded by (particles + `MAX_FAILURES`) · `max_trials` draws).

use super::grid::{HashGrid, dist2};
use super::sieve::unit;
use super::specimen::Solid;
use rand::RngCore;

/// Particles that may fail placement before it stops.
pub const MAX_FAILURES: usize = 10;

/// Placement rules (spec §1.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackingRules {
    /// Minimum simulated diameter $d_0$ (sets the boundary clearance $0.55\,d_0$).
    pub d0: f64,
    /// Largest diameter $d_a$ (sets the grid cell).
    pub da: f64,
    /// Draws per particle before giving up.
    pub max_trials: u64,
}

/// Result of the placement.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Packing {
    /// Centres and diameters of the placed particles, largest first.
    pub centres: Vec<[f64; 3]>,
    pub diameters: Vec<f64>,
    /// Number of particles that could not be placed (0 if all were): skipped ones plus those never
    /// tried because placement stopped.
    pub unplaced: usize,
    /// Whether placement stopped early after [`MAX_FAILURES`] failures.
    pub stopped: bool,
    /// Total draws.
    pub trials: u64,
}

/// Places `diameters` (sorted largest first) in `solid` away from `boundary` nodes.
pub fn place(
    solid: &Solid,
    boundary: &[[f64; 3]],
    diameters: &[f64],
    rules: &PackingRules,
    rng: &mut impl RngCore,
) -> Packing {
    let (lo, hi) = solid.bounds();
    let cell = 1.1 * rules.da.max(diameters.first().copied().unwrap_or(0.0));
    let mut grid = HashGrid::new(lo, hi, cell);
    // Boundary nodes are stored with radius −1 as a tag (particles have radius > 0).
    for b in boundary {
        grid.insert(*b, -1.0);
    }
    let clear_b = 0.55 * rules.d0;
    let mut out = Packing::default();
    let mut failures = 0;
    for (n, &d) in diameters.iter().enumerate() {
        let r = 0.5 * d;
        let margin = 1.1 * r;
        let mut placed = false;
        for _ in 0..rules.max_trials {
            out.trials += 1;
            let x = [0, 1, 2].map(|k| lo[k] + margin + unit(rng) * (hi[k] - lo[k] - 2.0 * margin));
            if solid.inner_distance(&x) < margin {
                continue;
            }
            let clash = grid.any_near(&x, |y, ry| {
                let lim = if ry < 0.0 {
                    r + clear_b
                } else {
                    1.1 * (r + ry)
                };
                dist2(&x, y) < lim * lim
            });
            if !clash {
                grid.insert(x, r);
                out.centres.push(x);
                out.diameters.push(d);
                placed = true;
                break;
            }
        }
        if !placed {
            failures += 1;
            if failures >= MAX_FAILURES {
                out.stopped = true;
                out.unplaced = failures - 1 + (diameters.len() - n);
                return out;
            }
        }
    }
    out.unplaced = failures;
    out
}
