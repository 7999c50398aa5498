//! The `accuracy` part of `paper`: what accuracy costs in time on the notched three-point-bending
//! beam (see `paper/README.md`, "Accuracy versus time").
//!
//! Three reference solutions, all static with a tight tolerance ($\eta_R=\eta_u=10^{-8}$) and
//! small constant steps (first step 1/200 of the target, `max_step_ratio = 1`):
//!
//! - `ref-base`: arc-length on the study mesh; the reference of the arc-length curves (arc-length
//!   size, tolerance, Jacobian backend);
//! - `ref-disp`: displacement control on the study mesh, i.e. the load strip's nodes move as
//!   prescribed, which is how the explicit runs are loaded (the arc-length runs put a force on a
//!   bonded load platen instead, `src/experiments` module docs; the two boundary-value problems
//!   differ, by 14 % in dissipated energy on the quick beam); the reference of the
//!   displacement-control curve and of the explicit curves (loading rate, mass scaling);
//! - `ref-fine`: on a finer mesh (smaller $d_0$, same $d_a/d_0$ and seed); the reference of the mesh
//!   curve, whose points change the mesh (and with it the particle placement, so their error mixes
//!   discretisation and packing scatter).
//!
//! Each point is one run: its cost is the CPU time of the thread that runs it (Linux
//! `/proc/thread-self/schedstat`; every run is serial, `threads = 1`), since the wall time of a
//! machine shared with other jobs measures the other jobs too; the wall time is written next to it.
//! With `--jobs N` that many runs go at once, each on its own thread (the slowest first, `job`).
//! Its errors (`metrics`): $|P_{max}-P^{ref}_{max}|/P^{ref}_{max}$ and $|D(c^*)-D^{ref}(c^*)|/D^{ref}(c^*)$
//! with $D$ the dissipated energy at the control $c^*$ = the target load-point deflection. The
//! front of the explicit family is compared (`metrics::crossings`) with the front of all static
//! points on the study mesh and with that of the displacement-controlled ones alone (the same
//! boundary conditions as the explicit runs).

#[path = "figures.rs"]
pub mod figures;
#[path = "metrics.rs"]
pub mod metrics;

use std::path::Path;

use anyhow::Context;

use crate::common::{self, Ctx, Job, Outcome};
use metrics::{CostPoint, crossings, front, peak, rel_err, value_at};

/// Sizes of the study.
struct Plan {
    /// Static scene on the study mesh and its target (mm).
    static_scene: &'static str,
    explicit_scene: &'static str,
    target: f64,
    /// `d0` of the study mesh and `da/d0`.
    d0: f64,
    da_ratio: f64,
    /// Mesh sweep and the finer reference mesh.
    d0_sweep: Vec<f64>,
    d0_ref: f64,
    steps: Vec<f64>,
    tolerances: Vec<f64>,
    jacobians: Vec<&'static str>,
    /// Explicit loading times to the target (s) at no mass scaling, and mass scalings at `duration`.
    durations: Vec<f64>,
    duration: f64,
    mass_scalings: Vec<f64>,
}

impl Plan {
    fn new(quick: bool) -> Self {
        if quick {
            Plan {
                static_scene: "three_point_bending_quick",
                explicit_scene: "three_point_bending_explicit_quick",
                target: 0.05,
                d0: 10.0,
                da_ratio: 1.5,
                d0_sweep: vec![14.0, 12.0, 10.0, 8.0],
                d0_ref: 7.0,
                steps: vec![0.08, 0.04, 0.02, 0.01],
                tolerances: vec![1e-2, 1e-3, 1e-4, 1e-6],
                // FD needs one residual per column group (1219 on this mesh) per Jacobian: left to
                // the full mode.
                jacobians: vec!["ad", "colored_ad", "element_ad"],
                durations: vec![2.5e-4, 5e-4, 1e-3, 2e-3],
                duration: 1e-3,
                mass_scalings: vec![2.0, 4.0, 8.0],
            }
        } else {
            Plan {
                // The mesh of three_point_bending_small.toml (d0 = 6, da = 10 mm, seed 7) without its
                // element_mode key, so that every Jacobian backend can be selected.
                static_scene: "three_point_bending_quick",
                explicit_scene: "three_point_bending_explicit",
                target: 0.15,
                d0: 6.0,
                da_ratio: 10.0 / 6.0,
                d0_sweep: vec![10.0, 8.0, 6.0, 5.0],
                d0_ref: 4.0,
                steps: vec![0.08, 0.04, 0.02, 0.01, 0.005],
                tolerances: vec![1e-2, 1e-3, 1e-4, 1e-5, 1e-6],
                jacobians: vec!["fd", "ad", "colored_ad", "element_ad"],
                durations: vec![1.25e-3, 2.5e-3, 5e-3, 1e-2, 2e-2],
                duration: 1e-2,
                mass_scalings: vec![2.0, 4.0, 8.0, 16.0],
            }
        }
    }
}

