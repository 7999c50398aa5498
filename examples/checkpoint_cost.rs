//! What a checkpoint costs: its size, the time to encode and write it (temporary file, fsync,
//! rename) and to read it back, next to the wall time of one increment of the same run.
//!
//! `cargo run --release --example checkpoint_cost [-- SCENE [INCREMENTS]]` (default: the built-in
//! `three_point_bending_small`, interrupted after 3 increments; explicit scenes count output rows).

use ldpm::run::{Checkpoint, Hooks};
use ldpm::scene::Scene;
use ldpm::scene::build::Setup;
use std::time::Instant;

struct StopAfter(usize, usize);

impl Hooks for StopAfter {
    fn increment(&mut self, _k: usize, _lambda: f64, _control: f64, _load: f64) {
        self.1 += 1;
    }
    fn stop_requested(&self) -> bool {
        self.1 >= self.0
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args
        .first()
        .map(String::as_str)
        .unwrap_or("three_point_bending_small");
    let after: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(3);
    let text = ldpm::scene::builtin::get(name).ok_or("no such built-in scene")?;
    let setup = Setup::new(Scene::parse(text, name)?, name)?;
    let dir = std::env::temp_dir().join(format!("ldpm-checkpoint-cost-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);

    let t = Instant::now();
    let s = ldpm::run::run(&setup, &dir, &mut StopAfter(after, 0))?;
    let run = t.elapsed().as_secs_f64();
    let per_increment = (s.wall_seconds.total - setup.mesh.seconds - setup.seconds) / after as f64;

    let t = Instant::now();
    let c = Checkpoint::read(&dir)?;
    let read = t.elapsed().as_secs_f64();
    let bytes = c.to_bytes().len();
    let reps = 20;
    let mut writes = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        c.write(&dir)?;
        writes.push(t.elapsed().as_secs_f64());
    }
    writes.sort_by(f64::total_cmp);
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(c.to_bytes());
    }
    let encode = t.elapsed().as_secs_f64() / reps as f64;

    println!(
        "{name}: {} nodes, {} facets, {} unknowns; status {} after {after} increments ({run:.2} s)",
        setup.mesh.nodes,
        setup.mesh.facets,
        setup.dofs.n_reduced(),
        s.status.name()
    );
    println!(
        "checkpoint: {bytes} bytes ({:.1} bytes per facet)",
        bytes as f64 / setup.mesh.facets as f64
    );
    println!(
        "encode {:.3} ms; write (encode, fsync, rename) median {:.3} ms, min {:.3} ms, max {:.3} ms \
         over {reps}; read {:.3} ms",
        1e3 * encode,
        1e3 * writes[reps / 2],
        1e3 * writes[0],
        1e3 * writes[reps - 1],
        1e3 * read
    );
    println!(
        "one increment of the run: {:.3} s; a checkpoint every increment adds {:.2} %",
        per_increment,
        100.0 * writes[reps / 2] / per_increment
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
