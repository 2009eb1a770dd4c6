//! The comparison of a generated solver's outcome with the reference's.

use super::{Activity, Outcome, Status};

/// Agreement bars (defaults: the equivalence suite's).
#[derive(Clone, Copy, Debug)]
pub struct Bars {
    /// |f - f_ref| <= objective * max(1, |f_ref|).
    pub objective: f64,
    /// ||(u, x) - (u, x)_ref||_inf <= solution * max(1, ||(u, x)_ref||_inf).
    pub solution: f64,
    /// |y - y_ref| <= multiplier * max(1, ||y_ref||_inf) on every row, and
    /// y >= -multiplier * max(1, ||y_ref||_inf).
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
    /// The default bars, but for the multipliers of soft rows: those
    /// families are solved by the interior point alone (no active-set
    /// finish), whose multipliers are accurate to about the square root of
    /// the tolerance, so they are held to 1e-2, as the degenerate suites
    /// hold ill-determined multipliers.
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
    pub ours: Status,
    pub reference: Status,
    pub objective_error: f64,
    pub solution_error: f64,
    pub multiplier_error: f64,
    pub iterations: u32,
    /// Why the instance disagrees, if it does.
    pub disagreement: Option<String>,
    /// The reference neither solved nor proved infeasibility: the instance
    /// verifies nothing (a disagreement, reported apart).
    pub inconclusive: bool,
}

pub(crate) fn flat(v: &[Vec<f64>]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flatten().copied()
}

/// Compare a generated solver's outcome with the reference on one instance.
/// `reference` is ignored for non-finite instances (InvalidInput is expected).
pub fn compare(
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
        iterations: ours.iterations,
        disagreement: None,
        inconclusive: false,
    };
    if activity == Activity::NonFinite {
        c.reference = Status::InvalidInput;
        if our_status != Status::InvalidInput {
            c.disagreement = Some(format!(
                "non-finite parameter gave {our_status:?}, expected InvalidInput"
            ));
        }
        return c;
    }
    let Some(r) = reference else {
        c.disagreement = Some("no reference solution".into());
        return c;
    };
    c.reference = r.status.unwrap_or(Status::Other);
    if !matches!(c.reference, Status::Solved | Status::Infeasible) {
        // nothing to compare against: not an agreement (see `inconclusive`)
        c.disagreement = Some(format!(
            "reference inconclusive ({:?}; ours {our_status:?})",
            c.reference
        ));
        c.inconclusive = true;
        return c;
    }
    if c.reference != our_status {
        c.disagreement = Some(format!(
            "status {our_status:?}, reference {:?}",
            c.reference
        ));
        return c;
    }
    if our_status != Status::Solved {
        return c;
    }
    c.objective_error = (ours.objective - r.objective).abs() / r.objective.abs().max(1.0);
    let scale = flat(&r.u)
        .chain(flat(&r.x))
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1.0);
    c.solution_error = flat(&ours.u)
        .chain(flat(&ours.x))
        .zip(flat(&r.u).chain(flat(&r.x)))
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    let yscale = flat(&r.y).fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    // every row: a multiplier on a row the reference leaves inactive is as
    // wrong as a missing one
    c.multiplier_error = flat(&ours.y)
        .zip(flat(&r.y))
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / yscale;
    let negative = flat(&ours.y).fold(0.0f64, |m, v| m.max(-v)) / yscale;
    let nan =
        !ours.objective.is_finite() || flat(&ours.u).chain(flat(&ours.x)).any(|v| !v.is_finite());
    if nan {
        c.disagreement = Some("non-finite value in a Solved solution".into());
    } else if negative > bars.multiplier {
        c.disagreement = Some(format!(
            "a multiplier is negative: {:.2e} (relative)",
            -negative
        ));
    } else if c.objective_error > bars.objective {
        c.disagreement = Some(format!(
            "objective differs by {:.2e} (relative)",
            c.objective_error
        ));
    } else if c.solution_error > bars.solution {
        c.disagreement = Some(format!(
            "solution differs by {:.2e} (relative)",
            c.solution_error
        ));
    } else if c.multiplier_error > bars.multiplier {
        c.disagreement = Some(format!(
            "multipliers differ by {:.2e} (relative)",
            c.multiplier_error
        ));
    }
    c
}
