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
//! `f_mod_limit`. Such ticks are counted. `step` allocates nothing.

use crate::barrier::{BarrierRow, Obstacle};
use crate::impedance::{continuous_model, discretise, Gains};
use crate::prediction::{ForcePredictor, Predictor};
use crate::qp::{MpcQp, QpStatus};
use nalgebra::{SMatrix, SVector};
use std::time::Instant;

/// Most obstacles a controller handles (one QP row each).
pub const MAX_OBSTACLES: usize = 4;
/// Most waypoints of a reference trajectory.
pub const MAX_WAYPOINTS: usize = 8;

/// A piecewise-linear reference in time, held after its last waypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory<const D: usize> {
    times: [f64; MAX_WAYPOINTS],
    points: [SVector<f64, D>; MAX_WAYPOINTS],
    len: usize,
}

impl<const D: usize> Trajectory<D> {
    /// From (time, point) pairs in increasing time (at most MAX_WAYPOINTS).
    pub fn new(waypoints: &[(f64, SVector<f64, D>)]) -> Result<Self, String> {
        if waypoints.is_empty() || waypoints.len() > MAX_WAYPOINTS {
            return Err(format!(
                "a trajectory needs 1 to {MAX_WAYPOINTS} waypoints, found {}",
                waypoints.len()
            ));
        }
        let mut t = Trajectory {
            times: [0.0; MAX_WAYPOINTS],
            points: [SVector::zeros(); MAX_WAYPOINTS],
            len: 0,
        };
        for (i, (time, p)) in waypoints.iter().enumerate() {
            if i > 0 && *time <= t.times[i - 1] {
                return Err("waypoint times must increase".into());
            }
            t.times[i] = *time;
            t.points[i] = *p;
            t.len += 1;
        }
        Ok(t)
    }

    /// Straight line from `from` to `to` between t0 and t0 + duration.
    pub fn line(from: SVector<f64, D>, to: SVector<f64, D>, t0: f64, duration: f64) -> Self {
        Trajectory::new(&[(t0, from), (t0 + duration, to)]).expect("two increasing waypoints")
    }

    /// (p_d, v_d) at time t.
    pub fn at(&self, t: f64) -> (SVector<f64, D>, SVector<f64, D>) {
        if t < self.times[0] || self.len == 1 {
            return (self.points[0], SVector::zeros());
        }
        for i in 1..self.len {
            if t <= self.times[i] {
                let dt = self.times[i] - self.times[i - 1];
                let v = (self.points[i] - self.points[i - 1]) / dt;
                return (self.points[i - 1] + v * (t - self.times[i - 1]), v);
            }
        }
        (self.points[self.len - 1], SVector::zeros())
    }
}

/// Settings of one controller.
#[derive(Clone, Copy, Debug)]
pub struct Settings<const D: usize> {
    pub gains: Gains<D>,
    /// Class-K gain gamma of the barrier.
    pub gamma: f64,
    /// Prediction step Ts (0.1 s for PVI, the control period for the 1-step baseline).
    pub prediction_step: f64,
    pub predictor: Predictor,
    /// Bound on |F_mod| (N): a last safety net on the solver's output.
    pub f_mod_limit: f64,
    /// Added to every obstacle's D_s in the QP rows (m). The barrier holds at
    /// the prediction stages, 0.1 s apart; between them, and under a
    /// mispredicted push, the arm can enter the sphere by a fraction of a
    /// millimetre. Planning a little outside it keeps the true h >= 0.
    pub planning_margin: f64,
}

/// What one control period did.
#[derive(Clone, Copy, Debug)]
pub struct Record<const D: usize> {
    pub f_mod: SVector<f64, D>,
    /// Smallest h over the obstacles at the current position.
    pub h: f64,
    pub status: QpStatus,
    pub iterations: u32,
    pub solve_us: f64,
    /// The fallback (previous plan or nominal) was used.
    pub fallback: bool,
    /// The inputs or the model were not usable (non-finite, singular).
    pub fault: bool,
}

/// The Cartesian part of the controller for D axes (NX = 2D states, K = 3D
/// for the augmented exponential), driving any generated solver `S`.
pub struct CartesianMpc<S: MpcQp, const D: usize, const NX: usize, const K: usize> {
    pub qp: S,
    pub settings: Settings<D>,
    pub reference: Trajectory<D>,
    obstacles: [Obstacle<D>; MAX_OBSTACLES],
    num_obstacles: usize,
    pub predictor: ForcePredictor<D>,
    plan: [SVector<f64, D>; 64],
    plan_len: usize,
    plan_time: f64,
    /// Ticks whose QP was not Solved.
    pub non_solved: u64,
}

