//! The reference: the same QP assembled for Clarabel and solved there.

use super::linalg::{dotv, matvec};
use super::{Instance, Outcome, Status};
use crate::problem::Problem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};

/// One instance as a sparse QP: min ½ z'Pz + q'z + constant subject to
/// rows 0..equalities of A z = b and the rest A z <= b (P upper triangular).
/// Built from the problem's definition, independently of the generator, for
/// Clarabel here and for other reference solvers in the benches.
pub struct QpData {
    /// P, upper triangular.
    pub p: CscMatrix<f64>,
    /// q.
    pub q: Vec<f64>,
    /// A: the equality rows, then the inequality rows.
    pub a: CscMatrix<f64>,
    /// b, in A's row order.
    pub b: Vec<f64>,
    /// How many of the first rows are equalities (the dynamics).
    pub equalities: usize,
    /// The cost's constant term (the references' own cost).
    pub constant: f64,
}

/// The QP of one instance (see [`QpData`]).
pub fn qp_data(p: &Problem, inst: &Instance) -> QpData {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let nz = p.num_primal();
    let mut q = vec![0.0; nz];
    let mut constant = 0.0;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        let u0 = p.u_index(j);
        let x0 = p.x_index(j + 1);
        for (at, w, r) in [
            (u0, &p.input_weight, &inst.u_ref[j]),
            (x0, p.weight_of_state(j + 1), &inst.x_ref[j]),
        ] {
            let wr = matvec(w, r);
            constant += dotv(r, &wr);
            for a in 0..w.len() {
                q[at + a] = -2.0 * wr[a];
                for b in a..w.len() {
                    if w[a][b] != 0.0 {
                        pi.push(at + a);
                        pj.push(at + b);
                        pv.push(2.0 * w[a][b]);
                    }
                }
            }
        }
    }
    // Soft rows: rho_1 sigma + rho_2 sigma^2 on each slack.
    if let Some(soft) = &p.soft_rows {
        for j in 1..=n {
            for i in 0..nc {
                let at = p.slack_index(j, i);
                q[at] = soft.linear;
                pi.push(at);
                pj.push(at);
                pv.push(2.0 * soft.quadratic);
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut rhs = Vec::new();
    let mut row = 0;
    for j in 0..n {
        let k = if p.time_varying { j } else { 0 };
        for r in 0..nx {
            ai.push(row);
            aj.push(p.x_index(j + 1) + r);
            av.push(1.0);
            for c in 0..nu {
                ai.push(row);
                aj.push(p.u_index(j) + c);
                av.push(-inst.gamma[k][r][c]);
            }
            let mut d = if p.affine { inst.c[j][r] } else { 0.0 };
            if j == 0 {
                d += dotv(&inst.phi[k][r], &inst.x0);
            } else {
                for c in 0..nx {
                    ai.push(row);
                    aj.push(p.x_index(j) + c);
                    av.push(-inst.phi[k][r][c]);
                }
            }
            rhs.push(d);
            row += 1;
        }
    }
    let ne = row;
    for j in 1..=n {
        let k = if p.per_stage_constraints { j - 1 } else { 0 };
        for i in 0..nc {
            for c in 0..nx {
                ai.push(row);
                aj.push(p.x_index(j) + c);
                av.push(inst.a[k][i][c]);
            }
            if p.soft_rows.is_some() {
                ai.push(row);
                aj.push(p.slack_index(j, i));
                av.push(-1.0);
            }
            rhs.push(inst.b[j - 1][i]);
            row += 1;
        }
    }
    if let Some(bounds) = &p.input_bounds {
        for (sign, limit) in [(1.0, &bounds.upper), (-1.0, &bounds.lower)] {
            for j in 0..n {
                for i in 0..nu {
                    ai.push(row);
                    aj.push(p.u_index(j) + i);
                    av.push(sign);
                    rhs.push(sign * limit[i]);
                    row += 1;
                }
            }
        }
    }
    if p.soft_rows.is_some() {
        for j in 1..=n {
            for i in 0..nc {
                ai.push(row);
                aj.push(p.slack_index(j, i));
                av.push(-1.0);
                rhs.push(0.0);
                row += 1;
            }
        }
    }
    // the rate rows come last: u_j - u_{j-1} <= delta, then -(u_j - u_{j-1}) <= delta
    if let Some(rate) = &p.input_rate {
        for sign in [1.0, -1.0] {
            for j in 0..n {
                for i in 0..nu {
                    ai.push(row);
                    aj.push(p.u_index(j) + i);
                    av.push(sign);
                    if j == 0 {
                        rhs.push(rate.first[i] + sign * inst.u_prev[i]);
                    } else {
                        ai.push(row);
                        aj.push(p.u_index(j - 1) + i);
                        av.push(-sign);
                        rhs.push(rate.step[i]);
                    }
                    row += 1;
                }
            }
        }
    }
    QpData {
        p: pm,
        q,
        a: CscMatrix::new_from_triplets(row, nz, ai, aj, av),
        b: rhs,
        equalities: ne,
        constant,
    }
}

/// The QP in Clarabel's form: [E; G] z + s = [d; h], s in {0}^NE x R+^NI,
/// at the reference's tolerances (1e-11: for checking answers).
pub fn prepare_reference(p: &Problem, inst: &Instance) -> Option<ReferenceQp> {
    prepare_clarabel(p, inst, ClarabelSettings::Reference)
}

/// Which Clarabel settings a solve uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClarabelSettings {
    /// Gap and feasibility tolerances 1e-11: the reference answers are checked against.
    Reference,
    /// Clarabel's defaults: what a user who switches from Clarabel had, the
    /// settings speed ratios are quoted against.
    Default,
    /// Tolerances 1e-12: the reference each timed solver's accuracy is
    /// measured against in the bench (the reference itself included).
    Check,
}

/// The QP in Clarabel's form with the given settings.
pub fn prepare_clarabel(
    p: &Problem,
    inst: &Instance,
    which: ClarabelSettings,
) -> Option<ReferenceQp> {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let QpData {
        p: pm,
        q,
        a: am,
        b: rhs,
        equalities: ne,
        constant,
    } = qp_data(p, inst);
    let ni = rhs.len() - ne;
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(ne)];
    if ni > 0 {
        cones.push(NonnegativeConeT(ni));
    }
    let settings = match which {
        ClarabelSettings::Reference => DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-11)
            .tol_gap_rel(1e-11)
            .tol_feas(1e-11)
            .tol_ktratio(1e-9)
            .max_iter(200)
            .build(),
        ClarabelSettings::Default => DefaultSettingsBuilder::default().verbose(false).build(),
        ClarabelSettings::Check => DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .tol_ktratio(1e-10)
            .max_iter(400)
            .build(),
    }
    .expect("valid settings");
    let solver = DefaultSolver::new(&pm, &q, &am, &rhs, &cones, settings).ok()?;
    Some(ReferenceQp {
        solver,
        constant,
        dims: (n, nx, nu, nc, ne),
        bounds: p.input_bounds.is_some(),
        rate_rows_at: p.input_rate.as_ref().map(|_| ne + p.rate_row_offset()),
        index: (0..n).map(|j| (p.u_index(j), p.x_index(j + 1))).collect(),
    })
}

