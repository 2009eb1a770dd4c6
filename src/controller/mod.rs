//! The model-predictive variable impedance (PVI) controller (pvi-math.md
//! sections 1-5) and, through the same code with its own spec and step, the
//! 1-step baseline (section 6).
//!
//! Every control period the controller builds the impedance model from the
//! robot's operational-space quantities, discretises it over the prediction
//! step Ts, linearises the barrier of every obstacle, predicts the external
//! force, solves the QP (44) with the generated solver and applies
//!
//! ```text
//! F_mod = u*_0 - F_ext(t_k)                                   (section 5)
//! F_t   = K_t dp + D_t dpd + F_mod
//! ```
//!
//! (damping acts on the velocity error dpd = v_d - pdot, as in the model the
//! MPC predicts with; with a fixed reference this is the paper's -D_t pdot).
//!
//! When the solver does not return Solved, the previous plan is used for as
//! long as it covers the current time (its input at the elapsed stage), else
//! the nominal impedance force (F_mod = 0); F_mod is always clipped to
//! `f_mod_limit`. Such ticks are counted. A solver wrapped in
//! [`SoftFallback`](crate::qp::SoftFallback) answers an infeasible hard
//! problem with the soft-row one (status `SoftSolved`), whose plan is used.
//! Every tick reports what went wrong in [`Faults`]. `step` allocates nothing.

pub mod gain_variation;
pub mod model_error;
mod trajectory;

use crate::barrier::{BarrierForm, BarrierRow, Obstacle};
use crate::impedance::{continuous_model, discretise, Gains};
use crate::prediction::{ForcePredictor, Predictor};
use crate::qp::{MpcQp, QpStatus};
use model_error::ModelError;
use nalgebra::{SMatrix, SVector};
use std::time::Instant;
pub use trajectory::{Trajectory, MAX_WAYPOINTS};

/// Why a trajectory or a controller could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A trajectory needs 1 to [`MAX_WAYPOINTS`] waypoints.
    #[error("a trajectory needs 1 to {MAX_WAYPOINTS} waypoints, found {found}")]
    WaypointCount {
        /// How many were given.
        found: usize,
    },
    /// Waypoint times must increase.
    #[error(
        "waypoint times must increase: waypoint {index} at {time} s is not after the one before"
    )]
    WaypointOrder {
        /// The waypoint out of order (0-based).
        index: usize,
        /// Its time (s).
        time: f64,
    },
    /// The solver's states and inputs do not fit the controller.
    #[error(
        "solver has NX = {nx}, NU = {nu}; this controller needs NX = {needed_nx}, NU = {needed_nu}"
    )]
    SolverShape {
        /// The solver's NX.
        nx: usize,
        /// The solver's NU.
        nu: usize,
        /// The controller's 2D.
        needed_nx: usize,
        /// The controller's D (2D when it varies the gains).
        needed_nu: usize,
    },
    /// More obstacles than the solver has rows (or than [`MAX_OBSTACLES`]).
    #[error("{obstacles} obstacles but the solver has {rows} rows per stage (the controller takes at most {MAX_OBSTACLES})")]
    TooManyObstacles {
        /// Obstacles given.
        obstacles: usize,
        /// The solver's NC.
        rows: usize,
    },
    /// The horizon does not fit the plan buffer.
    #[error("horizon {horizon} is longer than the controller's plan buffer (64)")]
    HorizonTooLong {
        /// The solver's N.
        horizon: usize,
    },
    /// gamma and the prediction step must be positive.
    #[error(
        "gamma and the prediction step must be positive, found gamma = {gamma}, step = {step} s"
    )]
    Settings {
        /// The barrier's gamma.
        gamma: f64,
        /// The prediction step Ts (s).
        step: f64,
    },
}

/// Most obstacles a controller handles (one QP row each).
pub const MAX_OBSTACLES: usize = 4;