/// The reference solutions (module docs).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ref {
    Base,
    Fine,
    Disp,
}

impl Ref {
    fn name(self) -> &'static str {
        match self {
            Ref::Base => "ref-base",
            Ref::Fine => "ref-fine",
            Ref::Disp => "ref-disp",
        }
    }
}

/// One run of the study.
struct Case {
    family: &'static str,
    label: String,
    /// The swept value (for the CSV).
    value: f64,
    scene: &'static str,
    set: Vec<String>,
    /// The reference it is measured against.
    reference: Ref,
    explicit: bool,
}

/// What a run gave.
struct Measured {
    status: String,
    reason: String,
    cpu: f64,
    wall: f64,
    peak: f64,
    dissipated: f64,
    increments: usize,
    iterations: usize,
    steps: usize,
    unknowns: usize,
}

fn measure(out: &Outcome, cpu: f64, wall: f64, c_star: f64) -> anyhow::Result<Measured> {
    let s = &out.summary;
    let load = out.column("load")?;
    let control = out.column("control")?;
    let diss = out.column("dissipated")?;
    Ok(Measured {
        status: s.status.name().to_string(),
        reason: s.reason.clone().unwrap_or_default(),
        cpu,
        wall,
        peak: peak(&load).unwrap_or(f64::NAN),
        dissipated: value_at(&control, &diss, c_star).unwrap_or(f64::NAN),
        increments: s.increments,
        iterations: s.iterations,
        steps: s.steps.unwrap_or(0),
        unknowns: s.unknowns,
    })
}

impl Measured {
    /// The fields of the run's record (`common::write_record`).
    fn fields(&self) -> Vec<(&'static str, String)> {
        vec![
            ("status", self.status.clone()),
            ("reason", self.reason.clone()),
            ("cpu", format!("{:e}", self.cpu)),
            ("wall", format!("{:e}", self.wall)),
            ("peak", format!("{:e}", self.peak)),
            ("dissipated", format!("{:e}", self.dissipated)),
            ("increments", self.increments.to_string()),
            ("iterations", self.iterations.to_string()),
            ("steps", self.steps.to_string()),
            ("unknowns", self.unknowns.to_string()),
        ]
    }

    /// Reads the record in `dir` back if it was made with this scene and these overrides.
    fn from_record(dir: &Path, scene: &str, set: &[String]) -> Option<Measured> {
        let map = common::read_record(dir, scene, set)?;
        let f = |k: &str| common::field::<f64>(&map, k);
        let n = |k: &str| common::field::<usize>(&map, k);
        Some(Measured {
            status: map.get("status")?.clone(),
            reason: map.get("reason")?.clone(),
            cpu: f("cpu")?,
            wall: f("wall")?,
            peak: f("peak")?,
            dissipated: f("dissipated")?,
            increments: n("increments")?,
            iterations: n("iterations")?,
            steps: n("steps")?,
            unknowns: n("unknowns")?,
        })
    }
}

fn run_one(
    ctx: &Ctx,
    scene: &str,
    set: &[String],
    name: &str,
    c_star: f64,
) -> anyhow::Result<Measured> {
    let dir = ctx.work.join("accuracy").join(name);
    let archive = ctx.archive_dir("accuracy", name);
    if ctx.resume {
        common::restore(&archive, &dir, &[common::RECORD])?;
        if let Some(m) = Measured::from_record(&dir, scene, set) {
            println!("  {name}: kept from {} ({})", dir.display(), m.status);
            common::archive(&dir, &archive, &[common::RECORD])?;
            return Ok(m);
        }
    }
    let run = common::run_scene_timed(scene, set, &dir, ctx.resume)
        .with_context(|| format!("run {name}"))?;
    if let Some(k) = run.resumed_from {
        println!("  {name}: went on from its checkpoint at increment {k}");
    }
    let m = measure(&run.out, run.cpu, run.wall, c_star)?;
    // Written as soon as the run ends, so that a study cut off later keeps it (`--resume`).
    common::write_record(&dir, scene, set, &m.fields())?;
    common::archive(&dir, &archive, &[common::RECORD])?;
    println!(
        "  {name}: {} peak {:.2} N, D({c_star}) {:.3} N·mm, {:.2} s CPU, {:.2} s wall",
        m.status, m.peak, m.dissipated, m.cpu, m.wall
    );
    Ok(m)
}

