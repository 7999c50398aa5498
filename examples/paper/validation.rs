//! The `validation` part of `paper`: the talk's four experiments with the talk's parameters (the
//! built-in scenes' `params`), against the facts of `shared/reference/experiments.md` (see
//! `paper/README.md`, "Validation").
//!
//! - unconfined compression, cube and cylinder (bonded platens): nominal stress $P/A$ against
//!   nominal strain $\delta/H$;
//! - biaxial plate at proportional stress ratios $\sigma_1:\sigma_2$: the envelope point of each
//!   ratio (`metrics::envelope_point`, stresses $\sigma_a=\lambda\,r_a$ of the force-controlled
//!   platens), normalised by the uniaxial compressive strength of the ratio $(-1,0)$, next to the
//!   Kupfer–Gerstle shape (`metrics::kupfer_envelope`), and the four stress–strain curves of the talk;
//! - Brazilian splitting of discs of constant thickness: $\sigma_N=2P_{max}/(\pi D t)$ against $D$;
//! - notched three-point bending at depths $D$ = 50, 100, 200 mm: load–CMOD and
//!   $\sigma_N = 3P_{max}S/(2tD^2)$ against $D$;
//! - crack patterns of the last converged state ([`crack`]).
//!
//! Every run's status is reported as it ends: a run that stops at the peak (the compression cubes,
//! see `docs/hard-cases.md`) gives its last converged point, and an envelope or strength from a run
//! that stopped before its load fell is marked as a lower bound. No parameter is tuned here.

#[path = "crack.rs"]
mod crack;

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use ldpm::io::plot::{Panel, Series, write_plot};

use crate::accuracy::figures::{self, Chart, Curve};
use crate::accuracy::metrics;
use crate::common::{self, Ctx, Job};

/// Sizes of the part.
struct Plan {
    /// Unconfined compression: (cube scene, overrides), (cylinder scene, overrides).
    uc: Vec<(&'static str, &'static str, Vec<String>)>,
    biaxial_scene: &'static str,
    biaxial_set: Vec<String>,
    /// Targets (compression, tension) of the major displacement, mm.
    biaxial_targets: (f64, f64),
    ratios: Vec<[f64; 2]>,
    splitting_scene: &'static str,
    splitting_set: Vec<String>,
    splitting_thickness: f64,
    diameters: Vec<f64>,
    bending_scene: &'static str,
    bending_set: Vec<String>,
    depths: Vec<f64>,
    /// Target load-point deflection per mm of depth.
    bending_target_per_depth: f64,
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

impl Plan {
    fn new(quick: bool) -> Self {
        let ratios = vec![
            [-1.0, 0.0],
            [-1.0, -0.2],
            [-1.0, -0.5],
            [-1.0, -1.0],
            [-1.0, 0.1],
            [1.0, 0.0],
            [1.0, 0.5],
            [1.0, 1.0],
        ];
        if quick {
            Plan {
                uc: vec![
                    (
                        "cube",
                        "unconfined_compression_cube",
                        s(&[
                            "specimen.size=[30.0,30.0,30.0]",
                            "particles.d0=4.0",
                            "particles.da=6.0",
                            "experiment.target=0.02",
                        ]),
                    ),
                    (
                        "cylinder",
                        "unconfined_compression_cylinder",
                        s(&[
                            "specimen.diameter=30.0",
                            "specimen.height=60.0",
                            "particles.d0=4.0",
                            "particles.da=6.0",
                            "experiment.target=0.04",
                        ]),
                    ),
                ],
                biaxial_scene: "biaxial_quick",
                biaxial_set: s(&["solver.initial_step=0.01"]),
                biaxial_targets: (0.1, 0.02),
                ratios,
                splitting_scene: "tensile_splitting_quick",
                splitting_set: Vec::new(),
                splitting_thickness: 20.0,
                diameters: vec![25.0, 40.0, 60.0, 80.0],
                bending_scene: "three_point_bending_quick",
                bending_set: Vec::new(),
                depths: vec![50.0, 100.0, 200.0],
                bending_target_per_depth: 0.001,
            }
        } else {
            Plan {
                uc: vec![
                    (
                        "cube",
                        "unconfined_compression_cube",
                        s(&["experiment.target=1.0"]),
                    ),
                    (
                        "cylinder",
                        "unconfined_compression_cylinder",
                        s(&["experiment.target=2.0"]),
                    ),
                ],
                biaxial_scene: "biaxial_plate",
                biaxial_set: s(&["solver.initial_step=0.01"]),
                biaxial_targets: (0.25, 0.05),
                ratios,
                splitting_scene: "tensile_splitting_d76",
                // The largest runs of the part (up to 91k unknowns for the 304 mm disc, 173k for the
                // 200 mm beam by the size estimate) use the lagged-factorization Krylov policy with
                // single-precision factors: the same equilibria to the Newton tolerance
                // (`tests/solve_krylov.rs`), 2.5–5× less time on the d0 = 4 mm beam
                // (`paper/results/linear/three_point_bending_d0_4.md`).
                splitting_set: krylov(),
                splitting_thickness: 51.0,
                diameters: vec![38.0, 76.0, 152.0, 304.0],
                bending_scene: "three_point_bending_d50",
                // Each beam to 0.003 D or until its load has fallen to half its peak, whichever
                // comes first: past its peak the D = 200 mm beam advances about 1 µm of deflection
                // per increment (about 50 s each here), so 0.003 D = 0.6 mm would take some 500
                // increments; half the peak covers the softening branch of every size alike.
                bending_set: [krylov(), vec!["solver.load_drop=0.5".into()]].concat(),
                depths: vec![50.0, 100.0, 200.0],
                bending_target_per_depth: 0.003,
            }
        }
    }
}

/// The lagged-factorization Krylov policy with single-precision factors (`[solver] tangent`,
/// `factor_precision`).
fn krylov() -> Vec<String> {
    vec![
        "solver.tangent=\"krylov\"".into(),
        "solver.factor_precision=\"single\"".into(),
    ]
}

/// What the part reads of a run's `summary.json`: kept in the run's record so that `--resume`
/// can use a run made earlier (its curves are read again from its `response.csv`).
struct Brief {
    status: String,
    reason: String,
    particles: usize,
    unknowns: usize,
    increments: usize,
    peak_load: f64,
    peak_control: f64,
    final_control: f64,
    dissipated: f64,
    wall: f64,
}

impl Brief {
    fn of(s: &ldpm::run::Summary) -> Self {
        Brief {
            status: s.status.name().into(),
            reason: s.reason.clone().unwrap_or_default(),
            particles: s.mesh.particles,
            unknowns: s.unknowns,
            increments: s.increments,
            peak_load: s.peak_load,
            peak_control: s.peak_control,
            final_control: s.final_control,
            dissipated: s.dissipated,
            wall: s.wall_seconds.total,
        }
    }

