//! The PVI controller on the Panda: the Cartesian MPC of [`crate::controller`]
//! fed with the locked arm's operational-space model, and the joint torque
//!
//! ```text
//! tau = J' [F_t; F_r] + G(q),  F_t = K_t dp + D_t dpd + F_mod,  F_r = K_r theta - D_r omega
//! ```
//!
//! (pvi-math.md sections 1 and 5; the robot compensates gravity itself, so
//! G(q) is added here and the plant sees it). Rotation keeps its nominal
//! impedance about the orientation held at start-up. Each joint's command
//! without gravity (what libfranka receives) changes by at most
//! `torque_rate_limit` per second (`Faults::RATE_LIMITED`), so that the
//! interface's own rate limiter never has to cut in; then torques are
//! clipped to the joints' effort limits (`Faults::TORQUE_CLIPPED`). While the force
//! sensor is stale (`stale_force_ticks` identical readings) the controller
//! uses the momentum observer's model-based estimate instead
//! (`Faults::STALE_FORCE`). The force the MPC's model gets wrong (friction,
//! the torque lag, wrong inertials, the rotational impedance's pull) is the
//! Cartesian controller's own estimate (`controller::model_error`).

use crate::controller::{CartesianMpc, Faults, Record, StaleCheck};
use crate::joint_guard::JointGuard;
use crate::panda::operational::lambda_inv_translational;
use crate::panda::{orientation_error, MomentumObserver, OperationalSpace, Panda};
use crate::qp::MpcQp;
use nalgebra::{Matrix3, SVector, Vector3, Vector6};

/// Rotational impedance (N m / rad and N m s / rad).
#[derive(Clone, Copy, Debug)]
pub struct RotationalGains {
    /// N m / rad.
    pub stiffness: f64,
    /// N m s / rad.
    pub damping: f64,
}

/// One tick of the Panda controller.
#[derive(Clone, Copy, Debug)]
pub struct PandaTick {
    /// Commanded joint torques (N m).
    pub tau: SVector<f64, 6>,
    /// The Cartesian controller's record of the tick.
    pub record: Record<3>,
    /// Flange position (m).
    pub position: Vector3<f64>,
    /// Flange velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Commanded translational force F_t.
    pub force: Vector3<f64>,
    /// The gravity term G(q) inside `tau` (the robot adds its own: libfranka
    /// receives `tau - gravity`).
    pub gravity: SVector<f64, 6>,
}

/// libfranka's `kMaxTorqueRate` (N m/s), the same for every joint.
pub const FRANKA_MAX_TORQUE_RATE: f64 = 1000.0;

/// libfranka's control period (s): 1 kHz.
pub const FRANKA_PERIOD: f64 = 1e-3;

/// A rate clamp stays this fraction inside its limit, so that the
/// interface's own test, on a period rounded differently, never sees it crossed.
pub const RATE_MARGIN: f64 = 1e-6;

/// The PVI (or 1-step) controller for the locked Panda.
pub struct PandaController<S: MpcQp> {
    /// The arm's model (joint 7 locked).
    pub model: Panda<6>,
    /// The Cartesian MPC.
    pub mpc: CartesianMpc<S, 3, 6, 9>,
    /// Rotational impedance gains.
    pub rotational: RotationalGains,
    /// The orientation the rotational impedance holds.
    pub orientation: Matrix3<f64>,
    /// Ticks whose operational-space model could not be evaluated (a
    /// non-finite state); near a singularity the model is damped instead.
    pub model_faults: u64,
    /// The model-based external-force estimate, used while the force sensor is stale.
    pub observer: MomentumObserver,
    stale: StaleCheck<3>,
    last_tau: SVector<f64, 6>,
    last_t: Option<f64>,
    /// Bound on each joint command's rate (N m/s; 0 turns it off).
    pub torque_rate_limit: f64,
    /// The share of `torque_rate_limit` F_mod may take (0 to 1; 0 leaves
    /// F_mod's rate to the Cartesian controller's own setting): every tick
    /// F_mod's rate per axis is bounded by share * limit / lever, lever the
    /// largest sum_i |J_ik| over the joints k (the translational rows), so
    /// that F_mod alone changes no joint command by more than the share.
    pub f_mod_rate_share: f64,
    /// The last command without gravity (zero before the first, as
    /// libfranka's `tau_J_d` starts).
    last_command: SVector<f64, 6>,
    /// Torques near each joint's velocity limit and the ends of its range
    /// (`Faults::VELOCITY_GUARD`, `Faults::POSITION_GUARD`).
    pub joint_guard: JointGuard,
}

/// K_O of the momentum observer (1/s): a 20 ms lag.
pub const OBSERVER_GAIN: f64 = 50.0;

