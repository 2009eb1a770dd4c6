//! The comparison of a generated solver's outcome with the reference's.

use super::objective_judgement::{judged_objective_error, tight_reference_solve};
use super::{Activity, Instance, Outcome, Status};
use crate::problem::Problem;

/// Agreement bars (defaults: the equivalence suite's).
#[derive(Clone, Copy, Debug)]
pub struct Bars {
    /// |f - f_ref| <= objective * max(1, |f_ref|).
    pub objective: f64,
    /// ||(u, x) - (u, x)_ref||_inf <= solution * max(1, ||(u, x)_ref||_inf).
    pub solution: f64,
    /// |y - y_ref| <= multiplier * max(1, ||y_ref||_inf) on every row and
    /// bound, y >= -multiplier * max(1, ||y_ref||_inf), and complementarity:
    /// on every row and bound, the multiplier (relative to that scale) or
    /// the slack (relative to the row's size) at most `multiplier`.
    pub multiplier: f64,
}

impl Default for Bars {
    fn default() -> Self {
        Bars {
            objective: 1e-7,
            solution: 1e-5,
            multiplier: 1e-4,
        }
    }
}

impl Bars {
    /// The default bars, but for the multipliers of soft rows: an exact
    /// penalty's multiplier sits on rho_1 wherever its slack is positive and
    /// is ill-determined where the slack is zero (two correct solvers, and
    /// Clarabel at 1e-11 and 1e-12, differ there by 1e-3), so they are held
    /// to 1e-2, as the degenerate suites hold ill-determined multipliers.
    pub fn for_family(p: &crate::Problem) -> Bars {
        let default = Bars::default();
        if p.soft_rows.is_some() {
            Bars {
                multiplier: 1e-2,
                ..default
            }
        } else {
            default
        }
    }
}

/// The result of comparing one instance.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Our status.
    pub ours: Status,
    /// The reference's status (`InvalidInput` for a non-finite instance).
    pub reference: Status,
    /// |f - f_ref| / max(1, |f_ref|).
    pub objective_error: f64,
    /// ||(u, x) - (u, x)_ref||_inf / max(1, ||(u, x)_ref||_inf).
    pub solution_error: f64,
    /// The largest multiplier difference over rows and bounds, relative to max(1, ||y_ref||_inf).
    pub multiplier_error: f64,
    /// The largest min(multiplier, slack) over the rows and bounds, relative.
    pub complementarity_error: f64,
    /// The largest violation of a row or bound by our solution, relative.
    pub violation: f64,
    /// Our iterations.
    pub iterations: u32,
    /// Why the instance disagrees, if it does.
    pub disagreement: Option<String>,
    /// The reference neither solved nor proved infeasibility: the instance
    /// verifies nothing (a disagreement, reported apart).
    pub inconclusive: bool,
    /// The reference's optimum is degenerate (its active rows are linearly
    /// dependent, so the multipliers are not unique) and the multipliers
    /// differed: `multiplier_error` is then the stationarity gap of ours at
    /// the reference's (see `degeneracy.rs`).
    pub degenerate: bool,
    /// Our multipliers differed from both references' and were accepted on
    /// their own optimality conditions, tighter than the references' (see
    /// [`super::certificate::optimality_beyond_the_references`]): `multiplier_error` is then
    /// our KKT residual.
    pub certified: bool,
    /// Our solution differed from both references' and was accepted on its
    /// own optimality conditions, feasible to 1e-8 and tighter than the
    /// tight reference's (see
    /// [`super::certificate::solution_beyond_the_references`]):
    /// `solution_error` is then our KKT residual.
    pub solution_certified: bool,
    /// Ours said Infeasible by the spec's `solver.infeasibility_radius`
    /// where the reference solved, at an optimum with an entry beyond the
    /// radius: what the radius asks for (see
    /// [`super::certificate::beyond_the_radius`]).
    pub beyond_radius: bool,
}

