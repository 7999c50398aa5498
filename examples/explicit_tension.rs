//! Explicit central-difference tension of a small jittered prism with the talk's law (three-point
//! bending parameters, all effects): the figures the static-vs-explicit comparison needs — steps,
//! Δt and its bounds, wall time, peak load, E_kin/W_ext and the energy error.
//!
//! Set-up: prism `n × n × 2n` cells of 10 mm; bottom nodes fixed, top nodes glued to a rigid grip
//! (u_x = u_y = 0) moving up with λ(t); velocity ramped over the first 500 steps (LDPMLab) to the
//! target velocity, chosen so that the run to `STRAIN_END` lasts `PERIODS` first axial periods
//! $T_1=2H/c$; mass-proportional damping with 10 % of critical on the first mode.
//!
//! Run: `cargo run --release --example explicit_tension -- [n=5] [periods=50] [parallel=0|1]
//! [fused=1|0]` (parallel: rayon's pool, `RAYON_NUM_THREADS` threads; fused, the default: one law
//! update per facet and step instead of a force pass and a history pass).

use ldpm::assembly::{DofConstraint, DofMapBuilder};
use ldpm::dynamics::{
    CentralDifference, ExplicitOptions, OutputRecord, Parallelism, Termination, UpdateScheme,
    VelocityRamp, run,
};
use ldpm::lattice::block_lattice;
use ldpm::material::{On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;
use ldpm::uniaxial::lattice_estimate;
use std::time::Instant;

const RHO: f64 = 2.4e-9;
const STRAIN_END: f64 = 3e-4;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(5), |s| s.parse())?;
    let periods: f64 = args.get(1).map_or(Ok(50.0), |s| s.parse())?;
    let parallel = args.get(2).is_some_and(|s| s == "1");
    let fused = args.get(3).is_none_or(|s| s == "1");
    let (lx, h) = (10.0 * n as f64, 20.0 * n as f64);

    let t0 = Instant::now();
    let tess = block_lattice([n, n, 2 * n], [lx, lx, h], 0.2, 1)?;
    let params = TalkParams::builtin("three_point_bending")?;
    let law = TalkLaw::<On, On, On>::new(params, TalkOptions::default())?;
    let model = Model::new(tess, law)?;
    let mut b = DofMapBuilder::new(model.n_dofs());
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        if nd.x[2] < 1e-9 {
            b.fix_node(i);
        } else if nd.x[2] > h - 1e-9 {
            for c in 0..2 {
                b.constrain(DofConstraint::Fixed {
                    dof: 6 * i + c,
                    value: 0.0,
                });
            }
            b.constrain(DofConstraint::Prescribed {
                dof: 6 * i + 2,
                value: 0.0,
                pattern: 1.0,
            });
        }
    }
    let map = b.build()?;
    let t_mesh = t0.elapsed().as_secs_f64();

    let (e_lit, _) = lattice_estimate(params.e0, params.alpha);
    let c = (e_lit / RHO).sqrt();
    let t1 = 2.0 * h / c;
    let lambda_end = STRAIN_END * h;
    let zeta = 2.0 * 0.1 * std::f64::consts::PI / t1;
    let opts = ExplicitOptions {
        density: RHO,
        damping: zeta,
        control: VelocityRamp {
            velocity: lambda_end / (periods * t1),
            ramp_steps: 500,
        },
        parallelism: if parallel {
            Parallelism::Rayon
        } else {
            Parallelism::Serial
        },
        update: if fused {
            UpdateScheme::Fused
        } else {
            UpdateScheme::Separate
        },
        ..Default::default()
    };
    let t1_setup = Instant::now();
    let mut cd = CentralDifference::new(&model, &map, &opts)?;
    let t_setup = t1_setup.elapsed().as_secs_f64();
    let info = cd.step_info().clone();
    println!(
        "prism {lx}×{lx}×{h} mm: {} nodes, {} tets, {} facets, {} unknowns",
        model.n_nodes(),
        model.n_tets(),
        model.n_facets(),
        map.n_reduced()
    );
    println!(
        "Δt = {:.4e} s = {:.2} × 2/ω_bound (element bound 2/ω = {:.4e} s, Gershgorin {:.4e} s); \
         T1 = {t1:.3e} s ({:.0} steps)",
        info.dt,
        info.ratio(),
        2.0 / info.bound.element.unwrap_or(f64::NAN).sqrt(),
        2.0 / info.bound.gershgorin.sqrt(),
        t1 / info.dt
    );
    println!(
        "target λ = {lambda_end:.4} mm at v = {:.3} mm/s ({periods} T1), ζ = {zeta:.3e} 1/s",
        opts.control.velocity
    );
    let term = Termination {
        target_control: Some(lambda_end),
        ..Default::default()
    };
    let area = lx * lx;
    let mut peak = OutputRecord::default();
    let mut max_ratio_after_ramp: f64 = 0.0;
    let ramp_end = 500.0 * info.dt;
    let every = 200;
    println!("     step   time (s)  λ (mm)   load (N)  σ (MPa)  E_kin/W_ext  energy err");
    let cpu0 = thread_cpu();
    let report = run(&mut cd, &term, every, &mut |r: &OutputRecord| {
        if r.load > peak.load {
            peak = *r;
        }
        if r.time > 2.0 * ramp_end {
            max_ratio_after_ramp = max_ratio_after_ramp.max(r.energies.kinetic_ratio());
        }
        if r.step % (5 * every) == 0 {
            println!(
                "{:>9} {:>10.3e} {:>7.5} {:>10.2} {:>8.3} {:>12.2e} {:>11.1e}",
                r.step,
                r.time,
                r.control,
                r.load,
                r.load / area,
                r.energies.kinetic_ratio(),
                r.energies.relative_error()
            );
        }
    })?;
    let cpu = cpu0.zip(thread_cpu()).map(|(a, b)| b - a);
    let per = |t: f64| 1e9 * t / (report.steps as f64 * model.n_facets() as f64);
    println!(
        "{:.0} ns per facet per step (wall){}",
        per(report.wall),
        match cpu {
            Some(c) if !parallel => format!(", {:.0} ns (CPU time of the stepping thread)", per(c)),
            _ => String::new(),
        }
    );
    let last = report.last;
    println!(
        "setup {t_mesh:.2} s (mesh) + {t_setup:.2} s (masses, bounds); {} steps in {:.2} s \
         ({:.1} µs/step, {}, {:?})",
        report.steps,
        report.wall,
        1e6 * report.wall / report.steps as f64,
        if parallel { "rayon" } else { "serial" },
        opts.update
    );
    println!(
        "peak load {:.1} N (σ = {:.3} MPa) at λ = {:.5} mm; E_kin/W_ext at the peak {:.2e}, max \
         after the ramp {:.2e}",
        peak.load,
        peak.load / area,
        peak.control,
        peak.energies.kinetic_ratio(),
        max_ratio_after_ramp
    );
    println!(
        "end: λ = {:.5} mm, load {:.1} N; W_ext = {:.4e} N·mm, W_int = {:.4e}, W_damp = {:.3e}, \
         E_kin = {:.3e}; energy error {:.2e}",
        last.control,
        last.load,
        last.energies.external,
        last.energies.internal,
        last.energies.damping,
        last.energies.kinetic,
        last.energies.relative_error()
    );
    Ok(())
}

/// CPU time of the calling thread, seconds (Linux `/proc/thread-self/schedstat`), unaffected by
/// other processes sharing the cores; `None` where unavailable.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(1e-9 * ns)
}
