//! `ldpm jacobian SCENE --backend NAME --out DIR [--order ...] [--scale S] [--solve]`: evaluates the
//! tangent of a scene's specimen at a reproducible state with one backend and writes
//! `jacobian.mtx` (Matrix Market, coordinate real general, free DOFs), `coloring.csv`
//! (`column,color`) and `jacobian.json` (counts, timings, difference to element AD, LU figures).
//!
//! State: the seeded random nodal field scaled so that the largest facet ratio ε/ε₀ is `--scale`
//! (default 3; see `ldpm::jacobian::state`), virgin histories. Free DOFs: all but those of the
//! nodes on the specimen's bottom face (minimum z), which are fixed so the tangent is non-singular.
//!
//! The files are staged and moved into `--out` at the end (a failing command leaves no output); bad
//! options, scenes and `--set` overrides exit with 2.

use crate::InputError;
use anyhow::Context;
use clap::ValueEnum;
use ldpm::assembly::{Residual, System};
use ldpm::boundary::{bottom_face_nodes, fixed_nodes_map};
use ldpm::jacobian::state::{effective_strain, elastic_limit_along, scaled_state};
use ldpm::jacobian::{
    ColoredAd, ColoringOptions, ElementAd, ElementMode, EvalCounts, FiniteDiff, ForwardAd,
    JacobianBackend, Order, Scheme, color_columns, max_rel_diff,
};
use ldpm::linalg::{FaerLu, FaerLuOptions, LinearSolver, relative_residual, write_matrix_market};
use ldpm::material::{FacetLaw, LawVisitor};
use ldpm::model::Model;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum Backend {
    /// Forward finite differences, one residual per column (spec §6.1).
    Fd,
    /// Plain forward AD, `--chunk` columns per pass (spec §6.2).
    Ad,
    /// Colored forward AD, `--chunk` colors per pass (spec §6.4).
    ColoredAd,
    /// Element-level AD (spec §6.5), `--element-mode tet|law`.
    ElementAd,
}

