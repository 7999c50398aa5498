//! Cost of a static increment against the mesh size, with the Krylov tangent policy: the fitted
//! exponent $p$ of $t_{inc}\propto N^p$ (nodes $N$) over geometrically similar notched beams.
//!
//! Each run is the shipped scene `three_point_bending_d50` (d0 = 4 mm, the talk's law, arc-length)
//! with the depth `D` overridden (length, span and notch follow it; thickness 50 mm), the target
//! 0.003 D (the same relative path for every size), `tangent = "krylov"` with single-precision
//! factors and the refactorization rule given, and a fixed number of increments (default 12: the
//! peak of these beams lies at increment 7–8, so the increments cover the rising branch, the
//! peak and the first softening steps, where the tangent changes most). The cost of an increment
//! is the solver's time (residual, Jacobian, factorization, solve, commit) over the increments; the
//! meshing and set-up are not counted. One thread (`[solver] threads` = 1); on a quiet machine the
//! wall time measured is the CPU time of that thread.
//!
//! The exponent is the least-squares slope of $\log t_{inc}$ on $\log N$, printed with the local
//! slopes between neighbouring sizes. A direct factorization per increment costs $O(N^2)$ flops in
//! 3D (nested dissection), so $p\le1.5$ needs increments whose cost is not a fresh factorization
//! each (`src/solve/tangent.rs`, *When to refactorize*).
//!
//! Run: `cargo run --release --example increment_scaling -- [--rule cost|iterations]
//! [--increments 12] [--csv FILE] D1 D2 ...` (default depths 35 50 100 200).

use ldpm::io::response::read_response;
use ldpm::run::{Quiet, run};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::fmt::Write as _;

struct Row {
    depth: f64,
    nodes: usize,
    unknowns: usize,
    increments: usize,
    iterations: usize,
    factorizations: f64,
    krylov: f64,
    seconds: f64,
    factorization_s: f64,
    peak: f64,
}

/// Least-squares slope of `y` on `x`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut rule, mut increments, mut csv) = ("cost".to_string(), 12usize, None);
    let mut depths = Vec::new();
    let mut extra: Vec<String> = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rule" => rule = args.next().ok_or("--rule needs a value")?,
            "--increments" => increments = args.next().ok_or("--increments needs N")?.parse()?,
            "--csv" => csv = Some(args.next().ok_or("--csv needs a file")?),
            "--set" => extra.push(args.next().ok_or("--set needs key=value")?),
            d => depths.push(d.parse::<f64>()?),
        }
    }
    if depths.is_empty() {
        depths = vec![35.0, 50.0, 100.0, 200.0];
    }
    let name = "three_point_bending_d50";
    let text = ldpm::scene::builtin::get(name).ok_or("built-in scene")?;
    let out_root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/increment_scaling");
    let mut rows = Vec::new();
    println!(
        "rule {rule}, {increments} increments per beam; depth, nodes, unknowns, increments, \
         iterations, factorizations, Krylov iterations, s per increment (factorization share), peak"
    );
    for &d in &depths {
        let mut set = vec![
            format!("specimen.depth={d}"),
            format!("experiment.target={}", 0.003 * d),
            "solver.tangent=krylov".into(),
            "solver.factor_precision=single".into(),
            format!("solver.krylov_refactor={rule}"),
            format!("solver.max_increments={increments}"),
            "output.vtu_every=0".into(),
            "output.plot=false".into(),
        ];
        set.extend(extra.iter().cloned());
        let scene = Scene::parse_with(text, name, &set)?;
        let setup = Setup::new(scene, name)?;
        let out = out_root.join(format!("{rule}_D{d}"));
        let s = run(&setup, &out, &mut Quiet)?;
        let (cols, data) = read_response(&out.join("response.csv"))?;
        let col = |c: &str| {
            cols.iter()
                .position(|x| x == c)
                .ok_or(format!("column {c}"))
        };
        let (fi, ki) = (col("factorizations")?, col("krylov_iterations")?);
        let sum = |i: usize| data.iter().map(|r| r[i]).sum::<f64>();
        let w = &s.wall_seconds;
        let solver = w.residual + w.jacobian + w.factorization + w.solve + w.commit;
        let r = Row {
            depth: d,
            nodes: s.mesh.nodes,
            unknowns: s.unknowns,
            increments: s.increments,
            iterations: s.iterations,
            factorizations: sum(fi),
            krylov: sum(ki),
            seconds: solver / s.increments.max(1) as f64,
            factorization_s: w.factorization,
            peak: s.peak_load,
        };
        println!(
            "D = {:5.0} mm  {:6} nodes  {:7} unknowns  {:3} inc  {:4} it  {:4.0} fact  {:5.0} kry  \
             {:8.3} s/inc ({:2.0} %)  peak {:.1} N",
            r.depth,
            r.nodes,
            r.unknowns,
            r.increments,
            r.iterations,
            r.factorizations,
            r.krylov,
            r.seconds,
            100.0 * r.factorization_s / solver.max(f64::MIN_POSITIVE),
            r.peak
        );
        rows.push(r);
    }
    if rows.len() >= 2 {
        let x: Vec<f64> = rows.iter().map(|r| (r.nodes as f64).ln()).collect();
        let y: Vec<f64> = rows.iter().map(|r| r.seconds.ln()).collect();
        let local: Vec<String> = x
            .windows(2)
            .zip(y.windows(2))
            .map(|(a, b)| format!("{:.2}", (b[1] - b[0]) / (a[1] - a[0])))
            .collect();
        println!(
            "fitted exponent of the cost per increment: p = {:.2} (local {})",
            slope(&x, &y),
            local.join(", ")
        );
    }
    if let Some(path) = csv {
        let mut t = String::from(
            "rule,depth_mm,nodes,unknowns,increments,iterations,factorizations,krylov_iterations,\
             seconds_per_increment,factorization_seconds,peak_load\n",
        );
        for r in &rows {
            writeln!(
                t,
                "{rule},{},{},{},{},{},{},{},{:.6},{:.6},{:.3}",
                r.depth,
                r.nodes,
                r.unknowns,
                r.increments,
                r.iterations,
                r.factorizations,
                r.krylov,
                r.seconds,
                r.factorization_s,
                r.peak
            )?;
        }
        std::fs::write(&path, t)?;
    }
    Ok(())
}