    fn fields(&self, cpu: f64) -> Vec<(&'static str, String)> {
        vec![
            ("status", self.status.clone()),
            ("reason", self.reason.clone()),
            ("particles", self.particles.to_string()),
            ("unknowns", self.unknowns.to_string()),
            ("increments", self.increments.to_string()),
            ("peak_load", format!("{:e}", self.peak_load)),
            ("peak_control", format!("{:e}", self.peak_control)),
            ("final_control", format!("{:e}", self.final_control)),
            ("dissipated", format!("{:e}", self.dissipated)),
            ("wall", format!("{:e}", self.wall)),
            ("cpu", format!("{cpu:e}")),
        ]
    }

    /// The brief and the CPU time of the record in `dir`, if it was made with these inputs.
    #[cfg(test)]
    fn from_record(dir: &Path, scene: &str, set: &[String]) -> Option<(Self, f64)> {
        Self::from_fields(&common::read_record(dir, scene, set)?)
    }

    /// The brief and the CPU time of a record's fields.
    fn from_fields(m: &std::collections::HashMap<String, String>) -> Option<(Self, f64)> {
        let f = |k: &str| common::field::<f64>(m, k);
        let n = |k: &str| common::field::<usize>(m, k);
        Some((
            Brief {
                status: m.get("status")?.clone(),
                reason: m.get("reason")?.clone(),
                particles: n("particles")?,
                unknowns: n("unknowns")?,
                increments: n("increments")?,
                peak_load: f("peak_load")?,
                peak_control: f("peak_control")?,
                final_control: f("final_control")?,
                dissipated: f("dissipated")?,
                wall: f("wall")?,
            },
            f("cpu")?,
        ))
    }
}

/// One finished run with its cost.
struct Run {
    name: String,
    brief: Brief,
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
    /// The run's crack picture (file in the part's results, counts), drawn when the run ended.
    picture: Option<(String, crack::CrackStats)>,
    cpu: f64,
}

impl Run {
    fn status(&self) -> &str {
        &self.brief.status
    }
    fn reason(&self) -> String {
        self.brief.reason.replace(['\n', ',', '|'], " ")
    }
    fn col(&self, c: &str) -> Vec<f64> {
        match self.columns.iter().position(|x| x == c) {
            Some(k) => self.rows.iter().map(|r| r[k]).collect(),
            None => Vec::new(),
        }
    }
    /// Whether the load fell after its peak (so the peak is the run's strength, not a lower bound).
    fn past_peak(&self) -> bool {
        let load = self.col("load");
        match (metrics::peak(&load), load.last()) {
            (Some(p), Some(&l)) => p > 0.0 && l < 0.97 * p,
            _ => false,
        }
    }
}

/// The four load ratios whose stress–strain curve and crack picture the talk shows, by name.
fn biaxial_curve_label(r_: &[f64; 2]) -> Option<&'static str> {
    match r_ {
        [-1.0, 0.0] => Some("uniaxial compression"),
        [1.0, 0.0] => Some("uniaxial tension"),
        [1.0, 1.0] => Some("biaxial tension"),
        [-1.0, -1.0] => Some("biaxial compression"),
        _ => None,
    }
}

