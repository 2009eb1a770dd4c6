//! Equivalence checking against Clarabel: one instance generator, one
//! reference solve, one comparison, shared by the project's tests, the
//! benches, `pvi-codegen verify` and downstream test suites (feature
//! `verify`).
//!
//! A generated module is adapted to [`GeneratedSolver`] with
//! [`adapt_solver!`](crate::adapt_solver); [`Instance`] is the parameter set
//! in the contract's layout, with dense `Vec`s.

mod certificate;
mod compare;
mod coverage;
mod degeneracy;
pub mod fuzz;
mod instances;
mod linalg;
mod objective_judgement;
mod params_json;
mod reference;
mod report;
mod targets;
#[doc(hidden)]
pub mod timing;
mod warm;

pub use crate::problem::{Matrix, Problem};
pub use certificate::cost_at;
pub use clarabel::algebra::CscMatrix;
pub use compare::{compare, Bars, Comparison};
pub use coverage::{exercised, Coverage, Exercised};
pub use instances::{
    activity_for, feasible_activity, instance_with_dynamics, random_instance, Activity,
};
pub use linalg::{expm, random_spd, zero_order_hold};
pub use params_json::{has_non_finite, parse_params};
pub use pvi_stats::{Histogram, Rng, Summary};
pub use reference::{
    prepare_clarabel, prepare_reference, qp_data, reference_solve, ClarabelSettings, QpData,
    ReferenceQp,
};
pub use report::{harness_main, run, run_instances, solution_distance, targeted, Report, Verdict};
pub use targets::{can_be_infeasible, target_for, targeted_instance, Target};
pub use warm::{next_receding_instance, warm_start_check, WarmReport};

/// One parameter set of a QP family, in the layout of the generated `Params`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Instance {
    /// Phi_k, k = 0..num_dynamics (one unless time-varying).
    pub phi: Vec<Matrix>,
    /// Gamma_k.
    pub gamma: Vec<Matrix>,
    /// c_j, j = 0..N-1 (empty unless affine).
    pub c: Vec<Vec<f64>>,
    /// x_0.
    pub x0: Vec<f64>,
    /// `x_ref[j - 1]` is xr_j.
    pub x_ref: Vec<Vec<f64>>,
    /// `u_ref[j]` is ur_j.
    pub u_ref: Vec<Vec<f64>>,
    /// A_k (NC rows of NX), one unless per stage.
    pub a: Vec<Matrix>,
    /// `b[j - 1]` is b_j.
    pub b: Vec<Vec<f64>>,
    /// u_prev, the input applied last (empty unless the family has input-rate rows).
    pub u_prev: Vec<f64>,
}

/// How a solve ended, in terms common to every generated module and Clarabel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The optimum, within the tolerance.
    Solved,
    /// The iteration bound was hit.
    MaxIterations,
    /// Primal infeasibility was proved.
    Infeasible,
    /// A parameter was not finite.
    InvalidInput,
    /// A reference outcome the generated solver has no name for.
    Other,
}

/// A solution in the contract's layout.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// How the solve ended (`None`: not run).
    pub status: Option<Status>,
    /// `u[j]` is u_j, j = 0..N-1.
    pub u: Vec<Vec<f64>>,
    /// `x[j - 1]` is x_j, j = 1..N.
    pub x: Vec<Vec<f64>>,
    /// Multipliers of the state rows, `y[j - 1]` for stage j.
    pub y: Vec<Vec<f64>>,
    /// Multipliers of u_lo <= u_j and u_j <= u_hi, `[j]` for stage j
    /// (empty when the family has no input bounds).
    pub y_lower: Vec<Vec<f64>>,
    /// (see `y_lower`)
    pub y_upper: Vec<Vec<f64>>,
    /// Multipliers of u_j - u_{j-1} >= -delta and <= delta, `[j]` for
    /// stage j (empty when the family has no input-rate rows).
    pub y_rate_lower: Vec<Vec<f64>>,
    /// (see `y_rate_lower`)
    pub y_rate_upper: Vec<Vec<f64>>,
    /// The cost at (u, x), constants included.
    pub objective: f64,
    /// Newton steps (interior-point iterations) taken.
    pub iterations: u32,
}

/// A generated solver behind a common, allocating interface (for tests and tools).
pub trait GeneratedSolver {
    /// The outcome of one instance.
    fn solve_instance(&mut self, inst: &Instance) -> Outcome {
        self.solve_timed(inst).0
    }
    /// The outcome and the time of `Solver::solve` alone (us), parameters copied before.
    fn solve_timed(&mut self, inst: &Instance) -> (Outcome, f64);
    /// The same for `Solver::solve_warm_shifted(params, stages)`: the
    /// finish tries the last solve's active set, shifted, first.
    fn solve_warm_timed(&mut self, inst: &Instance, stages: usize) -> (Outcome, f64);
}