/// The scenarios' default `planning_margin` (m): the rows keep the plan
/// this far outside D_s, so that what the prediction gets wrong under the
/// plant's mismatch (friction, a torque lag, other inertials, the
/// rotational pull, all through the model-error estimate's lag) and
/// between its stages stays outside D_s itself.
pub const PLANNING_MARGIN: f64 = 0.006;
/// Settings of one controller.
#[derive(Clone, Copy, Debug)]
pub struct Settings<const D: usize> {
    /// Cartesian stiffness K and damping D.
    pub gains: Gains<D>,
    /// Class-K gain gamma of the barrier.
    pub gamma: f64,
    /// Prediction step Ts (0.1 s for PVI, the control period for the 1-step baseline).
    pub prediction_step: f64,
    /// How the external force is predicted over the horizon.
    pub predictor: Predictor,
    /// Bound on |F_mod| (N): a last safety net on the solver's output.
    pub f_mod_limit: f64,
    /// Added to every obstacle's D_s in the QP rows (m). The barrier holds at
    /// the prediction stages, 0.1 s apart; between them, and under a
    /// mispredicted push, the arm can enter the sphere by a fraction of a
    /// millimetre. Planning a little outside it keeps the true h >= 0.
    pub planning_margin: f64,
    /// A force reading bit-identical for this many periods is stale (a frozen
    /// sensor: real readings always carry noise). 0 turns the check off, as in
    /// noise-free simulations.
    pub stale_force_ticks: u32,
    /// Damping on the absolute velocity, the paper's F_t = K_t dp - D_t pdot,
    /// instead of on the velocity error dpd (the default). The difference,
    /// -D v_d, enters the MPC as a known force on the model.
    pub absolute_damping: bool,
    /// The QP's input is the Cartesian acceleration Lambda_inv F instead of
    /// the force F, so R weighs changes of acceleration (a minimal change of
    /// motion rather than of force).
    pub acceleration_metric: bool,
    /// Bound on each axis of F_mod's rate (N/s; 0: none): the applied F_mod
    /// moves towards the plan's by at most this per second. With a solver
    /// whose input-rate rows bound u_0 - u_prev by a stage's worth of this
    /// rate, the plan's first input is reached within its stage.
    pub f_mod_rate_limit: f64,
    /// Where the barrier is linearised and whether its rows keep the
    /// velocity term (the default form is (36)-(39) as pvi-math.md reads them).
    pub barrier: BarrierForm,
    /// The QP's inputs are the relative changes of the 2D impedance gains
    /// instead of a force (a solver with NU = 2D; see [`gain_variation`]).
    pub gain_variation: bool,
    /// Each tick's QP starts its finish from the last tick's active set,
    /// unshifted: a tick is far shorter than a stage, so the stages keep
    /// their times (`MpcQp::set_warm_start(Some(0))`).
    pub warm_start: bool,
    /// Time constant (s) of the model-error estimate d ([`model_error`]),
    /// which the QP takes as a known force on its model; 0 turns it off.
    pub model_error_time_constant: f64,
}

/// What went wrong in one control period (bit flags; empty when all is well).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults(u16);

