//! Sieve (Fuller sizes) and particle placement.

use ldpm::geometry::packing::{PackingRules, place};
use ldpm::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen, boundary, generate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Kolmogorov–Smirnov statistic of sorted `xs` against the cdf `f`.
fn ks(xs: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let n = xs.len() as f64;
    xs.iter()
        .enumerate()
        .map(|(i, &x)| {
            let c = f(x);
            (c - i as f64 / n).abs().max((c - (i + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn sampled_diameters_follow_the_fuller_number_distribution() {
    let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
    for seed in [1, 2, 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut d = f.sample(f.simulated_volume(0.7, 2.0e6), &mut rng);
        assert!(d.windows(2).all(|w| w[0] >= w[1]), "largest first");
        assert!(d.iter().all(|&x| (4.0..=8.0).contains(&x)));
        d.reverse();
        let n = d.len() as f64;
        assert!(n > 4000.0);
        // KS critical value at significance 0.001: 1.95/√n (asymptotic Kolmogorov distribution).
        let dn = ks(&d, |x| f.number_cdf(x));
        assert!(
            dn < 1.95 / n.sqrt(),
            "seed {seed}: D = {dn}, bound {}",
            1.95 / n.sqrt()
        );
        // The sieve curve itself: the volume-weighted cdf against (F(d) − F(d0)) / (1 − F(d0)). With
        // weights d³ varying by a factor 8, the effective sample size is n·E[w]²/E[w²] ≥ n/2, so the
        // same 0.001 bound becomes 1.95/√(n/2).
        let w: Vec<f64> = d.iter().map(|x| x * x * x).collect();
        let total: f64 = w.iter().sum();
        let mut acc = 0.0;
        let mut dv: f64 = 0.0;
        for (x, wi) in d.iter().zip(&w) {
            let c = f.volume_cdf(*x);
            dv = dv.max((c - acc / total).abs());
            acc += wi;
            dv = dv.max((c - acc / total).abs());
        }
        assert!(dv < 1.95 / (n / 2.0).sqrt(), "seed {seed}: volume D = {dv}");
    }
}

#[test]
fn particle_count_and_volume_match_the_spec() {
    // Spec §1.2: 100 mm cube, d0 = 4, da = 8, nF = 0.5, va = 0.7 → N ≈ 2430. The relative standard
    // deviation of N is ≈ cv(d³)/√N ≈ 1 %; 5 % is a 5-sigma band. The drawn volume falls short of
    // V_a0 by less than one largest particle (π·8³/6 ≈ 268 mm³).
    let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
    let va0 = f.simulated_volume(0.7, 1.0e6);
    for seed in 0..4 {
        let d = f.sample(va0, &mut ChaCha8Rng::seed_from_u64(seed));
        let n = d.len() as f64;
        assert!((n / 2430.0 - 1.0).abs() < 0.05, "N = {n}");
        let v: f64 = d
            .iter()
            .map(|x| std::f64::consts::PI * x.powi(3) / 6.0)
            .sum();
        assert!(v <= va0 && va0 - v < std::f64::consts::PI * 512.0 / 6.0);
    }
}

#[test]
fn placed_particles_respect_the_spacing_rules_in_a_cylinder() {
    // Brute-force check of the three placement rules, independent of the hash grid.
    let spec = Specimen::Cylinder {
        diameter: 40.0,
        height: 40.0,
    };
    let h = 4.4;
    let solid = spec.solid(h);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let b = boundary::boundary_nodes(&solid, h, &mut rng);
    let f = Fuller::new(4.0, 8.0, 0.5).unwrap();
    let d = f.sample(f.simulated_volume(0.7, solid.volume()), &mut rng);
    let rules = PackingRules {
        d0: 4.0,
        da: 8.0,
        max_trials: 100_000,
    };
    let p = place(&solid, &b, &d, &rules, &mut rng);
    assert_eq!(p.unplaced, 0);
    assert_eq!(p.centres.len(), d.len());
    let dist =
        |a: &[f64; 3], c: &[f64; 3]| (0..3).map(|k| (a[k] - c[k]).powi(2)).sum::<f64>().sqrt();
    for (i, (x, di)) in p.centres.iter().zip(&p.diameters).enumerate() {
        let r = 0.5 * di;
        assert!(solid.inner_distance(x) >= 1.1 * r);
        // Inside the circle too (the polygon is inscribed).
        assert!((x[0] * x[0] + x[1] * x[1]).sqrt() + r < 20.0);
        for y in &b {
            assert!(dist(x, y) >= r + 0.55 * 4.0);
        }
        for (y, dj) in p.centres[..i].iter().zip(&p.diameters) {
            assert!(dist(x, y) >= 1.1 * (r + 0.5 * dj));
        }
    }
}

#[test]
fn boundary_nodes_keep_the_minimum_spacing_and_lie_on_the_surface() {
    let solid = Specimen::Prism {
        size: [30.0, 20.0, 25.0],
    }
    .solid(4.4);
    let b = boundary::boundary_nodes(&solid, 4.4, &mut ChaCha8Rng::seed_from_u64(1));
    for (i, x) in b.iter().enumerate() {
        assert!(
            solid.inner_distance(x) == 0.0,
            "node {i} is not on the surface"
        );
        for y in &b[..i] {
            let d = (0..3).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>().sqrt();
            assert!(d >= 4.4, "nodes {i} closer than 1.1 d0");
        }
    }
    // Near saturation: random sequential addition of disks of diameter h on a plane jams at a
    // number density 0.697/h² (coverage 0.547); with 20 candidates per h² the faces reach well over
    // half of it (corners and edges add more).
    let area = 2.0 * (30.0 * 20.0 + 30.0 * 25.0 + 20.0 * 25.0);
    let density = b.len() as f64 * 4.4 * 4.4 / area;
    assert!(density > 0.5 && density < 0.8, "density {density}");
}

#[test]
fn an_infeasible_fraction_stops_with_a_warning_instead_of_hanging() {
    let mut spec = GeometrySpec::new(
        Specimen::Prism {
            size: [30.0, 30.0, 30.0],
        },
        Fuller::new(4.0, 8.0, 0.5).unwrap(),
        AggregateVolume::Fraction(0.99),
    );
    spec.max_trials = 2_000;
    let t = std::time::Instant::now();
    let g = generate(&spec, 5).unwrap();
    let s = &g.stats;
    assert!(!s.placement_complete);
    assert!(s.particles < s.particles_requested);
    assert!(s.aggregate_fraction_achieved < 0.99);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("could not be placed") && w.contains("placement stopped")),
        "{:?}",
        s.warnings
    );
    // The mesh is still complete and usable.
    assert!((g.mesh.volume() - 27_000.0).abs() < 1e-9 * 27_000.0);
    eprintln!(
        "stopped at {:.3} of 0.99 after {:?}",
        s.aggregate_fraction_achieved,
        t.elapsed()
    );
}