/// Implements [`GeneratedSolver`] for a new type wrapping a generated module's `Solver`.
///
/// ```ignore
/// pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);
/// let mut s = PandaPvi::new();
/// ```
#[macro_export]
macro_rules! adapt_solver {
    ($name:ident, $($m:ident)::+) => {
        pub struct $name(::std::boxed::Box<$($m)::+::Solver>, ::std::boxed::Box<$($m)::+::Params>);
        impl $name {
            pub fn new() -> Self {
                $name(::std::boxed::Box::new($($m)::+::Solver::new()), ::std::boxed::Box::new(Default::default()))
            }
            /// Copies an instance into the module's `Params`.
            pub fn params(&mut self, inst: &$crate::verify::Instance) -> &$($m)::+::Params {
                use $($m)::+ as m;
                let p = &mut *self.1;
                for (k, phi) in inst.phi.iter().enumerate() {
                    let dst = p.stage_phi_mut(k);
                    for r in 0..m::NX { for c in 0..m::NX { dst[r][c] = phi[r][c]; } }
                }
                for (k, gamma) in inst.gamma.iter().enumerate() {
                    let dst = p.stage_gamma_mut(k);
                    for r in 0..m::NX { for c in 0..m::NU { dst[r][c] = gamma[r][c]; } }
                }
                for (k, c) in inst.c.iter().enumerate() {
                    if let Some(dst) = p.stage_offset_mut(k) { dst.copy_from_slice(c); }
                }
                p.x0.copy_from_slice(&inst.x0);
                for j in 0..m::N {
                    p.x_ref[j].copy_from_slice(&inst.x_ref[j]);
                    p.u_ref[j].copy_from_slice(&inst.u_ref[j]);
                }
                for (k, a) in inst.a.iter().enumerate() {
                    if let Some(dst) = p.stage_constraint_mut(k) {
                        for (row, src) in dst.iter_mut().zip(a) { row.copy_from_slice(src); }
                    }
                }
                for (k, b) in inst.b.iter().enumerate() {
                    if let Some(dst) = p.stage_rhs_mut(k) { dst.copy_from_slice(b); }
                }
                if let Some(dst) = p.previous_input_mut() { dst.copy_from_slice(&inst.u_prev); }
                &*self.1
            }
            /// The wrapped solver, for direct (allocation-free) use.
            pub fn solver(&mut self) -> &mut $($m)::+::Solver { &mut self.0 }
        }
        impl $crate::verify::GeneratedSolver for $name {
            fn solve_timed(&mut self, inst: &$crate::verify::Instance) -> ($crate::verify::Outcome, f64) {
                self.params(inst);
                let start = ::std::time::Instant::now();
                self.0.solve(&self.1);
                let elapsed = start.elapsed().as_secs_f64() * 1e6;
                (self.outcome(), elapsed)
            }
            fn solve_warm_timed(&mut self, inst: &$crate::verify::Instance, stages: usize) -> ($crate::verify::Outcome, f64) {
                self.params(inst);
                let start = ::std::time::Instant::now();
                self.0.solve_warm_shifted(&self.1, stages);
                let elapsed = start.elapsed().as_secs_f64() * 1e6;
                (self.outcome(), elapsed)
            }
        }
        impl $name {
            /// The last solution as an [`Outcome`]($crate::verify::Outcome).
            fn outcome(&self) -> $crate::verify::Outcome {
                use $($m)::+ as m;
                let sol = self.0.solution();
                let status = match sol.info.status {
                    m::Status::Solved => $crate::verify::Status::Solved,
                    m::Status::MaxIterations => $crate::verify::Status::MaxIterations,
                    m::Status::Infeasible => $crate::verify::Status::Infeasible,
                    m::Status::InvalidInput => $crate::verify::Status::InvalidInput,
                };
                $crate::verify::Outcome {
                    status: Some(status),
                    u: sol.u.iter().map(|v| v.to_vec()).collect(),
                    x: sol.x.iter().map(|v| v.to_vec()).collect(),
                    y: sol.y.iter().map(|v| v.to_vec()).collect(),
                    y_lower: if m::INPUT_LOWER.is_some() { sol.y_lower.iter().map(|v| v.to_vec()).collect() } else { ::std::vec::Vec::new() },
                    y_upper: if m::INPUT_UPPER.is_some() { sol.y_upper.iter().map(|v| v.to_vec()).collect() } else { ::std::vec::Vec::new() },
                    y_rate_lower: sol.rate_multipliers().map_or(::std::vec::Vec::new(), |(lo, _)| lo.iter().map(|v| v.to_vec()).collect()),
                    y_rate_upper: sol.rate_multipliers().map_or(::std::vec::Vec::new(), |(_, hi)| hi.iter().map(|v| v.to_vec()).collect()),
                    objective: sol.objective,
                    iterations: sol.info.iterations,
                }
            }
        }
    };
}