impl Faults {
    /// A measurement (position, velocity, model, force) was not finite.
    pub const NON_FINITE_INPUT: Faults = Faults(1);
    /// The model was unusable: near a singularity, or the discretisation failed.
    pub const MODEL: Faults = Faults(2);
    /// The force reading has not changed for `stale_force_ticks` periods: it is
    /// held, not extrapolated.
    pub const STALE_FORCE: Faults = Faults(4);
    /// The current position is inside an obstacle's safety distance (h < 0).
    pub const INSIDE_SAFETY: Faults = Faults(8);
    /// The hard QP was infeasible (or stalled); the soft-row QP gave the plan.
    pub const HARD_INFEASIBLE: Faults = Faults(16);
    /// A joint torque was clipped to its effort limit.
    pub const TORQUE_CLIPPED: Faults = Faults(32);
    /// A joint torque's change was clipped to the controller's rate limit.
    pub const RATE_LIMITED: Faults = Faults(64);
    /// J was near a singularity: the operational-space model used its
    /// damped inverse (`OperationalSpace::damped`).
    pub const DAMPED_MODEL: Faults = Faults(128);
    /// A joint was beyond its velocity guard's onset: the guard's damping
    /// was added (`crate::joint_guard`).
    pub const VELOCITY_GUARD: Faults = Faults(256);
    /// A joint was near an end of its range: the guard's spring was added
    /// (`crate::joint_guard`).
    pub const POSITION_GUARD: Faults = Faults(512);
    /// Every flag with its name, in bit order.
    pub const ALL: [(Faults, &'static str); 10] = [
        (Faults::NON_FINITE_INPUT, "non_finite_input"),
        (Faults::MODEL, "model"),
        (Faults::STALE_FORCE, "stale_force"),
        (Faults::INSIDE_SAFETY, "inside_safety"),
        (Faults::HARD_INFEASIBLE, "hard_infeasible"),
        (Faults::TORQUE_CLIPPED, "torque_clipped"),
        (Faults::RATE_LIMITED, "rate_limited"),
        (Faults::DAMPED_MODEL, "damped_model"),
        (Faults::VELOCITY_GUARD, "velocity_guard"),
        (Faults::POSITION_GUARD, "position_guard"),
    ];

    /// Any flag set.
    pub fn any(self) -> bool {
        self.0 != 0
    }
    /// Every flag of `f` set.
    pub fn contains(self, f: Faults) -> bool {
        self.0 & f.0 == f.0
    }
    /// Sets the flags of `f`.
    pub fn insert(&mut self, f: Faults) {
        self.0 |= f.0;
    }
    /// The raw bits (bit i is `ALL[i]`).
    pub fn bits(self) -> u16 {
        self.0
    }
}

impl std::ops::BitOrAssign for Faults {
    fn bitor_assign(&mut self, f: Faults) {
        self.insert(f);
    }
}

/// What one control period did.
#[derive(Clone, Copy, Debug)]
pub struct Record<const D: usize> {
    /// F_mod, the force added to the impedance law (N).
    pub f_mod: SVector<f64, D>,
    /// Smallest h over the obstacles at the current position.
    pub h: f64,
    /// How the solve ended.
    pub status: QpStatus,
    /// Newton steps of the solve.
    pub iterations: u32,
    /// The solve's wall time (us).
    pub solve_us: f64,
    /// The fallback (previous plan or nominal) was used.
    pub fallback: bool,
    /// The solve (or the hard one behind a soft fallback) ran into its
    /// iteration bound.
    pub stalled: bool,
    /// What went wrong.
    pub faults: Faults,
}

/// The Cartesian part of the controller for D axes (NX = 2D states, K = 3D
/// for the augmented exponential), driving any generated solver `S`.
pub struct CartesianMpc<S: MpcQp, const D: usize, const NX: usize, const K: usize> {
    /// The generated solver.
    pub qp: S,
    /// Gains, horizon step, predictor, limits.
    pub settings: Settings<D>,
    /// The reference p_d(t).
    pub reference: Trajectory<D>,
    obstacles: [Obstacle<D>; MAX_OBSTACLES],
    num_obstacles: usize,
    /// The external force's predictor (fed by `step`).
    pub predictor: ForcePredictor<D>,
    plan: [SVector<f64, D>; 64],
    plan_len: usize,
    plan_time: f64,
    /// Ticks whose QP was not Solved (soft solves included).
    pub non_solved: u64,
    /// Ticks planned by the soft-row QP because the hard one was infeasible.
    pub soft_solved: u64,
    stale: StaleCheck<D>,
    /// The last tick's F_mod: input-rate rows bound this tick's against it.
    last_f_mod: SVector<f64, D>,
    last_t: Option<f64>,
    model_error: ModelError<D>,
}

/// Counts periods with a bit-identical reading (a frozen sensor: real
/// readings always carry noise).
#[derive(Clone, Copy, Debug)]
pub struct StaleCheck<const D: usize> {
    last: SVector<f64, D>,
    unchanged: u32,
}

impl<const D: usize> Default for StaleCheck<D> {
    fn default() -> Self {
        StaleCheck {
            last: SVector::repeat(f64::NAN),
            unchanged: 0,
        }
    }
}

impl<const D: usize> StaleCheck<D> {
    /// Records `reading`; true once it has not changed for `limit` periods (never when limit = 0).
    pub fn update(&mut self, reading: &SVector<f64, D>, limit: u32) -> bool {
        if *reading == self.last {
            self.unchanged = self.unchanged.saturating_add(1);
        } else {
            self.unchanged = 0;
            self.last = *reading;
        }
        limit > 0 && self.unchanged >= limit
    }
}

impl<S: MpcQp, const D: usize, const NX: usize, const K: usize> CartesianMpc<S, D, NX, K> {
    /// Checks that the solver's dimensions fit (NX = 2D states, D inputs,
    /// one row per obstacle).
    pub fn new(
        qp: S,
        settings: Settings<D>,
        reference: Trajectory<D>,
        obstacles: &[Obstacle<D>],
    ) -> Result<Self, ConfigError> {
        assert!(
            NX == 2 * D && K == 3 * D,
            "type parameters: NX = 2D, K = 3D"
        );
        let (n, nx, nu, nc) = qp.dims();
        let needed_nu = if settings.gain_variation { 2 * D } else { D };
        if nx != NX || nu != needed_nu {
            return Err(ConfigError::SolverShape {
                nx,
                nu,
                needed_nx: NX,
                needed_nu,
            });
        }
        if obstacles.len() > nc.min(MAX_OBSTACLES) {
            return Err(ConfigError::TooManyObstacles {
                obstacles: obstacles.len(),
                rows: nc,
            });
        }
        if n > 64 {
            return Err(ConfigError::HorizonTooLong { horizon: n });
        }
        if !(settings.gamma > 0.0 && settings.prediction_step > 0.0) {
            return Err(ConfigError::Settings {
                gamma: settings.gamma,
                step: settings.prediction_step,
            });
        }
        let mut qp = qp;
        qp.set_warm_start(settings.warm_start.then_some(0));
        let mut mpc = CartesianMpc {
            qp,
            settings,
            reference,
            obstacles: [Obstacle::fixed(SVector::zeros(), 0.0); MAX_OBSTACLES],
            num_obstacles: obstacles.len(),
            predictor: ForcePredictor::with_bin(
                settings.predictor,
                settings.prediction_step / crate::prediction::HISTORY as f64,
            ),
            plan: [SVector::zeros(); 64],
            plan_len: 0,
            plan_time: 0.0,
            non_solved: 0,
            soft_solved: 0,
            stale: StaleCheck::default(),
            last_f_mod: SVector::zeros(),
            last_t: None,
            model_error: ModelError::default(),
        };
        mpc.obstacles[..obstacles.len()].copy_from_slice(obstacles);
        Ok(mpc)
    }

