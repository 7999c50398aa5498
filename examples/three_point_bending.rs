//! Three-point bending of a small half-notched beam, solved statically to 0.15 mm load-point
//! displacement (the talk's efficiency run, spec §8.5 / §9), printing increments, iterations,
//! cut-backs and the time split between residual, Jacobian, factorization and solve.
//!
//! Beam: Grégoire et al. geometry with D = 50 mm (175 × 50 × 50 mm, span 125 mm, notch to
//! mid-depth), coarse particles (d0 = 6 mm, da = 10 mm by default) so the example runs in a minute or
//! two. Material: the talk's law with the three-point-bending parameter set (spec §8.1). Supports:
//! bottom nodes within h/2 of x = 25 and x = 150 mm (uz fixed; ux on the left line; uy on both),
//! h = 1.1 d0 the boundary node spacing. Load: a rigid platen (master node at the top centre, bonded
//! to the top nodes within h of x = 87.5 mm, so that its rotations are held) pushed down by λ
//! newtons; arc-length (cylindrical, collaborative sign rule, path switch B) on the load factor,
//! control = the platen's deflection.
//!
//! Run: `cargo run --release --example three_point_bending [-- --d0 6 --modified --option-a --law-tangent]`
//! (`--law-tangent`: element AD in law mode, Bᵀ D_t B, instead of 24-direction AD of the tet kernel).

