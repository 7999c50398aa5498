//! Boundary nodes on the specimen surface (spec §1.3).
//!
//! Box-like solids (LDPMLab recipe): the 8 corners; then random points on each of the 12 edges; then
//! random points on each of the 6 faces; a candidate is accepted only if it is at least $h$ from every
//! node accepted before (default $h = 1.1\,d_0$). Each edge gets $20\,L/h$ candidates and each face
//! $20\,A/h^2$ (random sequential addition run to within a few per cent of saturation: the accepted
//! nodes are then 1–2 $h$ apart). Nodes on a face have the face coordinate exactly, so every face is
//! exactly planar and the Delaunay hull is exactly the box.
//!
//! Prisms over a polygon (cylinders, discs): the polygon vertices (sides ≤ h) on $n_z+1$ layers
//! $z_k = kH/n_z$, $n_z=\lceil H/h\rceil$ (a structured grid on the lateral faces; vertical lines share x
//! and y exactly, so each lateral face is exactly planar), then random points on the two caps with
//! the same spacing rule, at least $h/2$ inside the rim, $20\,A/h^2$ candidates per cap.

use super::grid::{HashGrid, dist2};
use super::sieve::unit;
use super::specimen::Solid;
use rand::RngCore;

/// Candidates per unit of $L/h$ (edges) or $A/h^2$ (faces).
const CANDIDATES: f64 = 20.0;

/// Boundary nodes of `solid` with minimum spacing `h`.
pub fn boundary_nodes(solid: &Solid, h: f64, rng: &mut impl RngCore) -> Vec<[f64; 3]> {
    let (lo, hi) = solid.bounds();
    let mut grid = HashGrid::new(lo, hi, h);
    match solid {
        Solid::Box { hi } => box_nodes(*hi, h, &mut grid, rng),
        Solid::Extruded { outline, height } => {
            extruded_nodes(outline, *height, h, solid, &mut grid, rng)
        }
    }
    grid.points
}

fn try_add(grid: &mut HashGrid, x: [f64; 3], h: f64) -> bool {
    let h2 = h * h;
    if grid.any_near(&x, |y, _| dist2(&x, y) < h2) {
        return false;
    }
    grid.insert(x, 0.0);
    true
}

fn box_nodes(hi: [f64; 3], h: f64, grid: &mut HashGrid, rng: &mut impl RngCore) {
    for c in 0..8 {
        let x = [0, 1, 2].map(|k| if c >> k & 1 == 1 { hi[k] } else { 0.0 });
        grid.insert(x, 0.0);
    }
    // Edges: along axis a, at the two fixed coordinates of the other axes.
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for e in 0..4 {
            let vb = if e & 1 == 1 { hi[b] } else { 0.0 };
            let vc = if e & 2 == 2 { hi[c] } else { 0.0 };
            let n = (CANDIDATES * hi[a] / h).ceil() as usize;
            for _ in 0..n {
                let mut x = [0.0; 3];
                x[a] = unit(rng) * hi[a];
                x[b] = vb;
                x[c] = vc;
                if x[a] > 0.0 {
                    try_add(grid, x, h);
                }
            }
        }
    }
    // Faces: normal axis a at 0 or hi[a].
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0.0, hi[a]] {
            let n = (CANDIDATES * hi[b] * hi[c] / (h * h)).ceil() as usize;
            for _ in 0..n {
                let mut x = [0.0; 3];
                x[a] = side;
                x[b] = unit(rng) * hi[b];
                x[c] = unit(rng) * hi[c];
                if x[b] > 0.0 && x[c] > 0.0 {
                    try_add(grid, x, h);
                }
            }
        }
    }
}

fn extruded_nodes(
    outline: &[[f64; 2]],
    height: f64,
    h: f64,
    solid: &Solid,
    grid: &mut HashGrid,
    rng: &mut impl RngCore,
) {
    let nz = ((height / h).ceil() as usize).max(1);
    for k in 0..=nz {
        let z = if k == nz {
            height
        } else {
            height * k as f64 / nz as f64
        };
        for p in outline {
            grid.insert([p[0], p[1], z], 0.0);
        }
    }
    let (lo, hi) = solid.bounds();
    let area = super::specimen::polygon_area(outline);
    let n = (CANDIDATES * area / (h * h)).ceil() as usize;
    for z in [0.0, height] {
        for _ in 0..n {
            let x = [
                lo[0] + unit(rng) * (hi[0] - lo[0]),
                lo[1] + unit(rng) * (hi[1] - lo[1]),
                z,
            ];
            // Distance to the rim in the plane of the cap (the z term of inner_distance is 0 here).
            let rim = solid.inner_distance(&[x[0], x[1], 0.5 * height]);
            if rim >= 0.5 * h {
                try_add(grid, x, h);
            }
        }
    }
}