/// The overrides of the biaxial run at load ratio `r_` (σ1:σ2), with its target.
fn biaxial_set(plan: &Plan, r_: &[f64; 2]) -> Vec<String> {
    let tension = r_[0].abs().max(r_[1].abs()) == r_[0].max(r_[1]);
    let target = if tension {
        plan.biaxial_targets.1
    } else {
        plan.biaxial_targets.0
    };
    let mut set = plan.biaxial_set.clone();
    set.push(format!("experiment.ratio=[{:?},{:?}]", r_[0], r_[1]));
    set.push(format!("experiment.target={target}"));
    set
}

/// The files of a run kept with the part's results ([`Ctx::archive_dir`]): its record and its
/// response (the tables and curves read both; the crack picture is drawn when the run ends, so
/// the run's VTU pieces are not needed again).
const ARCHIVED: [&str; 2] = [common::RECORD, "response.csv"];

/// The record fields of a crack picture (file name and counts).
fn picture_fields(p: &Option<(String, crack::CrackStats)>) -> Vec<(&'static str, String)> {
    match p {
        Some((file, st)) => vec![
            ("picture", file.clone()),
            ("picture_facets", st.facets.to_string()),
            ("picture_cracked", st.cracked.to_string()),
            ("picture_max_opening", format!("{:e}", st.max_opening)),
        ],
        None => vec![("picture", String::new())],
    }
}

/// The crack picture named in a record, if its file is in the part's results `out`.
fn picture_of_record(
    map: &std::collections::HashMap<String, String>,
    out: &Path,
) -> Option<(String, crack::CrackStats)> {
    let file = map.get("picture").filter(|f| !f.is_empty())?;
    out.join(file).is_file().then_some(())?;
    Some((
        file.clone(),
        crack::CrackStats {
            facets: common::field(map, "picture_facets")?,
            cracked: common::field(map, "picture_cracked")?,
            max_opening: common::field(map, "picture_max_opening")?,
        },
    ))
}

/// Runs (or under `--resume` keeps) one run of the part; draws its crack picture `spec` into the
/// part's results `out` as soon as it ends.
fn run_case(ctx: &Ctx, job: &Job, spec: Option<&PictureSpec>, out: &Path) -> anyhow::Result<Run> {
    let (scene, name) = (job.scene, job.name.as_str());
    let dir = ctx.work.join("validation").join(name);
    let archive = ctx.archive_dir("validation", name);
    let mut set = job.set.clone();
    // Only the last state's VTU piece is needed (the crack picture); it is always written.
    set.push("output.vtu_every=100000".into());
    if ctx.resume {
        common::restore(&archive, &dir, &ARCHIVED)?;
        if let Some(map) = common::read_record(&dir, scene, &set)
            && let Some((brief, cpu)) = Brief::from_fields(&map)
        {
            let (columns, rows) = ldpm::io::response::read_response(&dir.join("response.csv"))?;
            println!("  {name}: kept from {} ({})", dir.display(), brief.status);
            // A record from before pictures were drawn at the run's end, or whose picture file
            // is not in `out`: drawn again from the run's last facet piece if it is still here.
            let picture = match picture_of_record(&map, out) {
                Some(p) => Some(p),
                None => spec.and_then(|sp| picture(name, &dir, out, sp)),
            };
            common::archive(&dir, &archive, &ARCHIVED)?;
            return Ok(Run {
                name: name.into(),
                brief,
                columns,
                rows,
                picture,
                cpu,
            });
        }
    }
    let run = common::run_scene_timed(scene, &set, &dir, ctx.resume)
        .with_context(|| format!("run {name}"))?;
    if let Some(k) = run.resumed_from {
        println!("  {name}: went on from its checkpoint at increment {k}");
    }
    let (out_run, cpu) = (run.out, run.cpu);
    let mut brief = Brief::of(&out_run.summary);
    brief.wall = run.wall;
    let picture = spec.and_then(|sp| picture(name, &dir, out, sp));
    // Written as soon as the run ends, so that a part cut off later keeps it (`--resume`).
    let mut fields = brief.fields(cpu);
    fields.extend(picture_fields(&picture));
    common::write_record(&dir, scene, &set, &fields)?;
    common::archive(&dir, &archive, &ARCHIVED)?;
    println!(
        "  {name}: {} after {} increments, peak {:.4e} N at {:.4e}, final control {:.4e}, \
         {:.1} s CPU{}",
        brief.status,
        brief.increments,
        brief.peak_load,
        brief.peak_control,
        brief.final_control,
        cpu,
        if brief.reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", brief.reason)
        }
    );
    Ok(Run {
        name: name.into(),
        brief,
        columns: out_run.columns,
        rows: out_run.rows,
        picture,
        cpu,
    })
}