/// Compares the statuses into `c`: the reference when both solved and
/// the solutions are to be compared, None when the statuses settle the
/// comparison (agreeing or not).
fn settle_statuses<'a>(
    p: &Problem,
    activity: Activity,
    reference: Option<&'a Outcome>,
    c: &mut Comparison,
) -> Option<&'a Outcome> {
    let our_status = c.ours;
    if activity == Activity::NonFinite {
        c.reference = Status::InvalidInput;
        if our_status != Status::InvalidInput {
            c.disagreement = Some(format!(
                "non-finite parameter gave {our_status:?}, expected InvalidInput"
            ));
        }
        return None;
    }
    let Some(r) = reference else {
        c.disagreement = Some("no reference solution".into());
        return None;
    };
    c.reference = r.status.unwrap_or(Status::Other);
    if !matches!(c.reference, Status::Solved | Status::Infeasible) {
        // nothing to compare against: not an agreement (see `inconclusive`)
        c.disagreement = Some(format!(
            "reference inconclusive ({:?}; ours {our_status:?})",
            c.reference
        ));
        c.inconclusive = true;
        return None;
    }
    if super::certificate::beyond_the_radius(p, our_status, r) {
        c.beyond_radius = true;
        return None;
    }
    if c.reference != our_status {
        c.disagreement = Some(format!(
            "status {our_status:?}, reference {:?}",
            c.reference
        ));
        return None;
    }
    (our_status == Status::Solved).then_some(r)
}

/// The largest |entry| of an outcome's plan (u, x).
pub(super) fn largest_plan_entry(o: &Outcome) -> f64 {
    flat(&o.u)
        .chain(flat(&o.x))
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

pub(crate) fn flat(v: &[Vec<f64>]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flatten().copied()
}

/// Every multiplier of an outcome: the state rows', the bounds', then the
/// rate rows'.
pub(super) fn multipliers(o: &Outcome) -> impl Iterator<Item = f64> + '_ {
    flat(&o.y)
        .chain(flat(&o.y_lower))
        .chain(flat(&o.y_upper))
        .chain(flat(&o.y_rate_lower))
        .chain(flat(&o.y_rate_upper))
}

/// (slack, size) of every constraint at our solution, in the order of
/// [`multipliers`]: b_j - A_j x_j for the hard state rows (soft rows are
/// skipped: their slack variables are not in the outcome), u_j - u_lo and
/// u_hi - u_j for the bounds, delta +- (u_j - u_{j-1}) for the rate rows.
/// `size` is what a slack is measured against.
fn slacks(p: &Problem, inst: &Instance, o: &Outcome) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    if p.soft_rows.is_none() {
        for (j, x) in o.x.iter().enumerate() {
            let k = if p.per_stage_constraints { j } else { 0 };
            for (row, b) in inst.a[k].iter().zip(&inst.b[j]) {
                let ax: f64 = row.iter().zip(x).map(|(a, x)| a * x).sum();
                let size =
                    1.0 + b.abs() + row.iter().zip(x).map(|(a, x)| (a * x).abs()).sum::<f64>();
                out.push((b - ax, size));
            }
        }
    }
    if let Some(bounds) = &p.input_bounds {
        for (side, limit) in [(-1.0, &bounds.lower), (1.0, &bounds.upper)] {
            for u in &o.u {
                for (u, l) in u.iter().zip(limit.iter()) {
                    out.push((side * (l - u), 1.0 + l.abs()));
                }
            }
        }
    }
    if let Some(rate) = &p.input_rate {
        for side in [1.0, -1.0] {
            for (j, u) in o.u.iter().enumerate() {
                for i in 0..p.inputs {
                    let (before, delta) = if j == 0 {
                        (inst.u_prev[i], rate.first[i])
                    } else {
                        (o.u[j - 1][i], rate.step[i])
                    };
                    let change = u[i] - before;
                    out.push((delta + side * change, 1.0 + delta + before.abs()));
                }
            }
        }
    }
    out
}

/// (largest violation, largest complementarity error) of `o`, relative.
pub(super) fn feasibility_and_complementarity(
    p: &Problem,
    inst: &Instance,
    o: &Outcome,
    yscale: f64,
) -> (f64, f64) {
    let rows = if p.soft_rows.is_none() {
        flat(&o.y).count()
    } else {
        0
    };
    let ys = flat(&o.y)
        .take(rows)
        .chain(flat(&o.y_lower))
        .chain(flat(&o.y_upper))
        .chain(flat(&o.y_rate_lower))
        .chain(flat(&o.y_rate_upper));
    let (mut violation, mut complementarity) = (0.0f64, 0.0f64);
    for ((slack, size), y) in slacks(p, inst, o).into_iter().zip(ys) {
        violation = violation.max(-slack / size);
        complementarity = complementarity.max((y.abs() / yscale).min(slack.abs() / size));
    }
    (violation, complementarity)
}

