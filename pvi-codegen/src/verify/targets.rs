//! Instances that hit the activity they aim at, for any spec of the family:
//! each is drawn, solved by the reference, measured at the reference
//! optimum, and redrawn (another sub-seed, tighter cuts) where it missed.

use super::coverage::exercised;
use super::instances::{draw, Knobs};
use super::reference::reference_solve;
use super::{Activity, Instance, Outcome, Status};
use crate::problem::Problem;

/// Draws of one instance before the generator keeps the last one (its
/// coverage then says what it exercised).
const ATTEMPTS: u64 = 8;

/// What one instance aims at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Target {
    /// Which state rows are active at the optimum (or infeasible, non-finite).
    pub activity: Activity,
    /// Some input bound is active at the optimum (families with bounds).
    pub bounds_bind: bool,
}

/// Whether some instance of the family has no feasible point: hard rows
/// that input bounds keep from being met, or two rows of a stage that
/// contradict each other.
pub fn can_be_infeasible(p: &Problem) -> bool {
    p.soft_rows.is_none()
        && p.state_rows > 0
        && (p.input_bounds.is_some() || p.input_rate.is_some() || p.state_rows >= 2)
}

/// The instance mix of `verify`, the equivalence suites and the bench:
/// rows active at no stage (30 %), some (40 %) and all (10 %) stages, 10 %
/// infeasible where the family can be (else some), 10 % non-finite; input
/// bounds binding in every other feasible instance.
pub fn target_for(p: &Problem, index: usize) -> Target {
    let activity = match index % 10 {
        0..=2 => Activity::None,
        3..=6 => Activity::Some,
        7 => Activity::All,
        8 if can_be_infeasible(p) => Activity::Infeasible,
        8 => Activity::Some,
        _ => Activity::NonFinite,
    };
    Target {
        activity,
        bounds_bind: p.input_bounds.is_some() && (index / 10 + index) % 2 == 1,
    }
}

/// Whether the reference's outcome on `inst` is what `target` asked for.
fn hits(p: &Problem, target: Target, inst: &Instance, reference: &Outcome) -> bool {
    let status = reference.status;
    if target.activity == Activity::Infeasible {
        return status == Some(Status::Infeasible);
    }
    if status != Some(Status::Solved) {
        return false;
    }
    let e = exercised(p, inst, reference);
    let rows_hit = p.state_rows == 0
        || match target.activity {
            Activity::None => e.row_stages == 0,
            Activity::Some => e.row_stages > 0 && (e.row_stages < p.horizon || p.horizon == 1),
            Activity::All => e.row_stages == p.horizon,
            _ => true,
        };
    rows_hit && (!target.bounds_bind || e.bound)
}

/// A seeded instance of `p`'s family that hits `target` at the reference
/// optimum when one of `ATTEMPTS` (8) draws does, with its activity class and
/// the reference's outcome (None for a non-finite instance, which has none).
/// A target whose every draw the reference leaves unsettled (neither
/// solved nor proved infeasible, as a long horizon with every stage cut can
/// be) falls back to rows cut at some stages, then at none, so that every
/// instance verifies something.
pub fn targeted_instance(
    p: &Problem,
    seed: u64,
    target: Target,
) -> (Activity, Instance, Option<Outcome>) {
    if target.activity == Activity::NonFinite {
        let knobs = Knobs {
            push_inputs: target.bounds_bind,
            ..Knobs::default()
        };
        return (target.activity, draw(p, seed, target.activity, knobs), None);
    }
    let fallbacks = [target.activity, Activity::Some, Activity::None];
    let mut kept = None;
    for activity in fallbacks {
        let (hit, inst, reference) = attempts(p, seed, Target { activity, ..target });
        let settled = matches!(reference.status, Some(Status::Solved | Status::Infeasible));
        if hit || settled {
            return (activity, inst, Some(reference));
        }
        kept.get_or_insert((activity, inst, Some(reference)));
    }
    kept.expect("a first draw")
}

/// Up to [`ATTEMPTS`] draws: the first that hits `target` (true), else the
/// last (false).
fn attempts(p: &Problem, seed: u64, target: Target) -> (bool, Instance, Outcome) {
    let mut last = None;
    for attempt in 0..ATTEMPTS {
        let knobs = Knobs {
            cut_margin: 0.5f64.powi(attempt as i32),
            push_inputs: target.bounds_bind,
            infeasibility: 1.0 + 4.0 * attempt as f64,
        };
        let sub_seed = seed.wrapping_add(attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let inst = draw(p, sub_seed, target.activity, knobs);
        let reference = reference_solve(p, &inst);
        if hits(p, target, &inst, &reference) {
            return (true, inst, reference);
        }
        last = Some((inst, reference));
    }
    let (inst, reference) = last.expect("at least one attempt");
    (false, inst, reference)
}
