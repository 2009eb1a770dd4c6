//! Certificates from an outcome's own optimality conditions, for where two
//! references cannot settle a difference: a multiplier the problem leaves
//! ill-determined, or a soft family's cost, which an interior-point
//! reference inflates by its slacks' offset times the exact penalty.
//! A convex QP's KKT conditions are sufficient, so a point that meets them
//! better than the reference does is the optimum, whatever the reference
//! reports. And the one status a reference's optimum can confirm against
//! it: Infeasible by the spec's infeasibility radius.

use super::degeneracy::{dense_rows, inequality_multipliers, outside_range, primal};
use super::reference::{qp_data, QpData};
use super::{Instance, Outcome, Status};
use crate::problem::Problem;

/// The most a relative optimality measure of ours may be, whatever the
/// references': the default tolerance of Clarabel and of our specs.
pub(super) const OPTIMALITY_CAP: f64 = 1e-8;

/// Ours Infeasible, the reference Solved at an optimum with an entry of
/// the spec's infeasibility radius or more (to 1e-6 of it): our test proved
/// that every feasible point has one, and the reference's optimum is no
/// exception. An optimum inside the radius would make ours a false
/// certificate, and a disagreement.
pub(super) fn beyond_the_radius(p: &Problem, ours: Status, reference: &Outcome) -> bool {
    let Some(radius) = p.settings.infeasibility_radius else {
        return false;
    };
    ours == Status::Infeasible
        && reference.status == Some(Status::Solved)
        && super::compare::largest_plan_entry(reference) >= radius * (1.0 - 1e-6)
}

/// Our KKT residual, where our multipliers are at least as optimal as the
/// tight reference's: the largest of our stationarity, complementarity and
/// negativity no more than the largest of its, and within
/// [`OPTIMALITY_CAP`]. An ill-determined multiplier (a row weakly active)
/// differs between two correct solvers, and between Clarabel at 1e-11 and
/// at 1e-12; (z, lam) that satisfy the optimality
/// conditions this well are the optimum, whatever the references say (a
/// convex QP's KKT conditions are sufficient), so long as z passed its bar.
pub(super) fn optimality_beyond_the_references(
    p: &Problem,
    inst: &Instance,
    ours: &Outcome,
    tight: &Option<Outcome>,
    yscale: f64,
) -> Option<f64> {
    better_kkt_point(p, &qp_data(p, inst), ours, tight.as_ref()?, yscale)
}

/// Our KKT residual where it is no larger than `tight`'s and within the cap.
fn better_kkt_point(
    p: &Problem,
    data: &QpData,
    ours: &Outcome,
    tight: &Outcome,
    yscale: f64,
) -> Option<f64> {
    let own = own_optimality(p, data, ours, yscale)?.largest();
    let theirs = own_optimality(p, data, tight, yscale)?.largest();
    (own <= theirs && own <= OPTIMALITY_CAP).then_some(own)
}

/// Our KKT residual, where our (u, x) is the optimum whatever the
/// references say: it satisfies the dynamics to [`OPTIMALITY_CAP`] and
/// our multipliers make it at least as optimal as the tight reference's
/// point ([`optimality_beyond_the_references`]), at a cost no higher than
/// that point's ([`objective_at`]). A solution two references place
/// elsewhere can be their error, an interior point stopped short of
/// complementarity (docs/verification.md). The caller checks the bounds
/// and rows.
pub(super) fn solution_beyond_the_references(
    p: &Problem,
    inst: &Instance,
    ours: &Outcome,
    tight: &Option<Outcome>,
    yscale: f64,
) -> Option<f64> {
    let (data, tight) = (qp_data(p, inst), tight.as_ref()?);
    if dynamics_residual(p, &data, ours)? > OPTIMALITY_CAP {
        return None;
    }
    // and costs no more: the KKT residual alone does not rank two points
    // that differ along a direction the weights barely price
    let (mine, theirs) = (
        objective_at(p, &data, ours)?,
        objective_at(p, &data, tight)?,
    );
    if mine > theirs + f64::EPSILON * theirs.abs().max(1.0) {
        return None;
    }
    better_kkt_point(p, &data, ours, tight, yscale)
}

