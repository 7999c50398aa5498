//! `ldpm mesh`: output files, determinism, VTU content, errors and exit codes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-geometry-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SCENE: &str = r#"seed = 3
[specimen]
shape = "prism"
size = [30.0, 30.0, 30.0]
[particles]
d0 = 4.0
da = 8.0
fuller_n = 0.5
aggregate_fraction = 0.6
[material]
law = "talk"
params = "three_point_bending"
"#;

fn ldpm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(args)
        .output()
        .unwrap()
}

fn mesh(scene: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "mesh",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = ldpm(&args);
    assert!(
        o.status.success(),
        "ldpm mesh failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The text between `<DataArray … Name="name" …>` and `</DataArray>`.
fn data_array<'a>(xml: &'a str, name: &str) -> &'a str {
    let at = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let start = at + xml[at..].find('>').unwrap() + 1;
    let end = start + xml[start..].find("</DataArray>").unwrap();
    xml[start..end].trim()
}

#[test]
fn mesh_writes_the_promised_files_deterministically() {
    let d = tmp("det");
    let scene = d.join("s.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let (a, b, c) = (d.join("a"), d.join("b"), d.join("c"));
    mesh(&scene, &a, &[]);
    mesh(&scene, &b, &[]);
    mesh(&scene, &c, &["--seed", "4"]);
    for f in [
        "mesh.json",
        "nodes.csv",
        "tets.csv",
        "facets.vtu",
        "nodes.vtu",
    ] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(read(&a.join("nodes.csv")), read(&b.join("nodes.csv")));
    assert_eq!(read(&a.join("tets.csv")), read(&b.join("tets.csv")));
    assert_ne!(read(&a.join("nodes.csv")), read(&c.join("nodes.csv")));
    assert_ne!(read(&a.join("tets.csv")), read(&c.join("tets.csv")));

    let j: serde_json::Value = serde_json::from_slice(&read(&a.join("mesh.json"))).unwrap();
    for k in "particles boundary_nodes nodes tets facets specimen_volume cell_volume_sum aggregate_fraction_achieved min_facet_area seed seconds".split(' ') {
        assert!(j.get(k).is_some(), "mesh.json lacks {k}");
    }
    assert_eq!(j["seed"], 3);
    let n_nodes = j["nodes"].as_u64().unwrap() as usize;
    let n_tets = j["tets"].as_u64().unwrap() as usize;
    let n_facets = j["facets"].as_u64().unwrap() as usize;
    assert_eq!(n_facets, 12 * n_tets);
    assert_eq!(
        j["particles"].as_u64().unwrap() + j["boundary_nodes"].as_u64().unwrap(),
        n_nodes as u64
    );
    let v = j["specimen_volume"].as_f64().unwrap();
    assert_eq!(v, 27_000.0);
    assert!((j["cell_volume_sum"].as_f64().unwrap() - v).abs() < 1e-9 * v);

    // CSV files: headers and sizes; the mesh reads back through TetMesh::read_csv.
    let nodes = String::from_utf8(read(&a.join("nodes.csv"))).unwrap();
    assert!(nodes.starts_with("id,x,y,z,diameter,is_boundary\n"));
    let tets = String::from_utf8(read(&a.join("tets.csv"))).unwrap();
    assert!(tets.starts_with("n0,n1,n2,n3\n"));
    let m = ldpm::TetMesh::read_csv(&a.join("nodes.csv"), &a.join("tets.csv")).unwrap();
    assert_eq!((m.n_nodes(), m.tets.len()), (n_nodes, n_tets));

    // VTU: counts and one decoded array.
    let fx = String::from_utf8(read(&a.join("facets.vtu"))).unwrap();
    assert!(fx.contains(&format!("NumberOfCells=\"{n_facets}\"")));
    let area = ldpm::io::vtu::base64_decode(data_array(&fx, "area")).unwrap();
    let nbytes = u64::from_le_bytes(area[..8].try_into().unwrap()) as usize;
    assert_eq!(nbytes, 8 * n_facets);
    let min_area = area[8..]
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(min_area, j["min_facet_area"].as_f64().unwrap());
    let nx = String::from_utf8(read(&a.join("nodes.vtu"))).unwrap();
    assert!(nx.contains(&format!("NumberOfPoints=\"{n_nodes}\"")));
    assert!(nx.contains("Name=\"diameter\""));
    // ASCII variant: same counts, values readable as text.
    let e = d.join("e");
    mesh(&scene, &e, &["--ascii"]);
    let ex = std::fs::read_to_string(e.join("facets.vtu")).unwrap();
    let vals: Vec<f64> = data_array(&ex, "length")
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(vals.len(), n_facets);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_scene_exits_with_2_and_names_file_line_and_key() {
    let d = tmp("bad");
    let cases = [
        (
            SCENE.replace("da = 8.0", "da = 8.0\nd_max = 9.0"),
            "8",
            "d_max",
        ),
        (
            SCENE.replace(
                "size = [30.0, 30.0, 30.0]",
                "size = [30.0, 30.0, 30.0]\ndiameter = 5.0",
            ),
            "5",
            "specimen.diameter",
        ),
        (SCENE.replace("d0 = 4.0", "d0 = 0.0"), "6", "particles.d0"),
        (
            SCENE.replace(
                "params = \"three_point_bending\"",
                "params = \"three_point_bending\"\ncolour = 3",
            ),
            "13",
            "colour",
        ),
    ];
    for (k, (text, line, key)) in cases.iter().enumerate() {
        let scene = d.join(format!("bad{k}.toml"));
        std::fs::write(&scene, text).unwrap();
        let o = ldpm(&[
            "mesh",
            scene.to_str().unwrap(),
            "--out",
            d.join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "case {k}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("bad{k}.toml:{line}")),
            "case {k}: {err}"
        );
        assert!(err.contains(key), "case {k}: {err}");
    }
    let o = ldpm(&[
        "mesh",
        d.join("missing.toml").to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.toml"));
    let _ = std::fs::remove_dir_all(&d);
}
