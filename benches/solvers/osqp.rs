//! OSQP (C, built by cmake) on the same instances: equality rows as l = u,
//! inequality rows with l = -inf; cold-started, polished, at eps 1e-5 and
//! 1e-7, each solve's accuracy against Clarabel at 1e-12.

use crate::common::{accuracy, best_of_three_us, check_reference, instances, outcome_from_z, spec};
use criterion::black_box;
use osqp::{CscMatrix, Problem, Settings, Status};
use pvi_codegen::verify::{self, GeneratedSolver};
use pvi_stats::Summary;
use std::borrow::Cow;

fn csc(m: &pvi_codegen::verify::CscMatrix<f64>) -> CscMatrix<'static> {
    CscMatrix {
        nrows: m.m,
        ncols: m.n,
        indptr: Cow::Owned(m.colptr.clone()),
        indices: Cow::Owned(m.rowval.clone()),
        data: Cow::Owned(m.nzval.clone()),
    }
}

pub struct Osqp {
    problem: Problem,
    constant: f64,
}

impl Osqp {
    /// Set up with tolerance `eps` (absolute and relative), polishing on,
    /// warm start off (every solve starts cold, as the others do).
    pub fn new(data: &pvi_codegen::verify::QpData, eps: f64) -> Option<Osqp> {
        let lower: Vec<f64> = (0..data.b.len())
            .map(|i| {
                if i < data.equalities {
                    data.b[i]
                } else {
                    -f64::INFINITY
                }
            })
            .collect();
        let settings = Settings::default()
            .verbose(false)
            .eps_abs(eps)
            .eps_rel(eps)
            .polish(true)
            .warm_start(false)
            .max_iter(20_000);
        let problem = Problem::new(
            csc(&data.p),
            &data.q,
            csc(&data.a),
            &lower,
            &data.b,
            &settings,
        )
        .ok()?;
        Some(Osqp {
            problem,
            constant: data.constant,
        })
    }

    /// The objective (constant included) and z if OSQP says solved.
    pub fn solve(&mut self) -> Option<(f64, Vec<f64>)> {
        match self.problem.solve() {
            Status::Solved(s) => Some((s.obj_val() + self.constant, s.x().to_vec())),
            _ => None,
        }
    }
}

/// OSQP beside the generated solver on one family: medians, p99 and the
/// accuracy of each against Clarabel at 1e-12.
pub fn osqp_family(name: &str, solver: &mut dyn GeneratedSolver, count: usize, eps: f64) {
    let p = spec(name);
    let (mut ours, mut solve_only, mut setup_solve) = (Vec::new(), Vec::new(), Vec::new());
    let (mut our_accuracy, mut osqp_accuracy) =
        (accuracy::Worst::default(), accuracy::Worst::default());
    let (mut failed, mut compared) = (0, 0);
    for inst in instances(&p, count, 77_000) {
        let Some(check) = check_reference(&p, &inst) else {
            continue;
        };
        compared += 1;
        let data = verify::qp_data(&p, &inst);
        let Some(mut qp) = Osqp::new(&data, eps) else {
            failed += 1;
            continue;
        };
        let Some((objective, z)) = qp.solve() else {
            failed += 1;
            continue;
        };
        osqp_accuracy.add(&outcome_from_z(&p, &z, objective), &check);
        solve_only.push(best_of_three_us(|| {
            black_box(qp.solve());
        }));
        setup_solve.push(best_of_three_us(|| {
            let mut q = Osqp::new(&data, eps).expect("set up once already");
            black_box(q.solve());
        }));
        let (outcome, us) = (0..3)
            .map(|_| solver.solve_timed(&inst))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("three solves");
        our_accuracy.add(&outcome, &check);
        ours.push(us);
    }
    let (o, r, s) = (
        Summary::of(&ours),
        Summary::of(&solve_only),
        Summary::of(&setup_solve),
    );
    println!(
        "| {name} | {eps:.0e} | {:.1} / {:.1} | {our_accuracy} | {:.1} / {:.1} | {:.1} / {:.1} | {osqp_accuracy} | {:.1}x | {failed} / {compared} |",
        o.median, o.p99, r.median, r.p99, s.median, s.p99, r.median / o.median
    );
}
