//! Validation of imported meshes (node/tet CSV, Chrono Workbench files) beyond what
//! [`crate::mesh::TetMesh::new`] checks per tet (finite coordinates, ids in range, no repeated vertex,
//! no degenerate volume; negative tets reoriented). A generated mesh is a Delaunay tetrahedralization
//! and satisfies all of this by construction; a file may not. Spec §1.4 requires the tets to tile
//! the specimen: every point inside belongs to exactly one tet.
//!
//! [`check_topology`] refuses, each with an error naming the node or the tet (and, through the
//! readers, the file and the line):
//! - **duplicate nodes**: two nodes closer than $10^{-9}$ of the bounding-box diagonal (the print
//!   precision of the Workbench node file is $5\times10^{-10}$ relative, so distinct nodes of a valid
//!   file are far apart on this scale). Found with a hash of cells of that size and their 26
//!   neighbours, $O(N)$;
//! - **nodes in no tet**: a node without a tet has no stiffness (a singular tangent);
//! - **duplicate tets**: the same four vertices in two rows;
//! - **non-manifold faces**: a triangle shared by more than two tets;
//! - **overlapping tets across a face**: the two tets of a shared face must lie on opposite sides of
//!   it (the signed volumes of the face with each opposite vertex have opposite signs);
//! - **overlapping tets elsewhere**: the centroid of a tet strictly inside another tet (barycentric
//!   coordinates all above $10^{-9}$), found through a uniform grid of cells of the mean edge length
//!   holding each tet's bounding box. Two overlapping tets that share no face and whose centroids
//!   both lie outside the other are not caught by this test; the face test and this one catch every
//!   overlap of a shifted or duplicated part of a mesh. A mesh whose tets would fill the grid more
//!   than 64 times over (sizes far from the mean) skips this test, so the work stays linear.

use crate::error::MeshError;
use crate::mesh::{TetMesh, signed_volume};
use std::collections::HashMap;

/// Figures of a passed check.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct TopologyChecks {
    /// Faces shared by two tets.
    pub interior_faces: usize,
    /// Faces of one tet only (the surface).
    pub boundary_faces: usize,
}

/// Relative distance below which two nodes are the same node.
pub const DUPLICATE_NODE_TOL: f64 = 1e-9;

/// Checks an imported mesh (see the module docs).
pub fn check_topology(mesh: &TetMesh) -> Result<TopologyChecks, MeshError> {
    duplicate_nodes(mesh)?;
    let mut used = vec![false; mesh.n_nodes()];
    for t in &mesh.tets {
        for &v in t {
            used[v as usize] = true;
        }
    }
    if let Some(i) = used.iter().position(|u| !u) {
        return Err(MeshError::BadNode {
            node: i,
            reason: "belongs to no tet (a node without stiffness)".into(),
        });
    }
    let mut seen: HashMap<[u32; 4], usize> = HashMap::with_capacity(mesh.tets.len());
    for (k, t) in mesh.tets.iter().enumerate() {
        let mut s = *t;
        s.sort_unstable();
        if let Some(&first) = seen.get(&s) {
            return Err(MeshError::BadTet {
                tet: k,
                reason: format!("duplicate of tet {first} (the same four nodes)"),
            });
        }
        seen.insert(s, k);
    }
    drop(seen);
    let checks = faces(mesh)?;
    centroid_overlaps(mesh)?;
    Ok(checks)
}

fn bounds(mesh: &TetMesh) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for n in &mesh.nodes {
        for k in 0..3 {
            lo[k] = lo[k].min(n.x[k]);
            hi[k] = hi[k].max(n.x[k]);
        }
    }
    (lo, hi)
}

fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]) * (a[k] - b[k])).sum()
}

fn duplicate_nodes(mesh: &TetMesh) -> Result<(), MeshError> {
    if mesh.nodes.is_empty() {
        return Ok(());
    }
    let (lo, hi) = bounds(mesh);
    let diag = dist2(&lo, &hi).sqrt();
    let tol = DUPLICATE_NODE_TOL * diag.max(f64::MIN_POSITIVE);
    let cell = |x: &[f64; 3]| -> [i64; 3] {
        // Saturating float-to-int casts: far-away coordinates only share a cell with far-away ones.
        std::array::from_fn(|k| ((x[k] - lo[k]) / tol).floor() as i64)
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(mesh.n_nodes());
    for (i, n) in mesh.nodes.iter().enumerate() {
        let c = cell(&n.x);
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let key = [
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ];
                    if let Some(list) = grid.get(&key) {
                        for &j in list {
                            if dist2(&mesh.nodes[j as usize].x, &n.x) <= tol * tol {
                                return Err(MeshError::BadNode {
                                    node: i,
                                    reason: format!(
                                        "duplicate of node {j} (closer than {tol:e} mm, \
                                         {DUPLICATE_NODE_TOL:e} of the mesh's diagonal)"
                                    ),
                                });
                            }
                        }
                    }
                }
            }
        }
        grid.entry(c).or_default().push(i as u32);
    }
    Ok(())
}

/// The four faces of a tet as (vertices of the face, opposite vertex).
fn tet_faces(t: &[u32; 4]) -> [([u32; 3], u32); 4] {
    [
        ([t[1], t[2], t[3]], t[0]),
        ([t[0], t[2], t[3]], t[1]),
        ([t[0], t[1], t[3]], t[2]),
        ([t[0], t[1], t[2]], t[3]),
    ]
}

