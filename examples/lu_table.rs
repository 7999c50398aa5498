//! The sparse-LU table of the paper (spec §6.6): for cubes of about 1k, 4k, 10k (and 50k) nodes, for
//! each ordering (COLAMD, AMD, nested dissection) and LU (faer's supernodal LU with partial pivoting,
//! the multifrontal LU on the symmetric structure) with 1 and 2 threads: fill nnz(L+U)/nnz(A), flops,
//! numeric time, GFLOP/s and that rate as a share of the machine's dense GEMM rate (one 2000×2000
//! faer matmul, same thread count). Then the cost of one static Newton iteration (residual,
//! element-AD law-mode Jacobian, nested-dissection multifrontal factorization, one solve) per size
//! and the fitted exponent $p$ of cost $\propto N^p$ (least squares on $\log$ cost against $\log N$).
//!
//! Meshes: the shipped scene `unconfined_compression_cube` (d0 = 4, da = 8 mm, bonded platens)
//! through the composition root (`Setup::new`, so the DOF map is the run's: bottom platen fixed, top
//! platen prescribed) with the override `specimen.size = [S, S, S]`. State: the seeded random field
//! of `ldpm::jacobian::state::scaled_state` scaled so that the largest facet is at 3× its elastic
//! limit, virgin histories: a damaged, non-symmetric tangent.
//!
//! Flops and fill: exact for the multifrontal LU (its supernode sizes, amalgamation zeros
//! included); for faer's supernodal LU, whose factors are private, the George–Ng bound from the
//! Cholesky column counts of $Q^\top A^\top AQ$ (marked `≤`; its GFLOP/s is then an upper bound too).
//!
//! Above `--numeric-max NODES` (default 20,000) a size gets the size estimate of `ldpm::limits` and
//! the symmetric-structure counts of the nested-dissection and AMD orderings only (no numeric
//! factorization): the table then says what a factorization would need.
//!
//! Run: `cargo run --release --example lu_table [-- SIDE_MM... --reps R --numeric-max N
//! --out DIR --skip-slow --mtx DIR]`; default sides 60 100 150 (1,220 / 4,365 / 12,533 nodes), 250
//! gives 49,991. Writes `DIR/lu_table.csv`, `DIR/lu_table.md` and `DIR/increment_cost.csv`
//! (default `paper/results/linear`); `--mtx DIR` also writes each tangent as `DIR/cube_NODES.mtx`
//! for `paper/tools/lu_orderings_compare.py`. Times are the minimum over `--reps` factorizations (default
//! 3); `--skip-slow` leaves out faer's supernodal LU under AMD and nested dissection above 2k nodes
//! (the slow ablation arm: 23 s of CPU for one factorization of the 4k-node tangent under AMD, 38×
//! the nested-dissection multifrontal LU) and every COLAMD row
//! above 5k nodes, and above 20k nodes factorizes the nested-dissection multifrontal LU alone
//! (AMD's factors would need twice the memory; it gets the symmetric-structure counts). Times on one thread are the CPU time of the factorizing thread (robust to other
//! processes on a shared machine), on two threads wall time (noisy when the cores are shared); the
//! GEMM rate is measured the same way, so "% of GEMM" compares like with like.

use ldpm::assembly::{Residual, System};
use ldpm::jacobian::state::scaled_state;
use ldpm::jacobian::{ElementAd, ElementMode, JacobianBackend};
use ldpm::limits::SizeEstimate;
use ldpm::linalg::ordering::{dof_ordering, symmetric_counts};
use ldpm::linalg::{FaerLu, FaerLuOptions, LinearSolver, LuKind, LuOrdering, write_matrix_market};
use ldpm::material::{FacetLaw, LawVisitor};
use ldpm::model::Model;
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::fmt::Write as _;
use std::time::Instant;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

struct Opts {
    sides: Vec<f64>,
    reps: usize,
    numeric_max: usize,
    out: std::path::PathBuf,
    skip_slow: bool,
    mtx: Option<std::path::PathBuf>,
}

