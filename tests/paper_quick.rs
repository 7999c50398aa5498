//! The `paper` command's ablation and explicit parts at their `--smoke` size (the quick beam to a
//! pre-peak 0.01 mm, the slow rows cut to one increment, two explicit settings), into a temporary
//! folder; then the tables are parsed and their invariants checked: the ablation rows in the
//! talk's order, every run row on the reference curve, speed-ups equal to the ratios of the
//! tabulated times, the explicit criterion column consistent with its numbers, and every file
//! `paper/README.md` names present under `paper/`.
//!
//! The example binary is `target/release/examples/paper`, built by `cargo test --release` (which
//! builds the examples) or `cargo build --release --example paper`. A missing binary fails the
//! test with that instruction; nothing is skipped.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn paper_binary() -> PathBuf {
    // tests run from target/<profile>/deps/; examples live in target/<profile>/examples/
    let exe = std::env::current_exe().unwrap();
    let profile = exe.parent().and_then(Path::parent).unwrap();
    let bin = profile.join("examples").join("paper");
    assert!(
        bin.exists(),
        "{} is missing: run `cargo test --release` (builds the examples) or `cargo build \
         --release --example paper` first",
        bin.display()
    );
    bin
}

fn run_part(part: &str, out: &Path) {
    let o = Command::new(paper_binary())
        .args([part, "--smoke", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "paper {part} --smoke failed: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A CSV table as rows of named cells.
fn table(path: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            assert_eq!(rec.len(), header.len(), "{}: ragged row", path.display());
            header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    let v = row.get(col).unwrap_or_else(|| panic!("no column {col}"));
    v.parse()
        .unwrap_or_else(|_| panic!("column {col}: '{v}' is not a number"))
}

/// Cells carry 3 significant digits; a ratio of two rounded cells differs from the rounded ratio
/// of the exact values by at most ~3 half-units of the third digit (≤ 1.5 %).
const ROUNDING: f64 = 0.02;

fn check_ablation(dir: &Path) {
    let rows = table(&dir.join("ablation.csv"));
    let talk: Vec<&str> = rows
        .iter()
        .take(7)
        .map(|r| r["talk step"].as_str())
        .collect();
    assert_eq!(
        talk,
        [
            "FD",
            "AD",
            "ColorAD",
            "@views",
            "StaticArrays",
            "@inbounds",
            "symbolic LU"
        ],
        "the talk's order"
    );
    assert!(rows.len() > 7, "rows beyond the talk");
    let fd_time = num(&rows[0], "time to target (s)");
    let mut run_rows = 0;
    for r in &rows {
        if r["measured"].starts_with("not run") {
            assert!(r["measured"].contains("no counterpart"), "{r:?}");
            continue;
        }
        run_rows += 1;
        assert!(
            r["same curve"].starts_with("yes"),
            "row {} leaves the reference curve: {}",
            r["step"],
            r["max |ΔP|/P_peak"]
        );
        let t = num(r, "time to target (s)");
        assert!(t > 0.0);
        let s = num(r, "speed-up vs FD");
        assert!(
            (s - fd_time / t).abs() <= ROUNDING * s,
            "row {}: speed-up {s} is not {fd_time}/{t}",
            r["step"]
        );
        if r["step vs row"] != "—" {
            let k: usize = r["step vs row"].parse().unwrap();
            let base = &rows[k - 1];
            let tb = num(base, "time to target (s)");
            let st = num(r, "step speed-up");
            assert!(
                (st - tb / t).abs() <= ROUNDING * st,
                "row {}: step speed-up {st} is not {tb}/{t}",
                r["step"]
            );
        }
        let limited = r["measured"].contains("scaled");
        let status = r["status"].as_str();
        assert!(
            if limited {
                status == "stopped"
            } else {
                status == "completed"
            },
            "row {}: status {status} ({})",
            r["step"],
            r["measured"]
        );
        assert!(num(r, "Jacobians") >= 1.0 && num(r, "time per Jacobian (ms)") > 0.0);
        assert!(num(r, "bytes allocated (MB)") > 0.0 && num(r, "peak RSS (MB)") > 0.0);
    }
    assert_eq!(
        run_rows,
        rows.len() - 1,
        "only the @inbounds row is not run"
    );
    for f in [
        "ablation.md",
        "ablation_time.svg",
        "ablation_bytes.svg",
        "ablation_curves.png",
        "ablation_curves.svg",
    ] {
        let p = dir.join(f);
        assert!(
            std::fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false),
            "{} missing or empty",
            p.display()
        );
    }
}

fn check_explicit(dir: &Path) {
    let sweep = table(&dir.join("explicit_sweep.csv"));
    assert!(sweep.len() >= 2);
    let mut any = false;
    for r in &sweep {
        let (e, p) = (num(r, "NRMSE (%)"), num(r, "peak error (%)"));
        assert!(
            e.is_finite() && p.is_finite() && num(r, "points") >= 2.0,
            "{r:?}"
        );
        let meets = e < 3.0 && p < 2.0 && r["status"] == "completed";
        assert_eq!(r["meets criterion"] == "yes", meets, "{r:?}");
        any |= meets;
        assert!(num(r, "steps") > 0.0 && num(r, "wall (s)") > 0.0);
    }
    let cmp = table(&dir.join("static_vs_explicit.csv"));
    assert!(cmp[0]["solver"].starts_with("static (displacement"));
    assert!(cmp[1]["solver"].starts_with("static (arc-length"));
    if any {
        assert_eq!(cmp.len(), 5);
        let te = num(&cmp[2], "wall (s)");
        for (s, r) in [(0, 3), (1, 4)] {
            let ts = num(&cmp[s], "wall (s)");
            let ratio: f64 = cmp[r]["wall (s)"]
                .split_whitespace()
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!(
                (ratio - ts / te).abs() <= ROUNDING * ratio,
                "{ratio} vs {ts}/{te}"
            );
        }
        // The chosen setting is the cheapest that meets the criterion.
        let cheapest = sweep
            .iter()
            .filter(|r| r["meets criterion"] == "yes")
            .map(|r| num(r, "wall (s)"))
            .fold(f64::INFINITY, f64::min);
        assert_eq!(te, cheapest);
    } else {
        assert!(cmp[2]["setting"].contains("no swept setting"));
    }
    for f in [
        "explicit_sweep.md",
        "static_vs_explicit.md",
        "explicit_criterion.png",
        "explicit_criterion.svg",
        "explicit_curves.png",
        "explicit_curves.svg",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
}

#[test]
fn smoke_ablation_and_explicit_tables_hold_their_invariants() {
    let out = std::env::temp_dir().join(format!("ldpm-paper-smoke-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_part("ablation", &out);
    check_ablation(&out.join("ablation"));
    run_part("explicit", &out);
    check_explicit(&out.join("explicit"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn every_file_the_paper_readme_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("paper");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let mut named = 0;
    for word in readme.split(|c: char| c.is_whitespace() || "()[]`<>|,".contains(c)) {
        let w = word.trim_end_matches(['.', ':', ';']);
        if w.starts_with("results/")
            && [".png", ".svg", ".csv", ".md"]
                .iter()
                .any(|e| w.ends_with(e))
        {
            named += 1;
            assert!(
                root.join(w).exists(),
                "paper/README.md names {w}, which is missing"
            );
        }
    }
    assert!(named > 0, "paper/README.md names no result file");
}

/// `paper compression --smoke` (the quick cube to 0.012 mm, just past where the static solver
/// stops): six rows, both platens × (static, implicit, explicit) in that order; the static rows
/// stop typed short of the target (the local snap-backs of docs/hard-cases.md), the two dynamic
/// rows complete and agree on the peak within 1 % (the same equations of motion at the same
/// platen speed, before the peak: `tests/implicit_dynamics.rs` bounds their curves by 1 %); the
/// implicit rows count their Newton iterations, the explicit ones none; the figure is written.
#[test]
fn smoke_compression_table_holds_its_invariants() {
    let out = std::env::temp_dir().join(format!("ldpm-paper-compr-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_part("compression", &out);
    let dir = out.join("compression");
    let rows = table(&dir.join("compression.csv"));
    let order: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r["platens"].clone(), r["solver"].clone()))
        .collect();
    let mut expected = Vec::new();
    for p in ["bonded", "sliding"] {
        for s in ["static arc-length", "implicit dynamics", "explicit"] {
            expected.push((p.to_string(), s.to_string()));
        }
    }
    assert_eq!(order, expected);
    let num = |r: &HashMap<String, String>, k: &str| -> f64 {
        r[k].parse()
            .unwrap_or_else(|_| panic!("{k}: '{}' is not a number", r[k]))
    };
    for w in rows.chunks(3) {
        let (st, im, ex) = (&w[0], &w[1], &w[2]);
        assert_eq!(st["status"], "stopped", "{st:?}");
        assert!(!st["reason"].is_empty());
        assert!(num(st, "peak kN") < num(ex, "peak kN"), "{st:?} vs {ex:?}");
        for d in [im, ex] {
            assert_eq!(d["status"], "completed", "{d:?}");
            assert!(
                (num(d, "last mm") - 0.012).abs() <= 1e-3 * 0.012 + 1e-5,
                "{d:?}"
            );
        }
        let (pi, pe) = (num(im, "peak kN"), num(ex, "peak kN"));
        assert!(
            (pi - pe).abs() <= 0.01 * pe,
            "implicit {pi} vs explicit {pe}"
        );
        assert!(num(im, "Newton iterations") >= num(im, "steps"));
        assert_eq!(num(ex, "Newton iterations"), 0.0);
        assert!(num(ex, "steps") > num(im, "steps"));
    }
    for f in ["compression.md", "compression.png"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&out);
}
