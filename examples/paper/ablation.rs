//! The `ablation` part of `paper`: the talk's efficiency ablation on the three-point-bending beam
//! (`three_point_bending_small`, D = 50 mm, to 0.15 mm load-point displacement; `--quick`:
//! `three_point_bending_quick` to 0.05 mm), see `paper/README.md`.
//!
//! Rows in the talk's order, each adding one technique to the previous row: FD → AD → ColorAD →
//! views → static arrays → no bounds checks → symbolic LU reuse; then rows beyond the talk. Every
//! row is a set of `[solver]` keys on the same scene, run in a fresh child process
//! (`paper row-ablation <row>`), so that its peak RSS and the bytes its allocations requested
//! (counting global allocator) are its own. Rows too slow to reach the target run a fixed number
//! of increments and are scaled to the reference row's Newton iterations (said in the table).
//!
//! Same curve: every row's load at the control values it converged at is compared with the
//! reference row's curve (scene defaults) interpolated there; the largest difference relative
//! to the reference peak load must stay below [`CURVE_TOL`].

use crate::common::{self, Ctx, Measured, interpolate, mb, monotone, sig, write_table};
use anyhow::Context;

/// Largest accepted load difference at a common control value, relative to the reference peak.
/// Why 1 %: all rows solve the same equations to the same Newton tolerance (η_R = 1e-4, which alone
/// moves the load by ~1e-4 of its scale), but the arc-length steps adapt to each row's iteration
/// counts, so rows converge at different control values and damage is integrated over different
/// increments; comparing through the reference's piecewise-linear interpolant between increments
/// of up to ~8 % of the target adds an interpolation error of that order on the curved pre- and
/// post-peak branches. A different equilibrium path (another crack) changes the load by tens of
/// per cent past the peak, so 1 % separates the two.
pub const CURVE_TOL: f64 = 0.01;

/// One row of the ablation.
pub struct Row {
    pub id: &'static str,
    pub label: &'static str,
    /// The talk's step this row adds, or "beyond the talk".
    pub talk: &'static str,
    /// `[solver]` overrides (without the `solver.` prefix).
    pub keys: &'static [&'static str],
    /// The row this one changes (for the step speed-up).
    pub base: Option<&'static str>,
    /// Increments to run instead of reaching the target: (full, quick).
    pub limit: (Option<usize>, Option<usize>),
    /// `Some(reason)`: no counterpart in this code; not run.
    pub not_run: Option<&'static str>,
}

/// The LU of the talk's rows: faer's partial-pivoting sparse LU on COLAMD (the usual general
/// sparse LU, as Julia's `lu` of a sparse matrix), so that the last talk row isolates symbolic reuse.
const TALK_LU: [&str; 2] = ["ordering=colamd", "lu=auto"];

