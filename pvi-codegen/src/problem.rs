//! The problem model: one validated QP family, independent of the front end
//! (TOML file or macro tokens) it came from.
//!
//! *Semver exempt*: this module is public for the project's tools and tests;
//! its shape may change between minor versions.

/// A dense matrix stored as rows.
pub type Matrix = Vec<Vec<f64>>;

/// One QP family (solver-contract.md, "Problem family"):
///
/// minimise   sum_{j=1..N} (x_j - xr_j)' Q_j (x_j - xr_j) + sum_{j=0..N-1} (u_j - ur_j)' R (u_j - ur_j)
/// subject to x_{j+1} = Phi_j x_j + Gamma_j u_j + c_j,  A_j x_j <= b_j,  u_lo <= u_j <= u_hi,
///            |u_j - u_{j-1}| <= delta (u_{-1} a parameter).
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Module name (a snake_case identifier).
    pub name: String,
    /// Horizon N.
    pub horizon: usize,
    /// NX.
    pub states: usize,
    /// NU.
    pub inputs: usize,
    /// NC: state-constraint rows per stage.
    pub state_rows: usize,
    /// Q (NX x NX, symmetric positive definite).
    pub state_weight: Matrix,
    /// R (NU x NU, symmetric positive definite).
    pub input_weight: Matrix,
    /// Q_N (NX x NX).
    pub terminal_weight: Matrix,
    /// Phi_j, Gamma_j given per stage.
    pub time_varying: bool,
    /// Offsets c_j are parameters.
    pub affine: bool,
    /// One A_j per stage instead of a shared A.
    pub per_stage_constraints: bool,
    /// Constant input bounds (both or neither).
    pub input_bounds: Option<InputBounds>,
    /// The state rows made soft with slacks and an exact penalty.
    pub soft_rows: Option<SoftRows>,
    /// Input-rate rows |u_j - u_{j-1}| <= delta, u_{-1} the parameter `u_prev`.
    pub input_rate: Option<InputRate>,
    /// Iteration bound, tolerance, refinement, regularisation, ordering and code mode.
    pub settings: Settings,
}

/// Soft state rows: each row i of stage j becomes
///
/// ```text
/// A_j x_j - sigma_j <= b_j,   sigma_j >= 0,   cost + rho_1 sum sigma + rho_2 sum sigma^2
/// ```
///
/// so the QP is feasible for any parameters. The penalty is exact: when the
/// hard problem is feasible and rho_1 exceeds its largest multiplier y, the
/// soft problem has sigma = 0 and the hard solution (Nocedal and Wright,
/// Theorem 17.3). rho_2 > 0 keeps the slack block of the Hessian definite.
#[derive(Clone, Debug, PartialEq)]
pub struct SoftRows {
    /// rho_1 (> 0).
    pub linear: f64,
    /// rho_2 (> 0).
    pub quadratic: f64,
}

/// Constant input bounds u_lo <= u_j <= u_hi, the same at every stage.
#[derive(Clone, Debug, PartialEq)]
pub struct InputBounds {
    /// u_lo, NU entries.
    pub lower: Vec<f64>,
    /// u_hi, NU entries (each above its u_lo).
    pub upper: Vec<f64>,
}

/// Input-rate (slew) rows, elementwise, with u_{-1} the parameter `u_prev`
/// (the input applied last):
///
/// ```text
/// -first <= u_0 - u_prev <= first,   -step <= u_j - u_{j-1} <= step  (j = 1..N-1)
/// ```
///
/// `first` differs from `step` when the controller runs faster than the
/// stages are long: u_0 follows the last applied input one control period
/// later, u_j follows u_{j-1} one stage later.
#[derive(Clone, Debug, PartialEq)]
pub struct InputRate {
    /// delta between consecutive stages, NU entries (> 0).
    pub step: Vec<f64>,
    /// delta between u_prev and u_0, NU entries (> 0; `step` unless the spec says).
    pub first: Vec<f64>,
}

/// The iteration bounds a spec (and, at run time, `Solver::set_settings`)
/// may set: a zero bound never solves anything, and past 1000 an
/// interior point that has not converged will not.
pub const MAX_ITERATIONS_RANGE: core::ops::RangeInclusive<u32> = 1..=1000;

/// The open interval a tolerance must lie in: outside (0, 1) it is either
/// unreachable or meaningless.
pub const TOLERANCE_BOUNDS: (f64, f64) = (0.0, 1.0);