/// Compare a generated solver's outcome with the reference on one instance
/// of `p`'s family. `reference` is ignored for non-finite instances
/// (InvalidInput is expected).
pub fn compare(
    p: &Problem,
    inst: &Instance,
    activity: Activity,
    ours: &Outcome,
    reference: Option<&Outcome>,
    bars: &Bars,
) -> Comparison {
    let our_status = ours.status.unwrap_or(Status::Other);
    let mut c = Comparison {
        ours: our_status,
        reference: Status::Other,
        objective_error: 0.0,
        solution_error: 0.0,
        multiplier_error: 0.0,
        complementarity_error: 0.0,
        violation: 0.0,
        iterations: ours.iterations,
        disagreement: None,
        inconclusive: false,
        degenerate: false,
        certified: false,
        solution_certified: false,
        beyond_radius: false,
    };
    let Some(r) = settle_statuses(p, activity, reference, &mut c) else {
        return c;
    };
    // Clarabel at 1e-12, solved only where a difference would count: the
    // reference's own error can pass a bar (an exact penalty's multipliers of
    // 1e5 times a violation inside its 1e-11 tolerance move its objective by
    // more than 1e-7 of itself)
    let mut tight_reference: Option<Option<Outcome>> = None;
    let mut tight = || {
        tight_reference
            .get_or_insert_with(|| tight_reference_solve(p, inst))
            .clone()
    };
    c.objective_error = judged_objective_error(p, inst, ours, r, bars, &mut tight);
    let scale = largest_plan_entry(r).max(1.0);
    let solution_error = |r: &Outcome| {
        flat(&ours.u)
            .chain(flat(&ours.x))
            .zip(flat(&r.u).chain(flat(&r.x)))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale
    };
    c.solution_error = solution_error(r);
    // a weakly determined solution (objective flat to 1e-8 over 1e-4 of it)
    // can be the reference's error as well (same scale)
    if c.solution_error > bars.solution {
        if let Some(t) = tight() {
            c.solution_error = c.solution_error.min(solution_error(&t));
        }
    }
    let yscale = multipliers(r).fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    (c.violation, c.complementarity_error) = feasibility_and_complementarity(p, inst, ours, yscale);
    // and where ours is the better KKT point, feasible to the cap, the difference is theirs
    if c.solution_error > bars.solution && c.violation <= super::certificate::OPTIMALITY_CAP {
        if let Some(own) =
            super::certificate::solution_beyond_the_references(p, inst, ours, &tight(), yscale)
        {
            c.solution_certified = true;
            c.solution_error = own;
        }
    }
    // every row and bound: a multiplier where the reference has none is as
    // wrong as a missing one
    c.multiplier_error = if multipliers(ours).count() == multipliers(r).count() {
        multipliers(ours)
            .zip(multipliers(r))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / yscale
    } else {
        f64::INFINITY
    };
    // an ill-determined multiplier can be the reference's error: re-solved
    // at 1e-12 before the difference counts (same yscale)
    if c.multiplier_error > bars.multiplier && c.multiplier_error.is_finite() {
        if let Some(tight) = tight() {
            if multipliers(&tight).count() == multipliers(ours).count() {
                let error = multipliers(ours)
                    .zip(multipliers(&tight))
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                    / yscale;
                c.multiplier_error = c.multiplier_error.min(error);
            }
        }
    }
    if c.multiplier_error > bars.multiplier && c.multiplier_error.is_finite() {
        let data = super::reference::qp_data(p, inst);
        if super::degeneracy::is_degenerate(p, &data, r) {
            if let Some(gap) = super::degeneracy::stationarity_gap(p, &data, ours, r) {
                c.degenerate = true;
                c.multiplier_error = gap / yscale;
            }
        }
    }
    if c.multiplier_error > bars.multiplier && c.multiplier_error.is_finite() {
        if let Some(own) =
            super::certificate::optimality_beyond_the_references(p, inst, ours, &tight(), yscale)
        {
            c.certified = true;
            c.multiplier_error = own;
        }
    }
    let negative = multipliers(ours).fold(0.0f64, |m, v| m.max(-v)) / yscale;
    let nan =
        !ours.objective.is_finite() || flat(&ours.u).chain(flat(&ours.x)).any(|v| !v.is_finite());
    c.disagreement = if nan {
        Some("non-finite value in a Solved solution".into())
    } else {
        first_beyond_its_bar(&c, negative, bars)
    };
    c
}

