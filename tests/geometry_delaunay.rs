//! Delaunay tetrahedralization: properties checked independently of the construction.

use ldpm::mesh::signed_volume;
use ldpm::tessellation::delaunay::predicates::{insphere_exact, orient};
use ldpm::tessellation::delaunay::{DelaunayOptions, tetrahedralize};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
            ]
        })
        .collect()
}

/// Exact Delaunay check: every tet positive and no input point strictly inside its circumsphere.
fn assert_delaunay_exact(pts: &[[f64; 3]], tets: &[[u32; 4]]) {
    for (t, tet) in tets.iter().enumerate() {
        let p = tet.map(|v| &pts[v as usize]);
        assert!(
            orient(p[0], p[1], p[2], p[3]) > 0.0,
            "tet {t} is not positively oriented"
        );
        for (i, q) in pts.iter().enumerate() {
            if tet.contains(&(i as u32)) {
                continue;
            }
            assert!(
                insphere_exact(p[0], p[1], p[2], p[3], q) <= 0.0,
                "point {i} is strictly inside the circumsphere of tet {t}"
            );
        }
    }
}

/// Euler characteristic of a triangulated 3-ball: V − E + F − T = 1.
fn euler_characteristic(n_vertices: usize, tets: &[[u32; 4]]) -> i64 {
    let mut edges = Vec::new();
    let mut faces = Vec::new();
    for t in tets {
        for a in 0..4 {
            for b in a + 1..4 {
                let mut e = [t[a], t[b]];
                e.sort();
                edges.push(e);
            }
            let mut f: Vec<u32> = (0..4).filter(|&k| k != a).map(|k| t[k]).collect();
            f.sort();
            faces.push([f[0], f[1], f[2]]);
        }
    }
    edges.sort();
    edges.dedup();
    faces.sort();
    faces.dedup();
    let used = {
        let mut v: Vec<u32> = tets.iter().flatten().copied().collect();
        v.sort();
        v.dedup();
        v.len()
    };
    assert_eq!(used, n_vertices, "every input point must be a vertex");
    used as i64 - edges.len() as i64 + faces.len() as i64 - tets.len() as i64
}

/// Volume of the convex hull by brute force (independent of the triangulation): a triple (i, j, k)
/// is a hull face if all points lie on one side; valid for points in general position.
fn brute_force_hull_volume(pts: &[[f64; 3]]) -> f64 {
    let n = pts.len();
    let c = {
        let mut c = [0.0; 3];
        for p in pts {
            for k in 0..3 {
                c[k] += p[k] / n as f64;
            }
        }
        c
    };
    let mut v = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (mut pos, mut neg) = (false, false);
                for (l, q) in pts.iter().enumerate() {
                    if l == i || l == j || l == k {
                        continue;
                    }
                    let o = orient(&pts[i], &pts[j], &pts[k], q);
                    pos |= o > 0.0;
                    neg |= o < 0.0;
                }
                if !(pos && neg) {
                    v += signed_volume(&c, &pts[i], &pts[j], &pts[k]).abs();
                }
            }
        }
    }
    v
}

#[test]
fn random_points_are_delaunay_and_tile_the_hull() {
    let pts = random_points(60, 1);
    let d = tetrahedralize(&pts, &DelaunayOptions::default()).unwrap();
    assert_delaunay_exact(&pts, &d.tets);
    let vol: f64 = d
        .tets
        .iter()
        .map(|t| {
            signed_volume(
                &pts[t[0] as usize],
                &pts[t[1] as usize],
                &pts[t[2] as usize],
                &pts[t[3] as usize],
            )
        })
        .sum();
    let hull = brute_force_hull_volume(&pts);
    // Both are sums of O(100) positive terms of magnitude ~1e-2 computed in f64: agreement to a few
    // ulps of the total, 1e-12 relative is a generous round-off bound.
    assert!(
        (vol - hull).abs() <= 1e-12 * hull,
        "tets {vol} vs hull {hull}"
    );
    assert_eq!(euler_characteristic(pts.len(), &d.tets), 1);
    assert!(d.slivers.is_empty());
}

#[test]
fn the_triangulation_does_not_depend_on_the_insertion_order() {
    let pts = random_points(500, 2);
    let a = tetrahedralize(
        &pts,
        &DelaunayOptions {
            seed: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let b = tetrahedralize(
        &pts,
        &DelaunayOptions {
            seed: 99,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a.tets, b.tets);
}

/// A fully cospherical/coplanar input: the points of a regular 6×6×6 lattice (every unit cell has 8
/// cospherical corners, every face of the hull holds 36 coplanar points).
fn lattice(n: usize, h: f64) -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                pts.push([i as f64 * h, j as f64 * h, k as f64 * h]);
            }
        }
    }
    pts
}

