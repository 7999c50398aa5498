//! The `compression` part of `paper`: the unconfined-compression cube of the talk's
//! unconfined-compression set past its peak, by three solvers on the same mesh and seed — the
//! static arc-length solver (`unconfined_compression_quick`), implicit dynamics
//! (`unconfined_compression_implicit_quick`, Newmark trapezoidal rule, `ldpm::solve::implicit`)
//! and the explicit central-difference solver (`unconfined_compression_explicit_quick`), both
//! dynamic solvers with the platens at 9.5 mm/s — with bonded and with sliding platens
//! (docs/hard-cases.md, the compression rows). It is not in the talk: it shows where the static
//! solver stops on this lattice (local snap-backs of facets that soften faster than they unload)
//! and what the two dynamic solvers that pass the peak cost.
//!
//! The cube is the 30 mm test cube at every size (a larger cube under implicit dynamics takes
//! hours); targets 0.045 mm (bonded) and 0.0315 mm (sliding); `--quick` the sliding platens
//! only (about 2.5 min), `--smoke` both to 0.012 mm. The runs are measured in this process (wall
//! time of the whole run; no peak RSS). Per run:
//! status, peak load and where, the last load over the peak (below 1: the softening branch was
//! reached), steps (increments, time steps or explicit steps), Newton iterations and wall time,
//! in `compression.{csv,md}`; the load–shortening curves in `compression.png`.

use crate::ablation::quiet_outputs;
use crate::accuracy::figures::{self, Chart, Curve};
use crate::common::{self, Ctx, Measured, sig, write_table};

/// Platen speed of the dynamic runs, mm/s (the shipped implicit scene's).
const VELOCITY: f64 = 9.5;

/// (platens, target in mm).
fn cases(ctx: &Ctx) -> Vec<(&'static str, f64)> {
    if ctx.smoke {
        vec![("bonded", 0.012), ("sliding", 0.012)]
    } else if ctx.quick {
        vec![("sliding", 0.0315)]
    } else {
        vec![("bonded", 0.045), ("sliding", 0.0315)]
    }
}

/// (solver label, built-in scene, extra overrides).
fn solvers() -> [(&'static str, &'static str, Vec<String>); 3] {
    [
        ("static arc-length", "unconfined_compression_quick", vec![]),
        (
            "implicit dynamics",
            "unconfined_compression_implicit_quick",
            vec![format!("solver.velocity={VELOCITY}")],
        ),
        (
            "explicit",
            "unconfined_compression_explicit_quick",
            vec![format!("solver.velocity={VELOCITY}")],
        ),
    ]
}

/// At most `n` points of the curve, evenly by index, the last one kept.
fn thin(c: &[f64], p: &[f64], n: usize) -> Vec<(f64, f64)> {
    let every = c.len().div_ceil(n).max(1);
    let mut v: Vec<(f64, f64)> = c
        .iter()
        .zip(p)
        .step_by(every)
        .map(|(&x, &y)| (x, y / 1000.0))
        .collect();
    if let (Some(&x), Some(&y)) = (c.last(), p.last())
        && v.last().is_none_or(|l| l.0 != x)
    {
        v.push((x, y / 1000.0));
    }
    v
}

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    let dir = ctx.part_dir("compression")?;
    let mut rows = Vec::new();
    let mut charts = Vec::new();
    for (platens, target) in cases(ctx) {
        let mut curves = Vec::new();
        for (k, (label, scene, extra)) in solvers().into_iter().enumerate() {
            let mut set = quiet_outputs();
            set.push(format!("experiment.target={target}"));
            set.push(format!("experiment.platens=\"{platens}\""));
            set.extend(extra);
            let work = ctx
                .work
                .join("compression")
                .join(format!("{platens}_{}", label.replace(' ', "_")));
            let m: Measured = common::measure_scene(scene, &set, &work)?;
            println!(
                "{platens}, {label}: {} at {:.4} mm, peak {:.2} kN at {:.4} mm, {:.1} s",
                m.status,
                m.final_control,
                m.peak_load / 1000.0,
                m.peak_control,
                m.wall
            );
            let last = m.load.last().copied().unwrap_or(0.0);
            let steps = if m.steps > 0 { m.steps } else { m.increments };
            rows.push(vec![
                platens.to_string(),
                label.to_string(),
                m.status.clone(),
                sig(m.peak_load / 1000.0, 4),
                sig(m.peak_control, 4),
                sig(m.final_control, 4),
                sig(last / m.peak_load.max(f64::MIN_POSITIVE), 3),
                steps.to_string(),
                m.iterations.to_string(),
                sig(m.wall, 3),
                m.reason.clone(),
            ]);
            curves.push(Curve {
                label: label.to_string(),
                points: thin(&m.control, &m.load, 300),
                colour: k,
                line: true,
                reference: false,
            });
        }
        // the static curve last, drawn over the dynamic ones that it follows to its stop
        curves.reverse();
        charts.push(Chart {
            title: format!("30 mm cube, {platens} platens, talk's UC set"),
            x_label: "shortening, mm".into(),
            y_label: "load, kN".into(),
            curves,
        });
    }
    write_table(
        &dir.join("compression.csv"),
        &dir.join("compression.md"),
        &[
            "platens",
            "solver",
            "status",
            "peak kN",
            "at mm",
            "last mm",
            "last / peak",
            "steps",
            "Newton iterations",
            "wall s",
            "reason",
        ],
        &rows,
    )?;
    figures::draw(
        &dir.join("compression.png"),
        &charts,
        (640, 480),
        false,
        false,
    )?;
    println!("compression: {}", dir.display());
    Ok(())
}
