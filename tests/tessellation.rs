//! Tessellation checks (spec §1.6–1.9).

use ldpm::lattice::{block_lattice, block_mesh};
use ldpm::mesh::{Node, TetMesh};
use ldpm::tessellation::{FACET_TABLE, TET_EDGES, Tessellation, TessellationOptions, tet_points};

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// With all radii zero the points reduce to edge midpoints, face centroids and the tet centroid.
/// Tolerance 1e-14 mm: a handful of additions/halvings of O(1) coordinates.
#[test]
fn zero_radii_points_are_midpoints_and_centroids() {
    let x = [
        [0.1, 0.2, 0.0],
        [1.3, 0.1, 0.2],
        [0.2, 1.1, -0.1],
        [0.3, 0.4, 1.2],
    ];
    let p = tet_points(&x, &[0.0; 4]).unwrap();
    for (e, &[a, b]) in TET_EDGES.iter().enumerate() {
        let mid = std::array::from_fn(|c| 0.5 * (x[a][c] + x[b][c]));
        assert!(dist(&p.edge[e], &mid) < 1e-14);
    }
    for o in 0..4 {
        let c: [f64; 3] =
            std::array::from_fn(|k| (0..4).filter(|&v| v != o).map(|v| x[v][k]).sum::<f64>() / 3.0);
        assert!(dist(&p.face[o], &c) < 1e-14, "face {o}");
    }
    let c: [f64; 3] = std::array::from_fn(|k| (0..4).map(|v| x[v][k]).sum::<f64>() / 4.0);
    assert!(dist(&p.tet, &c) < 1e-14);
}

