//! Free vibration of an undamped elastic lattice (spec §7.4 energy check), stability at and beyond
//! the stable-step limit (spec §7.3), and thread-count independence of the parallel loops.
//!
//! Energy of the central-difference scheme for $M\ddot u+Ku=0$ (symmetric $K$, the elastic lattice):
//! - the *shadow energy* $H^{n+1/2}=\tfrac12v^{n+1/2\,T}Mv^{n+1/2}+\tfrac12u^{nT}Ku^{n+1}$,
//!   $v^{n+1/2}=(u^{n+1}-u^n)/\Delta t$, is conserved exactly: $H^{n+1/2}-H^{n-1/2}=
//!   \tfrac12(v^{n+1/2}-v^{n-1/2})^TM(v^{n+1/2}+v^{n-1/2})+\tfrac12u^{nT}K(u^{n+1}-u^{n-1})=0$ by the
//!   update $M(v^{n+1/2}-v^{n-1/2})=-\Delta tKu^n$ — no drift at all, only rounding;
//! - the reported balance error uses $E^n=\tfrac12\dot u^{nT}M\dot u^n+\tfrac12u^{nT}Ku^n$ with the
//!   central velocity. Mode by mode ($x=(\omega\Delta t)^2$, discrete solution $B\sin(n\varphi)$,
//!   $\cos\varphi=1-x/2$): $E^n/E^0-1=\frac{x/4}{1-x/4}\sin^2(n\varphi)\in[0,\,x/(4-x)]$. So the error is
//!   never negative, bounded by $x_{max}/(4-x_{max})$ with $x_{max}=(\omega_{max}\Delta t)^2$, does not
//!   drift, and its time average $\approx\sum_kE_kx_k/8\propto\Delta t^2$.

use ldpm::assembly::{DofMap, DofMapBuilder};
use ldpm::dynamics::{
    CentralDifference, ExplicitOptions, MassLumping, NodalMass, Parallelism, ReducedMass, TimeStep,
    UpdateScheme, VelocityRamp, max_frequency_power,
};
use ldpm::error::{DofName, DynamicsError};
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RHO: f64 = 2.4e-9;

fn elastic_model() -> Model<Elastic> {
    let tess = block_lattice([3, 3, 3], [30.0; 3], 0.2, 11).unwrap();
    Model::new(tess, Elastic::new(57_180.0, 0.25).unwrap()).unwrap()
}

fn bottom_fixed(model: &Model<Elastic>) -> DofMap {
    let mut b = DofMapBuilder::new(model.n_dofs());
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        if nd.x[2] < 1e-9 {
            b.fix_node(i);
        }
    }
    b.build().unwrap()
}

/// True ω²_max by power iteration (converged to 1e-12 in the Rayleigh quotient).
fn true_omega2(model: &Model<Elastic>, map: &DofMap) -> f64 {
    let mass = NodalMass::new(&model.tess, RHO, MassLumping::Block).unwrap();
    let red = ReducedMass::new(&mass, map).unwrap();
    let p = max_frequency_power(
        model,
        &model.initial_history(),
        &mass,
        &red,
        map,
        1e-13,
        50_000,
        5,
    );
    assert!(p.change < 1e-12, "power iteration did not converge");
    p.omega2
}

/// Smooth initial velocity: a bending-like field v_x ∝ (z/H)², θ_y ∝ z/H, nothing else.
fn smooth_velocity(model: &Model<Elastic>, map: &DofMap) -> Vec<f64> {
    let mut v = vec![0.0; map.n_reduced()];
    for r in 0..map.n_reduced() {
        let d = map.full_of_reduced(r).unwrap();
        let z = model.tess.mesh.nodes[d / 6].x[2] / 30.0;
        v[r] = match d % 6 {
            0 => 1.0 * z * z,
            4 => 2.0 * z / 30.0,
            _ => 0.0,
        };
    }
    v
}

fn random_velocity(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random::<f64>() - 0.5).collect()
}

struct Vibration {
    /// Reported relative energy errors, signed (E − E0)/E0, per step.
    errors: Vec<f64>,
    /// Shadow energies H^{n+1/2}.
    shadow: Vec<f64>,
}

