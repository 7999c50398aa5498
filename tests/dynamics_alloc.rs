//! Allocation-free stepping: a counting global allocator around a few hundred explicit steps (the
//! talk's law with history, prescribed motion and a rigid platen tie), serial and with the rayon
//! loops on two threads. One test in this binary, so that no other test allocates meanwhile.

use ldpm::assembly::{DofConstraint, DofMapBuilder};
use ldpm::dynamics::{
    CentralDifference, ExplicitOptions, OutputRecord, Parallelism, Termination, UpdateScheme,
    VelocityRamp, run,
};
use ldpm::lattice::block_lattice;
use ldpm::material::{On, TalkLaw, TalkOptions, TalkParams};
use ldpm::model::Model;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    let r = f();
    COUNTING.store(false, Ordering::SeqCst);
    (r, ALLOCATIONS.load(Ordering::SeqCst))
}

#[test]
fn explicit_steps_allocate_nothing() {
    let tess = block_lattice([3, 3, 3], [30.0; 3], 0.2, 9).unwrap();
    let params = TalkParams::builtin("three_point_bending").unwrap();
    let law = TalkLaw::<On, On, On>::new(params, TalkOptions::default()).unwrap();
    let model = Model::new(tess, law).unwrap();
    let mut b = DofMapBuilder::new(model.n_dofs());
    let master = b.add_master();
    for (i, nd) in model.tess.mesh.nodes.iter().enumerate() {
        if nd.x[2] < 1e-9 {
            b.fix_node(i);
        } else if nd.x[2] > 30.0 - 1e-9 {
            for c in 0..3 {
                b.constrain(DofConstraint::Tie {
                    dof: 6 * i + c,
                    master,
                    r: [nd.x[0] - 15.0, nd.x[1] - 15.0, 0.0],
                });
            }
        } else if nd.x[0] > 30.0 - 1e-9 {
            b.constrain(DofConstraint::Prescribed {
                dof: 6 * i,
                value: 0.0,
                pattern: 1.0,
            });
        }
    }
    let map = b.build().unwrap();
    // the counter sees every thread: start the pool's workers (thread-locals, queues) first
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.broadcast(|_| ());
    for (par, update) in [
        (Parallelism::Serial, UpdateScheme::Separate),
        (Parallelism::Rayon, UpdateScheme::Separate),
        (Parallelism::Serial, UpdateScheme::Fused),
        (Parallelism::Rayon, UpdateScheme::Fused),
    ] {
        let opts = ExplicitOptions {
            update,
            control: VelocityRamp {
                velocity: 200.0,
                ramp_steps: 50,
            },
            damping: 1e5,
            parallelism: par,
            ..Default::default()
        };
        let mut cd = CentralDifference::new(&model, &map, &opts).unwrap();
        let mut applied = vec![0.0; map.n_reduced()];
        applied[map.n_free() + 2] = -50.0; // a push on the platen master
        cd.set_applied_forces(&applied).unwrap();
        let mut reactions = vec![0.0; model.n_dofs()];
        let (loads, allocations) = pool.install(|| {
            // the pool's first jobs may size its queues: warm up outside the count
            cd.step().unwrap();
            counted(|| {
                let mut sum = 0.0;
                for _ in 0..300 {
                    cd.step().unwrap();
                    sum += cd.record().load;
                }
                cd.reactions_into(&mut reactions);
                let term = Termination {
                    max_steps: 100,
                    ..Default::default()
                };
                let mut peak: f64 = 0.0;
                let report = run(&mut cd, &term, 10, &mut |r: &OutputRecord| {
                    peak = peak.max(r.load.abs())
                })
                .unwrap();
                (sum, report.steps, peak)
            })
        });
        println!("{par:?} {update:?}: {allocations} allocations in 400 steps (loads {loads:?})");
        assert!(loads.0.is_finite() && loads.0 != 0.0 && loads.1 == 100 && loads.2 > 0.0);
        assert_eq!(allocations, 0, "{par:?} {update:?}: steps allocated");
    }
}
