//! Fuzzing of the input readers: `cargo run --release --example fuzz_inputs -- [CASES] [SEED]`
//! (default 100000 cases, seed 1). The generators of `tests/support/fuzz_corpus.rs` produce
//! malformed scenes with `--set` overrides, node/tet CSV pairs, Matrix Market files and damaged
//! Workbench families in turn; each is fed to the library reader. Prints the cases, cases per
//! second, the slowest case and every case that panicked (its input, for a regression test).

#[path = "../tests/support/fuzz_corpus.rs"]
mod corpus;

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let cases: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &key),
    );
    let dir = std::env::temp_dir().join(format!("ldpm-fuzz-example-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    std::panic::set_hook(Box::new(|_| {}));
    let names = [
        "scene + --set",
        "node/tet CSV",
        "Matrix Market",
        "Workbench",
    ];
    let mut count = [0usize; 4];
    let mut seconds = [0.0f64; 4];
    let mut slowest = (0.0f64, String::new());
    let mut failures: Vec<String> = Vec::new();
    let t0 = Instant::now();
    for i in 0..cases {
        let kind = i % 4;
        let t = Instant::now();
        let (input, r) = match kind {
            0 => {
                let c = corpus::scene_case()
                    .new_tree(&mut runner)
                    .unwrap()
                    .current();
                let r = catch_unwind(AssertUnwindSafe(|| corpus::run_scene(&c)));
                (format!("{c:?}"), r)
            }
            1 => {
                let c = corpus::mesh_case().new_tree(&mut runner).unwrap().current();
                let r = catch_unwind(AssertUnwindSafe(|| corpus::run_mesh(&dir, &c)));
                (format!("{c:?}"), r)
            }
            2 => {
                let c = corpus::mtx_case().new_tree(&mut runner).unwrap().current();
                let r = catch_unwind(AssertUnwindSafe(|| corpus::run_mtx(&dir, &c)));
                (format!("{c:?}"), r)
            }
            _ => {
                let c = corpus::workbench_case()
                    .new_tree(&mut runner)
                    .unwrap()
                    .current();
                let r = catch_unwind(AssertUnwindSafe(|| corpus::run_workbench(&dir, &c)));
                (format!("{c:?}"), r)
            }
        };
        let dt = t.elapsed().as_secs_f64();
        count[kind] += 1;
        seconds[kind] += dt;
        if dt > slowest.0 {
            slowest = (
                dt,
                format!(
                    "{}: {}",
                    names[kind],
                    input.chars().take(300).collect::<String>()
                ),
            );
        }
        if r.is_err() {
            failures.push(format!("{}: {input}", names[kind]));
        }
    }
    let total = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "fuzz_inputs: {cases} cases (seed {seed}) in {total:.2} s: {:.0} cases/s",
        cases as f64 / total
    );
    for k in 0..4 {
        println!(
            "  {:14} {:>8} cases, {:>9.0} cases/s",
            names[k],
            count[k],
            count[k] as f64 / seconds[k].max(1e-12)
        );
    }
    println!("  slowest case {:.4} s ({})", slowest.0, slowest.1);
    println!("  failures (panics): {}", failures.len());
    for f in failures.iter().take(20) {
        println!("    {f}");
    }
    if !failures.is_empty() {
        std::process::exit(1);
    }
}
