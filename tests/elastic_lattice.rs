//! Spec §2.5 / §10 item 5: the uniaxial elastic response of a random particle lattice against the
//! literature relation E ≈ E0(2+3α)/(4+α), ν ≈ (1−α)/(4+α) for projected-facet LDPM.

use ldpm::material::Elastic;
use ldpm::model::Model;
use ldpm::scene::Scene;
use ldpm::uniaxial::{lattice_estimate, uniaxial_compression};

/// 50 mm cube, d0 = 4, da = 8 (≈ 800 nodes). The relation describes the bulk of an unbounded random
/// lattice; a finite specimen has a compliant surface layer of zero-radius boundary nodes whose share
/// falls with size (measured at α = 0.25: E/E_lit = 0.925 at 50 mm and 0.949 at 80 mm, ν within 5 %;
/// at α = 0.5 and 50 mm: E/E_lit = 0.942, ν 8 % above the relation), so
/// E is asserted within 12 % and ν within 10 % of the relation — failures of the kinematics, areas or
/// frames move these by tens of per cent (the structured Kuhn lattice, anisotropic, gives ν ≈ 0.07).
#[test]
fn random_lattice_matches_the_literature_relation() {
    let text = include_str!("../examples/scenes/elastic_cube.toml");
    let scene = Scene::parse(text, "elastic_cube.toml").unwrap();
    let g = ldpm::geometry::generate(&scene.geometry_spec().unwrap(), scene.seed).unwrap();
    let (tess, _) = g.tessellate().unwrap();
    for alpha in [0.25, 0.5] {
        let e0 = 57_180.0;
        let model = Model::new(tess.clone(), Elastic::new(e0, alpha).unwrap()).unwrap();
        let r = uniaxial_compression(&model, 1e-4, 1e-10, 20_000).unwrap();
        let (e_lit, nu_lit) = lattice_estimate(e0, alpha);
        eprintln!(
            "alpha {alpha}: E/E_lit = {:.4}, nu = {:.4} (lit {nu_lit:.4})",
            r.youngs_modulus / e_lit,
            r.poisson_ratio
        );
        assert!(
            (r.youngs_modulus / e_lit - 1.0).abs() < 0.12,
            "E = {} vs {e_lit}",
            r.youngs_modulus
        );
        assert!(
            (r.poisson_ratio / nu_lit - 1.0).abs() < 0.10,
            "nu = {} vs {nu_lit}",
            r.poisson_ratio
        );
        assert!((r.stress - r.stress_bottom).abs() <= 1e-7 * r.stress);
    }
}

/// The uniaxial test as a run: `ldpm run elastic_cube` (the `unconfined_compression` preset with
/// sliding platens, one displacement-controlled increment to ε = 1e-4, sparse LU) gives the E of the
/// matrix-free conjugate-gradient test on the same lattice. Tolerance 1e-7 relative: the CG stops
/// at a relative residual of 1e-10 and the Newton increment at the residual floor, so the two
/// stresses differ by round-off times the condition of the lattice (measured 7e-14).
#[test]
fn elastic_cube_run_gives_the_uniaxial_modulus() {
    let text = include_str!("../examples/scenes/elastic_cube.toml");
    let scene = Scene::parse(text, "elastic_cube.toml").unwrap();
    let setup = ldpm::scene::build::Setup::new(scene, "elastic_cube.toml").unwrap();
    let out = std::env::temp_dir().join(format!("ldpm-elastic-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let summary = ldpm::run::run(&setup, &out, &mut ldpm::run::Quiet).unwrap();
    assert_eq!(summary.status, ldpm::run::Status::Completed);
    let (head, rows) = ldpm::io::response::read_response(&out.join("response.csv")).unwrap();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    // One increment that lands on the target strain exactly (the step is shortened, not passed).
    assert_eq!(rows.len(), 1, "{rows:?}");
    let (stress, strain) = (
        rows[0][col("nominal_stress")],
        rows[0][col("nominal_strain")],
    );
    assert!((strain / 1e-4 - 1.0).abs() < 1e-12, "strain {strain}");
    let ldpm::material::LawSpec::Elastic(law) = setup.law else {
        panic!("elastic_cube is elastic")
    };
    let model = Model::new(setup.tess.clone(), law).unwrap();
    let r = uniaxial_compression(&model, 1e-4, 1e-10, 20_000).unwrap();
    let e_run = stress / strain;
    eprintln!(
        "run E / uniaxial E − 1 = {:e}",
        e_run / r.youngs_modulus - 1.0
    );
    assert!(
        (e_run / r.youngs_modulus - 1.0).abs() < 1e-7,
        "run E = {e_run}, uniaxial E = {}",
        r.youngs_modulus
    );
    let _ = std::fs::remove_dir_all(&out);
}
