//! What every table of the bench shares: the specs, the instances, the
//! timing, and the accuracy of a solve against a tight reference.

use pvi_codegen::verify::{self, ClarabelSettings, Instance, Outcome, Status};
use pvi_codegen::Problem;
use std::time::Instant;

pub fn spec(name: &str) -> Problem {
    pvi_codegen::load(format!(
        "{}/generated/specs/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("valid spec")
}

/// Feasible instances of `p`'s family from the generator `verify` and the
/// equivalence suites use: rows active at no, some and all stages in turn,
/// input bounds binding in every other instance, each checked at the
/// reference optimum.
pub fn instances(p: &Problem, count: usize, seed: u64) -> Vec<Instance> {
    instances_binding(p, count, seed, |i| i % 2 == 1)
}

/// `instances`, with the input bounds binding at the reference optimum
/// where `binds(i)` says (and the family has bounds).
pub fn instances_binding(
    p: &Problem,
    count: usize,
    seed: u64,
    binds: impl Fn(usize) -> bool,
) -> Vec<Instance> {
    (0..count)
        .map(|i| {
            let target = verify::Target {
                activity: verify::feasible_activity(i),
                bounds_bind: p.input_bounds.is_some() && binds(i),
            };
            verify::targeted_instance(p, seed + i as u64, target).1
        })
        .collect()
}

/// Feasible instances with `active` rows (counted over all stages) active
/// at the reference optimum: the distribution a constrained MPC step sees
/// (for the Panda, an obstacle ahead: 2-5 of the 10 stages' rows binding).
pub fn instances_with_active_rows(
    p: &Problem,
    count: usize,
    seed: u64,
    active: std::ops::RangeInclusive<usize>,
) -> Vec<Instance> {
    let mut out = Vec::with_capacity(count);
    let mut draw = seed;
    while out.len() < count {
        draw += 1;
        let inst = verify::random_instance(p, draw, verify::Activity::Some);
        let r = verify::reference_solve(p, &inst);
        if r.status != Some(Status::Solved) {
            continue;
        }
        let scale = r.y.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
        let rows = r.y.iter().flatten().filter(|&&y| y > 1e-7 * scale).count();
        if active.contains(&rows) {
            out.push(inst);
        }
    }
    out
}

/// Best of three timings (us).
pub fn best_of_three_us(mut f: impl FnMut()) -> f64 {
    (0..3)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

/// Clarabel at tolerances 1e-12, when it solves: what accuracy is measured against.
pub fn check_reference(p: &Problem, inst: &Instance) -> Option<Outcome> {
    let mut qp = verify::prepare_clarabel(p, inst, ClarabelSettings::Check)?;
    Some(qp.solve()).filter(|o| o.status == Some(Status::Solved))
}

/// A QP solution z (in `verify::qp_data`'s order) in the contract's layout.
#[cfg(feature = "osqp")]
pub fn outcome_from_z(p: &Problem, z: &[f64], objective: f64) -> Outcome {
    let (n, nx, nu) = (p.horizon, p.states, p.inputs);
    Outcome {
        status: Some(Status::Solved),
        u: (0..n).map(|j| z[p.u_index(j)..][..nu].to_vec()).collect(),
        x: (0..n)
            .map(|j| z[p.x_index(j + 1)..][..nx].to_vec())
            .collect(),
        objective,
        ..Outcome::default()
    }
}

pub mod accuracy {
    use pvi_codegen::verify::{self, Outcome, Status};
    use std::fmt;

    /// The worst objective and solution errors of a solver's solves,
    /// relative (as `verify::compare` measures them); a solve that did not
    /// end Solved counts as infinitely wrong.
    #[derive(Clone, Copy, Debug, Default)]
    pub struct Worst {
        pub objective: f64,
        pub solution: f64,
    }

    impl Worst {
        pub fn add(&mut self, o: &Outcome, check: &Outcome) {
            if o.status != Some(Status::Solved) {
                self.objective = f64::INFINITY;
                self.solution = f64::INFINITY;
                return;
            }
            let objective = (o.objective - check.objective).abs() / check.objective.abs().max(1.0);
            self.objective = self.objective.max(objective);
            self.solution = self.solution.max(verify::solution_distance(o, check));
        }
    }

    /// `objective / solution`, e.g. `3.1e-9 / 4.2e-8`.
    impl fmt::Display for Worst {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "{:.1e} / {:.1e}", self.objective, self.solution)
        }
    }
}