/// Clarabel set up for one instance (for timing the solve alone).
pub struct ReferenceQp {
    solver: DefaultSolver<f64>,
    constant: f64,
    dims: (usize, usize, usize, usize, usize),
    bounds: bool,
    /// Where the rate rows start in Clarabel's rows, when the family has them.
    rate_rows_at: Option<usize>,
    index: Vec<(usize, usize)>,
}

impl ReferenceQp {
    /// Solves (again) and maps the result into the contract's layout.
    pub fn solve(&mut self) -> Outcome {
        let (n, nx, nu, nc, ne) = self.dims;
        self.solver.solve();
        let sol = &self.solver.solution;
        // the bound rows follow the state rows: u_j <= u_hi, then -u_j <= -u_lo
        let bound_multipliers = |which: usize| -> Vec<Vec<f64>> {
            if !self.bounds {
                return Vec::new();
            }
            let at = ne + n * nc + which * n * nu;
            (0..n)
                .map(|j| sol.z[at + j * nu..at + (j + 1) * nu].to_vec())
                .collect()
        };
        let rate_multipliers = |which: usize| -> Vec<Vec<f64>> {
            let Some(start) = self.rate_rows_at else {
                return Vec::new();
            };
            let at = start + which * n * nu;
            (0..n)
                .map(|j| sol.z[at + j * nu..at + (j + 1) * nu].to_vec())
                .collect()
        };
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Status::Infeasible
            }
            SolverStatus::MaxIterations => Status::MaxIterations,
            _ => Status::Other,
        };
        Outcome {
            status: Some(status),
            u: self
                .index
                .iter()
                .map(|&(u, _)| sol.x[u..u + nu].to_vec())
                .collect(),
            x: self
                .index
                .iter()
                .map(|&(_, x)| sol.x[x..x + nx].to_vec())
                .collect(),
            y: (0..n)
                .map(|j| sol.z[ne + j * nc..ne + (j + 1) * nc].to_vec())
                .collect(),
            y_upper: bound_multipliers(0),
            y_lower: bound_multipliers(1),
            y_rate_upper: rate_multipliers(0),
            y_rate_lower: rate_multipliers(1),
            objective: sol.obj_val + self.constant,
            iterations: sol.iterations,
        }
    }
}

/// Clarabel's solution of one instance (setup and solve).
pub fn reference_solve(p: &Problem, inst: &Instance) -> Outcome {
    match prepare_reference(p, inst) {
        Some(mut qp) => qp.solve(),
        None => Outcome {
            status: Some(Status::InvalidInput),
            ..Outcome::default()
        },
    }
}
