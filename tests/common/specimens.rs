//! Small lattice specimens for the solver tests: jittered block lattices with supports, prescribed
//! patterns and platens, as [`LatticeProblem`]s with element-level AD and faer's sparse LU.

use ldpm::assembly::{DofConstraint, DofMapBuilder, System};
use ldpm::jacobian::ElementAd;
use ldpm::lattice::block_lattice;
use ldpm::linalg::{FaerLu, FaerLuOptions};
use ldpm::material::{FacetLaw, Off, On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;
use ldpm::solve::lattice::LatticeProblem;
use ldpm::tessellation::Tessellation;

/// The talk's law with the fracture effect only (tension and shear; compression elastic).
pub type Fracture = TalkLaw<On, Off, Off>;

pub type Problem<L> = LatticeProblem<L, ElementAd, FaerLu>;

/// Talk law (three-point-bending set, spec §8.1) with `g_t` overridden if given.
pub fn talk_law(g_t: Option<f64>) -> Fracture {
    talk_law_with(g_t, TalkOptions::default())
}

/// [`talk_law`] with law options.
pub fn talk_law_with(g_t: Option<f64>, options: TalkOptions) -> Fracture {
    let mut p = TalkParams::builtin("three_point_bending").unwrap();
    if let Some(g) = g_t {
        p.g_t = g;
    }
    TalkLaw::new(p, options).unwrap()
}

fn problem<L: FacetLaw>(
    tess: Tessellation,
    law: L,
    build: impl FnOnce(&Tessellation, &mut DofMapBuilder),
    load: impl FnOnce(&mut System<L>),
) -> Problem<L> {
    let model = Model::new(tess, law).unwrap();
    let mut b = DofMapBuilder::new(model.n_dofs());
    build(&model.tess, &mut b);
    let mut sys = System::new(model, b.build().unwrap()).unwrap();
    load(&mut sys);
    LatticeProblem::new(
        sys,
        ElementAd::default(),
        FaerLu::new(FaerLuOptions::default()),
    )
    .unwrap()
}

/// A `cells` block of side `size` (mm), bottom face clamped (6 DOFs), top face bonded to a rigid
/// grip that moves up by $\lambda$ (uz prescribed with pattern 1, ux = uy = 0; rotations free).
pub fn tension_block<L: FacetLaw>(
    cells: [usize; 3],
    size: [f64; 3],
    seed: u64,
    law: L,
) -> Problem<L> {
    tension_block_on(block_lattice(cells, size, 0.15, seed).unwrap(), law)
}

/// [`tension_block`] on a given tessellation of a block standing on z = 0 (its height from the
/// node coordinates).
pub fn tension_block_on<L: FacetLaw>(tess: Tessellation, law: L) -> Problem<L> {
    let h = tess
        .mesh
        .nodes
        .iter()
        .map(|n| n.x[2])
        .fold(f64::NEG_INFINITY, f64::max);
    problem(
        tess,
        law,
        |t, b| {
            for (i, n) in t.mesh.nodes.iter().enumerate() {
                if n.x[2] < 1e-9 * h {
                    b.fix_node(i);
                } else if n.x[2] > h * (1.0 - 1e-9) {
                    b.constrain(DofConstraint::Fixed {
                        dof: 6 * i,
                        value: 0.0,
                    });
                    b.constrain(DofConstraint::Fixed {
                        dof: 6 * i + 1,
                        value: 0.0,
                    });
                    b.constrain(DofConstraint::Prescribed {
                        dof: 6 * i + 2,
                        value: 0.0,
                        pattern: 1.0,
                    });
                }
            }
        },
        |_| {},
    )
}

/// Geometry of the small notched beam: `cells` = [12, 2, 4] of a 60 × 10 × 20 mm block (h = 5 mm),
/// notch at x = 30 from the bottom to mid-depth, supports at x = 5 and 55 on the bottom face.
pub struct Beam {
    pub length: f64,
    pub thickness: f64,
    pub depth: f64,
    pub supports: [f64; 2],
    pub notch_depth: f64,
}

pub const BEAM: Beam = Beam {
    length: 60.0,
    thickness: 10.0,
    depth: 20.0,
    supports: [5.0, 55.0],
    notch_depth: 10.0,
};

/// The notched beam loaded by a rigid platen (master node at the top centre, bonded ties to the
/// top nodes with $|x-L/2|\le h$, i.e. three node lines: with a single line the platen's rotation
/// about y would have no stiffness) with the load $\lambda$ (N) downwards on the master's uz.
/// Supports: bottom nodes on the support lines, uz fixed; ux fixed on the left line, uy on both.
/// Returns the problem and the master's uz unknown (the load point).
pub fn notched_beam<L: FacetLaw>(seed: u64, law: L) -> (Problem<L>, usize) {
    let b = &BEAM;
    let mut tess = block_lattice([12, 2, 4], [b.length, b.thickness, b.depth], 0.15, seed).unwrap();
    let xn = 0.5 * b.length;
    let xs: Vec<[f64; 3]> = tess.mesh.nodes.iter().map(|n| n.x).collect();
    tess.retain_facets(|f| {
        let (xi, xj) = (xs[f.i as usize], xs[f.j as usize]);
        if (xi[0] < xn) == (xj[0] < xn) {
            return true;
        }
        let t = (xn - xi[0]) / (xj[0] - xi[0]);
        xi[2] + t * (xj[2] - xi[2]) >= b.notch_depth
    });
    let hx = b.length / 12.0;
    let xm = [xn, 0.5 * b.thickness, b.depth];
    // The only master gets index 0.
    let master = 0;
    let p = problem(
        tess,
        law,
        |t, bld| {
            assert_eq!(bld.add_master(), master);
            for (i, n) in t.mesh.nodes.iter().enumerate() {
                let x = n.x;
                if x[2] < 1e-9 {
                    for (k, &s) in b.supports.iter().enumerate() {
                        if (x[0] - s).abs() < 1e-9 {
                            bld.constrain(DofConstraint::Fixed {
                                dof: 6 * i + 2,
                                value: 0.0,
                            });
                            bld.constrain(DofConstraint::Fixed {
                                dof: 6 * i + 1,
                                value: 0.0,
                            });
                            if k == 0 {
                                bld.constrain(DofConstraint::Fixed {
                                    dof: 6 * i,
                                    value: 0.0,
                                });
                            }
                        }
                    }
                }
                if x[2] > b.depth - 1e-9 && (x[0] - xn).abs() <= hx + 1e-9 {
                    let r = [x[0] - xm[0], x[1] - xm[1], x[2] - xm[2]];
                    for c in 0..3 {
                        bld.constrain(DofConstraint::Tie {
                            dof: 6 * i + c,
                            master,
                            r,
                        });
                    }
                }
            }
        },
        // The load acts on the master unknown directly: q_r = -1 on its uz.
        |sys| {
            let mut qr = vec![0.0; sys.dofs.n_reduced()];
            qr[sys.dofs.n_free() + 6 * master + 2] = -1.0;
            sys.set_load_reduced(&qr).unwrap();
        },
    );
    let uz = p.sys.dofs.n_free() + 6 * master + 2;
    (p, uz)
}

/// A 4 × 4 × 4-cell block (20 mm) between a bottom support and a top platen. The top nodes are tied to
/// a master at the top-face centre, bonded (ux, uy, uz) or normal-only (uz; plus the centre node's
/// ux, uy and the edge-midpoint node (20, 10, 20)'s uy, which hold the master's in-plane translations
/// and its rotation about z — they follow the free lateral expansion about the pinned corner, so
/// they constrain nothing else); the master carries $\lambda$ downwards. Bottom: uz = 0 everywhere,
/// the corner at the origin pinned (ux = uy = 0), the corner at x = 20 guided (uy = 0). Returns the
/// problem and the index of the master's first unknown.
pub fn platen_block<L: FacetLaw>(law: L, bonded: bool) -> (Problem<L>, usize) {
    let (a, c) = (20.0, 10.0);
    let tess = block_lattice([4, 4, 4], [a; 3], 0.1, 2).unwrap();
    let xm = [c, c, a];
    let near = |x: f64, y: f64| (x - y).abs() < 1e-9;
    let p = problem(
        tess,
        law,
        |t, b| {
            let m = b.add_master();
            for (i, n) in t.mesh.nodes.iter().enumerate() {
                let x = n.x;
                if near(x[2], 0.0) {
                    b.constrain(DofConstraint::Fixed {
                        dof: 6 * i + 2,
                        value: 0.0,
                    });
                    if near(x[0], 0.0) && near(x[1], 0.0) {
                        b.constrain(DofConstraint::Fixed {
                            dof: 6 * i,
                            value: 0.0,
                        });
                        b.constrain(DofConstraint::Fixed {
                            dof: 6 * i + 1,
                            value: 0.0,
                        });
                    }
                    if near(x[0], a) && near(x[1], 0.0) {
                        b.constrain(DofConstraint::Fixed {
                            dof: 6 * i + 1,
                            value: 0.0,
                        });
                    }
                }
                if near(x[2], a) {
                    let r = [x[0] - xm[0], x[1] - xm[1], x[2] - xm[2]];
                    let cs: &[usize] = if bonded || (near(x[0], c) && near(x[1], c)) {
                        &[0, 1, 2]
                    } else if near(x[0], a) && near(x[1], c) {
                        &[1, 2]
                    } else {
                        &[2]
                    };
                    for &k in cs {
                        b.constrain(DofConstraint::Tie {
                            dof: 6 * i + k,
                            master: m,
                            r,
                        });
                    }
                }
            }
        },
        |sys| {
            let mut qr = vec![0.0; sys.dofs.n_reduced()];
            qr[sys.dofs.n_free() + 2] = -1.0;
            sys.set_load_reduced(&qr).unwrap();
        },
    );
    let m = p.sys.dofs.n_free();
    (p, m)
}
