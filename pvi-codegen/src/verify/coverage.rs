//! Coverage: what a run's instances made the solver do, measured at the
//! reference optimum (rows and input bounds active, infeasible and
//! non-finite instances) and in the solver (iterations), so that a pass
//! says what it tested.

use super::{Activity, Instance, Outcome, Status};
use crate::problem::Problem;
use pvi_stats::{median, Histogram};

/// A row or bound is active at the optimum when its slack is at most this
/// fraction of the row's scale (1 + |b| for a row, 1 + |bound| for a bound).
const ACTIVE_SLACK: f64 = 1e-6;

/// What one instance exercised, at the reference optimum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Exercised {
    /// Stages with at least one active state row.
    pub row_stages: usize,
    /// Some input bound is active.
    pub bound: bool,
    /// Some input-rate row is active.
    pub rate: bool,
}

/// The activity of a solved reference: the stages with an active state row
/// and whether an input bound binds.
pub fn exercised(p: &Problem, inst: &Instance, reference: &Outcome) -> Exercised {
    let mut out = Exercised::default();
    // a soft row's slack moves with it, so its activity is its multiplier's
    let yscale = reference
        .y
        .iter()
        .flatten()
        .fold(1.0f64, |m, v| m.max(v.abs()));
    for j in 0..p.horizon {
        let k = if p.per_stage_constraints { j } else { 0 };
        let active = (0..p.state_rows).any(|i| {
            if p.soft_rows.is_some() {
                return reference.y[j][i] > ACTIVE_SLACK * yscale;
            }
            let row = &inst.a[k][i];
            let value: f64 = row.iter().zip(&reference.x[j]).map(|(a, x)| a * x).sum();
            let b = inst.b[j][i];
            b - value <= ACTIVE_SLACK * (1.0 + b.abs() + value.abs())
        });
        out.row_stages += usize::from(active);
    }
    if let Some(bounds) = &p.input_bounds {
        out.bound = reference.u.iter().any(|u| {
            u.iter().enumerate().any(|(i, &v)| {
                let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                hi - v <= ACTIVE_SLACK * (1.0 + hi.abs())
                    || v - lo <= ACTIVE_SLACK * (1.0 + lo.abs())
            })
        });
    }
    if let Some(rate) = &p.input_rate {
        out.rate = (0..p.horizon).any(|j| {
            (0..p.inputs).any(|i| {
                let (before, delta) = if j == 0 {
                    (inst.u_prev[i], rate.first[i])
                } else {
                    (reference.u[j - 1][i], rate.step[i])
                };
                let change = (reference.u[j][i] - before).abs();
                delta - change <= ACTIVE_SLACK * (1.0 + delta + before.abs())
            })
        });
    }
    out
}

/// The coverage of a run.
#[derive(Clone, Debug, Default)]
pub struct Coverage {
    /// Instances counted.
    pub instances: usize,
    /// Instances whose reference solved.
    pub feasible: usize,
    /// Of those, instances with some active row, and all their active stages.
    pub with_rows: usize,
    /// Stages with an active row, summed over the feasible instances.
    pub active_row_stages: usize,
    /// Stages of the feasible instances, for the share of active stages.
    pub feasible_stages: usize,
    /// Of those, instances with some active input bound.
    pub with_bounds: usize,
    /// Of those, instances with some active input-rate row.
    pub with_rate: usize,
    /// Instances the reference proved infeasible.
    pub infeasible: usize,
    /// Instances with a non-finite parameter.
    pub non_finite: usize,
    /// Our iterations on every instance the reference solved.
    pub iterations: Vec<u32>,
    /// Our iterations on the feasible instances.
    pub histogram: Histogram,
    /// The family has state rows (hard or soft), input bounds.
    has_rows: bool,
    has_bounds: bool,
    has_rate: bool,
}

impl Coverage {
    /// An empty tally for `p`'s family.
    pub fn new(p: &Problem) -> Coverage {
        Coverage {
            has_rows: p.state_rows > 0,
            has_bounds: p.input_bounds.is_some(),
            has_rate: p.input_rate.is_some(),
            ..Default::default()
        }
    }

    /// One instance: its activity class, the reference's outcome, our
    /// iterations, and what it exercised (for a solved reference).
    pub fn add(
        &mut self,
        p: &Problem,
        activity: Activity,
        inst: &Instance,
        reference: Option<&Outcome>,
        iterations: u32,
    ) {
        self.instances += 1;
        if activity == Activity::NonFinite {
            self.non_finite += 1;
            return;
        }
        let Some(r) = reference else { return };
        match r.status {
            Some(Status::Solved) => {
                let e = exercised(p, inst, r);
                self.feasible += 1;
                self.feasible_stages += p.horizon;
                self.with_rows += usize::from(e.row_stages > 0);
                self.active_row_stages += e.row_stages;
                self.with_bounds += usize::from(e.bound);
                self.with_rate += usize::from(e.rate);
                self.iterations.push(iterations);
                self.histogram.add(iterations);
            }
            Some(Status::Infeasible) => self.infeasible += 1,
            _ => {}
        }
    }

    fn percent(part: usize, whole: usize) -> f64 {
        if whole == 0 {
            0.0
        } else {
            100.0 * part as f64 / whole as f64
        }
    }

    /// Why the run tested less than the spec has: a kind of constraint the
    /// family has that no feasible instance made active. None when it did.
    pub fn weakness(&self) -> Option<String> {
        let mut missing = Vec::new();
        if self.feasible == 0 {
            return Some("no instance was feasible".into());
        }
        if self.has_rows && self.with_rows == 0 {
            missing.push("state rows");
        }
        if self.has_bounds && self.with_bounds == 0 {
            missing.push("input bounds");
        }
        if self.has_rate && self.with_rate == 0 {
            missing.push("input-rate rows");
        }
        if self.iterations.iter().all(|&k| k == 0)
            && (self.has_rows || self.has_bounds || self.has_rate)
        {
            missing.push("any iteration (every solve ended at the reference guess)");
        }
        (!missing.is_empty()).then(|| {
            format!(
                "weak run: no feasible instance exercised {}",
                missing.join(", ")
            )
        })
    }
}

impl std::fmt::Display for Coverage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let max = self.iterations.iter().copied().max().unwrap_or(0);
        let as_f64: Vec<f64> = self.iterations.iter().map(|&k| f64::from(k)).collect();
        let med = if as_f64.is_empty() {
            0.0
        } else {
            median(&as_f64)
        };
        writeln!(
            f,
            "coverage: rows active in {:.0} % of feasible instances (stages: {:.0} %), input bounds active in {:.0} %, infeasible {:.0} %, non-finite {:.0} %, iterations max {max}, median {med:.0}",
            Self::percent(self.with_rows, self.feasible),
            Self::percent(self.active_row_stages, self.feasible_stages),
            Self::percent(self.with_bounds, self.feasible),
            Self::percent(self.infeasible, self.instances),
            Self::percent(self.non_finite, self.instances),
        )?;
        if self.has_rate {
            writeln!(
                f,
                "coverage: input-rate rows active in {:.0} % of feasible instances",
                Self::percent(self.with_rate, self.feasible)
            )?;
        }
        write!(
            f,
            "coverage: iterations on feasible instances: {}",
            self.histogram
        )
    }
}
