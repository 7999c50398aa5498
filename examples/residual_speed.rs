//! Cost of one f64 residual and of the element-AD tangent on meshes of a few thousand nodes: the tets
//! in the order given and sorted along the nodes' Hilbert curve, serial and on rayon pools of 1 and
//! 2 threads (bottom face fixed, the talk's law with all effects, state: seeded random field scaled
//! to S = 3 times the elastic limit).
//!
//! `LDPM_LAW=elastic` uses the elastic law instead (the same cost on every facet, so the figures
//! show the cost of the loop and its memory traffic alone).
//!
//! Run: `cargo run --release --example residual_speed [-- CELLS...]` (jittered box lattices, default
//! 9 15 21 → 1,000 / 4,096 / 10,648 nodes) or `[-- mesh DIR...]` (meshes written by `ldpm mesh`).
//! Prints milliseconds per residual (serial: mean CPU time over ≥ 0.4 s of runs; rayon: minimum
//! wall time of several runs), ns per facet, and the element-AD
//! tangent in law and tet mode as multiples of one serial f64 residual. Serial figures are CPU time
//! of the thread (unaffected by other processes on the machine, apart from shared caches); the rayon
//! figures are wall time, so they show a speed-up only where the cores are free.

use ldpm::assembly::{Residual, System};
use ldpm::boundary::{bottom_face_nodes, fixed_nodes_map};
use ldpm::jacobian::state::scaled_state;
use ldpm::jacobian::{ElementAd, ElementMode, JacobianBackend};
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, FacetLaw, On, TalkLaw, TalkOptions, TalkParams};
use ldpm::mesh::TetMesh;
use ldpm::model::{Model, Parallelism};
use ldpm::tessellation::delaunay::hilbert::tet_order;
use ldpm::{Tessellation, TessellationOptions};
use std::time::Instant;

/// CPU time of the calling thread, seconds (Linux `/proc/thread-self/schedstat`: time on a CPU,
/// robust to other processes sharing the cores), or `None` where unavailable.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(1e-9 * ns)
}

/// Minimum wall time of `reps` runs of `f`, seconds.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Mean CPU time of the calling thread per run of `f` (single-threaded work), seconds: runs
/// are repeated until the thread has spent `MIN_CPU` seconds, because the thread clock advances in
/// scheduler ticks (a few ms) on some kernels. Minimum wall time of `reps` runs where the thread
/// clock is unavailable.
fn cpu(reps: usize, mut f: impl FnMut()) -> f64 {
    const MIN_CPU: f64 = 0.4;
    let Some(c0) = thread_cpu() else {
        return time(reps, f);
    };
    f(); // warm-up
    let (c1, mut runs) = (thread_cpu().unwrap_or(c0), 0usize);
    loop {
        f();
        runs += 1;
        let spent = thread_cpu().unwrap_or(c1) - c1;
        if runs >= reps && spent >= MIN_CPU {
            return spent / runs as f64;
        }
    }
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("thread pool")
}

