//! Implicit dynamics (`[solver] stepper = "implicit"`, `ldpm::solve::implicit`): the quasi-static
//! limit against displacement control, agreement with the explicit solver at the same velocity,
//! and the scene keys. Every run goes through the composition root (`ldpm::run::run` on a
//! `Setup`), as `ldpm run` does.

mod common;

use common::specimens::{talk_law, tension_block};
use ldpm::dynamics::mass::dense_reduced_mass;
use ldpm::dynamics::{MassLumping, NodalMass};
use ldpm::io::response::read_response;
use ldpm::run::{Quiet, Status, Summary, run};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use ldpm::solve::{Inertial, StaticProblem};
use std::path::PathBuf;

const UC_QUICK: &str = "examples/scenes/unconfined_compression_quick.toml";
const UC_EXPLICIT: &str = "examples/scenes/unconfined_compression_explicit_quick.toml";

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-implicit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A run of scene file `file` with the overrides (no VTU, no plot): its summary and the
/// `response.csv` columns `control`, `load` and, when present, `kinetic_energy`.
struct Run {
    summary: Summary,
    control: Vec<f64>,
    load: Vec<f64>,
    kinetic: Vec<f64>,
    columns: Vec<String>,
}

fn run_scene(file: &str, tag: &str, overrides: &[&str]) -> Run {
    let text = std::fs::read_to_string(file).unwrap();
    let mut o: Vec<String> = vec!["output.vtu_every=0".into(), "output.plot=false".into()];
    o.extend(overrides.iter().map(|s| s.to_string()));
    let scene = Scene::parse_with(&text, file, &o).unwrap();
    let setup = Setup::new(scene, file).unwrap();
    let out = tmp(tag);
    let summary = run(&setup, &out, &mut Quiet).unwrap();
    let (columns, rows) = read_response(&out.join("response.csv")).unwrap();
    assert_eq!(rows.len(), summary.increments, "{tag}: rows vs increments");
    let col = |name: &str| -> Vec<f64> {
        columns
            .iter()
            .position(|c| c == name)
            .map_or_else(Vec::new, |i| rows.iter().map(|r| r[i]).collect())
    };
    let r = Run {
        control: col("control"),
        load: col("load"),
        kinetic: col("kinetic_energy"),
        columns: columns.clone(),
        summary,
    };
    let _ = std::fs::remove_dir_all(out);
    r
}

/// Linear interpolation of `(x, y)` (x increasing) at `x0`.
fn at(x: &[f64], y: &[f64], x0: f64) -> f64 {
    let k = x.partition_point(|&v| v < x0);
    assert!(
        k > 0 && k < x.len(),
        "{x0} outside [{}, {}]",
        x[0],
        x[x.len() - 1]
    );
    let s = (x0 - x[k - 1]) / (x[k] - x[k - 1]);
    y[k - 1] + s * (y[k] - y[k - 1])
}

