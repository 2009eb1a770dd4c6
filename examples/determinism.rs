//! Real-time determinism report for the generated Panda solver: solve time
//! median, p99, p99.9 and max over many seeded instances (each timed on its
//! own), the iteration histogram, and the worst instances timed again, so
//! that an operating-system interruption is told apart from a slow solve.
//! Last, the cost of cold caches: an active solve after a sweep of 64 MB
//! (the caches evicted), and after a run of inactive solves (the active
//! path's code left unused, as when an arm approaches an obstacle).
//!
//! `cargo run --release --example determinism [SOLVES]` (default 100000)

use pvi_codegen::verify;

mod common;
use pvi_stats::{percentile as quantile, Histogram};
use std::collections::BTreeMap;
use std::time::Instant;

pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);

fn main() {
    let count = common::count_argument("SOLVES", 100_000);
    let problem = common::panda_problem();
    let mut adapter = PandaPvi::new();
    let mut times = Vec::with_capacity(count);
    let mut histogram = Histogram::new();
    let (mut inactive, mut active) = (Vec::new(), Vec::new());
    // [no row active, some row active] x [references on the dynamics, off them]
    let mut by_case: [[Vec<f64>; 2]; 2] = Default::default();
    let mut statuses = BTreeMap::new();
    let mut params = Vec::with_capacity(count);
    for i in 0..count {
        let activity = verify::feasible_activity(i);
        let inst = verify::random_instance(&problem, 1_000_000 + i as u64, activity);
        params.push(adapter.params(&inst).clone());
    }
    let solver = adapter.solver();
    for p in &params {
        let start = Instant::now();
        let info = std::hint::black_box(solver.solve(std::hint::black_box(p))).info;
        let us = start.elapsed().as_secs_f64() * 1e6;
        times.push(us);
        if info.iterations == 0 {
            inactive.push(us);
        } else {
            active.push(us);
        }
        by_case[usize::from(info.iterations > 0)][usize::from(!on_dynamics(p))].push(us);
        histogram.add(info.iterations);
        *statuses
            .entry(format!("{:?}", info.status))
            .or_insert(0usize) += 1;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = quantile(&sorted, 0.5);
    let max = sorted[sorted.len() - 1];
    println!("panda_pvi: {count} solves, one timing each (0 / some / all stages active)");
    println!(
        "solve time: median {median:.2} us, p99 {:.2} us, p99.9 {:.2} us, max {max:.2} us; max / median {:.2}",
        quantile(&sorted, 0.99),
        quantile(&sorted, 0.999),
        max / median
    );
    println!("statuses: {statuses:?}");
    // every instance is feasible: a time of anything but a solve is no figure
    assert_eq!(
        statuses.keys().collect::<Vec<_>>(),
        ["Solved"],
        "{statuses:?}"
    );
    for (name, v) in [
        ("no row active at the unconstrained optimum", &mut inactive),
        ("some row active", &mut active),
    ] {
        if !v.is_empty() {
            v.sort_by(f64::total_cmp);
            println!(
                "  {name}: {} solves, median {:.2} us, p99 {:.2} us",
                v.len(),
                quantile(v, 0.5),
                quantile(v, 0.99)
            );
        }
    }
    for (rows, cases) in ["no row", "some row"].iter().zip(by_case.iter_mut()) {
        for (refs, v) in ["on", "off"].iter().zip(cases.iter_mut()) {
            if !v.is_empty() {
                v.sort_by(f64::total_cmp);
                println!(
                    "    {rows} active, references {refs} the dynamics: {} solves, median {:.2} us",
                    v.len(),
                    quantile(v, 0.5)
                );
            }
        }
    }
    println!("iterations (count): {histogram}");
    // The ten slowest solves and the ten with the most iterations, re-timed
    // 200 times each: their median is the solve's own cost, the first figure
    // includes whatever interrupted it.
    let mut order: Vec<usize> = (0..count).collect();
    order.sort_by(|&a, &b| times[b].total_cmp(&times[a]));
    let mut suspects: Vec<usize> = order.iter().copied().take(10).collect();
    let mut by_iterations: Vec<(u32, usize)> = params
        .iter()
        .enumerate()
        .map(|(i, p)| (solver.solve(p).info.iterations, i))
        .collect();
    by_iterations.sort_by(|a, b| b.cmp(a));
    suspects.extend(by_iterations.iter().take(10).map(|&(_, i)| i));
    let mut worst_own = 0.0f64;
    for &i in &suspects {
        let mut again: Vec<f64> = (0..200)
            .map(|_| {
                let start = Instant::now();
                std::hint::black_box(solver.solve(std::hint::black_box(&params[i])));
                start.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        again.sort_by(f64::total_cmp);
        let own = quantile(&again, 0.5);
        worst_own = worst_own.max(own);
        println!(
            "  solve #{i}: first {:.2} us, re-timed median {own:.2} us, {} iterations",
            times[i],
            solver.solution().info.iterations
        );
    }
    println!(
        "worst re-timed solve / median: {:.2} (the algorithmic worst case; the iteration bound {} caps it)",
        worst_own / median,
        pvi_generated::panda_pvi::MAX_ITERATIONS
    );
    cold_caches(solver, &params);
}

/// An active solve timed cold: after a 64 MB sweep, and after `idle`
/// inactive solves in a row. 41 repeats each; the median and max.
fn cold_caches(
    solver: &mut pvi_generated::panda_pvi::Solver,
    params: &[pvi_generated::panda_pvi::Params],
) {
    let is_active =
        |solver: &mut pvi_generated::panda_pvi::Solver, p| solver.solve(p).info.iterations > 0;
    let Some(busy) = params.iter().find(|p| is_active(solver, p)) else {
        return;
    };
    let Some(idle) = params.iter().find(|p| !is_active(solver, p)) else {
        return;
    };
    let mut sweep = vec![1u8; 64 << 20];
    let mut report =
        |label: &str, before: &mut dyn FnMut(&mut pvi_generated::panda_pvi::Solver)| {
            let mut t: Vec<f64> = (0..41)
                .map(|_| {
                    before(solver);
                    let start = Instant::now();
                    std::hint::black_box(solver.solve(std::hint::black_box(busy)));
                    start.elapsed().as_secs_f64() * 1e6
                })
                .collect();
            t.sort_by(f64::total_cmp);
            println!(
                "  {label}: median {:.2} us, max {:.2} us",
                quantile(&t, 0.5),
                t[40]
            );
        };
    println!("one active solve, cold (41 times each):");
    report("warm (the same solve just before)", &mut |s| {
        s.solve(busy);
    });
    report("after a 64 MB sweep", &mut |_| {
        for i in (0..sweep.len()).step_by(64) {
            sweep[i] = sweep[i].wrapping_add(1);
        }
        std::hint::black_box(&sweep);
    });
    for runs in [100usize, 1000, 5000] {
        report(&format!("after {runs} inactive solves"), &mut |s| {
            for _ in 0..runs {
                std::hint::black_box(s.solve(std::hint::black_box(idle)));
            }
        });
    }
}

/// The state references follow the dynamics from x0 (as a controller builds
/// them), to rounding: then the guess (u_ref, x_ref) is the unconstrained
/// optimum and, when it satisfies every row, the solve needs no factor of H.
fn on_dynamics(p: &pvi_generated::panda_pvi::Params) -> bool {
    use pvi_generated::panda_pvi::{NU, NX};
    let mut x = p.x0;
    let mut worst = 0.0f64;
    for (u, r) in p.u_ref.iter().zip(&p.x_ref) {
        let next: [f64; NX] = std::array::from_fn(|i| {
            (0..NX).map(|c| p.phi[i][c] * x[c]).sum::<f64>()
                + (0..NU).map(|c| p.gamma[i][c] * u[c]).sum::<f64>()
        });
        for i in 0..NX {
            worst = worst.max((next[i] - r[i]).abs() / (1.0 + r[i].abs()));
        }
        x = *r;
    }
    worst < 1e-9
}
