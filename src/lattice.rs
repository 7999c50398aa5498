//! Small structured lattices: a box of `cells[0]×cells[1]×cells[2]` cubes, each split into the six
//! Kuhn tetrahedra around its main diagonal (a conforming triangulation), with interior nodes
//! jittered by a seeded portable RNG. Used by examples, tests and benches that need a tessellated
//! lattice without running the particle generator.
//!
//! Interior nodes get the particle diameter `0.25·h` ($h$ = smallest cell edge), surface nodes are
//! zero-radius boundary nodes and stay on the box faces, so the tets tile the box exactly. With jitter
//! $j\le0.2$ (fraction of $h$ per coordinate) neighbouring particles never overlap.

use crate::error::MeshError;
use crate::mesh::{Node, TetMesh};
use crate::tessellation::{Tessellation, TessellationOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Nodes and Kuhn tets of a jittered box grid.
pub fn block_mesh(
    cells: [usize; 3],
    size: [f64; 3],
    jitter: f64,
    seed: u64,
) -> Result<TetMesh, MeshError> {
    if cells.contains(&0) {
        return Err(MeshError::Invalid(format!(
            "cells {cells:?}: every count must be ≥ 1"
        )));
    }
    if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err(MeshError::Invalid(format!(
            "size {size:?}: every side must be > 0"
        )));
    }
    if !(0.0..=0.2).contains(&jitter) {
        return Err(MeshError::Invalid(format!(
            "jitter {jitter}: must be in [0, 0.2]"
        )));
    }
    let h = [
        size[0] / cells[0] as f64,
        size[1] / cells[1] as f64,
        size[2] / cells[2] as f64,
    ];
    let hmin = h[0].min(h[1]).min(h[2]);
    let np = [cells[0] + 1, cells[1] + 1, cells[2] + 1];
    let id = |i: usize, j: usize, k: usize| (i + np[0] * (j + np[1] * k)) as u32;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut nodes = Vec::with_capacity(np[0] * np[1] * np[2]);
    for k in 0..np[2] {
        for j in 0..np[1] {
            for i in 0..np[0] {
                let ijk = [i, j, k];
                let on_surface = (0..3).any(|a| ijk[a] == 0 || ijk[a] == cells[a]);
                let mut x = [i as f64 * h[0], j as f64 * h[1], k as f64 * h[2]];
                if !on_surface {
                    for a in 0..3 {
                        x[a] += jitter * hmin * (2.0 * rng.random::<f64>() - 1.0);
                    }
                }
                nodes.push(Node {
                    x,
                    diameter: if on_surface { 0.0 } else { 0.25 * hmin },
                    is_boundary: on_surface,
                });
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * cells[0] * cells[1] * cells[2]);
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                for p in PERMS {
                    let mut c = [i, j, k];
                    let mut t = [id(c[0], c[1], c[2]); 4];
                    for (s, &axis) in p.iter().enumerate() {
                        c[axis] += 1;
                        t[s + 1] = id(c[0], c[1], c[2]);
                    }
                    tets.push(t);
                }
            }
        }
    }
    TetMesh::new(nodes, tets)
}

/// Tessellated jittered box lattice (see [`block_mesh`]).
pub fn block_lattice(
    cells: [usize; 3],
    size: [f64; 3],
    jitter: f64,
    seed: u64,
) -> Result<Tessellation, MeshError> {
    Tessellation::new(
        block_mesh(cells, size, jitter, seed)?,
        &TessellationOptions::default(),
    )
}