/// The relative amount by which our cost exceeds the reference's, each
/// evaluated at its own (u, x) with the least slacks those allow
/// ([`objective_at`]): a soft family's reference reports a cost inflated
/// by its slacks' interior offset times rho_1, and its (u, x) can cost more
/// than ours. Where ours satisfies the dynamics (to
/// [`OPTIMALITY_CAP`]) and costs less, the difference is the reference's
/// distance from the optimum, not ours, and counts as none; the bounds are
/// checked on their own. None when ours breaks the dynamics.
pub(super) fn objective_excess_at_least_slacks(
    p: &Problem,
    inst: &Instance,
    ours: &Outcome,
    reference: &Outcome,
) -> Option<f64> {
    let data = qp_data(p, inst);
    if dynamics_residual(p, &data, ours)? > OPTIMALITY_CAP {
        return None;
    }
    let mine = objective_at(p, &data, ours)?;
    let theirs = objective_at(p, &data, reference)?;
    Some((mine - theirs).max(0.0) / theirs.abs().max(1.0))
}

/// On a family without soft rows, the relative amount by which our cost
/// exceeds each reference's, each at its own (u, x), where our point is a
/// KKT point: our dynamics residual and our KKT residual ([`OwnOptimality`])
/// within [`OPTIMALITY_CAP`]. A convex QP's KKT conditions are sufficient,
/// so such a point, feasible to the same cap (the caller checks), is the
/// optimum, and a reference that reported more (Clarabel at 1e-12 with a
/// row whose multiplier and slack are both 1e-3) is the one off. None
/// where our point is not such a KKT point.
pub(super) fn objective_excess_at_a_kkt_point(
    p: &Problem,
    inst: &Instance,
    ours: &Outcome,
    references: &[&Outcome],
    yscale: f64,
) -> Option<f64> {
    let data = qp_data(p, inst);
    if dynamics_residual(p, &data, ours)? > OPTIMALITY_CAP
        || own_optimality(p, &data, ours, yscale)?.largest() > OPTIMALITY_CAP
    {
        return None;
    }
    let mine = objective_at(p, &data, ours)?;
    references
        .iter()
        .filter_map(|r| objective_at(p, &data, r))
        .map(|theirs| (mine - theirs).max(0.0) / theirs.abs().max(1.0))
        .reduce(f64::min)
}

/// How well an outcome's multipliers satisfy the optimality conditions at
/// its own point, each measure relative: stationarity
/// ||P z + q + G'lam + E'nu||_inf for the best nu, over 1 + ||q||_inf;
/// complementarity, the largest min(|lam_i| / yscale, |slack_i| / size_i)
/// over every inequality row (a soft row's sigma >= 0 included); and the
/// most negative multiplier over yscale.
#[derive(Clone, Copy, Debug)]
pub(super) struct OwnOptimality {
    pub stationarity: f64,
    pub complementarity: f64,
    pub negative: f64,
}

impl OwnOptimality {
    /// The KKT residual: the largest of the three measures.
    fn largest(&self) -> f64 {
        self.stationarity
            .max(self.complementarity)
            .max(self.negative)
    }
}