fn vibrate(
    model: &Model<Elastic>,
    map: &DofMap,
    v0: &[f64],
    dt: f64,
    duration: f64,
) -> Result<Vibration, DynamicsError> {
    let opts = ExplicitOptions {
        density: RHO,
        time_step: TimeStep::Fixed(dt),
        ..Default::default()
    };
    let mut cd = CentralDifference::new(model, map, &opts)?;
    cd.set_initial_state(&vec![0.0; map.n_reduced()], v0)?;
    let hist = model.initial_history();
    let n = model.n_dofs();
    let (mut f, mut vh) = (vec![0.0; n], vec![0.0; n]);
    let steps = (duration / dt).round() as usize;
    let mut out = Vibration {
        errors: Vec::with_capacity(steps),
        shadow: Vec::with_capacity(steps),
    };
    for _ in 0..steps {
        cd.step()?;
        let e = cd.record().energies;
        out.errors.push(e.error() / e.initial_kinetic);
        let (un, un1) = (cd.previous_displacements(), cd.displacements());
        model.internal_forces_into(un1, &hist, &mut f);
        for k in 0..n {
            vh[k] = (un1[k] - un[k]) / dt;
        }
        let pot: f64 = un.iter().zip(&f).map(|(a, b)| a * b).sum();
        out.shadow.push(cd.mass().kinetic_energy(&vh) + 0.5 * pot);
    }
    Ok(out)
}

#[test]
fn undamped_elastic_vibration_conserves_energy() {
    let model = elastic_model();
    let map = bottom_fixed(&model);
    let v0 = smooth_velocity(&model, &map);
    let w2 = true_omega2(&model, &map);
    let auto = CentralDifference::new(&model, &map, &ExplicitOptions::default())
        .unwrap()
        .dt();
    let duration = 4000.0 * auto;
    let a = vibrate(&model, &map, &v0, auto, duration).unwrap();
    let x = w2 * auto * auto;
    let bound = x / (4.0 - x);
    let e0 = a.shadow[0];
    let shadow_drift = a
        .shadow
        .iter()
        .map(|h| (h / e0 - 1.0).abs())
        .fold(0.0, f64::max);
    let (lo, hi) = a
        .errors
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &e| {
            (l.min(e), h.max(e))
        });
    println!(
        "Δt = {auto:.3e} s (ω_max Δt = {:.3}): shadow drift {shadow_drift:.1e}, E error in \
         [{lo:.2e}, {hi:.2e}], bound {bound:.3}",
        x.sqrt()
    );
    // exact invariant: 4000 steps of rounding (≈1e-16 per operation, a few hundred per step)
    assert!(
        shadow_drift < 1e-10,
        "shadow energy drifts by {shadow_drift:e}"
    );
    // the reported error lies in [0, x/(4−x)] (module docs); −1e-12 allows rounding
    assert!(lo > -1e-12, "energy below the initial energy: {lo:e}");
    assert!(hi <= bound, "energy error {hi:e} above the bound {bound:e}");
    // no drift: the last quarter's mean is the first quarter's to within the sampling of the
    // oscillating sin² factors (the two means estimate the same Σ E_k x_k/8)
    let q = a.errors.len() / 4;
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let (m1, m4) = (mean(&a.errors[..q]), mean(&a.errors[3 * q..]));
    assert!(
        (m4 / m1 - 1.0).abs() < 0.25,
        "first quarter {m1:e}, last {m4:e}"
    );
    // second order: per mode the time-averaged error is (x/8)/(1 − x/4) ≈ x/8 (1 + x/4), so halving
    // Δt divides it by 4 (1 + 3x/16 + …). Compared between Δt/2 and Δt/4, where x ≤ (ω_max Δt/2)²
    // ≈ 0.26 makes the correction ≤ 5 %.
    let b = vibrate(&model, &map, &v0, 0.5 * auto, duration).unwrap();
    let c = vibrate(&model, &map, &v0, 0.25 * auto, duration).unwrap();
    let ratio = mean(&b.errors) / mean(&c.errors);
    println!(
        "mean error ratio Δt : Δt/2 = {:.3}, Δt/2 : Δt/4 = {ratio:.3}",
        mean(&a.errors) / mean(&b.errors)
    );
    assert!(ratio > 3.8 && ratio < 4.25, "error ratio {ratio}");
}