/// A run of the part. The slowest start first under `--jobs`, slowest first (longest processing
/// time first: otherwise the longest run may start only when another long one ends, and the study
/// takes their sum): the plain forward-AD Jacobian (one dual pass per 16 unknowns per Jacobian;
/// about 26 s per iteration on the full study mesh), the FD Jacobian (one residual per column
/// group; about 16 s), then the fine-mesh reference.
fn job(name: String, scene: &'static str, set: Vec<String>) -> Job {
    let jacobian = |j: &str| set.iter().any(|s| *s == format!("solver.jacobian={j}"));
    let priority = if jacobian("ad") {
        3
    } else if jacobian("fd") {
        2
    } else {
        u32::from(name == "ref-fine")
    };
    Job {
        name,
        scene,
        set,
        priority,
    }
}

fn mesh_set(d0: f64, ratio: f64) -> Vec<String> {
    vec![
        format!("particles.d0={d0}"),
        format!("particles.da={}", d0 * ratio),
    ]
}

fn quiet_out() -> Vec<String> {
    vec!["output.vtu_every=0".into(), "output.plot=false".into()]
}

fn tight() -> Vec<String> {
    vec![
        "solver.tolerance=1e-8".into(),
        "solver.correction_tolerance=1e-8".into(),
        "solver.initial_step=0.005".into(),
        "solver.max_step_ratio=1".into(),
        "solver.max_iterations=50".into(),
        "solver.max_increments=100000".into(),
    ]
}

