//! Masses and stable-step bounds on a small jittered lattice (64 nodes, 384 DOFs), against the dense
//! generalized eigenproblem $K_r\phi=\omega^2M_r\phi$ assembled column by column from the same
//! internal forces (elastic, so $K_re_j=T^Tf_{int}(Te_j)$ exactly).

use ldpm::assembly::{DofConstraint, DofMap, DofMapBuilder};
use ldpm::dynamics::mass::dense_reduced_mass;
use ldpm::dynamics::time_step::expand_homogeneous;
use ldpm::dynamics::{
    BoundMethod, CentralDifference, ExplicitOptions, MassLumping, NodalMass, ReducedMass, TimeStep,
    frequency_bound, mass_scaling_factors, max_frequency_power,
};
use ldpm::error::DynamicsError;
use ldpm::lattice::block_lattice;
use ldpm::material::Elastic;
use ldpm::model::Model;
use nalgebra::DMatrix;

const RHO: f64 = 2.4e-9;

fn model() -> Model<Elastic> {
    let tess = block_lattice([3, 3, 3], [30.0; 3], 0.2, 7).unwrap();
    Model::new(tess, Elastic::new(57_180.0, 0.25).unwrap()).unwrap()
}

#[derive(Clone, Copy, Debug)]
enum Bc {
    Free,
    BottomFixed,
    TopPlaten,
}

fn map(model: &Model<Elastic>, bc: Bc) -> DofMap {
    let nodes = &model.tess.mesh.nodes;
    let mut b = DofMapBuilder::new(model.n_dofs());
    let master = matches!(bc, Bc::TopPlaten).then(|| b.add_master());
    for (i, nd) in nodes.iter().enumerate() {
        if !matches!(bc, Bc::Free) && nd.x[2] < 1e-9 {
            b.fix_node(i);
        }
        if let Some(m) = master
            && nd.x[2] > 30.0 - 1e-9
        {
            let r = [nd.x[0] - 15.0, nd.x[1] - 15.0, 0.0];
            for c in 0..3 {
                b.constrain(DofConstraint::Tie {
                    dof: 6 * i + c,
                    master: m,
                    r,
                });
            }
        }
    }
    b.build().unwrap()
}

fn dense_stiffness(model: &Model<Elastic>, map: &DofMap) -> DMatrix<f64> {
    let (n, nr) = (model.n_dofs(), map.n_reduced());
    let hist = model.initial_history();
    let mut k = DMatrix::zeros(nr, nr);
    let (mut e, mut u, mut f, mut col) = (vec![0.0; nr], vec![0.0; n], vec![0.0; n], vec![0.0; nr]);
    for j in 0..nr {
        e[j] = 1.0;
        expand_homogeneous(map, &e, &mut u);
        model.internal_forces_into(&u, &hist, &mut f);
        map.restrict_into(&f, &mut col);
        k.set_column(j, &nalgebra::DVector::from_column_slice(&col));
        e[j] = 0.0;
    }
    k
}

/// Largest eigenvalue of K φ = ω² M φ (dense).
fn dense_omega2_max(k: &DMatrix<f64>, m: &DMatrix<f64>) -> f64 {
    let l = m.clone().cholesky().expect("M_r is SPD").l();
    let y = l.solve_lower_triangular(k).unwrap();
    let c = l.solve_lower_triangular(&y.transpose()).unwrap();
    let c = 0.5 * (&c + c.transpose());
    c.symmetric_eigenvalues().max()
}

#[test]
fn reduced_mass_solve_is_the_exact_inverse_of_t_m_t() {
    let model = model();
    for bc in [Bc::Free, Bc::BottomFixed, Bc::TopPlaten] {
        for lumping in [MassLumping::Block, MassLumping::Diagonal] {
            let map = map(&model, bc);
            let mass = NodalMass::new(&model.tess, RHO, lumping).unwrap();
            let red = ReducedMass::new(&mass, &map).unwrap();
            let md = dense_reduced_mass(&mass, &map);
            let nr = map.n_reduced();
            let f: Vec<f64> = (0..nr)
                .map(|k| ((k * 37 % 11) as f64 - 5.0) * 1e-3)
                .collect();
            let mut a = vec![0.0; nr];
            red.solve_into(&f, &mut a);
            let back = &md * nalgebra::DVector::from_column_slice(&a);
            let err = (0..nr).map(|k| (back[k] - f[k]).abs()).fold(0.0, f64::max);
            let scale = f.iter().fold(0.0, |x: f64, y| x.max(y.abs()));
            // a direct solve with condition numbers of the cell blocks ≲ 1e4: rounding only
            assert!(err < 1e-11 * scale, "{bc:?} {lumping:?}: residual {err:e}");
        }
    }
    // total mass = ρ V of the box
    let mass = NodalMass::new(&model.tess, RHO, MassLumping::Block).unwrap();
    assert!((mass.total_mass() / (RHO * 27_000.0) - 1.0).abs() < 1e-12);
}

