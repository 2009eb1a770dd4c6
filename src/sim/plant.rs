//! The plant simulator: forward dynamics
//!
//! ```text
//! qdd = M(q)^-1 (tau + J(q)' F_ext - C(q, qd) qd - G(q) - tau_f(qd))
//! ```
//!
//! integrated with classical RK4 (fourth order; over 2 s at 1 kHz the energy
//! of the free, fast-moving arm drifts by 4e-5 J of 86 J, see the tests), the
//! torque held constant over the step (zero-order hold, as a real 1 kHz
//! torque interface does). Torque limits from panda.toml are enforced
//! (saturation); position and velocity limits are reported. Joint friction
//! (`friction.rs`) is off unless `friction` is set: the smooth model enters
//! tau_f above, the sticking one acts after the frictionless RK4 step as an
//! impulse on the velocity (`friction::coulomb_step`), the position moved by
//! half the velocity change over the step (the change builds up over it).
//! With `torque_lag` the drives follow the command through a first-order
//! lag (Franka's internal torque loop) before any of this.

use super::friction::Friction;
use crate::panda::Panda;
use nalgebra::{Cholesky, SVector, Vector6};

/// Which limits a step met.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Some commanded torque exceeded its effort limit and was saturated.
    pub torque_saturated: bool,
    /// Some joint left its position range.
    pub position_limit: bool,
    /// Some joint exceeded its velocity limit.
    pub velocity_limit: bool,
    /// The state became non-finite or M was not positive definite; the step was not taken.
    pub numerical_failure: bool,
}

/// Limit handling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantLimits {
    /// Saturate torques at the effort limits.
    pub saturate_torque: bool,
}

impl Default for PlantLimits {
    fn default() -> Self {
        PlantLimits {
            saturate_torque: true,
        }
    }
}

/// A simulated arm with N active joints.
#[derive(Clone, Debug)]
pub struct Plant<const N: usize> {
    /// The arm's model.
    pub model: Panda<N>,
    /// Joint angles (rad).
    pub q: SVector<f64, N>,
    /// Joint velocities (rad/s).
    pub qd: SVector<f64, N>,
    /// Simulated time (s).
    pub time: f64,
    /// Torque and joint limits the plant enforces.
    pub limits: PlantLimits,
    /// Joint friction of the real arm (Gaz et al. 2019), unknown to the controller.
    pub friction: Friction,
    /// Time constant (s) of the drives' torque tracking, a first-order lag
    /// between the command and the torque the joints feel (0: exact).
    pub torque_lag: f64,
    /// The torque the drives give under `torque_lag` (None before the first step).
    tracked: Option<SVector<f64, N>>,
}

impl<const N: usize> Plant<N> {
    /// At rest at `q`, time 0.
    pub fn new(model: Panda<N>, q: SVector<f64, N>) -> Self {
        Plant {
            model,
            q,
            qd: SVector::zeros(),
            time: 0.0,
            limits: PlantLimits::default(),
            friction: Friction::None,
            torque_lag: 0.0,
            tracked: None,
        }
    }

    /// qdd at (q, qd) under joint torque tau and flange wrench f_ext = [f; m].
    pub fn acceleration(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        f_ext: &Vector6<f64>,
    ) -> Option<SVector<f64, N>> {
        let s = self.model.evaluate(q, qd);
        let mut rhs = tau + s.jacobian.transpose() * f_ext - s.coriolis_matrix * qd - s.gravity;
        if self.friction == Friction::Smooth {
            rhs -= super::friction::joint_friction(qd);
        }
        let qdd = Cholesky::new(s.mass_matrix)?.solve(&rhs);
        qdd.iter().all(|v| v.is_finite()).then_some(qdd)
    }

    /// Kinetic plus potential energy (potential from gravity, zero at z = 0 of each COM).
    pub fn energy(&self) -> f64 {
        let s = self.model.evaluate(&self.q, &self.qd);
        let kinetic = 0.5 * (self.qd.transpose() * s.mass_matrix * self.qd)[0];
        let g = self.model.params.gravity;
        let mut potential = 0.0;
        for (k, link) in self.model.params.links.iter().enumerate() {
            let c = s.link_positions[k] + s.link_rotations[k] * link.com;
            potential -= link.mass * g.dot(&c);
        }
        kinetic + potential
    }

    /// One RK4 step of length dt with tau and f_ext held constant.
    pub fn step(&mut self, tau: &SVector<f64, N>, f_ext: &Vector6<f64>, dt: f64) -> StepReport {
        let mut report = StepReport::default();
        let mut tau = *tau;
        if self.torque_lag > 0.0 {
            // backward-Euler first order: stable for any dt; the first command is taken as it is
            let follow = dt / (self.torque_lag + dt);
            let tracked = self.tracked.get_or_insert(tau);
            *tracked += (tau - *tracked) * follow;
            tau = *tracked;
        }
        if self.limits.saturate_torque {
            for i in 0..N {
                let limit = self.model.params.joints[i].effort;
                if tau[i].abs() > limit {
                    tau[i] = tau[i].clamp(-limit, limit);
                    report.torque_saturated = true;
                }
            }
        }
        let (q, qd) = (self.q, self.qd);
        let f = |q: &SVector<f64, N>, qd: &SVector<f64, N>| self.acceleration(q, qd, &tau, f_ext);
        let result = (|| {
            let k1v = f(&q, &qd)?;
            let k1q = qd;
            let k2v = f(&(q + k1q * (dt / 2.0)), &(qd + k1v * (dt / 2.0)))?;
            let k2q = qd + k1v * (dt / 2.0);
            let k3v = f(&(q + k2q * (dt / 2.0)), &(qd + k2v * (dt / 2.0)))?;
            let k3q = qd + k2v * (dt / 2.0);
            let k4v = f(&(q + k3q * dt), &(qd + k3v * dt))?;
            let k4q = qd + k3v * dt;
            let mut q_next = q + (k1q + 2.0 * k2q + 2.0 * k3q + k4q) * (dt / 6.0);
            let mut qd_next = qd + (k1v + 2.0 * k2v + 2.0 * k3v + k4v) * (dt / 6.0);
            if self.friction == Friction::Sticking {
                let m = self.model.evaluate(&q_next, &qd_next).mass_matrix;
                let held = super::friction::coulomb_step(&m, &qd_next, dt);
                q_next += (held - qd_next) * (dt / 2.0);
                qd_next = held;
            }
            Some((q_next, qd_next))
        })();
        match result {
            Some((q_next, qd_next))
                if q_next.iter().chain(qd_next.iter()).all(|v| v.is_finite()) =>
            {
                self.q = q_next;
                self.qd = qd_next;
                self.time += dt;
            }
            _ => {
                report.numerical_failure = true;
                return report;
            }
        }
        for i in 0..N {
            let j = &self.model.params.joints[i];
            if self.q[i] < j.lower || self.q[i] > j.upper {
                report.position_limit = true;
            }
            if self.qd[i].abs() > j.velocity {
                report.velocity_limit = true;
            }
        }
        report
    }
}