fn faces(mesh: &TetMesh) -> Result<TopologyChecks, MeshError> {
    // Sorted face → (first tet, its opposite vertex, count).
    let mut map: HashMap<[u32; 3], (usize, u32, u8)> = HashMap::with_capacity(2 * mesh.tets.len());
    let x = |v: u32| mesh.nodes[v as usize].x;
    for (k, t) in mesh.tets.iter().enumerate() {
        for (f, opp) in tet_faces(t) {
            let mut s = f;
            s.sort_unstable();
            match map.get_mut(&s) {
                None => {
                    map.insert(s, (k, opp, 1));
                }
                Some(e) => {
                    if e.2 >= 2 {
                        return Err(MeshError::BadTet {
                            tet: k,
                            reason: format!(
                                "face ({}, {}, {}) is shared by more than two tets \
                                 (non-manifold; one of them is tet {})",
                                s[0], s[1], s[2], e.0
                            ),
                        });
                    }
                    let a = signed_volume(&x(s[0]), &x(s[1]), &x(s[2]), &x(e.1));
                    let b = signed_volume(&x(s[0]), &x(s[1]), &x(s[2]), &x(opp));
                    if a.signum() == b.signum() {
                        return Err(MeshError::BadTet {
                            tet: k,
                            reason: format!(
                                "overlaps tet {}: both lie on the same side of their shared face \
                                 ({}, {}, {})",
                                e.0, s[0], s[1], s[2]
                            ),
                        });
                    }
                    e.2 += 1;
                }
            }
        }
    }
    let interior = map.values().filter(|e| e.2 == 2).count();
    Ok(TopologyChecks {
        interior_faces: interior,
        boundary_faces: map.len() - interior,
    })
}

/// Barycentric test: is `p` strictly inside the (positively oriented) tet `t`?
fn strictly_inside(mesh: &TetMesh, t: &[u32; 4], p: &[f64; 3]) -> bool {
    let v = t.map(|i| mesh.nodes[i as usize].x);
    let vol = signed_volume(&v[0], &v[1], &v[2], &v[3]);
    let eps = 1e-9 * vol;
    signed_volume(p, &v[1], &v[2], &v[3]) > eps
        && signed_volume(&v[0], p, &v[2], &v[3]) > eps
        && signed_volume(&v[0], &v[1], p, &v[3]) > eps
        && signed_volume(&v[0], &v[1], &v[2], p) > eps
}

fn centroid_overlaps(mesh: &TetMesh) -> Result<(), MeshError> {
    let nt = mesh.tets.len();
    if nt < 2 {
        return Ok(());
    }
    let (lo, hi) = bounds(mesh);
    let x = |v: u32| mesh.nodes[v as usize].x;
    let mut edge = 0.0;
    for t in &mesh.tets {
        edge += dist2(&x(t[0]), &x(t[1])).sqrt();
    }
    let h = (edge / nt as f64).max(f64::MIN_POSITIVE);
    // Cells per axis, capped so the grid has at most about 8 cells per tet.
    let cap = ((8 * nt) as f64).cbrt().ceil().max(1.0);
    let dims: [usize; 3] =
        std::array::from_fn(|k| ((hi[k] - lo[k]) / h).ceil().clamp(1.0, cap) as usize);
    let size: [f64; 3] =
        std::array::from_fn(|k| ((hi[k] - lo[k]) / dims[k] as f64).max(f64::MIN_POSITIVE));
    let idx = |p: &[f64; 3], k: usize| -> usize {
        (((p[k] - lo[k]) / size[k]).floor().max(0.0) as usize).min(dims[k] - 1)
    };
    // Cell lists in CSR form: count, prefix sum, fill.
    let ncell = dims[0] * dims[1] * dims[2];
    let cell_range = |t: &[u32; 4]| {
        let mut a = [usize::MAX; 3];
        let mut b = [0usize; 3];
        for &v in t {
            let p = x(v);
            for k in 0..3 {
                let i = idx(&p, k);
                a[k] = a[k].min(i);
                b[k] = b[k].max(i);
            }
        }
        (a, b)
    };
    // Bounded work: a mesh whose tets span many cells (sizes very unlike the mean) skips this test
    // rather than filling a grid quadratic in the number of tets.
    let mut total = 0usize;
    for t in &mesh.tets {
        let (a, b) = cell_range(t);
        total = total.saturating_add((0..3).map(|k| b[k] - a[k] + 1).product::<usize>());
    }
    if total > 64 * nt + (1 << 20) {
        return Ok(());
    }
    let mut start = vec![0usize; ncell + 1];
    let flat = |i: usize, j: usize, k: usize| (i * dims[1] + j) * dims[2] + k;
    for t in &mesh.tets {
        let (a, b) = cell_range(t);
        for i in a[0]..=b[0] {
            for j in a[1]..=b[1] {
                for k in a[2]..=b[2] {
                    start[flat(i, j, k) + 1] += 1;
                }
            }
        }
    }
    for c in 0..ncell {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[ncell]];
    for (n, t) in mesh.tets.iter().enumerate() {
        let (a, b) = cell_range(t);
        for i in a[0]..=b[0] {
            for j in a[1]..=b[1] {
                for k in a[2]..=b[2] {
                    let c = flat(i, j, k);
                    list[fill[c]] = n as u32;
                    fill[c] += 1;
                }
            }
        }
    }
    for (n, t) in mesh.tets.iter().enumerate() {
        let p: [f64; 3] = std::array::from_fn(|k| t.iter().map(|&v| x(v)[k]).sum::<f64>() / 4.0);
        let c = flat(idx(&p, 0), idx(&p, 1), idx(&p, 2));
        for &m in &list[start[c]..start[c + 1]] {
            if m as usize != n && strictly_inside(mesh, &mesh.tets[m as usize], &p) {
                return Err(MeshError::BadTet {
                    tet: n,
                    reason: format!("overlaps tet {m}: its centroid lies inside it"),
                });
            }
        }
    }
    Ok(())
}
