//! Static solvers on LDPM lattices (the talk's law, element-level AD, faer sparse LU): tension to the
//! softening tail, an unloading–reloading cycle, a notched beam with brittle facets, the effective
//! reference load $\hat q$, and platens.

mod common;

use common::specimens::{Fracture, Problem, notched_beam, talk_law, tension_block};
use ldpm::material::{Elastic, FacetLaw};
use ldpm::solve::*;

/// Peak-region top displacement of the 25 mm block: $H\sigma_t/E_0$ = 25 · 2.62/57180 ≈ 1.15e-3 mm.
const U_PEAK: f64 = 25.0 * 2.62 / 57180.0;

fn driver(t: Termination) -> Driver {
    Driver::new(DriverOptions {
        termination: t,
        ..Default::default()
    })
}

#[test]
fn lattice_in_tension_reaches_5_percent_of_the_peak() {
    // 6 × 6 × 6 = 216 nodes, 750 tets, 9000 facets; pulled apart by the top grip (displacement
    // pattern), arc-length on λ = grip displacement with the collaborative rule.
    let mut p = tension_block([5, 5, 5], [25.0; 3], 11, talk_law(None));
    assert_eq!(p.sys.model.n_nodes(), 216);
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.15 * U_PEAK),
        max_ratio: 32.0,
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = driver(Termination {
        load_drop: Some(0.05),
        max_increments: 600,
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut rec]);
    eprintln!(
        "tension: {:?}, {} increments, {} iterations, {} cut-backs, {} retries, peak {:.1} N, {:.2} s",
        rep.stop,
        rep.increments,
        rep.iterations,
        rep.cutbacks,
        rep.retries,
        rep.peak_load,
        rep.wall
    );
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "stopped: {:?}",
        rep.stop
    );
    // Nominal peak stress of the order of the facet tensile strength: a lattice in uniaxial tension
    // fails when facets normal to the load reach σ_t; the inclined ones carry less, the clamped
    // faces add some lateral confinement — between 0.3 σ_t and 1.5 σ_t.
    let nominal = rep.peak_load / (25.0 * 25.0);
    assert!(
        nominal > 0.3 * 2.62 && nominal < 1.5 * 2.62,
        "peak stress {nominal} MPa"
    );
    // Post-peak the load falls while the grip keeps opening the crack (no snap-back at this size).
    let last = rec.records.last().unwrap();
    assert!(last.load < 0.05 * rep.peak_load && last.control > U_PEAK);
    // Facets switched to their limit paths on the way (the crack).
    assert!(rec.records.iter().map(|r| r.switched).sum::<usize>() > 0);
}

/// Displacement-controlled run through the targets, recording (λ, load) per increment.
fn dc_path(targets: &[f64], dl: f64) -> Vec<(f64, f64)> {
    let mut p = tension_block([5, 5, 5], [25.0; 3], 11, talk_law(None));
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut dc = DisplacementControl::new(DisplacementControlOptions {
        dlambda: dl,
        adaptive: false,
        ..Default::default()
    });
    let mut rec = Recorder::new();
    for &t in targets {
        st.size = dl.copysign(t - st.lambda);
        let rep = driver(Termination {
            target_control: Some(t),
            max_increments: 10_000,
            ..Default::default()
        })
        .run(&mut p, &mut dc, &mut st, &mut [&mut rec]);
        assert_eq!(
            rep.stop,
            StopReason::TargetReached,
            "to {t}: {:?}",
            rep.stop
        );
    }
    rec.records.iter().map(|r| (r.lambda, r.load)).collect()
}

