//! The one small trait through which the controller drives any generated
//! solver (the project's own or a user's): element-wise setters into the
//! solver's `Params`, a solve, and the plan. Implement it for a generated
//! module with [`impl_mpc_qp!`](crate::impl_mpc_qp). Nothing allocates.

/// How a solve ended (the generated module's `Status`, mapped).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// The generated solver solved it.
    Solved,
    /// The iteration bound was hit.
    MaxIterations,
    /// The problem was proved infeasible.
    Infeasible,
    /// A parameter was not finite.
    InvalidInput,
    /// The hard problem was infeasible or stalled; its soft-row twin was
    /// solved (see [`SoftFallback`]).
    SoftSolved,
}

impl QpStatus {
    /// The status as metrics.json and log.csv spell it.
    pub fn name(self) -> &'static str {
        match self {
            QpStatus::Solved => "solved",
            QpStatus::SoftSolved => "soft_solved",
            QpStatus::MaxIterations => "max_iterations",
            QpStatus::Infeasible => "infeasible",
            QpStatus::InvalidInput => "invalid_input",
        }
    }
}

/// A generated MPC solver seen by the controller. Stage indices follow the
/// contract: states x_j for j = 1..=N, inputs u_j for j = 0..N-1. Setters
/// write the shared matrix at every stage when the spec is time-varying or
/// per stage.
pub trait MpcQp {
    /// Horizon N, states NX, inputs NU, state rows NC.
    fn dims(&self) -> (usize, usize, usize, usize);
    /// Entry (r, c) of Phi (every stage).
    fn set_phi(&mut self, r: usize, c: usize, v: f64);
    /// Entry (r, c) of Gamma (every stage).
    fn set_gamma(&mut self, r: usize, c: usize, v: f64);
    /// Entry i of x_0.
    fn set_x0(&mut self, i: usize, v: f64);
    /// xr_j, j = 1..=N.
    fn set_x_ref(&mut self, j: usize, i: usize, v: f64);
    /// ur_j, j = 0..N-1.
    fn set_u_ref(&mut self, j: usize, i: usize, v: f64);
    /// Entry k of constraint row `row` (all stages).
    fn set_row(&mut self, row: usize, k: usize, v: f64);
    /// b_j of row `row`, j = 1..=N.
    fn set_rhs(&mut self, j: usize, row: usize, v: f64);
    /// Entry i of u_prev, the input applied last, which input-rate rows
    /// bound u_0 against; solvers without rate rows ignore it.
    fn set_u_prev(&mut self, _i: usize, _v: f64) {}
    /// Entry i of the offset c_j (j = 0..N-1) of affine dynamics
    /// x_{j+1} = Phi x_j + Gamma u_j + c_j; solvers without offsets ignore it.
    fn set_offset(&mut self, _j: usize, _i: usize, _v: f64) {}
    /// Warm start: with `Some(stages)` each solve first tries the last
    /// solve's active set shifted by `stages` (the generated
    /// `solve_warm_shifted`), with `None` it solves cold (the default).
    /// The statuses are a cold solve's; only the time changes.
    fn set_warm_start(&mut self, _stages: Option<usize>) {}
    /// Solves; the status and the Newton steps taken.
    fn solve(&mut self) -> (QpStatus, u32);
    /// The last solve, or a solver behind it (the hard QP of a
    /// [`SoftFallback`]), ran into its iteration bound.
    fn stalled(&self) -> bool {
        false
    }
    /// Planned u_j of the last solve.
    fn input(&self, j: usize, i: usize) -> f64;
    /// Planned x_j (j = 1..=N) of the last solve.
    fn state(&self, j: usize, i: usize) -> f64;
}