#[test]
fn a_regular_lattice_gives_no_flat_tet_and_tiles_the_cube() {
    let pts = lattice(6, 0.5);
    let d = tetrahedralize(&pts, &DelaunayOptions::default()).unwrap();
    assert_delaunay_exact(&pts, &d.tets);
    let vol: f64 = d
        .tets
        .iter()
        .map(|t| {
            signed_volume(
                &pts[t[0] as usize],
                &pts[t[1] as usize],
                &pts[t[2] as usize],
                &pts[t[3] as usize],
            )
        })
        .sum();
    // Lattice coordinates are exact binary fractions, so every tet volume is exact: the sum is the
    // cube volume 2.5³ up to summation round-off.
    assert!((vol - 15.625).abs() < 1e-12, "volume {vol}");
    // Each of the 125 cells is split into tets of volume ≥ h³/6; none is flat.
    assert!(
        d.min_volume >= 0.125 / 6.0 - 1e-15,
        "min volume {}",
        d.min_volume
    );
    assert!(d.slivers.is_empty());
    assert_eq!(euler_characteristic(pts.len(), &d.tets), 1);
    // Hull: 6 faces × 25 squares × 2 triangles.
    assert_eq!(d.hull_faces, 300);
    // The perturbed triangulation is unique: another insertion order gives the same tets.
    let e = tetrahedralize(
        &pts,
        &DelaunayOptions {
            seed: 7,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(d.tets, e.tets);
}

#[test]
fn cube_corners_with_face_grids_and_random_interior() {
    // The LDPM situation: 8 corners, regular grids on the faces (coplanar and cocircular), random
    // interior points.
    let mut pts = Vec::new();
    let m = 5;
    for i in 0..=m {
        for j in 0..=m {
            let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
            for w in [0.0, 1.0] {
                pts.push([w, u, v]);
                pts.push([u, w, v]);
                pts.push([u, v, w]);
            }
        }
    }
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    pts.dedup();
    let interior: Vec<[f64; 3]> = random_points(100, 3)
        .into_iter()
        .map(|p| p.map(|c| 0.1 + 0.8 * c))
        .collect();
    pts.extend(interior);
    let d = tetrahedralize(&pts, &DelaunayOptions::default()).unwrap();
    assert_delaunay_exact(&pts, &d.tets);
    let vol: f64 = d
        .tets
        .iter()
        .map(|t| {
            signed_volume(
                &pts[t[0] as usize],
                &pts[t[1] as usize],
                &pts[t[2] as usize],
                &pts[t[3] as usize],
            )
        })
        .sum();
    // The hull is the unit cube; round-off of the tet volumes (coordinates 1/5 are inexact) is
    // bounded by ~1e-15 per tet.
    assert!((vol - 1.0).abs() < 1e-12, "volume {vol}");
    assert!(d.slivers.is_empty(), "slivers: {:?}", d.slivers);
    assert_eq!(euler_characteristic(pts.len(), &d.tets), 1);
}

#[test]
fn a_large_random_set_passes_a_sampled_delaunay_check() {
    let pts = random_points(20_000, 4);
    let d = tetrahedralize(&pts, &DelaunayOptions::default()).unwrap();
    assert_eq!(euler_characteristic(pts.len(), &d.tets), 1);
    // For uniform random points the expected number of tets is ≈ 6.77 n in the bulk (fewer near the
    // hull); a triangulation that dropped or duplicated tets would leave this band.
    let ratio = d.tets.len() as f64 / pts.len() as f64;
    assert!((6.0..6.8).contains(&ratio), "tets per point {ratio}");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..200 {
        let t = d.tets[rng.random_range(0..d.tets.len())];
        let p = t.map(|v| &pts[v as usize]);
        assert!(orient(p[0], p[1], p[2], p[3]) > 0.0);
        for (i, q) in pts.iter().enumerate() {
            if !t.contains(&(i as u32)) {
                assert!(insphere_exact(p[0], p[1], p[2], p[3], q) <= 0.0);
            }
        }
    }
}

#[test]
fn degenerate_and_bad_input_is_an_error_not_a_panic() {
    let flat: Vec<[f64; 3]> = (0..20)
        .map(|i| [i as f64, (i * i % 7) as f64, 0.0])
        .collect();
    assert!(tetrahedralize(&flat, &DelaunayOptions::default()).is_err());
    let mut dup = random_points(30, 6);
    dup.push(dup[10]);
    let e = tetrahedralize(&dup, &DelaunayOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("coincides"), "{e}");
    let mut nan = random_points(30, 7);
    nan[3][1] = f64::NAN;
    assert!(tetrahedralize(&nan, &DelaunayOptions::default()).is_err());
    assert!(tetrahedralize(&random_points(3, 8), &DelaunayOptions::default()).is_err());
}

mod degenerate {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

        /// Random subsets of a 4×4×4 integer lattice: massively coplanar and cospherical input.
        /// The result must be exactly Delaunay, a triangulated ball (Euler characteristic 1), free
        /// of flat tets, and independent of the insertion order.
        #[test]
        fn lattice_subsets(cells in proptest::collection::vec(0u32..64, 8..48), seed in 0u64..1000) {
            let mut pts: Vec<[f64; 3]> = cells.iter().map(|&c| [(c % 4) as f64, ((c / 4) % 4) as f64, (c / 16) as f64]).collect();
            pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
            pts.dedup();
            let r = tetrahedralize(&pts, &DelaunayOptions { seed, ..Default::default() });
            let Ok(d) = r else {
                let msg = r.unwrap_err().to_string();
                prop_assert!(msg.contains("coplanar") || msg.contains("collinear") || msg.contains("at least 4"), "{}", msg);
                return Ok(());
            };
            assert_delaunay_exact(&pts, &d.tets);
            prop_assert_eq!(euler_characteristic(pts.len(), &d.tets), 1);
            // Integer coordinates: every tet volume is a positive multiple of 1/6.
            prop_assert!(d.min_volume >= 1.0 / 6.0 - 1e-15);
            let e = tetrahedralize(&pts, &DelaunayOptions { seed: seed + 1, ..Default::default() }).unwrap();
            prop_assert_eq!(d.tets, e.tets);
        }
    }
}
