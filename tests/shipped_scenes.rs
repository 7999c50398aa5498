//! Every shipped scene parses, its material resolves and its geometry is valid; the small ones mesh.

use ldpm::scene::Scene;

#[test]
fn shipped_scenes_are_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let m = scene
            .material
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no [material]", path.display()));
        m.resolve()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let spec = scene
            .geometry_spec()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // mesh the small specimens end to end (≤ 0.2 L): the cell volumes tile the specimen
        if spec.specimen.analytic_volume() <= 2.0e5 {
            let g = ldpm::geometry::generate(&spec, scene.seed).unwrap();
            let (t, _) = g.tessellate().unwrap();
            let v = g.stats.specimen_volume;
            assert!(
                (t.cell_volume_sum() - v).abs() <= 1e-9 * v,
                "{}",
                path.display()
            );
        }
        n += 1;
    }
    assert!(n >= 8, "expected the shipped scenes in {}", dir.display());
}