fn f4(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "—".into()
    }
}

/// Which crack picture a run gets: its file in the part's results, title and projection.
struct PictureSpec {
    file: String,
    title: String,
    axes: (usize, usize),
    names: (&'static str, &'static str),
}

/// Opening threshold of the crack pictures, mm: one fixed value for every picture (1 µm, a
/// choice, not derived from the laws), so that pictures compare; `cracks.md` gives each state's
/// largest opening next to it.
const W0: f64 = 1e-3;

/// Draws the crack picture `spec` of run `name` from the last facet piece in its work folder
/// `dir` into `out`; `None` (with the reason printed) when it has none.
fn picture(
    name: &str,
    dir: &Path,
    out: &Path,
    spec: &PictureSpec,
) -> Option<(String, crack::CrackStats)> {
    let go = || -> anyhow::Result<crack::CrackStats> {
        let vtu = crack::last_facet_piece(dir)?;
        crack::render(
            &vtu,
            &out.join(&spec.file),
            &crack::CrackPicture {
                title: &spec.title,
                axes: spec.axes,
                axis_names: spec.names,
                threshold: W0,
            },
            900,
            640,
        )
    };
    match go() {
        Ok(st) => Some((spec.file.clone(), st)),
        Err(e) => {
            println!("  no crack picture for {name}: {e:#}");
            None
        }
    }
}

