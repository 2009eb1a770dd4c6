//! `solve` never allocates: a counting global allocator around repeated solves.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);

#[test]
fn panda_solve_does_not_allocate() {
    let path = format!(
        "{}/generated/specs/panda_pvi.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let problem = pvi_codegen::load(&path).expect("valid spec");
    let mut adapter = PandaPvi::new();
    let instances: Vec<pvi_generated::panda_pvi::Params> = (0..50)
        .map(|i| {
            let activity = pvi_codegen::verify::activity_for(&problem, i);
            let inst = pvi_codegen::verify::random_instance(&problem, 77 + i as u64, activity);
            adapter.params(&inst).clone()
        })
        .collect();
    let solver = adapter.solver();
    let mut solved = 0;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for p in &instances {
        for _ in 0..20 {
            if solver.solve(p).info.status == pvi_generated::panda_pvi::Status::Solved {
                solved += 1;
            }
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "solve allocated {} times",
        after - before
    );
    assert!(
        solved > 500,
        "the instances were mostly solved ({solved} / 1000)"
    );
}