#[test]
fn both_bounds_are_upper_bounds_of_the_true_frequency_and_power_iteration_finds_it() {
    let model = model();
    let hist = model.initial_history();
    for bc in [Bc::Free, Bc::BottomFixed, Bc::TopPlaten] {
        for lumping in [MassLumping::Block, MassLumping::Diagonal] {
            let map = map(&model, bc);
            let mass = NodalMass::new(&model.tess, RHO, lumping).unwrap();
            let red = ReducedMass::new(&mass, &map).unwrap();
            let w2 = dense_omega2_max(
                &dense_stiffness(&model, &map),
                &dense_reduced_mass(&mass, &map),
            );
            let b = frequency_bound(&model, &mass, &map, BoundMethod::Both).unwrap();
            let e = b.element.unwrap();
            println!(
                "{bc:?} {lumping:?}: true ω² {w2:.4e}, element/true {:.3}, gershgorin/true {:.3}",
                e / w2,
                b.gershgorin / w2
            );
            // proved bounds (time_step module docs); 1e-12 covers the rounding of the dense solve
            assert!(
                e >= w2 * (1.0 - 1e-12),
                "{bc:?} {lumping:?}: element {e:e} < {w2:e}"
            );
            assert!(b.gershgorin >= w2 * (1.0 - 1e-12), "{bc:?} {lumping:?}");
            // the bound is not vacuous: within a small factor of the truth on this lattice
            assert!(
                b.omega2() < 4.0 * w2,
                "{bc:?} {lumping:?}: bound {:e}",
                b.omega2()
            );
            let p = max_frequency_power(&model, &hist, &mass, &red, &map, 1e-12, 20_000, 3);
            println!(
                "  power iteration: {} iterations, ratio {:.8}",
                p.iterations,
                p.omega2 / w2
            );
            // Rayleigh quotients are lower bounds that converge to ω²_max
            assert!(p.omega2 <= w2 * (1.0 + 1e-10));
            assert!(p.omega2 > w2 * (1.0 - 1e-6), "{bc:?}: {} vs {w2}", p.omega2);
        }
    }
}

#[test]
fn mass_scaling_reaches_the_target_step_and_reports_the_added_mass() {
    let model = model();
    let map = map(&model, Bc::BottomFixed);
    let auto = CentralDifference::new(&model, &map, &ExplicitOptions::default()).unwrap();
    let target = 2.0 * auto.dt();
    let opts = ExplicitOptions {
        mass_scaling: Some(target),
        ..Default::default()
    };
    let cd = CentralDifference::new(&model, &map, &opts).unwrap();
    let info = cd.step_info();
    assert_eq!(cd.dt(), target);
    assert!(info.scaled_nodes > 0);
    // the scaled bound meets the target with the safety factor, and so does the truth
    let w2_target = (2.0 * 0.8 / target).powi(2);
    assert!(info.bound.omega2() <= w2_target * (1.0 + 1e-12));
    assert!(info.bound.element.unwrap() <= w2_target * (1.0 + 1e-12));
    let w2 = dense_omega2_max(
        &dense_stiffness(&model, &map),
        &dense_reduced_mass(cd.mass(), &map),
    );
    assert!(
        w2 <= w2_target,
        "true ω² {w2:e} above the target {w2_target:e}"
    );
    // added mass = Σ(s_i − 1) m_i / Σ m_i from the applied factors and the unscaled masses
    let mass0 = NodalMass::new(&model.tess, RHO, MassLumping::Block).unwrap();
    let s = cd.mass().scale_factors();
    let added: f64 = (0..s.len())
        .map(|i| (s[i] - 1.0) * mass0.block(i)[0][0])
        .sum();
    let frac = added / mass0.total_mass();
    assert!((info.added_mass_fraction - frac).abs() < 1e-12 * frac.max(1e-300));
    assert!(frac > 0.0);
    // the element indicators need less added mass than Gershgorin's for the same target
    let b0 = frequency_bound(&model, &mass0, &map, BoundMethod::Gershgorin).unwrap();
    let sg = mass_scaling_factors(&b0, target, 0.8);
    let added_g: f64 = (0..sg.len())
        .map(|i| (sg[i] - 1.0) * mass0.block(i)[0][0])
        .sum();
    assert!(added < added_g);
    println!(
        "doubling Δt adds {:.1} % mass on {} of {} nodes (Gershgorin indicators: {:.1} %)",
        100.0 * frac,
        info.scaled_nodes,
        model.n_nodes(),
        100.0 * added_g / mass0.total_mass()
    );
}

#[test]
fn singular_masses_and_bad_options_are_named_errors() {
    let model = model();
    // a platen tied in z only: its master's u_x, u_y, θ_z carry no mass
    let mut b = DofMapBuilder::new(model.n_dofs());
    let m = b.add_master();
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        if nd.x[2] > 30.0 - 1e-9 {
            b.constrain(DofConstraint::Tie {
                dof: 6 * i + 2,
                master: m,
                r: [nd.x[0] - 15.0, nd.x[1] - 15.0, 0.0],
            });
        }
    }
    let map = b.build().unwrap();
    let err = CentralDifference::new(&model, &map, &ExplicitOptions::default()).unwrap_err();
    assert!(matches!(err, DynamicsError::SingularMass { .. }), "{err}");
    assert!(err.to_string().contains("master 0"), "{err}");
    let map = DofMap::all_free(model.n_dofs());
    for (opts, name) in [
        (
            ExplicitOptions {
                density: -1.0,
                ..Default::default()
            },
            "density",
        ),
        (
            ExplicitOptions {
                time_step: TimeStep::Auto { safety: 1.5 },
                ..Default::default()
            },
            "safety",
        ),
        (
            ExplicitOptions {
                time_step: TimeStep::Fixed(f64::NAN),
                ..Default::default()
            },
            "time_step",
        ),
        (
            ExplicitOptions {
                damping: -2.0,
                ..Default::default()
            },
            "damping",
        ),
    ] {
        let err = CentralDifference::new(&model, &map, &opts).unwrap_err();
        assert!(
            matches!(err, DynamicsError::BadParameter { name: n, .. } if n == name),
            "{err}"
        );
    }
}
