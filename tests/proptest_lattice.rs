//! Property tests over random non-degenerate tetrahedra, random radii and random small displacements
//! (spec §10 items 1–2): the invariants of the tessellation and of the kinematics hold for any tet.

use ldpm::kinematics::facet_stiffness;
use ldpm::material::Elastic;
use ldpm::mesh::{Node, TetMesh, signed_volume};
use ldpm::model::Model;
use ldpm::tessellation::{Tessellation, TessellationOptions};
use nalgebra::{Const, U1};
use num_dual::DualSVec64;
use proptest::prelude::*;

/// A random tet with shape quality bounded below (|V| ≥ 0.02·h³ for mean edge h, which excludes slivers
/// whose round-off would dominate the relative tolerances) and radii that leave a positive gap.
fn tet_strategy() -> impl Strategy<Value = TetMesh> {
    (
        prop::array::uniform12(-10.0f64..10.0),
        prop::array::uniform4(0.0f64..0.3),
    )
        .prop_filter_map("degenerate tet", |(c, rf)| {
            let x: [[f64; 3]; 4] = std::array::from_fn(|v| [c[3 * v], c[3 * v + 1], c[3 * v + 2]]);
            let mut h = 0.0;
            let mut lmin = f64::INFINITY;
            for a in 0..4 {
                for b in a + 1..4 {
                    let l = ((0..3).map(|k| (x[a][k] - x[b][k]).powi(2)).sum::<f64>()).sqrt();
                    h += l / 6.0;
                    lmin = lmin.min(l);
                }
            }
            if signed_volume(&x[0], &x[1], &x[2], &x[3]).abs() < 0.02 * h * h * h {
                return None;
            }
            // radii: fractions of half the shortest edge, so every gap stays positive
            let nodes = (0..4)
                .map(|v| Node {
                    x: x[v],
                    diameter: 2.0 * rf[v] * 0.5 * lmin,
                    is_boundary: false,
                })
                .collect();
            TetMesh::new(nodes, vec![[0, 1, 2, 3]]).ok()
        })
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    /// Cells tile the tet (1e-12 relative), all projected areas are positive, Σ A l/3 = V.
    #[test]
    fn tessellation_invariants(mesh in tet_strategy()) {
        let v = mesh.volume();
        let t = Tessellation::new(mesh, &TessellationOptions::default()).unwrap();
        prop_assert!((t.cell_volume_sum() - v).abs() <= 1e-12 * v);
        prop_assert!(t.min_facet_area() > 0.0);
        prop_assert!((t.facet_pyramid_volume() - v).abs() <= 1e-12 * v);
    }

    /// Rigid motions give zero forces; any small displacement gives self-equilibrated forces; the AD
    /// tet tangent equals the assembled analytic facet stiffness.
    #[test]
    fn kinematic_invariants(mesh in tet_strategy(),
                            tr in prop::array::uniform3(-1.0f64..1.0),
                            w in prop::array::uniform3(-1e-2f64..1e-2),
                            q in prop::array::uniform24(-1e-3f64..1e-3)) {
        let t = Tessellation::new(mesh, &TessellationOptions::default()).unwrap();
        let m = Model::new(t, Elastic::new(30_000.0, 0.3).unwrap()).unwrap();
        let h = m.initial_history();
        let mut f = [0.0; 24];
        m.tet_forces(0, &q, &h, &mut f);
        let scale: f64 = f.iter().map(|x| x.abs()).sum::<f64>().max(1e-300);
        // equilibrium: Σ f = 0, Σ (M + x × f) = 0, relative to Σ|f| (plus lever arms)
        // positions in the tet's local vertex order (TetMesh::new may have reoriented the tet)
        let xs = m.tess.mesh.tets[0].map(|v| m.tess.mesh.nodes[v as usize].x);
        let lever = xs.iter().flatten().fold(1.0f64, |a, c| a.max(c.abs()));
        for c in 0..3 {
            let s: f64 = (0..4).map(|v| f[6 * v + c]).sum();
            prop_assert!(s.abs() <= 1e-12 * scale);
            let mom: f64 = (0..4).map(|v| f[6 * v + 3 + c] + cross(&xs[v], &[f[6 * v], f[6 * v + 1], f[6 * v + 2]])[c]).sum();
            prop_assert!(mom.abs() <= 1e-12 * scale * lever, "moment {} scale {} lever {}", mom, scale, lever);
        }
        // rigid motion u = tr + w × x, θ = w: forces vanish relative to those of q (same magnitude scale)
        let mut qr = [0.0; 24];
        for v in 0..4 {
            let wx = cross(&w, &xs[v]);
            for c in 0..3 {
                qr[6 * v + c] = tr[c] + wx[c];
                qr[6 * v + 3 + c] = w[c];
            }
        }
        let mut fr = [0.0; 24];
        m.tet_forces(0, &qr, &h, &mut fr);
        // a unit-strain reference: E0·A·(|tr|+|w|·lever)/l_min ~ forces of a comparable deformation
        let fref = 30_000.0 * m.tess.facets.iter().map(|f| f.area / f.length).fold(0.0, f64::max) * (1.0 + 1e-2 * lever);
        for x in fr {
            prop_assert!(x.abs() <= 1e-12 * fref);
        }
        // AD tangent vs analytic
        let qd: [DualSVec64<24>; 24] = std::array::from_fn(|c| DualSVec64::<24>::from_re(q[c]).derivative(c));
        let mut out = [DualSVec64::<24>::from_re(0.0); 24];
        m.tet_forces(0, &qd, &h, &mut out);
        let d = [[30_000.0, 0.0, 0.0], [0.0, 9_000.0, 0.0], [0.0, 0.0, 9_000.0]];
        let mut k = [[0.0; 24]; 24];
        for f in &m.tess.facets {
            let kf = facet_stiffness(f, &d);
            let loc = |a: usize| if a < 6 { 6 * f.local[0] as usize + a } else { 6 * f.local[1] as usize + a - 6 };
            for a in 0..12 { for b in 0..12 { k[loc(a)][loc(b)] += kf[a][b]; } }
        }
        let kmax = k.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for r in 0..24 {
            let g = out[r].eps.unwrap_generic(Const::<24>, U1);
            for c in 0..24 {
                prop_assert!((g[c] - k[r][c]).abs() <= 1e-12 * kmax);
            }
        }
    }
}
