//! Fuzz smoke run: generated malformed scenes, `--set` overrides, node/tet CSV, Matrix Market files
//! and Workbench tables fed to the library readers (no process per case). A case fails on a panic;
//! the readers' bounds keep the allocations proportional to the input, and each case must return
//! within the test's time. `cargo run --release --example fuzz_inputs -- 100000` runs the same
//! generators at any number of cases and prints the figures.

#[path = "support/fuzz_corpus.rs"]
mod corpus;

use proptest::prelude::*;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpm-fuzz-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn scenes_and_overrides_never_panic(case in corpus::scene_case()) {
        corpus::run_scene(&case);
    }

    #[test]
    fn mesh_csv_never_panics(case in corpus::mesh_case()) {
        corpus::run_mesh(&scratch("csv"), &case);
    }

    #[test]
    fn matrix_market_never_panics(case in corpus::mtx_case()) {
        corpus::run_mtx(&scratch("mtx"), &case);
    }

    #[test]
    fn workbench_tables_never_panic(case in corpus::workbench_case()) {
        corpus::run_workbench(&scratch("wb"), &case);
    }
}