fn parse() -> Res<Opts> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut o = Opts {
        sides: Vec::new(),
        reps: 3,
        numeric_max: 20_000,
        out: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("paper/results/linear"),
        skip_slow: false,
        mtx: None,
    };
    let mut i = 0;
    while i < args.len() {
        let val = |i: usize| args.get(i + 1).ok_or(format!("{} needs a value", args[i]));
        match args[i].as_str() {
            "--reps" => {
                o.reps = val(i)?.parse()?;
                i += 1;
            }
            "--numeric-max" => {
                o.numeric_max = val(i)?.parse()?;
                i += 1;
            }
            "--out" => {
                o.out = val(i)?.into();
                i += 1;
            }
            "--skip-slow" => o.skip_slow = true,
            "--mtx" => {
                o.mtx = Some(val(i)?.into());
                i += 1;
            }
            s => o.sides.push(s.parse()?),
        }
        i += 1;
    }
    if o.sides.is_empty() {
        o.sides = vec![60.0, 100.0, 150.0];
    }
    if o.reps == 0 {
        return Err("--reps must be >= 1".into());
    }
    Ok(o)
}

/// Dense GEMM rate of faer (2000×2000, best of 3), GFLOP/s: CPU time on 1 thread, wall time on more.
fn gemm_gflops(threads: usize) -> f64 {
    use faer::{Accum, Mat};
    let n = 2000;
    let a = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let b = Mat::<f64>::from_fn(n, n, |i, j| ((i * 11 + j * 3) % 19) as f64 - 9.0);
    let mut c = Mat::<f64>::zeros(n, n);
    let (wall, cpu) = best_of(3, || {
        faer::linalg::matmul::matmul(
            c.as_mut(),
            Accum::Replace,
            a.as_ref(),
            b.as_ref(),
            1.0,
            par(threads),
        );
        Ok(())
    })
    .unwrap_or((f64::NAN, f64::NAN));
    // one thread: its CPU time (robust to other processes); more threads: wall time
    let t = if threads == 1 && cpu.is_finite() {
        cpu
    } else {
        wall
    };
    2.0 * (n as f64).powi(3) / t / 1e9
}

fn par(threads: usize) -> faer::Par {
    if threads <= 1 {
        faer::Par::Seq
    } else {
        faer::Par::rayon(threads)
    }
}

fn setup(side: f64) -> Res<Setup> {
    let name = "unconfined_compression_cube";
    let text = ldpm::scene::builtin::get(name).ok_or("built-in scene")?;
    let set = vec![format!("specimen.size=[{side:.1},{side:.1},{side:.1}]")];
    let scene = Scene::parse_with(text, name, &set)?;
    Ok(Setup::new(scene, name)?)
}

/// One row of the LU table.
struct Row {
    nodes: usize,
    dofs: usize,
    nnz: usize,
    ordering: &'static str,
    lu: &'static str,
    threads: usize,
    exact: bool,
    fill: f64,
    flops: f64,
    symbolic_s: f64,
    numeric_s: f64,
    gemm: f64,
}

/// Cost of one Newton iteration at one size (seconds, 1 thread).
struct Cost {
    nodes: usize,
    dofs: usize,
    residual: f64,
    jacobian: f64,
    factorize: f64,
    solve: f64,
}

struct Measure<'a> {
    setup: &'a Setup,
    opts: &'a Opts,
    gemm: [f64; 2],
    rows: &'a mut Vec<Row>,
    costs: &'a mut Vec<Cost>,
}

/// CPU time of the calling thread, seconds (Linux `/proc/thread-self/schedstat`, first field: ns
/// on a CPU), NaN where unavailable. On a shared machine this is the honest figure of
/// single-threaded work; wall time also counts the time other processes hold the core.
fn thread_cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| 1e-9 * ns)
}

/// Minimum wall time and minimum calling-thread CPU time of `reps` runs of `f`, seconds.
fn best_of<F: FnMut() -> Res<()>>(reps: usize, mut f: F) -> Res<(f64, f64)> {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..reps {
        let (t, c) = (Instant::now(), thread_cpu());
        f()?;
        wall = wall.min(t.elapsed().as_secs_f64());
        cpu = cpu.min(thread_cpu() - c);
    }
    Ok((wall, cpu))
}