/// Slowly loaded, the implicit run is the static one:
/// - on the elastic part exactly (up to rounding): the run starts with the quasi-static velocity
///   $v_0=\dot\lambda K_0^{-1}\hat q$ and zero acceleration, so while the response is linear the
///   Newmark predictor is the static solution and the inertial force vanishes there;
/// - past the onset of cracking (about 0.0074 mm on the quick cube) the acceleration no longer
///   vanishes, and the load differs from the static one by the inertial force $M_r a$, which at a
///   given control grows as the square of the loading velocity ($a=\ddot u$ with $u$ a function
///   of $\lambda=\dot\lambda t$). Checked: the difference at the target shrinks 100-fold from 3 to
///   0.3 mm/s (within a factor of two either way, since the step sequences need not coincide).
#[test]
fn slowly_loaded_implicit_dynamics_is_the_static_run_up_to_inertia_of_order_v_squared() {
    let stat = run_scene(UC_QUICK, "qs-static", &["solver.stepper=displacement"]);
    assert_eq!(stat.summary.status, Status::Completed);
    let imp = |v: &str| {
        let r = run_scene(
            UC_QUICK,
            &format!("qs-{v}"),
            &["solver.stepper=implicit", &format!("solver.velocity={v}")],
        );
        assert_eq!(
            r.summary.status,
            Status::Completed,
            "{:?}",
            r.summary.reason
        );
        assert_eq!(r.summary.stepper, "implicit");
        assert!(r.columns.iter().any(|c| c == "time"));
        r
    };
    let fast = imp("3");
    let slow = imp("0.3");
    // The elastic rows: the same steps as the static run and the same loads to rounding.
    let p_ref = *stat.load.last().unwrap();
    let mut elastic = 0;
    for (k, (&c, &p)) in fast.control.iter().zip(&fast.load).enumerate() {
        if c > 0.006 {
            break;
        }
        assert_eq!(c, stat.control[k], "row {k}: control");
        // rounding of a few thousand-term sums, relative to the final load
        assert!(
            (p - stat.load[k]).abs() <= 1e-11 * p_ref,
            "row {k}: {p} vs {}",
            stat.load[k]
        );
        elastic += 1;
    }
    assert!(elastic >= 4, "{elastic} elastic rows");
    // Past the onset: the difference at the target, where all three runs land exactly.
    let d = |r: &Run| {
        assert_eq!(r.control.last(), stat.control.last());
        (r.load.last().unwrap() - p_ref).abs() / p_ref
    };
    let (d_fast, d_slow) = (d(&fast), d(&slow));
    // Bound on the inertial force: the whole mass (ρV = 6.5e-5 t) at the acceleration v²/δc of a
    // velocity field that changes over δc = 0.001 mm of control as the cracks start, at 3 mm/s:
    // 0.6 N, 8e-5 of the load. The measured difference is 1.1e-7 (little of the mass
    // accelerates); asserted: 1e-5.
    assert!(d_fast > 0.0 && d_fast < 1e-5, "{d_fast}");
    let ratio = d_fast / d_slow;
    assert!(
        (50.0..=200.0).contains(&ratio),
        "{d_fast} / {d_slow} = {ratio}"
    );
}

/// At the same velocity (9.5 mm/s, the bonded quick cube, the talk's full law) the implicit and
/// the explicit solver integrate the same equations of motion: their load–shortening curves
/// agree through the onset of cracking and the first 2,000 facet snaps up to 0.025 mm, where
/// the static solvers stop at 0.01 mm. Bound: 1 % of the load; measured at most 0.4 % (the
/// trapezoidal rule at steps up to twice the explicit one's critical step against central
/// differences at 0.8 of it; the explicit run also starts with its velocity ramp).
#[test]
fn implicit_dynamics_follows_the_explicit_solver_at_the_same_velocity() {
    let set = ["experiment.target=0.025", "solver.velocity=9.5"];
    let exp = run_scene(UC_EXPLICIT, "vs-explicit", &set);
    assert_eq!(exp.summary.status, Status::Completed);
    let mut o = set.to_vec();
    o.push("solver.stepper=implicit");
    let imp = run_scene(UC_QUICK, "vs-implicit", &o);
    assert_eq!(
        imp.summary.status,
        Status::Completed,
        "{:?}",
        imp.summary.reason
    );
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for (&c, &p) in exp.control.iter().zip(&exp.load) {
        if !(0.004..=0.0249).contains(&c) {
            continue;
        }
        let q = at(&imp.control, &imp.load, c);
        worst = worst.max((q - p).abs() / p);
        compared += 1;
    }
    assert!(compared > 50, "{compared} rows compared");
    assert!(worst < 0.01, "largest relative difference {worst}");
    // the kinetic energy stays a small part of the work at this rate (quasi-static loading)
    let work: f64 = imp
        .control
        .windows(2)
        .zip(imp.load.windows(2))
        .map(|(c, p)| 0.5 * (p[0] + p[1]) * (c[1] - c[0]))
        .sum();
    let ke = imp.kinetic.iter().fold(0.0f64, |m, &k| m.max(k));
    assert!(ke < 1e-3 * work, "kinetic {ke} vs work {work}");
}

