//! `solve` and `solve_warm` never allocate: a counting global allocator
//! around repeated solves.

mod common;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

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
    let before = common::allocations();
    for p in &instances {
        for k in 0..20 {
            // cold, warm, and warm with a shift past the horizon
            let solution = match k % 3 {
                0 => solver.solve(p),
                1 => solver.solve_warm(p),
                _ => solver.solve_warm_shifted(p, usize::MAX),
            };
            if solution.info.status == pvi_generated::panda_pvi::Status::Solved {
                solved += 1;
            }
        }
    }
    let after = common::allocations();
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