    /// The obstacles, one QP row each.
    pub fn obstacles(&self) -> &[Obstacle<D>] {
        &self.obstacles[..self.num_obstacles]
    }

    /// Replaces obstacle `index` (perception moved it); false if there is no such obstacle.
    pub fn update_obstacle(&mut self, index: usize, obstacle: Obstacle<D>) -> bool {
        match self.obstacles[..self.num_obstacles].get_mut(index) {
            Some(o) => {
                *o = obstacle;
                true
            }
            None => false,
        }
    }

    /// One control period: F_mod from the current position and velocity,
    /// the operational-space quantities, the measured external force and time.
    pub fn step(
        &mut self,
        t: f64,
        p: &SVector<f64, D>,
        pdot: &SVector<f64, D>,
        lambda_inv: &SMatrix<f64, D, D>,
        xi: &SMatrix<f64, D, D>,
        f_ext: &SVector<f64, D>,
    ) -> Record<D> {
        self.model_error
            .correct(t, pdot, self.settings.model_error_time_constant);
        // the continuous model (section 1): the plan's Phi and Gamma, and the prediction the estimate checks next tick
        let (a, b) = continuous_model::<D, NX>(lambda_inv, xi, &self.settings.gains);
        let mut record = self.plan_step(t, p, pdot, lambda_inv, xi, f_ext, (&a, &b));
        let dt = self.last_t.map_or(0.0, |last| t - last);
        let limit = self.settings.f_mod_rate_limit * dt;
        if limit > 0.0 {
            for i in 0..D {
                let change = record.f_mod[i] - self.last_f_mod[i];
                record.f_mod[i] = self.last_f_mod[i] + change.clamp(-limit, limit);
            }
        }
        self.last_t = Some(t);
        self.last_f_mod = record.f_mod;
        // the model's pdd under the F_mod applied (section 1, a_d = 0: pdd = -d(dpd)/dt)
        let u = record.f_mod + f_ext + self.damping_offset(t);
        let x_dot = a * self.error_state(t, p, pdot) + b * u;
        let acceleration = SVector::<f64, D>::from_fn(|i, _| -x_dot[D + i]);
        self.model_error.predict(t, pdot, &acceleration, lambda_inv);
        record
    }