pub fn run_part(ctx: &Ctx) -> anyhow::Result<()> {
    let plan = Plan::new(ctx.quick);
    let dir = ctx.part_dir("validation")?;
    let mut runs: Vec<Run> = Vec::new();
    let mut facts: Vec<Vec<String>> = Vec::new();
    let mut pictures: Vec<(String, String, crack::CrackStats)> = Vec::new();
    // Every run of the part, in the order the sections below read them, with the crack picture
    // it gets; `--jobs N` runs N at once, the largest specimen of each family first.
    let mut jobs: Vec<Job> = Vec::new();
    let mut specs: std::collections::HashMap<String, PictureSpec> = Default::default();
    for (label, scene, set) in &plan.uc {
        let name = format!("uc-{label}");
        specs.insert(
            name.clone(),
            PictureSpec {
                file: format!("crack_uc_{label}.png"),
                title: format!(
                    "unconfined compression, {label}: opening at the last converged state"
                ),
                axes: (0, 2),
                names: ("x", "z"),
            },
        );
        jobs.push(Job {
            name,
            scene,
            set: set.clone(),
            priority: u32::from(*label == "cylinder"),
        });
    }
    for r_ in &plan.ratios {
        let name = format!("biaxial_{}_{}", r_[0], r_[1]);
        if let Some(label) = biaxial_curve_label(r_) {
            specs.insert(
                name.clone(),
                PictureSpec {
                    file: format!("crack_biaxial_{}.png", label.replace(' ', "_")),
                    title: format!("biaxial plate, {label}: opening at the last converged state"),
                    axes: (0, 1),
                    names: ("x", "y"),
                },
            );
        }
        jobs.push(Job {
            name,
            scene: plan.biaxial_scene,
            set: biaxial_set(&plan, r_),
            priority: 0,
        });
    }
    for &d in &plan.diameters {
        let mut set = plan.splitting_set.clone();
        set.push(format!("specimen.diameter={d}"));
        set.push(format!("specimen.bearing_strip_width={}", 0.1 * d));
        set.push(format!("experiment.target={}", 0.002 * d));
        let name = format!("splitting_D{d}");
        if d == plan.diameters[plan.diameters.len() / 2] {
            specs.insert(
                name.clone(),
                PictureSpec {
                    file: format!("crack_splitting_D{d}.png"),
                    title: format!(
                        "splitting disc D = {d} mm: opening at the last converged state"
                    ),
                    axes: (0, 1),
                    names: ("x", "y"),
                },
            );
        }
        jobs.push(Job {
            name,
            scene: plan.splitting_scene,
            set,
            priority: u32::from(plan.diameters.last() == Some(&d)),
        });
    }
    for &d in &plan.depths {
        let mut set = plan.bending_set.clone();
        set.push(format!("specimen.depth={d}"));
        set.push(format!(
            "experiment.target={}",
            plan.bending_target_per_depth * d
        ));
        let name = format!("bending_D{d}");
        specs.insert(
            name.clone(),
            PictureSpec {
                file: format!("crack_bending_D{d}.png"),
                title: format!("notched beam D = {d} mm: opening at the last converged state"),
                axes: (0, 2),
                names: ("x", "z"),
            },
        );
        jobs.push(Job {
            name,
            scene: plan.bending_scene,
            set,
            priority: u32::from(plan.depths.last() == Some(&d)),
        });
    }
    let mut done = common::run_parallel(&jobs, ctx.jobs, |j| {
        run_case(ctx, j, specs.get(&j.name), &dir)
    })?
    .into_iter();
    let mut next = || done.next().context("a run of the plan is missing");

    // 1. Unconfined compression.
    let mut uc_curves = Vec::new();
    for (label, _, _) in &plan.uc {
        let r = next()?;
        uc_curves.push((
            label.to_string(),
            r.col("nominal_strain"),
            r.col("nominal_stress"),
        ));
        let stress = r.col("nominal_stress");
        let strain = r.col("nominal_strain");
        let fc = metrics::peak(&stress.iter().map(|x| x.abs()).collect::<Vec<_>>());
        let e = metrics::initial_slope(
            &strain.iter().map(|x| x.abs()).collect::<Vec<_>>(),
            &stress.iter().map(|x| x.abs()).collect::<Vec<_>>(),
            0.3,
        );
        // Macroscopic E of the projected-facet lattice (spec §2.5), α and E0 of the talk's
        // unconfined-compression set.
        let (e0, alpha) = (44000.0, 0.21);
        let e_rel = e0 * (2.0 + 3.0 * alpha) / (4.0 + alpha);
        facts.push(vec![
            format!("unconfined compression, {label}"),
            "E from the initial slope (secant at 30 % of the peak), MPa".into(),
            format!("{e_rel:.0} (E0(2+3α)/(4+α), spec §2.5)"),
            e.map_or("—".into(), |v| format!("{v:.0}")),
            e.map_or("—".into(), |v| f4(v / e_rel)),
            r.status().into(),
        ]);
        facts.push(vec![
            format!("unconfined compression, {label}"),
            format!(
                "peak nominal stress, MPa{}",
                if r.past_peak() {
                    ""
                } else {
                    " (run stopped before the load fell: lower bound)"
                }
            ),
            "not public (experiments.md)".into(),
            fc.map_or("—".into(), |v| format!("{v:.2}")),
            "—".into(),
            r.status().into(),
        ]);
        if let Some((f, st)) = r.picture.clone() {
            pictures.push((r.name.clone(), f, st));
        }
        runs.push(r);
    }
    // The preset's control and load are the shortening and the compressive force (positive).
    let series = uc_curves;
    plot_lines(
        &dir.join("uc_stress_strain"),
        "unconfined compression, bonded platens (compression positive)",
        "nominal strain δ/H",
        "nominal stress P/A, MPa",
        &series,
    )?;

    // 2. Biaxial.
    // (ratio, envelope point, whether the run passed its peak, status)
    type EnvRow = ([f64; 2], Option<(f64, f64)>, bool, String);
    let mut env: Vec<EnvRow> = Vec::new();
    let mut bi_curves = Vec::new();
    for r_ in &plan.ratios {
        let r = next()?;
        let rmax = r_[0].abs().max(r_[1].abs());
        let lambda = r.col("lambda");
        let s1: Vec<f64> = lambda.iter().map(|l| l * r_[0] / rmax).collect();
        let s2: Vec<f64> = lambda.iter().map(|l| l * r_[1] / rmax).collect();
        let p = metrics::envelope_point(&s1, &s2);
        env.push((*r_, p, r.past_peak(), r.status().to_string()));
        if let Some(label) = biaxial_curve_label(r_) {
            bi_curves.push((
                label.to_string(),
                r.col("nominal_strain"),
                r.col("nominal_stress"),
            ));
            if let Some((f, st)) = r.picture.clone() {
                pictures.push((r.name.clone(), f, st));
            }
        }
        runs.push(r);
    }
    plot_lines(
        &dir.join("biaxial_stress_strain"),
        "biaxial plate: major stress against major strain",
        "nominal strain ε1",
        "nominal stress σ1, MPa",
        &bi_curves,
    )?;
    let fc = env
        .iter()
        .find(|e| e.0 == [-1.0, 0.0])
        .and_then(|e| e.1)
        .map(|p| p.0.abs().max(p.1.abs()));
    let ft = env
        .iter()
        .find(|e| e.0 == [1.0, 0.0])
        .and_then(|e| e.1)
        .map(|p| p.0.abs().max(p.1.abs()));
    let mut env_rows = Vec::new();
    let mut env_pts = Vec::new();
    for (r_, p, past, status) in &env {
        let (a, b) = match (p, fc) {
            (Some(p), Some(fc)) => (p.0 / fc, p.1 / fc),
            _ => (f64::NAN, f64::NAN),
        };
        if a.is_finite() {
            env_pts.push((a, b));
        }
        env_rows.push(vec![
            format!("{}:{}", r_[0], r_[1]),
            p.map_or("—".into(), |p| f4(p.0)),
            p.map_or("—".into(), |p| f4(p.1)),
            f4(a),
            f4(b),
            if *past { "peak" } else { "lower bound" }.into(),
            status.clone(),
        ]);
    }
    common::write_table(
        &dir.join("biaxial_envelope.csv"),
        &dir.join("biaxial_envelope.md"),
        &[
            "ratio s1:s2",
            "sigma1_MPa",
            "sigma2_MPa",
            "sigma1_over_fc",
            "sigma2_over_fc",
            "point",
            "status",
        ],
        &env_rows,
    )?;
    // The reference shape takes ft/fc from the runs only when both uniaxial runs passed their peak;
    // otherwise a typical ft/fc = 0.1 (stated in the legend), since the ratio of two lower bounds
    // is not a strength ratio.
    let peaked = |want: [f64; 2]| env.iter().any(|e| e.0 == want && e.2);
    let (ft_fc, ft_note) = match (fc, ft) {
        (Some(c), Some(t)) if c > 0.0 && peaked([-1.0, 0.0]) && peaked([1.0, 0.0]) => {
            (t / c, "ft/fc of the runs")
        }
        _ => (0.1, "ft/fc = 0.1, typical"),
    };
    let reference: Vec<(f64, f64)> = metrics::kupfer_envelope(ft_fc, 20);
    figures::draw(
        &dir.join("biaxial_envelope.png"),
        &[Chart {
            title: "biaxial failure envelope (σ/fc, compression negative)".into(),
            x_label: "σ1 / fc".into(),
            y_label: "σ2 / fc".into(),
            curves: vec![
                Curve {
                    label: format!("Kupfer–Gerstle shape ({ft_note})"),
                    points: reference,
                    colour: 7,
                    line: true,
                    reference: true,
                },
                Curve {
                    label: "this model (last converged point where no peak)".into(),
                    points: env_pts,
                    colour: 0,
                    line: false,
                    reference: false,
                },
            ],
        }],
        (720, 640),
        false,
        false,
    )?;
    let ratio_of = |want: [f64; 2]| -> Option<(f64, bool)> {
        let e = env.iter().find(|e| e.0 == want)?;
        let p = e.1?;
        Some((p.0.abs().max(p.1.abs()), e.2))
    };
    let fact = |what: &str, reference: f64, num: Option<(f64, bool)>, den: Option<(f64, bool)>| {
        let (v, lb) = match (num, den) {
            (Some(n), Some(d)) if d.0 > 0.0 => (n.0 / d.0, !(n.1 && d.1)),
            _ => (f64::NAN, true),
        };
        vec![
            "biaxial plate".into(),
            format!(
                "{what}{}",
                if lb {
                    " (from runs that stopped before their peak)"
                } else {
                    ""
                }
            ),
            format!("{reference}"),
            f4(v),
            f4(v / reference),
            "see biaxial_envelope.md".into(),
        ]
    };
    let fc_run = ratio_of([-1.0, 0.0]);
    facts.push(fact(
        "equal biaxial compression strength / fc",
        1.16,
        ratio_of([-1.0, -1.0]),
        fc_run,
    ));
    facts.push(fact(
        "strength at σ2/σ1 = 0.5 / fc",
        1.25,
        ratio_of([-1.0, -0.5]),
        fc_run,
    ));
    facts.push(fact(
        "equal biaxial tension strength / ft",
        1.0,
        ratio_of([1.0, 1.0]),
        ratio_of([1.0, 0.0]),
    ));

    // 3. Splitting.
    let mut split_rows = Vec::new();
    let mut split_pts = Vec::new();
    for &d in &plan.diameters {
        let r = next()?;
        let p = metrics::peak(&r.col("load")).unwrap_or(f64::NAN);
        let sn = metrics::splitting_nominal(p, d, plan.splitting_thickness);
        split_pts.push((d, sn));
        split_rows.push(vec![
            format!("{d}"),
            f4(p),
            f4(sn),
            if r.past_peak() { "peak" } else { "lower bound" }.into(),
            r.status().into(),
            r.brief.increments.to_string(),
            format!("{:.1}", r.cpu),
        ]);
        if let Some((f, st)) = r.picture.clone() {
            pictures.push((r.name.clone(), f, st));
        }
        runs.push(r);
    }
    common::write_table(
        &dir.join("splitting.csv"),
        &dir.join("splitting.md"),
        &[
            "D_mm",
            "Pmax_N",
            "sigmaN_MPa",
            "point",
            "status",
            "increments",
            "cpu_s",
        ],
        &split_rows,
    )?;
    figures::draw(
        &dir.join("splitting_size_effect.png"),
        &[Chart {
            title: format!(
                "Brazilian splitting: σN = 2Pmax/(πDt), t = {} mm",
                plan.splitting_thickness
            ),
            x_label: "diameter D, mm".into(),
            y_label: "σN, MPa".into(),
            curves: vec![Curve {
                label: "this model".into(),
                points: split_pts.clone(),
                colour: 0,
                line: true,
                reference: false,
            }],
        }],
        (720, 540),
        false,
        false,
    )?;
    let (first, last) = (split_pts.first().copied(), split_pts.last().copied());
    if let (Some(a), Some(b)) = (first, last) {
        facts.push(vec![
            "Brazilian splitting".into(),
            format!(
                "σN(D = {}) / σN(D = {}): decreases with D (size effect)",
                b.0, a.0
            ),
            "< 1".into(),
            f4(b.1 / a.1),
            "—".into(),
            "see splitting.md".into(),
        ]);
    }

    // 4. Three-point bending.
    let mut bend_rows = Vec::new();
    let mut bend_pts = Vec::new();
    let mut cmod_curves = Vec::new();
    for &d in &plan.depths {
        let r = next()?;
        let p = metrics::peak(&r.col("load")).unwrap_or(f64::NAN);
        let (t, span) = (50.0, 2.5 * d);
        let sn = metrics::bending_nominal(p, span, t, d);
        bend_pts.push((d, sn));
        let gf = r.brief.dissipated / (0.5 * d * t);
        bend_rows.push(vec![
            format!("{d}"),
            f4(p),
            f4(sn),
            f4(gf),
            if r.past_peak() { "peak" } else { "lower bound" }.into(),
            r.status().into(),
            r.brief.increments.to_string(),
            f4(r.brief.final_control),
            format!("{:.1}", r.cpu),
        ]);
        cmod_curves.push((format!("D = {d} mm"), r.col("cmod"), r.col("load")));
        if let Some((f, st)) = r.picture.clone() {
            pictures.push((r.name.clone(), f, st));
        }
        if d == plan.depths[0] {
            facts.push(vec![
                "three-point bending D = 50".into(),
                "energy dissipated to the last point / ligament area (a lower bound of G_F), N/mm"
                    .into(),
                "0.143 (G_F, Grégoire et al.)".into(),
                f4(gf),
                f4(gf / 0.143),
                r.status().into(),
            ]);
        }
        runs.push(r);
    }
    common::write_table(
        &dir.join("bending.csv"),
        &dir.join("bending.md"),
        &[
            "D_mm",
            "Pmax_N",
            "sigmaN_MPa",
            "dissipated_per_ligament_N_per_mm",
            "point",
            "status",
            "increments",
            "final_deflection_mm",
            "cpu_s",
        ],
        &bend_rows,
    )?;
    plot_lines(
        &dir.join("bending_load_cmod"),
        "notched three-point bending: load against CMOD",
        "CMOD, mm",
        "load P, N",
        &cmod_curves,
    )?;
    figures::draw(
        &dir.join("bending_size_effect.png"),
        &[Chart {
            title: "three-point bending: σN = 3 Pmax S / (2 t D²)".into(),
            x_label: "depth D, mm".into(),
            y_label: "σN, MPa".into(),
            curves: vec![Curve {
                label: "this model".into(),
                points: bend_pts.clone(),
                colour: 0,
                line: true,
                reference: false,
            }],
        }],
        (720, 540),
        false,
        false,
    )?;
    if let (Some(a), Some(b)) = (bend_pts.first(), bend_pts.last()) {
        facts.push(vec![
            "three-point bending".into(),
            format!(
                "σN(D = {}) / σN(D = {}): decreases with D (size effect)",
                b.0, a.0
            ),
            "< 1".into(),
            f4(b.1 / a.1),
            "—".into(),
            "see bending.md".into(),
        ]);
    }
    let (e0, alpha) = (57180.0, 0.25);
    let e_rel = e0 * (2.0 + 3.0 * alpha) / (4.0 + alpha);
    facts.push(vec![
        "three-point bending (parameters)".into(),
        "macroscopic E of the talk's set, E0(2+3α)/(4+α), MPa (no run)".into(),
        "37000 (Grégoire et al.)".into(),
        format!("{e_rel:.0}"),
        f4(e_rel / 37000.0),
        "—".into(),
    ]);

    // Tables of every run, the facts and the pictures.
    let run_rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let s = &r.brief;
            vec![
                r.name.clone(),
                r.status().into(),
                r.reason(),
                s.particles.to_string(),
                s.unknowns.to_string(),
                s.increments.to_string(),
                f4(s.peak_load),
                format!("{:.4e}", s.peak_control),
                format!("{:.4e}", s.final_control),
                if r.past_peak() { "yes" } else { "no" }.into(),
                format!("{:.1}", r.cpu),
                format!("{:.1}", s.wall),
            ]
        })
        .collect();
    common::write_table(
        &dir.join("runs.csv"),
        &dir.join("runs.md"),
        &[
            "run",
            "status",
            "reason",
            "particles",
            "unknowns",
            "increments",
            "peak_load_N",
            "peak_control_mm",
            "final_control_mm",
            "past_peak",
            "cpu_s",
            "wall_s",
        ],
        &run_rows,
    )?;
    common::write_table(
        &dir.join("facts.csv"),
        &dir.join("facts.md"),
        &[
            "experiment",
            "quantity",
            "experiment / talk",
            "this model",
            "ratio",
            "status",
        ],
        &facts,
    )?;
    let pic_rows: Vec<Vec<String>> = pictures
        .iter()
        .map(|(run, f, st)| {
            vec![
                run.clone(),
                f.clone(),
                st.facets.to_string(),
                st.cracked.to_string(),
                format!("{:.4e}", st.max_opening),
            ]
        })
        .collect();
    common::write_table(
        &dir.join("cracks.csv"),
        &dir.join("cracks.md"),
        &[
            "run",
            "picture",
            "facets",
            "facets_open_above_1um",
            "max_opening_mm",
        ],
        &pic_rows,
    )?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Validation ({})\n\nMachine: {}. Total CPU time of the runs: {:.1} s.\n",
        if ctx.quick { "quick" } else { "full" },
        common::machine(),
        runs.iter().map(|r| r.cpu).sum::<f64>()
    );
    for f in [
        "facts.md",
        "runs.md",
        "biaxial_envelope.md",
        "splitting.md",
        "bending.md",
        "cracks.md",
    ] {
        let t = std::fs::read_to_string(dir.join(f)).unwrap_or_default();
        let _ = writeln!(md, "## {f}\n\n{t}");
    }
    std::fs::write(dir.join("summary.md"), md).context("writing summary.md")?;
    Ok(())
}

