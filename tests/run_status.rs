//! How a run ends (`ldpm::run::Status`): the statuses the solver errors map to, and through
//! `ldpm run`, a run stopped by its increment cap (status `stopped`, exit 3, rows kept) and one
//! completed by the scene's `load_drop` criterion (status `completed` with the reason, exit 0).

use ldpm::error::{DofName, DynamicsError};
use ldpm::run::{EXIT_FAILED, EXIT_STOPPED, Status};
use ldpm::solve::{Failure, SolveError};
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-status-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn solver_errors_map_to_the_documented_statuses_and_exit_codes() {
    let not_converged = |reason| SolveError::NotConverged {
        increment: 3,
        iterations: 25,
        residual: 1e-2,
        reason,
    };
    for f in [
        Failure::MaxIterations,
        Failure::Diverged,
        Failure::ComplexRoots,
        Failure::Jump,
        Failure::Reversal,
    ] {
        assert_eq!(Status::of_solve_error(&not_converged(f)), Status::Stopped);
    }
    let no_eq = SolveError::NoEquilibrium {
        increment: 4,
        at_control: 0.1,
        last_converged: 0.09,
        cause: Box::new(not_converged(Failure::Diverged)),
    };
    assert_eq!(Status::of_solve_error(&no_eq), Status::Stopped);
    let no_step = SolveError::NoTimeStep {
        increment: 9,
        time_step: 1e-9,
        time: 2e-3,
        cause: Box::new(not_converged(Failure::MaxIterations)),
    };
    assert_eq!(Status::of_solve_error(&no_step), Status::Stopped);
    assert_eq!(
        Status::of_solve_error(&SolveError::singular("zero pivot")),
        Status::Stopped
    );
    let nf = SolveError::NonFinite {
        what: "residual",
        index: 7,
    };
    assert_eq!(Status::of_solve_error(&nf), Status::Failed);
    let internal = SolveError::Problem {
        reason: "dimension mismatch".into(),
    };
    assert_eq!(Status::of_solve_error(&internal), Status::Failed);

    let tangent = DynamicsError::TangentStep {
        step: 10,
        time: 1e-5,
        dt: 1e-6,
        limit: 5e-7,
        facet: 3,
        ratio: 4.0,
    };
    assert_eq!(Status::of_dynamics_error(&tangent), Status::Stopped);
    let nan = DynamicsError::NonFinite {
        what: "displacement",
        step: 10,
        time: 1e-5,
        dof: DofName::Node {
            node: 1,
            component: 0,
        },
    };
    assert_eq!(Status::of_dynamics_error(&nan), Status::Failed);

    // Exit codes: one per status, distinct from bad input (2) and from each other.
    let codes = [
        Status::Completed.exit_code(0),
        Status::Stopped.exit_code(0),
        Status::Failed.exit_code(0),
        Status::Interrupted.exit_code(2),
        Status::Interrupted.exit_code(15),
    ];
    assert_eq!(codes, [0, EXIT_STOPPED, EXIT_FAILED, 130, 143]);
    assert!(!codes.contains(&2));
}

fn run(tag: &str, set: &str) -> (PathBuf, Option<i32>, String, serde_json::Value) {
    let out = tmp(tag);
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(["run", "three_point_bending_quick", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", set])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    (out, o.status.code(), err, summary)
}

#[test]
fn an_increment_cap_stops_the_run_with_exit_3_and_keeps_every_row() {
    let (out, code, err, s) = run("cap", "solver.max_increments=3");
    assert_eq!(code, Some(3), "{err}");
    assert_eq!(s["status"], "stopped");
    let reason = s["reason"].as_str().unwrap();
    assert!(reason.contains("max_increments"), "{reason}");
    assert!(
        err.contains("stopped") && err.contains("max_increments"),
        "{err}"
    );
    let (_, rows) = ldpm::io::response::read_response(&out.join("response.csv")).unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(s["increments"], 3);
    for f in ["response.png", "facets.pvd", "checkpoint.bin"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn the_load_drop_criterion_completes_the_run_with_the_reason() {
    // The quick beam's load falls past its peak within about a dozen increments; 0.9 of the peak
    // is reached on the first softening increments.
    let (out, code, err, s) = run("drop", "solver.load_drop=0.9");
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(s["status"], "completed");
    let reason = s["reason"].as_str().unwrap();
    assert!(reason.contains("load_drop"), "{reason}");
    let _ = std::fs::remove_dir_all(out);
}