/// Linear interpolation of a path segment with increasing λ.
fn interp(path: &[(f64, f64)], x: f64) -> f64 {
    let k = path
        .windows(2)
        .position(|w| w[0].0 <= x && x <= w[1].0)
        .unwrap();
    let ((x0, y0), (x1, y1)) = (path[k], path[k + 1]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[test]
fn lattice_unloading_reloading_returns_and_rejoins_the_envelope() {
    let dl = 0.1 * U_PEAK;
    let (reverse, back, end) = (3.0 * U_PEAK, 0.5 * U_PEAK, 5.0 * U_PEAK);
    let mono = dc_path(&[end], dl);
    let cyc = dc_path(&[reverse, back, end], dl);
    let peak = mono.iter().map(|p| p.1).fold(0.0, f64::max);
    let r = cyc.windows(2).position(|w| w[1].0 < w[0].0).unwrap();
    let b = r + cyc[r..].windows(2).position(|w| w[1].0 > w[0].0).unwrap();
    let (load_up, unload, reload) = (&cyc[..=r], &cyc[r..=b], &cyc[b..]);
    // Same steps as the monotonic run up to the reversal: identical path.
    for (a, m) in load_up.iter().zip(&mono) {
        assert_eq!(a, m);
    }
    assert!(cyc[r].1 < peak, "reversal must be on the softening branch");
    // Unloading: the load falls with the grip displacement.
    assert!(
        unload.windows(2).all(|w| w[1].1 < w[0].1),
        "load did not decrease on unloading"
    );
    // Reloading returns along the unloading branch: away from the reversal point (the top 20 % of
    // the reloading range, where facets re-enter their transition curves) the reloading load equals
    // the unloading load at the same displacement. Tolerance: residual tolerance 1e-4 of the force
    // scale on both branches, plus the interpolation between points 0.1 U_PEAK apart on a nearly
    // straight branch — 1 % of the peak.
    let mut unload_inc: Vec<(f64, f64)> = unload.to_vec();
    unload_inc.reverse();
    let top = cyc[r].0;
    let mut checked = 0;
    for &(x, y) in reload.iter().filter(|p| p.0 <= back + 0.8 * (top - back)) {
        let yu = interp(&unload_inc, x);
        assert!(
            (y - yu).abs() < 0.01 * peak,
            "reload ({x}, {y}) vs unload {yu}"
        );
        checked += 1;
    }
    assert!(checked >= 10);
    // Rejoins the envelope: beyond the reversal point (plus 0.5 U_PEAK to let the facets switch back
    // to their limit paths) the load is that of the monotonic run to within 2 % of the peak — the
    // path-switch out-of-balance and the transition curve make the paths differ slightly.
    let mut rejoined = 0;
    for &(x, y) in reload
        .iter()
        .filter(|p| p.0 > top + 0.5 * U_PEAK && p.0 < end)
    {
        let ym = interp(&mono, x);
        assert!((y - ym).abs() < 0.02 * peak, "({x}, {y}) vs envelope {ym}");
        rejoined += 1;
    }
    assert!(rejoined >= 5);
}

#[test]
fn notched_beam_with_brittle_facets_converges_through_the_peak() {
    // l_t = 2 E0 G_t / σ_t² = 2 mm < every element length: all facets are brittle (l_e ≥ l_t; the
    // law's snap-back guard steepens their softening to K_t = 2E/(1/χ - 1) ≈ 200 E). A facet then
    // fails in a sudden drop, and in this coarse lattice one facet carries a good part of the load,
    // so the beam snaps back at its peak.
    let params = ldpm::material::TalkParams::builtin("three_point_bending").unwrap();
    let g_t = params.sigma_t * params.sigma_t * 2.0 / (2.0 * params.e0);
    let (mut p, uz) = notched_beam(5, talk_law(Some(g_t)));
    let lt = 2.0 * params.e0 * g_t / (params.sigma_t * params.sigma_t);
    let facets = &p.sys.model.tess.facets;
    let brittle = facets.iter().filter(|f| f.length >= lt).count();
    assert_eq!(brittle, facets.len(), "l_t = {lt} mm");
    p.set_control(lattice::Control(vec![(
        lattice::ControlDof::Unknown(uz),
        -1.0,
    )]))
    .unwrap();
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(2.0),
        max_ratio: 4.0,
        ..Default::default()
    });
    let mut rec = Recorder::new();
    let rep = driver(Termination {
        load_drop: Some(0.7),
        max_increments: 400,
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut rec]);
    eprintln!(
        "brittle beam: {:?}, {} increments, {} iterations, {} cut-backs, {} retries, peak {:.1} N, {:.2} s",
        rep.stop,
        rep.increments,
        rep.iterations,
        rep.cutbacks,
        rep.retries,
        rep.peak_load,
        rep.wall
    );
    // Through the peak without an unrecovered failure, down to 70 % of the peak load.
    assert!(
        matches!(rep.stop, StopReason::LoadDropped { .. }),
        "stopped: {:?}",
        rep.stop
    );
    let r = &rec.records;
    let ipeak = r
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.load.total_cmp(&b.1.load))
        .unwrap()
        .0;
    assert!(
        ipeak >= 3,
        "the peak must be preceded by converged increments"
    );
    assert!(
        r[ipeak..].iter().any(|x| x.switched > 0),
        "no facet broke at the peak"
    );
    // No increment heals: the released energy ½(P_c Δv − ΔP v_c) is never negative beyond the
    // 1e-3 tolerance of the reversal check.
    for w in r.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let g = 0.5 * (a.load * (b.control - a.control) - (b.load - a.load) * a.control);
        assert!(
            g >= -1e-3 * 0.5 * (a.load * a.control).abs(),
            "healing increment {}",
            b.increment
        );
    }
}