impl<S: MpcQp> PandaController<S> {
    /// The controller around `mpc`, holding the flange's orientation at `q0`'s.
    pub fn new(
        model: Panda<6>,
        mpc: CartesianMpc<S, 3, 6, 9>,
        rotational: RotationalGains,
        orientation: Matrix3<f64>,
    ) -> Self {
        let joints = &model.params.joints;
        let limits = std::array::from_fn(|i| joints[i].velocity);
        let ranges = std::array::from_fn(|i| (joints[i].lower, joints[i].upper));
        PandaController {
            joint_guard: JointGuard::new(limits, ranges),
            model,
            mpc,
            rotational,
            orientation,
            model_faults: 0,
            observer: MomentumObserver::new(OBSERVER_GAIN),
            stale: StaleCheck::default(),
            last_tau: SVector::zeros(),
            last_t: None,
            torque_rate_limit: FRANKA_MAX_TORQUE_RATE,
            f_mod_rate_share: 0.0,
            last_command: SVector::zeros(),
        }
    }

    /// One control period at joint state (q, qd), measured flange force, time t.
    pub fn step(
        &mut self,
        t: f64,
        q: &SVector<f64, 6>,
        qd: &SVector<f64, 6>,
        f_ext: &Vector3<f64>,
    ) -> PandaTick {
        let s = self.model.evaluate(q, qd);
        let p = s.position;
        let twist = s.jacobian * qd;
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let w = Vector3::new(twist[3], twist[4], twist[5]);
        // Lambda_inv and Xi, with J^-1 damped near a singularity; Xi falls back to
        // zero only when the model cannot be evaluated at all.
        let (lambda_inv, xi, damped, fault) = match OperationalSpace::damped(&s) {
            Ok((op, l2)) => (op.lambda_inv, op.xi, l2 > 0.0, false),
            Err(_) => match lambda_inv_translational(&s) {
                Ok(l) => (l, Matrix3::zeros(), false, true),
                Err(_) => (Matrix3::identity(), Matrix3::zeros(), false, true),
            },
        };
        if fault {
            self.model_faults += 1;
        }
        // The observer runs every tick; a stale sensor reading is replaced by its estimate.
        let dt = self.last_t.map_or(0.0, |last| t - last);
        self.last_t = Some(t);
        self.observer.update(&s, qd, &self.last_tau, dt);
        let stale = self
            .stale
            .update(f_ext, self.mpc.settings.stale_force_ticks);
        // the observer's flange force needs J^-T itself: not from a damped model
        let estimate = self.observer.flange_force(&s).filter(|_| !fault && !damped);
        let f_used = match (stale, estimate) {
            (true, Some(f_obs)) => f_obs,
            _ => *f_ext,
        };
        if self.f_mod_rate_share > 0.0 && self.torque_rate_limit > 0.0 {
            let lever = (0..6)
                .map(|k| (0..3).map(|i| s.jacobian[(i, k)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            // near a collapsed Jacobian the share is held at a 0.1 m lever
            self.mpc.settings.f_mod_rate_limit =
                self.f_mod_rate_share * self.torque_rate_limit / lever.max(0.1);
        }
        let mut record = self.mpc.step(t, &p, &v, &lambda_inv, &xi, &f_used);
        if stale {
            record.faults |= Faults::STALE_FORCE;
        }
        if fault {
            record.faults |= Faults::MODEL;
        }
        if damped {
            record.faults |= Faults::DAMPED_MODEL;
        }
        let force = self.mpc.impedance_force(t, &p, &v) + record.f_mod;
        let theta = orientation_error(&self.orientation, &s.rotation);
        let moment = theta * self.rotational.stiffness - w * self.rotational.damping;
        let wrench = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        let mut tau = s.jacobian.transpose() * wrench + s.gravity;
        if let Some(guard) = self.joint_guard.torque(&s.mass_matrix, q, qd) {
            tau += guard.tau;
            if guard.velocity {
                record.faults |= Faults::VELOCITY_GUARD;
            }
            if guard.position {
                record.faults |= Faults::POSITION_GUARD;
            }
        }
        if !tau.iter().all(|x| x.is_finite()) {
            record.faults |= Faults::NON_FINITE_INPUT;
            // gravity alone, or with a non-finite state the last command held
            let gravity_known = s.gravity.iter().all(|x| x.is_finite());
            tau = if gravity_known {
                s.gravity
            } else {
                self.last_tau
            };
        }
        // A command the interface would clamp is clamped here, where it is counted.
        if self.torque_rate_limit > 0.0 {
            let period = if dt > 0.0 { dt } else { FRANKA_PERIOD };
            let step = self.torque_rate_limit * period * (1.0 - RATE_MARGIN);
            for i in 0..6 {
                let change = tau[i] - s.gravity[i] - self.last_command[i];
                if change.abs() > step {
                    tau[i] = s.gravity[i] + self.last_command[i] + change.clamp(-step, step);
                    record.faults |= Faults::RATE_LIMITED;
                }
            }
        }
        // The drives cannot give more than their effort limits: say so instead of asking.
        for (i, joint) in self.model.params.joints.iter().take(6).enumerate() {
            if tau[i].abs() > joint.effort {
                tau[i] = tau[i].clamp(-joint.effort, joint.effort);
                record.faults |= Faults::TORQUE_CLIPPED;
            }
        }
        self.last_tau = tau;
        if s.gravity.iter().all(|x| x.is_finite()) {
            self.last_command = tau - s.gravity;
        }
        PandaTick {
            tau,
            record,
            position: p,
            velocity: v,
            force,
            gravity: s.gravity,
        }
    }
}
