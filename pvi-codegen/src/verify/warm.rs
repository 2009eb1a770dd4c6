//! Warm start checked on receding-horizon sequences: the same QPs solved
//! cold by one solver and warm by another, step after step of a closed
//! loop, must end with the same status and agree to the bars; the times of
//! both are kept for the benchmarks.

use super::instances::{draw, Knobs};
use super::{reference_solve, Outcome, Status};
use super::{solution_distance, Activity, Bars, GeneratedSolver, Instance};
use crate::problem::Problem;
use pvi_stats::{Rng, Summary};

/// The objective bar against Clarabel along sequences: the check is for
/// answers a reused solver gets wrong (a stale factor is off by far more),
/// and interior-point solves whose polish missed sit near the default
/// 1e-7 bar of the equivalence suites (docs/performance.md).
const REFERENCE_OBJECTIVE: f64 = 1e-6;

/// Relative size of the disturbance added to each step's new x_0: the
/// plant never follows the prediction exactly, so the active set moves.
const DISTURBANCE: f64 = 1e-2;

/// `inst` one control period later: x_0 moved by the first stage under
/// `u0` (plus a disturbance of relative size DISTURBANCE), every per-stage
/// parameter shifted by one stage (the last repeated), u_prev = u0.
pub fn next_receding_instance(p: &Problem, inst: &Instance, u0: &[f64], rng: &mut Rng) -> Instance {
    fn shift<T: Clone>(v: &[T]) -> Vec<T> {
        let mut out: Vec<T> = v.iter().skip(1).cloned().collect();
        if let Some(last) = v.last() {
            out.push(last.clone());
        }
        out
    }
    let mut next = inst.clone();
    let (phi, gamma) = (&inst.phi[0], &inst.gamma[0]);
    let scale = inst.x0.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    next.x0 = (0..p.states)
        .map(|r| {
            let mut v: f64 = (0..p.states).map(|c| phi[r][c] * inst.x0[c]).sum();
            v += (0..p.inputs).map(|c| gamma[r][c] * u0[c]).sum::<f64>();
            if let Some(c) = inst.c.first() {
                v += c[r];
            }
            v + DISTURBANCE * scale * rng.normal()
        })
        .collect();
    next.x_ref = shift(&inst.x_ref);
    next.u_ref = shift(&inst.u_ref);
    next.b = shift(&inst.b);
    next.c = shift(&inst.c);
    if p.time_varying {
        next.phi = shift(&inst.phi);
        next.gamma = shift(&inst.gamma);
    }
    if p.per_stage_constraints {
        next.a = shift(&inst.a);
    }
    if !inst.u_prev.is_empty() {
        next.u_prev = u0.to_vec();
    }
    next
}

/// What a warm-start check saw.
#[derive(Clone, Debug)]
pub struct WarmReport {
    /// Sequences run.
    pub sequences: usize,
    /// QPs solved in them (each cold and warm).
    pub steps: usize,
    /// Steps whose warm status differed from the cold one (must be 0).
    pub status_changes: usize,
    /// Steps both solved.
    pub both_solved: usize,
    /// The worst relative objective difference between the warm and the
    /// cold answer over the steps both solved.
    pub worst_objective: f64,
    /// The worst relative solution distance over them.
    pub worst_solution: f64,
    /// Steps after a solved step with a row active: the warm guess was tried.
    pub guessed: usize,
    /// Steps where the cold solve claimed an answer (Solved or Infeasible)
    /// that is not Clarabel's (its status, or the objective and solution
    /// beyond `bars`), over the steps Clarabel settled: a solver reused
    /// along a sequence (its static factor kept, its finish's memory) must
    /// answer as a fresh one would.
    pub reference_disagreements: usize,
    /// Steps Clarabel settled and the cold solve did not (MaxIterations):
    /// a stall, not a wrong answer.
    pub unsettled: usize,
    /// `solve` times (us, one solve each), over every step.
    pub cold_us: Summary,
    /// `solve_warm` times over every step.
    pub warm_us: Summary,
    /// `solve` times over the guessed steps alone.
    pub cold_guessed_us: Summary,
    /// `solve_warm` times over the guessed steps alone.
    pub warm_guessed_us: Summary,
}

impl WarmReport {
    /// No status changed and every pair of answers agrees to `bars`.
    pub fn agrees(&self, bars: &Bars) -> bool {
        self.status_changes == 0
            && self.reference_disagreements == 0
            && self.worst_objective <= bars.objective
            && self.worst_solution <= bars.solution
    }
}

impl std::fmt::Display for WarmReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "warm start: {} sequences, {} steps, {} status changes, {} both solved (worst objective {:.1e}, solution {:.1e}), warm guess tried on {}, {} wrong and {} unsettled against Clarabel",
            self.sequences, self.steps, self.status_changes, self.both_solved,
            self.worst_objective, self.worst_solution, self.guessed, self.reference_disagreements,
            self.unsettled
        )?;
        let line = |c: &Summary, w: &Summary| {
            format!(
                "cold median {:.2} / p99 {:.2} us, warm {:.2} / {:.2} us",
                c.median, c.p99, w.median, w.p99
            )
        };
        writeln!(f, "  every step: {}", line(&self.cold_us, &self.warm_us))?;
        write!(
            f,
            "  guessed steps: {}",
            line(&self.cold_guessed_us, &self.warm_guessed_us)
        )
    }
}