/// The [`OwnOptimality`] of an outcome; None when its layout differs.
/// It judges multipliers that two solvers report differently on an
/// instance whose multipliers are ill-determined: a weakly active row
/// whose multiplier moves by 1e-2 between Clarabel at 1e-11 and at 1e-12.
pub(super) fn own_optimality(
    p: &Problem,
    data: &QpData,
    o: &Outcome,
    yscale: f64,
) -> Option<OwnOptimality> {
    let z = primal(p, data, o)?;
    let lam = inequality_multipliers(p, o, &z);
    let rows = dense_rows(data);
    let ne = data.equalities;
    if lam.len() != rows.len() - ne {
        return None;
    }
    // w = P z + q + G'lam
    let mut w = hessian_times(data, &z);
    for (wi, qi) in w.iter_mut().zip(&data.q) {
        *wi += qi;
    }
    let (mut complementarity, mut negative) = (0.0f64, 0.0f64);
    for (i, (l, row)) in lam.iter().zip(&rows[ne..]).enumerate() {
        let b = data.b[ne + i];
        let (mut gz, mut size) = (0.0, 1.0 + b.abs());
        for ((wi, g), zi) in w.iter_mut().zip(row).zip(&z) {
            *wi += l * g;
            gz += g * zi;
            size += (g * zi).abs();
        }
        complementarity = complementarity.max((l.abs() / yscale).min((b - gz).abs() / size));
        negative = negative.max(-l / yscale);
    }
    let q_scale = data.q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Some(OwnOptimality {
        stationarity: outside_range(&rows[..ne], &w) / (1.0 + q_scale),
        complementarity,
        negative,
    })
}

/// P z, P given by its upper triangle.
fn hessian_times(data: &QpData, z: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; z.len()];
    let pm = &data.p;
    for col in 0..pm.n {
        for k in pm.colptr[col]..pm.colptr[col + 1] {
            let (r, v) = (pm.rowval[k], pm.nzval[k]);
            w[r] += v * z[col];
            if r != col {
                w[col] += v * z[r];
            }
        }
    }
    w
}

/// The cost 1/2 z'P z + q'z + constant at an outcome's (u, x), each soft
/// row's slack the least its row allows (see [`primal`]): the objective
/// the outcome's primal point attains, whatever slack it reported. An
/// interior-point reference keeps its slacks near its tolerance above
/// that least value, and an exact penalty's rho_1 of 1e5 turns 1e-10 of
/// slack into 1e-5 of cost. None when the layout differs.
pub(super) fn objective_at(p: &Problem, data: &QpData, o: &Outcome) -> Option<f64> {
    let z = primal(p, data, o)?;
    let pz = hessian_times(data, &z);
    let cost = z
        .iter()
        .zip(&pz)
        .zip(&data.q)
        .map(|((zi, pzi), qi)| zi * (0.5 * pzi + qi))
        .sum::<f64>();
    Some(cost + data.constant)
}

/// The cost an outcome's (u, x) attains on `inst`, each soft row's slack
/// the least its row allows ([`objective_at`]): the objective of a peer
/// solver's solution on the same terms as ours. None when the layout differs.
pub fn cost_at(p: &Problem, inst: &Instance, o: &Outcome) -> Option<f64> {
    objective_at(p, &qp_data(p, inst), o)
}