#[test]
fn reference_load_is_the_derivative_of_the_residual_in_lambda() {
    // q̂ = -∂R/∂λ from the directional derivative K û, against central differences of R in λ at a
    // state in the elastic range of the law (R linear in λ there, so the differences are exact up to
    // rounding: 1e-7 relative to |q̂|).
    let mut p = tension_block([3, 3, 3], [15.0; 3], 3, talk_law(None));
    let n = p.n_unknowns();
    // Grip displacement 5e-5 mm over 15 mm and a ±5e-7 mm field: strains ~1e-5, far below the
    // start of the transition curve at 0.9 ε_0 = 4.1e-5.
    let u: Vec<f64> = (0..n)
        .map(|i| 1e-6 * ((i * 7919 % 13) as f64 / 13.0 - 0.5))
        .collect();
    let lambda = 5e-5;
    p.assemble(&u, lambda).unwrap();
    let qhat = p.reference_load().to_vec();
    let h = 1e-6;
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    p.residual_into(&u, lambda + h, &mut rp).unwrap();
    p.residual_into(&u, lambda - h, &mut rm).unwrap();
    let norm = qhat.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm > 0.0);
    let err = qhat
        .iter()
        .zip(rp.iter().zip(&rm))
        .map(|(q, (a, b))| (q + (a - b) / (2.0 * h)).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err < 1e-7 * norm, "|q̂ + dR/dλ| = {err}, |q̂| = {norm}");
}

#[test]
fn lattice_cut_back_restores_histories_bit_for_bit() {
    // A deliberately coarse first step and a 3-iteration cap make attempts fail on the lattice; each
    // failure must leave the committed histories and the solver state exactly as they were.
    struct Check(
        Option<(SolverState, Vec<<Fracture as FacetLaw>::History>)>,
        usize,
    );
    impl Observer<Problem<Fracture>> for Check {
        fn on_attempt_start(&mut self, s: &SolverState, p: &Problem<Fracture>) {
            self.0 = Some((s.clone(), p.histories().to_vec()));
        }
        fn on_attempt_failed(
            &mut self,
            _f: &AttemptFailure,
            s: &SolverState,
            p: &Problem<Fracture>,
        ) {
            let (st, h) = self.0.as_ref().unwrap();
            assert!(s == st);
            assert!(p.histories() == h.as_slice());
            self.1 += 1;
        }
        fn on_increment(&mut self, _r: &IncrementRecord, _s: &SolverState, _p: &Problem<Fracture>) {
        }
    }
    let mut p = tension_block([3, 3, 3], [15.0; 3], 3, talk_law(None));
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(1.5 * 15.0 * 2.62 / 57180.0),
        path_switch: PathSwitch::B { max_passes: 3 },
        convergence: Convergence {
            max_iterations: 3,
            ..Default::default()
        },
        ..Default::default()
    });
    let mut chk = Check(None, 0);
    let rep = driver(Termination {
        max_increments: 15,
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut [&mut chk]);
    assert!(chk.1 > 0, "no failed attempt: {:?}", rep.stop);
    assert_eq!(chk.1, rep.failed_attempts);
}

