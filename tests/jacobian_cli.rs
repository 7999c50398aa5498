//! `ldpm jacobian`: output files and keys, every backend against element AD on the same scene, the
//! written coloring checked independently against the written matrix, the LU solve, and clear
//! errors on bad options.

use ldpm::jacobian::{Coloring, check_structurally_orthogonal};
use ldpm::linalg::read_matrix_market;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-jacobian-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SCENE: &str = r#"seed = 3
[specimen]
shape = "prism"
size = [24.0, 24.0, 24.0]
[particles]
d0 = 4.0
da = 8.0
fuller_n = 0.5
aggregate_fraction = 0.6
[material]
law = "elastic"
params = "three_point_bending"
"#;

fn ldpm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(args)
        .output()
        .unwrap()
}

fn scene(dir: &Path, text: &str) -> PathBuf {
    let s = dir.join("s.toml");
    std::fs::write(&s, text).unwrap();
    s
}

fn run(dir: &Path, scene: &Path, extra: &[&str]) -> serde_json::Value {
    let out = dir.join(extra.join("_").replace("--", ""));
    let mut args = vec![
        "jacobian",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = ldpm(&args);
    assert!(
        o.status.success(),
        "ldpm jacobian {extra:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("jacobian.json")).unwrap()).unwrap();
    // The matrix and the coloring on disk: the coloring is structurally orthogonal for the
    // written pattern and has at least max-row-nnz colors.
    let (p, _) = read_matrix_market(&out.join("jacobian.mtx")).unwrap();
    assert_eq!(p.n() as u64, j["dofs"].as_u64().unwrap());
    assert_eq!(p.nnz() as u64, j["nnz"].as_u64().unwrap());
    let text = std::fs::read_to_string(out.join("coloring.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("column,color"));
    let colors: Vec<u32> = lines
        .enumerate()
        .map(|(i, l)| {
            let (c, k) = l.split_once(',').unwrap();
            assert_eq!(c.parse::<usize>().unwrap(), i);
            k.parse().unwrap()
        })
        .collect();
    let n_colors = *colors.iter().max().unwrap() as usize + 1;
    assert_eq!(n_colors as u64, j["coloring_colors"].as_u64().unwrap());
    check_structurally_orthogonal(&p, &Coloring { colors, n_colors }).unwrap();
    assert!(n_colors >= p.max_row_nnz());
    j
}

#[test]
fn every_backend_writes_its_outputs_and_agrees_with_element_ad() {
    let dir = tmp("backends");
    let s = scene(&dir, SCENE);
    let j = run(&dir, &s, &["--backend", "element_ad", "--solve"]);
    for k in [
        "backend",
        "dofs",
        "nnz",
        "colors",
        "passes",
        "residual_evaluations",
        "seconds",
        "max_rel_diff_vs_element_ad",
        "symbolic_seconds",
        "numeric_seconds",
        "solve_seconds",
        "solve_relative_residual",
    ] {
        assert!(j.get(k).is_some(), "jacobian.json lacks {k}");
    }
    // Backward-stable LU on a well-posed tangent (bottom face fixed).
    assert!(j["solve_relative_residual"].as_f64().unwrap() < 1e-10);
    let n = j["dofs"].as_u64().unwrap();
    let law = run(
        &dir,
        &s,
        &["--backend", "element_ad", "--element-mode", "law"],
    );
    assert!(law["max_rel_diff_vs_element_ad"].as_f64().unwrap() < 1e-10);
    let ad = run(&dir, &s, &["--backend", "ad", "--chunk", "16"]);
    assert!(ad["max_rel_diff_vs_element_ad"].as_f64().unwrap() < 1e-10);
    assert_eq!(ad["passes"].as_u64().unwrap(), n.div_ceil(16));
    let c = run(
        &dir,
        &s,
        &["--backend", "colored_ad", "--order", "smallest_last"],
    );
    assert!(c["max_rel_diff_vs_element_ad"].as_f64().unwrap() < 1e-10);
    assert_eq!(c["colors"], c["coloring_colors"]);
    assert_eq!(
        c["passes"].as_u64().unwrap(),
        c["colors"].as_u64().unwrap().div_ceil(16)
    );
    let b = run(
        &dir,
        &s,
        &[
            "--backend",
            "colored_ad",
            "--scheme",
            "blocks",
            "--order",
            "dsatur",
            "--tabu",
            "20000",
        ],
    );
    assert!(b["colors"].as_u64().unwrap() <= c["colors"].as_u64().unwrap() + 12);
    // Forward differences: see tests/jacobian_conformance.rs for the tolerance.
    let fd = run(&dir, &s, &["--backend", "fd"]);
    assert!(fd["max_rel_diff_vs_element_ad"].as_f64().unwrap() < 1e-4);
    assert_eq!(fd["residual_evaluations"].as_u64().unwrap(), n + 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_options_are_clear_errors() {
    let dir = tmp("errors");
    let s = scene(&dir, SCENE);
    let out = dir.join("o");
    let base = [
        "jacobian",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "element_ad",
    ];
    for (extra, needle) in [
        (vec!["--order", "random"], "--order random"),
        (vec!["--scheme", "rows"], "--scheme rows"),
        (vec!["--scale", "-1"], "--scale -1"),
        (vec!["--chunk", "5"], "--chunk 5"),
    ] {
        let mut args = base.to_vec();
        args.extend(extra);
        let o = ldpm(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(needle),
            "{args:?}: {err}"
        );
    }
    let s2 = scene(&dir, &SCENE.replace("three_point_bending", "nonsense"));
    let o = ldpm(&[
        "jacobian",
        s2.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "fd",
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("nonsense"));
    std::fs::remove_dir_all(&dir).ok();
}
