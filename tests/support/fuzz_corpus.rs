//! Generated malformed inputs for the scene parser, `--set` overrides and the mesh-file readers
//! (node/tet CSV, Matrix Market, Chrono Workbench tables), and the library calls they are fed to.
//! Shared by `tests/fuzz_inputs.rs` (a few hundred cases) and `examples/fuzz_inputs.rs` (any
//! number, with figures). A case passes when the call returns (Ok or Err) without a panic; the
//! readers' bounds keep every allocation proportional to the input.

#![allow(dead_code)]

use proptest::prelude::*;
use std::path::Path;

/// Valid starting points: every shipped test-size scene.
pub const SCENES: [&str; 3] = [
    include_str!("../../examples/scenes/three_point_bending_quick.toml"),
    include_str!("../../examples/scenes/unconfined_compression_quick.toml"),
    include_str!("../../examples/scenes/three_point_bending_explicit_quick.toml"),
];

/// Values that break parsers and arithmetic.
const NASTY: [&str; 24] = [
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "18446744073709551615",
    "-9223372036854775808",
    "4294967296",
    "\"\"",
    "\"x\"",
    "[]",
    "[1e308, 1e308, 1e308]",
    "{}",
    "[[]]",
    "true",
    "0.001",
    "1e-6",
    "[1, 2, 3, 4]",
];

/// One edit of a text.
#[derive(Clone, Debug)]
pub enum Edit {
    /// Replace the `k`-th number-like token by a nasty value.
    Value(usize, usize),
    DeleteLine(usize),
    DuplicateLine(usize),
    Truncate(usize),
    Insert(usize, String),
    SwapLines(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0..NASTY.len()).prop_map(|(k, v)| Edit::Value(k, v)),
        1 => any::<usize>().prop_map(Edit::DeleteLine),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => (any::<usize>(), "[\\[\\]=\"{},.#a-z0-9 \n\t\u{0}-\u{7f}]{0,12}").prop_map(|(k, s)| Edit::Insert(k, s)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
    ]
}

/// Applies edits to `text`.
pub fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match e {
            Edit::Value(k, v) => {
                let spans: Vec<(usize, usize)> = number_spans(&s);
                if !spans.is_empty() {
                    let (a, b) = spans[k % spans.len()];
                    s.replace_range(a..b, NASTY[*v]);
                }
            }
            Edit::DeleteLine(k) | Edit::DuplicateLine(k) => {
                let mut lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let i = k % lines.len();
                    if matches!(e, Edit::DeleteLine(_)) {
                        lines.remove(i);
                    } else {
                        lines.insert(i, lines[i]);
                    }
                }
                s = lines.join("\n");
            }
            Edit::Truncate(k) => {
                let mut i = k % (s.len() + 1);
                while !s.is_char_boundary(i) {
                    i -= 1;
                }
                s.truncate(i);
            }
            Edit::Insert(k, t) => {
                let mut i = k % (s.len() + 1);
                while !s.is_char_boundary(i) {
                    i -= 1;
                }
                s.insert_str(i, t);
            }
            Edit::SwapLines(a, b) => {
                let mut lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let n = lines.len();
                    lines.swap(a % n, b % n);
                }
                s = lines.join("\n");
            }
        }
    }
    s
}

fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let a = i;
            while i < b.len()
                && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'-' || b[i] == b'+')
            {
                i += 1;
            }
            out.push((a, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Keys an override may target.
const KEYS: [&str; 16] = [
    "seed",
    "particles.d0",
    "particles.da",
    "particles.fuller_n",
    "particles.boundary_spacing",
    "specimen.size",
    "specimen.depth",
    "specimen.shape",
    "material.params",
    "material.law",
    "solver.tolerance",
    "solver.jacobian",
    "limits.max_memory_gb",
    "experiment.target",
    "supports.0.fix",
    "a..b",
];

/// A scene text and its overrides.
pub fn scene_case() -> impl Strategy<Value = (String, Vec<String>)> {
    (
        0..SCENES.len(),
        prop::collection::vec(edit(), 0..4),
        prop::collection::vec((0..KEYS.len(), 0..NASTY.len(), any::<bool>()), 0..3),
    )
        .prop_map(|(s, edits, ovs)| {
            let text = apply(SCENES[s], &edits);
            let ovs = ovs
                .into_iter()
                .map(|(k, v, eq)| {
                    if eq {
                        format!("{}={}", KEYS[k], NASTY[v])
                    } else {
                        KEYS[k].to_string()
                    }
                })
                .collect();
            (text, ovs)
        })
}

/// Feeds a scene case to the parser and, when it parses, to the preset expansion.
pub fn run_scene((text, ovs): &(String, Vec<String>)) {
    if let Ok(s) = ldpm::scene::Scene::parse_with(text, "fuzz.toml", ovs) {
        let _ = s.geometry_spec();
        if let Ok(e) = s.expanded() {
            let _ = e.to_toml();
        }
    }
}

const NODES: &str = "id,x,y,z,diameter,is_boundary\n0,0,0,0,1,0\n1,10,0,0,1,0\n2,0,10,0,1,0\n3,2,2,10,1,1\n4,2,2,-10,0,1\n";
const TETS: &str = "n0,n1,n2,n3\n0,1,2,3\n0,1,2,4\n";
const MTX: &str = "%%MatrixMarket matrix coordinate real general\n% c\n3 3 5\n1 1 4.0\n2 2 4.0\n3 3 4.0\n1 2 -1.0\n2 1 -1.0\n";

/// A node/tet CSV pair.
pub fn mesh_case() -> impl Strategy<Value = (String, String)> {
    (
        prop::collection::vec(edit(), 0..4),
        prop::collection::vec(edit(), 0..4),
    )
        .prop_map(|(a, b)| (apply(NODES, &a), apply(TETS, &b)))
}

/// A Matrix Market text.
pub fn mtx_case() -> impl Strategy<Value = String> {
    prop::collection::vec(edit(), 0..4).prop_map(|e| apply(MTX, &e))
}

/// Which Workbench table is damaged, and how.
pub fn workbench_case() -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (0..5usize, prop::collection::vec(edit(), 1..4))
}

pub const WORKBENCH_KINDS: [&str; 5] = ["nodes", "tets", "particles", "facets", "facetsVertices"];

/// Writes and reads a CSV mesh in `dir`.
pub fn run_mesh(dir: &Path, (n, t): &(String, String)) {
    std::fs::write(dir.join("nodes.csv"), n).unwrap();
    std::fs::write(dir.join("tets.csv"), t).unwrap();
    let _ = ldpm::TetMesh::read_csv(&dir.join("nodes.csv"), &dir.join("tets.csv"));
}

/// Writes and reads a Matrix Market file in `dir`.
pub fn run_mtx(dir: &Path, m: &str) {
    let f = dir.join("a.mtx");
    std::fs::write(&f, m).unwrap();
    let _ = ldpm::linalg::read_matrix_market(&f);
}

/// Copies the `tiny3` Workbench fixture into `dir` with one table damaged, and imports it.
pub fn run_workbench(dir: &Path, (k, edits): &(usize, Vec<Edit>)) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/workbench");
    for (i, kind) in WORKBENCH_KINDS.iter().enumerate() {
        let text = std::fs::read_to_string(src.join(format!("tiny3-data-{kind}.dat"))).unwrap();
        let text = if i == *k { apply(&text, edits) } else { text };
        std::fs::write(dir.join(format!("f-data-{kind}.dat")), text).unwrap();
    }
    let _ =
        ldpm::io::workbench::import(&dir.join("f"), &ldpm::io::workbench::FacetSource::AsWritten);
}