#[test]
fn platens_bonded_and_normal_only() {
    use common::specimens::platen_block;
    // Elastic 20 mm block compressed by a top platen (force λ = 1000 N downwards on the master), bottom
    // on rollers (uz = 0) with one pinned corner and one guided corner (see `platen_block`).
    let law = Elastic::new(57180.0, 0.25).unwrap();
    for bonded in [true, false] {
        let (mut p, m) = platen_block(law, bonded);
        let mut st = SolverState::initial(&mut p).unwrap();
        let mut dc = DisplacementControl::new(DisplacementControlOptions {
            dlambda: 1000.0,
            ..Default::default()
        });
        let mut rec = Recorder::new();
        let rep = driver(Termination {
            max_increments: 1,
            ..Default::default()
        })
        .run(&mut p, &mut dc, &mut st, &mut [&mut rec]);
        assert_eq!(rep.stop, StopReason::MaxIncrements, "{:?}", rep.stop);
        let u = p.full_displacements().to_vec();
        let f = p.full_forces();
        let nodes = &p.sys.model.tess.mesh.nodes;
        let um: Vec<f64> = (0..6).map(|c| st.u[m + c]).collect();
        let xm = [10.0, 10.0, 20.0];
        let mut lateral: f64 = 0.0;
        let mut bottom_rz = 0.0;
        for (i, n) in nodes.iter().enumerate() {
            let r = [n.x[0] - xm[0], n.x[1] - xm[1], n.x[2] - xm[2]];
            if n.x[2] > 20.0 - 1e-9 {
                // θ × r of the master.
                let tr = [
                    um[4] * r[2] - um[5] * r[1],
                    um[5] * r[0] - um[3] * r[2],
                    um[3] * r[1] - um[4] * r[0],
                ];
                let tied: &[usize] = if bonded { &[0, 1, 2] } else { &[2] };
                for &c in tied {
                    assert!(
                        (u[6 * i + c] - (um[c] + tr[c])).abs() < 1e-12,
                        "tie node {i} c {c}"
                    );
                }
                lateral = lateral.max((u[6 * i] - um[0] - tr[0]).abs());
            }
            if n.x[2] < 1e-9 {
                bottom_rz += f[6 * i + 2];
            }
        }
        // Equilibrium: T^T f_int = λq puts Σ f_int,z = -1000 N on the top nodes; internal forces sum
        // to zero, so the supports carry +1000 N (residual tolerance 1e-4 of the force scale).
        assert!(
            (bottom_rz - 1000.0).abs() < 0.2,
            "bottom reaction {bottom_rz}"
        );
        let uz_top = -um[2];
        assert!(uz_top > 0.0);
        if bonded {
            assert!(lateral < 1e-12);
        } else {
            // Normal-only ties let the top face expand (Poisson effect of the lattice).
            assert!(
                lateral > 1e-3 * uz_top,
                "lateral {lateral} vs axial {uz_top}"
            );
        }
    }
}
/// Evidence for the arc-length default (path switch option B, see `solve::arc_length`): the same
/// tension run with option A stops after all cut-backs once ~1600 facets switch past the peak.
/// Run with `cargo test --release --test solve_lattice -- --ignored` (about 10 s).
#[test]
#[ignore = "evidence for the option-B default, run by .ci/run with --ignored"]
fn option_a_stops_where_option_b_goes_on() {
    let mut p = tension_block([5, 5, 5], [25.0; 3], 11, talk_law(None));
    let mut st = SolverState::initial(&mut p).unwrap();
    let mut al = ArcLength::new(ArcLengthOptions {
        initial: InitialStep::LoadFactor(0.15 * U_PEAK),
        max_ratio: 32.0,
        path_switch: PathSwitch::A,
        ..Default::default()
    });
    let rep = driver(Termination {
        load_drop: Some(0.05),
        max_increments: 600,
        ..Default::default()
    })
    .run(&mut p, &mut al, &mut st, &mut []);
    assert!(rep.error().is_some(), "option A went on: {:?}", rep.stop);
    assert!(rep.peak_load > 0.0 && rep.last.load > 0.5 * rep.peak_load);
}

#[test]
fn weights_scale_rotations_and_dense_lu_reports_the_determinant_sign() {
    use ldpm::assembly::{DofMapBuilder, System};
    use ldpm::jacobian::ElementAd;
    use ldpm::linalg::DenseLu;
    use ldpm::model::Model;
    use ldpm::solve::lattice::LatticeProblem;
    // Small elastic block, bottom clamped: W = 1 on translations, l̄² on rotations (spec §5.3).
    let tess = ldpm::lattice::block_lattice([2, 2, 2], [10.0; 3], 0.1, 1).unwrap();
    let lbar = tess.facets.iter().map(|f| f.length).sum::<f64>() / tess.n_facets() as f64;
    let model = Model::new(tess, Elastic::new(30000.0, 0.25).unwrap()).unwrap();
    let mut b = DofMapBuilder::new(model.n_dofs());
    for (i, n) in model.tess.mesh.nodes.iter().enumerate() {
        if n.x[2] < 1e-9 {
            b.fix_node(i);
        }
    }
    let sys = System::new(model, b.build().unwrap()).unwrap();
    let mut p = LatticeProblem::new(sys, ElementAd::default(), DenseLu::new()).unwrap();
    for r in 0..p.n_unknowns() {
        let d = p.sys.dofs.full_of_reduced(r).unwrap();
        let expect = if d % 6 < 3 { 1.0 } else { lbar * lbar };
        assert!((p.weights()[r] - expect).abs() < 1e-12 * expect);
    }
    // The elastic tangent of a supported lattice is positive definite: det > 0. (Row pivoting may
    // still produce negative pivots u_kk — LU does not preserve inertia — so only the sign counts.)
    let u = vec![0.0; p.n_unknowns()];
    p.assemble(&u, 0.0).unwrap();
    p.factorize().unwrap();
    let d = p.determinant_sign().unwrap();
    assert_eq!(d.sign, 1);
    assert!(d.negative_pivots.is_some());
    // The sparse solver reports the same sign when it keeps its factors (simplicial faer LU), so the
    // determinant rule is available on lattices of any size; the supernodal variant reports none.
    use ldpm::linalg::{FaerLu, FaerLuOptions, LuKind};
    let sys = p.sys;
    let mut q = LatticeProblem::new(
        sys,
        ElementAd::default(),
        FaerLu::new(FaerLuOptions {
            kind: LuKind::Simplicial,
            ..Default::default()
        }),
    )
    .unwrap();
    q.assemble(&u, 0.0).unwrap();
    q.factorize().unwrap();
    assert_eq!(q.determinant_sign().map(|d| d.sign), Some(1));
}