/// The scene keys of the implicit stepper: `newmark_gamma` is refused on other steppers and
/// outside [0.5, 1]; the explicit integrator's own keys and the arc-length's path constraint
/// are refused on it; force loading and cycles are refused, each by name.
#[test]
fn implicit_scene_keys_are_checked_by_name() {
    let text = std::fs::read_to_string(UC_QUICK).unwrap();
    let err = |set: &[&str]| -> String {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        match Scene::parse_with(&text, UC_QUICK, &set) {
            Err(e) => e.to_string(),
            Ok(s) => Setup::new(s, UC_QUICK)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default(),
        }
    };
    let e = err(&["solver.newmark_gamma=0.6"]);
    assert!(e.contains("newmark_gamma") && e.contains("implicit"), "{e}");
    let e = err(&["solver.stepper=implicit", "solver.newmark_gamma=0.4"]);
    assert!(e.contains("newmark_gamma") && e.contains("[0.5, 1]"), "{e}");
    for key in ["mass_scaling=2", "safety=0.5", "ramp_steps=10"] {
        let e = err(&["solver.stepper=implicit", &format!("solver.{key}")]);
        let name = key.split('=').next().unwrap();
        assert!(e.contains(name), "{key}: {e}");
    }
    let e = err(&[
        "solver.stepper=implicit",
        "solver.path_constraint=dissipation",
    ]);
    assert!(e.contains("path_constraint"), "{e}");
    let e = err(&["solver.stepper=implicit", "experiment.cycles=[0.005]"]);
    assert!(e.contains("cycles"), "{e}");
    // accepted: the static keys of its increments and the dynamic ones it shares
    let ok = err(&[
        "solver.stepper=implicit",
        "solver.newmark_gamma=0.6",
        "solver.velocity=2",
        "solver.damping=10",
        "solver.density=2.3e-9",
        "solver.tangent=krylov",
        "solver.tolerance=1e-5",
    ]);
    assert!(ok.is_empty(), "{ok}");
}

/// A mass $m$ on a spring $k$ whose other end moves at the constant velocity $V$, with the damping
/// $C=\zeta m$: the problem of the implicit stepper reduced to one unknown, with the exact
/// solution to check the integrator against.
mod oscillator {
    use ldpm::solve::{Inertial, Measures, SolveError, StaticProblem};

    pub struct Oscillator {
        pub k: f64,
        pub m: f64,
        // the inertial terms of the current step: k_in (u − ũ) + b
        k_in: f64,
        u_tilde: f64,
        b: f64,
        v: f64,
        lambda: f64,
        qhat: [f64; 1],
        q: [f64; 1],
        w: [f64; 1],
        factor: f64,
        measures: Measures,
    }

    impl Oscillator {
        pub fn new(k: f64, m: f64) -> Self {
            Self {
                k,
                m,
                k_in: 0.0,
                u_tilde: 0.0,
                b: 0.0,
                v: 0.0,
                lambda: 0.0,
                qhat: [k],
                q: [0.0],
                w: [1.0],
                factor: 0.0,
                measures: Measures::default(),
            }
        }
    }