/// Implements [`MpcQp`] for a new type wrapping a generated module.
///
/// ```ignore
/// pvi::impl_mpc_qp!(MyQp, my_crate::my_robot);
/// let qp = MyQp::new();
/// ```
#[macro_export]
macro_rules! impl_mpc_qp {
    ($name:ident, $($m:ident)::+) => {
        /// Generated solver and its parameters, driven through [`MpcQp`](crate::qp::MpcQp).
        pub struct $name {
            solver: ::std::boxed::Box<$($m)::+::Solver>,
            params: ::std::boxed::Box<$($m)::+::Params>,
            /// The stages a warm solve shifts the last active set by; None: cold.
            warm: ::core::option::Option<usize>,
        }
        impl $name {
            /// The solver and zeroed parameters.
            pub fn new() -> Self {
                $name {
                    solver: ::std::boxed::Box::new($($m)::+::Solver::new()),
                    params: ::std::boxed::Box::default(),
                    warm: None,
                }
            }
        }
        impl ::core::default::Default for $name {
            fn default() -> Self { Self::new() }
        }
        impl $crate::qp::MpcQp for $name {
            fn dims(&self) -> (usize, usize, usize, usize) {
                use $($m)::+ as m;
                (m::N, m::NX, m::NU, m::NC)
            }
            fn set_phi(&mut self, r: usize, c: usize, v: f64) {
                use $($m)::+ as m;
                for k in 0..(if m::TIME_VARYING { m::N } else { 1 }) { self.params.stage_phi_mut(k)[r][c] = v; }
            }
            fn set_gamma(&mut self, r: usize, c: usize, v: f64) {
                use $($m)::+ as m;
                for k in 0..(if m::TIME_VARYING { m::N } else { 1 }) { self.params.stage_gamma_mut(k)[r][c] = v; }
            }
            fn set_x0(&mut self, i: usize, v: f64) { self.params.x0[i] = v; }
            fn set_x_ref(&mut self, j: usize, i: usize, v: f64) { self.params.x_ref[j - 1][i] = v; }
            fn set_u_ref(&mut self, j: usize, i: usize, v: f64) { self.params.u_ref[j][i] = v; }
            fn set_row(&mut self, row: usize, k: usize, v: f64) {
                use $($m)::+ as m;
                for s in 0..(if m::PER_STAGE_CONSTRAINTS { m::N } else { 1 }) {
                    if let Some(a) = self.params.stage_constraint_mut(s) { a[row][k] = v; }
                }
            }
            fn set_rhs(&mut self, j: usize, row: usize, v: f64) {
                if let Some(b) = self.params.stage_rhs_mut(j - 1) { b[row] = v; }
            }
            fn set_u_prev(&mut self, i: usize, v: f64) {
                if let Some(u) = self.params.previous_input_mut() { u[i] = v; }
            }
            fn set_offset(&mut self, j: usize, i: usize, v: f64) {
                if let Some(c) = self.params.stage_offset_mut(j) { c[i] = v; }
            }
            fn set_warm_start(&mut self, stages: ::core::option::Option<usize>) { self.warm = stages; }
            fn solve(&mut self) -> ($crate::qp::QpStatus, u32) {
                use $($m)::+ as m;
                let info = match self.warm {
                    Some(stages) => self.solver.solve_warm_shifted(&self.params, stages).info,
                    None => self.solver.solve(&self.params).info,
                };
                let status = match info.status {
                    m::Status::Solved => $crate::qp::QpStatus::Solved,
                    m::Status::MaxIterations => $crate::qp::QpStatus::MaxIterations,
                    m::Status::Infeasible => $crate::qp::QpStatus::Infeasible,
                    m::Status::InvalidInput => $crate::qp::QpStatus::InvalidInput,
                };
                (status, info.iterations)
            }
            fn input(&self, j: usize, i: usize) -> f64 { self.solver.solution().u[j][i] }
            fn state(&self, j: usize, i: usize) -> f64 { self.solver.solution().x[j - 1][i] }
        }
    };
}

/// A hard QP with its soft-row twin (same family, `soft_penalty` in the
/// spec): every setter writes both, `solve` solves the hard one and, when it
/// is infeasible or stalls at the iteration bound, the soft one, whose
/// answer is then the plan (status [`QpStatus::SoftSolved`]); when the soft
/// one does not solve either, its status is the solve's. The soft QP is
/// feasible for any parameters, so a finite input always gives a plan; its
/// exact penalty makes it the hard solution whenever that exists.
pub struct SoftFallback<H: MpcQp, S: MpcQp> {
    /// The hard-row solver, tried first.
    pub hard: H,
    /// The soft-row solver, tried when the hard one does not solve.
    pub soft: S,
    soft_in_use: bool,
    hard_stalled: bool,
}

/// The hard and the soft solver of a [`SoftFallback`] differ in shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("hard solver has (N, NX, NU, NC) = {hard:?}, soft solver {soft:?}")]
pub struct ShapeMismatch {
    /// The hard solver's (N, NX, NU, NC).
    pub hard: (usize, usize, usize, usize),
    /// The soft solver's.
    pub soft: (usize, usize, usize, usize),
}

impl<H: MpcQp, S: MpcQp> SoftFallback<H, S> {
    /// Fails when the two solvers' dimensions differ.
    pub fn new(hard: H, soft: S) -> Result<Self, ShapeMismatch> {
        if hard.dims() != soft.dims() {
            return Err(ShapeMismatch {
                hard: hard.dims(),
                soft: soft.dims(),
            });
        }
        Ok(SoftFallback {
            hard,
            soft,
            soft_in_use: false,
            hard_stalled: false,
        })
    }
}

