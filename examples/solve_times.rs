//! Median and p99 solve time of the generated Panda solver beside Clarabel at
//! its default settings on the same seeded instances, in one run, with each
//! solver's distance from a Clarabel solve at tolerances 1e-11 (a quick
//! figure; `cargo bench --bench solvers` is the bench).
//!
//! `cargo run --release --example solve_times [INSTANCES]`

use pvi_codegen::verify;
use pvi_stats::Summary;

mod common;
use std::time::Instant;

pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);

fn main() {
    let count = common::count_argument("INSTANCES", 1000);
    let problem = common::panda_problem();
    let mut adapter = PandaPvi::new();
    let (mut ours, mut reference, mut iterations) = (Vec::new(), Vec::new(), Vec::new());
    let (mut our_error, mut clarabel_error) = (0.0f64, 0.0f64);
    for i in 0..count {
        let activity = verify::feasible_activity(i);
        let inst = verify::random_instance(&problem, 10_000 + i as u64, activity);
        let params = adapter.params(&inst).clone();
        let solver = adapter.solver();
        let start = Instant::now();
        let reps = 20;
        let mut it = 0;
        for _ in 0..reps {
            it = std::hint::black_box(solver.solve(std::hint::black_box(&params)))
                .info
                .iterations;
        }
        ours.push(start.elapsed().as_secs_f64() / f64::from(reps) * 1e6);
        iterations.push(f64::from(it));
        assert_eq!(
            solver.solution().info.status,
            pvi_generated::panda_pvi::Status::Solved,
            "instance {i}"
        );
        let ours_outcome = verify::GeneratedSolver::solve_instance(&mut adapter, &inst);
        let exact = verify::reference_solve(&problem, &inst);
        let start = Instant::now();
        let clarabel = verify::prepare_clarabel(&problem, &inst, verify::ClarabelSettings::Default)
            .map(|mut qp| qp.solve());
        reference.push(start.elapsed().as_secs_f64() * 1e6);
        our_error = our_error.max(verify::solution_distance(&ours_outcome, &exact));
        if let Some(c) = clarabel {
            clarabel_error = clarabel_error.max(verify::solution_distance(&c, &exact));
        }
    }
    let (o, r, it) = (
        Summary::of(&ours),
        Summary::of(&reference),
        Summary::of(&iterations),
    );
    let (m_ours, m_ref, p_ref) = (o.median, r.median, r.p99);
    println!("panda_pvi, {count} instances (0 / some / all stages active)");
    println!(
        "generated: median {m_ours:.1} us, p99 {:.1} us, max {:.1} us, iterations median {} max {}",
        o.p99, o.max, it.median, it.max
    );
    println!("  solution within {our_error:.1e} of Clarabel at 1e-11");
    println!(
        "clarabel at its default settings (setup + solve): median {m_ref:.1} us, p99 {p_ref:.1} us"
    );
    println!("  solution within {clarabel_error:.1e} of Clarabel at 1e-11");
    println!(
        "ratio of medians, at these accuracies: {:.1}x",
        m_ref / m_ours
    );
}