    impl StaticProblem for Oscillator {
        type Snapshot = ();
        fn n_unknowns(&self) -> usize {
            1
        }
        /// $R=k(u-\lambda)$ plus the inertial terms.
        fn residual_into(
            &mut self,
            u: &[f64],
            lambda: f64,
            out: &mut [f64],
        ) -> Result<(), SolveError> {
            out[0] = self.k * (u[0] - lambda);
            if self.k_in != 0.0 {
                out[0] += self.m * (self.k_in * (u[0] - self.u_tilde) + self.b);
            }
            self.lambda = lambda;
            self.measures = Measures {
                load: self.k * (lambda - u[0]),
                control: lambda,
            };
            Ok(())
        }
        fn reaction_norm(&self) -> f64 {
            self.measures.load.abs()
        }
        fn assemble(&mut self, _u: &[f64], _lambda: f64) -> Result<(), SolveError> {
            self.factor = self.k + self.k_in * self.m;
            Ok(())
        }
        fn factorize(&mut self) -> Result<(), SolveError> {
            Ok(())
        }
        fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
            rhs[0] /= self.factor;
            Ok(())
        }
        fn reference_load(&self) -> &[f64] {
            &self.qhat
        }
        fn load_pattern(&self) -> &[f64] {
            &self.q
        }
        fn weights(&self) -> &[f64] {
            &self.w
        }
        fn measures(&self) -> Measures {
            self.measures
        }
        fn commit(&mut self, _u: &[f64], _lambda: f64) -> Result<usize, SolveError> {
            Ok(0)
        }
        fn new_snapshot(&self) -> Self::Snapshot {}
        fn save(&self, _snap: &mut Self::Snapshot) {}
        fn restore(&mut self, _snap: &Self::Snapshot) {}
    }

    impl Inertial for Oscillator {
        fn set_inertia(&mut self, k: f64, u_tilde: &[f64], b: &[f64]) -> Result<(), SolveError> {
            (self.k_in, self.u_tilde, self.b) = (k, u_tilde[0], b[0]);
            Ok(())
        }
        fn mass_mul(&self, x: &[f64], y: &mut [f64]) {
            y[0] = self.m * x[0];
        }
        fn mass_solve(&self, f: &[f64], x: &mut [f64]) {
            x[0] = f[0] / self.m;
        }
        /// The moving support carries no mass.
        fn pattern_drag(&self) -> &[f64] {
            &[0.0]
        }
        fn set_velocity(&mut self, v: &[f64]) {
            self.v = v[0];
        }
        fn kinetic_energy(&self) -> f64 {
            0.5 * self.m * self.v * self.v
        }
    }
}

/// The largest deviation from the exact solution of the driven, damped oscillator over two
/// periods with `steps_per_period` fixed time steps and Newmark γ.
///
/// With $x=u-Vt+\zeta V/\omega^2$: $\ddot x+\zeta\dot x+\omega^2x=0$, $x(0)=\zeta V/\omega^2$ (the start
/// $v_0=V$, $a_0=0$ is the quasi-static one), $\dot x(0)=0$, so
/// $x=x_0e^{-\zeta t/2}(\cos\omega_dt+\tfrac{\zeta}{2\omega_d}\sin\omega_dt)$, $\omega_d^2=\omega^2-\zeta^2/4$.
/// Returns (largest |u − u_exact| / x0, kinetic energy at the end over its exact value).
fn oscillator_error(steps_per_period: usize, gamma: f64) -> (f64, f64) {
    use ldpm::solve::{
        DisplacementControl, DisplacementControlOptions, Driver, DriverOptions, ImplicitDynamics,
        IncrementRecord, NewmarkOptions, Observer, SolverState, StopReason, Termination,
    };
    let (k, m, zeta, vel): (f64, f64, f64, f64) = (4.0, 1.0, 0.4, 1.0);
    let omega = (k / m).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let dt = period / steps_per_period as f64;
    let mut p = oscillator::Oscillator::new(k, m);
    let mut stepper = ImplicitDynamics::new(
        NewmarkOptions {
            gamma,
            lambda_rate: vel,
            damping: zeta,
        },
        DisplacementControl::new(DisplacementControlOptions {
            dlambda: vel * dt,
            adaptive: false,
            ..Default::default()
        }),
    );
    struct Track(Vec<(f64, f64)>);
    impl Observer<oscillator::Oscillator> for Track {
        fn on_increment(
            &mut self,
            r: &IncrementRecord,
            s: &SolverState,
            _p: &oscillator::Oscillator,
        ) {
            self.0.push((r.lambda, s.u[0]));
        }
    }
    let mut track = Track(Vec::new());
    let mut state = SolverState::initial(&mut p).unwrap();
    let n = 2 * steps_per_period;
    let rep = Driver::new(DriverOptions {
        termination: Termination {
            target_control: None,
            load_drop: None,
            max_increments: n,
            stop_through_zero: false,
        },
        ..Default::default()
    })
    .run(&mut p, &mut stepper, &mut state, &mut [&mut track]);
    assert_eq!(rep.stop, StopReason::MaxIncrements);
    assert_eq!(track.0.len(), n);
    let x0 = zeta * vel / (omega * omega);
    let wd = (omega * omega - 0.25 * zeta * zeta).sqrt();
    let x = |t: f64| {
        x0 * (-0.5 * zeta * t).exp() * ((wd * t).cos() + zeta / (2.0 * wd) * (wd * t).sin())
    };
    let xdot = |t: f64| -x0 * (-0.5 * zeta * t).exp() * (omega * omega / wd) * (wd * t).sin();
    let mut worst: f64 = 0.0;
    for &(lambda, u) in &track.0 {
        let t = lambda / vel;
        let exact = vel * t - x0 + x(t);
        worst = worst.max((u - exact).abs() / x0);
    }
    let t_end = track.0.last().unwrap().0 / vel;
    let v_exact = vel + xdot(t_end);
    let ke_ratio = stepper.velocity()[0].powi(2) / v_exact.powi(2);
    (worst, ke_ratio)
}