impl Backend {
    fn name(self) -> &'static str {
        match self {
            Backend::Fd => "fd",
            Backend::Ad => "ad",
            Backend::ColoredAd => "colored_ad",
            Backend::ElementAd => "element_ad",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// 24-direction AD of the tet kernel.
    Tet,
    /// Law-level tangent (3 or 4 directions per facet, kinematics linear).
    Law,
}

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML) with [specimen], [particles] and [material].
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set particles.d0=6` (repeatable; validated like the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Jacobian backend.
    #[arg(long, value_enum)]
    pub backend: Backend,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Greedy coloring order: largest_first | natural | smallest_last | incidence_degree | dsatur.
    #[arg(long, default_value = "largest_first")]
    pub order: String,
    /// Colored graph: columns (column intersection graph) | blocks (node groups, ×6) | multi.
    #[arg(long, default_value = "columns")]
    pub scheme: String,
    /// Iterated-greedy recoloring passes after the greedy coloring.
    #[arg(long, default_value_t = 0)]
    pub recolor: usize,
    /// Tabu-search iterations to remove colors (columns/blocks schemes).
    #[arg(long, default_value_t = 0)]
    pub tabu: usize,
    /// Largest facet effective strain as a multiple of its elastic limit.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub scale: f64,
    /// Also factorize (faer sparse LU) and solve one system with the tangent.
    #[arg(long)]
    pub solve: bool,
    /// Dual directions per pass for `ad` and `colored_ad`: 1, 8 or 16 (16 measured fastest with
    /// the talk's law).
    #[arg(long, default_value_t = 16)]
    pub chunk: usize,
    /// Element kernel of `element_ad`.
    #[arg(long, value_enum, default_value_t = Mode::Tet)]
    pub element_mode: Mode,
    /// Seed of the random state (default: the scene's seed).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Everything the command reports, before JSON.
#[derive(Default)]
pub struct Report {
    fields: serde_json::Map<String, serde_json::Value>,
}

impl Report {
    fn set(&mut self, k: &str, v: impl Into<serde_json::Value>) {
        self.fields.insert(k.into(), v.into());
    }
}

fn coloring_options(a: &Args) -> anyhow::Result<ColoringOptions> {
    let order = Order::parse(&a.order).ok_or_else(|| {
        InputError(format!(
            "--order {}: expected one of {}",
            a.order,
            Order::ALL.map(Order::name).join(", ")
        ))
    })?;
    let scheme = Scheme::parse(&a.scheme).ok_or_else(|| {
        InputError(format!(
            "--scheme {}: expected one of {}",
            a.scheme,
            Scheme::ALL.map(Scheme::name).join(", ")
        ))
    })?;
    Ok(ColoringOptions {
        scheme,
        order,
        recolor_passes: a.recolor,
        tabu_iterations: a.tabu,
    })
}

/// One evaluated Jacobian: (values, counts, prepare seconds, seconds, prepared state).
type Evaluated<P> = (Vec<f64>, EvalCounts, f64, f64, P);

/// Runs `backend` once (after `prepare`).
fn evaluate<R: Residual, B: JacobianBackend<R>>(
    b: &B,
    sys: &R,
    u: &[f64],
    hist: &[R::History],
) -> anyhow::Result<Evaluated<B::Prepared>> {
    let t = Instant::now();
    let mut prep = b.prepare(sys)?;
    let t_prep = t.elapsed().as_secs_f64();
    let mut v = vec![0.0; sys.pattern().nnz()];
    let t = Instant::now();
    let c = b.jacobian_into(&mut prep, sys, u, 0.0, hist, &mut v)?;
    Ok((v, c, t_prep, t.elapsed().as_secs_f64(), prep))
}

/// Checks the options before any work.
fn validate(a: &Args) -> anyhow::Result<()> {
    if !(a.scale.is_finite() && a.scale > 0.0 && a.scale <= 1e6) {
        return Err(InputError(format!(
            "--scale {}: must be in (0, 1e6] (multiples of the elastic limit)",
            a.scale
        ))
        .into());
    }
    if ![1, 8, 16].contains(&a.chunk) {
        return Err(InputError(format!("--chunk {}: expected 1, 8 or 16", a.chunk)).into());
    }
    // Each pass is linear in the columns; more than 10⁶ passes is a typing slip, not a study.
    for (name, v) in [("--recolor", a.recolor), ("--tabu", a.tabu)] {
        if v > 1_000_000 {
            return Err(InputError(format!("{name} {v}: at most 1000000")).into());
        }
    }
    coloring_options(a).map(|_| ())
}

/// The generic body: model, state, Jacobian, outputs.
pub fn run_with_law<L: FacetLaw>(
    a: &Args,
    dir: &Path,
    tess: ldpm::Tessellation,
    law: L,
    seed: u64,
    report: &mut Report,
) -> anyhow::Result<()> {
    let opts = coloring_options(a)?;
    let fixed = bottom_face_nodes(&tess.mesh);
    let dofs = fixed_nodes_map(tess.n_nodes(), &fixed);
    report.set("nodes", tess.n_nodes());
    report.set("tets", tess.n_tets());
    report.set("facets", tess.n_facets());
    report.set("fixed_nodes", fixed.len());
    let sys = System::new(Model::new(tess, law)?, dofs)?;
    let n = sys.n_unknowns();
    let p = sys.pattern();
    report.set("law", sys.model.law.name());
    report.set("full_dofs", sys.dofs.n_full());
    report.set("dofs", n);
    report.set("nnz", p.nnz());
    report.set("color_lower_bound", p.max_row_nnz());
    let hist = sys.model.initial_history();
    let u = scaled_state(&sys, seed, a.scale);
    // Facet states at this field: ratio ε/ε₀ per facet.
    let mut u_full = vec![0.0; sys.dofs.n_full()];
    sys.expand_into(&u, 0.0, &mut u_full);
    let (mut elastic, mut beyond) = (0usize, 0usize);
    for k in 0..sys.model.n_facets() {
        let e = sys.model.facet_strain(k, &u_full);
        let [en, et, _] = sys.model.law.elastic_moduli(&sys.model.consts[k]);
        match elastic_limit_along(&sys.model, k, &e) {
            Some(lim) if effective_strain(&e, et / en) > lim => beyond += 1,
            _ => elastic += 1,
        }
    }
    report.set("state_seed", seed);
    report.set("scale", a.scale);
    report.set("facets_elastic", elastic);
    report.set("facets_beyond_elastic_limit", beyond);
    let mut scratch = sys.scratch::<f64>();
    let mut r = vec![0.0; n];
    let t = Instant::now();
    sys.residual_into(&u, 0.0, &hist, &mut scratch, &mut r);
    report.set("f64_residual_seconds", t.elapsed().as_secs_f64());

    let mode = match a.element_mode {
        Mode::Tet => ElementMode::Tet,
        Mode::Law => ElementMode::Law,
    };
    let (values, counts, t_prep, secs, coloring) = match (a.backend, a.chunk) {
        (Backend::Fd, _) => {
            let (v, c, tp, s, _) = evaluate(&FiniteDiff::default(), &sys, &u, &hist)?;
            (v, c, tp, s, None)
        }
        (Backend::Ad, 1) => {
            let (v, c, tp, s, _) = evaluate(&ForwardAd::<1>, &sys, &u, &hist)?;
            (v, c, tp, s, None)
        }
        (Backend::Ad, 8) => {
            let (v, c, tp, s, _) = evaluate(&ForwardAd::<8>, &sys, &u, &hist)?;
            (v, c, tp, s, None)
        }
        (Backend::Ad, _) => {
            let (v, c, tp, s, _) = evaluate(&ForwardAd::<16>, &sys, &u, &hist)?;
            (v, c, tp, s, None)
        }
        (Backend::ColoredAd, 1) => {
            let (v, c, tp, s, prep) =
                evaluate(&ColoredAd::<1> { coloring: opts }, &sys, &u, &hist)?;
            (v, c, tp, s, Some(prep.coloring))
        }
        (Backend::ColoredAd, 8) => {
            let (v, c, tp, s, prep) =
                evaluate(&ColoredAd::<8> { coloring: opts }, &sys, &u, &hist)?;
            (v, c, tp, s, Some(prep.coloring))
        }
        (Backend::ColoredAd, _) => {
            let (v, c, tp, s, prep) =
                evaluate(&ColoredAd::<16> { coloring: opts }, &sys, &u, &hist)?;
            (v, c, tp, s, Some(prep.coloring))
        }
        (Backend::ElementAd, _) => {
            let (v, c, tp, s, _) = evaluate(&ElementAd { mode }, &sys, &u, &hist)?;
            (v, c, tp, s, None)
        }
    };
    report.set("backend", a.backend.name());
    if a.backend == Backend::ElementAd {
        report.set(
            "element_mode",
            format!("{:?}", a.element_mode).to_lowercase(),
        );
    }
    if matches!(a.backend, Backend::Ad | Backend::ColoredAd) {
        report.set("chunk", a.chunk);
    }
    report.set("colors", counts.colors);
    report.set("passes", counts.passes);
    report.set("residual_evaluations", counts.residual_evaluations);
    report.set("element_evaluations", counts.element_evaluations);
    report.set("directions_per_pass", counts.directions_per_pass);
    report.set("prepare_seconds", t_prep);
    report.set("seconds", secs);
    // Reference: element AD of the tet kernel (24 directions).
    let diff = if a.backend == Backend::ElementAd && a.element_mode == Mode::Tet {
        0.0
    } else {
        let (reference, ..) = evaluate(
            &ElementAd {
                mode: ElementMode::Tet,
            },
            &sys,
            &u,
            &hist,
        )?;
        max_rel_diff(p, &values, &reference)
    };
    report.set("max_rel_diff_vs_element_ad", diff);
    report.set(
        "max_rel_diff_definition",
        "max over columns j of max_i |J_ij − E_ij| / max_i |E_ij|, E = element_ad (tet)",
    );

    // Coloring written to coloring.csv: the backend's own, or the chosen options'.
    let t = Instant::now();
    let coloring = match coloring {
        Some(c) => c,
        None => color_columns(p, &opts),
    };
    let t_col = t.elapsed().as_secs_f64();
    report.set("coloring_order", opts.order.name());
    report.set("coloring_scheme", opts.scheme.name());
    report.set("coloring_recolor_passes", opts.recolor_passes);
    report.set("coloring_tabu_iterations", opts.tabu_iterations);
    report.set("coloring_colors", coloring.n_colors);
    if a.backend != Backend::ColoredAd {
        report.set("coloring_seconds", t_col);
    }

    let mtx = dir.join("jacobian.mtx");
    let comment = format!(
        "ldpm jacobian: backend {}, {} free DOFs (bottom-face nodes fixed)",
        a.backend.name(),
        n
    );
    write_matrix_market(&mtx, p, &values, &comment)?;
    let csv = dir.join("coloring.csv");
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?,
    );
    writeln!(w, "column,color")?;
    for (j, c) in coloring.colors.iter().enumerate() {
        writeln!(w, "{j},{c}")?;
    }
    w.flush()
        .with_context(|| format!("writing {}", csv.display()))?;

    if a.solve {
        let mut lu = FaerLu::new(FaerLuOptions::default());
        let t = Instant::now();
        lu.analyze(p)?;
        report.set("symbolic_seconds", t.elapsed().as_secs_f64());
        let t = Instant::now();
        lu.factorize(&values)?;
        report.set("numeric_seconds", t.elapsed().as_secs_f64());
        // The Newton correction at this state: J δu = −R(u).
        let mut b: Vec<f64> = r.iter().map(|x| -x).collect();
        if b.iter().all(|&x| x == 0.0) {
            b.fill(1.0);
        }
        let mut x = b.clone();
        let t = Instant::now();
        lu.solve_in_place(&mut x)?;
        report.set("solve_seconds", t.elapsed().as_secs_f64());
        report.set(
            "solve_relative_residual",
            relative_residual(p, &values, &x, &b),
        );
    }
    Ok(())
}

/// Runs the generic body with the scene's law, monomorphised for its effect combination.
struct WithLaw<'a> {
    a: &'a Args,
    dir: &'a Path,
    tess: ldpm::Tessellation,
    seed: u64,
    report: &'a mut Report,
}

impl LawVisitor for WithLaw<'_> {
    type Output = anyhow::Result<()>;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> anyhow::Result<()> {
        run_with_law(self.a, self.dir, self.tess, law, self.seed, self.report)
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    validate(&a)?;
    let (scene, source) = crate::input::scene(&a.scene, &a.set)?;
    let seed = a.seed.unwrap_or(scene.seed);
    let material = scene.material.as_ref().ok_or_else(|| {
        InputError(format!(
            "{source}: key `material`: the scene has no [material] table"
        ))
    })?;
    let law = material
        .resolve()
        .map_err(|e| InputError(format!("{source}: key `material`: {e}")))?;
    let (g, tess, _) = crate::input::mesh_of(&scene, &source, scene.seed)?;
    for w in &g.stats.warnings {
        eprintln!("warning: {w}");
    }
    let mut report = Report::default();
    report.set("scene", a.scene.display().to_string());
    report.set("mesh_seconds", t0.elapsed().as_secs_f64());
    let staged = crate::input::stage(&a.out)?;
    law.visit(WithLaw {
        a: &a,
        dir: staged.path(),
        tess,
        seed,
        report: &mut report,
    })??;
    let text = finish(staged.path(), report, t0)?;
    staged
        .commit()
        .with_context(|| format!("moving the files into {}", a.out.display()))?;
    println!("{text}");
    Ok(())
}

/// Writes `jacobian.json` into `dir`; returns its text.
pub fn finish(dir: &Path, report: Report, t0: Instant) -> anyhow::Result<String> {
    let mut report = report;
    report.set("total_seconds", t0.elapsed().as_secs_f64());
    let js = dir.join("jacobian.json");
    let text = serde_json::to_string_pretty(&serde_json::Value::Object(report.fields))? + "\n";
    std::fs::write(&js, &text).with_context(|| format!("writing {}", js.display()))?;
    Ok(text)
}