/// Lines `y(x)` of several runs in one panel, PNG and SVG.
fn plot_lines(
    stem: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    curves: &[(String, Vec<f64>, Vec<f64>)],
) -> anyhow::Result<()> {
    let series: Vec<Series> = curves
        .iter()
        .filter(|c| !c.1.is_empty())
        .map(|c| Series {
            label: &c.0,
            x: &c.1,
            y: &c.2,
        })
        .collect();
    anyhow::ensure!(!series.is_empty(), "{title}: no run produced a curve");
    write_plot(
        &stem.with_extension("png"),
        &stem.with_extension("svg"),
        &[Panel {
            title,
            x_label: xl,
            y_label: yl,
            series,
        }],
    )?;
    Ok(())
}

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    run_part(ctx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_validation_run_brief_survives_its_record() {
        let dir = std::env::temp_dir().join(format!("ldpm-paper-val-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let b = Brief {
            status: "stopped".into(),
            reason: "arc-length constraint has no real root".into(),
            particles: 2317,
            unknowns: 13819,
            increments: 59,
            peak_load: 7565.25,
            peak_control: 0.0123,
            final_control: 0.0131,
            dissipated: 3.75e-1,
            wall: 88.5,
        };
        let set = vec!["specimen.diameter=76".to_string()];
        common::write_record(&dir, "tensile_splitting_d76", &set, &b.fields(80.25)).unwrap();
        let (r, cpu) = Brief::from_record(&dir, "tensile_splitting_d76", &set).unwrap();
        assert_eq!(cpu, 80.25);
        assert_eq!(
            (r.status.as_str(), r.reason.as_str()),
            (b.status.as_str(), b.reason.as_str())
        );
        assert_eq!(
            (r.particles, r.unknowns, r.increments),
            (b.particles, b.unknowns, b.increments)
        );
        assert_eq!(
            [
                r.peak_load,
                r.peak_control,
                r.final_control,
                r.dissipated,
                r.wall
            ],
            [
                b.peak_load,
                b.peak_control,
                b.final_control,
                b.dissipated,
                b.wall
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_picture_is_taken_from_its_record_only_while_its_file_is_there() {
        let out = std::env::temp_dir().join(format!("ldpm-paper-pic-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        let st = crack::CrackStats {
            facets: 120_000,
            cracked: 431,
            max_opening: 2.5e-2,
        };
        let p = Some(("crack_bending_D50.png".to_string(), st));
        let map: std::collections::HashMap<String, String> = picture_fields(&p)
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        // the file is not in the results yet: drawn again (from the run's VTU) or left out
        assert!(picture_of_record(&map, &out).is_none());
        std::fs::write(out.join("crack_bending_D50.png"), b"png").unwrap();
        let (f, r) = picture_of_record(&map, &out).expect("file and counts");
        assert_eq!(f, "crack_bending_D50.png");
        assert_eq!(
            (r.facets, r.cracked, r.max_opening),
            (st.facets, st.cracked, st.max_opening)
        );
        // a run without a picture
        let none: std::collections::HashMap<String, String> = picture_fields(&None)
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        assert!(picture_of_record(&none, &out).is_none());
        std::fs::remove_dir_all(&out).unwrap();
    }
}