/// The largest residual of the dynamics rows E z = b_E at an outcome's
/// (u, x), each relative to 1 + |b_i| + sum |e_ik z_k|. None when the
/// layout differs.
pub(super) fn dynamics_residual(p: &Problem, data: &QpData, o: &Outcome) -> Option<f64> {
    let z = primal(p, data, o)?;
    let rows = dense_rows(data);
    let residual = rows[..data.equalities]
        .iter()
        .zip(&data.b)
        .map(|(row, b)| {
            let (ez, size) = row
                .iter()
                .zip(&z)
                .fold((0.0, 1.0 + b.abs()), |(s, m), (e, z)| {
                    (s + e * z, m + (e * z).abs())
                });
            (ez - b).abs() / size
        })
        .fold(0.0f64, f64::max);
    Some(residual)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x_{j+1} = x_j + u_j from 0, cost sum x^2 + u^2, the soft row
    /// x_j <= 0.3 (rho_1 = 100, rho_2 = 2) at stage 1 and x_j <= 2 at stage 2
    /// (compare's test instance).
    fn soft_problem() -> (Problem, Instance) {
        let p = crate::parse_spec(
            "name = \"t\"\nhorizon = 2\nstates = 1\ninputs = 1\n[cost]\nstate = [1]\ninput = [1]\n\
             [constraints]\nstate_rows = 1\nsoft_penalty = 100\nsoft_quadratic = 2\n",
            "t.toml",
        )
        .expect("valid");
        (p, super::super::compare::tests::instance())
    }

    fn outcome(u: [f64; 2]) -> Outcome {
        Outcome {
            u: vec![vec![u[0]], vec![u[1]]],
            x: vec![vec![u[0]], vec![u[0] + u[1]]],
            y: vec![vec![0.0], vec![0.0]],
            ..Outcome::default()
        }
    }

    #[test]
    fn the_cost_is_evaluated_with_the_least_slacks() {
        let (p, inst) = soft_problem();
        let data = qp_data(&p, &inst);
        // x = (0.4, 0.4): row 1 exceeded by 0.1, which costs 100 * 0.1 + 2 * 0.1^2
        let cost = objective_at(&p, &data, &outcome([0.4, 0.0])).unwrap();
        let expected = 0.4f64.powi(2) * 3.0 + 100.0 * 0.1 + 2.0 * 0.01;
        assert!((cost - expected).abs() < 1e-12, "{cost} vs {expected}");
        assert_eq!(
            dynamics_residual(&p, &data, &outcome([0.4, 0.0])),
            Some(0.0)
        );
    }

    /// The same instance without soft rows: the rows x_1 <= 0.3, x_2 <= 2
    /// are inactive at the optimum u = x = 0 (x_0 = 0, zero references).
    fn hard_problem() -> (Problem, Instance) {
        let p = crate::parse_spec(
            "name = \"t\"\nhorizon = 2\nstates = 1\ninputs = 1\n[cost]\nstate = [1]\ninput = [1]\n\
             [constraints]\nstate_rows = 1\n",
            "t.toml",
        )
        .expect("valid");
        (p, super::super::compare::tests::instance())
    }

    #[test]
    fn a_kkt_point_below_the_reference_counts_as_none_and_others_are_not_judged() {
        let (p, inst) = hard_problem();
        let (optimum, higher) = (outcome([0.0, 0.0]), outcome([0.1, 0.0]));
        let excess =
            |a: &Outcome, b: &Outcome| objective_excess_at_a_kkt_point(&p, &inst, a, &[b], 1.0);
        assert_eq!(excess(&optimum, &higher), Some(0.0));
        // u = 0.1 with lam = 0 is not stationary: not a KKT point, not judged
        assert_eq!(excess(&higher, &optimum), None);
    }

    /// At the hard instance's optimum u = x = 0 the zero multipliers make a
    /// KKT point; u = 0.1 is not stationary.
    #[test]
    fn a_solution_counts_as_the_optimum_only_where_it_is_the_better_kkt_point() {
        let (p, inst) = hard_problem();
        let (optimum, higher) = (outcome([0.0, 0.0]), outcome([0.1, 0.0]));
        let beyond = |a: &Outcome, b: &Outcome| {
            solution_beyond_the_references(&p, &inst, a, &Some(b.clone()), 1.0)
        };
        assert_eq!(beyond(&optimum, &higher), Some(0.0));
        assert_eq!(beyond(&higher, &optimum), None);
        assert_eq!(
            solution_beyond_the_references(&p, &inst, &optimum, &None, 1.0),
            None
        );
        // a point off the dynamics is not judged, however stationary
        let mut broken = optimum.clone();
        broken.x[1][0] += 1e-3;
        assert_eq!(beyond(&broken, &higher), None);
    }

    #[test]
    fn only_a_cost_above_the_reference_counts_and_only_at_a_dynamic_point() {
        let (p, inst) = soft_problem();
        let (low, high) = (outcome([0.1, 0.0]), outcome([0.35, 0.0]));
        let excess = |a: &Outcome, b: &Outcome| objective_excess_at_least_slacks(&p, &inst, a, b);
        assert_eq!(excess(&low, &high), Some(0.0));
        assert!(excess(&high, &low).unwrap() > 1e-2);
        let mut broken = low.clone();
        broken.x[1][0] += 1e-3;
        assert_eq!(excess(&broken, &high), None);
    }
}
