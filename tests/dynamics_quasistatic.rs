//! Explicit vs static elastic response of the same mesh (spec §10 item 8): uniaxial compression of
//! a jittered box with the boundary conditions of [`ldpm::uniaxial`] (bottom $u_z=0$, top
//! $u_z=-\lambda$, two bottom nodes held in plane), driven slowly by the velocity ramp with
//! mass-proportional damping. At the end the reaction must give the static modulus from the
//! matrix-free PCG solve.
//!
//! Expected difference (derived for a uniform bar of height $H$, wave speed $c=\sqrt{E/\rho}$, first
//! axial period $T_1=2H/c$ with both ends held): under a constant top velocity $v$ the velocity
//! profile is linear, the damping load $\zeta\rho A\,v\,z/H$ per unit height sends
//! $\int_0^H\zeta\rho Av(z/H)^2dz=\zeta\rho AvH/3$ to the top, so the explicit load exceeds the
//! static one by the fraction
//! $$\delta=\frac{\zeta\rho vH^2}{3E\lambda}=\frac{\zeta H^2}{3c^2t_{eff}},\qquad t_{eff}=\lambda/v ,$$
//! and with $\zeta=2\xi\omega_1$, $\omega_1=\pi c/H$: $\delta=\xi\pi T_1/(3t_{eff})$. The transient of
//! the ramp decays like $e^{-\xi\omega_1t}$ and is negligible after many periods.

use ldpm::assembly::{DofConstraint, DofMap, DofMapBuilder};
use ldpm::dynamics::{CentralDifference, ExplicitOptions, Termination, VelocityRamp, run};
use ldpm::lattice::block_lattice;
use ldpm::material::Elastic;
use ldpm::model::Model;
use ldpm::uniaxial::uniaxial_compression;

const RHO: f64 = 2.4e-9;
const H: f64 = 40.0;

/// The boundary conditions of `uniaxial_compression`, with the top shortening as λ.
fn uniaxial_map(model: &Model<Elastic>) -> (DofMap, Vec<usize>, Vec<usize>) {
    let nodes = &model.tess.mesh.nodes;
    let mut b = DofMapBuilder::new(model.n_dofs());
    let (mut top, mut bottom) = (Vec::new(), Vec::new());
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    for (i, nd) in nodes.iter().enumerate() {
        let [x, y, z] = nd.x;
        if near(z, 0.0) {
            bottom.push(i);
            b.constrain(DofConstraint::Fixed {
                dof: 6 * i + 2,
                value: 0.0,
            });
            if near(x, 0.0) && near(y, 0.0) {
                b.constrain(DofConstraint::Fixed {
                    dof: 6 * i,
                    value: 0.0,
                });
            }
            if near(y, 0.0) && (near(x, 0.0) || near(x, H)) {
                b.constrain(DofConstraint::Fixed {
                    dof: 6 * i + 1,
                    value: 0.0,
                });
            }
        } else if near(z, H) {
            top.push(i);
            b.constrain(DofConstraint::Prescribed {
                dof: 6 * i + 2,
                value: 0.0,
                pattern: -1.0,
            });
        }
    }
    (b.build().unwrap(), top, bottom)
}

#[test]
fn slow_explicit_compression_reaches_the_static_modulus() {
    let tess = block_lattice([4, 4, 4], [H; 3], 0.2, 5).unwrap();
    let model = Model::new(tess, Elastic::new(57_180.0, 0.25).unwrap()).unwrap();
    let strain = 1e-4;
    let stat = uniaxial_compression(&model, strain, 1e-11, 20_000).unwrap();
    let (map, top, bottom) = uniaxial_map(&model);

    let e = stat.youngs_modulus;
    let c = (e / RHO).sqrt();
    let t1 = 2.0 * H / c;
    let xi = 0.2;
    let zeta = 2.0 * xi * std::f64::consts::PI / t1;
    let lambda_end = strain * H;
    let t_eff = 100.0 * t1;
    let opts = ExplicitOptions {
        density: RHO,
        damping: zeta,
        control: VelocityRamp {
            velocity: lambda_end / t_eff,
            ramp_steps: 500,
        },
        ..Default::default()
    };
    let mut cd = CentralDifference::new(&model, &map, &opts).unwrap();
    let term = Termination {
        target_control: Some(lambda_end),
        ..Default::default()
    };
    let mut max_ratio: f64 = 0.0;
    let report = run(
        &mut cd,
        &term,
        50,
        &mut |r: &ldpm::dynamics::OutputRecord| {
            if r.time > 0.5 * t_eff {
                max_ratio = max_ratio.max(r.energies.kinetic_ratio());
            }
        },
    )
    .unwrap();
    let rec = report.last;
    let area = H * H;
    let e_explicit = rec.load / area / (rec.control / H);
    let delta = xi * std::f64::consts::PI * t1 / (3.0 * t_eff);
    println!(
        "{} steps of {:.3e} s ({:.1} per T1), E static {e:.1}, explicit {e_explicit:.1} MPa \
         ({:+.3} %), predicted damping excess {:.3} %, E_kin/W_ext ≤ {max_ratio:.1e}, energy \
         error {:.1e} at the end, {:.1e} at most",
        report.steps,
        report.dt,
        t1 / report.dt,
        100.0 * (e_explicit / e - 1.0),
        100.0 * delta,
        rec.energies.relative_error(),
        report.max_relative_energy_error
    );
    // the damping excess δ ≈ 0.2 %, derived for a uniform bar: the lattice is one to a few percent
    // off a uniform bar (its E and ν), so allow δ ± 0.5 δ plus 0.05 % for the remaining transient
    let dev = e_explicit / e - 1.0;
    assert!(
        (dev - delta).abs() < 0.5 * delta + 5e-4,
        "explicit E {e_explicit} vs static {e} (expected excess {delta:e})"
    );
    // quasi-static: kinetic energy a tiny fraction of the work (spec §7.4: < 1–5 %)
    assert!(max_ratio < 1e-3, "E_kin/W_ext = {max_ratio:e}");
    // the supported end carries the same load: the bottom reaction, minus the inertia and damping
    // forces of the body in between (both small here), equals the top one
    let mut r = vec![0.0; model.n_dofs()];
    cd.reactions_into(&mut r);
    let top_force: f64 = top.iter().map(|&i| r[6 * i + 2]).sum();
    let bottom_force: f64 = bottom.iter().map(|&i| r[6 * i + 2]).sum();
    assert!((-top_force - rec.load).abs() < 1e-9 * rec.load);
    // the bottom differs from the top by the body's total damping force ζ m v/2 (≈ 3δ/2·P) only
    assert!(
        ((bottom_force - rec.load) / rec.load).abs() < 3.0 * delta + 1e-3,
        "bottom {bottom_force} vs top {}",
        rec.load
    );
    // energy balance: the scheme's O(Δt²) error concerns the dynamic part of the energy, which is
    // ≲ 1e-4 of the work here, so relative to W_ext it is far below 1e-6 at the end (the run's
    // maximum, printed above, comes from the first steps, when all terms are ~1e-40 N·mm)
    let final_error = rec.energies.relative_error();
    assert!(
        final_error < 1e-6,
        "final relative energy error {final_error:e}"
    );
}
