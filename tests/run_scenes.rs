//! `ldpm run` end to end: every built-in scene parses and builds; every quick scene runs with the
//! stepper it declares and writes every output; the outputs are consistent with each other; a preset
//! and its `ldpm scene expand` give the same response.

use ldpm::io::response::read_response;
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ldpm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn every_builtin_scene_parses_and_builds() {
    let mut runs = 0;
    for (name, _, text) in ldpm::scene::builtin::SCENES {
        let scene = Scene::parse(text, name).unwrap_or_else(|e| panic!("{e}"));
        // The built-in text is the shipped file.
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/scenes")
            .join(format!("{name}.toml"));
        assert_eq!(&std::fs::read_to_string(&file).unwrap(), text, "{name}");
        if scene.experiment.is_none() && scene.loading.is_none() {
            continue; // a mesh/elastic scene, not a run
        }
        let tables = scene
            .run_tables()
            .unwrap_or_else(|(k, r)| panic!("{name}: {k}: {r}"));
        assert!(!tables.supports.is_empty(), "{name}");
        let s = Setup::new(scene, name).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.dofs.n_reduced() > 0 && !s.control.0.is_empty(), "{name}");
        runs += 1;
    }
    assert!(runs >= 15, "built {runs} run setups");
}

const QUICK: [&str; 6] = [
    "three_point_bending_quick",
    "three_point_bending_explicit_quick",
    "unconfined_compression_quick",
    "unconfined_compression_explicit_quick",
    "biaxial_quick",
    "tensile_splitting_quick",
];

