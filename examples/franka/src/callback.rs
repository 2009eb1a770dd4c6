//! The 1 kHz torque callback: the robot's state in, the joint command out,
//! the same function for the real arm and the dry run.
//!
//! The PVI controller drives joints 1-6 of the locked model (the paper's
//! six-joint arm); joint 7 is held at the model's locked angle by a stiff
//! joint-space spring. libfranka adds gravity itself, so the command is the
//! controller's torque less its gravity term. The controller keeps every
//! joint command's rate within libfranka's 1000 N m/s (`PandaController`),
//! so libfranka's own rate limiter, left on, has nothing to cut.

use nalgebra::{SVector, Vector3};
use pvi::qp::MpcQp;
use pvi::robot::{PandaController, PandaTick, FRANKA_MAX_TORQUE_RATE, FRANKA_PERIOD, RATE_MARGIN};

/// What the robot reports each period, in the units libfranka uses.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmState {
    /// Time since the control loop started (s).
    pub time: f64,
    /// Joint angles q1..q7 (rad).
    pub q: [f64; 7],
    /// Joint velocities (rad/s).
    pub dq: [f64; 7],
    /// The external force on the flange, base frame (N).
    pub f_ext: [f64; 3],
}

/// Joint 7's hold: a spring and damper to the locked angle (N m/rad, N m s/rad).
const JOINT7_STIFFNESS: f64 = 20.0;
const JOINT7_DAMPING: f64 = 2.0;
/// Joint 7's effort limit (N m), as the interface specification recommends.
const JOINT7_EFFORT: f64 = 12.0;

/// One period's command and what the controller did.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// Joint torques without gravity, joints 1-7 (N m): what libfranka takes.
    pub tau: [f64; 7],
    /// The controller's tick (total torques, faults, F_mod, ...).
    pub tick: PandaTick,
    /// The state was not finite: the command is zero and the motion must stop.
    pub stop: bool,
}

/// The controller and joint 7's hold, called once per period.
pub struct PviCallback<S: MpcQp> {
    /// The PVI controller (joints 1-6).
    pub controller: PandaController<S>,
    last_joint7: f64,
}

impl<S: MpcQp> PviCallback<S> {
    /// Around a controller built from a scenario (`pvi::sim::run::panda_controller`).
    pub fn new(controller: PandaController<S>) -> Self {
        PviCallback {
            controller,
            last_joint7: 0.0,
        }
    }

    /// One period. Allocates nothing; a non-finite state gives a zero
    /// command and `stop`.
    pub fn tick(&mut self, state: &ArmState) -> Command {
        let finite = state
            .q
            .iter()
            .chain(&state.dq)
            .chain(&state.f_ext)
            .all(|v| v.is_finite())
            && state.time.is_finite();
        let q = SVector::<f64, 6>::from_fn(|i, _| state.q[i]);
        let qd = SVector::<f64, 6>::from_fn(|i, _| state.dq[i]);
        let f = Vector3::from(state.f_ext);
        let tick = self.controller.step(state.time, &q, &qd, &f);
        let mut tau = [0.0; 7];
        if !finite {
            return Command {
                tau,
                tick,
                stop: true,
            };
        }
        for (i, t) in tau.iter_mut().take(6).enumerate() {
            *t = tick.tau[i] - tick.gravity[i];
        }
        let locked = self.controller.model.locked_angle;
        let hold = (JOINT7_STIFFNESS * (locked - state.q[6]) - JOINT7_DAMPING * state.dq[6])
            .clamp(-JOINT7_EFFORT, JOINT7_EFFORT);
        // joint 7 keeps the rate limit too
        let step = FRANKA_MAX_TORQUE_RATE * FRANKA_PERIOD * (1.0 - RATE_MARGIN);
        tau[6] = self.last_joint7 + (hold - self.last_joint7).clamp(-step, step);
        self.last_joint7 = tau[6];
        Command {
            tau,
            tick,
            stop: false,
        }
    }
}