/// Timings of one mesh with `law`; returns the serial residual time (s).
fn run<L: FacetLaw>(
    label: &str,
    law: L,
    mesh: TetMesh,
    tangents: bool,
) -> Result<f64, Box<dyn std::error::Error>> {
    let tess = Tessellation::new(mesh, &TessellationOptions::default())?;
    let fixed = bottom_face_nodes(&tess.mesh);
    let dofs = fixed_nodes_map(tess.n_nodes(), &fixed);
    let (nodes, tets, facets) = (tess.n_nodes(), tess.n_tets(), tess.n_facets());
    let mut sys = System::new(Model::new(tess, law)?, dofs)?;
    let n = sys.n_unknowns();
    let h = sys.model.initial_history();
    let u = scaled_state(&sys, 1, 3.0);
    let mut r = vec![0.0; n];
    let reps = 7;

    let mut s = sys.scratch::<f64>();
    let serial = cpu(reps, || sys.residual_into(&u, 0.0, &h, &mut s, &mut r));
    let reference = r.clone();
    sys.set_parallelism(Parallelism::Rayon);
    let mut sp = sys.scratch::<f64>();
    let mut par = [0.0; 2];
    for (k, threads) in [1, 2].into_iter().enumerate() {
        par[k] = pool(threads)
            .install(|| time(reps, || sys.residual_into(&u, 0.0, &h, &mut sp, &mut r)));
        assert!(
            r.iter()
                .zip(&reference)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "parallel residual differs from the serial one"
        );
    }
    let per_facet = |t: f64| 1e9 * t / facets as f64;
    println!(
        "| {label} | {nodes} | {tets} | {facets} | {:.2} ({:.0} ns/facet) | {:.2} | {:.2} |",
        1e3 * serial,
        per_facet(serial),
        1e3 * par[0],
        1e3 * par[1],
    );
    if tangents {
        let mut values = vec![0.0; sys.pattern().nnz()];
        let mut cost = [0.0; 2];
        for (k, mode) in [ElementMode::Law, ElementMode::Tet].into_iter().enumerate() {
            let be = ElementAd { mode };
            let mut prep = be.prepare(&sys)?;
            cost[k] = cpu(3, || {
                be.jacobian_into(&mut prep, &sys, &u, 0.0, &h, &mut values)
                    .expect("element tangent");
            });
        }
        println!(
            "|   element-AD tangent | law mode {:.1} ms = {:.1} f64 residuals | tet mode {:.1} ms = {:.1} f64 residuals |",
            1e3 * cost[0],
            cost[0] / serial,
            1e3 * cost[1],
            cost[1] / serial
        );
    }
    Ok(serial)
}

/// The mesh with its tets sorted along the Hilbert curve of its nodes.
fn sorted(mesh: &TetMesh) -> Result<TetMesh, ldpm::MeshError> {
    let xs: Vec<[f64; 3]> = mesh.nodes.iter().map(|n| n.x).collect();
    let tets = tet_order(&xs, &mesh.tets)
        .into_iter()
        .map(|t| mesh.tets[t as usize])
        .collect();
    TetMesh::new(mesh.nodes.clone(), tets)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let elastic = std::env::var("LDPM_LAW").as_deref() == Ok("elastic");
    let meshes: Vec<(String, TetMesh)> = if args.first().map(String::as_str) == Some("mesh") {
        args[1..]
            .iter()
            .map(|d| {
                let d = std::path::Path::new(d);
                let m = TetMesh::read_csv(&d.join("nodes.csv"), &d.join("tets.csv"))?;
                Ok((d.display().to_string(), m))
            })
            .collect::<Result<_, Box<dyn std::error::Error>>>()?
    } else {
        let cells: Vec<usize> = args.iter().map(|a| a.parse()).collect::<Result<_, _>>()?;
        let cells = if cells.is_empty() {
            vec![9, 15, 21]
        } else {
            cells
        };
        cells
            .iter()
            .map(|&c| {
                let t = block_lattice([c; 3], [10.0 * c as f64; 3], 0.2, 1)?;
                Ok((format!("lattice {c}³"), t.mesh))
            })
            .collect::<Result<_, Box<dyn std::error::Error>>>()?
    };
    println!(
        "| mesh, tet order | nodes | tets | facets | serial ms (CPU) | rayon 1 thread ms (wall) | rayon 2 threads ms (wall) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (label, mesh) in meshes {
        let hil = sorted(&mesh)?;
        let (given, curve) = if elastic {
            let law = || Elastic::new(57_180.0, 0.25);
            (
                run(&format!("{label}, as given"), law()?, mesh, false)?,
                run(&format!("{label}, Hilbert"), law()?, hil, true)?,
            )
        } else {
            let law = || {
                TalkLaw::<On, On, On>::new(
                    TalkParams::builtin("three_point_bending")?,
                    TalkOptions::default(),
                )
            };
            (
                run(&format!("{label}, as given"), law()?, mesh, false)?,
                run(&format!("{label}, Hilbert"), law()?, hil, true)?,
            )
        };
        println!("|   Hilbert / given: {:.3} |", curve / given);
    }
    Ok(())
}
