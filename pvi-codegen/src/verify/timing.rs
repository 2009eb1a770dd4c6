//! The timing harness behind `pvi-codegen scaling`: not a stable API.

use super::*;
use pvi_stats::{median, Summary};

/// How long the timing run solves before it measures: the first solves of
/// a process run slower (caches, branch predictors, the core's clock), and
/// the horizon timed first would pay for it.
const TIMING_WARM_UP_SECONDS: f64 = 2.0;

/// The body of `pvi-codegen scaling`'s timing run: arguments `COUNT SPEC...`,
/// one spec per solver. After a warm-up, instance i of every solver is timed
/// (best of 5 solves) before instance i + 1 of any, so that the machine's
/// drift over the run reaches every horizon alike and the ratios between
/// them hold within one run. Prints a line per solver: `median_us p99_us
/// iterations_median` and the medians of the instances with no row, some
/// rows and every row cut (`none some all`).
pub fn timing_main(
    solvers: &mut [Box<dyn GeneratedSolver>],
    args: &[String],
) -> Result<(), String> {
    let [count, specs @ ..] = args else {
        return Err("timing: expected COUNT SPEC...".into());
    };
    if specs.len() != solvers.len() {
        return Err(format!(
            "timing: {} solvers but {} specs",
            solvers.len(),
            specs.len()
        ));
    }
    let count: usize = match count.parse() {
        Ok(n) if n > 0 => n,
        _ => return Err("timing: COUNT must be a positive integer".into()),
    };
    let mut instances = Vec::with_capacity(specs.len());
    for spec in specs {
        let p = crate::load(spec).map_err(|e| e.to_string())?;
        instances.push(
            (0..count)
                .map(|i| random_instance(&p, 50_000 + i as u64, feasible_activity(i)))
                .collect::<Vec<_>>(),
        );
    }
    let warm_up = std::time::Instant::now();
    'warm: loop {
        for i in 0..count {
            for (solver, family) in solvers.iter_mut().zip(&instances) {
                solver.solve_timed(&family[i]);
            }
            if warm_up.elapsed().as_secs_f64() > TIMING_WARM_UP_SECONDS {
                break 'warm;
            }
        }
    }
    let mut times = vec![Vec::with_capacity(count); solvers.len()];
    let mut iterations = vec![Vec::with_capacity(count); solvers.len()];
    for i in 0..count {
        for (s, (solver, family)) in solvers.iter_mut().zip(&instances).enumerate() {
            let mut best = f64::INFINITY;
            let mut it = 0;
            for _ in 0..5 {
                let (o, us) = solver.solve_timed(&family[i]);
                best = best.min(us);
                it = o.iterations;
            }
            times[s].push(best);
            iterations[s].push(f64::from(it));
        }
    }
    for (t, it) in times.iter().zip(&iterations) {
        // `feasible_activity` cycles none, some, all
        let class = |c: usize| -> Vec<f64> { t.iter().skip(c).step_by(3).copied().collect() };
        let [none, some, all] = [0, 1, 2].map(|c| median(&class(c)));
        let p99 = Summary::of(t).p99;
        println!(
            "{:.2} {:.2} {} {none:.2} {some:.2} {all:.2}",
            median(t),
            p99,
            median(it)
        );
    }
    Ok(())
}