use ldpm::assembly::{DofConstraint, DofMapBuilder, System};
use ldpm::geometry::{AggregateVolume, Fuller, GeometrySpec, Specimen, generate};
use ldpm::jacobian::{ElementAd, ElementMode};
use ldpm::linalg::{FaerLu, FaerLuOptions};
use ldpm::material::{TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;
use ldpm::solve::lattice::{Control, ControlDof, LatticeProblem};
use ldpm::solve::*;

type Law = TalkLaw;
type Problem = LatticeProblem<Law, ElementAd, FaerLu>;

struct Progress {
    every: usize,
}

impl Observer<Problem> for Progress {
    fn on_attempt_failed(&mut self, f: &AttemptFailure, _s: &SolverState, _p: &Problem) {
        println!(
            "  increment {}: attempt failed (cut {}, variant {}, Δl {:.3e}): {}",
            f.increment, f.cut, f.variant, f.size, f.error
        );
    }
    fn on_increment(&mut self, r: &IncrementRecord, _s: &SolverState, _p: &Problem) {
        if r.increment % self.every == 0 || r.cutbacks > 0 || r.retries > 0 {
            println!(
                "{:5}  δ = {:.4} mm  P = {:8.1} N  it {:2}  switched {:4}  Δl {:.2e}  t {:.2} s",
                r.increment,
                r.control,
                r.load,
                r.iterations,
                r.switched,
                r.size,
                r.times.total()
            );
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str, default: f64| -> f64 {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let d0 = value("--d0", 6.0);
    let modified = args.iter().any(|a| a == "--modified");
    let option_a = args.iter().any(|a| a == "--option-a");
    let law_tangent = args.iter().any(|a| a == "--law-tangent");

    let spec = GeometrySpec::new(
        Specimen::gregoire_beam(50.0, 0.5),
        Fuller::new(d0, d0 * 5.0 / 3.0, 0.5)?,
        AggregateVolume::Fraction(0.7),
    );
    let h = spec.spacing();
    let g = generate(&spec, 7)?;
    let (tess, cut) = g.tessellate()?;
    let (length, depth, thickness, span) = (175.0, 50.0, 50.0, 125.0);
    let supports = [0.5 * (length - span), 0.5 * (length + span)];
    let xm = [0.5 * length, 0.5 * thickness, depth];
    let law: Law = TalkLaw::new(
        TalkParams::builtin("three_point_bending")?,
        TalkOptions::default(),
    )?;
    let model = Model::new(tess, law)?;
    println!(
        "beam D = 50 mm, d0 = {d0} mm: {} nodes, {} tets, {} facets ({cut} cut by the notch), {} DOFs",
        model.n_nodes(),
        model.n_tets(),
        model.n_facets(),
        model.n_dofs()
    );
    let mut b = DofMapBuilder::new(model.n_dofs());
    let m = b.add_master();
    let (mut n_sup, mut n_tied) = (0, 0);
    for (i, n) in model.tess.mesh.nodes.iter().enumerate() {
        let x = n.x;
        if x[2] < 1e-6 {
            for (k, s) in supports.iter().enumerate() {
                if (x[0] - s).abs() <= 0.5 * h {
                    b.constrain(DofConstraint::Fixed {
                        dof: 6 * i + 2,
                        value: 0.0,
                    });
                    b.constrain(DofConstraint::Fixed {
                        dof: 6 * i + 1,
                        value: 0.0,
                    });
                    if k == 0 {
                        b.constrain(DofConstraint::Fixed {
                            dof: 6 * i,
                            value: 0.0,
                        });
                    }
                    n_sup += 1;
                }
            }
        }
        if x[2] > depth - 1e-6 && (x[0] - xm[0]).abs() <= h {
            let r = [x[0] - xm[0], x[1] - xm[1], x[2] - xm[2]];
            for c in 0..3 {
                b.constrain(DofConstraint::Tie {
                    dof: 6 * i + c,
                    master: m,
                    r,
                });
            }
            n_tied += 1;
        }
    }
    println!("{n_sup} support nodes, {n_tied} nodes tied to the loading platen");
    let mut sys = System::new(model, b.build()?)?;
    let uz = sys.dofs.n_free() + 6 * m + 2;
    let mut q = vec![0.0; sys.dofs.n_reduced()];
    q[uz] = -1.0;
    sys.set_load_reduced(&q)?;
    let mut p = LatticeProblem::new(
        sys,
        ElementAd {
            mode: if law_tangent {
                ElementMode::Law
            } else {
                ElementMode::Tet
            },
        },
        FaerLu::new(FaerLuOptions::default()),
    )?;
    p.set_control(Control(vec![(ControlDof::Unknown(uz), -1.0)]))?;

    let mut state = SolverState::initial(&mut p)?;
    let mut stepper = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(300.0),
        max_ratio: 8.0,
        tangent: if modified {
            TangentPolicy::modified()
        } else {
            TangentPolicy::Full
        },
        path_switch: if option_a {
            PathSwitch::A
        } else {
            PathSwitch::B { max_passes: 3 }
        },
        ..Default::default()
    });
    let driver = Driver::new(DriverOptions {
        termination: Termination {
            target_control: Some(0.15),
            max_increments: 2000,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut progress = Progress { every: 10 };
    let rep = driver.run(&mut p, &mut stepper, &mut state, &mut [&mut progress]);

    let t = rep.times;
    let total = t.total();
    let pct = |x: f64| 100.0 * x / total.max(f64::MIN_POSITIVE);
    println!("stop: {:?}", rep.stop);
    println!(
        "tangent {}, path switch {:?}: {} increments, {} iterations ({} incl. failed attempts), {} cut-backs, {} retries, {} failed attempts",
        stepper.options.tangent.name(),
        stepper.options.path_switch,
        rep.increments,
        rep.iterations,
        rep.total_iterations,
        rep.cutbacks,
        rep.retries,
        rep.failed_attempts
    );
    println!(
        "peak load {:.1} N; final deflection {:.4} mm, load {:.1} N",
        rep.peak_load, rep.last.control, rep.last.load
    );
    println!(
        "time {:.2} s (wall {:.2} s): residual {:.2} s ({:.0} %, {} calls), Jacobian {:.2} s ({:.0} %, {}), \
         factorization {:.2} s ({:.0} %, {}), solve {:.2} s ({:.0} %, {}), commit {:.2} s ({:.0} %)",
        total,
        rep.wall,
        t.residual,
        pct(t.residual),
        t.residuals,
        t.jacobian,
        pct(t.jacobian),
        t.jacobians,
        t.factorization,
        pct(t.factorization),
        t.factorizations,
        t.solve,
        pct(t.solve),
        t.solves,
        t.commit,
        pct(t.commit)
    );
    if let Some(e) = rep.error() {
        return Err(format!("run failed: {e}").into());
    }
    Ok(())
}
