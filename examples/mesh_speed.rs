//! Time of each phase of mesh generation for the three-point-bending beam of depth D (spec §8.5:
//! length 3.5 D, span 2.5 D, thickness 50 mm, notch D/2) with d0 = 4, da = 8, nF = 0.5, va = 0.7.
//!
//! Run: `cargo run --release --example mesh_speed [D ...]` (default D = 100 mm).

use ldpm::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen, generate};
use std::time::Instant;

fn main() {
    let depths: Vec<f64> = {
        let a: Vec<f64> = std::env::args()
            .skip(1)
            .filter_map(|s| s.parse().ok())
            .collect();
        if a.is_empty() { vec![100.0] } else { a }
    };
    for d in depths {
        let spec = GeometrySpec::new(
            Specimen::gregoire_beam(d, 0.5),
            Fuller::new(4.0, 8.0, 0.5).expect("valid sieve"),
            AggregateVolume::Fraction(0.7),
        );
        let t0 = Instant::now();
        let g = generate(&spec, 7).expect("the beam is a valid specimen");
        let t_gen = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let (tess, cut) = g.tessellate().expect("the mesh tessellates");
        let t_tess = t1.elapsed().as_secs_f64();
        let s = &g.stats;
        println!(
            "D = {d} mm: {} particles + {} boundary nodes, {} tets, {} facets ({cut} cut by the notch)",
            s.particles,
            s.boundary_nodes,
            s.tets,
            tess.n_facets()
        );
        println!(
            "  sizes {:.3} s, boundary {:.3} s, packing {:.3} s, Delaunay {:.3} s, tessellation {:.3} s; total {:.3} s",
            s.seconds_sizes,
            s.seconds_boundary,
            s.seconds_packing,
            s.seconds_delaunay,
            t_tess,
            t_gen + t_tess
        );
    }
}