impl<S: MpcQp, const D: usize, const NX: usize, const K: usize> CartesianMpc<S, D, NX, K> {
    /// Checks that the solver's dimensions fit (NX = 2D states, D inputs,
    /// one row per obstacle).
    pub fn new(
        qp: S,
        settings: Settings<D>,
        reference: Trajectory<D>,
        obstacles: &[Obstacle<D>],
    ) -> Result<Self, String> {
        assert!(
            NX == 2 * D && K == 3 * D,
            "type parameters: NX = 2D, K = 3D"
        );
        let (n, nx, nu, nc) = qp.dims();
        if nx != NX || nu != D {
            return Err(format!(
                "solver has NX = {nx}, NU = {nu}; this controller needs NX = {NX}, NU = {D}"
            ));
        }
        if obstacles.len() > nc.min(MAX_OBSTACLES) {
            return Err(format!(
                "{} obstacles but the solver has {nc} rows per stage",
                obstacles.len()
            ));
        }
        if n > 64 {
            return Err(format!(
                "horizon {n} is longer than the controller's plan buffer (64)"
            ));
        }
        if !(settings.gamma > 0.0 && settings.prediction_step > 0.0) {
            return Err("gamma and the prediction step must be positive".into());
        }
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
        };
        mpc.obstacles[..obstacles.len()].copy_from_slice(obstacles);
        Ok(mpc)
    }

    pub fn obstacles(&self) -> &[Obstacle<D>] {
        &self.obstacles[..self.num_obstacles]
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
            fault: !finite,
        };
        if !finite {
            record.f_mod = self.fallback(t, &SVector::zeros());
            return record;
        }
        self.predictor.push(t, *f_ext);
        let ts = self.settings.prediction_step;
        let (a, b) = continuous_model::<D, NX>(lambda_inv, xi, &self.settings.gains);
        let Some((phi, gamma)) = discretise::<NX, D, K>(&a, &b, ts) else {
            record.fault = true;
            record.f_mod = self.fallback(t, f_ext);
            return record;
        };
        let (n, _, _, nc) = self.qp.dims();
        for r in 0..NX {
            for c in 0..NX {
                self.qp.set_phi(r, c, phi[(r, c)]);
            }
            for c in 0..D {
                self.qp.set_gamma(r, c, gamma[(r, c)]);
            }
        }
        // x_k = [p_d - p; v_d - pdot]; references xr_{j+1} = Phi xr_j + Gamma ur_j.
        let (p_d, v_d) = self.reference.at(t);
        let mut x = SVector::<f64, NX>::zeros();
        for i in 0..D {
            x[i] = p_d[i] - p[i];
            x[D + i] = v_d[i] - pdot[i];
        }
        for i in 0..NX {
            self.qp.set_x0(i, x[i]);
        }
        let mut xr = x;
        for j in 0..n {
            let ur = self.predictor.predict(j as f64 * ts);
            for i in 0..D {
                self.qp.set_u_ref(j, i, ur[i]);
            }
            xr = phi * xr + gamma * ur;
            for i in 0..NX {
                self.qp.set_x_ref(j + 1, i, xr[i]);
            }
        }
        // One barrier row per obstacle, linearised at the current position; unused rows are 0 <= 1.
        for row in 0..nc {
            let obstacle = self.obstacles().get(row).copied();
            let normal = obstacle.and_then(|o| o.normal(p, t));
            match (obstacle, normal) {
                (Some(o), Some(normal)) => {
                    // Plan against the sphere of radius D_s + margin.
                    let normal = normal * ((o.radius + self.settings.planning_margin) / o.radius);
                    let barrier = BarrierRow {
                        normal,
                        gamma: self.settings.gamma,
                    };
                    for k in 0..NX {
                        self.qp.set_row(row, k, barrier.a(k));
                    }
                    for j in 1..=n {
                        let tj = t + j as f64 * ts;
                        let (pdj, vdj) = self.reference.at(tj);
                        self.qp
                            .set_rhs(j, row, barrier.b(&pdj, &vdj, &o.centre_at(tj)));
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
        let start = Instant::now();
        let (status, iterations) = self.qp.solve();
        record.solve_us = start.elapsed().as_secs_f64() * 1e6;
        record.status = status;
        record.iterations = iterations;
        if status == QpStatus::Solved {
            for j in 0..n {
                for i in 0..D {
                    self.plan[j][i] = self.qp.input(j, i);
                }
            }
            self.plan_len = n;
            self.plan_time = t;
            let u0 = self.plan[0];
            record.f_mod = clip(u0 - f_ext, self.settings.f_mod_limit);
            record.fallback = false;
        } else {
            self.non_solved += 1;
            record.f_mod = self.fallback(t, f_ext);
        }
        record
    }

    /// The previous plan at the elapsed stage, else the nominal impedance (F_mod = 0).
    fn fallback(&self, t: f64, f_ext: &SVector<f64, D>) -> SVector<f64, D> {
        let stage = ((t - self.plan_time) / self.settings.prediction_step).floor();
        if self.plan_len > 0 && stage >= 0.0 && (stage as usize) < self.plan_len {
            clip(self.plan[stage as usize] - f_ext, self.settings.f_mod_limit)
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
        (p_d - p).component_mul(&g.stiffness) + (v_d - pdot).component_mul(&g.damping)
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