    /// x = [p_d - p; v_d - pdot] at t.
    fn error_state(&self, t: f64, p: &SVector<f64, D>, pdot: &SVector<f64, D>) -> SVector<f64, NX> {
        let (p_d, v_d) = self.reference.at(t);
        let mut x = SVector::<f64, NX>::zeros();
        for i in 0..D {
            x[i] = p_d[i] - p[i];
            x[D + i] = v_d[i] - pdot[i];
        }
        x
    }

    /// `step` but for remembering its F_mod; `(a, b)` is the continuous
    /// model at (lambda_inv, xi).
    #[allow(clippy::too_many_arguments)]
    fn plan_step(
        &mut self,
        t: f64,
        p: &SVector<f64, D>,
        pdot: &SVector<f64, D>,
        lambda_inv: &SMatrix<f64, D, D>,
        xi: &SMatrix<f64, D, D>,
        f_ext: &SVector<f64, D>,
        (a, b): (&SMatrix<f64, NX, NX>, &SMatrix<f64, NX, D>),
    ) -> Record<D> {
        let h = self
            .obstacles()
            .iter()
            .map(|o| o.h(p, t))
            .fold(f64::INFINITY, f64::min);
        let finite = p
            .iter()
            .chain(pdot.iter())
            .chain(lambda_inv.iter())
            .chain(xi.iter())
            .chain(f_ext.iter())
            .all(|v| v.is_finite());
        let mut record = Record {
            f_mod: SVector::zeros(),
            h,
            status: QpStatus::InvalidInput,
            iterations: 0,
            solve_us: 0.0,
            fallback: true,
            stalled: false,
            faults: Faults::default(),
        };
        if h < 0.0 {
            record.faults |= Faults::INSIDE_SAFETY;
        }
        if !finite {
            record.faults |= Faults::NON_FINITE_INPUT;
            record.f_mod = self.fallback(t, &SVector::zeros());
            return record;
        }
        // A frozen reading is not news: hold it instead of extrapolating its history.
        let stale = self.stale.update(f_ext, self.settings.stale_force_ticks);
        if stale {
            record.faults |= Faults::STALE_FORCE;
        } else {
            self.predictor.push(t, *f_ext);
        }
        let ts = self.settings.prediction_step;
        let Some((phi, gamma)) = discretise::<NX, D, K>(a, b, ts) else {
            record.faults |= Faults::MODEL;
            record.f_mod = self.fallback(t, f_ext);
            return record;
        };
        // u_qp = to_qp F, F = to_force u_qp (identities unless the acceleration metric is on).
        let identity = SMatrix::<f64, D, D>::identity();
        let lambda = if self.settings.acceleration_metric {
            lambda_inv.try_inverse()
        } else {
            None
        };
        let (to_qp, to_force) = match lambda {
            Some(lambda) => (*lambda_inv, lambda),
            None => (identity, identity),
        };
        let columns = self
            .settings
            .gain_variation
            .then(|| self.gain_columns(t, p, pdot));
        if let Some(columns) = &columns {
            self.load_dynamics(&phi, |r, c| columns.gamma_entry(&gamma, r, c));
            self.load_references(t, p, pdot, &phi, &gamma, None, stale);
        } else {
            let gamma_qp = gamma * to_force;
            self.load_dynamics(&phi, |r, c| gamma_qp[(r, c)]);
            self.load_references(t, p, pdot, &phi, &gamma, Some(&to_qp), stale);
            self.load_previous_input(t, f_ext, &to_qp);
        }
        self.load_barrier_rows(t, p);
        let start = Instant::now();
        let (status, iterations) = self.qp.solve();
        record.solve_us = start.elapsed().as_secs_f64() * 1e6;
        record.status = status;
        record.iterations = iterations;
        record.stalled = status == QpStatus::MaxIterations || self.qp.stalled();
        if status == QpStatus::SoftSolved {
            self.non_solved += 1;
            self.soft_solved += 1;
            record.faults |= Faults::HARD_INFEASIBLE;
        }
        if matches!(status, QpStatus::Solved | QpStatus::SoftSolved) {
            record.f_mod = match &columns {
                Some(columns) => self.take_gain_plan(t, f_ext, columns),
                None => self.take_plan(t, f_ext, &to_force),
            };
            record.fallback = false;
        } else {
            self.non_solved += 1;
            record.f_mod = self.fallback(t, f_ext);
        }
        record
    }