/// The displacement stepper: the load strip's nodes move as prescribed, as in the explicit runs
/// (the arc-length runs load a platen by a force instead; `src/experiments` module docs).
fn displacement() -> Vec<String> {
    vec!["solver.stepper=displacement".into()]
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4e}")
    } else {
        "".into()
    }
}

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    let plan = Plan::new(ctx.quick);
    let dir = ctx.part_dir("accuracy")?;
    let c_star = plan.target;
    let on_mesh = |d0: f64, extra: &[String]| -> Vec<String> {
        let mut v = quiet_out();
        v.push(format!("experiment.target={}", plan.target));
        v.extend(mesh_set(d0, plan.da_ratio));
        v.extend(extra.iter().cloned());
        v
    };
    let base = |extra: &[String]| on_mesh(plan.d0, extra);

    // The study.
    let mut cases = Vec::new();
    for &s in &plan.steps {
        cases.push(Case {
            family: "static: arc-length size",
            label: format!("initial_step={s}"),
            value: s,
            scene: plan.static_scene,
            set: base(&[format!("solver.initial_step={s}")]),
            reference: Ref::Base,
            explicit: false,
        });
    }
    for &t in &plan.tolerances {
        cases.push(Case {
            family: "static: tolerance",
            label: format!("tolerance={t:e}"),
            value: t,
            scene: plan.static_scene,
            set: base(&[
                format!("solver.tolerance={t:e}"),
                format!("solver.correction_tolerance={t:e}"),
            ]),
            reference: Ref::Base,
            explicit: false,
        });
    }
    for (k, &j) in plan.jacobians.iter().enumerate() {
        cases.push(Case {
            family: "static: Jacobian",
            label: format!("jacobian={j}"),
            value: k as f64,
            scene: plan.static_scene,
            set: base(&[format!("solver.jacobian={j}")]),
            reference: Ref::Base,
            explicit: false,
        });
    }
    for &s in &plan.steps {
        cases.push(Case {
            family: "static: displacement control",
            label: format!("displacement initial_step={s}"),
            value: s,
            scene: plan.static_scene,
            set: base(&[displacement(), vec![format!("solver.initial_step={s}")]].concat()),
            reference: Ref::Disp,
            explicit: false,
        });
    }
    for &d in &plan.d0_sweep {
        cases.push(Case {
            family: "static: mesh d0",
            label: format!("d0={d}"),
            value: d,
            scene: plan.static_scene,
            set: on_mesh(d, &[]),
            reference: Ref::Fine,
            explicit: false,
        });
    }
    for &t in &plan.durations {
        cases.push(Case {
            family: "explicit: loading rate",
            label: format!("rate={:.3} mm/s", plan.target / t),
            value: plan.target / t,
            scene: plan.explicit_scene,
            set: base(&[format!("solver.duration={t:e}")]),
            reference: Ref::Disp,
            explicit: true,
        });
    }
    for &m in &plan.mass_scalings {
        cases.push(Case {
            family: "explicit: mass scaling",
            label: format!("mass_scaling={m}"),
            value: m,
            scene: plan.explicit_scene,
            set: base(&[
                format!("solver.duration={:e}", plan.duration),
                format!("solver.mass_scaling={m}"),
            ]),
            reference: Ref::Disp,
            explicit: true,
        });
    }

    // Every run: the three references, then the cases.
    let mut jobs: Vec<Job> = vec![
        job("ref-base".into(), plan.static_scene, base(&tight())),
        job(
            "ref-fine".into(),
            plan.static_scene,
            on_mesh(plan.d0_ref, &tight()),
        ),
        job(
            "ref-disp".into(),
            plan.static_scene,
            base(&[tight(), displacement()].concat()),
        ),
    ];
    for (k, c) in cases.iter().enumerate() {
        jobs.push(job(
            format!("{:02}-{}", k, c.label.replace(['=', ' ', '/'], "_")),
            c.scene,
            c.set.clone(),
        ));
    }
    // each on a thread of its own whose CPU time is its cost, in the order of `jobs`
    let mut all = common::run_parallel(&jobs, ctx.jobs, |j| {
        run_one(ctx, j.scene, &j.set, &j.name, c_star)
    })?
    .into_iter();
    let (ref_base, ref_fine, ref_disp) = (
        all.next().context("ref-base")?,
        all.next().context("ref-fine")?,
        all.next().context("ref-disp")?,
    );
    for (n, r) in [
        ("ref-base", &ref_base),
        ("ref-fine", &ref_fine),
        ("ref-disp", &ref_disp),
    ] {
        anyhow::ensure!(
            r.peak.is_finite() && r.dissipated.is_finite(),
            "reference {n} did not reach the target ({}: {})",
            r.status,
            r.reason
        );
    }

    let mut rows = Vec::new();
    let mut points: Vec<(usize, CostPoint, CostPoint)> = Vec::new();
    let mut measured = Vec::new();
    for ((k, c), m) in cases.iter().enumerate().zip(all) {
        let r = match c.reference {
            Ref::Base => &ref_base,
            Ref::Fine => &ref_fine,
            Ref::Disp => &ref_disp,
        };
        let ep = rel_err(m.peak, r.peak).unwrap_or(f64::NAN);
        let ed = rel_err(m.dissipated, r.dissipated).unwrap_or(f64::NAN);
        points.push((
            k,
            CostPoint {
                time: m.cpu,
                error: ep,
            },
            CostPoint {
                time: m.cpu,
                error: ed,
            },
        ));
        rows.push(vec![
            c.family.to_string(),
            c.label.clone(),
            fmt(c.value),
            c.reference.name().into(),
            m.status.clone(),
            fmt(m.cpu),
            fmt(m.wall),
            fmt(m.peak),
            fmt(m.dissipated),
            fmt(ep),
            fmt(ed),
            m.increments.to_string(),
            m.iterations.to_string(),
            m.steps.to_string(),
            m.unknowns.to_string(),
        ]);
        measured.push(m);
    }
    for (n, r) in [
        ("ref-base", &ref_base),
        ("ref-fine", &ref_fine),
        ("ref-disp", &ref_disp),
    ] {
        rows.push(vec![
            "reference".into(),
            n.into(),
            "".into(),
            "".into(),
            r.status.clone(),
            fmt(r.cpu),
            fmt(r.wall),
            fmt(r.peak),
            fmt(r.dissipated),
            "0".into(),
            "0".into(),
            r.increments.to_string(),
            r.iterations.to_string(),
            "0".into(),
            r.unknowns.to_string(),
        ]);
    }
    let header = [
        "family",
        "run",
        "value",
        "reference",
        "status",
        "cpu_s",
        "wall_s",
        "peak_load_N",
        "dissipated_Nmm",
        "err_peak",
        "err_dissipated",
        "increments",
        "iterations",
        "explicit_steps",
        "unknowns",
    ];
    common::write_table(
        &dir.join("points.csv"),
        &dir.join("points.md"),
        &header,
        &rows,
    )?;

    // Figure: every family on the same log–log axes, one panel per error measure.
    let families: Vec<&str> = {
        let mut f: Vec<&str> = cases.iter().map(|c| c.family).collect();
        f.dedup();
        f
    };
    let chart =
        |title: &str, pick: fn(&(usize, CostPoint, CostPoint)) -> &CostPoint| figures::Chart {
            title: title.into(),
            x_label: "CPU time of the run, s".into(),
            y_label: "relative error".into(),
            curves: families
                .iter()
                .enumerate()
                .map(|(i, f)| figures::Curve {
                    label: (*f).to_string(),
                    points: points
                        .iter()
                        .filter(|p| cases[p.0].family == *f)
                        .map(|p| (pick(p).time, pick(p).error))
                        .collect(),
                    colour: i,
                    line: true,
                    reference: false,
                })
                .collect(),
        };
    figures::draw(
        &dir.join("accuracy.png"),
        &[
            chart("error in peak load", |p| &p.1),
            chart("error in dissipated energy at the target", |p| &p.2),
        ],
        (720, 540),
        true,
        true,
    )?;

    // Fronts and crossings: every static family on the study mesh (each against the reference of
    // its own boundary conditions), and the displacement-controlled static runs alone (the explicit
    // runs' boundary conditions), each against the explicit family.
    type Pick = fn(&(usize, CostPoint, CostPoint)) -> &CostPoint;
    type Keep<'a> = &'a dyn Fn(&Case) -> bool;
    let subset = |keep: Keep, pick: Pick| {
        points
            .iter()
            .filter(|p| keep(&cases[p.0]))
            .map(|p| pick(p).clone())
            .collect::<Vec<_>>()
    };
    let mut md = String::new();
    md.push_str(&format!(
        "# Accuracy versus time ({})\n\nScene `{}` (static) and `{}` (explicit) on the same mesh \
         (d0 = {} mm, d_a = {} mm), target {} mm. Machine: {}. Cost = CPU time of the run's \
         thread.\n\n",
        if ctx.quick { "quick" } else { "full" },
        plan.static_scene,
        plan.explicit_scene,
        plan.d0,
        plan.d0 * plan.da_ratio,
        plan.target,
        common::machine()
    ));
    md.push_str("References (tight tolerance 1e-8, first step 1/200 of the target, constant):\n\n");
    for (n, r, what) in [
        (
            "ref-base",
            &ref_base,
            "arc-length on the study mesh; reference of the arc-length curves".to_string(),
        ),
        (
            "ref-fine",
            &ref_fine,
            format!("arc-length at d0 = {} mm; reference of the mesh curve", plan.d0_ref),
        ),
        (
            "ref-disp",
            &ref_disp,
            "displacement control (prescribed load-strip motion, the explicit runs' boundary \
             conditions) on the study mesh; reference of the displacement-control and explicit curves"
                .to_string(),
        ),
    ] {
        md.push_str(&format!(
            "- `{n}` ({what}): peak {:.2} N, D({c_star}) = {:.4} N·mm, {} increments, {:.1} s CPU\n",
            r.peak, r.dissipated, r.increments, r.cpu
        ));
    }
    md.push('\n');
    let all_static = |c: &Case| !c.explicit && c.reference != Ref::Fine;
    let disp_static = |c: &Case| !c.explicit && c.reference == Ref::Disp;
    let explicit = |c: &Case| c.explicit;
    let show = |f: &[CostPoint]| {
        f.iter()
            .map(|p| format!("{:.2e} at {:.2} s", p.error, p.time))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let picks: [(&str, Pick); 2] = [("peak load", |p| &p.1), ("dissipated energy", |p| &p.2)];
    for (what, pick) in picks {
        md.push_str(&format!("## Error in {what}\n\n"));
        let x = front(&subset(&explicit, pick));
        md.push_str(&format!("- explicit front: {}\n", show(&x)));
        let statics: [(&str, Keep); 2] = [
            (
                "static (all static families on the study mesh)",
                &all_static,
            ),
            (
                "static displacement control (same boundary conditions)",
                &disp_static,
            ),
        ];
        for (name, keep) in statics {
            let s = front(&subset(keep, pick));
            md.push_str(&format!("- {name} front: {}\n", show(&s)));
            let cr = crossings(&s, &x);
            if cr.is_empty() {
                let who = match metrics::cheaper_at(&s, &x, f64::INFINITY) {
                    metrics::Cheaper::A => "static",
                    metrics::Cheaper::B => "explicit",
                    metrics::Cheaper::Neither => "neither",
                };
                md.push_str(&format!(
                    "  - does not cross the explicit front in the measured range: {who} is cheaper \
                     at every error level reached\n"
                ));
            } else {
                for (e, c) in cr {
                    let who = if c == metrics::Cheaper::A {
                        "static"
                    } else {
                        "explicit"
                    };
                    md.push_str(&format!(
                        "  - crosses the explicit front at error {e:.2e}: from there down the {who} \
                         solver is cheaper\n"
                    ));
                }
            }
            if let Some(e) = x.last().map(|p| p.error) {
                let ts = metrics::time_for(&s, e);
                let tx = metrics::time_for(&x, e);
                md.push_str(&format!(
                    "  - at the explicit solver's smallest error ({e:.2e}): static {}, explicit {}\n",
                    ts.map_or("not reached".into(), |t| format!("{t:.2} s")),
                    tx.map_or("not reached".into(), |t| format!("{t:.2} s")),
                ));
            }
        }
        md.push('\n');
    }
    let failed: Vec<String> = cases
        .iter()
        .zip(&measured)
        .filter(|(_, m)| m.status != "completed")
        .map(|(c, m)| format!("{} ({}: {})", c.label, m.status, m.reason))
        .collect();
    if !failed.is_empty() {
        md.push_str(&format!(
            "Runs that did not complete: {}.\n",
            failed.join("; ")
        ));
    }
    std::fs::write(dir.join("summary.md"), &md).context("writing summary.md")?;
    print!("{md}");
    write_plan(&dir.join("plan.txt"), &plan)?;
    Ok(())
}