pub fn rows() -> Vec<Row> {
    vec![
        Row {
            id: "fd",
            label: "FD",
            talk: "FD",
            keys: &[
                "jacobian=fd",
                "element_access=copies",
                "symbolic_reuse=false",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: None,
            limit: (Some(1), Some(2)),
            not_run: None,
        },
        Row {
            id: "ad",
            label: "AD",
            talk: "AD",
            keys: &[
                "jacobian=ad",
                "duals=dynamic",
                "element_access=copies",
                "symbolic_reuse=false",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("fd"),
            limit: (Some(1), Some(1)),
            not_run: None,
        },
        Row {
            id: "colored",
            label: "ColorAD",
            talk: "ColorAD",
            keys: &[
                "jacobian=colored_ad",
                "duals=dynamic",
                "element_access=copies",
                "symbolic_reuse=false",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("ad"),
            limit: (Some(2), Some(3)),
            not_run: None,
        },
        Row {
            id: "views",
            label: "+ views",
            talk: "@views",
            keys: &[
                "jacobian=colored_ad",
                "duals=dynamic",
                "symbolic_reuse=false",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("colored"),
            limit: (Some(2), Some(3)),
            not_run: None,
        },
        Row {
            id: "static",
            label: "+ static arrays",
            talk: "StaticArrays",
            keys: &[
                "jacobian=colored_ad",
                "symbolic_reuse=false",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("views"),
            limit: (Some(30), None),
            not_run: None,
        },
        Row {
            id: "inbounds",
            label: "+ no bounds checks",
            talk: "@inbounds",
            keys: &[],
            base: Some("static"),
            limit: (None, None),
            not_run: Some(
                "no counterpart: the crate denies unsafe code, so there is no unchecked indexing \
                 to switch on; kernels work on fixed-size arrays and iterators, and the remaining \
                 checks (gather and scatter by DOF index) are not switchable",
            ),
        },
        Row {
            id: "symbolic",
            label: "+ symbolic LU reuse",
            talk: "symbolic LU",
            keys: &["jacobian=colored_ad", TALK_LU[0], TALK_LU[1]],
            base: Some("static"),
            limit: (Some(30), None),
            not_run: None,
        },
        Row {
            id: "best_coloring",
            label: "+ best coloring order",
            talk: "beyond the talk",
            keys: &[
                "jacobian=colored_ad",
                "coloring=best",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("symbolic"),
            limit: (Some(30), None),
            not_run: None,
        },
        Row {
            id: "element_tet",
            label: "element AD, tet mode",
            talk: "beyond the talk",
            keys: &[
                "jacobian=element_ad",
                "element_mode=tet",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("best_coloring"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "element_law",
            label: "element AD, law mode",
            talk: "beyond the talk",
            keys: &[
                "jacobian=element_ad",
                "element_mode=law",
                TALK_LU[0],
                TALK_LU[1],
            ],
            base: Some("element_tet"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "nd_multifrontal",
            label: "+ nested dissection + multifrontal",
            talk: "beyond the talk",
            keys: &["jacobian=element_ad", "element_mode=law"],
            base: Some("element_law"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "modified",
            label: "+ modified Newton",
            talk: "beyond the talk",
            keys: &["tangent=modified"],
            base: Some("nd_multifrontal"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "krylov",
            label: "Krylov tangent (instead)",
            talk: "beyond the talk",
            keys: &["tangent=krylov"],
            base: Some("nd_multifrontal"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "krylov_f32",
            label: "+ f32 lagged factors",
            talk: "beyond the talk",
            keys: &["tangent=krylov", "factor_precision=single"],
            base: Some("krylov"),
            limit: (None, None),
            not_run: None,
        },
        Row {
            id: "threads2",
            label: "threads = 2 (parallel residual)",
            talk: "beyond the talk",
            keys: &["threads=2"],
            base: Some("nd_multifrontal"),
            limit: (None, None),
            not_run: None,
        },
    ]
}

/// The reference row: the scene's defaults.
pub const REFERENCE: &str = "nd_multifrontal";

/// The target of `--smoke` runs (mm; pre-peak on the quick beam).
pub const SMOKE_TARGET: f64 = 0.01;

/// The scene of the ablation and its target.
pub fn scene(ctx: &Ctx) -> (&'static str, f64) {
    if ctx.smoke {
        ("three_point_bending_quick", SMOKE_TARGET)
    } else if ctx.quick {
        ("three_point_bending_quick", 0.05)
    } else {
        ("three_point_bending_small", 0.15)
    }
}

/// The scene text with its own Jacobian keys removed (each row sets its own; they were the
/// defaults, `element_ad` in law mode).
fn scene_text(name: &str) -> anyhow::Result<String> {
    let text = ldpm::scene::builtin::get(name).with_context(|| format!("no scene '{name}'"))?;
    Ok(text
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            !(t.starts_with("jacobian") || t.starts_with("element_mode"))
        })
        .map(|l| format!("{l}\n"))
        .collect())
}

/// Overrides every measured run shares: no VTU, plot or checkpoint output (timed runs measure
/// the solver, identically for every row).
pub fn quiet_outputs() -> Vec<String> {
    [
        "output.vtu_every=0",
        "output.plot=false",
        "output.checkpoint_every=0",
        "output.checkpoint_seconds=1e9",
    ]
    .map(String::from)
    .to_vec()
}

/// The increments a row is limited to at this size.
pub fn row_limit(ctx: &Ctx, row: &Row) -> Option<usize> {
    if ctx.smoke {
        row.limit.1.map(|_| 1)
    } else if ctx.quick {
        row.limit.1
    } else {
        row.limit.0
    }
}

/// `paper row-ablation <row>`: runs one row in this process and prints its [`Measured`] line.
pub fn child(ctx: &Ctx) -> anyhow::Result<()> {
    let id = ctx.args.first().context("row-ablation needs a row id")?;
    let all = rows();
    let row = all
        .iter()
        .find(|r| r.id == id)
        .with_context(|| format!("no ablation row '{id}'"))?;
    let (name, _) = scene(ctx);
    let mut set = quiet_outputs();
    if ctx.smoke {
        set.push(format!("experiment.target={SMOKE_TARGET}"));
    }
    set.extend(row.keys.iter().map(|k| format!("solver.{k}")));
    let limit = row_limit(ctx, row);
    if let Some(n) = limit {
        set.push(format!("solver.max_increments={n}"));
    }
    let dir = ctx.work.join("ablation").join(row.id);
    let m = common::measure_text(&scene_text(name)?, name, &set, &dir)?;
    common::print_measured(&m)
}

/// The largest `|P_row(c) − P_ref(c)| / P_peak,ref` over the row's converged points inside the
/// reference's control range, and the number of points compared.
///
/// The reference curve starts at the unloaded origin (zero load at zero control, an equilibrium of
/// every row), so that a row whose few increments all end before the reference's first converged
/// point is still compared, on the reference's first, elastic, segment.
pub fn curve_difference(row: &Measured, reference: &Measured) -> (f64, usize) {
    let (mut rx, mut ry) = monotone(&reference.control, &reference.load);
    if rx.first().is_some_and(|&c| c > 0.0) {
        rx.insert(0, 0.0);
        ry.insert(0, 0.0);
    }
    let peak = reference.peak_load.max(f64::MIN_POSITIVE);
    let mut worst = 0.0f64;
    let mut n = 0;
    for (&c, &p) in row.control.iter().zip(&row.load) {
        if c <= 0.0 {
            continue;
        }
        if let Some(q) = interpolate(&rx, &ry, c) {
            worst = worst.max((p - q).abs() / peak);
            n += 1;
        }
    }
    (worst, n)
}

/// A row's measured figures, extrapolated to the target where it ran a fixed number of increments.
pub struct Figures {
    pub time: f64,
    pub bytes: f64,
    /// `None`: measured to the target; `Some(k)`: scaled by k.
    pub scale: Option<f64>,
}

pub fn figures(m: &Measured, reference: &Measured, limited: bool) -> Figures {
    if !limited || m.iterations == 0 {
        return Figures {
            time: m.wall,
            bytes: m.bytes_allocated as f64,
            scale: None,
        };
    }
    let k = reference.iterations as f64 / m.iterations as f64;
    let setup_bytes = m.setup_bytes as f64;
    Figures {
        time: m.setup + (m.wall - m.setup) * k,
        bytes: setup_bytes + (m.bytes_allocated as f64 - setup_bytes) * k,
        scale: Some(k),
    }
}

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    let dir = ctx.part_dir("ablation")?;
    let (name, target) = scene(ctx);
    let all = rows();
    // The reference first: the other rows are checked against its curve and scaled to it.
    let mut measured: Vec<(&'static str, Measured)> = Vec::new();
    let order = std::iter::once(REFERENCE).chain(
        all.iter()
            .filter(|r| r.id != REFERENCE && r.not_run.is_none())
            .map(|r| r.id),
    );
    for id in order {
        let t = std::time::Instant::now();
        let m = common::run_child(ctx, "row-ablation", &[id.to_string()])?;
        println!(
            "  {id:<16} {:>9} s measured ({} increments, {} iterations, status {}) in {:.1} s",
            sig(m.wall, 3),
            m.increments,
            m.iterations,
            m.status,
            t.elapsed().as_secs_f64()
        );
        measured.push((id, m));
    }
    let get = |id: &str| measured.iter().find(|(i, _)| *i == id).map(|(_, m)| m);
    let reference = get(REFERENCE).context("reference row")?.clone();
    let mut figs: Vec<(&'static str, Figures)> = Vec::new();
    for r in &all {
        if let Some(m) = get(r.id) {
            let limited = row_limit(ctx, r).is_some();
            figs.push((r.id, figures(m, &reference, limited)));
        }
    }
    let fig = |id: &str| figs.iter().find(|(i, _)| *i == id).map(|(_, f)| f);
    let t_fd = fig("fd").map(|f| f.time);
    let header = [
        "row",
        "step",
        "talk step",
        "solver keys",
        "time to target (s)",
        "measured",
        "time per Jacobian (ms)",
        "Jacobians",
        "bytes allocated (MB)",
        "of which setup (MB)",
        "peak RSS (MB)",
        "increments",
        "iterations",
        "speed-up vs FD",
        "step speed-up",
        "step vs row",
        "max |ΔP|/P_peak",
        "same curve",
        "status",
    ];
    let mut cells = Vec::new();
    let mut bars = Vec::new();
    let mut mem_bars = Vec::new();
    for (i, r) in all.iter().enumerate() {
        let keys = if r.keys.is_empty() {
            "—".to_string()
        } else {
            r.keys.join(" ")
        };
        let (Some(m), Some(f)) = (get(r.id), fig(r.id)) else {
            let why = r.not_run.unwrap_or("not run");
            cells.push(vec![
                (i + 1).to_string(),
                r.label.into(),
                r.talk.into(),
                keys,
                "—".into(),
                format!("not run: {why}"),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
            ]);
            bars.push((r.label.to_string(), f64::NAN));
            mem_bars.push((r.label.to_string(), f64::NAN));
            continue;
        };
        let measured_how = match f.scale {
            None => "to the target".to_string(),
            Some(k) => format!(
                "{} increments ({} iterations), scaled ×{} to the reference's {} iterations",
                m.increments,
                m.iterations,
                sig(k, 3),
                reference.iterations
            ),
        };
        let per_jac = if m.jacobians > 0 {
            1e3 * m.jacobian_seconds / m.jacobians as f64
        } else {
            f64::NAN
        };
        let speedup = t_fd.map_or(f64::NAN, |t| t / f.time);
        let step = r.base.and_then(&fig).map_or(f64::NAN, |b| b.time / f.time);
        let (diff, n) = curve_difference(m, &reference);
        let same = if n == 0 {
            "no common point".to_string()
        } else if diff <= CURVE_TOL {
            format!("yes ({n} points)")
        } else {
            format!("NO ({n} points)")
        };
        cells.push(vec![
            (i + 1).to_string(),
            r.label.into(),
            r.talk.into(),
            keys,
            sig(f.time, 3),
            measured_how,
            sig(per_jac, 3),
            m.jacobians.to_string(),
            mb(f.bytes),
            mb(m.setup_bytes as f64),
            mb(m.peak_rss as f64),
            m.increments.to_string(),
            m.iterations.to_string(),
            sig(speedup, 3),
            sig(step, 3),
            r.base
                .and_then(|b| all.iter().position(|x| x.id == b))
                .map_or("—".into(), |k| (k + 1).to_string()),
            format!("{diff:.2e}"),
            same,
            m.status.clone(),
        ]);
        bars.push((r.label.to_string(), f.time));
        mem_bars.push((r.label.to_string(), f.bytes / 1e6));
    }
    write_table(
        &dir.join("ablation.csv"),
        &dir.join("ablation.md"),
        &header,
        &cells,
    )?;
    // Notes under the Markdown table: scene, machine, check.
    let md = dir.join("ablation.md");
    let mut text = std::fs::read_to_string(&md)?;
    text.push_str(&format!(
        "\nScene `{name}` to {target} mm load-point displacement ({} unknowns); machine: {}. \
         Reference row (curve check, scaling): `{REFERENCE}` ({} increments, {} iterations). \
         Same curve: max |ΔP|/P_peak ≤ {CURVE_TOL} at the row's converged control values. \
         Speed-ups are ratios of the times in this table. Time and bytes of a row that ran a \
         fixed number of increments: mesh and setup as measured, the rest scaled by the \
         reference's Newton iterations over the row's. Bytes allocated: every allocation the run \
         requested (counting global allocator), setup included. Wall times on a shared machine \
         are noisy.\n",
        reference.unknowns,
        common::machine(),
        reference.increments,
        reference.iterations
    ));
    std::fs::write(&md, text)?;
    common::write_bar_svg(
        &dir.join("ablation_time.svg"),
        &format!("Time to {target} mm, {name}"),
        "wall time to the target, s",
        &bars,
        true,
    )?;
    common::write_bar_svg(
        &dir.join("ablation_bytes.svg"),
        &format!("Bytes allocated to {target} mm, {name}"),
        "bytes allocated, MB",
        &mem_bars,
        true,
    )?;
    // The curves themselves, for the eye.
    let series: Vec<(String, Vec<f64>, Vec<f64>)> = measured
        .iter()
        .map(|(id, m)| (id.to_string(), m.control.clone(), m.load.clone()))
        .collect();
    let panel = ldpm::io::plot::Panel {
        title: "Load–deflection of every ablation row",
        x_label: "load-point displacement (mm)",
        y_label: "load (N)",
        series: series
            .iter()
            .map(|(l, x, y)| ldpm::io::plot::Series { label: l, x, y })
            .collect(),
    };
    ldpm::io::plot::write_plot(
        &dir.join("ablation_curves.png"),
        &dir.join("ablation_curves.svg"),
        &[panel],
    )?;
    Ok(())
}