    /// Phi and Gamma (entry (r, c) in the QP's input units) into the QP.
    fn load_dynamics(
        &mut self,
        phi: &SMatrix<f64, NX, NX>,
        gamma_qp: impl Fn(usize, usize) -> f64,
    ) {
        let (_, _, nu, _) = self.qp.dims();
        for r in 0..NX {
            for c in 0..NX {
                self.qp.set_phi(r, c, phi[(r, c)]);
            }
            for c in 0..nu {
                self.qp.set_gamma(r, c, gamma_qp(r, c));
            }
        }
    }

    /// x_0 = [p_d - p; v_d - pdot], the predicted forces ur_j and the state
    /// references along them: xr_{j+1} = Phi xr_j + Gamma ur_j. With `to_qp`
    /// the forces are the input references (in the QP's units); without it
    /// (the gains as inputs) they are the offsets c_j = Gamma ur_j and the
    /// inputs' references are zero, the nominal gains.
    #[allow(clippy::too_many_arguments)]
    fn load_references(
        &mut self,
        t: f64,
        p: &SVector<f64, D>,
        pdot: &SVector<f64, D>,
        phi: &SMatrix<f64, NX, NX>,
        gamma: &SMatrix<f64, NX, D>,
        to_qp: Option<&SMatrix<f64, D, D>>,
        stale: bool,
    ) {
        let (n, _, _, _) = self.qp.dims();
        let ts = self.settings.prediction_step;
        let x = self.error_state(t, p, pdot);
        for i in 0..NX {
            self.qp.set_x0(i, x[i]);
        }
        let mut xr = x;
        for j in 0..n {
            let ur = if stale {
                self.predictor.latest()
            } else {
                self.predictor.predict(j as f64 * ts)
            } + self.known_force(t + j as f64 * ts);
            let forced = gamma * ur;
            match to_qp {
                Some(to_qp) => {
                    let ur_qp = to_qp * ur;
                    for i in 0..D {
                        self.qp.set_u_ref(j, i, ur_qp[i]);
                    }
                }
                None => {
                    for i in 0..NX {
                        self.qp.set_offset(j, i, forced[i]);
                    }
                    for i in 0..2 * D {
                        self.qp.set_u_ref(j, i, 0.0);
                    }
                }
            }
            xr = phi * xr + forced;
            for i in 0..NX {
                self.qp.set_x_ref(j + 1, i, xr[i]);
            }
        }
    }

    /// One barrier row per obstacle, linearised at the current position;
    /// unused rows are 0 <= 1.
    fn load_barrier_rows(&mut self, t: f64, p: &SVector<f64, D>) {
        let (n, _, _, nc) = self.qp.dims();
        let ts = self.settings.prediction_step;
        for row in 0..nc {
            let obstacle = self.obstacles().get(row).copied();
            let how = self.settings.barrier.linearisation;
            let normal = obstacle.and_then(|o| o.normal_by(p, t, how));
            match (obstacle, normal) {
                (Some(o), Some(normal)) => {
                    // Plan against the sphere of radius D_s + margin.
                    let normal = normal * ((o.radius + self.settings.planning_margin) / o.radius);
                    let barrier = BarrierRow {
                        normal,
                        gamma: self.settings.gamma,
                        velocity_term: self.settings.barrier.velocity_term,
                    };
                    for k in 0..NX {
                        self.qp.set_row(row, k, barrier.a(k));
                    }
                    for j in 1..=n {
                        let tj = t + j as f64 * ts;
                        let (pdj, vdj) = self.reference.at(tj);
                        let centre = o.guarding_centre(&normal, tj - ts, tj);
                        self.qp
                            .set_rhs(j, row, barrier.b(&pdj, &vdj, &centre, &o.velocity));
                    }
                }
                _ => {
                    for k in 0..NX {
                        self.qp.set_row(row, k, 0.0);
                    }
                    for j in 1..=n {
                        self.qp.set_rhs(j, row, 1.0);
                    }
                }
            }
        }
    }

