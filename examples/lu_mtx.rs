//! Times faer's sparse LU on a Matrix Market file (e.g. `jacobian.mtx` from `ldpm jacobian`), for the
//! side-by-side comparison with SciPy's SuperLU (`paper/tools/splu_compare.py`). Prints one JSON line.
//!
//! Run: `cargo run --release --example lu_mtx -- DIR/jacobian.mtx [REPEATS]`.

use ldpm::linalg::{FaerLu, FaerLuOptions, LinearSolver, read_matrix_market, relative_residual};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().ok_or("usage: lu_mtx FILE.mtx [REPEATS]")?;
    let reps: usize = args.get(1).map_or(Ok(5), |s| s.parse())?;
    let (p, v) = read_matrix_market(std::path::Path::new(path))?;
    let min = |xs: &[f64]| xs.iter().copied().fold(f64::INFINITY, f64::min);
    let mut lu = FaerLu::new(FaerLuOptions {
        check_singular: false,
        ..Default::default()
    });
    let t = Instant::now();
    lu.analyze(&p)?;
    let t_sym = t.elapsed().as_secs_f64();
    let mut t_num = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        lu.factorize(&v)?;
        t_num.push(t.elapsed().as_secs_f64());
    }
    let mut fresh = FaerLu::new(FaerLuOptions {
        check_singular: false,
        reuse_symbolic: false,
        ..Default::default()
    });
    fresh.analyze(&p)?;
    let mut t_fresh = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        fresh.factorize(&v)?;
        t_fresh.push(t.elapsed().as_secs_f64());
    }
    let b: Vec<f64> = (0..p.n()).map(|i| 1.0 + (i % 7) as f64).collect();
    let mut t_sol = Vec::new();
    let mut x = b.clone();
    for _ in 0..reps {
        x.copy_from_slice(&b);
        let t = Instant::now();
        lu.solve_in_place(&mut x)?;
        t_sol.push(t.elapsed().as_secs_f64());
    }
    println!(
        "{{\"solver\": \"faer 0.24 sparse LU (COLAMD, seq)\", \"n\": {}, \"nnz\": {}, \"symbolic_seconds\": {t_sym:.6}, \"numeric_seconds\": {:.6}, \"numeric_seconds_symbolic_redone\": {:.6}, \"solve_seconds\": {:.6}, \"relative_residual\": {:.3e}}}",
        p.n(),
        p.nnz(),
        min(&t_num),
        min(&t_fresh),
        min(&t_sol),
        relative_residual(&p, &v, &x, &b)
    );
    Ok(())
}