/// With radii, the edge point sits in the middle of the mortar gap between the two spheres.
#[test]
fn edge_point_is_mid_gap() {
    let x = [
        [0.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    let r = [3.0, 1.0, 2.0, 0.0];
    let p = tet_points(&x, &r).unwrap();
    // edge 01: gap = 10 − 3 − 1 = 6, point at 3 + 3 = 6 from node 0
    assert!(dist(&p.edge[0], &[6.0, 0.0, 0.0]) < 1e-14);
    // overlapping particles are rejected
    assert!(tet_points(&x, &[6.0, 5.0, 0.0, 0.0]).is_err());
}

/// Facet order and element ends follow the spec table (Chrono's facetNodeNums).
#[test]
fn facet_order_matches_spec_table() {
    let t = block_lattice([1, 1, 1], [1.0, 1.0, 1.0], 0.0, 0).unwrap();
    for tt in 0..t.n_tets() {
        let tet = t.mesh.tets[tt];
        let r = t.tet_facets(tt);
        assert_eq!(r.len(), 12);
        for (k, f) in t.facets[r].iter().enumerate() {
            let [a, b] = FACET_TABLE[k].0;
            assert_eq!((f.i, f.j), (tet[a], tet[b]));
        }
    }
}

/// Cell volumes sum to the meshed volume and every projected area is positive; facets = 12 × tets.
/// Relative tolerance 1e-12: the sum of ~10^4 sub-tet volumes accumulates ~n·ε_mach ≈ 1e-12 at worst.
#[test]
fn cells_tile_the_mesh_and_areas_are_positive() {
    for (cells, jitter, seed) in [([3, 3, 3], 0.0, 1), ([4, 3, 5], 0.2, 7)] {
        let t = block_lattice(cells, [30.0, 24.0, 40.0], jitter, seed).unwrap();
        let v = t.mesh.volume();
        assert!((v - 30.0 * 24.0 * 40.0).abs() < 1e-9 * v);
        assert!(
            (t.cell_volume_sum() - v).abs() < 1e-12 * v,
            "cells {} vs mesh {v}",
            t.cell_volume_sum()
        );
        assert_eq!(t.n_facets(), 12 * t.n_tets());
        assert!(t.min_facet_area() > 0.0);
        // every facet frame is orthonormal and right-handed
        for f in &t.facets {
            let [n, m, l] = f.frame;
            let d = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            for (a, b, e) in [
                (&n, &n, 1.0),
                (&m, &m, 1.0),
                (&l, &l, 1.0),
                (&n, &m, 0.0),
                (&n, &l, 0.0),
                (&m, &l, 0.0),
            ] {
                assert!((d(a, b) - e).abs() < 1e-14);
            }
            let nxm = [
                n[1] * m[2] - n[2] * m[1],
                n[2] * m[0] - n[0] * m[2],
                n[0] * m[1] - n[1] * m[0],
            ];
            assert!((d(&nxm, &l) - 1.0).abs() < 1e-14);
        }
    }
}

/// Spec §1.9: Σ A_k l_e / 3 over all facets vs the mesh volume. The two sub-tets (x_i,T,F,E) and
/// (x_j,T,F,E) of a facet have together the volume |a0·(x_j − x_i)|/6 = A_k l_e/3 whenever the facet
/// plane separates x_i from x_j, and the sub-tets tile the mesh, so the identity holds to round-off
/// with or without particle radii. Measured here: 1.2e-14 relative with radii 0.25 h and jitter 0.2 h;
/// asserted at 1e-12 (≈ 10^4 summands × ε_mach).
#[test]
fn facet_pyramids_match_volume() {
    let t = Tessellation::new(
        block_mesh([4, 4, 4], [20.0, 20.0, 20.0], 0.2, 3).unwrap(),
        &TessellationOptions {
            boundary_radius: None,
        },
    )
    .unwrap();
    let v = t.mesh.volume();
    for (what, tt) in [
        ("radii", t.clone()),
        ("zero radii", {
            let mut m = t.mesh.clone();
            m.nodes.iter_mut().for_each(|n| n.diameter = 0.0);
            Tessellation::new(m, &TessellationOptions::default()).unwrap()
        }),
    ] {
        let rel = (tt.facet_pyramid_volume() - v).abs() / v;
        assert!(rel < 1e-12, "{what}: relative difference {rel}");
    }
}

/// The mass block of a cell is symmetric positive definite, and mass = ρ·volume.
#[test]
fn mass_blocks_are_spd() {
    let t = block_lattice([2, 2, 2], [10.0, 10.0, 10.0], 0.15, 5).unwrap();
    let rho = 2.4e-9;
    for (c, mb) in t.cells.iter().zip(t.mass_blocks(rho)) {
        assert!((mb[0][0] - rho * c.volume).abs() <= 1e-15 * mb[0][0]);
        for a in 0..6 {
            for b in 0..6 {
                assert!((mb[a][b] - mb[b][a]).abs() <= 1e-12 * mb[0][0].max(mb[3][3]));
            }
        }
        // Cholesky succeeds ⇔ SPD
        let mut l = [[0.0f64; 6]; 6];
        for i in 0..6 {
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
                if i == j {
                    let d = mb[i][i] - s;
                    assert!(d > 0.0, "mass block not positive definite");
                    l[i][j] = d.sqrt();
                } else {
                    l[i][j] = (mb[i][j] - s) / l[j][j];
                }
            }
        }
    }
}

/// Mesh validation names the offending tet or node.
#[test]
fn bad_meshes_are_reported() {
    let n = |x: [f64; 3]| Node {
        x,
        diameter: 0.0,
        is_boundary: false,
    };
    let nodes = vec![
        n([0.0; 3]),
        n([1.0, 0.0, 0.0]),
        n([0.0, 1.0, 0.0]),
        n([0.0, 0.0, 1.0]),
        n([1.0, 1.0, 0.0]),
    ];
    let e = TetMesh::new(nodes.clone(), vec![[0, 1, 2, 9]]).unwrap_err();
    assert!(
        e.to_string().contains("tet 0") && e.to_string().contains("out of range"),
        "{e}"
    );
    let e = TetMesh::new(nodes.clone(), vec![[0, 1, 2, 3], [0, 1, 2, 4]]).unwrap_err();
    assert!(
        e.to_string().contains("tet 1") && e.to_string().contains("degenerate"),
        "{e}"
    );
    let mut bad = nodes.clone();
    bad[2].diameter = -1.0;
    let e = TetMesh::new(bad, vec![[0, 1, 2, 3]]).unwrap_err();
    assert!(e.to_string().contains("node 2"), "{e}");
    // a negatively oriented tet is reoriented
    let m = TetMesh::new(nodes, vec![[0, 2, 1, 3]]).unwrap();
    assert!(m.tet_volume(&m.tets[0]) > 0.0);
}

/// CSV round trip and header checking.
#[test]
fn csv_round_trip() {
    let m = block_mesh([2, 2, 2], [1.0, 2.0, 3.0], 0.1, 9).unwrap();
    let dir = std::env::temp_dir().join(format!("ldpm-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    m.write_csv(&dir).unwrap();
    let back = TetMesh::read_csv(&dir.join("nodes.csv"), &dir.join("tets.csv")).unwrap();
    assert_eq!(back, m);
    std::fs::write(dir.join("bad.csv"), "id,x,y\n0,1,2\n").unwrap();
    let e = TetMesh::read_csv(&dir.join("bad.csv"), &dir.join("tets.csv")).unwrap_err();
    assert!(e.to_string().contains("header"), "{e}");
    std::fs::write(
        dir.join("bad.csv"),
        "id,x,y,z,diameter,is_boundary\n0,1,2,oops,0,0\n",
    )
    .unwrap();
    let e = TetMesh::read_csv(&dir.join("bad.csv"), &dir.join("tets.csv")).unwrap_err();
    assert!(
        e.to_string().contains("line 2") && e.to_string().contains("`z`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
