//! One rigid particle on the facet springs of a single tetrahedron: every DOF is fixed except $u_x$ of
//! node 3, so the lattice is a single-DOF oscillator $m\ddot u+\zeta m\dot u+ku=0$.
//!
//! Derivation of $k$: with only $u_x$ of node 3 moving, the jump at the centroid of each facet of node
//! 3 is $[u_C]=\pm u\,e_x$ (no rotation), so $\epsilon=(n_x,m_x,l_x)\,u/l_e$ and the facet energy
//! $\tfrac12l_eA\,\epsilon^TD\epsilon$ gives the facet spring $k_f=\frac{A}{l_e}\big(E_Nn_x^2+E_T(m_x^2+l_x^2)\big)
//! =\frac{A}{l_e}\big(E_T+(E_N-E_T)n_x^2\big)$ — for a spring along the lattice element ($n_x=1$) the
//! familiar $E_0A/l_e$. $k=\sum_fk_f$ over the six facets of the three elements of node 3, and
//! $m=\rho V_3$ (translational mass of the cell of node 3). Period $T=2\pi\sqrt{m/k}$.
//!
//! The central-difference solution with $u^0=0$, $\dot u^0=v_0$ is exactly
//! $u^n=C\rho^n\sin(n\varphi)$ with $\rho^2=(1-\zeta h/2)/(1+\zeta h/2)$,
//! $\cos\varphi=(1-\omega^2h^2/2)/\sqrt{(1+\zeta h/2)(1-\zeta h/2)}$ (the roots of the characteristic
//! equation of the recurrence), $C=u^1/(\rho\sin\varphi)$; undamped, its period is $2\pi h/\varphi$
//! with $\varphi=\arccos(1-(\omega h)^2/2)=\omega h\,(1+(\omega h)^2/24+\dots)$: shorter than $T$ by
//! $\approx(\omega h)^2/24$ (the scheme's frequency error).

use ldpm::assembly::{DofConstraint, DofMap, DofMapBuilder};
use ldpm::dynamics::{CentralDifference, ExplicitOptions, TimeStep, VelocityRamp};
use ldpm::material::{Elastic, FacetLaw};
use ldpm::mesh::{Node, TetMesh};
use ldpm::model::Model;
use ldpm::tessellation::{Tessellation, TessellationOptions};

const RHO: f64 = 2.4e-9;