/// The Newmark stepper on the one-unknown oscillator: the trapezoidal rule (γ = 1/2) follows the
/// exact damped response with the error of a second-order method. Its phase error is
/// $(\omega\Delta t)^2/12$ per radian: at 100 steps per period 4.1·10⁻³ rad over the two periods,
/// on an amplitude that has decayed to 0.28 $x_0$ by then, so the deviation stays below 5·10⁻³
/// of $x_0$ (measured 1.2·10⁻³), and halving the step divides it by four (within [3, 5]). γ = 0.6
/// is first order (its error halves with the step) and less accurate. This also checks the
/// start: a zero initial acceleration with damping on made even γ = 1/2 first order.
#[test]
fn newmark_follows_the_exact_driven_damped_oscillator_to_its_order() {
    let (e100, ke100) = oscillator_error(100, 0.5);
    let (e200, _) = oscillator_error(200, 0.5);
    assert!(e100 < 5e-3, "{e100}");
    let r = e100 / e200;
    assert!(
        (3.0..=5.0).contains(&r),
        "second order: {e100} / {e200} = {r}"
    );
    assert!((ke100 - 1.0).abs() < 1e-2, "{ke100}");
    let (f100, _) = oscillator_error(100, 0.6);
    let (f200, _) = oscillator_error(200, 0.6);
    let r = f100 / f200;
    assert!(
        (1.6..=2.4).contains(&r),
        "first order: {f100} / {f200} = {r}"
    );
    assert!(
        f100 > e100,
        "γ = 0.6 is the less accurate: {f100} vs {e100}"
    );
}