    /// u_prev for input-rate rows: the input that gives the last tick's
    /// F_mod under this tick's force, u = F_mod + F_ext + the damping
    /// offset (section 5 solved for u), so that the rows bound the change
    /// of F_mod itself, sensor noise included.
    fn load_previous_input(&mut self, t: f64, f_ext: &SVector<f64, D>, to_qp: &SMatrix<f64, D, D>) {
        let u_prev = to_qp * (self.last_f_mod + f_ext + self.known_force(t));
        for i in 0..D {
            self.qp.set_u_prev(i, u_prev[i]);
        }
    }

    /// The solved plan (in force units) kept for the fallback, and this
    /// tick's F_mod from its first input.
    fn take_plan(
        &mut self,
        t: f64,
        f_ext: &SVector<f64, D>,
        to_force: &SMatrix<f64, D, D>,
    ) -> SVector<f64, D> {
        let (n, _, _, _) = self.qp.dims();
        for j in 0..n {
            let u_qp = SVector::<f64, D>::from_fn(|i, _| self.qp.input(j, i));
            self.plan[j] = to_force * u_qp;
        }
        self.plan_len = n;
        self.plan_time = t;
        let u0 = self.plan[0];
        clip(u0 - f_ext - self.known_force(t), self.settings.f_mod_limit)
    }

    /// The previous plan at the elapsed stage, else the nominal impedance (F_mod = 0).
    fn fallback(&self, t: f64, f_ext: &SVector<f64, D>) -> SVector<f64, D> {
        let stage = ((t - self.plan_time) / self.settings.prediction_step).floor();
        if stage >= 0.0 && (stage as usize) < self.plan_len {
            clip(
                self.plan[stage as usize] - f_ext - self.known_force(t),
                self.settings.f_mod_limit,
            )
        } else {
            SVector::zeros()
        }
    }

    /// The nominal impedance force K dp + D dpd (without F_mod) at (p, pdot, t).
    pub fn impedance_force(
        &self,
        t: f64,
        p: &SVector<f64, D>,
        pdot: &SVector<f64, D>,
    ) -> SVector<f64, D> {
        let (p_d, v_d) = self.reference.at(t);
        let g = &self.settings.gains;
        (p_d - p).component_mul(&g.stiffness)
            + (v_d - pdot).component_mul(&g.damping)
            + self.damping_offset(t)
    }

    /// The force on the model besides F_mod and F_ext at t: the damping
    /// offset and the model-error estimate d.
    pub fn known_force(&self, t: f64) -> SVector<f64, D> {
        self.damping_offset(t) + self.model_error.estimate()
    }

    /// The model-error estimate d (N; zero while it is off).
    pub fn model_error(&self) -> SVector<f64, D> {
        self.model_error.estimate()
    }

    /// -D v_d(t) with absolute damping (K dp + D dpd - D v_d = K dp - D pdot), else 0.
    pub fn damping_offset(&self, t: f64) -> SVector<f64, D> {
        if self.settings.absolute_damping {
            -self
                .reference
                .at(t)
                .1
                .component_mul(&self.settings.gains.damping)
        } else {
            SVector::zeros()
        }
    }
}

fn clip<const D: usize>(f: SVector<f64, D>, limit: f64) -> SVector<f64, D> {
    let n = f.norm();
    if n > limit {
        f * (limit / n)
    } else {
        f
    }
}

#[cfg(test)]
mod tests;