impl<H: MpcQp + Default, S: MpcQp + Default> Default for SoftFallback<H, S> {
    /// Panics if the two default solvers' dimensions differ (a type error in disguise).
    fn default() -> Self {
        SoftFallback::new(H::default(), S::default()).expect("matching hard and soft solvers")
    }
}

impl<H: MpcQp, S: MpcQp> MpcQp for SoftFallback<H, S> {
    fn dims(&self) -> (usize, usize, usize, usize) {
        self.hard.dims()
    }
    fn set_phi(&mut self, r: usize, c: usize, v: f64) {
        self.hard.set_phi(r, c, v);
        self.soft.set_phi(r, c, v);
    }
    fn set_gamma(&mut self, r: usize, c: usize, v: f64) {
        self.hard.set_gamma(r, c, v);
        self.soft.set_gamma(r, c, v);
    }
    fn set_x0(&mut self, i: usize, v: f64) {
        self.hard.set_x0(i, v);
        self.soft.set_x0(i, v);
    }
    fn set_x_ref(&mut self, j: usize, i: usize, v: f64) {
        self.hard.set_x_ref(j, i, v);
        self.soft.set_x_ref(j, i, v);
    }
    fn set_u_ref(&mut self, j: usize, i: usize, v: f64) {
        self.hard.set_u_ref(j, i, v);
        self.soft.set_u_ref(j, i, v);
    }
    fn set_row(&mut self, row: usize, k: usize, v: f64) {
        self.hard.set_row(row, k, v);
        self.soft.set_row(row, k, v);
    }
    fn set_rhs(&mut self, j: usize, row: usize, v: f64) {
        self.hard.set_rhs(j, row, v);
        self.soft.set_rhs(j, row, v);
    }
    fn set_u_prev(&mut self, i: usize, v: f64) {
        self.hard.set_u_prev(i, v);
        self.soft.set_u_prev(i, v);
    }
    fn set_offset(&mut self, j: usize, i: usize, v: f64) {
        self.hard.set_offset(j, i, v);
        self.soft.set_offset(j, i, v);
    }
    fn set_warm_start(&mut self, stages: Option<usize>) {
        self.hard.set_warm_start(stages);
        self.soft.set_warm_start(stages);
    }
    fn solve(&mut self) -> (QpStatus, u32) {
        let (status, iterations) = self.hard.solve();
        self.soft_in_use = false;
        self.hard_stalled = status == QpStatus::MaxIterations || self.hard.stalled();
        if matches!(status, QpStatus::Infeasible | QpStatus::MaxIterations) {
            let (soft_status, soft_iterations) = self.soft.solve();
            if soft_status == QpStatus::Solved {
                self.soft_in_use = true;
                return (QpStatus::SoftSolved, iterations + soft_iterations);
            }
            // the soft QP had the last word: its status says why there is no plan
            return (soft_status, iterations + soft_iterations);
        }
        (status, iterations)
    }
    fn stalled(&self) -> bool {
        self.hard_stalled || self.soft.stalled()
    }
    fn input(&self, j: usize, i: usize) -> f64 {
        if self.soft_in_use {
            self.soft.input(j, i)
        } else {
            self.hard.input(j, i)
        }
    }
    fn state(&self, j: usize, i: usize) -> f64 {
        if self.soft_in_use {
            self.soft.state(j, i)
        } else {
            self.hard.state(j, i)
        }
    }
}

impl_mpc_qp!(PandaPviQp, pvi_generated::panda_pvi);
impl_mpc_qp!(PandaPviSoftQp, pvi_generated::panda_pvi_soft);

impl PandaPviSoftQp {
    /// The soft solver's last solution (with its slacks).
    pub fn solution(&self) -> &pvi_generated::panda_pvi_soft::Solution {
        self.solver.solution()
    }
}