/// Whether `o` is a solved answer with a multiplier of some row positive.
fn holds_a_row(o: &Outcome) -> bool {
    let rows = [
        &o.y,
        &o.y_lower,
        &o.y_upper,
        &o.y_rate_lower,
        &o.y_rate_upper,
    ];
    o.status == Some(Status::Solved) && rows.iter().any(|m| m.iter().flatten().any(|&v| v > 0.0))
}

/// `sequences` closed-loop sequences of `length` steps of `p`'s family,
/// each from a random instance with rows active at some stages (and, every
/// other sequence, input references past the bounds), solved by
/// `cold.solve` and by `warm.solve_warm` (shift one stage). A sequence
/// ends early where the cold solve is not Solved (there is no u_0 to apply).
pub fn warm_start_check(
    p: &Problem,
    cold: &mut dyn GeneratedSolver,
    warm: &mut dyn GeneratedSolver,
    sequences: usize,
    length: usize,
    seed: u64,
) -> WarmReport {
    let bars = Bars {
        objective: REFERENCE_OBJECTIVE,
        ..Bars::for_family(p)
    };
    let (mut reference_disagreements, mut unsettled) = (0, 0);
    let mut checked: Vec<(Instance, Outcome)> = Vec::new();
    let mut rng = Rng::new(seed ^ 0x5741_524d);
    let (mut status_changes, mut both_solved, mut guessed, mut steps) = (0, 0, 0, 0);
    let (mut worst_objective, mut worst_solution) = (0.0f64, 0.0f64);
    let (mut cold_t, mut warm_t, mut cold_g, mut warm_g) = (vec![], vec![], vec![], vec![]);
    for s in 0..sequences {
        // every other sequence with input references past the bounds, so that they bind
        let knobs = Knobs {
            push_inputs: s % 2 == 1,
            ..Knobs::default()
        };
        let mut inst = draw(p, seed.wrapping_add(s as u64), Activity::Some, knobs);
        let mut previous_warm: Option<Outcome> = None;
        for _ in 0..length {
            let (c, tc) = cold.solve_timed(&inst);
            let (w, tw) = warm.solve_warm_timed(&inst, 1);
            steps += 1;
            cold_t.push(tc);
            warm_t.push(tw);
            if previous_warm.as_ref().is_some_and(holds_a_row) {
                guessed += 1;
                cold_g.push(tc);
                warm_g.push(tw);
            }
            if c.status != w.status {
                status_changes += 1;
            }
            if c.status == Some(Status::Solved) && w.status == Some(Status::Solved) {
                both_solved += 1;
                let gap = (c.objective - w.objective).abs() / c.objective.abs().max(1.0);
                worst_objective = worst_objective.max(gap);
                worst_solution = worst_solution.max(solution_distance(&w, &c));
            }
            if c.status != Some(Status::Solved) {
                checked.push((inst.clone(), c));
                break;
            }
            let next = next_receding_instance(p, &inst, &c.u[0], &mut rng);
            // checked after the timed loop, which Clarabel's solves would disturb
            checked.push((std::mem::replace(&mut inst, next), c));
            previous_warm = Some(w);
        }
    }
    for (inst, c) in &checked {
        match against_reference(p, inst, c, &bars) {
            Against::Agrees => {}
            Against::Wrong => reference_disagreements += 1,
            Against::Unsettled => unsettled += 1,
        }
    }
    WarmReport {
        sequences,
        steps,
        status_changes,
        both_solved,
        worst_objective,
        worst_solution,
        guessed,
        reference_disagreements,
        unsettled,
        cold_us: Summary::of(&cold_t),
        warm_us: Summary::of(&warm_t),
        cold_guessed_us: Summary::of(&cold_g),
        warm_guessed_us: Summary::of(&warm_g),
    }
}

/// How a solve compares with Clarabel's on the same instance.
enum Against {
    /// The same answer, or Clarabel did not settle the instance.
    Agrees,
    /// Ours claimed an answer (Solved or Infeasible) that is not Clarabel's.
    Wrong,
    /// Clarabel settled it and ours stopped at its iteration bound.
    Unsettled,
}

/// `ours` against Clarabel on `inst`: solved, the objective and solution
/// within `bars`; infeasible, the same certificate.
fn against_reference(p: &Problem, inst: &Instance, ours: &Outcome, bars: &Bars) -> Against {
    let reference = reference_solve(p, inst);
    let settled = matches!(reference.status, Some(Status::Solved | Status::Infeasible));
    if !settled {
        return Against::Agrees;
    }
    if ours.status == Some(Status::MaxIterations) {
        return Against::Unsettled;
    }
    let agrees_with = |r: &Outcome| {
        ours.status == Some(Status::Solved)
            && (ours.objective - r.objective).abs() <= bars.objective * r.objective.abs().max(1.0)
            && solution_distance(ours, r) <= bars.solution
    };
    // a difference beyond the bars is judged again against Clarabel at
    // 1e-12, as in `compare`: the 1e-11 reference can be the one that is off
    let same = match reference.status {
        Some(Status::Solved) => {
            agrees_with(&reference)
                || super::objective_judgement::tight_reference_solve(p, inst)
                    .is_some_and(|t| agrees_with(&t))
        }
        _ => ours.status == reference.status,
    };
    if same {
        Against::Agrees
    } else {
        Against::Wrong
    }
}
