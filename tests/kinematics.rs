//! Kinematics and equilibrium of the elastic lattice (spec §2.1–2.4, §10 items 1–2).

use ldpm::kinematics::{facet_forces, facet_stiffness, facet_strain};
use ldpm::lattice::block_lattice;
use ldpm::material::{Elastic, FacetLaw, FacetStrain};
use ldpm::model::Model;
use ldpm::scalar::re;
use ldpm::tessellation::{Facet, Tessellation};
use nalgebra::{Const, U1};
use num_dual::DualSVec64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const E0: f64 = 40_000.0;
const ALPHA: f64 = 0.25;

fn lattice() -> Tessellation {
    block_lattice([3, 3, 3], [30.0, 30.0, 30.0], 0.2, 11).unwrap()
}

fn model() -> Model<Elastic> {
    Model::new(lattice(), Elastic::new(E0, ALPHA).unwrap()).unwrap()
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Full displacement vector of the field u(x) = t + w × x + G x, θ = w + skew part of G.
fn affine_field(m: &Model<Elastic>, t: [f64; 3], w: [f64; 3], g: [[f64; 3]; 3]) -> Vec<f64> {
    // skew part of G as an axial vector: W x = ω × x with ω = ((G32−G23)/2, (G13−G31)/2, (G21−G12)/2)
    let om = [
        0.5 * (g[2][1] - g[1][2]),
        0.5 * (g[0][2] - g[2][0]),
        0.5 * (g[1][0] - g[0][1]),
    ];
    let mut u = vec![0.0; m.n_dofs()];
    for (i, n) in m.tess.mesh.nodes.iter().enumerate() {
        let wx = cross(&w, &n.x);
        for c in 0..3 {
            let gx: f64 = (0..3).map(|d| g[c][d] * n.x[d]).sum();
            u[6 * i + c] = t[c] + wx[c] + gx;
            u[6 * i + 3 + c] = w[c] + om[c];
        }
    }
    u
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// Rigid translation and small rigid rotation: every facet strain and every internal force vanishes.
/// Reference scale: the strains/forces of a unit-norm generic field, so "relative 1e-12" means 1e-12
/// of what a deformation of the same magnitude produces (round-off of O(10) operations).
#[test]
fn rigid_motions_are_strain_free() {
    let m = model();
    let h = m.initial_history();
    let mut f = vec![0.0; m.n_dofs()];
    let generic = affine_field(
        &m,
        [0.0; 3],
        [0.0; 3],
        [[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [0.0, 3e-4, 1e-3]],
    );
    m.internal_forces_into(&generic, &h, &mut f);
    let f_ref = max_abs(&f);
    let e_ref = (0..m.n_facets())
        .map(|k| m.facet_strain(k, &generic))
        .map(|e| e.n.abs().max(e.m.abs()))
        .fold(0.0, f64::max);
    for (t, w) in [
        ([0.3, -0.2, 0.5], [0.0; 3]),
        ([0.0; 3], [1e-3, -2e-3, 5e-4]),
        ([0.1, 0.2, 0.3], [2e-3, 1e-3, -1e-3]),
    ] {
        let u = affine_field(&m, t, w, [[0.0; 3]; 3]);
        m.internal_forces_into(&u, &h, &mut f);
        assert!(
            max_abs(&f) <= 1e-12 * f_ref,
            "forces {} vs {f_ref}",
            max_abs(&f)
        );
        for k in 0..m.n_facets() {
            let e = m.facet_strain(k, &u);
            assert!(e.n.abs().max(e.m.abs()).max(e.l.abs()) <= 1e-12 * e_ref);
        }
    }
}

/// Patch test: u = G x with θ = skew part of G gives ε_N = n·sym(G)·n, ε_M = m·sym(G)·n,
/// ε_L = l·sym(G)·n on every facet, to round-off (1e-13 relative to |G|).
#[test]
fn affine_patch_test() {
    let m = model();
    let g = [
        [1e-3, 4e-4, -2e-4],
        [-3e-4, -5e-4, 6e-4],
        [2e-4, 1e-4, 8e-4],
    ];
    let s: [[f64; 3]; 3] =
        std::array::from_fn(|a| std::array::from_fn(|b| 0.5 * (g[a][b] + g[b][a])));
    let u = affine_field(&m, [0.2, -0.1, 0.05], [0.0; 3], g);
    for (k, f) in m.tess.facets.iter().enumerate() {
        let e = m.facet_strain(k, &u);
        let [n, mm, l] = f.frame;
        let sn: [f64; 3] = std::array::from_fn(|a| (0..3).map(|b| s[a][b] * n[b]).sum());
        let d = |v: &[f64; 3]| v[0] * sn[0] + v[1] * sn[1] + v[2] * sn[2];
        for (got, want) in [(e.n, d(&n)), (e.m, d(&mm)), (e.l, d(&l))] {
            assert!(
                (got - want).abs() < 1e-13 * 1e-3,
                "facet {k}: {got} vs {want}"
            );
        }
    }
}

/// The internal forces of any displacement field are self-equilibrated: Σ f = 0 and Σ (M + x × f) = 0.
/// Tolerance: 1e-11 of Σ|f| (cancellation of ~10^3 terms of similar size).
#[test]
fn internal_forces_are_self_equilibrated() {
    let m = model();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let u: Vec<f64> = (0..m.n_dofs())
        .map(|_| 1e-3 * (2.0 * rng.random::<f64>() - 1.0))
        .collect();
    let mut f = vec![0.0; m.n_dofs()];
    m.internal_forces_into(&u, &m.initial_history(), &mut f);
    let mut force = [0.0; 3];
    let mut moment = [0.0; 3];
    let mut scale = 0.0;
    for (i, n) in m.tess.mesh.nodes.iter().enumerate() {
        let fi = [f[6 * i], f[6 * i + 1], f[6 * i + 2]];
        let xf = cross(&n.x, &fi);
        for c in 0..3 {
            force[c] += fi[c];
            moment[c] += f[6 * i + 3 + c] + xf[c];
            scale += fi[c].abs() + f[6 * i + 3 + c].abs() + xf[c].abs();
        }
    }
    assert!(max_abs(&force) < 1e-11 * scale, "{force:?}");
    assert!(max_abs(&moment) < 1e-11 * scale, "{moment:?}");
}

fn facet_force_vector<T: ldpm::Scalar>(f: &Facet, law: &Elastic, q: &[T; 12]) -> [T; 12] {
    let qi = [q[0], q[1], q[2], q[3], q[4], q[5]];
    let qj = [q[6], q[7], q[8], q[9], q[10], q[11]];
    let g = ldpm::kinematics::FacetKin::from(f);
    let e = facet_strain(&g, &qi, &qj);
    let s = law.stress(
        &(),
        &FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
            v: ldpm::scalar::zero(),
        },
        &(),
    );
    let (fi, fj) = facet_forces(&g, &s);
    std::array::from_fn(|k| if k < 6 { fi[k] } else { fj[k - 6] })
}

/// The 12×12 facet stiffness from dual numbers equals the analytic l_e A Bᵀ D B (relative 1e-12: both
/// are exact, they differ by round-off only) and central finite differences (relative 1e-6: the field
/// is linear, so FD error is round-off ε/h ≈ 1e-16/1e-6 × scale).
#[test]
fn facet_stiffness_ad_analytic_fd() {
    let t = lattice();
    let law = Elastic::new(E0, ALPHA).unwrap();
    let d = [
        [E0, 0.0, 0.0],
        [0.0, ALPHA * E0, 0.0],
        [0.0, 0.0, ALPHA * E0],
    ];
    for f in t.facets.iter().step_by(37) {
        let k_an = facet_stiffness(f, &d);
        let kmax = k_an.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        let q: [DualSVec64<12>; 12] =
            std::array::from_fn(|c| DualSVec64::<12>::from_re(1e-4 * c as f64).derivative(c));
        let r = facet_force_vector(f, &law, &q);
        let h = 1e-6;
        for row in 0..12 {
            let grad = r[row].eps.unwrap_generic(Const::<12>, U1);
            for col in 0..12 {
                assert!(
                    (grad[col] - k_an[row][col]).abs() <= 1e-12 * kmax,
                    "AD vs analytic ({row},{col})"
                );
                let mut qp: [f64; 12] = std::array::from_fn(|c| re(q[c]));
                let mut qm = qp;
                qp[col] += h;
                qm[col] -= h;
                let fd = (facet_force_vector(f, &law, &qp)[row]
                    - facet_force_vector(f, &law, &qm)[row])
                    / (2.0 * h);
                assert!(
                    (fd - k_an[row][col]).abs() <= 1e-6 * kmax,
                    "FD vs analytic ({row},{col})"
                );
            }
        }
    }
}

/// Element level: the AD tangent of a whole tet (24 DOFs) equals the sum of its analytic facet
/// stiffnesses scattered to the tet's nodes (relative 1e-12).
#[test]
fn tet_tangent_ad_matches_assembled_facets() {
    let m = model();
    let h = m.initial_history();
    let d = [
        [E0, 0.0, 0.0],
        [0.0, ALPHA * E0, 0.0],
        [0.0, 0.0, ALPHA * E0],
    ];
    for t in [0, 17, m.n_tets() - 1] {
        let q: [DualSVec64<24>; 24] =
            std::array::from_fn(|c| DualSVec64::<24>::from_re(0.0).derivative(c));
        let mut out = [DualSVec64::<24>::from_re(0.0); 24];
        m.tet_forces(t, &q, &h, &mut out);
        let mut k = [[0.0; 24]; 24];
        for fk in m.tess.tet_facets(t) {
            let f = &m.tess.facets[fk];
            let kf = facet_stiffness(f, &d);
            let loc = |a: usize| {
                if a < 6 {
                    6 * f.local[0] as usize + a
                } else {
                    6 * f.local[1] as usize + a - 6
                }
            };
            for a in 0..12 {
                for b in 0..12 {
                    k[loc(a)][loc(b)] += kf[a][b];
                }
            }
        }
        let kmax = k.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for r in 0..24 {
            let g = out[r].eps.unwrap_generic(Const::<24>, U1);
            for c in 0..24 {
                assert!((g[c] - k[r][c]).abs() <= 1e-12 * kmax);
            }
        }
    }
}

/// Uniaxial elastic compression: the conjugate gradients converge and the solved state is in global
/// equilibrium — the top platen reaction balances the bottom one. Tolerance 1e-7 relative: the CG stops
/// at a relative residual 1e-10 of the load vector, and the unbalanced free-DOF forces it leaves are
/// bounded by that residual times √(DOFs) ≈ 30, far below 1e-7 of the platen force.
#[test]
fn uniaxial_compression_is_equilibrated() {
    use ldpm::uniaxial::uniaxial_compression;
    let m = model();
    let r = uniaxial_compression(&m, 1e-4, 1e-10, 10_000).unwrap();
    assert!(r.relative_residual <= 1e-10);
    assert!(r.stress > 0.0 && r.poisson_ratio.is_finite());
    assert!(
        (r.stress - r.stress_bottom).abs() <= 1e-7 * r.stress,
        "{} vs {}",
        r.stress,
        r.stress_bottom
    );
}