/// The first measure of a solved instance beyond its bar, in order, as the
/// reason for the disagreement.
fn first_beyond_its_bar(c: &Comparison, negative: f64, bars: &Bars) -> Option<String> {
    let checks = [
        (negative, bars.multiplier, "a multiplier is negative by"),
        (c.violation, bars.solution, "a row or bound is violated by"),
        (
            c.complementarity_error,
            bars.multiplier,
            "complementarity: a multiplier and its slack are both",
        ),
        (c.objective_error, bars.objective, "objective differs by"),
        (c.solution_error, bars.solution, "solution differs by"),
        (c.multiplier_error, bars.multiplier, "multipliers differ by"),
    ];
    checks
        .iter()
        .find(|(measured, bar, _)| measured > bar)
        .map(|(measured, _, what)| format!("{what} {measured:.2e} (relative)"))
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    fn problem(soft: bool) -> Problem {
        let soft = if soft { "soft_penalty = 100\n" } else { "" };
        crate::parse_spec(
            &format!(
                "name = \"t\"\nhorizon = 2\nstates = 1\ninputs = 1\n[cost]\nstate = [1]\ninput = [1]\n\
                 [constraints]\nstate_rows = 1\ninput_lower = [-2]\ninput_upper = [3]\n{soft}"
            ),
            "t.toml",
        )
        .expect("valid")
    }

    /// Row 1 binds at stage 1 (slack 0) and not at stage 2 (slack 1.2);
    /// u_1 sits on its upper bound (3).
    pub(in crate::verify) fn instance() -> Instance {
        Instance {
            phi: vec![vec![vec![1.0]]],
            gamma: vec![vec![vec![1.0]]],
            c: Vec::new(),
            x0: vec![0.0],
            x_ref: vec![vec![0.0]; 2],
            u_ref: vec![vec![0.0]; 2],
            a: vec![vec![vec![1.0]]],
            b: vec![vec![0.3], vec![2.0]],
            u_prev: Vec::new(),
        }
    }

    fn solved() -> Outcome {
        Outcome {
            status: Some(Status::Solved),
            u: vec![vec![0.5], vec![3.0]],
            x: vec![vec![0.3], vec![0.8]],
            y: vec![vec![0.7], vec![0.0]],
            y_lower: vec![vec![0.0], vec![0.0]],
            y_upper: vec![vec![0.0], vec![0.4]],
            objective: 10.0,
            iterations: 3,
            ..Outcome::default()
        }
    }

    fn check(ours: &Outcome, reference: &Outcome) -> Comparison {
        compare(
            &problem(false),
            &instance(),
            Activity::Some,
            ours,
            Some(reference),
            &Bars::default(),
        )
    }

    fn disagreement(ours: &Outcome, reference: &Outcome) -> String {
        check(ours, reference).disagreement.unwrap_or_default()
    }

    #[test]
    fn an_equal_outcome_agrees_exactly() {
        let c = check(&solved(), &solved());
        assert!(c.disagreement.is_none(), "{c:?}");
        assert!(!c.inconclusive);
        assert_eq!(
            (c.ours, c.reference, c.iterations),
            (Status::Solved, Status::Solved, 3)
        );
        let errors = [
            c.objective_error,
            c.solution_error,
            c.multiplier_error,
            c.complementarity_error,
            c.violation,
        ];
        assert_eq!(errors, [0.0; 5]);
    }

    #[test]
    fn errors_within_the_bars_agree_and_beyond_them_do_not() {
        let bars = Bars::default();
        // objective relative to max(1, |f_ref|) = 10
        let mut ours = solved();
        ours.objective = 10.0 + 0.5 * bars.objective * 10.0;
        assert!(check(&ours, &solved()).disagreement.is_none());
        ours.objective = 10.0 + 2.0 * bars.objective * 10.0;
        assert!(disagreement(&ours, &solved()).starts_with("objective differs"));
        // a small objective is measured against 1, not against itself
        let (mut small, mut small_ref) = (solved(), solved());
        small_ref.objective = 1e-3;
        small.objective = 1e-3 + 0.5 * bars.objective;
        assert!(check(&small, &small_ref).disagreement.is_none());
        // the solution relative to max(1, ||(u, x)_ref||) = 3
        let mut ours = solved();
        ours.u[0][0] += 0.5 * bars.solution * 3.0;
        assert!(check(&ours, &solved()).disagreement.is_none());
        ours.x[1][0] -= 2.0 * bars.solution * 3.0;
        let c = check(&ours, &solved());
        assert!((c.solution_error - 2.0 * bars.solution).abs() < 1e-12);
        assert!(c.disagreement.unwrap().starts_with("solution differs"));
    }

    #[test]
    fn every_row_and_bound_multiplier_is_compared() {
        let bars = Bars::default();
        // a multiplier on a row the reference leaves inactive
        let mut ours = solved();
        ours.y[1][0] = 10.0 * bars.multiplier;
        let c = check(&ours, &solved());
        assert!(c.multiplier_error > bars.multiplier, "{c:?}");
        assert!(c.disagreement.is_some());
        // a bound multiplier off, relative to max(1, ||y_ref||) = 1
        for side in [0, 1] {
            let mut ours = solved();
            let y = if side == 0 {
                &mut ours.y_lower
            } else {
                &mut ours.y_upper
            };
            y[1][0] += 2.0 * bars.multiplier;
            let c = check(&ours, &solved());
            assert!(
                (c.multiplier_error - 2.0 * bars.multiplier).abs() < 1e-12,
                "side {side}"
            );
            assert!(c.disagreement.is_some(), "side {side}");
        }
        // a bound multiplier the reference does not have at all
        let mut ours = solved();
        ours.y_upper.pop();
        assert_eq!(check(&ours, &solved()).multiplier_error, f64::INFINITY);
        // large multipliers set the scale
        let (mut big, mut big_ref) = (solved(), solved());
        big_ref.y[0][0] = 1e6;
        big.y[0][0] = 1e6 + 0.5 * bars.multiplier * 1e6;
        assert!(check(&big, &big_ref).disagreement.is_none());
    }

    #[test]
    fn a_negative_multiplier_is_wrong_even_when_the_reference_has_it() {
        let (mut ours, mut reference) = (solved(), solved());
        ours.y_lower[0][0] = -1e-3;
        reference.y_lower[0][0] = -1e-3;
        assert!(disagreement(&ours, &reference).starts_with("a multiplier is negative"));
        ours.y_lower[0][0] = -0.5 * Bars::default().multiplier;
        reference.y_lower[0][0] = ours.y_lower[0][0];
        assert!(check(&ours, &reference).disagreement.is_none());
    }

    #[test]
    fn complementarity_and_feasibility_are_checked_on_our_solution() {
        // a multiplier on a row with slack: both 0.5 (the reference agrees, yet it is wrong)
        let (mut ours, mut reference) = (solved(), solved());
        ours.y[1][0] = 0.5;
        reference.y[1][0] = 0.5;
        let c = check(&ours, &reference);
        assert!(c.complementarity_error > 0.1, "{c:?}");
        assert!(c.disagreement.unwrap().starts_with("complementarity"));
        // the same on a bound: u_0 = 0.5 is 0.5 inside its upper bound
        let (mut ours, mut reference) = (solved(), solved());
        ours.y_upper[0][0] = 0.5;
        reference.y_upper[0][0] = 0.5;
        assert!(disagreement(&ours, &reference).starts_with("complementarity"));
        // a row violated: x_1 = 0.31 > b_1 = 0.3 (the reference the same)
        let (mut ours, mut reference) = (solved(), solved());
        ours.x[0][0] = 0.31;
        reference.x[0][0] = 0.31;
        let c = check(&ours, &reference);
        assert!((c.violation - 0.01 / 1.61).abs() < 1e-12, "{c:?}");
        assert!(c
            .disagreement
            .unwrap()
            .starts_with("a row or bound is violated"));
        // a bound violated: u_1 = 3.01 > 3 and u_0 = -2.01 < -2
        for (j, u) in [(1, 3.01), (0, -2.01)] {
            let (mut ours, mut reference) = (solved(), solved());
            ours.u[j][0] = u;
            reference.u[j][0] = u;
            assert!(disagreement(&ours, &reference).starts_with("a row or bound is violated"));
        }
    }

    #[test]
    fn soft_rows_are_exempt_from_the_row_checks_but_not_the_bounds() {
        let (mut ours, mut reference) = (solved(), solved());
        ours.x[0][0] = 0.5;
        reference.x[0][0] = 0.5;
        ours.y[1][0] = 0.5;
        reference.y[1][0] = 0.5;
        let soft = problem(true);
        let bars = Bars::for_family(&soft);
        assert_eq!(bars.multiplier, 1e-2);
        let c = compare(
            &soft,
            &instance(),
            Activity::Some,
            &ours,
            Some(&reference),
            &bars,
        );
        assert!(c.disagreement.is_none(), "{c:?}");
        ours.u[1][0] = 3.5;
        reference.u[1][0] = 3.5;
        let c = compare(
            &soft,
            &instance(),
            Activity::Some,
            &ours,
            Some(&reference),
            &bars,
        );
        assert!(c
            .disagreement
            .unwrap()
            .starts_with("a row or bound is violated"));
        assert_eq!(
            Bars::for_family(&problem(false)).multiplier,
            Bars::default().multiplier
        );
    }

    #[test]
    fn statuses_must_match_and_the_reference_must_settle() {
        let with = |status| Outcome {
            status: Some(status),
            ..solved()
        };
        for (ours, reference, agrees, inconclusive) in [
            (Status::Infeasible, Status::Infeasible, true, false),
            (Status::MaxIterations, Status::Solved, false, false),
            (Status::MaxIterations, Status::Infeasible, false, false),
            (Status::Solved, Status::Infeasible, false, false),
            (Status::Infeasible, Status::Solved, false, false),
            (Status::MaxIterations, Status::MaxIterations, false, true),
            (Status::Solved, Status::Other, false, true),
        ] {
            let c = check(&with(ours), &with(reference));
            assert_eq!(
                c.disagreement.is_none(),
                agrees,
                "{ours:?} vs {reference:?}"
            );
            assert_eq!(c.inconclusive, inconclusive, "{ours:?} vs {reference:?}");
            assert_eq!((c.ours, c.reference), (ours, reference));
        }
        let none = compare(
            &problem(false),
            &instance(),
            Activity::Some,
            &solved(),
            None,
            &Bars::default(),
        );
        assert_eq!(none.disagreement.as_deref(), Some("no reference solution"));
        let no_status = Outcome {
            status: None,
            ..solved()
        };
        assert_eq!(check(&no_status, &solved()).ours, Status::Other);
    }

    #[test]
    fn non_finite_instances_expect_invalid_input_whatever_the_reference() {
        let (p, inst, bars) = (problem(false), instance(), Bars::default());
        let invalid = Outcome {
            status: Some(Status::InvalidInput),
            ..Outcome::default()
        };
        let c = compare(&p, &inst, Activity::NonFinite, &invalid, None, &bars);
        assert!(c.disagreement.is_none());
        assert_eq!(c.reference, Status::InvalidInput);
        let c = compare(
            &p,
            &inst,
            Activity::NonFinite,
            &solved(),
            Some(&solved()),
            &bars,
        );
        assert!(c.disagreement.unwrap().contains("expected InvalidInput"));
    }

    #[test]
    fn a_non_finite_value_in_a_solved_solution_is_wrong() {
        for which in 0..3 {
            let mut ours = solved();
            match which {
                0 => ours.objective = f64::NAN,
                1 => ours.u[1][0] = f64::NAN,
                _ => ours.x[0][0] = f64::INFINITY,
            }
            let d = disagreement(&ours, &solved());
            assert!(d.starts_with("non-finite value"), "case {which}: {d}");
        }
    }

    #[test]
    fn each_measure_is_relative_to_its_own_scale() {
        let bars = Bars::default();
        // a bound's violation against 1 + |u_hi| = 4: 2e-5 over is 5e-6 relative
        let (mut ours, mut reference) = (solved(), solved());
        ours.u[1][0] = 3.0 + 2e-5;
        reference.u[1][0] = ours.u[1][0];
        let c = check(&ours, &reference);
        assert!((c.violation - 5e-6).abs() < 1e-12, "{c:?}");
        assert!(c.disagreement.is_none(), "{c:?}");
        // multipliers against max(1, ||y_ref||) = 1000: 0.05 on an inactive row is 5e-5
        let (mut ours, mut reference) = (solved(), solved());
        reference.y[0][0] = 1000.0;
        ours.y[0][0] = 1000.0;
        ours.y[1][0] = 0.05;
        reference.y[1][0] = 0.05;
        let c = check(&ours, &reference);
        assert!((c.complementarity_error - 5e-5).abs() < 1e-12, "{c:?}");
        assert!(c.disagreement.is_none(), "{c:?}");
        // a row's slack against 1 + |b| + |a x|: b = 100, slack 1e-3 is about 5e-6
        let mut inst = instance();
        inst.b[1][0] = 100.0;
        let (mut ours, mut reference) = (solved(), solved());
        ours.x[1][0] = 100.0 - 1e-3;
        reference.x[1][0] = ours.x[1][0];
        ours.y[1][0] = 0.5;
        reference.y[1][0] = 0.5;
        let c = compare(
            &problem(false),
            &inst,
            Activity::Some,
            &ours,
            Some(&reference),
            &bars,
        );
        assert!(
            (c.complementarity_error - 1e-3 / (201.0 - 1e-3)).abs() < 1e-12,
            "{c:?}"
        );
        assert!(c.disagreement.is_none(), "{c:?}");
    }

    #[test]
    fn an_error_exactly_at_its_bar_agrees() {
        // against zeros every relative error is its absolute value, exactly
        let bars = Bars::default();
        let zero = Outcome {
            status: Some(Status::Solved),
            u: vec![vec![0.0], vec![0.0]],
            x: vec![vec![0.0], vec![0.0]],
            y: vec![vec![0.0], vec![0.0]],
            y_lower: vec![vec![0.0], vec![0.0]],
            y_upper: vec![vec![0.0], vec![0.0]],
            objective: 0.0,
            iterations: 1,
            ..Outcome::default()
        };
        let at_bar = |change: &dyn Fn(&mut Outcome)| {
            let mut ours = zero.clone();
            change(&mut ours);
            check(&ours, &zero)
        };
        let c = at_bar(&|o| o.objective = bars.objective);
        assert!(
            c.objective_error == bars.objective && c.disagreement.is_none(),
            "{c:?}"
        );
        let c = at_bar(&|o| o.x[0][0] = bars.solution);
        assert!(
            c.solution_error == bars.solution && c.disagreement.is_none(),
            "{c:?}"
        );
        // a multiplier on row 2 (slack 2.0): the multiplier error and the
        // complementarity error are both exactly the bar
        let c = at_bar(&|o| o.y[1][0] = bars.multiplier);
        assert!(c.multiplier_error == bars.multiplier, "{c:?}");
        assert!(
            c.complementarity_error == bars.multiplier && c.disagreement.is_none(),
            "{c:?}"
        );
        let (mut ours, mut reference) = (zero.clone(), zero.clone());
        ours.y[1][0] = -bars.multiplier;
        reference.y[1][0] = -bars.multiplier;
        assert!(check(&ours, &reference).disagreement.is_none());
        // a violation exactly at the solution bar: u_0 = 1e-5 above u_hi = 0
        let tight = crate::parse_spec(
            "name = \"t\"\nhorizon = 2\nstates = 1\ninputs = 1\n[cost]\nstate = [1]\ninput = [1]\n\
             [constraints]\nstate_rows = 1\ninput_lower = [-1]\ninput_upper = [0]\n",
            "t.toml",
        )
        .expect("valid");
        let mut ours = solved();
        ours.u = vec![vec![bars.solution], vec![0.0]];
        let c = compare(
            &tight,
            &instance(),
            Activity::Some,
            &ours,
            Some(&ours),
            &bars,
        );
        assert!(
            c.violation == bars.solution && c.disagreement.is_none(),
            "{c:?}"
        );
        // and a negative multiplier is measured against the multipliers' scale
        let (mut ours, mut reference) = (solved(), solved());
        reference.y[0][0] = 1000.0;
        ours.y[0][0] = 1000.0;
        ours.y_lower[0][0] = -0.05;
        reference.y_lower[0][0] = -0.05;
        assert!(check(&ours, &reference).disagreement.is_none());
        ours.y_lower[0][0] = -0.2;
        reference.y_lower[0][0] = -0.2;
        assert!(disagreement(&ours, &reference).starts_with("a multiplier is negative"));
    }
}