impl PandaPviSafeQp {
    /// The soft-row solver's last solution (meaningful after `SoftSolved`).
    pub fn soft_solution(&self) -> &pvi_generated::panda_pvi_soft::Solution {
        self.soft.solution()
    }
}
/// The PVI QP with the soft-row fallback: what the Panda scenarios run.
pub type PandaPviSafeQp = SoftFallback<PandaPviQp, PandaPviSoftQp>;
impl_mpc_qp!(PandaOneStepQp, pvi_generated::panda_one_step);
impl_mpc_qp!(PandaOneStepGainsHardQp, pvi_generated::panda_one_step_gains);
impl_mpc_qp!(
    PandaOneStepGainsSoftQp,
    pvi_generated::panda_one_step_gains_soft
);
/// The 1-step baseline that varies the impedance gains, with its soft-row
/// fallback.
pub type PandaOneStepGainsQp = SoftFallback<PandaOneStepGainsHardQp, PandaOneStepGainsSoftQp>;
impl_mpc_qp!(PandaPviRateQp, pvi_generated::panda_pvi_rate);
impl_mpc_qp!(PandaPviRateSoftQp, pvi_generated::panda_pvi_rate_soft);
/// The PVI QP with input-rate rows and its soft-row fallback: what the
/// Panda scenarios run when the controller keeps the torque rate.
pub type PandaPviRateSafeQp = SoftFallback<PandaPviRateQp, PandaPviRateSoftQp>;
impl_mpc_qp!(PandaPviRate4Qp, pvi_generated::panda_pvi_rate4);
impl_mpc_qp!(PandaPviRate4SoftQp, pvi_generated::panda_pvi_rate4_soft);
/// [`PandaPviRateSafeQp`] with four barrier rows per stage: the Panda
/// scenarios with more than one obstacle.
pub type PandaPviRate4SafeQp = SoftFallback<PandaPviRate4Qp, PandaPviRate4SoftQp>;
impl_mpc_qp!(PandaPviRateN5Qp, pvi_generated::panda_pvi_rate_n5);
impl_mpc_qp!(PandaPviRateSoftN5Qp, pvi_generated::panda_pvi_rate_soft_n5);
impl_mpc_qp!(PandaPviRateN20Qp, pvi_generated::panda_pvi_rate_n20);
impl_mpc_qp!(
    PandaPviRateSoftN20Qp,
    pvi_generated::panda_pvi_rate_soft_n20
);
impl_mpc_qp!(PandaPviRateN40Qp, pvi_generated::panda_pvi_rate_n40);
impl_mpc_qp!(
    PandaPviRateSoftN40Qp,
    pvi_generated::panda_pvi_rate_soft_n40
);
/// [`PandaPviRateSafeQp`] at N = 5 (scenario key `horizon`).
pub type PandaPviRateN5SafeQp = SoftFallback<PandaPviRateN5Qp, PandaPviRateSoftN5Qp>;
/// [`PandaPviRateSafeQp`] at N = 20.
pub type PandaPviRateN20SafeQp = SoftFallback<PandaPviRateN20Qp, PandaPviRateSoftN20Qp>;
/// [`PandaPviRateSafeQp`] at N = 40.
pub type PandaPviRateN40SafeQp = SoftFallback<PandaPviRateN40Qp, PandaPviRateSoftN40Qp>;

impl_mpc_qp!(Di2dQp, pvi_generated::di2d);

#[cfg(test)]
mod tests {
    use super::*;

    /// A solver that answers every solve with one status and one count.
    struct Fixed(QpStatus, u32);

    impl MpcQp for Fixed {
        fn dims(&self) -> (usize, usize, usize, usize) {
            (1, 2, 1, 1)
        }
        fn set_phi(&mut self, _: usize, _: usize, _: f64) {}
        fn set_gamma(&mut self, _: usize, _: usize, _: f64) {}
        fn set_x0(&mut self, _: usize, _: f64) {}
        fn set_x_ref(&mut self, _: usize, _: usize, _: f64) {}
        fn set_u_ref(&mut self, _: usize, _: usize, _: f64) {}
        fn set_row(&mut self, _: usize, _: usize, _: f64) {}
        fn set_rhs(&mut self, _: usize, _: usize, _: f64) {}
        fn solve(&mut self) -> (QpStatus, u32) {
            (self.0, self.1)
        }
        fn input(&self, _: usize, _: usize) -> f64 {
            0.0
        }
        fn state(&self, _: usize, _: usize) -> f64 {
            0.0
        }
    }

    fn fallback(hard: QpStatus, soft: QpStatus) -> (QpStatus, u32) {
        SoftFallback::new(Fixed(hard, 6), Fixed(soft, 30))
            .expect("same shape")
            .solve()
    }

    #[test]
    fn the_status_is_the_last_solver_that_had_its_say() {
        assert_eq!(
            fallback(QpStatus::Solved, QpStatus::Solved),
            (QpStatus::Solved, 6)
        );
        assert_eq!(
            fallback(QpStatus::Infeasible, QpStatus::Solved),
            (QpStatus::SoftSolved, 36)
        );
        // the soft QP stalled too: the tick has no plan because of its bound
        assert_eq!(
            fallback(QpStatus::Infeasible, QpStatus::MaxIterations),
            (QpStatus::MaxIterations, 36)
        );
        assert_eq!(
            fallback(QpStatus::MaxIterations, QpStatus::Infeasible),
            (QpStatus::Infeasible, 36)
        );
    }
}