/// The lattice's inertial terms against the dense reduced mass $M_r=T^TMT$ on a 3 × 3 × 3 tension
/// block (prescribed top face, held base; the top nodes' prescribed $u_z$ couples to their free
/// rotations through the cell blocks, so the pattern drag is not zero): the residual gains
/// exactly $M_r(k(u-\tilde u)+b)$, the tangent $kM_r$, `mass_mul` and `mass_solve` are $M_r$ and
/// its inverse, `pattern_drag` solves $M_rz=T^TM\hat u$, and the kinetic energy is $\tfrac12v^TM_rv$.
/// Bounds: rounding of sums over at most a few hundred terms, relative to the largest entry.
#[test]
fn the_lattice_inertial_terms_are_the_reduced_mass() {
    use rand::{Rng, SeedableRng};
    let mut p = tension_block([3, 3, 3], [30.0, 30.0, 30.0], 7, talk_law(None));
    let mass = NodalMass::new(&p.sys.model.tess, 2.4e-9, MassLumping::Block).unwrap();
    p.set_mass(&mass).unwrap();
    let dense = dense_reduced_mass(&mass, &p.sys.dofs);
    let n = p.n_unknowns();
    assert_eq!(dense.nrows(), n);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut vec =
        |s: f64| -> Vec<f64> { (0..n).map(|_| s * rng.random_range(-1.0..1.0)).collect() };
    let (u, u_tilde, b, x) = (vec(1e-3), vec(1e-3), vec(10.0), vec(1.0));
    let (k, lambda) = (3e12, 2e-3);
    let mul = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| dense[(i, j)] * v[j]).sum())
            .collect()
    };
    let close = |a: &[f64], b: &[f64], what: &str| {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0, "{what}: zero reference");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-12 * scale, "{what}[{i}]: {x} vs {y}");
        }
    };
    // residual
    let zeros = vec![0.0; n];
    let mut r0 = vec![0.0; n];
    let mut r1 = vec![0.0; n];
    p.set_inertia(0.0, &zeros, &zeros).unwrap();
    p.residual_into(&u, lambda, &mut r0).unwrap();
    p.set_inertia(k, &u_tilde, &b).unwrap();
    p.residual_into(&u, lambda, &mut r1).unwrap();
    let w: Vec<f64> = (0..n).map(|i| k * (u[i] - u_tilde[i]) + b[i]).collect();
    let diff: Vec<f64> = r1.iter().zip(&r0).map(|(a, b)| a - b).collect();
    close(&diff, &mul(&w), "residual terms");
    // tangent
    let (mut y0, mut y1) = (vec![0.0; n], vec![0.0; n]);
    p.assemble(&u, lambda).unwrap();
    p.tangent_mul(&x, &mut y1).unwrap();
    p.set_inertia(0.0, &zeros, &zeros).unwrap();
    p.assemble(&u, lambda).unwrap();
    p.tangent_mul(&x, &mut y0).unwrap();
    let diff: Vec<f64> = y1.iter().zip(&y0).map(|(a, b)| a - b).collect();
    let kmx: Vec<f64> = mul(&x).iter().map(|v| k * v).collect();
    close(&diff, &kmx, "tangent terms");
    // products, solves, drag, kinetic energy
    let mut y = vec![0.0; n];
    p.mass_mul(&x, &mut y);
    close(&y, &mul(&x), "mass_mul");
    let mut z = vec![0.0; n];
    p.mass_solve(&mul(&x), &mut z);
    close(&z, &x, "mass_solve");
    let mut mu = vec![0.0; p.sys.dofs.n_full()];
    mass.mul_into(p.sys.dofs.u_hat(), &mut mu);
    let mut m_hat = vec![0.0; n];
    p.sys.dofs.restrict_into(&mu, &mut m_hat);
    assert!(
        m_hat.iter().any(|v| *v != 0.0),
        "the pattern moves no mass of the unknowns"
    );
    close(&mul(p.pattern_drag()), &m_hat, "pattern drag");
    p.set_velocity(&x);
    let ke = 0.5 * x.iter().zip(mul(&x)).map(|(a, b)| a * b).sum::<f64>();
    assert!(
        (p.kinetic_energy() - ke).abs() <= 1e-12 * ke,
        "{} vs {ke}",
        p.kinetic_energy()
    );
}

