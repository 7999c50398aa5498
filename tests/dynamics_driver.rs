//! The explicit run loop: termination by time and by control displacement, the output cadence, the
//! velocity ramp of the control, and errors for bad options and non-finite input.

use ldpm::assembly::{DofConstraint, DofMap, DofMapBuilder};
use ldpm::dynamics::{
    CentralDifference, ExplicitOptions, OutputRecord, StopReason, Termination, VelocityRamp, run,
};
use ldpm::error::{DynamicsError, ModelError};
use ldpm::material::Elastic;
use ldpm::mesh::{Node, TetMesh};
use ldpm::model::Model;
use ldpm::tessellation::{Tessellation, TessellationOptions};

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

/// Node 3: u_x prescribed (pattern 1), u_y free; everything else fixed.
fn map(model: &Model<Elastic>) -> DofMap {
    let mut b = DofMapBuilder::new(model.n_dofs());
    for d in 0..model.n_dofs() {
        match d {
            18 => b.constrain(DofConstraint::Prescribed {
                dof: d,
                value: 0.0,
                pattern: 1.0,
            }),
            19 => continue,
            _ => b.constrain(DofConstraint::Fixed { dof: d, value: 0.0 }),
        };
    }
    b.build().unwrap()
}

fn options(velocity: f64) -> ExplicitOptions {
    ExplicitOptions {
        control: VelocityRamp {
            velocity,
            ramp_steps: 10,
        },
        ..Default::default()
    }
}

#[test]
fn stops_at_the_end_time_and_reports_every_output_step() {
    let model = single_tet();
    let map = map(&model);
    let mut cd = CentralDifference::new(&model, &map, &options(2.0)).unwrap();
    let dt = cd.dt();
    let term = Termination {
        end_time: Some(10.5 * dt),
        ..Default::default()
    };
    let mut seen = Vec::new();
    let report = run(&mut cd, &term, 5, &mut |r: &OutputRecord| seen.push(r.step)).unwrap();
    // records at t_n = nΔt; the first with t_n ≥ 10.5Δt is n = 11, after 12 steps (n = 0..=11)
    assert_eq!(report.stop, StopReason::EndTime);
    assert_eq!(report.steps, 12);
    assert_eq!(seen, vec![0, 5, 10, 11]);
    assert_eq!(report.last.step, 11);
    // the control follows the ramp: λ = v t²/(2 t_r) up to t_r = 10Δt, then v (t − t_r/2)
    let tr = 10.0 * dt;
    assert!((cd.control_at(0.5 * tr) - 2.0 * (0.5 * tr).powi(2) / (2.0 * tr)).abs() < 1e-18);
    assert!((report.last.control - 2.0 * (11.0 * dt - 0.5 * tr)).abs() < 1e-15);
    assert!((cd.displacements()[18] - cd.control_at(12.0 * dt)).abs() < 1e-18);
}

#[test]
fn stops_at_the_target_control_in_either_direction() {
    let model = single_tet();
    let map = map(&model);
    for v in [3.0, -3.0] {
        let mut cd = CentralDifference::new(&model, &map, &options(v)).unwrap();
        let target = 40.0 * cd.dt() * v;
        let term = Termination {
            target_control: Some(target),
            ..Default::default()
        };
        let mut last_before = 0.0;
        let report = run(&mut cd, &term, 1, &mut |r: &OutputRecord| {
            if r.control.abs() < target.abs() {
                last_before = r.control
            }
        })
        .unwrap();
        assert_eq!(report.stop, StopReason::TargetControl);
        assert!(report.last.control.abs() >= target.abs());
        assert!(last_before.abs() < target.abs());
        // the load is the reaction conjugate to λ: same sign as the motion once the spring is
        // stretched (inertia of the ramp is tiny next to k λ here)
        assert!(report.last.load * v > 0.0, "load {}", report.last.load);
        assert!(report.peak_load * v > 0.0);
    }
}

#[test]
fn bad_options_and_non_finite_input_are_errors() {
    let model = single_tet();
    let map = map(&model);
    let mut cd = CentralDifference::new(&model, &map, &options(0.0)).unwrap();
    let term = Termination {
        target_control: Some(1.0),
        ..Default::default()
    };
    let err = run(&mut cd, &term, 1, &mut ldpm::dynamics::Silent).unwrap_err();
    assert!(
        matches!(
            err,
            DynamicsError::BadParameter {
                name: "target_control",
                ..
            }
        ),
        "{err}"
    );
    let err = run(
        &mut cd,
        &Termination::default(),
        0,
        &mut ldpm::dynamics::Silent,
    )
    .unwrap_err();
    assert!(matches!(
        err,
        DynamicsError::BadParameter {
            name: "output_every",
            ..
        }
    ));
    let err = cd.set_initial_state(&[0.0], &[f64::NAN]).unwrap_err();
    assert!(
        matches!(
            err,
            DynamicsError::Model(ModelError::NonFinite {
                what: "initial velocity",
                index: 0
            })
        ),
        "{err}"
    );
    let err = cd.set_initial_state(&[0.0, 0.0], &[0.0]).unwrap_err();
    assert!(matches!(
        err,
        DynamicsError::Model(ModelError::Dimension { .. })
    ));
    cd.step().unwrap();
    let err = cd.set_initial_state(&[0.0], &[0.0]).unwrap_err();
    assert!(matches!(err, DynamicsError::BadParameter { .. }), "{err}");
}