#[test]
fn stable_at_the_bound_and_divergent_beyond_the_true_limit() {
    let model = elastic_model();
    let map = bottom_fixed(&model);
    let w2 = true_omega2(&model, &map);
    let critical = 2.0 / w2.sqrt();
    let cd = CentralDifference::new(
        &model,
        &map,
        &ExplicitOptions {
            time_step: TimeStep::Auto { safety: 1.0 },
            ..Default::default()
        },
    )
    .unwrap();
    let at_bound = cd.dt();
    println!(
        "true critical step {critical:.4e} s, bound {at_bound:.4e} s (ratio {:.3})",
        at_bound / critical
    );
    assert!(at_bound <= critical);
    // every mode is excited by a random velocity
    let v0 = random_velocity(map.n_reduced(), 21);
    let run = |dt: f64| vibrate(&model, &map, &v0, dt, 3000.0 * dt);
    let check_bounded = |dt: f64| {
        let r = run(dt).unwrap();
        let x = w2 * dt * dt;
        let worst = r.errors.iter().fold(0.0, |a: f64, &b| a.max(b.abs()));
        assert!(worst <= x / (4.0 - x), "Δt {dt:e}: error {worst:e}");
        worst
    };
    let w_bound = check_bounded(at_bound);
    let w_098 = check_bounded(0.98 * critical);
    println!("energy error: {w_bound:.3} at 1.0× the bound, {w_098:.2} at 0.98× the true limit");
    // beyond the limit the top mode grows by |r| per step (r² + (x − 2) r + 1 = 0): |r| ≈ 1.5 at
    // 1.02×, 6.9 at 1.5× — the state overflows and the guard names the step and the DOF
    for factor in [1.02, 1.5] {
        match run(factor * critical) {
            Err(DynamicsError::NonFinite { step, dof, .. }) => {
                println!("{factor}× the true limit: non-finite at step {step}, {dof}");
                assert!(step < 3000);
                assert!(
                    matches!(dof, DofName::Node { node, component } if node < 64 && component < 6)
                );
            }
            Err(e) => panic!("unexpected error {e}"),
            Ok(_) => panic!("{factor}× the true critical step did not diverge"),
        }
    }
}

#[test]
fn parallel_loops_give_identical_results_for_one_and_two_threads() {
    let tess = block_lattice([3, 3, 4], [30.0, 30.0, 40.0], 0.2, 3).unwrap();
    let params = TalkParams::builtin("three_point_bending").unwrap();
    let law = TalkLaw::<On, On, On>::new(params, TalkOptions::default()).unwrap();
    let model = Model::new(tess, law).unwrap();
    let mut b = DofMapBuilder::new(model.n_dofs());
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        if nd.x[2] < 1e-9 {
            b.fix_node(i);
        } else if nd.x[2] > 40.0 - 1e-9 {
            b.constrain(ldpm::assembly::DofConstraint::Prescribed {
                dof: 6 * i + 2,
                value: 0.0,
                pattern: 1.0,
            });
        }
    }
    let map = b.build().unwrap();
    // fast tension: the peak strain σ_t/E0 ≈ 4.6e-5 is passed after ~150 steps
    let run = |par: Parallelism, update: UpdateScheme| {
        let opts = ExplicitOptions {
            parallelism: par,
            update,
            control: VelocityRamp {
                velocity: 400.0,
                ramp_steps: 50,
            },
            damping: 1e5,
            ..Default::default()
        };
        let mut cd = CentralDifference::new(&model, &map, &opts).unwrap();
        let mut switched = 0;
        for _ in 0..400 {
            cd.step().unwrap();
            switched += cd.record().switched;
        }
        (
            cd.displacements().to_vec(),
            cd.histories().to_vec(),
            cd.record(),
            switched,
        )
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let virgin = model.initial_history();
    let mut finals = Vec::new();
    for scheme in [UpdateScheme::Separate, UpdateScheme::Fused] {
        let serial = run(Parallelism::Serial, scheme);
        let one = pool(1).install(|| run(Parallelism::Rayon, scheme));
        let two = pool(2).install(|| run(Parallelism::Rayon, scheme));
        let damaged = serial.1.iter().zip(&virgin).filter(|(h, v)| h != v).count();
        println!(
            "{scheme:?}: {} of {} facets left their virgin state, {} switches, load {:.2} N",
            damaged,
            virgin.len(),
            serial.3,
            serial.2.load
        );
        assert!(damaged > 0, "the run should reach the nonlinear range");
        // bit-identical: per-tet buffers scattered in tet order, facet updates independent
        for (name, other) in [("1 thread", &one), ("2 threads", &two)] {
            assert!(
                serial.0 == other.0,
                "{scheme:?}, {name}: displacements differ"
            );
            assert!(serial.1 == other.1, "{scheme:?}, {name}: histories differ");
            assert!(serial.2 == other.2, "{scheme:?}, {name}: records differ");
        }
        finals.push(serial.2);
    }
    // the two schemes differ only at the steps where a facet switches path (one step's stress on
    // the old vs the new path), and a switch happens where the two paths meet (spec §4.3), so the
    // difference is a small fraction of one step's stress increment on a few facets
    let (a, b) = (finals[0], finals[1]);
    let rel = (a.load - b.load).abs() / a.load.abs();
    println!(
        "separate vs fused: load {:.3} vs {:.3} N ({rel:.1e})",
        a.load, b.load
    );
    assert!(rel < 1e-6, "separate {} vs fused {}", a.load, b.load);
}
