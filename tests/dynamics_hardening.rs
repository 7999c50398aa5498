//! Explicit confined (oedometric) compression with the talk's law, hardening until the facet tangent
//! exceeds the elastic modulus several times (spec §3.3, §7.3; `dynamics::time_step` module docs).
//!
//! Set-up: a jittered 3×3×3 box lattice, bottom $u_z=0$, the four side faces held in their normal
//! direction, the top face driven down by the velocity ramp; the three-point-bending parameter set
//! ($H_{c0}=0.4E$, $\bar\sigma_c=120$ MPa), whose exponential hardening tangent
//! $r(x)=(H_{c0}/E)\exp(H_{c0}(x-\bar\sigma_c/E)/\bar\sigma_c)$ (over $E$) passes 1 at $x\approx0.7\,\%$ and 5
//! at $x\approx1.5\,\%$ of facet compression. In oedometric compression the volumetric strain equals
//! the axial one, so $\epsilon_D/\epsilon_V\le0<\kappa_{c1}$ on every facet and $H_c=H_{c0}$.
//!
//! Two runs to 1.6 % axial strain:
//! 1. at the default elastic step ($f_s=0.8$) with the tangent check: the run stops with the typed
//!    error once the current tangent's bound exceeds the step, everything still finite;
//! 2. at the step reported for the stiffening ratio of the law at the applied strain: bounded,
//!    energy balanced, the check never fires.
//!
//! Measured, not asserted (with the separate force and history passes): on this lattice the elastic
//! step (even at $f_s=1$) did not diverge by 3 % axial strain (largest facet ratio ≈ 3.8, energy
//! error ≈ 0.5 %): the element bound is about
//! twice the true $\omega^2_{max}$ and the stiffest facets do not carry the highest mode alone. The
//! check is conservative by the same factor and fires at a facet ratio of about 2.

use ldpm::assembly::{DofConstraint, DofMap, DofMapBuilder};
use ldpm::dynamics::{CentralDifference, ExplicitOptions, Silent, Termination, VelocityRamp, run};
use ldpm::error::DynamicsError;
use ldpm::lattice::block_lattice;
use ldpm::material::{On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;

type Law = TalkLaw<On, On, On>;

const L: f64 = 30.0;
const RHO: f64 = 2.4e-9;
/// Axial strain at the end of the runs.
const STRAIN: f64 = 0.016;

fn model() -> Model<Law> {
    let tess = block_lattice([3, 3, 3], [L; 3], 0.2, 11).unwrap();
    let p = TalkParams::builtin("three_point_bending").unwrap();
    Model::new(tess, Law::new(p, TalkOptions::default()).unwrap()).unwrap()
}

/// Oedometric box: bottom and sides held normal to themselves, top prescribed $u_z=-\lambda$.
fn oedometer(model: &Model<Law>) -> DofMap {
    let mut b = DofMapBuilder::new(model.n_dofs());
    let near = |a: f64, c: f64| (a - c).abs() < 1e-9;
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        let x = nd.x;
        for (c, &xc) in x.iter().enumerate() {
            let top = c == 2 && near(xc, L);
            if top {
                b.constrain(DofConstraint::Prescribed {
                    dof: 6 * i + 2,
                    value: 0.0,
                    pattern: -1.0,
                });
            } else if near(xc, 0.0) || near(xc, L) {
                b.constrain(DofConstraint::Fixed {
                    dof: 6 * i + c,
                    value: 0.0,
                });
            }
        }
    }
    b.build().unwrap()
}

fn options(stiffening: f64, check: usize) -> ExplicitOptions {
    // quasi-static: the top moves L·STRAIN in about 60 axial wave transits, with 20 % of critical
    // damping of the first axial mode to keep the ramp's transient small
    let c = (57_180.0 / RHO).sqrt();
    let t1 = 2.0 * L / c;
    let duration = 60.0 * t1;
    ExplicitOptions {
        density: RHO,
        damping: 2.0 * 0.2 * std::f64::consts::PI / t1,
        control: VelocityRamp {
            velocity: STRAIN * L / duration,
            ramp_steps: 200,
        },
        stiffening,
        tangent_check: check,
        ..Default::default()
    }
}

