//! Throughput of the Delaunay tetrahedralization on uniformly random points in the unit cube.
//!
//! Run: `cargo run --release --example delaunay_speed [N ...]` (default 10^4, 10^5, 10^6).
//! Prints points per second on one core (the algorithm is sequential); the best of 3 runs below
//! 10^6 points, one run at 10^6 and above. Besides the wall time it prints the CPU time of the
//! thread (Linux `/proc/thread-self/schedstat`), which is the single-core figure when the machine is
//! shared with other work.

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
        "{:>10} {:>10} {:>8} {:>12} {:>8} {:>14}",
        "points", "tets", "wall s", "points/s", "cpu s", "points/cpu-s"
    );
    for n in sizes {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|_| [rng.random(), rng.random(), rng.random()])
            .collect();
        let runs = if n >= 1_000_000 { 1 } else { 3 };
        let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
        let mut tets = 0;
        for _ in 0..runs {
            let c0 = cpu_seconds();
            let t0 = Instant::now();
            let d = tetrahedralize(&pts, &DelaunayOptions::default())
                .expect("random points are valid input");
            wall = wall.min(t0.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
                cpu = cpu.min(b - a);
            }
            tets = d.tets.len();
        }
        let n = n as f64;
        println!(
            "{n:>10} {tets:>10} {wall:>8.3} {:>12.0} {cpu:>8.3} {:>14.0}",
            n / wall,
            n / cpu
        );
    }
}

/// CPU time of the current thread, s (Linux only; `None` elsewhere).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}
