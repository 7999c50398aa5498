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
    eprintln!("{s:#?}");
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