fn term() -> Termination {
    Termination {
        target_control: Some(STRAIN * L),
        max_steps: 200_000,
        ..Default::default()
    }
}

/// Hardening tangent over $E$ at facet compression `x` (module docs).
fn law_ratio(x: f64) -> f64 {
    let p = TalkParams::builtin("three_point_bending").unwrap();
    let h = p.h_c0();
    (h / p.e0) * (h * (x - p.sigma_c0 / p.e0) / p.sigma_c0).exp()
}

#[test]
fn tangent_check_stops_the_elastic_step_with_a_typed_error() {
    let model = model();
    let map = oedometer(&model);
    let mut cd = CentralDifference::new(&model, &map, &options(1.0, 10)).unwrap();
    let dt = cd.dt();
    let r = run(&mut cd, &term(), 100, &mut Silent);
    let Err(DynamicsError::TangentStep {
        step,
        dt: e_dt,
        limit,
        ratio,
        facet,
        ..
    }) = r
    else {
        panic!("expected a tangent-step error, got {r:?}");
    };
    println!("stopped at step {step}: dt {e_dt:e} > limit {limit:e}, facet {facet} ratio {ratio}");
    assert_eq!(e_dt, dt);
    assert!(limit < dt);
    // the stiffest facet is on its compressive hardening branch: stiffer than elastic
    assert!(ratio > 1.0, "ratio {ratio}");
    // every displacement is still finite when the check fires
    assert!(cd.displacements().iter().all(|x| x.is_finite()));
}

#[test]
fn step_reported_for_the_hardening_tangent_stays_bounded() {
    let model = model();
    let map = oedometer(&model);
    // the law's ratio at the applied strain: in a uniform strain field no facet's normal strain
    // exceeds the largest principal strain; the lattice's scatter about it is what the check (which
    // must not fire) verifies
    let stiffening = law_ratio(STRAIN);
    let mut cd = CentralDifference::new(&model, &map, &options(stiffening, 10)).unwrap();
    let info = cd.step_info().clone();
    assert_eq!(info.stiffening, stiffening);
    // the reported step is the elastic one divided by √r
    let elastic = info.safety * info.bound.critical_step();
    assert!((cd.dt() * stiffening.sqrt() / elastic - 1.0).abs() < 1e-12);
    let mut max_err: f64 = 0.0;
    let mut last_load = 0.0;
    let rep = run(
        &mut cd,
        &term(),
        50,
        &mut |r: &ldpm::dynamics::OutputRecord| {
            if r.control > 0.25 * STRAIN * L {
                max_err = max_err.max(r.energies.relative_error());
            }
            last_load = r.load;
        },
    )
    .unwrap();
    let ratio = cd.max_tangent_ratio();
    let stress = rep.last.load / (L * L);
    println!(
        "{} steps of {:.3e} s, stiffening {stiffening:.2}, largest facet ratio {ratio:.2}, axial \
         stress {stress:.1} MPa, energy error ≤ {max_err:.2e} after 25 % of the run, E_kin/W_ext \
         {:.2e}",
        rep.steps,
        rep.dt,
        rep.last.energies.kinetic_ratio()
    );
    // the run really hardened past the elastic modulus (else the test shows nothing)
    assert!(ratio > 2.0, "largest tangent ratio {ratio}");
    // and the stress is far above the yield stress (oedometric hardening)
    assert!(stress > 2.0 * 120.0, "axial stress {stress}");
    assert!(last_load.is_finite());
    // energy balance: the scheme's O(Δt²) error on a quasi-static run whose kinetic energy is a
    // small fraction of the work stays well below 1 % of W_ext (a growing mode would destroy it)
    assert!(max_err < 1e-2, "energy error {max_err:e}");
    assert!(rep.last.energies.kinetic_ratio() < 1e-2);
}
