//! Throughput of the Delaunay tetrahedralization on uniformly random points in the unit cube.
//!
//! Run: `cargo run --release --example delaunay_speed [N ...]` (default 10^4, 10^5, 10^6).
//! Prints points per second on one core (the algorithm is sequential); the best of 3 runs below
//! 10^6 points, one run at 10^6 and above.

use ldpm::tessellation::delaunay::{DelaunayOptions, tetrahedralize};
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn main() {
    let sizes: Vec<usize> = {
        let a: Vec<usize> = std::env::args()
            .skip(1)
            .filter_map(|s| s.parse().ok())
            .collect();
        if a.is_empty() {
            vec![10_000, 100_000, 1_000_000]
        } else {
            a
        }
    };
    println!(
        "{:>10} {:>10} {:>10} {:>14}",
        "points", "tets", "seconds", "points/s"
    );
    for n in sizes {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|_| [rng.random(), rng.random(), rng.random()])
            .collect();
        let runs = if n >= 1_000_000 { 1 } else { 3 };
        let mut best = f64::INFINITY;
        let mut tets = 0;
        for _ in 0..runs {
            let t0 = Instant::now();
            let d = tetrahedralize(&pts, &DelaunayOptions::default())
                .expect("random points are valid input");
            best = best.min(t0.elapsed().as_secs_f64());
            tets = d.tets.len();
        }
        println!("{n:>10} {tets:>10} {best:>10.3} {:>14.0}", n as f64 / best);
    }
}