impl LawVisitor for Measure<'_> {
    type Output = Res<()>;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> Res<()> {
        let model = Model::new(self.setup.tess.clone(), law)?;
        let sys = System::new(model, self.setup.dofs.clone())?;
        let nodes = sys.model.tess.n_nodes();
        let u = scaled_state(&sys, 1, 3.0);
        let hist = sys.model.initial_history();
        let p = sys.pattern().clone();
        let (n, nnz) = (p.n(), p.nnz());
        println!("\n### {nodes} nodes: {n} unknowns, {nnz} nonzeros");
        // one Newton iteration's phases (1 thread)
        let el = ElementAd {
            mode: ElementMode::Law,
        };
        let mut prep = el.prepare(&sys)?;
        let mut v = vec![0.0; nnz];
        let jacobian = best_of(self.opts.reps, || {
            el.jacobian_into(&mut prep, &sys, &u, 0.0, &hist, &mut v)?;
            Ok(())
        })?
        .1;
        if let Some(dir) = &self.opts.mtx {
            std::fs::create_dir_all(dir)?;
            let f = dir.join(format!("cube_{nodes}.mtx"));
            write_matrix_market(
                &f,
                &p,
                &v,
                "LDPM tangent (unconfined_compression_cube, S = 3)",
            )?;
            println!("written {}", f.display());
        }
        let mut scratch = sys.scratch::<f64>();
        let mut r = vec![0.0; n];
        let residual = best_of(self.opts.reps, || {
            sys.residual_into(&u, 0.0, &hist, &mut scratch, &mut r);
            Ok(())
        })?
        .1;
        let numeric = nodes <= self.opts.numeric_max;
        // Above 20k nodes `--skip-slow` factorizes the nested-dissection multifrontal LU alone:
        // AMD's factors are about twice as large (16 GB at 50k nodes), so AMD gets its counts.
        let largest = self.opts.skip_slow && nodes > 20_000;
        let counted: &[(&str, LuOrdering)] = if !numeric {
            &[
                ("amd", LuOrdering::Amd),
                ("nested_dissection", LuOrdering::NestedDissection),
            ]
        } else if largest {
            &[("amd", LuOrdering::Amd)]
        } else {
            &[]
        };
        for &(name, ord) in counted {
            let t = Instant::now();
            let fwd =
                dof_ordering(ord, n, p.col_ptr(), p.row_idx())?.ok_or("a symmetric ordering")?;
            let c = symmetric_counts(n, p.col_ptr(), p.row_idx(), &fwd);
            let t_sym = t.elapsed().as_secs_f64();
            println!(
                "{name}: symmetric-structure fill {:.2}, flops {:.3e}, factor {:.2} GB (values and \
                 row indices), ordering + counts {t_sym:.1} s; not factorized (above --numeric-max, \
                 or AMD above 20k nodes with --skip-slow)",
                c.nnz_lu / nnz as f64,
                c.flops,
                c.nnz_lu * 16.0 / 1e9
            );
            self.rows.push(Row {
                nodes,
                dofs: n,
                nnz,
                ordering: name,
                lu: "symmetric counts (not run)",
                threads: 0,
                exact: false,
                fill: c.nnz_lu / nnz as f64,
                flops: c.flops,
                symbolic_s: t_sym,
                numeric_s: f64::NAN,
                gemm: f64::NAN,
            });
        }
        if !numeric {
            self.costs.push(Cost {
                nodes,
                dofs: n,
                residual,
                jacobian,
                factorize: f64::NAN,
                solve: f64::NAN,
            });
            return Ok(());
        }
        let slow = self.opts.skip_slow && nodes > 2_000;
        let slowest = self.opts.skip_slow && nodes > 5_000;
        let mut configs = Vec::new();
        if !slowest {
            configs.push((
                "colamd",
                LuOrdering::Colamd,
                "faer_supernodal",
                LuKind::Auto,
            ));
            configs.push((
                "colamd",
                LuOrdering::Colamd,
                "multifrontal",
                LuKind::Multifrontal,
            ));
        }
        if !slow {
            configs.push((
                "amd",
                LuOrdering::Amd,
                "faer_supernodal",
                LuKind::Supernodal,
            ));
        }
        if !largest {
            configs.push(("amd", LuOrdering::Amd, "multifrontal", LuKind::Multifrontal));
        }
        if !slow {
            configs.push((
                "nested_dissection",
                LuOrdering::NestedDissection,
                "faer_supernodal",
                LuKind::Supernodal,
            ));
        }
        configs.push((
            "nested_dissection",
            LuOrdering::NestedDissection,
            "multifrontal",
            LuKind::Multifrontal,
        ));
        let (mut factorize, mut solve) = (f64::NAN, f64::NAN);
        for (oname, ordering, lname, kind) in configs {
            for threads in [1usize, 2] {
                let mut lu = FaerLu::new(FaerLuOptions {
                    ordering,
                    kind,
                    threads,
                    check_singular: false,
                    fallback: None,
                    ..Default::default()
                });
                let t = Instant::now();
                lu.analyze(&p)?;
                let symbolic_s = t.elapsed().as_secs_f64();
                let (c, exact) = match lu.multifrontal_counts() {
                    Some(c) => (c, true),
                    None => (lu.factor_bound().ok_or("no factor bound")?, false),
                };
                let (wall, cpu) = best_of(self.opts.reps, || Ok(lu.factorize(&v)?))?;
                // one thread: CPU time of this thread; two: wall time
                let numeric_s = if threads == 1 && cpu.is_finite() {
                    cpu
                } else {
                    wall
                };
                if kind == LuKind::Multifrontal
                    && ordering == LuOrdering::NestedDissection
                    && threads == 1
                {
                    factorize = numeric_s;
                    let mut x = r.clone();
                    solve = best_of(self.opts.reps, || {
                        x.copy_from_slice(&r);
                        Ok(lu.solve_in_place(&mut x)?)
                    })?
                    .1;
                }
                let row = Row {
                    nodes,
                    dofs: n,
                    nnz,
                    ordering: oname,
                    lu: lname,
                    threads,
                    exact,
                    fill: c.nnz_lu / nnz as f64,
                    flops: c.flops,
                    symbolic_s,
                    numeric_s,
                    gemm: self.gemm[threads - 1],
                };
                println!("{}", md_row(&row));
                self.rows.push(row);
            }
        }
        self.costs.push(Cost {
            nodes,
            dofs: n,
            residual,
            jacobian,
            factorize,
            solve,
        });
        Ok(())
    }
}

