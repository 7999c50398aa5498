//! Generated specimens: volumes, facets, overlaps, determinism, the notch.

use ldpm::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen, generate};
use ldpm::mesh::signed_volume;

fn spec(specimen: Specimen, va: f64) -> GeometrySpec {
    GeometrySpec::new(
        specimen,
        Fuller::new(4.0, 8.0, 0.5).unwrap(),
        AggregateVolume::Fraction(va),
    )
}

#[test]
fn box_cells_fill_the_specimen_and_particles_do_not_overlap() {
    let g = generate(
        &spec(
            Specimen::Prism {
                size: [40.0, 30.0, 35.0],
            },
            0.7,
        ),
        11,
    )
    .unwrap();
    let s = &g.stats;
    let (tess, removed) = g.tessellate().unwrap();
    assert_eq!(removed, 0);
    let v = 40.0 * 30.0 * 35.0;
    assert_eq!(s.specimen_volume, v);
    // Cell volumes are sums of ~10^5 sub-tet volumes, each exact to ~1e-16 relative: 1e-9 is the
    // issue's bound and leaves orders of magnitude for round-off.
    assert!(
        (tess.cell_volume_sum() - v).abs() <= 1e-9 * v,
        "cells {} vs {v}",
        tess.cell_volume_sum()
    );
    assert!((g.mesh.volume() - v).abs() <= 1e-9 * v);
    assert_eq!(tess.n_facets(), 12 * tess.n_tets());
    assert!(tess.min_facet_area() > 0.0);
    assert!(tess.facets.iter().all(|f| f.area > 0.0));
    // No overlap: particle pairs at least (r_i + r_j) apart (placement enforces 1.1×), and every
    // particle inside with a gap: distance to each face ≥ r.
    let parts: Vec<_> = g.mesh.nodes.iter().filter(|n| !n.is_boundary).collect();
    assert!(parts.len() > 50);
    for (a, p) in parts.iter().enumerate() {
        for q in &parts[a + 1..] {
            let d = (0..3)
                .map(|k| (p.x[k] - q.x[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d >= 1.1 * 0.5 * (p.diameter + q.diameter) * (1.0 - 1e-12));
        }
        let hi = [40.0, 30.0, 35.0];
        for k in 0..3 {
            assert!(p.x[k] - 0.5 * p.diameter > 0.0 && hi[k] - p.x[k] - 0.5 * p.diameter > 0.0);
        }
    }
    // Boundary nodes lie exactly on the surface.
    for n in g.mesh.nodes.iter().filter(|n| n.is_boundary) {
        assert!((0..3).any(|k| n.x[k] == 0.0 || n.x[k] == [40.0, 30.0, 35.0][k]));
        assert_eq!(n.diameter, 0.0);
    }
    assert!(s.placement_complete);
    assert_eq!(s.slivers, 0);
    for t in &g.mesh.tets {
        let p = t.map(|v| g.mesh.nodes[v as usize].x);
        assert!(signed_volume(&p[0], &p[1], &p[2], &p[3]) > 0.0);
    }
}

fn check_common(g: &ldpm::geometry::Generated) -> ldpm::Tessellation {
    let (tess, _) = g.tessellate().unwrap();
    let v = g.stats.specimen_volume;
    assert!(
        (tess.cell_volume_sum() - v).abs() <= 1e-9 * v,
        "cells {} vs {v}",
        tess.cell_volume_sum()
    );
    assert!(tess.min_facet_area() > 0.0);
    assert_eq!(g.stats.slivers, 0);
    for n in &g.mesh.nodes {
        let d = g.solid.inner_distance(&n.x);
        if n.is_boundary {
            // Surface nodes: on a face plane up to the round-off of the polygon vertices (~1e-14 mm).
            assert!(d.abs() < 1e-12, "boundary node {:?} at distance {d}", n.x);
        } else {
            assert!(d >= 1.1 * 0.5 * n.diameter);
        }
    }
    tess
}

#[test]
fn cylinder_cells_fill_the_polygonal_prism() {
    let g = generate(
        &spec(
            Specimen::Cylinder {
                diameter: 30.0,
                height: 40.0,
            },
            0.7,
        ),
        2,
    )
    .unwrap();
    let tess = check_common(&g);
    assert_eq!(tess.n_facets(), 12 * tess.n_tets());
    let s = &g.stats;
    // Regular N-gon, N = max(12, ⌈π·30/4.4⌉) = 22: area (N/2) r² sin(2π/N).
    let n = 22.0;
    let exact = 0.5 * n * 15.0 * 15.0 * (2.0 * std::f64::consts::PI / n).sin() * 40.0;
    assert!((s.specimen_volume - exact).abs() < 1e-9 * exact);
    assert!((s.specimen_volume_analytic - std::f64::consts::PI * 225.0 * 40.0).abs() < 1e-9);
    // Sagitta r(1 − cos(π/N)).
    assert!((s.max_chord_deviation - 15.0 * (1.0 - (std::f64::consts::PI / n).cos())).abs() < 1e-9);
}

#[test]
fn disc_with_bearing_strips_has_two_flat_strips() {
    let g = generate(
        &spec(
            Specimen::Disc {
                diameter: 40.0,
                thickness: 20.0,
                bearing_strip_width: Some(6.0),
            },
            0.7,
        ),
        3,
    )
    .unwrap();
    check_common(&g);
    let ys = (20.0f64 * 20.0 - 9.0).sqrt();
    for sign in [1.0, -1.0] {
        let on_strip: Vec<_> = g
            .mesh
            .nodes
            .iter()
            .filter(|n| n.is_boundary && n.x[1] == sign * ys)
            .collect();
        // The strip edges (x = ±3) on every z layer, at least: two lines of ⌈20/4.4⌉ + 1 = 6 nodes.
        assert!(
            on_strip.len() >= 12,
            "{} nodes on the strip",
            on_strip.len()
        );
        assert!(on_strip.iter().all(|n| n.x[0].abs() <= 3.0 + 1e-12));
    }
    // Polygon inside the flattened circle: meshed volume a little below the analytic one.
    let s = &g.stats;
    assert!(s.specimen_volume < s.specimen_volume_analytic);
    assert!(s.specimen_volume > 0.99 * s.specimen_volume_analytic);
}

#[test]
fn plate_is_a_box() {
    let g = generate(
        &spec(
            Specimen::Plate {
                size: [40.0, 40.0, 12.0],
            },
            0.7,
        ),
        4,
    )
    .unwrap();
    check_common(&g);
    assert_eq!(g.stats.specimen_volume, 40.0 * 40.0 * 12.0);
}

#[test]
fn same_seed_same_mesh_other_seed_other_mesh() {
    let s = spec(
        Specimen::Prism {
            size: [30.0, 30.0, 30.0],
        },
        0.6,
    );
    let a = generate(&s, 21).unwrap();
    let b = generate(&s, 21).unwrap();
    let c = generate(&s, 22).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_ne!(a.mesh.nodes, c.mesh.nodes);
}

/// Sum over facets of elements crossing the plane x = xc (i on the −x side) of the x component of
/// the real facet area vector, oriented from the −x node to the +x node.
fn crossing_area(tess: &ldpm::Tessellation, xc: f64, keep: impl Fn(f64) -> bool) -> (f64, usize) {
    let x = |i: u32| tess.mesh.nodes[i as usize].x;
    let mut sum = 0.0;
    let mut count = 0;
    for f in &tess.facets {
        let (xi, xj) = (x(f.i), x(f.j));
        if (xi[0] < xc) == (xj[0] < xc) {
            continue;
        }
        let t = (xc - xi[0]) / (xj[0] - xi[0]);
        let zc = xi[2] + t * (xj[2] - xi[2]);
        if !keep(zc) {
            continue;
        }
        let [p, q, r] = f.vertices;
        let a = [
            (q[1] - p[1]) * (r[2] - p[2]) - (q[2] - p[2]) * (r[1] - p[1]),
            (q[2] - p[2]) * (r[0] - p[0]) - (q[0] - p[0]) * (r[2] - p[2]),
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]),
        ];
        let d = [0, 1, 2].map(|k| xj[k] - xi[k]);
        let s = if a[0] * d[0] + a[1] * d[1] + a[2] * d[2] > 0.0 {
            0.5
        } else {
            -0.5
        };
        let s = if xi[0] < xc { s } else { -s };
        sum += s * a[0];
        count += 1;
    }
    (sum, count)
}