/// An implicit run whose smallest time step fails stops typed with the time step, not with the
/// static "no equilibrium at the next prescribed load factor": one Newton iteration per step
/// (`max_iterations = 1`) converges on the elastic branch but not once the cube cracks, so the
/// cut-backs run out. The error names the smallest Δt and the time of the last converged step
/// ($\lambda/\dot\lambda$, the `time` column of its row); the rows before it are written.
#[test]
fn implicit_run_without_a_converged_time_step_stops_with_the_time_step() {
    let r = run_scene(
        UC_QUICK,
        "no-time-step",
        &[
            "solver.stepper=implicit",
            "solver.velocity=9.5",
            "experiment.target=0.02",
            "solver.max_iterations=1",
        ],
    );
    assert_eq!(r.summary.status, Status::Stopped);
    let reason = r.summary.reason.clone().unwrap_or_default();
    assert!(
        reason.starts_with("no converged time step") && reason.contains("iteration cap"),
        "{reason}"
    );
    assert!(!reason.contains("load factor"), "{reason}");
    let last = *r.control.last().unwrap();
    assert!(last > 0.0 && last < 0.02, "{last}");
    // the platen moves at 9.5 mm/s and the control is its shortening: t = control / 9.5
    let num = |key: &str| -> f64 {
        let rest = &reason[reason.find(key).unwrap() + key.len()..];
        rest[..rest.find(" s").unwrap()].parse().unwrap()
    };
    let (t, dt) = (num("from t = "), num("smallest Δt = "));
    assert!((t - last / 9.5).abs() <= 1e-12 * t, "{t} vs {}", last / 9.5);
    assert!(dt > 0.0 && dt < 1e-6, "{dt}");
}

/// A time step that would end just short of the stop takes the rest with it: the implicit
/// stepper raises its inner stepper's `landing_slack` to `LANDING_SLACK` (1 %), so
/// `DisplacementControl::landing_step` lengthens such a step onto the stop (no remainder step
/// orders of magnitude below the others). Farther from the stop, or with no stop, the size is
/// kept; a step that passes the stop is shortened onto it as before; plain displacement control
/// (slack 0) keeps a step that ends short.
#[test]
fn implicit_step_absorbs_a_tiny_remainder_before_the_stop() {
    use ldpm::solve::{
        DisplacementControl, DisplacementControlOptions, ImplicitDynamics, LANDING_SLACK,
        NewmarkOptions,
    };
    let inner = |stop: Option<f64>| {
        DisplacementControl::new(DisplacementControlOptions {
            lambda_stop: stop,
            ..Default::default()
        })
    };
    let make = |stop: Option<f64>| {
        ImplicitDynamics::new(
            NewmarkOptions {
                gamma: 0.5,
                lambda_rate: 1.0,
                damping: 0.0,
            },
            inner(stop),
        )
    };
    let s = make(Some(1.0));
    assert_eq!(s.inner.options.landing_slack, LANDING_SLACK);
    let step = |s: &ImplicitDynamics, lambda: f64, size: f64| s.inner.landing_step(lambda, size).0;
    // ends 1e-9 short of the stop: takes it
    assert_eq!(step(&s, 0.9, 0.1 - 1e-9), 1.0 - 0.9);
    // ends exactly half the slack short: takes it
    let h = 0.5 * LANDING_SLACK * 0.1;
    assert_eq!(step(&s, 0.9 - h, 0.1), 1.0 - (0.9 - h));
    // ends 2 % of the step short: kept
    assert_eq!(step(&s, 0.5, 0.49), 0.49);
    // passes the stop: shortened onto it
    assert_eq!(s.inner.landing_step(0.95, 0.1), (1.0 - 0.95, 1.0));
    // no stop, or a step away from it: kept
    assert_eq!(step(&make(None), 0.9, 0.1 - 1e-9), 0.1 - 1e-9);
    assert_eq!(step(&s, 1.5, 0.1), 0.1);
    // towards the stop from above, and a negative stop: takes the rest
    assert_eq!(step(&s, 1.5, -0.5 + 1e-9), -0.5);
    assert_eq!(step(&make(Some(-1.0)), -0.9, -0.1 + 1e-9), -1.0 + 0.9);
    // displacement control alone (slack 0) keeps the step that ends short
    assert_eq!(inner(Some(1.0)).landing_step(0.9, 0.1 - 1e-9).0, 0.1 - 1e-9);
}
