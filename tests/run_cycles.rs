//! Unloading–reloading cycles under displacement control through `ldpm run` (`[experiment] cycles`):
//! the run turns exactly at each goal, unloads below the virgin curve (damage is remembered), and
//! rejoins the monotonic curve after reloading past the turn.

use ldpm::io::response::read_response;
use std::path::PathBuf;
use std::process::Command;

fn run(tag: &str, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let out: PathBuf =
        std::env::temp_dir().join(format!("ldpm-cycles-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut args = vec![
        "run",
        "three_point_bending_quick",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "solver.stepper=displacement",
    ];
    args.extend(extra);
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm"))
        .args(&args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = read_response(&out.join("response.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    r
}

/// Linear interpolation of `y(x)` on a monotone increasing table.
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let k = xs.windows(2).position(|w| w[0] <= x && x <= w[1]).unwrap();
    let t = (x - xs[k]) / (xs[k + 1] - xs[k]);
    ys[k] + t * (ys[k + 1] - ys[k])
}

#[test]
fn displacement_cycles_turn_on_the_goals_and_remember_damage() {
    let (head, rows) = run(
        "cycle",
        &[
            "--set",
            "experiment.target=0.03",
            "--set",
            "experiment.cycles=[0.01, 0.05]",
        ],
    );
    let (_, mono) = run("mono", &[]);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (c, l) = (col("control"), col("load"));
    let ctl: Vec<f64> = rows.iter().map(|r| r[c]).collect();
    let load: Vec<f64> = rows.iter().map(|r| r[l]).collect();
    // Turning points: the control is a prescribed displacement, so the step that would pass a
    // goal is shortened onto it (exact up to the rounding of λ·rate, 1e-12 relative).
    let top = ctl.iter().position(|&x| (x - 0.03).abs() < 1e-12 * 0.03);
    let bottom = ctl.iter().position(|&x| (x - 0.01).abs() < 1e-12 * 0.01);
    let (Some(top), Some(bottom)) = (top, bottom) else {
        panic!("no turn at 0.03 and 0.01: {ctl:?}")
    };
    assert!(top < bottom, "{ctl:?}");
    assert!((ctl.last().unwrap() - 0.05).abs() < 1e-12 * 0.05, "{ctl:?}");
    // Monotone segments: up to the top, down to the bottom, up to the end.
    let up = |a: usize, b: usize| (a..b).all(|k| ctl[k + 1] > ctl[k]);
    assert!(up(0, top) && (top..bottom).all(|k| ctl[k + 1] < ctl[k]) && up(bottom, ctl.len() - 1));
    // Unloading: the load falls with the control, and at the bottom of the cycle it lies below the
    // virgin curve at the same control (the damage of the loading branch is kept; a model that
    // forgot it would retrace the virgin curve). Measured: 276 N against 690 N.
    assert!((top..bottom).all(|k| load[k + 1] < load[k]), "{load:?}");
    let virgin = interp(&ctl[..=top], &load[..=top], 0.01);
    assert!(
        load[bottom] < 0.8 * virgin,
        "{} vs virgin {virgin}",
        load[bottom]
    );
    // Reloading past the turn rejoins the monotonic curve: the load at 0.05 mm agrees with the
    // uncycled run's to 1 % (the two runs take different increments through the cracking, which
    // shifts the discrete facet histories slightly; measured difference 3e-6 relative).
    let end_mono = mono.last().unwrap()[l];
    let end = *load.last().unwrap();
    eprintln!("load at 0.05 mm: cycled {end}, monotonic {end_mono}");
    assert!((end / end_mono - 1.0).abs() < 0.01, "{end} vs {end_mono}");
}
