//! `paper`: regenerates everything under `paper/results/` from the shipped scenes and seeds.
//!
//! Run: `cargo run --release --example paper -- all [--quick] [--out paper/results]`, or one part:
//! `ablation`, `explicit`, `accuracy`, `validation`, `compression`. `--quick` runs every part at a size that
//! finishes in a few minutes (written under `paper/results/quick/`); without it the full study
//! runs (see `paper/README.md` for each part's runtime). `--smoke` (used by
//! `tests/paper_quick.rs`) cuts the quick size further, to check the harness and its tables.
//! `--jobs N` runs N of the accuracy or validation part's runs at once (each measured by its own
//! thread's CPU time); `--resume` makes those two parts keep the runs an earlier, cut-off study
//! finished (each run's record is written as it ends). Each part writes CSV and Markdown tables
//! and PNG/SVG figures into its own
//! folder, and nothing under `paper/results/` is hand-edited.

mod ablation;
mod accuracy;
// Shared helpers: not every part uses each of them.
#[allow(dead_code)]
mod common;
mod compression;
mod explicit;
mod validation;

use std::path::PathBuf;

use anyhow::{Context, bail};

/// Every allocation is counted, so that each measured row reports the bytes it allocated.
#[global_allocator]
static ALLOC: common::Counting = common::Counting;

const PARTS: &[&str] = &[
    "ablation",
    "explicit",
    "accuracy",
    "validation",
    "compression",
];

fn usage() -> String {
    format!(
        "usage: paper <all|{}> [--quick | --smoke] [--out DIR] [--jobs N] [--resume]",
        PARTS.join("|")
    )
}

fn main() -> anyhow::Result<()> {
    // The library's commit as the program starts, before a long study lets the tree change.
    let _ = common::library_commit();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut what: Option<String> = None;
    let mut quick = false;
    let mut smoke = false;
    let mut out: Option<PathBuf> = None;
    let mut jobs = 1usize;
    let mut resume = false;
    let mut rest = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--smoke" => smoke = true,
            "--resume" => resume = true,
            "--out" => out = Some(PathBuf::from(it.next().context("--out needs a directory")?)),
            "--jobs" => {
                let n = it.next().context("--jobs needs a number")?;
                jobs = n
                    .parse()
                    .ok()
                    .filter(|&j: &usize| (1..=64).contains(&j))
                    .with_context(|| format!("--jobs: '{n}' is not a whole number in 1..=64"))?;
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            _ if what.is_none() => what = Some(a.clone()),
            _ => rest.push(a.clone()),
        }
    }
    let what = what.unwrap_or_else(|| "all".into());
    let mut ctx = common::Ctx::with_smoke(quick, smoke, out, rest)?;
    ctx.jobs = jobs;
    ctx.resume = resume;
    let parts: Vec<&str> = match what.as_str() {
        "all" => PARTS.to_vec(),
        p if PARTS.contains(&p) => vec![p],
        // Child-process entry points (one measured row per process), see `common`.
        p if common::is_child(p) => return common::child(&ctx, p),
        p => bail!("unknown part '{p}'; {}", usage()),
    };
    for p in parts {
        let t = std::time::Instant::now();
        let size = if ctx.smoke {
            "smoke"
        } else if ctx.quick {
            "quick"
        } else {
            "full"
        };
        println!("== {p} ({size})");
        match p {
            "ablation" => ablation::run(&ctx),
            "explicit" => explicit::run(&ctx),
            "accuracy" => accuracy::run(&ctx),
            "validation" => validation::run(&ctx),
            "compression" => compression::run(&ctx),
            _ => unreachable!(),
        }
        .with_context(|| format!("part '{p}'"))?;
        println!("== {p}: {:.1} s", t.elapsed().as_secs_f64());
    }
    Ok(())
}
