//! `ldpm run` on a Chrono Workbench mesh (`[mesh] workbench = "DIR/name"`): a mesh written by
//! `ldpm mesh --format workbench` and run from the files gives the same response as the generated
//! mesh, and the summary reports the import's checks and facet comparison.

use std::path::Path;
use std::process::Command;

const SCENE: &str = r#"seed = 2
[specimen]
shape = "prism"
size = [30.0, 30.0, 30.0]
[particles]
d0 = 6.0
da = 9.0
aggregate_fraction = 0.7
[material]
law = "talk"
params = "unconfined_compression"
[experiment]
preset = "unconfined_compression"
target = 0.004
[output]
vtu_every = 0
"#;

fn ldpm(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "ldpm {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Writes the generated scene to `dir/generated.toml` and its mesh as the Workbench family
/// `dir/wb/cube`; returns the scene's path.
fn write_workbench_cube(dir: &Path) -> std::path::PathBuf {
    let gen_scene = dir.join("generated.toml");
    std::fs::write(&gen_scene, SCENE).unwrap();
    let wb = dir.join("wb");
    ldpm(&[
        "mesh",
        gen_scene.to_str().unwrap(),
        "--format",
        "workbench",
        "--name",
        "cube",
        "--out",
        wb.to_str().unwrap(),
    ]);
    gen_scene
}

#[test]
fn a_workbench_mesh_runs_and_matches_the_generated_one() {
    let dir = std::env::temp_dir().join(format!("ldpm-run-workbench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let gen_scene = write_workbench_cube(&dir);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // The same scene on the written files; boundary diameter 0 is this program's convention, so the
    // re-tessellation must reproduce the generated model exactly.
    let imp_scene = dir.join("imported.toml");
    std::fs::write(
        &imp_scene,
        format!("{SCENE}[mesh]\nworkbench = \"wb/cube\"\nboundary_diameter = 0.0\n"),
    )
    .unwrap();
    let (a, b) = (dir.join("run-generated"), dir.join("run-imported"));
    ldpm(&["run", &s(&gen_scene), "--out", &s(&a), "--quiet"]);
    ldpm(&["run", &s(&imp_scene), "--out", &s(&b), "--quiet"]);
    let ra = std::fs::read(a.join("response.csv")).unwrap();
    let rb = std::fs::read(b.join("response.csv")).unwrap();
    assert!(ra.len() > 100);
    assert!(
        ra == rb,
        "the imported mesh's response differs from the generated one's"
    );
    let sb = summary(&b);
    assert_eq!(sb["status"], "completed");
    let cmp = &sb["mesh_import"]["comparison"];
    assert!(cmp.is_object(), "no facet comparison in the summary: {sb}");
    assert!(summary(&a).get("mesh_import").is_none());
    // With the Workbench convention (1.1 d0) the facets differ from the file's and the run still
    // completes; the summary says by how much.
    let wb_scene = dir.join("imported-wb.toml");
    std::fs::write(
        &wb_scene,
        format!("{SCENE}[mesh]\nworkbench = \"wb/cube\"\n"),
    )
    .unwrap();
    let c = dir.join("run-wb");
    ldpm(&["run", &s(&wb_scene), "--out", &s(&c), "--quiet"]);
    let sc = summary(&c);
    assert_eq!(sc["status"], "completed");
    assert!(sc["mesh_import"]["comparison"].is_object());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_workbench_family_exits_2_naming_the_key() {
    let dir = std::env::temp_dir().join(format!("ldpm-run-workbench-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        format!("{SCENE}[mesh]\nworkbench = \"nowhere/cube\"\n"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("mesh.workbench"), "{err}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_boundary_diameter_too_large_for_the_mesh_exits_2_naming_that_key() {
    // The files are fine (they run with boundary_diameter = 0 above); boundary spheres wider than
    // the edges to their neighbours make the tessellation fail, and the error must blame the
    // diameter, not the files.
    let dir = std::env::temp_dir().join(format!("ldpm-run-workbench-bd-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    write_workbench_cube(&dir);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    for bd in ["15.0", "1e3", "1e300"] {
        let scene = dir.join(format!("bd-{bd}.toml"));
        std::fs::write(
            &scene,
            format!("{SCENE}[mesh]\nworkbench = \"wb/cube\"\nboundary_diameter = {bd}\n"),
        )
        .unwrap();
        let out = dir.join(format!("out-{bd}"));
        let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
            .args(["run", &s(&scene), "--out", &s(&out), "--quiet"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bd}: {err}");
        assert!(err.contains("mesh.boundary_diameter"), "{bd}: {err}");
        assert!(!err.contains("mesh.workbench"), "{bd}: {err}");
        // short: no 300-digit number
        assert!(err.len() < 600, "{bd}: {err}");
        assert!(!out.join("response.csv").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