fn single_tet() -> Model<Elastic> {
    let x = [
        [0.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [3.0, 4.0, 9.0],
    ];
    let nodes = x
        .iter()
        .map(|&x| Node {
            x,
            diameter: 0.0,
            is_boundary: true,
        })
        .collect();
    let mesh = TetMesh::new(nodes, vec![[0, 1, 2, 3]]).unwrap();
    let tess = Tessellation::new(mesh, &TessellationOptions::default()).unwrap();
    Model::new(tess, Elastic::new(40_000.0, 0.3).unwrap()).unwrap()
}

/// Everything fixed except u_x of node 3.
fn one_dof_map(model: &Model<Elastic>) -> DofMap {
    let mut b = DofMapBuilder::new(model.n_dofs());
    for d in 0..model.n_dofs() {
        if d != 18 {
            b.constrain(DofConstraint::Fixed { dof: d, value: 0.0 });
        }
    }
    b.build().unwrap()
}

/// (k, m) of the derivation in the module docs.
fn analytic_k_m(model: &Model<Elastic>) -> (f64, f64) {
    let [en, et, _] = model.law.elastic_moduli(&());
    let k = model
        .tess
        .facets
        .iter()
        .filter(|f| f.i == 3 || f.j == 3)
        .map(|f| f.area / f.length * (et + (en - et) * f.frame[0][0].powi(2)))
        .sum();
    (k, RHO * model.tess.cells[3].volume)
}

fn run_oscillator(zeta: f64, steps_per_period: f64, n_steps: usize) -> (Vec<f64>, f64, f64) {
    let model = single_tet();
    let map = one_dof_map(&model);
    let (k, m) = analytic_k_m(&model);
    let omega = (k / m).sqrt();
    let h = 2.0 * std::f64::consts::PI / omega / steps_per_period;
    let opts = ExplicitOptions {
        density: RHO,
        time_step: TimeStep::Fixed(h),
        damping: zeta,
        control: VelocityRamp {
            velocity: 0.0,
            ramp_steps: 0,
        },
        ..Default::default()
    };
    let mut cd = CentralDifference::new(&model, &map, &opts).unwrap();
    assert_eq!(map.n_reduced(), 1);
    cd.set_initial_state(&[0.0], &[1.0]).unwrap();
    let mut u = vec![0.0];
    for _ in 0..n_steps {
        cd.step().unwrap();
        u.push(cd.displacements()[18]);
    }
    (u, omega, h)
}

#[test]
fn stable_step_bound_is_the_exact_frequency_of_one_dof() {
    let model = single_tet();
    let map = one_dof_map(&model);
    let (k, m) = analytic_k_m(&model);
    let cd = CentralDifference::new(
        &model,
        &map,
        &ExplicitOptions {
            density: RHO,
            ..Default::default()
        },
    )
    .unwrap();
    let b = &cd.step_info().bound;
    // a 1×1 system: Gershgorin row sum and the element eigenvalue are both k/m (rounding only)
    assert!(
        (b.gershgorin / (k / m) - 1.0).abs() < 1e-12,
        "{} vs {}",
        b.gershgorin,
        k / m
    );
    let e = b.element.unwrap();
    assert!((e / (k / m) - 1.0).abs() < 1e-12, "{e} vs {}", k / m);
    assert!((cd.dt() - 0.8 * 2.0 / (k / m).sqrt()).abs() < 1e-12 * cd.dt());
}

#[test]
fn undamped_period_matches_the_analytic_one() {
    let spp = 100.0;
    let (u, omega, h) = run_oscillator(0.0, spp, 1_000);
    // exact discrete solution u_n = C sin(nφ), cos φ = 1 − (ωh)²/2
    let phi = (1.0 - 0.5 * (omega * h).powi(2)).acos();
    let c = u[1] / phi.sin();
    for (n, &un) in u.iter().enumerate() {
        // recurrence vs closed form: only rounding, growing ~linearly with n
        assert!(
            (un - c * (n as f64 * phi).sin()).abs() < 1e-12 * c.abs() * (1.0 + n as f64),
            "step {n}: {un} vs {}",
            c * (n as f64 * phi).sin()
        );
    }
    // the amplitude is v0/ω up to the discrete factor ωh/sin(φ) ≈ 1 + (ωh)²/8
    assert!((c * omega - 1.0).abs() < 0.2 * (omega * h).powi(2));
    // period from upward zero crossings (linear interpolation between samples)
    let mut crossings = Vec::new();
    for n in 1..u.len() {
        if u[n - 1] < 0.0 && u[n] >= 0.0 {
            crossings.push((n - 1) as f64 + u[n - 1] / (u[n - 1] - u[n]));
        }
    }
    assert!(crossings.len() >= 9);
    let period = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64 * h;
    let t_exact = 2.0 * std::f64::consts::PI / omega;
    let shortening = (omega * h).powi(2) / 24.0; // 1.6e-4 at 100 steps per period
    let rel = period / t_exact - 1.0;
    // measured = discrete period 2πh/φ, shorter than T by the scheme's (ωh)²/24; the next term of
    // the series is O((ωh)⁴) ≈ 1e-7 here, far inside the 5 % margin
    assert!(
        rel < 0.0 && (rel + shortening).abs() < 0.05 * shortening,
        "period error {rel:e}, expected {:e}",
        -shortening
    );
}

#[test]
fn damped_decay_matches_the_discrete_solution() {
    let model = single_tet();
    let (k, m) = analytic_k_m(&model);
    let omega = (k / m).sqrt();
    let zeta = 0.2 * omega; // modal damping ratio ζ/2ω = 0.1
    let (u, _, h) = run_oscillator(zeta, 60.0, 300);
    let (a, b) = (1.0 + 0.5 * zeta * h, 1.0 - 0.5 * zeta * h);
    let rho = (b / a).sqrt();
    let phi = ((1.0 - 0.5 * (omega * h).powi(2)) / (a * b).sqrt()).acos();
    let c = u[1] / (rho * phi.sin());
    for (n, &un) in u.iter().enumerate() {
        let exact = c * rho.powi(n as i32) * (n as f64 * phi).sin();
        assert!(
            (un - exact).abs() < 1e-12 * c.abs() * (1.0 + n as f64),
            "step {n}: {un} vs {exact}"
        );
    }
    // and the discrete decay is the continuous one, exp(−ζt/2), up to ln ρ = −ζh/2 − (ζh)³/24 − …:
    // after N steps the ratio is exp(−N(ζh)³/24)
    let t = 300.0 * h;
    let ratio = rho.powi(300) / (-0.5 * zeta * t).exp();
    let expected = 300.0 * (zeta * h).powi(3) / 24.0;
    assert!((1.0 - ratio - expected).abs() < 0.05 * expected, "{ratio}");
}