fn md_row(r: &Row) -> String {
    let mark = if r.exact { "" } else { "≤ " };
    if r.numeric_s.is_nan() {
        return format!(
            "| {} | {} | {} | {} | – | {:.2} | {:.3e} | {:.2} | – | – | – |",
            r.nodes, r.dofs, r.ordering, r.lu, r.fill, r.flops, r.symbolic_s
        );
    }
    let gf = r.flops / r.numeric_s / 1e9;
    format!(
        "| {} | {} | {} | {} | {} | {mark}{:.2} | {mark}{:.3e} | {:.2} | {:.3} | {mark}{gf:.2} | {mark}{:.0} % |",
        r.nodes,
        r.dofs,
        r.ordering,
        r.lu,
        r.threads,
        r.fill,
        r.flops,
        r.symbolic_s,
        r.numeric_s,
        100.0 * gf / r.gemm
    )
    .replace("| – | ", "| ")
}

/// Least-squares slope of log y against log x.
fn fit_exponent(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn main() -> Res<()> {
    let o = parse()?;
    let gemm = [gemm_gflops(1), gemm_gflops(2)];
    println!(
        "dense GEMM (faer matmul, 2000×2000): {:.1} GFLOP/s on 1 thread, {:.1} GFLOP/s on 2 threads",
        gemm[0], gemm[1]
    );
    let (mut rows, mut costs) = (Vec::new(), Vec::new());
    for &side in &o.sides {
        let t = Instant::now();
        let s = setup(side)?;
        let est = SizeEstimate::of_nodes(s.mesh.nodes as f64, 0.0, true);
        println!(
            "\ncube {side} mm: {} nodes, {} tets, {} facets, {} unknowns (mesh {:.1} s); size \
             estimate for a static run of this many nodes: {:.2} GB",
            s.mesh.nodes,
            s.mesh.tets,
            s.mesh.facets,
            s.dofs.n_reduced(),
            t.elapsed().as_secs_f64(),
            est.memory_gb()
        );
        println!(
            "| nodes | DOFs | ordering | LU | threads | nnz(L+U)/nnz(A) | flops | symbolic s | numeric s | GFLOP/s | % of GEMM |"
        );
        s.law.visit(Measure {
            setup: &s,
            opts: &o,
            gemm,
            rows: &mut rows,
            costs: &mut costs,
        })??;
        write_tables(&o, gemm, &rows, &costs)?;
    }
    Ok(())
}

/// Writes the tables of the sizes measured so far (after every size: a long run keeps its rows).
fn write_tables(o: &Opts, gemm: [f64; 2], rows: &[Row], costs: &[Cost]) -> Res<()> {
    std::fs::create_dir_all(&o.out)?;
    let mut csv = String::from(
        "nodes,dofs,nnz,ordering,lu,threads,counts,fill,flops,symbolic_s,numeric_s,gflops,gemm_gflops\n",
    );
    let mut md = format!(
        "Sparse LU on damaged tangents of `unconfined_compression_cube` with `specimen.size` \
         overrides (`cargo run --release --example lu_table`). Dense GEMM (faer matmul 2000×2000): \
         {:.1} GFLOP/s on 1 thread, {:.1} on 2. `≤`: George–Ng bound (faer's factors are private). \
         Times: minimum of {} factorizations; 1 thread: CPU time of the thread, 2 threads: wall time on a shared machine.\n\n\
         | nodes | DOFs | ordering | LU | threads | nnz(L+U)/nnz(A) | flops | symbolic s | numeric s | GFLOP/s | % of GEMM |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        gemm[0], gemm[1], o.reps
    );
    for r in rows {
        let gf = r.flops / r.numeric_s / 1e9;
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{:.4},{:.4e},{:.4},{:.5},{:.3},{:.2}",
            r.nodes,
            r.dofs,
            r.nnz,
            r.ordering,
            r.lu,
            r.threads,
            if r.exact { "exact" } else { "bound" },
            r.fill,
            r.flops,
            r.symbolic_s,
            r.numeric_s,
            gf,
            r.gemm
        )?;
        writeln!(md, "{}", md_row(r))?;
    }
    let mut cost_csv =
        String::from("nodes,dofs,residual_s,jacobian_s,factorize_s,solve_s,iteration_s\n");
    writeln!(
        md,
        "\nOne Newton iteration, 1 thread (residual, law-mode element-AD Jacobian, nested-dissection \
         multifrontal factorization, one solve), seconds:\n\n\
         | nodes | DOFs | residual | Jacobian | factorization | solve | iteration |\n|---|---|---|---|---|---|---|"
    )?;
    for c in costs {
        let it = c.residual + c.jacobian + c.factorize + c.solve;
        writeln!(
            cost_csv,
            "{},{},{:.5},{:.5},{:.5},{:.5},{:.5}",
            c.nodes, c.dofs, c.residual, c.jacobian, c.factorize, c.solve, it
        )?;
        writeln!(
            md,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
            c.nodes, c.dofs, c.residual, c.jacobian, c.factorize, c.solve, it
        )?;
    }
    let run: Vec<&Cost> = costs.iter().filter(|c| c.factorize.is_finite()).collect();
    if run.len() >= 2 {
        let x: Vec<f64> = run.iter().map(|c| c.nodes as f64).collect();
        let y = |f: &dyn Fn(&Cost) -> f64| run.iter().map(|c| f(c)).collect::<Vec<f64>>();
        let p_it = fit_exponent(&x, &y(&|c| c.residual + c.jacobian + c.factorize + c.solve));
        let p_f = fit_exponent(&x, &y(&|c| c.factorize));
        let p_r = fit_exponent(&x, &y(&|c| c.residual + c.jacobian));
        let line = format!(
            "\nFitted exponent p of cost ∝ N^p from {} to {} nodes: iteration {p_it:.2}, \
             factorization {p_f:.2}, residual + Jacobian {p_r:.2}.",
            run[0].nodes,
            run[run.len() - 1].nodes
        );
        println!("{line}");
        writeln!(md, "{line}")?;
    }
    std::fs::write(o.out.join("lu_table.csv"), csv)?;
    std::fs::write(o.out.join("lu_table.md"), md)?;
    std::fs::write(o.out.join("increment_cost.csv"), cost_csv)?;
    println!("written {}", o.out.join("lu_table.{csv,md}").display());
    Ok(())
}