fn write_plan(p: &Path, plan: &Plan) -> anyhow::Result<()> {
    let s = format!(
        "static_scene={}\nexplicit_scene={}\ntarget={}\nd0={}\nda_ratio={}\nd0_sweep={:?}\nd0_ref={}\n\
         initial_steps={:?}\ntolerances={:?}\njacobians={:?}\ndurations={:?}\nmass_scaling_duration={}\n\
         mass_scalings={:?}\n",
        plan.static_scene,
        plan.explicit_scene,
        plan.target,
        plan.d0,
        plan.da_ratio,
        plan.d0_sweep,
        plan.d0_ref,
        plan.steps,
        plan.tolerances,
        plan.jacobians,
        plan.durations,
        plan.duration,
        plan.mass_scalings
    );
    std::fs::write(p, s).with_context(|| format!("writing {}", p.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measured_run_survives_its_record() {
        let dir = std::env::temp_dir().join(format!("ldpm-paper-acc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let m = Measured {
            status: "completed".into(),
            reason: String::new(),
            cpu: 1234.5678,
            wall: 1240.25,
            peak: 1175.3859372,
            dissipated: f64::NAN,
            increments: 45,
            iterations: 301,
            steps: 0,
            unknowns: 4701,
        };
        let set = vec!["solver.jacobian=fd".to_string()];
        common::write_record(&dir, "three_point_bending_quick", &set, &m.fields()).unwrap();
        let r = Measured::from_record(&dir, "three_point_bending_quick", &set).unwrap();
        assert_eq!((r.status.as_str(), r.reason.as_str()), ("completed", ""));
        assert_eq!((r.cpu, r.wall, r.peak), (m.cpu, m.wall, m.peak));
        // a run that did not reach the target keeps its NaN (written "NaN", read back as NaN)
        assert!(r.dissipated.is_nan());
        assert_eq!(
            (r.increments, r.iterations, r.steps, r.unknowns),
            (45, 301, 0, 4701)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