/// How the emitted solver iterates.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Hard bound on interior-point iterations.
    pub max_iterations: u32,
    /// Relative tolerance on primal residual, dual residual and gap.
    pub tolerance: f64,
    /// Iterative-refinement passes against the unregularised KKT matrix.
    pub refinement_steps: u32,
    /// Static regularisation: +eps on primal pivots, -eps on equality pivots.
    pub regularisation: f64,
    /// A problem whose every feasible point has an entry of this magnitude
    /// or more is reported Infeasible (`solver.infeasibility_radius`;
    /// `None`: only the Farkas test against the iterate's norm).
    pub infeasibility_radius: Option<f64>,
    /// Elimination strategy requested by the spec.
    pub ordering: OrderingChoice,
    /// Straight-line code, loops over stages, or the generator's choice.
    pub code: CodeChoice,
    /// A deliberate fault in the emitted solver, to show that the checks
    /// catch it (`pvi-codegen verify --mutate`); no spec sets it.
    #[doc(hidden)]
    pub mutation: Option<Mutation>,
}

/// A deliberate fault the emitter can plant, for testing the tests.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mutation {
    /// The first row of the KKT product `kkt_mul` with its sign flipped.
    KernelSign,
    /// The row multipliers unscaled by dividing instead of multiplying.
    MultiplierScale,
    /// Every refinement pass computes its correction and drops it.
    DroppedRefinement,
}

impl Mutation {
    /// The command line's spelling.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "kernel-sign" => Some(Self::KernelSign),
            "multiplier-scale" => Some(Self::MultiplierScale),
            "dropped-refinement" => Some(Self::DroppedRefinement),
            _ => None,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 30,
            tolerance: 1e-9,
            refinement_steps: 0,
            // small: with the dynamics multipliers after their states (`order::min_degree`)
            // no pivot of H needs it, and the refinement it causes costs an H-solve
            regularisation: 1e-14,
            infeasibility_radius: None,
            ordering: OrderingChoice::Auto,
            code: CodeChoice::Auto,
            mutation: None,
        }
    }
}

/// How the factorisation, the solves and the KKT products are written out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CodeChoice {
    /// The plan's choice (the `plan` module).
    Auto,
    /// Every operation on its own line, indices as literals.
    Unrolled,
    /// Runs of identical stages rolled into loops with the stage body unrolled.
    Looped,
}

impl CodeChoice {
    /// The spec's spelling (`"auto"`, `"unrolled"`, `"looped"`), or `None`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(Self::Auto),
            "unrolled" => Some(Self::Unrolled),
            "looped" => Some(Self::Looped),
            _ => None,
        }
    }
}

/// Which elimination order the generator uses for the KKT factorisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderingChoice {
    /// The candidate with the fewest estimated flops per solve
    /// (`cost_model`), the range-space order only
    /// while the weights' spread is within
    /// `plan::RANGE_SPACE_MAX_WEIGHT_SPREAD`.
    Auto,
    /// Greedy minimum degree on the KKT graph.
    MinDegree,
    /// Stage by stage from the end of the horizon (a Riccati-like sweep).
    Stagewise,
    /// Cost-and-dynamics block first (factorised once per solve), inequality rows last.
    Schur,
    /// Primal variables first (constant pivots), then the multipliers stage by stage.
    RangeSpace,
}

impl OrderingChoice {
    /// The spec's spelling (`"auto"`, `"min_degree"`, `"stagewise"`, `"schur"`, `"range_space"`), or `None`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(Self::Auto),
            "min_degree" => Some(Self::MinDegree),
            "stagewise" => Some(Self::Stagewise),
            "schur" => Some(Self::Schur),
            "range_space" => Some(Self::RangeSpace),
            _ => None,
        }
    }
}