#[test]
fn notched_beam_cuts_the_notch_and_keeps_the_ligament() {
    // A small beam in the proportions of spec §8.5 (length 3.5 D, span 2.5 D), D = 40 mm,
    // thickness 30 mm, notch a0 = D/2.
    let (d, b, a0) = (40.0, 30.0, 20.0);
    let specimen = Specimen::NotchedBeam {
        depth: d,
        thickness: b,
        length: 140.0,
        span: 100.0,
        notch_depth: a0,
    };
    let g = generate(&spec(specimen, 0.7), 5).unwrap();
    let full = ldpm::Tessellation::new(g.mesh.clone(), &Default::default()).unwrap();
    let (tess, removed) = g.tessellate().unwrap();
    let xc = 70.0;
    // The facets of all elements crossing a plane form a surface that separates the cells on its two
    // sides; by the divergence theorem its x-projected area is the cross-section b·D exactly (up to
    // round-off of ~10^3 facet areas).
    let (all, n_all) = crossing_area(&full, xc, |_| true);
    assert!(
        (all - b * d).abs() < 1e-9 * b * d,
        "cross-section {all} vs {}",
        b * d
    );
    // Below the tip nothing connects the two sides any more.
    let (below, n_below) = crossing_area(&tess, xc, |z| z < a0);
    assert_eq!(n_below, 0);
    assert_eq!(below, 0.0);
    let (_, n_below_full) = crossing_area(&full, xc, |z| z < a0);
    assert_eq!(removed, n_below_full);
    // Above the tip every crossing facet is kept: the ligament is intact.
    let (lig, n_lig) = crossing_area(&tess, xc, |z| z >= a0);
    let (_, n_lig_full) = crossing_area(&full, xc, |z| z >= a0);
    assert_eq!(n_lig, n_lig_full);
    assert_eq!(n_lig + removed, n_all);
    // Its projected area is the ligament b·(D − a0) up to the jaggedness of the cut: the facets of a
    // crossing element lie in its tets, which extend about one element length (d0 … d_a) around the
    // crossing point, so the cut line wanders by less than d_a and the discrepancy is below b·d_a.
    assert!(
        (lig - b * (d - a0)).abs() < b * 8.0,
        "ligament {lig} vs {}",
        b * (d - a0)
    );
    // Cutting removes facets, not material: cells are unchanged.
    assert_eq!(tess.cell_volume_sum(), full.cell_volume_sum());
    // An unnotched beam (notch_depth = 0) keeps every facet.
    let flat = Specimen::NotchedBeam {
        depth: d,
        thickness: b,
        length: 140.0,
        span: 100.0,
        notch_depth: 0.0,
    };
    let g0 = generate(&spec(flat, 0.7), 5).unwrap();
    let (t0, r0) = g0.tessellate().unwrap();
    assert_eq!(r0, 0);
    assert_eq!(t0.n_facets(), 12 * t0.n_tets());
}
