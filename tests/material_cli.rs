//! `ldpm material` from the command line: the fracture-energy check of `material_law.rs` reproduced
//! through files, and the input errors (exit code 2, message naming the field).

use std::path::PathBuf;
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("material_cli")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ldpm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(args)
        .output()
        .unwrap()
}

/// Pure-tension path to full separation: 2000 increments to the peak strain, 6000 over 30 decay
/// lengths of the softening (same discretization argument as in material_law.rs).
fn tension_csv(path: &PathBuf, x_peak: f64, decay: f64, with_v: bool) {
    let mut s = String::from(if with_v {
        "eps_n,eps_m,eps_l,eps_v\n"
    } else {
        "eps_n,eps_m,eps_l\n"
    });
    let mut push = |x: f64| {
        if with_v {
            s.push_str(&format!("{x:e},0,0,0\n"));
        } else {
            s.push_str(&format!("{x:e},0,0\n"));
        }
    };
    for k in 1..=2000 {
        push(x_peak * k as f64 / 2000.0);
    }
    for k in 1..=6000 {
        push(x_peak + 30.0 * decay * k as f64 / 6000.0);
    }
    std::fs::write(path, s).unwrap();
}

fn last_column(out: &PathBuf, column: &str) -> f64 {
    let mut rdr = csv::Reader::from_path(out).unwrap();
    let h = rdr.headers().unwrap().clone();
    for required in [
        "eps_n",
        "eps_m",
        "eps_l",
        "sigma_n",
        "sigma_m",
        "sigma_l",
        "eps_eff",
        "sigma_eff",
        "omega",
        "dissipated",
    ] {
        assert!(
            h.iter().any(|c| c == required),
            "missing output column {required}"
        );
    }
    let j = h.iter().position(|c| c == column).unwrap();
    let rec = rdr.records().last().unwrap().unwrap();
    rec[j].parse().unwrap()
}

#[test]
fn cli_reproduces_the_fracture_energy() {
    // (set, l_e, E0, σt, G_t, K_t): l_t = 453 mm (no guard) and 11.1 mm < l_e = 20 (snap-back guard:
    // σt ← σt √(0.99 l_t / l_e), K_t = 2E/(1/0.99 − 1))
    let d = dir("energy");
    for (set, le, e0, st, gt, with_v) in [
        (
            "three_point_bending",
            5.0_f64,
            57180.0_f64,
            2.62_f64,
            0.0272_f64,
            false,
        ),
        ("biaxial", 20.0, 46260.0, 2.89, 0.001, true),
    ] {
        let lt = 2.0 * e0 * gt / (st * st);
        let (st_eff, kt) = if le >= 0.99 * lt {
            (st * (0.99 * lt / le).sqrt(), 2.0 * e0 / (1.0 / 0.99 - 1.0))
        } else {
            (st, 2.0 * e0 / (lt / le - 1.0))
        };
        let path = d.join(format!("{set}.csv"));
        let out = d.join(format!("{set}_out.csv"));
        tension_csv(&path, st_eff / e0, st_eff / kt, with_v);
        let o = ldpm(&[
            "material",
            "--law",
            "talk",
            "--params",
            set,
            "--length",
            &le.to_string(),
            "--path",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let diss = last_column(&out, "dissipated");
        let rel = (diss - gt).abs() / gt;
        println!(
            "ldpm material --params {set} --length {le}: dissipated {diss:.6} N/mm vs G_t {gt} ({rel:.2e})"
        );
        // 0.5 % as in material_law.rs; the CSV values round-trip exactly, so file output adds no error
        assert!(rel < 5e-3, "{set}: {diss} vs {gt}");
    }
}

fn assert_input_error(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(needle),
        "stderr does not name `{needle}`: {err}"
    );
}

#[test]
fn cli_input_errors_name_the_field_and_exit_2() {
    let d = dir("errors");
    let good = d.join("good.csv");
    std::fs::write(&good, "eps_n,eps_m,eps_l\n1e-5,0,0\n").unwrap();
    let out = d.join("out.csv");
    let (g, o) = (good.to_str().unwrap(), out.to_str().unwrap());
    let run = |law: &str, params: &str, path: &str| {
        ldpm(&[
            "material", "--law", law, "--params", params, "--length", "5", "--path", path, "--out",
            o,
        ])
    };
    assert_input_error(&run("plastic", "biaxial", g), "--law");
    assert_input_error(&run("talk", "no_such_set", g), "no_such_set");
    let bad_header = d.join("bad_header.csv");
    std::fs::write(&bad_header, "eps_n,eps_q,eps_l\n1e-5,0,0\n").unwrap();
    assert_input_error(
        &run("talk", "biaxial", bad_header.to_str().unwrap()),
        "eps_q",
    );
    let missing = d.join("missing.csv");
    std::fs::write(&missing, "eps_n,eps_m\n1e-5,0\n").unwrap();
    assert_input_error(&run("talk", "biaxial", missing.to_str().unwrap()), "eps_l");
    let bad_value = d.join("bad_value.csv");
    std::fs::write(&bad_value, "eps_n,eps_m,eps_l\n1e-5,abc,0\n").unwrap();
    assert_input_error(
        &run("talk", "biaxial", bad_value.to_str().unwrap()),
        "line 2: column eps_m",
    );
    let toml = d.join("bad.toml");
    let mut text = String::new();
    for (k, v) in [
        ("E0", "30000"),
        ("alpha", "0.25"),
        ("sigma_t", "3.0"),
        ("G_t", "0.03"),
        ("n_t", "0.2"),
        ("sigma_s_over_sigma_t", "3.0"),
        ("G_s", "0.7"),
        ("sigma_c0", "-100"),
        ("H_c0_over_E0", "0.4"),
        ("kappa_c1", "1"),
        ("kappa_c2", "5"),
        ("n_c", "1"),
    ] {
        text.push_str(&format!("{k} = {v}\n"));
    }
    std::fs::write(&toml, &text).unwrap();
    assert_input_error(&run("talk", toml.to_str().unwrap(), g), "sigma_c0");
    std::fs::write(
        &toml,
        text.replace("sigma_c0 = -100", "sigma_c0 = 100\nsigma_cc = 1"),
    )
    .unwrap();
    assert_input_error(&run("talk", toml.to_str().unwrap(), g), "sigma_cc");
    let o = ldpm(&[
        "material", "--law", "talk", "--params", "biaxial", "--length", "-1", "--path", g, "--out",
        o,
    ]);
    assert_input_error(&o, "--length");
}
