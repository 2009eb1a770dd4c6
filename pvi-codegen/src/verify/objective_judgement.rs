//! The second look at an objective difference beyond its bar: the reference
//! solved again at 1e-12, and the costs at the two points where ours is an
//! optimum by its own conditions.

use super::compare::Bars;
use super::{Instance, Outcome, Status};
use crate::problem::Problem;

/// The relative objective difference from the reference, judged again
/// where it is beyond its bar: against Clarabel at 1e-12 (`tight`), then,
/// on a soft family, at each solution's least slacks
/// ([`super::certificate::objective_excess_at_least_slacks`]), and on a
/// hard one, where ours is a KKT point, by the costs at the points
/// ([`super::certificate::objective_excess_at_a_kkt_point`]); the smallest
/// counts.
pub(super) fn judged_objective_error(
    p: &Problem,
    inst: &Instance,
    ours: &Outcome,
    r: &Outcome,
    bars: &Bars,
    tight: &mut dyn FnMut() -> Option<Outcome>,
) -> f64 {
    let objective_error =
        |r: &Outcome| (ours.objective - r.objective).abs() / r.objective.abs().max(1.0);
    let mut error = objective_error(r);
    if error > bars.objective {
        if let Some(t) = tight() {
            error = error.min(objective_error(&t));
        }
    }
    if error > bars.objective && p.soft_rows.is_some() {
        if let Some(gap) = super::certificate::objective_excess_at_least_slacks(p, inst, ours, r) {
            error = error.min(gap);
        }
    }
    // and feasible to the same cap: a cheaper point that breaks a row is no optimum
    let yscale = super::compare::multipliers(r)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1.0);
    let feasible = || {
        super::compare::feasibility_and_complementarity(p, inst, ours, yscale).0
            <= super::certificate::OPTIMALITY_CAP
    };
    if error > bars.objective && p.soft_rows.is_none() && feasible() {
        let t = tight();
        let references: Vec<&Outcome> = std::iter::once(r).chain(t.as_ref()).collect();
        if let Some(gap) =
            super::certificate::objective_excess_at_a_kkt_point(p, inst, ours, &references, yscale)
        {
            error = error.min(gap);
        }
    }
    error
}

/// Clarabel at 1e-12 on `inst`, where it solves it: the second reference
/// for a difference beyond a bar, which the 1e-11 reference's own error can
/// cause.
pub(crate) fn tight_reference_solve(p: &Problem, inst: &Instance) -> Option<Outcome> {
    use super::reference::{prepare_clarabel, ClarabelSettings};
    prepare_clarabel(p, inst, ClarabelSettings::Check)
        .map(|mut q| q.solve())
        .filter(|t| t.status == Some(Status::Solved))
}