/// Runs a scene into a fresh directory; returns (dir, exit code, stderr).
fn run(scene: &str, tag: &str, extra: &[&str]) -> (PathBuf, i32, String) {
    let out = tmp(tag);
    let mut args = vec!["run", scene, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend(extra);
    let o = ldpm(&args);
    (
        out,
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Checks one VTU piece: well-formed XML, NumberOfPoints/NumberOfCells against the arrays.
fn check_vtu(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc =
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let piece = doc
        .descendants()
        .find(|n| n.has_tag_name("Piece"))
        .expect("a Piece");
    let np: usize = piece.attribute("NumberOfPoints").unwrap().parse().unwrap();
    let nc: usize = piece.attribute("NumberOfCells").unwrap().parse().unwrap();
    assert!(np > 0 && nc > 0, "{}", path.display());
    for a in doc.descendants().filter(|n| n.has_tag_name("DataArray")) {
        let comps: usize = a
            .attribute("NumberOfComponents")
            .map_or(1, |c| c.parse().unwrap());
        let parent = a.parent().unwrap().tag_name().name();
        let expected = match (parent, a.attribute("Name")) {
            ("PointData", _) | ("Points", _) => np * comps,
            ("CellData", _) => nc * comps,
            ("Cells", Some("offsets")) | ("Cells", Some("types")) => nc,
            _ => continue,
        };
        let body = a.text().unwrap_or("").trim();
        let n = if a.attribute("format") == Some("ascii") {
            body.split_whitespace().count()
        } else {
            let bytes = ldpm::io::vtu::base64_decode(body).expect("base64");
            let width = match a.attribute("type").unwrap() {
                "Float64" | "Int64" | "UInt64" => 8,
                "Int32" | "Float32" => 4,
                "UInt8" => 1,
                t => panic!("type {t}"),
            };
            (bytes.len() - 8) / width
        };
        assert_eq!(
            n,
            expected,
            "{}: array {:?} of {parent}",
            path.display(),
            a.attribute("Name")
        );
    }
}

#[test]
fn quick_scenes_run_end_to_end_and_write_every_output() {
    for name in QUICK {
        let (out, code, err) = run(name, name, &[]);
        let summary = json(&out.join("summary.json"));
        let status = summary["status"].as_str().unwrap().to_string();
        // The exit code is the status's (`ldpm::run::Status`).
        let expected = match status.as_str() {
            "completed" => 0,
            "stopped" => 3,
            "failed" => 1,
            _ => -1,
        };
        assert_eq!(code, expected, "{name}: status {status}: {err}");
        for f in [
            "response.csv",
            "summary.json",
            "response.png",
            "response.svg",
            "facets.pvd",
            "nodes.pvd",
        ] {
            assert!(out.join(f).exists(), "{name}: {f} missing ({err})");
        }
        let png = std::fs::read(out.join("response.png")).unwrap();
        assert!(png.len() > 1000 && png.starts_with(b"\x89PNG"), "{name}");
        let svg = std::fs::read_to_string(out.join("response.svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("(N)") || svg.contains("(MPa)"),
            "{name}"
        );
        // VTU pieces listed by the .pvd files exist and are consistent.
        for pvd in ["facets.pvd", "nodes.pvd"] {
            let text = std::fs::read_to_string(out.join(pvd)).unwrap();
            let doc = roxmltree::Document::parse(&text).unwrap();
            let files: Vec<String> = doc
                .descendants()
                .filter(|n| n.has_tag_name("DataSet"))
                .map(|n| n.attribute("file").unwrap().to_string())
                .collect();
            assert!(!files.is_empty(), "{name}: {pvd} lists nothing");
            check_vtu(&out.join(&files[0]));
            check_vtu(&out.join(files.last().unwrap()));
        }
        // response.csv against summary.json: row count, peak load and its control.
        let (cols, rows) = read_response(&out.join("response.csv")).unwrap();
        assert_eq!(
            rows.len() as u64,
            summary["increments"].as_u64().unwrap(),
            "{name}"
        );
        assert!(!rows.is_empty(), "{name}: no rows ({err})");
        let li = cols.iter().position(|c| c == "load").unwrap();
        let ci = cols.iter().position(|c| c == "control").unwrap();
        let best = rows.iter().max_by(|a, b| a[li].total_cmp(&b[li])).unwrap();
        // The summary holds the same f64 values as the rows. The CSV round-trips exactly; serde_json's
        // default float parser may be 1 ulp off, hence 4 ε relative.
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        let (pl, pc) = (
            summary["peak_load"].as_f64().unwrap(),
            summary["peak_control"].as_f64().unwrap(),
        );
        assert!(
            close(best[li], pl),
            "{name}: peak load {} vs {pl}",
            best[li]
        );
        assert!(
            close(best[ci], pc),
            "{name}: peak control {} vs {pc}",
            best[ci]
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn expanded_presets_give_the_same_response() {
    for name in [
        "three_point_bending_quick",
        "unconfined_compression_explicit_quick",
        "biaxial_quick",
        "tensile_splitting_quick",
    ] {
        let o = ldpm(&["scene", "expand", name]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8(o.stdout).unwrap();
        let scene = Scene::parse(&text, "expanded").unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            scene.experiment.is_none() && scene.loading.is_some(),
            "{name}"
        );
        let dir = tmp(&format!("{name}-expanded-scene"));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("scene.toml");
        std::fs::write(&file, &text).unwrap();
        let (a, _, ea) = run(
            name,
            &format!("{name}-preset"),
            &["--set", "output.vtu_every=0"],
        );
        let (b, _, eb) = run(
            file.to_str().unwrap(),
            &format!("{name}-expanded"),
            &["--set", "output.vtu_every=0"],
        );
        let ra = std::fs::read(a.join("response.csv")).unwrap_or_else(|_| panic!("{ea}"));
        let rb = std::fs::read(b.join("response.csv")).unwrap_or_else(|_| panic!("{eb}"));
        assert!(!ra.is_empty());
        assert!(ra == rb, "{name}: the expanded scene's response differs");
        for d in [a, b, dir] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

#[test]
fn scenes_lists_the_builtins_and_overrides_apply() {
    let o = ldpm(&["scenes"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), ldpm::scene::builtin::SCENES.len());
    assert!(text.contains("three_point_bending_small"));
    // An override changes what runs and is validated like the file.
    let t = ldpm::scene::builtin::get("three_point_bending_quick").unwrap();
    let s = Scene::parse_with(
        t,
        "q",
        &[
            "solver.jacobian=colored_ad".into(),
            "experiment.target=0.02".into(),
        ],
    )
    .unwrap();
    assert_eq!(
        s.solver.jacobian,
        Some(ldpm::scene::tables::JacobianName::ColoredAd)
    );
    assert_eq!(s.experiment.unwrap().target, Some(0.02));
}

/// A directory named like a built-in scene (the output of an earlier `--out NAME`) does not
/// shadow the built-in scene; a directory of any other name is still refused as a scene file.
#[test]
fn a_directory_named_like_a_builtin_scene_does_not_shadow_it() {
    let d = tmp("shadow");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("three_point_bending_quick")).unwrap();
    std::fs::create_dir_all(d.join("not_a_scene")).unwrap();
    let run_in = |scene: &str, out: &str| {
        Command::new(env!("CARGO_BIN_EXE_ldpm"))
            .args(["run", scene, "--out", out, "--quiet"])
            .args(["--set", "output.vtu_every=0", "--set", "output.plot=false"])
            .current_dir(&d)
            .output()
            .unwrap()
    };
    let o = run_in("three_point_bending_quick", "a");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&d.join("a/summary.json"));
    assert_eq!(s["scene"], "builtin:three_point_bending_quick");
    let o = run_in("not_a_scene", "b");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a directory"));
    assert!(!d.join("b").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// Force loading of a platen tied in its normal direction only (`tie = "normal"`), driven by the
/// displacement stepper (load control), reads its control from an unknown of the system: the run
/// completes (it used to index the unknowns with an empty vector and abort).
#[test]
fn load_control_of_a_normal_tied_platen_runs() {
    let text = std::fs::read_to_string("examples/scenes/confined_compression_quick.toml").unwrap();
    let start = text.find("[[loading.displacements]]").unwrap();
    let end = text.find("[solver]").unwrap();
    let loading = r#"[[loading.forces]]
platen = "top"
dof = "uz"
value = -1.0

[loading.control]
platen = "top"
dof = "uz"
scale = -1.0

[[platens]]
name = "top"
tie = "normal"
normal = "z"
master = [15.0, 15.0, 30.0]
fix = ["ux", "uy", "rx", "ry", "rz"]
[platens.region]
face = "z+"

"#;
    let text = format!("{}{}{}", &text[..start], loading, &text[end..]);
    let scene = Scene::parse_with(
        &text,
        "load_control.toml",
        &[
            "loading.target=0.005".into(),
            "material.effects=[\"compression\"]".into(),
            "output.vtu_every=0".into(),
            "output.plot=false".into(),
        ],
    )
    .unwrap();
    let setup = Setup::new(scene, "load_control.toml").unwrap();
    let out = tmp("load-control-normal-tie");
    let summary = ldpm::run::run(&setup, &out, &mut ldpm::run::Quiet).unwrap();
    assert_eq!(
        summary.status,
        ldpm::run::Status::Completed,
        "{:?}",
        summary.reason
    );
    assert!(
        summary.final_control >= 0.005 * (1.0 - 1e-9),
        "{}",
        summary.final_control
    );
    let _ = std::fs::remove_dir_all(&out);
}