impl Problem {
    /// Number of primal variables: z = (u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N, sigma).
    pub fn num_primal(&self) -> usize {
        self.horizon * (self.inputs + self.states) + self.num_slacks()
    }
    /// Slacks of soft rows: one per state row and stage (0 unless soft).
    pub fn num_slacks(&self) -> usize {
        if self.soft_rows.is_some() {
            self.horizon * self.state_rows
        } else {
            0
        }
    }
    /// Index of `sigma_j[i]` (j = 1..N) in z: after x_N.
    pub fn slack_index(&self, j: usize, i: usize) -> usize {
        self.horizon * (self.inputs + self.states) + (j - 1) * self.state_rows + i
    }
    /// The rows sigma >= 0 of the slacks in lam (empty without soft rows):
    /// after the state rows and the input bounds.
    pub fn slack_rows(&self) -> core::ops::Range<usize> {
        let start = self.horizon * self.state_rows + self.num_bound_rows();
        start..start + self.num_slacks()
    }
    /// Number of equality rows (dynamics).
    pub fn num_equalities(&self) -> usize {
        self.horizon * self.states
    }
    /// Number of inequality rows: state rows first, then upper, then lower
    /// input bounds, then sigma >= 0 for soft rows, then the upper and
    /// lower input-rate rows.
    pub fn num_inequalities(&self) -> usize {
        self.horizon * self.state_rows
            + self.num_bound_rows()
            + self.num_slacks()
            + self.num_rate_rows()
    }
    /// Upper plus lower input-rate rows.
    pub fn num_rate_rows(&self) -> usize {
        if self.input_rate.is_some() {
            2 * self.horizon * self.inputs
        } else {
            0
        }
    }
    /// Offset in lam of the first upper input-rate row (the lower ones
    /// follow N NU rows later).
    pub fn rate_row_offset(&self) -> usize {
        self.horizon * self.state_rows + self.num_bound_rows() + self.num_slacks()
    }
    /// Whether every instance has a feasible point, whatever its
    /// parameters: no hard state row (none, or all soft: a slack meets any
    /// row), and not both input bounds and rate rows (bounds alone are met
    /// inside the box, rate rows alone by u_j = u_prev; together they miss
    /// each other when u_prev is far outside the box).
    pub fn always_feasible(&self) -> bool {
        (self.state_rows == 0 || self.soft_rows.is_some())
            && !(self.input_bounds.is_some() && self.input_rate.is_some())
    }
    /// Upper plus lower input-bound rows.
    pub fn num_bound_rows(&self) -> usize {
        if self.input_bounds.is_some() {
            2 * self.horizon * self.inputs
        } else {
            0
        }
    }
    /// Index of u_j (j = 0..N-1) in z.
    pub fn u_index(&self, j: usize) -> usize {
        j * (self.inputs + self.states)
    }
    /// Index of x_j (j = 1..N) in z.
    pub fn x_index(&self, j: usize) -> usize {
        (j - 1) * (self.inputs + self.states) + self.inputs
    }
    /// The weight of x_j: Q for j < N, Q_N at j = N.
    pub fn weight_of_state(&self, j: usize) -> &Matrix {
        if j == self.horizon {
            &self.terminal_weight
        } else {
            &self.state_weight
        }
    }
    /// Number of stored A matrices (1 when shared).
    pub fn num_constraint_matrices(&self) -> usize {
        if self.per_stage_constraints {
            self.horizon
        } else {
            1
        }
    }
    /// Number of stored (Phi, Gamma) pairs (1 unless time-varying).
    pub fn num_dynamics(&self) -> usize {
        if self.time_varying {
            self.horizon
        } else {
            1
        }
    }
}

impl Problem {
    /// The largest eigenvalue of Q, R and Q_N over the smallest (infinite when
    /// a weight is not positive definite, which `check` rejects).
    pub fn weight_spread(&self) -> f64 {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for w in [
            &self.state_weight,
            &self.input_weight,
            &self.terminal_weight,
        ] {
            for e in symmetric_eigenvalues(w) {
                lo = lo.min(e);
                hi = hi.max(e);
            }
        }
        if lo > 0.0 {
            hi / lo
        } else {
            f64::INFINITY
        }
    }
}

/// Eigenvalues of a small symmetric matrix by cyclic Jacobi rotations.
fn symmetric_eigenvalues(m: &[Vec<f64>]) -> Vec<f64> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    for _sweep in 0..50 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off <= 1e-30 * (1.0 + (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>()) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                // the rotation that zeroes a[p][q] (Golub and Van Loan, 8.5.2)
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[i][i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Jacobi eigenvalues of a symmetric matrix: trace and determinant
    /// of a 2 x 2 with known eigenvalues 1 and 3, and a diagonal unchanged.
    #[test]
    fn jacobi_finds_the_eigenvalues() {
        let mut e = symmetric_eigenvalues(&[vec![2.0, 1.0], vec![1.0, 2.0]]);
        e.sort_by(f64::total_cmp);
        assert!(
            (e[0] - 1.0).abs() < 1e-12 && (e[1] - 3.0).abs() < 1e-12,
            "{e:?}"
        );
        let d = symmetric_eigenvalues(&[vec![5.0, 0.0], vec![0.0, 1e-6]]);
        assert_eq!(d, vec![5.0, 1e-6]);
    }
}
